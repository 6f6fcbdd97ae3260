"""The RCopterX test bed in closed loop: mCX2s under LTI/LTV MPC (thesis Ch. 6).

MuJoCo state → Vicon (rate, noise, latency) → Kalman filter + integrators + MPC on the
lab PC (at the Vicon rate) → DSM2 frames (50 Hz, quantised, maybe lost) → helicopter
plant (rotors, flybar, drag, gyro, gusts) → MuJoCo. Ground truth reaches only the summary
and the recording. One helicopter, or with `formation` a leader (h1) and followers that
track its plan (6.41)–(6.43).
"""

from __future__ import annotations

import json
import sys
import time

import mujoco
import numpy as np
import rerun as rr

from controllers.common.angles import wrap
from controllers.common.roles import HeliContext
from controllers.heli.formation import FollowReference
from controllers.heli.geofence import FencedReference
from controllers.heli.model import HeliParams
from controllers.heli.roster import Roster
from rcsim.bed import Bed
from rcsim.beds.heli.changes import FormationChanges
from rcsim.beds.heli.craft import Craft, LinkedLeader, rest_height
from rcsim.beds.heli.preflight import step_overshoots
from rcsim.beds.heli.recording import HeliRecording
from rcsim.beds.heli.spec import attitude_draws, flight_spec, plant_values
from rcsim.config import as_config
from rcsim.config.heli import HeliScenario
from rcsim.config.heli_room import geofence, reference_trajectory
from rcsim.devices.downwash import downwash_forces
from rcsim.devices.helicopter import Gusts, HelicopterPlant
from rcsim.devices.lab_pc import ComputeModel, LabPC
from rcsim.devices.links import DelayConfig, DelayLink, Dsm2Config, Dsm2Link, Vicon, ViconConfig
from rcsim.paths import scenarios_dir
from rcsim.record import (
    Columns,
    Recorder,
    stats,
)
from rcsim.remote import Unanswered
from rcsim.runner import MultiRateLoop, Task
from rcsim.user_code import build
from rcsim.world import flight_room, flyable_volume, room_interior


class HelicopterCrashed(RuntimeError):
    """A helicopter touched the floor, a wall, the ceiling or another helicopter, or left
    the room: the run stops there (summary `status: failed`, the recording kept)."""


class FenceSpell:
    """A helicopter outside the fence (the Vicon-covered flyable volume): when it went
    out and came back, and its deepest point."""

    def __init__(self, t: float, depth: float, at: np.ndarray):
        self.start, self.end, self.depth, self.at = t, None, depth, at.copy()

    def report(self) -> list:
        end = None if self.end is None else round(self.end, 4)
        return [round(self.start, 4), end, round(self.depth, 4),
                [round(float(v), 4) for v in self.at]]  # fmt: skip


def _mpc_label(kind: str, switches, horizon: int, solver: str) -> str:
    """The shipped MPC a helicopter flies, through its switches: "lti N=18 qpoases -> …"."""
    return " -> ".join(f"{k} N={horizon} {solver}" for k in [kind, *(k for _, k in switches)])


def _rounded(values: dict) -> dict:
    """A plant's values for the summary, to 6 significant digits."""

    def r(v):
        return [r(x) for x in v] if isinstance(v, list) else float(f"{v:.6g}")

    return {k: r(v) for k, v in values.items()}


def _cm(v) -> float | None:
    return None if v is None else round(100 * float(v), 4)


