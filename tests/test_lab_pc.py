"""A controller's time in the simulated world (rcsim/devices/lab_pc.py): each timing rule
on known answers, then on the beds."""

import numpy as np
import pytest

from rcsim.devices.lab_pc import ComputeModel, LabPC, LabThread
from rcsim.devices.links import Dsm2Config, Dsm2Link

PERIOD = 0.02


def _thread(mean_ms: float, k: int = 3, model: str = "lab") -> LabThread:
    # std 0: a lognormal of zero spread is its mean, exactly
    return LabThread("planner", PERIOD, ComputeModel(model, mean_ms, 0.0, 1.0, k),
                     np.random.default_rng(0))  # fmt: skip


def test_a_result_takes_effect_at_the_first_frame_after_request_plus_compute_time():
    th = _thread(30.0)
    assert th.submit(0.010, "a") == pytest.approx(0.040)
    frames = [0.012, 0.032, 0.052]
    got = [th.frame(t) for t in frames]
    assert got == [None, None, "a"]  # ready at 40 ms: the 52-ms frame is the first after
    assert th.late == 1  # 30 ms > its 20-ms period
    # Ages at the frames: 12 ms (from the run's start), 32 ms, then 42 ms (the result's)
    assert th.longest_s == pytest.approx(0.042) and th.stale == 2


def test_ideal_is_instant_and_measured_scales_the_wall_time():
    ideal = _thread(30.0, model="ideal")
    ideal.submit(0.010, "a", wall_s=0.5)
    assert ideal.frame(0.010) == "a" and ideal.compute_ms == [0.0]
    measured = LabThread("planner", PERIOD, ComputeModel("measured", speed_ratio=2.5),
                         np.random.default_rng(0))  # fmt: skip
    assert measured.submit(0.0, "b", wall_s=0.004) == pytest.approx(0.010)


def test_a_request_waits_for_a_busy_thread_within_a_period_else_it_is_skipped():
    th = _thread(30.0)
    assert th.free(0.0)
    th.submit(0.0, "a")  # busy until 30 ms
    assert th.free(0.020)  # waits 10 ms: taken
    assert th.submit(0.020, "b") == pytest.approx(0.060)  # starts at 30 ms
    assert not th.free(0.030) and th.skipped == 1  # would wait 30 ms > 20 ms
    assert th.frame(0.045) == "a" and th.frame(0.065) == "b"


def test_staleness_is_counted_exactly_and_the_failsafe_fires_after_k_periods():
    th = _thread(100.0, k=3)
    th.submit(0.0, "a")  # ready at 100 ms
    got = [th.frame(n * PERIOD) for n in range(1, 6)]
    assert got == [None, None, None, None, "a"]
    assert th.stale == 4  # 40, 60, 80 ms from the start, then "a" at 100 ms old
    # A request unanswered for 60 ms is 3 periods, not more: it fires at the 80-ms frame,
    # and the answer clears it
    assert np.allclose(th.events, [[0.08, 0.1]]) and not th.failsafe
    # A result taken by a look that counts no frame (a 5-ms poll) clears it as well
    th.submit(0.1, "b")  # ready at 200 ms
    for n in range(6, 10):
        th.frame(n * PERIOD)
    assert th.failsafe and th.frame(0.2, count=False) == "b" and not th.failsafe
    assert np.allclose(th.events, [[0.08, 0.1], [0.18, 0.2]])


def test_an_input_that_never_came_owes_no_result():
    th = _thread(1.0, k=3)
    th.submit(0.0, "a")
    for n in range(1, 10):  # no requests after the first: a sensor's gap, not the PC's
        th.frame(n * PERIOD)
    assert th.events == [] and th.stale == 8


