"""Dubins paths: shortest curvature-bounded paths between planar poses (Dubins 1957).

All six words (LSL, RSR, LSR, RSL, RLR, LRL) are solved in closed form in the frame
normalised by the turning radius (Shkel & Lumelsky 2001) and the shortest valid one is
returned. The robots' onboard trajectory planner (thesis §4.5.1) follows such paths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TURN = {"L": 1.0, "S": 0.0, "R": -1.0}


def _mod2pi(a: float) -> float:
    """a mod 2π, with values a rounding error below 2π taken as 0 (no full loops)."""
    r = float(a % TWO_PI)
    return 0.0 if r > TWO_PI - 1e-9 else r


@dataclass(frozen=True)
class DubinsPath:
    """A Dubins path: start pose, turning radius, word and its three segment lengths (m)."""

    start: tuple[float, float, float]
    radius: float
    word: str
    segments: tuple[float, float, float]

    def __post_init__(self) -> None:
        # Cached: the onboard controller asks for these at every control tick.
        t, p, _ = self.segments
        object.__setattr__(self, "_ends", (t, t + p, float(sum(self.segments))))
        object.__setattr__(self, "_kappas", tuple(_TURN[c] / self.radius for c in self.word))

    @property
    def length(self) -> float:
        return self._ends[2]

    def curvatures(self) -> tuple[float, float, float]:
        """Signed curvature of each segment: +1/r left, -1/r right, 0 straight."""
        return self._kappas

    def segment_at(self, s: float) -> int:
        """Index of the segment that arc length s lies in (ends belong to the next one)."""
        e0, e1, _ = self._ends
        return 0 if s < e0 else (1 if s < e1 else 2)

    def pose_at(self, s: float) -> tuple[float, float, float]:
        """Pose (x, y, θ) after arc length s (clipped to [0, length])."""
        pose = self.start
        remaining = min(max(s, 0.0), self.length)
        for kappa, seg in zip(self._kappas, self.segments, strict=True):
            ds = min(seg, remaining)
            pose = advance(pose, kappa, ds)
            remaining -= ds
            if remaining <= 0.0:
                break
        return pose

    def sample(self, step: float) -> np.ndarray:
        """Poses every `step` metres along the path, end included, as (n, 3)."""
        n = max(math.ceil(self.length / step), 1)
        return np.array([self.pose_at(s) for s in np.linspace(0.0, self.length, n + 1)])


def advance(
    pose: tuple[float, float, float], kappa: float, ds: float
) -> tuple[float, float, float]:
    """Exact motion along a segment of constant curvature `kappa` for arc length `ds`."""
    x, y, th = pose
    if kappa == 0.0:
        return x + ds * math.cos(th), y + ds * math.sin(th), th
    th1 = th + kappa * ds
    return (
        x + (math.sin(th1) - math.sin(th)) / kappa,
        y - (math.cos(th1) - math.cos(th)) / kappa,
        th1,
    )


def _word_params(word: str, d: float, a: float, b: float) -> tuple[float, float, float] | None:
    """Normalised segment lengths (t, p, q) of one word, or None if it does not exist."""
    sa, sb, ca, cb = np.sin(a), np.sin(b), np.cos(a), np.cos(b)
    cab = np.cos(a - b)
    if word == "LSL":
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
        if p2 < 0.0:
            return None
        tmp = np.arctan2(cb - ca, d + sa - sb)
        return _mod2pi(tmp - a), float(np.sqrt(p2)), _mod2pi(b - tmp)
    if word == "RSR":
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
        if p2 < 0.0:
            return None
        tmp = np.arctan2(ca - cb, d - sa + sb)
        return _mod2pi(a - tmp), float(np.sqrt(p2)), _mod2pi(tmp - b)
    if word == "LSR":
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
        if p2 < 0.0:
            return None
        p = float(np.sqrt(p2))
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        return _mod2pi(tmp - a), p, _mod2pi(tmp - b)
    if word == "RSL":
        p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
        if p2 < 0.0:
            return None
        p = float(np.sqrt(p2))
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        return _mod2pi(a - tmp), p, _mod2pi(b - tmp)
    if word == "RLR":
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        if abs(c) > 1.0:
            return None
        p = _mod2pi(TWO_PI - np.arccos(c))
        t = _mod2pi(a - np.arctan2(ca - cb, d - sa + sb) + p / 2.0)
        return t, p, _mod2pi(a - b - t + p)
    if word == "LRL":
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
        if abs(c) > 1.0:
            return None
        p = _mod2pi(TWO_PI - np.arccos(c))
        t = _mod2pi(-a + np.arctan2(-ca + cb, d + sa - sb) + p / 2.0)
        return t, p, _mod2pi(b - a - t + p)
    raise ValueError(f"unknown Dubins word {word!r}")


def all_paths(q0: np.ndarray, q1: np.ndarray, radius: float) -> list[DubinsPath]:
    """Every word that connects q0 to q1 with turning radius `radius`."""
    if radius <= 0.0:
        raise ValueError(f"turning radius must be positive, got {radius}")
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    phi = np.arctan2(dy, dx)
    d = np.hypot(dx, dy) / radius
    a, b = _mod2pi(q0[2] - phi), _mod2pi(q1[2] - phi)
    start = (float(q0[0]), float(q0[1]), float(q0[2]))
    paths = []
    for word in WORDS:
        params = _word_params(word, d, a, b)
        if params is not None:
            seg = tuple(float(v * radius) for v in params)
            paths.append(DubinsPath(start, radius, word, seg))  # type: ignore[arg-type]
    return paths


def shortest_path(q0: np.ndarray, q1: np.ndarray, radius: float) -> DubinsPath:
    """The shortest Dubins path from pose q0 to pose q1 (x, y, θ)."""
    paths = all_paths(np.asarray(q0, float), np.asarray(q1, float), radius)
    return min(paths, key=lambda p: p.length)
