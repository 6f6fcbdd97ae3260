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
LANES = 16  # doubles a vectorised loop takes at a time (AVX2's 4, unrolled 4 times)


@dataclass
class TileLayout:
    """Static part: bases, their grid, the tiles and which bases each tile holds."""

    centres: np.ndarray  # (M−1, 2) Gaussian centres
    sigma_b: float
    spacing: float  # grid step of the centres
    grid_id: np.ndarray  # (nx, ny) global basis index of a grid node, −1 outside X
    grid_x: np.ndarray  # (nx,) x of a grid column: a column's centres share it to the bit
    grid_y: np.ndarray  # (ny,) y of a grid row
    tile: float  # tile side
    margin: float  # ρ
    tile_origin: np.ndarray  # (2,)
    ntiles: tuple[int, int]
    local_id: np.ndarray  # (T, M−1) local index (≥ 1) of a basis in a tile, −1 if absent
    local_grid: np.ndarray  # (T, wx, wy) local index of a grid node in a tile's window, or −1
    window: np.ndarray  # (T, 2) the grid node at a tile's window's corner
    size: np.ndarray  # (T,) bases of each tile, constant included (local index 0)

    @property
    def width(self) -> np.ndarray:
        """(T,) each tile's size rounded up to whole vectors (`LANES`): its posterior's loops
        run over that many entries, the padding zeros, so no loop ends in scalar steps."""
        return -(-self.size // LANES) * LANES

    @property
    def nmax(self) -> int:
        return int(self.width.max())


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
    grid_x = origin[0] + spacing * np.arange(grid_id.shape[0])  # for a column without bases
    grid_y = origin[1] + spacing * np.arange(grid_id.shape[1])
    grid_x[idx[:, 0]], grid_y[idx[:, 1]] = centres[:, 0], centres[:, 1]
    margin = 4.0 * sigma_b if margin is None else margin
    xmin, xmax, ymin, ymax = domain.bounds
    nt = (
        max(int(math.ceil((xmax - xmin) / tile)), 1),
        max(int(math.ceil((ymax - ymin) / tile)), 1),
    )
    tile_origin = np.array([xmin, ymin])
    local_id = -np.ones((nt[0] * nt[1], len(centres)), dtype=np.int64)
    span = int(math.floor((tile + 2 * margin) / spacing)) + 2  # grid nodes a window spans
    local_grid = -np.ones((nt[0] * nt[1], span, span), dtype=np.int64)
    window = np.zeros((nt[0] * nt[1], 2), dtype=np.int64)
    size = np.ones(nt[0] * nt[1], dtype=np.int64)
    for tx in range(nt[0]):
        for ty in range(nt[1]):
            lo = tile_origin + tile * np.array([tx, ty]) - margin
            hi = tile_origin + tile * np.array([tx + 1, ty + 1]) + margin
            inside = np.all((centres >= lo) & (centres <= hi), axis=1)
            t = tx * nt[1] + ty
            local_id[t, inside] = np.arange(1, inside.sum() + 1)
            size[t] = 1 + inside.sum()
            if inside.any():
                window[t] = idx[inside].min(axis=0)
                at = idx[inside] - window[t]
                local_grid[t, at[:, 0], at[:, 1]] = local_id[t, inside]
    return TileLayout(
        centres,
        sigma_b,
        spacing,
        grid_id,
        grid_x,
        grid_y,
        tile,
        margin,
        tile_origin,
        nt,
        local_id,
        local_grid,
        window,
        size,
    )


def new_posterior(layout: TileLayout, sigma_z: float) -> tuple[np.ndarray, np.ndarray]:
    """Prior N(0, σ_z² I) of every tile: means (T, nmax), covariances (T, nmax, nmax)."""
    T, n = len(layout.size), layout.nmax
    cov = np.zeros((T, n, n))
    for t in range(T):
        cov[t, : layout.size[t], : layout.size[t]] = np.eye(layout.size[t]) * sigma_z**2
    return np.zeros((T, n)), cov


@_inline
def _gaussians(d0, h, a, q, out, n):
    """out[k] = exp(−a (d0 − k h)²), k < n, from two exps: consecutive values differ by the
    factor r_k = exp(a (2 (d0 − k h) h − h²)), and consecutive factors by q = exp(−2 a h²)."""
    g = math.exp(-a * d0 * d0)
    r = math.exp(a * (2.0 * d0 * h - h * h))
    for k in range(n):
        out[k] = g
        g *= r
        r *= q


@_inline
def active_bases(
    grid_x, grid_y, sigma_b, spacing, q, index, corner, x, y, ids, vals, ex, ey, dy2, n
):
    """Bases within 4 σ_b of (x, y): their indices and values, written from slot n on;
    returns the slots filled. A node's index is index[i − corner[0], j − corner[1]] (the
    global `grid_id` with corner 0, or a tile's `local_grid` and `window`), −1 or outside
    `index`: not a basis there.

    A Gaussian on a grid separates, φ = e^{−dx²/2σ²} e^{−dy²/2σ²}: a factor per grid column
    and one per row (in `ex`, `ey`), each run of them by `_gaussians` from two exps. The
    bases come out column by column, a column's in rising y: consecutive indices.
    """
    cut = 4.0 * sigma_b
    i0 = max(int(math.floor((x - cut - grid_x[0]) / spacing)), 0)
    i1 = min(int(math.ceil((x + cut - grid_x[0]) / spacing)), grid_x.shape[0] - 1)
    j0 = max(int(math.floor((y - cut - grid_y[0]) / spacing)), 0)
    j1 = min(int(math.ceil((y + cut - grid_y[0]) / spacing)), grid_y.shape[0] - 1)
    nc, nr = i1 - i0 + 1, j1 - j0 + 1
    if nc <= 0 or nr <= 0:
        return n
    a = 1.0 / (2.0 * sigma_b * sigma_b)
    _gaussians(x - grid_x[i0], spacing, a, q, ex, nc)
    _gaussians(y - grid_y[j0], spacing, a, q, ey, nr)
    for j in range(nr):
        dy = y - grid_y[j0 + j]
        dy2[j] = dy * dy
    wi, wj = index.shape
    for i in range(nc):
        dx = x - grid_x[i0 + i]
        room = cut * cut - dx * dx
        a = i0 + i - corner[0]
        if room < 0.0 or a < 0 or a >= wi:
            continue
        fx = ex[i]
        for j in range(nr):
            b = j0 + j - corner[1]
            if dy2[j] <= room and 0 <= b < wj:
                g = index[a, b]
                if g >= 0:
                    ids[n] = g
                    vals[n] = fx * ey[j]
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
        self._block = block_workspace(layout, 1)

    def update(self, x: np.ndarray, y: np.ndarray) -> None:
        """Condition on measurements y (n,) at x (n, 2), one block."""
        x, y = np.atleast_2d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
        if len(y) > len(self._block[2]):
            self._block = block_workspace(self.layout, len(y))
        _assimilate(
            self._lay, self.mean, self.cov, self._work, self._block, self.noise,
            x[:, 0].copy(), x[:, 1].copy(), y, len(y),
        )  # fmt: skip

    def predict(self, x: np.ndarray) -> tuple[float, float]:
        return query(
            self._lay, self.mean, self.cov, self._work, self.noise, float(x[0]), float(x[1])
        )


def packed(layout: TileLayout) -> tuple:
    """The layout as one tuple for the compiled loops (numba takes tuples of arrays)."""
    L = layout
    return (
        L.grid_x,
        L.grid_y,
        float(L.sigma_b),
        float(L.spacing),
        math.exp(-((L.spacing / L.sigma_b) ** 2)),  # `_gaussians`' q
        L.grid_id,
        L.width,
        L.local_id,
        L.tile_origin,
        float(L.tile),
        float(L.margin),
        L.ntiles[0],
        L.ntiles[1],
        L.local_grid,
        L.window,
        np.zeros(2, np.int64),  # the global grid's corner
    )


def workspace(layout: TileLayout) -> tuple:
    """Scratch arrays for `assimilate`, `predict` and `confidence`."""
    lines = int(8.0 * layout.sigma_b / layout.spacing) + 3  # grid columns (rows) in reach
    return (
        # A point's active bases in its core tile, unsigned: indexing with a signed integer
        # adds a test for a negative index to each of E's gathers.
        np.empty(lines * lines + 1, np.uint64),
        np.empty(lines * lines + 1),  # and their values
        np.empty(lines),  # a column's factor
        np.empty(lines),  # a row's factor
        np.empty(lines),  # a row's dy²
    )


def block_workspace(layout: TileLayout, size: int) -> tuple:
    """Scratch arrays for `assimilate` of up to `size` measurements at once."""
    lines = int(8.0 * layout.sigma_b / layout.spacing) + 3
    most = lines * lines + 1  # active bases of a point, the constant included
    return (
        np.empty((size, most), np.int64),  # each measurement's active bases
        np.empty((size, most)),
        np.empty(size, np.int64),
        np.empty((size, 4), np.int64),  # the tiles each reaches: x from, to, y from, to
        np.empty(size, np.int64),  # those a tile takes
        np.empty((size, most), np.int64),  # their active bases in the tile
        np.empty((size, most)),
        np.empty(size, np.int64),
        np.empty((size, layout.nmax)),  # U, then W
        np.empty((size, size)),  # S, then L
        np.empty(size),  # the innovations, then z
    )


@_inline
def _sigma_phi(c, ids, vals, m, u, nt):
    """u = Σφ over φ's m nonzero entries (ids, vals), from Σ's rows (contiguous; Σ is
    symmetric): up to four rows a pass, each entry still summed in the order of the bases."""
    u[:nt] = 0.0
    b = 0
    while b + 4 <= m:
        c0, c1, c2, c3 = c[ids[b]], c[ids[b + 1]], c[ids[b + 2]], c[ids[b + 3]]
        f0, f1, f2, f3 = vals[b], vals[b + 1], vals[b + 2], vals[b + 3]
        for r in range(nt):
            u[r] = (((u[r] + c0[r] * f0) + c1[r] * f1) + c2[r] * f2) + c3[r] * f3
        b += 4
    if m - b == 3:
        c0, c1, c2 = c[ids[b]], c[ids[b + 1]], c[ids[b + 2]]
        f0, f1, f2 = vals[b], vals[b + 1], vals[b + 2]
        for r in range(nt):
            u[r] = ((u[r] + c0[r] * f0) + c1[r] * f1) + c2[r] * f2
    elif m - b == 2:
        c0, c1, f0, f1 = c[ids[b]], c[ids[b + 1]], vals[b], vals[b + 1]
        for r in range(nt):
            u[r] = (u[r] + c0[r] * f0) + c1[r] * f1
    elif m - b == 1:
        c0, f0 = c[ids[b]], vals[b]
        for r in range(nt):
            u[r] += c0[r] * f0


@_inline
def _downdate(c, W, n, nt):
    """Σ −= WᵀW for the n rows of W: up to four rows a pass over Σ, each entry still taking
    its products in the rows' order (so the same bits, and Σ symmetric to the bit). A pass
    a row loaded and stored all of a tile's Σ once per measurement; grouped, with
    `_sigma_phi` likewise, VMCMC-NH-VV's run 0 went from 5.5–5.8 s to 4.9 s, its chain
    unchanged to the bit (2026-12-17). The last one to three rows are one pass too, where
    they had been a pass each: in that run 76 % of a tile's updates take one to three
    measurements, and the passes over Σ fell by 23 %."""
    for r in range(nt):
        cr = c[r]
        a = 0
        while a + 4 <= n:
            w0, w1, w2, w3 = W[a], W[a + 1], W[a + 2], W[a + 3]
            s0, s1, s2, s3 = w0[r], w1[r], w2[r], w3[r]
            for q in range(nt):
                cr[q] = (((cr[q] - s0 * w0[q]) - s1 * w1[q]) - s2 * w2[q]) - s3 * w3[q]
            a += 4
        if n - a == 3:
            w0, w1, w2 = W[a], W[a + 1], W[a + 2]
            s0, s1, s2 = w0[r], w1[r], w2[r]
            for q in range(nt):
                cr[q] = ((cr[q] - s0 * w0[q]) - s1 * w1[q]) - s2 * w2[q]
        elif n - a == 2:
            w0, w1 = W[a], W[a + 1]
            s0, s1 = w0[r], w1[r]
            for q in range(nt):
                cr[q] = (cr[q] - s0 * w0[q]) - s1 * w1[q]
        elif n - a == 1:
            w0 = W[a]
            s0 = w0[r]
            for q in range(nt):
                cr[q] -= s0 * w0[q]


@_inline
def assimilate(lay, mean, cov, work, block, noise, xs, ys, values, k):
    """Condition every tile whose margin holds one of the k measurements `values` at
    (xs, ys) on those it holds, all at once: (4.37)–(4.38) for a block of N = k.

    A tile's block: U = ΣΦᵀ, S = σ_η² I + ΦU = LLᵀ, W = L⁻¹Uᵀ, z = L⁻¹(y − Φμ); then
    μ += Wᵀz and Σ −= WᵀW, one pass over Σ for the block (a step's measurements are
    mostly near each other, in the same tiles) where one at a time made k. Σ stays
    symmetric to the bit: entry (r, q) and (q, r) take the same products in the same order.
    """
    gx, gy, sigma_b, spacing, q, grid_id, size, local_id, t0, tile, margin, ntx, nty, _, _, o = lay
    ex, ey, dy2 = work[2], work[3], work[4]
    bids, bvals, bn, reach, sel, blids, blvals, bm, U, S, z = block
    lo_x, hi_x, lo_y, hi_y = ntx, -1, nty, -1
    for j in range(k):
        bn[j] = active_bases(
            gx, gy, sigma_b, spacing, q, grid_id, o, xs[j], ys[j], bids[j], bvals[j], ex, ey, dy2, 0
        )
        reach[j, 0] = max(int(math.floor((xs[j] - margin - t0[0]) / tile)), 0)
        reach[j, 1] = min(int(math.floor((xs[j] + margin - t0[0]) / tile)), ntx - 1)
        reach[j, 2] = max(int(math.floor((ys[j] - margin - t0[1]) / tile)), 0)
        reach[j, 3] = min(int(math.floor((ys[j] + margin - t0[1]) / tile)), nty - 1)
        lo_x, hi_x = min(lo_x, reach[j, 0]), max(hi_x, reach[j, 1])
        lo_y, hi_y = min(lo_y, reach[j, 2]), max(hi_y, reach[j, 3])
    for tx in range(lo_x, hi_x + 1):
        for ty in range(lo_y, hi_y + 1):
            n = 0
            for j in range(k):
                if reach[j, 0] <= tx <= reach[j, 1] and reach[j, 2] <= ty <= reach[j, 3]:
                    sel[n] = j
                    n += 1
            if n == 0:
                continue
            t = tx * nty + ty
            nt, c = size[t], cov[t]
            for a in range(n):
                j = sel[a]
                m = _local(local_id, t, bids[j], bvals[j], bn[j], blids[a], blvals[a])
                bm[a] = m
                pred = 0.0
                for b in range(m):
                    pred += mean[t, blids[a, b]] * blvals[a, b]
                z[a] = values[j] - pred
                _sigma_phi(c, blids[a], blvals[a], m, U[a], nt)
            for a in range(n):  # S's lower triangle, then its Cholesky factor in place
                for b in range(a + 1):
                    acc = noise if a == b else 0.0
                    for e in range(bm[a]):
                        acc += blvals[a, e] * U[b, blids[a, e]]
                    S[a, b] = acc
            for a in range(n):
                for b in range(a + 1):
                    acc = S[a, b]
                    for e in range(b):
                        acc -= S[a, e] * S[b, e]
                    S[a, b] = math.sqrt(acc) if a == b else acc / S[b, b]
            for a in range(n):  # W = L⁻¹Uᵀ and z = L⁻¹(y − Φμ), row by row
                ua = U[a]
                for b in range(a):
                    lab, ub = S[a, b], U[b]
                    z[a] -= lab * z[b]
                    for r in range(nt):
                        ua[r] -= lab * ub[r]
                inv = 1.0 / S[a, a]
                z[a] *= inv
                for r in range(nt):
                    ua[r] *= inv
                    mean[t, r] += ua[r] * z[a]
            _downdate(c, U, n, nt)


@_inline
def _core_bases(lay, work, x, y):
    """The tile whose core holds (x, y) and its active bases there, the constant first (in
    `work`): (tile, count). Found on the tile's own grid of local indices: the core tile
    holds every basis within ρ of its core, and no global index is needed."""
    gx, gy, sigma_b, spacing, q, _, _, _, t0, tile, _, ntx, nty, local_grid, window, _ = lay
    lids, lvals, ex, ey, dy2 = work
    t = core_tile(t0, tile, ntx, nty, x, y)
    lids[0], lvals[0] = 0, 1.0
    m = active_bases(
        gx, gy, sigma_b, spacing, q, local_grid[t], window[t], x, y, lids, lvals, ex, ey, dy2, 1
    )
    return t, m


@_inline
def predict(lay, mean, work, x, y):
    """Ĉ(x, y) = μᵀΦ(x, y) from the tile whose core holds (x, y), (4.39)."""
    t, m = _core_bases(lay, work, x, y)
    lids, lvals = work[0], work[1]
    chat = 0.0
    for a in range(m):
        chat += mean[t, lids[a]] * lvals[a]
    return chat


@_inline
def confidence(lay, cov, work, noise, x, y):
    """E(x, y) = σ_η² + ΦᵀΣΦ from the tile whose core holds (x, y), (4.41); Σ symmetric,
    so each pair of bases once. A row's sum runs in four partial sums: one sum waits on
    each addition's latency, and E is evaluated at every virtual step."""
    t, m = _core_bases(lay, work, x, y)
    lids, lvals = work[0], work[1]
    c = cov[t]
    e = 0.0
    for a in range(m):
        la = lids[a]
        s0 = s1 = s2 = s3 = 0.0
        b = a + 1
        while b + 3 < m:
            s0 += c[la, lids[b]] * lvals[b]
            s1 += c[la, lids[b + 1]] * lvals[b + 1]
            s2 += c[la, lids[b + 2]] * lvals[b + 2]
            s3 += c[la, lids[b + 3]] * lvals[b + 3]
            b += 4
        while b < m:
            s0 += c[la, lids[b]] * lvals[b]
            b += 1
        e += lvals[a] * (c[la, la] * lvals[a] + 2.0 * ((s0 + s1) + (s2 + s3)))
    return noise + e


@_jit
def _assimilate(lay, mean, cov, work, block, noise, xs, ys, values, k):
    assimilate(lay, mean, cov, work, block, noise, xs, ys, values, k)


@_jit
def query(lay, mean, cov, work, noise, x, y):
    """(Ĉ(x, y), E(x, y)), (4.39), (4.41)."""
    return predict(lay, mean, work, x, y), confidence(lay, cov, work, noise, x, y)
