"""Cooperative patrolling (thesis §7's future direction; issue 34, part 5): each camera
knows the other's state as it was a link's latency ago, and conditions its own choice on
it.

Both schemes are one step of Gibbs sampling (Geman and Geman, 1984) of a joint law of the
two cameras, each camera drawing from its conditional given the other's last known state:

- RLP: the joint law of the two targets is the product of the cameras' target laws
  restricted to different squares, p(i, j) ∝ p_i p_j [i ≠ j]. Its conditional is the
  camera's own law with the other's current square taken out (`distinct_targets`).
- SLP: the joint law is over the pan-tilts, ξ_1(z_1) ξ_2(z_2) discounted by the importance
  both would see twice. Its conditional is ξ_i(z) (1 − s(z, z_other)), where s is the share
  of z's importance-weighted view that the other camera's view holds (`SharedView`). The
  acceptance of Alg. 5.1 then reads C(z) (1 − s).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from controllers.ptz.coverage import Grid


def distinct_targets(p: np.ndarray, points: np.ndarray, taken: np.ndarray | None,
                     radius: float = 0.05) -> np.ndarray:  # fmt: skip
    """The target law p with the squares within `radius` (m) of `taken` (the other
    camera's current target on the ground) removed, renormalised; p itself when nothing is
    taken or nothing would be left."""
    p = np.asarray(p, dtype=float)
    if taken is None or len(points) == 0:
        return p / p.sum()
    keep = np.hypot(*(np.asarray(points) - np.asarray(taken)).T) > radius
    q = np.where(keep, p, 0.0)
    return q / q.sum() if q.sum() > 0 else p / p.sum()


class SharedView:
    """s(z_a, z_b): how much of camera a's view at pan-tilt z_a camera b's view at z_b
    holds, weighted by the importance map, on a ground grid (the coarse one of the LP
    suffices: footprints span several of its cells)."""

    def __init__(self, b_a: sp.csr_matrix, b_b: sp.csr_matrix, importance: np.ndarray,
                 grid_a: Grid, grid_b: Grid):  # fmt: skip
        w = sp.diags(np.asarray(importance, dtype=float))
        self.shared = (b_a @ w @ b_b.T).tocsr()  # (cells of a, cells of b), sparse
        own = np.asarray(b_a @ np.asarray(importance, dtype=float)).ravel()
        self.own = np.maximum(own, 1e-12)
        self.grids = (grid_a, grid_b)

    @staticmethod
    def cell(grid: Grid, z) -> int:
        lo, step, n = np.array(grid.lo), np.array(grid.step), np.array(grid.shape)
        i, j = np.clip(np.floor((np.asarray(z, dtype=float) - lo) / step), 0, n - 1).astype(int)
        return int(i * grid.shape[1] + j)

    def __call__(self, z_a, z_b) -> float:
        a, b = self.cell(self.grids[0], z_a), self.cell(self.grids[1], z_b)
        return float(min(self.shared[a, b] / self.own[a], 1.0))
