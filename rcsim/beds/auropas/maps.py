"""AuRoPaS' maps, computed from the scenario alone (no MuJoCo): each rig's calibrated
camera and patrol range, the coverage matrices, the importance map, the guidance maps by
both methods and the distances of their coverage to the importance (thesis §5.2)."""

from __future__ import annotations

import hashlib
import logging
import math
import os

import numpy as np

from controllers.mcmc.samplers import MCMCParams
from controllers.ptz import patrol
from controllers.ptz.camera import PTZCamera
from controllers.ptz.coverage import Grid, cache_dir, cached_coverage
from controllers.ptz.guidance import (
    coverage,
    coverage_distance,
    importance_map,
    lp_guidance,
    propensity,
    target,
)
from rcsim.config.auropas import AuropasScenario, RigSection

log = logging.getLogger(__name__)


def calibrated(spec: RigSection) -> PTZCamera:
    return PTZCamera(
        spec.base,
        math.radians(spec.yaw_deg),
        spec.height,
        spec.offset,
        spec.optical,
        spec.focal,
        spec.sensor,
    )


def patrol_grid(cam: PTZCamera, spec: RigSection, bounds, shape) -> Grid:
    """Z_i: the scenario's pan-tilt rectangle, or the box of the pan-tilts that centre a
    point of X's outline, grown by half the field of view."""
    xmin, xmax, ymin, ymax = bounds
    s = np.linspace(0.0, 1.0, 9)
    edge = np.r_[
        np.c_[xmin + s * (xmax - xmin), np.full(9, ymin)],
        np.c_[xmin + s * (xmax - xmin), np.full(9, ymax)],
        np.c_[np.full(9, xmin), ymin + s * (ymax - ymin)],
        np.c_[np.full(9, xmax), ymin + s * (ymax - ymin)],
    ]
    zs = np.array([cam.pan_tilt_for(p) for p in edge])
    hfov, vfov = cam.fov
    pan = (zs[:, 0].min() - hfov / 2, zs[:, 0].max() + hfov / 2)
    tilt = (zs[:, 1].min() - vfov / 2, zs[:, 1].max() + vfov / 2)
    if spec.pan_range_deg is not None:
        pan = tuple(math.radians(v) for v in spec.pan_range_deg)
    if spec.tilt_range_deg is not None:
        tilt = tuple(math.radians(v) for v in spec.tilt_range_deg)
    return Grid((pan[0], tilt[0]), (pan[1], tilt[1]), tuple(shape))


def slp_params(s: AuropasScenario) -> MCMCParams:
    """Algorithm 3.1's parameters on the pan-tilt rectangle (controllers/ptz/patrol.py)."""
    return patrol.slp_params(patrol.SLPConfig(**s.slp.model_dump()), s.encoder.period)


def cached_lp(b: list, goal: np.ndarray) -> tuple[list[np.ndarray], float]:
    """`lp_guidance`, from the disk cache when the same matrices and target were solved
    before (the LP takes seconds; every bed and test of a scenario solves the same one)."""
    h = hashlib.sha256()
    for bi in b:
        for a in (bi.indptr, bi.indices, bi.data, np.array(bi.shape)):
            h.update(np.ascontiguousarray(a).tobytes())
    h.update(np.ascontiguousarray(goal).tobytes())
    path = cache_dir().parent / "lp" / f"{h.hexdigest()[:24]}.npz"
    if path.is_file():
        try:
            data = np.load(path)
            return [data[f"xi{i}"] for i in range(len(b))], float(data["t"])
        except (OSError, ValueError, KeyError):
            pass  # a torn file: solve again
    xi, t = lp_guidance(b, goal)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(tmp, t=t, **{f"xi{i}": x for i, x in enumerate(xi)})
    tmp.replace(path)
    return xi, t


class PatrolMaps:
    """Everything of §5.2 a patrol needs, for every rig of the scenario."""

    def __init__(
        self, s: AuropasScenario, bounds: tuple[float, float, float, float], lp: bool = True
    ):
        xmin, xmax, ymin, ymax = bounds
        self.cams = [calibrated(r) for r in s.rigs]
        self.grids = [
            patrol_grid(c, r, bounds, s.grid.pan_tilt)
            for c, r in zip(self.cams, s.rigs, strict=True)
        ]
        self.ground = Grid((xmin, ymin), (xmax, ymax), s.grid.ground)
        rigs = list(zip(self.cams, self.grids, strict=True))
        self.B = [cached_coverage(c, g, self.ground) for c, g in rigs]
        imp = s.importance
        self.importance = importance_map(self.ground, imp.squares, imp.floor)
        self.xi = propensity(self.B, self.importance)
        self.goal = target(self.B, self.importance)
        coarse = Grid(self.ground.lo, self.ground.hi, s.grid.lp_ground)
        b_c = [cached_coverage(c, g, coarse) for c, g in rigs]
        imp_c = importance_map(coarse, imp.squares, imp.floor)
        self.coarse_B, self.coarse_importance = b_c, imp_c  # the cameras' shared views
        # ‖Σ B_iᵀ ξ_i − α I‖∞ of both methods on the LP's grid (where the LP is optimal)
        # and on the fine grid.
        goal_c = target(b_c, imp_c)
        self.distance: dict = {
            "lp_grid": {
                "propensity": coverage_distance(coverage(b_c, propensity(b_c, imp_c)), goal_c)
            },
            "fine_grid": {"propensity": coverage_distance(coverage(self.B, self.xi), self.goal)},
        }
        self.xi_lp: list[np.ndarray] | None = None
        if not lp:
            return
        try:
            self.xi_lp, t = cached_lp(b_c, goal_c)
            self.distance["lp_grid"]["lp"] = t
            self.distance["fine_grid"]["lp"] = coverage_distance(
                coverage(self.B, self.xi_lp), self.goal
            )
        except RuntimeError as e:  # reported, not fatal: the patrols use the propensity maps
            log.warning("%s", e)
            self.distance["lp_error"] = str(e)


def slp_histogram(name_or_path: str, camera: int, run: int, steps: int, burn_in: int) -> np.ndarray:
    """One SLP run of one camera (§5.4.2): Algorithm 5.1 for `burn_in` + `steps` steps on the
    propensity guidance map; the visits of the kept steps on the pan-tilt grid. Pure (a
    scenario name and numbers in, counts out), so any engine can run it."""
    from controllers.ptz.patrol import SLP
    from rcsim.config import load_scenario
    from rcsim.world import platform_geometry

    s = load_scenario(name_or_path)
    maps = PatrolMaps(s, platform_geometry().search_bounds, lp=False)
    grid = maps.grids[camera]
    slp = SLP(maps.xi[camera], grid, slp_params(s), s.seed + run, camera, burn_in)
    path = slp.trajectory(steps)
    lo, step = np.array(grid.lo), np.array(grid.step)
    ij = np.clip(((path - lo) / step).astype(int), 0, np.array(grid.shape) - 1)
    return np.bincount(ij[:, 0] * grid.shape[1] + ij[:, 1], minlength=grid.size)
