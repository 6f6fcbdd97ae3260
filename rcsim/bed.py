"""What every test bed shares: the run guard, the summary header, the headline.

A bed (robot bed, RCopterX, …) supplies its scene, its tasks on the multi-rate loop, its
results, its static recording and its blueprint; `Bed.run` owns the rest. A run ends in
one of three ways, each with a summary and a recording that opens:

- `completed`: the duration ran out;
- `interrupted`: Ctrl-C (SIGINT) or SIGTERM — what `timeout`, a CI cancel, `docker stop`
  and Slurm send — with `error` naming the signal;
- `failed`: an exception (a robot off the table, a crash, a NaN state), `error` naming
  it; the exception propagates after the summary is complete.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from typing import Any

from rcsim.record import Recorder
from rcsim.runner import MultiRateLoop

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

    def track(self, timed) -> None:
        """Report a timed controller (rcsim/user_code.py) in the summary, and record its
        compute time per call and its deadline misses."""
        self.timed.append(timed)
        if self.recorder is not None:
            timed.record(self.recorder, lambda: self.loop.time if self.loop else 0.0)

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
        self.loop.run(duration, progress, check=check_terminated)

    # -- what every bed shares -----------------------------------------------------------
    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        """Run the scenario; returns the summary (also when interrupted, with a status).
        A failure propagates after status and error are set."""
        duration = self.scenario.duration if duration is None else duration
        start = time.perf_counter()
        self.status, self.error = "completed", None
        try:
            with sigterm_as_interrupt():
                self.log_static()
                self.advance(duration, progress)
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
            self.close()
        return self.summary()

    def summary(self) -> dict:
        s, sim = self.scenario, self.sim_time
        timing = {
            "about": "wall-clock figures: the only part of a summary that varies between "
            "runs of the same seed",
            "wall_time_s": round(self.wall_time, 3),
            "real_time_factor": round(sim / self.wall_time, 2) if self.wall_time else None,
            **self.timing(),
            **({"controllers": [c.times.report() for c in self.timed]} if self.timed else {}),
        }
        return {**header(s, self.status, self.error, sim), **self.results(), "timing": timing}

    def headline(self) -> str:
        s = self.summary()
        rtf = s["timing"]["real_time_factor"]
        head = f"{s['scenario']}: {s['status']}, {s['sim_time_s']:.0f} s simulated"
        head += f", real-time factor {rtf}" if rtf is not None else ""
        figures = self.headline_figures(s)
        return f"{head}; {figures}" if figures else head
