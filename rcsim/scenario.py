"""Scenario files (YAML) parsed into typed, validated configuration.

Every field has the thesis' value as its default; a file overrides what it names. Unknown
keys, wrong types and impossible values are refused with a message naming the field.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from rcsim.paths import scenarios_dir

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the offending field."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PhysicsConfig(_Strict):
    timestep: PositiveFloat | None = None  # s; None keeps the model file's


class CalibrationConfig(_Strict):
    """The global eye as the lab calibrated it (not read from MuJoCo)."""

    fovy_deg: Annotated[float, Field(gt=0, lt=180)] = 43.3  # C920, 16:9 modes
    position: tuple[float, float, float] = (0.0, 0.0, 2.5)  # §4.5.1: 2.5 m above the centre
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # looking straight down


class CameraConfig(_Strict):
    fps: PositiveFloat = 10.0  # the thesis gives no rate (docs/robot_bed.md)
    width: Annotated[int, Field(ge=16, le=4096)] = 960
    height: Annotated[int, Field(ge=16, le=4096)] = 540
    calibration: CalibrationConfig = CalibrationConfig()


class StepperSection(_Strict):
    steps_per_rev: Annotated[int, Field(gt=0)] = 1000  # §4.5.1
    max_steps_per_s: Annotated[int, Field(gt=0)] = 1000  # ≈ 0.13 m/s, §4.5.1
    max_accel: PositiveFloat = 10000.0  # steps/s²: a guess
    control_rate: PositiveFloat = 50.0  # Hz, onboard wheel-speed controller: a guess


class DetectorSection(_Strict):
    blue_lower: tuple[int, int, int] = (0, 0, 110)
    blue_upper: tuple[int, int, int] = (90, 120, 255)
    dark_max: Annotated[int, Field(ge=0, le=255)] = 70
    min_area_px: Annotated[int, Field(gt=0)] = 40
    max_area_px: Annotated[int, Field(gt=0)] = 5000
    min_dot_px: Annotated[int, Field(gt=0)] = 3
    border_px: Annotated[int, Field(ge=0)] = 2


class EKFSection(_Strict):
    process_pos: PositiveFloat = 0.004  # m/√s
    process_heading: PositiveFloat = 0.03  # rad/√s
    meas_pos: PositiveFloat = 0.003  # m: the detector's error is ~1 mm (summary)
    meas_heading: PositiveFloat = 0.06  # rad: ~1.2° mean, 5° max
    initial_pos: PositiveFloat = 0.01  # m: the operator places robots to ~1 cm
    initial_heading: PositiveFloat = 0.1  # rad


class TrackerSection(_Strict):
    gate_probability: Annotated[float, Field(gt=0, lt=1)] = 0.999
    lost_pos: NonNegFloat = 0.01  # m per missed frame
    lost_heading: NonNegFloat = 0.05  # rad per missed frame


class NavigationSection(_Strict):
    T_nav: PositiveFloat  # s, the reference period
    u1_min: PositiveFloat = 0.026  # m/s, §4.5.3
    u2_max: PositiveFloat = 1.7  # rad/s, §4.5.3
    k_heading: NonNegFloat = 2.0  # 1/s
    k_lateral: NonNegFloat = 20.0  # 1/(m s)


class RandomWalkSection(_Strict):
    step: PositiveFloat  # m
    clearance: NonNegFloat = 0.12  # m, least centre distance between robots over a period
    time_margin: Annotated[float, Field(gt=0, le=1)] = 0.9
    tries: Annotated[int, Field(ge=1)] = 64


class RobotsSection(_Strict):
    count: Annotated[int, Field(ge=1)]
    min_separation: PositiveFloat = 0.15  # m, between random start positions
    start: Literal["random"] | list[tuple[float, float, float]] = "random"


class RecordingSection(_Strict):
    image_period: PositiveFloat = 10.0  # s between camera images logged to Rerun
    pose_period: PositiveFloat = 0.1  # s between pose logs


class RobotScenario(_Strict):
    """The robot test bed (thesis §4.5): e-pucks, global eye, perception, navigation.

    The defaults here are the single source of the bed's hardware and pipeline values;
    what defines an experiment (its duration, robots, period and step) has none and
    must be in the scenario file.
    """

    testbed: Literal["robot"]
    name: str
    description: str = ""
    seed: int = 0
    duration: PositiveFloat  # s
    planner: Literal["random_walk"] = "random_walk"
    # False: the PC is handed ground-truth poses and nothing is rendered (physics-only runs).
    perception: bool = True
    physics: PhysicsConfig = PhysicsConfig()
    robots: RobotsSection
    camera: CameraConfig = CameraConfig()
    stepper: StepperSection = StepperSection()
    detector: DetectorSection = DetectorSection()
    ekf: EKFSection = EKFSection()
    tracker: TrackerSection = TrackerSection()
    navigation: NavigationSection
    random_walk: RandomWalkSection
    recording: RecordingSection = RecordingSection()

    @model_validator(mode="after")
    def _start_count(self) -> RobotScenario:
        if self.robots.start != "random" and len(self.robots.start) != self.robots.count:
            raise ValueError(
                f"robots.start lists {len(self.robots.start)} poses for robots.count = "
                f"{self.robots.count}"
            )
        return self


def as_config(section: BaseModel, cls: type, exclude: tuple[str, ...] = ()):
    """A controller's config dataclass filled from the scenario section of the same names."""
    return cls(**section.model_dump(exclude=set(exclude)))


