"""The horizon study of thesis Fig. 6.7: one heli scenario flown once per horizon N."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from controllers.heli.model import U_HIGH, U_LOW, tilt_limited
from rcsim.bed import Bed
from rcsim.beds.heli.bed import HeliBed
from rcsim.config.heli import HeliScenario
from rcsim.record import Recorder, stats


class HeliHorizonSweep(Bed):
    """The scenario flown once per horizon N of `sweep.horizons`: RMS per axis and solver
    time per N in one summary, each flight recorded under `N<n>/`."""

    def __init__(self, scenario: HeliScenario, recorder: Recorder | None = None):
        if scenario.sweep is None:
            raise ValueError("a horizon sweep needs the scenario's `sweep` section")
        super().__init__(scenario, recorder)
        self.runs: dict[int, HeliBed] = {}

    @property
    def sim_time(self) -> float:
        return sum(bed.sim_time for bed in self.runs.values())

    def advance(self, duration: float, progress: bool | None) -> None:
        s = self.scenario
        try:
            for n in s.sweep.horizons:
                ctrl = s.controller.model_copy(update={"horizon": n})
                bed = HeliBed(s.model_copy(update={"controller": ctrl}), self.recorder, f"N{n}/")
                self.runs[n] = bed
                bed.log_static()
                try:
                    bed.advance(duration, progress)
                finally:
                    bed.close()  # its buffered series sent
        finally:  # the layout of the flights flown, also when the sweep is cut short
            if self.recorder is not None and self.runs:
                tabs = [bed.layout(f"N = {n}") for n, bed in self.runs.items()]
                self.recorder.send_blueprint(rrb.Blueprint(rrb.Tabs(*tabs), collapse_panels=True))

    def failsafes(self) -> list[str]:
        """Every flight's failsafes, by its N."""
        return [f"N = {n}: {f}" for n, bed in self.runs.items() for f in bed.failsafes()]

    def compute_results(self) -> dict | None:
        """Each flight's lab-PC threads (rcsim/devices/lab_pc.py), by its N."""
        per_n = {str(n): bed.compute_results() for n, bed in self.runs.items()}
        return per_n or None

    def results(self) -> dict:
        per_n = {}
        for n, bed in self.runs.items():
            r = bed.craft_results()
            per_n[str(n)] = {
                "controller": bed.controller_label(),
                "rms_cm": r["rms_cm"],
                "solver_fallbacks": r["solver_fallbacks"],
                "constraint_violations": r["constraint_violations"],
                **self._binding(bed),
            }
        return {"reference": self.scenario.reference.kind, "horizons": per_n}

    def _binding(self, bed: HeliBed) -> dict:
        """How often each command sat on its bound (the MPC's: the sticks' range, the
        cyclic's narrowed by controller.max_tilt), and the lowest thrust stick: N changes
        the flight only where a constraint binds (with the DARE terminal cost the
        unconstrained MPC is the LQR at every N)."""
        u = np.array(bed.craft[0].commands)
        if not len(u):
            return {}
        lo, hi = U_LOW.copy(), U_HIGH.copy()
        cap = tilt_limited(bed.params, self.scenario.controller.max_tilt)
        lo[:2], hi[:2] = -cap, cap
        at = (u <= lo + 1e-3) | (u >= hi - 1e-3)
        names = ("u_x", "u_y", "u_z", "u_psi")
        return {
            "inputs_at_bound": {
                k: round(float(v), 4) for k, v in zip(names, at.mean(axis=0), strict=True)
            },
            "u_z_min": round(float(u[:, 2].min()), 4),
        }

    def timing(self) -> dict:
        solver_ms = {}
        for n, bed in self.runs.items():
            t = stats(bed.craft[0].solve_ms)
            solver_ms[str(n)] = {"mean": t["mean"], "max": t["max"], "p95": t["p95"]}
        return {"solver_ms": solver_ms}

    def headline_figures(self, s: dict) -> str:
        t = s["timing"]["solver_ms"]
        return "; ".join(
            f"N={n}: RMS x {d['rms_cm']['x']} y {d['rms_cm']['y']} z {d['rms_cm']['z']} cm, "
            f"{t[n]['mean']} ms mean / {t[n]['max']} max"
            for n, d in s["horizons"].items()
        )
