"""Benchmark of the MCMC engine: vehicle-steps per second of Algorithm 3.1.

Algorithm 3.1 with process and measurement noise and histogram accumulation, on the AUV
case study (§3.4.1, random sources), vectorised over 500 runs × 5 vehicles, against the
named baseline of a plain per-vehicle Python loop (each vehicle a RobotPlanner, the same
chains) in the same run. Bar (issue 13): ≥ 25 million vehicle-steps/s on 2 cores (issue 4's
was 10 M), so that a 500-run × 5-vehicle × 5000 h study (T = 20 s: 900 000 steps) takes
about 1.5 minutes. The default 40 000 steps (222 h) make the per-run set-up (streams,
fields, κ) what it is in a study, a few per cent; `tools/reproduce_mcmc.py --full 3.14`
times the shipped study at full length.
Then VMCMC-NH-VV (Alg. 4.3): the tiled compiled loop against the dense exact regression;
bar: the 100-run × 5-vehicle × 200 h study in under 30 minutes.

    python tools/bench_mcmc.py [--steps 10000]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from controllers.mcmc.domains import Disc
from controllers.mcmc.engine import Mission, simulate, simulate_per_vehicle
from controllers.mcmc.fields import GaussianSources
from controllers.mcmc.samplers import MCMCParams, Sampler

W = np.array([0.3, 0.7, 0.9])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--vehicles", type=int, default=5)
    parser.add_argument("--steps", type=int, default=40000)
    parser.add_argument("--baseline-steps", type=int, default=200)
    parser.add_argument("--no-vmcmc", dest="vmcmc", action="store_false")
    parser.add_argument("--vmcmc-hours", type=float, default=200.0)
    args = parser.parse_args()
    dom = Disc(1000.0)
    sampler = Sampler(
        dom, MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)
    )

    def field(rg):
        return GaussianSources(dom.sample(rg, 3), W, 0.001)

    simulate(sampler, field, [0], Mission(2, 10, seed=0, sigma_sens=0.05))  # compile (cached)
    t0 = time.perf_counter()
    simulate(sampler, field, list(range(args.runs)), Mission(args.vehicles, args.steps, 0, 0.05))
    dt = time.perf_counter() - t0
    rate = args.runs * args.vehicles * args.steps / dt
    t0 = time.perf_counter()
    simulate_per_vehicle(sampler, field, 0, Mission(args.vehicles, args.baseline_steps, 0, 0.05))
    base = args.vehicles * args.baseline_steps / (time.perf_counter() - t0)
    study = 500 * 5 * 900_000 / rate
    verdict = "meets" if rate >= 25e6 else "MISSES"
    print(f"threads: {os.environ.get('NUMBA_NUM_THREADS', os.cpu_count())}")
    print(
        f"vectorised engine  {rate / 1e6:8.2f} M vehicle-steps/s "
        f"({args.runs} runs x {args.vehicles} vehicles x {args.steps} steps in {dt:.1f} s; "
        f"bar 25 M: {verdict})"
    )
    print(
        f"per-vehicle Python {base / 1e6:8.4f} M vehicle-steps/s (baseline): "
        f"{rate / base:.0f}x slower than the engine"
    )
    print(f"a 500 x 5 x 5000 h study (900 000 steps) at this rate: {study / 60:.1f} min")
    if args.vmcmc:
        bench_vmcmc(dom, args.vmcmc_hours)


def bench_vmcmc(dom, hours: float) -> None:
    """VMCMC-NH-VV (§4.3.4): the tiled, compiled loop against the dense exact reference."""
    from concurrent.futures import ThreadPoolExecutor

    from controllers.mcmc.local_regression import tile_layout
    from controllers.mcmc.regression import RBFBasis, grid_centres
    from controllers.mcmc.samplers import HeadingBias, SpeedProposal
    from controllers.mcmc.vmcmc import VirtualParams, simulate_vmcmc, simulate_vmcmc_fast

    s = Sampler(
        dom,
        MCMCParams(1.5, 20.0, 3.0, 300.0, 0.15, 0.0101),
        speed=SpeedProposal(0.2, 0.05, 0.9),
        bias=HeadingBias(np.deg2rad(45.0)),
        share=True,
    )

    def field(rg):
        return GaussianSources(dom.sample(rg, 3), W, 0.001)

    vp = VirtualParams()
    steps = round(hours * 3600 / 20.0)
    layout = tile_layout(dom, 2052, 25.0, tile=200.0, margin=100.0)
    simulate_vmcmc_fast(s, layout, vp, field, 0, Mission(5, 10, 0, 0.05))  # compile
    workers = os.cpu_count() or 1
    t0 = time.perf_counter()
    with ThreadPoolExecutor(workers) as pool:
        res = list(
            pool.map(
                lambda r: simulate_vmcmc_fast(s, layout, vp, field, r, Mission(5, steps, 0, 0.05)),
                range(workers),
            )
        )
    fast = (time.perf_counter() - t0) / workers
    dense_steps = 100
    basis = RBFBasis(grid_centres(dom, 2052), 25.0)
    t0 = time.perf_counter()
    simulate_vmcmc(s, basis, vp, field, 0, Mission(5, dense_steps, 0, 0.05))
    dense = (time.perf_counter() - t0) / dense_steps * steps
    gain = np.mean([r.sample_gain for r in res])
    print(f"VMCMC-NH-VV, 5 vehicles, {hours:g} h ({steps} steps), M = {basis.size} bases:")
    print(
        f"  tiled compiled loop   {fast:8.1f} s a run ({workers} runs at once); "
        f"sample gain {gain:.1f}"
    )
    print(
        f"  dense reference       {dense:8.0f} s a run (baseline, from {dense_steps} steps): "
        f"{dense / fast:.0f}x slower"
    )
    print(
        f"  the 100-run study: {100 * fast / 60:.1f} min (bar 30 min); dense: "
        f"{100 * dense / 3600:.1f} h"
    )


if __name__ == "__main__":
    main()
