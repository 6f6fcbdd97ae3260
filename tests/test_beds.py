"""Every registered scenario builds and runs; the shared run path survives signals and bad
paths; any scenario can be swept over seeds."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rcsim.beds import BEDS, build_bed
from rcsim.cli import main
from rcsim.config import ScenarioError, load_scenario, read_yaml, registry
from rcsim.record import recorded_entities

SCENARIOS = [n for n in registry() if read_yaml(n)[1]["testbed"] in BEDS]
SECONDS = 2.0


def _finite(d) -> bool:
    if isinstance(d, dict):
        return all(_finite(v) for v in d.values())
    if isinstance(d, list):
        return all(_finite(v) for v in d)
    return not isinstance(d, float) or np.isfinite(d)


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_registered_scenario_runs_a_few_seconds_the_same_each_time(name):
    s = load_scenario(name)
    if s.testbed == "heli" and s.sweep is not None:  # the horizon study: two short flights
        s = s.model_copy(update={"sweep": s.sweep.model_copy(update={"horizons": [2, 7]})})
    a = build_bed(s).run(SECONDS, progress=False)
    b = build_bed(s).run(SECONDS, progress=False)
    assert a["status"] == "completed" and a["testbed"] == s.testbed, a["error"]
    assert a["scenario"] == name and a["schema_version"] == 2
    assert _finite({k: v for k, v in a.items() if k != "timing"})
    a.pop("timing"), b.pop("timing")
    assert a == b


def test_the_registry_names_a_schema_and_a_bed_for_every_shipped_bed():
    beds = {read_yaml(n)[1]["testbed"] for n in SCENARIOS}
    assert beds == set(BEDS)
    for entry in BEDS.values():
        assert entry.schema.model_fields["testbed"].annotation.__args__ == (entry.testbed,)


def _run_and_signal(tmp_path: Path, sig: int) -> tuple[int, dict, Path]:
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "rcsim.cli", "run", "heli_hover_lti", "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--quiet", "--duration", "36000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    rrd = out / "recording.rrd"
    deadline = time.time() + 120
    while time.time() < deadline and (not rrd.is_file() or rrd.stat().st_size < 100_000):
        time.sleep(0.2)  # until the flight is under way, recording
    proc.send_signal(sig)
    code = proc.wait(timeout=60)
    return code, json.loads((out / "summary.json").read_text()), rrd


@pytest.mark.parametrize(
    ("sig", "code", "error"),
    [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGINT, 130, "SIGINT (Ctrl-C)")],
)
def test_sigterm_and_sigint_end_a_run_with_its_summary_and_a_readable_recording(
    tmp_path, sig, code, error
):
    got, summary, rrd = _run_and_signal(tmp_path, sig)
    assert got == code
    assert summary["status"] == "interrupted" and summary["error"] == error
    assert 0 < summary["sim_time_s"] < 36000
    assert "/room/mcx2/body" in recorded_entities(rrd)


def test_a_missing_path_is_an_error_not_the_shipped_scenario_of_that_name(tmp_path, capsys):
    assert main(["run", "/tmp/no/such/dir/heli_hover_lti.yaml", "--out", str(tmp_path)]) == 2
    assert "no scenario file '/tmp/no/such/dir/heli_hover_lti.yaml'" in capsys.readouterr().err
    with pytest.raises(ScenarioError, match="no scenario file"):
        load_scenario("../../heli_hover_lti.yaml")
    with pytest.raises(ScenarioError, match=r"no scenario '\.\./\.\./x'|no scenario file"):
        load_scenario("../../x")


def test_a_relative_path_resolves_against_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "mine.yaml").write_text("extends: heli_hover_lti\nname: mine\nduration: 1.0\n")
    monkeypatch.chdir(tmp_path)
    s = load_scenario("./mine.yaml")
    assert s.name == "mine" and s.description == ""  # extends: the parent's description not kept
    assert main(["run", "mine.yaml", "--out", "here", "--quiet"]) == 0
    assert (tmp_path / "here" / "summary.json").is_file()


def test_out_must_be_a_new_or_empty_writable_folder(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    assert main(["run", "heli_hover_lti", "--out", str(f), "--duration", "0.1"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    used = tmp_path / "used"
    used.mkdir()
    (used / "summary.json").write_text("{}")
    assert main(["run", "heli_hover_lti", "--out", str(used), "--duration", "0.1"]) == 2
    assert "already holds a run" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--duration", "inf"], r"duration: Input should be a finite number"),
        (["--seed", "-1"], r"seed: Input should be greater than or equal to 0"),
    ],
)
def test_impossible_run_options_name_their_field(tmp_path, capsys, args, message):
    assert main(["run", "heli_hover_lti", "--out", str(tmp_path), *args]) == 2
    assert re.search(message, capsys.readouterr().err)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("horizon", True, r"controller\.horizon: Input should be a valid integer"),
        ("horizon", "18", r"controller\.horizon: Input should be a valid integer"),
        ("blend", float("nan"), r"controller\.blend: Input should be a finite number"),
    ],
)
def test_loose_types_are_refused(field, value, message):
    from rcsim.config import parse_scenario

    _, data = read_yaml("heli_hover_lti")
    data["controller"] = {**data["controller"], field: value}
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(data)


def test_any_scenario_sweeps_over_seeds_and_a_grid_and_resumes(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", "heli_hover_lti", "--runs", "2", "--duration", "6", "--out", str(out)]
    assert main([*args, "--set", "controller.horizon=2,7", "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert set(s["settings"]) == {"horizon=2", "horizon=7"}
    for row in s["settings"].values():
        assert row["runs"] == 2 and row["failed"] == 0
        rms = row["figures"]["rms_cm.z"]
        assert rms["n"] == 2 and rms["min"] <= rms["mean"] <= rms["max"] and rms["std"] > 0
    a = json.loads((out / "horizon=2" / "seed_0.json").read_text())
    assert a["seed"] == 0 and a["controller"].startswith("lti N=2")
    (out / "horizon=7" / "seed_1.json").unlink()  # resumed: only the missing run again
    stamp = (out / "horizon=2" / "seed_0.json").stat().st_mtime_ns
    assert main([*args, "--set", "controller.horizon=2,7", "--quiet"]) == 0
    assert (out / "horizon=2" / "seed_0.json").stat().st_mtime_ns == stamp
    assert (out / "horizon=7" / "seed_1.json").is_file()
    assert "| rms_cm.z |" in (out / "table.md").read_text()
