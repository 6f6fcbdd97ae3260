"""Association of blob detections to tracked robots: gating + global nearest neighbour.

A detection may update a robot only inside that robot's validation gate (the Mahalanobis
distance of the innovation below a χ² quantile, Bar-Shalom et al. 2009, §3.3); among the
gated pairs the assignment minimising the summed distance is chosen (Hungarian method).
A robot left without a detection coasts on its prediction, and its covariance is inflated
for every frame it is missed: a robot pushed by another, whose detection fell outside its
gate, is found again once the gate has grown enough.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

from controllers.common.angles import wrap_angle
from controllers.epuck.ekf import EKFConfig, UnicycleEKF
from controllers.perception.blobs import BlobDetection


def associate(
    predicted: np.ndarray, covariances: np.ndarray, measurements: np.ndarray, gate: float
) -> list[tuple[int, int]]:
    """Pairs (track, measurement) of the gated global-nearest-neighbour assignment.

    `predicted` (n, 3) poses with innovation covariances `covariances` (n, 3, 3);
    `measurements` (m, 3); `gate` a squared Mahalanobis distance.
    """
    n, m = len(predicted), len(measurements)
    if n == 0 or m == 0:
        return []
    nu = measurements[None, :, :] - predicted[:, None, :]
    nu[..., 2] = wrap_angle(nu[..., 2])
    s_inv = np.linalg.inv(covariances)
    d2 = np.einsum("nmi,nij,nmj->nm", nu, s_inv, nu)
    big = gate * 1e3 + 1.0
    cost = np.where(d2 <= gate, d2, big)
    rows, cols = linear_sum_assignment(cost)
    return [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if d2[r, c] <= gate]


@dataclass(frozen=True)
class TrackerConfig:
    gate_probability: float  # of a true detection falling inside its robot's gate
    lost_pos: float  # m, added (as a std) to a robot's position for each frame it is missed
    lost_heading: float  # rad, likewise for its heading


class MultiRobotTracker:
    """Poses of a known set of robots from unlabelled detections: EKF + association."""

    def __init__(self, initial: np.ndarray, config: TrackerConfig, ekf: EKFConfig):
        self.config = config
        self.ekf = UnicycleEKF(initial, ekf)
        self._lost = np.diag([config.lost_pos**2, config.lost_pos**2, config.lost_heading**2])
        self.gate = float(chi2.ppf(config.gate_probability, df=3))
        self.missed = np.zeros(len(self.ekf.x), dtype=int)

    @property
    def poses(self) -> np.ndarray:
        return self.ekf.x

    @property
    def covariances(self) -> np.ndarray:
        """(n, 3, 3) each pose's covariance (x, y, θ)."""
        return self.ekf.P

    def predict(self, u1: np.ndarray, u2: np.ndarray, dt: float) -> None:
        self.ekf.predict(u1, u2, dt)

    def update(self, detections: list[BlobDetection]) -> dict[int, int]:
        """Fuse one frame's detections; returns {robot: detection index} of those used."""
        if not detections:
            self.missed += 1
            self.ekf.P += self._lost
            return {}
        z = np.array([[d.x, d.y, d.theta] for d in detections])
        S = self.ekf.P + self.ekf.R
        pairs = associate(self.ekf.x, S, z, self.gate)
        used = dict(pairs)
        for i in range(len(self.missed)):
            if i in used:
                self.ekf.update(i, z[used[i]])
                self.missed[i] = 0
            else:
                self.missed[i] += 1
                self.ekf.P[i] += self._lost
        return used


@dataclass(frozen=True)
class EKFTrackerConfig:
    tracker: TrackerConfig
    ekf: EKFConfig


class EKFTracker(MultiRobotTracker):
    """The shipped tracker as the bed's estimator role (PoseEstimator, rcsim/user_code.py):
    built from the operator's start poses."""

    Config = EKFTrackerConfig

    def __init__(self, config: EKFTrackerConfig, context):
        super().__init__(context.starts, config.tracker, config.ekf)
