"""The helicopter plant on MuJoCo, its links, and its identification (issue 3)."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from rcsim.config import as_config
from rcsim.config.heli import LinkSection, ViconSection
from rcsim.devices.helicopter import HelicopterPlant
from rcsim.devices.links import Dsm2Config, Dsm2Link, Vicon, ViconConfig
from rcsim.identify import identify
from rcsim.paths import model_file
from rcsim.world import heli_plant_values


def link_config(cls, section, exclude=()):
    """A device config from a scenario section: the scenario holds the values."""
    return as_config(section, cls, exclude)


def hovering(z=1.2):
    model = mujoco.MjModel.from_xml_path(str(model_file("mcx2/scene.xml")))
    data = mujoco.MjData(model)
    plant = HelicopterPlant(model)
    data.qpos[:7] = (0, 0, z, 1, 0, 0, 0)
    plant.reset(plant.mass * plant.gravity)
    mujoco.mj_forward(model, data)
    return model, data, plant


def fly(model, data, plant, u, seconds):
    dt = model.opt.timestep
    trace = []
    for _ in range(round(seconds / dt)):
        plant.apply(data, u, dt)
        mujoco.mj_step(model, data)
        trace.append(data.qpos[:3].copy())
    return np.array(trace)


def test_hover_input_holds_altitude_within_1_cm_for_5_s():
    model, data, plant = hovering()
    assert plant.p.hover_uz == pytest.approx(0.551, abs=1e-3)
    z = fly(model, data, plant, [0.0, 0.0, plant.p.hover_uz, 0.0], 5.0)[:, 2]
    assert np.max(np.abs(z - 1.2)) < 0.01


def test_forward_stick_gives_the_model_s_terminal_speed():
    """(6.5) at steady state: ẋ_B = −b_x u_x / k_x (1.77 m/s for u_x = 0.05), reached with
    the drag's time constant −1/k_x = 2 s; tilted, the helicopter sinks slowly."""
    model, data, plant = hovering(z=2.0)
    fly(model, data, plant, [0.05, 0.0, plant.p.hover_uz, 0.0], 6.0)
    expected = -plant.p.bx * 0.05 / plant.p.kx * (1 - math.exp(plant.p.kx * 6.0))
    assert data.qvel[0] == pytest.approx(expected, rel=0.05)
    assert data.qpos[2] > 0.5  # still in the air
    pitch = math.asin(2 * (data.qpos[3] * data.qpos[5] - data.qpos[6] * data.qpos[4]))
    assert pitch > 0.0  # the plant tilts although the MPC's model has no pitch


def test_yaw_stick_gives_the_gyro_s_steady_rate():
    model, data, plant = hovering()
    fly(model, data, plant, [0.0, 0.0, plant.p.hover_uz, 0.1], 2.0)
    assert data.qvel[5] == pytest.approx(-plant.p.bpsi * 0.1 / plant.p.kpsi, rel=0.05)


def test_identification_recovers_the_plant_gains_within_10_percent():
    model, _, plant = hovering()
    fit = identify(model)
    truth = plant.p.gains()
    for k, v in truth.items():
        assert fit[k] == pytest.approx(v, rel=0.1), k


def test_dsm2_quantises_holds_on_drops_and_clips():
    link = Dsm2Link(
        link_config(Dsm2Config, LinkSection(drop_probability=0.5), ("phase",)),
        np.random.default_rng(0),
    )
    u = np.array([0.1234567, -2.0, 0.551, 0.39])
    got = [link.send(u) for _ in range(200)]
    assert 60 < link.dropped < 140
    q = link.quantise(u)
    assert q[1] == -1.0 and abs(q[0] - u[0]) <= 2.0 / 1023 / 2 + 1e-12
    assert all(np.array_equal(g, q) for g in got[next(i for i, g in enumerate(got) if g.any()) :])


