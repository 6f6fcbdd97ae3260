"""The robot bed searching a virtual field: Algorithm 3.1 on the robots (thesis
§4.5.2–4.5.3, Figs. 4.13–4.15), or any group planner.

The robot bed's pipeline (camera → blobs → association + EKF → planner → Dubins → steppers)
with a field: every T_s the PC evaluates it at each robot's measured pose — the step
start's measurement — and the high level issues the next reference poses: the MCMC group
planner (controllers/epuck/mcmc_planner.py), a user's GroupPlanner (rcsim/user_code.py),
or the random walk. The run keeps the histogram of the measured positions x_1, x_2, … on
the 24 × 17 grid of Fig. 4.14 and κ over time (§3.4.2); ground truth gives only the
separation and contact figures.
"""

from __future__ import annotations

import numpy as np

from controllers.epuck.mcmc_planner import MCMCPlanner
from controllers.epuck.mcmc_planner import bed_sampler as sampler_for
from controllers.mcmc import kernel as K
from controllers.mcmc.domains import Rectangle
from controllers.mcmc.engine import encode_fields
from controllers.mcmc.fields import TIE, ExponentialSources, GaussianSources
from controllers.mcmc.metrics import bin_index, kappa_tied
from controllers.mcmc.streams import ENV, normal, states
from rcsim.beds.robot.bed import RobotBed
from rcsim.beds.robot.recording import FieldRecording
from rcsim.config.robot import McmcSection, RobotScenario, field_positions

__all__ = ["FieldBed", "bed_field", "bed_sampler"]


def bed_field(f, bounds, rng: np.random.Generator) -> GaussianSources | ExponentialSources:
    """The scenario's field in the bed's frame and metres: (4.45)'s cm rates per metre."""
    w = np.asarray(f.weights, dtype=float)
    if f.sources == "random":
        pos = Rectangle(*bounds).sample(rng, len(w))
    else:
        pos = np.asarray(field_positions(f, bounds), dtype=float)
    if f.kind == "exponential":
        return ExponentialSources(pos, w, np.asarray(f.rates, dtype=float) / f.unit)
    return GaussianSources(pos, w, f.m / f.unit**2)


def bed_sampler(m: McmcSection, period: float, bounds):
    """The sampler of the scenario's chains (and of its point-vehicle twin)."""
    from rcsim.config.user_class import make_config

    params = m.model_dump(mode="json", exclude={"tracking_bound"})  # the design's, not the chain's
    return sampler_for(make_config(MCMCPlanner, params, "mcmc"), period, bounds)


