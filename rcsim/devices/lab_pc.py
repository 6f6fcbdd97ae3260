"""The lab PC's computation in the loop: a command reaches the helicopter when its solve ends.

One thread per helicopter, as on the lab PC: a pose that arrives while the last solve still
runs is skipped. A solve takes `instant` no time (the clean bed), its `measured` wall time
here times `scale` (the lab PC's speed against this machine; not reproducible run to run),
or a `modelled` seeded lognormal of a stated mean and spread (the thesis' 18 ms at
N = 110, §6.5.4). Each DSM2 frame carries the newest command that is ready; until a new
one is, the frames carry the last applied plan's next inputs (the MPC's predicted
sequence), or hold the last command when there is none. A solve past the deadline is cut
off there, its command never sent, and counted as a miss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rcsim.record import stats


@dataclass(frozen=True)
class ComputeConfig:
    model: str = "instant"  # instant | measured | modelled
    mean_ms: float = 0.0  # modelled
    std_ms: float = 0.0  # modelled
    scale: float = 1.0  # measured: lab PC time per second here
    deadline_ms: float = 20.0  # from the pose's arrival


class LabPC:
    """One helicopter's controller thread on the lab PC: when each command is ready."""

    def __init__(self, config: ComputeConfig, rng: np.random.Generator):
        self.c, self.rng = config, rng
        if config.model == "modelled" and config.mean_ms > 0:
            # A lognormal of mean m and standard deviation s.
            var = math.log1p((config.std_ms / config.mean_ms) ** 2)
            self._mu, self._sigma = math.log(config.mean_ms) - var / 2, math.sqrt(var)
        self.busy_until = -math.inf
        # Commands solved and not yet sent: (ready at, u, plan), oldest first.
        self.pending: list[tuple[float, np.ndarray, np.ndarray | None]] = []
        self.plan: np.ndarray | None = None  # inputs of the last applied plan, from its first
        self.plan_step = 0
        self.compute_ms: list[float] = []
        self.misses = self.skipped = self.from_plan = 0

    @property
    def instant(self) -> bool:
        return self.c.model == "instant"

    def free(self, t: float) -> bool:
        """Whether a pose arriving at t can be solved now (else it is skipped)."""
        if t + 1e-9 < self.busy_until:
            self.skipped += 1
            return False
        return True

    def solved(self, t: float, u: np.ndarray, plan: np.ndarray | None, wall_s: float) -> None:
        """A solve began at t (the pose's arrival) and gave u, with the plan behind it."""
        c = self.c
        if c.model == "instant":
            ms = 0.0
        elif c.model == "measured":
            ms = 1e3 * wall_s * c.scale
        else:
            ms = 0.0 if c.mean_ms == 0 else float(self.rng.lognormal(self._mu, self._sigma))
        self.compute_ms.append(ms)
        if ms > c.deadline_ms:
            self.misses += 1
            self.busy_until = t + 1e-3 * c.deadline_ms
            return
        self.busy_until = t + 1e-3 * ms
        self.pending.append((t + 1e-3 * ms, np.asarray(u, dtype=float),
                             None if plan is None else np.array(plan, dtype=float)))  # fmt: skip

    def frame(self, t: float, last: np.ndarray) -> np.ndarray:
        """The command a DSM2 frame leaving at t carries (`last`: the one it carried last)."""
        ready = [p for p in self.pending if p[0] <= t + 1e-9]
        if ready:  # the newest ready one; older ones it supersedes are never sent
            _, u, self.plan = ready[-1]
            self.pending = [p for p in self.pending if p[0] > t + 1e-9]
            self.plan_step = 0
            return u
        if self.instant:
            return last
        self.from_plan += 1
        self.plan_step += 1
        if self.plan is not None and self.plan_step < len(self.plan):
            return self.plan[self.plan_step].copy()
        return last

    def report(self) -> dict:
        return {
            "compute": self.c.model,
            "deadline_ms": self.c.deadline_ms,
            "compute_ms": stats(self.compute_ms),
            "deadline_misses": self.misses,
            "poses_skipped": self.skipped,
            "frames_from_plan": self.from_plan,
        }
