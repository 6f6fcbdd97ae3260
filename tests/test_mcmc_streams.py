"""The kernel's random numbers: the ziggurat's tables and its normals, the disc's points,
and the turn decided without tanh equal to the exact comparison."""

import math

import numba as nb
import numpy as np
from scipy import stats

from controllers.mcmc import kernel as K
from controllers.mcmc.domains import Disc
from controllers.mcmc.samplers import MCMCParams, Sampler
from controllers.mcmc.streams import (
    ZIGGURAT_R,
    ZIGGURAT_V,
    in_disc,
    normal,
    states,
    uniform,
    ziggurat_tables,
)

R_TAIL, V_LAYER = ZIGGURAT_R, ZIGGURAT_V


@nb.njit(cache=True)
def _draws(s, n, gaussian):
    out = np.empty(n)
    for k in range(n):
        out[k] = normal(s, 0) if gaussian else uniform(s, 0)
    return out


@nb.njit(cache=True)
def _points(s, n, radius):
    out = np.empty((n, 2))
    for k in range(n):
        out[k, 0], out[k, 1] = in_disc(s, 0, radius)
    return out


def test_every_ziggurat_layer_has_the_same_area():
    k, w, f = ziggurat_tables()
    x = w * 2.0**52  # right ends x_i; layer 0 is the base strip with the tail
    assert x[255] == R_TAIL and f[0] == 1.0 and k[1] == 0
    tail = math.sqrt(math.pi / 2) * math.erfc(R_TAIL / math.sqrt(2))
    assert abs(R_TAIL * f[255] + tail - V_LAYER) < 1e-10 * V_LAYER  # base strip + tail = v
    layers = x[1:] * (f[:-1] - f[1:])  # layer i spans [0, x_i] between f_i and f_{i−1}
    assert np.allclose(layers[1:], V_LAYER, rtol=1e-9)  # the top layer closes the curve
    assert abs(layers[0] - V_LAYER) < 1e-6 * V_LAYER
    # numpy's ziggurat_constants.h: ki_double[0] = 0x000EF33D8025EF6A (= 2^52 r / x_0)
    assert abs(int(k[0]) - 0x000EF33D8025EF6A) < 1e-10 * 2**52
    assert np.all(np.diff(x[1:]) > 0) and np.all(np.diff(f) < 0)


def test_normals_are_standard_normal_in_the_bulk_and_the_tail():
    x = _draws(states(11, [(0, 0)], 0), 2_000_000, True)
    assert abs(x.mean()) < 4 / math.sqrt(len(x)) and abs(x.std() - 1) < 2e-3
    assert stats.kstest(x, "norm").pvalue > 0.01
    # beyond r the base layer's tail: 2 Φ(−r) = 2.58e-4 of the draws, ±4 σ of the count
    tail = np.mean(np.abs(x) > R_TAIL)
    p = 2 * stats.norm.sf(R_TAIL)
    assert abs(tail - p) < 4 * math.sqrt(p / len(x))
    assert abs(np.mean(x**4) - 3) < 0.03  # kurtosis: the wedges' acceptance is right
    beyond = x[np.abs(x) > R_TAIL]
    assert stats.kstest(np.abs(beyond), stats.truncnorm(R_TAIL, np.inf).cdf).pvalue > 0.01


def test_disc_points_are_uniform_on_the_disc():
    p = _points(states(12, [(0, 0)], 0), 400_000, 3.0)
    r = np.hypot(p[:, 0], p[:, 1])
    assert r.max() <= 3.0
    assert stats.kstest((r / 3.0) ** 2, "uniform").pvalue > 0.01  # area below r ∝ r²
    phi = np.arctan2(p[:, 1], p[:, 0])
    assert stats.kstest((phi + np.pi) / (2 * np.pi), "uniform").pvalue > 0.01


def test_a_stream_is_its_seed_and_uniforms_are_uniform():
    a = _draws(states(5, [(2, 1)], 1), 100_000, False)
    assert np.array_equal(a, _draws(states(5, [(2, 1)], 1), 100_000, False))
    assert not np.array_equal(a, _draws(states(5, [(2, 1)], 0), 100_000, False))
    assert a.min() >= 0.0 and a.max() < 1.0 and stats.kstest(a, "uniform").pvalue > 0.01


def test_the_turn_decided_by_bounds_is_the_exact_comparison():
    s = Sampler(Disc(1000.0), MCMCParams(1.5, 20.0, 3.0, 300.0, 0.15, 0.0101))
    rng = np.random.default_rng(4)
    meas = np.concatenate([rng.uniform(0, 1, 20000), 0.15 + rng.normal(0, 0.01, 20000)])
    lam = rng.choice([0.0, 0.37, 1.0], len(meas))
    exact = [K.turn_probability(s.P, y, la) for y, la in zip(meas, lam, strict=True)]
    # u drawn uniform, and u placed within a few ulps either side of α itself
    u = np.concatenate([rng.uniform(0, 1, len(meas)), np.nextafter(exact, 0), exact])
    m3, l3, a3 = np.tile(meas, 3), np.tile(lam, 3), np.tile(exact, 3)
    got = np.array([K.turns(s.P, y, la, v) for y, la, v in zip(m3, l3, u, strict=True)])
    assert np.array_equal(got, u < a3)
    assert got.any() and not got.all()


def test_streams_are_seeded_as_numpy_seed_sequences_are():
    rng = np.random.default_rng(3)
    for seed in [0, 1, 12345, 2**32 - 1, 2**32, 2**70 + 3]:  # one, two and three words
        pairs = [(0, 0), (1, 2), (499, 4)] + [
            (int(r), int(v)) for r, v in rng.integers(0, 2**32, (40, 2))
        ]
        for kind in (0, 1):
            want = [
                np.random.SeedSequence(seed, spawn_key=(r, v, kind)).generate_state(4, np.uint64)
                for r, v in pairs
            ]
            assert np.array_equal(states(seed, pairs, kind), np.array(want))
    big = [(2**40, 1)]  # a key word beyond 32 bits: numpy's own path
    want = np.random.SeedSequence(7, spawn_key=(2**40, 1, 0)).generate_state(4, np.uint64)
    assert np.array_equal(states(7, big, 0), want[None])
