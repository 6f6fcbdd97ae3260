"""The RCopterX test bed in closed loop: one mCX2 under LTI MPC (thesis Ch. 6).

MuJoCo state → Vicon (rate, noise, latency) → Kalman filter + integrators + MPC on the
lab PC (at the Vicon rate) → DSM2 frames (50 Hz, quantised, maybe lost) → helicopter
plant (rotors, flybar, drag, gyro) → MuJoCo. Ground truth reaches only the summary and
the recording.
"""

from __future__ import annotations

import json
import math
import time

import mujoco
import numpy as np
import rerun as rr

from controllers.heli.estimator import EstimatorConfig, HoverController
from controllers.heli.model import X_HIGH, X_LOW, HeliParams
from controllers.heli.mpc import LTIMPC, MPCConfig
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.devices.links import Dsm2Config, Dsm2Link, Vicon, ViconConfig
from rcsim.paths import model_file, scenarios_dir
from rcsim.record import Recorder, stats
from rcsim.runner import MultiRateLoop, Task
from rcsim.scenario import HeliScenario

ROOM_XML = "flight_room/flight_room.xml"
HELI_XML = "mcx2/mcx2.xml"


def compose_room() -> mujoco.MjModel:
    """The flight room with one mCX2 attached (dm_control.mjcf)."""
    from dm_control import mjcf

    room = mjcf.from_path(str(model_file(ROOM_XML)))
    heli = mjcf.from_path(str(model_file(HELI_XML)))
    heli.find("body", "mcx2").freejoint.remove()
    frame = room.attach(heli)
    frame.add("freejoint", name="root")
    return mujoco.MjModel.from_xml_string(room.to_xml_string(), room.get_assets())


