"""Differential-drive relations of the e-puck (4.44) and its stepper quantisation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiffDriveGeometry:
    """Wheel radius and axle length (m) and the stepper's resolution and speed limit.

    The numbers come from the robot's model file; controllers take them as parameters.
    """

    wheel_radius: float
    axle_length: float
    steps_per_rev: int = 1000
    max_steps_per_s: int = 1000

    @property
    def metres_per_step(self) -> float:
        return self._metres_per_step

    def __post_init__(self) -> None:
        if min(self.wheel_radius, self.axle_length, self.steps_per_rev, self.max_steps_per_s) <= 0:
            raise ValueError(f"wheel geometry must be positive: {self}")
        object.__setattr__(
            self, "_metres_per_step", 2.0 * np.pi * self.wheel_radius / self.steps_per_rev
        )

    @property
    def max_wheel_speed(self) -> float:
        """Fastest wheel rim speed, m/s (1000 steps/s ≈ 0.129 m/s on the e-puck)."""
        return self.max_steps_per_s * self.metres_per_step

    def to_unicycle(self, left_steps, right_steps):
        """Wheel speeds in steps/s (scalars or arrays) to (u1, u2), thesis (4.44)."""
        v_l = left_steps * self.metres_per_step
        v_r = right_steps * self.metres_per_step
        return 0.5 * (v_r + v_l), (v_r - v_l) / self.axle_length

    def to_steps(self, u1: float, u2: float) -> tuple[int, int]:
        """(u1, u2) to whole steps/s per wheel, inverse of (4.44).

        If a wheel would exceed the stepper's limit both are scaled down together, so the
        path's curvature u2/u1 is kept and only the speed is lost.
        """
        v_r = u1 + 0.5 * u2 * self.axle_length
        v_l = u1 - 0.5 * u2 * self.axle_length
        s_l, s_r = v_l / self.metres_per_step, v_r / self.metres_per_step
        peak = max(abs(s_l), abs(s_r))
        if peak > self.max_steps_per_s:
            s_l, s_r = s_l * self.max_steps_per_s / peak, s_r * self.max_steps_per_s / peak
        return round(s_l), round(s_r)


def turning_radius(geometry: DiffDriveGeometry, u2_max: float) -> float:
    """Tightest radius at which the robot can turn at its full turn rate `u2_max`.

    On an arc at turn rate u2 the outer wheel runs at u1 + u2 d/2 (4.44), so the fastest
    arc at u2_max has u1 = v_wheel,max − u2_max d/2 and radius u1 / u2_max. Dubins paths
    with this radius can be followed at this speed without saturating a wheel.
    """
    if u2_max <= 0.0:
        raise ValueError(f"u2_max must be positive, got {u2_max}")
    u1 = geometry.max_wheel_speed - 0.5 * u2_max * geometry.axle_length
    if u1 <= 0.0:
        raise ValueError(
            f"u2_max = {u2_max} rad/s saturates the wheels before the robot moves: "
            f"it must stay below {2 * geometry.max_wheel_speed / geometry.axle_length:.2f} rad/s"
        )
    return u1 / u2_max