class LinkSection(_Strict):
    rate: Annotated[float, Field(gt=0, le=240)] = 50.0  # Hz
    resolution: Annotated[int, Field(ge=2)] = 1024  # DSM2 steps a channel
    drop_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0
    # s after a Vicon exposure that a DSM2 frame leaves: after the pose's latency (10 ms)
    # and the solve (~1 ms), so each frame carries the newest command.
    phase: NonNegFloat = 0.012


class ViconSection(_Strict):
    rate: Annotated[float, Field(gt=0, le=240)] = 50.0  # Hz (§6.2)
    position_noise: NonNegFloat = 0.0005  # m
    yaw_noise: NonNegFloat = 0.002  # rad
    latency: NonNegFloat = 0.01  # s


LTI_SOLVERS = ("qpoases", "daqp", "proxqp", "osqp", "hpipm")
LTV_SOLVERS = ("hpipm", "osqp", "qpoases")  # qpoases: condensed each step


class HeliControllerSection(_Strict):
    kind: Literal["lti", "ltv"] = "lti"  # the controller flying from t = 0
    horizon: Annotated[int, Field(ge=1, le=200)] = 18  # N (thesis)
    # auto: qpOASES on the condensed problem up to N = 30, HPIPM on the stage-wise one
    # beyond, for the LTI and the LTV alike. The figures behind it: tools/bench_heli_mpc.py.
    solver: Literal["auto", "qpoases", "daqp", "proxqp", "osqp", "hpipm"] = "auto"
    model: str = "mcx2_identified.json"  # gains of (6.5), written by tools/identify_heli.py
    # Mid-flight switches (t, kind), t ascending and > 0; the inputs blend over `blend` s.
    switches: list[tuple[PositiveFloat, Literal["lti", "ltv"]]] = []
    blend: NonNegFloat = 1.0  # s
    # Predict the pose over the known delay from exposure to the DSM2 frame (dsm2.phase)
    # with the model (6.5) and the command in flight, before solving.
    predict_delay: bool = True

    @model_validator(mode="after")
    def _check(self) -> HeliControllerSection:
        t = [s[0] for s in self.switches]
        if any(b <= a for a, b in itertools.pairwise(t)):
            raise ValueError("switches: times must increase")
        kinds = {self.kind, *(k for _, k in self.switches)}
        if self.solver != "auto":
            if "ltv" in kinds and self.solver not in LTV_SOLVERS:
                raise ValueError(
                    f"solver: the LTV MPC runs on {' or '.join(LTV_SOLVERS)}, not {self.solver}"
                )
        return self

    @property
    def qp_solver(self) -> str:
        """The solver `auto` resolves to (the same rule for LTI and LTV)."""
        if self.solver != "auto":
            return self.solver
        return "qpoases" if self.horizon <= 30 else "hpipm"


class LimitsSection(_Strict):
    """Per flat output (x, y, z, ψ): the limits of Ruckig's moves."""

    velocity: tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat] = (
        0.5,
        0.5,
        0.5,
        3.0,
    )  # m/s, rad/s: within (6.39)'s 3 m/s, 2 m/s, 25 rad/s
    acceleration: tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat] = (
        1.0,
        1.0,
        1.0,
        6.0,
    )
    jerk: tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat] = (
        5.0,
        5.0,
        5.0,
        30.0,
    )


