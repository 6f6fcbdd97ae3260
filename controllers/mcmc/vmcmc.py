"""Virtual MCMC, Algorithm 4.3, with one regression shared by the group (§4.3.4, Alg. 4.4).

Every real step, each vehicle measures, the shared regression (regression.py) takes the
group's measurements, and each vehicle takes its sampler step (Alg. 3.1 and the options
of samplers.py). Where the confidence E at the next-next position is below e_conf, a
virtual chain runs on Ĉ from the new state for at most l_max steps while E stays below
e_conf at its next step; the vehicle then travels straight to the virtual chain's end at
top speed, measuring on the way (transit states: they refine Ĉ, they are not samples),
and its real chain resumes there. The combined chain (real and virtual states, transits
skipped) is what the histogram counts. Mission time counts real and transit steps.

`simulate_vmcmc` is the reference, in Python, by default with the exact dense regression
over all M bases (a rank-N update of the 2053² covariance per step: ~30 ms a step).
`simulate_vmcmc_fast` is the same loop compiled, with the tiled regression of
local_regression.py: the same chains as the reference run on that regression (tests),
~3 s for a 5-vehicle, 200 h run (NH + VV, 2026-12-17).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from controllers.mcmc import kernel as K
from controllers.mcmc.engine import Mission, encode_fields
from controllers.mcmc.local_regression import assimilate, confidence, predict
from controllers.mcmc.metrics import bin_index
from controllers.mcmc.regression import RBFBasis
from controllers.mcmc.samplers import Sampler
from controllers.mcmc.streams import (
    ENV,
    PLANNER,
    in_disc,
    load,
    normal,
    run_generator,
    states,
    store,
)


@dataclass(frozen=True)
class VirtualParams:
    """Alg. 4.3's parameters, §4.3.4 values in the studies."""

    sigma_z: float = 0.5  # prior std of the weights (4.32)
    sigma_eta: float = 0.05  # measurement std of the model (4.33)
    e_conf: float = 0.004  # confidence level: E below it is trusted
    l_max: int = 50  # most virtual steps per virtual chain


@dataclass
class VirtualResult:
    histogram: np.ndarray  # combined chain, bx·by
    checkpoints: np.ndarray  # real-time steps at which histograms were taken
    histograms: np.ndarray  # (n_checkpoints, bx·by)
    maxima: np.ndarray  # the tied maxima (K, 2), largest first (fields.TIE)
    real_steps: int  # nominal steps of the real chains (vehicle-steps)
    virtual_steps: int
    transit_steps: int

    @property
    def sample_gain(self) -> float:
        """(virtual − transit steps) / nominal steps (SPEC §1)."""
        return (self.virtual_steps - self.transit_steps) / max(self.real_steps, 1)


def start_run(sampler: Sampler, field_of_run, seed: int, run: int, vehicles: int):
    """A run's field (and its kernel encoding), initial chain arrays and streams."""
    rg = run_generator(seed, run)
    field = field_of_run(rg)
    s0 = sampler.initial_state(rg, vehicles, field)
    chains = (
        s0.x.copy(),
        s0.theta.copy(),
        s0.speed.copy(),
        s0.best_x[:, 0].copy(),
        s0.best_x[:, 1].copy(),
        s0.best_y.copy(),
    )
    pairs = [(run, v) for v in range(vehicles)]
    return (
        field,
        encode_fields([field]),
        chains,
        (states(seed, pairs, ENV), states(seed, pairs, PLANNER)),
    )


