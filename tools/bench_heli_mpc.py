"""Benchmark of the helicopter LTI MPC: solve times per QP solver and horizon.

For N = 18 and N = 110 and each QP solver CasADi offers here, a set-point move on the
linear model (300 solves, warm-started), printing median, 99th percentile and max.
Bar (issue 3): median ≤ 0.5 ms, max ≤ 5 ms at N = 18 (the thesis' code needed up to
18 ms on average at N = 110). The LTV MPC and the hover scenario's real-time factor
are not built yet.

    python tools/bench_heli_mpc.py
"""

from __future__ import annotations

import json
import logging
import time

import numpy as np

from controllers.heli.model import NX, HeliParams, euler, hover_linearisation
from controllers.heli.mpc import LTIMPC, MPCConfig
from rcsim.paths import scenarios_dir

SOLVERS = ("qpoases", "daqp", "proxqp", "osqp")


def main() -> None:
    logging.basicConfig(level=logging.ERROR)
    p = HeliParams.from_mapping(json.loads((scenarios_dir() / "mcx2_identified.json").read_text()))
    A, B, c = euler(*hover_linearisation(p, 0.0), 0.02)
    ref = np.array([0.3, 0.3, 1.4, 0.0])
    print(
        f"{'N':>4s} {'solver':8s} {'median ms':>10s} {'p99 ms':>8s} {'max ms':>8s} "
        f"{'failures':>8s}  bar (N = 18): median <= 0.5, max <= 5"
    )
    for N in (18, 110):
        for solver in SOLVERS:
            mpc = LTIMPC(p, MPCConfig(horizon=N, solver=solver))
            x = np.zeros(NX)
            x[2] = 1.0
            times = []
            for _ in range(300):
                t0 = time.perf_counter()
                u = mpc.solve(x, ref)
                times.append(1e3 * (time.perf_counter() - t0))
                x = A @ x + B @ u + c
                x[8:11] -= 0.02 * p.ki * ref[:3]
            t = np.array(times)
            print(
                f"{N:4d} {solver:8s} {np.median(t):10.3f} {np.percentile(t, 99):8.2f} "
                f"{t.max():8.2f} {mpc.failures:8d}"
            )


if __name__ == "__main__":
    main()
