"""Controllers too slow for the lab, to see a controller's time felt (docs/controllers.md,
"A controller's time"; tools/bench_timing.py): the shipped random walk and MPC flight
controller, each made slow by a sleep.

    planner: {python: ./docs/examples/slow_controllers.py:SlowRandomWalk, params: {...}}
"""

from __future__ import annotations

import time

from controllers.epuck.random_walk import RandomWalk
from controllers.heli.flight import MPCFlight


class SlowRandomWalk(RandomWalk):
    """The random walk, sleeping 4.5 s every fifth call (T_nav is 3.6 s)."""

    every, sleep_s = 5, 4.5

    def plan(self, poses, measurements=None, share: bool = False):
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls % self.every == 0:
            time.sleep(self.sleep_s)
        return super().plan(poses, measurements, share)


class SlowFlight(MPCFlight):
    """The shipped MPC flight controller, 30 ms a call more (its period is 20 ms)."""

    sleep_s = 0.030

    def step(self, pose, t):
        time.sleep(self.sleep_s)
        return super().step(pose, t)