class ReferenceSection(_Strict):
    """What the helicopter is to fly (thesis §6.5.3–6.5.4).

    setpoints: `points` (t, x, y, z, ψ), each held from its time (steps); moves: the same
    points joined by Ruckig's jerk-limited moves within `limits`; circle, pirouette,
    ferris_wheel: `laps` laps of `lap_time` s on a circle of `radius` about `centre`
    (pirouette: the heading turns `yaw_turns_per_lap` a lap; ferris_wheel: in the x–z
    plane), starting at `start_time` with `ramp` s smooth start and stop.
    """

    kind: Literal["setpoints", "moves", "circle", "pirouette", "ferris_wheel"] = "setpoints"
    points: list[tuple[float, float, float, float, float]] = [(0.0, 0.0, 0.0, 1.0, 0.0)]
    limits: LimitsSection = LimitsSection()
    centre: tuple[float, float, float] = (0.0, 0.0, 1.0)
    radius: PositiveFloat = 0.5  # m
    lap_time: PositiveFloat = 8.0  # s
    laps: PositiveFloat = 2.0
    ramp: PositiveFloat = 2.0  # s
    start_time: NonNegFloat = 2.0  # s
    yaw: float = 0.0  # rad, the heading (circle, Ferris wheel) or the first one (pirouette)
    yaw_turns_per_lap: float = 2.0

    @model_validator(mode="after")
    def _check(self) -> ReferenceSection:
        t = [r[0] for r in self.points]
        if not t or t[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(t)):
            raise ValueError("points: times must start at 0 and increase")
        if self.kind in ("circle", "pirouette", "ferris_wheel"):
            if self.laps * self.lap_time < self.ramp:
                raise ValueError("laps: the trajectory must last at least its two ramps")
        return self


class DisturbanceSection(_Strict):
    """Gusts: a force on the body (world x, y, z) and a yaw torque, each an Ornstein–
    Uhlenbeck process of the given standard deviation and correlation time."""

    enabled: bool = True
    force_std: NonNegFloat = 0.003  # N per axis (≈ 1 % of the mCX2's weight)
    torque_std: NonNegFloat = 2e-6  # N m about z
    correlation_time: PositiveFloat = 0.5  # s


class FollowerSection(_Strict):
    """A follower of the leader (the scenario's helicopter) in a formation (§6.6.1)."""

    name: Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
    start: tuple[float, float, float, float]  # x, y, z, ψ in the air
    # Offsets d (t, dx, dy, dz, dψ) from the leader, each held from its time (6.41).
    offsets: list[tuple[float, float, float, float, float]] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> FollowerSection:
        t = [o[0] for o in self.offsets]
        if t[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(t)):
            raise ValueError("offsets: times must start at 0 and increase")
        return self


class FormationSection(_Strict):
    """Leader-follower formation (6.41)–(6.43): each follower's LTV MPC tracks the
    leader's plan, rotated and offset."""

    horizon: Annotated[int, Field(ge=1, le=200)] = 10  # the thesis' N in formation
    followers: list[FollowerSection] = Field(min_length=1)

    @model_validator(mode="after")
    def _names(self) -> FormationSection:
        names = [f.name for f in self.followers]
        if len(set(names)) != len(names) or "h1" in names:
            raise ValueError("followers: names must differ, and h1 is the leader's")
        return self


class SweepSection(_Strict):
    """Run the scenario once per horizon N (thesis Fig. 6.7)."""

    horizons: list[Annotated[int, Field(ge=1, le=200)]] = Field(min_length=1)


class HeliScenario(_Strict):
    """RCopterX (thesis Ch. 6): one mCX2 in the flight room under MPC at 50 Hz."""

    testbed: Literal["heli"]
    name: str
    description: str = ""
    seed: int = 0
    duration: PositiveFloat  # s
    start: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.0)  # x, y, z, ψ in the air
    reference: ReferenceSection = ReferenceSection()
    settle: NonNegFloat = 5.0  # s left out of the RMS figures (the approach)
    physics: PhysicsConfig = PhysicsConfig()
    controller: HeliControllerSection = HeliControllerSection()
    disturbance: DisturbanceSection = DisturbanceSection()
    dsm2: LinkSection = LinkSection()
    vicon: ViconSection = ViconSection()
    recording: RecordingSection = RecordingSection(pose_period=0.02)
    sweep: SweepSection | None = None
    formation: FormationSection | None = None

    @model_validator(mode="after")
    def _check(self) -> HeliScenario:
        if self.formation is not None and self.sweep is not None:
            raise ValueError("formation: a horizon sweep flies one helicopter")
        if any(t >= self.duration for t, _ in self.controller.switches):
            raise ValueError("controller.switches: a switch after the end of the run")
        return self


Scenario = RobotScenario | HeliScenario


def _field_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("robot",):  # discriminator tags add nothing for a reader
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "<root>"