class FieldBed(FieldRecording, RobotBed):
    """The robot bed with a field to search: every robot running Algorithm 3.1 (or 4.1,
    4.2, 4.4), a user's group planner, or the random walk."""

    view_name = "platform and field"

    def __init__(self, scenario: RobotScenario, recorder=None):
        super().__init__(scenario, recorder)
        fs, bounds = scenario.field, self.plat.search_bounds
        self.fs = fs  # None: a user's planner on a bed without a field (no measurements)
        self.field = bed_field(fs, bounds, self.rng) if fs else None
        self._fld = encode_fields([self.field]) if fs else None
        self.env = states(scenario.seed, [(0, i) for i in range(self.n)], ENV)
        self.separation = None
        if scenario.planner == "mcmc":
            self.separation = scenario.mcmc_separation()
        self.bounds = bounds
        self.grid = fs.bins if fs else (1, 1)
        self.counts = np.zeros(self.grid[0] * self.grid[1], dtype=np.int64)
        self.coarse = fs.kappa_bins if fs else (1, 1)
        self.counts_coarse = np.zeros(self.coarse[0] * self.coarse[1], dtype=np.int64)
        # the tied maxima (fields.TIE), largest first: κ is scored against the first reached
        self.maxima = np.asarray(self.field.maxima(), dtype=float) if fs else None
        self.maximiser = self.maxima[0] if fs else None
        self.kappa_trace: list[tuple[float, float, float]] = []  # t, κ (kappa_bins), κ (bins)
        self.measured: list[tuple[float, np.ndarray, np.ndarray]] = []  # last step's (t, x, y)

    def measure(self, poses: np.ndarray) -> np.ndarray:
        """ȳ = clip(C(x) + η, 0, 1) at each measured pose (3.22), (3.23); None: no field."""
        if self.field is None:
            return None
        fkind, src, w, rates = self._fld
        sigma = self.fs.sensor_sigma
        y = np.empty(self.n)
        for i, (px, py) in enumerate(poses[:, :2]):
            c = K.field_value(fkind, src[0], w, rates, float(px), float(py))
            y[i] = min(max(c + sigma * normal(self.env, i), 0.0), 1.0) if sigma else min(c, 1.0)
        return y

    def _plan(self, t: float, measured: np.ndarray) -> np.ndarray:
        y = self.measure(measured)
        first = not self.measured
        self.measured = [(t, measured.copy(), y)]
        if not first and self.field is not None:  # x_1, x_2, …, as the engine counts
            np.add.at(self.counts, bin_index(measured[:, :2], self.bounds, self.grid), 1)
            np.add.at(self.counts_coarse, bin_index(measured[:, :2], self.bounds, self.coarse), 1)
            self.kappa_trace.append(
                (
                    t,
                    self._kappa(self.counts_coarse, self.coarse),
                    self._kappa(self.counts, self.grid),
                )
            )
        refs = np.asarray(self.group.plan(measured, y), dtype=float)
        self._check_references(refs)
        if self.recorder is not None:
            self._record_mcmc(t, y)
        return refs

    def _kappa(self, counts: np.ndarray, grid: tuple[int, int]) -> float:
        """κ (§3.4.2) of a histogram on the rectangle (every bin in X), against the first
        of the tied maxima its bins reach."""
        targets = bin_index(self.maxima, self.bounds, grid)
        in_x = np.ones(len(counts), dtype=bool)
        return float(kappa_tied(counts, targets, 1.0, float(len(counts)), in_x))

    # -- results -----------------------------------------------------------------------
    def planner_results(self) -> dict:
        over_time = {}
        for minutes in self.fs.checkpoints_min if self.fs else ():
            k = self._kappa_index(minutes)
            if k is not None:
                over_time[f"{minutes:04.1f}"] = round(self.kappa_trace[k][1], 5)
        per_minute, per_minute_fine = [], []
        for minutes in range(1, int(self.sim_time // 60.0) + 1):
            k = self._kappa_index(minutes)
            if k is None:
                break
            per_minute.append(round(self.kappa_trace[k][1], 5))
            per_minute_fine.append(round(self.kappa_trace[k][2], 5))
        out = super().planner_results()
        if self.field is not None:
            out["field"] = self._field_results(over_time, per_minute, per_minute_fine)
        return out

    def design_separation(self) -> dict | None:
        if self.separation is None:
            return super().design_separation()
        s = self.separation
        return {
            "rule": "Algorithm 3.1's clearance between the period's checked segments, less "
            "twice a Dubins path's deviation from its segment and twice the tracking bound "
            "(§4.5.3; mcmc.tracking_bound)",
            "clearance_cm": round(100 * s.clearance, 2),
            "path_deviation_cm": round(100 * s.deviation, 2),
            "tracking_bound_cm": round(100 * s.tracking, 2),
            "guaranteed_cm": round(100 * s.guaranteed, 2),
            "min_period_s": round(s.min_period, 3),
            "period_s": self.scenario.navigation.T_nav,
        }

    def _field_results(self, over_time: dict, per_minute: list, per_minute_fine: list) -> dict:
        fs = self.fs
        some = bool(self.counts.sum())
        return {
            "samples": int(self.counts.sum()),
            "kappa_bins": list(fs.kappa_bins),
            "kappa": round(self._kappa(self.counts_coarse, self.coarse), 5) if some else None,
            "kappa_at_min": over_time,
            "kappa_per_minute": per_minute,  # κ after 1, 2, … min (Fig. 4.15 right)
            "kappa_fine": round(self._kappa(self.counts, self.grid), 5) if some else None,
            "kappa_fine_per_minute": per_minute_fine,
            "histogram": {"bins": list(fs.bins), "counts": self.counts.tolist()},
            "maximiser_m": [round(float(v), 4) for v in self.maximiser],
            "maxima_m": [[round(float(v), 4) for v in p] for p in self.maxima],
            "kappa_against": "the maximiser"
            if len(self.maxima) == 1
            else f"the first reached of {len(self.maxima)} maxima within {TIE:.0%} of the largest",
        }

    def _kappa_index(self, minutes: float) -> int | None:
        """Index into the κ trace of the last step at or before `minutes`."""
        k = int(np.floor(minutes * 60.0 / self.scenario.navigation.T_nav + 1e-9))
        return k - 1 if 1 <= k <= len(self.kappa_trace) else None

    def headline_figures(self, s: dict) -> str:
        f, sep, tr = s.get("field"), s["separation"], s["tracking"]
        parts = [f"κ {f['kappa']} after {f['samples']} samples"] if f else []
        parts += [f"robot contacts {s['robot_contacts']}, " + self.separation_headline(sep)]
        if "mcmc" in s:
            parts.append(f"forced {s['mcmc']['forced_turns_near_robots']}, "
                         f"cornered {s['mcmc']['cornered']}")  # fmt: skip
        for u in s["timing"].get("controllers", []):
            parts.append(f"{u['class']}: {u['mean_ms']} ms a call, "
                         f"{u['deadline_misses']} deadline misses")  # fmt: skip
        parts.append(f"reference error {tr['position_error_cm']['mean']} cm / "
                     f"{tr['heading_error_deg']['mean']} deg")  # fmt: skip
        return "; ".join(parts)