class HeliBed:
    """Builds the room, the plant, the links and the controller of a scenario; runs it."""

    def __init__(self, scenario: HeliScenario, recorder: Recorder | None = None):
        s = self.scenario = scenario
        self.recorder = recorder
        self.model = compose_room()
        if s.physics.timestep is not None:
            self.model.opt.timestep = s.physics.timestep
        self.data = mujoco.MjData(self.model)
        prefix = "mcx2/"
        self.plant = HelicopterPlant(self.model, prefix)
        free = self.model.body(prefix).jntadr[0]
        self.qpos = self.model.jnt_qposadr[free]
        self.qvel = self.model.jnt_dofadr[free]
        x, y, z, yaw = s.start
        self.data.qpos[self.qpos : self.qpos + 7] = (
            x,
            y,
            z,
            math.cos(yaw / 2),
            0,
            0,
            math.sin(yaw / 2),
        )
        self.plant.reset(self.plant.mass * self.plant.gravity)
        mujoco.mj_forward(self.model, self.data)
        rng = np.random.default_rng(s.seed)
        self.link = Dsm2Link(
            Dsm2Config(s.dsm2.rate, s.dsm2.resolution, s.dsm2.drop_probability), rng
        )
        v = s.vicon
        self.vicon = Vicon(ViconConfig(v.rate, v.position_noise, v.yaw_noise, v.latency), rng)
        params = HeliParams.from_mapping(
            json.loads((scenarios_dir() / s.controller.model).read_text())
        )
        c = s.controller
        period = 1.0 / v.rate
        mpc = LTIMPC(
            params,
            MPCConfig(horizon=c.horizon, period=period, solver=c.solver),
            yaw=s.references[0][4],
        )
        self.controller = HoverController(mpc, EstimatorConfig(period=period), np.array(s.start))
        self.u = np.array([0.0, 0.0, params.hover_uz, 0.0])
        self.received = self.u.copy()
        self.dt = float(self.model.opt.timestep)
        self.errors: list[np.ndarray] = []
        self.solve_ms: list[float] = []
        self.violations = 0
        self.loop = MultiRateLoop(
            self._physics,
            self.dt,
            [
                Task("vicon", 1.0 / v.rate, self._vicon_task),
                Task("dsm2", 1.0 / s.dsm2.rate, self._dsm2_task),
                Task("record", s.recording.pose_period, self._record_task),
            ],
        )
        self.wall_time = 0.0
        self.status, self.error = "not run", None

    def reference(self, t: float) -> np.ndarray:
        ref = self.scenario.references[0]
        for r in self.scenario.references:
            if r[0] <= t + 1e-12:
                ref = r
        return np.array(ref[1:])

    def pose(self) -> np.ndarray:
        q = self.data.qpos[self.qpos : self.qpos + 7]
        w, x, y, z = q[3:]
        return np.array(
            [q[0], q[1], q[2], math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))]
        )

    def _physics(self, n: int) -> None:
        for _ in range(n):  # the plant acts every physics step (motor lag, flybar)
            self.plant.apply(self.data, self.received, self.dt)
            mujoco.mj_step(self.model, self.data)

    def _vicon_task(self, t: float) -> None:
        self.vicon.capture(t, self.pose())
        pose = self.vicon.receive(t)
        if pose is None:
            return
        t0 = time.perf_counter()
        self.u = self.controller.step(pose, self.reference(t))
        self.solve_ms.append(1e3 * (time.perf_counter() - t0))

    def _dsm2_task(self, t: float) -> None:
        self.received = self.link.send(self.u)

    def _record_task(self, t: float) -> None:
        truth = self.pose()
        if not np.all(np.isfinite(truth)):
            raise RuntimeError(f"the helicopter's state is not finite at t = {t:.2f} s")
        ref = self.reference(t)
        if t >= self.scenario.settle:
            self.errors.append(truth[:3] - ref[:3])
        v = self.data.qvel[self.qvel : self.qvel + 3]
        c, s = math.cos(truth[3]), math.sin(truth[3])
        state = np.array(
            [truth[0], truth[1], truth[2], c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
        )
        box = np.array([0, 1, 2, 3, 4, 5])  # x, y, z, ẋ_B, ẏ_B, ż_B against (6.39)
        self.violations += int(np.any((state < X_LOW[box]) | (state > X_HIGH[box])))
        rec = self.recorder
        if rec is None:
            return
        rec.set_time(t)
        rec.log(
            "room/mcx2",
            rr.Transform3D(
                translation=self.data.qpos[self.qpos : self.qpos + 3],
                quaternion=rr.Quaternion(
                    xyzw=np.roll(self.data.qpos[self.qpos + 3 : self.qpos + 7], -1)
                ),
            ),
        )
        rec.log("room/reference", rr.Points3D([ref[:3]], radii=0.02, colors=[220, 40, 40]))
        plan = self.controller.mpc.plan_x
        if plan is not None:
            rec.log("room/plan", rr.LineStrips3D([plan[:, :3]], colors=[40, 80, 230], radii=0.004))
        rec.log("inputs", rr.Scalars(self.received))
        if self.solve_ms:
            rec.log("solver_ms", rr.Scalars(self.solve_ms[-1]))

    def log_static(self) -> None:
        if self.recorder is None:
            return
        self.recorder.log(
            "room/flyable_volume",
            rr.Boxes3D(half_sizes=[1.0, 1.0, 1.25], centers=[0, 0, 1.25], colors=[40, 160, 40]),
            static=True,
        )
        self.recorder.log(
            "room/mcx2/body",
            rr.Boxes3D(half_sizes=[0.1, 0.012, 0.02], colors=[200, 30, 30]),
            static=True,
        )

    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        duration = self.scenario.duration if duration is None else duration
        self.log_static()
        start = time.perf_counter()
        self.status, self.error = "completed", None
        try:
            self.loop.run(duration, progress)
        except KeyboardInterrupt:
            self.status = "interrupted"
        except Exception as e:
            self.status, self.error = "failed", f"{type(e).__name__}: {e}"
            raise
        finally:
            self.wall_time = time.perf_counter() - start
        return self.summary()

    def summary(self) -> dict:
        s, sim = self.scenario, self.loop.time
        err = np.array(self.errors) if self.errors else np.zeros((0, 3))
        rms = np.sqrt(np.mean(err**2, axis=0)) if len(err) else [None] * 3
        mpc = self.controller.mpc
        return {
            "scenario": s.name,
            "seed": s.seed,
            "status": self.status,
            "error": self.error,
            "sim_time_s": round(sim, 6),
            "controller": f"{s.controller.kind} N={s.controller.horizon} {s.controller.solver}",
            "rms_cm": {
                axis: (None if v is None else round(100 * float(v), 4))
                for axis, v in zip("xyz", rms, strict=True)
            },
            "constraint_violations": self.violations,
            "solver_fallbacks": mpc.failures,
            "dsm2_dropped_frames": self.link.dropped,
            "timing": {
                "about": "wall-clock figures: they vary between runs of the same seed",
                "wall_time_s": round(self.wall_time, 3),
                "real_time_factor": round(sim / self.wall_time, 2) if self.wall_time else None,
                "solver_ms": stats(self.solve_ms),
            },
        }

    def headline(self) -> str:
        s = self.summary()
        r = s["rms_cm"]
        return (
            f"{s['scenario']}: {s['sim_time_s']:.0f} s simulated, real-time factor "
            f"{s['timing']['real_time_factor']}; RMS x {r['x']} / y {r['y']} / z {r['z']} cm;"
            f" MPC {s['timing']['solver_ms']['mean']} ms mean, "
            f"{s['timing']['solver_ms']['max']} ms max"
        )
