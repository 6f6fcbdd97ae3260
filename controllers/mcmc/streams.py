"""Random streams, one per vehicle and purpose, computed inside the compiled kernel.

Every vehicle of every run owns two xoshiro256** generators (Blackman & Vigna 2018), one
for its environment (process and measurement noise) and one for its planner, seeded by
numpy's SeedSequence from (seed, run, vehicle, kind). A run's numbers therefore do not
depend on which process, machine or batch computes it, and a robot running the planner
alone draws exactly the numbers the vectorised engine draws for it. The state is four
uint64 words per stream; drawing costs a few nanoseconds and no Python call.

Normals come from the ziggurat of Marsaglia & Tsang (2000) in numpy's 256-layer form
(`Generator.standard_normal`): one 64-bit draw per normal 99 % of the time, 6 ns against
the polar method's 19 ns (it was the engine's largest cost after the field). Points on
the process-noise disc take both coordinates from one 64-bit draw (32 bits each: 1.4 nm
on a 3 m disc). Both changed the streams on 2026-12-17 (the polar method and two 53-bit
uniforms a point before); chains before and after agree in law, not in bits.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

ENV, PLANNER, RUN = 0, 1, 2  # stream kinds
_jit = nb.njit(cache=True, inline="always")
_U53 = 1.0 / 9007199254740992.0  # 2**-53
_U31 = 1.0 / 2147483648.0  # 2**-31


# numpy's constants: where the tail starts, and each layer's area
ZIGGURAT_R, ZIGGURAT_V = 3.6541528853610088, 4.92867323399e-3


def ziggurat_tables(
    r: float = ZIGGURAT_R, v: float = ZIGGURAT_V, layers: int = 256
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The normal ziggurat's tables (Marsaglia & Tsang 2000, §2; numpy's constants r, v):
    k_i = 2^52 x_{i−1}/x_i (the part of layer i wholly under the density), w_i = x_i/2^52,
    f_i = e^{−x_i²/2}; layer 0 is the base strip with its tail, of width v/f(r)."""
    m = 2.0**52
    k, w, f = np.zeros(layers, np.uint64), np.zeros(layers), np.zeros(layers)
    x = prev = r
    q = v / math.exp(-0.5 * r * r)
    k[0], w[0], w[-1] = int(r / q * m), q / m, r / m
    f[0], f[-1] = 1.0, math.exp(-0.5 * r * r)
    for i in range(layers - 2, 0, -1):
        x = math.sqrt(-2.0 * math.log(v / x + math.exp(-0.5 * x * x)))
        k[i + 1] = int(x / prev * m)
        prev = x
        f[i], w[i] = math.exp(-0.5 * x * x), x / m
    return k, w, f


_ZK, _ZW, _ZF = ziggurat_tables()
_ZR = ZIGGURAT_R
_M52 = np.uint64(0x000FFFFFFFFFFFFF)


def states(seed: int, pairs: list[tuple[int, int]], kind: int) -> np.ndarray:
    """Initial xoshiro256** states (N, 4) of the (run, vehicle) pairs' streams of `kind`:
    `SeedSequence(seed, spawn_key=(run, vehicle, kind)).generate_state(4, uint64)`, all
    pairs at once (`_seed_sequences`) where the key's values fit a word each."""
    keys = np.array([(run, vehicle, kind) for run, vehicle in pairs], dtype=object).reshape(-1, 3)
    if seed >= 0 and keys.size and keys.min() >= 0 and keys.max() < 2**32:
        out = _seed_sequences(seed, keys.astype(np.uint64))
    else:  # numpy's own, one pair at a time (and its errors for negative values)
        out = np.empty((len(pairs), 4), dtype=np.uint64)
        for n, key in enumerate(keys):
            seq = np.random.SeedSequence(seed, spawn_key=tuple(int(v) for v in key))
            out[n] = seq.generate_state(4, dtype=np.uint64)
    if np.any(np.all(out == 0, axis=1)):  # the one state xoshiro cannot leave
        raise ValueError("degenerate generator state")
    return out


# numpy's SeedSequence (bit_generator.pyx, after M. O'Neill's seed_seq of PCG): a pool of
# four 32-bit words, hashed and mixed with these multipliers.
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R, _M32 = 0xCA01F9DD, 0x4973F715, 0xFFFFFFFF


