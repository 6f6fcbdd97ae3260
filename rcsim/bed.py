"""What every test bed shares: the run guard, the summary header, the headline.

A bed (robot bed, RCopterX, …) supplies its scene, its tasks on the multi-rate loop, its
results, its static recording and its blueprint; `Bed.run` owns the rest. A run ends in
one of three ways, each with a summary and a recording that opens:

- `completed`: the duration ran out;
- `interrupted`: Ctrl-C (SIGINT) or SIGTERM — what `timeout`, a CI cancel, `docker stop`
  and Slurm send — with `error` naming the signal;
- `failed`: an exception (a robot off the table, a crash, a NaN state), `error` naming
  it; the exception propagates after the summary is complete;
- `failsafe`: the duration ran out, but a failsafe fired on the way (a controller's
  results stopped coming for its `compute.failsafe_periods`, rcsim/devices/lab_pc.py),
  `error` naming the first; what the lab would have seen as a stopped robot, a held
  camera or a helicopter that lost its commands.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from typing import Any

from rcsim.record import Recorder
from rcsim.runner import MultiRateLoop, Pacer

SCHEMA_VERSION = 2  # of summary.json: 2 added testbed, description and schema_version


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so a run ends as Ctrl-C does."""


_pending: list[str] = []  # signals received (SIGTERM, SIGINT) and not yet acted on


def _interrupt(name: str) -> KeyboardInterrupt:
    return Terminated(f"signal {name}") if name == "SIGTERM" else KeyboardInterrupt()


def _raise_interrupt(signum, frame) -> None:
    # Remembered as well as raised: a raise inside a finaliser or a C call (a solver) is
    # lost or turned into another error; the loop's check, or the run's failure handler,
    # then ends the run as interrupted.
    name = signal.Signals(signum).name
    _pending.append(name)
    raise _interrupt(name)


