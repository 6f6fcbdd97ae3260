"""The RCopterX scenario schema (thesis Ch. 6) and its checks."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from controllers.heli.estimator import ACCEL_NOISE, MEAS_NOISE
from controllers.heli.flight import MPCFlightConfig
from controllers.heli.ltv import LTV_Q, LTV_R
from controllers.heli.mpc import LTI_Q, LTI_R, SLACK_LINEAR, SLACK_QUADRATIC
from rcsim.config.base import (
    ComputeSection,
    NonNegFloat,
    PhysicsConfig,
    PositiveFloat,
    RecordingSection,
    RemoteLink,
    ScenarioBase,
    Strict,
    UserClass,
)
from rcsim.config.heli_room import check_room
from rcsim.config.user_class import check_user_classes

Vec4 = tuple[float, float, float, float]
Weights11 = tuple[
    NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat,
    NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat,
]  # fmt: skip
Weights4 = tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat]


class WeightsSection(Strict):
    """An MPC's weights on the scaled state (x, y, z, ψ, ẋ_B, ẏ_B, ż, ψ̇, ∫x, ∫y, ∫z) and
    input (u_x, u_y, u_z, u_ψ) (6.21), and its soft-box penalties ρ, σ."""

    Q: Weights11
    R: Weights4
    slack_quadratic: PositiveFloat = SLACK_QUADRATIC
    slack_linear: PositiveFloat = SLACK_LINEAR


class EstimatorSection(Strict):
    """The lab PC's velocity filter (controllers/heli/estimator.py), per axis x, y, z, ψ."""

    accel_noise: tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat] = ACCEL_NOISE
    meas_noise: tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat] = MEAS_NOISE
    # σ of the innovation beyond which a pose is not fused on an axis (None: all fused).
    outlier_gate: PositiveFloat | None = None


class LinkSection(Strict):
    rate: Annotated[float, Field(gt=0, le=240)] = 50.0  # Hz
    resolution: Annotated[int, Field(ge=2)] = 1024  # DSM2 steps a channel
    drop_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0
    # s after a Vicon exposure that a DSM2 frame leaves: after the pose's latency (10 ms)
    # and the solve (~1 ms), so each frame carries the newest command.
    phase: NonNegFloat = 0.012
    # The receiver's failsafe (Spektrum SmartSafe): after a hold, frames lost for this
    # long, the throttle goes to its bind position (low) while roll, pitch and yaw hold
    # their last command; a frame that gets through ends it. Spektrum's receivers declare
    # a hold after about a second without frames (a stated value; 0.5–1.5 s plausible).
    failsafe_hold: Annotated[float, Field(gt=0, le=10)] = 1.0  # s


class ViconSection(Strict):
    rate: Annotated[float, Field(gt=0, le=240)] = 50.0  # Hz (§6.2)
    position_noise: NonNegFloat = 0.0005  # m
    yaw_noise: NonNegFloat = 0.002  # rad
    latency: NonNegFloat = 0.01  # s
    latency_jitter: Annotated[float, Field(ge=0, le=0.1)] = 0.0  # s, σ
    dropout_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0  # markers occluded
    outlier_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0  # a mislabelled marker
    outlier_m: NonNegFloat = 0.0  # m, how far an outlier's position jumps


LTI_SOLVERS = ("qpoases", "daqp", "proxqp", "osqp", "hpipm")
LTV_SOLVERS = ("hpipm", "osqp", "qpoases")  # qpoases: condensed each step


class HeliControllerSection(Strict):
    kind: Literal["lti", "ltv"] = "lti"  # the controller flying from t = 0
    horizon: Annotated[int, Field(ge=1, le=200)] = MPCFlightConfig.horizon  # N (thesis)
    # auto: qpOASES on the condensed problem up to N = 30, HPIPM on the stage-wise one
    # beyond, for the LTI and the LTV alike. The figures behind it: tools/bench_heli_mpc.py.
    solver: Literal["auto", "qpoases", "daqp", "proxqp", "osqp", "hpipm"] = "auto"
    model: str = "mcx2_identified.json"  # gains of (6.5), written by tools/identify_heli.py
    # Mid-flight switches (t, kind), t ascending and > 0; the inputs blend over `blend` s.
    switches: list[tuple[PositiveFloat, Literal["lti", "ltv"]]] = []
    blend: NonNegFloat = MPCFlightConfig.blend  # s
    # Predict the pose over the known delay from exposure to the DSM2 frame (dsm2.phase)
    # with the model (6.5) and the command in flight, before solving.
    predict_delay: bool = MPCFlightConfig.predict_delay
    lti_weights: WeightsSection = WeightsSection(Q=LTI_Q, R=LTI_R)  # SPEC §4
    # The rotor disc's tilt limit (rad) as input bounds of the MPCs: |u_x|, |u_y| ≤
    # g tan θ / b (the thesis' 30° is 0.5236: |u_x| ≤ 0.32, |u_y| ≤ 0.27 with (6.38)'s
    # gains). None: the sticks' [−1, 1] (the thesis' constraints), which the airframe's
    # cyclic does not reach beyond its own tilt limit (plant.max_tilt).
    max_tilt: Annotated[float, Field(gt=0, lt=1.5)] | None = None
    ltv_weights: WeightsSection = WeightsSection(Q=LTV_Q, R=LTV_R)  # §6.5.4
    # A user's flight controller (role FlightControl, rcsim/user_code.py) in place of the
    # shipped MPCs: it gets each Vicon pose and returns the stick inputs.
    user: UserClass | None = None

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


