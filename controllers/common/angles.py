"""Angles: wrapping and the heading of a quaternion."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped to [-π, π)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def wrap(a: float) -> float:
    """One angle wrapped to [-π, π), in plain floats (hot loops)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def yaw_of_quat(w: float, x: float, y: float, z: float) -> float:
    """The heading (rotation about world z, ZYX Euler) of a unit quaternion (w, x, y, z)."""
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def roll_pitch_yaw(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """ZYX Euler angles (roll, pitch, yaw) of a unit quaternion (w, x, y, z)."""
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch, yaw_of_quat(w, x, y, z)


def yaw_quat(theta: float) -> np.ndarray:
    """The quaternion (w, x, y, z) of a rotation by `theta` about z."""
    return np.array([math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)])
