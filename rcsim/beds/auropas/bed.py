"""AuRoPaS (thesis Ch. 5): two PTZ rigs patrol the robot platform; e-pucks evade.

The evaders run the robot bed's whole stack (global eye → blobs → association + EKF →
way-point high level → Dubins → steppers). Each rig: encoders read through the serial
link every T_m (quantised, delivered after the read-out latency) → patrol strategy (SLP,
RLP, static) → pan-tilt MPC (5.5) → the rig's velocity servos; its image rendered at the
camera's frame rate → marker blobs → detections counted. Ground truth scores the
detector and never feeds the count.
"""

from __future__ import annotations

import logging
import math
import time

import mujoco
import numpy as np

from controllers.common.angles import wrap
from controllers.common.roles import PatrolContext
from controllers.epuck.waypoints import WaypointPlanner
from controllers.perception.blobs import colour_blobs
from controllers.ptz.cooperation import SharedView
from controllers.ptz.detect import count_markers
from controllers.ptz.mpc import PanTiltMPC, PanTiltMPCConfig
from rcsim.beds.auropas.maps import PatrolMaps, calibrated, patrol_grid
from rcsim.beds.auropas.recording import AuropasRecording
from rcsim.beds.auropas.rig_errors import Backlash, PlayedView, RigTruth, looked_up
from rcsim.beds.robot.bed import LINK_POLL, RobotBed
from rcsim.config.auropas import AuropasScenario, RigSection
from rcsim.config.base import UserClass
from rcsim.devices.camera import RenderedCamera
from rcsim.devices.imaging import Sensor, SensorConfig
from rcsim.devices.lab_pc import ComputeModel, LabThread
from rcsim.record import Recorder, stats
from rcsim.remote import Unanswered
from rcsim.runner import Task
from rcsim.user_code import build
from rcsim.world import Part

log = logging.getLogger(__name__)
RIG_XML = "ptz_camera/ptz_camera.xml"
MARKER_RADIUS = 0.03  # m, the e-puck's top disc (models/epuck)
PLAY_PERIOD = 0.02  # s between updates of the gears' play
TOGETHER = 0.05  # m: two cameras heading within this of one another head for one spot


def rig_part(truth: RigTruth) -> Part:
    """The rig model as it stands: Table 5.1's numbers written into the MJCF, where the
    true rig differs from them (`rig_errors`) its true pose."""
    spec = truth.spec
    vfov = 2 * math.atan(spec.sensor[1] / (2 * spec.focal))

    def edit(root) -> None:
        if truth.lean != (0.0, 0.0):
            root.find("body", "base").quat = list(truth.lean_quat)
        root.find("body", "pan").pos = [0.0, 0.0, spec.height]
        root.find("body", "tilt").pos = [spec.offset, 0.0, 0.0]
        root.find("camera", "view").pos = list(spec.optical)
        root.find("camera", "view").fovy = math.degrees(vfov)
        root.find("site", "optical_centre").pos = list(spec.optical)

    return Part(
        spec.name,
        RIG_XML,
        "base",
        (spec.base[0], spec.base[1], 0.0),
        math.radians(spec.yaw_deg),
        free=False,
        edit=edit,
    )


SHIPPED_PATROLS = {
    "slp": "controllers.ptz.patrol:SLPPatrol",
    "rlp": "controllers.ptz.patrol:RLPPatrol",
    "static": "controllers.ptz.patrol:StaticPatrol",
    "track": "controllers.ptz.patrol:TrackPatrol",
}


def patrol_spec(s: AuropasScenario) -> UserClass:
    """The patrol strategy to build: a user's class, or a shipped one with its section."""
    if isinstance(s.strategy, UserClass):
        return s.strategy
    section = {"slp": s.slp, "track": s.track}.get(s.strategy)
    params = section.model_dump(mode="json") if section is not None else {}
    if s.cooperation.enabled:
        params["cooperate"] = True
    return UserClass(python=SHIPPED_PATROLS[s.strategy], params=params)


