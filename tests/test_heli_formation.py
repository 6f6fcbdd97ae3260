"""Leader-follower formation (6.41)–(6.43): three helicopters in one room (issue 3)."""

import math

import numpy as np
import pytest

from controllers.heli.formation import FollowReference, omega
from controllers.heli.model import NX, HeliParams
from rcsim.beds.heli.bed import HeliBed
from rcsim.config import ScenarioError, load_scenario, parse_scenario

THESIS = HeliParams(kx=-0.5, ky=-0.4, kpsi=-5.0, bx=17.7, by=20.9, bz=17.8, bpsi=111.0)


class _Leader:
    """A leader's controller as the follower sees it: its last state and plan."""

    def __init__(self, x0, plan_x, plan_u):
        self.last_x = x0
        self.mpc = type("Plan", (), {"plan_x": plan_x, "plan_u": plan_u})()


def test_the_follower_reference_is_the_rotated_offset_leader_plan():
    N = 4
    x0 = np.zeros(NX)
    x0[:4] = 0.1, 0.2, 1.0, 0.3
    plan_x = np.tile(x0, (N, 1))
    plan_x[:, 4] = 1.0  # flying forward at 1 m/s in its heading frame
    plan_u = np.tile([0.2, 0.0, 0.55, 0.0], (N, 1))
    d = (0.0, 0.0, 0.5, 0.0, math.pi / 2)  # 0.5 m to the left, turned a quarter
    ref = FollowReference(_Leader(x0, plan_x, plan_u), [d], THESIS)
    xr, ur = ref.window(THESIS, 0.0, N)
    assert xr.shape == (N + 1, NX) and ur.shape == (N, 4)
    assert np.allclose(xr[:, :4], x0[:4] + d[1:])
    # Leader's forward is the follower's right (−y_B) when the follower is turned +90°.
    assert np.allclose(xr[1:, 4:6], [[0.0, -1.0]] * N, atol=1e-12)
    assert np.allclose(ur[:, :2], [[0.0, -0.2]] * N, atol=1e-12)
    assert np.allclose(omega(0.0), np.eye(NX))


def test_three_helicopters_hold_their_formation_through_offset_steps():
    s = load_scenario("heli_formation")
    f = s.formation
    # Compress the timeline: the leader steps at 4 s, d12 at 8 s.
    ref = s.reference.model_copy(update={"points": [(0.0, 0, 0, 1.0, 0), (4.0, 0.3, 0, 1.2, 0)]})
    h2 = f.followers[0].model_copy(
        update={"offsets": [(0.0, 0, 0.5, 0, 0), (8.0, -0.3, 0.5, 0, 0)]}
    )
    s = s.model_copy(
        update={
            "duration": 16.0,
            "settle": 2.0,
            "reference": ref,
            "formation": f.model_copy(update={"followers": [h2, f.followers[1]]}),
        }
    )
    bed = HeliBed(s)
    r = bed.run(progress=False)
    assert r["status"] == "completed" and r["solver_fallbacks"] == 0
    form = r["formation"]
    for name in ("h2", "h3"):
        assert form[name]["solver_fallbacks"] == 0 and form[name]["constraint_violations"] == 0
        assert form[name]["rms_cm"]["y"] < 3.0, form[name]
    # h3 keeps its offset through the leader's step; h2's own 0.3 m step counts as error.
    assert form["h3"]["rms_cm"]["x"] < 3.0 and form["h2"]["rms_cm"]["x"] < 8.0, form
    assert "implied_h2-h3" in form
    lead, h2pose, h3pose = bed.craft[0].pose(), bed.craft[1].pose(), bed.craft[2].pose()
    assert np.allclose(lead[:2], [0.3, 0.0], atol=0.03)
    assert abs(lead[2] - 1.2) < 0.08  # the LTV design has no z integrator (Fig. 6.6)
    # Followers track the leader's plan, not its pose: in z the leader sits below its own
    # plan (no z integrator), so only x and y are held tightly.
    assert np.allclose(h2pose[:2] - lead[:2], [-0.3, 0.5], atol=0.03)
    assert np.allclose(h3pose[:2] - lead[:2], [0.0, -0.5], atol=0.03)
    assert abs(h2pose[2] - lead[2]) < 0.1 and abs(h3pose[2] - lead[2]) < 0.1


