"""A formation's run-time changes: joining from a pad, leaving to land, the lead handed on
(the lab software's "adding or removing controlled agents during operation", §6.3), and
the downwash of one helicopter on another below it."""

import contextlib
import os

import numpy as np
import pytest

from rcsim.beds.heli.bed import HeliBed
from rcsim.beds.heli.craft import rest_height
from rcsim.config import ScenarioError, parse_scenario
from rcsim.config.base import read_yaml
from rcsim.devices.downwash import downwash_forces

WEIGHT = 0.028 * 9.81  # N, the mCX2 (model file)


def _changes(edit=None, **top) -> dict:
    """heli_formation_changes' mapping, `top` on top and `edit(mapping)` applied."""
    _, data = read_yaml("heli_formation_changes")
    data.update(top)
    if edit is not None:
        edit(data)
    return data


def _fly(data: dict) -> dict:
    bed = HeliBed(parse_scenario(data, "test"))
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):  # qpOASES' banner
        bed.summary_ = bed.run(progress=False)
    return bed


def test_a_helicopter_joins_the_lead_passes_and_the_old_leader_lands():
    bed = _fly(_changes())
    r = bed.summary_
    assert r["status"] == "completed" and r["solver_fallbacks"] == 0
    f = r["formation"]
    h1, h2, h3 = bed.craft
    # h3 took off at 10 s from its pad and reached its place after its two legs.
    assert f["h3"]["events"] == [[10.0, "join"]]
    assert 14.0 < f["h3"]["joined_at"] < 22.0
    assert max(f["h3"]["rms_cm"][a] for a in "xy") < 1.0  # in its place once there
    # h2 leads from 30 s; h1 follows it, then leaves at 40 s and sits on its pad.
    assert f["lead"] == "h2" and f["h2"]["leader"] is None and f["h3"]["leader"] == "h2"
    assert f["h1"]["events"] == [[30.0, "lead"], [40.0, "leave"]] or f["h1"]["events"] == [
        [40.0, "leave"]
    ]
    assert f["h1"]["landed_at"] < 55.0
    x, y, z, _ = h1.pose()
    assert abs(z - rest_height(bed.scene, 0)) < 0.003 and np.hypot(x, y) < 0.03  # its pad
    assert h1.plant.thrust < 1e-3  # rotors off
    # Every place kept through the changes: the reference (0, 0.2, 1) + h2's and h3's
    # offsets from h1, though h1 has gone.
    assert np.allclose(h2.pose()[:2], [0.0, 0.7], atol=0.03) and abs(h2.pose()[2] - 1) < 0.1
    assert np.allclose(h3.pose()[:2], [0.0, -0.3], atol=0.03)
    assert abs(h3.pose()[2] - 1.0) < 0.1  # the LTV at N = 10 wanders in z (below)


def test_a_joining_helicopter_leaves_the_others_alone():
    """h3 joining at 4 s against h3 on its pad throughout (downwash on): the others'
    errors move by less than 0.05 cm RMS (its climb is beside them, not under them)."""

    def no_hand_over(d, join=4.0):
        d["formation"].pop("lead"), d["formation"].pop("leave")
        d["formation"]["followers"][1]["join"] = join

    base = {"duration": 20.0, "plant": {"downwash": 1}}
    joined = _fly(_changes(no_hand_over, **base)).summary_
    alone = _fly(_changes(lambda d: no_hand_over(d, 100.0), **base)).summary_
    assert joined["formation"]["h3"]["joined_at"] < 14.0
    assert alone["formation"]["h3"]["rms_cm"]["x"] is None  # never in its place
    for a in "xyz":
        assert abs(joined["rms_cm"][a] - alone["rms_cm"][a]) < 0.05
        h2j, h2a = joined["formation"]["h2"]["rms_cm"][a], alone["formation"]["h2"]["rms_cm"][a]
        assert abs(h2j - h2a) < 0.05


def _set(path: str, value):
    """An edit of the mapping at a dotted path (list items by index)."""

    def edit(d):
        *keys, last = path.split(".")
        for k in keys:
            d = d[int(k)] if isinstance(d, list) else d[k]
        d[int(last) if isinstance(d, list) else last] = value

    return edit


