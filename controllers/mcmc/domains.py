"""Search spaces X: disc, rectangle, polygon (thesis §3.2.1, §4.5, Ch. 5).

Each answers "is inside" for arrays of points, optionally eroded by a margin: the
shrunk set Xn of the noisy chain is X eroded by 2 r_D (X = Xn ⊕ B_2rD, Assumption 3.6),
so `contains(p, margin=2 * r_D)` tests membership of Xn without building it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Disc:
    """Disc of radius R centred at the origin (the AUV case study, §3.4.1)."""

    radius: float

    def __post_init__(self) -> None:
        if self.radius <= 0:
            raise ValueError(f"disc radius must be positive, got {self.radius}")

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return -self.radius, self.radius, -self.radius, self.radius

    @property
    def area(self) -> float:
        return float(np.pi * self.radius**2)

    def contains(self, p: np.ndarray, margin: float = 0.0) -> np.ndarray:
        r = self.radius - margin
        return np.einsum("...i,...i->...", p, p) <= r * r

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        r = self.radius * np.sqrt(rng.random(n))
        phi = rng.uniform(-np.pi, np.pi, n)
        return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


@dataclass(frozen=True)
class Rectangle:
    """Axis-aligned rectangle (the robot platform's search space, §4.5.1). With `border`
    the sampler turns a vehicle away from an edge it heads for before it reaches it, as
    the disc's border function (3.42)–(3.44) does (kernel.border): without it a chain
    runs into the edge and turns there, and density piles up in the corners."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float
    border: bool = False

    def __post_init__(self) -> None:
        if not (self.xmax > self.xmin and self.ymax > self.ymin):
            raise ValueError(f"empty rectangle {self}")

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return self.xmin, self.xmax, self.ymin, self.ymax

    @property
    def area(self) -> float:
        return (self.xmax - self.xmin) * (self.ymax - self.ymin)

    def contains(self, p: np.ndarray, margin: float = 0.0) -> np.ndarray:
        x, y = p[..., 0], p[..., 1]
        return (
            (x >= self.xmin + margin)
            & (x <= self.xmax - margin)
            & (y >= self.ymin + margin)
            & (y <= self.ymax - margin)
        )

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.stack(
            [rng.uniform(self.xmin, self.xmax, n), rng.uniform(self.ymin, self.ymax, n)], axis=-1
        )


@dataclass(frozen=True)
class Polygon:
    """Simple polygon given by its vertices (n, 2), either orientation (the PTZ spaces)."""

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise ValueError("a polygon needs at least three (x, y) vertices")
        if abs(self._signed_area(v)) <= 0.0:
            raise ValueError("degenerate polygon: zero area")

    @staticmethod
    def _signed_area(v: np.ndarray) -> float:
        x, y = v[:, 0], v[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    @property
    def _v(self) -> np.ndarray:
        return np.asarray(self.vertices, dtype=float)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        v = self._v
        return v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()

    @property
    def area(self) -> float:
        return abs(self._signed_area(self._v))

    def contains(self, p: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Even-odd rule, then at least `margin` from every edge (erosion by a disc)."""
        p = np.asarray(p, dtype=float)
        a = self._v
        b = np.roll(a, -1, axis=0)
        px, py = p[..., 0, None], p[..., 1, None]
        crosses = ((a[:, 1] > py) != (b[:, 1] > py)) & (
            px < (b[:, 0] - a[:, 0]) * (py - a[:, 1]) / (b[:, 1] - a[:, 1] + 1e-300) + a[:, 0]
        )
        inside = np.sum(crosses, axis=-1) % 2 == 1
        if margin <= 0.0:
            return inside
        e = b - a
        t = ((px - a[:, 0]) * e[:, 0] + (py - a[:, 1]) * e[:, 1]) / np.sum(e * e, axis=1)
        t = np.clip(t, 0.0, 1.0)
        dx = px - (a[:, 0] + t * e[:, 0])
        dy = py - (a[:, 1] + t * e[:, 1])
        return inside & (np.min(dx * dx + dy * dy, axis=-1) >= margin * margin)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        xmin, xmax, ymin, ymax = self.bounds
        out = np.empty((0, 2))
        while len(out) < n:  # rejection from the bounding box
            cand = np.stack(
                [rng.uniform(xmin, xmax, 2 * n), rng.uniform(ymin, ymax, 2 * n)], axis=-1
            )
            out = np.concatenate([out, cand[self.contains(cand)]])
        return out[:n]


Domain = Disc | Rectangle | Polygon
