"""AuRoPaS' maps and the SLP coverage study (thesis §5.4.2, Figs. 5.6–5.9) as PNGs.

The importance map and the best achievable coverage (Fig. 5.6), the weighted-propensity
guidance maps (5.7), the SLP's attained distributions over `--runs` runs of `--steps`
steps after `--burn-in` per camera (5.8), run through rcsim's engines (this machine or
Ray), and the coverage they achieve (5.9). Prints the figures' numbers.

    .venv/bin/python tools/auropas_figures.py --runs 25 --steps 50000 --out docs/auropas
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from controllers.ptz.guidance import coverage, coverage_distance
from rcsim.beds.auropas.maps import PatrolMaps, slp_histogram
from rcsim.config import load_scenario
from rcsim.engines import engine
from rcsim.world import platform_geometry


def ground_image(ax, values, maps: PatrolMaps, title: str) -> None:
    n1, n2 = maps.ground.shape
    (x0, y0), (x1, y1) = maps.ground.lo, maps.ground.hi
    im = ax.imshow(values.reshape(n1, n2).T, origin="lower", extent=(x0, x1, y0, y1))
    ax.set(title=title, xlabel="x (m)", ylabel="y (m)")
    plt.colorbar(im, ax=ax, shrink=0.8)


def pan_tilt_image(ax, values, grid, title: str) -> None:
    lo, hi = np.degrees(grid.lo), np.degrees(grid.hi)
    im = ax.imshow(values.reshape(grid.shape).T, origin="lower", aspect="auto",
                   extent=(lo[0], hi[0], lo[1], hi[1]))  # fmt: skip
    ax.set(title=title, xlabel="pan (deg)", ylabel="tilt (deg)")
    plt.colorbar(im, ax=ax, shrink=0.8)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenario", default="ptz_patrol_slp")
    ap.add_argument("--runs", type=int, default=25)
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--burn-in", type=int, default=10_000)
    ap.add_argument("--engine", choices=("local", "ray"), default="local")
    ap.add_argument("--address")
    ap.add_argument("--out", type=Path, default=Path("docs/auropas"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    s = load_scenario(args.scenario)
    maps = PatrolMaps(s, platform_geometry().search_bounds)
    names = [r.name for r in s.rigs]

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ground_image(ax[0], maps.importance, maps, "importance map I")
    best = coverage(maps.B, maps.xi)
    ground_image(ax[1], best, maps, "coverage of the guidance maps (best achievable)")
    fig.tight_layout()
    fig.savefig(args.out / "fig_5_6_importance_and_best_coverage.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, len(names), figsize=(5.5 * len(names), 4))
    for a, name, xi, grid in zip(np.atleast_1d(ax), names, maps.xi, maps.grids, strict=True):
        pan_tilt_image(a, xi, grid, f"guidance map ξ ({name}, propensity)")
    fig.tight_layout()
    fig.savefig(args.out / "fig_5_7_guidance_maps.png", dpi=110)
    plt.close(fig)

    tasks = [(args.scenario, c, r, args.steps, args.burn_in)
             for c in range(len(names)) for r in range(args.runs)]  # fmt: skip
    t0 = time.perf_counter()
    hist = [np.zeros(g.size) for g in maps.grids]
    for (_, c, _, _, _), h in engine(args.engine, slp_histogram, args.address).map(tasks):
        hist[c] += h
    wall = time.perf_counter() - t0
    attained = [h / h.sum() for h in hist]
    fig, ax = plt.subplots(1, len(names), figsize=(5.5 * len(names), 4))
    for a, name, p, grid in zip(np.atleast_1d(ax), names, attained, maps.grids, strict=True):
        pan_tilt_image(a, p, grid, f"SLP attained distribution ({name})")
    fig.tight_layout()
    fig.savefig(args.out / "fig_5_8_slp_attained.png", dpi=110)
    plt.close(fig)

    achieved = coverage(maps.B, attained)
    fig, ax = plt.subplots(figsize=(6, 4))
    ground_image(ax, achieved, maps, "coverage achieved by the SLP")
    fig.tight_layout()
    fig.savefig(args.out / "fig_5_9_slp_coverage.png", dpi=110)
    plt.close(fig)

    print(f"{args.scenario}: {args.runs} runs x {args.steps} steps after {args.burn_in} per "
          f"camera, {wall:.1f} s on the {args.engine} engine")  # fmt: skip
    for name, p, xi in zip(names, attained, maps.xi, strict=True):
        print(f"  {name}: correlation(attained, ξ) = {np.corrcoef(p, xi)[0, 1]:.3f}, "
              f"TVD = {0.5 * np.abs(p - xi).sum():.3f}")  # fmt: skip
    d = maps.distance
    print(f"  ‖π − αI‖∞: propensity {d['fine_grid']['propensity']:.4f}, LP "
          f"{d['fine_grid'].get('lp')} (fine grid); on the LP's grid: {d['lp_grid']}")  # fmt: skip
    print(f"  SLP's achieved coverage: ‖π − αI‖∞ = {coverage_distance(achieved, maps.goal):.4f}")
    print(f"  PNGs in {args.out}")


if __name__ == "__main__":
    main()
