"""The MCMC library against known answers (thesis Ch. 3–4, SPEC §1)."""

from pathlib import Path

import numpy as np
import pytest

from controllers.mcmc import kernel as K
from controllers.mcmc.domains import Disc, Polygon, Rectangle
from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.fields import (
    ExponentialSources,
    GaussianSources,
    GriddedField,
    maximisers,
    tied_maxima,
)
from controllers.mcmc.metrics import bin_index, kappa, kappa_at, kappa_tied, success_rate, tvd
from controllers.mcmc.samplers import MCMCParams, Sampler

ROOT = Path(__file__).resolve().parents[1]
R = 1000.0
W = np.array([0.3, 0.7, 0.9])
FIXED = np.array([[0.0, 250.0], [310.0, 450.0], [470.0, -320.0]])
AUV = MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=300.0, g2=0.15, delta=0.0101)


def fixed_field(rg):
    return GaussianSources(FIXED, W, 0.001)


# -- border function and acceptance ---------------------------------------------------------
def test_border_is_continuous_and_zero_where_a_turn_is_forced():
    s = Sampler(Disc(R), AUV)
    p = AUV
    edge = R - 2 * (p.step + p.r_d)
    rng = np.random.default_rng(0)
    # Continuity: λ changes by at most its steepest slope times the step, everywhere.
    slope = max(1.0 / p.d1, 1.0 / p.d2)
    for _ in range(2000):
        r = rng.uniform(edge - 0.01, edge + 0.01)
        phi, th = rng.uniform(-np.pi, np.pi, 2)
        x = r * np.array([np.cos(phi), np.sin(phi)])
        lam = K.border(K.DISC, s.dpar, x[0], x[1], th, p.step, p.r_d, p.d1, p.d2, True)
        eps = 1e-7
        for dx, dth in ((eps, 0.0), (0.0, eps)):
            lam2 = K.border(
                K.DISC, s.dpar, x[0] + dx, x[1], th + dth, p.step, p.r_d, p.d1, p.d2, True
            )
            assert abs(lam2 - lam) <= slope * eps * 1.01 + 1e-12
    # Zero (a forced turn) beyond the band when heading outwards; one deep inside.
    for psi in np.linspace(0, np.pi / 2 - p.d2, 7).tolist() + [1.5 * np.pi + p.d2 + 0.01]:
        x = np.array([edge + 1.0, 0.0])
        assert K.border(K.DISC, s.dpar, x[0], x[1], psi, p.step, p.r_d, p.d1, p.d2, True) == 0.0
    assert K.border(K.DISC, s.dpar, edge + 1.0, 0.0, np.pi, p.step, p.r_d, p.d1, p.d2, True) == 1
    assert K.border(K.DISC, s.dpar, 0.0, 0.0, 0.3, p.step, p.r_d, p.d1, p.d2, True) == 1.0


def test_alpha_stays_in_its_bounds():
    s = Sampler(Disc(R), AUV)
    for y in np.linspace(0, 1, 101):
        for lam in (0.0, 0.3, 1.0):
            a = K.turn_probability(s.P, y, lam)
            assert 1.0 - 1.0 / (1.0 + AUV.delta) - 1e-15 <= a <= 1.0  # ≈ 0.01, (3.41)
    assert K.turn_probability(s.P, 0.0, 1.0) == pytest.approx(0.01, abs=1e-4)  # (3.41)
    assert K.turn_probability(s.P, 0.5, 0.0) == 1.0  # λ = 0 forces the turn


# -- domains, fields, metrics -------------------------------------------------------------
def test_domains_erode_and_sample_inside():
    rng = np.random.default_rng(0)
    square = Polygon(((-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)))
    rect = Rectangle(-1.0, 1.0, -1.0, 1.0)
    pts = rng.uniform(-1.2, 1.2, (5000, 2))
    for margin in (0.0, 0.25):
        assert np.array_equal(square.contains(pts, margin), rect.contains(pts, margin))
    for dom in (Disc(2.0), rect, square):
        assert dom.contains(dom.sample(rng, 1000)).all()
        assert np.mean(dom.contains(rng.uniform(-2, 2, (20000, 2)))) == pytest.approx(
            dom.area / 16, abs=0.01
        )


