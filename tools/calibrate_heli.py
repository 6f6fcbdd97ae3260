"""Calibrate the mCX2's unidentified attitude dynamics by ABC-PMC against the thesis'
hardware figures (issue 32, part 2; rcsim/calibration.py, the prior in
scenarios/priors/mcx2_attitude.yaml with each parameter's source).

Training figures (the thesis' hardware): Fig. 6.6's LTI hover, RMS about 1.5 cm in x and y
and 1.1 cm in z over three flights; Table 6.1's leader row (H1: 68.9 / 51.6 / 32.3 mm,
0.16 rad of heading). Held out (tools/heli_bands.py): Table 6.1's follower rows, Fig. 6.5's
hardware circle, Fig. 6.7's set points.

One simulation: `heli_hover_lti` under `lab`, 60 s, its RMS from 10 s on (it starts at
rest in the air with empty integrators, which no hardware hover does), and
`heli_formation_thesis`'s leader alone under `lab` (its 5 min of steps and heading turns:
H1's errors are its own, the followers never act on it), each with the particle's values
on the plant and the room's air and the simulation's own seed.

What the thesis says without a number is a constraint on the prior (`--no-stability`
drops it): the hardware flew the thesis' own LTV weights (no z-integrator, R = 2) in hover
"similar" to the LTI's 1.5 cm (Fig. 6.6's red bars), the circle of Fig. 6.5 and the
formation of Table 6.1, and the LTI in Fig. 6.6's hover. A particle is admissible where
both of those loops hold at the nominal airframe with the lab's timing, by the linear
robustness analysis (tools/heli_robustness.py: the decay criterion there, θ ≤ θ*(ω_f) for
each loop, θ* bisected on a grid of ω_f and interpolated linearly in log ω_f). Only the
flybar response and the cyclic's phase enter it; the backward ratio (the linear plant has
none) and the air (it is noise-free) do not.

    python tools/calibrate_heli.py [--batch 64] [--generations 3] [--workers 2]
        [--no-stability] [--resume]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import time
from pathlib import Path

import numpy as np

import rcsim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from rcsim.calibration import Calibration, Observation, interval, read_prior
from rcsim.paths import scenarios_dir

PRIOR = scenarios_dir() / "priors" / "mcx2_attitude.yaml"
POSTERIOR = scenarios_dir() / "priors" / "mcx2_attitude_posterior.json"
OBSERVED = [
    Observation("hover_x", 1.5, 0.25, "Fig. 6.6: about 1.5 cm horizontally, three flights"),
    Observation("hover_y", 1.5, 0.25, "Fig. 6.6: about 1.5 cm horizontally, three flights"),
    Observation("hover_z", 1.1, 0.25, "Fig. 6.6: about 1.1 cm vertically, three flights"),
    Observation("h1_x", 6.89, 0.35, "Table 6.1, H1: 68.9 mm, one flight"),
    Observation("h1_y", 5.16, 0.35, "Table 6.1, H1: 51.6 mm, one flight"),
    Observation("h1_z", 3.23, 0.35, "Table 6.1, H1: 32.3 mm, one flight"),
    Observation("h1_psi", 0.16, 0.35, "Table 6.1, H1: 0.16 rad, one flight"),
]
HOVER_S, STEADY_S = 60.0, 10.0
FLYBAR_GRID = (10.0, 14.0, 18.0, 22.0, 26.0, 30.0, 36.0, 44.0, 56.0, 80.0)  # rad/s


def stability_constraint(names: list[str]) -> tuple[dict, object]:
    """The admissible set (module doc): its statement and its test on (n, d) particles."""
    from heli_robustness import phase_margins

    from controllers.heli.ltv import THESIS_LTV_Q, THESIS_LTV_R
    from controllers.heli.mpc import THESIS_LTI_Q, THESIS_LTI_R

    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):  # qpOASES' banner
        ltv = phase_margins("ltv", THESIS_LTV_Q, THESIS_LTV_R, FLYBAR_GRID)
        lti = phase_margins("lti", THESIS_LTI_Q, THESIS_LTI_R, FLYBAR_GRID)
    margin = np.minimum(ltv, lti)
    statement = {
        "rule": "the thesis' LTV (no z-integrator, R = 2) and LTI weights hold the hover loop "
        "at the nominal airframe with the lab's timing (tools/heli_robustness.py): cyclic "
        "phase <= theta*(flybar_frequency), linear in log flybar_frequency between grid points",
        "source": "thesis Fig. 6.6 (LTV and LTI hover alike, about 1.5 cm), Fig. 6.5, Table 6.1",
        "flybar_frequency": list(FLYBAR_GRID),
        "theta_star_ltv": [round(v, 3) for v in ltv],
        "theta_star_lti": [round(v, 3) for v in lti],
    }
    j, k = names.index("cyclic_phase"), names.index("flybar_frequency")
    log_grid = np.log(FLYBAR_GRID)

    def admissible(thetas: np.ndarray) -> np.ndarray:
        star = np.interp(np.log(thetas[:, k]), log_grid, margin)
        return thetas[:, j] <= star

    return statement, admissible


def overrides(values: dict, seed: int) -> dict:
    """A particle as the scenario's values (beneath them the `lab` profile's), flown by
    the thesis' LTI weights (SPEC §4): the hardware's figures are theirs, whatever the
    shipped controller's weights."""
    from controllers.heli.mpc import THESIS_LTI_Q, THESIS_LTI_R
    from rcsim.beds.heli.spec import attitude_overrides
    from rcsim.world import heli_plant_values

    return {
        "realism": "lab",
        "seed": seed,
        "controller": {"lti_weights": {"Q": list(THESIS_LTI_Q), "R": list(THESIS_LTI_R)}},
        **attitude_overrides(values, heli_plant_values()["gain_bx"]),
    }


