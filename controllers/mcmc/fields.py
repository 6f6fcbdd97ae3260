"""Concentration fields C : X → [0, 1] measured by the vehicles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GaussianSources:
    """C(x) = Σ_i w_i exp(−m ‖x − x_s,i‖²), thesis (3.38).

    `positions` is (S, 2) for one field, or (R, S, 2) for one field per run; points are
    then (R, ..., 2) with the run first.
    """

    positions: np.ndarray
    weights: np.ndarray
    m: float

    def __call__(self, x: np.ndarray) -> np.ndarray:
        s = np.asarray(self.positions)
        if s.ndim == 2:
            d = x[..., None, :] - s
        else:  # per-run sources: broadcast over the middle axes of x
            shape = (s.shape[0],) + (1,) * (x.ndim - 2) + s.shape[1:]
            d = x[..., None, :] - s.reshape(shape)
        r2 = np.einsum("...i,...i->...", d, d)
        return np.exp(-self.m * r2) @ np.asarray(self.weights)

    def maximiser(self) -> np.ndarray:
        """The global maximiser: the strongest source, where the sources are far apart."""
        s = np.asarray(self.positions)
        return s[..., int(np.argmax(self.weights)), :]


@dataclass(frozen=True)
class ExponentialSources:
    """C(x) = Σ_i w_i exp(−m_i ‖x − x_s,i‖) with per-source rates, the bed's field (4.45).

    SPEC §2: the text of (4.45) has no square in the exponent, and squared its peaks would
    be narrower than a robot; distances are in the units the rates m_i are given for.
    """

    positions: np.ndarray  # (S, 2)
    weights: np.ndarray  # (S,)
    rates: np.ndarray  # (S,)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        d = x[..., None, :] - np.asarray(self.positions)
        r = np.sqrt(np.einsum("...i,...i->...", d, d))
        return np.exp(-np.asarray(self.rates) * r) @ np.asarray(self.weights)

    def maximiser(self) -> np.ndarray:
        return np.asarray(self.positions)[int(np.argmax(self.weights))]


@dataclass(frozen=True)
class GriddedField:
    """A field sampled on a regular grid, bilinearly interpolated (guidance maps, Ch. 5).

    `values[i, j]` is the value at (x0 + i dx, y0 + j dy); outside the grid the nearest
    edge value holds.
    """

    values: np.ndarray
    origin: tuple[float, float]
    spacing: tuple[float, float]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        v = np.asarray(self.values)
        nx, ny = v.shape
        fx = np.clip((x[..., 0] - self.origin[0]) / self.spacing[0], 0.0, nx - 1.0)
        fy = np.clip((x[..., 1] - self.origin[1]) / self.spacing[1], 0.0, ny - 1.0)
        i = np.minimum(fx.astype(int), nx - 2) if nx > 1 else np.zeros_like(fx, int)
        j = np.minimum(fy.astype(int), ny - 2) if ny > 1 else np.zeros_like(fy, int)
        tx, ty = fx - i, fy - j
        i1, j1 = np.minimum(i + 1, nx - 1), np.minimum(j + 1, ny - 1)
        return (
            v[i, j] * (1 - tx) * (1 - ty)
            + v[i1, j] * tx * (1 - ty)
            + v[i, j1] * (1 - tx) * ty
            + v[i1, j1] * tx * ty
        )
