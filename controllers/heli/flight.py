"""What the lab PC runs per Vicon frame: estimate, integrate, pick the controller, solve.

The flight controller owns the velocity filter, the position-error integrators (6.6) and
the MPCs of a flight: the LTI MPC (set point = the trajectory's next sample, §6.5.3 "LTI
approximation"; one per heading on a grid, built ahead for the headings of the flight) and
the LTV MPC (the trajectory's window). A timeline switches between them mid-flight as the
lab software allowed; the input then blends linearly from the old controller's to the new
one's over `blend` seconds, both solving meanwhile, so the sticks never jump. The new
controller starts from the old one's plan (the LTV MPC takes it as its nominal).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from controllers.common.roles import SetpointMPC, TrackingMPC
from controllers.heli.estimator import ACCEL_NOISE, MEAS_NOISE, EstimatorConfig, PoseVelocityKF
from controllers.heli.ltv import LTV_Q, LTV_R, LTVMPC, CondensedLTVMPC, SparseLTIMPC
from controllers.heli.model import HeliParams, dynamics
from controllers.heli.mpc import LTI_Q, LTI_R, LTIMPC, SLACK_LINEAR, SLACK_QUADRATIC, MPCConfig
from controllers.heli.trajectory import FlatTrajectory

Timeline = list[tuple[float, str]]  # (t, "lti" | "ltv") from t = 0
YAW_GRID = 64


class FlightController:
    """`step(pose, t)` → stick input; `mpc` is the controller in charge."""

    def __init__(
        self,
        params: HeliParams,
        trajectory: FlatTrajectory,
        make_lti: Callable[[float], SetpointMPC],
        make_ltv: Callable[[], TrackingMPC],
        estimator: EstimatorConfig,
        pose: np.ndarray,
        timeline: Timeline,
        blend: float = 1.0,
        delay: float = 0.0,
        latency: float = 0.0,
    ):
        if not timeline or timeline[0][0] != 0.0:
            raise ValueError("the controller timeline starts at t = 0")
        self.p, self.trajectory, self.period = params, trajectory, estimator.period
        self.kf_config = estimator
        self.timeline, self.blend, self.delay = timeline, blend, delay
        # step()'s t is the pose's arrival; its state is at the exposure, `latency` before,
        # and predicted over `delay` to when the command acts: the reference is read there.
        self.lead = delay - latency
        self._f = dynamics(params)
        self._make_lti = make_lti
        self.lti: dict[int, SetpointMPC] = {}
        if any(kind == "lti" for _, kind in timeline):  # built ahead, not in flight
            # The headings between the start's and the reference's: a turn passes them all.
            yaws = np.append(trajectory.w[:, 3], pose[3])
            lo, hi = yaws.min(), yaws.max()
            step = 2 * math.pi / YAW_GRID
            for yaw in np.arange(lo - 2 * step, hi + 2.5 * step, step):
                self._lti_for_key(int(self._yaw_key(yaw)))
        self.ltv = make_ltv() if any(kind == "ltv" for _, kind in timeline) else None
        self.restart(pose)
        self.switches = 0

    def restart(self, pose: np.ndarray) -> None:
        """A flight from rest at `pose` (the first, or a new one with the MPCs kept: a
        preflight check flies many steps)."""
        self.kf = PoseVelocityKF(self.kf_config, pose)
        self.t_last: float | None = None  # when the last pose came
        self.integrators = np.zeros(3)
        self.last_x = self.kf.state(self.integrators)  # the state of the last solve
        self.u_last = np.array([0.0, 0.0, self.p.hover_uz, 0.0])
        # The commands still in flight when a pose comes: (when it acts, u), oldest first.
        self.sent: deque[tuple[float, np.ndarray]] = deque(
            maxlen=math.ceil(self.delay / self.period) + 2
        )
        self.kind = self.timeline[0][1]
        self.mpc = self._mpc(self.kind, float(pose[3]))
        # The controller being blended out, after a switch.
        self.previous: tuple[str, SetpointMPC | TrackingMPC] | None = None
        self.switched_at = -math.inf

    @property
    def solver_fallbacks(self) -> int:
        """Solves of its MPCs that fell back (controllers/common/qp.py), all told."""
        return sum(m.failures for m in [*self.lti.values(), *([self.ltv] if self.ltv else [])])

    @staticmethod
    def _yaw_key(yaw):
        """A heading on the grid of YAW_GRID headings the LTI models are built at (≤ 2.8° off)."""
        return np.round(np.mod(yaw, 2 * math.pi) / (2 * math.pi) * YAW_GRID).astype(int) % YAW_GRID

    def _lti_for_key(self, key: int) -> SetpointMPC:
        if key not in self.lti:
            self.lti[key] = self._make_lti(2 * math.pi * key / YAW_GRID)
        return self.lti[key]

    def _mpc(self, kind: str, yaw: float) -> SetpointMPC | TrackingMPC:
        """The LTI model is the hover linearisation at the estimated heading (the thesis
        takes the set point's): during a heading turn the set point's yaw runs up to half a
        turn ahead of the helicopter, and a model that far off its heading flew it away."""
        return self._lti_for_key(int(self._yaw_key(yaw))) if kind == "lti" else self.ltv

    def kind_at(self, t: float) -> str:
        kind = self.timeline[0][1]
        for ts, k in self.timeline:
            if ts <= t + 1e-9:
                kind = k
        return kind

    def _solve(self, kind: str, mpc, x: np.ndarray, t: float) -> np.ndarray:
        """One solve of an LTI (set point) or LTV (window) MPC at state x, which is the
        helicopter's at time t."""
        if kind == "lti":
            return mpc.solve(x, self.trajectory.setpoint(t + self.period))
        return mpc.solve(x, *self.trajectory.window(self.p, t, mpc.c.horizon))

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        # The periods since the last pose: more than one after lost frames.
        periods = 1 if self.t_last is None else max(1, round((t - self.t_last) / self.period))
        self.t_last = t
        self.kf.update(pose, periods)
        x = self.kf.state(self.integrators)
        at = t + self.lead  # when this command acts: the time of x once predicted
        if self.delay > 0:
            x = self._predict(x, at - self.delay, at)
        self.last_x = x
        kind = self.kind_at(t)
        mpc = self._mpc(kind, x[3])
        if mpc is not self.mpc:  # a switch (or, under LTI, a new heading)
            if kind == "ltv":
                mpc.seed(self.mpc.plan_x, self.mpc.plan_u)
            if kind != self.kind:
                self.previous, self.switched_at = (self.kind, self.mpc), t
                self.switches += 1
            self.kind, self.mpc = kind, mpc
        u = self._solve(kind, mpc, x, at)
        alpha = (t - self.switched_at) / self.blend if self.blend > 0 else 1.0
        if self.previous is not None and alpha < 1.0:
            old_kind, old = self.previous
            u = (1.0 - alpha) * self._solve(old_kind, old, x, at) + alpha * u
        else:
            self.previous = None
        # (6.6): ẋ_int = k_i (x_I − x_ref), Euler over one period.
        ref = self.trajectory.setpoint(at)
        self.integrators += periods * self.period * self.p.ki * (x[:3] - ref[:3])
        self.u_last = u
        if self.delay > 0:
            self.sent.append((at, u))
        return u

    def _predict(self, x: np.ndarray, start: float, end: float) -> np.ndarray:
        """The state x at `start` (the pose's exposure) carried to `end` by the model (6.5)
        under the commands sent before, each from when it acts: the delay compensation.
        One Euler step a command (≤ one period: the model's fastest time constant is
        0.2 s, §6.5)."""
        u = np.array([0.0, 0.0, self.p.hover_uz, 0.0])
        for when, sent in self.sent:  # the command in force at the exposure
            if when <= start + 1e-9:
                u = sent
        tau = start
        for when, sent in [*self.sent, (end, None)]:
            if when <= tau + 1e-9:
                continue
            stop = min(when, end)
            x = x + (stop - tau) * np.array(self._f(x, u, x[:3])).ravel()
            tau = stop
            if sent is None or tau >= end - 1e-9:
                break
            u = sent
        x[8:] = self.integrators
        return x


# -- the shipped flight controller as the bed builds every role (rcsim/user_code.py) ------
@dataclass(frozen=True)
class Weights:
    """An MPC's weights on the scaled state and input (6.21), and its soft-box penalties."""

    Q: tuple[float, ...] = LTI_Q
    R: tuple[float, ...] = LTI_R
    slack_quadratic: float = SLACK_QUADRATIC
    slack_linear: float = SLACK_LINEAR


@dataclass(frozen=True)
class MPCFlightConfig:
    """The MPCs a flight uses and when (the scenario's `controller:` section)."""

    kind: str = "lti"  # flying from t = 0: "lti" | "ltv"
    horizon: int = 18  # N
    solver: str = "qpoases"  # resolved: qpoases, daqp, proxqp, osqp (LTI) or hpipm
    switches: tuple[tuple[float, str], ...] = ()  # (t, kind), t ascending
    blend: float = 1.0  # s
    predict_delay: bool = True  # over the context's known delay, with the model (6.5)
    lti_weights: Weights = Weights()
    ltv_weights: Weights = Weights(LTV_Q, LTV_R)
    accel_noise: tuple[float, float, float, float] = ACCEL_NOISE
    meas_noise: tuple[float, float, float, float] = MEAS_NOISE
    outlier_gate: float | None = None  # σ of the innovation beyond which a pose is not fused
    max_tilt: float | None = None  # rad: the cyclic's bounds at this tilt (model.tilt_limited)


def mpc_factories(config: MPCFlightConfig, params: HeliParams, period: float):
    """(make_lti(yaw), make_ltv(horizon)): the form the solver picks (condensed for
    qpOASES and the dense QP solvers, stage-wise for HPIPM), the config's weights."""
    solver = config.solver

    def mpc_config(w: Weights, horizon: int) -> MPCConfig:
        return replace(
            MPCConfig(),
            horizon=horizon,
            period=period,
            solver=solver,
            Q=tuple(w.Q),
            R=tuple(w.R),
            slack_quadratic=w.slack_quadratic,
            slack_linear=w.slack_linear,
            max_tilt=config.max_tilt,
        )

    def make_lti(yaw: float) -> SetpointMPC:
        cls = SparseLTIMPC if solver == "hpipm" else LTIMPC
        return cls(params, mpc_config(config.lti_weights, config.horizon), yaw=yaw)

    def make_ltv(horizon: int = config.horizon) -> TrackingMPC:
        cls = CondensedLTVMPC if solver == "qpoases" else LTVMPC
        return cls(params, mpc_config(config.ltv_weights, horizon))

    return make_lti, make_ltv


class MPCFlight(FlightController):
    """The shipped LTI/LTV MPC flight controller in the FlightControl role, built as every
    role's class is: from its config and the bed's HeliContext."""

    Config = MPCFlightConfig

    def __init__(self, config: MPCFlightConfig, context):
        make_lti, make_ltv = mpc_factories(config, context.params, context.period)
        super().__init__(
            context.params,
            context.trajectory,
            make_lti,
            make_ltv,
            EstimatorConfig(
                context.period, config.accel_noise, config.meas_noise, config.outlier_gate
            ),
            np.asarray(context.start, dtype=float),
            [(0.0, config.kind), *config.switches],
            config.blend,
            delay=context.delay if config.predict_delay else 0.0,
            latency=context.latency,
        )
