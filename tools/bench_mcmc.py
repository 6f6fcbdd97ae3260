"""Benchmark of the MCMC engine: vehicle-steps per second of Algorithm 3.1.

Algorithm 3.1 with process and measurement noise and histogram accumulation, on the AUV
case study (§3.4.1, random sources), vectorised over 500 runs × 5 vehicles, against the
named baseline of a plain per-vehicle Python loop (each vehicle a RobotPlanner, the same
chains) in the same run. Bar (issue 4): ≥ 10 million vehicle-steps/s on 2 cores, so that a
500-run × 5-vehicle × 5000 h study (T = 20 s: 900 000 steps) takes under 4 minutes.

    python tools/bench_mcmc.py [--steps 10000]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from controllers.mcmc.domains import Disc
from controllers.mcmc.engine import simulate, simulate_per_vehicle
from controllers.mcmc.fields import GaussianSources
from controllers.mcmc.samplers import MCMCParams, Sampler

W = np.array([0.3, 0.7, 0.9])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--vehicles", type=int, default=5)
    parser.add_argument("--steps", type=int, default=10000)
    parser.add_argument("--baseline-steps", type=int, default=200)
    args = parser.parse_args()
    dom = Disc(1000.0)
    sampler = Sampler(
        dom, MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)
    )

    def field(rg):
        return GaussianSources(dom.sample(rg, 3), W, 0.001)

    simulate(sampler, field, [0], 2, 10, seed=0, sigma_sens=0.05)  # compile (cached on disk)
    t0 = time.perf_counter()
    simulate(
        sampler, field, list(range(args.runs)), args.vehicles, args.steps, seed=0, sigma_sens=0.05
    )
    dt = time.perf_counter() - t0
    rate = args.runs * args.vehicles * args.steps / dt
    t0 = time.perf_counter()
    simulate_per_vehicle(
        sampler, field, 0, args.vehicles, args.baseline_steps, seed=0, sigma_sens=0.05
    )
    base = args.vehicles * args.baseline_steps / (time.perf_counter() - t0)
    study = 500 * 5 * 900_000 / rate
    verdict = "meets" if rate >= 10e6 else "MISSES"
    print(f"threads: {os.environ.get('NUMBA_NUM_THREADS', os.cpu_count())}")
    print(
        f"vectorised engine  {rate / 1e6:8.2f} M vehicle-steps/s "
        f"({args.runs} runs x {args.vehicles} vehicles x {args.steps} steps in {dt:.1f} s; "
        f"bar 10 M: {verdict})"
    )
    print(
        f"per-vehicle Python {base / 1e6:8.4f} M vehicle-steps/s (baseline): "
        f"{rate / base:.0f}x slower than the engine"
    )
    print(f"a 500 x 5 x 5000 h study (900 000 steps) at this rate: {study / 60:.1f} min")


if __name__ == "__main__":
    main()