def _seed_sequences(seed: int, keys: np.ndarray) -> np.ndarray:
    """numpy's `SeedSequence(seed, spawn_key=k).generate_state(4, uint64)` for every row k
    of `keys` (N, K), each value below 2^32, in one pass of uint64 arrays (each held to
    32 bits): a Python SeedSequence costs ~40 µs, and a study seeds two per vehicle and
    run (0.2 s of 5000). The hash constants evolve independently of the data, so one
    schedule serves every row; tests/test_mcmc_streams compares it with numpy's."""
    m32 = np.uint64(_M32)
    entropy = []
    while seed > 0 or not entropy:  # the seed's 32-bit words, least significant first
        entropy.append(seed & _M32)
        seed >>= 32
    entropy += [0] * (4 - len(entropy))  # padded to the pool, as numpy does with a spawn key
    n = keys.shape[0]
    words = [np.full(n, w, np.uint64) for w in entropy] + list(keys.T)
    h = _INIT_A

    def hashmix(v: np.ndarray) -> np.ndarray:
        nonlocal h
        v = v ^ np.uint64(h)
        h = (h * _MULT_A) & _M32
        v = (v * np.uint64(h)) & m32
        return v ^ (v >> np.uint64(16))

    def mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = (np.uint64(_MIX_L) * x - np.uint64(_MIX_R) * y) & m32
        return r ^ (r >> np.uint64(16))

    pool = [hashmix(words[i]) for i in range(4)]
    for src in range(4):
        for dst in range(4):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for word in words[4:]:
        for dst in range(4):
            pool[dst] = mix(pool[dst], hashmix(word))
    h, half = _INIT_B, []
    for i in range(8):  # eight 32-bit words, paired little-endian into four uint64
        v = pool[i % 4] ^ np.uint64(h)
        h = (h * _MULT_B) & _M32
        v = (v * np.uint64(h)) & m32
        half.append(v ^ (v >> np.uint64(16)))
    return np.stack([half[2 * k] | (half[2 * k + 1] << np.uint64(32)) for k in range(4)], 1)


def run_generator(seed: int, run: int) -> np.random.Generator:
    """A run's own numpy stream: its field's sources, its initial states."""
    seq = np.random.SeedSequence(seed, spawn_key=(run, 0, RUN))
    return np.random.Generator(np.random.PCG64(seq))


@_jit
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@_jit
def load(s, i):
    """Stream i of the state array s (N, 4) as a generator held in values (registers)."""
    return s[i, 0], s[i, 1], s[i, 2], s[i, 3]


@_jit
def store(s, i, g):
    s[i, 0], s[i, 1], s[i, 2], s[i, 3] = g


@_jit
def draw(g):
    """xoshiro256** step of a generator g held as four words: (64 bits, the next g).
    A loop that keeps its streams in values (kernel._chunk_alone, whose docstring gives
    what that measured) stores them once a chunk, not after every draw."""
    s0, s1, s2, s3 = g
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, (s0, s1, s2, s3)


@_jit
def draw_uniform(g):
    """U[0, 1) with 53 random bits, and the next g."""
    u, g = draw(g)
    return float(u >> np.uint64(11)) * _U53, g


@_jit
def draw_normal(g):
    """N(0, 1) by the ziggurat (module docstring), and the next g: 8 bits pick a layer, 1
    the sign, 52 the abscissa; outside the layer's inner part the wedge is accepted
    against the density, and in the base layer's tail x > r by Marsaglia's exponential
    rejection (1964)."""
    while True:
        u, g = draw(g)
        layer = int(u & np.uint64(0xFF))
        u >>= np.uint64(8)
        a = (u >> np.uint64(1)) & _M52
        x = float(np.int64(a)) * _ZW[layer]  # via int64: a < 2^52, and cheaper than uint64
        if u & np.uint64(1):
            x = -x
        if a < _ZK[layer]:
            return x, g
        if layer == 0:
            while True:
                v, g = draw_uniform(g)
                t = -math.log1p(-v) / _ZR
                v, g = draw_uniform(g)
                e = -math.log1p(-v)
                if e + e > t * t:
                    return (-(_ZR + t) if (a >> np.uint64(8)) & np.uint64(1) else _ZR + t), g
        else:
            v, g = draw_uniform(g)
            if (_ZF[layer - 1] - _ZF[layer]) * v + _ZF[layer] < math.exp(-0.5 * x * x):
                return x, g


@_jit
def draw_in_disc(g, radius):
    """A point uniform on the disc of `radius` about the origin, by rejection from the
    square (each try takes both coordinates from one draw), and the next g."""
    while True:
        u, g = draw(g)
        a = float(np.int64(u >> np.uint64(32))) * _U31 - 1.0
        b = float(np.int64(u & np.uint64(0xFFFFFFFF))) * _U31 - 1.0
        if a * a + b * b <= 1.0:
            return radius * a, radius * b, g


# The same draws on stream i of a state array, stored back after each.


@_jit
def uniform(s, i):
    u, g = draw_uniform(load(s, i))
    store(s, i, g)
    return u


@_jit
def normal(s, i):
    x, g = draw_normal(load(s, i))
    store(s, i, g)
    return x


@_jit
def in_disc(s, i, radius):
    a, b, g = draw_in_disc(load(s, i), radius)
    store(s, i, g)
    return a, b
