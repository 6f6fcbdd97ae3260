"""What each imperfection of the robot bed's `lab` profile does to Fig. 4.12's figures.

Runs the random walk (scenarios/epuck_random_walk.yaml) with `realism: ideal`, with
`lab`, with each imperfection of the profile alone on top of `ideal`, and with `lab`
minus each one; prints a markdown table of the reference errors (Fig. 4.12: 1.7 cm /
5.4 deg on hardware), the detection and estimate errors against ground truth, and the
real-time factor. The calibration in docs/robot_bed.md is this table.

    .venv/bin/python tools/realism_ablation.py --duration 600 --workers 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import yaml

from rcsim.paths import scenarios_dir

# The profile's imperfections, grouped as one switch each: (name, the profile's keys).
GROUPS = [
    ("640x480 YUYV mode", [("camera", "width"), ("camera", "height"), ("camera", "stream"),
                           ("detector", "dark_max")]),
    ("ceiling lighting, hue thresholds", [("scene", "lighting"), ("detector", "blue_lower"),
                                          ("detector", "blue_margin"),
                                          ("detector", "dark_fraction")]),
    ("mount off its calibration", [("camera", "mount")]),
    ("lens distortion, estimated", [("camera", "distortion"), ("camera", "calibration")]),
    ("lens blur", [("camera", "blur_px")]),
    ("vignetting", [("camera", "vignetting")]),
    ("sensor noise", [("camera", "noise_dn")]),
    ("frame latency, jitter, drops",
     [("camera", "latency_s"), ("camera", "latency_jitter_s"), ("camera", "drop_probability")]),
    ("wheel radii", [("wheels", "radius_std")]),
    ("wheel spacing", [("wheels", "axle_std")]),
    ("wheel slip", [("wheels", "slip_std")]),
    ("stepper pull-out", [("stepper", "pullout_torque")]),
    ("Bluetooth latency, drops", [("bluetooth", "latency_s"), ("bluetooth", "latency_jitter_s"),
                                  ("bluetooth", "drop_probability")]),
]  # fmt: skip


def profile() -> dict:
    return yaml.safe_load((scenarios_dir() / "profiles" / "robot_lab.yaml").read_text())


def subset(keys: list[tuple[str, str]]) -> dict:
    """The profile's values of `keys` only, as a scenario fragment."""
    lab, out = profile(), {}
    for section, key in keys:
        if key in lab.get(section, {}):
            out.setdefault(section, {})[key] = lab[section][key]
    return out


def run(label: str, realism: str, over: dict, duration: float, seed: int) -> dict:
    from rcsim.beds import build_bed
    from rcsim.config import parse_scenario
    from rcsim.config.base import merged, read_yaml

    _, data = read_yaml("epuck_random_walk")
    data = merged(dict(data, realism=realism, seed=seed), over)
    bed = build_bed(parse_scenario(data))
    t0 = time.perf_counter()
    s = bed.run(duration, progress=False)
    wall = time.perf_counter() - t0
    t, p = s["tracking"], s["perception"]
    return {
        "label": label,
        "status": s["status"],
        "ref_cm": t["position_error_cm"]["mean"],
        "ref_deg": t["heading_error_deg"]["mean"],
        "det_cm": p["detection_position_error_cm"]["mean"],
        "det_deg": p["detection_heading_error_deg"]["mean"],
        "est_cm": p["estimate_position_error_cm"]["mean"],
        "est_deg": p["estimate_heading_error_deg"]["mean"],
        "missed": p["missed_detections"],
        "contacts": s["robot_contacts"],
        "rtf": round(duration / wall, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="simulated s per run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="also write the rows here")
    a = ap.parse_args()
    jobs = [("ideal", "ideal", {}), ("lab", "lab", {})]
    jobs += [(f"ideal + {name}", "ideal", subset(keys)) for name, keys in GROUPS]
    jobs += [(f"lab − {name}", "lab", _without(keys)) for name, keys in GROUPS]
    with ProcessPoolExecutor(a.workers) as pool:
        rows = list(pool.map(run, *zip(*jobs, strict=True), [a.duration] * len(jobs),
                             [a.seed] * len(jobs)))  # fmt: skip
    print(f"seed {a.seed}, {a.duration:.0f} s each; thesis Fig. 4.12: 1.7 cm / 5.4 deg\n")
    print("| run | reference error cm / deg | detection cm / deg | estimate cm / deg "
          "| missed | contacts | RTF |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['ref_cm']:.2f} / {r['ref_deg']:.2f} | {r['det_cm']:.2f} / "
              f"{r['det_deg']:.2f} | {r['est_cm']:.2f} / {r['est_deg']:.2f} | {r['missed']} | "
              f"{r['contacts']} | {r['rtf']} |")  # fmt: skip
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


def _without(keys: list[tuple[str, str]]) -> dict:
    """A fragment that puts `keys` back at their ideal defaults on top of `lab`."""
    from rcsim.config.robot import RobotScenario

    ideal = RobotScenario.model_fields
    out: dict = {}
    for section, key in keys:
        default = ideal[section].default.model_dump(mode="json")[key]
        out.setdefault(section, {})[key] = default
    return out


if __name__ == "__main__":
    main()
