"""The RCopterX test bed in closed loop: one mCX2 under LTI/LTV MPC (thesis Ch. 6).

MuJoCo state → Vicon (rate, noise, latency) → Kalman filter + integrators + MPC on the
lab PC (at the Vicon rate) → DSM2 frames (50 Hz, quantised, maybe lost) → helicopter
plant (rotors, flybar, drag, gyro, gusts) → MuJoCo. Ground truth reaches only the summary
and the recording. `HeliHorizonSweep` runs a scenario once per horizon (Fig. 6.7).
"""

from __future__ import annotations

import json
import math
import time

import mujoco
import numpy as np
import rerun as rr

from controllers.heli.estimator import EstimatorConfig
from controllers.heli.flight import FlightController
from controllers.heli.formation import FollowReference
from controllers.heli.ltv import LTVMPC, CondensedLTVMPC, SparseLTIMPC, ltv_config
from controllers.heli.model import X_HIGH, X_LOW, HeliParams
from controllers.heli.mpc import LTIMPC, MPCConfig
from controllers.heli.trajectory import FlatTrajectory, held_setpoints, periodic, ruckig_moves
from rcsim.devices.helicopter import Gusts, HelicopterPlant
from rcsim.devices.links import Dsm2Config, Dsm2Link, Vicon, ViconConfig
from rcsim.paths import model_file, scenarios_dir
from rcsim.record import Recorder, stats
from rcsim.runner import MultiRateLoop, Task
from rcsim.scenario import HeliScenario, ReferenceSection

ROOM_XML = "flight_room/flight_room.xml"
HELI_XML = "mcx2/mcx2.xml"


def compose_room(names: tuple[str, ...] = ("mcx2",)) -> mujoco.MjModel:
    """The flight room with one mCX2 per name attached (dm_control.mjcf): the i-th
    helicopter's elements are prefixed "<name>/"."""
    from dm_control import mjcf

    room = mjcf.from_path(str(model_file(ROOM_XML)))
    for name in names:
        heli = mjcf.from_path(str(model_file(HELI_XML)))
        heli.model = name
        heli.find("body", "mcx2").freejoint.remove()
        frame = room.attach(heli)
        frame.add("freejoint", name=f"root_{name}")
    return mujoco.MjModel.from_xml_string(room.to_xml_string(), room.get_assets())


def reference_trajectory(r: ReferenceSection, duration: float, period: float) -> FlatTrajectory:
    """The scenario's reference as flat outputs sampled at the controller's period."""
    if r.kind == "setpoints":
        return held_setpoints(r.points, duration, period)
    if r.kind == "moves":
        lim = r.limits
        return ruckig_moves(r.points, duration, period, lim.velocity, lim.acceleration, lim.jerk)
    return periodic(
        r.kind,
        r.centre,
        r.radius,
        r.lap_time,
        r.laps,
        r.ramp,
        period,
        yaw=r.yaw,
        yaw_turns_per_lap=r.yaw_turns_per_lap,
        start_time=r.start_time,
        duration=duration,
    )


class HelicopterCrashed(RuntimeError):
    """A helicopter touched the floor, a wall or another helicopter: the run stops there
    (summary `status: failed`, the recording kept)."""


def _cm(v) -> float | None:
    return None if v is None else round(100 * float(v), 4)


def _guarded(owner, body) -> None:
    """Run `body`, keeping `owner`'s status, error and wall time; Ctrl-C ends it as
    "interrupted", an error as "failed" (and propagates, the summary still written)."""
    start = time.perf_counter()
    owner.status, owner.error = "completed", None
    try:
        body()
    except KeyboardInterrupt:
        owner.status = "interrupted"
    except Exception as e:
        owner.status, owner.error = "failed", f"{type(e).__name__}: {e}"
        raise
    finally:
        owner.wall_time = time.perf_counter() - start


