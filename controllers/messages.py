"""Typed measurements and commands that cross the simulator/controller boundary."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (m) and heading (rad, from +x, counter-clockwise)."""

    x: float
    y: float
    theta: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta])

    @classmethod
    def from_array(cls, a: np.ndarray) -> Pose2D:
        return cls(float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class BlobDetection:
    """One robot marker found in a global-eye image, in platform coordinates."""

    x: float
    y: float
    theta: float
    u: float  # pixel column of the marker centre
    v: float  # pixel row of the marker centre
    area_px: int


@dataclass(frozen=True)
class WheelCommand:
    """Stepper speeds sent to an e-puck, in whole steps per second."""

    left: int
    right: int
