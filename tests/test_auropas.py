"""The AuRoPaS bed end to end: real renders of the PTZ cameras, detections, bad input."""

import json

import numpy as np
import pytest
import yaml

from rcsim.beds import build_bed
from rcsim.cli import main
from rcsim.config import ScenarioError, load_scenario, parse_scenario, read_yaml


def crossing(tmp_path, duration: float) -> dict:
    """One evader driving east along y = 0 from x = −0.6 to 0.6 and back, through the view
    of one rig held on the platform's centre."""
    _, data = read_yaml("ptz_patrol_static")
    data.update(
        name="crossing",
        duration=duration,
        robots={"count": 1, "start": [[-0.6, 0.0, 0.0]]},
        rigs=[_cam1()],
        importance={"floor": 0.2, "squares": [[0.0, 0.0, 0.2, 1.0]]},
        evaders={"waypoints": [[-0.6, 0.0, 1.0], [0.6, 0.0, 1.0]]},
        grid={"ground": [120, 90], "pan_tilt": [20, 15], "lp_ground": [24, 18]},
    )
    return parse_scenario(data)


def _cam1() -> dict:
    return load_scenario("ptz_patrol_static").rigs[0].model_dump(mode="json")


def test_an_evader_crossing_a_held_view_is_detected_exactly_once_on_real_renders(tmp_path):
    s = crossing(tmp_path, 20.0)
    bed = build_bed(s)
    summary = bed.run(progress=False)
    cam = summary["cameras"]["cam1"]
    assert summary["status"] == "completed", summary["error"]
    # At 6.4 cm/s the evader is in the view from about 5 s to 12.5 s and reaches the far
    # way-point at about 19 s: one event, seen in many frames.
    assert cam["detection_events"] == 1
    seen = np.array(bed.rigs[0].seen)
    truth = np.array(bed.rigs[0].truth_seen)
    assert 10 < seen.sum() < len(seen) and truth.sum() > 10
    assert cam["detector_vs_truth_frames_equal"] > 0.95
    # Held still: the camera sits on the centre's pan-tilt within the MPC's box.
    assert cam["pan_tilt_reference_error_deg"]["max"] < 0.6
    assert cam["mpc_fallbacks"] == 0


def test_back_and_forth_is_two_events(tmp_path):
    bed = build_bed(crossing(tmp_path, 45.0))  # through the view and back: 5-12 s, 26-34 s
    assert bed.run(progress=False)["cameras"]["cam1"]["detection_events"] == 2


def test_patrol_run_writes_its_figures_and_recording(tmp_path):
    out = tmp_path / "rlp"
    assert main(["run", "ptz_patrol_rlp", "--duration", "20", "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["testbed"] == "auropas" and s["strategy"] == "rlp"
    assert set(s["cameras"]) == {"cam1", "cam2"}
    for cam in s["cameras"].values():
        assert cam["frames"] == 81 and cam["mpc_fallbacks"] == 0
        assert cam["patrol_range_deg"]["tilt"][0] > 0  # never above the horizon
    d = s["coverage_distance"]["lp_grid"]
    assert d["lp"] <= d["propensity"] + 1e-9  # the LP is optimal on its grid
    from rcsim.record import recorded_entities

    entities = recorded_entities(out / "recording.rrd")
    for e in ("/world/ptz/cam1/footprint", "/ptz/cam2/detections", "/maps/guidance_cam1"):
        assert e in entities


RIG = {
    "name": "r",
    "base": [-3.2, 0.0],
    "yaw_deg": 0,
    "offset": 0.1,
    "optical": [0, 0, 0],
    "focal": 0.03,
}
WAYPOINTS_OFF = {"waypoints": [[2.0, 0.0, 1.0], [0.0, 0.0, 1.0]]}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"evaders": WAYPOINTS_OFF}, r"evaders\.waypoints\[0\]: .* off the search space"),
        ({"evaders": {"waypoints": []}}, r"evaders\.waypoints: 0 way-point\(s\), 0 with"),
        ({"evaders": {"waypoints": [[0.0, 0.0, 1.0]]}}, r"evaders\.waypoints: 1 way-point"),
        (
            {"evaders": {"waypoints": [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]]}},
            r"evaders\.waypoints: 2 way-point\(s\), 0 with a positive likelihood",
        ),
        ({"importance": {"squares": [[0.0, 0.0, 0.1, 5.0]]}}, r"importance\.squares\[0\]\[3\]"),
        ({"rigs": [{**RIG, "base": [0.5, 0.5]}]}, r"rigs\[0\]\.base: .* on the platform"),
        ({"rigs": [{**RIG, "tilt_range_deg": [1.0, 40.0]}]}, r"tilt_range_deg: .*horizon"),
        ({"mpc": {"horizon": 0}}, r"mpc\.horizon: Input should be greater than or equal to 1"),
    ],
)
def test_bad_auropas_input_names_the_field(change, message):
    _, data = read_yaml("ptz_patrol_rlp")
    data.update(change)
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(data)


