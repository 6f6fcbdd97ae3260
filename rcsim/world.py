"""Scene assembly with dm_control.mjcf, for every test bed, and name-resolved handles.

`compose` attaches model parts (an e-puck, a helicopter, a PTZ rig) to a base model (the
platform, the flight room) at poses, each under its own prefix; `Scene` wraps the compiled
model with what the beds ask of it: a part's pose, contacts between parts, MuJoCo's
instability warnings. Geometry is read from the model files (the single source of it) and
handed to the controllers as plain numbers; code finds every element by name.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from controllers.common.angles import yaw_of_quat, yaw_quat
from rcsim.paths import model_file

PLATFORM_XML = "platform/platform.xml"
EPUCK_XML = "epuck/epuck.xml"
ROOM_XML = "flight_room/flight_room.xml"
HELI_XML = "mcx2/mcx2.xml"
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
HELI_BODY = "mcx2"


@dataclass(frozen=True)
class Part:
    """A model attached to the base: its file, the prefix of its elements ("name/"), the
    body whose free joint moves to the attachment frame, and where it starts."""

    name: str
    model: str  # relative to models/
    root_body: str
    pos: tuple[float, float, float] | None = None
    yaw: float | None = None
    free: bool = True  # False: fixed where it is attached (a camera rig)
    edit: Callable | None = None  # applied to the part's MJCF before attaching


def compose(
    base: str,
    parts: list[Part],
    timestep: float | None = None,
    offscreen: tuple[int, int] | None = None,
    edit: Callable | None = None,
) -> Scene:
    """The base model with every part attached in order, compiled; `edit` is applied to
    the base's MJCF first (the true camera mount)."""
    root = mjcf.from_path(str(model_file(base)))
    if edit is not None:
        edit(root)
    if offscreen is not None:
        g = getattr(root.visual, "global")
        g.offwidth, g.offheight = offscreen
    if timestep is not None:
        root.option.timestep = timestep
    for part in parts:
        child = mjcf.from_path(str(model_file(part.model)))
        child.model = part.name
        if part.edit is not None:
            part.edit(child)
        if part.free:
            child.find("body", part.root_body).freejoint.remove()
        frame = root.attach(child)
        if part.free:
            frame.add("freejoint", name="root")
        if part.pos is not None:
            frame.pos = list(part.pos)
        if part.yaw is not None:
            frame.quat = yaw_quat(part.yaw)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    return Scene(model, [p.name for p in parts], root)


