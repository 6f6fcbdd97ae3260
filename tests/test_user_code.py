"""Bring your own controller: a user's class in a role, checked at load, timed, its errors
kept (rcsim/user_code.py, docs/controllers.md)."""

import json
import shutil
import textwrap
from pathlib import Path

import pytest
import yaml

from rcsim.beds import build_bed
from rcsim.beds.robot.bed import planner_spec
from rcsim.cli import main
from rcsim.config import ScenarioError, load_scenario, parse_scenario
from rcsim.config.base import UserClass, read_yaml
from rcsim.config.user_class import load
from rcsim.record import Recorder, recorded_entities
from rcsim.user_code import Timed

ROOT = Path(__file__).resolve().parent.parent


def run(tmp_path, scenario: str, *extra: str) -> tuple[int, dict]:
    out = tmp_path / f"run{len(list(tmp_path.glob('run*')))}"
    code = main(["run", scenario, "--out", str(out), "--quiet", *extra])
    return code, json.loads((out / "summary.json").read_text())


def timing_of(summary: dict, role: str) -> dict:
    """The timing of the (last) controller in `role`: every bed's controllers are timed."""
    return [t for t in summary["timing"]["controllers"] if t["role"] == role][-1]


def test_the_two_worked_examples_run_from_a_folder_outside_the_repository(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "docs" / "examples", tmp_path / "docs" / "examples")
    monkeypatch.chdir(tmp_path)
    code, s = run(tmp_path, "docs/examples/epuck_greedy.yaml", "--duration", "40")
    assert code == 0 and s["status"] == "completed", s["error"]
    timing = timing_of(s, "planner")
    assert timing["class"] == "GreedyClimb" and timing["calls"] == 12
    assert timing["deadline_misses"] == 0 and s["robot_contacts"] == 0
    assert s["field"]["samples"] == 7 * 11
    code, s = run(tmp_path, "docs/examples/heli_circle_lqr.yaml")
    assert code == 0 and s["status"] == "completed", s["error"]
    assert (
        s["controller"].startswith("user ")
        and timing_of(s, "flight_controller")["class"] == "LQRFlight"
    )
    assert max(s["rms_cm"].values()) < 1.5  # the LTV MPC: ~0.4 cm; a wrong gain: > 5 cm


def user_file(tmp_path, body: str, name: str = "mine.py") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def with_planner(python: str, **params) -> dict:
    _, data = read_yaml("epuck_mcmc")
    return {**data, "perception": False, "planner": {"python": python, "params": params}}


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("class P:\n    def __init__(self, c, x): pass\n", r"P has no method plan\(\)"),
        (
            "class P:\n    def __init__(self, c, x): pass\n"
            "    def plan(self, poses): return poses\n",
            r"P.plan\(self, poses\) does not match the role planner",
        ),
        ("class Q:\n    pass\n", r"has no class 'P'"),
        ("import not_a_module_anywhere\n", r"importing .* failed: ModuleNotFoundError"),
    ],
)
def test_a_class_that_does_not_fit_its_role_is_refused_at_load_naming_it(tmp_path, body, match):
    path = user_file(tmp_path, body)
    with pytest.raises(ScenarioError, match=r"planner\.python: .*" + match):
        parse_scenario(with_planner(f"{path}:P"))


def test_params_the_class_config_refuses_are_refused_naming_the_field(tmp_path):
    path = tmp_path / "planner.py"
    assert main(["init-controller", "planner", "--out", str(path)]) == 0
    parse_scenario(with_planner(f"{path}:Planner", step=0.15))
    with pytest.raises(ScenarioError, match=r"planner\.params\.step: Input should be a valid"):
        parse_scenario(with_planner(f"{path}:Planner", step="0.15"))
    with pytest.raises(ScenarioError, match=r"planner\.params\.stride: not a field of Config"):
        parse_scenario(with_planner(f"{path}:Planner", stride=0.1))
    with pytest.raises(ScenarioError, match=r"planner\.python: no module 'no_such_pkg'"):
        parse_scenario(with_planner("no_such_pkg.planners:Greedy"))


