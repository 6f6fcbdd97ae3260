"""RCopterX under plant mismatch: the shipped MPCs against an airframe other than their
model (issue 11's offset-free bounds: 2 cm RMS in every axis, 5° of heading; issue 32's
matrix under the `lab` profile).

Flies hover and circle, LTV and LTI, with the model file's airframe and with other ones,
and prints one row a flight (docs/heli.md's tables):

- `--cases issue11` (default): mass ±15 % or every gain (g_bx, g_bx backward, g_by, g_bz,
  g_bψ) ±20 %, hover and circle;
- `--cases corners`: mass ±20 %, gains ±20 % and the four combined corners, hover LTV and
  LTI, then the circle and the figure-eight under the LTV with the nominal airframe.

`--realism lab` flies under the lab profile (its per-seed airframe draw beneath the
case's values; the gains scale the profile's own, its weaker backward cyclic too), over
`--seeds` seeds (the worst seed's row). `--posterior FILE` flies every cell once a
particle of that attitude posterior (scenarios/priors/…json: flybar, cyclic phase,
backward cyclic, turbulence), beneath the case's mass and gains, and gives the worst
particle's row and the posterior mass of the particles that hold. A hover's RMS is its
steady part, from 10 s on (it starts at rest in the air with its integrators empty, which
no hardware hover does); the start's largest error is its own column. `--thesis-ltv`
flies the thesis' LTV weights instead of the shipped ones (no z integrator, R = 2): the
named baseline of the table.

    python tools/heli_mismatch.py [--cases corners] [--realism lab] [--seeds 3] [--thesis-ltv]
        [--posterior priors/mcx2_attitude_posterior.json [--per-particle]] [--workers 2]
        [--robust]
"""

from __future__ import annotations

import argparse
import contextlib
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import rcsim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from controllers.heli.ltv import LTV_Q, ROBUST_LTV_R
from controllers.heli.mpc import LTI_Q, ROBUST_LTI_R
from rcsim.beds import build_bed
from rcsim.config import load_scenario
from rcsim.world import heli_plant_values

GAINS = ("gain_bx", "gain_bx_backward", "gain_by", "gain_bz", "gain_bpsi")
THESIS_LTV = {"Q": [50, 50, 5, 10, 3, 3, 1, 2, 15, 15, 0], "R": [2, 2, 2, 2]}  # §6.5.4
ROBUST = {  # the robustness analysis' weights (tools/heli_robustness.py)
    "ltv_weights": {"Q": list(LTV_Q), "R": list(ROBUST_LTV_R)},
    "lti_weights": {"Q": list(LTI_Q), "R": list(ROBUST_LTI_R)},
}
FLIGHTS = {  # label: scenario, controller override, seconds
    "issue11": (
        ("hover LTV", "heli_hover_ltv", {}, 30.0),
        ("circle LTV", "heli_circle_ltv", {}, 26.0),
        ("hover LTI", "heli_hover_lti", {}, 30.0),
        ("circle LTI", "heli_circle_ltv", {"kind": "lti"}, 26.0),
    ),
    "corners": (
        ("hover LTV", "heli_hover_ltv", {}, 30.0),
        ("hover LTI", "heli_hover_lti", {}, 30.0),
    ),
}
TRACKS = (("circle LTV", "heli_circle_ltv", 26.0), ("figure-eight LTV", "heli_figure_eight", 30.0))


def cases(kind: str, realism: str) -> dict[str, dict]:
    """Each case's `plant:` values: the airframe the run flies (scaled from the profile's
    own, so `lab`'s weaker backward cyclic stays weaker)."""
    p, model = load_scenario("heli_hover_lti", {"realism": realism}).plant, heli_plant_values()
    base = {k: model[k] if getattr(p, k) is None else getattr(p, k) for k in ("mass", *GAINS)}

    def airframe(mass: float, gains: float) -> dict:
        out = {"mass": base["mass"] * mass} if mass != 1.0 else {}
        return out | ({g: base[g] * gains for g in GAINS} if gains != 1.0 else {})

    if kind == "issue11":
        return {"model": {}, "mass +15 %": airframe(1.15, 1.0), "mass −15 %": airframe(0.85, 1.0),
                "gains −20 %": airframe(1.0, 0.8), "gains +20 %": airframe(1.0, 1.2)}  # fmt: skip
    out = {"model": {}}
    for m in (1.2, 0.8):
        out[f"mass {m - 1:+.0%}"] = airframe(m, 1.0)
    for g in (1.2, 0.8):
        out[f"gains {g - 1:+.0%}"] = airframe(1.0, g)
    for m in (1.2, 0.8):
        for g in (1.2, 0.8):
            out[f"mass {m - 1:+.0%}, gains {g - 1:+.0%}"] = airframe(m, g)
    return out


STEADY = 10.0  # s: a hover's RMS from here (its start from rest in the air is no hover)


def fly(name: str, seconds: float, over: dict) -> dict:
    """A flight's summary, with a hover's steady RMS (from STEADY s) and its start's
    largest error (cm, before STEADY)."""
    bed = build_bed(load_scenario(name, over))
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):  # qpOASES' banner
        s = bed.run(seconds, progress=False)
    e = np.array(bed.craft[0].errors)
    if "hover" in name and len(e):
        k = int(STEADY * bed.scenario.vicon.rate)
        rms = np.sqrt(np.mean(e[k:] ** 2, axis=0))
        s["rms_cm"] = {a: float(100 * v) for a, v in zip("xyz", rms[:3], strict=True)}
        s["rms_yaw_rad"] = float(rms[3])
        s["start_cm"] = float(100 * np.abs(e[:k, :3]).max())
    return s