def test_fields():
    g = GaussianSources(FIXED, W, 0.001)
    assert g(FIXED[2]) == pytest.approx(0.9, abs=1e-3)
    assert np.array_equal(g.maximiser(), FIXED[2])
    e = ExponentialSources(np.array([[40.0, 40.0]]), np.array([1.0]), np.array([0.06]))
    assert e(np.array([40.0, 50.0])) == pytest.approx(np.exp(-0.6))
    grid = GriddedField(np.array([[0.0, 1.0], [2.0, 3.0]]), (0.0, 0.0), (1.0, 1.0))
    assert grid(np.array([0.5, 0.5])) == pytest.approx(1.5)
    assert grid(np.array([[1.0, 0.0], [9.0, 9.0]])).tolist() == [2.0, 3.0]


def test_the_maximisers_of_many_runs_are_each_runs_own():
    rng = np.random.default_rng(2)
    fields = []
    for r in range(60):
        p = Disc(1000.0).sample(rng, 3)
        if r % 2:  # two sources 30 m apart: one peak between them, off both centres
            p[1] = p[0] + rng.normal(0, 20, 2)
        fields.append(GaussianSources(p, W, 0.001))
    own = np.stack([f.maximiser() for f in fields])
    assert np.array_equal(maximisers(fields), own)
    assert np.array_equal(GaussianSources(np.stack([f.positions for f in fields]), W, 0.001)
                          .maximiser(), own)  # fmt: skip
    off = [np.min(np.linalg.norm(f.positions - m, axis=1)) > 1e-3 for f, m in
           zip(fields, own, strict=True)]  # fmt: skip
    assert sum(off) >= 5  # merged peaks, off every centre, are among them
    mixed = [fields[0], ExponentialSources(FIXED, W, np.full(3, 0.01))]
    assert np.array_equal(maximisers(mixed)[1], FIXED[2])


def test_tied_maxima_are_every_peak_within_the_tie_and_kappa_counts_the_first_reached():
    """Two equal sources: both are the maximum, and a search that found either has found
    it; a weak source on a strong one's flank, or a peak 2 % lower, is none."""
    gauss = GaussianSources(np.array([[-500.0, 0.0], [500.0, 0.0], [0.0, 600.0]]),
                            np.array([0.8, 0.8, 0.5]), 0.001)  # fmt: skip
    both = gauss.maxima()
    assert both.shape == (2, 2) and np.allclose(np.sort(both[:, 0]), [-500, 500], atol=1e-6)
    lower = GaussianSources(gauss.positions, np.array([0.8, 0.784, 0.5]), 0.001)
    assert lower.maxima().shape == (1, 2)  # 2 % below: not tied
    expo = ExponentialSources(np.array([[-500.0, 0.0], [500.0, 0.0], [510.0, 0.0]]),
                              np.array([1.0, 1.0, 0.3]), np.full(3, 0.01))  # fmt: skip
    assert np.array_equal(expo.maxima(), [[500.0, 0.0]])  # (510, 0) lifts this one by 27 %
    expo = ExponentialSources(expo.positions, np.array([1.0, 1.0, 0.001]), np.full(3, 0.01))
    peaks = expo.maxima()  # (510, 0) on (500, 0)'s flank: no peak of its own
    assert len(peaks) == 2 and [510.0, 0.0] not in peaks.tolist()
    per_run = tied_maxima([gauss, lower])
    assert [len(p) for p in per_run] == [2, 1] and np.allclose(per_run[0], both)
    # a histogram piled on the second maximum: κ is its bin alone, not the search to the first
    dom = Rectangle(-1000.0, 1000.0, -1000.0, 1000.0)
    t = bin_index(both, dom.bounds, 8)
    h = np.zeros(64, dtype=np.int64)
    h[t[1]] = 50
    h[(t[1] + 9) % 64] = 20
    assert kappa_tied(h, t, 1.0, 64.0) == pytest.approx(1 / 64)
    assert kappa(h, t[0], 1.0, 64.0) == 1.0  # against the first alone: everything searched
    from controllers.mcmc.engine import run_results

    res = run_results([0, 1], [both, both[1:]], np.array([1]), h[None, None].repeat(2, 1), dom,
                      8, 1, 1)  # fmt: skip
    assert [r.kappa[0] for r in res] == pytest.approx([1 / 64, 1 / 64])
    res = run_results([0], [both[:1]], np.array([1]), h[None, None], dom, 8, 1, 1)
    assert res[0].kappa[0] == 1.0 and np.array_equal(res[0].maximiser, both[0])


