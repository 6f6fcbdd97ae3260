"""Likelihood-free calibration of a simulator's unidentified parameters: approximate
Bayesian computation by population Monte Carlo (ABC-PMC; Beaumont, Cornuet, Marin and
Robert, "Adaptive approximate Bayesian computation", Biometrika 96, 2009), the tolerance
of each generation the median of the last one's distances (a quantile schedule; Del
Moral, Doucet and Jasra, Statistics and Computing 22, 2012, adapt it from the effective
sample size instead).

A prior is a YAML file of parameters, each with its distribution, its physical range and
its source; observations are named figures, each with the scale of its own uncertainty
(a log ratio: "the simulation is 2x cleaner than the hardware" is log 2 whatever the
figure's size). A posterior is a JSON file of weighted particles: what a `lab` profile
draws from, one particle a seed.

Where the simulator crashes or diverges for a particle, its distance is infinite: the
particle is rejected, and counted (`diverged`), so a posterior that leaves out an
unstable region says how much of the prior it was.

What is known about the parameters without a figure to fit (a loop the hardware flew
stably, say) is a constraint: `admissible(thetas)` truncates the prior to where it holds.
Proposals outside it are redrawn before any simulation, and counted (`inadmissible`); the
truncated prior's normalising constant is one factor on every weight, so the weights are
those of the prior (Beaumont et al. 2009, with the prior's support the admissible set).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy import stats


class CalibrationError(ValueError):
    """A prior, observation or posterior file that cannot be used: names the field."""


DISTRIBUTIONS = ("lognormal", "uniform", "halfnormal", "normal")


@dataclass(frozen=True)
class Parameter:
    """One parameter's prior: `dist` with its numbers, `range` the physically possible."""

    name: str
    dist: str
    args: tuple[float, float]  # lognormal: median, sigma (of the log); uniform: low, high;
    # halfnormal: scale, 0; normal: mean, sd
    range: tuple[float, float]
    source: str

    @property
    def positive(self) -> bool:
        return self.dist == "lognormal"

    def _scipy(self):
        a, b = self.args
        if self.dist == "lognormal":
            return stats.lognorm(s=b, scale=a)
        if self.dist == "uniform":
            return stats.uniform(loc=a, scale=b - a)
        if self.dist == "halfnormal":
            return stats.halfnorm(scale=a)
        return stats.norm(loc=a, scale=b)

    def logpdf(self, v: np.ndarray) -> np.ndarray:
        lo, hi = self.range
        inside = (v >= lo) & (v <= hi)
        with np.errstate(divide="ignore"):
            return np.where(inside, self._scipy().logpdf(v), -np.inf)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n draws, truncated to the range (redrawn)."""
        out = np.empty(0)
        lo, hi = self.range
        while len(out) < n:
            v = self._scipy().rvs(size=2 * n, random_state=rng)
            out = np.concatenate([out, v[(v >= lo) & (v <= hi)]])
        return out[:n]

    def to_work(self, v: np.ndarray) -> np.ndarray:
        """The space the perturbation kernel works in (log for a positive parameter)."""
        return np.log(v) if self.positive else np.asarray(v, dtype=float)

    def from_work(self, w: np.ndarray) -> np.ndarray:
        return np.exp(w) if self.positive else w


def _pair(x, where: str) -> tuple[float, float]:
    if not (isinstance(x, list | tuple) and len(x) == 2):
        raise CalibrationError(f"{where}: two numbers, got {x!r}")
    try:
        a, b = float(x[0]), float(x[1])
    except (TypeError, ValueError):
        raise CalibrationError(f"{where}: two numbers, got {x!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise CalibrationError(f"{where}: finite numbers, got {x!r}")
    return a, b


def parse_prior(data: dict, where: str, known: Iterable[str] | None = None) -> list[Parameter]:
    """A prior file's parameters (ordered as written), or a CalibrationError naming the
    field: an unknown distribution or parameter, a range that is empty, a median outside
    its range, a non-positive spread."""
    if not isinstance(data, dict) or not isinstance(data.get("parameters"), dict):
        raise CalibrationError(f"{where}: a mapping with `parameters:` of name: prior")
    known = None if known is None else set(known)
    out = []
    for name, p in data["parameters"].items():
        at = f"{where}: parameters.{name}"
        if known is not None and name not in known:
            raise CalibrationError(f"{at}: not a parameter the simulator has ({sorted(known)})")
        if not isinstance(p, dict):
            raise CalibrationError(f"{at}: a mapping with dist, args, range, source")
        dist = p.get("dist")
        if dist not in DISTRIBUTIONS:
            raise CalibrationError(f"{at}.dist: {dist!r} is not one of {DISTRIBUTIONS}")
        args = _pair(p.get("args"), f"{at}.args")
        lo, hi = _pair(p.get("range"), f"{at}.range")
        if not lo < hi:
            raise CalibrationError(f"{at}.range: [{lo}, {hi}] is empty")
        if dist == "lognormal" and (args[0] <= 0 or args[1] <= 0 or lo < 0):
            raise CalibrationError(f"{at}: a lognormal needs a positive median and sigma, "
                                   "and a range of positive values")  # fmt: skip
        if dist == "uniform" and not (lo <= args[0] < args[1] <= hi):
            raise CalibrationError(f"{at}.args: [{args[0]}, {args[1]}] must lie in its range")
        if dist in ("halfnormal", "normal") and (args[1 if dist == "normal" else 0] <= 0):
            raise CalibrationError(f"{at}.args: the spread must be positive")
        if dist == "lognormal" and not lo <= args[0] <= hi:
            raise CalibrationError(f"{at}.args: the median {args[0]} lies outside its range")
        source = p.get("source")
        if not isinstance(source, str) or not source.strip():
            raise CalibrationError(f"{at}.source: say where the prior comes from")
        out.append(Parameter(name, dist, args, (lo, hi), source))
    if not out:
        raise CalibrationError(f"{where}: no parameters")
    return out


def read_prior(path: Path, known: Iterable[str] | None = None) -> list[Parameter]:
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise CalibrationError(f"{path}: {e}") from None
    return parse_prior(data, str(path), known)


@dataclass(frozen=True)
class Observation:
    """A figure of the hardware's and the scale of its own uncertainty (of the log)."""

    name: str
    value: float
    scale: float
    source: str


