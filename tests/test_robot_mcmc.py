"""Algorithm 3.1 on the robot bed (§4.5.2–4.5.3): the bed's chains are the library's, the
clearance rule keeps robots apart, the measurement is the step start's, and the
point-vehicle twin localises the maximum of (4.45)."""

import numpy as np
import pytest
import yaml

from controllers.common.roles import GroupPlanner
from controllers.epuck.mcmc_planner import MCMCGroupPlanner
from controllers.mcmc.domains import Rectangle
from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.metrics import bin_index
from controllers.mcmc.samplers import ChainState, HeadingBias, MCMCParams, RobotPlanner, Sampler
from rcsim.beds.robot.field import FieldBed, bed_field, bed_sampler
from rcsim.config import ScenarioError, load_scenario, parse_scenario
from rcsim.config.base import read_yaml
from rcsim.world import platform_geometry


def scenario(**mcmc):
    _, data = read_yaml("epuck_mcmc")
    data["mcmc"] = {**data["mcmc"], **mcmc}
    return data


@pytest.mark.parametrize("bias", [None, HeadingBias(np.deg2rad(45.0))])
def test_bed_planner_issues_the_kernels_reference_sequence(bias):
    """Robots too far apart to restrict each other: the group planner's references are
    those of the library's per-robot planner (itself the engine's chain, test_mcmc_forms)
    for the same streams, poses and measurements."""
    dom = Rectangle(-50.0, 50.0, -50.0, 50.0)
    sampler = Sampler(dom, MCMCParams(0.2 / 3.6, 3.6, 0.05, 12.0, 0.51, 0.0101), bias=bias)
    rng = np.random.default_rng(3)
    starts = np.array([[-20.0, -20.0, 0.3], [20.0, 0.0, 2.0], [0.0, 25.0, -1.0]])
    y0 = rng.uniform(0, 1, 3)
    group = MCMCGroupPlanner(sampler, starts, y0, seed=11, clearance=0.2)
    assert isinstance(group, GroupPlanner)
    lone = [
        RobotPlanner(
            sampler,
            ChainState(
                starts[i : i + 1, :2].copy(),
                starts[i : i + 1, 2].copy(),
                np.array([0.2 / 3.6]),
                starts[i : i + 1, :2].copy(),
                y0[i : i + 1],
            ),
            seed=11,
            run=0,
            vehicle=i,
        )
        for i in range(3)
    ]
    poses = starts.copy()
    for _ in range(300):
        y = rng.uniform(0, 1, 3)
        refs = group.plan(poses, y)
        for i, p in enumerate(lone):
            nominal, heading = p.plan(poses[i, :2], y[i])
            assert np.array_equal(refs[i, :2], nominal) and refs[i, 2] == heading
        poses = refs + np.c_[rng.uniform(-0.02, 0.02, (3, 2)), np.zeros(3)]
    assert group.forced == group.cornered == 0


def test_a_cornered_robot_waits_and_turns_on_the_spot():
    """Boxed in by a ring of standing robots, no heading is admissible: the robot keeps
    its heading to x_{k+1}, then waits there (reference = its pose), counted."""
    dom = Rectangle(-5.0, 5.0, -5.0, 5.0)
    sampler = Sampler(dom, MCMCParams(0.2 / 3.6, 3.6, 0.05, 12.0, 0.51, 0.0101))
    ring = [
        [0.2 + 0.24 * np.cos(a), 0.24 * np.sin(a), 0.0] for a in np.linspace(0, 2 * np.pi, 9)[:-1]
    ]
    starts = np.array([[0.0, 0.0, 0.0], *ring])
    group = MCMCGroupPlanner(sampler, starts, np.zeros(9), seed=0, clearance=0.2)
    group.chains[0].theta = 0.0
    for c in group.chains[1:]:
        c.hold = True  # the ring stands where it is
    refs = group.plan(starts, np.zeros(9))
    assert group.cornered >= 1 and group.chains[0].hold
    assert np.allclose(refs[0], [0.2, 0.0, 0.0])  # on to x_{k+1}, heading kept
    poses = starts.copy()
    poses[0] = refs[0]
    refs = group.plan(poses, np.zeros(9))
    assert np.allclose(refs[0, :2], poses[0, :2])  # waits where it is
    assert group.waits >= 1