def test_the_lab_pc_carries_the_plan_and_stops_its_stream_in_failsafe():
    plan = np.arange(20.0).reshape(5, 4)
    pc = LabPC(PERIOD, ComputeModel("lab", 18.0, 0.0, 1.0, 3), np.random.default_rng(0))
    last = np.full(4, -1.0)
    pc.solved(0.010, plan[0], plan, 0.0)  # ready at 28 ms
    assert np.array_equal(pc.command(0.012, last), last)  # no plan yet: the last held
    assert np.array_equal(pc.command(0.032, last), plan[0])
    assert np.array_equal(pc.command(0.052, plan[0]), plan[1])  # then the plan's next
    assert np.array_equal(pc.command(0.072, plan[1]), plan[2])
    slow = LabPC(PERIOD, ComputeModel("lab", 100.0, 0.0, 1.0, 3), np.random.default_rng(0))
    slow.solved(0.010, plan[0], plan, 0.0)  # ready at 110 ms
    out = [slow.command(t, last) for t in (0.012, 0.032, 0.052, 0.072, 0.092, 0.112)]
    # unanswered for 62 ms at the 72-ms frame: no frames until the command comes
    assert [o is None for o in out] == [False, False, False, True, True, False]
    assert np.array_equal(out[-1], plan[0]) and slow.events == [[0.072, 0.112]]


def test_the_receiver_holds_then_cuts_the_throttle_after_its_hold_time():
    link = Dsm2Link(Dsm2Config(50.0, 1024, 0.0, failsafe_hold=0.1), np.random.default_rng(0))
    u = np.array([0.3, -0.2, 0.6, 0.1])
    held = link.send(u).copy()
    for _ in range(4):  # 80 ms without a frame: held
        assert np.array_equal(link.send(None), held)
    out = link.send(None)  # the fifth lost frame: 100 ms, the hold
    assert link.failsafe and out[2] == 0.0 and np.array_equal(out[[0, 1, 3]], held[[0, 1, 3]])
    assert link.failsafes == [6]
    assert np.array_equal(link.send(u), held) and not link.failsafe  # a frame gets through


# -- on the beds -------------------------------------------------------------------------
def _robot_run(compute: dict, duration: float = 20.0):
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    over = {"duration": duration, "perception": False, "compute": compute}
    bed = build_bed(load_scenario("epuck_random_walk", over))
    return bed, bed.run(progress=False)


def _planner(summary: dict) -> dict:
    (p,) = [r for r in summary["compute"]["roles"] if r["role"] == "planner"]
    return p


def test_a_slow_planner_changes_the_robots_paths_and_is_reported_late():
    fast, s_fast = _robot_run({"model": "ideal"})
    slow, s_slow = _robot_run({"model": "lab", "lab": {"planner": {"mean_ms": 4500.0}}})
    p = _planner(s_slow)
    # T_nav 3.6 s: every result is late; a request waits for the busy thread (0.9 s, 1.8,
    # 2.7, 3.6 s) until one would wait more than a period: skipped
    assert p["calls"] > 0 and p["late_results"] == p["calls"] and p["skipped_requests"] >= 1
    assert p["longest_staleness_ms"] > 3600.0 and s_slow["status"] == "completed"
    moved = np.hypot(*(slow.world.poses()[:, :2] - fast.world.poses()[:, :2]).T)
    assert moved.max() > 0.05  # m: the robots went elsewhere
    assert _planner(s_fast)["late_results"] == 0 and _planner(s_fast)["stale_frames"] == 0


def test_a_planner_that_stops_answering_stops_the_wheels_and_the_run_says_so():
    _, s = _robot_run({"model": "lab", "lab": {"planner": {"mean_ms": 15000.0}}}, 30.0)
    p = _planner(s)
    T = p["period_ms"] / 1e3  # T_nav
    # The first request (t = 0) unanswered for more than 3 T_nav: the failsafe, at the
    # first wheel-control tick after, cleared by the answer (at 15 s)
    assert s["status"] == "failsafe" and "planner" in s["error"]
    assert p["failsafe_events"] >= 1 and p["failsafe"][0][0] == pytest.approx(3 * T, abs=0.021)
    assert p["failsafe"][0][1] == pytest.approx(15.0, abs=1e-6)
    # While it holds, the wheels stand still: a 4.5-s planner with a one-period failsafe
    # fires at 6.26 s, in the middle of the path its first result (4.5 s) set
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    moved = {}
    for k in (1, 3):
        compute = {"model": "lab", "failsafe_periods": k, "lab": {"planner": {"mean_ms": 4500.0}}}
        over = {"duration": 30.0, "perception": False, "compute": compute}
        b = build_bed(load_scenario("epuck_random_walk", over))
        b.advance(6.4, False)
        before = b.world.poses()
        b.advance(2.5, False)
        moved[k] = np.hypot(*(b.world.poses() - before)[:, :2].T).max()
        assert b.planner_pc.failsafe == (k == 1)
    assert moved[1] < 1e-3 < 0.01 < moved[3]


