"""The RCopterX bed end to end: a hover scenario through the CLI (issue 3)."""

import json

import pytest

from rcsim.cli import main
from rcsim.config import ScenarioError, load_scenario, parse_scenario
from rcsim.record import recorded_entities


def run(tmp_path, name):
    out = tmp_path / name
    assert main(["run", "heli_hover_lti", "--duration", "12", "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "summary.json").read_text()), out


def test_hover_scenario_holds_within_2_cm_and_is_deterministic(tmp_path):
    a, out = run(tmp_path, "a")
    b, _ = run(tmp_path, "b")
    assert a["status"] == "completed" and a["solver_fallbacks"] == 0
    assert a["rms_cm"]["x"] < 2.0 and a["rms_cm"]["y"] < 2.0 and a["rms_cm"]["z"] < 2.0
    assert a["constraint_violations"] == 0
    assert a["timing"]["solver_ms"]["n"] == 600  # a solve per delivered Vicon frame (50 Hz)
    strip = lambda s: {k: v for k, v in s.items() if k != "timing"}  # noqa: E731
    assert strip(a) == strip(b)
    for e in (
        "/room/mcx2/body",
        "/room/mcx2/reference",
        "/room/mcx2/plan",
        "/mcx2/inputs",
        "/mcx2/error_m",
        "/mcx2/solver_ms",
    ):
        assert e in recorded_entities(out / "recording.rrd")


def test_heli_scenario_errors_name_the_field():
    base = load_scenario("heli_hover_lti").model_dump()
    with pytest.raises(ScenarioError, match=r"reference: Value error, points: times must start"):
        parse_scenario({**base, "reference": {"points": [[1.0, 0, 0, 1, 0]]}})
    with pytest.raises(ScenarioError, match=r"vicon\.rate: Input should be less than or equal"):
        parse_scenario({**base, "vicon": {"rate": 500.0}})
    with pytest.raises(ScenarioError, match=r"controller\.solver: Input should be"):
        parse_scenario({**base, "controller": {"solver": "gurobi"}})
    with pytest.raises(
        ScenarioError, match=r"controller: Value error, solver: the LTV MPC runs on"
    ):
        parse_scenario({**base, "controller": {"kind": "ltv", "solver": "daqp"}})
    with pytest.raises(ScenarioError, match=r"controller.switches: a switch after the end"):
        parse_scenario({**base, "controller": {"switches": [[500.0, "ltv"]]}})


def test_a_variant_scenario_extends_its_base(capsys):
    base, variant = load_scenario("heli_setpoints"), load_scenario("heli_horizon_sweep")
    assert variant.reference == base.reference and variant.duration == 45.0
    assert variant.sweep.horizons == [2, 7, 18, 60, 110] and base.sweep is None
    assert main(["list"]) == 0
    listed = {line.split()[0]: line.split()[1] for line in capsys.readouterr().out.splitlines()}
    assert listed["heli_horizon_sweep"] == "heli"  # the test bed comes from the base


def test_horizon_sweep_summary_reports_rms_and_solver_time_per_horizon(tmp_path):
    out = tmp_path / "sweep"
    args = ["run", "heli_horizon_sweep", "--duration", "9", "--out", str(out), "--quiet"]
    assert main(args) == 0
    s = json.loads((out / "summary.json").read_text())
    assert sorted(map(int, s["horizons"])) == [2, 7, 18, 60, 110]
    assert s["status"] == "completed"
    rms = s["horizons"]["18"]["rms_cm"]
    assert 1 < rms["x"] < 30 and 1 < rms["z"] < 30  # the 4 s step: 0.3 m in x, 0.4 m in z
    for n, d in s["horizons"].items():
        assert d["solver_fallbacks"] == 0, n
        # No constraint binds in these 9 s, and the DARE terminal cost makes the LTI MPC
        # the LQR for every N: the flights agree whatever the horizon (or the solver).
        assert d["rms_cm"] == pytest.approx(rms, abs=0.05), n
        t = s["timing"]["solver_ms"][n]
        assert 0 < t["mean"] <= t["max"]
    assert s["horizons"]["110"]["controller"].endswith("hpipm")  # auto: the stage-wise form
    assert s["horizons"]["18"]["controller"].endswith("qpoases")
    assert "/N110/room/mcx2/body" in recorded_entities(out / "recording.rrd")


def test_a_crash_stops_the_run_with_the_summary_and_recording_kept(tmp_path):
    """A formation whose offset puts h2 where the leader is: the rotors touch, and the run
    ends as failed naming the contact, with its summary and recording."""
    bad = tmp_path / "crash.yaml"
    bad.write_text(
        "extends: heli_formation\nname: crash\nduration: 20\n"
        "formation:\n  followers:\n"
        "    - {name: h2, start: [0.0, 0.5, 1.0, 0.0], offsets: [[0.0, 0.0, 0.05, 0.0, 0.0]]}\n"
    )
    out = tmp_path / "crash"
    assert main(["run", str(bad), "--out", str(out), "--quiet"]) == 1
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "HelicopterCrashed: h2 touched" in s["error"], s["error"]
    assert s["sim_time_s"] < 20.0
    assert "/room/h2/body" in recorded_entities(out / "recording.rrd")
