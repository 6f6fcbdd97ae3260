"""Metrics of the numerical studies (thesis §3.4.2): histograms, TVD, κ and ξ(κ)."""

from __future__ import annotations

import numpy as np


def grid_shape(bins: int | tuple[int, int]) -> tuple[int, int]:
    """(bx, by) of a histogram grid given as a side (square) or as its two counts."""
    return (bins, bins) if isinstance(bins, int) else (int(bins[0]), int(bins[1]))


def bin_index(
    x: np.ndarray, bounds: tuple[float, float, float, float], bins: int | tuple[int, int]
) -> np.ndarray:
    """Flat index ix * by + iy of the histogram bin of each point (..., 2), on a grid of
    bins × bins or bx × by over `bounds`."""
    bx, by = grid_shape(bins)
    xmin, xmax, ymin, ymax = bounds
    ix = np.clip(((x[..., 0] - xmin) * (bx / (xmax - xmin))).astype(np.int64), 0, bx - 1)
    iy = np.clip(((x[..., 1] - ymin) * (by / (ymax - ymin))).astype(np.int64), 0, by - 1)
    return ix * by + iy


def normalise(h: np.ndarray) -> np.ndarray:
    h = np.asarray(h, dtype=float)
    total = h.sum(axis=-1, keepdims=True)
    return np.divide(h, total, out=np.zeros_like(h), where=total > 0)


def tvd(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Total variation distance ½‖p − q‖₁ of two histograms (normalised here)."""
    return 0.5 * np.abs(normalise(p) - normalise(q)).sum(axis=-1)


def kappa(
    h: np.ndarray,
    target_bin: np.ndarray | int,
    bin_area: float,
    area: float,
    in_x: np.ndarray | None = None,
):
    """Fraction κ of X's area searched before the maximiser's bin, thesis §3.4.2.

    Bins are taken by observed mass, highest first, until the bin holding the global
    maximiser is included; ties are taken pessimistically (every bin with at least the
    target's mass counts). With `in_x` (bins whose centres lie in X) κ is the fraction of
    X's bins taken, so κ ≤ 1 exactly; without it, taken bins × bin_area / area.
    `h` is (..., bins²), `target_bin` broadcasts against h[..., 0].
    """
    h = np.asarray(h)
    target_bin = np.asarray(target_bin)
    target = np.take_along_axis(h, target_bin[..., None], axis=-1)
    counted = h >= target
    if in_x is not None:
        counted &= in_x
        counted |= np.arange(h.shape[-1]) == target_bin[..., None]  # the maximiser's own bin
        return np.minimum(np.sum(counted, axis=-1) / np.sum(in_x), 1.0)
    return np.sum(counted, axis=-1) * bin_area / area


def kappa_tied(
    h: np.ndarray,
    target_bins: np.ndarray,
    bin_area: float,
    area: float,
    in_x: np.ndarray | None = None,
):
    """κ against tied maxima (fields.TIE): the area searched until the first of them is
    reached, the least κ over the targets. `target_bins` is (..., K), K along its last
    axis (a bin repeated where a run has fewer maxima than K)."""
    t = np.asarray(target_bins)
    return np.min([kappa(h, t[..., k], bin_area, area, in_x) for k in range(t.shape[-1])], axis=0)


def padded_maxima(maxima) -> np.ndarray:
    """(R, K, 2) from each run's maxima ((R, 2), (R, K, 2), or a list of (K_r, 2)), the
    shorter lists padded with their first (largest) maximum."""
    if isinstance(maxima, np.ndarray) and maxima.ndim == 2:
        return maxima[:, None, :]
    rows = [np.atleast_2d(np.asarray(m, dtype=float)) for m in maxima]
    k = max(len(r) for r in rows)
    return np.stack([np.vstack([r, np.repeat(r[:1], k - len(r), axis=0)]) for r in rows])


def success_rate(kappas: np.ndarray, level: float) -> float:
    """ξ(level): the fraction of runs whose κ is at most `level`."""
    return float(np.mean(np.asarray(kappas) <= level))


def kappa_at(kappas: np.ndarray, xi: float) -> float:
    """The least κ with ξ(κ) ≥ xi: a fraction xi of the runs have found the maximum by then."""
    k = np.sort(np.asarray(kappas, dtype=float))
    if not 0.0 < xi <= 1.0 or k.size == 0:
        raise ValueError(f"xi must lie in (0, 1] and kappas be non-empty, got {xi}, {k.size}")
    return float(k[max(int(np.ceil(xi * k.size - 1e-9)) - 1, 0)])


BOOTSTRAP = 2000  # resamples: the 2.5 % and 97.5 % points move < 1 % of their value beyond


def bootstrap_interval(
    values: np.ndarray,
    statistic: str = "mean",
    xi: float = 0.9,
    level: float = 0.95,
    resamples: int = BOOTSTRAP,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile-bootstrap interval over runs (Efron & Tibshirani 1993, §13.3) of the
    mean of `values` (one per run) or, with statistic "kappa_at", of κ at ξ = xi (the
    (⌈ξ R⌉)-th smallest of R). Runs are independent (each has its own streams), so
    resampling them with replacement is the bootstrap of the study; `seed` makes the
    interval reproducible. A quantile statistic of few runs has a coarse interval: its
    ends are order statistics of the sample."""
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise ValueError("one value per run, at least one run")
    rng = np.random.default_rng(seed)
    draws = v[rng.integers(0, v.size, size=(resamples, v.size))]
    if statistic == "mean":
        stats = draws.mean(axis=1)
    elif statistic == "kappa_at":
        k = max(int(np.ceil(xi * v.size - 1e-9)) - 1, 0)
        stats = np.partition(draws, k, axis=1)[:, k]
    else:
        raise ValueError(f"statistic {statistic!r}: 'mean' or 'kappa_at'")
    lo, hi = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)