def test_kappa_and_success_rate_of_a_constructed_histogram():
    h = np.zeros(16)
    h[[3, 7, 8, 12]] = [10, 5, 5, 1]  # masses; the maximiser sits in bin 8
    # Bins by mass: 3 (10), then 7 and 8 (5, tied: both taken) -> 3 bins of 16.
    assert kappa(h, 8, bin_area=1.0, area=16.0) == pytest.approx(3 / 16)
    assert kappa(h, 3, 1.0, 16.0) == pytest.approx(1 / 16)
    assert kappa(h, 0, 1.0, 16.0) == pytest.approx(1.0)  # an empty bin: all of X
    ks = np.array([0.5, 0.02, 0.05, 0.1, 0.01])
    assert success_rate(ks, 0.05) == 0.6 and kappa_at(ks, 0.6) == 0.05
    assert kappa_at(ks, 0.9) == 0.5 and kappa_at(ks, 0.2) == 0.01
    assert tvd(np.array([1, 0, 0]), np.array([0, 1, 1])) == 1.0
    assert tvd(np.array([2, 2]), np.array([1, 1])) == 0.0
    assert bin_index(np.array([[-R, -R], [R - 1e-9, R - 1e-9]]), Disc(R).bounds, 100).tolist() == [
        0,
        9999,
    ]


# -- the chains ----------------------------------------------------------------------------
def test_no_chain_leaves_x_in_a_million_noisy_steps():
    outside = []
    s = Sampler(Disc(R), AUV)

    def check(k0, pos):
        outside.append(int(np.sum(np.hypot(pos[..., 0], pos[..., 1]) > R)))

    simulate(s, fixed_field, [0], Mission(100, 10_000, seed=3, sigma_sens=0.05), trace=check)
    assert sum(outside) == 0 and len(outside) > 0
    for dom in (Rectangle(-1000, 1000, -600, 600), Polygon(((-900, -600), (900, -600), (0, 800)))):
        outside.clear()
        trace = lambda k0, pos, d=dom: outside.append(int(np.sum(~d.contains(pos))))  # noqa: E731
        simulate(
            Sampler(dom, AUV),
            lambda rg, d=dom: GaussianSources(d.sample(rg, 3), W, 0.001),
            [0],
            Mission(20, 10_000, seed=4, sigma_sens=0.05),
            trace=trace,
        )
        assert sum(outside) == 0


def disc_lambda(x, th):
    """λ of (3.42)–(3.44), written out again from SPEC §1 with numpy."""
    p = AUV
    r = np.hypot(x[:, 0], x[:, 1])
    edge = R - 2 * (p.step + p.r_d)
    f1 = np.clip((edge - r) / p.d1, 0, 1)
    psi = np.mod(th - np.arctan2(x[:, 1], x[:, 0]), 2 * np.pi)
    f2 = np.select(
        [psi < np.pi / 2 - p.d2, psi < np.pi / 2, psi < 1.5 * np.pi, psi < 1.5 * np.pi + p.d2],
        [0.0, (p.d2 - np.pi / 2 + psi) / p.d2, 1.0, (p.d2 + 1.5 * np.pi - psi) / p.d2],
        0.0,
    )
    return 1 - (1 - f1) * (1 - f2)


def plain_random_walk(rng, n_chains, steps, delta):
    """g1 = 0 by hand: the sigmoid is 1/2, so α = 1 − λ/(2(1 + δ)); a turn draws a uniform
    valid heading; a turn is forced where keeping the heading would leave Xn."""
    p = AUV
    rn, xr = R - 2 * p.r_d, R - p.r_d
    r = R * np.sqrt(rng.random(n_chains))
    phi = rng.uniform(-np.pi, np.pi, n_chains)
    x = np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)
    th = rng.uniform(-np.pi, np.pi, n_chains)
    for _ in range(1000):
        bad = np.hypot(*(x + p.step * np.stack([np.cos(th), np.sin(th)], 1)).T) > xr
        if not bad.any():
            break
        th[bad] = rng.uniform(-np.pi, np.pi, bad.sum())
    hist = np.zeros(100)
    for _ in range(steps):
        e = np.stack([np.cos(th), np.sin(th)], 1)
        nominal = x + p.step * e
        lam = np.where(np.hypot(*(nominal + p.step * e).T) > rn, 0.0, disc_lambda(x, th))
        turn = rng.random(n_chains) < 1 - lam / (2 * (1 + delta))
        new = th.copy()
        idx = np.flatnonzero(turn)
        while len(idx):
            c = rng.uniform(-np.pi, np.pi, len(idx))
            ok = np.hypot(*(nominal[idx] + p.step * np.stack([np.cos(c), np.sin(c)], 1)).T) <= rn
            new[idx[ok]] = c[ok]
            idx = idx[~ok]
        th = new
        rad = p.r_d * np.sqrt(rng.random(n_chains))
        ang = rng.uniform(0, 2 * np.pi, n_chains)
        x = nominal + np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
        hist += np.bincount(bin_index(x, Disc(R).bounds, 10), minlength=100)
    return hist


