"""AuRoPaS camera-control figures against their bars (issue 9), on this machine.

- coverage matrices for 470² ground cells × 60 × 45 pan-tilt cells, both cameras: cold
  (≤ 30 s) and from the disk cache (≤ 1 s);
- the pan-tilt MPC (5.5): median (≤ 1 ms) and max (≤ 10 ms) solve over an RLP patrol,
  against the baseline of the same SOCP rebuilt from scratch every solve;
- `--patrol`: the shipped 900-s RLP patrol as `rcsim run` makes it, recording on, under
  `ideal` (the baseline) and `lab` (the rigs' imperfections, the robot bed's): real-time
  factors (bar 5×) and their ratio, measured in the same run.

    .venv/bin/python tools/bench_ptz.py [--patrol]
"""

from __future__ import annotations

import math
import tempfile
import time

import clarabel
import numpy as np

from controllers.ptz.camera import PTZCamera
from controllers.ptz.coverage import Grid, cached_coverage
from controllers.ptz.mpc import PanTiltMPC, PanTiltMPCConfig
from controllers.ptz.patrol import RLP

SENSOR = (0.0032, 0.0024)
CAMS = [
    PTZCamera((-3.2, 0.0), 0.0, 2.5, 0.124, (0.1485, -0.0275, 0.02), 0.0297, SENSOR),
    PTZCamera((0.0, -2.875), math.pi / 2, 2.5, 0.125, (-0.01, 0.0437, 0.0917), 0.0448, SENSOR),
]
GROUND = Grid((-1.2, -0.875), (1.2, 0.875), (470, 470))
ZS = [Grid((-0.45, 0.40), (0.45, 0.85), (60, 45)), Grid((-0.6, 0.35), (0.6, 0.75), (60, 45))]


def coverage_bench() -> None:
    import os

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["RCSIM_CACHE"] = tmp
        t0 = time.perf_counter()
        cold = [cached_coverage(c, z, GROUND) for c, z in zip(CAMS, ZS, strict=True)]
        t_cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        warm = [cached_coverage(c, z, GROUND) for c, z in zip(CAMS, ZS, strict=True)]
        t_warm = time.perf_counter() - t0
    nnz = [b.nnz for b in cold]
    assert all((a != b).nnz == 0 for a, b in zip(cold, warm, strict=True))
    print(f"coverage 470² x 60 x 45, two cameras: cold {t_cold:.2f} s (bar 30), "
          f"cached {t_warm:.2f} s (bar 1); nonzeros {nnz}")  # fmt: skip


def mpc_bench(steps: int = 2000) -> None:
    c = PanTiltMPCConfig()
    mpc = PanTiltMPC(c)
    targets = np.radians([[0.0, 35.0], [15.0, 45.0], [-12.0, 30.0], [5.0, 25.0]])
    rlp = RLP(targets, [5, 3, 3, 1], c.horizon, (c.b_pan, c.b_tilt), np.random.default_rng(0))
    z = targets[0].copy()
    rebuilt = []
    for _ in range(steps):
        window = rlp.references(mpc.plan_z)
        u = mpc.solve(z, window)
        # Baseline: the same problem handed to a new solver each time.
        q, b = mpc._vectors(np.degrees(z), np.degrees(window))
        t0 = time.perf_counter()
        clarabel.DefaultSolver(mpc.P, q, mpc.A, b, mpc.cones, mpc.settings).solve()
        rebuilt.append(1e3 * (time.perf_counter() - t0))
        z = z + u * c.period
    t = np.array(mpc.solve_ms)
    print(f"pan-tilt MPC N = {c.horizon}, {steps} solves: median {np.median(t):.3f} ms "
          f"(bar 1), p99 {np.percentile(t, 99):.3f}, max {t.max():.3f} ms (bar 10), "
          f"failures {mpc.failures}, targets reached {rlp.switches}; baseline rebuilt each "
          f"solve: median {np.median(rebuilt):.3f} ms")  # fmt: skip


def patrol_bench() -> None:
    from bench_robot_bed import recorded_run

    from rcsim.config import load_scenario

    rtf = {}
    for realism in ("ideal", "lab"):
        scenario = load_scenario("ptz_patrol_rlp", {"realism": realism})
        rtf[realism], mb, headline = recorded_run(scenario, scenario.duration)
        print(f"ptz_patrol_rlp {scenario.duration:.0f} s, {realism}, recording on: "
              f"real-time factor {rtf[realism]:.2f}x (bar 5x), recording {mb:.0f} MB; "
              f"{headline}")  # fmt: skip
    print(f"lab / ideal real-time factor: {rtf['lab'] / rtf['ideal']:.2f}")


if __name__ == "__main__":
    import sys

    coverage_bench()
    mpc_bench()
    if "--patrol" in sys.argv[1:]:
        patrol_bench()
