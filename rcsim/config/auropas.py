"""The AuRoPaS scenario schema (thesis Ch. 5) and its physical checks.

An AuRoPaS scenario is a robot-bed scenario (the platform, its global eye and the e-puck
evaders on the robot bed's whole stack) plus the two PTZ rigs, their patrol strategy, the
pan-tilt MPC, the guidance-map grids and the importance map.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from controllers.ptz.patrol import SLPConfig, TrackConfig
from rcsim.config.base import (
    NonNegFloat,
    PositiveFloat,
    RemoteLink,
    ScenarioError,
    Strict,
    UserClass,
)
from rcsim.config.robot import RandomWalkSection, RobotRemote, RobotScenario
from rcsim.config.user_class import check_user_classes

Unit = Annotated[float, Field(ge=0, le=1)]


class RigSection(Strict):
    """One PTZ rig: where it stands and its calibration (Table 5.1)."""

    name: Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
    base: tuple[float, float]  # m, on the ground plane, under the pan axis
    yaw_deg: float  # heading of pan zero
    height: PositiveFloat = 2.5  # H, m
    offset: NonNegFloat  # D, m
    optical: tuple[float, float, float]  # (x_off, y_off, z_off), m
    focal: PositiveFloat  # λ, m
    sensor: tuple[PositiveFloat, PositiveFloat] = (0.0032, 0.0024)  # 1/4" CCD, m
    # The patrolled pan-tilt rectangle Z_i (deg); None: the box of the pan-tilts that
    # centre a point of the search space X, grown by half the field of view.
    pan_range_deg: tuple[float, float] | None = None
    tilt_range_deg: tuple[float, float] | None = None


# Table 5.1; the placement (2 m outside X, west and south of it) is ours (docs/auropas.md).
CAM1 = RigSection(
    name="cam1",
    base=(-3.2, 0.0),
    yaw_deg=0.0,
    offset=0.124,
    optical=(0.1485, -0.0275, 0.02),
    focal=0.0297,
)
CAM2 = RigSection(
    name="cam2",
    base=(0.0, -2.875),
    yaw_deg=90.0,
    offset=0.125,
    optical=(-0.01, 0.0437, 0.0917),
    focal=0.0448,
)


class PTZImageSection(Strict):
    width: Annotated[int, Field(ge=16, le=2048)] = 320
    height: Annotated[int, Field(ge=16, le=2048)] = 240
    fps: PositiveFloat = 4.0  # the thesis gives none: enough for a 1°/s camera (docs)
    # -- the video path to the PC (rcsim/devices/imaging.py); each off at its default
    blur_px: Annotated[float, Field(ge=0, le=5)] = 0.0  # σ of the point spread, px
    noise_dn: Annotated[float, Field(ge=0, le=50)] = 0.0  # σ, 8-bit DN
    stream: Literal["rgb", "mjpeg"] = "rgb"  # mjpeg: an IP video encoder's compression
    jpeg_quality: Annotated[int, Field(ge=1, le=100)] = 90  # stream: mjpeg


class EncoderSection(Strict):
    """The pan-tilt read-out through the serial link (§5.3.2)."""

    period: PositiveFloat = 0.25  # T_m, s
    latency: NonNegFloat = 0.07  # s, read-out of the angle encoders
    resolution_deg: PositiveFloat = 0.01  # quantisation of the read-out: a guess
    # σ of the instant the encoders are latched at, about its nominal one: the request
    # leaves on the PC's timer (s)
    latency_jitter: Annotated[float, Field(ge=0, le=0.05)] = 0.0
    drop_probability: Annotated[float, Field(ge=0, lt=1)] = 0.0  # a read-out never arriving


class RigErrorSection(Strict):
    """What the true rigs do that the calibrated model (Table 5.1) does not (issue 34,
    part 3). Each is off at its default; the `lab` profile's values and their sources:
    scenarios/profiles/auropas_lab.yaml. A rig's pose errors are drawn once a run from
    the seed (Monte Carlo validation)."""

    # §5.3.2: the lab maps a ground point to the pan-tilt that centres it through a
    # look-up table on the pan-tilt grid (grid.pan_tilt), "the main source of errors"
    lookup: bool = False
    # How many times finer than grid.pan_tilt the table is on each axis, drawn
    # log-uniformly in this range a run and a rig (the thesis does not give it)
    lookup_refine: tuple[
        Annotated[float, Field(ge=1, le=64)], Annotated[float, Field(ge=1, le=64)]
    ] = (1.0, 1.0)
    base_std_m: Annotated[float, Field(ge=0, le=0.2)] = 0.0  # σ of x, y and H each
    yaw_std_deg: Annotated[float, Field(ge=0, le=5)] = 0.0  # σ of pan zero's heading
    level_std_deg: Annotated[float, Field(ge=0, le=5)] = 0.0  # σ of the base's roll, pitch
    tilt_zero_std_deg: Annotated[float, Field(ge=0, le=5)] = 0.0  # σ of the tilt encoder's 0
    # The gears' play (pan, tilt), deg: the encoders read the motor side, the view turns
    # with the output side
    backlash_deg: tuple[
        Annotated[float, Field(ge=0, le=5)], Annotated[float, Field(ge=0, le=5)]
    ] = (0.0, 0.0)


class PTZMPCSection(Strict):
    """(5.5) in degrees, the thesis' values."""

    horizon: Annotated[int, Field(ge=1, le=100)] = 10
    Q: tuple[PositiveFloat, PositiveFloat] = (1.0, 1.0)
    R: tuple[PositiveFloat, PositiveFloat] = (0.6, 0.8)
    sigma: PositiveFloat = 500.0
    rho: PositiveFloat = 1.0
    b_pan: PositiveFloat = 0.5
    b_tilt: PositiveFloat = 0.3
    rate: PositiveFloat = 1.2  # c = 0.3 / T_m, deg/s a step
    v_max: PositiveFloat = 1.0  # deg/s, smooth images


