"""The RCopterX bed end to end: a hover scenario through the CLI (issue 3)."""

import json

import pytest

from rcsim.cli import main
from rcsim.record import recorded_entities
from rcsim.scenario import ScenarioError, load_scenario, parse_scenario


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
    for e in ("/room/mcx2", "/room/reference", "/room/plan", "/inputs", "/solver_ms"):
        assert e in recorded_entities(out / "recording.rrd")


def test_heli_scenario_errors_name_the_field():
    base = load_scenario("heli_hover_lti").model_dump()
    with pytest.raises(ScenarioError, match="references: times must start at 0"):
        parse_scenario({**base, "references": [[1.0, 0, 0, 1, 0]]})
    with pytest.raises(ScenarioError, match=r"vicon\.rate: Input should be less than or equal"):
        parse_scenario({**base, "vicon": {"rate": 500.0}})
    with pytest.raises(ScenarioError, match=r"controller\.solver: Input should be"):
        parse_scenario({**base, "controller": {"solver": "gurobi"}})