def test_collision_avoidance_keeps_every_pair_apart_on_a_crowded_run():
    """Fourteen robots, twice the thesis' group, for 3 minutes: no contact, every centre
    distance above the robot's diameter, and the rule did have to act."""
    data = scenario()
    data.update(duration=180.0, perception=False)
    data["robots"] = {"count": 14, "start": "random"}
    bed = FieldBed(parse_scenario(data))
    s = bed.run(progress=False)
    sep = s["separation"]
    assert s["status"] == "completed" and s["robot_contacts"] == 0
    assert sep["min_seen_cm"] > sep["robot_diameter_cm"]
    assert s["mcmc"]["forced_turns_near_robots"] > 0
    assert s["field"]["samples"] == 14 * 50  # x_1 … x_50 of every robot, t = 3.6 … 180 s


def test_the_measurement_is_the_step_starts():
    """What the chains get at t_k is the field where robot i stands at t_k (measured pose
    ≈ truth), not at the reference it is sent to, 20 cm on."""
    data = scenario()
    data.update(duration=3 * 3.6 + 0.1, perception=False)
    bed = FieldBed(parse_scenario(data))
    bed.run(progress=False)
    t, poses, y = bed.measured[-1]
    assert t == pytest.approx(3 * 3.6)
    truth = bed.world.poses()
    assert np.allclose(y, np.clip(bed.field(poses[:, :2]), 0, 1))
    refs = bed.references
    at_ref = np.clip(bed.field(refs[:, :2]), 0, 1)
    at_truth = np.clip(bed.field(truth[:, :2]), 0, 1)
    assert np.max(np.abs(at_truth - at_ref)) > 5 * np.max(np.abs(at_truth - y)) + 1e-6


def test_a_long_idealised_run_concentrates_at_the_global_maximum_of_4_45():
    """The twin of Fig. 4.14 (left): 7 point vehicles × 4218 steps through the engine.
    The maximiser's bin is among the first few taken (κ ≤ 5 %), and the mass within 20 cm
    of the strongest source is well above its area share (SPEC §1: a turn decided from
    the step end's measurement would leave the interior uniform)."""
    s = load_scenario("epuck_mcmc")
    bounds = platform_geometry().search_bounds
    sampler = bed_sampler(s.mcmc, s.navigation.T_nav, bounds)
    field = bed_field(s.field, bounds, np.random.default_rng(0))
    res = simulate(sampler, lambda rg: field, [0], Mission(7, 4218, 0, 0.0, (24, 17)))[0]
    assert res.kappa[-1] <= 0.05
    h = res.final.reshape(24, 17)
    assert h.sum() == 7 * 4218
    # The strongest source, (40, 40) cm, lies on the edge between x-bins 3 and 4.
    top = np.array(np.unravel_index(np.argmax(h), h.shape))
    own = np.array(np.unravel_index(bin_index(field.maximiser(), bounds, (24, 17)), h.shape))
    assert np.max(np.abs(top - own)) <= 1
    xmin, xmax, ymin, ymax = bounds
    cx = xmin + (np.arange(24) + 0.5) * (xmax - xmin) / 24
    cy = ymin + (np.arange(17) + 0.5) * (ymax - ymin) / 17
    near = np.hypot(
        *(np.stack(np.meshgrid(cx, cy, indexing="ij")) - field.maximiser()[:, None, None])
    )
    share = h[near < 0.2].sum() / h.sum()
    assert share > 1.5 * np.mean(near < 0.2)  # 1.8x here; a uniform interior gives 1x


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ({"field": {"sources": [[40, 40], [300, 50]], "weights": [1, 0.5],
                    "rates": [0.06, 0.07]}}, "field.sources[1]"),
        ({"field": {"weights": [1.0, 0.4]}}, "field.weights"),
        ({"field": {"kind": "gaussian"}}, "field"),
        ({"robots": {"count": 60}}, "robots.count"),
        ({"mcmc": {"clearance": 0.12}}, "mcmc.clearance"),
        ({"mcmc": {"step": 0.1, "r_d": 0.02}}, "mcmc.step"),
        ({"navigation": {"T_nav": 3.0}}, "navigation.T_nav"),
        ({"navigation": {"turn_radius": "wheel_limit"}}, "navigation.turn_radius: wheel_limit"),
        ({"mcmc": {"share_best": True}}, "mcmc.share_best"),
        ({"mcmc": {"variable_speed": {"v_min": 0.01}}}, "mcmc.variable_speed.v_min"),
    ],
)  # fmt: skip
def test_impossible_settings_are_refused_naming_the_field(edit, field):
    data = scenario()
    for key, value in edit.items():
        data[key] = {**data.get(key, {}), **value}
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        parse_scenario(data)