def test_with_g1_zero_the_chain_is_the_plain_random_walk():
    p0 = MCMCParams(speed=1.5, period=20.0, r_d=3.0, g1=0.0, g2=0.15, delta=0.0101)
    s = Sampler(Disc(R), p0)

    def engine(seed):
        res = simulate(
            s, fixed_field, list(range(40)), Mission(500, 300, seed=seed, sigma_sens=0.05, bins=10)
        )
        return sum(r.final for r in res)

    ours, again = engine(5), engine(6)
    plain = plain_random_walk(np.random.default_rng(6), 20_000, 300, p0.delta)
    noise = tvd(ours, again)  # what two seeds of the same chain differ by
    assert noise < 0.02
    assert tvd(ours, plain) < 2.0 * noise + 0.005
    # …and it localises nothing: the mass near the strongest source is its area share.
    assert tvd(ours, fixed_histogram_uniform(ours)) < 0.05


def fixed_histogram_uniform(like):
    """The same number of samples spread uniformly over the disc, on the same 10x10 grid."""
    xs = np.linspace(-R, R, 401)[:-1] + 2.5
    g = np.stack(np.meshgrid(xs, xs, indexing="ij"), -1).reshape(-1, 2)
    g = g[np.hypot(g[:, 0], g[:, 1]) <= R]
    return np.bincount(bin_index(g, Disc(R).bounds, 10), minlength=100) * (like.sum() / len(g))


@pytest.fixture(scope="module")
def fixed_source_histogram():
    """Algorithm 3.1 with the thesis' parameters and fixed sources (Fig. 3.11, reduced)."""
    s = Sampler(Disc(R), AUV)
    res = simulate(s, fixed_field, list(range(20)), Mission(50, 20_000, seed=11, sigma_sens=0.05))
    return sum(r.final for r in res).astype(float)


def mass_within(h, centre, radius, bins=100):
    edges = np.linspace(-R, R, bins + 1)
    c = (edges[:-1] + edges[1:]) / 2
    gx, gy = np.meshgrid(c, c, indexing="ij")
    near = (np.hypot(gx - centre[0], gy - centre[1]) <= radius).ravel()
    return h[near].sum() / h.sum(), near.sum() * (2 * R / bins) ** 2 / (np.pi * R * R)


def test_mass_near_each_source_exceeds_its_area_share_and_grows_with_weight(fixed_source_histogram):
    """What fails if the turn is decided from y(x_{k+1}) (SPEC §1, "Order matters")."""
    ratios = []
    for centre in FIXED:
        mass, share = mass_within(fixed_source_histogram, centre, 45.0)
        ratios.append(mass / share)
    assert ratios[2] > 1.5  # the strongest source: well above its area share
    assert ratios[0] < ratios[1] < ratios[2]  # weights 0.3 < 0.7 < 0.9


def test_highest_region_of_the_histogram_is_at_the_global_maximum(fixed_source_histogram):
    h = fixed_source_histogram.reshape(100, 100)
    coarse = h.reshape(20, 5, 20, 5).sum(axis=(1, 3))  # 100 m cells
    i, j = np.unravel_index(np.argmax(coarse), coarse.shape)
    centre = -R + 100.0 * np.array([i + 0.5, j + 0.5])
    assert np.hypot(*(centre - FIXED[2])) < 100.0


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match=r"Assumption 3\.5"):
        MCMCParams(speed=1.5, period=20.0, r_d=40.0, g1=300, g2=0.15, delta=0.0101)
    with pytest.raises(ValueError, match="needs the bias"):
        Sampler(Disc(R), AUV, share=True)
    with pytest.raises(ValueError, match="disc radius"):
        Disc(-1.0)