_SLP = SLPConfig()


class SLPSection(Strict):
    """Alg. 5.1 (§5.4.2): Algorithm 3.1 on the pan-tilt rectangle."""

    # The values: controllers/ptz/patrol.py SLPConfig, their one source.
    speed_deg_s: PositiveFloat = _SLP.speed_deg_s  # v̄ as printed
    g1: NonNegFloat = _SLP.g1
    g2: float = _SLP.g2
    delta: PositiveFloat = _SLP.delta
    border_deg: PositiveFloat = _SLP.border_deg  # d1 of (3.43): the border ramp's width
    burn_in: Annotated[int, Field(ge=0)] = _SLP.burn_in
    # The thesis generates the reference offline, the run's whole trajectory before it
    # starts; online advances the chain a step per T_m. The chain does not depend on the
    # camera, so both give the same references.
    offline: bool = _SLP.offline


class GridSection(Strict):
    ground: tuple[Annotated[int, Field(ge=2)], Annotated[int, Field(ge=2)]] = (470, 470)
    pan_tilt: tuple[Annotated[int, Field(ge=2)], Annotated[int, Field(ge=2)]] = (60, 45)
    # The LP (5.2) is solved on this coarser ground grid (HiGHS' interior point: ~7 s at
    # 94² here, far longer at 470²); its maps are then scored on the fine grid like the
    # propensity maps.
    lp_ground: tuple[Annotated[int, Field(ge=2)], Annotated[int, Field(ge=2)]] = (64, 64)


class ImportanceSection(Strict):
    """Fig. 5.5 analog: a floor importance and squares (x, y, half side, importance).

    The designer's map, not the truth (as the thesis' "does not represent perfect
    knowledge about the robots' goals"): near the likelier way-points, 10–20 cm off them,
    larger than a robot, one way-point left out."""

    floor: Unit = 0.2
    squares: list[tuple[float, float, PositiveFloat, Unit]] = [
        (-0.7, 0.45, 0.2, 1.0),
        (0.65, -0.45, 0.2, 1.0),
        (0.1, -0.1, 0.25, 0.6),
        (0.6, 0.6, 0.15, 0.4),
    ]


