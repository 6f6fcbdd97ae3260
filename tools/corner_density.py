#!/usr/bin/env python3
"""Where a chain's density piles up in a non-disc domain: Algorithm 3.1 with the AUV
study's parameters over a flat field (C ≈ 0 everywhere, so its target is uniform on X
and a vehicle turns only with α ≈ δ/(1+δ) or at the border: long straight runs) on a
rectangle with and without its border function, and on the disc for reference.

Prints, for each, the density of the four corner squares (side 10 % of the shorter side),
of the edge strips (the outer 10 %) and of the rest against the uniform density of X,
from the pooled histogram of every run; a uniform sampler gives 1.00 for all three.

    python tools/corner_density.py [--runs 20] [--hours 2000]
"""

from __future__ import annotations

import argparse

import numpy as np

from controllers.mcmc.domains import Disc, Rectangle
from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.fields import GaussianSources
from controllers.mcmc.samplers import MCMCParams, Sampler

PARAMS = MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)


def density(dom, runs: int, steps: int, bins: tuple[int, int]) -> np.ndarray:
    """Pooled visits per bin over uniform: (bx, by), 1 on average over X's bins."""
    sampler = Sampler(dom, PARAMS)

    def field(rg):
        return GaussianSources(dom.sample(rg, 1), np.array([1e-9]), 0.001)  # C ≈ 0: flat

    res = simulate(sampler, field, list(range(runs)), Mission(5, steps, 0, 0.0, bins))
    h = np.sum([r.final for r in res], axis=0).reshape(bins).astype(float)
    xmin, xmax, ymin, ymax = dom.bounds
    cx = xmin + (np.arange(bins[0]) + 0.5) / bins[0] * (xmax - xmin)
    cy = ymin + (np.arange(bins[1]) + 0.5) / bins[1] * (ymax - ymin)
    inside = dom.contains(np.stack(np.meshgrid(cx, cy, indexing="ij"), -1))
    return np.where(inside, h / h[inside].mean(), np.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--hours", type=float, default=1000.0)
    args = ap.parse_args()
    steps = round(args.hours * 3600 / PARAMS.period)
    bins = (50, 40)
    print(f"{args.runs} runs x 5 vehicles x {args.hours:g} h, a flat field (uniform target)")
    print(f"{'domain':28s} {'corners':>8s} {'edges':>8s} {'middle':>8s}")
    for name, dom in (
        ("rectangle 2000 x 1600 m", Rectangle(-1000, 1000, -800, 800)),
        ("rectangle, border on", Rectangle(-1000, 1000, -800, 800, border=True)),
    ):
        d = density(dom, args.runs, steps, bins)
        k = 4  # 10 % of the 40 bins of the shorter side
        corner = np.concatenate([d[:k, :k], d[:k, -k:], d[-k:, :k], d[-k:, -k:]], axis=None)
        edge = np.ones(bins, dtype=bool)
        edge[k:-k, k:-k] = False
        mid = d[k:-k, k:-k]
        print(f"{name:28s} {np.nanmean(corner):8.2f} {np.nanmean(d[edge]):8.2f} "
              f"{np.nanmean(mid):8.2f}")  # fmt: skip
    d = density(Disc(1000.0), args.runs, steps, (50, 50))
    r = np.hypot(*np.meshgrid(np.linspace(-980, 980, 50), np.linspace(-980, 980, 50)))
    ring = (r > 900) & (r < 1000)
    print(f"{'disc 1000 m (outer 10 %)':28s} {'':8s} {np.nanmean(d[ring]):8.2f} "
          f"{np.nanmean(d[r < 900]):8.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