class SharedRegression:
    """The dense recursive regression over Φ, updated with a block of measurements."""

    def __init__(self, basis: RBFBasis, p: VirtualParams):
        self.basis, self.noise = basis, p.sigma_eta**2
        self.mean = np.zeros(basis.size)
        self.cov = np.eye(basis.size) * p.sigma_z**2

    def update(self, x: np.ndarray, y: np.ndarray) -> None:
        """Condition on measurements y at x (n, 2): the rank-n form of (4.37)–(4.38)."""
        phi = self.basis(x)  # (n, M)
        u = self.cov @ phi.T  # (M, n)
        s = self.noise * np.eye(len(y)) + phi @ u
        gain = np.linalg.solve(s, u.T).T  # (M, n)
        self.mean += gain @ (y - phi @ self.mean)
        self.cov -= gain @ u.T

    def predict(self, x: np.ndarray) -> float:
        return float(self.basis(x) @ self.mean)

    def confidence(self, x: np.ndarray) -> float:
        phi = self.basis(x)
        return float(self.noise + phi @ self.cov @ phi)


class TiledRegression:
    """The local (tiled) regression behind the same face as `SharedRegression`."""

    def __init__(self, layout, p: VirtualParams):
        from controllers.mcmc.local_regression import LocalRegression

        self.local = LocalRegression(layout, p.sigma_z, p.sigma_eta)

    def update(self, x: np.ndarray, y: np.ndarray) -> None:
        self.local.update(x, y)  # one block, as the compiled loop takes a step's

    def predict(self, x: np.ndarray) -> float:
        return self.local.predict(x)[0]

    def confidence(self, x: np.ndarray) -> float:
        return self.local.predict(x)[1]


def simulate_vmcmc(
    sampler: Sampler,
    basis: RBFBasis,
    vp: VirtualParams,
    field_of_run,
    run: int,
    mission: Mission,
    regression=None,
) -> VirtualResult:
    """One run of Alg. 4.3 for the mission's real-time steps, in Python (the reference).

    `regression` defaults to the exact dense one over `basis`.
    """
    dom, p = sampler.domain, sampler.params
    vehicles, steps, seed, sigma_sens, bins = mission.settings
    field, (fkind, src, w, rates), (x, th, sp, bx, by, bc), (env, plan) = start_run(
        sampler, field_of_run, seed, run, vehicles
    )
    reg = regression if regression is not None else SharedRegression(basis, vp)
    cps = np.asarray([steps] if mission.checkpoints is None else mission.checkpoints, np.int64)
    hist = np.zeros(mission.grid[0] * mission.grid[1], dtype=np.int64)
    hists = []
    transit: list[list[np.ndarray]] = [[] for _ in range(vehicles)]
    counts = {"real": 0, "virtual": 0, "transit": 0}
    bounds = dom.bounds
    step_max = p.step

    def count(pos):
        hist[bin_index(np.asarray(pos), bounds, bins)] += 1

    def measure(v, pos):
        c = K.field_value(fkind, src[0], w, rates, float(pos[0]), float(pos[1]))
        return min(max(c + sigma_sens * normal(env, v), 0.0), 1.0)

    def kernel_step(v, pos, theta, speed, y, gy, gpos):
        try:
            return sampler.step(pos, theta, speed, ((bx[v], by[v]), bc[v]), y, plan, v, (gy, gpos))
        except RuntimeError as e:
            raise RuntimeError(f"vehicle {v}: {e}") from None

    for k in range(1, steps + 1):
        xs, ys = [], []
        free = [v for v in range(vehicles) if not transit[v]]
        for v in range(vehicles):  # vehicles in transit measure along their line
            if transit[v]:
                x[v] = transit[v].pop(0)
                xs.append(x[v].copy())
                ys.append(measure(v, x[v]))
                counts["transit"] += 1
        y = np.zeros(vehicles)
        for v in free:
            y[v] = measure(v, x[v])
            xs.append(x[v].copy())
            ys.append(y[v])
        best = max(free, key=lambda v: y[v]) if free else None
        reg.update(np.array(xs), np.array(ys))
        here = x.copy()  # where this step's measurements were taken
        for v in free:
            gy, gpos = (y[best], here[best]) if best is not None else (y[v], here[v])
            o = kernel_step(v, x[v], th[v], sp[v], y[v], gy, gpos)
            th[v], sp[v], bx[v], by[v], bc[v] = o[[K.S_TH, K.S_V, K.S_BX, K.S_BY, K.S_BC]]
            wx, wy = in_disc(env, v, p.r_d)
            x[v] = (o[K.S_X] + wx, o[K.S_Y] + wy)
            counts["real"] += 1
            count(x[v])
            ahead = x[v] + step_max * np.array(K.cos_sin(float(th[v])))  # the kernel's cos
            if reg.confidence(ahead) >= vp.e_conf:
                continue
            # Virtual chain from the new state, on Ĉ, without process noise.
            xv, tv, vv = x[v].copy(), th[v], sp[v]
            for _ in range(vp.l_max):
                ahead = xv + step_max * np.array(K.cos_sin(float(tv)))
                if reg.confidence(ahead) >= vp.e_conf:
                    break
                o = kernel_step(
                    v, xv, tv, vv, min(max(reg.predict(xv), 0.0), 1.0), reg.predict(xv), xv
                )
                tv, vv = o[K.S_TH], o[K.S_V]
                xv = o[[K.S_X, K.S_Y]]
                counts["virtual"] += 1
                count(xv)
            if np.array_equal(xv, x[v]):
                continue
            d = xv - x[v]
            n = max(int(math.ceil(math.sqrt(d[0] * d[0] + d[1] * d[1]) / step_max)), 1)
            transit[v] = [x[v] + d * (i / n) for i in range(1, n + 1)]
            th[v], sp[v] = tv, vv
        if k in cps:
            hists.append(hist.copy())
    target = np.asarray(field.maxima(), dtype=float)
    return VirtualResult(
        hist, cps, np.array(hists), target, counts["real"], counts["virtual"], counts["transit"]
    )


