"""Random-walk high level: the stand-in planner of the thesis' tracking check (Fig. 4.12).

Every T_nav each robot gets a reference one step away in a uniformly random heading.
Candidates are redrawn until the reference lies in the search space, keeps clear of the
other robots, and its Dubins path can be driven within the period at the speed limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.epuck.dubins import shortest_path
from controllers.epuck.navigation import DubinsFollower, min_travel_time


@dataclass(frozen=True)
class RandomWalkConfig:
    step: float = 0.20  # m, v̄T of §4.5.3
    clearance: float = 0.15  # m, least distance of a reference to other robots' references
    time_margin: float = 0.9  # the path must be drivable in this fraction of T_nav
    tries: int = 64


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

    def _inside(self, p: np.ndarray) -> bool:
        return self.xmin <= p[0] <= self.xmax and self.ymin <= p[1] <= self.ymax

    def next_reference(self, current: np.ndarray, others: np.ndarray) -> np.ndarray:
        """Reference pose (x, y, θ) for a robot at `current`, away from `others` (k, 2)."""
        cfg, f = self.config, self.follower
        best, best_score = None, -np.inf
        for _ in range(cfg.tries):
            th = self.rng.uniform(-np.pi, np.pi)
            ref = np.array(
                [current[0] + cfg.step * np.cos(th), current[1] + cfg.step * np.sin(th), th]
            )
            if not self._inside(ref):
                continue
            gap = np.min(np.hypot(*(others - ref[:2]).T)) if len(others) else np.inf
            t = min_travel_time(shortest_path(current, ref, f.radius), f.v_straight, f.v_arc)
            if gap >= cfg.clearance and t <= cfg.time_margin * self.period:
                return ref
            score = min(gap, cfg.clearance) - max(0.0, t - cfg.time_margin * self.period)
            if score > best_score:
                best, best_score = ref, score
        if best is not None:
            return best
        # Nothing inside X within one step (the robot is outside it): head for the centre.
        centre = np.array([(self.xmin + self.xmax) / 2, (self.ymin + self.ymax) / 2])
        d = centre - current[:2]
        th = float(np.arctan2(d[1], d[0]))
        return np.array([*(current[:2] + cfg.step * np.array([np.cos(th), np.sin(th)])), th])
