"""A PTZ patrol strategy for AuRoPaS in rcsim (role PatrolStrategy, docs/controllers.md).

Use it in an AuRoPaS scenario: `strategy: {python: ./patrol.py:Patrol}`. Every encoder
period `references` returns the pan-tilt window (N, 2) (rad) the camera's MPC tracks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class Patrol:
    """Sweeps the pan range at a fixed tilt, back and forth."""

    @dataclass(frozen=True)
    class Config:
        dwell: float = 3.0  # s at each end

    def __init__(self, config: Config, context):
        self.config, self.ctx = config, context
        self.t = 0.0

    def references(self, plan_z: np.ndarray | None) -> np.ndarray:
        ctx = self.ctx
        self.t += ctx.period
        end = int(self.t // self.config.dwell) % 2
        lo, hi = ctx.pan_range
        pan = lo + 0.1 * (hi - lo) if end == 0 else hi - 0.1 * (hi - lo)
        tilt = 0.5 * sum(ctx.tilt_range)
        return np.tile([pan, tilt], (ctx.horizon, 1))
