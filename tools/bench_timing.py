"""A controller's time, felt: the issue's slow controllers against the shipped ones.

1. The robot bed (epuck_random_walk, `lab`, 60 s): the random walk, and the same walk
   sleeping 4.5 s every fifth call (T_nav = 3.6 s; docs/examples/slow_controllers.py),
   under `compute: ideal` (its time counted, not felt: the old behaviour) and `measured`
   (× 1.0 and × the default lab-PC ratio). Printed: the robots' final distance from the
   fast run's, late results, failsafes, status.
2. RCopterX (heli_hover_lti, `lab`, 20 s): the shipped MPC and the same MPC 30 ms a call
   slower (its period 20 ms), under `lab` and `measured`: status, RMS, late results,
   skipped poses, failsafes.
3. A controller in its own process (rcsim/remote.py): a planner call's round trip on
   loopback through the shipped path, beside the same call in process; epuck_mcmc's
   planner and heli_hover_lti's flight controller served by `rcsim controller serve`,
   lockstep, beside the in-process runs; heli_hover_lti's on the real-time clock (its
   pace: each firing's lag behind the wall clock) beside lockstep.
4. epuck_mcmc's first run with an empty numba cache (a fresh clone's): the warm-up before
   the clock, the planner's longest call, deadline misses, the real-time factor, beside
   a second run (cache warm) as the baseline.

    python tools/bench_timing.py [--quick]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from rcsim.beds import build_bed
from rcsim.config import load_scenario

SLOW = "docs/examples/slow_controllers.py"


def robot(duration: float) -> None:
    base = load_scenario("epuck_random_walk")
    walk = {"python": f"{SLOW}:SlowRandomWalk", "params": base.random_walk.model_dump(mode="json")}
    cases = [
        ("shipped walk, ideal compute", {}),
        ("slow walk, ideal compute", {"planner": walk, "compute": {"model": "ideal"}}),
        ("slow walk, measured x1.0", {"planner": walk,
                                      "compute": {"model": "measured", "speed_ratio": 1.0}}),
        ("slow walk, measured x2.5", {"planner": walk, "compute": {"model": "measured"}}),
    ]  # fmt: skip
    print(f"\n## robot bed: epuck_random_walk ({duration:.0f} s, realism lab)\n")
    print("| case | status | final distance from the fast run (cm, max) | late | skipped "
          "| failsafe | longest staleness (s) | wall (s) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    ref = None
    for label, over in cases:
        over = {"duration": duration, "compute": {"model": "ideal"}, **over}
        bed = build_bed(load_scenario("epuck_random_walk", over))
        s = bed.run(progress=False)
        poses = bed.world.poses()
        ref = poses if ref is None else ref
        d = 100 * np.hypot(*(poses[:, :2] - ref[:, :2]).T).max()
        (p,) = [r for r in s["compute"]["roles"] if r["role"] == "planner"]
        print(f"| {label} | {s['status']} | {d:.2f} | {p['late_results']} | "
              f"{p['skipped_requests']} | {p['failsafe_events']} | "
              f"{p['longest_staleness_ms'] / 1e3:.2f} | "
              f"{s['timing']['wall_time_s']:.1f} |")  # fmt: skip


def heli(duration: float) -> None:
    from rcsim.beds.heli.spec import flight_spec

    base = load_scenario("heli_hover_lti", {"realism": "lab"})
    slow = {"python": f"{SLOW}:SlowFlight", "params": flight_spec(base).params}
    cases = [
        ("shipped MPC, lab", {}),
        ("slow MPC, lab", {"controller": {"user": slow}}),
        ("shipped MPC, measured x2.5", {"compute": {"model": "measured"}}),
        ("slow MPC, measured x1.0",
         {"controller": {"user": slow}, "compute": {"model": "measured", "speed_ratio": 1.0}}),
        ("slow MPC, measured x2.5",
         {"controller": {"user": slow}, "compute": {"model": "measured"}}),
    ]  # fmt: skip
    print(f"\n## RCopterX: heli_hover_lti ({duration:.0f} s, realism lab)\n")
    print("| case | status | RMS x / y / z (cm) | late | skipped poses | watchdog | receiver "
          "failsafe | error |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for label, over in cases:
        over = {"duration": duration, "realism": "lab", **over}
        bed = build_bed(load_scenario("heli_hover_lti", over))
        try:
            s = bed.run(progress=False)
        except Exception:
            s = bed.summary()
        r = s.get("rms_cm", {})
        (p,) = s["compute"]["roles"]
        print(f"| {label} | {s['status']} | {r.get('x')} / {r.get('y')} / {r.get('z')} | "
              f"{p['late_results']} | {p['skipped_requests']} | {p['failsafe_events']} | "
              f"{s.get('receiver_failsafes')} | {s['error'] or ''} |")  # fmt: skip


def first_run(duration: float) -> None:
    print(f"\n## epuck_mcmc, {duration:.0f} s: an empty numba cache, then a warm one\n")
    print("| run | warm-up (s) | planner max call (ms) | deadline misses | real-time factor |")
    print("|---|---|---|---|---|")
    code = (
        "import json, sys; from rcsim.beds import build_bed; from rcsim.config import "
        f"load_scenario; s = build_bed(load_scenario('epuck_mcmc', {{'duration': {duration}}}))"
        ".run(progress=False); print(json.dumps(s['timing']))"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("empty cache (a fresh clone)", "warm cache (baseline)"):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                 text=True, check=True).stdout  # fmt: skip
            t = json.loads(out.strip().splitlines()[-1])
            (p,) = [c for c in t["controllers"] if c["role"] == "planner"]
            print(f"| {label} | {t['warmup_s']} | {p['max_ms']} | {p['deadline_misses']} | "
                  f"{t['real_time_factor']} |")  # fmt: skip


def out_of_process(duration: float) -> None:
    """epuck_mcmc's planner and heli_hover_lti's flight controller in their own process,
    lockstep, beside the in-process run: the summary's equality, the call's time here
    (round trip included), the real-time factor."""
    print(f"\n## a controller in its own process (Zenoh on loopback, lockstep, {duration:.0f} s)\n")
    print("| scenario | summary equal | call mean / p99 (ms): in process | out of process | "
          "real-time factor: in process | out of process |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    cases = [
        ("epuck_mcmc", "controllers.epuck.mcmc_planner:MCMCPlanner", "planner",
         {"perception": False}),
        ("heli_hover_lti", "controllers.heli.flight:MPCFlight", "flight_controller", {}),
    ]  # fmt: skip
    for port, (name, spec, role, extra) in enumerate(cases, start=7491):
        base = {"duration": duration, **extra}
        here = build_bed(load_scenario(name, base)).run(progress=False)
        server = subprocess.Popen(
            [sys.executable, "-m", "rcsim.cli", "controller", "serve", spec, "--role", role,
             "--listen", f"tcp/127.0.0.1:{port}"], stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            link = {"connect": f"tcp/127.0.0.1:{port}", "timeout_s": 60.0}
            there = build_bed(load_scenario(name, {**base, "remote": {role: link}})).run(
                progress=False
            )
        finally:
            server.wait(timeout=30)
        th, tt = here.pop("timing"), there.pop("timing")
        (ch,) = [c for c in th["controllers"] if c["role"] == role]
        (ct,) = [c for c in tt["controllers"] if c["role"] == role]
        print(f"| {name} | {here == there} | {ch['mean_ms']} / {ch['p99_ms']} | "
              f"{ct['mean_ms']} / {ct['p99_ms']} | {th['real_time_factor']} | "
              f"{tt['real_time_factor']} |")  # fmt: skip


def real_time(duration: float) -> None:
    """heli_hover_lti's flight controller in its own process on the real-time clock: how
    well the run keeps pace (each firing's lag behind its wall time), the round trip as
    the call's compute time, and what it does to the flight beside the lockstep run."""
    print(f"\n## the real-time clock (heli_hover_lti, {duration:.0f} s, controller out of "
          "process)\n")  # fmt: skip
    print("| clock | status | wall (s) | lag median / p99 / max (ms) | call's time mean / p95 "
          "(ms) | stale frames | RMS x / y / z (cm) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    spec = "controllers.heli.flight:MPCFlight"
    for port, clock in enumerate(("lockstep", "realtime"), start=7493):
        server = subprocess.Popen(
            [sys.executable, "-m", "rcsim.cli", "controller", "serve", spec, "--role",
             "flight_controller", "--listen", f"tcp/127.0.0.1:{port}"], stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            link = {"connect": f"tcp/127.0.0.1:{port}", "timeout_s": 60.0, "clock": clock}
            over = {"duration": duration, "remote": {"flight_controller": link}}
            s = build_bed(load_scenario("heli_hover_lti", over)).run(progress=False)
        finally:
            server.wait(timeout=30)
        pace = s["timing"].get("pace")
        lag = "—" if pace is None else "{median} / {p99} / {max}".format(**pace["lag_ms"])
        (role,) = s["compute"]["roles"]
        c = role["compute_ms"]
        call = f"{c['mean']} / {c['p95']}" if c else "0 (lab model: " + s["compute"]["model"] + ")"
        rms = " / ".join(f"{s['rms_cm'][k]:.2f}" for k in "xyz")
        print(f"| {clock} | {s['status']} | {s['timing']['wall_time_s']} | {lag} | {call} | "
              f"{role['stale_frames']}/{role['frames']} | {rms} |")  # fmt: skip


ECHO = """
import numpy as np


class Echo:
    \"\"\"A planner that answers with the poses it was sent: the link's cost alone.\"\"\"

    def __init__(self, config, context):
        pass

    def plan(self, poses, measurements, share=False):
        return poses
"""


def round_trip(calls: int = 3000) -> None:
    """A call's round trip on loopback through the shipped path (RemoteController to
    `rcsim controller serve`, a planner that echoes its poses: seven robots' poses and
    measurements out, the poses back), beside the same call in process: median and p99."""
    from types import SimpleNamespace

    from controllers.common.roles import RobotBedContext
    from rcsim.remote_client import RemoteController

    where = "tcp/127.0.0.1:7499"
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "echo.py")
        with open(path, "w") as f:
            f.write(ECHO)
        server = subprocess.Popen(
            [sys.executable, "-m", "rcsim.cli", "controller", "serve", f"{path}:Echo",
             "--role", "planner", "--listen", where, "--key", "rcsim/echo"],
            stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            link = SimpleNamespace(connect=where, key="rcsim/echo", timeout_s=30.0)
            n = 7
            context = RobotBedContext(n, (-1.5, 1.5, -1.25, 1.25), 3.6, 0, np.zeros((n, 3)),
                                      0.075, 0.1, 0.1, 0.05, 0.01, 1.0, 0.1)  # fmt: skip
            remote = RemoteController(link, "planner", {}, context, "bench")
            poses, measured = np.random.default_rng(0).random((n, 3)), np.full(n, 0.5)
            local = __import__("types").ModuleType("echo")
            exec(ECHO, local.__dict__)
            here = local.Echo(None, context)
            figures = {}
            for label, target in (("in process", here), ("out of process", remote)):
                times = []
                for _ in range(calls):
                    t0 = time.perf_counter()
                    back = target.plan(poses, measured)
                    times.append(1e3 * (time.perf_counter() - t0))
                assert np.array_equal(back, poses)
                times.sort()
                figures[label] = (times[calls // 2], times[int(0.99 * calls)])
            remote.close()
            server.wait(timeout=30)
        finally:
            if server.poll() is None:
                server.kill()
    print(f"\nround trip of a planner call (7 poses) on loopback ({calls} calls), median / p99:")
    for label, (median, p99) in figures.items():
        print(f"  {label}: {median:.3f} / {p99:.3f} ms")
    print(f"  the link's cost: {figures['out of process'][0] - figures['in process'][0]:.3f} ms")


def main() -> None:
    quick = "--quick" in sys.argv
    round_trip()
    out_of_process(20.0 if quick else 60.0)
    real_time(20.0 if quick else 60.0)
    robot(30.0 if quick else 60.0)
    heli(10.0 if quick else 20.0)
    first_run(30.0 if quick else 120.0)


if __name__ == "__main__":
    main()