def test_kappa_counts_only_bins_of_x():
    h = np.zeros(16)  # a 4 x 4 grid whose corner bins lie outside X
    in_x = np.ones(16, dtype=bool)
    in_x[[0, 3, 12, 15]] = False
    h[5] = 3
    assert kappa(h, 6, 1.0, 12.0, in_x) == 1.0  # an unvisited maximiser: all of X, not more
    assert kappa(h, 5, 1.0, 12.0, in_x) == pytest.approx(1 / 12)


def test_recursive_regression_equals_the_batch_posterior():
    from controllers.mcmc.regression import (
        BayesianRegression,
        RBFBasis,
        batch_posterior,
        grid_centres,
    )

    dom = Disc(100.0)
    basis = RBFBasis(grid_centres(dom, 30), 25.0)
    assert 24 <= len(basis.centres) <= 30 and dom.contains(basis.centres).all()
    rng = np.random.default_rng(0)
    x = dom.sample(rng, 200)
    field = GaussianSources(np.array([[20.0, -10.0]]), np.array([0.9]), 0.001)
    y = field(x) + rng.normal(0, 0.05, 200)
    reg = BayesianRegression(basis, 0.5, 0.05)
    test_pts = dom.sample(rng, 50)
    e0 = reg.confidence(test_pts)
    for xi, yi in zip(x, y, strict=True):
        reg.update(xi, yi)
    mean, cov = batch_posterior(basis, x, y, 0.5, 0.05)
    assert np.allclose(reg.mean, mean, atol=1e-9)
    assert np.allclose(reg.cov, cov, atol=1e-12)
    # Measured: the confidence falls to near σ_η² and Ĉ approximates C.
    assert np.all(reg.confidence(test_pts) < e0) and np.all(reg.confidence(test_pts) >= 0.0025)
    assert np.max(np.abs(reg.predict(test_pts) - field(test_pts))) < 0.1


def test_the_thesis_basis_grid_has_2053_functions():
    from controllers.mcmc.regression import RBFBasis, grid_centres

    basis = RBFBasis(grid_centres(Disc(R), 2052), 25.0)
    assert abs(basis.size - 2053) <= 10  # a square grid cannot hit every count exactly


def test_a_narrow_bias_pointing_out_of_x_still_finds_a_valid_heading():
    """σ_bias = 15° with the best measurement behind the border: the valid headings lie
    far in the normal's tail, and the proposal falls back to the grid draw."""
    from controllers.mcmc.samplers import ChainState, HeadingBias, RobotPlanner

    s = Sampler(Disc(R), AUV, bias=HeadingBias(np.deg2rad(15.0)))
    x = np.array([950.0, 0.0])
    state = ChainState(
        x[None].copy(), np.array([0.0]), np.array([1.5]), np.array([[2000.0, 0.0]]), np.array([0.9])
    )
    planner = RobotPlanner(s, state, seed=0)
    nominal, theta = planner.plan(x, 0.95)  # high y: a turn; the bias points outwards
    assert s.inside(nominal + 30.0 * np.array([np.cos(theta), np.sin(theta)]), 2 * AUV.r_d)


def test_bootstrap_intervals_cover_as_the_normal_theory_says():
    from controllers.mcmc.metrics import bootstrap_interval, kappa_at

    rng = np.random.default_rng(3)
    x = rng.normal(2.0, 1.0, 400)
    lo, hi = bootstrap_interval(x, seed=1)
    # The mean's 95 % interval: ±1.96 σ/√n = ±0.098 about the sample mean.
    assert abs((hi - lo) / 2 - 0.098) < 0.012 and lo < x.mean() < hi
    assert bootstrap_interval(x, seed=1) == (lo, hi)  # seeded: the same interval
    # κ at ξ: an order statistic; its interval holds the estimate and lies within the
    # sample, and is coarse with few runs (its ends are order statistics too).
    k = rng.exponential(0.05, 100)
    klo, khi = bootstrap_interval(k, "kappa_at", 0.9, seed=1)
    assert klo <= kappa_at(k, 0.9) <= khi and k.min() <= klo and khi <= k.max()
    assert np.isclose(np.sort(k), klo).any() and np.isclose(np.sort(k), khi).any()
    with pytest.raises(ValueError, match="'mean' or 'kappa_at'"):
        bootstrap_interval(k, "median")


