"""The robot test bed's scenario schema (thesis §4.5) and its physical checks."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from rcsim.config.base import (
    ComputeSection,
    NonNegFloat,
    PhysicsConfig,
    PositiveFloat,
    RecordingSection,
    RemoteLink,
    ScenarioBase,
    ScenarioError,
    Strict,
    UserClass,
)
from rcsim.config.user_class import check_user_classes

RGB = tuple[
    Annotated[int, Field(ge=0, le=255)],
    Annotated[int, Field(ge=0, le=255)],
    Annotated[int, Field(ge=0, le=255)],
]


Distortion = tuple[
    Annotated[float, Field(ge=-0.5, le=0.5)], Annotated[float, Field(ge=-0.5, le=0.5)]
]
Fraction = Annotated[float, Field(ge=0, lt=1)]


class CalibrationConfig(Strict):
    """The global eye as the lab calibrated it (not read from MuJoCo): the detector
    back-projects (and undistorts) with these, whatever the true camera is."""

    fovy_deg: Annotated[float, Field(gt=0, lt=180)] = 43.3  # C920, 16:9 modes
    position: tuple[float, float, float] = (0.0, 0.0, 2.5)  # §4.5.1: 2.5 m above the centre
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # looking straight down
    distortion: Distortion = (0.0, 0.0)  # k1, k2 the calibration estimated


class MountSection(Strict):
    """Where the true camera hangs, against the nominal mount the model file gives."""

    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)


class CameraConfig(Strict):
    fps: PositiveFloat = 10.0  # the thesis gives no rate (docs/robot_bed.md)
    width: Annotated[int, Field(ge=16, le=4096)] = 960
    height: Annotated[int, Field(ge=16, le=4096)] = 540
    calibration: CalibrationConfig = CalibrationConfig()
    # -- the true camera's imperfections (rcsim/devices/imaging.py); each off at its default
    mount: MountSection = MountSection()
    distortion: Distortion = (0.0, 0.0)  # k1, k2 of the true lens, in the render
    blur_px: Annotated[float, Field(ge=0, le=5)] = 0.0  # σ of the optics' point spread, px
    vignetting: Fraction = 0.0  # brightness lost at the corners
    gain: Annotated[float, Field(gt=0, le=4)] = 1.0
    noise_dn: Annotated[float, Field(ge=0, le=50)] = 0.0  # read noise σ, 8-bit DN
    stream: Literal["rgb", "yuyv", "mjpeg"] = "rgb"  # what reaches the PC over USB
    jpeg_quality: Annotated[int, Field(ge=1, le=100)] = 90  # stream: mjpeg
    exposure_s: Annotated[float, Field(ge=0, le=0.2)] = 0.0  # motion blur: 0 = a still
    latency_s: Annotated[float, Field(ge=0, le=1)] = 0.0  # exposure → the PC's update
    latency_jitter_s: Annotated[float, Field(ge=0, le=0.5)] = 0.0  # σ, truncated at 0
    drop_probability: Fraction = 0.0  # of a frame never reaching the PC


class WheelsSection(Strict):
    """The true wheels against the nominal geometry the controllers use (the model
    file's): each robot's drawn once per run from the seed (Monte Carlo validation)."""

    radius_std: Annotated[float, Field(ge=0, le=0.1)] = 0.0  # relative σ, each wheel
    axle_std: Annotated[float, Field(ge=0, le=0.1)] = 0.0  # relative σ of the wheel spacing
    slip_std: Annotated[float, Field(ge=0, le=0.5)] = 0.0  # relative σ of a wheel's speed
    # over each control period: the table and the tyres do not give every step's travel


class BluetoothSection(Strict):
    """The PC → robot link that carries each reference and the pose it starts from."""

    latency_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    latency_jitter_s: Annotated[float, Field(ge=0, le=0.5)] = 0.0  # σ, truncated at 0
    drop_probability: Fraction = 0.0  # of a reference never arriving (the robot stays)


class SceneSection(Strict):
    """What the global eye sees besides the robots (models/platform/platform.xml)."""

    # uniform: one directional light and the headlight, the table evenly lit (ideal);
    # ceiling: the lab's six fluorescent panels, brighter under them than between them.
    lighting: Literal["uniform", "ceiling"] = "uniform"


class StepperSection(Strict):
    steps_per_rev: Annotated[int, Field(gt=0)] = 1000  # §4.5.1
    max_steps_per_s: Annotated[int, Field(gt=0)] = 1000  # ≈ 0.13 m/s, §4.5.1
    max_accel: PositiveFloat = 10000.0  # steps/s²: a guess
    control_rate: PositiveFloat = 50.0  # Hz, onboard wheel-speed controller: a guess
    # A stepper falls out of step when its load asks more torque than it can give: the
    # rotor slips a whole electrical cycle (4 steps) and the odometry never learns of it.
    # N·m at the wheel; 0: the stepper never slips.
    pullout_torque: NonNegFloat = 0.0


class DetectorSection(Strict):
    blue_lower: RGB = (0, 0, 110)
    blue_upper: RGB = (90, 120, 255)
    dark_max: Annotated[int, Field(ge=0, le=255)] = 70
    # The dot's pixels also at most this fraction of the marker's median blue (None: off).
    dark_fraction: Annotated[float, Field(gt=0, le=1)] | None = None
    # A blue pixel's blue at least this above its red and green (None: the bounds alone).
    blue_margin: Annotated[int, Field(ge=0, le=255)] | None = None
    min_area_px: Annotated[int, Field(gt=0)] = 40
    max_area_px: Annotated[int, Field(gt=0)] = 5000
    min_dot_px: Annotated[int, Field(gt=0)] = 3
    border_px: Annotated[int, Field(ge=0)] = 2


class EKFSection(Strict):
    process_pos: PositiveFloat = 0.004  # m/√s
    process_heading: PositiveFloat = 0.03  # rad/√s
    meas_pos: PositiveFloat = 0.003  # m: the detector's error is ~1 mm (summary)
    meas_heading: PositiveFloat = 0.06  # rad: ~1.2° mean, 5° max
    initial_pos: PositiveFloat = 0.01  # m: the operator places robots to ~1 cm
    initial_heading: PositiveFloat = 0.1  # rad


class TrackerSection(Strict):
    gate_probability: Annotated[float, Field(gt=0, lt=1)] = 0.999
    lost_pos: NonNegFloat = 0.01  # m per missed frame
    lost_heading: NonNegFloat = 0.05  # rad per missed frame


class NavigationSection(Strict):
    T_nav: PositiveFloat  # s, the reference period
    u1_min: PositiveFloat = 0.026  # m/s, §4.5.3
    u2_max: PositiveFloat = 1.7  # rad/s, §4.5.3
    k_heading: NonNegFloat = 2.0  # 1/s
    k_lateral: NonNegFloat = 20.0  # 1/(m s)
    # Dubins radius: the fastest arc the wheels allow at u2_max, or u1_min / u2_max (§4.5.3)
    turn_radius: Literal["wheel_limit", "u1_min"] = "wheel_limit"


class RandomWalkSection(Strict):
    step: PositiveFloat  # m
    clearance: NonNegFloat = 0.12  # m, least centre distance between robots over a period
    time_margin: Annotated[float, Field(gt=0, le=1)] = 0.9
    tries: Annotated[int, Field(ge=1)] = 64


class FieldSection(Strict):
    """The virtual concentration field the PC evaluates at each robot's measured pose
    (§4.5.3), and what is measured of the search: the histogram of the robots' positions
    and κ over time (§3.4.2). Positions and rates in `unit`s from `origin`: (4.45) prints
    cm from the search space's lower-left corner, with plain distance (SPEC §2)."""

    kind: Literal["exponential", "gaussian"] = "exponential"  # (4.45) or (3.38)
    unit: PositiveFloat = 0.01  # m per unit of `sources` (and of distance in the rates)
    origin: Literal["corner", "centre"] = "corner"  # (0, 0) of `sources`
    sources: Literal["random"] | list[tuple[float, float]]  # random: uniform on X per run
    weights: list[Annotated[float, Field(gt=0, le=1)]]
    rates: list[PositiveFloat] | None = None  # m_i per unit, exponential
    m: PositiveFloat | None = None  # per unit², gaussian
    sensor_sigma: NonNegFloat = 0.0  # σ_sens (3.22); the field is virtual
    bins: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]] = (24, 17)  # Fig. 4.14
    # κ's grid: Figs. 4.14-4.15 give κ a resolution of "1 bin ≈ 2.1 % of X (900 cm²)",
    # which 24 × 17 bins (103 cm², 0.25 %) are not; 8 × 6 bins are (875 cm², 2.1 %).
    # κ is reported on both grids.
    kappa_bins: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]] = (8, 6)
    xi: Annotated[float, Field(gt=0, le=1)] = 0.95  # Fig. 4.15
    checkpoints_min: list[PositiveFloat] = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0]

    @model_validator(mode="after")
    def _rates(self) -> FieldSection:
        if self.kind == "exponential" and self.rates is None:
            raise ValueError("an exponential field needs `rates` (m_i per source)")
        if self.kind == "gaussian" and self.m is None:
            raise ValueError("a gaussian field needs `m`")
        return self