class LimitsSection(Strict):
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


class ReferenceSection(Strict):
    """What the helicopter is to fly (thesis §6.5.3–6.5.4).

    setpoints: `points` (t, x, y, z, ψ), each held from its time (steps); moves: the same
    points joined by Ruckig's jerk-limited moves within `limits`; circle, pirouette,
    ferris_wheel: `laps` laps of `lap_time` s on a circle of `radius` about `centre`
    (pirouette: the heading turns `yaw_turns_per_lap` a lap; ferris_wheel: in the x–z
    plane); figure_eight: x = r sin φ, y = (r/2) sin 2φ about `centre`; starting at
    `start_time` with `ramp` s smooth start and stop.
    """

    kind: Literal["setpoints", "moves", "circle", "pirouette", "ferris_wheel", "figure_eight"] = (
        "setpoints"
    )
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
        if self.kind in ("circle", "pirouette", "ferris_wheel", "figure_eight"):
            if self.laps * self.lap_time < self.ramp:
                raise ValueError("laps: the trajectory must last at least its two ramps")
        return self


class DisturbanceSection(Strict):
    """Gusts: a force on the body (world x, y, z) and a yaw torque, each an Ornstein–
    Uhlenbeck process of the given standard deviation and correlation time."""

    enabled: bool = True
    force_std: NonNegFloat = 0.003  # N per horizontal axis (≈ 1 % of the mCX2's weight)
    # The vertical force's std over the horizontal's: 1 isotropic. Near a floor and walls
    # the vertical fluctuation is the smaller (neutral surface layer: σ_u ≈ 2.4 u*, σ_w ≈
    # 1.25 u*, Panofsky and Dutton 1984); a rotor's heave damping couples a vertical gust
    # more strongly than (6.5)'s drag a horizontal one; which wins is a calibration's
    # (scenarios/priors/mcx2_attitude.yaml).
    vertical_ratio: Annotated[float, Field(gt=0, le=10)] = 1.0
    torque_std: NonNegFloat = 2e-6  # N m about z
    correlation_time: PositiveFloat = 0.5  # s


class FollowerSection(Strict):
    """A follower of the leader (the scenario's helicopter) in a formation (§6.6.1)."""

    name: Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
    # Whom it follows: h1 (the scenario's helicopter) or a follower listed before it (a chain).
    leader: Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")] = "h1"
    # x, y, z, ψ in the air; for one that joins later, where it waits on the floor (z = 0)
    start: tuple[float, float, float, float]
    # When it takes off to join the formation (0: in its place from the start). Before, it
    # waits on its pad, rotors still; it climbs to its place's height and moves over.
    join: NonNegFloat = 0.0
    # Offsets d (t, dx, dy, dz, dψ) from the leader, each held from its time (6.41).
    offsets: list[tuple[float, float, float, float, float]] = Field(min_length=1)
    # Run-time changes of whom it follows (t, leader), t ascending and > 0: from t on it
    # keeps its offset from that one (h1 or a follower listed before it).
    reassign: list[tuple[PositiveFloat, Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]]] = []
    # The follower's MPC from t = 0: the LTV of §6.6.1's design, or the LTI the thesis
    # flew its formation experiment with (§6.6.2, Table 6.1).
    kind: Literal["lti", "ltv"] = "ltv"
    # The follower's MPC mid-flight (t, kind), t ascending and > 0; the inputs blend over
    # controller.blend.
    switches: list[tuple[PositiveFloat, Literal["lti", "ltv"]]] = []

    @model_validator(mode="after")
    def _check(self) -> FollowerSection:
        t = [o[0] for o in self.offsets]
        if t[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(t)):
            raise ValueError("offsets: times must start at 0 and increase")
        ts = [sw[0] for sw in self.switches]
        if any(b <= a for a, b in itertools.pairwise(ts)):
            raise ValueError("switches: times must increase")
        if self.join > 0 and self.start[2] != 0.0:
            raise ValueError(
                f"start: {self.name} joins at {self.join} s and waits on the floor until "
                f"then: its start's z must be 0 (got {self.start[2]})"
            )
        return self


