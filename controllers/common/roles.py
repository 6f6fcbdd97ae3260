"""The roles a test bed calls, as small protocols: what a controller must offer to be
plugged in (the shipped classes satisfy them; `isinstance` checks them at run time).

Units are SI throughout; angles in radians, counter-clockwise from +x; poses in the
world frame of the bed (the platform's centre, z up; the flight room's centre on the floor).

Any role's class may also offer `warm_up()`: the bed calls it once before its simulated
clock starts, untimed, for what would otherwise land in the first timed call (a JIT
compile, a solver's set-up, a cache's load). It must leave the controller's state as
it found it.
"""

from __future__ import annotations

from dataclasses import dataclass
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
class GroupPlanner(Protocol):
    """The robot bed's high level for a group planned together (the MCMC chains, §4.5.2):
    every period, all robots' next reference poses at once."""

    def plan(
        self, poses: np.ndarray, measurements: np.ndarray | None, share: bool = False
    ) -> np.ndarray:
        """From the measured poses (n, 3) and the field measured there (n,), the reference
        poses (n, 3) the robots' followers drive to; `share`: the group's best measurement
        goes to every robot (Alg. 4.4). `measurements` is None on a bed without a field."""
        ...


@runtime_checkable
class FlightControl(Protocol):
    """The helicopter's lab-PC controller: a Vicon pose in, stick inputs out."""

    kind: str  # the controller in charge, for the record

    def step(self, pose: np.ndarray, t: float) -> np.ndarray:
        """Stick input (u_x, u_y, u_z, u_ψ) for the pose (x, y, z, ψ) measured at t."""
        ...


@runtime_checkable
class PatrolStrategy(Protocol):
    """AuRoPaS' patrol strategy of one PTZ camera (Ch. 5): what the pan-tilt MPC tracks."""

    def references(self, plan_z: np.ndarray | None) -> np.ndarray:
        """The reference window (N, 2) of pan, tilt (rad) for the MPC's next solve, from
        its last predicted trajectory plan_z (N, 2) (None before the first solve)."""
        ...


# -- what a role's class is built with: Class(config, context) --------------------------
@dataclass(frozen=True)
class RobotBedContext:
    """What the robot bed's PC knows when a planner or estimator is built (§4.5.1)."""

    robots: int
    search_bounds: tuple[float, float, float, float]  # X: xmin, xmax, ymin, ymax (m)
    period: float  # s between plan() calls (T_nav)
    seed: int
    starts: np.ndarray  # (n, 3) the poses the operator inserted the robots at
    robot_diameter: float  # m
    turn_radius: float  # m, the onboard followers' Dubins radius
    v_max: float  # m/s, the fastest wheel speed
    v_arc: float  # m/s, the followers' speed on a Dubins arc
    u1_min: float  # m/s
    u2_max: float  # rad/s
    camera_period: float  # s between update() calls


@dataclass(frozen=True)
class HeliContext:
    """What the helicopter's lab PC knows when its flight controller is built (Ch. 6)."""

    period: float  # s between step() calls (the Vicon rate, 50 Hz)
    start: np.ndarray  # (4,) x, y, z (m), ψ (rad): where the helicopter stands
    params: object  # controllers.heli.model.HeliParams: the identified model (6.5)
    trajectory: object  # reference: .setpoint(t) -> (4,) x, y, z, ψ; .window(p, t, N)
    u_low: np.ndarray  # (4,) stick limits u_x, u_y, u_z, u_ψ
    u_high: np.ndarray
    delay: float = 0.0  # s from the pose's exposure to the command's DSM2 frame (known)
    latency: float = 0.0  # s from the pose's exposure to step()'s t (its arrival, known)


@dataclass(frozen=True)
class PatrolContext:
    """What AuRoPaS' surveillance PC knows when a camera's patrol strategy is built."""

    camera: str  # CAM1, CAM2
    period: float  # s between references() calls (the encoder read-out period)
    horizon: int  # N, rows of the reference window
    pan_range: tuple[float, float]  # rad
    tilt_range: tuple[float, float]  # rad
    pan_tilt_for: object  # (x, y) on the ground (m) -> (pan, tilt) (rad) that centres it
    seed: int
    index: int = 0  # the camera's number, from 0
    duration: float = 0.0  # s, the run's length (an offline reference covers it)
    # The importance squares this camera can centre: their pan-tilts (k, 2) (rad) and
    # importances (k,) (§5.2.4)
    targets: np.ndarray | None = None
    priorities: np.ndarray | None = None
    target_points: np.ndarray | None = None  # (k, 2) m: the squares' centres on the ground
    # Cooperation (scenario `cooperation:`), else None: `peer()` the other cameras' states
    # as they were the link's latency ago, {index: (pan-tilt (2,) rad, where it is heading
    # on the ground (2,) m or None)}; `shared(z, peer())` the share of this camera's
    # importance-weighted view at z that the others' views hold (ptz/cooperation.py)
    peer: object = None
    shared: object = None
    box: tuple[float, float] = (0.0, 0.0)  # rad, (b_pan, b_tilt): a target counts as reached
    grid: object = None  # controllers.ptz.coverage.Grid: the camera's pan-tilt grid
    guidance: np.ndarray | None = None  # ξ on `grid` (§5.2.3), the surveillance PC's map
