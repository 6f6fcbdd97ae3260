"""Algorithm 3.1 and its extensions against a greedy climber where the field has a strong
local maximum beside the global one (issue 33, part 2; scenarios/epuck_mcmc_local_trap.yaml,
docs/examples/epuck_greedy_local_trap.yaml).

Both on point vehicles, so many runs are cheap and the planners alone differ:
- the samplers (3.1, 4.1 VV, 4.2 NH, 4.4 sharing) through the MCMC engine, the robot bed's
  twin (rcsim/robot_mcmc_study.py): its sampler, clearance, field and histogram;
- the greedy climber, the scenario's own class and params, each robot placed exactly at
  the reference it is given a period (T_nav) before; starts uniform on X at least 15 cm
  apart (the bed's rule), headings uniform; ȳ = clip(C, 0, 1) as on the bed.

Printed, per planner, at each time: the median κ (8 × 6 bins) with its 95 % bootstrap
interval over runs, ξ(κ ≤ 5 %) with its interval, and where the runs' histograms put
their heaviest bin: on the global maximum's, on the local one's, elsewhere.

`--bed DIR …` prints the same row for the bed's runs (the run summaries in each folder,
e.g. `rcsim sweep robot_mcmc_local_trap`'s bed/base and `rcsim sweep
docs/examples/epuck_greedy_local_trap.yaml --runs 11`'s): κ at the summary's minutes,
and the heaviest of the summed 24 × 17 bins' place (within 20 cm of a maximum).

    python tools/local_trap.py [--runs 200] [--greedy-runs 50] [--minutes 5,10,30]
    python tools/local_trap.py --bed DIR [DIR …] [--minutes 5,10,30]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import rcsim  # noqa: F401
from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.metrics import bin_index, bootstrap_interval, kappa_at, kappa_tied
from rcsim.beds.robot.bed import planner_spec
from rcsim.beds.robot.field import bed_field, bed_sampler
from rcsim.config import load_scenario
from rcsim.user_code import load
from rcsim.world import platform_geometry

SCENARIO = "epuck_mcmc_local_trap"
GREEDY = "docs/examples/epuck_greedy_local_trap.yaml"
SAMPLERS = {  # the extensions as the shipped epuck_mcmc_* scenarios set them
    "Alg. 3.1": {},
    "Alg. 4.1 (VV)": {"mcmc": {"variable_speed": {}}},
    "Alg. 4.2 (NH)": {"mcmc": {"bias": {}}},
    "Alg. 4.4 (NH, sharing)": {"mcmc": {"bias": {}, "share_best": True}},
}
GRID = (8, 6)
START_GAP = 0.15  # m between random starts (robots.min_separation)


def sampler_runs(overrides: dict, runs: int, minutes, seed: int) -> tuple[np.ndarray, list]:
    """κ (runs, times) and the final histograms of the twin of `SCENARIO` + overrides."""
    sc = load_scenario(SCENARIO, overrides)
    bounds = platform_geometry().search_bounds
    period = sc.navigation.T_nav
    cps = np.array([round(m * 60.0 / period) for m in minutes], dtype=np.int64)
    res = simulate(
        bed_sampler(sc.mcmc, period, bounds),
        lambda rg: bed_field(sc.field, bounds, rg),
        list(range(runs)),
        Mission(sc.robots.count, int(cps[-1]), seed, sc.field.sensor_sigma, GRID, cps),
    )
    return np.array([r.kappa for r in res]), [r.final for r in res]


def climber(sc, poses: np.ndarray, seed: int):
    """The scenario's own planner class and params, built for point robots at `poses`."""
    cls, config = load(planner_spec(sc), "planner", "planner")
    bounds = platform_geometry().search_bounds
    context = SimpleNamespace(search_bounds=bounds, seed=seed, starts=poses.copy(),
                              period=sc.navigation.T_nav)  # fmt: skip
    return cls(config, context)


def greedy_runs(runs: int, minutes, seed: int) -> tuple[np.ndarray, list]:
    """κ (runs, times) and the final histograms of the greedy climber (module doc)."""
    sc = load_scenario(GREEDY)
    bounds = platform_geometry().search_bounds
    period, n = sc.navigation.T_nav, sc.robots.count
    steps = [round(m * 60.0 / period) for m in minutes]
    ks, finals, in_x = [], [], np.ones(GRID[0] * GRID[1], dtype=bool)
    for run in range(runs):
        rng = np.random.default_rng([seed, run])
        field = bed_field(sc.field, bounds, rng)
        targets = bin_index(field.maxima(), bounds, GRID)
        starts: list[np.ndarray] = []
        while len(starts) < n:
            p = rng.uniform((bounds[0], bounds[2]), (bounds[1], bounds[3]))
            if all(np.hypot(*(p - q)) >= START_GAP for q in starts):
                starts.append(p)
        poses = np.column_stack([starts, rng.uniform(-np.pi, np.pi, n)])
        planner = climber(sc, poses, seed + run)
        counts = np.zeros(GRID[0] * GRID[1], dtype=np.int64)
        row = []
        for k in range(1, steps[-1] + 1):
            poses = np.asarray(planner.plan(poses, np.minimum(field(poses[:, :2]), 1.0)))
            np.add.at(counts, bin_index(poses[:, :2], bounds, GRID), 1)  # x_1, x_2, …
            if k in steps:
                row.append(float(kappa_tied(counts, targets, 1.0, len(counts), in_x)))
        ks.append(row)
        finals.append(counts)
    return np.array(ks), finals