def test_a_controller_that_sleeps_past_its_period_misses_its_deadline(tmp_path):
    """Every 10th call of a 50 Hz flight controller sleeps 30 ms: those, and only those,
    are counted as deadline misses (20 ms)."""
    tpl = tmp_path / "flight.py"
    assert main(["init-controller", "flight_controller", "--out", str(tpl)]) == 0
    slow = user_file(
        tmp_path,
        f"""
        import sys, time
        sys.path.insert(0, {str(tmp_path)!r})
        from flight import Flight

        class Slow(Flight):
            calls = 0

            def step(self, pose, t):
                Slow.calls += 1
                if Slow.calls % 10 == 0:
                    time.sleep(0.03)
                return super().step(pose, t)
        """,
        "slow.py",
    )
    _, data = read_yaml("heli_hover_lti")
    data["controller"] = {"user": {"python": f"{slow}:Slow"}}
    rec = Recorder(tmp_path / "rec", "rcsim_test")
    try:
        s = build_bed(parse_scenario(data), rec).run(2.0, progress=False)
    finally:
        rec.close()
    t = timing_of(s, "flight_controller")
    assert t["calls"] == 100 and t["deadline_ms"] == pytest.approx(20.0)
    assert t["deadline_misses"] == 10 and t["max_ms"] > 30.0
    entities = set(recorded_entities(tmp_path / "rec" / "recording.rrd"))
    assert {"/controllers/flight_controller/compute_ms",
            "/controllers/flight_controller/deadline"} <= entities  # fmt: skip


def test_an_exception_in_user_code_fails_the_run_with_the_users_traceback(tmp_path):
    path = user_file(
        tmp_path,
        """
        import numpy as np

        class Fragile:
            def __init__(self, config, context):
                self.calls = 0

            def plan(self, poses, measurements, share=False):
                self.calls += 1
                if self.calls == 3:
                    return np.zeros(3) + int("three")
                return poses.copy()
        """,
    )
    scenario = tmp_path / "fragile.yaml"
    scenario.write_text(yaml.safe_dump(with_planner(f"{path}:Fragile")))
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--quiet", "--duration", "30"]) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "UserCodeError: Fragile.plan raised ValueError" in s["error"]
    assert f'File "{path}", line 11, in plan' in s["error"]
    assert s["sim_time_s"] == pytest.approx(7.2, abs=0.01)  # the third call, t = 2 T_s
    assert (out / "recording.rrd").stat().st_size > 0


def test_the_shipped_planner_loads_through_the_same_path_and_flies_the_same(tmp_path):
    """`planner: mcmc` is the class controllers.epuck.mcmc_planner:MCMCPlanner built by the
    user-code loader; naming that class by hand gives the same run."""
    shipped = load_scenario("epuck_mcmc").model_copy(update={"perception": False})
    params = planner_spec(shipped).params  # the mcmc section with the clearance it resolves
    assert "tracking_bound" not in params and params["clearance"] >= shipped.mcmc.step
    cls, config = load(
        UserClass(python="controllers.epuck.mcmc_planner:MCMCPlanner", params=params),
        "planner", "planner",
    )  # fmt: skip
    assert cls.__name__ == "MCMCPlanner" and config.step == 0.2
    a_bed = build_bed(shipped)
    assert isinstance(a_bed.group, Timed) and type(a_bed.group._obj) is cls
    a = a_bed.run(60.0, progress=False)
    by_hand = parse_scenario(with_planner("controllers.epuck.mcmc_planner:MCMCPlanner", **params))
    b = build_bed(by_hand).run(60.0, progress=False)
    assert a["field"] == b["field"] and a["tracking"] == b["tracking"]


@pytest.mark.parametrize(
    ("scenario", "shipped"),
    [
        ("epuck_random_walk", {"planner": "RandomWalk", "estimator": "EKFTracker"}),
        ("epuck_mcmc", {"planner": "MCMCPlanner", "estimator": "EKFTracker"}),
        ("heli_formation", {"flight_controller": "MPCFlight"}),
        ("ptz_patrol_rlp", {"estimator": "EKFTracker", "patrol": "RLPPatrol"}),
        ("ptz_patrol_slp", {"patrol": "SLPPatrol"}),
        ("ptz_patrol_static", {"patrol": "StaticPatrol"}),
        ("ptz_track_straight", {"patrol": "TrackPatrol"}),
    ],
)
def test_every_shipped_controller_is_built_and_timed_by_the_loader(scenario, shipped):
    bed = build_bed(load_scenario(scenario))
    built = {t.times.role: set() for t in bed.timed}
    for t in bed.timed:
        assert isinstance(t, Timed)
        built[t.times.role].add(t.times.cls)
    assert {role: {cls} for role, cls in shipped.items()}.items() <= built.items()
    if scenario == "heli_formation":  # the leader and both followers, each its own entry
        assert [t.times.name for t in bed.timed] == ["h1", "h2", "h3"]
    bed.close()


