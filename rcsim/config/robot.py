"""The robot test bed's scenario schema (thesis §4.5) and its physical checks."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from rcsim.config.base import (
    NonNegFloat,
    PhysicsConfig,
    PositiveFloat,
    RecordingSection,
    ScenarioBase,
    ScenarioError,
    Strict,
)

RGB = tuple[
    Annotated[int, Field(ge=0, le=255)],
    Annotated[int, Field(ge=0, le=255)],
    Annotated[int, Field(ge=0, le=255)],
]


class CalibrationConfig(Strict):
    """The global eye as the lab calibrated it (not read from MuJoCo)."""

    fovy_deg: Annotated[float, Field(gt=0, lt=180)] = 43.3  # C920, 16:9 modes
    position: tuple[float, float, float] = (0.0, 0.0, 2.5)  # §4.5.1: 2.5 m above the centre
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # looking straight down


class CameraConfig(Strict):
    fps: PositiveFloat = 10.0  # the thesis gives no rate (docs/robot_bed.md)
    width: Annotated[int, Field(ge=16, le=4096)] = 960
    height: Annotated[int, Field(ge=16, le=4096)] = 540
    calibration: CalibrationConfig = CalibrationConfig()


class StepperSection(Strict):
    steps_per_rev: Annotated[int, Field(gt=0)] = 1000  # §4.5.1
    max_steps_per_s: Annotated[int, Field(gt=0)] = 1000  # ≈ 0.13 m/s, §4.5.1
    max_accel: PositiveFloat = 10000.0  # steps/s²: a guess
    control_rate: PositiveFloat = 50.0  # Hz, onboard wheel-speed controller: a guess


class DetectorSection(Strict):
    blue_lower: RGB = (0, 0, 110)
    blue_upper: RGB = (90, 120, 255)
    dark_max: Annotated[int, Field(ge=0, le=255)] = 70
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


class RandomWalkSection(Strict):
    step: PositiveFloat  # m
    clearance: NonNegFloat = 0.12  # m, least centre distance between robots over a period
    time_margin: Annotated[float, Field(gt=0, le=1)] = 0.9
    tries: Annotated[int, Field(ge=1)] = 64


class RobotsSection(Strict):
    count: Annotated[int, Field(ge=1)]
    min_separation: PositiveFloat = 0.15  # m, between random start positions
    start: Literal["random"] | list[tuple[float, float, float]] = "random"


class RobotScenario(ScenarioBase):
    """The robot test bed (thesis §4.5): e-pucks, global eye, perception, navigation.

    The defaults here are the single source of the bed's hardware and pipeline values;
    what defines an experiment (its duration, robots, period and step) has none and
    must be in the scenario file.
    """

    testbed: Literal["robot"]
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

        hx, hy = plat.half_size
        r = robot.body_radius
        if s.robots.start == "random":
            sx, sy = plat.search_half_size
            # Starts are drawn one after another at random: such a placement jams at 54.7 %
            # of the area covered (random sequential adsorption of discs) and slows long
            # before; 40 % keeps every seed's placement quick.
            d = max(s.robots.min_separation, 2 * r)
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
