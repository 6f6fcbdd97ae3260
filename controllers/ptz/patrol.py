"""Patrol strategies of thesis §5.2.3–5.2.4 and §5.4.3: what each camera is to look at.

A strategy gives the MPC its reference window (N, 2) of pan-tilt angles (rad) every T_m:

- SLP (Alg. 5.1): Algorithm 3.1 of the MCMC library on the camera's pan-tilt rectangle,
  C = the guidance map ξ_i normalised by its peak and interpolated piecewise-linearly; the
  chain's positions are the references. Generated offline after a burn-in (the thesis'
  way) or online, a step per T_z.
- RLP (Alg. 5.2): the next target drawn by inverse-transform sampling of the prioritised
  ground points, each assigned the pan-tilt that centres it; when the MPC's prediction
  comes within (b_φ, b_ψ) of the target, the next is drawn and the reference vector
  shifts (lines 9–11).
- Static: the camera held on one target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.mcmc.domains import Rectangle
from controllers.mcmc.fields import GriddedField
from controllers.mcmc.samplers import MCMCParams, RobotPlanner, Sampler
from controllers.ptz.cooperation import distinct_targets
from controllers.ptz.coverage import Grid


def guidance_field(xi: np.ndarray, grid: Grid) -> GriddedField:
    """C on the pan-tilt rectangle (degrees): ξ over its peak, bilinear between cells."""
    v = np.asarray(xi, dtype=float).reshape(grid.shape)
    top = v.max()
    v = v / top if top > 0 else np.zeros_like(v)
    a, b = grid.axes()
    deg = np.degrees
    return GriddedField(v, (float(deg(a[0])), float(deg(b[0]))), tuple(deg(grid.step)))


class SLP:
    """Algorithm 5.1 for one camera: `references(N)` the next N pan-tilt references."""

    def __init__(
        self,
        xi: np.ndarray,
        grid: Grid,
        params: MCMCParams,
        seed: int,
        camera: int,
        burn_in: int,
        start: tuple[float, float] | None = None,
        discount=None,
    ):
        lo, hi = np.degrees(grid.lo), np.degrees(grid.hi)
        self.discount = None  # none in the burn-in: the other camera is not there yet
        self.domain = Rectangle(lo[0], hi[0], lo[1], hi[1])
        self.field = guidance_field(xi, grid)
        self.sampler = Sampler(self.domain, params)
        rg = np.random.default_rng([seed, 100 + camera])
        state = self.sampler.initial_state(rg, 1, None)
        if start is not None:
            state.x[0] = np.degrees(start)
        self.planner = RobotPlanner(self.sampler, state, seed, run=0, vehicle=camera)
        self.x = state.x[0].copy()
        self.queue: list[np.ndarray] = []
        for _ in range(burn_in):
            self._step()
        self.discount = discount  # x (deg) → the factor on C (cooperation)

    def _step(self) -> np.ndarray:
        y = float(self.field(self.x))
        if self.discount is not None:
            y *= self.discount(self.x)
        nominal, _ = self.planner.plan(self.x, y)
        self.x = nominal
        return nominal

    def trajectory(self, steps: int) -> np.ndarray:
        """The next `steps` chain positions (rad, (steps, 2)), as the offline reference."""
        return np.radians(np.array([self._step() for _ in range(steps)]))

    def references(self, horizon: int) -> np.ndarray:
        """The next horizon references (rad); the window advances one step per call."""
        while len(self.queue) < horizon + 1:
            self.queue.append(np.radians(self._step()))
        self.queue.pop(0)
        return np.array(self.queue[:horizon])


class RLP:
    """Algorithm 5.2 for one camera over its targets (pan-tilt that centres each, rad)."""

    def __init__(
        self,
        targets: np.ndarray,
        priorities: np.ndarray,
        horizon: int,
        box: tuple[float, float],
        rng: np.random.Generator,
    ):
        if len(targets) == 0:
            raise ValueError("RLP: no target lies in this camera's pan-tilt range")
        p = np.asarray(priorities, dtype=float)
        if np.any(p < 0) or p.sum() <= 0:
            raise ValueError("RLP: priorities must be non-negative, not all zero")
        self.targets = np.asarray(targets, dtype=float)
        self.p = p / p.sum()
        self.box = np.radians(box)  # (b_φ, b_ψ), given in degrees
        self.rng = rng
        self.horizon = horizon
        self.index = self._draw()
        self.window = np.tile(self.targets[self.index], (horizon, 1))
        self.switches = 0
        self.visits: list[int] = [self.index]

    def _law(self) -> np.ndarray:
        """The targets' law for the next draw (a cooperating camera's conditions it)."""
        return self.p

    def _draw(self) -> int:
        """z_m = F⁻¹(U), U uniform on [0, 1] (inverse-transform sampling)."""
        cdf = np.cumsum(self._law())
        return int(min(np.searchsorted(cdf, self.rng.random(), side="right"), len(cdf) - 1))

    def references(self, plan_z: np.ndarray | None) -> np.ndarray:
        """The window after the MPC's last plan z*_1..N (rad): shifted by one (lines 9–11),
        its tail the new target once any predicted state is within the box (lines 5–8)."""
        target = self.targets[self.index]
        self.window = np.vstack([self.window[1:], self.window[-1:]])
        if plan_z is not None:
            err = np.abs(plan_z - target)
            err[:, 0] = np.abs((plan_z[:, 0] - target[0] + math.pi) % (2 * math.pi) - math.pi)
            near = np.flatnonzero((err[:, 0] <= self.box[0]) & (err[:, 1] <= self.box[1]))
            if len(near):
                self.index = self._draw()
                self.switches += 1
                self.visits.append(self.index)
                self.window[near[0] :] = self.targets[self.index]
        return self.window.copy()


class Static:
    """The camera held on one pan-tilt (rad)."""

    def __init__(self, target: np.ndarray, horizon: int):
        self.window = np.tile(np.asarray(target, dtype=float), (horizon, 1))

    def references(self, plan_z: np.ndarray | None = None) -> np.ndarray:
        return self.window.copy()


class TrackPath:
    """The tracking check of §5.3.2 (Table 5.2): the image centre led along a ground path.

    `path(t)` gives the ground point (2,) at time t; each call advances the clock by T_m
    and returns the pan-tilts that centre the path's next N points, so the MPC sees the
    reference ahead."""

    def __init__(self, path, aim, period: float, horizon: int):
        self.path, self.aim, self.period, self.horizon = path, aim, period, horizon
        self.step = -1
        self._aims: dict[int, np.ndarray] = {}  # by step: the window shares N − 1 of them

    @property
    def t(self) -> float:
        return self.step * self.period

    def references(self, plan_z: np.ndarray | None = None) -> np.ndarray:
        self.step += 1
        self._aims.pop(self.step, None)
        ks = range(self.step + 1, self.step + self.horizon + 1)
        for k in ks:
            if k not in self._aims:
                self._aims[k] = np.array(self.aim(self.path(k * self.period)))
        return np.array([self._aims[k] for k in ks])

    def now(self) -> np.ndarray:
        """The path's point at the last call's time."""
        return self.path(self.t)


def ground_path(kind: str, speed: float, start: float = 2.0):
    """The three test paths (our choice, on the platform, inside both views): a straight
    diagonal, a sine wave, a zig-zag; 1.2 m along x, traversed at `speed` after `start`
    seconds at the first point."""
    xs = {"straight": [-0.6, 0.6], "edged": [-0.6, -0.2, 0.2, 0.6]}
    ys = {"straight": [-0.3, 0.3], "edged": [-0.3, 0.3, -0.3, 0.3]}
    if kind == "curved":
        s = np.linspace(0.0, 1.0, 200)
        pts = np.c_[-0.6 + 1.2 * s, 0.3 * np.sin(2 * np.pi * s)]
    elif kind in xs:
        pts = np.c_[xs[kind], ys[kind]]
    else:
        raise ValueError(f"unknown path {kind!r} (straight, curved, edged)")
    seg = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.r_[0.0, np.cumsum(seg)]

    def at(t: float) -> np.ndarray:
        s = float(np.clip((t - start) * speed, 0.0, arc[-1]))
        return np.array([np.interp(s, arc, pts[:, 0]), np.interp(s, arc, pts[:, 1])])

    at.duration = start + arc[-1] / speed  # type: ignore[attr-defined]
    at.start, at.speed = start, speed  # type: ignore[attr-defined]
    return at


# -- the shipped strategies as the bed builds every role: Class(config, PatrolContext) ---
@dataclass(frozen=True)
class SLPConfig:
    """Alg. 5.1's chain on the pan-tilt rectangle (§5.4.2); `cooperate`: C discounted by
    what the other cameras see (controllers/ptz/cooperation.py), the chain online."""

    speed_deg_s: float = 0.08  # v̄ as printed
    g1: float = 9.0
    g2: float = 0.35
    delta: float = 0.0101
    border_deg: float = 0.5  # d1 of (3.43): the border ramp's width
    burn_in: int = 10_000
    offline: bool = True  # the run's whole reference generated before it starts
    cooperate: bool = False


def slp_params(c: SLPConfig, period: float) -> MCMCParams:
    """Algorithm 3.1's parameters on the pan-tilt rectangle (degrees, no process noise)."""
    return MCMCParams(
        c.speed_deg_s, period, 0.0, c.g1, c.g2, c.delta, d1=c.border_deg, d2=math.pi / 36
    )


