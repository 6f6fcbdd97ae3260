"""Vectorised Monte Carlo engine: many runs × vehicles of one sampler, with histograms.

A run is independent of every other (its own streams, streams.py), so runs can be split
over processes or machines and give the same numbers. A batch of runs advances from
checkpoint to checkpoint (4096 steps at a time when traced) in the compiled kernel
(kernel.run_block), runs in parallel over the cores.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controllers.mcmc import kernel as K
from controllers.mcmc.fields import ExponentialSources, GaussianSources, tied_maxima
from controllers.mcmc.metrics import bin_index, grid_shape, kappa_tied, padded_maxima, tvd
from controllers.mcmc.samplers import Sampler
from controllers.mcmc.streams import ENV, PLANNER, run_generator, states

TRACE_CHUNK = 4096  # steps per kernel call when run 0 is traced
FieldFactory = Callable[[np.random.Generator], GaussianSources | ExponentialSources]


@dataclass(frozen=True)
class Mission:
    """What every engine's run takes besides its sampler and field: the group size, the
    steps, the seed of the per-vehicle streams, the sensor noise σ_sens (3.22), and the
    histogram grid (bins × bins, or (bx, by), over X's bounding box) with its checkpoints
    (step counts; None: the last step only)."""

    vehicles: int
    steps: int
    seed: int
    sigma_sens: float
    bins: int | tuple[int, int] = 100
    checkpoints: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.steps < 1 or self.vehicles < 1:
            raise ValueError("steps and vehicles must be positive")
        if min(self.grid) < 1:
            raise ValueError(f"histogram grid {self.bins} must have a bin per axis")

    @property
    def grid(self) -> tuple[int, int]:
        """(bx, by): bins along x and y."""
        return grid_shape(self.bins)

    @property
    def settings(self) -> tuple[int, int, int, float, int | tuple[int, int]]:
        """(vehicles, steps, seed, sigma_sens, bins), for the engines' loops."""
        return self.vehicles, self.steps, self.seed, self.sigma_sens, self.bins

    def checkpoint_steps(self) -> np.ndarray:
        """The checkpoints as sorted unique step counts in [1, steps], ending at steps."""
        cps = [self.steps] if self.checkpoints is None else self.checkpoints
        cps = np.unique(np.clip(np.asarray(cps, dtype=np.int64), 1, self.steps))
        return cps if cps[-1] == self.steps else np.append(cps, self.steps)


@dataclass
class RunResult:
    """What one run leaves: its field's maximiser, histograms, κ and TVD over time."""

    run: int
    maximiser: np.ndarray  # (2,)
    checkpoints: np.ndarray  # step counts at which the curves are taken
    histograms: np.ndarray  # (n_checkpoints, bx·by) cumulative visit counts
    kappa: np.ndarray  # (n_checkpoints,)
    tvd_final: np.ndarray  # (n_checkpoints,) TVD to this run's final histogram
    steps: int
    vehicles: int
    sample_gain: float = float("nan")  # VMCMC: (virtual − transit) / nominal steps

    @property
    def final(self) -> np.ndarray:
        return self.histograms[-1]


def cells_in(dom, bins: int | tuple[int, int]) -> tuple[float, np.ndarray]:
    """The histogram grid's cell area and which cells' centres lie in X (for κ)."""
    bounds = dom.bounds
    bx, by = grid_shape(bins)
    cell = (bounds[1] - bounds[0]) * (bounds[3] - bounds[2]) / (bx * by)
    cx = bounds[0] + (np.arange(bx) + 0.5) / bx * (bounds[1] - bounds[0])
    cy = bounds[2] + (np.arange(by) + 0.5) / by * (bounds[3] - bounds[2])
    return cell, dom.contains(np.stack(np.meshgrid(cx, cy, indexing="ij"), -1).reshape(-1, 2))


# Histogram entries whose κ and TVD are taken in one pass: 4 MB a temporary, below the
# 32 MB up to which glibc's mmap threshold rises after a free, so later passes reuse the
# memory instead of faulting in fresh pages (0.11 s of the bench's set-up with 40 MB ones).
RESULT_CELLS = 500_000


def run_results(
    runs: list[int],
    maxima: np.ndarray,
    checkpoints: np.ndarray,
    hists: np.ndarray,
    dom,
    bins: int | tuple[int, int],
    steps: int,
    vehicles: int,
    cells: tuple[float, np.ndarray] | None = None,
) -> list[RunResult]:
    """Each run's `RunResult` from the cumulative histograms (n_checkpoints, R, bx·by) of
    runs `runs`, whose maximisers are `maxima` (R, 2), or their tied maxima ((R, K, 2) or
    a list of (K_r, 2), largest first: κ against the first reached, `kappa_tied`). κ and
    TVD are taken over many runs a pass (each run's values are those of its own pass:
    every sum runs along one run's row), since per run their numpy calls cost more than
    the arithmetic."""
    cell, in_x = cells or cells_in(dom, bins)
    tied = padded_maxima(maxima)
    target = bin_index(tied, tuple(dom.bounds), bins)  # (R, K)
    n_cp, R, B = hists.shape
    batch = max(1, RESULT_CELLS // (n_cp * B))
    out = []
    for j0 in range(0, R, batch):
        h = hists[:, j0 : j0 + batch]
        t = np.broadcast_to(target[j0 : j0 + batch], (*h.shape[:2], target.shape[-1]))
        ks, ts = kappa_tied(h, t, cell, dom.area, in_x), np.zeros(h.shape[:2])
        if n_cp > 1:  # the last checkpoint's TVD to itself is 0: not computed
            ts[:-1] = tvd(h[:-1], h[-1:])
        for j in range(h.shape[1]):
            run = runs[j0 + j]
            out.append(RunResult(run, tied[j0 + j, 0], checkpoints, h[:, j], ks[:, j],
                                 ts[:, j], steps, vehicles))  # fmt: skip
    return out


def encode_fields(fields: list) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    f0 = fields[0]
    if all(isinstance(f, GaussianSources) for f in fields):
        kind, rates = K.GAUSS, np.full(len(f0.weights), float(f0.m))
    elif all(isinstance(f, ExponentialSources) for f in fields):
        kind, rates = K.EXPO, np.asarray(f0.rates, dtype=float)
    else:
        raise TypeError("the engine runs fields that are sums of sources, of one kind")
    for f in fields[1:]:
        same = np.array_equal(f.weights, f0.weights) and (
            f.m == f0.m if kind == K.GAUSS else np.array_equal(f.rates, f0.rates)
        )
        if not same:
            raise ValueError("the runs of one batch must share weights and rates")
    src = np.stack([np.asarray(f.positions, dtype=float) for f in fields])
    return kind, src, np.asarray(f0.weights, dtype=float), rates


def simulate(
    sampler: Sampler,
    field_of_run: FieldFactory,
    runs: list[int],
    mission: Mission,
    trace: Callable[[int, np.ndarray], None] | None = None,
) -> list[RunResult]:
    """Run `runs` (indices) of the mission's vehicles, its steps each.

    `field_of_run(rng)` builds a run's field from the run's own stream (random sources, or
    fixed ones). Measurements are ȳ = clip(C(x) + η, 0, 1), η ~ N(0, σ_sens²) (3.22),
    (3.23); each step moves a vehicle by its nominal step plus w uniform on the disc of
    radius r_D (3.12). Histograms count the visited positions x_1 … x_steps on a bins ×
    bins (or bx × by) grid over X's bounding box, cumulatively at each checkpoint (a step
    count).
    `trace(k0, positions)` receives run `runs[0]`'s positions (B, V, 2) block by block.
    """
    dom = sampler.domain
    if not runs:
        raise ValueError("no runs to simulate")
    vehicles, steps, seed, sigma_sens, bins = mission.settings
    cps = mission.checkpoint_steps()
    R, V = len(runs), vehicles
    fields, starts = [], []
    for r in runs:
        rg = run_generator(seed, r)
        f = field_of_run(rg)
        fields.append(f)
        starts.append(sampler.initial_state(rg, V, f))
    maxima = tied_maxima(fields)
    fkind, src, w, rates = encode_fields(fields)
    X = np.concatenate([s.x for s in starts])
    TH = np.concatenate([s.theta for s in starts])
    SP = np.concatenate([s.speed for s in starts])
    best_x = np.concatenate([s.best_x for s in starts])
    BX, BY = best_x[:, 0].copy(), best_x[:, 1].copy()
    BC = np.concatenate([s.best_y for s in starts])
    pairs = [(r, v) for r in runs for v in range(V)]
    es, ps = states(seed, pairs, ENV), states(seed, pairs, PLANNER)
    bounds = np.asarray(dom.bounds, dtype=float)
    grid = mission.grid
    # Counting goes into the checkpoint's own slice, carried over to the next one: the last
    # checkpoint's histograms are then never copied (a copy faults in fresh pages).
    hists = np.zeros((len(cps), R, grid[0] * grid[1]), dtype=np.int64)
    status = np.zeros(R * V, dtype=np.int64)
    done = 0
    for ci, cp in enumerate(cps):
        counts = hists[ci]
        if ci:
            counts[:] = hists[ci - 1]
        while done < cp:  # traced in chunks, so a trace stays small
            n = int(min(cp - done, TRACE_CHUNK)) if trace else int(cp - done)
            tr = np.zeros((n if trace else 0, V, 2))
            K.run_block(
                sampler.P,
                sampler.encoded,
                (fkind, src, w, rates),
                sigma_sens,
                (X, TH, SP, BX, BY, BC),
                es,
                ps,
                bounds,
                grid,
                counts,
                V,
                n,
                status,
                tr,
            )
            if status.any():
                bad = pairs[int(np.argmax(status))]
                raise RuntimeError(f"run {bad[0]}, vehicle {bad[1]}: no valid heading found")
            if trace:
                trace(done, tr)
            done += n
    return run_results(runs, maxima, cps, hists, dom, bins, steps, V)


def simulate_per_vehicle(
    sampler: Sampler, field_of_run: FieldFactory, run: int, mission: Mission
) -> np.ndarray:
    """One run in plain Python, each vehicle a `RobotPlanner`: positions (steps, V, 2).

    The reference the engine is checked against (same seed, same chains), and the
    baseline of tools/bench_mcmc.py.
    """
    from controllers.mcmc.samplers import ChainState, RobotPlanner
    from controllers.mcmc.streams import in_disc, normal

    vehicles, steps, seed, sigma_sens, _ = mission.settings
    rg = run_generator(seed, run)
    field = field_of_run(rg)
    fkind, src, w, rates = encode_fields([field])
    start = sampler.initial_state(rg, vehicles, field)
    planners = [
        RobotPlanner(
            sampler,
            ChainState(
                start.x[v : v + 1],
                start.theta[v : v + 1],
                start.speed[v : v + 1],
                start.best_x[v : v + 1],
                start.best_y[v : v + 1],
            ),
            seed,
            run,
            v,
        )
        for v in range(vehicles)
    ]
    env = states(seed, [(run, v) for v in range(vehicles)], ENV)
    x = start.x.copy()
    out = np.empty((steps, vehicles, 2))
    y = np.empty(vehicles)
    for k in range(steps):
        for v in range(vehicles):
            c = K.field_value(fkind, src[0], w, rates, x[v, 0], x[v, 1])
            y[v] = min(max(c + sigma_sens * normal(env, v), 0.0), 1.0)
        best = int(np.argmax(y))
        shared = (y[best], x[best].copy())
        for v, p in enumerate(planners):
            nominal, _ = p.plan(x[v], y[v], shared=shared)
            x[v] = nominal + in_disc(env, v, sampler.params.r_d)
        out[k] = x
    return out