def test_a_helicopter_whose_commands_stop_comes_down_by_the_receiver_s_failsafe():
    from rcsim.beds import build_bed
    from rcsim.beds.heli.bed import HelicopterCrashed
    from rcsim.config import load_scenario

    compute = {"model": "lab", "lab": {"flight_controller": {"mean_ms": 2500.0}}}
    bed = build_bed(load_scenario("heli_hover_lti", {"duration": 6.0, "compute": compute}))
    with pytest.raises(HelicopterCrashed, match="DSM2 receiver's failsafe cut the throttle"):
        bed.run(progress=False)
    s = bed.summary()
    assert s["status"] == "failed" and s["receiver_failsafes"] == 1
    # the PC's watchdog at ~70 ms, the receiver's hold 1 s later, then a 1-m fall
    (p,) = s["compute"]["roles"]
    assert p["failsafe"][0][0] < 0.1 and 1.0 < s["sim_time_s"] < 2.0


def test_the_mcmc_planner_s_warm_up_leaves_its_chains_as_they_were():
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    runs = []
    for warm in (False, True):
        bed = build_bed(load_scenario("epuck_mcmc", {"duration": 8.0, "perception": False}))
        if warm:
            bed.group.warm_up()
        bed.advance(8.0, False)
        runs.append(bed.world.poses())
    assert np.array_equal(runs[0], runs[1])


@pytest.mark.parametrize(
    "compute, field",
    [
        ({"model": "fast"}, "compute.model"),
        ({"speed_ratio": 0.0}, "compute.speed_ratio"),
        ({"failsafe_periods": 0}, "compute.failsafe_periods"),
        ({"lab": {"planner": {"mean_ms": -1.0}}}, "compute.lab.planner.mean_ms"),
        ({"lab": {"planner": {"mean_ms": float("nan")}}}, "compute.lab.planner.mean_ms"),
        ({"lab": {"cook": {"mean_ms": 1.0}}}, "compute.lab.cook"),
    ],
)
def test_impossible_compute_settings_are_refused_naming_the_field(compute, field):
    from rcsim.config import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario("heli_hover_lti", {"compute": compute})


def test_a_ptz_rig_whose_commands_stop_coming_holds_and_the_run_says_so():
    from rcsim.beds import build_bed
    from rcsim.config import load_scenario

    compute = {"model": "lab", "lab": {"ptz_mpc": {"mean_ms": 900.0}}}
    over = {"duration": 8.0, "compute": compute, "ptz_image": {"fps": 1.0}}
    bed = build_bed(load_scenario("ptz_patrol_rlp", over))
    s = bed.run(progress=False)
    rigs = [r for r in s["compute"]["roles"] if r["role"] == "ptz"]
    assert s["status"] == "failsafe" and "ptz" in s["error"] and len(rigs) == 2
    for r in rigs:  # a 0.9-s solve in a 0.25-s period: late, read-outs skipped, held
        assert r["late_results"] == r["calls"] > 0 and r["skipped_requests"] > 0
        assert r["failsafe_events"] >= 1
        assert r["failsafe"][0][1] is not None  # a command that came cleared it


def test_a_failsafe_run_exits_1_with_its_summary_and_the_events_in_its_recording(tmp_path):
    import json

    from rerun.chunk import RrdReader

    from rcsim.cli import main

    scenario = tmp_path / "fs.yaml"
    scenario.write_text(
        "extends: epuck_random_walk\nname: fs\nperception: false\n"
        "compute: {model: lab, lab: {planner: {mean_ms: 15000.0}}}\n"
    )
    out = tmp_path / "out"
    code = main(["run", str(scenario), "--duration", "20", "--out", str(out), "--quiet"])
    s = json.loads((out / "summary.json").read_text())
    assert code == 1 and s["status"] == "failsafe" and "planner at t = 9.38 s" in s["error"]
    paths = {str(c.entity_path) for c in RrdReader(str(out / "recording.rrd")).stream()}
    assert "/controllers/planner/events" in paths