def test_vicon_delivers_noisy_poses_after_its_latency():
    vicon = Vicon(link_config(ViconConfig, ViconSection(latency=0.02)), np.random.default_rng(1))
    assert vicon.receive(0.0) is None
    poses = []
    for k in range(500):
        t = k * 0.02
        vicon.capture(t, np.array([1.0, 2.0, 3.0, 0.5]))
        got = vicon.receive(t)
        if k == 0:
            assert got is None  # not yet delivered
        elif got is not None:
            assert got[0] == pytest.approx(t - 0.02)  # the frame's exposure time travels with it
            poses.append(got[1])
    poses = np.array(poses)
    assert np.std(poses[:, 0]) == pytest.approx(0.0005, rel=0.15)
    assert np.mean(poses[:, 3]) == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(ValueError, match="240"):
        Vicon(
            ViconConfig(**{**ViconSection().model_dump(), "rate": 500.0}), np.random.default_rng(0)
        )


def test_the_plant_section_flies_another_airframe_than_the_model_file():
    """15 % more mass, the same rotors: the hover stick lifts less (g_bz × m0 / m), the
    plant reports it, and both MPCs' z integrators hold the hover; the thesis' LTV design,
    whose z has no integrator (Fig. 6.6, red), sags (19 cm: the issue's figure)."""
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    def hover(name, controller=None, **plant):
        s = load_scenario(name, {"duration": 20.0, "plant": plant, "controller": controller or {}})
        return build_bed(s).run(progress=False)

    heavy = hover("heli_hover_lti", mass=0.0322)
    flown = heavy["plant"]["mcx2"]
    assert flown["mass"] == 0.0322 and flown["gain_bz"] == pytest.approx(17.8 / 1.15, rel=1e-4)
    assert heavy["rms_cm"]["z"] < 2.0  # the integrator takes the 15 % out
    held = hover("heli_hover_ltv", mass=0.0322)
    assert held["rms_cm"]["z"] < 2.0
    # The offset the integrators found: 15 % more thrust than the model's hover stick.
    assert held["offset_estimate"]["input"][2] == pytest.approx(0.15 * 0.55, rel=0.1)
    thesis = {"ltv_weights": {"Q": [50, 50, 5, 10, 3, 3, 1, 2, 15, 15, 0], "R": [2, 2, 2, 2]}}
    sag = hover("heli_hover_ltv", thesis, mass=0.0322)
    assert sag["rms_cm"]["z"] > 10.0  # no offset-free action in z
    same = hover("heli_hover_lti", gain_bz=17.8 * 0.8)
    assert (
        same["plant"]["mcx2"]["gain_bz"] == pytest.approx(14.24)
        and same["plant"]["mcx2"]["mass"] == 0.028
    )


def test_the_plant_spread_is_drawn_per_seed_and_per_helicopter():
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    spread = {"randomise": {"mass": 0.05, "gains": 0.05, "motor_lag": 0.1}}
    a, b = (build_bed(load_scenario("heli_formation", {"plant": spread})) for _ in range(2))
    c = build_bed(load_scenario("heli_formation", {"plant": spread, "seed": 1}))
    assert a.plants == b.plants and a.plants != c.plants
    assert a.plants[0] != a.plants[1]  # each airframe its own
    m = a.model
    assert m.body("h2/mcx2").mass[0] == pytest.approx(a.plants[1]["mass"])
    assert m.numeric("h2/motor_lag").data[0] == pytest.approx(a.plants[1]["motor_lag"])
    assert a.craft[1].plant.p.motor_lag == pytest.approx(a.plants[1]["motor_lag"])
    masses = [p["mass"] for p in a.plants]
    assert all(0.8 * 0.028 < x < 1.2 * 0.028 for x in masses) and len(set(masses)) == 3


