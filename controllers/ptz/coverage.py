"""Coverage matrices B_i of (5.1): which ground cells each pan-tilt cell's view covers.

The ground X is an n_x1 × n_x2 grid of cell centres, a camera's pan-tilt space Z_i an
n_p × n_t grid (thesis: 470 × 470 and 60 × 45). B_i[j, x] = 1 when the centre of ground
cell x lies in the image of pan-tilt cell j (the pinhole test of `PTZCamera.sees`, only
for the cells inside the footprint's bounding box). The matrices are sparse, computed
once and cached on disk under a key of every number they depend on.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from controllers.ptz.camera import PTZCamera


@dataclass(frozen=True)
class Grid:
    """A regular grid of n_1 × n_2 cell centres over [lo_1, hi_1] × [lo_2, hi_2]; flat
    index i * n_2 + j."""

    lo: tuple[float, float]
    hi: tuple[float, float]
    shape: tuple[int, int]

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The cell centres along each axis."""
        n0, n1 = self.shape
        e0 = np.linspace(self.lo[0], self.hi[0], n0 + 1)
        e1 = np.linspace(self.lo[1], self.hi[1], n1 + 1)
        return 0.5 * (e0[1:] + e0[:-1]), 0.5 * (e1[1:] + e1[:-1])

    @property
    def step(self) -> tuple[float, float]:
        return tuple((h - lo) / n for lo, h, n in zip(self.lo, self.hi, self.shape, strict=True))

    def points(self) -> np.ndarray:
        """(n_1 n_2, 2) cell centres, flat order."""
        a, b = self.axes()
        g0, g1 = np.meshgrid(a, b, indexing="ij")
        return np.c_[g0.ravel(), g1.ravel()]

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]


def coverage_matrix(cam: PTZCamera, pan_tilt: Grid, ground: Grid) -> sp.csr_matrix:
    """B (n_p n_t × n_x1 n_x2), binary, of one camera."""
    ga, gb = ground.axes()
    sx, sy = ground.step
    rows, cols = [], []
    for j, (pan, tilt) in enumerate(pan_tilt.points()):
        poly = cam.footprint(pan, tilt)
        if len(poly) == 0:
            continue
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        i0 = max(int(np.floor((lo[0] - ground.lo[0]) / sx)), 0)
        i1 = min(int(np.ceil((hi[0] - ground.lo[0]) / sx)), ground.shape[0])
        k0 = max(int(np.floor((lo[1] - ground.lo[1]) / sy)), 0)
        k1 = min(int(np.ceil((hi[1] - ground.lo[1]) / sy)), ground.shape[1])
        if i1 <= i0 or k1 <= k0:
            continue
        gi, gk = np.meshgrid(np.arange(i0, i1), np.arange(k0, k1), indexing="ij")
        pts = np.c_[ga[gi.ravel()], gb[gk.ravel()]]
        inside = cam.sees(pan, tilt, pts)
        flat = gi.ravel()[inside] * ground.shape[1] + gk.ravel()[inside]
        rows.append(np.full(len(flat), j))
        cols.append(flat)
    r = np.concatenate(rows) if rows else np.zeros(0, int)
    c = np.concatenate(cols) if cols else np.zeros(0, int)
    data = np.ones(len(r), dtype=np.float32)
    return sp.csr_matrix((data, (r, c)), shape=(pan_tilt.size, ground.size))


def cache_dir() -> Path:
    """Where coverage matrices are kept: $RCSIM_CACHE, else ~/.cache/rcsim."""
    root = os.environ.get("RCSIM_CACHE") or Path.home() / ".cache" / "rcsim"
    return Path(root) / "coverage"


def cached_coverage(cam: PTZCamera, pan_tilt: Grid, ground: Grid) -> sp.csr_matrix:
    """`coverage_matrix`, from the disk cache when the same numbers were computed before."""
    key = json.dumps([asdict(cam), asdict(pan_tilt), asdict(ground), 1], sort_keys=True)
    path = cache_dir() / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.npz"
    if path.is_file():
        try:
            return sp.load_npz(path).tocsr()
        except (OSError, ValueError):
            pass  # a torn file from an interrupted write: compute again
    b = coverage_matrix(cam, pan_tilt, ground)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    sp.save_npz(tmp, b)
    tmp.replace(path)
    return b