class SLPPatrol:
    """SLP (Alg. 5.1) as the patrol role: the chain as the MPC's reference window, a chain
    step per T_m, generated for the whole run beforehand (`offline`) or a step at a time."""

    Config = SLPConfig

    def __init__(self, config: SLPConfig, context):
        discount = None
        if config.cooperate:
            if context.peer is None:
                raise ValueError("slp.cooperate: the bed gives no peer (cooperation.enabled)")

            def discount(x_deg: np.ndarray) -> float:
                states = context.peer()
                return 1.0 - context.shared(np.radians(x_deg), states) if states else 1.0

        self.slp = SLP(
            context.guidance, context.grid, slp_params(config, context.period), context.seed,
            context.index, config.burn_in, discount=discount,
        )  # fmt: skip
        self.horizon = context.horizon
        steps = math.ceil(context.duration / context.period) + context.horizon + 2
        offline = config.offline and not config.cooperate  # the peer is known only online
        self.table = self.slp.trajectory(steps) if offline else None
        self.k = 0

    def references(self, plan_z) -> np.ndarray:
        if self.table is None:
            return self.slp.references(self.horizon)
        self.k += 1
        rows = np.minimum(np.arange(self.k, self.k + self.horizon), len(self.table) - 1)
        return self.table[rows]