def parse_scenario(data: dict, source: str = "<scenario>") -> Scenario:
    """Validate a scenario mapping; physical checks follow in :func:`check_physical`."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario is a mapping, got {type(data).__name__}")
    testbed = data.get("testbed")
    if testbed == "mcmc":
        raise ScenarioError(f"{source}: testbed: 'mcmc' is a study: run it with `rcsim sweep`")
    kinds = {"robot": RobotScenario, "heli": HeliScenario}
    if testbed not in kinds:
        raise ScenarioError(
            f"{source}: testbed: unknown test bed {testbed!r} (known: {', '.join(kinds)}, mcmc)"
        )
    try:
        scenario = kinds[testbed].model_validate(data)
    except ValidationError as e:
        lines = [f"{_field_path(err['loc'])}: {err['msg']}" for err in e.errors()]
        raise ScenarioError(f"{source}: " + "; ".join(lines)) from None
    if testbed == "robot":
        check_physical(scenario, source)
    return scenario


def check_physical(s: Scenario, source: str) -> None:
    """Refuse values that parse but cannot run: rates, fits, poses off the platform."""
    from rcsim.world import epuck_geometry, platform_geometry

    plat, robot = platform_geometry(), epuck_geometry()
    dt = s.physics.timestep or plat.timestep
    periods = {
        "camera.fps": 1.0 / s.camera.fps,
        "stepper.control_rate": 1.0 / s.stepper.control_rate,
        "navigation.T_nav": s.navigation.T_nav,
        "recording.pose_period": s.recording.pose_period,
    }
    for name, period in periods.items():
        if period < dt:
            raise ScenarioError(
                f"{source}: {name}: period {period:.4g} s is shorter than the physics step "
                f"(physics.timestep = {dt:.4g} s)"
            )
    if s.navigation.T_nav < 1.0 / s.stepper.control_rate:
        raise ScenarioError(f"{source}: navigation.T_nav: shorter than one control period")
    if s.duration < s.navigation.T_nav:
        raise ScenarioError(f"{source}: duration: {s.duration} s is shorter than one T_nav")
    for name in ("blue_lower", "blue_upper"):
        if any(not 0 <= c <= 255 for c in getattr(s.detector, name)):
            raise ScenarioError(f"{source}: detector.{name}: channels must lie in 0..255")

    hx, hy = plat.half_size
    r = robot.body_radius
    if s.robots.start == "random":
        sx, sy = plat.search_half_size
        # Hexagonal packing is the densest: no seed can place more discs than this.
        d = max(s.robots.min_separation, 2 * r)
        fit = int(0.9069 * (2 * sx + d) * (2 * sy + d) / (math.pi * d * d / 4))
        if s.robots.count > fit:
            raise ScenarioError(
                f"{source}: robots.count: {s.robots.count} robots at {d} m separation do "
                f"not fit in the {2 * sx} x {2 * sy} m search space (at most {fit})"
            )
    else:
        for i, (x, y, _) in enumerate(s.robots.start):
            if abs(x) > hx - r or abs(y) > hy - r:
                raise ScenarioError(
                    f"{source}: robots.start[{i}]: ({x}, {y}) puts the robot off the "
                    f"{2 * hx} x {2 * hy} m platform"
                )
        starts = s.robots.start
        for i in range(len(starts)):
            for j in range(i):
                if math.dist(starts[i][:2], starts[j][:2]) < 2 * r:
                    raise ScenarioError(f"{source}: robots.start[{i}]: overlaps robots.start[{j}]")


def _merged(base: dict, over: dict) -> dict:
    """`over` on top of `base`, mappings merged key by key (lists and values replaced)."""
    out = dict(base)
    for k, v in over.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def read_yaml(
    name_or_path: str | Path, overrides: dict | None = None, _seen: tuple = ()
) -> tuple[Path, dict]:
    """A scenario or study file's mapping, with top-level overrides (None values ignored).

    `extends: NAME` takes another scenario's mapping as the base, so a variant names only
    what it changes (one source for the rest).
    """
    path = resolve(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a mapping, got {type(data).__name__}")
    if "extends" in data:
        parent = data.pop("extends")
        if not isinstance(parent, str) or resolve(parent) in (*_seen, path):
            raise ScenarioError(f"{path}: extends: {parent!r} is not a scenario to extend")
        _, base = read_yaml(parent, None, (*_seen, path))
        data = _merged(base, data)
    if overrides:
        data = {**data, **{k: v for k, v in overrides.items() if v is not None}}
    return path, data


def load_scenario(name_or_path: str | Path, overrides: dict | None = None) -> Scenario:
    """Load a scenario by registry name (`rcsim list`) or by path, with top-level overrides."""
    path, data = read_yaml(name_or_path, overrides)
    return parse_scenario(data, str(path))


def resolve(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.is_file():
        return p
    candidate = scenarios_dir() / f"{p.stem}.yaml"
    if candidate.is_file():
        return candidate
    raise ScenarioError(
        f"no scenario {str(name_or_path)!r}: not a file, and not one of {registry()}"
    )


def registry() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))
