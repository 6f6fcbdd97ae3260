"""What a heli scenario asks to fly with, and on (thesis §6.5): its controller section
as the shipped flight controller's params (controllers/heli/flight.py MPCFlight), or the
user's class; its plant section as the airframe each helicopter flies. (The reference
table and the geofence are the scenario's load-time part: rcsim/config/heli_room.py.)
"""

from __future__ import annotations

import numpy as np

from rcsim.config.base import UserClass
from rcsim.config.heli import HeliScenario, attitude_posterior
from rcsim.world import heli_plant_values


def flight_spec(s: HeliScenario, follower=None) -> UserClass:
    """The flight controller to build: a user's class, or the shipped MPCs with the
    controller section as params (a follower, its FollowerSection: its MPC at the
    formation's horizon, switched as the follower says)."""
    c = s.controller
    if c.user is not None and follower is None:
        return c.user
    switches = c.switches if follower is None else follower.switches
    params = {
        "kind": follower.kind if follower is not None else c.kind,
        "horizon": s.formation.horizon if follower is not None else c.horizon,
        "solver": c.qp_solver,
        "switches": [list(sw) for sw in switches],
        "blend": c.blend,
        "predict_delay": c.predict_delay,
        "max_tilt": c.max_tilt,
        "lti_weights": c.lti_weights.model_dump(mode="json"),
        "ltv_weights": c.ltv_weights.model_dump(mode="json"),
        **s.estimator.model_dump(mode="json"),
    }
    return UserClass(python="controllers.heli.flight:MPCFlight", params=params)


SPREAD_OF = {  # the randomise field that spreads each plant value
    "mass": "mass", "inertia": "inertia", "gain_bx": "gains", "gain_by": "gains",
    "gain_bz": "gains", "gain_bpsi": "gains", "drag_kx": "drag", "drag_ky": "drag",
    "yaw_damping": "drag", "motor_lag": "motor_lag", "flybar_frequency": "flybar",
}  # fmt: skip


def attitude_draws(s: HeliScenario, n: int) -> list[dict[str, float]]:
    """Each of n helicopters' draw from the scenario's attitude posterior (plant.posterior),
    each from its own stream: {} each without one."""
    if s.plant.posterior is None:
        return [{} for _ in range(n)]
    post = attitude_posterior(s.plant.posterior)
    return [post.draw(np.random.default_rng([s.seed, 41, i])) for i in range(n)]


AIR = ("force_std", "vertical_ratio", "correlation_time")  # a posterior's disturbance values


def attitude_overrides(values: dict[str, float], gain_bx: float) -> dict:
    """A particle of the attitude posterior as scenario values: the flybar and cyclic phase
    on the plant, the backward cyclic as its ratio to the airframe's forward gain `gain_bx`,
    the room's air on the disturbance section."""
    plant = {k: values[k] for k in ("flybar_frequency", "cyclic_phase") if k in values}
    if "backward_ratio" in values:
        plant["gain_bx_backward"] = values["backward_ratio"] * gain_bx
    return {"plant": plant, "disturbance": {k: values[k] for k in AIR if k in values}}


def plant_values(s: HeliScenario, rng: np.random.Generator, draw: dict | None = None) -> dict:
    """The plant one helicopter flies: the model file's values, the scenario's on top,
    each spread by `plant.randomise` with draws from `rng`.

    The rotors' thrust (N a unit of u_z) and the tail's yaw torque (N m a unit of u_ψ) are
    the airframe's, not its mass' or inertia's: a heavier helicopter, or one of more yaw
    inertia, gets less acceleration from the same stick (g_bz scaled by m0/m, g_bψ by
    Izz0/Izz) unless the scenario sets those gains itself.
    """
    nominal = heli_plant_values()
    values = {**nominal, **s.plant.values()}
    spread = s.plant.randomise
    for name in sorted(SPREAD_OF):  # a fixed order: the draws are the seed's
        sigma = getattr(spread, SPREAD_OF[name])
        if sigma:
            v = np.asarray(values[name], dtype=float)
            factor = np.exp(sigma * rng.standard_normal(v.shape))
            values[name] = (v * factor).tolist() if v.ndim else float(v * factor)
    set_here = s.plant.values()
    # The posterior's attitude beneath what the scenario sets itself: the backward cyclic
    # as its ratio to this airframe's forward gain
    draw = draw or {}
    for name in ("flybar_frequency", "cyclic_phase"):
        if name in draw and name not in set_here:
            values[name] = draw[name]
    if "backward_ratio" in draw and "gain_bx_backward" not in set_here:
        values["gain_bx_backward"] = draw["backward_ratio"] * values["gain_bx"]
    if "gain_bz" not in set_here:
        values["gain_bz"] *= nominal["mass"] / values["mass"]
    if "gain_bpsi" not in set_here:
        values["gain_bpsi"] *= nominal["inertia"][2] / values["inertia"][2]
    return values
