"""One helicopter of the RCopterX bed: plant, links, lab-PC controller, its figures."""

from __future__ import annotations

import math
from types import SimpleNamespace

import mujoco
import numpy as np

from controllers.heli.flight import FlightController
from controllers.heli.model import X_HIGH, X_LOW
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.devices.links import DelayLink, Dsm2Link, Vicon
from rcsim.world import Scene

BOX = np.array([0, 1, 2, 3, 4, 5])  # x, y, z, ẋ_B, ẏ_B, ż_B against (6.39)


class Craft:
    """One helicopter of the bed: airframe and plant, its links, its lab-PC controller,
    and what the run measured of it."""

    def __init__(
        self,
        name: str,
        index: int,
        plant: HelicopterPlant,
        scene: Scene,
        start,
        link: Dsm2Link,
        vicon: Vicon,
        hover: np.ndarray,
        parked: bool = False,
    ):
        self.name, self.index, self.plant, self.link, self.vicon = name, index, plant, link, vicon
        self.scene = scene
        x, y, z, yaw = start
        scene.set_pose(index, x, y, z, yaw)
        self.parked = parked  # on its pad, rotors still (joins later, or has landed)
        plant.reset(None if parked else plant.mass * plant.gravity)
        self.controller: FlightController | None = None
        self.fenced = None  # its reference through the room's geofence (FencedReference)
        self.transit = None  # that, with the legs from and to its pad (PadTransit)
        self.events: list[list] = []  # [t, kind(, leader)] of the formation's changes to it
        self.pc = None  # its controller thread on the lab PC (rcsim/devices/lab_pc.py)
        self.lost: list[list] = []  # a follower's spells [start, end] without its leader
        self.reassigned: list[list] = []  # [t, new leader] of a follower
        self.u = np.zeros(4) if parked else np.asarray(hover, dtype=float)
        self.received = self.u.copy()
        self.measured = np.asarray(start, dtype=float)  # the last Vicon pose the PC got
        self.errors: list[np.ndarray] = []
        self.squared_error = np.zeros(4)  # Σ e² over `errors`, for the recording's running RMS
        self.solve_ms: list[float] = []
        self.commands: list[np.ndarray] = []
        self.violations = 0
        self.fence_spells: list = []  # its spells outside the fence (beds/heli/bed.py FenceSpell)

    def pose(self) -> np.ndarray:
        """Ground truth (x, y, z, ψ)."""
        return self.scene.pose(self.index)

    def check_box(self, truth: np.ndarray) -> None:
        """Count a (6.39) violation of position or heading-frame velocity."""
        a = self.scene.qvel_adr[self.index]
        v = self.scene.data.qvel[a : a + 3]
        c, s = math.cos(truth[3]), math.sin(truth[3])
        state = np.array(
            [truth[0], truth[1], truth[2], c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]]
        )
        self.violations += int(np.any((state < X_LOW[BOX]) | (state > X_HIGH[BOX])))


def rest_height(scene: Scene, index: int) -> float:
    """The height of helicopter `index`'s frame when it stands on its skids: its frame
    above the lowest corner of its collision geoms' boxes, posed upright."""
    m = scene.model
    lowest = np.inf
    for g in np.flatnonzero((scene.geom_owner == index) & (m.geom_contype > 0)):
        # The geom's box in the body's frame (an upright helicopter: its frame's z is up).
        centre, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, m.geom_quat[g])
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        z = (corners * half + centre) @ rot.reshape(3, 3)[2] + m.geom_pos[g, 2]
        lowest = min(lowest, float(z.min()))
    return -lowest


class LinkedLeader:
    """The leader as its followers know it: the newest plan that came over the link (its
    state then, predicted states and inputs), and how many periods old it is now. It
    offers what FollowReference reads of a shipped leader (`last_x`, `mpc.plan_x`,
    `mpc.plan_u`), and `plan_steps`."""

    def __init__(self, link: DelayLink, period: float, leader, outages=()):
        self.link, self.period, self.outages = link, period, list(outages)
        self.silenced = 0  # messages lost to an outage
        self.mpc = SimpleNamespace(plan_x=None, plan_u=None)
        self.last_x = np.array(leader.last_x, dtype=float)  # before any plan: where it starts
        self.sent_at = 0.0
        self.plan_steps = 0
        self.ages_ms: list[float] = []

    def send(self, t: float, leader) -> None:
        """The leader's plan of its solve at t onto the link (lost during an outage)."""
        if any(a <= t < b for a, b in self.outages):
            self.silenced += 1
            return
        mpc = getattr(leader, "mpc", None)
        plan_x, plan_u = getattr(mpc, "plan_x", None), getattr(mpc, "plan_u", None)
        copy = lambda a: None if a is None else np.array(a, dtype=float)  # noqa: E731
        self.link.send(t, (t, copy(leader.last_x), copy(plan_x), copy(plan_u)))

    def receive(self, t: float) -> None:
        """Take the newest plan delivered by t; age the one held."""
        got = self.link.receive(t)
        if got:
            self.sent_at, self.last_x, self.mpc.plan_x, self.mpc.plan_u = got[-1]
        self.plan_steps = max(0, round((t - self.sent_at) / self.period))
        if self.mpc.plan_x is not None:
            self.ages_ms.append(1e3 * (t - self.sent_at))
