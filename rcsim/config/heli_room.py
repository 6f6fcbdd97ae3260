"""The flight room as a scenario meets it at load (thesis §6.2, §6.5): the reference as
the flat-output table the lab PC flies, the geofence every reference is seen through,
and the checks that every start, set point, reference sample and formation place stays
inside it, and no two helicopters' rotors meet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controllers.heli.formation import in_force
from controllers.heli.geofence import Geofence
from controllers.heli.model import X_HIGH, X_LOW
from controllers.heli.roster import RosterError, places
from controllers.heli.trajectory import FlatTrajectory, held_setpoints, periodic, ruckig_moves
from rcsim.config.base import ScenarioError
from rcsim.world import flyable_volume, heli_reach, room_interior

if TYPE_CHECKING:  # config/heli.py checks its scenarios here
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


def geofence(s: HeliScenario) -> Geofence:
    """The room's flyable volume (within its walls and under its ceiling, the model
    file's) less the mCX2's reach and the scenario's margin, within the MPC's state box
    (6.39)."""
    lower, upper = flyable_volume()
    room_lo, room_hi = room_interior()
    lower, upper = np.maximum(lower, room_lo), np.minimum(upper, room_hi)
    keep = heli_reach() + s.room.margin
    lo = np.maximum(lower + keep, X_LOW[:3])
    hi = np.minimum(upper - keep, X_HIGH[:3])
    return Geofence(tuple(lo.tolist()), tuple(hi.tolist()))


def check_room(s: HeliScenario, source: str) -> None:
    """Every start, set point and reference sample inside the geofence, or a ScenarioError
    naming the field: a flight that would leave the room is not flown."""
    fence = geofence(s)
    why = (f"outside the flyable volume less the mCX2's {heli_reach():.2f} m reach and a "
           f"{s.room.margin} m margin ({fence.describe()})")  # fmt: skip

    def refuse(where: str, p) -> None:
        x, y, z = (float(v) for v in p[:3])
        raise ScenarioError(f"{source}: {where}: ({x:.3f}, {y:.3f}, {z:.3f}) m is {why}")

    followers = s.formation.followers if s.formation else []
    for where, start, on_pad in [("start", s.start, False)] + [
        (f"formation.followers[{k}].start", f.start, f.join > 0) for k, f in enumerate(followers)
    ]:
        # A helicopter joining later waits on its pad: under the fence's box, not off it.
        p = np.r_[start[:2], fence.lower[2]] if on_pad else np.asarray(start)
        if fence.outside(p)[0] > 0:
            refuse(where, start)
    r = s.reference
    if r.kind in ("setpoints", "moves"):
        for k, point in enumerate(r.points):
            if fence.outside(np.asarray(point[1:]))[0] > 0:
                refuse(f"reference.points[{k}]", point[1:])
    w = reference_trajectory(r, s.duration, 1.0 / s.vicon.rate).w
    bad = np.flatnonzero(fence.outside(w) > 0)
    if len(bad):
        refuse(f"reference ({r.kind}, at t = {bad[0] / s.vicon.rate:.2f} s)", w[bad[0]])
    if not s.formation:
        return
    t = np.arange(len(w)) / s.vicon.rate
    # Each helicopter's place over time: its leader's + offset (6.41), down a chain,
    # through every change the formation makes.
    try:
        where, _ = places(s.formation, w, t)
    except RosterError as e:
        raise ScenarioError(f"{source}: {e}") from None
    for k, f in enumerate(followers):
        mine = where[f.name]
        out = np.flatnonzero(~np.isnan(mine[:, 0]) & (fence.outside(np.nan_to_num(mine)) > 0))
        if len(out):
            j = int(in_force(f.offsets, t[out[0]]))
            refuse(f"formation.followers[{k}].offsets[{j}] (its place at t = "
                   f"{t[out[0]]:.2f} s)", where[f.name][out[0]])  # fmt: skip
    check_separation(s, source, where, t)


def check_separation(s: HeliScenario, source: str, places: dict, t: np.ndarray) -> None:
    """No two helicopters' starts, nor their places at any time, closer than two mCX2
    reaches (rotor tip to rotor tip), or a ScenarioError naming the field: a formation
    whose offsets put two rotors into each other is not flown."""
    if not s.formation:
        return
    gap = 2.0 * heli_reach()
    followers = s.formation.followers
    starts = {"h1": ("start", np.asarray(s.start[:3], dtype=float))}
    for k, f in enumerate(followers):
        starts[f.name] = (f"formation.followers[{k}].start", np.asarray(f.start[:3], float))
    names = list(starts)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            d = float(np.linalg.norm(starts[a][1] - starts[b][1]))
            if d < gap:
                raise ScenarioError(
                    f"{source}: {starts[b][0]}: {b} starts {d:.3f} m from {a}, closer than "
                    f"two mCX2 reaches ({gap:.2f} m): their rotors would touch"
                )
    field = {f.name: f"formation.followers[{k}].offsets" for k, f in enumerate(followers)}
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            d = np.linalg.norm(places[a] - places[b], axis=1)
            if np.all(np.isnan(d)):  # never both in the formation
                continue
            j = int(np.nanargmin(d))
            if d[j] < gap:
                raise ScenarioError(
                    f"{source}: {field[b]}: {b}'s place comes {d[j]:.3f} m from {a}'s at "
                    f"t = {t[j]:.2f} s, closer than two mCX2 reaches ({gap:.2f} m): their "
                    "rotors would touch"
                )