class Craft:
    """One helicopter of the bed: airframe and plant, its links, its lab-PC controller,
    and what the run measured of it."""

    def __init__(self, name: str, plant: HelicopterPlant, model, data, start, link, vicon, hover):
        self.name, self.plant, self.link, self.vicon = name, plant, link, vicon
        free = model.body(f"{name}/").jntadr[0]
        self.qpos, self.qvel = model.jnt_qposadr[free], model.jnt_dofadr[free]
        x, y, z, yaw = start
        data.qpos[self.qpos : self.qpos + 7] = (x, y, z, math.cos(yaw / 2), 0, 0, math.sin(yaw / 2))
        plant.reset(plant.mass * plant.gravity)
        self.controller: FlightController | None = None
        self.u = np.asarray(hover, dtype=float)
        self.received = self.u.copy()
        self.errors: list[np.ndarray] = []
        self.solve_ms: list[float] = []
        self.commands: list[np.ndarray] = []
        self.violations = 0

    def pose(self, data) -> np.ndarray:
        q = data.qpos[self.qpos : self.qpos + 7]
        w, x, y, z = q[3:]
        return np.array(
            [q[0], q[1], q[2], math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))]
        )

    def check_box(self, data, truth: np.ndarray) -> None:
        """Count a (6.39) violation of position or heading-frame velocity."""
        v = data.qvel[self.qvel : self.qvel + 3]
        c, s = math.cos(truth[3]), math.sin(truth[3])
        state = np.array(
            [truth[0], truth[1], truth[2], c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
        )
        box = np.array([0, 1, 2, 3, 4, 5])  # x, y, z, ẋ_B, ẏ_B, ż_B against (6.39)
        self.violations += int(np.any((state < X_LOW[box]) | (state > X_HIGH[box])))


class HeliBed:
    """Builds the room, the plants, the links and the controllers of a scenario; runs it.

    One helicopter, or with `formation` a leader (h1, the scenario's reference and
    controller) and followers that track its plan (6.41)–(6.43)."""

    def __init__(
        self,
        scenario: HeliScenario,
        recorder: Recorder | None = None,
        prefix: str = "",
    ):
        s = self.scenario = scenario
        self.recorder, self.prefix = recorder, prefix
        followers = s.formation.followers if s.formation else []
        names = ("h1", *(f.name for f in followers)) if s.formation else ("mcx2",)
        self.model = compose_room(names)
        if s.physics.timestep is not None:
            self.model.opt.timestep = s.physics.timestep
        self.data = mujoco.MjData(self.model)
        params = HeliParams.from_mapping(
            json.loads((scenarios_dir() / s.controller.model).read_text())
        )
        hover = np.array([0.0, 0.0, params.hover_uz, 0.0])
        v, d = s.vicon, s.disturbance
        starts = [s.start, *(f.start for f in followers)]
        self.craft: list[Craft] = []
        for i, (name, start) in enumerate(zip(names, starts, strict=True)):
            # Streams per helicopter: the leader's are the single-helicopter bed's.
            rng = np.random.default_rng(s.seed if i == 0 else [s.seed, 10 + i])
            gusts = (
                Gusts(
                    d.force_std,
                    d.torque_std,
                    d.correlation_time,
                    np.random.default_rng([s.seed, 1] if i == 0 else [s.seed, 1, i]),
                )
                if d.enabled
                else None
            )
            plant = HelicopterPlant(self.model, f"{name}/", gusts)
            link = Dsm2Link(
                Dsm2Config(s.dsm2.rate, s.dsm2.resolution, s.dsm2.drop_probability), rng
            )
            vicon = Vicon(ViconConfig(v.rate, v.position_noise, v.yaw_noise, v.latency), rng)
            self.craft.append(Craft(name, plant, self.model, self.data, start, link, vicon, hover))
        mujoco.mj_forward(self.model, self.data)
        # Which helicopter each geom belongs to, for telling a crash (-1: the room).
        self._geom_owner = np.full(self.model.ngeom, -1)
        for i, craft in enumerate(self.craft):
            root = self.model.body(f"{craft.name}/").id
            owned = self.model.body_rootid[self.model.geom_bodyid] == self.model.body_rootid[root]
            self._geom_owner[owned] = i
        c = s.controller
        period = 1.0 / v.rate
        self.trajectory = reference_trajectory(s.reference, s.duration, period)
        delay = s.dsm2.phase if c.predict_delay else 0.0

        def make_lti(yaw: float):
            solver = c.qp_solver
            cls = SparseLTIMPC if solver == "hpipm" else LTIMPC
            config = MPCConfig(horizon=c.horizon, period=period, solver=solver)
            return cls(params, config, yaw=yaw)

        def make_ltv(horizon: int = c.horizon):
            solver = c.qp_solver
            cls = CondensedLTVMPC if solver == "qpoases" else LTVMPC
            return cls(params, ltv_config(horizon=horizon, period=period, solver=solver))

        estimator = EstimatorConfig(period=period)
        lead = self.craft[0]
        lead.controller = FlightController(
            params,
            self.trajectory,
            make_lti,
            make_ltv,
            estimator,
            np.array(s.start),
            [(0.0, c.kind), *c.switches],
            c.blend,
            delay=delay,
        )
        for craft, f in zip(self.craft[1:], followers, strict=True):
            craft.controller = FlightController(
                params,
                FollowReference(lead.controller, f.offsets, params),
                make_lti,
                lambda: make_ltv(s.formation.horizon),
                estimator,
                np.array(f.start),
                [(0.0, "ltv")],
                delay=delay,
            )
        self.dt = float(self.model.opt.timestep)
        self.loop = MultiRateLoop(
            self._physics,
            self.dt,
            [
                Task("vicon", 1.0 / v.rate, self._vicon_task),
                Task("lab_pc", 1.0 / v.rate, self._lab_pc_task, offset=v.latency),
                Task("dsm2", 1.0 / s.dsm2.rate, self._dsm2_task, offset=s.dsm2.phase),
                Task("record", s.recording.pose_period, self._record_task),
            ],
        )
        self.wall_time = 0.0
        self.status, self.error = "not run", None

    # The leader's (or the only helicopter's) parts, by their single-helicopter names.
    @property
    def plant(self) -> HelicopterPlant:
        return self.craft[0].plant

    @property
    def controller(self) -> FlightController:
        return self.craft[0].controller

    @property
    def link(self) -> Dsm2Link:
        return self.craft[0].link

    @property
    def u(self) -> np.ndarray:
        return self.craft[0].u

    @property
    def commands(self) -> list[np.ndarray]:
        return self.craft[0].commands

    @property
    def solve_ms(self) -> list[float]:
        return self.craft[0].solve_ms

    @property
    def errors(self) -> list[np.ndarray]:
        return self.craft[0].errors

    def reference(self, t: float) -> np.ndarray:
        return self.trajectory.setpoint(t)

    def pose(self, i: int = 0) -> np.ndarray:
        return self.craft[i].pose(self.data)

    def _physics(self, n: int) -> None:
        for _ in range(n):  # the plants act every physics step (motor lag, flybar)
            for craft in self.craft:
                craft.plant.apply(self.data, craft.received, self.dt)
            mujoco.mj_step(self.model, self.data)

    def _vicon_task(self, t: float) -> None:
        for craft in self.craft:
            craft.vicon.capture(t, craft.pose(self.data))

    def _lab_pc_task(self, t: float) -> None:
        for craft in self.craft:  # the leader first: its plan is the followers' reference
            pose = craft.vicon.receive(t)
            if pose is None:
                continue
            t0 = time.perf_counter()
            craft.u = craft.controller.step(pose, t)
            craft.solve_ms.append(1e3 * (time.perf_counter() - t0))
            craft.commands.append(craft.u)

    def _dsm2_task(self, t: float) -> None:
        for craft in self.craft:
            craft.received = craft.link.send(craft.u)

    def _record_task(self, t: float) -> None:
        truths = [craft.pose(self.data) for craft in self.craft]
        for craft, truth in zip(self.craft, truths, strict=True):
            if not np.all(np.isfinite(truth)):
                raise RuntimeError(f"{craft.name}'s state is not finite at t = {t:.2f} s")
        self._check_contacts(t)
        refs = [self.reference(t)]
        for craft in self.craft[1:]:  # a follower's place: the leader's pose + d (6.41)
            refs.append(truths[0] + craft.controller.trajectory.offset(t))
        for craft, truth, ref in zip(self.craft, truths, refs, strict=True):
            if t >= self.scenario.settle:
                err = truth - ref
                err[3] = (err[3] + math.pi) % (2 * math.pi) - math.pi
                craft.errors.append(err)
            craft.check_box(self.data, truth)
        rec = self.recorder
        if rec is None:
            return
        rec.set_time(t)
        for craft, truth, ref in zip(self.craft, truths, refs, strict=True):
            self._record_craft(craft, truth, ref)

    def _check_contacts(self, t: float) -> None:
        d, m = self.data, self.model
        for k in range(d.ncon):
            g1, g2 = d.contact[k].geom1, d.contact[k].geom2
            a, b = self._geom_owner[g1], self._geom_owner[g2]
            if a == b:
                continue
            who = self.craft[max(a, b)].name
            other = m.geom(g1 if a < b else g2).name or "another helicopter"
            raise HelicopterCrashed(f"{who} touched {other} at t = {t:.2f} s")

    def _tags(self, craft: Craft) -> tuple[str, str]:
        """Entity names: the body's and a prefix for the rest ("" for one helicopter)."""
        if len(self.craft) == 1:
            return f"{self.prefix}room/mcx2", self.prefix
        return f"{self.prefix}room/{craft.name}", f"{self.prefix}{craft.name}/"

    def _record_craft(self, craft: Craft, truth: np.ndarray, ref: np.ndarray) -> None:
        rec = self.recorder
        body, tag = self._tags(craft)
        room = f"{self.prefix}room/{tag[len(self.prefix) :]}"
        q = self.data.qpos[craft.qpos : craft.qpos + 7]
        rec.log(
            body,
            rr.Transform3D(translation=q[:3], quaternion=rr.Quaternion(xyzw=np.roll(q[3:], -1))),
        )
        rec.log(f"{room}reference", rr.Points3D([ref[:3]], radii=0.02, colors=[220, 40, 40]))
        plan = craft.controller.mpc.plan_x
        if plan is not None:
            rec.log(
                f"{room}plan", rr.LineStrips3D([plan[:, :3]], colors=[40, 80, 230], radii=0.004)
            )
        rec.log(f"{tag}inputs", rr.Scalars(craft.received))
        rec.log(f"{tag}error_m", rr.Scalars(truth[:3] - ref[:3]))
        rec.log(f"{tag}controller", rr.TextLog(craft.controller.kind))
        if craft.solve_ms:
            rec.log(f"{tag}solver_ms", rr.Scalars(craft.solve_ms[-1]))

    def log_static(self) -> None:
        if self.recorder is None:
            return
        p = self.prefix
        self.recorder.log(
            f"{p}room/flyable_volume",
            rr.Boxes3D(half_sizes=[1.0, 1.0, 1.25], centers=[0, 0, 1.25], colors=[40, 160, 40]),
            static=True,
        )
        for craft in self.craft:
            self.recorder.log(
                f"{self._tags(craft)[0]}/body",
                rr.Boxes3D(half_sizes=[0.1, 0.012, 0.02], colors=[200, 30, 30]),
                static=True,
            )
        self.recorder.log(
            f"{p}room/trajectory",
            rr.LineStrips3D([self.trajectory.w[::5, :3]], colors=[220, 120, 40], radii=0.002),
            static=True,
        )

    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        duration = self.scenario.duration if duration is None else duration
        self.log_static()
        _guarded(self, lambda: self.loop.run(duration, progress))
        return self.summary()

    def mpcs(self, i: int = 0) -> list:
        fc = self.craft[i].controller
        return [*fc.lti.values(), *([fc.ltv] if fc.ltv is not None else [])]

    def results(self, i: int = 0) -> dict:
        """The figures of a run that do not depend on the wall clock, of helicopter i
        (a follower's errors are to its place in the formation)."""
        craft = self.craft[i]
        err = np.array(craft.errors) if craft.errors else np.zeros((0, 4))
        rms = np.sqrt(np.mean(err**2, axis=0)) if len(err) else [None] * 4
        mx = np.abs(err).max(axis=0) if len(err) else [None] * 4
        u = np.array(craft.commands) if craft.commands else np.zeros((0, 4))
        jump = np.abs(np.diff(u, axis=0)).max(axis=0) if len(u) > 1 else np.zeros(4)
        return {
            "rms_cm": {a: _cm(v) for a, v in zip("xyz", rms[:3], strict=True)},
            "rms_yaw_rad": None if rms[3] is None else round(float(rms[3]), 5),
            "max_error_cm": {a: _cm(v) for a, v in zip("xyz", mx[:3], strict=True)},
            "constraint_violations": craft.violations,
            "solver_fallbacks": sum(m.failures for m in self.mpcs(i)),
            "controller_switches": craft.controller.switches,
            "max_input_step": [round(float(j), 5) for j in jump],
            "dsm2_dropped_frames": craft.link.dropped,
        }

    def formation_results(self) -> dict | None:
        """Per follower its results; and for two followers of one leader the implied
        offset between them (d23 = d13 − d12, only implicitly controlled: Fig. 6.8)."""
        if len(self.craft) == 1:
            return None
        out = {c.name: self.results(i) for i, c in enumerate(self.craft) if i}
        if len(self.craft) == 3:
            e = np.array(self.craft[2].errors) - np.array(self.craft[1].errors)
            if len(e):
                rms = np.sqrt(np.mean(e[:, :3] ** 2, axis=0))
                name = f"{self.craft[1].name}-{self.craft[2].name}"
                out[f"implied_{name}"] = {
                    "rms_cm": {a: _cm(v) for a, v in zip("xyz", rms, strict=True)}
                }
        return out

    def summary(self) -> dict:
        s, sim = self.scenario, self.loop.time
        c = s.controller
        kinds = [c.kind, *(k for _, k in c.switches)]
        return {
            "scenario": s.name,
            "seed": s.seed,
            "status": self.status,
            "error": self.error,
            "sim_time_s": round(sim, 6),
            "reference": s.reference.kind,
            "controller": " -> ".join(f"{k} N={c.horizon} {c.qp_solver}" for k in kinds),
            "disturbance": s.disturbance.enabled,
            **self.results(),
            **({"formation": f} if (f := self.formation_results()) else {}),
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


class HeliHorizonSweep:
    """The scenario flown once per horizon N of `sweep.horizons` (thesis Fig. 6.7): RMS per
    axis and solver time per N in one summary, each run recorded under `N<n>/`."""

    def __init__(self, scenario: HeliScenario, recorder: Recorder | None = None):
        if scenario.sweep is None:
            raise ValueError("a horizon sweep needs the scenario's `sweep` section")
        self.scenario, self.recorder = scenario, recorder
        self.runs: dict[int, HeliBed] = {}
        self.status, self.error, self.wall_time = "not run", None, 0.0

    def run(self, duration: float | None = None, progress: bool | None = None) -> dict:
        s = self.scenario

        def fly_each() -> None:
            for n in s.sweep.horizons:
                ctrl = s.controller.model_copy(update={"horizon": n})
                bed = HeliBed(s.model_copy(update={"controller": ctrl}), self.recorder, f"N{n}/")
                self.runs[n] = bed
                bed.run(duration, progress)

        _guarded(self, fly_each)
        return self.summary()

    def summary(self) -> dict:
        s = self.scenario
        per_n = {}
        for n, bed in self.runs.items():
            r = bed.results()
            t = stats(bed.solve_ms)
            per_n[str(n)] = {
                "controller": bed.summary()["controller"],
                "rms_cm": r["rms_cm"],
                "solver_fallbacks": r["solver_fallbacks"],
                "constraint_violations": r["constraint_violations"],
                "solver_ms": {"mean": t["mean"], "max": t["max"], "p95": t["p95"]},
            }
        return {
            "scenario": s.name,
            "seed": s.seed,
            "status": self.status,
            "error": self.error,
            "reference": s.reference.kind,
            "horizons": {
                n: {k: v for k, v in d.items() if k != "solver_ms"} for n, d in per_n.items()
            },
            "timing": {
                "about": "wall-clock figures: they vary between runs of the same seed",
                "wall_time_s": round(self.wall_time, 3),
                "solver_ms": {n: d["solver_ms"] for n, d in per_n.items()},
            },
        }

    def headline(self) -> str:
        s = self.summary()
        parts = [
            f"N={n}: RMS x {d['rms_cm']['x']} y {d['rms_cm']['y']} z {d['rms_cm']['z']} cm, "
            f"{s['timing']['solver_ms'][n]['mean']} ms mean / "
            f"{s['timing']['solver_ms'][n]['max']} max"
            for n, d in s["horizons"].items()
        ]
        return f"{s['scenario']}: " + "; ".join(parts)


def build_bed(scenario: HeliScenario, recorder: Recorder | None = None):
    """The bed a heli scenario asks for: one flight, or a horizon sweep."""
    return HeliHorizonSweep(scenario, recorder) if scenario.sweep else HeliBed(scenario, recorder)
