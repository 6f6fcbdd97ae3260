"""Random-walk high level: the stand-in planner of the thesis' tracking check (Fig. 4.12).

Every T_nav each robot gets a reference one step away in a uniformly random heading.
Candidates are redrawn until the Dubins path to the reference stays in the search space,
keeps clear of where the other robots will be over the period, and can be driven within
the period at the speed limits (the collision avoidance of §4.5.2, applied to a walk).
When no step is clear the robot stays and turns on the spot, away from its nearest
neighbour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.epuck.dubins import DubinsPath, shortest_path
from controllers.epuck.navigation import DubinsFollower, min_travel_time

# Positions compared along two robots' paths over one period.
SAMPLES_PER_PERIOD = 16


@dataclass(frozen=True)
class RandomWalkConfig:
    step: float  # m, v̄T of §4.5.3
    clearance: float  # m, least centre distance to any other robot during a period
    time_margin: float  # the path must be drivable in this fraction of T_nav
    tries: int  # headings drawn before the best of them is taken


def positions_over_period(path: DubinsPath) -> np.ndarray:
    """Where a robot on `path` is at SAMPLES_PER_PERIOD even times of the period, (K, 2).

    The follower drives a path at about one speed so that it ends with the period, so
    time and arc length run in proportion.
    """
    s = np.linspace(0.0, path.length, SAMPLES_PER_PERIOD)
    return np.array([path.pose_at(v)[:2] for v in s])


def standing(position: np.ndarray) -> np.ndarray:
    """The (K, 2) track of a robot that stays where it is."""
    return np.repeat(np.asarray(position, float)[None, :2], SAMPLES_PER_PERIOD, axis=0)


class RandomWalkPlanner:
    """Draws the next reference pose of each robot."""

    def __init__(
        self,
        rng: np.random.Generator,
        bounds: tuple[float, float, float, float],
        follower: DubinsFollower,
        period: float,
        config: RandomWalkConfig,
    ):
        self.rng = rng
        self.xmin, self.xmax, self.ymin, self.ymax = bounds
        self.follower = follower
        self.period = period
        self.config = config
        self.stops = 0  # periods a robot was held still for want of a clear step

    def _inside(self, pts: np.ndarray) -> bool:
        x, y = pts[:, 0], pts[:, 1]
        return bool(
            np.all((x >= self.xmin) & (x <= self.xmax) & (y >= self.ymin) & (y <= self.ymax))
        )

    def next_reference(
        self, current: np.ndarray, others: np.ndarray
    ) -> tuple[np.ndarray, DubinsPath]:
        """Reference pose (x, y, θ) and its path for a robot at `current`.

        `others` (k, K, 2) are the other robots' positions over the coming period
        (their new paths, or where they stand until they are replanned).
        """
        cfg, f = self.config, self.follower
        best, best_score, best_gap = None, -np.inf, 0.0
        # Robots already closer than the clearance may not come closer, but may part:
        # otherwise a cluster of them would hold each other still for ever.
        now = np.min(np.hypot(*(others[:, 0] - current[:2]).T)) if len(others) else np.inf
        clearance = min(cfg.clearance, now - 1e-9)
        for _ in range(cfg.tries):
            th = self.rng.uniform(-np.pi, np.pi)
            ref = np.array(
                [current[0] + cfg.step * np.cos(th), current[1] + cfg.step * np.sin(th), th]
            )
            path = shortest_path(current, ref, f.radius)
            track = positions_over_period(path)
            if not self._inside(track):
                continue
            gap = np.min(np.hypot(*(others - track[None]).T)) if len(others) else np.inf
            late = min_travel_time(path, f.v_straight, f.v_arc) - cfg.time_margin * self.period
            if gap >= clearance and late <= 0.0:
                return ref, path
            score = min(gap, clearance) - max(0.0, late)
            if score > best_score:
                best, best_score, best_gap = (ref, path), score, gap
        if best is not None and best_gap >= clearance:
            return best  # clear of everyone, only slower than the period allows
        if best is not None:
            # Every step would come too close to another robot: stay this period and turn
            # on the spot away from the nearest one, so the next step can part from it.
            self.stops += 1
            near = others[np.argmin(np.hypot(*(others[:, 0] - current[:2]).T)), 0]
            away = np.arctan2(current[1] - near[1], current[0] - near[0])
            th = away + self.rng.uniform(-np.pi / 4, np.pi / 4)
            ref = np.array([current[0], current[1], th])
            return ref, shortest_path(current, current, f.radius)
        # No step keeps its path inside X (the robot is outside it): head for the centre.
        centre = np.array([(self.xmin + self.xmax) / 2, (self.ymin + self.ymax) / 2])
        d = centre - current[:2]
        th = float(np.arctan2(d[1], d[0]))
        ref = np.array([*(current[:2] + cfg.step * np.array([np.cos(th), np.sin(th)])), th])
        return ref, shortest_path(current, ref, f.radius)
