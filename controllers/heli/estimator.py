"""Velocities from Vicon poses: a Kalman filter per axis (thesis §6.3's filtering module).

Each of x, y, z, ψ follows a constant-velocity model driven by white acceleration noise;
the Vicon pose measures the position. The MPC's state takes the velocities rotated into
the heading frame, and the integrators of the position error (6.6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.common.angles import wrap
from controllers.heli.model import NX

# White-acceleration noise of the constant-velocity models (m/s², rad/s²): manoeuvres of
# the mCX2 reach a few m/s² (§6.5.4's trajectories); Vicon's noise (m, rad) per axis.
ACCEL_NOISE = (3.0, 3.0, 3.0, 30.0)
MEAS_NOISE = (0.0005, 0.0005, 0.0005, 0.002)


@dataclass(frozen=True)
class EstimatorConfig:
    period: float = 0.02  # s, the Vicon rate of the lab
    accel_noise: tuple[float, float, float, float] = ACCEL_NOISE
    meas_noise: tuple[float, float, float, float] = MEAS_NOISE
    # A pose whose innovation on an axis exceeds this many σ (of P + R) is not fused on it:
    # a mislabelled marker. None: every pose fused.
    outlier_gate: float | None = None


class PoseVelocityKF:
    """Position and velocity of x, y, z, ψ from poses; the yaw is unwrapped."""

    def __init__(self, config: EstimatorConfig, pose: np.ndarray):
        self.c = config
        T = config.period
        self.F = np.array([[1.0, T], [0.0, 1.0]])
        self.G = np.array([0.5 * T * T, T])
        self.x = np.zeros((4, 2))
        self.x[:, 0] = pose
        self.P = np.repeat(np.diag([1e-6, 1e-2])[None], 4, axis=0)
        self.rejected = 0  # axis-poses left out by the outlier gate
        self._rejecting = [False] * 4  # the last pose was left out, per axis

    def update(self, pose: np.ndarray, periods: int = 1) -> None:
        """One Vicon frame: predict over the `periods` since the last one (more than one
        when frames were lost), then fuse the pose."""
        c = self.c
        z = np.asarray(pose, dtype=float).copy()
        z[3] = self.x[3, 0] + wrap(z[3] - self.x[3, 0])  # unwrap
        F, G = self.F, self.G
        if periods != 1:
            T = periods * c.period
            F, G = np.array([[1.0, T], [0.0, 1.0]]), np.array([0.5 * T * T, T])
        for i in range(4):
            q = c.accel_noise[i] ** 2
            self.x[i] = F @ self.x[i]
            self.P[i] = F @ self.P[i] @ F.T + q * np.outer(G, G)
            s = self.P[i, 0, 0] + c.meas_noise[i] ** 2
            far = c.outlier_gate is not None and (z[i] - self.x[i, 0]) ** 2 > c.outlier_gate**2 * s
            # An outlier is one frame's: a pose that stays far is the helicopter moving (a
            # gust, a missed prediction), fused on its second frame, or the filter would
            # never come back.
            if far and not self._rejecting[i]:
                self._rejecting[i] = True
                self.rejected += 1
                continue
            self._rejecting[i] = False
            k = self.P[i, :, 0] / s
            self.x[i] += k * (z[i] - self.x[i, 0])
            self.P[i] -= np.outer(k, self.P[i, 0])

    def state(self, integrators: np.ndarray) -> np.ndarray:
        """The MPC's state (6.5): positions, yaw, heading-frame velocities, integrators."""
        out = np.zeros(NX)
        out[:4] = self.x[:, 0]
        psi = self.x[3, 0]
        c, s = np.cos(psi), np.sin(psi)
        vx, vy = self.x[0, 1], self.x[1, 1]
        out[4], out[5] = c * vx + s * vy, -s * vx + c * vy
        out[6], out[7] = self.x[2, 1], self.x[3, 1]
        out[8:] = integrators
        return out
