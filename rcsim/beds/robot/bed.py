"""The robot test bed of thesis §4.5 in closed loop.

MuJoCo state → global-eye render → blob detector → association + EKF → high-level
planner (every T_nav) → onboard Dubins follower → stepper device → MuJoCo actuators.
Ground truth goes only to the metrics (metrics.py) and the recording (recording.py).
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable

import numpy as np

from controllers.common.roles import RobotBedContext
from controllers.epuck.dubins import shortest_path
from controllers.epuck.navigation import DubinsFollower, NavigationConfig
from controllers.epuck.random_walk import plan_in_turn
from controllers.epuck.wheels import DiffDriveGeometry
from controllers.perception.blobs import BlobDetector, BlobDetectorConfig
from controllers.perception.pinhole import PinholeCamera
from rcsim.bed import Bed
from rcsim.beds.robot.metrics import THESIS_FIG_4_12, Metrics
from rcsim.beds.robot.recording import RobotRecording
from rcsim.config import as_config
from rcsim.config.base import UserClass
from rcsim.config.robot import RobotScenario
from rcsim.devices.camera import RenderedCamera
from rcsim.devices.frame_process import FramePipeline, FrameResult, FrameSetup, poses_of
from rcsim.devices.imaging import Sensor, SensorConfig
from rcsim.devices.lab_pc import ComputeModel, LabThread
from rcsim.devices.links import DelayConfig, DelayLink
from rcsim.devices.stepper import STEPS_PER_CYCLE, StepperConfig, StepperWheels, out_of_step
from rcsim.record import (
    Columns,
    Recorder,
)
from rcsim.remote import Unanswered
from rcsim.runner import MultiRateLoop, Task
from rcsim.user_code import build
from rcsim.world import GLOBAL_EYE, EpuckWorld, epuck_geometry, platform_geometry

__all__ = ["THESIS_FIG_4_12", "RobotBed", "RobotLeftPlatform", "random_starts"]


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


LINK_POLL = 0.005  # s: how often late messages (frames, references) are looked for


def delay_of(section) -> DelayConfig:
    """A link's delay from a section's `latency_s`, `latency_jitter_s`, `drop_probability`."""
    return DelayConfig(
        latency=section.latency_s,
        jitter=section.latency_jitter_s,
        drop_probability=section.drop_probability,
    )


SHIPPED_PLANNERS = {
    "random_walk": "controllers.epuck.random_walk:RandomWalk",
    "mcmc": "controllers.epuck.mcmc_planner:MCMCPlanner",
}


def planner_spec(scenario: RobotScenario) -> UserClass:
    """The planner to build: a user's class, or a shipped one with its section as params."""
    if isinstance(scenario.planner, UserClass):
        return scenario.planner
    params = getattr(scenario, scenario.planner).model_dump(mode="json")
    if scenario.planner == "mcmc":  # the clearance the design resolves from the bound
        params["clearance"] = scenario.mcmc_separation().clearance
        del params["tracking_bound"]
    return UserClass(python=SHIPPED_PLANNERS[scenario.planner], params=params)


def estimator_spec(scenario: RobotScenario) -> UserClass:
    """The estimator to build: a user's class, or the shipped EKF tracker."""
    if isinstance(scenario.estimator, UserClass):
        return scenario.estimator
    return UserClass(
        python="controllers.epuck.association:EKFTracker",
        params={
            "tracker": scenario.tracker.model_dump(mode="json"),
            "ekf": scenario.ekf.model_dump(mode="json"),
        },
    )


