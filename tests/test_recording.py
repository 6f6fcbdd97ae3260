"""What a person opening a recording sees (issue 15): each bed's blueprint, its named
series, its entity tree with the models' shapes; and the screenshot tool in a real
Chromium where one is installed."""

import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from rerun.chunk import RrdReader

from rcsim.cli import main
from rcsim.record import recorded_entities, recorded_series, recorded_views

ROOT = Path(__file__).resolve().parents[1]
UNIT = re.compile(r"\((cm|m|deg|ms|%|% of X|-1\.\.1|0\.\.1|detection events|concentration, 0–1)\)$")


def record(tmp_path: Path, scenario: str, duration: float) -> Path:
    out = tmp_path / scenario
    assert main(["run", scenario, "--duration", str(duration), "--out", str(out), "--quiet"]) == 0
    return out / "recording.rrd"


def text_rows(rrd: Path) -> int:
    rows = 0
    for chunk in RrdReader(str(rrd)).stream():
        if "TextLog:text" in chunk.to_record_batch().schema.names:
            rows += chunk.num_rows
    return rows


def assert_named(rrd: Path) -> dict[str, list[str]]:
    """Every scalar series carries a name ending in its unit."""
    series = recorded_series(rrd)
    assert series
    for entity, names in series.items():
        assert names, f"{entity}: unnamed series"
        for name in names:
            assert UNIT.search(name), f"{entity}: {name!r} names no unit"
    return series


def test_the_robot_bed_opens_on_the_table_its_image_and_its_errors(tmp_path):
    rrd = record(tmp_path, "epuck_random_walk", 12)
    views = recorded_views(rrd)
    platform = views["platform"]
    assert platform["kind"] == "3D" and platform["origin"] == "world"
    eye = platform["eye"]  # above the table's south edge, looking at its middle
    assert eye["position"][1] < -1.25 and eye["position"][2] > 1.0
    assert np.hypot(*eye["look_target"][:2]) < 0.2 and eye["eye_up"] == [0.0, 0.0, 1.0]
    assert views["global eye"] == {"name": "global eye", "kind": "2D",
                                   "origin": "world/global_eye", "eye": None}  # fmt: skip
    for name, origin in (("reference error (cm)", "errors/reference_cm"),
                         ("estimate error (cm)", "errors/estimate_cm")):  # fmt: skip
        assert views[name]["kind"] == "TimeSeries" and views[name]["origin"] == origin
    series = assert_named(rrd)
    assert series["/errors/reference_cm"] == [f"epuck{i} (cm)" for i in range(6)]
    entities = set(recorded_entities(rrd))
    for i in range(6):  # each robot drawn with its model's geoms, posed by its truth
        assert f"/world/robots/epuck{i}/truth/shape/cylinders" in entities
        assert f"/world/robots/epuck{i}/truth/shape/ellipsoids" in entities  # the wheels
    assert "/world/global_eye/detections" in entities
    assert (rrd.parent / "blueprint.rbl").stat().st_size > 500
    assert text_rows(rrd) == 0  # nothing went wrong: no text


def test_the_robot_bed_on_a_field_adds_its_histogram_and_kappa(tmp_path):
    rrd = record(tmp_path, "epuck_mcmc", 8)
    views = recorded_views(rrd)
    assert views["platform and field"]["eye"]["position"][2] > 1.0
    assert views["histogram (Fig. 4.14)"]["origin"] == "mcmc/histogram"
    assert views["κ (%)"]["origin"] == "mcmc/kappa_percent"
    series = assert_named(rrd)
    assert series["/mcmc/kappa_percent"] == ["κ (% of X)"]
    assert "/world/field" in set(recorded_entities(rrd))


