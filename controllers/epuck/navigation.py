"""Onboard trajectory planner and wheel-speed controller of the e-puck (thesis §4.5.1).

On each new reference the robot plans a Dubins path from the pose the PC sends with it
to the reference pose, then drives it open loop from odometry: the distance travelled,
integrated from the stepper counts (4.43, 4.44), selects the segment and its curvature,
and a small correction on the odometric pose error keeps quantisation from piling up.
The speed is chosen so the path ends when the next reference is due.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.common.angles import wrap
from controllers.epuck.dubins import DubinsPath, shortest_path
from controllers.epuck.wheels import DiffDriveGeometry, turning_radius


@dataclass(frozen=True)
class NavigationConfig:
    """Limits of §4.5.3 and the odometric correction gains."""

    u1_min: float  # m/s, minimal translational speed (§4.5.3: 0.026)
    u2_max: float  # rad/s, maximal turn rate (§4.5.3: 1.7)
    k_heading: float  # 1/s, odometric heading correction
    k_lateral: float  # 1/(m s), odometric cross-track correction
    # Dubins radius: "wheel_limit", the fastest arc at u2_max the wheels allow (arcs at
    # ~8 cm/s, ρ ≈ 4.9 cm), or "u1_min", ρ = u1_min/u2_max (arcs at u1_min, ρ ≈ 1.5 cm):
    # the one §4.5.3's figures imply (a least T_s of 3.56 s for v̄T = 20 cm).
    turn_radius: str = "wheel_limit"


def path_speed(
    path: DubinsPath, s: float, time_left: float, v_straight: float, v_arc: float, v_min: float
) -> float:
    """Speed that finishes the rest of `path` from arc length `s` within `time_left`.

    Arcs allow at most `v_arc`, straights `v_straight` (> v_arc). The smallest common speed
    u with Σ len_i / min(u, cap_i) = time_left is chosen, at least `v_min`; if even the caps
    are too slow the robot drives at the cap of the segment it is on.
    """
    arc = straight = 0.0
    edge = 0.0
    for c, seg in zip(path.word, path.segments, strict=True):
        rest = max(0.0, edge + seg - max(edge, s))
        edge += seg
        if c == "S":
            straight += rest
        else:
            arc += rest
    on_arc = path.word[path.segment_at(s)] != "S"
    cap = v_arc if on_arc else v_straight
    if time_left <= 0.0:
        return cap
    u = (arc + straight) / time_left
    if u > v_arc:  # arcs saturate: they take arc / v_arc, the straights get the rest
        budget = time_left - arc / v_arc
        u = straight / budget if budget > 0.0 else np.inf
    return float(min(max(u, v_min), cap))


class DubinsFollower:
    """Per-robot onboard controller: reference pose in, stepper speeds out."""

    def __init__(self, geometry: DiffDriveGeometry, config: NavigationConfig):
        self.geometry = geometry
        self.config = config
        if config.turn_radius == "u1_min":
            self.radius = config.u1_min / config.u2_max
        elif config.turn_radius == "wheel_limit":
            self.radius = turning_radius(geometry, config.u2_max)
        else:
            raise ValueError(f"turn_radius must be wheel_limit or u1_min, not {config.turn_radius}")
        self.v_arc = self.radius * config.u2_max
        self.v_straight = geometry.max_wheel_speed
        self.path: DubinsPath | None = None
        self.turn_to: float | None = None  # heading of a turn on the spot
        self.odometry = (0.0, 0.0, 0.0)
        self.progress = 0.0
        self.time_left = 0.0

    def set_reference(
        self, current: np.ndarray, reference: np.ndarray, period: float
    ) -> DubinsPath:
        """Plan from `current` (the PC's estimate, sent with the reference) to `reference`.

        A reference at the current position (within 1 mm) is a turn on the spot to its
        heading: the e-puck can turn in place (§4.5.1), a Dubins path cannot.
        """
        self.odometry = (float(current[0]), float(current[1]), float(current[2]))
        self.progress = 0.0
        self.time_left = period
        if np.hypot(reference[0] - current[0], reference[1] - current[1]) < 1e-3:
            self.turn_to = float(reference[2])
            self.path = shortest_path(current, current, self.radius)  # length 0
        else:
            self.turn_to = None
            self.path = shortest_path(current, reference, self.radius)
        return self.path

    def step(self, executed: tuple[int, int], dt: float) -> tuple[int, int]:
        """Integrate the steps executed over the last `dt`, then command the next speeds."""
        u1, u2 = self.geometry.to_unicycle(executed[0], executed[1])
        x, y, th = self.odometry
        self.odometry = (x + u1 * math.cos(th) * dt, y + u1 * math.sin(th) * dt, th + u2 * dt)
        self.progress += u1 * dt
        self.time_left -= dt
        if self.turn_to is not None:
            err = wrap(self.turn_to - self.odometry[2])
            if abs(err) < 0.01:
                return 0, 0
            u2_max = self.config.u2_max
            return self.geometry.to_steps(0.0, min(max(4.0 * err, -u2_max), u2_max))
        path = self.path
        if path is None or self.progress >= path.length - 1e-4:
            return 0, 0
        cfg = self.config
        speed = path_speed(
            path, self.progress, self.time_left, self.v_straight, self.v_arc, cfg.u1_min
        )
        kappa = path.curvatures()[path.segment_at(self.progress)]
        tx, ty, tth = path.pose_at(self.progress)
        x, y, th = self.odometry
        lateral = -math.sin(tth) * (tx - x) + math.cos(tth) * (ty - y)
        heading = wrap(tth - th)
        turn = speed * kappa + cfg.k_heading * heading + cfg.k_lateral * speed * lateral
        limit = 1.2 * cfg.u2_max
        return self.geometry.to_steps(speed, min(max(turn, -limit), limit))


def min_travel_time(path: DubinsPath, v_straight: float, v_arc: float) -> float:
    """Fastest time to drive `path` with arcs at `v_arc` and straights at `v_straight`."""
    return sum(
        seg / (v_straight if c == "S" else v_arc)
        for c, seg in zip(path.word, path.segments, strict=True)
    )