class Rig:
    """One PTZ rig in the loop: its calibration, servos, encoder link, MPC, strategy,
    camera and counts."""

    def __init__(self, spec: RigSection, bed: AuropasBed, index: int):
        s, m = bed.scenario, bed.world.model
        self.spec, self.name, self.index = spec, spec.name, index
        self.cam = calibrated(spec)
        self.grid = patrol_grid(self.cam, spec, bed.plat.search_bounds, s.grid.pan_tilt)
        self.joint = [m.joint(f"{spec.name}/{j}").qposadr[0] for j in ("pan", "tilt")]
        self.dof = [m.joint(f"{spec.name}/{j}").dofadr[0] for j in ("pan", "tilt")]
        e = s.rig_errors
        self.truth = bed.rig_truth[index]
        # What the PC's patrol takes for "the pan-tilt that centres a ground point".
        exact = self.cam.pan_tilt_for
        self.aim = looked_up(exact, self.grid, self.truth.refine) if e.lookup else exact
        self.act = [m.actuator(f"{spec.name}/{a}").id for a in ("pan", "tilt")]
        self.cam_id = m.camera(f"{spec.name}/view").id
        c = s.mpc
        self.mpc = PanTiltMPC(
            PanTiltMPCConfig(
                c.horizon, s.encoder.period, c.Q, c.R, c.sigma, c.rho, c.b_pan, c.b_tilt,
                c.rate, c.v_max,
            )
        )  # fmt: skip
        img = s.ptz_image
        self.camera = RenderedCamera(m, f"{spec.name}/view", img.width, img.height)
        video = SensorConfig(blur_px=img.blur_px, noise_dn=img.noise_dn, stream=img.stream,
                             jpeg_quality=img.jpeg_quality)  # fmt: skip
        self.video = None if video.ideal else Sensor(
            video, img.width, img.height, math.degrees(self.cam.fov[1]),
            np.random.default_rng([s.seed, 36, index]),
        )  # fmt: skip
        self.link_rng = np.random.default_rng([s.seed, 35, index])  # the read-outs' jitter, drops
        self.dropped = 0
        self.play = self.view = None
        if any(e.backlash_deg):
            self.view = PlayedView(m, self.cam_id, spec.offset)
        self.reading: np.ndarray | None = None  # the last read-out, on its way to the PC
        self.z: np.ndarray | None = None  # what the PC knows
        self.strategy = None
        self.pc: LabThread | None = None  # its thread on the surveillance PC
        self.events = 0
        self.visible = 0
        self.frames = 0
        self.seen: list[int] = []  # markers counted a frame
        self.truth_seen: list[int] = []  # evaders at least half in view, from the truth
        self.ref_err_deg: list[float] = []
        self.track_deg: list[float] = []  # the tracking check (strategy: track)
        self.track_cm: list[float] = []
        self.to_path_deg: list[float] = []  # every feed: the distance to the path
        self.track_ref_deg: list[float] = []  # the encoders vs the MPC's reference then
        self.track_ref_cm: list[float] = []  # the image centre vs the reference's ground point
        self.reference: np.ndarray | None = None
        self.sent: list[tuple] = []  # cooperation: (t, pan-tilt read, heading on the ground)
        self.heading: np.ndarray | None = None  # where its window's end centres, on the ground
        self.to_path_cm: list[float] = []
        self.path_z = self.path_xy = None
        self.resolution = math.radians(s.encoder.resolution_deg)

    def read(self, data, early: float = 0.0) -> np.ndarray:
        """The encoders through the serial link: quantised pan (wrapped) and tilt, latched
        `early` s before the nominal instant (to first order in the rate), the tilt off
        by its encoder's zero."""
        q = self.resolution
        rate = np.array([data.qvel[self.dof[0]], data.qvel[self.dof[1]]])
        z = np.array([data.qpos[self.joint[0]], data.qpos[self.joint[1]]]) - early * rate
        z[0] = wrap(float(z[0]))
        z[1] += self.truth.tilt_zero
        return np.round(z / q) * q