class PlanLinkSection(Strict):
    """How the leader's plan reaches its followers (the lab's network): each solve's plan
    sent after a latency, some lost; a follower uses the newest, shifted by its age."""

    latency_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    latency_jitter_s: Annotated[float, Field(ge=0, le=0.5)] = 0.0  # σ
    drop_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0
    # Spells (t_start, t_end) s with the link down: every message lost (a lost leader).
    outages: list[tuple[NonNegFloat, NonNegFloat]] = []


class FormationSection(Strict):
    """Leader-follower formation (6.41)–(6.43): each follower's LTV MPC tracks the
    leader's plan, rotated and offset."""

    horizon: Annotated[int, Field(ge=1, le=200)] = 10  # the thesis' N in formation
    followers: list[FollowerSection] = Field(min_length=1)
    link: PlanLinkSection = PlanLinkSection()
    # Hand the lead (t, name) to a direct follower of the helicopter leading then: from t
    # it flies the reference where its place was, the old leader and its other followers
    # follow it, each keeping its place.
    lead: list[tuple[PositiveFloat, Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]]] = []
    # Helicopters leaving the formation (t, name): each flies over its start's (x, y) and
    # lands there; its followers then follow its leader, keeping their places. The one
    # leading hands the lead on first.
    leave: list[tuple[PositiveFloat, Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]]] = []

    @model_validator(mode="after")
    def _names(self) -> FormationSection:
        names = [f.name for f in self.followers]
        if len(set(names)) != len(names) or "h1" in names:
            raise ValueError("followers: names must differ, and h1 is the leader's")
        for k, f in enumerate(self.followers):
            for where, leader in [("leader", f.leader)] + [
                (f"reassign[{j}]", r[1]) for j, r in enumerate(f.reassign)
            ]:
                if leader != "h1" and leader not in names[:k]:
                    raise ValueError(
                        f"followers[{k}].{where}: {leader!r} is neither h1 nor a follower "
                        f"listed before {f.name} (a leader solves before its followers)"
                    )
            ts = [r[0] for r in f.reassign]
            if any(b <= a for a, b in itertools.pairwise(ts)):
                raise ValueError(f"followers[{k}].reassign: times must increase")
        return self


Spread = Annotated[float, Field(ge=0, le=0.5)]


class PlantSpreadSection(Strict):
    """Relative spread of the plant drawn per run and helicopter from the seed (each value
    times exp(σ n), n standard normal): Monte Carlo validation over airframes."""

    mass: Spread = 0.0
    inertia: Spread = 0.0
    gains: Spread = 0.0  # gain_bx, gain_by, gain_bz, gain_bpsi, each its own draw
    drag: Spread = 0.0  # drag_kx, drag_ky, yaw_damping
    motor_lag: Spread = 0.0
    flybar: Spread = 0.0  # flybar_frequency


class PlantSection(Strict):
    """The helicopter flown, against the identified model the controllers use
    (controller.model): every value unset is the model file's (models/mcx2/mcx2.xml)."""

    mass: PositiveFloat | None = None  # kg
    inertia: tuple[PositiveFloat, PositiveFloat, PositiveFloat] | None = None  # kg m²
    gain_bx: PositiveFloat | None = None  # m/s² per unit u_x
    gain_by: PositiveFloat | None = None
    gain_bz: PositiveFloat | None = None
    gain_bpsi: PositiveFloat | None = None  # rad/s² per unit u_ψ
    drag_kx: Annotated[float, Field(le=0)] | None = None  # 1/s
    drag_ky: Annotated[float, Field(le=0)] | None = None
    yaw_damping: Annotated[float, Field(le=0)] | None = None
    motor_lag: PositiveFloat | None = None  # s
    flybar_frequency: PositiveFloat | None = None  # rad/s
    flybar_damping: PositiveFloat | None = None
    max_tilt: Annotated[float, Field(gt=0, lt=1.5)] | None = None  # rad
    gain_bx_backward: PositiveFloat | None = None  # m/s² per unit −u_x (§6.5.4's asymmetry)
    battery_sag: Annotated[float, Field(ge=0, le=0.2)] | None = None  # thrust lost a minute
    ground_effect: Literal[0, 1] | None = None  # 1: more thrust near the floor
    servo_backlash: Annotated[float, Field(ge=0, le=0.2)] | None = None  # stick units
    # rad: the disc tilts this far counter-clockwise of the axis the cyclic asks (a
    # misaligned swash plate, the stabiliser bar's phase: off-axis coupling)
    cyclic_phase: Annotated[float, Field(ge=-0.8, le=0.8)] | None = None
    downwash: Literal[0, 1] | None = None  # 1: a rotor's wake pushes down a helicopter below
    air_density: Annotated[float, Field(gt=0.5, lt=1.5)] | None = None  # kg/m³
    wake_spreading: Annotated[float, Field(ge=0, le=0.5)] | None = None  # m of width a m
    randomise: PlantSpreadSection = PlantSpreadSection()
    # A posterior of the attitude dynamics (tools/calibrate_heli.py; a path under
    # scenarios/ or absolute): each helicopter's flybar, cyclic phase and backward cyclic
    # drawn from it per seed and helicopter, beneath the values set here; the room's air
    # too (its force_std, vertical_ratio and correlation_time over the disturbance section's)
    posterior: str | None = None

    @field_validator("posterior")
    @classmethod
    def _posterior(cls, v: str | None) -> str | None:
        if v is not None:
            attitude_posterior(v)  # a CalibrationError (a ValueError) names the parameter
        return v

    def values(self) -> dict:
        """The values set here, by the model file's names."""
        out = self.model_dump(exclude={"randomise", "posterior"})
        return {k: v for k, v in out.items() if v is not None}