def test_table_6_1_s_formation_flies_lti_followers_through_a_heading_step():
    """heli_formation_thesis as the lab flew it (§6.6.2): every helicopter under the LTI at
    N = 10; the leader's quarter turn leaves the followers in their places, turned with it."""
    s = load_scenario("heli_formation_thesis")
    assert s.controller.kind == "lti" and all(f.kind == "lti" for f in s.formation.followers)
    ref = s.reference.model_copy(
        update={"points": [(0.0, 0, 0, 1.0, 0), (3.0, 0, 0, 1.0, math.pi / 2)]}
    )
    bed = HeliBed(s.model_copy(update={"duration": 12.0, "settle": 1.0, "reference": ref}))
    r = bed.run(progress=False)
    assert r["status"] == "completed" and r["solver_fallbacks"] == 0
    assert r["formation"]["h2"]["controller"].startswith("lti"), r["formation"]["h2"]
    lead, h2, h3 = (c.pose() for c in bed.craft)
    assert abs(lead[3] - math.pi / 2) < 0.05
    for pose, dy in ((h2, 0.5), (h3, -0.5)):
        assert np.allclose(pose[:3] - lead[:3], [0.0, dy, 0.0], atol=0.05), (pose, lead)
        assert abs(pose[3] - math.pi / 2) < 0.05


def test_formation_scenario_errors_name_the_field():
    base = load_scenario("heli_formation").model_dump()
    fol = base["formation"]["followers"]
    with pytest.raises(ScenarioError, match="followers: names must differ"):
        parse_scenario({**base, "formation": {"followers": [fol[0], fol[0]]}})
    with pytest.raises(ScenarioError, match="offsets: times must start at 0"):
        bad = {**fol[0], "offsets": [[1.0, 0, 0.5, 0, 0]]}
        parse_scenario({**base, "formation": {"followers": [bad]}})


def test_a_formation_run_is_a_function_of_its_seed():
    s = load_scenario("heli_formation").model_copy(update={"duration": 4.0, "settle": 1.0})
    a, b = HeliBed(s).run(progress=False), HeliBed(s).run(progress=False)
    c = HeliBed(s.model_copy(update={"seed": 1})).run(progress=False)
    strip = lambda r: {k: v for k, v in r.items() if k != "timing"}  # noqa: E731
    assert strip(a) == strip(b) and strip(a)["formation"] != strip(c)["formation"]


def test_a_plan_that_came_late_is_read_from_its_age_on():
    rng = np.random.default_rng(0)
    plan_x, plan_u = rng.normal(size=(10, NX)), rng.normal(size=(10, 4))
    leader = _Leader(np.zeros(NX), plan_x, plan_u)
    leader.plan_steps = 3  # the plan is three periods old
    ref = FollowReference(leader, [(0.0, 0.0, 0.0, 0.0, 0.0)], THESIS)
    xs, us = ref.window(THESIS, 0.0, 4)
    assert np.allclose(xs[0, :8], plan_x[2, :8])  # x_3 of the plan: the leader now
    assert np.allclose(xs[1:, :8], plan_x[3:7, :8]) and np.allclose(us, plan_u[3:7])


def test_the_leaders_plan_over_a_late_lossy_link_keeps_the_formation():
    s = load_scenario("heli_formation", {"duration": 20.0})
    link = {"latency_s": 0.06, "latency_jitter_s": 0.01, "drop_probability": 0.05}
    s = s.model_copy(update={"formation": s.formation.model_copy(
        update={"link": s.formation.link.model_copy(update=link)})})  # fmt: skip
    out = HeliBed(s).run(progress=False)
    f = out["formation"]
    ln = f["link"]
    assert ln["sent"] == 1000 and 25 < ln["dropped"] < 80
    assert 55.0 < ln["latency_ms"]["mean"] < 65.0
    assert 60.0 < ln["plan_age_ms"]["mean"] < 85.0  # its latency, rounded up to a period
    assert out["status"] == "completed"
    for name in ("h2", "h3"):
        assert max(f[name]["rms_cm"].values()) < 6.0


def test_followers_that_lose_their_leader_hover_in_place_and_say_when():
    s = load_scenario("heli_formation", {"duration": 18.0})
    link = {"latency_s": 0.02, "outages": [(10.0, 14.0)]}
    s = s.model_copy(update={"formation": s.formation.model_copy(
        update={"link": s.formation.link.model_copy(update=link)})})  # fmt: skip
    bed = HeliBed(s)
    out = bed.run(progress=False)
    f = out["formation"]
    assert f["link"]["lost_to_outages"] == 200  # 4 s of 50 Hz solves
    for name in ("h2", "h3"):
        (start, end), *more = f[name]["leader_lost"]
        # Lost when the last plan (10 steps, 0.2 s) ran out; back with the first new one.
        assert not more and start == pytest.approx(10.2, abs=0.05)
        assert end == pytest.approx(14.04, abs=0.05)
        assert max(f[name]["rms_cm"].values()) < 6.0 and out["status"] == "completed"