def test_the_shipped_mcmc_scenarios_load_with_their_extensions():
    for name, check in [
        ("epuck_mcmc", lambda m: m.bias is None and m.variable_speed is None),
        ("epuck_mcmc_vv", lambda m: m.variable_speed is not None),
        ("epuck_mcmc_nh", lambda m: m.bias is not None and not m.share_best),
        ("epuck_mcmc_share", lambda m: m.bias is not None and m.share_best),
    ]:
        s = load_scenario(name)
        assert s.planner == "mcmc" and s.robots.count == 7 and check(s.mcmc)
    assert yaml.safe_load(open("scenarios/epuck_mcmc.yaml"))["duration"] == 1800.0


def test_the_comparison_runs_bed_and_twin_resumes_and_engines_agree(tmp_path):
    """A small Figs. 4.14-4.15 comparison end to end: bed runs through the scenario sweep,
    the twin through the engine, the side-by-side written; a rerun takes the runs on disk;
    a worker per core gives the same runs as this process."""
    from rcsim.engines import LocalEngine, ProcessEngine
    from rcsim.robot_mcmc_study import compare, load_comparison
    from rcsim.scenario_sweep import run_one

    scen = tmp_path / "bed.yaml"
    scen.write_text(yaml.safe_dump({"extends": "epuck_mcmc", "name": "bed", "perception": False}))
    spec_file = tmp_path / "cmp.yaml"
    spec_file.write_text(
        yaml.safe_dump(
            {"testbed": "robot_mcmc", "name": "cmp", "scenario": str(scen), "runs": 2,
             "duration": 120.0, "twin_runs": 30, "twin_long_steps": 500, "minutes": [1, 2]}
        )
    )  # fmt: skip
    spec = load_comparison(spec_file)
    r = compare(spec, tmp_path / "a", LocalEngine(run_one), log=lambda m: None)
    assert r["bed_completed"] == 2 and r["bed_samples"] == 2 * 7 * 33
    assert r["bed_robot_contacts"] == 0 and r["twin_long_samples"] == 7 * 500
    assert [row["twin"]["runs"] for row in r["rows"]] == [30, 30]
    assert 0 < r["rows"][1]["twin"]["kappa_at_xi"] <= 1 and len(r["rows_fine"]) == 2
    lo, hi = r["rows"][1]["twin"]["median_kappa_interval"]
    assert lo <= r["rows"][1]["twin"]["median_kappa"] <= hi
    assert r["twin_share_near"] > r["area_share_near"] > 0  # the corner source draws samples
    for f in ("comparison.md", "comparison.json", "fig_4_14.png", "fig_4_15.png"):
        assert (tmp_path / "a" / f).stat().st_size > 0
    seed0 = tmp_path / "a" / "bed" / "base" / "seed_0.json"
    mtime = seed0.stat().st_mtime_ns
    again = compare(spec, tmp_path / "a", LocalEngine(run_one), log=lambda m: None)
    assert seed0.stat().st_mtime_ns == mtime and again["rows"] == r["rows"]
    other = compare(spec, tmp_path / "b", ProcessEngine(run_one), log=lambda m: None)
    assert other["rows"] == r["rows"] and other["bed_samples"] == r["bed_samples"]
    with pytest.raises(ScenarioError, match="minutes"):
        load_comparison(spec_file, {"minutes": [5]})