# Compiled without numba's reference counting (NRT), as numba does for its own hot helpers
# (`_nrt=False` in numba/cpython/unicode.py): the loops allocate nothing, their callers hold
# every array, and each view or inlined call had taken an atomic increment and decrement of
# its array's count. In a profile of VMCMC-NH-VV's run 0 (perf) those locked instructions
# took 13 % of the samples; without them the run's median time fell 4.41 → 3.87 s.
_bare = nb.njit(cache=True, nogil=True, _nrt=False)


@_bare
def _vmcmc_loop(
    P,
    dom,
    fld,
    sigma,
    chains,
    es,
    ps,
    steps,
    noise,
    e_conf,
    l_max,
    lay,
    mean,
    cov,
    work,
    block,
    bounds,
    bins,
    cps,
    hists,
    counts,
    scratch,
):
    """The reference loop of `simulate_vmcmc` compiled, with the tiled regression. Its
    arrays come in `scratch` (`_scratch`), zeroed: the loop allocates nothing."""
    fkind, src, w, rates = fld
    X, TH, SP, BX, BY, BC = chains
    V = X.shape[0]
    hist, t_start, t_delta, t_n, t_i, here, y, free, mx, my, mv = scratch
    step_max = P[K.SPEED] * P[K.PERIOD]
    ci = 0
    for k in range(1, steps + 1):
        nm = 0
        for v in range(V):  # transits first: measure along the line, in vehicle order
            free[v] = t_n[v] == 0
            if not free[v]:
                t_i[v] += 1
                X[v, 0] = t_start[v, 0] + t_delta[v, 0] * (t_i[v] / t_n[v])
                X[v, 1] = t_start[v, 1] + t_delta[v, 1] * (t_i[v] / t_n[v])
                mx[nm], my[nm] = X[v, 0], X[v, 1]
                mv[nm] = _measure(fkind, src, w, rates, sigma, es, v, X[v, 0], X[v, 1])
                nm += 1
                counts[2] += 1
                if t_i[v] == t_n[v]:
                    t_n[v] = 0
        best = -1
        for v in range(V):
            if free[v]:
                y[v] = _measure(fkind, src, w, rates, sigma, es, v, X[v, 0], X[v, 1])
                if best < 0 or y[v] > y[best]:
                    best = v
        for v in range(V):
            if free[v]:
                mx[nm], my[nm], mv[nm] = X[v, 0], X[v, 1], y[v]
                nm += 1
        assimilate(lay, mean, cov, work, block, noise, mx, my, mv, nm)
        for v in range(V):  # an element loop: `here[:] = X` allocates a temporary
            here[v, 0], here[v, 1] = X[v, 0], X[v, 1]
        for v in range(V):
            if not free[v]:
                continue
            ct, st = K.cos_sin(TH[v])  # hold False below: point vehicles never wait
            code, nx, ny, TH[v], ct, st, SP[v], BX[v], BY[v], BC[v], g = K.step(
                P, dom, X[v, 0], X[v, 1], TH[v], ct, st, SP[v], BX[v], BY[v], BC[v], False,
                y[v], load(ps, v), here[best, 0], here[best, 1], y[best], K.NO_OBSTACLES,
            )  # fmt: skip
            store(ps, v, g)
            if code != K.OK:
                return -1
            wx, wy = in_disc(es, v, P[K.RD])
            X[v, 0], X[v, 1] = nx + wx, ny + wy
            counts[0] += 1
            _count(hist, X[v, 0], X[v, 1], bounds, bins)  # (ct, st): the step's, cos_sin(θ)
            e = confidence(lay, cov, work, noise, X[v, 0] + step_max * ct, X[v, 1] + step_max * st)
            if e >= e_conf:
                continue
            code, xv0, xv1, tv, vv = _virtual_chain(
                P, dom, ps, v, X[v, 0], X[v, 1], TH[v], SP[v], ct, st, BX[v], BY[v], BC[v],
                step_max, noise, e_conf, l_max, lay, mean, cov, work, bounds, bins, hist, counts,
            )  # fmt: skip
            if code != K.OK:
                return -1
            if xv0 == X[v, 0] and xv1 == X[v, 1]:
                continue
            d0, d1 = xv0 - X[v, 0], xv1 - X[v, 1]
            t_start[v, 0], t_start[v, 1] = X[v, 0], X[v, 1]
            t_delta[v, 0], t_delta[v, 1] = d0, d1
            t_n[v] = max(int(math.ceil(math.sqrt(d0 * d0 + d1 * d1) / step_max)), 1)
            t_i[v] = 0
            TH[v], SP[v] = tv, vv
        if ci < cps.shape[0] and k == cps[ci]:
            for cell in range(hist.shape[0]):  # element by element: a slice copy allocates
                hists[ci, cell] = hist[cell]
            ci += 1
    return 0


