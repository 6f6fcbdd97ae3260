"""A robot-bed pose estimator for rcsim (role PoseEstimator, docs/controllers.md).

Use it in a robot-bed scenario: `estimator: {python: ./estimator.py:Estimator}`. `predict`
runs at the wheel-control rate with each robot's commanded unicycle speeds; `update` gets
one camera frame's blob detections (each with .x, .y (m), .theta (rad) on the platform).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class Estimator:
    """Dead reckoning between frames; each robot takes the nearest detection within `gate`."""

    @dataclass(frozen=True)
    class Config:
        gate: float = 0.05  # m

    def __init__(self, config: Config, context):
        self.config = config
        self._poses = np.array(context.starts, dtype=float)  # (n, 3) the operator's guess

    @property
    def poses(self) -> np.ndarray:
        return self._poses

    def predict(self, u1: np.ndarray, u2: np.ndarray, dt: float) -> None:
        th = self._poses[:, 2]
        self._poses[:, 0] += u1 * np.cos(th) * dt
        self._poses[:, 1] += u1 * np.sin(th) * dt
        self._poses[:, 2] = np.angle(np.exp(1j * (th + u2 * dt)))

    def update(self, detections: list) -> dict[int, int]:
        used: dict[int, int] = {}
        for j, d in enumerate(detections):
            gaps = np.hypot(self._poses[:, 0] - d.x, self._poses[:, 1] - d.y)
            i = int(np.argmin(gaps))
            if gaps[i] < self.config.gate and i not in used:
                self._poses[i] = (d.x, d.y, d.theta)
                used[i] = j
        return used
