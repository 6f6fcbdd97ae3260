"""Cooperative patrolling (thesis §7's future direction; issue 34, part 5): each camera
knows the other's state as it was a link's latency ago, and conditions its own choice on
it.

Both schemes are one step of Gibbs sampling (Geman and Geman, 1984) of a joint law of the
two cameras, each camera drawing from its conditional given the other's last known state:

- RLP: the joint law of the two targets is the product of the cameras' target laws
  restricted to different squares, p(i, j) ∝ p_i p_j [i ≠ j]. Its conditional is the
  camera's own law with the other's current square taken out (`distinct_targets`).
- SLP: the joint law is over the pan-tilts, ξ_1(z_1) ξ_2(z_2) discounted by the importance
  both would see twice. Its conditional is ξ_i(z) (1 − s(z)), where s is the share of z's
  importance-weighted view that the other camera holds in view or has held lately
  (`SharedView`). The acceptance of Alg. 5.1 then reads C(z) (1 − s).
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
    """s(z_a): how much of camera a's view at pan-tilt z_a the other camera has seen
    lately, weighted by the importance map, on a ground grid (the coarse one of the LP
    suffices: footprints span several of its cells).

    The other camera's views enter as it reports them (`seen`); a ground cell counts as
    seen with weight exp(−age / memory), the age since the other last had it in view.
    `memory` = 0 keeps the current view only. A memory of the time an evader needs to
    cross a view is the patrolling literature's idleness (Chevaleyre, 2004) turned into a
    discount: what the other has just looked at is not worth looking at again now."""

    def __init__(self, b_a: sp.csr_matrix, b_b: sp.csr_matrix, importance: np.ndarray,
                 grid_a: Grid, grid_b: Grid, memory: float = 0.0):  # fmt: skip
        self.b_a, self.b_b = b_a.tocsr(), b_b.tocsr()
        self.importance = np.asarray(importance, dtype=float)
        own = np.asarray(self.b_a @ self.importance).ravel()
        self.own = np.maximum(own, 1e-12)
        self.grids = (grid_a, grid_b)
        self.memory = memory
        self.recent = np.zeros(self.b_b.shape[1])  # per ground cell: exp(−age / memory)
        self.t = -np.inf

    @staticmethod
    def cell(grid: Grid, z) -> int:
        lo, step, n = np.array(grid.lo), np.array(grid.step), np.array(grid.shape)
        i, j = np.clip(np.floor((np.asarray(z, dtype=float) - lo) / step), 0, n - 1).astype(int)
        return int(i * grid.shape[1] + j)

    def seen(self, t: float, z_b) -> None:
        """The other camera looked from pan-tilt z_b at time t (s; in order)."""
        if self.memory > 0 and np.isfinite(self.t):
            self.recent *= np.exp(-(t - self.t) / self.memory)
        else:
            self.recent[:] = 0.0
        row = self.b_b.getrow(self.cell(self.grids[1], z_b))
        self.recent[row.indices] = 1.0
        self.t = t

    def __call__(self, z_a) -> float:
        a = self.cell(self.grids[0], z_a)
        row = self.b_a.getrow(a)
        if not len(row.indices):
            return 0.0
        covered = np.dot(self.importance[row.indices], self.recent[row.indices])
        return float(min(covered / self.own[a], 1.0))