def test_a_follower_switches_between_ltv_and_lti_mid_flight_and_keeps_its_place():
    s = load_scenario("heli_formation", {"duration": 16.0})
    fol = list(s.formation.followers)
    fol[0] = fol[0].model_copy(update={"switches": [(6.0, "lti"), (11.0, "ltv")]})
    s = s.model_copy(update={"formation": s.formation.model_copy(update={"followers": fol})})
    out = HeliBed(s).run(progress=False)
    f = out["formation"]
    assert f["h2"]["controller_switches"] == 2 and f["h3"]["controller_switches"] == 0
    assert out["status"] == "completed" and max(f["h2"]["rms_cm"].values()) < 6.0
    with pytest.raises(ScenarioError, match=r"followers\[0\]\.switches: a switch after the end"):
        base = s.model_dump(mode="json")
        base["formation"]["followers"][0]["switches"] = [[100.0, "lti"]]
        parse_scenario(base)


def test_a_five_helicopter_chain_follows_one_link_at_a_time():
    s = load_scenario("heli_chain", {"duration": 10.0})
    out = HeliBed(s).run(progress=False)
    f = out["formation"]
    assert out["status"] == "completed"
    assert [f[n]["leader"] for n in ("h2", "h3", "h4", "h5")] == ["h1", "h2", "h3", "h4"]
    for n in ("h2", "h3", "h4", "h5"):  # each to its place by the one before it
        assert max(f[n]["rms_cm"].values()) < 6.0
    base = s.model_dump(mode="json")
    base["formation"]["followers"][1]["leader"] = "h5"  # not yet solved when h3 solves
    with pytest.raises(ScenarioError, match=r"followers\[1\]\.leader: 'h5' is neither h1"):
        parse_scenario(base)
    base["formation"]["followers"][1]["leader"] = "h2"
    base["formation"]["followers"][3]["offsets"] = [[0.0, 0.6, 0.6, 0.0, 0.0]]
    with pytest.raises(ScenarioError, match=r"followers\[3\]\.offsets\[0\].*outside"):
        parse_scenario(base)  # the chain's end beyond the room


def test_a_follower_reassigned_to_another_leader_mid_flight_keeps_its_place():
    fol = [
        {"name": "h2", "start": [0.0, 0.4, 1.0, 0.0], "offsets": [[0.0, 0.0, 0.4, 0.0, 0.0]]},
        {"name": "h3", "start": [0.0, -0.4, 1.0, 0.0], "reassign": [[6.0, "h2"]],
         "offsets": [[0.0, 0.0, -0.4, 0.0, 0.0], [6.0, 0.0, -0.8, 0.0, 0.0]]},
    ]  # fmt: skip
    base = load_scenario("heli_formation", {"duration": 12.0}).model_dump(mode="json")
    base["formation"]["followers"] = fol
    out = HeliBed(parse_scenario(base)).run(progress=False)
    f = out["formation"]
    assert out["status"] == "completed"
    assert f["h3"]["leader"] == "h2" and f["h3"]["reassigned"] == [[6.0, "h2"]]
    assert max(f["h3"]["rms_cm"].values()) < 6.0  # to h2's pose + d after 6 s
    fol[1]["reassign"] = [[6.0, "h4"]]
    with pytest.raises(ScenarioError, match=r"followers\[1\]\.reassign\[0\]: 'h4' is neither"):
        parse_scenario(base)


def test_a_formation_whose_rotors_would_touch_is_refused_at_load_naming_the_field():
    """Two reaches of the mCX2 (rotor tip to rotor tip, 0.28 m) apart at the least: a
    start, or an offset that brings two places closer at any time, is refused."""
    with pytest.raises(ScenarioError, match=r"formation\.followers\[1\]\.start: h3 starts "
                       r"0\.200 m from h1, closer than two mCX2 reaches \(0\.28 m\)"):  # fmt: skip
        load_scenario("heli_formation", {"formation": {"followers": [
            {"name": "h2", "start": [0.0, 0.5, 1.0, 0.0], "offsets": [[0.0, 0.0, 0.5, 0.0, 0.0]]},
            {"name": "h3", "start": [0.0, -0.2, 1.0, 0.0],
             "offsets": [[0.0, 0.0, -0.5, 0.0, 0.0]]}]}})  # fmt: skip
    # h3's offset moves it next to h2 at 60 s: 0.1 m apart.
    with pytest.raises(ScenarioError, match=r"formation\.followers\[1\]\.offsets: h3's place "
                       r"comes 0\.100 m from h2's at t = 60\.00 s"):  # fmt: skip
        load_scenario("heli_formation", {"formation": {"followers": [
            {"name": "h2", "start": [0.0, 0.5, 1.0, 0.0], "offsets": [[0.0, 0.0, 0.5, 0.0, 0.0]]},
            {"name": "h3", "start": [0.0, -0.5, 1.0, 0.0],
             "offsets": [[0.0, 0.0, -0.5, 0.0, 0.0], [60.0, 0.0, 0.4, 0.0, 0.0]]}]}})  # fmt: skip
    load_scenario("heli_formation")  # the shipped one keeps its distance