def test_the_thesis_18_ms_at_n_110_delays_each_command_a_frame():
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    pc = {"model": "lab", "lab": {"flight_controller": {"mean_ms": 18.0}}}
    s = build_bed(load_scenario("heli_hover_lti", {"duration": 12.0, "compute": pc})).run(
        progress=False
    )
    (lab,) = s["compute"]["roles"]
    assert lab["late_results"] == 0 and lab["skipped_requests"] == 0
    assert lab["frames_from_plan"] == 1  # the first frame only: every later one is a solve's
    assert lab["compute_ms"]["mean"] == pytest.approx(18.0)
    # A pose in at 10 ms, its command ready at 28 ms, on the 32-ms frame: 22 ms old, more
    # than a period, on every frame but the first (12 ms, the run's start)
    assert lab["longest_staleness_ms"] == pytest.approx(22.0, abs=0.01)
    assert lab["stale_frames"] == lab["frames"] - 1 and lab["failsafe_events"] == 0
    assert s["rms_cm"]["x"] < 2.0 and s["status"] == "completed"


def test_vicon_dropouts_jitter_and_outliers_are_flown_through_and_counted():
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    vicon = {"dropout_probability": 0.2, "latency_jitter": 0.002, "outlier_probability": 0.01,
             "outlier_m": 0.05}  # fmt: skip

    def fly(**estimator):
        over = {"duration": 20.0, "vicon": vicon, "estimator": estimator}
        return build_bed(load_scenario("heli_hover_lti", over)).run(progress=False)

    s = fly()
    v = s["vicon"]
    assert v["sent"] == 1001 and 150 < v["dropped"] < 250 and 3 <= v["outliers"] <= 20
    assert 10.0 < v["latency_ms"]["mean"] < 11.0 and v["latency_ms"]["max"] > 13.0
    # The filter predicts over a lost frame's gap; the PC solves only on a new pose.
    assert s["timing"]["solver_ms"]["n"] < 1001 - 150
    assert s["status"] == "completed" and s["poses_rejected"] == 0
    assert max(s["rms_cm"].values()) > 2.0  # each 5-cm outlier kicks the filter's velocity
    gated = fly(outlier_gate=6.0)  # a pose 6 σ off is left out (one frame at most)
    assert gated["status"] == "completed" and max(gated["rms_cm"].values()) < 1.5
    assert v["outliers"] <= gated["poses_rejected"]  # the outliers, and a few real moves


def _plant_with(model, **values):
    import dataclasses

    plant = HelicopterPlant(model)
    plant.p = dataclasses.replace(plant.p, **values)
    plant.reset(plant.mass * plant.gravity)  # its rotors spinning at hover, as `hovering`'s
    return plant


def test_a_turned_cyclic_couples_forward_stick_into_sideways_flight():
    """`cyclic_phase`: the disc tilts that far off the axis the stick asks, so a forward
    stick pushes the helicopter off to its left by the phase (an off-axis coupling)."""
    phase = 0.35
    model, data, _ = hovering(z=2.0)
    plant = _plant_with(model, cyclic_phase=phase)
    fly(model, data, plant, [0.05, 0.0, plant.p.hover_uz, 0.0], 0.5)
    vx, vy = data.qvel[0], data.qvel[1]  # before the drag (2 s, and k_x ≠ k_y) matters
    assert math.atan2(vy, vx) == pytest.approx(phase, abs=0.03)
    model, data, _ = hovering(z=2.0)
    fly(model, data, _plant_with(model), [0.05, 0.0, plant.p.hover_uz, 0.0], 0.5)
    assert abs(data.qvel[1]) < 0.01 * data.qvel[0]  # none without it


def test_ground_effect_lifts_a_hover_near_the_floor_and_not_at_a_metre():
    model, data, _ = hovering(z=0.15)
    plant = _plant_with(model, ground_effect=True)
    r = plant.p.rotor_radius
    assert plant.ground_effect(2 * r - plant.p.rotor_height) == pytest.approx(1 / (1 - 1 / 64))
    assert plant.ground_effect(1.0) == pytest.approx(1.0, abs=1e-3)
    plant.reset(plant.mass * plant.gravity)
    z = fly(model, data, plant, [0.0, 0.0, plant.p.hover_uz, 0.0], 1.0)[:, 2]
    assert z[-1] > 0.15 + 0.01  # the hover stick lifts it off the cushion
    model, data, _ = hovering(z=1.2)
    plant = _plant_with(model, ground_effect=True)
    plant.reset(plant.mass * plant.gravity)
    z = fly(model, data, plant, [0.0, 0.0, plant.p.hover_uz, 0.0], 1.0)[:, 2]
    assert abs(z[-1] - 1.2) < 0.005


