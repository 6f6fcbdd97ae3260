"""The family of AuRoPaS layouts (issue 34, part 1): drawn by the stated rule."""

import numpy as np
import pytest

from rcsim.beds import build_bed
from rcsim.beds.auropas.layouts import Rule, draw_layout
from rcsim.config import ScenarioError, load_scenario
from rcsim.world import platform_geometry

HALF = platform_geometry().search_half_size


@pytest.mark.parametrize("index", range(12))
def test_a_drawn_layout_is_the_thesis_kind(index):
    """More important squares than cameras, two of importance 5, one way-point the
    designer left out, the squares off their way-points, everything on the search space;
    the same layout for the same index."""
    rule = Rule()
    lay = draw_layout(index, HALF)
    assert lay == draw_layout(index, HALF)
    wps, squares = np.array(lay["waypoints"]), np.array(lay["squares"])
    assert rule.waypoints[0] <= len(wps) <= rule.waypoints[1]
    assert len(squares) == len(wps) - 1 > 2  # more than the two cameras
    assert np.sum(squares[:, 3] == 1.0) >= 2 and lay["floor"] == pytest.approx(0.2)
    assert np.all(np.abs(wps[:, :2]) <= np.array(HALF) - rule.margin + 1e-12)
    assert np.all(np.abs(squares[:, :2]) + squares[:, 2:3] <= np.array(HALF) + 1e-12)
    gaps = np.hypot(*(wps[:, None, :2] - wps[None, :, :2]).transpose(2, 0, 1))
    assert np.all(gaps[~np.eye(len(wps), dtype=bool)] >= rule.min_gap)
    near = np.min(np.hypot(*(squares[:, None, :2] - wps[None, :, :2]).transpose(2, 0, 1)), 1)
    assert np.all(near <= rule.offset[1] + 1e-9)  # each square beside a way-point
    assert np.all(set(wps[:, 2]) <= set(range(1, 6)))


def test_the_layouts_differ():
    drawn = [draw_layout(k, HALF) for k in range(10)]
    assert len({len(d["waypoints"]) for d in drawn}) > 1
    assert len({round(d["waypoints"][0][0], 6) for d in drawn}) == 10


def test_a_scenario_takes_its_layout_and_the_static_cameras_the_top_and_bottom_fives():
    s = load_scenario("ptz_patrol_static", {"layout": 4})
    lay = draw_layout(4, HALF)
    assert [tuple(w) for w in s.evaders.waypoints] == lay["waypoints"]
    assert [tuple(q) for q in s.importance.squares] == lay["squares"]
    bed = build_bed(s.model_copy(update={"perception": False}))
    fives = [q for q in lay["squares"] if q[3] == 1.0]
    top, bottom = max(fives, key=lambda q: q[1]), min(fives, key=lambda q: q[1])
    for rig, square in zip(bed.rigs, (top, bottom), strict=True):
        held = rig.cam.centre_ground(*rig.strategy.references(None)[0])
        assert np.hypot(*(held - square[:2])) < 0.01
    bed.close()
    with pytest.raises(ScenarioError, match=r"layout: a drawn layout sets evaders\.waypoints"):
        load_scenario("ptz_patrol_static", {"layout": 1, "evaders": {"waypoints": [[0, 0, 1]]}})
