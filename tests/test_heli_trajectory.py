"""Flatness-based references (6.25)–(6.31) and Ruckig moves (issue 3)."""

import numpy as np
import pytest

from controllers.heli.model import NX, HeliParams, dynamics
from controllers.heli.trajectory import (
    flat_input,
    flat_state,
    periodic,
    ruckig_moves,
    smooth_phase,
)

THESIS = HeliParams(kx=-0.5, ky=-0.4, kpsi=-5.0, bx=17.7, by=20.9, bz=17.8, bpsi=111.0)
T = 0.002


@pytest.mark.parametrize("kind", ["circle", "pirouette", "ferris_wheel", "figure_eight"])
def test_states_and_inputs_of_the_flatness_map_satisfy_the_model(kind):
    """ẋ from differentiating the flat states equals f(x, u) of (6.5) along the trajectory."""
    traj = periodic(kind, (0.1, -0.2, 1.0), 0.5, 6.0, 1.0, 1.5, T, yaw=0.3, start_time=0.5)
    x = flat_state(traj.w, traj.dw)
    u = flat_input(THESIS, traj.w, traj.dw, traj.ddw)
    f = dynamics(THESIS)
    xdot = np.gradient(x[:, :8], T, axis=0)
    k = np.arange(10, len(x) - 10, 25)
    model = np.array([np.array(f(x[i], u[i], x[i, :3])).ravel()[:8] for i in k])
    scale = np.abs(model).max(axis=0) + 1e-9
    assert np.all(np.abs(xdot[k] - model) <= 1e-3 * scale + 1e-6)
    assert np.abs(model[:, 4]).max() > 0.1  # the trajectory does accelerate the body
    if kind == "pirouette":
        assert traj.w[-1, 3] - traj.w[0, 3] == pytest.approx(2 * 2 * np.pi)  # two turns a lap
    if kind == "figure_eight":  # through the centre, 2r wide and r deep
        assert np.ptp(traj.w[:, 0]) == pytest.approx(1.0, abs=1e-3)
        assert np.ptp(traj.w[:, 1]) == pytest.approx(0.5, abs=1e-3)
    # Integrators are zero on the reference; the inputs stay in their boxes.
    assert np.all(x[:, 8:NX] == 0)
    assert np.all(np.abs(u[:, :2]) < 1) and np.all((u[:, 2] > 0) & (u[:, 2] < 1))


def test_the_phase_starts_and_stops_smoothly():
    t = np.linspace(-1, 11, 12001)
    phi, dphi, ddphi = smooth_phase(t, 2.0, 2.0, 10.0)
    assert dphi[0] == 0 and dphi[-1] == 0 and ddphi[0] == 0
    # Continuous: steps per 1 ms sample bounded by the analytic jerk, not a jump (1.57).
    assert np.max(np.abs(np.diff(dphi))) < 2e-3 and np.max(np.abs(np.diff(ddphi))) < 3e-3
    assert phi[-1] == pytest.approx(2.0 * (10.0 - 2.0))  # rate × (total − ramp)


def test_ruckig_moves_keep_their_limits_and_reach_every_point():
    points = [(0.0, 0.0, 0.0, 1.0, 0.0), (1.0, 0.3, 0.0, 1.4, 0.0), (5.0, -0.5, 0.3, 1.0, 9.42)]
    v, a, j = (0.5, 0.5, 0.5, 3.0), (1.0, 1.0, 1.0, 6.0), (5.0, 5.0, 5.0, 30.0)
    traj = ruckig_moves(points, 12.0, 0.02, v, a, j)
    assert np.all(np.abs(traj.dw) <= np.array(v) + 1e-9)
    assert np.all(np.abs(traj.ddw) <= np.array(a) + 1e-9)
    # The target changed at 5 s while the first move was still under way (1.0 → 1.4 m in z).
    assert traj.w[round(5.0 / 0.02), 2] < 1.4
    assert np.allclose(traj.w[-1], points[-1][1:], atol=1e-6)
    u = flat_input(THESIS, traj.w, traj.dw, traj.ddw)
    assert np.max(np.abs(np.diff(u, axis=0))) < 0.02  # jerk-limited: no jump in the sticks


def test_a_reference_window_holds_the_end_point():
    traj = periodic("circle", (0, 0, 1), 0.5, 4.0, 1.0, 1.0, 0.02)
    xr, ur = traj.window(THESIS, traj.duration - 0.1, 18)
    assert xr.shape == (19, NX) and ur.shape == (18, 4)
    assert np.allclose(xr[-1, :4], traj.w[-1]) and np.allclose(xr[-5:, 4:8], 0)
    assert np.allclose(ur[-1], [0, 0, 9.81 / 17.8, 0])


def test_a_reference_between_samples_is_read_between_them():
    """A controller's state is at the pose's exposure plus the command's delay, seldom on
    a sample: the reference there is linear between the neighbouring samples."""
    traj = periodic("circle", (0, 0, 1), 0.5, 4.0, 1.0, 1.0, 0.02)
    k, a = 150, 0.3
    t = (k + a) * 0.02
    assert np.allclose(traj.setpoint(t), (1 - a) * traj.w[k] + a * traj.w[k + 1])
    assert not np.allclose(traj.setpoint(t), traj.w[k])  # it moves between them
    xr, ur = traj.window(THESIS, t, 18)
    x0, u0 = traj.window(THESIS, k * 0.02, 18)
    x1, u1 = traj.window(THESIS, (k + 1) * 0.02, 18)
    assert np.allclose(xr, (1 - a) * x0 + a * x1) and np.allclose(ur, (1 - a) * u0 + a * u1)
    assert np.allclose(traj.setpoint(-1.0), traj.w[0])  # held before the start
    assert np.allclose(traj.setpoint(traj.duration + 0.013), traj.w[-1])  # and after the end