def top_bins(finals: list, field) -> tuple[float, float]:
    """The shares of runs whose heaviest bin holds the global maximum, the local one."""
    bounds = platform_geometry().search_bounds
    glob, local = bin_index(field.positions, bounds, GRID)
    top = np.array([int(np.argmax(h)) for h in finals])
    return float(np.mean(top == glob)), float(np.mean(top == local))


def kappa_cells(k: np.ndarray, minutes) -> list[str]:
    """Per time: the median κ over runs [95 %]; ξ(κ ≤ 5 %) [95 %]."""
    cells = []
    for j, _ in enumerate(minutes):
        med = kappa_at(k[:, j], 0.5)
        lo, hi = bootstrap_interval(k[:, j], "kappa_at", xi=0.5)
        hit = k[:, j] <= 0.05
        slo, shi = bootstrap_interval(hit.astype(float))
        cells.append(f"{med:.2f} [{lo:.2f}, {hi:.2f}]; {hit.mean():.0%} [{slo:.0%}, {shi:.0%}]")
    return cells


def row(name: str, k: np.ndarray, finals: list, field, minutes) -> str:
    cells = kappa_cells(k, minutes)
    g, loc = top_bins(finals, field)
    return f"| {name} ({len(k)} runs) | " + " | ".join(cells) + f" | {g:.0%} / {loc:.0%} |"


def bed_row(folder: Path, field, minutes) -> str:
    """The row of the bed's runs in `folder` (their summaries, `*.json`)."""
    runs = [json.loads(p.read_text()) for p in sorted(folder.rglob("*.json"))]
    runs = [r for r in runs if isinstance(r, dict) and "field" in r]
    k = np.array([[r["field"]["kappa_at_min"][f"{m:04.1f}"] for m in minutes] for r in runs])
    cells = kappa_cells(k, minutes)
    xmin, xmax, ymin, ymax = platform_geometry().search_bounds
    tops = []
    for r in runs:
        nx, ny = r["field"]["histogram"]["bins"]
        i = int(np.argmax(r["field"]["histogram"]["counts"]))
        tops.append(((xmin + (i // ny + 0.5) * (xmax - xmin) / nx),
                     (ymin + (i % ny + 0.5) * (ymax - ymin) / ny)))  # fmt: skip
    near = np.hypot(*(np.array(tops)[:, None] - field.positions[None]).transpose(2, 0, 1))
    g, loc = np.mean(near[:, 0] < 0.2), np.mean(near[:, 1] < 0.2)
    return f"| {folder} ({len(k)} bed runs) | " + " | ".join(cells) + f" | {g:.0%} / {loc:.0%} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="runs of each sampler")
    ap.add_argument("--greedy-runs", type=int, default=50)
    ap.add_argument("--minutes", default="5,10,30")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bed", nargs="+", type=Path, help="folders of bed run summaries")
    args = ap.parse_args()
    minutes = [float(m) for m in args.minutes.split(",")]
    sc = load_scenario(SCENARIO)
    field = bed_field(sc.field, platform_geometry().search_bounds, np.random.default_rng(0))
    if args.bed:
        for folder in args.bed:
            print(bed_row(folder, field, minutes))
        return
    print(f"field {SCENARIO}: peaks {np.round(field(field.positions), 3).tolist()} at "
          f"{np.round(field.positions, 3).tolist()} m")  # fmt: skip
    heads = " | ".join(f"{m:g} min: median κ [95 %]; ξ(κ ≤ 5 %) [95 %]" for m in minutes)
    print(f"| planner | {heads} | heaviest bin on the global / local maximum |")
    print("|---|" + "---|" * len(minutes) + "---|")
    for name, over in SAMPLERS.items():
        start = time.perf_counter()
        k, finals = sampler_runs(over, args.runs, minutes, args.seed)
        took = f" <!-- {time.perf_counter() - start:.0f} s -->"
        print(row(name, k, finals, field, minutes) + took, flush=True)
    start = time.perf_counter()
    k, finals = greedy_runs(args.greedy_runs, minutes, args.seed)
    print(row("greedy climber", k, finals, field, minutes)
          + f" <!-- {time.perf_counter() - start:.0f} s -->", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
