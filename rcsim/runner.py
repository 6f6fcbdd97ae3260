"""The multi-rate loop: physics at its step, every task at its own period.

Task times are kept on the physics step grid as integers (the n-th firing of a task with
period p is at step round(n p / dt)), so rates need not divide each other, the average
rate is exact, and a run is a pure function of its inputs: deterministic given a seed.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from tqdm import tqdm


@dataclass
class Task:
    """A callback run every `period` seconds of simulated time, first at t = `offset`."""

    name: str
    period: float
    callback: Callable[[float], None]
    offset: float = 0.0  # s: a phase, e.g. a pipeline stage that waits for a latency
    fired: int = 0
    next_step: int = -1  # set from the offset by the loop


class MultiRateLoop:
    """Steps physics between task firings; tasks sharing a step run in the order given."""

    def __init__(self, step: Callable[[int], None], dt: float, tasks: list[Task]):
        for task in tasks:
            if task.period < dt:
                raise ValueError(
                    f"task {task.name!r}: period {task.period} s < physics step {dt} s"
                )
            if task.offset < 0:
                raise ValueError(f"task {task.name!r}: negative offset {task.offset} s")
        self._step = step
        self.dt = dt
        self.tasks = tasks
        self.steps = 0

    @property
    def time(self) -> float:
        return self.steps * self.dt

    def run(
        self, duration: float, progress: bool | None = None, check: Callable[[], None] | None = None
    ) -> None:
        """Advance `duration` seconds; a progress bar on stderr when it is a terminal.
        `check` runs between firings (it may raise to stop the run)."""
        for task in self.tasks:  # first firing of tasks new to the loop (appended ones too)
            if task.next_step < 0:
                task.next_step = max(self.steps, round(task.offset / self.dt))
        end = self.steps + round(duration / self.dt)
        show = sys.stderr.isatty() if progress is None else progress
        bar = tqdm(total=round(duration), unit="sim s", disable=not show, leave=False)
        shown = 0
        try:
            while True:
                nxt = min(t.next_step for t in self.tasks) if self.tasks else end
                if nxt > end:
                    self._step(end - self.steps)
                    self.steps = end
                    break
                if nxt > self.steps:
                    self._step(nxt - self.steps)
                    self.steps = nxt
                if check is not None:
                    check()
                t = self.time
                for task in self.tasks:
                    if task.next_step == self.steps:
                        task.callback(t)
                        task.fired += 1
                        task.next_step = round((task.offset + task.fired * task.period) / self.dt)
                if int(t) > shown:
                    bar.update(int(t) - shown)
                    shown = int(t)
        finally:
            bar.close()


class Pacer:
    """The simulated clock held to the wall clock (a real-time run): before each firing
    the loop waits until the firing's wall time is due; a firing already past due is
    behind by its lag, counted in 0.1-ms bins (a run of any length in bounded memory)."""

    BIN_MS = 0.1
    BINS = 10_000  # up to 1 s; later ones in the last bin

    def __init__(self, factor: float = 1.0):
        self.factor = factor
        self._origin: tuple[float, float] | None = None  # (wall, simulated) at the start
        self._bins = [0] * self.BINS
        self.firings = 0
        self.worst_s = 0.0
        self.slept_s = 0.0

    def __call__(self, t: float) -> None:
        now = time.perf_counter()
        if self._origin is None:
            self._origin = (now, t)
        due = self._origin[0] + (t - self._origin[1]) / self.factor
        lag = now - due
        if lag < 0:
            time.sleep(-lag)
            self.slept_s -= lag
            lag = 0.0
        self.firings += 1
        self.worst_s = max(self.worst_s, lag)
        self._bins[min(int(1e3 * lag / self.BIN_MS), self.BINS - 1)] += 1

    def _quantile_ms(self, q: float) -> float:
        need, seen = q * self.firings, 0
        for i, n in enumerate(self._bins):
            seen += n
            if seen >= need:
                return (i + 1) * self.BIN_MS  # the bin's upper edge: never flattering
        return self.BINS * self.BIN_MS

    def report(self) -> dict:
        """How well the run kept pace: each firing's lag behind its wall time (ms)."""
        return {
            "factor": self.factor,
            "firings": self.firings,
            "lag_ms": {
                "median": round(self._quantile_ms(0.5), 1) if self.firings else None,
                "p99": round(self._quantile_ms(0.99), 1) if self.firings else None,
                "max": round(1e3 * self.worst_s, 1),
            },
            "slept_s": round(self.slept_s, 3),
        }