def _fly(data: dict, source: str, seconds: float | None = None):
    from rcsim.beds import build_bed
    from rcsim.config import parse_scenario

    bed = build_bed(parse_scenario(data, source))
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):  # qpOASES' banner
        summary = bed.run(seconds, progress=False)
    return bed, summary


def simulate(values: dict, seed: int) -> dict:
    """One simulation's figures (cm, rad); {} where a flight crashed or diverged."""
    from rcsim.config import read_yaml
    from rcsim.config.base import merged

    over = overrides(values, seed)
    try:
        _, data = read_yaml("heli_hover_lti", over)
        bed, s = _fly(data, "heli_hover_lti", HOVER_S)
        if s["status"] != "completed":
            return {}
        e = np.array(bed.craft[0].errors)[int(STEADY_S * bed.scenario.vicon.rate) :]
        hover = 100 * np.sqrt(np.mean(e[:, :3] ** 2, axis=0))
        path, data = read_yaml("heli_formation_thesis")
        data.pop("formation")
        _, s = _fly(merged(data, over), str(path))
        if s["status"] != "completed":
            return {}
    except Exception as e:  # a diverging plant: the particle is rejected, and counted
        return {"error": f"{type(e).__name__}: {e}"}
    r = s["rms_cm"]
    return {"hover_x": float(hover[0]), "hover_y": float(hover[1]), "hover_z": float(hover[2]),
            "h1_x": r["x"], "h1_y": r["y"], "h1_z": r["z"], "h1_psi": s["rms_yaw_rad"]}  # fmt: skip


def main() -> None:
    from rcsim.engines import ProcessEngine

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=64, help="simulations a generation")
    ap.add_argument("--generations", type=int, default=3)
    ap.add_argument("--workers", type=int, default=None, help="processes (default: a core each)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=POSTERIOR)
    ap.add_argument("--resume", action="store_true", help="go on from --out's population")
    ap.add_argument("--no-stability", action="store_true",
                    help="without the constraint that the thesis' loops hold")  # fmt: skip
    args = ap.parse_args()
    prior = read_prior(PRIOR)
    cal = Calibration(prior, OBSERVED, simulate, args.seed, ProcessEngine(simulate, args.workers))
    if not args.no_stability:
        cal.constraint, cal.admissible = stability_constraint([p.name for p in prior])
        print("admissible: θ ≤ θ*(ω_f), ω_f", cal.constraint["flybar_frequency"], "; θ* LTV",
              cal.constraint["theta_star_ltv"], ", LTI", cal.constraint["theta_star_lti"],
              flush=True)  # fmt: skip
    if args.resume:
        cal.resume(json.loads(args.out.read_text()))
    for g in range(len(cal.generations), len(cal.generations) + args.generations):
        start = time.perf_counter()
        gen = cal.step(args.batch)
        marg = ", ".join(
            f"{p.name} {interval(gen.particles[:, j], gen.weights)[0]:.3g}–"
            f"{interval(gen.particles[:, j], gen.weights)[1]:.3g}"
            for j, p in enumerate(prior)
        )
        print(f"generation {g}: ε {gen.epsilon:.3g}, {len(gen.weights)} of {args.batch} "
              f"accepted, {gen.diverged} diverged, {gen.inadmissible} proposals inadmissible, "
              f"{time.perf_counter() - start:.0f} s; "
              f"5–95 %: {marg}", flush=True)  # fmt: skip
        out = cal.posterior()
        out["written"] = time.strftime("%Y-%m-%d")
        args.out.write_text(json.dumps(out, indent=1) + "\n")
    best = int(np.argmin(cal.generations[-1].distances))
    print("closest:", {k: round(v, 3) for k, v in cal.generations[-1].figures[best].items()
                       if isinstance(v, float) and math.isfinite(v)})  # fmt: skip
    print(f"posterior: {args.out}")


if __name__ == "__main__":
    main()