def test_the_biased_proposal_on_its_grid_only_returns_admissible_headings():
    """NH with its bias pointing out of X and robots on the other side: the 64 biased
    draws fail and the truncated normal is drawn on the heading grid; every heading it
    returns keeps the next-next position in Xn and the segment clear (an invalid one had
    driven a robot off the table: the grid marked invalid headings with −inf, which
    fast-math may not compare)."""
    from controllers.mcmc import kernel as K
    from controllers.mcmc.streams import PLANNER, states

    dom = Rectangle(-1.2, 1.2, -0.875, 0.875)
    sampler = Sampler(
        dom, MCMCParams(0.2 / 3.6, 3.6, 0.05, 12.0, 0.51, 0.0101),
        bias=HeadingBias(np.deg2rad(10.0)),
    )  # fmt: skip
    x, theta = np.array([-0.85, 0.0]), np.pi  # heading out: the turn is forced
    obs = np.array([[-0.85 + 0.3 * np.cos(a), 0.3 * np.sin(a)] * 2 for a in (-0.4, 0.0, 0.4)])
    stream = states(5, [(0, 0)], PLANNER)
    best = ((-1.15, 0.0), 0.9)  # the memory lies beyond the edge: the bias points out
    for _ in range(300):
        s = sampler.step(x, theta, 0.2 / 3.6, best, 0.2, stream, 0, (0.2, x), obs, 0.2)
        assert s is not None
        nx, ny, th = s[K.S_X], s[K.S_Y], s[K.S_TH]
        assert dom.contains(np.array([nx + 0.2 * np.cos(th), ny + 0.2 * np.sin(th)]), 0.1)
        end = (nx + 0.2 * np.cos(th), ny + 0.2 * np.sin(th))
        assert K.clear_of(obs, nx, ny, *end, 0.2)


