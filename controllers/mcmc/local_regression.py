"""The VMCMC regression made local: tiles of bases, each with its own posterior.

The bases are Gaussians of σ_b = 25 m on a ~39 m grid (§4.3.4), so a measurement moves
only the weights near it, but the exact posterior couples all 2053 of them: its dense
update costs 4.2 MFLOP a measurement. Here X's bounding box is cut into square tiles;
each tile keeps the posterior of the bases within a margin ρ of it (with the constant),
takes every measurement inside that margin, and answers Ĉ and E for points in its core.
With ρ = 4 σ_b a basis' influence beyond the margin is below e^{−8}: the tiles agree
with the dense posterior to a few 1e-4 in E (tests/test_vmcmc.py), at ~100² work a
measurement and tile. One tile covering X with its margin is the exact posterior.
Basis values below e^{−8} (beyond 4 σ_b) are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from controllers.mcmc.domains import Domain
from controllers.mcmc.regression import grid_centres

_jit = nb.njit(cache=True, nogil=True)
# Inlined where they are called: a call passes the layout's and workspace's arrays, and
# their reference counting cost VMCMC's loop 14 % of its time.
_inline = nb.njit(cache=True, nogil=True, inline="always")


@dataclass
class TileLayout:
    """Static part: bases, their grid, the tiles and which bases each tile holds."""

    centres: np.ndarray  # (M−1, 2) Gaussian centres
    sigma_b: float
    spacing: float  # grid step of the centres
    origin: np.ndarray  # (2,) of the centre grid
    grid_id: np.ndarray  # (nx, ny) global basis index of a grid node, −1 outside X
    tile: float  # tile side
    margin: float  # ρ
    tile_origin: np.ndarray  # (2,)
    ntiles: tuple[int, int]
    local_id: np.ndarray  # (T, M−1) local index (≥ 1) of a basis in a tile, −1 if absent
    size: np.ndarray  # (T,) bases of each tile, constant included (local index 0)

    @property
    def nmax(self) -> int:
        return int(self.size.max())


def tile_layout(
    domain: Domain, bases: int, sigma_b: float, tile: float = 200.0, margin: float | None = None
) -> TileLayout:
    centres = grid_centres(domain, bases)
    xs, ys = np.unique(centres[:, 0]), np.unique(centres[:, 1])
    spacing = float(np.min(np.diff(xs))) if len(xs) > 1 else 1.0
    origin = np.array([xs.min(), ys.min()])
    idx = np.rint((centres - origin) / spacing).astype(np.int64)
    grid_id = -np.ones(idx.max(axis=0) + 1, dtype=np.int64)
    grid_id[idx[:, 0], idx[:, 1]] = np.arange(len(centres))
    margin = 4.0 * sigma_b if margin is None else margin
    xmin, xmax, ymin, ymax = domain.bounds
    nt = (
        max(int(math.ceil((xmax - xmin) / tile)), 1),
        max(int(math.ceil((ymax - ymin) / tile)), 1),
    )
    tile_origin = np.array([xmin, ymin])
    local_id = -np.ones((nt[0] * nt[1], len(centres)), dtype=np.int64)
    size = np.ones(nt[0] * nt[1], dtype=np.int64)
    for tx in range(nt[0]):
        for ty in range(nt[1]):
            lo = tile_origin + tile * np.array([tx, ty]) - margin
            hi = tile_origin + tile * np.array([tx + 1, ty + 1]) + margin
            inside = np.all((centres >= lo) & (centres <= hi), axis=1)
            t = tx * nt[1] + ty
            local_id[t, inside] = np.arange(1, inside.sum() + 1)
            size[t] = 1 + inside.sum()
    return TileLayout(
        centres, sigma_b, spacing, origin, grid_id, tile, margin, tile_origin, nt, local_id, size
    )


def new_posterior(layout: TileLayout, sigma_z: float) -> tuple[np.ndarray, np.ndarray]:
    """Prior N(0, σ_z² I) of every tile: means (T, nmax), covariances (T, nmax, nmax)."""
    T, n = len(layout.size), layout.nmax
    cov = np.zeros((T, n, n))
    for t in range(T):
        cov[t, : layout.size[t], : layout.size[t]] = np.eye(layout.size[t]) * sigma_z**2
    return np.zeros((T, n)), cov


@_inline
def active_bases(centres, sigma_b, spacing, origin, grid_id, x, y, ids, vals, ey):
    """Bases within 4 σ_b of (x, y): their global indices and values; returns the count.

    A Gaussian on a grid separates, φ = e^{−dx²/2σ²} e^{−dy²/2σ²}, and a grid column (row)
    shares its x (y) to the bit: one exp a column and one a row (`ey` is their scratch)
    instead of one a basis.
    """
    cut = 4.0 * sigma_b
    i0 = max(int(math.floor((x - cut - origin[0]) / spacing)), 0)
    i1 = min(int(math.ceil((x + cut - origin[0]) / spacing)), grid_id.shape[0] - 1)
    j0 = max(int(math.floor((y - cut - origin[1]) / spacing)), 0)
    j1 = min(int(math.ceil((y + cut - origin[1]) / spacing)), grid_id.shape[1] - 1)
    n = 0
    inv = 1.0 / (2.0 * sigma_b * sigma_b)
    for j in range(j1 - j0 + 1):
        ey[j] = -1.0
    for i in range(i0, i1 + 1):
        ex = -1.0
        for j in range(j0, j1 + 1):
            g = grid_id[i, j]
            if g < 0:
                continue
            dx, dy = x - centres[g, 0], y - centres[g, 1]
            if dx * dx + dy * dy <= cut * cut:
                if ex < 0.0:
                    ex = math.exp(-dx * dx * inv)
                if ey[j - j0] < 0.0:
                    ey[j - j0] = math.exp(-dy * dy * inv)
                ids[n] = g
                vals[n] = ex * ey[j - j0]
                n += 1
    return n


@_inline
def _local(local_id, t, ids, vals, n, lids, lvals):
    """The active bases a tile holds, in its local indices, the constant first."""
    lids[0], lvals[0] = 0, 1.0
    m = 1
    for j in range(n):
        li = local_id[t, ids[j]]
        if li >= 0:
            lids[m], lvals[m] = li, vals[j]
            m += 1
    return m


@_inline
def core_tile(tile_origin, tile, ntx, nty, x, y):
    tx = min(max(int((x - tile_origin[0]) / tile), 0), ntx - 1)
    ty = min(max(int((y - tile_origin[1]) / tile), 0), nty - 1)
    return tx * nty + ty


class LocalRegression:
    """Python face of the tiled posterior (for tests and single robots)."""

    def __init__(self, layout: TileLayout, sigma_z: float, sigma_eta: float):
        self.layout, self.noise = layout, sigma_eta**2
        self.mean, self.cov = new_posterior(layout, sigma_z)
        self._lay, self._work = packed(layout), workspace(layout)

    def update(self, x: np.ndarray, y: float) -> None:
        assimilate(
            self._lay,
            self.mean,
            self.cov,
            self._work,
            self.noise,
            float(x[0]),
            float(x[1]),
            float(y),
        )

    def predict(self, x: np.ndarray) -> tuple[float, float]:
        return query(
            self._lay, self.mean, self.cov, self._work, self.noise, float(x[0]), float(x[1])
        )


def packed(layout: TileLayout) -> tuple:
    """The layout as one tuple for the compiled loops (numba takes tuples of arrays)."""
    L = layout
    return (
        L.centres,
        float(L.sigma_b),
        float(L.spacing),
        L.origin,
        L.grid_id,
        L.size,
        L.local_id,
        L.tile_origin,
        float(L.tile),
        float(L.margin),
        L.ntiles[0],
        L.ntiles[1],
    )


def workspace(layout: TileLayout) -> tuple:
    """Scratch arrays for `assimilate` and `query`."""
    k = len(layout.centres) + 1
    return (
        np.empty(k, np.int64),
        np.empty(k),
        np.empty(k, np.int64),
        np.empty(k),
        np.empty(layout.nmax),
        np.empty(int(8.0 * layout.sigma_b / layout.spacing) + 3),  # a row's exp, per row
    )


@_inline
def assimilate(lay, mean, cov, work, noise, x, y, value):
    """Condition every tile whose margin holds (x, y) on the measurement `value` there."""
    centres, sigma_b, spacing, origin, grid_id, size, local_id, t0, tile, margin, ntx, nty = lay
    ids, vals, lids, lvals, u, ey = work
    n = active_bases(centres, sigma_b, spacing, origin, grid_id, x, y, ids, vals, ey)
    tx0 = max(int(math.floor((x - margin - t0[0]) / tile)), 0)
    tx1 = min(int(math.floor((x + margin - t0[0]) / tile)), ntx - 1)
    ty0 = max(int(math.floor((y - margin - t0[1]) / tile)), 0)
    ty1 = min(int(math.floor((y + margin - t0[1]) / tile)), nty - 1)
    for tx in range(tx0, tx1 + 1):
        for ty in range(ty0, ty1 + 1):
            t = tx * nty + ty
            m = _local(local_id, t, ids, vals, n, lids, lvals)
            nt = size[t]
            c = cov[t]
            pred = 0.0
            for a in range(m):
                pred += mean[t, lids[a]] * lvals[a]
            # u = Σ φ as a sum of Σ's rows (contiguous), not of its columns: Σ is kept
            # symmetric to the bit, so the two are the same.
            u[:nt] = 0.0
            for a in range(m):
                row, fa = lids[a], lvals[a]
                for r in range(nt):
                    u[r] += c[row, r] * fa
            s = noise
            for a in range(m):
                s += lvals[a] * u[lids[a]]
            k = (value - pred) / s
            root = 1.0 / math.sqrt(s)
            for r in range(nt):
                mean[t, r] += u[r] * k
                u[r] *= root
            for r in range(nt):  # Σ −= w wᵀ, w = u / √s: w_r w_q commutes, Σ stays symmetric
                wr = u[r]
                for q in range(nt):
                    c[r, q] -= wr * u[q]


@_inline
def _core_bases(lay, work, x, y):
    """The tile whose core holds (x, y) and its active bases (in `work`): (tile, count)."""
    centres, sigma_b, spacing, origin, grid_id, _, local_id, t0, tile, _, ntx, nty = lay
    ids, vals, lids, lvals, _, ey = work
    n = active_bases(centres, sigma_b, spacing, origin, grid_id, x, y, ids, vals, ey)
    t = core_tile(t0, tile, ntx, nty, x, y)
    return t, _local(local_id, t, ids, vals, n, lids, lvals)


@_inline
def predict(lay, mean, work, x, y):
    """Ĉ(x, y) = μᵀΦ(x, y) from the tile whose core holds (x, y), (4.39)."""
    t, m = _core_bases(lay, work, x, y)
    lids, lvals = work[2], work[3]
    chat = 0.0
    for a in range(m):
        chat += mean[t, lids[a]] * lvals[a]
    return chat


@_inline
def confidence(lay, cov, work, noise, x, y):
    """E(x, y) = σ_η² + ΦᵀΣΦ from the tile whose core holds (x, y), (4.41); Σ symmetric,
    so each pair of bases once."""
    t, m = _core_bases(lay, work, x, y)
    lids, lvals = work[2], work[3]
    c = cov[t]
    e = 0.0
    for a in range(m):
        la = lids[a]
        acc = 0.0
        for b in range(a + 1, m):
            acc += c[la, lids[b]] * lvals[b]
        e += lvals[a] * (c[la, la] * lvals[a] + 2.0 * acc)
    return noise + e


@_jit
def query(lay, mean, cov, work, noise, x, y):
    """(Ĉ(x, y), E(x, y)), (4.39), (4.41)."""
    return predict(lay, mean, work, x, y), confidence(lay, cov, work, noise, x, y)
