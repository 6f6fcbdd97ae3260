"""A flight controller for the mCX2 in rcsim (role FlightControl, docs/controllers.md).

Use it in a helicopter scenario: `controller: {user: {python: ./flight_controller.py:Flight}}`.
`step` gets each Vicon pose (x, y, z (m), ψ (rad)) at 50 Hz and returns the sticks
(u_x, u_y, u_z, u_ψ) the DSM2 link sends; the context holds the reference trajectory and
the identified model (6.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class Flight:
    """A PD controller on the reference's position and heading, hover thrust fed forward."""

    kind = "pd"  # what the recording shows in charge

    @dataclass(frozen=True)
    class Config:
        kp: float = 0.8  # stick per m
        kd: float = 0.6  # stick per m/s
        kz: float = 0.3
        kpsi: float = 0.3  # stick per rad

    def __init__(self, config: Config, context):
        self.c, self.ctx = config, context
        self.hover = context.params.hover_uz
        self.last: np.ndarray | None = None

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        c, ref = self.c, self.ctx.trajectory.setpoint(t)
        vel = np.zeros(4) if self.last is None else (pose - self.last) / self.ctx.period
        self.last = np.array(pose, dtype=float)
        psi = pose[3]
        rot = np.array([[np.cos(psi), np.sin(psi)], [-np.sin(psi), np.cos(psi)]])
        e, v = rot @ (ref[:2] - pose[:2]), rot @ vel[:2]  # in the heading frame
        dpsi = np.angle(np.exp(1j * (ref[3] - psi)))
        u = np.array([
            c.kp * e[0] - c.kd * v[0],
            c.kp * e[1] - c.kd * v[1],
            self.hover + c.kz * (ref[2] - pose[2]) - c.kd * vel[2] * c.kz,
            c.kpsi * dpsi,
        ])  # fmt: skip
        return np.clip(u, self.ctx.u_low, self.ctx.u_high)
