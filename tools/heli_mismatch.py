"""RCopterX under plant mismatch: the shipped MPCs against an airframe other than their
model (issue 11's offset-free bounds: 2 cm RMS in every axis, 5° of heading).

Flies hover and circle, LTV and LTI, with the model file's airframe and with mass ±15 % or
every gain (g_bx, g_bx backward, g_by, g_bz, g_bψ) ±20 %, and prints one row a flight
(docs/heli.md's table). `--thesis-ltv` flies the thesis' LTV weights instead of the shipped
ones (no z integrator, R = 2): the named baseline of the same table.

    python tools/heli_mismatch.py [--thesis-ltv]
"""

from __future__ import annotations

import argparse
import contextlib
import os

import numpy as np

import rcsim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from rcsim.beds import build_bed
from rcsim.config import load_scenario
from rcsim.world import heli_plant_values

GAINS = ("gain_bx", "gain_bx_backward", "gain_by", "gain_bz", "gain_bpsi")
THESIS_LTV = {"Q": [50, 50, 5, 10, 3, 3, 1, 2, 15, 15, 0], "R": [2, 2, 2, 2]}  # §6.5.4
FLIGHTS = (  # scenario, controller override, seconds
    ("hover LTV", "heli_hover_ltv", {}, 30.0),
    ("circle LTV", "heli_circle_ltv", {}, 26.0),
    ("hover LTI", "heli_hover_lti", {}, 30.0),
    ("circle LTI", "heli_circle_ltv", {"kind": "lti"}, 26.0),
)


def cases() -> dict[str, dict]:
    model = heli_plant_values()
    scaled = {k: {g: model[g] * k for g in GAINS} for k in (0.8, 1.2)}
    return {"model": {}, "mass +15 %": {"mass": model["mass"] * 1.15},
            "mass −15 %": {"mass": model["mass"] * 0.85}, "gains −20 %": scaled[0.8],
            "gains +20 %": scaled[1.2]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--thesis-ltv", action="store_true", help="the thesis' LTV weights")
    args = ap.parse_args()
    print("| flight | plant | x | y | z (cm RMS) | heading (° RMS) | within 2 cm / 5° |")
    print("|---|---|---|---|---|---|---|")
    for label, name, controller, seconds in FLIGHTS:
        if args.thesis_ltv and "LTI" not in label:
            controller = {**controller, "ltv_weights": THESIS_LTV}
        for case, plant in cases().items():
            scenario = load_scenario(name, {"plant": plant, "controller": controller})
            with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
                summary = build_bed(scenario).run(seconds, progress=False)  # qpOASES' banner
            r, yaw = summary["rms_cm"], np.degrees(summary["rms_yaw_rad"])
            ok = "yes" if max(r.values()) < 2.0 and yaw < 5.0 else "**no**"
            print(f"| {label} | {case} | {r['x']:.2f} | {r['y']:.2f} | {r['z']:.2f} | "
                  f"{yaw:.2f} | {ok} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
