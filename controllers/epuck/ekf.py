"""Extended Kalman filter on the discrete unicycle (4.43), for a group of robots at once."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.common.angles import wrap_angle


@dataclass(frozen=True)
class EKFConfig:
    """Noise levels (standard deviations); process noise per square-root second."""

    process_pos: float  # m/sqrt(s): wheel slip, quantisation, unmodelled lag
    process_heading: float  # rad/sqrt(s)
    meas_pos: float  # m, blob detector
    meas_heading: float  # rad, blob detector
    initial_pos: float  # m, of the first estimate
    initial_heading: float  # rad


class UnicycleEKF:
    """EKF with state (x, y, θ) per robot and input (u1, u2), thesis (4.43).

    Prediction integrates x_{k+1} = x_k + u1 T [cos θ_k, sin θ_k], θ_{k+1} = θ_k + u2 T
    with the commanded speeds; the measurement is the full pose from the blob detector.
    """

    def __init__(self, initial: np.ndarray, config: EKFConfig):
        initial = np.atleast_2d(np.asarray(initial, dtype=float))
        if initial.shape[1] != 3:
            raise ValueError(f"initial poses must be (n, 3), got {initial.shape}")
        self.config = config
        self.x = initial.copy()
        p0 = np.diag([config.initial_pos**2, config.initial_pos**2, config.initial_heading**2])
        self.P = np.repeat(p0[None], len(initial), axis=0)
        self._q = np.array(
            [config.process_pos**2, config.process_pos**2, config.process_heading**2]
        )
        self.R = np.diag([config.meas_pos**2, config.meas_pos**2, config.meas_heading**2])

    def predict(self, u1: np.ndarray, u2: np.ndarray, dt: float) -> None:
        """Propagate every robot by one input period `dt` (4.43)."""
        th = self.x[:, 2]
        c, s = np.cos(th), np.sin(th)
        self.x[:, 0] += u1 * c * dt
        self.x[:, 1] += u1 * s * dt
        self.x[:, 2] = wrap_angle(th + u2 * dt)
        # F = I + [[0, 0, -u1 s dt], [0, 0, u1 c dt], [0, 0, 0]]: written out, P' = F P Fᵀ.
        a = -u1 * s * dt
        b = u1 * c * dt
        P = self.P
        col2 = P[:, :, 2].copy()
        P[:, :, 0] += a[:, None] * col2
        P[:, :, 1] += b[:, None] * col2
        row2 = P[:, 2, :].copy()
        P[:, 0, :] += a[:, None] * row2
        P[:, 1, :] += b[:, None] * row2
        P[:, [0, 1, 2], [0, 1, 2]] += self._q * dt

    def innovation(self, i: int, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Innovation of a pose measurement for robot i, and its covariance S = P + R."""
        nu = np.asarray(z, dtype=float) - self.x[i]
        nu[2] = wrap_angle(nu[2])
        return nu, self.P[i] + self.R

    def update(self, i: int, z: np.ndarray) -> None:
        """Fuse a pose measurement (x, y, θ) of robot i (H = I)."""
        nu, S = self.innovation(i, z)
        K = np.linalg.solve(S.T, self.P[i].T).T
        self.x[i] += K @ nu
        self.x[i, 2] = wrap_angle(self.x[i, 2])
        I_K = np.eye(3) - K
        self.P[i] = I_K @ self.P[i] @ I_K.T + K @ self.R @ K.T  # Joseph form: stays symmetric PD
