"""One helicopter of the RCopterX bed: plant, links, lab-PC controller, its figures."""

from __future__ import annotations

import math

import numpy as np

from controllers.heli.flight import FlightController
from controllers.heli.model import X_HIGH, X_LOW
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.devices.links import Dsm2Link, Vicon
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
    ):
        self.name, self.index, self.plant, self.link, self.vicon = name, index, plant, link, vicon
        self.scene = scene
        x, y, z, yaw = start
        scene.set_pose(index, x, y, z, yaw)
        plant.reset(plant.mass * plant.gravity)
        self.controller: FlightController | None = None
        self.fenced = None  # its reference through the room's geofence (FencedReference)
        self.pc = None  # its controller thread on the lab PC (rcsim/devices/lab_pc.py)
        self.u = np.asarray(hover, dtype=float)
        self.received = self.u.copy()
        self.measured = np.asarray(start, dtype=float)  # the last Vicon pose the PC got
        self.errors: list[np.ndarray] = []
        self.solve_ms: list[float] = []
        self.commands: list[np.ndarray] = []
        self.violations = 0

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
