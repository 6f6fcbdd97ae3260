"""Likelihood-free calibration (rcsim/calibration.py): ABC-PMC recovers a synthetic
simulator's known parameters within its stated interval; priors and posteriors that
cannot be used are refused, naming the field."""

import itertools
import json
import math

import numpy as np
import pytest

from rcsim.calibration import (
    Calibration,
    CalibrationError,
    Observation,
    distance,
    interval,
    parse_prior,
    read_posterior,
)

PRIOR = {
    "parameters": {
        "rate": {"dist": "lognormal", "args": [15.0, 0.5], "range": [1.0, 100.0], "source": "t"},
        "phase": {"dist": "halfnormal", "args": [0.3, 0.0], "range": [0.0, 0.8], "source": "t"},
    }
}
TRUTH = {"rate": 22.0, "phase": 0.25}


def synthetic(values: dict, seed: int) -> dict:
    """A noisy simulator whose figures depend on both parameters, as a flight's on its
    flybar and phase: a figure falls with the rate, one rises with the phase."""
    n = np.random.default_rng(seed).standard_normal(3)
    r, p = values["rate"], values["phase"]
    return {"a": 30.0 / r * math.exp(0.03 * n[0]), "b": (1 + 4 * p) * math.exp(0.03 * n[1]),
            "c": (r / 10) * (1 + p) * math.exp(0.03 * n[2])}  # fmt: skip


def test_abc_pmc_recovers_a_synthetic_simulator_s_parameters_within_its_interval():
    prior = parse_prior(PRIOR, "prior")
    observed = [Observation(k, v, 0.05, "truth") for k, v in synthetic(TRUTH, 10**6).items()]
    cal = Calibration(prior, observed, synthetic, seed=3)
    widths = []
    for _ in range(5):
        g = cal.step(300)
        widths.append([np.subtract(*interval(g.particles[:, j], g.weights)[::-1]) for j in (0, 1)])
    eps = [x.epsilon for x in cal.generations]
    assert math.isinf(eps[0]) and all(b < a for a, b in itertools.pairwise(eps))
    g = cal.generations[-1]
    for j, name in enumerate(("rate", "phase")):
        lo, hi = interval(g.particles[:, j], g.weights)
        assert lo <= TRUTH[name] <= hi, (name, lo, hi)
    prior_width = [np.subtract(*interval(prior[j].sample(np.random.default_rng(0), 4000),
                                         np.ones(4000))[::-1]) for j in (0, 1)]  # fmt: skip
    # the interval narrows to a fraction of the prior's (5–95 %)
    assert widths[-1][0] < 0.3 * prior_width[0] and widths[-1][1] < 0.5 * prior_width[1]
    out = cal.posterior()
    assert out["parameters"] == ["rate", "phase"] and len(out["particles"]) == len(g.weights)


def test_a_crashed_simulation_is_an_infinite_distance_and_counted():
    observed = [Observation("a", 1.0, 0.1, "x")]
    assert distance({}, observed) == math.inf and distance({"a": 0.0}, observed) == math.inf
    assert distance({"a": math.e}, observed) == pytest.approx(10.0)

    def crashes_above(values, seed):
        return {} if values["rate"] > 15.0 else {"a": values["rate"] / 10}

    cal = Calibration(parse_prior(PRIOR, "p"), observed, crashes_above, seed=0)
    g = cal.step(200)
    assert 60 < g.diverged < 140 and np.all(g.particles[:, 0] <= 15.0)  # half the prior


def test_a_constraint_truncates_the_prior_before_any_simulation_and_is_counted():
    """Known without a figure (the thesis' loops flew): proposals outside the admissible set
    are redrawn, never simulated, and counted; the truth inside it is still recovered."""
    prior = parse_prior(PRIOR, "prior")
    observed = [Observation(k, v, 0.05, "truth") for k, v in synthetic(TRUTH, 10**6).items()]
    flown = []

    def simulate(values, seed):
        flown.append(values)
        return synthetic(values, seed)

    def admissible(th):  # a phase margin rising with the rate, as the loops' θ*(ω_f)
        return th[:, 1] <= 0.02 * th[:, 0]

    cal = Calibration(prior, observed, simulate, seed=3, admissible=admissible,
                      constraint={"rule": "phase <= 0.02 rate"})  # fmt: skip
    for _ in range(4):
        g = cal.step(200)
    assert all(v["phase"] <= 0.02 * v["rate"] for v in flown) and len(flown) == 800
    counts = [x["inadmissible"] for x in cal.posterior()["generations"]]
    assert counts[0] > 20  # the prior puts a fair share of its mass beyond the margin
    assert cal.posterior()["constraint"] == {"rule": "phase <= 0.02 rate"}
    for j, name in enumerate(("rate", "phase")):
        lo, hi = interval(g.particles[:, j], g.weights)
        assert lo <= TRUTH[name] <= hi, (name, lo, hi)
    with pytest.raises(CalibrationError, match="proposals admissible"):
        Calibration(prior, observed, simulate, admissible=lambda th: th[:, 0] < 0).step(10)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"dist": "cauchy"}, r"parameters\.rate\.dist"),
        ({"range": [5.0, 2.0]}, r"parameters\.rate\.range: \[5.0, 2.0\] is empty"),
        ({"args": [200.0, 0.5]}, r"parameters\.rate\.args: the median 200.0 lies outside"),
        ({"args": [15.0, -1.0]}, r"parameters\.rate: a lognormal needs a positive"),
        ({"source": ""}, r"parameters\.rate\.source"),
        ({"args": "x"}, r"parameters\.rate\.args: two numbers"),
    ],
)
def test_a_prior_that_cannot_be_used_is_refused_naming_the_field(change, field):
    bad = {"parameters": {"rate": {**PRIOR["parameters"]["rate"], **change}}}
    with pytest.raises(CalibrationError, match=field):
        parse_prior(bad, "prior.yaml")
    with pytest.raises(CalibrationError, match=r"parameters\.speed: not a parameter"):
        parse_prior({"parameters": {"speed": PRIOR["parameters"]["rate"]}}, "p", ["rate"])