class AuropasBed(AuropasRecording, RobotBed):
    """The robot bed with two PTZ rigs patrolling it."""

    def __init__(self, scenario: AuropasScenario, recorder: Recorder | None = None):
        super().__init__(scenario, recorder)
        s = scenario
        self.rigs = [Rig(spec, self, i) for i, spec in enumerate(s.rigs)]
        self.together: list[bool] = []  # per control step: two rigs heading for one spot
        self._guidance()
        self._strategies()
        for rig in self.rigs:  # start looking at the centre of the patrol range
            start = rig.strategy.references(None)[0]
            self.world.data.qpos[rig.joint[0]], self.world.data.qpos[rig.joint[1]] = start
            rig.z = start.copy()
        mujoco.mj_forward(self.world.model, self.world.data)
        for rig in self.rigs:  # what the PC holds should the first read-out be lost
            rig.reading = rig.read(self.world.data)
        T = s.encoder.period
        for i, rig in enumerate(self.rigs):  # the surveillance PC: patrol, then MPC (5.5)
            link = s.remote.patrol.get(rig.name)  # on the real-time clock: the whole loop's time
            rig.pc = self.thread(LabThread(
                "ptz", T, ComputeModel.of(s.compute, "patrol", "ptz_mpc", link=link),
                np.random.default_rng([s.seed, 33, i]), name=rig.name, grid=self.dt,
            ))  # fmt: skip
            rig.pc.watch(rig.strategy)
        self.loop.tasks += [
            Task("ptz_read", T, self._read_task),
            Task("ptz_control", T, self._ptz_task, offset=s.encoder.latency),
            Task("ptz_camera", 1.0 / s.ptz_image.fps, self._ptz_camera_task),
        ]
        if any(r.view for r in self.rigs):  # the servos reverse no faster than ~50 ms
            for rig in self.rigs:
                rig.play = Backlash(s.rig_errors.backlash_deg, self._motors(rig))
            self.loop.tasks.append(Task("ptz_play", max(self.dt, PLAY_PERIOD), self._play_task))
        if not self.rigs[0].pc.instant:  # commands that are ready after their request
            self.loop.tasks.append(Task("ptz_command", LINK_POLL, self._command_task))

    # -- the world and the evaders ------------------------------------------------------
    def _extra_parts(self) -> tuple:
        s = self.scenario
        self.rig_truth = [
            RigTruth.draw(r, s.rig_errors, np.random.default_rng([s.seed, 34, i]))
            for i, r in enumerate(s.rigs)
        ]
        return tuple(rig_part(t) for t in self.rig_truth)

    def _make_planners(self) -> list:
        e = self.scenario.evaders
        pts = np.array([w[:2] for w in e.waypoints])
        lik = np.array([w[2] for w in e.waypoints])
        return [
            WaypointPlanner(
                pts, lik, np.random.default_rng([self.scenario.seed, 300 + i]),
                self.followers[i].radius, e.step, e.clearance, self.plat.search_bounds,
                avoid=self._watched if e.smart else None,
                patience=math.ceil(e.max_wait / self.scenario.navigation.T_nav - 1e-9),
            )
            for i in range(self.n)
        ]  # fmt: skip

    def _watched(self) -> np.ndarray:
        """What a smart evader sees watched: (x, y, r) discs around each camera's view and,
        for an RLP camera, around its current target (the evader knows the target list)."""
        margin = self.scenario.evaders.smart_margin
        discs = []
        for rig in getattr(self, "rigs", []):
            poly = rig.cam.footprint(*rig.z) if rig.z is not None else np.zeros((0, 2))
            if len(poly):
                c = poly.mean(axis=0)
                discs.append((*c, np.max(np.hypot(*(poly - c).T)) + margin))
            if hasattr(rig.strategy, "targets"):  # an RLP's current target (its own list)
                g = rig.cam.centre_ground(*rig.strategy.targets[rig.strategy.index])
                if g is not None:
                    discs.append((*g, 0.2 + margin))
        return np.array(discs).reshape(-1, 3)

    # -- guidance maps and strategies ---------------------------------------------------
    def _guidance(self) -> None:
        m = self.maps = PatrolMaps(self.scenario, self.plat.search_bounds)
        self.ground, self.B, self.importance = m.ground, m.B, m.importance
        self.xi, self.xi_lp, self.coverage_distance = m.xi, m.xi_lp, m.distance

    def _targets(self, rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The importance squares' centres this rig can centre: their pan-tilts,
        importances (the RLP's prioritised positions, §5.2.4) and ground points."""
        lo, hi = np.array(rig.grid.lo), np.array(rig.grid.hi)
        zs, pr, xy = [], [], []
        for x, y, _, value in self.scenario.importance.squares:
            z = np.array(rig.aim(np.array([x, y])))
            if np.all(z >= lo) and np.all(z <= hi):
                zs.append(z)
                pr.append(value)
                xy.append((x, y))
        return np.array(zs).reshape(-1, 2), np.array(pr), np.array(xy).reshape(-1, 2)

    def _peer(self, i: int):
        """Rig i's view of the others, {rig index: (pan-tilt read, heading on the ground)}:
        each one's newest state sent at least the link's latency ago."""
        latency = self.scenario.cooperation.latency_s

        def peer() -> dict:
            now = self.world.data.time + 1e-9
            out = {}
            for j, other in enumerate(self.rigs):
                sent = [state for t, *state in other.sent if t + latency <= now]
                if j != i and sent:
                    out[j] = tuple(sent[-1])
            return out

        return peer

    def _shared(self, i: int):
        """s for rig i: what the others hold in view or have held lately, as reported over
        the link (each report arriving the latency after it left), 1 − Π_j (1 − s_j)."""
        m, c = self.maps, self.scenario.cooperation
        views = {
            j: SharedView(m.coarse_B[i], m.coarse_B[j], m.coarse_importance,
                          self.rigs[i].grid, self.rigs[j].grid, c.memory_s)
            for j in range(len(self.rigs)) if j != i
        }  # fmt: skip
        heard = dict.fromkeys(views, -np.inf)  # the newest report taken in, per rig

        def shared(z, states: dict) -> float:
            now = self.world.data.time + 1e-9
            for j, view in views.items():
                for t, z_j, _ in self.rigs[j].sent:
                    if heard[j] < t and t + c.latency_s <= now:
                        view.seen(t, z_j)
                        heard[j] = t
            free = [1.0 - views[j](z) for j in states]
            return 1.0 - float(np.prod(free))

        return shared

    def _strategies(self) -> None:
        s = self.scenario
        for i, rig in enumerate(self.rigs):
            zs, pr, xy = self._targets(rig)
            ctx = PatrolContext(
                camera=rig.name,
                period=s.encoder.period,
                horizon=s.mpc.horizon,
                pan_range=(float(rig.grid.lo[0]), float(rig.grid.hi[0])),
                tilt_range=(float(rig.grid.lo[1]), float(rig.grid.hi[1])),
                pan_tilt_for=rig.aim,
                seed=s.seed,
                index=i,
                duration=s.duration,
                targets=zs,
                priorities=pr,
                target_points=xy,
                peer=self._peer(i) if s.cooperation.enabled else None,
                shared=self._shared(i) if s.cooperation.enabled else None,
                box=(s.mpc.b_pan, s.mpc.b_tilt),
                grid=rig.grid,
                guidance=self.xi[i],
            )
            # The shipped strategies load through the same path as a user's.
            rig.strategy = build(patrol_spec(s), "patrol", "strategy", ctx, s.encoder.period,
                                 name=rig.name, link=s.remote.patrol.get(rig.name))  # fmt: skip
            self.track(rig.strategy)

    # -- tasks ---------------------------------------------------------------------------
    def _read_task(self, t: float) -> None:
        enc = self.scenario.encoder
        for rig in self.rigs:
            lost, early = rig.link_rng.random(), rig.link_rng.normal(0.0, enc.latency_jitter)
            if lost < enc.drop_probability:  # the PC keeps the last read-out it had
                rig.dropped += 1
                continue
            rig.reading = rig.read(self.world.data, early)

    def _motors(self, rig: Rig) -> np.ndarray:
        return np.array([self.world.data.qpos[j] for j in rig.joint])

    def _play_task(self, t: float) -> None:
        for rig in self.rigs:
            motors = self._motors(rig)
            rig.view.apply(rig.play(motors), motors[1])

    def _ptz_task(self, t: float) -> None:
        """The surveillance PC: the delivered read-out, the strategy, one MPC solve."""
        self._each_rig(t)
        heads = [r.heading for r in self.rigs]
        if len(heads) > 1 and all(h is not None for h in heads):  # two heading for one spot
            gaps = [np.hypot(*(a - b)) for k, a in enumerate(heads) for b in heads[k + 1 :]]
            self.together.append(min(gaps) < TOGETHER)

    def _each_rig(self, t: float) -> None:
        for rig in self.rigs:
            rig.z = rig.reading
            rig.pc.frame(t)  # a frame of the rig's commands: their age, the failsafe
            if rig.pc.failsafe:
                self.world.data.ctrl[rig.act] = 0.0  # the rig holds where it is
            if not rig.pc.free(t):  # still computing the last read-out
                continue
            try:
                window = np.asarray(rig.strategy.references(rig.mpc.plan_z), dtype=float)
            except Unanswered:  # the real-time clock: the loop goes on without it
                rig.pc.unanswered(t)
                continue
            if window.shape != (self.scenario.mpc.horizon, 2) or not np.all(np.isfinite(window)):
                raise ValueError(
                    f"strategy: references() gave a window of shape {window.shape} for "
                    f"{rig.name}: it must be (N = {self.scenario.mpc.horizon}, 2) finite pan, "
                    "tilt (rad)"
                )
            t0 = time.perf_counter()
            u = rig.mpc.solve(rig.z, window)
            rig.pc.submit(t, u, rig.strategy.last_s + time.perf_counter() - t0)
            self._command(rig, t)
            err = rig.z - window[0]
            err[0] = wrap(err[0])
            rig.ref_err_deg.append(float(np.degrees(np.hypot(*err))))
            rig.reference = window[0]
            rig.heading = self._heading(rig, window[-1])
            if self.scenario.cooperation.enabled:  # what it tells the others
                rig.sent.append((t, rig.z.copy(), rig.heading))
                del rig.sent[:-64]
            if hasattr(rig.strategy, "now"):  # a path to follow: Table 5.2's errors
                self._score_track(rig, t)

    def _command(self, rig: Rig, t: float) -> None:
        """The rig's pan-tilt command, once it is ready (at once on the ideal PC)."""
        u = rig.pc.frame(t, count=False)
        if u is not None:
            self.world.data.ctrl[rig.act] = u

    def _command_task(self, t: float) -> None:
        for rig in self.rigs:
            self._command(rig, t)

    def _heading(self, rig: Rig, z: np.ndarray) -> np.ndarray | None:
        """Where a rig's window ends, on the ground: the centre of the importance square
        that holds that point (a pan-tilt through the look-up table misses its square's
        centre by up to half a cell), else the point itself."""
        g = rig.cam.centre_ground(*z)
        if g is None:
            return None
        sq = np.array(self.scenario.importance.squares).reshape(-1, 4)
        inside = np.all(np.abs(sq[:, :2] - g) <= sq[:, 2:3], axis=1)
        if not inside.any():
            return g
        near = np.flatnonzero(inside)[np.argmin(np.hypot(*(sq[inside, :2] - g).T))]
        return sq[near, :2].copy()

    def _score_track(self, rig: Rig, t: float) -> None:
        """Table 5.2's errors, once the path has begun and until its end (or, fed as set
        points, its last set point reached): where the path's clock says (a window feed),
        the encoders against the pan-tilt that centres the path's point now (deg) and the
        true image centre's ground point against it (cm, the thesis' laser pointer); for
        every feed, each one's distance to the path (deg in pan-tilt, cm on the ground)."""
        if getattr(rig.strategy, "done", False):
            return
        rig.track_ref_deg.append(rig.ref_err_deg[-1])
        d, cid = self.world.data, rig.cam_id
        pos, view = d.cam_xpos[cid], -d.cam_xmat[cid].reshape(3, 3)[:, 2]
        hit = pos[:2] - pos[2] / view[2] * view[:2]
        path = getattr(rig.strategy, "path", None)  # a shipped path: its distance to it
        if rig.path_z is None and hasattr(path, "speed"):  # densely, and its pan-tilts
            ts = np.arange(path.start, path.duration + 1e-9, 0.002 / path.speed)
            rig.path_xy = np.array([path(v) for v in ts])
            rig.path_z = np.array([rig.cam.pan_tilt_for(p) for p in rig.path_xy])
        if rig.path_z is not None:
            rig.to_path_deg.append(float(np.degrees(polyline_distance(rig.z, rig.path_z))))
            rig.to_path_cm.append(float(100 * polyline_distance(hit, rig.path_xy)))
        aimed = rig.cam.centre_ground(*rig.reference)  # where the reference centres
        if aimed is not None:
            rig.track_ref_cm.append(float(100 * np.hypot(*(hit - aimed))))
        goal = rig.strategy.now()
        if goal is None:
            return
        z_goal = np.array(rig.cam.pan_tilt_for(goal))
        e = rig.z - z_goal
        e[0] = wrap(e[0])
        rig.track_deg.append(float(np.degrees(np.hypot(*e))))
        rig.track_cm.append(float(100 * np.hypot(*(hit - goal))))

    def _ptz_camera_task(self, t: float) -> None:
        s = self.scenario
        size = (s.ptz_image.width, s.ptz_image.height)
        det = s.detector
        truth = self.world.poses()
        for rig in self.rigs:
            image = rig.camera.capture(self.world.data)
            if rig.video is not None:  # what the frame grabber hands the PC
                image = rig.video.frame([image])
            blobs = colour_blobs(image, det.blue_lower, det.blue_upper, 12)
            pan, tilt = rig.z
            n = count_markers(blobs, rig.cam, pan, tilt, size, MARKER_RADIUS,
                              self.robot.marker_height)  # fmt: skip
            rig.events += max(0, n - rig.visible)  # an event: an evader coming into view
            rig.visible = n
            rig.frames += 1
            rig.seen.append(n)
            rig.truth_seen.append(self._truly_in_view(rig, truth))
            if self.recorder is not None:
                self._record_ptz(t, rig, image, blobs)

    def _truly_in_view(self, rig: Rig, truth: np.ndarray) -> int:
        """Evaders whose marker centre is in the rig's image (MuJoCo's camera pose): the
        detector's score, not the count."""
        d, cid = self.world.data, rig.cam_id
        pos, mat = d.cam_xpos[cid], d.cam_xmat[cid].reshape(3, 3)
        pts = np.c_[truth[:, :2], np.full(len(truth), self.robot.marker_height)] - pos
        local = pts @ mat  # camera frame: x right, y up, z back
        ahead = local[:, 2] < 0
        hfov, vfov = rig.cam.fov
        x = local[:, 0] / -local[:, 2]
        y = local[:, 1] / -local[:, 2]
        inside = ahead & (np.abs(x) <= math.tan(hfov / 2)) & (np.abs(y) <= math.tan(vfov / 2))
        return int(inside.sum())

    # -- results ---------------------------------------------------------------------------
    def close(self) -> None:
        super().close()
        for rig in self.rigs:
            rig.camera.close()

    def results(self) -> dict:
        base = super().results()
        cams = {}
        for rig in self.rigs:
            seen, truth = np.array(rig.seen), np.array(rig.truth_seen)
            cams[rig.name] = {
                "detection_events": rig.events,
                "frames": rig.frames,
                "mean_markers_in_view": round(float(seen.mean()), 4) if len(seen) else None,
                "detector_vs_truth_frames_equal": (
                    round(float(np.mean(seen == truth)), 4) if len(seen) else None
                ),
                "pan_tilt_reference_error_deg": stats(rig.ref_err_deg),
                "mpc_fallbacks": rig.mpc.failures,
                "encoder_readouts_lost": rig.dropped,
                "drawn": self._drawn(rig),  # the true rig against its calibration
                "patrol_range_deg": {
                    "pan": [round(math.degrees(v), 3) for v in (rig.grid.lo[0], rig.grid.hi[0])],
                    "tilt": [round(math.degrees(v), 3) for v in (rig.grid.lo[1], rig.grid.hi[1])],
                },
            }
            if hasattr(rig.strategy, "switches"):
                cams[rig.name]["rlp_switches"] = rig.strategy.switches
            if rig.track_ref_deg:
                cams[rig.name]["tracking"] = {
                    "about": "after the first 5 s, until the path's end: encoders vs the "
                    "pan-tilt that centres the path's point on its clock (deg; a window "
                    "feed only), the true image centre on the ground vs it (cm); each's "
                    "distance to the path (to_path_*); the encoders vs the reference the "
                    "MPC was given (reference_deg: for set points, the current one) and "
                    "the image centre vs the ground point it centres (reference_cm)",
                    "feed": self.scenario.track.feed if self.scenario.track else None,
                    "pan_tilt_error_deg": stats(rig.track_deg[20:]),
                    "ground_error_cm": stats(rig.track_cm[20:]),
                    "to_path_deg": stats(rig.to_path_deg[20:]),
                    "reference_deg": stats(rig.track_ref_deg[20:]),
                    "reference_cm": stats(rig.track_ref_cm[20:]),
                    "to_path_cm": stats(rig.to_path_cm[20:]),
                }
        strategy = self.scenario.strategy
        return {
            **base,
            "strategy": strategy if isinstance(strategy, str) else f"user {strategy.python}",
            "cameras": cams,
            # the share of control steps in which two cameras head for the same spot
            "cameras_heading_together": (
                round(float(np.mean(self.together)), 4) if self.together else None
            ),
            "coverage_distance": {
                k: {m: round(d, 6) for m, d in v.items()} if isinstance(v, dict) else v
                for k, v in self.coverage_distance.items()
            },
            **(
                {"thesis_table_5_2": THESIS_TABLE_5_2}
                if self.scenario.strategy == "track"
                else {"thesis_table_5_3": THESIS_TABLE_5_3}
            ),
        }

    def _drawn(self, rig: Rig) -> dict:
        """What this run drew for the rig (`rig_errors`): zeros on the ideal bed."""
        true, nominal, e = rig.truth.spec, rig.spec, self.scenario.rig_errors
        return {
            "base_offset_m": [
                round(float(a - b), 5) for a, b in zip(true.base, nominal.base, strict=True)
            ],
            "height_offset_m": round(float(true.height - nominal.height), 5),
            "yaw_offset_deg": round(true.yaw_deg - nominal.yaw_deg, 4),
            "lean_deg": [round(math.degrees(v), 4) for v in rig.truth.lean],
            "tilt_zero_deg": round(math.degrees(rig.truth.tilt_zero), 4),
            "lookup_cells": (
                [round(n * rig.truth.refine) for n in self.scenario.grid.pan_tilt]
                if e.lookup else None
            ),
        }  # fmt: skip

    def planner_results(self) -> dict:
        arrivals = sum(p.arrivals for p in self.planners)
        hours = max(self.world.data.time, 1e-9) / 3600.0
        events = sum(rig.events for rig in self.rigs)
        return {
            "evader_arrivals": arrivals,
            "evader_arrivals_per_hour": round(arrivals / hours, 1),
            # every camera's detection events over the evaders' arrivals: what a trip
            # to a way-point costs an evader
            "detections_per_arrival": round(events / arrivals, 3) if arrivals else None,
            "evader_stops": sum(p.stops for p in self.planners),
            "evader_gave_up_waiting": sum(p.gave_up_waiting for p in self.planners),
        }

    def timing(self) -> dict:
        return {"ptz_mpc_ms": {r.name: stats(r.mpc.solve_ms) for r in self.rigs}}

    def headline_figures(self, s: dict) -> str:
        cams = ", ".join(f"{n} {c['detection_events']}" for n, c in s["cameras"].items())
        return f"{s['strategy']}: detection events {cams}"


def polyline_distance(p: np.ndarray, pts: np.ndarray) -> float:
    """The distance from the point p (2,) to the polyline through pts (n, 2)."""
    a, b = pts[:-1], pts[1:]
    ab = b - a
    u = np.clip(
        np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-30), 0, 1
    )
    return float(np.min(np.hypot(*(a + u[:, None] * ab - p).T)))


# Thesis Table 5.2 (camera 2): mean / max errors, pan-tilt (deg) and on the ground (cm).
THESIS_TABLE_5_2 = {
    "straight": {"deg": [0.57, 0.66], "cm": [5.6, 7.4]},
    "curved": {"deg": [0.54, 0.72], "cm": [7.2, 12.9]},
    "edged": {"deg": [0.55, 0.64], "cm": [6.6, 9.1]},
}
# Thesis Table 5.3: average / maximum detections per camera over three 900 s runs.
THESIS_TABLE_5_3 = {
    "rlp": {"cam1": [59.3, 65], "cam2": [67.7, 71]},
    "slp": {"cam1": [21.7, 27], "cam2": [20.3, 24]},
    "static": {"cam1": [17.3, 18], "cam2": [13, 15]},
}
