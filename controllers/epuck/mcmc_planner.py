"""MCMC high level of the robot bed: Algorithm 3.1 and its extensions on e-pucks (§4.5.2–4.5.3).

Every T_s each robot's chain takes its measured pose x_k and the field measured there (the
step start's measurement, as Alg. 3.1 orders it, SPEC §1) and issues the reference pose
(x_{k+1}, θ_{k+1}): x_{k+1} = x_k + v T e(θ_k) straight ahead, θ_{k+1} drawn by the MCMC
library's kernel (controllers/mcmc/kernel.py) from the robot's own planner stream, so a
robot draws exactly what the point-vehicle engine draws for it. The onboard follower
drives the Dubins path there (navigation.py).

§4.5.2's changes are the kernel's: the rectangle with the discontinuous acceptance at its
border (a heading whose next-next position leaves Xn forces the turn), and the
admissible headings (3.15) restricted by the other robots — a heading is admissible only
if the next segment, x_{k+1} → x_{k+2}, keeps `clearance` from every other robot's
committed segment of that period (robots planned earlier this round: their next
segment; the others: their next reference, standing), and a kept heading that would
come that close forces the proposal to be accepted. A robot with no admissible heading
keeps θ_k, drives to x_{k+1} and waits there one period, turning on the spot when it
finds a heading again (counted: `cornered`).

The separation these rules guarantee, and the least T_s the turn limits allow, follow
from v̄T, u1_min, u2_max and the Dubins geometry (`transition_time`, `path_deviation`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from controllers.epuck.dubins import shortest_path
from controllers.epuck.navigation import min_travel_time
from controllers.mcmc import kernel as K
from controllers.mcmc.samplers import Sampler
from controllers.mcmc.streams import PLANNER, states

# End headings tried for the worst case of a transition (0.5° apart, π among them).
HEADINGS = 721


@functools.lru_cache(maxsize=64)
def transition_time(step: float, radius: float, v_straight: float, v_arc: float) -> float:
    """Least period in which the robot can drive from any reference pose to the next: the
    worst over end headings of the fastest Dubins path from (0, 0, 0) to (step, 0, ψ)
    (the next position lies straight ahead, x_{k+1} = x_k + v̄T e(θ_k)); the worst case is
    the opposing heading, ψ = π (§4.5.3: "about 3 s", T_s = 3.6 s chosen)."""
    return max(
        min_travel_time(shortest_path(np.zeros(3), np.array([step, 0.0, psi]), radius),
                        v_straight, v_arc)
        for psi in np.linspace(-np.pi, np.pi, HEADINGS)
    )  # fmt: skip


@functools.lru_cache(maxsize=64)
def path_deviation(step: float, radius: float) -> float:
    """Farthest a robot's Dubins path to the next reference strays from the segment
    x_k → x_{k+1} the clearance rule checks, over the end headings (the opposing one
    loops 2ρ beside it). Swept sets, not times: along the path the follower runs ahead of
    the nominal motion (straights fast, arcs at u1_min), which an equal-time check would
    have to allow for (about 11 cm at the thesis' values)."""
    worst = 0.0
    for psi in np.linspace(0.0, np.pi, 181):
        path = shortest_path(np.zeros(3), np.array([step, 0.0, psi]), radius)
        p = path.sample(0.002)[:, :2]
        along = np.clip(p[:, 0], 0.0, step)
        worst = max(worst, float(np.max(np.hypot(p[:, 0] - along, p[:, 1]))))
    return worst


@dataclass(frozen=True)
class Separation:
    """What §4.5.3's design choices imply for a group: the least T_s, how far a robot strays
    from its checked segment, and the distance kept between robot centres."""

    min_period: float  # s, `transition_time`
    deviation: float  # m, `path_deviation`
    clearance: float  # m, between checked segments of one period
    tracking: float  # m, the bound on a robot's distance from its own Dubins path
    guaranteed: float  # m, clearance − 2 (deviation + tracking): least centre distance


def separation(
    step: float,
    clearance: float | None,
    radius: float,
    v_straight: float,
    v_arc: float,
    tracking: float = 0.0,
    diameter: float = 0.0,
) -> Separation:
    """§4.5.3's figures for a step v̄T, a clearance between checked segments and the
    followers' Dubins radius and speeds, for robots that stay within `tracking` of their
    Dubins paths.

    Without a clearance of its own the design takes the step (§4.5.3: the step length
    "guarantees a minimal separation"), or more where that would not keep `diameter`
    between two robots each `tracking` off its path: diameter + 2 (deviation + tracking).
    """
    dev = path_deviation(step, radius)
    if clearance is None:
        clearance = max(step, diameter + 2.0 * (dev + tracking))
    return Separation(
        transition_time(step, radius, v_straight, v_arc), dev, clearance, tracking,
        clearance - 2.0 * (dev + tracking),
    )  # fmt: skip


@dataclass
class Chain:
    """One robot's chain: heading, speed, best measurement, a wait flag, its stream."""

    theta: float
    speed: float
    best: tuple[float, float, float]  # x̄, ȳ position and C̄
    stream: np.ndarray
    hold: bool = False


class MCMCGroupPlanner:
    """The high level of a group of robots on the bed, each robot its own chain.

    `plan(poses, measurements)` is called every T_s with the measured poses (n, 3) and the
    field measured at them; it returns each robot's reference pose (n, 3), to which the
    robots' followers plan their Dubins paths.
    """

    def __init__(
        self,
        sampler: Sampler,
        starts: np.ndarray,
        measurements: np.ndarray,
        seed: int,
        clearance: float,
        run: int = 0,
    ):
        self.sampler = sampler
        self.clearance = clearance
        p = sampler.params
        self.period = p.period
        n = len(starts)
        self.n = n
        self.k = 0
        self.chains: list[Chain] = []
        firsts = np.c_[starts[:, :2], starts[:, :2]]  # first segments, standing until chosen
        for i in range(n):
            th = self._first_heading(starts, i, firsts)
            firsts[i, 2:] = starts[i, :2] + p.step * np.array([math.cos(th), math.sin(th)])
            x, y = float(starts[i, 0]), float(starts[i, 1])
            self.chains.append(
                Chain(th, p.speed, (x, y, float(measurements[i])),
                      states(seed, [(run, i)], PLANNER))
            )  # fmt: skip
        self.removed: set[int] = set()  # robots taken off the table: no chain, no obstacle
        self.steps = 0  # robot-steps planned
        self.forced = 0  # turns forced because keeping the heading came too close to a robot
        self.cornered = 0  # steps with no admissible heading: the robot waits a period
        self.waits = 0  # periods spent waiting

    def _first_heading(self, starts: np.ndarray, i: int, firsts: np.ndarray) -> float:
        """θ_0: the start heading if the first step stays in Xr = X ⊖ B_rD (3.16) and is
        clear of the other robots (the first steps of those before, the starts of those
        after), else the admissible heading nearest to it."""
        p = self.sampler.params
        x = starts[i, :2]
        obs = np.delete(firsts, i, axis=0)
        for d in np.linspace(0.0, np.pi, 361):
            for th in (starts[i, 2] + d, starts[i, 2] - d):
                end = x + p.step * np.array([math.cos(th), math.sin(th)])
                if self.sampler.inside(end, p.r_d) and (
                    len(obs) == 0 or K.clear_of(obs, *x, *end, self.clearance)
                ):
                    return float(math.atan2(math.sin(th), math.cos(th)))
        return float(starts[i, 2])

    def nominal_next(self, i: int, pose: np.ndarray) -> np.ndarray:
        """x_{k+1}: one step ahead along the chain's heading, or here if the robot waits."""
        c = self.chains[i]
        if c.hold:
            return np.asarray(pose[:2], dtype=float).copy()
        d = c.speed * self.period
        return pose[:2] + d * np.array([math.cos(c.theta), math.sin(c.theta)])

    def plan(self, poses: np.ndarray, measurements: np.ndarray, share: bool = False) -> np.ndarray:
        """Reference poses (n, 3) from the measured poses and measurements.

        With `share` the group's best current measurement goes to every chain (Alg. 4.4).
        Robots are planned in an order that rotates each period, so no robot always
        yields to the same others.
        """
        n, gone = self.n, sorted(self.removed)
        nxt = np.array([self.nominal_next(i, poses[i]) for i in range(n)])
        segments = np.c_[nxt, nxt]  # standing at x_{k+1} until planned
        refs = np.array(poses, dtype=float)  # a removed robot's: where it was
        on = [i for i in range(n) if i not in self.removed]
        best = on[int(np.argmax(np.asarray(measurements)[on]))] if on else 0
        group = (float(measurements[best]), poses[best, :2])
        order = [i for i in ((self.k + j) % n for j in range(n)) if i not in self.removed]
        for i in order:
            c = self.chains[i]
            obs = np.delete(segments, [i, *gone], axis=0)
            x = poses[i, :2]
            length = c.speed * self.period
            kept = nxt[i] + length * np.array([math.cos(c.theta), math.sin(c.theta)])
            if len(obs) and not K.clear_of(obs, *nxt[i], *kept, self.clearance):
                self.forced += 1
            s = self.sampler.step(
                x,
                c.theta,
                c.speed,
                ((c.best[0], c.best[1]), c.best[2]),
                float(measurements[i]),
                c.stream,
                0,
                group if share else (float(measurements[i]), x),
                obstacles=obs,
                clearance=self.clearance,
                hold=c.hold,
            )
            self.steps += 1
            self.waits += int(c.hold)
            if s is None:  # cornered: keep θ_k, reach x_{k+1}, wait there a period
                self.cornered += 1
                refs[i] = (*nxt[i], c.theta)
                c.hold = True
                continue
            c.theta, c.speed, c.hold = float(s[K.S_TH]), float(s[K.S_V]), False
            c.best = (float(s[K.S_BX]), float(s[K.S_BY]), float(s[K.S_BC]))
            refs[i] = (s[K.S_X], s[K.S_Y], c.theta)
            d = c.speed * self.period
            segments[i] = (*refs[i, :2], *(refs[i, :2] + d * np.array(
                [math.cos(c.theta), math.sin(c.theta)])))  # fmt: skip
        self.k += 1
        return refs

    def remove(self, i: int) -> None:
        """Robot i was taken off the table: its chain ends, the others plan without it."""
        self.removed.add(i)

    def report(self) -> dict:
        return {
            "robot_steps": self.steps,
            "forced_turns_near_robots": self.forced,
            "cornered": self.cornered,
            "wait_periods": self.waits,
        }


@dataclass(frozen=True)
class SpeedConfig:
    """Variable velocity (Alg. 4.1): speeds in [v_min, v̄T/T_s], m/s."""

    v_min: float
    sigma: float
    accept: float


@dataclass(frozen=True)
class BiasConfig:
    """Proposal bias NH (Alg. 4.2)."""

    sigma_deg: float
    d1: float
    d2: float
    eps: float


@dataclass(frozen=True)
class MCMCPlannerConfig:
    """The robot bed's `mcmc:` section (§4.5.3's values are the scenario's)."""

    step: float  # m, v̄T
    r_d: float  # m
    g1: float
    g2: float
    delta: float
    clearance: float | None = None  # m; None: the step (the bed passes `separation`'s)
    variable_speed: SpeedConfig | None = None
    bias: BiasConfig | None = None
    share_best: bool = False


def bed_sampler(config: MCMCPlannerConfig, period: float, bounds) -> Sampler:
    """The sampler of the bed's chains (and of its point-vehicle twin) on the rectangle
    `bounds`, one step v̄T per period T_s."""
    from controllers.mcmc.domains import Rectangle
    from controllers.mcmc.samplers import HeadingBias, MCMCParams, SpeedProposal

    c = config
    params = MCMCParams(c.step / period, period, c.r_d, c.g1, c.g2, c.delta)
    vv = c.variable_speed
    speed = SpeedProposal(vv.v_min, vv.sigma, vv.accept) if vv else None
    b = c.bias
    bias = HeadingBias(np.deg2rad(b.sigma_deg), b.d1, b.d2, b.eps) if b else None
    return Sampler(Rectangle(*bounds), params, speed, bias, c.share_best)


class MCMCPlanner:
    """`planner: mcmc` as the bed builds it: the GroupPlanner role (controllers/common/
    roles.py) made from its Config and the bed's context, like any user's planner. The
    chains start from the poses and measurements of the first call."""

    Config = MCMCPlannerConfig

    def __init__(self, config: MCMCPlannerConfig, context):
        self.config = config
        self.sampler = bed_sampler(config, context.period, context.search_bounds)
        self.clearance = config.step if config.clearance is None else config.clearance
        self.seed = context.seed
        self.starts = np.asarray(context.starts, dtype=float)
        self.group: MCMCGroupPlanner | None = None
        self._removed: set[int] = set()  # taken off before the chains began

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the chains' kernels before the bed's clock
        starts: a few steps of a throwaway group from the operator's start poses, on its
        own streams, so the first timed call is the lab's, not the compiler's."""
        starts = self.starts.copy()
        group = MCMCGroupPlanner(self.sampler, starts, np.full(len(starts), 0.5),
                                 self.seed + 1, self.clearance, run=1)  # fmt: skip
        for k in range(2):
            y = np.full(len(starts), 0.4 + 0.2 * k)
            starts = group.plan(starts, y, self.config.share_best)

    def remove(self, i: int) -> None:
        """Robot i was taken off the table (GroupPlanner's optional `remove`)."""
        if self.group is None:
            self._removed.add(i)
        else:
            self.group.remove(i)

    def plan(self, poses: np.ndarray, measurements: np.ndarray, share: bool = False):
        if measurements is None:
            raise ValueError("the MCMC planner needs a field to measure (a `field:` section)")
        if self.group is None:
            self.group = MCMCGroupPlanner(
                self.sampler, poses, measurements, self.seed, self.clearance
            )
            self.group.removed |= self._removed
        return self.group.plan(poses, measurements, share or self.config.share_best)

    def report(self) -> dict:
        return self.group.report() if self.group is not None else {}