def distance(simulated: dict[str, float], observed: list[Observation]) -> float:
    """The root mean square of each figure's log ratio to its observation, in units of
    its scale; infinite where a figure is missing, not finite or not positive (a crash)."""
    terms = []
    for o in observed:
        v = simulated.get(o.name)
        if v is None or not math.isfinite(v) or v <= 0:
            return math.inf
        terms.append((math.log(v / o.value) / o.scale) ** 2)
    return math.sqrt(sum(terms) / len(terms))


@dataclass
class Generation:
    epsilon: float
    particles: np.ndarray  # (n, d)
    weights: np.ndarray  # (n,), summing to 1
    distances: np.ndarray  # (n,)
    figures: list[dict]
    simulations: int
    diverged: int
    inadmissible: int = 0  # proposals redrawn: outside the prior's support or the admissible set


DRAWS = 1000  # rounds of `batch` proposals before an admissible set is called empty


@dataclass
class Calibration:
    """An ABC-PMC run over `prior` against `observed`; `simulate(values, seed)` gives the
    figures of one simulation (a top-level function: an engine, rcsim/engines.py, runs it
    in worker processes over (values, seed) tasks)."""

    prior: list[Parameter]
    observed: list[Observation]
    simulate: Callable[[dict, int], dict]
    seed: int = 0
    engine: object | None = None  # with map(tasks) -> (task, figures): rcsim/engines.py
    generations: list[Generation] = field(default_factory=list)
    admissible: Callable[[np.ndarray], np.ndarray] | None = None  # (n, d) -> (n,) bool
    constraint: dict | None = None  # the admissible set's statement, for the posterior file

    def resume(self, posterior: dict) -> None:
        """Go on from a posterior file's last population (its generations counted, so the
        next one's streams and seeds are new)."""
        names = [p.name for p in self.prior]
        if posterior.get("parameters") != names:
            raise CalibrationError(f"resume: the posterior's parameters are not {names}")
        done = posterior["generations"]
        for meta in done[:-1]:  # earlier generations: their record only (the counts)
            n = int(meta["accepted"])
            self.generations.append(Generation(meta["epsilon"], np.zeros((n, len(names))),
                                               np.zeros(n), np.zeros(n), [],
                                               meta["simulations"], meta["diverged"],
                                               meta.get("inadmissible", 0)))  # fmt: skip
        last = done[-1]
        self.generations.append(Generation(
            last["epsilon"], np.array(posterior["particles"], dtype=float),
            np.array(posterior["weights"], dtype=float),
            np.array(posterior["distances"], dtype=float), list(posterior["figures"]),
            last["simulations"], last["diverged"], last.get("inadmissible", 0),
        ))  # fmt: skip

    def _run(self, thetas: np.ndarray, first_seed: int) -> list[dict]:
        tasks = [({p.name: float(v) for p, v in zip(self.prior, th, strict=True)},
                  first_seed + i) for i, th in enumerate(thetas)]  # fmt: skip
        if self.engine is None:
            return [self.simulate(*t) for t in tasks]
        got = {task[1]: figures for task, figures in self.engine.map(tasks)}
        return [got[seed] for _, seed in tasks]

    def logprior(self, thetas: np.ndarray) -> np.ndarray:
        return sum(p.logpdf(thetas[:, j]) for j, p in enumerate(self.prior))

    def _admit(self, thetas: np.ndarray) -> np.ndarray:
        """Which proposals lie in the prior's support and the admissible set."""
        ok = np.isfinite(self.logprior(thetas))
        if self.admissible is not None and ok.any():
            ok[ok] = np.asarray(self.admissible(thetas[ok]), dtype=bool)
        return ok

    def _draw(self, propose: Callable[[], np.ndarray], batch: int) -> tuple[np.ndarray, int]:
        """`batch` admissible proposals, redrawing the rest; and how many were redrawn."""
        thetas, redrawn = np.empty((0, len(self.prior))), 0
        for _ in range(DRAWS):
            th = propose()
            ok = self._admit(th)
            thetas, redrawn = np.vstack([thetas, th[ok]]), redrawn + int(np.sum(~ok))
            if len(thetas) >= batch:
                return thetas[:batch], redrawn
        raise CalibrationError(
            f"generation {len(self.generations)}: {len(thetas)} of {DRAWS * batch} proposals "
            "admissible: the constraint leaves (almost) none of the prior"
        )

    def step(self, batch: int) -> Generation:
        """One generation: `batch` simulations, from the prior first, then from the last
        population perturbed (a Gaussian kernel of twice its weighted covariance, in the
        working space), accepted under the median of the last distances."""
        rng = np.random.default_rng([self.seed, len(self.generations)])
        d = len(self.prior)
        first = len(self.generations) * batch
        if not self.generations:
            thetas, redrawn = self._draw(
                lambda: np.column_stack([p.sample(rng, batch) for p in self.prior]), batch
            )
            eps = math.inf
        else:
            last = self.generations[-1]
            eps = float(np.median(last.distances))
            work = np.column_stack([p.to_work(last.particles[:, j])
                                    for j, p in enumerate(self.prior)])  # fmt: skip
            cov = 2.0 * np.atleast_2d(np.cov(work.T, aweights=last.weights)) + 1e-12 * np.eye(d)

            def perturbed() -> np.ndarray:
                pick = rng.choice(len(work), size=batch, p=last.weights)
                w = work[pick] + rng.multivariate_normal(np.zeros(d), cov, size=batch)
                return np.column_stack([p.from_work(w[:, j]) for j, p in enumerate(self.prior)])

            thetas, redrawn = self._draw(perturbed, batch)
        figures = self._run(thetas, 1000 * self.seed + first)
        dist = np.array([distance(f, self.observed) for f in figures])
        diverged = int(np.sum(~np.isfinite(dist)))
        keep = dist <= eps if math.isfinite(eps) else np.isfinite(dist)
        if not keep.any():
            raise CalibrationError(
                f"generation {len(self.generations)}: no simulation within ε = {eps:.3g} "
                f"({diverged} of {batch} diverged): more simulations a generation, or a wider prior"
            )
        kept = thetas[keep]
        if not self.generations:
            weights = np.ones(len(kept))
        else:
            last = self.generations[-1]
            prev = np.column_stack([p.to_work(last.particles[:, j])
                                    for j, p in enumerate(self.prior)])  # fmt: skip
            now = np.column_stack([p.to_work(kept[:, j]) for j, p in enumerate(self.prior)])
            kernel = stats.multivariate_normal(np.zeros(d), cov)
            mix = np.array([np.sum(last.weights * kernel.pdf(x - prev)) for x in now])
            # the prior's density in the working space: its Jacobian for the log ones
            jac = sum(now[:, j] for j, p in enumerate(self.prior) if p.positive)
            weights = np.exp(self.logprior(kept) + jac) / mix
        weights = weights / weights.sum()
        figures = [f for f, k in zip(figures, keep, strict=True) if k]
        gen = Generation(eps, kept, weights, dist[keep], figures, batch, diverged, redrawn)
        self.generations.append(gen)
        return gen

    def posterior(self) -> dict:
        """The last population as a posterior file's content."""
        g = self.generations[-1]
        return {
            "about": "ABC-PMC posterior (rcsim/calibration.py): weighted particles",
            "parameters": [p.name for p in self.prior],
            "prior": {
                p.name: {
                    "dist": p.dist,
                    "args": list(p.args),
                    "range": list(p.range),
                    "source": p.source,
                }
                for p in self.prior
            },
            "constraint": self.constraint,
            "observed": {
                o.name: {"value": o.value, "scale": o.scale, "source": o.source}
                for o in self.observed
            },
            "generations": [
                {
                    "epsilon": x.epsilon,
                    "accepted": len(x.weights),
                    "simulations": x.simulations,
                    "diverged": x.diverged,
                    "inadmissible": x.inadmissible,
                }
                for x in self.generations
            ],
            "particles": g.particles.tolist(),
            "weights": g.weights.tolist(),
            "distances": g.distances.tolist(),
            "figures": g.figures,
        }


