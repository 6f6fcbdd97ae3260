"""The per-robot planner and the vectorised engine draw the same numbers: same chains."""

import numpy as np
import pytest

from controllers.mcmc.domains import Disc, Rectangle
from controllers.mcmc.engine import Mission, simulate, simulate_per_vehicle
from controllers.mcmc.fields import GaussianSources
from controllers.mcmc.metrics import bin_index
from controllers.mcmc.samplers import HeadingBias, MCMCParams, Sampler, SpeedProposal

W = np.array([0.3, 0.7, 0.9])
AUV = MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)


def field_of(domain):
    return lambda rg: GaussianSources(domain.sample(rg, 3), W, 0.001)


def engine_form(sampler, field_of_run, seed, runs, vehicles, steps, sigma):
    traced = []
    simulate(
        sampler,
        field_of_run,
        runs,
        Mission(vehicles, steps, seed, sigma),
        trace=lambda k0, pos: traced.append(pos.copy()),
    )
    return np.concatenate(traced)


def check_same(sampler, domain, steps=1500):
    f = field_of(domain)
    ours = engine_form(sampler, f, seed=7, runs=[3, 4], vehicles=4, steps=steps, sigma=0.05)
    robots = simulate_per_vehicle(
        sampler, f, 3, Mission(vehicles=4, steps=steps, seed=7, sigma_sens=0.05)
    )
    assert np.array_equal(ours, robots)


def test_algorithm_3_1_forms_agree():
    check_same(Sampler(Disc(1000.0), AUV), Disc(1000.0))


def test_algorithm_3_1_forms_agree_at_the_border():
    # On a disc of five steps' radius every other step meets λ's ramp or a forced turn:
    # the engine's disc step (kernel.step_disc) against the robot's general step.
    dom = Disc(150.0)
    check_same(Sampler(dom, AUV), dom, steps=3000)


def test_extensions_forms_agree_on_a_rectangle():
    dom = Rectangle(-1000.0, 1000.0, -700.0, 700.0)
    vv = SpeedProposal(v_min=0.2, sigma=0.05, accept=0.9)
    nh = HeadingBias(sigma=np.deg2rad(45.0))
    check_same(Sampler(dom, AUV, speed=vv, bias=nh, share=True), dom, steps=800)


def test_runs_do_not_depend_on_their_batch():
    s = Sampler(Disc(1000.0), AUV)
    f = field_of(Disc(1000.0))
    mission = Mission(3, 500, seed=1, sigma_sens=0.05)
    alone = simulate(s, f, [5], mission)[0]
    batched = simulate(s, f, [2, 5, 9], mission)[1]
    assert alone.run == batched.run == 5
    assert np.array_equal(alone.final, batched.final)


@pytest.mark.parametrize("share", [False, True])
def test_histograms_count_the_visited_positions(share):
    # Untraced, a checkpoint's interval is one kernel call whose cells are buffered and
    # counted chunk by chunk; traced, calls are cut at 4096 steps. Both against the
    # positions binned here, across chunk ends and checkpoints, vehicles alone (one at a
    # time through a chunk) and grouped (stepping together).
    dom = Disc(1000.0)
    nh = HeadingBias(sigma=np.deg2rad(45.0))
    sampler = Sampler(dom, AUV, bias=nh, share=True) if share else Sampler(dom, AUV)
    mission = Mission(3, 9000, seed=2, sigma_sens=0.05, checkpoints=np.array([1000, 5000]))
    traced = []
    simulate(sampler, field_of(dom), [3], mission, trace=lambda k0, p: traced.append(p))
    pos = np.concatenate(traced)
    run = simulate(sampler, field_of(dom), [3, 8], mission)[0]
    cells = bin_index(pos, tuple(dom.bounds), mission.bins)
    for cp, hist in zip(run.checkpoints, run.histograms, strict=True):
        want = np.bincount(cells[:cp].ravel(), minlength=hist.size)
        assert hist.sum() == 3 * cp and np.array_equal(hist, want)


def test_a_vehicle_with_no_valid_heading_stops_the_run_with_its_name():
    # A 10 m square eroded by 2 r_D = 6 m has an empty Xn (a broken domain: Assumption 3.6
    # fails), so the first turn finds no heading: the run ends with an error naming the
    # vehicle (the kernel stops the chunk there rather than draw on through the
    # checkpoint's 100 000 steps; that part is time, not asserted).
    dom = Rectangle(-5.0, 5.0, -5.0, 5.0)
    with pytest.raises(RuntimeError, match=r"run 0, vehicle \d: no valid heading found"):
        simulate(Sampler(dom, AUV), field_of(dom), [0], Mission(2, 100_000, 0, 0.05))