# What a posterior of the attitude dynamics may hold (scenarios/priors/mcx2_attitude.yaml)
ATTITUDE = ("flybar_frequency", "cyclic_phase", "backward_ratio", "force_std", "vertical_ratio",
            "correlation_time")  # fmt: skip


def attitude_posterior(path: str):
    """The posterior file at `path` (under scenarios/ unless absolute), checked."""
    from rcsim.calibration import read_posterior
    from rcsim.paths import scenarios_dir

    p = Path(path)
    return read_posterior(p if p.is_absolute() else scenarios_dir() / p, ATTITUDE)


class RoomSection(Strict):
    """The flight room as a safety envelope (controllers/heli/geofence.py): references
    keep the mCX2's reach plus `margin` from the flyable volume's faces."""

    margin: NonNegFloat = 0.05  # m


class SweepSection(Strict):
    """Run the scenario once per horizon N (thesis Fig. 6.7)."""

    horizons: list[Annotated[int, Field(ge=1, le=200)]] = Field(min_length=1)


class HeliRemote(Strict):
    """RCopterX's roles that run in a process of their own (rcsim/remote.py)."""

    flight_controller: RemoteLink | None = None


class HeliScenario(ScenarioBase):
    """RCopterX (thesis Ch. 6): one mCX2 in the flight room under MPC at 50 Hz."""

    testbed: Literal["heli"]
    # ideal: the clean bed; lab: scenarios/profiles/heli_lab.yaml beneath the scenario's values
    realism: Literal["ideal", "lab"] = "ideal"
    start: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.0)  # x, y, z, ψ in the air
    reference: ReferenceSection = ReferenceSection()
    settle: NonNegFloat = 5.0  # s left out of the RMS figures (the approach)
    physics: PhysicsConfig = PhysicsConfig()
    controller: HeliControllerSection = HeliControllerSection()
    disturbance: DisturbanceSection = DisturbanceSection()
    dsm2: LinkSection = LinkSection()
    vicon: ViconSection = ViconSection()
    estimator: EstimatorSection = EstimatorSection()
    recording: RecordingSection = RecordingSection(pose_period=0.02)
    room: RoomSection = RoomSection()
    plant: PlantSection = PlantSection()
    compute: ComputeSection = ComputeSection()
    remote: HeliRemote = HeliRemote()  # a flight controller in its own process
    sweep: SweepSection | None = None
    formation: FormationSection | None = None

    @model_validator(mode="after")
    def _check(self) -> HeliScenario:
        if self.formation is not None and self.sweep is not None:
            raise ValueError("formation: a horizon sweep flies one helicopter")
        if any(t >= self.duration for t, _ in self.controller.switches):
            raise ValueError("controller.switches: a switch after the end of the run")
        for k, f in enumerate(self.formation.followers if self.formation else []):
            if any(t >= self.duration for t, _ in f.switches):
                raise ValueError(f"formation.followers[{k}].switches: a switch after the end")
        if self.controller.user is not None and self.sweep:
            raise ValueError(
                "controller.user: a horizon sweep varies the shipped MPC's N; a user's "
                "flight controller has none"
            )
        if self.remote.flight_controller is not None and self.formation is not None:
            raise ValueError("remote.flight_controller: one helicopter's, not a formation's")
        if self.controller.user is not None and self.controller.switches:
            raise ValueError("controller.switches: a user's flight controller does not switch")
        return self

    def check(self, source: str) -> None:
        """A user's flight controller is imported and checked against its role; every
        start and reference stays in the flight room's geofence."""
        check_user_classes(source, [(self.controller.user, "flight_controller", "controller.user")])
        check_room(self, source)