def test_the_helicopter_view_follows_it_with_its_errors_inputs_and_solves(tmp_path):
    rrd = record(tmp_path, "heli_hover_lti", 6)
    views = recorded_views(rrd)
    room = views["flight room"]
    assert room["kind"] == "3D" and room["eye"]["tracking_entity"] == "room/mcx2/body"
    # Within a metre of the helicopter's start (0, 0, 1): its rotors are seen.
    start = np.array([0.0, 0.0, 1.0])
    assert np.linalg.norm(np.array(room["eye"]["position"]) - start) < 1.0
    for name in ("RMS error", "error (m)", "inputs", "MPC solve (ms)"):
        assert views[f"mcx2 {name}"]["kind"] == "TimeSeries"
    series = assert_named(rrd)
    assert series["/mcx2/rms_cm"] == ["x (cm)", "y (cm)", "z (cm)", "heading (deg)"]
    assert series["/mcx2/inputs"][2] == "thrust u_z (0..1)"
    entities = set(recorded_entities(rrd))
    for shape in ("cylinders", "capsules", "ellipsoids"):  # rotor discs, fuselage, markers
        assert f"/room/mcx2/body/shape/{shape}" in entities
    assert text_rows(rrd) == 1  # the controller's name, once (not a line a tick)


def test_a_formation_has_a_tab_per_helicopter(tmp_path):
    rrd = record(tmp_path, "heli_formation", 2)
    views = recorded_views(rrd)
    for h in ("h1", "h2", "h3"):
        assert views[f"{h} RMS error"]["origin"] == f"{h}/rms_cm"
    assert views["flight room"]["eye"]["tracking_entity"] == "room/h1/body"
    assert_named(rrd)


def test_a_horizon_sweep_has_a_tab_per_horizon(tmp_path):
    rrd = record(tmp_path, "heli_horizon_sweep", 1)
    views = recorded_views(rrd)
    for n in (2, 7, 18, 60, 110):  # each flight its room, following it, and its series
        room = views[f"N{n} flight room"]
        assert room["origin"] == f"N{n}/room"
        assert room["eye"]["tracking_entity"] == f"N{n}/room/mcx2/body"
        assert views[f"N{n} mcx2 RMS error"]["origin"] == f"N{n}/mcx2/rms_cm"
    assert_named(rrd)


def test_auropas_opens_on_the_platform_its_cameras_and_their_detections(tmp_path):
    rrd = record(tmp_path, "ptz_patrol_slp", 8)
    views = recorded_views(rrd)
    assert views["platform"]["eye"]["position"][2] > 1.0
    for cam in ("cam1", "cam2"):
        assert views[cam] == {"name": cam, "kind": "2D", "origin": f"ptz/{cam}/image",
                              "eye": None}  # fmt: skip
    assert views["detection events"]["kind"] == "TimeSeries"
    series = assert_named(rrd)
    assert series["/ptz/cam1/detections"] == ["cam1 (detection events)"]
    assert "/ptz/cam1/image/detections" in set(recorded_entities(rrd))


SNAPSHOT = [sys.executable, str(ROOT / "tools" / "snapshot_recording.py")]


def test_the_snapshot_tool_skips_with_the_reason_where_chromium_is_missing(tmp_path):
    got = subprocess.run([*SNAPSHOT, str(tmp_path / "x.rrd"), "--at", "1", "--out",
                          str(tmp_path)], capture_output=True, text=True,
                         env={"PATH": "/nonexistent", "CHROMIUM": ""})  # fmt: skip
    assert got.returncode == 77
    assert "skipped: no Chromium: install the system's (apt-get install chromium)" in got.stderr


def chromium_missing() -> str | None:
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import snapshot_recording
    finally:
        sys.path.pop(0)
    return snapshot_recording.missing()


@pytest.mark.skipif(chromium_missing() is not None, reason=f"{chromium_missing()}")
def test_the_snapshot_tool_shows_the_helicopter_in_the_real_viewer(tmp_path):
    rrd = record(tmp_path, "heli_hover_lti", 4)
    got = subprocess.run([*SNAPSHOT, str(rrd), "--at", "3", "--out", str(tmp_path / "png"),
                          "--name", "hover", "--size", "1280x720"],
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert got.returncode == 0, got.stderr
    img = cv2.imread(str(tmp_path / "png" / "hover_3s.png"))
    assert img.shape == (720, 1280, 3)
    # The 3-D view (left 60 %) holds the fuselage's red, as the model colours it
    # (0.85, 0.1, 0.1); the viewer's own chrome has none.
    b, g, r = (img[:, :768].astype(int)[..., k] for k in range(3))
    red = (r > 100) & (r > 2 * g) & (r > 2 * b)
    assert red.sum() > 1000
    # The time series (right) drew lines: far from a blank panel.
    assert len(np.unique(img[:, 800:].reshape(-1, 3), axis=0)) > 50
