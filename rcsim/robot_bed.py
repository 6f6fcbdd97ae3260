"""The robot test bed of thesis §4.5 in closed loop.

MuJoCo state → global-eye render → blob detector → association + EKF → high-level
planner (every T_nav) → onboard Dubins follower → stepper device → MuJoCo actuators.
Ground truth goes only to the metrics and the recording.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from controllers.common.angles import wrap_angle
from controllers.epuck.association import MultiRobotTracker, TrackerConfig
from controllers.epuck.ekf import EKFConfig
from controllers.epuck.navigation import DubinsFollower, NavigationConfig
from controllers.epuck.random_walk import (
    RandomWalkConfig,
    RandomWalkPlanner,
    positions_over_period,
    standing,
)
from controllers.epuck.wheels import DiffDriveGeometry
from controllers.perception.blobs import BlobDetector, BlobDetectorConfig
from controllers.perception.pinhole import PinholeCamera
from rcsim.devices.camera import RenderedCamera
from rcsim.devices.stepper import StepperConfig, StepperWheels
from rcsim.record import Recorder, stats
from rcsim.runner import MultiRateLoop, Task
from rcsim.scenario import RobotScenario, as_config
from rcsim.world import GLOBAL_EYE, EpuckWorld, epuck_geometry, platform_geometry

# Thesis Fig. 4.12 (hardware, 6 robots, 80 min): mean errors between reference and measurement.
THESIS_FIG_4_12 = {"mean_position_error_cm": 1.7, "mean_heading_error_deg": 5.4}


class RobotLeftPlatform(RuntimeError):
    """A robot drove off the table top: the run cannot go on."""


def random_starts(rng: np.random.Generator, n: int, bounds, min_sep: float) -> np.ndarray:
    """n poses uniform in `bounds` (xmin, xmax, ymin, ymax), pairwise ≥ min_sep apart."""
    xmin, xmax, ymin, ymax = bounds
    starts: list[np.ndarray] = []
    for _ in range(100_000):
        p = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax), rng.uniform(-np.pi, np.pi)])
        if all(np.hypot(*(p[:2] - q[:2])) >= min_sep for q in starts):
            starts.append(p)
            if len(starts) == n:
                return np.array(starts)
    raise ValueError(f"could not place {n} robots {min_sep} m apart; lower robots.count")


@dataclass
class Metrics:
    """What the summary reports, gathered while the run goes."""

    ref_pos_err: list[float] = field(default_factory=list)  # m, measured vs reference
    ref_head_err: list[float] = field(default_factory=list)  # rad
    ref_pos_err_true: list[float] = field(default_factory=list)  # m, ground truth vs reference
    ref_head_err_true: list[float] = field(default_factory=list)
    est_pos_err: list[float] = field(default_factory=list)  # m, estimate vs ground truth
    est_head_err: list[float] = field(default_factory=list)
    det_pos_err: list[float] = field(default_factory=list)  # m, raw detection vs ground truth
    det_head_err: list[float] = field(default_factory=list)
    contacts: int = 0  # robot-robot contacts begun (bodies touching), seen at camera rate
    frames: int = 0
    missed: int = 0  # robot-frames without an associated detection
    swaps: int = 0


class RobotBed:
    """Builds the world, devices and controllers of a robot-bed scenario and runs it."""

    def __init__(self, scenario: RobotScenario, recorder: Recorder | None = None):
        s = self.scenario = scenario
        self.recorder = recorder
        self.rng = np.random.default_rng(s.seed)
        self.plat, self.robot = platform_geometry(), epuck_geometry()
        bounds = self.plat.search_bounds
        if s.robots.start == "random":
            r = self.robot.body_radius
            inner = (bounds[0] + r, bounds[1] - r, bounds[2] + r, bounds[3] - r)
            starts = random_starts(self.rng, s.robots.count, inner, s.robots.min_separation)
        else:
            starts = np.array(s.robots.start, dtype=float)
        self.n = len(starts)
        self.world = EpuckWorld(starts, (s.camera.width, s.camera.height), s.physics.timestep)
        self.dt = float(self.world.model.opt.timestep)
        self.steppers = StepperWheels(
            self.n, as_config(s.stepper, StepperConfig, exclude=("control_rate",))
        )
        self.geometry = DiffDriveGeometry(
            self.robot.wheel_radius,
            self.robot.axle_length,
            s.stepper.steps_per_rev,
            s.stepper.max_steps_per_s,
        )
        nav = as_config(s.navigation, NavigationConfig, exclude=("T_nav",))
        self.followers = [DubinsFollower(self.geometry, nav) for _ in range(self.n)]
        self.planner = RandomWalkPlanner(
            self.rng,
            bounds,
            self.followers[0],
            s.navigation.T_nav,
            as_config(s.random_walk, RandomWalkConfig),
        )
        # The operator inserts each robot at a known spot (the lab's GUI), to about 1 cm.
        spread = [s.ekf.initial_pos, s.ekf.initial_pos, s.ekf.initial_heading]
        guess = starts + self.rng.normal(0.0, spread, size=starts.shape)
        self.tracker = MultiRobotTracker(
            guess, as_config(s.tracker, TrackerConfig), as_config(s.ekf, EKFConfig)
        )
        self.camera: RenderedCamera | None = None
        if s.perception:
            c = s.camera
            self.camera = RenderedCamera(self.world.model, GLOBAL_EYE, c.width, c.height)
            cal = PinholeCamera.from_fov(
                c.width,
                c.height,
                c.calibration.fovy_deg,
                c.calibration.position,
                c.calibration.rpy_deg,
            )
            self.detector = BlobDetector(
                cal, self.robot.marker_height, as_config(s.detector, BlobDetectorConfig)
            )
        self.references = np.full((self.n, 3), np.nan)
        self.commands = np.zeros((self.n, 2), dtype=np.int64)
        self.metrics = Metrics()
        self._swapped = np.zeros(self.n, dtype=bool)
        self._touching: set[tuple[int, int]] = set()
        self._predicted_to = 0.0
        self._last_image_log = -np.inf
        self._control_dt = 1.0 / s.stepper.control_rate
        self.loop = MultiRateLoop(
            self.world.step,
            self.dt,
            [
                Task("predict", self._control_dt, self._predict_task),
                Task("camera", 1.0 / s.camera.fps, self._camera_task),
                Task("planner", s.navigation.T_nav, self._planner_task),
                Task("control", self._control_dt, self._control_task),
                Task("record", s.recording.pose_period, self._record_task),
            ],
        )
        self.wall_time = 0.0

    # -- tasks -------------------------------------------------------------------------
    def _measured_poses(self) -> np.ndarray:
        """What the PC knows of the robots: the tracker's, or ground truth without camera."""
        return self.tracker.poses.copy() if self.camera else self.world.poses()

    def _predict_task(self, t: float) -> None:
        """Propagate the EKF to t with the wheel speeds commanded since the last call."""
        dt = t - self._predicted_to
        if dt > 0:
            u1, u2 = self.geometry.to_unicycle(self.commands[:, 0], self.commands[:, 1])
            self.tracker.predict(u1, u2, dt)
            self._predicted_to = t

    def _camera_task(self, t: float) -> None:
        if self.camera is None:
            return
        self._predict_task(t)
        image = self.camera.capture(self.world.data)
        detections = self.detector.detect(image)
        used = self.tracker.update(detections)
        truth = self.world.poses()
        m = self.metrics
        m.frames += 1
        m.missed += self.n - len(used)
        est = self.tracker.poses
        m.est_pos_err.extend(np.hypot(*(est[:, :2] - truth[:, :2]).T))
        m.est_head_err.extend(np.abs(wrap_angle(est[:, 2] - truth[:, 2])))
        if detections:
            z = np.array([(d.x, d.y, d.theta) for d in detections])
            dist = np.hypot(z[:, None, 0] - truth[None, :, 0], z[:, None, 1] - truth[None, :, 1])
            j = np.argmin(dist, axis=1)
            m.det_pos_err.extend(dist[np.arange(len(z)), j])
            m.det_head_err.extend(np.abs(wrap_angle(z[:, 2] - truth[j, 2])))
        # A swap: a track's estimate is nearer another robot than its own.
        gaps = np.hypot(est[:, None, 0] - truth[None, :, 0], est[:, None, 1] - truth[None, :, 1])
        swapped = np.argmin(gaps, axis=1) != np.arange(self.n)
        m.swaps += int(np.sum(swapped & ~self._swapped))
        self._swapped = swapped
        touching = self.world.touching_pairs()
        m.contacts += len(touching - self._touching)
        self._touching = touching
        rec = self.recorder
        if rec is not None:
            rec.save_frame(GLOBAL_EYE, self.camera.frames, image)
            if t - self._last_image_log >= self.scenario.recording.image_period:
                rec.set_time(t)
                rec.image(f"world/{GLOBAL_EYE}", image)
                self._last_image_log = t
            if detections:
                rec.set_time(t)
                rec.log(
                    "world/detections",
                    rr.Points3D(
                        [[d.x, d.y, self.robot.marker_height] for d in detections],
                        radii=0.008,
                        colors=[255, 200, 0],
                    ),
                )

    def _planner_task(self, t: float) -> None:
        measured = self._measured_poses()
        truth = self.world.poses()
        m = self.metrics
        if not np.isnan(self.references).any():
            for ref, meas, true in zip(self.references, measured, truth, strict=True):
                m.ref_pos_err.append(float(np.hypot(*(meas[:2] - ref[:2]))))
                m.ref_head_err.append(float(abs(wrap_angle(meas[2] - ref[2]))))
                m.ref_pos_err_true.append(float(np.hypot(*(true[:2] - ref[:2]))))
                m.ref_head_err_true.append(float(abs(wrap_angle(true[2] - ref[2]))))
        paths = []
        # Robots not yet replanned this period stand where they are; those replanned drive
        # their new paths: each new path must keep clear of both.
        tracks = [standing(p) for p in measured]
        period = self.scenario.navigation.T_nav
        for i in range(self.n):
            others = np.array(tracks[:i] + tracks[i + 1 :])
            ref, path = self.planner.next_reference(measured[i], others)
            self.references[i] = ref
            self.followers[i].set_reference(measured[i], ref, period)
            tracks[i] = positions_over_period(path)
            paths.append(path.sample(0.01)[:, :2])
        if self.recorder is not None:
            rec = self.recorder
            rec.set_time(t)
            h = np.full((self.n, 1), 0.002)
            rec.log(
                "world/references",
                rr.Arrows3D(
                    origins=np.hstack([self.references[:, :2], h]),
                    vectors=np.c_[
                        0.06 * np.cos(self.references[:, 2]),
                        0.06 * np.sin(self.references[:, 2]),
                        np.zeros(self.n),
                    ],
                    colors=[220, 40, 40],
                    labels=self.world.names,
                ),
            )
            rec.log(
                "world/dubins_paths",
                rr.LineStrips3D(
                    [np.c_[p, np.full(len(p), 0.001)] for p in paths],
                    colors=[220, 40, 40],
                    radii=0.002,
                ),
            )

    def _control_task(self, t: float) -> None:
        executed = self.steppers.executed.tolist()
        dt = self._control_dt
        self.steppers.command(
            [f.step(e, dt) for f, e in zip(self.followers, executed, strict=True)]
        )
        self.commands = self.steppers.commanded.copy()
        self.world.set_wheel_speeds(self.steppers.update(dt))

    def _record_task(self, t: float) -> None:
        truth = self.world.poses()
        hx, hy = self.plat.half_size
        off = (
            (np.abs(truth[:, 0]) > hx) | (np.abs(truth[:, 1]) > hy) | (self.world.heights() < -0.02)
        )
        if off.any():
            i = int(np.argmax(off))
            raise RobotLeftPlatform(
                f"{self.world.names[i]} left the platform at t = {t:.2f} s, "
                f"at ({truth[i, 0]:.3f}, {truth[i, 1]:.3f}) m"
            )
        self.world.check_warnings()
        rec = self.recorder
        if rec is None:
            return
        rec.set_time(t)
        z = self.robot.marker_height
        est = self._measured_poses()
        for name, poses, colour in (
            ("truth", truth, [40, 160, 40]),
            ("estimate", est, [40, 80, 230]),
        ):
            rec.log(
                f"world/robots/{name}",
                rr.Arrows3D(
                    origins=np.c_[poses[:, :2], np.full(self.n, z)],
                    vectors=np.c_[
                        0.05 * np.cos(poses[:, 2]), 0.05 * np.sin(poses[:, 2]), np.zeros(self.n)
                    ],
                    colors=colour,
                    labels=self.world.names,
                ),
            )
        err = np.hypot(*(est[:, :2] - truth[:, :2]).T)
        rec.log("errors/estimate_cm", rr.Scalars(100.0 * err))

    # -- running -----------------------------------------------------------------------
    def log_static(self) -> None:
        rec = self.recorder
        if rec is None:
            return
        hx, hy = self.plat.half_size
        sx, sy = self.plat.search_half_size
        rec.log(
            "world/table",
            rr.Boxes3D(half_sizes=[hx, hy, 0.005], centers=[0, 0, -0.005], colors=[200, 200, 190]),
            static=True,
        )
        rec.log(
            "world/search_space",
            rr.LineStrips3D(
                [
                    [
                        [-sx, -sy, 0.001],
                        [sx, -sy, 0.001],
                        [sx, sy, 0.001],
                        [-sx, sy, 0.001],
                        [-sx, -sy, 0.001],
                    ]
                ],
                colors=[90, 90, 90],
                radii=0.004,
            ),
            static=True,
        )
        if self.camera is not None:
            c = self.scenario.camera
            cal = self.detector.camera
            # Rerun's pinhole frame is x right, y down, z forward; the calibration's is
            # x right, y up, z backward.
            rdf = cal.rotation * np.array([1.0, -1.0, -1.0])
            rec.log(
                f"world/{GLOBAL_EYE}",
                rr.Transform3D(translation=cal.position, mat3x3=rdf),
                static=True,
            )
            rec.log(
                f"world/{GLOBAL_EYE}",
                rr.Pinhole(
                    focal_length=[cal.fx, cal.fy],
                    principal_point=[cal.cx + 0.5, cal.cy + 0.5],
                    width=c.width,
                    height=c.height,
                    image_plane_distance=0.4,
                ),
                static=True,
            )

    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        """Run the scenario; returns the summary (also when interrupted, with a status)."""
        duration = self.scenario.duration if duration is None else duration
        self.log_static()
        start = time.perf_counter()
        status, error = "completed", None
        try:
            self.loop.run(duration, progress)
        except KeyboardInterrupt:
            status = "interrupted"
        except Exception as e:
            status, error = "failed", f"{type(e).__name__}: {e}"
            raise
        finally:
            self.wall_time = time.perf_counter() - start
            self.status, self.error = status, error
            if self.camera is not None:
                self.camera.close()
        return self.summary()

    def headline(self) -> str:
        s = self.summary()
        t = s["tracking"]
        return (
            f"{s['scenario']}: {s['sim_time_s']:.0f} s simulated, real-time factor "
            f"{s['timing']['real_time_factor']}; reference error mean "
            f"{t['position_error_cm']['mean']} cm / {t['heading_error_deg']['mean']} deg "
            f"(thesis: 1.7 cm / 5.4 deg); identity swaps {s['identity_swaps']}"
        )

    def summary(self) -> dict:
        m, s = self.metrics, self.scenario
        cm = lambda v: [100.0 * x for x in v]  # noqa: E731
        deg = lambda v: list(np.rad2deg(v))  # noqa: E731
        sim_time = self.loop.time
        return {
            "scenario": s.name,
            "seed": s.seed,
            "status": getattr(self, "status", "not run"),
            "error": getattr(self, "error", None),
            "sim_time_s": round(sim_time, 6),
            "robots": self.n,
            "perception_in_loop": s.perception,
            "tracking": {
                "about": "reference pose vs measured pose when the next reference is issued "
                "(thesis Fig. 4.12)",
                "position_error_cm": stats(cm(m.ref_pos_err)),
                "heading_error_deg": stats(deg(m.ref_head_err)),
                "ground_truth_position_error_cm": stats(cm(m.ref_pos_err_true)),
                "ground_truth_heading_error_deg": stats(deg(m.ref_head_err_true)),
                "thesis_fig_4_12": THESIS_FIG_4_12,
            },
            "perception": {
                "frames": m.frames,
                "missed_detections": m.missed,
                "estimate_position_error_cm": stats(cm(m.est_pos_err)),
                "estimate_heading_error_deg": stats(deg(m.est_head_err)),
                "detection_position_error_cm": stats(cm(m.det_pos_err)),
                "detection_heading_error_deg": stats(deg(m.det_head_err)),
            },
            "identity_swaps": m.swaps,
            "robot_contacts": m.contacts,
            "planner_stops": self.planner.stops,
            "timing": {
                "about": "wall-clock figures: the only part of a summary that varies between "
                "runs of the same seed",
                "wall_time_s": round(self.wall_time, 3),
                "real_time_factor": round(sim_time / self.wall_time, 2) if self.wall_time else None,
            },
        }