@_bare
def _virtual_chain(
    P, dom, ps, v, xv0, xv1, tv, vv, ct, st, bx, by, bc, step_max, noise, e_conf, l_max,
    lay, mean, cov, work, bounds, bins, hist, counts,
):  # fmt: skip
    """One virtual chain of Alg. 4.3 from (xv0, xv1, θ = tv, v = vv), on Ĉ, without process
    noise, for at most l_max steps while E stays below e_conf at the next-next position;
    (ct, st) are cos/sin of tv, whose E admitted the chain, and every step proposes to
    the real chain's memory (bx, by, bc). Counts its states into `hist` and `counts[1]`;
    returns (status, x, y, θ, v) of its end. Compiled on its own, not inlined into
    `_vmcmc_loop`, so that each holds one copy of the sampler's step (a cold compile of
    the loop 139 → 110 s); the state and vehicle v's planner generator are held in values
    through the chain (`K.step`), the generator stored once at its end."""
    g = load(ps, v)
    code = K.OK
    for i in range(l_max):
        if i > 0:  # the chain's first E is the one that admitted it
            e = confidence(lay, cov, work, noise, xv0 + step_max * ct, xv1 + step_max * st)
            if e >= e_conf:
                break
        chat = predict(lay, mean, work, xv0, xv1)
        code, nx, ny, th, nct, nst, sp, _, _, _, g = K.step(
            P, dom, xv0, xv1, tv, ct, st, vv, bx, by, bc, False, min(max(chat, 0.0), 1.0),
            g, xv0, xv1, chat, K.NO_OBSTACLES,
        )  # fmt: skip
        if code != K.OK:
            break
        xv0, xv1, tv, ct, st, vv = nx, ny, th, nct, nst, sp
        counts[1] += 1
        _count(hist, xv0, xv1, bounds, bins)
    store(ps, v, g)
    return code, xv0, xv1, tv, vv


