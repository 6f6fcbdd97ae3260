"""Random streams, one per vehicle and purpose, computed inside the compiled kernel.

Every vehicle of every run owns two xoshiro256** generators (Blackman & Vigna 2018), one
for its environment (process and measurement noise) and one for its planner, seeded by
numpy's SeedSequence from (seed, run, vehicle, kind). A run's numbers therefore do not
depend on which process, machine or batch computes it, and a robot running the planner
alone draws exactly the numbers the vectorised engine draws for it. The state is four
uint64 words per stream; drawing costs a few nanoseconds and no Python call.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

ENV, PLANNER, RUN = 0, 1, 2  # stream kinds
_jit = nb.njit(cache=True, inline="always")
_U53 = 1.0 / 9007199254740992.0  # 2**-53


def states(seed: int, pairs: list[tuple[int, int]], kind: int) -> np.ndarray:
    """Initial xoshiro256** states (N, 4) of the (run, vehicle) pairs' streams of `kind`."""
    out = np.empty((len(pairs), 4), dtype=np.uint64)
    for n, (run, vehicle) in enumerate(pairs):
        seq = np.random.SeedSequence(seed, spawn_key=(run, vehicle, kind))
        out[n] = seq.generate_state(4, dtype=np.uint64)
    if np.any(np.all(out == 0, axis=1)):  # the one state xoshiro cannot leave
        raise ValueError("degenerate generator state")
    return out


def run_generator(seed: int, run: int) -> np.random.Generator:
    """A run's own numpy stream: its field's sources, its initial states."""
    seq = np.random.SeedSequence(seed, spawn_key=(run, 0, RUN))
    return np.random.Generator(np.random.PCG64(seq))


@_jit
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@_jit
def next_u64(s, i):
    """xoshiro256** step of stream i of the state array s (N, 4)."""
    s0, s1, s2, s3 = s[i, 0], s[i, 1], s[i, 2], s[i, 3]
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    s[i, 0], s[i, 1], s[i, 2], s[i, 3] = s0, s1, s2, s3
    return result


@_jit
def uniform(s, i):
    """U[0, 1) with 53 random bits."""
    return float(next_u64(s, i) >> np.uint64(11)) * _U53


@_jit
def normal(s, i):
    """N(0, 1) by Marsaglia's polar method (one of the pair; the other is not kept)."""
    while True:
        a = 2.0 * uniform(s, i) - 1.0
        b = 2.0 * uniform(s, i) - 1.0
        q = a * a + b * b
        if 0.0 < q < 1.0:
            return a * math.sqrt(-2.0 * math.log(q) / q)


@_jit
def in_disc(s, i, radius):
    """A point uniform on the disc of `radius` about the origin, by rejection."""
    while True:
        a = 2.0 * uniform(s, i) - 1.0
        b = 2.0 * uniform(s, i) - 1.0
        if a * a + b * b <= 1.0:
            return radius * a, radius * b
