"""The robot test bed end to end: CLI, recording, summary, determinism, failures."""

import json

import numpy as np
import pytest
import yaml
from rerun.chunk import RrdReader

from controllers.epuck.dubins import shortest_path
from rcsim.beds.robot.bed import RobotBed, RobotLeftPlatform
from rcsim.cli import main
from rcsim.config import load_scenario
from rcsim.record import Recorder, recorded_entities
from rcsim.runner import Task

DURATION = "20"


def run_cli(tmp_path, name: str, *extra: str) -> dict:
    out = tmp_path / name
    code = main(
        ["run", "epuck_random_walk", "--duration", DURATION, "--out", str(out), "--quiet", *extra]
    )
    assert code == 0
    return json.loads((out / "summary.json").read_text())


def without_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "timing"}


def test_default_scenario_runs_records_and_reports(tmp_path):
    s = run_cli(tmp_path, "a", "--record-images")
    assert s["status"] == "completed" and s["sim_time_s"] == pytest.approx(20.0)
    assert s["robots"] == 6 and s["perception_in_loop"] is True
    t = s["tracking"]
    assert t["position_error_cm"]["n"] == 6 * 6  # references issued at 3.125 s … 18.75 s
    assert 0.05 < t["position_error_cm"]["mean"] < 3.0
    assert t["heading_error_deg"]["mean"] < 10.0
    p, r = s["perception"], s["realism"]
    assert r["profile"] == "lab"  # the shipped scenario runs with the lab's imperfections
    frames = r["camera_frames"]  # 201 taken; the PC gets those not lost, ~80 ms late
    assert frames["sent"] == 201
    assert 0 <= frames["sent"] - frames["dropped"] - p["frames"] <= 1  # one still on its way
    assert 60.0 < frames["latency_ms"]["mean"] < 100.0
    # A stale fix gated out, a dim marker's heading off by more than the gate: ~3 % of the
    # lab run's robot-frames (the detector itself finds every marker in 900 test frames)
    assert p["missed_detections"] <= 0.06 * 6 * p["frames"]
    assert p["estimate_position_error_cm"]["max"] < 5.0
    # A 4-px dot under dim corner light (ceiling panels, vignetting): ~10 deg at p95
    assert p["detection_heading_error_deg"]["p95"] < 14.0
    assert s["identity_swaps"] == 0
    per = s["per_robot"]  # each robot's own figures
    assert sorted(per) == [f"epuck{i}" for i in range(6)]
    assert all(r["position_error_cm"]["n"] == 6 for r in per.values())
    # Each robot is found in at least 90 % of the frames that reach the PC (a robot's
    # share over 20 s swings with its path: up to 8 % at seed 0 with the lab PC's compute
    # time, 6 % at seed 3 without; the whole run's share is bounded above).
    assert all(r["missed_frames"] <= 0.10 * p["frames"] for r in per.values())
    assert sum(s["contacts_by_pair"].values()) == s["robot_contacts"]
    assert s["timing"]["real_time_factor"] > 0
    images = sorted((tmp_path / "a" / "images" / "global_eye").glob("*.png"))
    assert len(images) == frames["sent"]
    entities = recorded_entities(tmp_path / "a" / "recording.rrd")
    for robot in range(6):  # one entity per robot, so one can be selected and hidden
        for part in ("truth", "estimate", "estimate/covariance", "detection", "reference",
                     "path"):  # fmt: skip
            assert f"/world/robots/epuck{robot}/{part}" in entities
    assert "/world/global_eye/detections" in entities  # drawn on the image
    assert "/errors/estimate_cm" in entities  # a named series per robot
    assert "/world/global_eye" in entities and "/world/search_space" in entities
    # The bed's blueprint travels with the recording.
    assert RrdReader(str(tmp_path / "a" / "recording.rrd")).blueprints()


def test_same_seed_gives_an_identical_summary_and_another_seed_does_not(tmp_path):
    a = run_cli(tmp_path, "a")
    b = run_cli(tmp_path, "b")
    c = run_cli(tmp_path, "c", "--seed", "1")
    assert json.dumps(without_timing(a), sort_keys=True) == json.dumps(
        without_timing(b), sort_keys=True
    )
    assert without_timing(a) != without_timing(c)


def short_scenario(**update):
    return load_scenario("epuck_random_walk").model_copy(update={"duration": 10.0, **update})


def eastwards(bed):
    """A faulty high level that sends a robot 30 cm further east each period."""

    def step(current, others):
        ref = np.array([current[0] + 0.3, current[1], 0.0])
        return ref, shortest_path(current, ref, bed.followers[0].radius)

    return step