class Scene:
    """A compiled scene: model, data, and per-part handles found by name."""

    def __init__(self, model: mujoco.MjModel, names: list[str], mjcf_model=None):
        self.model, self.names, self.mjcf_model = model, names, mjcf_model
        self.data = mujoco.MjData(model)
        m = model
        frames = [m.body(f"{n}/").id for n in names]
        free = [m.body_jntadr[b] for b in frames]  # -1: a part fixed where attached
        self.qpos_adr = np.array([m.jnt_qposadr[j] if j >= 0 else -1 for j in free], dtype=int)
        self.qvel_adr = np.array([m.jnt_dofadr[j] if j >= 0 else -1 for j in free], dtype=int)
        # Which part each geom belongs to (-1: the base), for contacts between owners.
        self.geom_owner = np.full(m.ngeom, -1)
        root_of_geom = m.body_rootid[m.geom_bodyid]
        for i, b in enumerate(frames):
            self.geom_owner[root_of_geom == m.body_rootid[b]] = i
        mujoco.mj_forward(m, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def pose(self, i: int) -> np.ndarray:
        """Part i's (x, y, z, ψ): the position of its frame and its heading."""
        q = self.data.qpos[self.qpos_adr[i] : self.qpos_adr[i] + 7]
        return np.array([q[0], q[1], q[2], yaw_of_quat(*q[3:7])])

    def set_pose(self, i: int, x: float, y: float, z: float, yaw: float) -> None:
        a = self.qpos_adr[i]
        self.data.qpos[a : a + 7] = (x, y, z, *yaw_quat(yaw))

    def heights(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr + 2].copy()

    def contacts_between_owners(self) -> list[tuple[int, int, int, int]]:
        """Contacts now between geoms of different owners: (owner1, owner2, geom1, geom2)
        with owner1 < owner2 (-1: the base model)."""
        d, own = self.data, self.geom_owner
        out = []
        for k in range(d.ncon):
            g1, g2 = int(d.contact.geom1[k]), int(d.contact.geom2[k])
            a, b = own[g1], own[g2]
            if a != b:
                out.append((a, b, g1, g2) if a < b else (b, a, g2, g1))
        return out

    def check_warnings(self) -> None:
        """Raise if MuJoCo flagged an instability (NaN state, bad accelerations)."""
        for w in (
            mujoco.mjtWarning.mjWARN_BADQACC,
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
        ):
            if self.data.warning[w].number:
                raise RuntimeError(f"MuJoCo warning {w.name} at t = {self.time:.3f} s")


# -- the robot platform and its e-pucks ---------------------------------------------------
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


def _wheel_edit(left: float, right: float, half_axle: float) -> Callable:
    def edit(robot) -> None:
        for name, radius, side in ((WHEEL_GEOM[0], left, 1.0), (WHEEL_GEOM[1], right, -1.0)):
            robot.find("geom", name).size = [radius]
            robot.find("body", name).pos = [0.0, side * half_axle, radius]

    return edit


def _eye_edit(offset, rpy_deg) -> Callable:
    from scipy.spatial.transform import Rotation

    def edit(root) -> None:
        cam = root.find("camera", GLOBAL_EYE)
        cam.pos = list(np.asarray(cam.pos, dtype=float) + np.asarray(offset, dtype=float))
        x, y, z, w = Rotation.from_euler("xyz", rpy_deg, degrees=True).as_quat()
        cam.quat = [w, x, y, z]

    return edit


PANEL_CLASS = "panel"
UNIFORM_LIGHT = "ceiling"


def _ceiling_edit(root) -> None:
    """The lab's ceiling panels on, the uniform light and the headlight off."""
    for light in root.find_all("light"):
        dclass = light.dclass.dclass if light.dclass is not None else None
        if dclass == PANEL_CLASS:
            light.active = True
        elif light.name == UNIFORM_LIGHT:
            light.active = False
    root.visual.headlight.active = 0


def _edits(*edits: Callable | None) -> Callable | None:
    chosen = [e for e in edits if e is not None]
    if not chosen:
        return None

    def edit(root) -> None:
        for e in chosen:
            e(root)

    return edit


class EpuckWorld(Scene):
    """The platform with N e-pucks at planar start poses (x, y, θ), named epuck0…"""

    def __init__(
        self,
        starts: np.ndarray,
        image_size: tuple[int, int] = (960, 540),
        timestep: float | None = None,
        extra: tuple[Part, ...] = (),
        wheels: np.ndarray | None = None,
        eye_mount: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
        lighting: str = "uniform",
    ):
        """`wheels` (n, 3): each robot's true left and right wheel radius and half wheel
        spacing (m), in place of the model file's; `eye_mount`: the global eye's offset (m)
        and roll, pitch, yaw (deg) from its nominal mount; `lighting`: "uniform" or the
        lab's "ceiling" panels."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        parts = [
            Part(f"epuck{i}", EPUCK_XML, CHASSIS, (x, y, 0.0), th,
                 edit=None if wheels is None else _wheel_edit(*wheels[i]))
            for i, (x, y, th) in enumerate(starts)
        ]  # fmt: skip
        edit = _edits(
            None if eye_mount is None else _eye_edit(*eye_mount),
            _ceiling_edit if lighting == "ceiling" else None,
        )
        s = compose(PLATFORM_XML, [*parts, *extra], timestep, image_size, edit)
        super().__init__(s.model, s.names, s.mjcf_model)
        m = self.model
        self.n = len(starts)
        robots = self.names[: self.n]
        self.wheel_actuators = np.array(
            [[m.actuator(f"{n}/{a}").id for a in WHEEL_ACTUATOR] for n in robots]
        )
        self.camera_id = m.camera(GLOBAL_EYE).id
        a = self.wheel_actuators
        joint = m.actuator_trnid[a, 0]
        self._servo = (m.actuator_actadr[a], m.jnt_qposadr[joint], m.jnt_dofadr[joint],
                       m.actuator_gainprm[a, 0], m.actuator_biasprm[a, 1],
                       m.actuator_biasprm[a, 2])  # fmt: skip
        self._body_geoms = {m.geom(f"{n}/{BODY_GEOM}").id for n in robots}

    def poses(self) -> np.ndarray:
        """Ground-truth planar poses (n, 3) of the robots' chassis frames."""
        return np.array([self.pose(i)[[0, 1, 3]] for i in range(self.n)])

    def heights(self) -> np.ndarray:
        return self.data.qpos[self.qpos_adr[: self.n] + 2].copy()

    def park(self, i: int) -> None:
        """Put robot i out of the scene, far off the table and at rest, where it can neither
        be seen nor touch another; called again it puts it back after its fall since."""
        self.set_pose(i, 50.0 + 2.0 * i, 50.0, 1.0, 0.0)
        a = self.qvel_adr[i]
        self.data.qvel[a : a + 6] = 0.0

    def hidden_from(self, camera: str, width: int, height: int) -> list[int]:
        """Geoms a fixed camera cannot see, to leave out of its renders: the room's floor when
        the image's four corners (its footprint is convex) all fall on the table top, which
        then hides everything beneath it (~0.7 ms of a 640 x 480 CPU frame)."""
        data = mujoco.MjData(self.model)  # the eye is fixed to the world: any state will do
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_camlight(self.model, data)
        cam = self.model.camera(camera).id
        pos, rot = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
        ty = np.tan(np.radians(self.model.cam_fovy[cam]) / 2.0)
        tx = ty * width / height
        corners = rot @ np.array([[sx * tx, sy * ty, -1.0] for sx in (-1, 1) for sy in (-1, 1)]).T
        if np.any(corners[2] >= 0.0):  # a corner ray never meets the table's plane
            return []
        hit = pos[:2, None] - pos[2] / corners[2] * corners[:2]
        hx, hy = platform_geometry().half_size
        if np.all(np.abs(hit[0]) < hx) and np.all(np.abs(hit[1]) < hy):
            return [self.model.geom("room_floor").id]
        return []

    def set_wheel_speeds(self, rad_per_s: np.ndarray) -> None:
        """Command every wheel's speed (n, 2) in rad/s: the steppers' ctrl."""
        self.data.ctrl[self.wheel_actuators] = rad_per_s

    def wheel_torque_demand(self) -> np.ndarray:
        """The torque (n, 2) each wheel's servo asks before its force limit, N·m: how hard
        the load pulls the rotor from the position its step count holds."""
        d, (act, q, qd, gain, kp, kv) = self.data, self._servo
        return gain * d.act[act] + kp * d.qpos[q] + kv * d.qvel[qd]

    def slip_wheels(self, angles: np.ndarray) -> None:
        """Move each wheel's held position back by `angles` (n, 2), rad: steps it lost."""
        self.data.act[self._servo[0]] -= angles

    def touching_pairs(self) -> set[tuple[int, int]]:
        """Pairs (i, j), i < j, of robots whose bodies are in contact now."""
        return {
            (int(a), int(b))
            for a, b, g1, g2 in self.contacts_between_owners()
            if a >= 0 and g1 in self._body_geoms and g2 in self._body_geoms
        }


FLYABLE_SITE = "flyable_volume"


@functools.cache
def flyable_volume() -> tuple[np.ndarray, np.ndarray]:
    """The flight room's flyable box (lower, upper corners, m), from its model's site."""
    m = mujoco.MjModel.from_xml_path(str(model_file(ROOM_XML)))
    site = m.site(FLYABLE_SITE)
    return site.pos - site.size, site.pos + site.size


@functools.cache
def room_interior() -> tuple[np.ndarray, np.ndarray]:
    """The flight room's inside (lower, upper corners, m): the floor, the walls' and the
    ceiling's inner faces, from its model's geoms."""
    m = mujoco.MjModel.from_xml_path(str(model_file(ROOM_XML)))
    face = {n: (m.geom(n).pos, m.geom(n).size) for n in
            ("wall_east", "wall_west", "wall_north", "wall_south", "ceiling")}  # fmt: skip
    lower = np.array([face["wall_west"][0][0] + face["wall_west"][1][0],
                      face["wall_south"][0][1] + face["wall_south"][1][1], 0.0])  # fmt: skip
    upper = np.array([face["wall_east"][0][0] - face["wall_east"][1][0],
                      face["wall_north"][0][1] - face["wall_north"][1][1],
                      face["ceiling"][0][2] - face["ceiling"][1][2]])  # fmt: skip
    return lower, upper


@functools.cache
def heli_reach() -> float:
    """How far (m) any part of the mCX2 reaches from its frame's origin (its geoms'
    bounding spheres): what a reference must keep from the room's faces."""
    m = mujoco.MjModel.from_xml_path(str(model_file(HELI_XML)))
    return float(np.max(np.linalg.norm(m.geom_pos, axis=1) + m.geom_rbound))


def heli_edit(values: dict[str, float | list[float]]) -> Callable:
    """An mCX2's MJCF with other plant values: `mass` and `inertia` (the body's inertial),
    any `<custom><numeric>` by its name (gain_bx, motor_lag, ...)."""

    def edit(heli) -> None:
        inertial = heli.find("body", HELI_BODY).inertial
        for name, value in values.items():
            if name == "mass":
                inertial.mass = value
            elif name == "inertia":
                inertial.diaginertia = list(value)
            else:
                heli.find("numeric", name).data = [value]

    return edit


def heli_plant_values() -> dict[str, float | list[float]]:
    """The model file's plant values, named as `heli_edit` takes them."""
    m = mujoco.MjModel.from_xml_path(str(model_file(HELI_XML)))
    b = m.body(HELI_BODY)
    out: dict = {"mass": float(b.mass[0]), "inertia": [float(v) for v in b.inertia]}
    for k in range(m.nnumeric):
        out[m.numeric(k).name] = float(m.numeric(k).data[0])
    return out


def flight_room(
    names: tuple[str, ...] = ("mcx2",),
    timestep: float | None = None,
    plants: list[dict] | None = None,
) -> Scene:
    """The flight room with one mCX2 per name attached, elements prefixed "<name>/";
    `plants`: each one's values in place of the model file's (`heli_edit`)."""
    edits = [None] * len(names) if plants is None else [heli_edit(v) for v in plants]
    parts = [Part(n, HELI_XML, HELI_BODY, edit=e) for n, e in zip(names, edits, strict=True)]
    return compose(ROOM_XML, parts, timestep)