class McmcSpeedSection(Strict):
    """Variable velocity (Alg. 4.1) within the wheel limits: v ∈ [v_min, v̄T / T_s]."""

    v_min: PositiveFloat = 0.026  # m/s: u1_min, §4.5.3
    # σ_v as the AUV study's share of its speed range (0.05 of 1.8 m/s), a guess: 1 mm/s.
    sigma: PositiveFloat = 0.001
    accept: Annotated[float, Field(gt=0, le=1)] = 0.9


class McmcBiasSection(Strict):
    """Proposal bias NH (Alg. 4.2), §4.2.2's values."""

    sigma_deg: PositiveFloat = 45.0
    d1: Annotated[float, Field(gt=0, le=1)] = 0.98
    d2: PositiveFloat = 35.0
    eps: Annotated[float, Field(gt=0, lt=1)] = 2e-16


class McmcSection(Strict):
    """Algorithm 3.1 on the bed (§4.5.2–4.5.3); T_s is navigation.T_nav."""

    step: PositiveFloat = 0.20  # m, v̄T
    r_d: NonNegFloat = 0.05  # m, the twin's process noise; Xn = X ⊖ B_2rD
    g1: NonNegFloat = 12.0  # (3.40), §4.5.3
    g2: float = 0.51
    delta: PositiveFloat = 0.0101
    # m, kept between the robots' checked segments of a period; default: the step (§4.5.3),
    # or more where the tracking bound needs it (controllers/epuck/mcmc_planner.separation)
    clearance: PositiveFloat | None = None
    # m: how far a robot may stray from its Dubins path (ideal: 0, a profile's with its
    # source); the clearance allows for it twice and the summary counts where it was exceeded
    tracking_bound: NonNegFloat = 0.0
    variable_speed: McmcSpeedSection | None = None  # Alg. 4.1 (VV)
    bias: McmcBiasSection | None = None  # Alg. 4.2 (NH)
    share_best: bool = False  # Alg. 4.4: the group's best measurement to every robot