def test_the_shipped_patrols_differ_only_in_strategy():
    a, b = (yaml.safe_load(load_scenario(n).model_dump_json()) for n in
            ("ptz_patrol_rlp", "ptz_patrol_slp"))  # fmt: skip
    diff = {k for k in a if a[k] != b[k]}
    assert diff == {"name", "description", "strategy"}


def test_tracking_a_curved_path_keeps_the_image_centre_on_it():
    s = load_scenario("ptz_track_curved").model_copy(update={"duration": 30.0})
    r = build_bed(s).run(progress=False)
    for cam in r["cameras"].values():
        t = cam["tracking"]
        assert t["pan_tilt_error_deg"]["n"] > 50
        # The MPC sees the path ahead: within its box (0.5 deg, 0.3 deg) and a few cm.
        assert 0 < t["pan_tilt_error_deg"]["max"] < 0.3
        assert 0 < t["ground_error_cm"]["mean"] < 2.0


def test_a_smart_evader_keeps_out_of_the_held_view(tmp_path):
    """The crossing of the first test, with an evader that sees where the camera looks:
    it steers around the view instead of through it."""
    s = crossing(tmp_path, 20.0)
    s = s.model_copy(update={"evaders": s.evaders.model_copy(update={"smart": True})})
    bed = build_bed(s)
    r = bed.run(progress=False)
    assert r["cameras"]["cam1"]["detection_events"] == 0
    assert sum(bed.rigs[0].truth_seen) == 0
    x = bed.world.poses()[0, 0]
    assert x > -0.55  # it did move on, not just stand


@pytest.mark.parametrize(("max_wait", "arrives"), [(10.0, True), (1e6, False)])
def test_a_smart_evader_whose_way_point_is_watched_waits_its_stated_time_then_goes(
    tmp_path, max_wait, arrives
):
    """Its way-point at the held view's centre: the view keeps it off its way, and after
    `evaders.max_wait` it goes in anyway (seen) and arrives; with no limit it never does."""
    s = crossing(tmp_path, 40.0)
    wps = [(-0.6, 0.0, 1.0), (0.0, 0.0, 1.0)]
    e = s.evaders.model_copy(update={"smart": True, "max_wait": max_wait, "waypoints": wps})
    bed = build_bed(s.model_copy(update={"evaders": e}))
    r = bed.run(progress=False)
    assert r["status"] == "completed", r["error"]
    assert bed.planners[0].waited >= 3 or r["evader_gave_up_waiting"] >= 1  # held off
    # its first "arrival" is at its start, way-point 0
    reached = bool(np.hypot(*bed.world.poses()[0, :2]) < 0.1 or r["evader_arrivals"] >= 2)
    assert reached is arrives
    assert (r["evader_gave_up_waiting"] >= 1) is arrives
    assert (r["cameras"]["cam1"]["detection_events"] >= 1) is arrives
    if arrives:
        assert r["detections_per_arrival"] > 0 and r["evader_arrivals_per_hour"] > 0


def test_the_viewer_scene_places_the_rigs_where_the_scenario_does():
    import math

    import mujoco

    from rcsim.config.auropas import CAM1, CAM2
    from rcsim.paths import model_file

    m = mujoco.MjModel.from_xml_path(str(model_file("auropas/scene.xml")))
    for rig in (CAM1, CAM2):
        body = m.body(f"{rig.name}_mount")
        assert np.allclose(body.pos[:2], rig.base)
        w, z = body.quat[0], body.quat[3]
        assert math.degrees(2 * math.atan2(z, w)) == pytest.approx(rig.yaw_deg, abs=1e-4)
        tilt_axis = m.body(f"{rig.name}/pan").pos[2]
        assert tilt_axis == pytest.approx(rig.height)


def test_slp_offline_and_online_give_the_same_patrol():
    s = load_scenario("ptz_patrol_slp").model_copy(update={"duration": 10.0})
    online = s.model_copy(update={"slp": s.slp.model_copy(update={"offline": False})})
    a, b = build_bed(s).run(progress=False), build_bed(online).run(progress=False)
    a.pop("timing"), b.pop("timing")
    assert a == b and a["cameras"]["cam1"]["frames"] == 41