@pytest.mark.parametrize(
    "path, value, match",
    [
        ("formation.lead", [[5.0, "h3"]], r"formation\.lead\[0\]: h3 is not in the air at 5\.0 s"),
        ("formation.leave", [[5.0, "h1"]], r"formation\.leave\[0\]: h1 leads at 5\.0 s; hand"),
        ("formation.leave", [[35.0, "h9"]], r"formation\.leave\[0\]: 'h9' is not a helicopter"),
        (
            "formation.followers.1.reassign",
            [[20.0, "h2"]],  # with the lead to h3 at 28 s, below
            r"formation\.lead\[0\]: the lead passes only to a direct follower.*h3 follows h2",
        ),
        (
            "formation.followers.1.reassign",
            [[5.0, "h2"]],
            r"followers\[1\]\.reassign\[0\]: h3 is not in the air at 5\.0 s",
        ),
        (
            "formation.followers.1.start",
            [-0.6, -0.6, 1.0, 0.0],
            r"followers\[1\].*start: h3 joins at 10\.0 s and waits on the floor.*z must be 0",
        ),
    ],
)
def test_changes_the_formation_cannot_make_are_refused_at_load(path, value, match):
    data = _changes(_set(path, value))
    if "h3 follows h2" in match:
        data["formation"]["lead"] = [[28.0, "h3"]]
    with pytest.raises(ScenarioError, match=match):
        parse_scenario(data, "test")


def test_the_wake_below_a_rotor_follows_momentum_theory():
    """Directly beneath, close: the flux through the disc is T(1 − e^{−2R²/b²}); it falls
    with depth (the jet widens) and with the horizontal offset."""
    r, rho, k = 0.095, 1.18, 0.1
    f = lambda dz, dx: downwash_forces(  # noqa: E731
        np.array([[0.0, 0.0, dz], [dx, 0.0, 0.0]]), np.array([WEIGHT, WEIGHT]), r, rho, k
    )
    top, bottom = f(0.3, 0.0)
    assert top == 0.0  # the lower wake does not reach up
    b = r + k * 0.3
    assert bottom == pytest.approx(WEIGHT * (1 - np.exp(-2 * r * r / (b * b))), rel=0.06)
    assert f(1.0, 0.0)[1] < bottom and f(0.3, 0.15)[1] < 0.3 * bottom
    assert f(0.3, 0.6)[1] == 0.0


def test_a_follower_under_its_leader_holds_its_place_against_the_wake():
    """Moved 0.4 m straight below its leader (at 5 s), the wake weighs ~0.6 of the
    follower's weight; its z integrator holds the place (LTI, N = 18: the LTV at the
    formation's N = 10 wanders ±7 cm in z by itself), and the thrust it holds beyond hover
    is the wake's share of its weight, as momentum theory has it."""

    def under(d):
        d["formation"].pop("lead"), d["formation"].pop("leave")
        d["formation"]["horizon"] = 18
        d["formation"]["followers"][0].update(
            start=[0.4, 0.0, 0.6, 0.0],
            offsets=[[0.0, 0.4, 0.0, -0.4, 0.0], [5.0, 0.0, 0.0, -0.4, 0.0]],
            switches=[[0.2, "lti"]],
        )
        d["formation"]["followers"][1]["join"] = 100.0

    hover = {"kind": "setpoints", "points": [[0.0, 0.0, 0.0, 1.0, 0.0]]}
    lti = {"kind": "lti", "horizon": 18}
    bed = _fly(
        _changes(
            under,
            duration=30.0,
            settle=12.0,
            plant={"downwash": 1},
            reference=hover,
            controller=lti,
        )
    )
    assert bed.summary_["status"] == "completed"
    r = bed.summary_["formation"]["h2"]
    hub = np.array([[0.0, 0.0, 1.035], [0.0, 0.0, 0.635]])
    share = downwash_forces(hub, np.array([WEIGHT, WEIGHT]), 0.095, 1.18, 0.1)[1] / WEIGHT
    assert 0.5 < share < 0.75
    held = r["offset_estimate"]["input"][2]  # u_z beyond hover, the last 5 s
    assert held == pytest.approx(share * 9.81 / 17.8, rel=0.1)
    assert r["rms_cm"]["z"] < 5.0 and max(r["rms_cm"]["x"], r["rms_cm"]["y"]) < 1.0
    assert bed.summary_["rms_cm"]["z"] < 1.0  # the leader above does not feel it
