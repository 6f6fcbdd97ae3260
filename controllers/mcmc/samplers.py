"""The thesis' samplers: Algorithm 3.1 and its extensions 4.1 (VV), 4.2 (NH), 4.4 (sharing).

State s_k = (x_k, θ_k) (+ speed v_k, + best measurement h_k = (x̄_k, C̄_k)). One step, for
each vehicle, given the measurement ȳ(x_k) taken where the step *starts* (3.22, 3.23):

- VV (Alg. 4.1, lines 4-6): propose ṽ ~ N(v_min + (v_max − v_min)(1 − ȳ), σ_v²) truncated
  to [v_min, v_max] (by resampling), accept with the constant β;
- turn (3.40): α = 1 − (1 − 1/(1 + e^{−g1(ȳ − g2)})) λ(s_k)/(1 + δ), λ the border function
  (3.42)–(3.44) on a disc, and 0 wherever keeping θ_k one more step would take the nominal
  path out of Xn (Assumption 3.3; other domains have only this rule, as on the robot bed,
  §4.5.2); with probability α the heading becomes θ̃ drawn uniform (3.14), or N(θ_bias,
  σ_bias²) for NH (4.21, 4.27), over the headings Θn that keep x_k + v_k T e(θ_k) +
  v_max T e(θ̃) in Xn (3.15, 4.6 with v_max, SPEC §1), by resampling invalid ones;
- NH memory (Alg. 4.2, lines 7-9): h takes (x_k, ȳ_k), or with sharing (Alg. 4.4) the
  group's best current measurement, with β of (4.28) (sign of its intent, see
  `HeadingBias`).

The new heading takes effect at the nominal next position x_k + v_k T e(θ_k); the
environment adds the process noise w_k (3.12). Order matters (SPEC §1): deciding the turn
from ȳ(x_{k+1}) instead would make the chain a run-and-tumble with a uniform interior.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.mcmc import kernel as K
from controllers.mcmc.domains import Disc, Domain, Polygon, Rectangle
from controllers.mcmc.streams import PLANNER, states

MAX_TRIES = 100_000


@dataclass(frozen=True)
class MCMCParams:
    """Parameters of Algorithm 3.1 with process noise."""

    speed: float  # v̄ (v_max when the speed varies), m/s
    period: float  # T, s
    r_d: float  # process-noise bound r_D, m
    g1: float  # slope of α (3.40)
    g2: float  # offset of α (3.40)
    delta: float  # α ≥ 1 − 1/(1 + δ) (3.41)
    d1: float = 0.001  # border ramp widths (3.43), (3.44)
    d2: float = np.pi / 36

    def __post_init__(self) -> None:
        if self.speed <= 0 or self.period <= 0:
            raise ValueError("speed and period must be positive")
        # Assumption 3.5 asks r_D < v̄T; the thesis itself runs r_D = v̄T (Fig. 3.18).
        if not 0 <= self.r_d <= self.speed * self.period:
            raise ValueError(
                f"process noise r_D = {self.r_d} must lie in [0, v̄T = "
                f"{self.speed * self.period}] (Assumption 3.5)"
            )
        if self.delta <= 0:
            raise ValueError("delta must be positive")

    @property
    def step(self) -> float:
        return self.speed * self.period


@dataclass(frozen=True)
class SpeedProposal:
    """Variable velocity (Alg. 4.1): speeds in [v_min, v_max], accepted with constant β."""

    v_min: float
    sigma: float  # σ_v, m/s
    accept: float  # β


@dataclass(frozen=True)
class HeadingBias:
    """Proposal bias NH (Alg. 4.2): headings ~ N(θ_bias, σ²) towards the best measurement.

    β of the memory is (4.28) as intended, not as printed: printed, β = (d1 − ε)(1 −
    1/(1 + e^{−d2(ȳ − C̄)})) + ε falls as ȳ rises above C̄, against the text ("a high
    acceptance probability to values higher than C̄"). Used: β = (d1 − ε)/(1 +
    e^{−d2(ȳ − C̄)}) + ε (SPEC §1).
    """

    sigma: float  # σ_bias, rad
    d1: float = 0.98
    d2: float = 35.0
    eps: float = 2e-16


@dataclass
class ChainState:
    """State of N chains: positions, headings, speeds, best measurement (x̄, C̄)."""

    x: np.ndarray  # (N, 2)
    theta: np.ndarray  # (N,)
    speed: np.ndarray  # (N,)
    best_x: np.ndarray  # (N, 2)
    best_y: np.ndarray  # (N,)

    def copy(self) -> ChainState:
        return ChainState(
            self.x.copy(),
            self.theta.copy(),
            self.speed.copy(),
            self.best_x.copy(),
            self.best_y.copy(),
        )


def encode_domain(domain: Domain) -> tuple[int, np.ndarray, np.ndarray]:
    """(kind, parameters, vertices) of a domain for the compiled kernel."""
    none = np.zeros((0, 2))
    if isinstance(domain, Disc):
        return K.DISC, np.array([domain.radius]), none
    if isinstance(domain, Rectangle):
        return K.RECT, np.array([*domain.bounds, float(domain.border)]), none
    if isinstance(domain, Polygon):
        return K.POLY, np.zeros(1), np.asarray(domain.vertices, dtype=float)
    raise TypeError(f"unknown domain {domain!r}")


class Sampler:
    """Algorithm 3.1 (process and measurement noise) with optional extensions.

    `speed` turns on variable velocity (4.1), `bias` the proposal bias (4.2), `share`
    the communication of the group's best measurement (4.4; needs `bias`).
    """

    def __init__(
        self,
        domain: Domain,
        params: MCMCParams,
        speed: SpeedProposal | None = None,
        bias: HeadingBias | None = None,
        share: bool = False,
    ):
        if share and bias is None:
            raise ValueError("sharing the best measurement (Alg. 4.4) needs the bias (Alg. 4.2)")
        if speed is not None:
            if not 0 < speed.v_min <= params.speed:
                raise ValueError(f"v_min = {speed.v_min} must lie in (0, v_max = {params.speed}]")
            if params.r_d >= speed.v_min * params.period:
                raise ValueError("process noise must stay below v_min T (Assumption 4.1)")
        self.domain, self.params = domain, params
        self.speed, self.bias, self.share = speed, bias, share
        self.kind, self.dpar, self.verts = encode_domain(domain)
        self.encoded = (self.kind, self.dpar, self.verts)  # as the compiled loops take it
        P = np.zeros(K.N_PARAMS)
        P[[K.SPEED, K.PERIOD, K.RD, K.G1, K.G2, K.DELTA, K.BD1, K.BD2]] = (
            params.speed,
            params.period,
            params.r_d,
            params.g1,
            params.g2,
            params.delta,
            params.d1,
            params.d2,
        )
        if speed:
            P[[K.VV, K.VMIN, K.SIGV, K.BETAV]] = (1, speed.v_min, speed.sigma, speed.accept)
        if bias:
            P[[K.NH, K.SIGB, K.HD1, K.HD2, K.HEPS]] = (1, bias.sigma, bias.d1, bias.d2, bias.eps)
        P[K.SHARE] = float(share)
        self.P = P

    def step(
        self,
        x,
        theta,
        speed,
        best,
        y,
        stream,
        lane,
        group,
        obstacles=None,
        clearance=0.0,
        hold=False,
    ) -> np.ndarray | None:
        """One step of one vehicle in the compiled kernel with this sampler's P and domain:
        from position x (2,), heading, speed, its best (x̄ (2,), ȳ) and measurement y, with
        the draws of `lane` in `stream` and the group's best (ȳ_max, x_max). Returns the
        kernel's next state vector (slots K.S_*; the position the nominal next one).

        `obstacles` (M, 4): the other robots' segments over the next period, to keep
        `clearance` from (§4.5.2). With them a step may find no admissible heading: then
        None (the robot is cornered); without them that means a broken domain and raises.
        `hold`: the vehicle stays at x this step (a cornered robot waiting, §4.5.2).
        """
        s = np.zeros(K.N_STATE)
        s[K.S_X], s[K.S_Y], s[K.S_TH], s[K.S_V] = x[0], x[1], theta, speed
        s[K.S_HOLD] = float(hold)
        s[K.S_COS], s[K.S_SIN] = K.cos_sin(float(theta))
        s[K.S_BX], s[K.S_BY], s[K.S_BC] = best[0][0], best[0][1], best[1]
        gy, gx = group
        P = self.P
        obs = K.NO_OBSTACLES
        if obstacles is not None and len(obstacles):
            obs = np.ascontiguousarray(obstacles, dtype=float).reshape(-1, 4)
            P = P.copy()
            P[K.CLEAR] = clearance
        code = K.vehicle_step(
            P, self.encoded, s, float(y), stream, lane, float(gx[0]), float(gx[1]), float(gy), obs
        )
        if code == K.OK:
            return s
        if obs.shape[0]:
            return None
        raise RuntimeError(f"no valid heading from {x}: is the shrunk domain Xn empty?")

    def inside(self, p: np.ndarray, margin: float = 0.0) -> bool:
        return bool(K.inside(self.kind, self.dpar, self.verts, float(p[0]), float(p[1]), margin))

    def border(self, x: np.ndarray, theta: float) -> float:
        """λ(s) of (3.42)–(3.44) with the forced turn where keeping θ leaves Xn."""
        p = self.params
        nx = x + p.step * np.array([np.cos(theta), np.sin(theta)])
        keep = self.inside(nx + p.step * np.array([np.cos(theta), np.sin(theta)]), 2 * p.r_d)
        return float(
            K.border(
                self.kind,
                self.dpar,
                float(x[0]),
                float(x[1]),
                float(theta),
                p.step,
                p.r_d,
                p.d1,
                p.d2,
                keep,
            )
        )

    def initial_state(self, rng: np.random.Generator, n: int, field=None) -> ChainState:
        """x_0 uniform on X (3.3); θ_0 uniform on the headings whose first nominal step stays
        in Xr = X ⊖ B_rD (3.16); v_0 = v_max (Alg. 4.1); h_0 = (x_0, C(x_0)) (Alg. 4.2)."""
        p = self.params
        x = self.domain.sample(rng, n)
        theta = rng.uniform(-np.pi, np.pi, n)
        for _ in range(MAX_TRIES):
            ends = x + p.step * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
            bad = ~self.domain.contains(ends, p.r_d)
            if not bad.any():
                break
            theta[bad] = rng.uniform(-np.pi, np.pi, int(bad.sum()))
        best_y = np.asarray(field(x), dtype=float) if field is not None else np.zeros(n)
        return ChainState(x, theta, np.full(n, p.speed), x.copy(), best_y)


class RobotPlanner:
    """One robot's high-level planner: the sampler step by step (thesis §4.5).

    `plan(x_k, ȳ(x_k))` returns the reference pose (x_{k+1}, θ_{k+1}) the robot is to drive
    to. Its draws are exactly those the engine makes for vehicle `vehicle` of run `run`
    with the same seed, so both give the same chain.
    """

    def __init__(
        self, sampler: Sampler, state: ChainState, seed: int, run: int = 0, vehicle: int = 0
    ):
        if len(state.theta) != 1:
            raise ValueError("a RobotPlanner holds the state of one robot")
        self.sampler = sampler
        self.state = state.copy()
        self._stream = states(seed, [(run, vehicle)], PLANNER)

    def plan(
        self, x: np.ndarray, y: float, shared: tuple[float, np.ndarray] | None = None
    ) -> tuple[np.ndarray, float]:
        """Reference (nominal next position (2,), heading) from position x and measurement y.

        `shared` = (ȳ_max, x_max), the group's best current measurement, for Alg. 4.4.
        """
        s = self.state
        group = shared if shared is not None else (y, x)
        best = (s.best_x[0], s.best_y[0])
        o = self.sampler.step(x, s.theta[0], s.speed[0], best, y, self._stream, 0, group)
        s.x[0] = x
        s.theta[0], s.speed[0] = o[K.S_TH], o[K.S_V]
        s.best_x[0], s.best_y[0] = (o[K.S_BX], o[K.S_BY]), o[K.S_BC]
        return o[[K.S_X, K.S_Y]], float(o[K.S_TH])