SAME_SQUARE = 0.05  # m: a heading this near a square's centre heads for that square


@dataclass(frozen=True)
class RLPConfig:
    """`cooperate`: the next target drawn with the other cameras' current ones taken out
    (controllers/ptz/cooperation.py)."""

    cooperate: bool = False


class RLPPatrol(RLP):
    """RLP (Alg. 5.2) as the patrol role, over the importance squares this camera centres;
    its draws from its own stream of the scenario's seed."""

    Config = RLPConfig

    def __init__(self, config: RLPConfig | None, context):
        self.cooperate = config is not None and config.cooperate
        if self.cooperate and context.peer is None:
            raise ValueError("rlp.cooperate: the bed gives no peer (cooperation.enabled)")
        self.context = context
        rng = np.random.default_rng([context.seed, 200 + context.index])
        super().__init__(context.targets, context.priorities, context.horizon, context.box, rng)

    def references(self, plan_z: np.ndarray | None) -> np.ndarray:
        """Cooperating: two cameras that drew at once, each before it heard of the other's
        draw, may head for one square; once that is heard of, the one of the higher index
        draws again (a tie-break by index), then Alg. 5.2 as alone."""
        if self.cooperate and self._conflict():
            self.index = self._draw()
            self.switches += 1
            self.visits.append(self.index)
            self.window[:] = self.targets[self.index]
        return super().references(plan_z)

    def _conflict(self) -> bool:
        mine = np.asarray(self.context.target_points)[self.index]
        return any(
            j < self.context.index and heading is not None
            and np.hypot(*(np.asarray(heading) - mine)) <= SAME_SQUARE
            for j, (_, heading) in self.context.peer().items()
        )  # fmt: skip

    def _law(self) -> np.ndarray:
        p = self.p
        if not self.cooperate:
            return p
        for _, heading in self.context.peer().values():
            p = distinct_targets(p, self.context.target_points, heading, SAME_SQUARE)
        return p


