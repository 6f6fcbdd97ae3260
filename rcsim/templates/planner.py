"""A robot-bed high level for rcsim (role GroupPlanner, docs/controllers.md).

Use it in a robot-bed scenario: `planner: {python: ./planner.py:Planner, params: {}}`.
Every T_nav `plan` gets the poses the overhead camera measured and the field there, and
returns each robot's next reference pose; the robots' onboard Dubins followers drive there
within the period. Nothing here may import rcsim or mujoco: it is what runs on the lab PC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class Planner:
    """Every robot steps `step` metres straight on, turning back at the search space's edge."""

    @dataclass(frozen=True)
    class Config:
        step: float = 0.2  # m a period (≤ what the robot drives in T_nav)

    def __init__(self, config: Config, context):
        self.config = config
        self.bounds = context.search_bounds  # xmin, xmax, ymin, ymax (m)

    def plan(self, poses: np.ndarray, measurements: np.ndarray | None, share: bool = False):
        """poses (n, 3): x, y (m), θ (rad); measurements (n,) the field at them (None on a
        bed without a field). Returns the reference poses (n, 3)."""
        xmin, xmax, ymin, ymax = self.bounds
        refs = poses.copy()
        for i, (x, y, th) in enumerate(poses):
            end = np.array([x, y]) + self.config.step * np.array([np.cos(th), np.sin(th)])
            if not (xmin < end[0] < xmax and ymin < end[1] < ymax):
                th = np.arctan2(-y, -x)  # towards the centre
                end = np.array([x, y]) + self.config.step * np.array([np.cos(th), np.sin(th)])
            refs[i] = (*end, th)
        return refs