def check_terminated() -> None:
    """Raise the interrupt of a SIGTERM or SIGINT whose raise was swallowed."""
    if _pending:
        raise _interrupt(_pending[-1])


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Within the block, SIGTERM raises `Terminated` and SIGINT `KeyboardInterrupt`, both
    remembered (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _pending.clear()
    previous = {
        sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGTERM, signal.SIGINT)
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def interruption(e: KeyboardInterrupt) -> str:
    """The `error` of an interrupted run: which signal ended it."""
    return "SIGTERM" if isinstance(e, Terminated) else "SIGINT (Ctrl-C)"


def header(scenario: Any, status: str, error: str | None, sim_time: float) -> dict:
    """The part every summary starts with (schema_version 2)."""
    return {
        "schema_version": SCHEMA_VERSION,
        "testbed": scenario.testbed,
        "scenario": scenario.name,
        "description": scenario.description,
        "seed": scenario.seed,
        "status": status,
        "error": error,
        "sim_time_s": round(sim_time, 6),
    }


class Bed:
    """A test bed's run: the loop, the guard, the summary. Subclasses set `self.loop` and
    supply `results`; the rest has defaults."""

    def __init__(self, scenario: Any, recorder: Recorder | None = None):
        self.scenario, self.recorder = scenario, recorder
        self.status: str = "not run"
        self.error: str | None = None
        self.wall_time = 0.0
        self.loop: MultiRateLoop | None = None
        # Controllers built by rcsim/user_code.py (shipped or the user's): their compute
        # time per call against their period goes to the summary's timing.
        self.timed: list = []
        # Each role's thread on the lab PC (rcsim/devices/lab_pc.py): when its results
        # take effect, their staleness, the failsafe.
        self.threads: list = []
        self.warmup_s = 0.0
        # A role served on the real-time clock paces the whole run at 1x wall clock.
        remote = getattr(scenario, "remote", None)
        links = [getattr(remote, f) for f in type(remote).model_fields] if remote else []
        links = [x for v in links for x in (v.values() if isinstance(v, dict) else [v])]
        realtime = any(link is not None and link.clock == "realtime" for link in links)
        self.pacer: Pacer | None = Pacer() if realtime else None

    def track(self, timed) -> None:
        """Report a timed controller (rcsim/user_code.py) in the summary, and record its
        compute time per call and its deadline misses."""
        self.timed.append(timed)
        if self.recorder is not None:
            timed.record(self.recorder, lambda: self.loop.time if self.loop else 0.0)

    def thread(self, thread):
        """Report a role's lab-PC thread (rcsim/devices/lab_pc.py) in the summary, and its
        late results and failsafes in the recording."""
        self.threads.append(thread)
        return thread

    def close_links(self) -> None:
        """Say bye to every controller in a process of its own (rcsim/remote_client.py)."""
        from rcsim.remote_client import RemoteController

        for timed in self.timed:
            if isinstance(timed._obj, RemoteController):
                timed._obj.close()

    def failsafes(self) -> list[str]:
        """Every failsafe that fired, as a reader names it (a bed adds its own)."""
        return [f"{th.label} at t = {a:.2f} s" for th in self.threads for a, _ in th.events]

    def warm_up(self) -> None:
        """Compile and load before the simulated clock starts: each role's `warm_up()`,
        where it has one (a numba kernel's compile, a solver's set-up), untimed."""
        start = time.perf_counter()
        for timed in self.timed:
            fn = getattr(timed, "warm_up", None)
            if callable(fn):
                fn()
        self.warmup_s = time.perf_counter() - start

    # -- what a bed supplies ------------------------------------------------------------
    def results(self) -> dict:
        """The figures of the run that do not depend on the wall clock."""
        raise NotImplementedError

    def timing(self) -> dict:
        """Wall-clock figures beyond the wall time and the real-time factor."""
        return {}

    def headline_figures(self, summary: dict) -> str:
        """The few figures of the summary a person reads first."""
        return ""

    def log_static(self) -> None:
        """The recording's static part (geometry, blueprint), logged before the run."""

    def close(self) -> None:
        """Release what the run holds (renderers)."""

    @property
    def sim_time(self) -> float:
        return self.loop.time if self.loop is not None else 0.0

    def advance(self, duration: float, progress: bool | None) -> None:
        self.loop.run(duration, progress, check=self._check)

    def _check(self) -> None:
        """Between the loop's firings: a swallowed signal raised; a real-time run paced."""
        check_terminated()
        if self.pacer is not None:
            self.pacer(self.loop.time)

    # -- what every bed shares -----------------------------------------------------------
    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        """Run the scenario; returns the summary (also when interrupted, with a status).
        A failure propagates after status and error are set."""
        duration = self.scenario.duration if duration is None else duration
        self.status, self.error = "completed", None
        start = time.perf_counter()
        try:
            with sigterm_as_interrupt():
                self.warm_up()
                start = time.perf_counter()  # the clock starts after the warm-up
                self.log_static()
                self.advance(duration, progress)
            fired = self.failsafes()
            if fired:
                self.status = "failsafe"
                self.error = f"failsafe fired {len(fired)}x, first: {fired[0]}"
        except KeyboardInterrupt as e:
            self.status, self.error = "interrupted", interruption(e)
        except Exception as e:
            if _pending:  # a signal's raise that C code (a solver) turned into this error
                self.status, self.error = "interrupted", interruption(_interrupt(_pending[-1]))
            else:
                self.status, self.error = "failed", f"{type(e).__name__}: {e}"
                raise
        finally:
            self.wall_time = time.perf_counter() - start
            for timed in self.timed:
                timed.flush()
            self._log_threads()
            self.close()
        try:
            return self.summary()
        finally:
            self.close_links()  # after the summary: it reads what the controllers report

    def _log_threads(self) -> None:
        """The threads' late results and failsafes on the recording's timeline."""
        if self.recorder is None or self.recorder._closed:
            return
        import rerun as rr

        for th in self.threads:
            entity = f"controllers/{th.role}" + (f"/{th.name}" if th.name else "") + "/events"
            for t, level, text in th.log:
                self.recorder.set_time(t)
                self.recorder.log(entity, rr.TextLog(text, level=level))
            th.log.clear()

    def compute_results(self) -> dict | None:
        """Each role's thread: calls, skipped requests, late and superseded results,
        stale frames, the longest staleness, failsafes (deterministic but under
        `compute: measured`)."""
        if not self.threads:
            return None
        c = getattr(self.scenario, "compute", None)
        return {
            "model": getattr(c, "model", "ideal"),
            "failsafe_periods": getattr(c, "failsafe_periods", None),
            "roles": [th.report() for th in self.threads],
        }

    def summary(self) -> dict:
        s, sim = self.scenario, self.sim_time
        timing = {
            "about": "wall-clock figures: the only part of a summary that varies between "
            "runs of the same seed",
            "wall_time_s": round(self.wall_time, 3),
            "real_time_factor": round(sim / self.wall_time, 2) if self.wall_time else None,
            "warmup_s": round(self.warmup_s, 3),
            **self.timing(),
            **({"pace": self.pacer.report()} if self.pacer else {}),
            **({"controllers": [c.times.report() for c in self.timed]} if self.timed else {}),
        }
        compute = self.compute_results()
        return {
            **header(s, self.status, self.error, sim),
            **self.results(),
            **({"compute": compute} if compute else {}),
            "timing": timing,
        }

    def headline(self) -> str:
        s = self.summary()
        rtf = s["timing"]["real_time_factor"]
        head = f"{s['scenario']}: {s['status']}, {s['sim_time_s']:.0f} s simulated"
        if s["status"] == "failsafe":
            head += f" ({s['error']})"
        head += f", real-time factor {rtf}" if rtf is not None else ""
        if "pace" in s["timing"]:
            head += f" (paced, lag p99 {s['timing']['pace']['lag_ms']['p99']} ms)"
        figures = self.headline_figures(s)
        head = f"{head}; {figures}" if figures else head
        model = getattr(getattr(self.scenario, "compute", None), "model", "ideal")
        slow = {c.times.cls: c.times for c in self.timed if c.times.misses}
        if slow and model != "measured":  # what the modelled time hides
            head += "; " + ", ".join(
                f"{cls} slower than its {t.deadline_ms:.0f}-ms period here in {t.misses} "
                f"calls, not felt under compute: {model} (try compute: measured)"
                for cls, t in slow.items()
            )
        return head