def _scratch(vehicles: int, cells: int) -> tuple:
    """`_vmcmc_loop`'s arrays: the histogram, the transits' start, step, length and
    progress, where a step's measurements were taken, the free vehicles' values and who is
    free, and a step's measurements (x, y, value) in order."""
    V = vehicles
    return (
        np.zeros(cells, np.int64),
        np.zeros((V, 2)),
        np.zeros((V, 2)),
        np.zeros(V, np.int64),
        np.zeros(V, np.int64),
        np.zeros((V, 2)),
        np.zeros(V),
        np.zeros(V, np.bool_),
        np.zeros(V),
        np.zeros(V),
        np.zeros(V),
    )


@nb.njit(cache=True, nogil=True, inline="always")
def _measure(fkind, src, w, rates, sigma, es, v, x, y):
    c = K.field_value(fkind, src, w, rates, x, y) + sigma * normal(es, v)
    return min(max(c, 0.0), 1.0)


@nb.njit(cache=True, nogil=True, inline="always")
def _count(hist, x, y, bounds, grid):
    sx, sy = grid[0] / (bounds[1] - bounds[0]), grid[1] / (bounds[3] - bounds[2])
    hist[K.cell_of(bounds, grid, sx, sy, x, y)] += 1


def simulate_vmcmc_fast(
    sampler: Sampler,
    layout,
    vp: VirtualParams,
    field_of_run,
    run: int,
    mission: Mission,
) -> VirtualResult:
    """`simulate_vmcmc` with the tiled regression, compiled: the same chains as the
    reference run with `TiledRegression` (tests), at a fraction of its time."""
    from controllers.mcmc.local_regression import (
        block_workspace,
        new_posterior,
        packed,
        workspace,
    )

    dom = sampler.domain
    vehicles, steps, seed, sigma_sens, _ = mission.settings
    field, (fkind, src, w, rates), (X, TH, SP, BX, BY, BC), (es, ps) = start_run(
        sampler, field_of_run, seed, run, vehicles
    )
    mean, cov = new_posterior(layout, vp.sigma_z)
    cps = np.asarray([steps] if mission.checkpoints is None else mission.checkpoints, np.int64)
    hists = np.zeros((len(cps), mission.grid[0] * mission.grid[1]), dtype=np.int64)
    counts = np.zeros(3, dtype=np.int64)
    code = _vmcmc_loop(
        sampler.P,
        sampler.encoded,
        (fkind, src[0], w, rates),
        sigma_sens,
        (X, TH, SP, BX, BY, BC),
        es,
        ps,
        steps,
        vp.sigma_eta**2,
        vp.e_conf,
        vp.l_max,
        packed(layout),
        mean,
        cov,
        workspace(layout),
        block_workspace(layout, vehicles),
        np.asarray(dom.bounds, float),
        mission.grid,
        cps,
        hists,
        counts,
        _scratch(vehicles, mission.grid[0] * mission.grid[1]),
    )
    if code != 0:
        raise RuntimeError(f"run {run}: no valid heading found")
    return VirtualResult(
        hists[-1].copy(),
        cps,
        hists,
        np.asarray(field.maxima(), float),
        int(counts[0]),
        int(counts[1]),
        int(counts[2]),
    )
