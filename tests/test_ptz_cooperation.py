"""Cooperative patrolling (issue 34, part 5): the exchange keeps the link's latency; RLP
draws a target the other camera is not heading for; SLP's shared view is a share."""

import numpy as np
import pytest

from controllers.ptz.cooperation import SharedView, distinct_targets
from rcsim.beds import build_bed
from rcsim.config import ScenarioError, load_scenario


def coop_bed(strategy: str, latency: float, **over):
    s = load_scenario(f"ptz_patrol_{strategy}", {
        "perception": False, "cooperation": {"enabled": True, "latency_s": latency}, **over,
    })  # fmt: skip
    return build_bed(s)


def test_the_peer_is_what_the_other_sent_a_latency_ago():
    bed = coop_bed("rlp", 1.0)
    bed.run(6.0, progress=False)
    now = bed.world.data.time
    peer = bed.rigs[0].strategy.context.peer()
    sent = [(t, z, h) for t, z, h in bed.rigs[1].sent if t + 1.0 <= now + 1e-9]
    assert set(peer) == {1}
    assert np.array_equal(peer[1][0], sent[-1][1]) and sent[-1][0] <= now - 1.0 + 1e-9
    newer = [t for t, *_ in bed.rigs[1].sent if t > sent[-1][0]]
    assert newer and min(newer) > now - 1.0  # the newer ones are still on their way
    bed.close()
    late = coop_bed("rlp", 5.0)
    late.run(4.0, progress=False)
    assert late.rigs[0].strategy.context.peer() == {}  # nothing has arrived yet
    late.close()


def test_distinct_targets_takes_out_the_others_square_and_falls_back_when_none_is_left():
    p = np.array([1.0, 2.0, 1.0])
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    q = distinct_targets(p, pts, np.array([0.5, 0.01]))
    assert q == pytest.approx([0.5, 0.0, 0.5])
    assert distinct_targets(p, pts, None) == pytest.approx(p / 4)
    one = distinct_targets(np.array([1.0]), pts[:1], pts[0])
    assert one == pytest.approx([1.0])  # nothing else to go to


def test_a_view_shares_all_of_itself_nothing_far_away_and_forgets_with_its_memory():
    bed = coop_bed("slp", 0.0)
    m, rig = bed.maps, bed.rigs[0]
    z = np.array(rig.cam.pan_tilt_for(np.array([0.0, 0.0])))
    far = np.array(rig.cam.pan_tilt_for(np.array([0.9, 0.6])))
    now = SharedView(m.coarse_B[0], m.coarse_B[0], m.coarse_importance, rig.grid, rig.grid)
    now.seen(0.0, z)
    assert now(z) == pytest.approx(1.0) and now(far) == 0.0
    now.seen(1.0, far)  # no memory: only the current view counts
    assert now(z) == 0.0 and now(far) == pytest.approx(1.0)
    lately = SharedView(m.coarse_B[0], m.coarse_B[0], m.coarse_importance, rig.grid,
                        rig.grid, memory=5.0)  # fmt: skip
    lately.seen(0.0, z)
    lately.seen(5.0, far)  # z's view was seen 5 s ago: e^-1 of it counts
    assert lately(z) == pytest.approx(np.exp(-1.0), rel=1e-6)
    cross = SharedView(m.coarse_B[0], m.coarse_B[1], m.coarse_importance, rig.grid,
                       bed.rigs[1].grid)  # fmt: skip
    cross.seen(0.0, np.array(bed.rigs[1].cam.pan_tilt_for(np.array([0.0, 0.0]))))
    assert 0.0 < cross(z) <= 1.0  # both on the centre: they share some of it
    bed.close()


def test_cooperating_slp_cameras_discount_what_the_other_saw_lately():
    """At 0.8 deg/s over 300 s the other's recent views (5 s) cut C somewhere; with a
    memory of 0 (its current view alone) they never did on this layout (docs)."""
    bed = coop_bed("slp", 0.1, slp={"speed_deg_s": 0.8})
    factors = []
    for rig in bed.rigs:
        slp = rig.strategy.slp
        inner = slp.discount

        def recorded(x, inner=inner):
            factors.append(inner(x))
            return factors[-1]

        slp.discount = recorded
    bed.run(300.0, progress=False)
    bed.close()
    f = np.array(factors)
    assert len(f) == 2 * 1200 and 0.0 <= f.min() and f.max() <= 1.0
    assert np.mean(f < 1.0) > 0.01


def test_cooperating_rlp_cameras_head_for_different_squares():
    """Independent, the two cameras head for the same square now and then; cooperating,
    never once they have each drawn a target knowing the other's (their first draws are
    made before anything is exchanged)."""
    shares = {}
    for realism, seed, coop in [("ideal", 0, False), ("ideal", 0, True), ("lab", 2, True)]:
        s = load_scenario("ptz_patrol_rlp", {
            "perception": False, "realism": realism, "seed": seed,
            "cooperation": {"enabled": coop, "latency_s": 0.1},
        })  # fmt: skip
        bed = build_bed(s)
        r = bed.run(120.0, progress=False)
        later = np.array(bed.together[80:])  # after 20 s
        shares[realism, coop] = (r["cameras_heading_together"], later.mean())
        assert sum(rig.strategy.switches for rig in bed.rigs) > 10
        bed.close()
    assert shares["ideal", False][0] > 0.05 and shares["ideal", False][1] > 0.0
    # Under lab (the look-up's quantised aims, the PC's compute time) as well: two draws
    # made at once are resolved by the tie-break once heard of.
    assert shares["ideal", True][1] == 0.0 and shares["lab", True][1] == 0.0


def test_cooperation_is_refused_where_it_cannot_act():
    with pytest.raises(ScenarioError, match=r"cooperation\.enabled: only the shipped rlp and slp"):
        load_scenario("ptz_patrol_static", {"cooperation": {"enabled": True}})