class RobotBed(RobotRecording, Bed):
    """Builds the world, devices and controllers of a robot-bed scenario and runs it."""

    view_name = "platform"  # of the 3-D view

    def __init__(self, scenario: RobotScenario, recorder: Recorder | None = None):
        super().__init__(scenario, recorder)
        s = scenario
        self.rng = np.random.default_rng(s.seed)
        self.plat, self.robot = platform_geometry(), epuck_geometry()
        bounds = self.plat.search_bounds
        if s.robots.start == "random":
            r = self.robot.body_radius
            inner = (bounds[0] + r, bounds[1] - r, bounds[2] + r, bounds[3] - r)
            starts = random_starts(self.rng, s.robots.count, inner, s.start_separation)
        else:
            starts = np.array(s.robots.start, dtype=float)
        self.n = len(starts)
        # The true robots and camera (realism): drawn once per run from their own streams.
        self.true_wheels = self._true_wheels(np.random.default_rng([s.seed, 3]))
        m = s.camera.mount
        mounted = m.offset_m != (0.0, 0.0, 0.0) or m.rpy_deg != (0.0, 0.0, 0.0)
        self.world = EpuckWorld(
            starts, (s.camera.width, s.camera.height), s.physics.timestep, self._extra_parts(),
            self.true_wheels, (m.offset_m, m.rpy_deg) if mounted else None, s.scene.lighting,
        )  # fmt: skip
        self._slip = np.random.default_rng([s.seed, 7]) if s.wheels.slip_std else None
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
        self.planners = self._make_planners()
        # The operator inserts each robot at a known spot (the lab's GUI), to about 1 cm.
        spread = [s.ekf.initial_pos, s.ekf.initial_pos, s.ekf.initial_heading]
        guess = starts + self.rng.normal(0.0, spread, size=starts.shape)
        self.start_guess = guess
        # The shipped controllers load as a user's do (rcsim/user_code.py): one path.
        self.tracker = build(estimator_spec(s), "estimator", "estimator", self.context(),
                             1.0 / s.camera.fps, link=s.remote.estimator)  # fmt: skip
        self.track(self.tracker)
        frame = 1.0 / s.camera.fps
        self.estimator_pc = LabThread(
            "estimator", frame, ComputeModel.of(s.compute, "estimator", link=s.remote.estimator),
            np.random.default_rng([s.seed, 31]), supersedes=False, grid=self.dt,
        )  # fmt: skip
        self.estimator_pc.watch(self.tracker)
        self._estimate = np.array(self.tracker.poses, dtype=float)  # before its first result
        if s.perception:
            self.thread(self.estimator_pc)
        self.group = None
        if not self.planners:
            self.group = build(planner_spec(s), "planner", "planner", self.context(),
                               s.navigation.T_nav, link=s.remote.planner)  # fmt: skip
            self.track(self.group)
            compute = ComputeModel.of(s.compute, "planner", link=s.remote.planner)
            self.planner_pc = self.thread(LabThread(
                "planner", s.navigation.T_nav, compute, np.random.default_rng([s.seed, 32]),
                grid=self.dt,
            ))  # fmt: skip
            self.planner_pc.watch(self.group)
        self.camera: RenderedCamera | None = None
        c = s.camera
        self.frames_link = DelayLink(delay_of(c), np.random.default_rng([s.seed, 5]))
        bt_rng = np.random.default_rng([s.seed, 6])
        self.bluetooth = [DelayLink(delay_of(s.bluetooth), bt_rng) for _ in range(self.n)]
        self._exposure_start: np.ndarray | None = None
        if s.perception:
            hidden = self.world.hidden_from(GLOBAL_EYE, c.width, c.height)
            self.camera = RenderedCamera(self.world.model, GLOBAL_EYE, c.width, c.height,
                                         hidden=hidden)  # fmt: skip
            fovy = float(self.world.model.cam_fovy[self.camera.camera_id])
            sensor = {f.name: getattr(c, f.name) for f in dataclasses.fields(SensorConfig)}
            self.sensor = Sensor(
                SensorConfig(**sensor), c.width, c.height, fovy, np.random.default_rng([s.seed, 4])
            )
            cal = PinholeCamera.from_fov(
                c.width,
                c.height,
                c.calibration.fovy_deg,
                c.calibration.position,
                c.calibration.rpy_deg,
                c.calibration.distortion,
            )
            self.detector = BlobDetector(
                cal, self.robot.marker_height, as_config(s.detector, BlobDetectorConfig)
            )
        self.references = np.full((self.n, 3), np.nan)
        self._columns: dict[str, Columns] = {}  # buffered per-robot series, by what they show
        self._unassigned = False  # detections no track took were shown at the last frame
        self.commands = np.zeros((self.n, 2), dtype=np.int64)
        self.active = np.ones(self.n, dtype=bool)  # robots still on the table
        self.events: list[dict] = []  # robots taken off, when and why
        self.metrics = Metrics(self.n, active=self.active)
        # The closest approach seen (at camera rate, ground truth): m, its pair, when.
        self.closest: tuple[float, tuple[int, int] | None, float | None] = (np.inf, None, None)
        self._predicted_to = 0.0
        self._pc_backlog: deque[tuple[Callable, tuple]] = deque()
        # With frame latency a frame is needed only a latency after it is taken: it is
        # rendered, sensed and detected in a process of its own meanwhile (started with the
        # run, rcsim/devices/frame_process.py), while the physics goes on.
        self._frames: FramePipeline | None = None
        self._frame_times: dict[int, tuple[float, bool]] = {}
        self._last_image_log = -np.inf
        self._control_dt = 1.0 / s.stepper.control_rate
        frame = 1.0 / s.camera.fps
        self.loop = MultiRateLoop(
            self.world.step,
            self.dt,
            [
                Task("predict", self._control_dt, self._predict_task),
                Task("camera", frame, self._camera_task),
                Task("contacts", frame, self._contacts_task),
                Task("planner", s.navigation.T_nav, self._planner_task),
                Task("control", self._control_dt, self._control_task),
                Task("health", s.recording.pose_period, self._health_task),
                Task("record", s.recording.pose_period, self._record_task),
            ],
        )
        if s.perception and c.exposure_s > 0:
            self.loop.tasks.append(
                Task("exposure", frame, self._exposure_task, offset=frame - c.exposure_s)
            )
        self.missed_steps = np.zeros((self.n, 2), dtype=np.int64)  # lost out of step
        if s.stepper.pullout_torque > 0:  # the load's torque peaks within a few ms
            self.loop.tasks.append(Task("pull_out", self.dt, self._pullout_task))
        # Messages that arrive late are looked for every 5 ms (their delivery's resolution).
        if not self.frames_link.ideal:
            self.loop.tasks.append(Task("pc_frames", LINK_POLL, self._frames_task))
        if not self.bluetooth[0].ideal:
            self.loop.tasks.append(Task("bluetooth", LINK_POLL, self._bluetooth_task))
        if self.group is not None and not self.planner_pc.instant:
            self.loop.tasks.append(Task("plan_out", LINK_POLL, self._plan_task))

    def context(self) -> RobotBedContext:
        """What a planner or estimator of the user's is built with: the bed as the lab PC
        knows it (the operator's start poses, the platform, the robots' limits)."""
        s, f = self.scenario, self.followers[0]
        return RobotBedContext(
            robots=self.n,
            search_bounds=tuple(self.plat.search_bounds),
            period=s.navigation.T_nav,
            seed=s.seed,
            starts=self.start_guess.copy(),
            robot_diameter=2 * self.robot.body_radius,
            turn_radius=f.radius,
            v_max=f.v_straight,
            v_arc=f.v_arc,
            u1_min=s.navigation.u1_min,
            u2_max=s.navigation.u2_max,
            camera_period=1.0 / s.camera.fps,
        )

    # -- what a bed built on this one changes ---------------------------------------------
    def _extra_parts(self) -> tuple:
        """Models attached beside the robots (AuRoPaS: the camera rigs)."""
        return ()

    def _make_planners(self) -> list:
        """Each robot's own high level (ReferencePlanner), planned in turn: none here, the
        scenario's `planner` plans the group (AuRoPaS' evaders have their own)."""
        return []

    # -- tasks -------------------------------------------------------------------------
    def _measured_poses(self, t: float, count: bool = False) -> np.ndarray:
        """What the PC knows of the robots at t: the estimator's newest result ready by
        then (its thread, `count`: a frame of its consumer), or ground truth without
        camera."""
        if not self.camera:
            return self.world.poses()
        got = self.estimator_pc.frame(t, count)
        if got is not None:
            self._estimate = got
        return self._estimate.copy()

    # The PC's work on its estimate (predict, fuse a frame, log the estimate) runs in sim
    # order, but behind the physics while it waits for a frame still in a frame worker:
    # queued then, and caught up as frames come back, or at once where the estimate is read
    # (the planner, the end of the run). The same steps on the same inputs: the same
    # numbers, while the frames and the physics share the two cores.
    def _on_pc(self, step: Callable, *args) -> None:
        """`step(*args)` now, or after the PC's steps still waiting for a frame."""
        if self._pc_backlog:
            self._pc_backlog.append((step, args))
            self._catch_up(block=False)
        else:
            step(*args)

    def _catch_up(self, block: bool = True, ending: bool = False) -> None:
        """The PC's queued steps, in order: as far as their frames are processed, or all;
        `ending` the run: but the frames that did not come back (an interrupt)."""
        backlog = self._pc_backlog
        while backlog:
            step, args = backlog[0]
            if step == self._fuse and not (block or args[0].done()):
                if not ending:
                    return
                backlog.popleft()
                continue
            backlog.popleft()
            step(*args)

    def _predict_task(self, t: float) -> None:
        self._on_pc(self._predict, t, self.commands.copy())

    def _predict(self, t: float, commands: np.ndarray, timed: bool = True) -> float:
        """Propagate the estimate to t with the wheel speeds commanded since the last call
        (skipped while the estimator's thread is busy: the next one spans the gap); its
        result to the estimator's thread (`timed`), else its wall time returned."""
        dt = t - self._predicted_to
        if dt <= 0 or (timed and not self.estimator_pc.free(t)):
            return 0.0
        u1, u2 = self.geometry.to_unicycle(commands[:, 0], commands[:, 1])
        self._predicted_to = t  # an unanswered call is still made, late
        try:
            self.tracker.predict(u1, u2, dt)
        except Unanswered:  # the real-time clock: the loop goes on without it
            if not timed:
                raise
            self.estimator_pc.unanswered(t)
            return 0.0
        if timed:
            self.estimator_pc.submit(t, self.tracker.poses.copy(), self.tracker.last_s)
        return self.tracker.last_s

    def _true_wheels(self, rng: np.random.Generator) -> np.ndarray | None:
        """Each robot's true wheel radii and half spacing (n, 3), m; None: the nominal."""
        w, g = self.scenario.wheels, self.robot
        if not (w.radius_std or w.axle_std):
            return None
        r = g.wheel_radius * (1.0 + w.radius_std * rng.standard_normal((self.n, 2)))
        half = 0.5 * g.axle_length * (1.0 + w.axle_std * rng.standard_normal(self.n))
        return np.c_[r, half]

    def _exposure_task(self, t: float) -> None:
        if self.frames_link.ideal:
            self._exposure_start = self.camera.snapshot(self.world.data, count=False)
        else:
            self._exposure_start = poses_of(self.world.data)

    def _camera_task(self, t: float) -> None:
        """The PC's perception: a frame, its detections, the tracker's update (when the
        frame reaches the PC: now, or after the USB stream's latency)."""
        if self.camera is None:
            return
        taken = [] if self._exposure_start is None else [self._exposure_start]
        self._exposure_start = None
        log_image = self._image_due(t)
        truth = self.world.poses()
        if self.frames_link.ideal:
            taken.append(self.camera.snapshot(self.world.data))
            image = self.sensor.frame([self.camera.render(s) for s in taken])
            detections = self.detector.detect(image)
            if self.recorder is not None:
                self._record_frame(t, self.camera.frames, image, detections, log_image)
            self._update(t, detections, truth, t, self.commands, truth)
            return
        taken.append(poses_of(self.world.data))
        self.camera.frames += 1
        index = self.camera.frames
        rec = self.recorder
        keep = rec is not None and (log_image or rec.image_dir is not None)
        self._frame_times[index] = (t, log_image)
        job = self._frame_pipeline().submit(index, taken, self.sensor.draw(), keep)
        self.frames_link.send(t, (job, truth, t))

    def advance(self, duration: float, progress: bool | None) -> None:
        if self.camera is not None and not self.frames_link.ideal:
            self._frame_pipeline()  # started before the first frame: it starts up meanwhile
        super().advance(duration, progress)

    def _frame_pipeline(self) -> FramePipeline:
        if self._frames is None:
            self._frames = FramePipeline(
                FrameSetup(self.world.model, GLOBAL_EYE, self.camera.width, self.camera.height,
                           tuple(self.camera.hidden), self.sensor, self.detector),
                self._frame_back,
            )  # fmt: skip
        return self._frames

    def _frame_back(self, index: int, detections: list, image) -> None:
        """A frame back from the frame process, in order: recorded at the time it was taken."""
        t, log_image = self._frame_times.pop(index)
        if self.recorder is not None:
            self._record_frame(t, index, image, detections, log_image)

    def _frames_task(self, t: float) -> None:
        for job, truth, taken in self.frames_link.receive(t):
            self._pc_backlog.append(
                (self._fuse, (job, t, truth, taken, self.commands.copy(), self.world.poses()))
            )
            self._catch_up(block=False)

    def _fuse(self, job: FrameResult, t: float, truth, taken, commands, truth_now) -> None:
        self._update(t, job.result(), truth, taken, commands, truth_now)

    def _update(self, t: float, detections: list, truth: np.ndarray, taken: float,
                commands: np.ndarray, truth_now: np.ndarray) -> None:  # fmt: skip
        """One frame's detections (taken at `taken`, when the truth was `truth`) fused at t
        (the commands and the truth then): a frame that finds the estimator's thread busy
        is not fused."""
        if not self.estimator_pc.free(t):
            return
        try:
            wall = self._predict(t, commands, timed=False)
            used = self.tracker.update(detections)
        except Unanswered:  # the real-time clock: the loop goes on without it
            self.estimator_pc.unanswered(t)
            return
        self.estimator_pc.submit(t, self.tracker.poses.copy(), wall + self.tracker.last_s)
        self.metrics.frame(detections, used, self.tracker.poses, truth, truth_now)
        if self.recorder is not None:
            self._record_detections(taken, detections, used)

    def _contacts_task(self, t: float) -> None:
        self.metrics.touching(self.world.touching_pairs())
        on = np.flatnonzero(self.active)
        if len(on) > 1:
            p = self.world.poses()[on, :2]
            d = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
            d[np.diag_indices(len(on))] = np.inf
            k = int(np.argmin(d))
            if d.flat[k] < self.closest[0]:
                a, b = divmod(k, len(on))
                self.closest = (float(d.flat[k]), (int(on[min(a, b)]), int(on[max(a, b)])), t)

    def design_separation(self) -> dict | None:
        """The least centre distance the planner's design keeps between two robots, and
        how it is derived; None where the planner states none (a user's, an evader's)."""
        s = self.scenario
        if self.planners or s.planner != "random_walk" or s.random_walk is None:
            return None
        c = s.random_walk.clearance
        return {
            "rule": "random walk: every candidate path checked against the others' over the "
            "period, sampled in time (controllers/epuck/random_walk.py)",
            "clearance_cm": round(100 * c, 2),
            "guaranteed_cm": round(100 * c, 2),
        }

    def separation_results(self) -> dict:
        """The closest approach seen, with its pair and time, beside what the design
        guarantees. The guarantee holds for robots within the design's tracking bound of
        their paths (0 on the ideal bed: on them); where a robot strayed further (ground
        truth against its reference at the period's end, `tracking_error_max_cm`) the
        excess comes off it twice, once a robot, and `tracking_beyond_bound` counts it."""
        gap, pair, when = self.closest
        names = self.world.names
        out: dict = {
            "robot_diameter_cm": round(200 * self.robot.body_radius, 2),
            "min_seen_cm": None if pair is None else round(100 * gap, 2),
            "closest_pair": None if pair is None else [names[pair[0]], names[pair[1]]],
            "closest_at_s": None if when is None else round(when, 3),
        }
        errors = self.metrics.ref_pos_err_true
        out["tracking_error_max_cm"] = round(100 * max(errors), 2) if errors else None
        design = self.design_separation()
        if design is not None:
            out.update(design)
            g = design["guaranteed_cm"]
            out["below_guarantee"] = pair is not None and 100 * gap < g - 1e-9
            bound = design.get("tracking_bound_cm", 0.0)
            if bound > 0:  # where the design states a bound, how often a robot broke it
                out["tracking_beyond_bound"] = int(np.sum(100 * np.asarray(errors) > bound))
        return out

    def separation_headline(self, sep: dict) -> str:
        """Closest approach against the guarantee; a breach names the pair and the time."""
        text = f"closest {sep['min_seen_cm']} cm"
        if "guaranteed_cm" not in sep:
            return text
        beyond = sep.get("tracking_beyond_bound")
        if beyond:
            text += (
                f" (tracking beyond its {sep['tracking_bound_cm']} cm bound {beyond}x, "
                f"up to {sep['tracking_error_max_cm']} cm)"
            )
        if sep.get("below_guarantee"):
            a, b = sep["closest_pair"]
            return (f"{text}: BELOW the guarantee of {sep['guaranteed_cm']} cm, {a}–{b} at "
                    f"t = {sep['closest_at_s']} s (the guarantee assumes robots on their "
                    f"paths; tracking error up to {sep['tracking_error_max_cm']} cm)")  # fmt: skip
        return f"{text} (guaranteed {sep['guaranteed_cm']} cm)"

    def _planner_task(self, t: float) -> None:
        self._catch_up()  # the planner plans on the estimate as of now
        measured = self._measured_poses(t, count=True)
        if not np.isnan(self.references).any():
            errors = self.metrics.references(self.references, measured, self.world.poses())
            self._record_reference_errors(t, *errors)
        if self.planners:  # each evader's own (AuRoPaS): not a role the lab's PC times
            self._dispatch(t, measured, self._plan(t, measured))
            return
        if not self.planner_pc.free(t):  # still planning the last step
            return
        try:
            refs = self._plan(t, measured)
        except Unanswered:  # the real-time clock: the loop goes on without it
            self.planner_pc.unanswered(t)
            return
        self.planner_pc.submit(t, (measured, refs), self.group.last_s)
        self._deliver_plan(t)  # ready now on the ideal PC

    def _deliver_plan(self, t: float, count: bool = False) -> None:
        """The planner's result onto its way once it is ready (the PC sends it at once:
        looked for every 5 ms, and at each wheel-control tick, which counts the frame)."""
        got = self.planner_pc.frame(t, count)
        if got is not None:
            self._dispatch(t, *got)

    def _plan_task(self, t: float) -> None:
        self._deliver_plan(t)

    def _halted(self) -> bool:
        """The robot bed's failsafe: while the planner's or the estimator's results have
        stopped coming, every robot's wheels stop (its follower resumes its path after)."""
        planner = self.group is not None and self.planner_pc.failsafe
        return planner or (self.camera is not None and self.estimator_pc.failsafe)

    def _dispatch(self, t: float, measured: np.ndarray, refs: np.ndarray) -> None:
        """The planner's references (planned on `measured`) onto their way at t."""
        period = self.scenario.navigation.T_nav
        paths = []
        for i in range(self.n):
            self.references[i] = refs[i]
            if self.bluetooth[i].ideal:
                paths.append(self.followers[i].set_reference(measured[i], refs[i], period))
            else:  # the reference and the pose it starts from, over Bluetooth
                self.bluetooth[i].send(t, (measured[i].copy(), refs[i].copy()))
                paths.append(shortest_path(measured[i], refs[i], self.followers[i].radius))
        if self.recorder is not None:
            self._record_plans(t, [p.sample(0.01)[:, :2] for p in paths])

    def _bluetooth_task(self, t: float) -> None:
        period = self.scenario.navigation.T_nav
        for follower, link in zip(self.followers, self.bluetooth, strict=True):
            for start, ref in link.receive(t):
                follower.set_reference(start, ref, period)

    def _plan(self, t: float, measured: np.ndarray) -> np.ndarray:
        """Each robot's next reference pose (n, 3), from the measured poses."""
        if self.planners:
            return plan_in_turn(self.planners, measured, set(np.flatnonzero(~self.active)))
        refs = np.asarray(self.group.plan(measured, None), dtype=float)
        self._check_references(refs)
        return refs

    def _check_references(self, refs: np.ndarray) -> None:
        if refs.shape != (self.n, 3) or not np.all(np.isfinite(refs)):
            raise ValueError(
                f"planner: plan() returned references of shape {refs.shape} (finite: "
                f"{bool(np.all(np.isfinite(refs)))}) for {self.n} robots: it must return "
                f"(n, 3) finite x, y (m), θ (rad)"
            )

    def _control_task(self, t: float) -> None:
        if self.group is not None:  # a frame of the planner's: its age, the failsafe
            self._deliver_plan(t, count=True)
        executed = self.steppers.executed.tolist()
        dt = self._control_dt
        steps = [f.step(e, dt) for f, e in zip(self.followers, executed, strict=True)]
        if self._halted():
            steps = [(0, 0)] * self.n
        elif not self.active.all():
            steps = [s if on else (0, 0) for s, on in zip(steps, self.active, strict=True)]
        self.steppers.command(steps)
        self.commands = self.steppers.commanded.copy()
        speeds = self.steppers.update(dt)
        if self._slip is not None:  # what the wheels roll differs from what they turn
            speeds = speeds * (
                1.0 + self.scenario.wheels.slip_std * self._slip.standard_normal(speeds.shape)
            )
        self.world.set_wheel_speeds(speeds)

    def _pullout_task(self, t: float) -> None:
        torque, pullout = self.world.wheel_torque_demand(), self.scenario.stepper.pullout_torque
        if np.abs(torque).max() > pullout:  # rare: most steps hold
            cycles = out_of_step(torque, pullout)
            cycles[~self.active] = 0
            steps = STEPS_PER_CYCLE * cycles
            self.missed_steps += np.abs(steps)
            self.world.slip_wheels(steps * (2.0 * np.pi / self.scenario.stepper.steps_per_rev))

    def _health_task(self, t: float) -> None:
        """A robot off the table top is taken off (an event, the others go on) where the
        planner can plan without it, else it ends the run; so does an unstable simulation."""
        truth = self.world.poses()
        hx, hy = self.plat.half_size
        off = (
            (np.abs(truth[:, 0]) > hx) | (np.abs(truth[:, 1]) > hy) | (self.world.heights() < -0.02)
        ) & self.active
        for i in np.flatnonzero(~self.active):
            self.world.park(int(i))  # back from its fall since the last look
        for i in np.flatnonzero(off):
            what = (
                f"{self.world.names[i]} left the platform at t = {t:.2f} s, "
                f"at ({truth[i, 0]:.3f}, {truth[i, 1]:.3f}) m"
            )
            if not self._can_remove():
                raise RobotLeftPlatform(what)
            self._remove(int(i), t, truth[i], what)
        self.world.check_warnings()

    def _can_remove(self) -> bool:
        if self.planners:  # robots planned one by one (AuRoPaS' evaders)
            return True
        return self.group is not None and hasattr(self.group, "remove")

    def _remove(self, i: int, t: float, at: np.ndarray, what: str) -> None:
        """What the lab does when a robot falls: it is picked up and out of the run."""
        self.events.append({"t": round(t, 3), "robot": self.world.names[i], "event": what})
        self.active[i] = False
        if self.group is not None:
            self.group.remove(i)
        self.world.park(i)
        self.followers[i].set_reference(at, at, self.scenario.navigation.T_nav)

    # -- results -----------------------------------------------------------------------
    def close(self) -> None:
        if self._frames is not None:
            self._frames.settle()  # the frames still in the workers back, and recorded
        self._catch_up(block=False, ending=True)
        if self._frames is not None:
            self._frames.close()
        if self.camera is not None:
            self.camera.close()
        for series in self._columns.values():
            series.flush()

    def results(self) -> dict:
        self._catch_up(block=False, ending=True)  # after close: what came back
        s = self.scenario
        return {
            "robots": self.n,
            "perception_in_loop": s.perception,
            **self.metrics.report(),
            **self.planner_results(),
            "realism": self.realism_results(),
            "per_robot": self.metrics.per_robot(self.world.names[: self.n]),
            "contacts_by_pair": self.metrics.contacts_by_pair(self.world.names[: self.n]),
            "robots_removed": int((~self.active).sum()),
            "events": self.events,
            "separation": self.separation_results(),
        }

    def realism_results(self) -> dict:
        """The imperfections this run had: the profile, what was drawn, what was seen."""
        out: dict = {"profile": self.scenario.realism}
        if self.true_wheels is not None:
            g = self.robot
            out["wheels_mm"] = {
                name: {
                    "left_radius": round(1e3 * w[0], 4),
                    "right_radius": round(1e3 * w[1], 4),
                    "spacing": round(2e3 * w[2], 4),
                }
                for name, w in zip(self.world.names, self.true_wheels, strict=False)
            }
            out["nominal_mm"] = {"radius": round(1e3 * g.wheel_radius, 4),
                                 "spacing": round(1e3 * g.axle_length, 4)}  # fmt: skip
        if self.scenario.stepper.pullout_torque > 0:
            names = self.world.names[: self.n]
            out["missed_steps"] = {n: self.missed_steps[i].tolist() for i, n in enumerate(names)}
        if not self.frames_link.ideal:
            out["camera_frames"] = self.frames_link.report()
        if not self.bluetooth[0].ideal:
            reports = [b.report() for b in self.bluetooth]
            out["bluetooth"] = {
                "sent": sum(r["sent"] for r in reports),
                "dropped": sum(r["dropped"] for r in reports),
                "latency_ms_max": max(r["latency_ms"]["max"] for r in reports),
            }
        return out

    def planner_results(self) -> dict:
        """The shipped planner's own figures (a user's planner reports none)."""
        planner = self.scenario.planner
        if self.group is None or isinstance(planner, UserClass):
            return {}
        try:
            report = self.group.report()
        except AttributeError as e:  # its process hung or ended: the summary goes without
            return {"planner_report": f"unavailable: {e}"}
        return report if planner == "random_walk" else {planner: report}

    def headline_figures(self, s: dict) -> str:
        t = s["tracking"]
        return (
            f"reference error mean {t['position_error_cm']['mean']} cm / "
            f"{t['heading_error_deg']['mean']} deg (thesis: 1.7 cm / 5.4 deg); "
            f"identity swaps {s['identity_swaps']}; robot contacts {s['robot_contacts']}, "
            + self.separation_headline(s["separation"])
        )
