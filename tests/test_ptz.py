"""AuRoPaS camera control: projection, coverage matrices, guidance maps, SLP, RLP, the MPC."""

import math

import numpy as np
import pytest

from controllers.mcmc.samplers import MCMCParams
from controllers.ptz.camera import PTZCamera
from controllers.ptz.coverage import Grid, cached_coverage, coverage_matrix
from controllers.ptz.guidance import (
    coverage,
    coverage_distance,
    importance_map,
    lp_guidance,
    propensity,
    target,
)
from controllers.ptz.mpc import PanTiltMPC, PanTiltMPCConfig
from controllers.ptz.patrol import RLP, SLP

SENSOR = (0.0032, 0.0024)
CAM1 = PTZCamera((-3.2, 0.0), 0.0, 2.5, 0.124, (0.1485, -0.0275, 0.02), 0.0297, SENSOR)
CAM2 = PTZCamera((0.0, -2.875), math.pi / 2, 2.5, 0.125, (-0.01, 0.0437, 0.0917), 0.0448, SENSOR)
GROUND = Grid((-1.2, -0.875), (1.2, 0.875), (60, 50))
Z1 = Grid((-0.45, 0.40), (0.45, 0.85), (24, 18))
Z2 = Grid((-0.6, 0.35), (0.6, 0.75), (24, 18))


def test_footprint_corners_match_a_hand_computation():
    """No offsets, pan 0 along +x, tilt t down: the ray through image tangents (x, y) is
    (cos t + y sin t, −x, −sin t + y cos t) and meets z = 0 at H/(sin t − y cos t) of it."""
    H, t = 2.5, math.radians(40.0)
    cam = PTZCamera((0.0, 0.0), 0.0, H, 0.0, (0.0, 0.0, 0.0), 0.03, SENSOR)
    tx, ty = (math.tan(a / 2) for a in cam.fov)
    expect = []
    for x, y in ((-tx, -ty), (tx, -ty), (tx, ty), (-tx, ty)):
        k = H / (math.sin(t) - y * math.cos(t))
        expect.append((k * (math.cos(t) + y * math.sin(t)), -k * x))
    assert np.allclose(cam.footprint(0.0, t), expect, atol=1e-9)
    assert np.allclose(cam.centre_ground(0.0, t), [H / math.tan(t), 0.0], atol=1e-9)
    # Turned by pan and by the rig's yaw alike: a quarter turn maps x to y.
    assert np.allclose(cam.centre_ground(math.pi / 2, t), [0.0, H / math.tan(t)], atol=1e-9)


def test_a_view_reaching_the_horizon_is_clipped_at_the_range():
    cam = PTZCamera((0.0, 0.0), 0.0, 2.5, 0.0, (0.0, 0.0, 0.0), 0.003, SENSOR, max_range=20.0)
    half_v = cam.fov[1] / 2
    poly = cam.footprint(0.0, half_v * 0.5)  # the upper image edge looks above the horizon
    assert len(poly) >= 3 and np.all(np.isfinite(poly))
    assert poly[:, 0].max() <= 20.0 * 1.01 and poly[:, 0].min() > 0
    assert cam.centre_ground(0.0, -0.01) is None
    assert len(cam.footprint(0.0, -half_v - 0.01)) == 0


def test_pan_tilt_for_centres_the_point_despite_the_offsets():
    for p in ([0.3, 0.4], [-1.0, -0.7], [1.1, 0.8]):
        for cam in (CAM1, CAM2):
            z = cam.pan_tilt_for(np.array(p))
            assert np.allclose(cam.centre_ground(*z), p, atol=1e-6)


def _inside_convex(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[None, :, 0] * (pts[:, None, 1] - poly[None, :, 1]) - d[None, :, 1] * (
        pts[:, None, 0] - poly[None, :, 0]
    )
    return np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)


def test_coverage_matrix_rows_are_the_projected_footprints():
    b = coverage_matrix(CAM1, Z1, GROUND)
    pts = GROUND.points()
    rng = np.random.default_rng(0)
    seen_any = 0
    for j in rng.choice(Z1.size, 40, replace=False):
        pan, tilt = Z1.points()[j]
        inside = _inside_convex(CAM1.footprint(pan, tilt), pts)
        row = b[j].toarray().ravel() > 0
        assert np.array_equal(row, inside), j
        seen_any += row.any()
    assert seen_any > 20


def test_coverage_matrices_are_cached_on_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("RCSIM_CACHE", str(tmp_path))
    a = cached_coverage(CAM2, Z2, GROUND)
    files = list((tmp_path / "coverage").glob("*.npz"))
    assert len(files) == 1
    b = cached_coverage(CAM2, Z2, GROUND)
    assert (a != b).nnz == 0 and a.nnz > 0
    other = Grid(Z2.lo, Z2.hi, (12, 9))
    cached_coverage(CAM2, other, GROUND)
    assert len(list((tmp_path / "coverage").glob("*.npz"))) == 2  # a new key, a new file