class EvaderSection(Strict):
    """The evaders' way-points (x, y, likelihood) and speed (§5.4.1)."""

    waypoints: list[tuple[float, float, NonNegFloat]] = [
        (-0.8, 0.55, 3.0),
        (0.8, -0.55, 3.0),
        (0.0, 0.0, 2.0),
        (0.8, 0.55, 1.0),
        (-0.8, -0.55, 1.0),
        (-0.2, 0.6, 1.0),
    ]
    step: PositiveFloat = 0.2  # m a T_nav along the line
    clearance: NonNegFloat = 0.12  # m: the random walk's, between robots' tracks
    # The smart evader (§5.4.3's open question): it sees where the cameras look and
    # where an RLP camera heads, and keeps this far outside those views.
    smart: bool = False
    smart_margin: NonNegFloat = 0.1  # m
    # A smart evader must still reach its way-points: waiting on the cameras longer than
    # this, it goes on anyway (heeding only robots) until it arrives. 10 s: an RLP camera
    # moves on to its next target within a few seconds; a static one never does.
    max_wait: PositiveFloat = 10.0  # s


class TrackSection(Strict):
    """The tracking check (Table 5.2): every rig's image centre led along a ground path."""

    path: Literal["straight", "curved", "edged"]
    speed: PositiveFloat = TrackConfig.speed  # m/s on the ground: ~0.5 deg/s, within 1 deg/s
    # window: the path's next N points on its clock; setpoints: the thesis' test in our
    # reading (controllers/ptz/patrol.py TrackSetpoints), points `spacing` m apart
    feed: Literal["window", "setpoints"] = TrackConfig.feed
    spacing: Annotated[float, Field(gt=0, le=0.2)] = TrackConfig.spacing


class CooperationSection(Strict):
    """The cameras exchange their states and coordinate (issue 34, part 5;
    controllers/ptz/cooperation.py): RLP draws a target the others are not heading for,
    SLP discounts what the others see. Each camera knows the others' last read-outs and
    where they head, `latency_s` after the exchange leaves."""

    enabled: bool = False
    # Both rigs are served by one surveillance PC (§5.3.1), but a camera's programme
    # that coordinates with another over its middleware: 0.1 s, a guess (0-0.25 s)
    latency_s: Annotated[float, Field(ge=0, le=5)] = 0.1
    # SLP: how long what another camera looked at stays discounted (s; 0: its current view
    # only): the time an evader needs to cross a view, ~0.3 m at 6.4 cm/s
    memory_s: Annotated[float, Field(ge=0, le=600)] = 5.0


class AuropasRemote(RobotRemote):
    """AuRoPaS' roles in processes of their own (rcsim/remote.py): the robots' pose
    estimator, and a rig's patrol strategy by rig name (one process a rig: each serves
    one object; give each its own `key`)."""

    patrol: dict[str, RemoteLink] = {}