def test_the_battery_sags_and_backward_flight_has_its_own_gain():
    model, data, _ = hovering(z=1.5)
    plant = _plant_with(model, battery_sag=0.06)
    plant.reset(plant.mass * plant.gravity)
    fly(model, data, plant, [0.0, 0.0, plant.p.hover_uz, 0.0], 30.0)
    # Half a minute at 6 % a minute: the same stick gives 3 % less thrust.
    assert plant.thrust == pytest.approx(0.97 * plant.mass * plant.gravity, rel=2e-3)
    speeds = {}
    for u in (0.05, -0.05):
        model, data, _ = hovering(z=2.0)
        plant = _plant_with(model, bx_backward=0.5 * 17.7)
        plant.reset(plant.mass * plant.gravity)
        fly(model, data, plant, [u, 0.0, plant.p.hover_uz, 0.0], 6.0)
        speeds[u] = data.qvel[0]
    assert speeds[-0.05] == pytest.approx(-0.5 * speeds[0.05], rel=0.05)


MODEL = heli_plant_values()  # the model file's airframe, the MPC's model
NOMINAL_GAINS = {k: MODEL[k] for k in ("gain_bx", "gain_bx_backward", "gain_by", "gain_bz",
                                       "gain_bpsi")}  # fmt: skip


@pytest.mark.parametrize(
    ("scenario", "duration"), [("heli_hover_ltv", 20.0), ("heli_circle_ltv", 26.0),
                               ("heli_hover_lti", 20.0)]
)  # fmt: skip
@pytest.mark.parametrize(
    "plant",
    [{"mass": MODEL["mass"] * 1.15}, {"mass": MODEL["mass"] * 0.85},
     {k: 0.8 * v for k, v in NOMINAL_GAINS.items()},
     {k: 1.2 * v for k, v in NOMINAL_GAINS.items()}],
    ids=["mass+15%", "mass-15%", "gains-20%", "gains+20%"],
)  # fmt: skip
def test_the_mpc_holds_a_mismatched_plant_within_2_cm_and_5_degrees(scenario, duration, plant):
    """Issue 11's bounds: mass ±15 % or every gain ±20 % against the model the MPC uses,
    hover and circle within 2 cm RMS in each axis and the heading within 5° (the integrators
    take the offsets; docs/heli.md's mismatch table). The thesis' LTV weights fail two of
    them (a 19-cm sag; a ±60° swing at +20 % gains: test above, docs)."""
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    summary = build_bed(load_scenario(scenario, {"plant": plant})).run(duration, progress=False)
    assert summary["status"] == "completed"
    assert max(summary["rms_cm"].values()) < 2.0, summary["rms_cm"]
    assert np.degrees(summary["rms_yaw_rad"]) < 5.0


def test_the_cyclic_servos_dead_band_holds_small_changes():
    """A servo moves only once its command leaves the dead band around where it stands:
    ±0.4 % of the stick from rest moves nothing (a 1 % band), 2 % moves it by 1.5 %."""
    model, data, plant = hovering()
    plant.p = replace(plant.p, servo_backlash=0.01)
    hover = plant.p.hover_uz
    fly(model, data, plant, [0.004, -0.004, hover, 0.0], 0.5)
    assert plant.swash == (0.0, 0.0)
    trace = fly(model, data, plant, [0.02, 0.0, hover, 0.0], 1.0)
    assert plant.swash[0] == pytest.approx(0.015) and plant.swash[1] == 0.0
    assert trace[-1, 0] - trace[0, 0] > 0.01  # and the helicopter flies forward on it
    fly(model, data, plant, [0.012, 0.0, hover, 0.0], 0.1)  # back inside the band: held
    assert plant.swash[0] == pytest.approx(0.015)
