"""What a heli scenario asks the lab PC to fly, and with which MPCs (thesis §6.5).

The scenario's reference section becomes a flat-output trajectory table at the
controller's period; its controller section the shipped flight controller's params
(controllers/heli/flight.py MPCFlight), or the user's class.
"""

from __future__ import annotations

from controllers.heli.trajectory import FlatTrajectory, held_setpoints, periodic, ruckig_moves
from rcsim.config.base import UserClass
from rcsim.config.heli import HeliScenario, ReferenceSection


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


def flight_spec(s: HeliScenario, follower: bool = False) -> UserClass:
    """The flight controller to build: a user's class, or the shipped MPCs with the
    controller section as params (a follower: the LTV MPC at the formation's horizon)."""
    c = s.controller
    if c.user is not None and not follower:
        return c.user
    params = {
        "kind": "ltv" if follower else c.kind,
        "horizon": s.formation.horizon if follower else c.horizon,
        "solver": c.qp_solver,
        "switches": [] if follower else [list(sw) for sw in c.switches],
        "blend": c.blend,
        "predict_delay": c.predict_delay,
        "lti_weights": c.lti_weights.model_dump(mode="json"),
        "ltv_weights": c.ltv_weights.model_dump(mode="json"),
        **s.estimator.model_dump(mode="json"),
    }
    return UserClass(python="controllers.heli.flight:MPCFlight", params=params)