def test_the_rectangle_border_turns_a_vehicle_before_an_edge_it_heads_for():
    p = AUV
    box = Rectangle(-1000.0, 1000.0, -800.0, 800.0, border=True)
    s = Sampler(box, p)
    reach = 2 * (p.step + p.r_d)

    def lam(x, y, th, sampler=s):
        return K.border(K.RECT, sampler.dpar, x, y, th, p.step, p.r_d, p.d1, p.d2, True)

    x_near = 1000.0 - reach + 1.0  # within reach of the east edge
    assert lam(x_near, 0.0, 0.0) == 0.0 and lam(x_near, 0.0, 0.3) == 0.0  # heading out: turn
    assert lam(x_near, 0.0, np.pi) == 1.0  # heading back in: free to keep going
    assert lam(0.0, 0.0, 0.0) == 1.0  # deep inside: every heading is safe
    # A corner: heading out of either edge turns; into the room does not.
    cx, cy = x_near, 800.0 - reach + 1.0
    assert lam(cx, cy, np.pi / 2) == 0.0 and lam(cx, cy, 0.0) == 0.0
    assert lam(cx, cy, -3 * np.pi / 4) == 1.0
    # Off (the default): only leaving Xn forces a turn, as before.
    plain = Sampler(Rectangle(-1000.0, 1000.0, -800.0, 800.0), p)
    assert lam(x_near, 0.0, 0.0, plain) == 1.0


def test_the_rectangle_border_lowers_the_pile_up_at_edges_and_corners():
    """tools/corner_density.py at a tenth of its size: a flat field (uniform target),
    long straight runs; the disc's border keeps its edge at the uniform density."""
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from corner_density import density
    finally:
        sys.path.pop(0)
    k, bins = 4, (50, 40)

    def corner_edge(d):
        c = np.concatenate([d[:k, :k], d[:k, -k:], d[-k:, :k], d[-k:, -k:]], axis=None)
        edge = np.ones(bins, dtype=bool)
        edge[k:-k, k:-k] = False
        return np.nanmean(c), np.nanmean(d[edge])

    plain = corner_edge(density(Rectangle(-1000, 1000, -800, 800), 10, 18000, bins))
    border = corner_edge(density(Rectangle(-1000, 1000, -800, 800, border=True), 10, 18000, bins))
    assert plain[0] > 1.25 and plain[1] > 1.1  # the pile-up
    assert border[0] < plain[0] - 0.08 and border[1] < plain[1] - 0.04  # lowered, not gone


def test_the_reproduction_reads_a_thesis_bound_against_the_whole_interval():
    """'κ < 1 %' is borne out only by an interval below 1 %: an interval reaching from
    0.03 % to 100 % cannot tell (it was read as 'yes' from its lower end alone)."""
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from reproduce_mcmc import verdict
    finally:
        sys.path.pop(0)
    assert verdict(0.01, "<", 0.0003, 1.0).startswith("open")
    assert verdict(0.01, "<", 0.0009, 0.0014) == "yes"
    assert verdict(0.01, "<", 0.01, 0.3) == "no"
    assert verdict(0.32, "=", 0.2003, 0.3212) == "yes"
    assert verdict(0.07, "=", 0.0009, 0.0014) == "no"


def test_the_shipped_reproduction_reads_back_section_by_section():
    """`--only` replaces its figures' sections and keeps the others: the shipped document's
    sections read back with their sizes, one a figure (Fig. 4.6's at its largest size)."""
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from reproduce_mcmc import FIGURES, read_sections
    finally:
        sys.path.pop(0)
    sections = read_sections((ROOT / "docs" / "reproduction" / "mcmc.md").read_text())
    assert sorted(sections) == sorted(f.key for f in FIGURES)
    assert sections["4.6"][0] == "largest" and sections["4.8"][0] == "full"
    assert sections["4.6"][1][0].startswith("## Fig. 4.6 — ")
    assert all(line.startswith("## Fig. 4.6") for line in sections["4.6"][1] if line[:3] == "## ")