@pytest.fixture(scope="module")
def maps():
    b = [coverage_matrix(CAM1, Z1, GROUND), coverage_matrix(CAM2, Z2, GROUND)]
    imp = importance_map(GROUND, [(-0.6, 0.5, 0.15, 5), (0.6, -0.4, 0.15, 5), (0, 0, 0.2, 3)], 0.2)
    return b, imp


def test_importance_map_is_floor_and_squares_normalised(maps):
    _, imp = maps
    assert imp.max() == 1.0 and imp.min() == pytest.approx(0.04)
    pts = GROUND.points()
    centre = np.argmin(np.hypot(pts[:, 0], pts[:, 1]))
    assert imp[centre] == pytest.approx(0.6)


def test_guidance_maps_are_distributions_and_the_lp_is_never_worse(maps):
    b, imp = maps
    prop = propensity(b, imp)
    goal = target(b, imp)
    lp, t = lp_guidance(b, goal)
    for xi in (*prop, *lp):
        assert xi.min() >= 0 and xi.sum() == pytest.approx(1.0)
    d_prop = coverage_distance(coverage(b, prop), goal)
    d_lp = coverage_distance(coverage(b, lp), goal)
    assert d_lp == pytest.approx(t, rel=1e-6, abs=1e-9)
    assert d_lp <= d_prop + 1e-9 and d_lp < 0.9 * d_prop


def test_slp_spends_its_time_where_the_guidance_map_is_high():
    """One bump on a flat floor: the long-run histogram of the chain follows ξ."""
    grid = Grid((-0.3, 0.4), (0.3, 0.8), (12, 8))
    pts = grid.points()
    xi = 0.1 + np.exp(-np.sum((pts - [0.1, 0.65]) ** 2, axis=1) / (2 * 0.06**2))
    xi /= xi.sum()
    params = MCMCParams(2.0, 0.25, 0.0, 9.0, 0.35, 0.0101, d1=0.1, d2=math.pi / 36)
    slp = SLP(xi, grid, params, seed=3, camera=0, burn_in=2000)
    path = slp.trajectory(30_000)
    lo, step = np.array(grid.lo), np.array(grid.step)
    ij = np.clip(((path - lo) / step).astype(int), 0, np.array(grid.shape) - 1)
    hist = np.bincount(ij[:, 0] * grid.shape[1] + ij[:, 1], minlength=grid.size)
    assert np.all(path[:, 0] >= grid.lo[0] - 1e-9) and np.all(path[:, 1] <= grid.hi[1] + 1e-9)
    assert np.corrcoef(hist, xi)[0, 1] > 0.7
    bump = np.argmax(xi)
    assert hist[bump] > 1.6 * np.median(hist)  # a chain blind to ξ gives ≈ 1


def test_mpc_keeps_the_rate_cone_and_the_speed_limit_and_reaches_the_target():
    c = PanTiltMPCConfig(horizon=10)
    mpc = PanTiltMPC(c)
    z = np.radians([179.0, 40.0])  # across the pan wrap: the short way is +2 degrees
    ref = np.radians([-179.0, 30.0])
    us = [np.zeros(2)]
    for _ in range(80):
        u = mpc.solve(z, ref)
        us.append(np.degrees(u))
        z = z + u * c.period
    us = np.array(us)
    assert mpc.failures == 0
    assert np.all(np.linalg.norm(np.diff(us, axis=0), axis=1) <= c.rate + 1e-6)
    assert np.all(np.abs(us) <= c.v_max + 1e-6)
    err = np.degrees(z) - [181.0, 30.0]
    assert np.all(np.abs(err) <= [c.b_pan, c.b_tilt])
    assert np.median(mpc.solve_ms) < 20


def test_mpc_falls_back_on_a_non_finite_reference_and_counts_it():
    mpc = PanTiltMPC(PanTiltMPCConfig())
    mpc.solve(np.zeros(2), np.radians([5.0, 5.0]))
    u = mpc.solve(np.zeros(2), np.array([np.nan, 0.0]))
    assert mpc.failures == 1 and np.all(np.isfinite(u))
    with pytest.raises(ValueError, match="horizon"):
        PanTiltMPCConfig(horizon=0)


def test_rlp_switches_when_the_plan_reaches_the_target_and_draws_by_priority():
    targets = np.radians([[0.0, 30.0], [10.0, 40.0], [-10.0, 35.0]])
    rlp = RLP(targets, [5.0, 1.0, 0.0], 10, (0.5, 0.3), np.random.default_rng(0))
    counts = np.zeros(3)
    for _ in range(400):
        window = rlp.references(np.tile(rlp.targets[rlp.index], (10, 1)))
        counts[rlp.index] += 1
        assert window.shape == (10, 2)
    assert rlp.switches == 400 and counts[2] == 0
    assert counts[0] / counts.sum() == pytest.approx(5 / 6, abs=0.06)
    far = RLP(targets, [1, 1, 1], 10, (0.5, 0.3), np.random.default_rng(1))
    far.references(np.tile(np.radians([90.0, 0.0]), (10, 1)))
    assert far.switches == 0
