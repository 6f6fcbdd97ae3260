"""The helicopter model (6.5) and the LTI MPC on the linear model (issue 3)."""

import json
import logging
import math

import numpy as np
import pytest

from controllers.heli.ltv import CondensedLTVMPC, ltv_config
from controllers.heli.model import (
    NX,
    G,
    HeliParams,
    dynamics,
    euler,
    hover_linearisation,
    linearise,
    tilt_limited,
)
from controllers.heli.mpc import LTIMPC, MPCConfig
from rcsim.paths import scenarios_dir

THESIS = HeliParams(kx=-0.5, ky=-0.4, kpsi=-5.0, bx=17.7, by=20.9, bz=17.8, bpsi=111.0)


def test_model_is_6_5_and_its_linearisation_matches_finite_differences():
    f = dynamics(THESIS)
    x = np.array([0.1, -0.2, 1.0, 0.7, 0.5, -0.3, 0.1, 0.4, 0, 0, 0])
    u = np.array([0.1, -0.05, 0.6, 0.02])
    dx = np.array(f(x, u, np.zeros(3))).ravel()
    c, s = np.cos(0.7), np.sin(0.7)
    assert dx[0] == pytest.approx(c * 0.5 + s * 0.3)
    assert dx[4] == pytest.approx(17.7 * 0.1 - 0.5 * 0.5 + 0.4 * -0.3)
    assert dx[6] == pytest.approx(17.8 * 0.6 - 9.81)
    A, _, _ = linearise(THESIS, x, u)
    eps = 1e-6
    for i in range(NX):
        e = np.zeros(NX)
        e[i] = eps
        fd = (np.array(f(x + e, u, np.zeros(3))) - np.array(f(x - e, u, np.zeros(3)))).ravel()
        assert np.allclose(A[:, i], fd / (2 * eps), atol=1e-6)
    # At hover the vertical acceleration balances gravity.
    Ah, Bh, ch = hover_linearisation(THESIS, 0.0)
    x0 = np.zeros(NX)
    assert (Ah @ x0 + Bh @ np.array([0, 0, THESIS.hover_uz, 0]) + ch)[6] == pytest.approx(0)


def closed_loop_linear(mpc, p, x, ref, steps):
    A, B, c = euler(*hover_linearisation(p, 0.0), mpc.c.period)
    us = []
    for _ in range(steps):
        u = mpc.solve(x, ref)
        us.append(u)
        x = A @ x + B @ u + c
        x[8:11] -= mpc.c.period * p.ki * ref[:3]
    return x, np.array(us)


def identified() -> HeliParams:
    return HeliParams.from_mapping(
        json.loads((scenarios_dir() / "mcx2_identified.json").read_text())
    )


@pytest.mark.parametrize("solver", ["qpoases", "daqp"])
def test_mpc_on_the_linear_model_reaches_a_set_point(solver):
    p = identified()
    mpc = LTIMPC(p, MPCConfig(solver=solver))
    x = np.zeros(NX)
    x[2] = 1.0
    ref = np.array([0.3, 0.3, 1.4, 0.0])
    x, us = closed_loop_linear(mpc, p, x, ref, 400)
    assert np.allclose(x[:4], ref, atol=0.005) and mpc.failures == 0
    assert np.all(us >= [-1, -1, 0, -0.4]) and np.all(us <= [1, 1, 1, 0.4])


def test_an_unreachable_reference_gives_a_bounded_finite_command():
    p = identified()
    mpc = LTIMPC(p, MPCConfig())
    x = np.zeros(NX)
    x[2] = 1.0
    x, us = closed_loop_linear(mpc, p, x, np.array([5.0, -4.0, 3.0, 0.0]), 300)
    assert mpc.failures == 0 and np.all(np.isfinite(us))
    assert np.all(np.abs(us[:, :2]) <= 1.0) and np.all((us[:, 2] >= 0) & (us[:, 2] <= 1))
    assert abs(x[0]) < 1.3 and abs(x[1]) < 1.3 and x[2] < 2.1  # the soft boxes hold


@pytest.mark.parametrize("form", ["lti", "ltv"])
def test_the_tilt_limit_bounds_the_cyclic_and_binds_on_a_long_step(form):
    """30° of rotor tilt at hover thrust is g tan 30° = 5.66 m/s²: |u_x| ≤ 5.66 / b_x."""
    p = identified()
    cap = tilt_limited(p, math.radians(30))
    assert cap == pytest.approx([G * math.tan(math.radians(30)) / p.bx,
                                 G * math.tan(math.radians(30)) / p.by])  # fmt: skip
    assert np.all(cap < 0.35)
    x = np.zeros(NX)
    x[2] = 1.0
    ref = np.array([0.8, -0.8, 1.0, 0.0])
    if form == "lti":
        u = LTIMPC(p, MPCConfig(max_tilt=math.radians(30))).solve(x, ref)
        free = LTIMPC(p, MPCConfig()).solve(x, ref)
    else:
        N = 18
        xr = np.tile(np.r_[ref, np.zeros(NX - 4)], (N + 1, 1))
        ur = np.tile([0.0, 0.0, p.hover_uz, 0.0], (N, 1))
        u = CondensedLTVMPC(p, ltv_config(solver="qpoases", max_tilt=math.radians(30))).solve(
            x, xr, ur
        )
        free = CondensedLTVMPC(p, ltv_config(solver="qpoases")).solve(x, xr, ur)
    assert np.all(np.abs(free[:2]) > cap)  # without the limit it asks more than the tilt gives
    assert np.allclose(np.abs(u[:2]), cap, atol=1e-6)  # with it: on the bound


def test_a_solver_failure_triggers_the_logged_fallback(caplog):
    p = identified()
    # One working-set recalculation cannot solve the first QP: qpOASES fails.
    mpc = LTIMPC(p, MPCConfig(solver="qpoases", solver_options={"nWSR": 1}))
    x = np.zeros(NX)
    x[2] = 1.0
    with caplog.at_level(logging.WARNING, logger="controllers.heli.mpc"):
        u = mpc.solve(x, np.array([0.8, 0.8, 1.8, 0.0]))
    assert mpc.failures == 1 and "MPC solve failed" in caplog.text
    assert np.allclose(u, [0, 0, p.hover_uz, 0])  # no plan yet: the hover input
    good = LTIMPC(p, MPCConfig())
    good.solve(x, np.array([0.3, 0.0, 1.2, 0.0]))
    plan = good.plan_u.copy()
    with caplog.at_level(logging.WARNING, logger="controllers.heli.mpc"):
        u = good.solve(x * np.nan, np.zeros(4))
    assert good.failures == 1 and np.allclose(u, plan[1])  # the previous plan, shifted
