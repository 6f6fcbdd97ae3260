"""Virtual MCMC (Alg. 4.3): the reference implementation against the plain chains."""

import numpy as np

from controllers.mcmc.domains import Disc
from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.fields import GaussianSources
from controllers.mcmc.regression import RBFBasis, grid_centres
from controllers.mcmc.samplers import HeadingBias, MCMCParams, Sampler
from controllers.mcmc.vmcmc import VirtualParams, simulate_vmcmc

DOM = Disc(300.0)
P = MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)
W = np.array([0.3, 0.9])


def field(rg):
    return GaussianSources(np.array([[-120.0, 60.0], [100.0, -80.0]]), W, 0.001)


def basis():
    return RBFBasis(grid_centres(DOM, 180), 25.0)


def test_never_trusting_the_model_is_the_plain_chain():
    """With e_conf = 0 no virtual chain starts: the same numbers as the engine."""
    s = Sampler(DOM, P, bias=HeadingBias(np.deg2rad(45.0)), share=True)
    ours = simulate_vmcmc(
        s,
        basis(),
        VirtualParams(e_conf=0.0),
        field,
        run=2,
        mission=Mission(vehicles=3, steps=300, seed=4, sigma_sens=0.05, bins=20),
    )
    plain = simulate(s, field, [2], Mission(3, 300, seed=4, sigma_sens=0.05, bins=20))[0]
    assert ours.virtual_steps == ours.transit_steps == 0
    assert np.array_equal(ours.histogram, plain.final)


def test_virtual_chains_add_samples_that_stay_in_x_and_cost_transits():
    s = Sampler(DOM, P)
    res = simulate_vmcmc(
        s,
        basis(),
        VirtualParams(),
        field,
        run=0,
        mission=Mission(vehicles=5, steps=400, seed=1, sigma_sens=0.05, bins=20),
    )
    assert res.real_steps > 0 and res.virtual_steps > 0 and res.transit_steps > 0
    # Every transit covers at least one virtual step's distance, at most l_max steps each.
    assert res.transit_steps <= res.virtual_steps
    assert res.sample_gain == (res.virtual_steps - res.transit_steps) / res.real_steps
    assert res.histogram.sum() == res.real_steps + res.virtual_steps
    edges = np.linspace(-300, 300, 21)
    c = (edges[:-1] + edges[1:]) / 2
    gx, gy = np.meshgrid(c, c, indexing="ij")
    outside = np.hypot(gx, gy).ravel() > 300 + 15  # bins wholly outside the disc
    assert res.histogram[outside].sum() == 0


def test_compiled_loop_gives_the_reference_s_chains():
    """The fast VMCMC is the Python reference compiled: same draws, same histogram."""
    from controllers.mcmc.local_regression import tile_layout
    from controllers.mcmc.vmcmc import TiledRegression, simulate_vmcmc_fast

    s = Sampler(DOM, P, bias=HeadingBias(np.deg2rad(45.0)), share=True)
    layout = tile_layout(DOM, 180, 25.0, tile=200.0)
    vp = VirtualParams()
    mission = Mission(4, 300, 3, 0.05, bins=20)
    ref = simulate_vmcmc(s, None, vp, field, 0, mission, regression=TiledRegression(layout, vp))
    fast = simulate_vmcmc_fast(s, layout, vp, field, 0, mission)
    assert ref.virtual_steps > 0
    assert (ref.real_steps, ref.virtual_steps, ref.transit_steps) == (
        fast.real_steps,
        fast.virtual_steps,
        fast.transit_steps,
    )
    assert np.array_equal(ref.histogram, fast.histogram)


def test_tiled_regression_agrees_with_the_dense_posterior():
    from controllers.mcmc.local_regression import LocalRegression, tile_layout
    from controllers.mcmc.regression import BayesianRegression

    layout = tile_layout(DOM, 180, 25.0, tile=200.0, margin=100.0)
    dense = BayesianRegression(RBFBasis(layout.centres, 25.0), 0.5, 0.05)
    local = LocalRegression(layout, 0.5, 0.05)
    single = LocalRegression(tile_layout(DOM, 180, 25.0, tile=2000.0, margin=1000.0), 0.5, 0.05)
    rng = np.random.default_rng(0)
    f = field(None)
    x, th = np.zeros(2), 0.3
    for _ in range(1500):  # measurements along a random walk
        if rng.random() < 0.1:
            th = rng.uniform(-np.pi, np.pi)
        nxt = x + 30.0 * np.array([np.cos(th), np.sin(th)])
        if not DOM.contains(nxt, 10.0):
            th += np.pi
            continue
        x = nxt
        y = float(f(x)) + rng.normal(0, 0.05)
        dense.update(x, y)
        local.update(x, y)
        single.update(x, y)
    pts = DOM.sample(rng, 300)
    e_dense, c_dense = dense.confidence(pts), dense.predict(pts)
    tiled = np.array([local.predict(p) for p in pts])
    one = np.array([single.predict(p) for p in pts])
    # One tile is the exact posterior but for the bases' 4 σ_b cut-off.
    assert np.max(np.abs(one[:, 1] - e_dense)) < 2e-5 and np.max(np.abs(one[:, 0] - c_dense)) < 1e-3
    # Tiles with a 4 σ_b margin: E within a quarter of e_conf − σ_η², Ĉ within 0.03.
    assert np.max(np.abs(tiled[:, 1] - e_dense)) < 0.25 * (0.004 - 0.0025)
    assert np.max(np.abs(tiled[:, 0] - c_dense)) < 0.03


def test_a_block_of_measurements_is_the_same_posterior_as_one_at_a_time():
    """A step's measurements go in as one block (a rank-k update of each tile they reach):
    the posterior is that of taking them one by one, to rounding."""
    from controllers.mcmc.local_regression import LocalRegression, tile_layout

    layout = tile_layout(DOM, 180, 25.0, tile=200.0, margin=100.0)
    block, single = LocalRegression(layout, 0.5, 0.05), LocalRegression(layout, 0.5, 0.05)
    rng = np.random.default_rng(3)
    f = field(None)
    for _ in range(60):  # five vehicles near each other, some across a tile's edge
        centre = rng.uniform(-150.0, 150.0, 2)
        x = centre + rng.normal(0.0, 40.0, (5, 2))
        y = f(x) + rng.normal(0.0, 0.05, 5)
        block.update(x, y)
        for xi, yi in zip(x, y, strict=True):
            single.update(xi, yi)
    assert np.abs(single.mean).max() > 0.1  # the measurements moved the weights
    assert np.allclose(block.mean, single.mean, rtol=0, atol=1e-10)
    assert np.allclose(block.cov, single.cov, rtol=0, atol=1e-12)
    assert np.array_equal(block.cov, np.swapaxes(block.cov, 1, 2))  # symmetric to the bit
