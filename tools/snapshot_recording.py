#!/usr/bin/env python3
"""Screenshots of a recording in the real Rerun web viewer, taken by headless Chromium.

    tools/snapshot_recording.py RUN/recording.rrd --at 60 --at 300 --out docs/img/x
    tools/snapshot_recording.py --scenario heli_formation --duration 40 --at 40 --out DIR
    tools/snapshot_recording.py --docs     # the screenshots in docs/recordings/

For each time t the recording's data up to t (static data kept) and the run's
blueprint.rbl are served on the loopback address (`rerun --serve-web`), opened in
Chromium, and captured once the viewer has drawn it and stopped changing: the viewer
follows a recording that has ended to its last instant, so the picture is what a person
sees with the time cursor at t, on the layout the bed ships (its blueprint). Writes
<out>/<name>_<t>s.png.

Needs Chromium from the system's packages and Playwright in the venv (the `dev` extra):
    apt-get install chromium        # Debian/Ubuntu; or set CHROMIUM=/path/to/chrome
Where either is missing the tool says so and exits with 77 (skipped).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIPPED = 77
# Chromium on a closed network, as root, without a GPU: the viewer draws with its software
# rasteriser (WebGL on SwiftShader); the background-networking flags keep Chromium from
# trying (and retrying) Google's hosts.
CHROMIUM_FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader",
]  # fmt: skip


def chromium() -> str | None:
    """The Chromium to drive: $CHROMIUM, else the system's."""
    for candidate in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if candidate and (path := shutil.which(candidate)):
            return path
    return None


def missing() -> str | None:
    """Why the tool cannot run here, or None."""
    if chromium() is None:
        return "no Chromium: install the system's (apt-get install chromium) or set CHROMIUM"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "no Playwright in this Python: pip install playwright (the dev extra has it)"
    return None


def rerun_cli() -> str:
    return str(Path(sys.executable).with_name("rerun"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def until(rrd: Path, t: float, folder: Path) -> Path:
    """The recording's data up to sim time t, its static data included, as a new .rrd
    (the same application and recording id, so the run's blueprint applies to it)."""
    import pyarrow as pa
    import pyarrow.compute as pc
    from rerun.chunk import Chunk, LazyChunkStream, RrdReader

    reader = RrdReader(rrd)
    entry = reader.recordings()[0]
    cut = round(t * 1e9)  # sim_time is a duration in ns

    def chunks():
        for chunk in reader.stream():
            if chunk.is_static or "sim_time" not in chunk.timeline_names:
                yield chunk
                continue
            batch = chunk.to_record_batch()
            keep = pc.less_equal(batch.column("sim_time").cast(pa.int64()), cut)
            kept = pc.sum(keep).as_py() or 0
            if kept == batch.num_rows:
                yield chunk
            elif kept:
                yield from Chunk.from_record_batch(batch.filter(keep))

    out = folder / f"until_{t:g}s.rrd"
    LazyChunkStream.from_iter(chunks()).write_rrd(
        out, application_id=entry.application_id, recording_id=entry.recording_id
    )
    return out


@contextlib.contextmanager
def served(*files: Path):
    """The web viewer and the recording (and its blueprint), on the loopback address;
    yields the page's URL."""
    web, grpc = free_port(), free_port()
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [rerun_cli(), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web),
         "--port", str(grpc), "--hide-welcome-screen", *map(str, files)],
        stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "RERUN_ANALYTICS": "0"},
        start_new_session=True,  # `rerun` is a wrapper: the viewer is its child, ended with it
    )  # fmt: skip
    try:
        deadline = time.time() + 30
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", web)) == 0:
                    break
            if proc.poll() is not None or time.time() > deadline:
                log.seek(0)
                raise RuntimeError(f"rerun --serve-web did not start:\n{log.read().decode()}")
            time.sleep(0.2)
        proxy = f"rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
        yield f"http://127.0.0.1:{web}/?url={proxy}"
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def capture(page, url: str, png: Path, settle: float, timeout: float) -> float:
    """Open url; write the first screenshot that equals the one `settle` s before it (the
    viewer has loaded the recording and drawn it). Returns the seconds it took."""
    t0 = time.time()
    page.goto(url)
    page.wait_for_selector("canvas", timeout=timeout * 1e3)
    time.sleep(settle)
    last = page.screenshot()
    while time.time() - t0 < timeout:
        time.sleep(settle)
        shot = page.screenshot()
        if shot == last:
            break
        last = shot
    else:
        print(f"  {png.name}: still changing after {timeout:.0f} s; taken anyway", file=sys.stderr)
    png.write_bytes(last)
    return time.time() - t0