def test_a_robot_leaving_the_platform_is_taken_off_and_the_others_go_on(tmp_path):
    bed = RobotBed(short_scenario(), Recorder(tmp_path, "rcsim_test"))

    class East:  # epuck0's faulty high level; the others keep the walk
        next_reference = staticmethod(eastwards(bed))

    bed.planners = [East(), *[bed.group.walk] * (bed.n - 1)]
    try:
        s = bed.run(60.0, progress=False)
    finally:
        bed.recorder.close()
    assert s["status"] == "completed", s["error"]
    assert s["robots_removed"] == 1 and s["events"][0]["robot"] == "epuck0"
    assert "left the platform" in s["events"][0]["event"]
    assert s["identity_swaps"] == 0 and s["robot_contacts"] == 0  # it is nobody's now
    assert bed.world.poses()[0, 0] > 40.0 and bed.world.heights()[0] > 0.5  # parked, held
    assert "/world/robots/epuck0/truth" in recorded_entities(tmp_path / "recording.rrd")


def test_a_robot_leaving_under_a_planner_that_cannot_drop_it_ends_the_run(tmp_path):
    bed = RobotBed(short_scenario(), Recorder(tmp_path, "rcsim_test"))
    bed.group.walk.next_reference = eastwards(bed)
    object.__setattr__(bed, "_can_remove", lambda: False)  # a group planner without remove()
    try:
        with pytest.raises(RobotLeftPlatform, match=r"epuck\d left the platform at t = "):
            bed.run(60.0, progress=False)
    finally:
        bed.recorder.close()
    summary = bed.summary()
    assert summary["status"] == "failed" and "RobotLeftPlatform" in summary["error"]
    assert "/world/robots/epuck0/truth" in recorded_entities(tmp_path / "recording.rrd")


def test_an_interrupted_run_reports_so_and_keeps_what_it_recorded(tmp_path):
    bed = RobotBed(short_scenario(), Recorder(tmp_path, "rcsim_test"))

    def interrupt(t):
        if t >= 2.0:
            raise KeyboardInterrupt

    bed.loop.tasks.append(Task("ctrl-c", 0.5, interrupt))
    summary = bed.run(progress=False)
    bed.recorder.close()
    assert summary["status"] == "interrupted" and summary["sim_time_s"] == pytest.approx(2.0)
    assert "/world/robots/epuck0/truth" in recorded_entities(tmp_path / "recording.rrd")


def test_physics_only_mode_renders_nothing_and_still_tracks(tmp_path):
    bed = RobotBed(short_scenario(perception=False))
    s = bed.run(progress=False)
    assert bed.camera is None and s["perception"]["frames"] == 0
    assert s["tracking"]["position_error_cm"]["mean"] < 3.0


