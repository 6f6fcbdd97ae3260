"""Stepper-wheel emulation of the e-puck's motors (thesis §4.5.1).

The firmware runs each stepper at a whole number of steps per second, at most
`max_steps_per_s`, and ramps towards a new command at no more than `max_accel`
steps/s². The executed rates drive MuJoCo's integrated-velocity wheel servos, which hold
the integrated step count as a real stepper does, until its load asks more than its
pull-out torque: then it falls out of step (`out_of_step`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepperConfig:
    steps_per_rev: int
    max_steps_per_s: int
    max_accel: float  # steps/s²
    pullout_torque: float = 0.0  # N·m at the wheel; 0: never out of step


STEPS_PER_CYCLE = 4  # the coils' four-state sequence: the rotor's stable positions repeat


def out_of_step(torque: np.ndarray, pullout: float) -> np.ndarray:
    """Electrical cycles each wheel slips (signed, whole) when the torque its servo asks
    exceeds the pull-out torque: the rotor jumps to the next stable position behind (or
    ahead of) the coils, 4 steps from where it was held."""
    return np.where(np.abs(torque) > pullout, np.sign(torque), 0.0).astype(np.int64)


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
