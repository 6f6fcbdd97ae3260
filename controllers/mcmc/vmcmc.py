"""Virtual MCMC, Algorithm 4.3, with one regression shared by the group (§4.3.4, Alg. 4.4).

Every real step, each vehicle measures, the shared regression (regression.py) takes the
group's measurements, and each vehicle takes its sampler step (Alg. 3.1 and the options
of samplers.py). Where the confidence E at the next-next position is below e_conf, a
virtual chain runs on Ĉ from the new state for at most l_max steps while E stays below
e_conf at its next step; the vehicle then travels straight to the virtual chain's end at
top speed, measuring on the way (transit states: they refine Ĉ, they are not samples),
and its real chain resumes there. The combined chain (real and virtual states, transits
skipped) is what the histogram counts. Mission time counts real and transit steps.

This is the exact reference: the dense recursive regression over all M bases (a rank-N
update of the 2053² covariance per step). It is correct and slow, ~0.1 s a step; a
localised regression is the planned fast path (docs/mcmc.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.mcmc import kernel as K
from controllers.mcmc.engine import _encode_fields
from controllers.mcmc.metrics import bin_index
from controllers.mcmc.regression import RBFBasis
from controllers.mcmc.samplers import Sampler
from controllers.mcmc.streams import ENV, PLANNER, in_disc, normal, run_generator, states


@dataclass(frozen=True)
class VirtualParams:
    """Alg. 4.3's parameters, §4.3.4 values in the studies."""

    sigma_z: float = 0.5  # prior std of the weights (4.32)
    sigma_eta: float = 0.05  # measurement std of the model (4.33)
    e_conf: float = 0.004  # confidence level: E below it is trusted
    l_max: int = 50  # most virtual steps per virtual chain


@dataclass
class VirtualResult:
    histogram: np.ndarray  # combined chain, bins²
    checkpoints: np.ndarray  # real-time steps at which histograms were taken
    histograms: np.ndarray  # (n_checkpoints, bins²)
    maximiser: np.ndarray
    real_steps: int  # nominal steps of the real chains (vehicle-steps)
    virtual_steps: int
    transit_steps: int

    @property
    def sample_gain(self) -> float:
        """(virtual − transit steps) / nominal steps (SPEC §1)."""
        return (self.virtual_steps - self.transit_steps) / max(self.real_steps, 1)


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


def simulate_vmcmc(
    sampler: Sampler,
    basis: RBFBasis,
    vp: VirtualParams,
    field_of_run,
    run: int,
    vehicles: int,
    steps: int,
    seed: int,
    sigma_sens: float,
    bins: int = 100,
    checkpoints: np.ndarray | None = None,
) -> VirtualResult:
    """One run of Alg. 4.3 for `steps` real-time steps."""
    dom, p = sampler.domain, sampler.params
    rg = run_generator(seed, run)
    field = field_of_run(rg)
    fkind, src, w, rates = _encode_fields([field])
    s0 = sampler.initial_state(rg, vehicles, field)
    x, th, sp = s0.x.copy(), s0.theta.copy(), s0.speed.copy()
    bx, by, bc = s0.best_x[:, 0].copy(), s0.best_x[:, 1].copy(), s0.best_y.copy()
    env = states(seed, [(run, v) for v in range(vehicles)], ENV)
    plan = states(seed, [(run, v) for v in range(vehicles)], PLANNER)
    reg = SharedRegression(basis, vp)
    cps = np.asarray([steps] if checkpoints is None else checkpoints, dtype=np.int64)
    hist = np.zeros(bins * bins, dtype=np.int64)
    hists = []
    out = np.empty(9)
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
        ct, st = K.cos_sin(float(theta))
        code = K.vehicle_step(
            sampler.P,
            sampler.kind,
            sampler.dpar,
            sampler.verts,
            float(pos[0]),
            float(pos[1]),
            float(theta),
            ct,
            st,
            float(speed),
            bx[v],
            by[v],
            bc[v],
            float(y),
            plan,
            v,
            float(gpos[0]),
            float(gpos[1]),
            float(gy),
            out,
        )
        if code != K.OK:
            raise RuntimeError(f"vehicle {v}: no valid heading from {pos}")
        return out.copy()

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
            th[v], sp[v], bx[v], by[v], bc[v] = o[0], o[1], o[2], o[3], o[4]
            wx, wy = in_disc(env, v, p.r_d)
            x[v] = (o[5] + wx, o[6] + wy)
            counts["real"] += 1
            count(x[v])
            ahead = x[v] + step_max * np.array([np.cos(th[v]), np.sin(th[v])])
            if reg.confidence(ahead) >= vp.e_conf:
                continue
            # Virtual chain from the new state, on Ĉ, without process noise.
            xv, tv, vv = x[v].copy(), th[v], sp[v]
            for _ in range(vp.l_max):
                ahead = xv + step_max * np.array([np.cos(tv), np.sin(tv)])
                if reg.confidence(ahead) >= vp.e_conf:
                    break
                o = kernel_step(
                    v, xv, tv, vv, min(max(reg.predict(xv), 0.0), 1.0), reg.predict(xv), xv
                )
                tv, vv = o[0], o[1]
                xv = np.array([o[5], o[6]])
                counts["virtual"] += 1
                count(xv)
            if np.array_equal(xv, x[v]):
                continue
            d = xv - x[v]
            n = max(int(np.ceil(np.hypot(*d) / step_max)), 1)
            transit[v] = [x[v] + d * (i / n) for i in range(1, n + 1)]
            th[v], sp[v] = tv, vv
        if k in cps:
            hists.append(hist.copy())
    target = np.asarray(field.maximiser(), dtype=float)
    return VirtualResult(
        hist, cps, np.array(hists), target, counts["real"], counts["virtual"], counts["transit"]
    )