def run_scenario(name: str, duration: float, folder: Path) -> Path:
    out = folder / f"run_{name}"
    cmd = [str(ROOT / "tools" / "rcsim"), "run", name, "--duration", str(duration),
           "--out", str(out), "--quiet"]  # fmt: skip
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return out / "recording.rrd"


# The docs' screenshots (--docs): (scenario, sim seconds run, times shot), into DOCS_DIR.
DOCS = [
    ("epuck_random_walk", 120.0, [120.0]),
    ("epuck_mcmc", 180.0, [180.0]),
    ("ptz_patrol_slp", 120.0, [120.0]),
    ("heli_circle_ltv", 20.0, [20.0]),
    ("heli_formation", 40.0, [40.0]),
]
DOCS_DIR = ROOT / "docs" / "recordings"


def shoot(browser, rrd: Path, times: list[float], out: Path, stem: str, args, folder: Path):
    """A screenshot of rrd at each time, on the run's layout."""
    # A part of the recording carries no blueprint: the run's blueprint.rbl
    # (record.Recorder) is the layout the full recording opens on.
    layout = [b for b in [rrd.with_name("blueprint.rbl")] if b.is_file()]
    if not layout:
        print("  no blueprint.rbl beside the recording: the viewer's default layout",
              file=sys.stderr)  # fmt: skip
    width, height = (int(v) for v in args.size.lower().split("x"))
    for t in times:
        png = out / f"{stem}_{t:g}s.png"
        page = browser.new_page(viewport={"width": width, "height": height})
        with served(until(rrd, t, folder), *layout) as url:
            took = capture(page, url, png, args.settle, args.timeout)
        page.close()
        print(f"{png}  ({took:.1f} s)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("recording", nargs="?", type=Path, help="a .rrd file")
    src.add_argument("--scenario", help="run this scenario first (rcsim run) and use its recording")
    src.add_argument("--docs", action="store_true", help="the docs' screenshots (DOCS)")
    ap.add_argument("--duration", type=float, default=60.0, help="with --scenario: sim seconds")
    ap.add_argument("--at", type=float, action="append",
                    help="sim time (s) of a screenshot; repeat for more")  # fmt: skip
    ap.add_argument("--out", type=Path, help="folder for the PNGs")
    ap.add_argument("--name", help="file name stem (default: the scenario's or the folder's)")
    ap.add_argument("--size", default="1600x900", help="the browser window, WxH pixels")
    ap.add_argument("--settle", type=float, default=2.0, help="s between compared screenshots")
    ap.add_argument("--timeout", type=float, default=120.0, help="s to wait for a viewer")
    args = ap.parse_args(argv)
    if not args.docs and (args.at is None or args.out is None):
        ap.error("--at and --out are needed (but with --docs)")
    if (why := missing()) is not None:
        print(f"snapshot_recording: skipped: {why}", file=sys.stderr)
        return SKIPPED
    if args.recording is not None and not args.recording.is_file():
        print(f"snapshot_recording: {args.recording}: no such recording", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        folder = Path(tmp)
        browser = p.chromium.launch(executable_path=chromium(), headless=True,
                                    args=CHROMIUM_FLAGS)  # fmt: skip
        try:
            if args.docs:
                DOCS_DIR.mkdir(exist_ok=True)
                for name, duration, times in DOCS:
                    rrd = run_scenario(name, duration, folder)
                    shoot(browser, rrd, times, DOCS_DIR, name, args, folder)
                return 0
            args.out.mkdir(parents=True, exist_ok=True)
            if args.scenario:
                rrd = run_scenario(args.scenario, args.duration, folder)
                stem = args.name or args.scenario
            else:
                rrd = args.recording
                stem = args.name or rrd.resolve().parent.name
            shoot(browser, rrd, args.at, args.out, stem, args, folder)
        finally:
            browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