class StaticPatrol(Static):
    """Static as the patrol role, as Table 5.3's caption holds its cameras: on "the topmost
    and the lowermost position with importance 5" — of the squares of the top importance
    a camera centres, camera 0 on the topmost (largest y), camera 1 on the lowermost;
    where fewer than two have it, camera i on the i-th most important."""

    def __init__(self, config, context):
        p = np.asarray(context.priorities, dtype=float)
        tops = np.flatnonzero(p == p.max())
        if context.target_points is not None and len(tops) >= 2 and context.index < 2:
            y = np.asarray(context.target_points)[tops, 1]
            pick = tops[np.argmax(y)] if context.index == 0 else tops[np.argmin(y)]
        else:
            order = np.argsort(-p, kind="stable")
            pick = order[min(context.index, len(order) - 1)]
        super().__init__(np.asarray(context.targets)[pick], context.horizon)


class TrackSetpoints(RLP):
    """The tracking check as the thesis ran it, in our reading of §5.3.2: the path drawn
    on the ground is imported, each of its points mapped to the pan-tilt that centres it
    (through the look-up table, where the PC has one), and the distinct pan-tilts, in
    order, are followed by Alg. 5.2's transition: each the reference until the MPC's
    prediction comes within (b_φ, b_ψ) of it. The camera goes at its own pace, not the
    path's clock; `done` once the last set point is reached."""

    def __init__(self, path, aim, horizon: int, box: tuple[float, float], spacing: float):
        t = np.arange(path.start, path.duration + 1e-9, spacing / path.speed)
        zs = np.array([aim(path(v)) for v in t])
        keep = np.r_[True, np.any(np.abs(np.diff(zs, axis=0)) > 1e-12, axis=1)]
        self._next = 0
        self.path = path
        super().__init__(zs[keep], np.ones(int(keep.sum())), horizon, box, np.random.default_rng(0))

    def _draw(self) -> int:
        i = min(self._next, len(self.targets) - 1)
        self._next += 1
        return i

    @property
    def done(self) -> bool:
        return self._next > len(self.targets)


@dataclass(frozen=True)
class TrackConfig:
    path: str  # straight, curved, edged (ground_path)
    speed: float = 0.03  # m/s on the ground
    # window: the MPC sees the path's next N points on the path's clock; setpoints: the
    # thesis' test in our reading (TrackSetpoints), the path's points `spacing` m apart
    feed: str = "window"
    spacing: float = 0.01


class TrackPatrol:
    """The tracking check (Table 5.2) as the patrol role, fed as `config.feed` says."""

    Config = TrackConfig

    def __init__(self, config: TrackConfig, context):
        path = ground_path(config.path, config.speed)
        if config.feed == "window":
            self.feed = TrackPath(path, context.pan_tilt_for, context.period, context.horizon)
        elif config.feed == "setpoints":
            self.feed = TrackSetpoints(
                path, context.pan_tilt_for, context.horizon, context.box, config.spacing
            )
        else:
            raise ValueError(f"unknown feed {config.feed!r} (window, setpoints)")
        self.path = path

    def references(self, plan_z: np.ndarray | None = None) -> np.ndarray:
        return self.feed.references(plan_z)

    def now(self) -> np.ndarray | None:
        """The path's point on its clock (window), None for set points: they keep none."""
        return self.feed.now() if isinstance(self.feed, TrackPath) else None

    @property
    def done(self) -> bool:
        """Set points: the last one reached. The window: the path's clock past its end."""
        if isinstance(self.feed, TrackSetpoints):
            return self.feed.done
        return self.feed.t > self.path.duration