class RobotsSection(Strict):
    count: Annotated[int, Field(ge=1)]
    min_separation: PositiveFloat = 0.15  # m, between random start positions
    start: Literal["random"] | list[tuple[float, float, float]] = "random"


class RobotRemote(Strict):
    """The robot bed's roles that run in a process of their own (rcsim/remote.py)."""

    planner: RemoteLink | None = None
    estimator: RemoteLink | None = None


class RobotScenario(ScenarioBase):
    """The robot test bed (thesis §4.5): e-pucks, global eye, perception, navigation.

    The defaults here are the single source of the bed's hardware and pipeline values;
    what defines an experiment (its duration, robots, period and step) has none and
    must be in the scenario file.
    """

    testbed: Literal["robot"]
    # The imperfections: `ideal` (every one off, the regression baseline) or a profile of
    # scenarios/profiles/ (`lab`: calibrated against the thesis' hardware), beneath the
    # scenario's own values: any field the scenario sets overrides the profile's.
    realism: Literal["ideal", "lab"] = "ideal"
    compute: ComputeSection = ComputeSection()  # the roles' time on the lab PC
    remote: RobotRemote = RobotRemote()  # roles whose controller runs in its own process
    # A shipped high level, or a user's class (rcsim/user_code.py, role GroupPlanner).
    planner: Literal["random_walk", "mcmc"] | UserClass = "random_walk"
    # The PC's pose estimator: the shipped EKF tracker, or a user's (role PoseEstimator).
    estimator: Literal["ekf"] | UserClass = "ekf"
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
    wheels: WheelsSection = WheelsSection()
    scene: SceneSection = SceneSection()
    bluetooth: BluetoothSection = BluetoothSection()
    random_walk: RandomWalkSection | None = None  # planner: random_walk
    mcmc: McmcSection | None = None  # planner: mcmc
    field: FieldSection | None = None  # the virtual field and the search's metrics
    recording: RecordingSection = RecordingSection()

    @model_validator(mode="after")
    def _planner_section(self) -> RobotScenario:
        if self.planner in ("random_walk", "mcmc") and getattr(self, self.planner) is None:
            raise ValueError(f"planner: {self.planner} needs a `{self.planner}:` section")
        if self.planner == "mcmc" and self.field is None:
            raise ValueError("planner: mcmc needs a `field:` section to measure")
        return self

    @model_validator(mode="after")
    def _start_count(self) -> RobotScenario:
        if self.robots.start != "random" and len(self.robots.start) != self.robots.count:
            raise ValueError(
                f"robots.start lists {len(self.robots.start)} poses for robots.count = "
                f"{self.robots.count}"
            )
        return self

    def check(self, source: str) -> None:
        """Refuse values that parse but cannot run: rates, fits, poses off the platform."""
        s = self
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

        if s.field is not None:
            self._check_field(source)
        if s.planner == "mcmc":
            self._check_mcmc(source)
        check_user_classes(
            source, [(s.planner, "planner", "planner"), (s.estimator, "estimator", "estimator")]
        )
        hx, hy = plat.half_size
        r = robot.body_radius
        if s.robots.start == "random":
            sx, sy = plat.search_half_size
            # Starts are drawn one after another at random: such a placement jams at 54.7 %
            # of the area covered (random sequential adsorption of discs) and slows long
            # before; 40 % keeps every seed's placement quick.
            d = max(self.start_separation, 2 * r)
            fit = int(0.40 * (2 * sx + d) * (2 * sy + d) / (math.pi * d * d / 4))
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
                        raise ScenarioError(
                            f"{source}: robots.start[{i}]: overlaps robots.start[{j}]"
                        )

    def follower(self):
        """The onboard Dubins follower these navigation and stepper values make."""
        from controllers.epuck.navigation import DubinsFollower, NavigationConfig
        from controllers.epuck.wheels import DiffDriveGeometry
        from rcsim.config.base import as_config
        from rcsim.world import epuck_geometry

        robot, st = epuck_geometry(), self.stepper
        geometry = DiffDriveGeometry(
            robot.wheel_radius, robot.axle_length, st.steps_per_rev, st.max_steps_per_s
        )
        return DubinsFollower(
            geometry, as_config(self.navigation, NavigationConfig, exclude=("T_nav",))
        )

    @property
    def start_separation(self) -> float:
        """Least distance between random starts: the MCMC clearance keeps robots this far."""
        if self.planner == "mcmc" and self.mcmc is not None:
            return max(self.robots.min_separation, self.mcmc_separation().clearance)
        return self.robots.min_separation

    def _check_field(self, source: str) -> None:
        """The field's sources on the search space, as many weights and rates as sources."""
        from rcsim.world import platform_geometry

        f = self.field
        bounds = platform_geometry().search_bounds
        xmin, xmax, ymin, ymax = bounds
        if f.sources != "random":
            for name, values in (("weights", f.weights), ("rates", f.rates)):
                if name == "rates" and f.kind != "exponential":
                    continue
                if len(values) != len(f.sources):
                    raise ScenarioError(
                        f"{source}: field.{name}: {len(values)} values for {len(f.sources)} sources"
                    )
            for i, p in enumerate(field_positions(f, bounds)):
                if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
                    raise ScenarioError(
                        f"{source}: field.sources[{i}]: {tuple(f.sources[i])} lies off "
                        f"the {xmax - xmin:.2f} x {ymax - ymin:.2f} m search space"
                    )

    def mcmc_separation(self):
        """§4.5.3's design figures for this scenario's step, clearance, tracking bound and
        Dubins geometry (controllers/epuck/mcmc_planner.separation)."""
        from controllers.epuck.mcmc_planner import separation
        from rcsim.world import epuck_geometry

        m, f = self.mcmc, self.follower()
        return separation(m.step, m.clearance, f.radius, f.v_straight, f.v_arc,
                          m.tracking_bound, 2 * epuck_geometry().body_radius)  # fmt: skip

    def _check_mcmc(self, source: str) -> None:
        """§4.5.3's limits: the least T_s, the separation a step and the Dubins geometry
        guarantee, and how many robots that leaves room for."""
        from rcsim.world import epuck_geometry, platform_geometry

        m, nav = self.mcmc, self.navigation
        plat, robot = platform_geometry(), epuck_geometry()
        xmin, xmax, ymin, ymax = plat.search_bounds
        if m.r_d > m.step:
            raise ScenarioError(f"{source}: mcmc.r_d: {m.r_d} m exceeds v̄T = {m.step} m")
        if m.share_best and m.bias is None:
            raise ScenarioError(f"{source}: mcmc.share_best: Alg. 4.4 needs mcmc.bias (Alg. 4.2)")
        v_max = m.step / nav.T_nav
        radius = self.follower().radius
        if m.variable_speed is not None:
            vv = m.variable_speed
            if vv.v_min < nav.u1_min or vv.v_min >= v_max:
                raise ScenarioError(
                    f"{source}: mcmc.variable_speed.v_min: {vv.v_min} m/s must lie in "
                    f"[u1_min = {nav.u1_min}, v̄ = {v_max:.4f}) m/s (the wheel limits)"
                )
            if m.r_d >= vv.v_min * nav.T_nav:
                raise ScenarioError(
                    f"{source}: mcmc.r_d: {m.r_d} m must stay below v_min T_s = "
                    f"{vv.v_min * nav.T_nav:.3f} m (Assumption 4.1)"
                )
        sep = self.mcmc_separation()
        need = 2 * robot.body_radius + 2 * (sep.deviation + sep.tracking)
        if m.clearance is None and m.step < 2 * (robot.body_radius + sep.deviation):
            raise ScenarioError(  # the thesis' design: the step itself keeps robots apart
                f"{source}: mcmc.step: a step of {100 * m.step:.1f} cm is smaller than the "
                f"{200 * (robot.body_radius + sep.deviation):.1f} cm the robots need on their "
                f"paths (diameter {200 * robot.body_radius:.0f} cm + twice the "
                f"{100 * sep.deviation:.1f} cm a Dubins path of radius {100 * radius:.2f} cm "
                f"strays from its segment, navigation.turn_radius: {nav.turn_radius}); or set "
                f"mcmc.clearance"
            )
        if sep.guaranteed < 2 * robot.body_radius - 1e-12:
            raise ScenarioError(
                f"{source}: mcmc.clearance: a clearance of {100 * sep.clearance:.1f} cm is "
                f"smaller than the {100 * need:.1f} cm the robots need (diameter "
                f"{200 * robot.body_radius:.0f} cm + twice the {100 * sep.deviation:.1f} cm a "
                f"Dubins path of radius {100 * radius:.2f} cm strays from its segment, "
                f"navigation.turn_radius: {nav.turn_radius}, and twice mcmc.tracking_bound: "
                f"{m.tracking_bound} m)"
            )
        if nav.T_nav < sep.min_period:
            raise ScenarioError(
                f"{source}: navigation.T_nav: {nav.T_nav} s is below the {sep.min_period:.2f} s "
                f"a robot needs to reach a reference {100 * m.step:.0f} cm ahead facing back "
                f"(u1_min = {nav.u1_min} m/s, u2_max = {nav.u2_max} rad/s, "
                f"turn_radius: {nav.turn_radius})"
            )
        # Robots a clearance apart on Xn = X eroded by 2 r_D: the random-start packing bound.
        w, h = xmax - xmin - 4 * m.r_d, ymax - ymin - 4 * m.r_d
        d = sep.clearance
        fit = int(0.40 * (w + d) * (h + d) / (math.pi * d * d / 4))
        if self.robots.count > fit:
            raise ScenarioError(
                f"{source}: robots.count: {self.robots.count} robots kept {100 * d:.0f} cm "
                f"apart do not fit on the {w:.2f} x {h:.2f} m shrunk search space (at most {fit})"
            )


def field_positions(f: FieldSection, bounds) -> list[tuple[float, float]]:
    """The field's source positions in the bed's frame (m)."""
    xmin, _, ymin, _ = bounds
    ox, oy = (xmin, ymin) if f.origin == "corner" else (0.0, 0.0)
    return [(ox + f.unit * x, oy + f.unit * y) for x, y in f.sources]