def test_on_the_local_trap_field_a_greedy_climber_stays_and_the_sampler_finds_the_maximum():
    """Issue 33, part 2: scenarios/epuck_mcmc_local_trap.yaml's strong local peak holds a
    greedy climber started beside it (docs/examples' planner, point robots standing at
    their references), while Alg. 4.4's twin finds the global maximum in most runs."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    import local_trap

    sc = load_scenario(local_trap.GREEDY)
    bounds = platform_geometry().search_bounds
    field = bed_field(sc.field, bounds, np.random.default_rng(0))
    top, local = field.positions
    assert np.array_equal(field.maximiser(), top) and len(field.maxima(tie=0.5)) == 2
    a = np.linspace(0, 2 * np.pi, 8)[:-1]
    poses = np.column_stack([local + 0.3 * np.stack([np.cos(a), np.sin(a)], 1), a])
    climber = local_trap.climber(sc, poses, 0)
    nearest = np.inf  # of any robot to the global peak
    for _ in range(round(600 / sc.navigation.T_nav)):  # 10 min
        poses = np.asarray(climber.plan(poses, np.minimum(field(poses[:, :2]), 1.0)))
        nearest = min(nearest, float(np.min(np.linalg.norm(poses[:, :2] - top, axis=1))))
    assert nearest > 0.6  # never within the global peak's basin (44 cm)
    k, _ = local_trap.sampler_runs({"mcmc": {"bias": {}, "share_best": True}}, 60, [30.0], 0)
    assert np.mean(k[:, 0] <= 0.05) >= 0.4  # 59 % [52, 66] over 200 runs (docs)


def test_the_lab_tracking_bound_widens_the_clearance_to_keep_the_robots_apart():
    """§4.5.3's clearance is the step on the ideal bed (13.9 cm between centres on nominal
    paths); `lab` states a bound on a robot's distance from its path (6.4 cm) and the
    design takes it twice: 7 + 2 (3.06 + 6.4) = 25.9 cm of clearance, 7 cm kept. An
    explicit clearance that cannot keep it is refused."""
    from rcsim.config import load_scenario

    ideal = load_scenario("epuck_mcmc").mcmc_separation()
    assert (ideal.clearance, ideal.tracking) == (0.2, 0.0)
    assert ideal.guaranteed == pytest.approx(0.2 - 2 * ideal.deviation)
    assert ideal.deviation == pytest.approx(0.0306, abs=5e-4)
    lab = load_scenario("epuck_mcmc", {"realism": "lab"}).mcmc_separation()
    assert lab.tracking == 0.064
    assert lab.clearance == pytest.approx(0.07 + 2 * (lab.deviation + 0.064))
    assert lab.guaranteed == pytest.approx(0.07)
    with pytest.raises(ScenarioError, match=r"mcmc\.clearance"):
        load_scenario("epuck_mcmc", {"realism": "lab", "mcmc": {"clearance": 0.2}})


def test_the_maximisers_rank_and_neighbourhood_share_on_a_known_histogram():
    """On 24 x 17 bins of the 2.4 x 1.75 m search space: a peak of 9 samples at the
    maximiser's bin ranks 1; two bins holding more put it third; the bins within 30 cm
    of a central maximiser are those whose centres lie within it (counted by hand)."""
    from rcsim.robot_mcmc_study import maximiser_rank, near_bins, near_share

    bins = (24, 17)
    centre = np.array([[0.0, 0.0]])  # the bed's frame: the search space is centred
    h = np.ones(24 * 17)
    i = 12 * 17 + 8  # the bin of (0, 0): x-major, (0.0, 0.0) in x-bin 12, y-bin 8
    h[i] = 9
    assert maximiser_rank(h, centre, bins) == 1
    h[[0, 100]] = 20
    assert maximiser_rank(h, centre, bins) == 3
    cx = -1.2 + (np.arange(24) + 0.5) * 0.1
    cy = -0.875 + (np.arange(17) + 0.5) * (1.75 / 17)
    by_hand = sum(1 for x in cx for y in cy if x * x + y * y <= 0.09)
    assert near_bins(centre, bins).sum() == by_hand
    share = near_share(h, centre, bins)
    assert share == pytest.approx((by_hand - 1 + 9) / h.sum())


def test_bed_and_twin_agree_on_a_central_source():
    """One source at the centre (epuck_mcmc_central, g2 by the one-step rule), seven
    robots, 12 min on the bed with ground-truth poses: the share of its samples within 30 cm of
    the source lies inside the twin's 2.5–97.5 % range over 100 runs of as many steps,
    and both above the neighbourhood's area share (a bed that kept its robots off the
    centre, as the issue's first check found, would fall below the range)."""
    from rcsim.beds import build_bed
    from rcsim.robot_mcmc_study import near_bins

    s = load_scenario("epuck_mcmc_central", {"perception": False, "duration": 720.0})
    summary = build_bed(s).run(progress=False)
    assert summary["status"] == "completed" and summary["robot_contacts"] == 0
    f = summary["field"]
    maxima = np.asarray(f["maxima_m"])
    bins = tuple(f["histogram"]["bins"])
    near = near_bins(maxima, bins)
    bed = np.asarray(f["histogram"]["counts"])
    bed_share = bed[near].sum() / bed.sum()
    bounds = platform_geometry().search_bounds
    sampler = bed_sampler(s.mcmc, s.navigation.T_nav, bounds)
    field = bed_field(s.field, bounds, np.random.default_rng(0))
    steps = int(bed.sum()) // 7
    runs = simulate(sampler, lambda rg: field, list(range(100)), Mission(7, steps, 5, 0.0, bins))
    twin = np.array([r.final[near].sum() / r.final.sum() for r in runs])
    lo, hi = np.percentile(twin, [2.5, 97.5])
    assert lo <= bed_share <= hi, (bed_share, lo, hi)
    # here: bed 0.092, twin 0.066–0.098–0.130, the area's 0.064
    assert np.median(twin) > 1.3 * near.mean() and bed_share > near.mean()
