"""Reference trajectories from the flat outputs (thesis §6.5.3, (6.25)–(6.33)).

The flat outputs w = (x_I, y_I, z_I, ψ) and their first two derivatives give every state
and input of (6.5) algebraically (6.31), so a trajectory is a table of (w, ẇ, ẅ) sampled at
the controller's period, the look-up table the thesis suggests; the MPC reads windows of
it. Generators: held set points; jerk-limited point-to-point moves made by Ruckig on the
flat outputs, so the velocity and acceleration limits hold by construction (the thesis
adjusted end points by hand instead); circle, pirouette and Ferris wheel, whose phase
starts and stops smoothly so the reference never asks for a jump in the inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.heli.model import NU, NX, G, HeliParams


def flat_state(w: np.ndarray, dw: np.ndarray) -> np.ndarray:
    """(6.26): the states (without integrators, which are zero) from w, ẇ; rows are samples."""
    w, dw = np.atleast_2d(w), np.atleast_2d(dw)
    c, s = np.cos(w[:, 3]), np.sin(w[:, 3])
    x = np.zeros((len(w), NX))
    x[:, :4] = w
    x[:, 4] = c * dw[:, 0] + s * dw[:, 1]
    x[:, 5] = -s * dw[:, 0] + c * dw[:, 1]
    x[:, 6] = dw[:, 2]
    x[:, 7] = dw[:, 3]
    return x


def flat_input(p: HeliParams, w: np.ndarray, dw: np.ndarray, ddw: np.ndarray) -> np.ndarray:
    """(6.27)–(6.30): the inputs from w, ẇ, ẅ.

    u_z = (ẅ_3 + g)/b_z: the thesis prints (ẅ_3 − g)/b_z, a sign slip against its own
    z̈ = b_z u_z − g in (6.5).
    """
    w, dw, ddw = np.atleast_2d(w), np.atleast_2d(dw), np.atleast_2d(ddw)
    c, s = np.cos(w[:, 3]), np.sin(w[:, 3])
    u = np.zeros((len(w), NU))
    u[:, 0] = (c * (ddw[:, 0] - p.kx * dw[:, 0]) + s * (ddw[:, 1] - p.kx * dw[:, 1])) / p.bx
    u[:, 1] = (c * (ddw[:, 1] - p.ky * dw[:, 1]) - s * (ddw[:, 0] - p.ky * dw[:, 0])) / p.by
    u[:, 2] = (ddw[:, 2] + G) / p.bz
    u[:, 3] = (ddw[:, 3] - p.kpsi * dw[:, 3]) / p.bpsi
    return u


@dataclass
class FlatTrajectory:
    """(w, ẇ, ẅ) sampled every `period` from t = 0; held at its last sample after the end."""

    period: float
    w: np.ndarray  # (n, 4)
    dw: np.ndarray
    ddw: np.ndarray

    def __post_init__(self) -> None:
        if not (len(self.w) == len(self.dw) == len(self.ddw) > 0):
            raise ValueError("a flat trajectory needs w, ẇ, ẅ of one length ≥ 1")
        if not np.all(np.isfinite(self.w)):
            raise ValueError("the flat trajectory is not finite")

    @property
    def duration(self) -> float:
        return (len(self.w) - 1) * self.period

    def _between(self, t: float) -> tuple[int, float]:
        """(k, a): t lies a of the way from sample k to k + 1 (a = 0 on a sample; before
        the start and after the end, held at the first or last sample)."""
        s = min(max(t / self.period, 0.0), len(self.w) - 1.0)
        k = math.floor(s + 1e-9)
        a = s - k
        return k, 0.0 if a < 1e-9 else a

    def _rows(self, k0: int, n: int) -> np.ndarray:
        return np.minimum(np.arange(k0, k0 + n), len(self.w) - 1)

    def setpoint(self, t: float) -> np.ndarray:
        """w at t, linear between samples (a controller's state is seldom at a sample's time:
        the pose's exposure plus the command's delay)."""
        k, a = self._between(t)
        if a == 0.0:
            return self.w[k].copy()
        return (1.0 - a) * self.w[k] + a * self.w[k + 1]

    def _window_at(self, p: HeliParams, k: int, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        rows = self._rows(k, horizon + 1)
        held = rows >= len(self.w) - 1  # after the end: hover at the last point
        w, dw, ddw = self.w[rows], self.dw[rows].copy(), self.ddw[rows].copy()
        dw[held], ddw[held] = 0.0, 0.0
        return flat_state(w, dw), flat_input(p, w[:-1], dw[:-1], ddw[:-1])

    def window(self, p: HeliParams, t: float, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """(6.32)–(6.33): x_ref at t, t + T, …, t + NT (N+1, 11) and u_ref over the first N
        (N, 4); between samples, the two neighbouring windows blended linearly."""
        k, a = self._between(t)
        xs, us = self._window_at(p, k, horizon)
        if a == 0.0:
            return xs, us
        xs1, us1 = self._window_at(p, k + 1, horizon)
        return (1.0 - a) * xs + a * xs1, (1.0 - a) * us + a * us1


def held_setpoints(
    points: list[tuple[float, float, float, float, float]], duration: float, period: float
) -> FlatTrajectory:
    """Set points (t, x, y, z, ψ), each held from its time on: steps, zero derivatives."""
    t = np.arange(round(duration / period) + 1) * period
    w = np.zeros((len(t), 4))
    for ti, *wi in points:
        w[t >= ti - 1e-9] = wi
    return FlatTrajectory(period, w, np.zeros_like(w), np.zeros_like(w))


def ruckig_moves(
    points: list[tuple[float, float, float, float, float]],
    duration: float,
    period: float,
    max_velocity: tuple[float, ...],
    max_acceleration: tuple[float, ...],
    max_jerk: tuple[float, ...],
) -> FlatTrajectory:
    """Jerk-limited moves through the set points: Ruckig on the flat outputs.

    At each point's time the target becomes that point, at rest; Ruckig plans the time-
    optimal move from the current (w, ẇ, ẅ) within the limits, so ẅ, hence u (6.27–6.30),
    is continuous and |ẇ|, |ẅ| stay within the limits per flat output.
    """
    from ruckig import InputParameter, OutputParameter, Result, Ruckig

    otg, inp, out = Ruckig(4, period), InputParameter(4), OutputParameter(4)
    first = points[0][1:]
    inp.current_position = list(first)
    inp.current_velocity = inp.current_acceleration = [0.0] * 4
    inp.target_position = list(first)
    inp.target_velocity = inp.target_acceleration = [0.0] * 4
    inp.max_velocity, inp.max_acceleration = list(max_velocity), list(max_acceleration)
    inp.max_jerk = list(max_jerk)
    n = round(duration / period) + 1
    w, dw, ddw = np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 4))
    w[0] = first
    pending = list(points[1:])
    for k in range(1, n):
        while pending and pending[0][0] <= (k - 1) * period + 1e-9:
            inp.target_position = list(pending.pop(0)[1:])
        result = otg.update(inp, out)
        if result not in (Result.Working, Result.Finished):
            raise ValueError(f"Ruckig could not plan the move to {inp.target_position}: {result}")
        w[k], dw[k], ddw[k] = out.new_position, out.new_velocity, out.new_acceleration
        out.pass_to_input(inp)
    return FlatTrajectory(period, w, dw, ddw)


def smooth_phase(t: np.ndarray, rate: float, ramp: float, total: float):
    """A phase φ(t) that runs at `rate` for `total` s with smooth start and stop.

    Over each `ramp` the phase rate follows a raised cosine from 0 to `rate` (and back),
    so φ̇ and φ̈ are continuous. Returns φ, φ̇, φ̈ at t (before 0 and after the end: held).
    """
    if ramp <= 0 or total < 2 * ramp:
        raise ValueError("the trajectory must last at least two ramps, and the ramp be > 0")
    t = np.clip(np.asarray(t, dtype=float), 0.0, total)
    cruise = total - 2 * ramp
    phi0 = rate * ramp / 2  # phase gained during a ramp

    def up(s):  # 0 ≤ s ≤ ramp
        a = math.pi / ramp
        return (
            rate / 2 * (s - np.sin(a * s) / a),
            rate / 2 * (1 - np.cos(a * s)),
            rate / 2 * a * np.sin(a * s),
        )

    phi, dphi, ddphi = (np.zeros_like(t) for _ in range(3))
    a = t < ramp
    phi[a], dphi[a], ddphi[a] = up(t[a])
    b = (t >= ramp) & (t <= ramp + cruise)
    phi[b], dphi[b] = phi0 + rate * (t[b] - ramp), rate
    c = t > ramp + cruise
    s = total - t[c]  # the stop mirrors the start
    p_, d_, dd_ = up(s)
    phi[c], dphi[c], ddphi[c] = 2 * phi0 + rate * cruise - p_, d_, -dd_
    return phi, dphi, ddphi


def periodic(
    kind: str,
    centre: tuple[float, float, float],
    radius: float,
    lap_time: float,
    laps: float,
    ramp: float,
    period: float,
    yaw: float = 0.0,
    yaw_turns_per_lap: float = 2.0,
    start_time: float = 0.0,
    duration: float | None = None,
) -> FlatTrajectory:
    """Circle, pirouette and Ferris wheel (thesis §6.5.4; Kunz 2012), as flat outputs.

    circle: a horizontal circle at constant heading `yaw`; pirouette: the same circle while
    the heading turns `yaw_turns_per_lap` times a lap; ferris_wheel: a circle in the
    vertical x–z plane, starting at its lowest point, at constant heading; figure_eight:
    x = r sin φ, y = (r/2) sin 2φ about the centre (through it twice a lap), constant
    heading. The helicopter waits at the start point until `start_time`, flies `laps` laps
    of `lap_time` s with `ramp` s smooth start and stop, then holds the end point until
    `duration`.
    """
    if kind not in ("circle", "pirouette", "ferris_wheel", "figure_eight"):
        raise ValueError(f"unknown trajectory kind {kind!r}")
    if radius <= 0 or lap_time <= 0 or laps <= 0:
        raise ValueError("radius, lap time and laps must be positive")
    rate = 2 * math.pi / lap_time
    # The cruise lasts so that the whole run, ramps included, turns `laps` laps.
    total = 2 * math.pi * laps / rate + ramp
    end = start_time + total
    duration = end if duration is None else max(duration, end)
    t = np.arange(round(duration / period) + 1) * period
    phi, dphi, ddphi = smooth_phase(t - start_time, rate, ramp, total)
    cx, cy, cz = centre
    w, dw, ddw = np.zeros((len(t), 4)), np.zeros((len(t), 4)), np.zeros((len(t), 4))
    c, s = np.cos(phi), np.sin(phi)
    # Position on the circle and its derivatives by the chain rule in φ.
    if kind == "figure_eight":  # a Lissajous 1:2 figure-eight through the centre
        w[:, 0], w[:, 1], w[:, 2] = cx + radius * s, cy + 0.5 * radius * np.sin(2 * phi), cz
        c2, s2 = np.cos(2 * phi), np.sin(2 * phi)
        dw[:, 0], dw[:, 1] = radius * c * dphi, radius * c2 * dphi
        ddw[:, 0] = -radius * s * dphi**2 + radius * c * ddphi
        ddw[:, 1] = -2 * radius * s2 * dphi**2 + radius * c2 * ddphi
        w[:, 3] = yaw
        return FlatTrajectory(period, w, dw, ddw)
    if kind == "ferris_wheel":
        i, j = 0, 2  # x and z; starts at the bottom: (cx, cz − r)
        w[:, 0], w[:, 1], w[:, 2] = cx + radius * s, cy, cz - radius * c
        d1 = (radius * c, radius * s)
        d2 = (-radius * s, radius * c)
    else:
        i, j = 0, 1  # starts at (cx + r, cy)
        w[:, 0], w[:, 1], w[:, 2] = cx + radius * c, cy + radius * s, cz
        d1 = (-radius * s, radius * c)
        d2 = (-radius * c, -radius * s)
    dw[:, i], dw[:, j] = d1[0] * dphi, d1[1] * dphi
    ddw[:, i] = d2[0] * dphi**2 + d1[0] * ddphi
    ddw[:, j] = d2[1] * dphi**2 + d1[1] * ddphi
    turns = yaw_turns_per_lap if kind == "pirouette" else 0.0
    w[:, 3], dw[:, 3], ddw[:, 3] = yaw + turns * phi, turns * dphi, turns * ddphi
    return FlatTrajectory(period, w, dw, ddw)
