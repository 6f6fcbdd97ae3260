"""Concentration fields C : X → [0, 1] measured by the vehicles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Maxima within 1 % of the largest are tied, and κ is scored against the first of them the
# histogram reaches (metrics.kappa_tied): a user who gives two sources the
# same weight means a tie, and the other sources' tails shift the peaks' values by less
# (e^-6 = 0.25 % for (4.45)'s 0.06 per cm over a metre), far below any designed difference.
TIE = 0.01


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
        """The global maximiser (2,), or (R, 2) per run: overlapping sources move it off the
        strongest centre (two halves of a peak make one between them). Each local maximum
        of a sum of Gaussians is the fixed point of the mean shift x ← Σ a_i x_i / Σ a_i,
        a_i = w_i exp(−m ‖x − x_i‖²), reached from the source it belongs to; the best of
        those started at every source is the field's maximum."""
        x, c = self._climbs()
        best = x[np.arange(len(x)), np.argmax(c, axis=1)]
        return best[0] if np.ndim(self.positions) == 2 else best

    def maxima(self, tie: float = TIE) -> np.ndarray | list[np.ndarray]:
        """The tied global maxima (K, 2), largest first, or a list of them per run: the
        local maxima (the climbs of `maximiser`) within `tie` of the largest value."""
        x, c = self._climbs()
        scale = 1e-6 * (1.0 + np.abs(np.asarray(self.positions, dtype=float)).max())
        out = [_tied(xr, cr, tie, scale) for xr, cr in zip(x, c, strict=True)]
        return out[0] if np.ndim(self.positions) == 2 else out

    def _climbs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every run's climbs from each source (R, S, 2) and the field there (R, S)."""
        s = np.asarray(self.positions, dtype=float)
        s = s[None] if s.ndim == 2 else s  # (R, S, 2): every run's climbs at once
        w = np.asarray(self.weights, dtype=float)
        x = s.copy()  # one climb from each source
        climbing = np.ones(len(s), dtype=bool)  # a run stops where its climbs settled
        tol = 1e-9 * (1.0 + np.abs(s).max(axis=(1, 2)))
        for _ in range(500):
            d = x[:, :, None, :] - s[:, None]
            a = w * np.exp(-self.m * np.einsum("...i,...i->...", d, d))
            new = a @ s / a.sum(axis=2, keepdims=True)
            moved = np.max(np.abs(new - x), axis=(1, 2))
            x[climbing] = new[climbing]
            climbing &= moved >= tol
            if not climbing.any():
                break
        return x, GaussianSources(s, w, self.m)(x)


def _tied(x: np.ndarray, c: np.ndarray, tie: float, merge: float) -> np.ndarray:
    """The distinct points of x (n, 2) whose values c (n,) lie within `tie` of the largest,
    largest first; points nearer than `merge` are one (climbs that met)."""
    order = np.argsort(-c, kind="stable")
    keep: list[np.ndarray] = []
    for i in order:
        if c[i] < (1.0 - tie) * c[order[0]]:
            break
        if all(np.max(np.abs(x[i] - k)) > merge for k in keep):
            keep.append(x[i])
    return np.array(keep)


def tied_maxima(fields: list) -> list[np.ndarray]:
    """Each run's tied maxima (K_r, 2), largest first (`TIE`); Gaussian sources of shared
    weights and width climbed all at once (a climb costs numpy's per-call overhead, not
    arithmetic)."""
    f0 = fields[0]
    if _shared_gaussian(fields):
        stacked = np.stack([np.asarray(f.positions, dtype=float) for f in fields])
        return GaussianSources(stacked, f0.weights, f0.m).maxima()
    return [np.asarray(f.maxima(), dtype=float) for f in fields]


def _shared_gaussian(fields: list) -> bool:
    f0 = fields[0]
    return all(
        isinstance(f, GaussianSources)
        and f.m == f0.m
        and np.array_equal(f.weights, f0.weights)
        and np.shape(f.positions) == np.shape(f0.positions)
        and np.ndim(f.positions) == 2
        for f in fields
    )


def maximisers(fields: list) -> np.ndarray:
    """The maximisers (R, 2) of one field per run: the largest of each run's tied maxima."""
    return np.stack([m[0] for m in tied_maxima(fields)])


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
        """The global maximiser: a source's centre — each term peaks in a cusp there, and
        between centres the sum has no maximum (each term is convex along the line from its
        centre) — the one where the sum, not the weight, is largest."""
        s = np.asarray(self.positions, dtype=float)
        return s[int(np.argmax(self(s)))]

    def maxima(self, tie: float = TIE) -> np.ndarray:
        """The tied global maxima (K, 2), largest first: the centres within `tie` of the
        largest value that are local maxima, the cusp's slope w_i m_i steeper than the other
        terms' gradient there (a weak source on a strong one's flank is none)."""
        s = np.asarray(self.positions, dtype=float)
        w, m = np.asarray(self.weights, dtype=float), np.asarray(self.rates, dtype=float)
        d = s[:, None] - s[None]  # (i, j, 2): from source j to centre i
        r = np.sqrt(np.einsum("...i,...i->...", d, d))
        np.fill_diagonal(r, np.inf)
        pull = np.einsum("ij,ijk->ik", w * m * np.exp(-m * r), d / np.where(r > 0, r, 1)[..., None])
        v = self(s)
        peak = np.linalg.norm(pull, axis=1) < w * m
        peak[np.argmax(v)] = True  # the largest centre is the maximum (`maximiser`)
        c = np.where(peak, v, -np.inf)
        return _tied(s, c, tie, 0.0)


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
