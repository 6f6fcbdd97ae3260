"""The roles a test bed calls, as small protocols: what a controller must offer to be
plugged in (the shipped classes satisfy them; `isinstance` checks them at run time).

Units are SI throughout; angles in radians, counter-clockwise from +x; poses in the
world frame of the bed (the platform's centre, z up; the flight room's centre on the floor).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class SetpointMPC(Protocol):
    """An MPC driving the state towards a held set point (the helicopter's LTI MPC)."""

    failures: int  # solves that fell back (logged, counted)
    plan_u: np.ndarray | None  # (N, nu) inputs of the last solve
    plan_x: np.ndarray | None  # (N, nx) predicted states of the last solve

    def solve(self, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """The input for state x and set point ref."""
        ...


@runtime_checkable
class TrackingMPC(Protocol):
    """An MPC tracking a reference window (the helicopter's LTV MPC)."""

    failures: int
    plan_u: np.ndarray | None
    plan_x: np.ndarray | None

    def solve(self, x: np.ndarray, xref: np.ndarray, uref: np.ndarray) -> np.ndarray:
        """The input for state x, tracking states xref (N+1, nx) and inputs uref (N, nu)."""
        ...

    def seed(self, plan_x: np.ndarray | None, plan_u: np.ndarray | None) -> None:
        """Start from another controller's plan (a switch mid-flight)."""
        ...


@runtime_checkable
class PoseEstimator(Protocol):
    """Poses of a group of robots from odometry and detections (the robot bed's tracker)."""

    @property
    def poses(self) -> np.ndarray:
        """(n, 3) estimated x, y (m), heading (rad)."""
        ...

    def predict(self, u1: np.ndarray, u2: np.ndarray, dt: float) -> None:
        """Propagate over dt with each robot's speed u1 (m/s) and turn rate u2 (rad/s)."""
        ...

    def update(self, detections: list) -> dict[int, int]:
        """Fuse one frame's detections; returns {track: detection} of those used."""
        ...


@runtime_checkable
class ReferencePlanner(Protocol):
    """The robot bed's high level: the next reference pose of one robot every period."""

    def next_reference(self, pose: np.ndarray, others: np.ndarray) -> tuple[np.ndarray, object]:
        """From the robot's pose (3,) and the others' predicted tracks, its next reference
        pose (3,) and the path that reaches it."""
        ...


@runtime_checkable
class FlightControl(Protocol):
    """The helicopter's lab-PC controller: a Vicon pose in, stick inputs out."""

    kind: str  # the controller in charge, for the record

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        """Stick input (u_x, u_y, u_z, u_ψ) for the pose (x, y, z, ψ) measured at t."""
        ...