def test_naming_the_shipped_classes_by_hand_flies_the_same(tmp_path):
    """The estimator, the flight controller and a patrol, named as a user would, give the
    shipped run's figures (the planner: the test above)."""
    _, data = read_yaml("epuck_random_walk")
    shipped = parse_scenario(data)
    by_hand = parse_scenario({**data, "estimator": {
        "python": "controllers.epuck.association:EKFTracker",
        "params": {"tracker": shipped.tracker.model_dump(mode="json"),
                   "ekf": shipped.ekf.model_dump(mode="json")}}})  # fmt: skip
    a, b = (build_bed(s).run(15.0, progress=False) for s in (shipped, by_hand))
    assert a["tracking"] == b["tracking"] and a["perception"] == b["perception"]
    assert a["tracking"]["position_error_cm"]["n"] > 0

    _, data = read_yaml("heli_hover_lti")
    shipped = parse_scenario(data)
    c = shipped.controller
    params = {"kind": "lti", "horizon": c.horizon, "solver": c.qp_solver,
              **shipped.estimator.model_dump(mode="json")}  # fmt: skip
    data["controller"] = {"user": {"python": "controllers.heli.flight:MPCFlight",
                                   "params": params}}  # fmt: skip
    a, b = (build_bed(s).run(6.0, progress=False) for s in (shipped, parse_scenario(data)))
    assert a["rms_cm"] == b["rms_cm"] and a["rms_cm"]["z"] is not None

    _, data = read_yaml("ptz_patrol_rlp")
    shipped = parse_scenario(data)
    data["strategy"] = {"python": "controllers.ptz.patrol:RLPPatrol"}
    a, b = (build_bed(s).run(20.0, progress=False) for s in (shipped, parse_scenario(data)))
    assert a["cameras"] == b["cameras"]


def test_a_users_flight_controller_leads_a_formation(tmp_path):
    """The followers keep their places behind a leader whose controller has no plan,
    from its measured pose, and the summary says so."""
    _, data = read_yaml("heli_formation")
    lqr = ROOT / "docs" / "examples" / "lqr_flight.py"
    data["controller"] = {"user": {"python": f"{lqr}:LQRFlight"}}
    s = build_bed(parse_scenario(data)).run(10.0, progress=False)
    assert s["status"] == "completed", s["error"]
    f = s["formation"]
    assert f["follows"] == "the leader's measured pose"
    for name in ("h2", "h3"):  # within a few cm of their places (the plan's: ~0.3 cm x, y)
        assert max(f[name]["rms_cm"].values()) < 4.0 and f[name]["solver_fallbacks"] == 0
    assert [t["class"] for t in s["timing"]["controllers"]] == ["LQRFlight", "MPCFlight",
                                                                 "MPCFlight"]  # fmt: skip


@pytest.mark.parametrize("role", ["planner", "estimator", "flight_controller", "patrol"])
def test_every_template_is_a_working_controller_for_its_role(tmp_path, monkeypatch, role):
    from rcsim.cli import TEMPLATE_USE

    monkeypatch.chdir(tmp_path)
    assert main(["init-controller", role]) == 0
    assert main(["init-controller", role]) == 2  # never overwritten
    cls, line, scenario = TEMPLATE_USE[role]
    data = {
        "extends": scenario,
        "name": f"try_{role}",
        **yaml.safe_load(line.format(path=f"./{role}.py")),
    }
    (tmp_path / "try.yaml").write_text(yaml.safe_dump(data))
    code, s = run(tmp_path, "try.yaml", "--duration", "4")
    assert code == 0 and s["status"] == "completed", s["error"]
    assert timing_of(s, role)["class"] == cls and timing_of(s, role)["calls"] > 0


def test_a_sweep_takes_a_user_controller_like_any_field(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["init-controller", "planner"]) == 0
    (tmp_path / "base.yaml").write_text(
        yaml.safe_dump({"extends": "epuck_mcmc", "name": "base", "perception": False})
    )
    code = main(["sweep", "base.yaml", "--runs", "1", "--duration", "20", "--quiet",
                 "--out", "sw", "--set", "planner.python=./planner.py:Planner"])  # fmt: skip
    assert code == 0
    summary = json.loads((tmp_path / "sw" / "summary.json").read_text())
    (name,) = summary["settings"]
    assert summary["settings"][name]["runs"] == 1 and summary["settings"][name]["failed"] == 0
    run_file = next((tmp_path / "sw" / name).glob("seed_*.json"))
    assert timing_of(json.loads(run_file.read_text()), "planner")["class"] == "Planner"