def test_cli_reports_a_bad_scenario_and_lists_the_registry(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("testbed: robot\nname: bad\nrobots: {count: 0}\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "robots.count" in capsys.readouterr().err
    assert main(["list"]) == 0
    assert "epuck_random_walk" in capsys.readouterr().out
    assert main(["show", "epuck_random_walk"]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    assert shown["navigation"] == {
        "T_nav": 3.125,
        "u1_min": 0.026,
        "u2_max": 1.7,
        "k_heading": 2.0,
        "k_lateral": 20.0,
        "turn_radius": "wheel_limit",
    }


def rows_of(rrd, entity: str, component: str) -> int:
    """Rows of `entity` in a recording that carry `component` (e.g. an image's buffer)."""
    n = 0
    for chunk in RrdReader(str(rrd)).stream():
        if str(chunk.entity_path) == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            if any(component in name for name in batch.schema.names):
                n += chunk.num_rows
    return n


def test_images_at_the_cameras_rate_when_asked_and_none_when_off(tmp_path):
    every = run_cli(tmp_path, "every", "--images", "every")
    sent = every["realism"]["camera_frames"]["sent"]  # 201 frames in 20 s at 10 Hz
    assert rows_of(tmp_path / "every" / "recording.rrd", "/world/global_eye", "Image") == sent
    run_cli(tmp_path, "default")  # recording.image_period: one each 10 s
    assert rows_of(tmp_path / "default" / "recording.rrd", "/world/global_eye", "Image") == 3
    run_cli(tmp_path, "off", "--images", "off")
    assert rows_of(tmp_path / "off" / "recording.rrd", "/world/global_eye", "Image") == 0
    with pytest.raises(SystemExit) as e:
        main(["run", "epuck_random_walk", "--images", "sometimes"])
    assert e.value.code == 2


def test_a_crowd_of_twenty_walks_without_a_touch_a_swap_or_an_abort():
    """The shipped crowd (20 robots, the lab's imperfections) for its first 90 s; the full
    30 min over ten seeds is in docs/robot_bed.md (`rcsim sweep epuck_crowd --runs 10`)."""
    s = load_scenario("epuck_crowd", {"duration": 90.0, "seed": 1})
    out = RobotBed(s).run(progress=False)
    assert out["status"] == "completed" and out["robots"] == 20
    assert out["robot_contacts"] == 0 and out["identity_swaps"] == 0
    assert out["robots_removed"] == 0
    per = out["per_robot"]  # every track keeps its robot: each found in most frames
    assert all(r["missed_frames"] < 0.1 * out["perception"]["frames"] for r in per.values())
    sep = out["separation"]  # the crowd's closest approach, against its walk's guarantee
    assert sep["guaranteed_cm"] == 16.0 and sep["robot_diameter_cm"] < sep["min_seen_cm"]
    assert set(sep["closest_pair"]) <= set(per) and 0.0 <= sep["closest_at_s"] <= 90.0
    assert sep["below_guarantee"] == (sep["min_seen_cm"] < 16.0)


def test_a_closest_approach_below_the_guarantee_is_named_in_the_headline():
    """A walk that asks 60 cm between robots started 15 cm apart: they may part but start
    inside it, so the closest approach is below the guarantee, with its pair and time."""
    s = load_scenario("epuck_random_walk", {"duration": 8.0, "perception": False,
                                            "random_walk": {"clearance": 0.6}})  # fmt: skip
    bed = RobotBed(s)
    out = bed.run(progress=False)
    sep = out["separation"]
    assert sep["below_guarantee"] and sep["min_seen_cm"] < 60.0 == sep["guaranteed_cm"]
    a, b = sep["closest_pair"]
    head = bed.headline_figures(out)
    assert f"BELOW the guarantee of 60.0 cm, {a}–{b} at t = {sep['closest_at_s']} s" in head
    # The pair and time are the run's: the closest pair of the starts, at the first look.
    p = bed.start_guess[:, :2]
    assert sep["min_seen_cm"] == pytest.approx(100 * min(
        np.hypot(*(p[i] - p[j])) for i in range(len(p)) for j in range(i)), abs=3.0)  # fmt: skip


def test_the_lab_profile_fills_only_the_planner_sections_a_scenario_runs():
    """`realism: lab` on an MCMC scenario: the profile's random-walk clearance stays out
    (it refused to load before: `random_walk.step: Field required`); the walk keeps it."""
    mcmc = load_scenario("epuck_mcmc", {"realism": "lab"})
    assert mcmc.random_walk is None and mcmc.camera.width == 640 and mcmc.planner == "mcmc"
    assert load_scenario("epuck_crowd").random_walk.clearance == 0.16


def test_a_robot_leaving_under_the_mcmc_planner_ends_its_chain_not_the_run():
    from rcsim.beds import build_bed

    bed = build_bed(load_scenario("epuck_mcmc").model_copy(update={"duration": 30.0}))

    def shove(t):  # a hand knocks epuck2 off the table's edge
        if abs(t - 8.0) < 1e-9:
            bed.world.set_pose(2, 1.6, 0.0, 0.0, 0.0)

    bed.loop.tasks.append(Task("shove", 1.0, shove))
    s = bed.run(progress=False)
    assert s["status"] == "completed", s["error"]
    assert s["robots_removed"] == 1 and s["events"][0]["robot"] == "epuck2"
    mcmc = bed.group.group
    assert mcmc.removed == {2} and s["robot_contacts"] == 0
    steps_before = mcmc.steps
    bed.group.plan(bed.tracker.poses, np.ones(bed.n))  # the others still plan
    assert mcmc.steps == steps_before + bed.n - 1


def test_a_field_with_tied_maxima_is_scored_against_the_first_reached_and_says_so():
    """Two equal sources (issue 33's bad input): accepted, both reported as the maximum,
    κ the search until either's bin; a histogram on the second one has found it."""
    from controllers.mcmc.metrics import bin_index
    from rcsim.beds import build_bed

    two = {"sources": [[40, 40], [200, 128]], "weights": [1.0, 1.0], "rates": [0.06, 0.06]}
    bed = build_bed(load_scenario("epuck_mcmc", {"field": two, "perception": False}))
    bed.close()
    assert len(bed.maxima) == 2
    second = int(bin_index(bed.maxima[1], bed.bounds, bed.grid))
    bed.counts[:] = 0
    bed.counts[second] = 40
    bed.counts[(second + 3) % len(bed.counts)] = 10
    bed.counts_coarse[:] = 0
    bed.counts_coarse[int(bin_index(bed.maxima[1], bed.bounds, bed.coarse))] = 50
    f = bed._field_results({}, [], [])
    assert f["kappa_fine"] == pytest.approx(1 / len(bed.counts), abs=1e-5)
    assert f["kappa"] == pytest.approx(1 / len(bed.counts_coarse), abs=1e-5)
    assert len(f["maxima_m"]) == 2 and "first reached of 2 maxima" in f["kappa_against"]
    one = build_bed(load_scenario("epuck_mcmc", {"perception": False}))
    one.close()
    assert one._field_results({}, [], [])["kappa_against"] == "the maximiser"
