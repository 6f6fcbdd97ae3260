"""What a heli scenario asks the lab PC to fly, and with which MPCs (thesis §6.5).

The scenario's reference section becomes a flat-output trajectory table at the
controller's period; its controller section the factories of the LTI and LTV MPCs the
flight controller builds ahead (one LTI per heading on its grid).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from controllers.heli.ltv import LTVMPC, CondensedLTVMPC, SparseLTIMPC
from controllers.heli.model import HeliParams
from controllers.heli.mpc import LTIMPC, MPCConfig
from controllers.heli.trajectory import FlatTrajectory, held_setpoints, periodic, ruckig_moves
from rcsim.config.heli import HeliControllerSection, ReferenceSection, WeightsSection


def reference_trajectory(r: ReferenceSection, duration: float, period: float) -> FlatTrajectory:
    """The scenario's reference as flat outputs sampled at the controller's period."""
    if r.kind == "setpoints":
        return held_setpoints(r.points, duration, period)
    if r.kind == "moves":
        lim = r.limits
        return ruckig_moves(r.points, duration, period, lim.velocity, lim.acceleration, lim.jerk)
    return periodic(
        r.kind,
        r.centre,
        r.radius,
        r.lap_time,
        r.laps,
        r.ramp,
        period,
        yaw=r.yaw,
        yaw_turns_per_lap=r.yaw_turns_per_lap,
        start_time=r.start_time,
        duration=duration,
    )


def _config(w: WeightsSection, horizon: int, period: float, solver: str) -> MPCConfig:
    return replace(
        MPCConfig(),
        horizon=horizon,
        period=period,
        solver=solver,
        Q=w.Q,
        R=w.R,
        slack_quadratic=w.slack_quadratic,
        slack_linear=w.slack_linear,
    )


def mpc_factories(
    c: HeliControllerSection, params: HeliParams, period: float
) -> tuple[Callable, Callable]:
    """(make_lti(yaw), make_ltv(horizon)) for the scenario's controller section: the form
    and solver `c.qp_solver` picks, the weights the scenario gives."""
    solver = c.qp_solver

    def make_lti(yaw: float):
        cls = SparseLTIMPC if solver == "hpipm" else LTIMPC
        return cls(params, _config(c.lti_weights, c.horizon, period, solver), yaw=yaw)

    def make_ltv(horizon: int = c.horizon):
        cls = CondensedLTVMPC if solver == "qpoases" else LTVMPC
        return cls(params, _config(c.ltv_weights, horizon, period, solver))

    return make_lti, make_ltv