def test_a_posterior_that_is_malformed_or_out_of_range_is_refused_naming_the_parameter(tmp_path):
    good = {"parameters": ["rate", "phase"], "prior": PRIOR["parameters"],
            "particles": [[20.0, 0.2], [25.0, 0.3]], "weights": [0.5, 0.5]}  # fmt: skip
    path = tmp_path / "post.json"
    path.write_text(json.dumps(good))
    post = read_posterior(path, ["rate", "phase"])
    draws = [post.draw(np.random.default_rng(s)) for s in range(20)]
    assert {d["rate"] for d in draws} == {20.0, 25.0}
    assert draws == [post.draw(np.random.default_rng(s)) for s in range(20)]  # seeded
    for change, field in [
        ({"particles": [[20.0, 0.2], [25.0, 0.9]]}, r"particles\[1\]\.phase = 0.9 is outside"),
        ({"particles": [[20.0], [25.0]]}, r"particles: rows of 2 values"),
        ({"weights": [1.0, -1.0]}, r"weights: one non-negative weight a particle"),
        ({"parameters": ["rate", "tilt"]}, r"prior: the parameters \['rate', 'tilt'\]"),
    ]:
        path.write_text(json.dumps({**good, **change}))
        with pytest.raises(CalibrationError, match=field):
            read_posterior(path, ["rate", "phase"])
    path.write_text("{not json")
    with pytest.raises(CalibrationError, match=str(path).replace(".", r"\.")):
        read_posterior(path)


def test_a_heli_plant_draws_its_attitude_from_a_posterior_per_seed(tmp_path):
    from rcsim.beds import build_bed
    from rcsim.config import ScenarioError, load_scenario
    from rcsim.config.heli import ATTITUDE

    def p(dist, args, rng):
        return {"dist": dist, "args": args, "range": rng, "source": "s"}

    prior = {
        "flybar_frequency": p("lognormal", [18.6, 0.35], [5, 80]),
        "cyclic_phase": p("halfnormal", [0.29, 0], [0, 0.8]),
        "backward_ratio": p("uniform", [0.6, 1.0], [0.5, 1]),
        "force_std": p("lognormal", [0.0039, 0.5], [0, 0.05]),
        "vertical_ratio": p("lognormal", [1.0, 0.6], [0.1, 5.0]),
        "correlation_time": p("lognormal", [3.6, 0.5], [0.2, 30.0]),
    }  # fmt: skip
    post = {"parameters": list(ATTITUDE), "prior": prior, "weights": [1.0, 1.0],
            "particles": [[14.0, 0.1, 0.8, 0.004, 0.5, 1.5],
                          [30.0, 0.3, 0.9, 0.002, 2.0, 6.0]]}  # fmt: skip
    path = tmp_path / "posterior.json"
    path.write_text(json.dumps(post))
    plants = []
    for seed in range(8):
        bed = build_bed(
            load_scenario("heli_hover_lti", {"seed": seed, "plant": {"posterior": str(path)}})
        )
        plants.append(bed.plants[0])
        draw = bed.draws[0]
        assert bed.plants[0]["gain_bx_backward"] == pytest.approx(draw["backward_ratio"] * 17.7)
        std = bed.craft[0].plant.gusts.std
        assert std[0] == std[1] == pytest.approx(draw["force_std"])
        assert std[2] == pytest.approx(draw["vertical_ratio"] * draw["force_std"])
        assert bed.craft[0].plant.gusts.tau == draw["correlation_time"]
    assert {p["flybar_frequency"] for p in plants} == {14.0, 30.0}  # both particles drawn
    again = build_bed(
        load_scenario("heli_hover_lti", {"seed": 3, "plant": {"posterior": str(path)}})
    )
    assert again.plants[0] == plants[3]  # the seed's draw
    mine = load_scenario("heli_hover_lti", {"plant": {"posterior": str(path), "cyclic_phase": 0.0}})
    assert build_bed(mine).plants[0]["cyclic_phase"] == 0.0  # the scenario's own value wins
    post["particles"][1][0] = 100.0
    path.write_text(json.dumps(post))
    with pytest.raises(ScenarioError, match=r"plant\.posterior.*flybar_frequency = 100 is outside"):
        load_scenario("heli_hover_lti", {"plant": {"posterior": str(path)}})


def test_a_calibration_goes_on_from_its_posterior_file():
    prior = parse_prior(PRIOR, "prior")
    observed = [Observation(k, v, 0.05, "truth") for k, v in synthetic(TRUTH, 10**6).items()]
    whole = Calibration(prior, observed, synthetic, seed=3)
    for _ in range(3):
        whole.step(200)
    part = Calibration(prior, observed, synthetic, seed=3)
    for _ in range(2):
        part.step(200)
    again = Calibration(prior, observed, synthetic, seed=3)
    again.resume(json.loads(json.dumps(part.posterior())))
    again.step(200)
    # the same third generation as the run that never stopped
    assert np.allclose(again.generations[-1].particles, whole.generations[-1].particles)
    assert [g["accepted"] for g in again.posterior()["generations"]][:2] == [
        g["accepted"] for g in whole.posterior()["generations"]
    ][:2]