class HeliBed(HeliRecording, FormationChanges, Bed):
    """Builds the room, the plants, the links and the controllers of a scenario; runs it."""

    def __init__(self, scenario: HeliScenario, recorder: Recorder | None = None, prefix: str = ""):
        super().__init__(scenario, recorder)
        s = scenario
        self.prefix = prefix
        self._columns: dict[tuple[str, str], Columns] = {}  # buffered series (_row)
        followers = s.formation.followers if s.formation else []
        names = ("h1", *(f.name for f in followers)) if s.formation else ("mcx2",)
        # The airframes flown: the model file's, the scenario's plant section on top, each
        # spread from its own stream (the leader's first).
        self.draws = attitude_draws(s, len(names))  # plant.posterior's
        self.plants = [plant_values(s, np.random.default_rng([s.seed, 20, i]), self.draws[i])
                       for i in range(len(names))]  # fmt: skip
        self.scene = flight_room(names, s.physics.timestep, self.plants)
        self.model, self.data = self.scene.model, self.scene.data
        params = HeliParams.from_mapping(
            json.loads((scenarios_dir() / s.controller.model).read_text())
        )
        hover = np.array([0.0, 0.0, params.hover_uz, 0.0])
        d = s.disturbance
        # A follower that joins later waits on its pad (x, y of its start), on its skids.
        rest = rest_height(self.scene, 0)
        starts = [s.start, *((*f.start[:2], rest, f.start[3]) if f.join > 0 else f.start
                             for f in followers)]  # fmt: skip
        parked = [False, *(f.join > 0 for f in followers)]
        self.craft: list[Craft] = []
        for i, (name, start) in enumerate(zip(names, starts, strict=True)):
            # Streams per helicopter: the leader's are the single-helicopter bed's.
            rng = np.random.default_rng(s.seed if i == 0 else [s.seed, 10 + i])
            gusts = (
                Gusts(
                    self.draws[i].get("force_std", d.force_std),
                    d.torque_std,
                    self.draws[i].get("correlation_time", d.correlation_time),
                    np.random.default_rng([s.seed, 1] if i == 0 else [s.seed, 1, i]),
                    self.draws[i].get("vertical_ratio", d.vertical_ratio),
                )
                if d.enabled
                else None
            )
            plant = HelicopterPlant(self.model, f"{name}/", gusts)
            link = Dsm2Link(as_config(s.dsm2, Dsm2Config, exclude=("phase",)), rng)
            vicon = Vicon(as_config(s.vicon, ViconConfig), rng)
            self.craft.append(
                Craft(name, i, plant, self.scene, start, link, vicon, hover, parked[i])
            )
            link = s.remote.flight_controller if i == 0 else None
            compute = ComputeModel.of(s.compute, "flight_controller", link=link)
            self.craft[-1].pc = self.thread(LabPC(
                1.0 / s.vicon.rate, compute, np.random.default_rng([s.seed, 30, i]),
                name if s.formation else None,
                float(self.model.opt.timestep),
            ))  # fmt: skip
        mujoco.mj_forward(self.model, self.data)
        c = s.controller
        period = 1.0 / s.vicon.rate
        self.trajectory = reference_trajectory(s.reference, s.duration, period)
        # What every controller is asked to fly goes through the room's geofence.
        self.fence = geofence(s)
        # Where a set point's step, flown on the MPC's own model, leaves the fence: said
        # before the run (and in the summary), the flight still flown
        self.preflight = step_overshoots(s, params, flight_spec(s).params, self.trajectory,
                                         self.fence, flyable_volume())  # fmt: skip
        for text in self.preflight:
            print(f"rcsim: warning: {text}", file=sys.stderr)
        self.params, self._period = params, period
        lead = self.craft[0]
        lead.fenced = FencedReference(self.trajectory, self.fence)
        lead.transit = self._transit(lead, joined=True)
        # Without a formation the lead never takes off or lands during the run: its
        # reference is the fenced trajectory itself (data a controller's process is sent
        # whole, rather than a stateful object it must ask about each step).
        context = self._context(params, period, lead.transit if s.formation else lead.fenced,
                                s.start)  # fmt: skip
        # The shipped MPCs load through the same path as a user's controller.
        lead.controller = build(
            flight_spec(s), "flight_controller", "controller.user" if c.user else "controller",
            context, period,
            name="h1" if s.formation else None, link=s.remote.flight_controller,
        )  # fmt: skip
        self.track(lead.controller)
        lead.pc.watch(lead.controller)
        # A leader's plan reaches its followers over the lab's network (a shipped leader;
        # a user's has no plan: its followers then use its measured pose). One link a
        # leader, its own stream; the leader solves first (listed first), so its followers
        # see this period's plan over an ideal link.
        self.links: dict[int, LinkedLeader] = {}
        self.leader_of = [0] + [names.index(f.leader) for f in followers]
        # Who leads whom through the flight's changes (joins, departures, re-assignments,
        # the lead handed on), checked at load; applied here at their times.
        self.roster = Roster(s.formation) if s.formation else None
        # The helicopters flying, leaders first (the order their controllers solve in).
        self.order = [names.index(n) for n in self.roster.order()] if self.roster else [0]
        for craft, f in zip(self.craft[1:], followers, strict=True):
            boss = self.craft[self.leader_of[craft.index]]
            leader = self._leader_for(boss)
            follow = FollowReference(leader, f.offsets, params, lambda b=boss: b.measured)
            # The headings it may fly (an LTI switched in builds its models for them).
            base = getattr(boss.fenced.reference, "w", self.trajectory.w)
            follow.w = np.vstack([base + np.asarray(d[1:]) for d in f.offsets])
            craft.fenced = FencedReference(follow, self.fence)
            craft.transit = self._transit(craft, joined=f.join == 0)
            craft.controller = build(
                flight_spec(s, follower=f), "flight_controller", f"formation.{craft.name}",
                self._context(params, period, craft.transit, craft.pose()), period,
                name=craft.name,
            )  # fmt: skip
            self.track(craft.controller)
        self.dt = float(self.model.opt.timestep)
        self._floor = self.model.geom("floor").id
        v = self.plants[0]  # the wakes between helicopters (every airframe's rotor alike)
        p = self.craft[0].plant.p
        self._downwash = (
            (p.rotor_radius, v["air_density"], v["wake_spreading"])
            if len(self.craft) > 1 and v["downwash"]
            else None
        )
        self._hub_adr = self.scene.qpos_adr[: len(self.craft), None] + np.arange(3)
        lo, hi = flyable_volume()
        self._fence_box = (tuple(map(float, lo)), tuple(map(float, hi)))
        self._room_box = room_interior()
        self._hub_qpos = [int(a) for a in self.scene.qpos_adr[: len(self.craft)]]
        self._open_spells: list[int] = []  # helicopters outside the fence now
        self._at: tuple | None = None
        v = s.vicon
        self.loop = MultiRateLoop(
            self._physics,
            self.dt,
            [
                Task("vicon", 1.0 / v.rate, self._vicon_task),
                # The PC solves when a pose arrives: at its fixed latency, or looked for
                # every physics step when the latency jitters.
                Task("lab_pc", 1.0 / v.rate, self._lab_pc_task, offset=v.latency)
                if self.craft[0].vicon.steady
                else Task("lab_pc", self.dt, self._lab_pc_task, offset=v.latency),
                Task("dsm2", 1.0 / s.dsm2.rate, self._dsm2_task, offset=s.dsm2.phase),
                Task("health", s.recording.pose_period, self._health_task),
                *self._roster_tasks(),
                Task("metrics", s.recording.pose_period, self._metrics_task),
                Task("record", s.recording.pose_period, self._record_task),
            ],
        )

    def _leader_for(self, boss: Craft):
        """What a follower of `boss` reads: its plan over the link (one link a leader, its
        own stream), or its controller when it has no plan (a user's)."""
        if not (hasattr(boss.controller, "mpc") and hasattr(boss.controller, "last_x")):
            return boss.controller
        if boss.index not in self.links:
            s, ln = self.scenario, self.scenario.formation.link
            stream = [s.seed, 40] if boss.index == 0 else [s.seed, 40, boss.index]
            link = DelayLink(
                DelayConfig(ln.latency_s, ln.latency_jitter_s, ln.drop_probability),
                np.random.default_rng(stream),
            )
            self.links[boss.index] = LinkedLeader(link, self._period, boss.controller, ln.outages)
        return self.links[boss.index]

    # -- the loop ----------------------------------------------------------------------
    def _physics(self, n: int) -> None:
        for k in range(n):  # the plants act every physics step (motor lag, flybar)
            for craft in self.craft:
                craft.plant.apply(self.data, craft.received, self.dt)
            if self._downwash is not None:
                self._push_down()
            mujoco.mj_step(self.model, self.data)
            self._envelope((self.loop.steps + k + 1) * self.dt)

    def _envelope(self, t: float) -> None:
        """The room as a safety envelope, every physics step: a frame outside the fence is
        a spell (its deepest point kept); a touch of the floor, a wall, the ceiling or
        another helicopter, or a frame outside the room, ends the run. (Plain floats: on
        these few numbers numpy's calls cost three physics steps.)"""
        q = self.data.qpos
        (x0, y0, z0), (x1, y1, z1) = self._fence_box
        for i, a in enumerate(self._hub_qpos):
            x, y, z = q[a], q[a + 1], q[a + 2]
            if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1) or i in self._open_spells:
                self._fence(t, i, np.array([x, y, z]))
        if self.data.ncon:
            self._touches(t)

    def _fence(self, t: float, i: int, p: np.ndarray) -> None:
        """Helicopter i at p, outside the fence or just back inside it."""
        lo, hi = (np.asarray(b) for b in self._fence_box)
        craft = self.craft[i]
        depth = float(np.linalg.norm(np.maximum(lo - p, 0.0) + np.maximum(p - hi, 0.0)))
        room_lo, room_hi = self._room_box
        if np.any(p < room_lo - 1e-9) or np.any(p > room_hi + 1e-9):
            raise HelicopterCrashed(
                f"{craft.name} left the flight room at t = {t:.3f} s, at "
                f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m{self._failsafe_note(craft)}"
            )
        spells = craft.fence_spells
        if depth > 0.0:
            if i not in self._open_spells:
                spells.append(FenceSpell(t, depth, p))
                self._open_spells.append(i)
                if self.recorder is not None:
                    self.recorder.set_time(t)
                    self.recorder.log(f"{self._entity(craft)[1]}/fence", rr.TextLog(
                        f"{craft.name} outside the fence at ({p[0]:.2f}, {p[1]:.2f}, "
                        f"{p[2]:.2f}) m", level="WARN"))  # fmt: skip
            elif depth > spells[-1].depth:
                spells[-1].depth, spells[-1].at = depth, p.copy()
        elif i in self._open_spells:
            spells[-1].end = t
            self._open_spells.remove(i)

    def _push_down(self) -> None:
        """Each helicopter's downward force from the wakes above it (devices/downwash.py)."""
        hubs = self.data.qpos[self._hub_adr]  # each frame's (x, y, z)
        hubs[:, 2] += self.craft[0].plant.p.rotor_height
        thrusts = np.array([c.plant.thrust for c in self.craft])
        forces = downwash_forces(hubs, thrusts, *self._downwash)
        for craft, f in zip(self.craft, forces, strict=True):
            self.data.xfrc_applied[craft.plant.body, 2] -= f

    def _vicon_task(self, t: float) -> None:
        for craft in self.craft:
            craft.vicon.capture(t, craft.pose())

    def _lab_pc_task(self, t: float) -> None:
        for i in self.order:  # leaders first: a leader's plan is its followers' reference
            craft = self.craft[i]
            if craft.parked:  # down on its pad: its controller is off
                continue
            boss = self.leader_of[i]
            if boss != i and boss in self.links:
                self.links[boss].receive(t)
            got = craft.vicon.receive(t)
            if got is None:
                continue
            exposed, pose = got
            craft.measured = pose
            if not craft.pc.free(t):  # still solving the last pose
                continue
            # The controller's clock is the frame's: now, or with a jittery latency its
            # exposure plus the nominal latency (when it would have come: a lost frame's
            # gap is whole periods).
            clock = t if craft.vicon.steady else exposed + self.scenario.vicon.latency
            t0 = time.perf_counter()
            try:
                u = self._checked(craft.controller.step(pose, clock))
            except Unanswered:  # the real-time clock: the loop goes on without it
                craft.pc.unanswered(t)
                continue
            wall = time.perf_counter() - t0
            craft.solve_ms.append(1e3 * wall)
            plan = getattr(getattr(craft.controller, "mpc", None), "plan_u", None)
            craft.pc.solved(t, u, plan, wall)
            craft.commands.append(u)
            if craft.index in self.links:  # a leader: its plan to its followers
                self.links[craft.index].send(t, craft.controller)

    def _checked(self, u) -> np.ndarray:
        """A flight controller must give four finite sticks."""
        u = np.asarray(u, dtype=float)
        if u.shape != (4,) or not np.all(np.isfinite(u)):
            where = "controller.user" if self.scenario.controller.user else "controller"
            raise ValueError(
                f"{where}: step() returned {u.shape} values (finite: "
                f"{bool(np.all(np.isfinite(u)))}): it must return 4 finite sticks "
                "u_x, u_y, u_z, u_ψ"
            )
        return u

    def _dsm2_task(self, t: float) -> None:
        for craft in self.craft:  # the newest command ready, else the last plan's next
            if craft.parked or craft.transit.phase(t) == "landed":
                craft.parked = True  # rotors off: on its pad, or down on it
                craft.u = np.zeros(4)
                craft.pc.idle(t)  # its controller is off: nothing is late
                sent = craft.u
            else:
                sent = craft.pc.command(t, craft.u)  # None: the PC's watchdog stopped it
                if sent is not None:
                    craft.u = sent
            craft.received = craft.link.send(sent)

    def _health_task(self, t: float) -> None:
        """A non-finite state ends the run (the room's envelope is watched every physics
        step: `_envelope`)."""
        for craft in self.craft:
            if not np.all(np.isfinite(craft.pose())):
                raise RuntimeError(f"{craft.name}'s state is not finite at t = {t:.2f} s")

    def _touches(self, t: float) -> None:
        """A touch of the floor, a wall, the ceiling or another helicopter ends the run
        (but a helicopter on its pad, taking off or landing, on the floor)."""
        for a, b, g1, _ in self.scene.contacts_between_owners():
            craft = self.craft[b]
            if a < 0 and g1 == self._floor and craft.transit.phase(t) != "flying":
                continue  # on its pad, taking off or landing
            other = self.model.geom(g1).name or "another helicopter"
            raise HelicopterCrashed(
                f"{craft.name} touched {other} at t = {t:.3f} s{self._failsafe_note(craft)}"
            )

    def _failsafe_note(self, craft: Craft) -> str:
        """Why a helicopter came down, where a failsafe did it."""
        notes = [f"its controller's commands stopped (the lab PC's watchdog at t = {a:.2f} s)"
                 for a, b in craft.pc.events if b is None]  # fmt: skip
        if craft.link.failsafe:
            at = self._frame_time(craft.link.failsafes[-1])
            notes.append(f"the DSM2 receiver's failsafe cut the throttle at t = {at:.2f} s")
        return f" after {' and '.join(notes)}" if notes else ""

    def failsafes(self) -> list[str]:
        """The lab PC's watchdogs, and each receiver's failsafe (throttle to low)."""
        return super().failsafes() + [
            f"{c.name}'s DSM2 receiver (throttle cut) at t = {self._frame_time(f):.2f} s"
            for c in self.craft
            for f in c.link.failsafes
        ]

    def _frame_time(self, frame: int) -> float:
        """When the DSM2 link's frame number `frame` (counted from 1) left."""
        return (frame - 1) / self.scenario.dsm2.rate + self.scenario.dsm2.phase

    def references(self, t: float, truths: list[np.ndarray]) -> list[np.ndarray]:
        """Each helicopter's reference pose now: the lead's its trajectory (at its offset,
        once handed the lead), a follower's its leader's pose + d (6.41); on a take-off or
        landing leg, the leg's."""
        refs = []
        for craft in self.craft:
            boss = self.leader_of[craft.index]
            if craft.transit.phase(t) != "flying":
                ref = craft.transit.leg(t)
            elif boss == craft.index:
                ref = craft.fenced.place(t)
            else:
                ref = self.fence.clip(truths[boss] + craft.fenced.offset(t))
            refs.append(ref)
        return refs

    def _now(self, t: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Every helicopter's true pose and reference at t, once a step (metrics and record
        fire together)."""
        if self._at is None or self._at[0] != t:
            truths = [craft.pose() for craft in self.craft]
            self._at = (t, truths, self.references(t, truths))
        return self._at[1], self._at[2]

    def _metrics_task(self, t: float) -> None:
        for craft in self.craft[1:]:  # spells of a follower without its leader's plan
            lost = getattr(craft.fenced.reference, "lost", False)
            if lost and (not craft.lost or craft.lost[-1][1] is not None):
                craft.lost.append([t, None])
            elif not lost and craft.lost and craft.lost[-1][1] is None:
                craft.lost[-1][1] = t
        truths, refs = self._now(t)
        for craft, truth, ref in zip(self.craft, truths, refs, strict=True):
            if craft.transit.phase(t) != "flying":
                continue  # on its pad, or on its way to or from its place
            if t >= self.scenario.settle:
                err = truth - ref
                err[3] = wrap(err[3])
                craft.errors.append(err)
                craft.squared_error += err**2
            craft.check_box(truth)

    def close(self) -> None:
        for series in self._columns.values():
            series.flush()

    # -- results -----------------------------------------------------------------------
    def _context(self, params, period: float, trajectory, start) -> HeliContext:
        from controllers.heli.model import U_HIGH, U_LOW

        return HeliContext(
            period=period,
            start=np.array(start, dtype=float),
            params=params,
            trajectory=trajectory,
            u_low=U_LOW.copy(),
            u_high=U_HIGH.copy(),
            delay=self.scenario.dsm2.phase,
            latency=self.scenario.vicon.latency,
        )

    def craft_results(self, i: int = 0) -> dict:
        """The figures of helicopter i that do not depend on the wall clock (a follower's
        errors are to its place in the formation)."""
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
            "solver_fallbacks": getattr(craft.controller, "solver_fallbacks", 0),
            "controller_switches": getattr(craft.controller, "switches", []),
            "max_input_step": [round(float(j), 5) for j in jump],
            "dsm2_dropped_frames": craft.link.dropped,
            "receiver_failsafes": len(craft.link.failsafes),
            "geofence_clips": craft.fenced.clips,
            # spells outside the fence: [start, end, deepest (m), [x, y, z] there]
            "fence_exits": [k.report() for k in craft.fence_spells],
            "vicon": craft.vicon.report(),
            "poses_rejected": getattr(getattr(craft.controller, "kf", None), "rejected", None),
            "offset_estimate": self._offset_estimate(craft, u),
        }

    def _offset_estimate(self, craft: Craft, u: np.ndarray) -> dict | None:
        """What the integrators (6.6) found the model to miss: the sticks held beyond the
        model's hover input, mean over the flight's last 5 s (u_z > 0: the plant needs more
        thrust than the model — heavier, weaker rotors, a sagging battery), and the
        integrators' state (m s). None for a controller without them."""
        fc = craft.controller
        params, integrators = getattr(fc, "p", None), getattr(fc, "integrators", None)
        if params is None or integrators is None or not len(u):
            return None
        last = u[-round(5.0 * self.scenario.vicon.rate) :].mean(axis=0)
        held = last - np.array([0.0, 0.0, params.hover_uz, 0.0])
        return {
            "input": [round(float(v), 5) for v in held],
            "integrators_m_s": [round(float(v), 5) for v in integrators],
        }

    def formation_results(self) -> dict | None:
        """Per follower its results; and for two followers of one leader the implied
        offset between them (d23 = d13 − d12, only implicitly controlled: Fig. 6.8)."""
        if len(self.craft) == 1:
            return None
        out = {c.name: self.craft_results(i) for i, c in enumerate(self.craft) if i}
        follows = [c.fenced.reference for c in self.craft]
        plan = any(getattr(f, "has_plan", False) for f in follows)
        # What the followers' reference (6.41) is made from: a user's leader has no plan.
        out["follows"] = "the leader's plan" if plan else "the leader's measured pose"
        if 0 in self.links:
            ln = self.links[0]
            out["link"] = {**ln.link.report(), "lost_to_outages": ln.silenced,
                           "plan_age_ms": stats(ln.ages_ms)}  # fmt: skip
        if self.roster.events:
            out["lead"] = self.roster.lead  # at the end
            out["h1"] = self.craft_results(0)
        for c in self.craft:
            if c.name not in out:
                continue
            if c.index:  # at the end; None: it leads
                boss = self.leader_of[c.index]
                out[c.name]["leader"] = None if boss == c.index else self.craft[boss].name
            if c.reassigned:
                out[c.name]["reassigned"] = c.reassigned
            if c.events:  # the formation's changes to it, and when it reached its place
                out[c.name]["events"] = c.events
                if c.transit.joined_at is not None:
                    out[c.name]["joined_at"] = round(c.transit.joined_at, 3)
                if c.transit.landing_ends is not None:
                    out[c.name]["landed_at"] = round(c.transit.landing_ends, 3)
            if not c.index:
                continue
            f = self.scenario.formation
            spec = f.followers[c.index - 1]
            out[c.name]["controller"] = _mpc_label(
                spec.kind, spec.switches, f.horizon, self.scenario.controller.qp_solver
            )
            if self.leader_of[c.index] in self.links:
                out[c.name]["leader_lost"] = [
                    [round(a, 3), None if b is None else round(b, 3)] for a, b in c.lost
                ]
        pair = len(self.craft) == 3 and not self.roster.events
        if pair and self.leader_of[1] == self.leader_of[2]:
            e = np.array(self.craft[2].errors) - np.array(self.craft[1].errors)
            if len(e):
                rms = np.sqrt(np.mean(e[:, :3] ** 2, axis=0))
                name = f"{self.craft[1].name}-{self.craft[2].name}"
                out[f"implied_{name}"] = {
                    "rms_cm": {a: _cm(v) for a, v in zip("xyz", rms, strict=True)}
                }
        return out

    def controller_label(self) -> str:
        c = self.scenario.controller
        if c.user is not None:
            return f"user {c.user.python}"
        return _mpc_label(c.kind, c.switches, c.horizon, c.qp_solver)

    def results(self) -> dict:
        s = self.scenario
        return {
            "reference": s.reference.kind,
            "controller": self.controller_label(),
            "disturbance": s.disturbance.enabled,
            "plant": {c.name: _rounded(v) for c, v in zip(self.craft, self.plants, strict=True)},
            **(
                {
                    "posterior_draws": {
                        c.name: _rounded(d) for c, d in zip(self.craft, self.draws, strict=True)
                    }
                }
                if s.plant.posterior
                else {}
            ),
            "geofence": {
                "box": self.fence.describe(),
                "spells": {
                    c.name: [
                        [round(k.start, 3), round(k.end, 3), round(k.most, 4)]
                        for k in c.fenced.spells
                    ]
                    for c in self.craft
                },
            },
            **({"preflight_warnings": self.preflight} if self.preflight else {}),
            **self.craft_results(),
            **({"formation": f} if (f := self.formation_results()) else {}),
        }

    def timing(self) -> dict:
        return {"solver_ms": stats(self.craft[0].solve_ms)}

    def headline_figures(self, s: dict) -> str:
        r, t = s["rms_cm"], s["timing"]["solver_ms"]
        times = self.craft[0].controller.times
        who = times.cls if self.scenario.controller.user else "MPC"
        misses = f", {times.misses} deadline misses"
        exits = sum(len(c.fence_spells) for c in self.craft)
        fence = f"; {exits} fence exits (deepest {self._deepest():.3f} m)" if exits else ""
        return (
            f"RMS x {r['x']} / y {r['y']} / z {r['z']} cm; "
            f"{who} {t['mean']} ms mean, {t['max']} ms max{misses}{fence}"
        )

    def _deepest(self) -> float:
        return max((k.depth for c in self.craft for k in c.fence_spells), default=0.0)
