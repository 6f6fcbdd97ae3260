"""Importance map and guidance maps (thesis §5.2.1–5.2.2).

The importance map I on the ground grid holds a floor value everywhere and the
importance of each square the user names (Fig. 5.5); guidance maps ξ_i on each camera's
pan-tilt grid come from the weighted propensity method or from the LP (5.2); the
coverage they achieve is π_x = Σ B_iᵀ ξ_i (5.1).

(5.2) compares π_x, whose entries are small observation probabilities, with I ∈ [0, 1]
directly; we compare with the target α I, α the scale at which I holds the coverage mass
the propensity maps achieve (Σ_x α I_x = Σ_x π_x), the same target for both methods.
Without a fixed target the LP's optimum is trivial: ξ on cells that see nothing of X.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from controllers.ptz.coverage import Grid


def importance_map(
    ground: Grid,
    squares: list[tuple[float, float, float, float]],
    floor: float,
) -> np.ndarray:
    """I (n_x1 n_x2,) in [0, 1]: `floor` everywhere, the largest importance of the squares
    (centre x, y, half side, importance) that hold a cell, normalised by the largest."""
    pts = ground.points()
    out = np.full(len(pts), float(floor))
    for cx, cy, half, value in squares:
        inside = (np.abs(pts[:, 0] - cx) <= half) & (np.abs(pts[:, 1] - cy) <= half)
        out[inside] = np.maximum(out[inside], value)
    top = out.max()
    return out / top if top > 0 else out


def propensity(b: list[sp.csr_matrix], importance: np.ndarray) -> list[np.ndarray]:
    """Weighted propensity: I(x) divided by the number of camera cells (of every camera)
    that see x, times B_i, normalised to a distribution per camera."""
    seen = np.zeros(b[0].shape[1])
    for bi in b:
        seen += np.asarray(bi.sum(axis=0)).ravel()
    weighted = np.where(seen > 0, importance / np.maximum(seen, 1.0), 0.0)
    out = []
    for bi in b:
        xi = bi @ weighted
        total = xi.sum()
        out.append(xi / total if total > 0 else np.full(bi.shape[0], 1.0 / bi.shape[0]))
    return out


def coverage(b: list[sp.csr_matrix], xi: list[np.ndarray]) -> np.ndarray:
    """π_x = Σ B_iᵀ ξ_i (5.1)."""
    return sum(bi.T @ x for bi, x in zip(b, xi, strict=True))


def target(b: list[sp.csr_matrix], importance: np.ndarray) -> np.ndarray:
    """α I with the coverage mass of the propensity maps (the comparison of (5.2))."""
    pi = coverage(b, propensity(b, importance))
    return importance * (pi.sum() / importance.sum())


def coverage_distance(pi: np.ndarray, goal: np.ndarray) -> float:
    """‖π − goal‖∞, (5.2)'s objective."""
    return float(np.max(np.abs(pi - goal)))


def lp_guidance(
    b: list[sp.csr_matrix], goal: np.ndarray, stride: int = 1, time_limit: float = 120.0
) -> tuple[list[np.ndarray], float]:
    """The LP (5.2): min t s.t. |Σ B_iᵀ ξ_i − goal| ≤ t on the ground cells (every
    `stride`-th, to keep the LP small), Σ_j ξ_i,j = 1, ξ ≥ 0. Solved by HiGHS' interior
    point method (its dual simplex stalls on these dense columns); returns (ξ_i, t)."""
    rows = np.arange(0, b[0].shape[1], stride)
    bt = sp.hstack([bi.T.tocsr()[rows] for bi in b]).tocsr()  # (cells, Σ n_i)
    g = goal[rows]
    n, m = bt.shape[1], len(rows)
    ones = sp.csr_matrix(np.ones((m, 1)))
    # Variables: ξ (n), t.  bt ξ − t ≤ g;  −bt ξ − t ≤ −g.
    a_ub = sp.vstack([sp.hstack([bt, -ones]), sp.hstack([-bt, -ones])]).tocsr()
    sizes = [bi.shape[0] for bi in b]
    a_eq = sp.lil_matrix((len(sizes), n + 1))
    start = 0
    for k, s in enumerate(sizes):
        a_eq[k, start : start + s] = 1.0
        start += s
    res = linprog(
        c=np.r_[np.zeros(n), 1.0],
        A_ub=a_ub,
        b_ub=np.r_[g, -g],
        A_eq=a_eq.tocsr(),
        b_eq=np.ones(len(sizes)),
        bounds=[(0, None)] * (n + 1),
        method="highs-ipm",
        options={"time_limit": time_limit},
    )
    if res.status != 0:
        raise RuntimeError(f"guidance LP (5.2): {res.message}")
    xi, start = [], 0
    for s in sizes:
        xi.append(np.maximum(res.x[start : start + s], 0.0))
        start += s
    return xi, float(res.x[-1])
