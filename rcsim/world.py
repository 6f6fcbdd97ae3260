"""Scene assembly with dm_control.mjcf: the platform, its global eye and N e-pucks.

Geometry is read from the model files (the single source of it) and handed to the
controllers as plain numbers; code finds every element by name.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from rcsim.paths import model_file

PLATFORM_XML = "platform/platform.xml"
EPUCK_XML = "epuck/epuck.xml"
# Names inside the model files (see the models' READMEs).
PLATFORM_GEOM = "platform"
SEARCH_SPACE_SITE = "search_space"
GLOBAL_EYE = "global_eye"
CHASSIS = "chassis"
BODY_GEOM = "body"
WHEEL_GEOM = ("left_wheel", "right_wheel")
WHEEL_BODY = ("left_wheel", "right_wheel")
WHEEL_ACTUATOR = ("left_wheel", "right_wheel")
MARKER_SITE = "marker"


@dataclass(frozen=True)
class PlatformGeometry:
    """Half extents (m) of the table top and of the search space X, and the camera."""

    half_size: tuple[float, float]
    search_half_size: tuple[float, float]
    camera_position: tuple[float, float, float]
    camera_fovy_deg: float
    timestep: float  # s, the model's default physics step

    @property
    def search_bounds(self) -> tuple[float, float, float, float]:
        hx, hy = self.search_half_size
        return -hx, hx, -hy, hy


@dataclass(frozen=True)
class EpuckGeometry:
    """Dimensions of the e-puck that controllers and checks need (m)."""

    body_radius: float
    wheel_radius: float
    axle_length: float
    marker_height: float


@functools.cache
def platform_geometry() -> PlatformGeometry:
    m = mujoco.MjModel.from_xml_path(str(model_file(PLATFORM_XML)))
    table = m.geom(PLATFORM_GEOM).size
    space = m.site(SEARCH_SPACE_SITE).size
    cam = m.camera(GLOBAL_EYE)
    return PlatformGeometry(
        half_size=(float(table[0]), float(table[1])),
        search_half_size=(float(space[0]), float(space[1])),
        camera_position=tuple(float(v) for v in cam.pos),  # type: ignore[arg-type]
        camera_fovy_deg=float(cam.fovy[0]),
        timestep=float(m.opt.timestep),
    )


@functools.cache
def epuck_geometry() -> EpuckGeometry:
    m = mujoco.MjModel.from_xml_path(str(model_file(EPUCK_XML)))
    left, right = (m.body(b).pos for b in WHEEL_BODY)
    return EpuckGeometry(
        body_radius=float(m.geom(BODY_GEOM).size[0]),
        wheel_radius=float(m.geom(WHEEL_GEOM[0]).size[0]),
        axle_length=float(abs(left[1] - right[1])),
        marker_height=float(m.site(MARKER_SITE).pos[2]),
    )


def yaw_quat(theta: float) -> np.ndarray:
    return np.array([np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)])


class EpuckWorld:
    """A compiled platform scene with N e-pucks, and name-resolved indices into it."""

    def __init__(
        self,
        starts: np.ndarray,
        image_size: tuple[int, int] = (960, 540),
        timestep: float | None = None,
    ):
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        root = mjcf.from_path(str(model_file(PLATFORM_XML)))
        offscreen = getattr(root.visual, "global")
        offscreen.offwidth, offscreen.offheight = image_size
        if timestep is not None:
            root.option.timestep = timestep
        self.names = [f"epuck{i}" for i in range(len(starts))]
        for name, (x, y, th) in zip(self.names, starts, strict=True):
            robot = mjcf.from_path(str(model_file(EPUCK_XML)))
            robot.model = name
            robot.find("body", CHASSIS).freejoint.remove()
            frame = root.attach(robot)
            frame.add("freejoint", name="root")
            frame.pos = [x, y, 0.0]
            frame.quat = yaw_quat(th)
        self.mjcf_model = root
        self.model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.n = len(starts)
        self.chassis_ids = np.array([m.body(f"{n}/{CHASSIS}").id for n in self.names])
        free = [m.body(f"{n}/").jntadr[0] for n in self.names]
        self.qpos_adr = np.array([m.jnt_qposadr[j] for j in free])
        self.wheel_actuators = np.array(
            [[m.actuator(f"{n}/{a}").id for a in WHEEL_ACTUATOR] for n in self.names]
        )
        self.camera_id = m.camera(GLOBAL_EYE).id
        self._body_geom = {m.geom(f"{n}/{BODY_GEOM}").id: i for i, n in enumerate(self.names)}
        mujoco.mj_forward(m, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def poses(self) -> np.ndarray:
        """Ground-truth planar poses (n, 3) of the robots' chassis frames."""
        q = self.data.qpos
        out = np.empty((self.n, 3))
        for i, a in enumerate(self.qpos_adr):
            w, x, y, z = q[a + 3 : a + 7]
            out[i] = q[a], q[a + 1], np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return out

    def heights(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr + 2].copy()

    def set_wheel_speeds(self, rad_per_s: np.ndarray) -> None:
        """Command every wheel's speed (n, 2) in rad/s: the steppers' ctrl."""
        self.data.ctrl[self.wheel_actuators] = rad_per_s

    def touching_pairs(self) -> set[tuple[int, int]]:
        """Pairs (i, j), i < j, of robots whose bodies are in contact now."""
        pairs = set()
        d, body = self.data, self._body_geom
        for k in range(d.ncon):
            a, b = body.get(d.contact.geom1[k]), body.get(d.contact.geom2[k])
            if a is not None and b is not None:
                pairs.add((min(a, b), max(a, b)))
        return pairs

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def check_warnings(self) -> None:
        """Raise if MuJoCo flagged an instability (NaN state, bad accelerations)."""
        for w in (
            mujoco.mjtWarning.mjWARN_BADQACC,
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
        ):
            if self.data.warning[w].number:
                raise RuntimeError(f"MuJoCo warning {w.name} at t = {self.time:.3f} s")
