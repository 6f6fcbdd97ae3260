"""Benchmark of the robot test bed: real-time factors and render frame rate.

Prints, in one run:
- the real-time factor of the default scenario physics-only (ground-truth poses to the
  PC, nothing rendered) and with the full perception loop, and where the loop's time goes;
- frames/s of the global eye at the scenario's resolution, against the baseline of the
  same scene rendered the MuJoCo default way (a shadow-casting light, 4x multisampling).
- the perception loop with `realism: ideal` and `lab`, for 6 and 20 robots.
The lab profile processes its frames in two worker processes (rcsim/devices/frame_process.py):
the per-task breakdown shows the main process only.
Bars (issue 2): physics-only ≥ 50x, full perception loop ≥ 10x real time on 2 cores;
(issue 12) with `lab`: 6 robots ≥ 10x, 20 robots ≥ 4x.

    python tools/bench_robot_bed.py [--duration 120]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import rcsim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from rcsim.beds import build_bed
from rcsim.config import load_scenario
from rcsim.devices.camera import RenderedCamera
from rcsim.record import Recorder
from rcsim.world import GLOBAL_EYE


def timed_run(scenario, duration: float) -> tuple[float, dict[str, float]]:
    bed = build_bed(scenario)
    spent: dict[str, float] = {"physics": 0.0}
    for task in bed.loop.tasks:
        spent[task.name] = 0.0

        def wrap(cb, name=task.name):
            def run(t):
                t0 = time.perf_counter()
                cb(t)
                spent[name] += time.perf_counter() - t0

            return run

        task.callback = wrap(task.callback)
    step = bed.loop._step

    def physics(n):
        t0 = time.perf_counter()
        step(n)
        spent["physics"] += time.perf_counter() - t0

    bed.loop._step = physics
    summary = bed.run(duration, progress=False)
    return summary["timing"]["real_time_factor"], spent


def recorded_run(scenario, duration: float) -> tuple[float, float, str]:
    """Real-time factor and recording size (MB) of a run as `rcsim run` makes it."""
    with tempfile.TemporaryDirectory() as tmp:
        rec = Recorder(Path(tmp), scenario.name)
        try:
            bed = build_bed(scenario, rec)
            summary = bed.run(duration, progress=False)
        finally:
            rec.close()
        size = (Path(tmp) / "recording.rrd").stat().st_size / 1e6
    return summary["timing"]["real_time_factor"], size, bed.headline()


def render_fps(scenario, frames: int = 200) -> tuple[float, float]:
    bed = build_bed(scenario.model_copy(update={"perception": False}))
    w, h = scenario.camera.width, scenario.camera.height
    model = bed.world.model

    def fps() -> float:
        cam = RenderedCamera(model, GLOBAL_EYE, w, h)
        cam.capture(bed.world.data)
        t0 = time.perf_counter()
        for _ in range(frames):
            cam.capture(bed.world.data)
        dt = time.perf_counter() - t0
        cam.close()
        return frames / dt

    ours = fps()
    saved = (
        model.light_castshadow.copy(),
        model.vis.quality.offsamples,
        model.vis.quality.shadowsize,
    )
    model.light_castshadow[:] = 1
    model.vis.quality.offsamples, model.vis.quality.shadowsize = 4, 4096
    baseline = fps()
    model.light_castshadow[:], model.vis.quality.offsamples, model.vis.quality.shadowsize = saved
    return ours, baseline


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="epuck_random_walk")
    parser.add_argument("--duration", type=float, default=120.0, help="s of sim time per run")
    parser.add_argument(
        "--full", action="store_true", help="also the full-length run with its recording"
    )
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    if args.full:
        for s in (scenario, load_scenario("epuck_random_walk")):
            rtf, mb, line = recorded_run(s, scenario.duration)
            print(f"full run {s.name:18s} {scenario.duration:.0f} s, recording on: real-time "
                  f"factor {rtf:6.2f}x (bar 10x), recording {mb:.0f} MB")  # fmt: skip
            print(f"  {line}")
    print(
        f"scenario {scenario.name}: {scenario.robots.count} robots, camera "
        f"{scenario.camera.width}x{scenario.camera.height} @ {scenario.camera.fps} Hz, "
        f"{args.duration:.0f} s simulated per run"
    )
    for label, perception, bar in (("physics only", False, 50), ("perception loop", True, 10)):
        rtf, spent = timed_run(
            scenario.model_copy(update={"perception": perception}), args.duration
        )
        verdict = "meets" if rtf >= bar else "MISSES"
        parts = ", ".join(f"{k} {1e3 * v / args.duration:.1f}" for k, v in spent.items() if v)
        print(f"{label:16s} real-time factor {rtf:7.1f}x  (bar {bar}x: {verdict})")
        print(f"{'':16s} ms of wall time per simulated s: {parts}")
    # Issue 12's bars: with the lab's imperfections, 6 robots ≥ 10x and 20 robots ≥ 4x, both
    # profiles measured (the ideal one is the baseline of the same run).
    for robots, bar in ((6, 10), (20, 4)):
        for realism in ("ideal", "lab"):
            s = load_scenario(args.scenario, {"realism": realism})
            s = s.model_copy(update={"robots": s.robots.model_copy(update={"count": robots})})
            rtf, _ = timed_run(s, args.duration)
            verdict = (
                ""
                if realism == "ideal"
                else f" (bar {bar}x: {'meets' if rtf >= bar else 'MISSES'})"
            )
            print(
                f"{robots:2d} robots, realism {realism:5s}: real-time factor {rtf:6.1f}x{verdict}"
            )
    ours, baseline = render_fps(scenario)
    print(
        f"render {scenario.camera.width}x{scenario.camera.height}: {ours:6.1f} frames/s "
        f"({1e3 / ours:.2f} ms); baseline with shadow + 4x MSAA: {baseline:6.1f} frames/s "
        f"({1e3 / baseline:.2f} ms): {ours / baseline:.1f}x faster"
    )
    print(f"numpy {np.__version__}")


if __name__ == "__main__":
    main()