def _fly(job: tuple) -> dict:
    name, seconds, over = job
    s = fly(name, seconds, over)
    return {k: s.get(k) for k in ("rms_cm", "rms_yaw_rad", "status", "start_cm")}


def holds(s: dict) -> bool:
    return (s["status"] == "completed" and max(s["rms_cm"].values()) < 2.0
            and np.degrees(s["rms_yaw_rad"]) < 5.0)  # fmt: skip


def row(label: str, case: str, runs: list[dict], weights=None) -> str:
    """The worst run's figures (by its largest axis), whether every run holds and, over a
    posterior's particles, the posterior mass of those that do."""
    worst = max(runs, key=lambda s: max(s["rms_cm"].values()) if s["rms_cm"]["x"] else 1e9)
    r, yaw = worst["rms_cm"], np.degrees(worst["rms_yaw_rad"])
    ok = all(holds(s) for s in runs)
    start = max(s.get("start_cm") or 0.0 for s in runs)
    mass = ""
    if weights is not None:
        mass = f" {sum(w for s, w in zip(runs, weights, strict=True) if holds(s)):.2f} |"
    return (f"| {label} | {case} | {r['x']:.2f} | {r['y']:.2f} | {r['z']:.2f} | {yaw:.2f} | "
            f"{'yes' if ok else '**no**'} | {start:.1f} |{mass}")  # fmt: skip


def particles(path: str | None) -> tuple[list[dict], list[float] | None]:
    """Each particle of an attitude posterior, its values by name (`overrides` makes them
    scenario values beneath a case's), and its weight; one empty set without a posterior."""
    if path is None:
        return [{}], None
    from rcsim.config.heli import attitude_posterior

    post = attitude_posterior(path)
    out = [dict(zip(post.names, map(float, values), strict=True)) for values in post.particles]
    return out, [float(w) for w in post.weights]


def overrides(realism: str, seed: int, plant: dict, controller: dict, particle: dict) -> dict:
    """One flight's scenario values: the case's airframe over the particle's attitude (its
    backward cyclic as a ratio to the case's forward gain)."""
    from rcsim.beds.heli.spec import attitude_overrides

    att = attitude_overrides(particle, plant.get("gain_bx", heli_plant_values()["gain_bx"]))
    over = {"realism": realism, "seed": seed, "controller": controller,
            "plant": {**att["plant"], **plant}}  # fmt: skip
    if att["disturbance"]:
        over["disturbance"] = att["disturbance"]
    return over


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", choices=tuple(FLIGHTS), default="issue11")
    ap.add_argument("--realism", choices=("ideal", "lab"), default="ideal")
    ap.add_argument("--seeds", type=int, default=1, help="seeds 0 … n − 1 a cell")
    ap.add_argument("--thesis-ltv", action="store_true", help="the thesis' LTV weights")
    ap.add_argument("--posterior", help="an attitude posterior: every cell over its particles")
    ap.add_argument("--workers", type=int, default=1, help="flights at once")
    ap.add_argument("--robust", action="store_true",
                    help="the robustness analysis weights (ROBUST_LTV_R, _LTI_R)")  # fmt: skip
    ap.add_argument("--per-particle", action="store_true",
                    help="with --posterior: each particle's row under its cell's")  # fmt: skip
    args = ap.parse_args()
    draws, weights = particles(args.posterior)
    over = f", each of {args.posterior}'s {len(draws)} particles" if args.posterior else ""
    print(f"realism {args.realism}, seeds 0–{args.seeds - 1}{over}, the worst run's row")
    extra = " posterior mass held |" if weights else ""
    print("| flight | plant | x | y | z (cm RMS) | heading (° RMS) | within 2 cm / 5° | "
          "start: largest error (cm) |" + extra)  # fmt: skip
    print("|---|---|---|---|---|---|---|---|" + ("---|" if weights else ""))
    airframes = cases(args.cases, args.realism)
    cells = []
    for label, name, controller, seconds in FLIGHTS[args.cases]:
        if args.thesis_ltv and "LTI" not in label:
            controller = {**controller, "ltv_weights": THESIS_LTV}
        if args.robust:
            controller = {**controller, **ROBUST}
        cells += [(label, case, name, seconds, plant, controller)
                  for case, plant in airframes.items()]  # fmt: skip
    if args.cases == "corners":
        track = ROBUST if args.robust else {}
        cells += [(label, "model", name, seconds, {}, track) for label, name, seconds in TRACKS]
    jobs = [(name, seconds, overrides(args.realism, seed, plant, controller, d))
            for _, _, name, seconds, plant, controller in cells
            for d in draws for seed in range(args.seeds)]  # fmt: skip
    with ProcessPoolExecutor(args.workers) as pool:
        results = iter(pool.map(_fly, jobs))
        for label, case, *_ in cells:
            runs = [next(results) for _ in range(len(draws) * args.seeds)]
            mass = None if weights is None else [w / args.seeds for w in weights
                                                 for _ in range(args.seeds)]  # fmt: skip
            print(row(label, case, runs, mass), flush=True)
            if args.per_particle and weights is not None:
                for i, d in enumerate(draws):
                    mine = runs[i * args.seeds : (i + 1) * args.seeds]
                    values = ", ".join(f"{k} {v:.3g}" for k, v in d.items())
                    print(f"|   particle {i} (w {weights[i]:.3f}: {values}) | {case} |"
                          + row("", case, mine).split("|", 3)[3], flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