class AuropasScenario(RobotScenario):
    """AuRoPaS (thesis Ch. 5): two PTZ rigs patrol the robot platform, e-pucks evade."""

    testbed: Literal["auropas"]  # type: ignore[assignment]
    planner: Literal["waypoints"] = "waypoints"  # type: ignore[assignment]
    random_walk: RandomWalkSection | None = None  # type: ignore[assignment]
    # A shipped patrol, or a user's class (role PatrolStrategy, rcsim/user_code.py).
    strategy: Literal["rlp", "slp", "static", "track"] | UserClass
    track: TrackSection | None = None
    rigs: list[RigSection] = Field(default=[CAM1, CAM2], min_length=1)
    ptz_image: PTZImageSection = PTZImageSection()
    encoder: EncoderSection = EncoderSection()
    rig_errors: RigErrorSection = RigErrorSection()
    cooperation: CooperationSection = CooperationSection()
    mpc: PTZMPCSection = PTZMPCSection()
    slp: SLPSection = SLPSection()
    grid: GridSection = GridSection()
    importance: ImportanceSection = ImportanceSection()
    evaders: EvaderSection = EvaderSection()
    remote: AuropasRemote = AuropasRemote()  # type: ignore[assignment]
    # Layout k of the family drawn by the rule of rcsim/beds/auropas/layouts.py: it sets
    # evaders.waypoints and the importance map (issue 34, part 1; `with_layout`). None:
    # the sections' own.
    layout: Annotated[int, Field(ge=0)] | None = None

    @model_validator(mode="after")
    def _names(self) -> AuropasScenario:
        names = [r.name for r in self.rigs]
        if len(set(names)) != len(names):
            raise ValueError("rigs: names must differ")
        if self.remote.planner is not None:
            raise ValueError("remote.planner: AuRoPaS' robots are evaders with no planner role")
        for name in self.remote.patrol:
            if name not in names:
                raise ValueError(f"remote.patrol.{name}: no rig of that name (rigs: {names})")
        keys = [link.key for link in self.remote.patrol.values()]
        if len(set(keys)) != len(keys):
            raise ValueError("remote.patrol: each rig's link needs its own key")
        if (self.strategy == "track") != (self.track is not None):
            raise ValueError("track: the section goes with strategy: track, and only with it")
        if self.cooperation.enabled and self.strategy not in ("rlp", "slp"):
            raise ValueError("cooperation.enabled: only the shipped rlp and slp cooperate")
        if self.cooperation.enabled and self.remote.patrol:
            raise ValueError("cooperation.enabled: not with remote.patrol (the peer is in-process)")
        return self

    def check(self, source: str) -> None:
        check_user_classes(source, [(self.strategy, "patrol", "strategy")])
        super().check(source)
        from rcsim.world import platform_geometry

        plat = platform_geometry()
        hx, hy = plat.half_size
        sx, sy = plat.search_half_size
        wp = self.evaders.waypoints
        if sum(1 for *_, p in wp if p > 0) < 2:
            raise ScenarioError(  # an evader walks from one way-point to another
                f"{source}: evaders.waypoints: {len(wp)} way-point(s), "
                f"{sum(1 for *_, p in wp if p > 0)} with a positive likelihood; an evader "
                f"needs two or more to walk between"
            )
        for i, (x, y, _) in enumerate(wp):
            if abs(x) > sx or abs(y) > sy:
                raise ScenarioError(
                    f"{source}: evaders.waypoints[{i}]: ({x}, {y}) lies off the search space"
                )
        for i, (x, y, half, _) in enumerate(self.importance.squares):
            if abs(x) + half > hx or abs(y) + half > hy:
                raise ScenarioError(
                    f"{source}: importance.squares[{i}]: the square leaves the platform"
                )
        for i, rig in enumerate(self.rigs):
            if abs(rig.base[0]) <= hx and abs(rig.base[1]) <= hy:
                raise ScenarioError(f"{source}: rigs[{i}].base: {rig.base} is on the platform")
            if rig.tilt_range_deg is not None:
                lo, hi = rig.tilt_range_deg
                vfov = math.degrees(2 * math.atan(rig.sensor[1] / (2 * rig.focal)))
                if lo - vfov / 2 <= 0 or hi <= lo or hi > 90:
                    raise ScenarioError(
                        f"{source}: rigs[{i}].tilt_range_deg: ({lo}, {hi}) looks at or above "
                        f"the horizon (the view's upper edge is {vfov / 2:.2f} deg above its "
                        "centre) or is not an increasing range within 90 deg"
                    )
            if rig.pan_range_deg is not None and rig.pan_range_deg[1] <= rig.pan_range_deg[0]:
                raise ScenarioError(f"{source}: rigs[{i}].pan_range_deg: not increasing")
        if self.encoder.latency >= self.encoder.period:
            raise ScenarioError(f"{source}: encoder.latency: must be below encoder.period")


def with_layout(data: dict, source: str) -> dict:
    """A scenario's mapping with its `layout`'s way-points and importance map filled in
    (before validation, as a profile is)."""
    k = data.get("layout")
    if not isinstance(k, int) or isinstance(k, bool) or k < 0:
        return data  # None, or the schema's to refuse
    evaders, importance = data.get("evaders") or {}, data.get("importance") or {}
    given = ["evaders.waypoints"] if "waypoints" in evaders else []
    given += [f"importance.{key}" for key in ("squares", "floor") if key in importance]
    if given:
        raise ScenarioError(
            f"{source}: layout: a drawn layout sets {', '.join(given)}; give one or the other"
        )
    from rcsim.beds.auropas.layouts import draw_layout
    from rcsim.world import platform_geometry

    drawn = draw_layout(k, platform_geometry().search_half_size)
    return dict(
        data,
        evaders=dict(evaders, waypoints=drawn["waypoints"]),
        importance=dict(importance, squares=drawn["squares"], floor=drawn["floor"]),
    )
