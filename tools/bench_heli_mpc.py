"""Benchmark of the helicopter MPCs: solve times per formulation, QP solver and horizon.

For N = 18 and N = 110: the LTI MPC (hover model, DARE terminal cost) condensed on each
dense QP solver and stage-wise on HPIPM and OSQP, driving a set-point move on the linear
model; the LTV MPC (stage-wise on HPIPM and OSQP; condensed each step on qpOASES)
tracking a pirouette on the nonlinear model (6.5). Each: 300 warm solves after the
controller is built (and, for the condensed LTI, primed); median, 99th percentile, max.
Then the real-time factor of the hover scenario (heli_hover_lti, 60 s, MPC in the loop,
recording off) against the same run under a PD hover controller of a few microseconds a
call (HoverPD): the baseline is the plant and links alone.

Bars (issue 3): median ≤ 0.5 ms and max ≤ 5 ms at N = 18 (the thesis' code needed up to
18 ms on average at N = 110 on its lab PC); the hover scenario ≥ 10× real time.

    python tools/bench_heli_mpc.py [--quick]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as rcsim sets it: see rcsim/__init__.py

import json
import logging
import sys
import time

import numpy as np

from controllers.heli.ltv import LTVMPC, CondensedLTVMPC, SparseLTIMPC, ltv_config
from controllers.heli.model import NX, HeliParams, dynamics, euler, hover_linearisation
from controllers.heli.mpc import LTIMPC, MPCConfig
from controllers.heli.trajectory import periodic
from rcsim.beds.heli.bed import HeliBed
from rcsim.config import load_scenario
from rcsim.paths import scenarios_dir

CONDENSED = ("qpoases", "daqp", "proxqp", "osqp")
STAGE_WISE = ("hpipm", "osqp")


def lti_times(mpc, p, steps: int) -> np.ndarray:
    A, B, c = euler(*hover_linearisation(p, 0.0), 0.02)
    ref = np.array([0.3, 0.3, 1.4, 0.0])
    x = np.zeros(NX)
    x[2] = 1.0
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        u = mpc.solve(x, ref)
        times.append(1e3 * (time.perf_counter() - t0))
        x = A @ x + B @ u + c
        x[8:11] -= 0.02 * p.ki * ref[:3]
    return np.array(times)


def ltv_times(mpc, p, steps: int) -> np.ndarray:
    traj = periodic("pirouette", (0, 0, 1), 0.5, 6.0, 2.0, 1.5, 0.02, start_time=0.5)
    f = dynamics(p)
    x = np.zeros(NX)
    x[:4] = traj.w[0]
    times = []
    for k in range(steps):
        xr, ur = traj.window(p, k * 0.02, mpc.c.horizon)
        t0 = time.perf_counter()
        u = mpc.solve(x, xr, ur)
        times.append(1e3 * (time.perf_counter() - t0))
        x = x + 0.02 * np.array(f(x, u, xr[0, :3])).ravel()
    return np.array(times)


def row(kind: str, form: str, N: int, solver: str, t: np.ndarray, failures: int) -> None:
    print(
        f"{kind:4s} {form:10s} {N:4d} {solver:8s} {np.median(t):10.3f} "
        f"{np.percentile(t, 99):8.2f} {t.max():8.2f} {failures:8d}"
    )


class HoverPD:
    """The baseline's controller: a PD on the pose through the model's gains (6.5), a few
    microseconds a call, that keeps the helicopter in the air (the hover input held open
    loop drifts it into a wall within seconds, and the run stops)."""

    def __init__(self, p: HeliParams, setpoint: np.ndarray, period: float):
        self.p, self.w, self.dt = p, np.asarray(setpoint, dtype=float), period
        self.last: np.ndarray | None = None

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        e = self.w - pose
        e[3] = (e[3] + np.pi) % (2 * np.pi) - np.pi
        de = np.zeros(4) if self.last is None else (e - self.last) / self.dt
        self.last = e
        a = 2.0 * e + 2.5 * de  # world accelerations asked (m/s², rad/s²)
        c, s = np.cos(pose[3]), np.sin(pose[3])
        p = self.p
        return np.array([(c * a[0] + s * a[1]) / p.bx, (-s * a[0] + c * a[1]) / p.by,
                         (a[2] + 9.81) / p.bz, a[3] / p.bpsi])  # fmt: skip


def hover_rtf(seconds: float, with_mpc: bool) -> float:
    s = load_scenario("heli_hover_lti")
    bed = HeliBed(s)
    if not with_mpc:
        craft = bed.craft[0]
        pd = HoverPD(bed.craft[0].controller.p, s.reference.points[0][1:], 1.0 / s.vicon.rate)
        craft.controller = pd
    t0 = time.perf_counter()
    bed.loop.run(seconds, False)
    wall = time.perf_counter() - t0
    err = bed.craft[0].pose()[:3] - np.asarray(s.reference.points[0][1:4])
    print(f"  hover {'MPC' if with_mpc else 'PD baseline'}: {seconds:.0f} s flown, "
          f"{100 * np.linalg.norm(err):.1f} cm from the set point at the end")  # fmt: skip
    return seconds / wall


def main() -> None:
    quick = "--quick" in sys.argv
    logging.basicConfig(level=logging.ERROR)
    p = HeliParams.from_mapping(json.loads((scenarios_dir() / "mcx2_identified.json").read_text()))
    steps = 100 if quick else 300
    print(
        f"{'kind':4s} {'form':10s} {'N':>4s} {'solver':8s} {'median ms':>10s} {'p99 ms':>8s} "
        f"{'max ms':>8s} {'failures':>8s}  bar (N = 18): median <= 0.5, max <= 5"
    )
    for N in (18, 110):
        for solver in CONDENSED:
            if N == 110 and solver != "qpoases" and quick:
                continue
            mpc = LTIMPC(p, MPCConfig(horizon=N, solver=solver))
            row("lti", "condensed", N, solver, lti_times(mpc, p, steps), mpc.failures)
        for solver in STAGE_WISE:
            mpc = SparseLTIMPC(p, MPCConfig(horizon=N, solver=solver))
            row("lti", "stage-wise", N, solver, lti_times(mpc, p, steps), mpc.failures)
        for solver in STAGE_WISE:
            mpc = LTVMPC(p, ltv_config(horizon=N, solver=solver))
            row("ltv", "stage-wise", N, solver, ltv_times(mpc, p, steps), mpc.failures)
        mpc = CondensedLTVMPC(p, ltv_config(horizon=N, solver="qpoases"))
        row("ltv", "condensed", N, "qpoases", ltv_times(mpc, p, steps), mpc.failures)
    seconds = 20.0 if quick else 60.0
    base = hover_rtf(seconds, with_mpc=False)
    rtf = hover_rtf(seconds, with_mpc=True)
    print(
        f"\nheli_hover_lti, {seconds:.0f} s, recording off: real-time factor {rtf:.1f} with the "
        f"MPC in the loop (bar >= 10), {base:.1f} for the plant and links alone (baseline)"
    )


if __name__ == "__main__":
    main()
