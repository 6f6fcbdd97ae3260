"""Stepper-wheel emulation of the e-puck's motors (thesis §4.5.1).

The firmware runs each stepper at a whole number of steps per second, at most
`max_steps_per_s`, and ramps towards a new command at no more than `max_accel`
steps/s². The executed rates drive MuJoCo's integrated-velocity wheel servos, which hold
the integrated step count as a real stepper does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepperConfig:
    steps_per_rev: int
    max_steps_per_s: int
    max_accel: float  # steps/s²


class StepperWheels:
    """All robots' wheel pairs: commanded and executed rates, (n, 2) whole steps/s."""

    def __init__(self, n_robots: int, config: StepperConfig):
        if config.steps_per_rev <= 0 or config.max_steps_per_s <= 0 or config.max_accel <= 0:
            raise ValueError(f"stepper limits must be positive: {config}")
        self.config = config
        self.commanded = np.zeros((n_robots, 2), dtype=np.int64)
        self.executed = np.zeros((n_robots, 2), dtype=np.int64)

    def command(self, steps: np.ndarray) -> None:
        """New commanded rates (n, 2) in steps/s; the firmware clips them to its limit."""
        lim = self.config.max_steps_per_s
        self.commanded = np.clip(np.asarray(steps, dtype=np.int64), -lim, lim)

    def update(self, dt: float) -> np.ndarray:
        """Ramp the executed rates over `dt`; returns the wheel speeds in rad/s (n, 2)."""
        max_change = int(self.config.max_accel * dt)
        delta = np.clip(self.commanded - self.executed, -max_change, max_change)
        self.executed += delta
        return self.executed * (2.0 * np.pi / self.config.steps_per_rev)
