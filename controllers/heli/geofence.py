"""The flight room as a safety envelope on the lab PC's references.

The flyable volume (thesis §6.2: 2 × 2 × 2.5 m), less the helicopter's size and a margin,
and never beyond the MPC's own state box (6.39), is a box no reference may leave: a
scenario's references are checked against it before a flight, and at run time
`FencedReference` clips whatever a controller is asked to fly to it (a follower's
reference is its leader's plan plus an offset, which no load-time check can bound) and
remembers each clip, so the MPC's soft state box is only the backstop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Geofence:
    """An axis-aligned box (m) a reference position (x, y, z) must stay in."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not np.all(np.less(self.lower, self.upper)):
            raise ValueError(f"a geofence needs lower < upper, got {self.lower}, {self.upper}")

    def outside(self, points: np.ndarray) -> np.ndarray:
        """(n,) how far (m) each point (n, ≥3) lies outside the box; 0 inside."""
        p = np.atleast_2d(points)[:, :3]
        below = np.maximum(np.asarray(self.lower) - p, 0.0)
        above = np.maximum(p - np.asarray(self.upper), 0.0)
        return np.linalg.norm(below + above, axis=1)

    def clip(self, points: np.ndarray) -> np.ndarray:
        out = np.array(points, dtype=float)
        out[..., :3] = np.clip(out[..., :3], self.lower, self.upper)
        return out

    def describe(self) -> str:
        (x0, y0, z0), (x1, y1, z1) = self.lower, self.upper
        return f"x ∈ [{x0:.3f}, {x1:.3f}], y ∈ [{y0:.3f}, {y1:.3f}], z ∈ [{z0:.3f}, {z1:.3f}] m"


@dataclass
class Clip:
    """One spell of clipped references: when it began and ended, the most it cut (m)."""

    start: float
    end: float
    most: float


@dataclass
class FencedReference:
    """A reference (a flat trajectory, a formation's FollowReference) seen through the
    geofence: the same `setpoint` / `window`, its positions clipped to the box; a clipped
    row of a window holds still there (zero velocity, the hover input)."""

    reference: object
    fence: Geofence
    clips: int = 0  # calls that clipped something
    spells: list[Clip] = field(default_factory=list)
    _clipping: bool = False

    def __getattr__(self, name: str):
        if name == "reference":  # not yet set (a copy being built): no recursion
            raise AttributeError(name)
        return getattr(self.reference, name)  # the rest of the reference's interface

    def _note(self, t: float, excess: float) -> None:
        if excess > 0.0:
            self.clips += 1
            if self._clipping:
                self.spells[-1].end = t
                self.spells[-1].most = max(self.spells[-1].most, excess)
            else:
                self.spells.append(Clip(t, t, excess))
        self._clipping = excess > 0.0

    @property
    def clipping(self) -> bool:
        """The last call's reference was clipped."""
        return self._clipping

    def place(self, t: float) -> np.ndarray:
        """The setpoint clipped to the box, not counted as a clip: for looking (a metric,
        a leg's start), where `setpoint` is what a controller is asked to fly."""
        return self.fence.clip(self.reference.setpoint(t))

    def setpoint(self, t: float) -> np.ndarray:
        w = self.reference.setpoint(t)
        self._note(t, float(self.fence.outside(w)[0]))
        return self.fence.clip(w)

    def window(self, p, t: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        ref, u = self.reference.window(p, t, horizon)
        excess = self.fence.outside(ref)
        self._note(t, float(excess.max()))
        if excess.any():
            ref, u = self.fence.clip(ref), np.array(u, dtype=float)
            out = excess > 0.0
            ref[out, 4:8] = 0.0
            rows = np.flatnonzero(out[1:] if len(u) < len(ref) else out)
            u[rows] = (0.0, 0.0, p.hover_uz, 0.0)
        return ref, u
