"""Worked example: an LQR flight controller for the mCX2 (docs/controllers.md).

Built from the project's model: the hover linearisation (6.13) of the identified (6.5) at
the reference's heading, Euler-discretised (6.15), a discrete LQR on it (scipy), the
velocities from the project's Kalman filter, the state predicted over the known delay to
the DSM2 frame with (6.5), the integrators of (6.6) for offset-free hover, and the flat
reference's state and input (§6.4) fed forward. Compare it with the
shipped LTV MPC on the circle:

    rcsim run docs/examples/heli_circle_lqr.yaml
    rcsim run heli_circle_ltv

Only numpy, scipy and controllers/ (never rcsim or mujoco): it would run on the lab PC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_are

from controllers.heli.estimator import EstimatorConfig, PoseVelocityKF
from controllers.heli.model import dynamics, euler, hover_linearisation


class LQRFlight:
    """u = u_ref − K (x − x_ref), K from the DARE of the heading's hover linearisation."""

    kind = "lqr"

    @dataclass(frozen=True)
    class Config:
        # State weights: x, y, z, ψ, ẋ, ẏ, ż, ψ̇ (heading frame), integrators x, y, z.
        q: tuple[float, ...] = (4.0, 4.0, 60.0, 4.0, 1.0, 1.0, 2.0, 0.05, 0.5, 0.5, 8.0)
        r: tuple[float, ...] = (1.0, 1.0, 4.0, 8.0)  # u_x, u_y, u_z, u_ψ
        yaw_step_deg: float = 5.0  # headings a gain is cached for

    def __init__(self, config: Config, context):
        self.c, self.ctx = config, context
        self.p = context.params
        self.kf = PoseVelocityKF(EstimatorConfig(period=context.period), context.start)
        self.integrators = np.zeros(3)
        self.gains: dict[int, np.ndarray] = {}
        self.f = dynamics(self.p)
        self.u = np.array([0.0, 0.0, self.p.hover_uz, 0.0])

    def _gain(self, yaw: float) -> np.ndarray:
        key = round(float(np.rad2deg(yaw)) / self.c.yaw_step_deg)
        if key not in self.gains:
            A, B, c = hover_linearisation(self.p, np.deg2rad(key * self.c.yaw_step_deg))
            Ad, Bd, _ = euler(A, B, c, self.ctx.period)
            Q, R = np.diag(self.c.q), np.diag(self.c.r)
            P = solve_discrete_are(Ad, Bd, Q, R)
            self.gains[key] = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
        return self.gains[key]

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        self.kf.update(pose)
        x = self.kf.state(self.integrators)
        d = self.ctx.delay  # the state when this command acts; the last one acts till then
        x = x + d * np.array(self.f(x, self.u, x[:3])).ravel()
        xref, uref = self.ctx.trajectory.window(self.p, t + d, 1)
        e = x - xref[0]
        e[3] = np.angle(np.exp(1j * e[3]))
        e[8:] = self.integrators
        u = uref[0] - self._gain(float(xref[0, 3])) @ e
        ref = self.ctx.trajectory.setpoint(t)
        self.integrators += self.ctx.period * self.p.ki * (x[:3] - ref[:3])  # (6.6)
        self.u = np.clip(u, self.ctx.u_low, self.ctx.u_high)
        return self.u