def interval(values: np.ndarray, weights: np.ndarray, q=(0.05, 0.95)) -> tuple[float, ...]:
    """Weighted quantiles of a posterior's marginal."""
    order = np.argsort(values)
    c = np.cumsum(weights[order])
    return tuple(float(values[order][np.searchsorted(c, x * c[-1])]) for x in q)


@dataclass(frozen=True)
class Posterior:
    """A posterior file, checked: its particles within the prior's ranges."""

    names: tuple[str, ...]
    particles: np.ndarray
    weights: np.ndarray

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        i = int(rng.choice(len(self.weights), p=self.weights))
        return {n: float(v) for n, v in zip(self.names, self.particles[i], strict=True)}


def read_posterior(path: Path, known: Iterable[str] | None = None) -> Posterior:
    """A posterior file, or a CalibrationError naming the field or parameter: malformed,
    a parameter the simulator lacks, a particle outside its prior's physical range, weights
    that are not a distribution."""
    where = str(path)
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise CalibrationError(f"{where}: {e}") from None
    if not isinstance(data, dict):
        raise CalibrationError(f"{where}: a JSON object")
    names, prior = data.get("parameters"), data.get("prior")
    if not (isinstance(names, list) and names and all(isinstance(n, str) for n in names)):
        raise CalibrationError(f"{where}: parameters: a list of names")
    if not isinstance(prior, dict):
        raise CalibrationError(f"{where}: prior: each parameter's prior (its range)")
    params = parse_prior({"parameters": prior}, f"{where}: prior", known)
    if [p.name for p in params] != names:
        raise CalibrationError(f"{where}: prior: the parameters {names} in their order")
    try:
        particles = np.array(data.get("particles"), dtype=float)
        weights = np.array(data.get("weights"), dtype=float)
    except (TypeError, ValueError):
        raise CalibrationError(f"{where}: particles, weights: numbers") from None
    if particles.ndim != 2 or particles.shape[1] != len(names) or not len(particles):
        raise CalibrationError(f"{where}: particles: rows of {len(names)} values")
    if weights.shape != (len(particles),) or np.any(weights < 0) or not weights.sum() > 0:
        raise CalibrationError(f"{where}: weights: one non-negative weight a particle")
    for j, p in enumerate(params):
        col = particles[:, j]
        bad = ~np.isfinite(col) | (col < p.range[0]) | (col > p.range[1])
        if bad.any():
            raise CalibrationError(
                f"{where}: particles[{int(np.flatnonzero(bad)[0])}].{p.name} = "
                f"{float(col[bad][0]):g} is outside its physical range {list(p.range)}"
            )
    return Posterior(tuple(names), particles, weights / weights.sum())
