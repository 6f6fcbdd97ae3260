"""What each imperfection of the AuRoPaS rigs' `lab` profile does to Table 5.2 (issue 34,
part 3; scenarios/profiles/auropas_lab.yaml).

Runs the tracking check (scenarios/ptz_track_{straight,curved,edged}.yaml) for camera 2
(the thesis' Table 5.2 and Fig. 5.4 are camera 2's) with `realism: ideal`, with `lab`,
with each of the rigs' imperfections alone on top of `ideal`, and with `lab` minus each
one, over seeds (a rig's pose errors are drawn per seed). Two feeds of the path
(controllers/ptz/patrol.py): the thesis' test in our reading (set points, Alg. 5.2's
transition) for every row, and the MPC's look-ahead window for `ideal` and `lab`.

Printed, per row and path, means over seeds of each run's mean and max:
- set points: the encoders against the current set point (deg) and the true image centre
  against the ground point it centres (cm), the reading of Table 5.2 docs/auropas.md
  argues; then each's distance to the path;
- window: the encoders against the pan-tilt that centres the path's point now, and the
  image centre against that point.

    .venv/bin/python tools/ptz_ablation.py [--seeds 3] [--workers 2]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import yaml

from rcsim.paths import scenarios_dir

PATHS = ("straight", "curved", "edged")
# The rigs' imperfections, one switch each: (name, the profile's keys). The video path
# acts on the images only, not on tracking: its effect is the detector's (bench_ptz).
GROUPS = [
    ("X -> Z look-up", [("rig_errors", "lookup"), ("rig_errors", "lookup_refine")]),
    ("rig pose, tilt zero", [("rig_errors", "base_std_m"), ("rig_errors", "yaw_std_deg"),
                             ("rig_errors", "level_std_deg"),
                             ("rig_errors", "tilt_zero_std_deg")]),
    ("backlash", [("rig_errors", "backlash_deg")]),
    ("encoder jitter, drops", [("encoder", "latency_jitter"), ("encoder", "drop_probability")]),
]  # fmt: skip
THESIS = {  # Table 5.2, camera 2: mean / max, deg and cm
    "straight": (0.57, 0.66, 5.6, 7.4),
    "curved": (0.54, 0.72, 7.2, 12.9),
    "edged": (0.55, 0.64, 6.6, 9.1),
}


def ideal(section: str, key: str):
    """A key's ideal value: the schema's default (rcsim/config/auropas.py)."""
    from rcsim.config.auropas import AuropasScenario

    value = getattr(AuropasScenario.model_fields[section].default, key)
    return list(value) if isinstance(value, tuple) else value


def fragment(keys, lab: bool) -> dict:
    """The keys at their lab (profile) or ideal values, as a scenario fragment."""
    profile = yaml.safe_load((scenarios_dir() / "profiles" / "auropas_lab.yaml").read_text())
    out: dict = {}
    for section, key in keys:
        value = profile[section][key] if lab else ideal(section, key)
        out.setdefault(section, {})[key] = value
    return out


def run(label: str, realism: str, over: dict, path: str, feed: str, seed: int) -> dict:
    from rcsim.beds import build_bed
    from rcsim.config import parse_scenario
    from rcsim.config.base import merged, read_yaml

    _, data = read_yaml(f"ptz_track_{path}")
    data = merged(dict(data, realism=realism, seed=seed, perception=False), over)
    data = merged(data, {"track": {"feed": feed}})
    bed = build_bed(parse_scenario(data))
    s = bed.run(data["duration"], progress=False)
    tr = s["cameras"]["cam2"]["tracking"]
    keys = (
        ("reference_deg", "reference_cm", "to_path_deg", "to_path_cm")
        if feed == "setpoints"
        else ("pan_tilt_error_deg", "ground_error_cm", "to_path_deg", "to_path_cm")
    )
    figures = [(tr[k]["mean"], tr[k]["max"]) for k in keys]
    return {"label": label, "path": path, "feed": feed, "seed": seed, "figures": figures,
            "status": s["status"]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    rows = [("ideal", "ideal", {}), ("lab", "lab", {})]
    rows += [(f"+ {name}", "ideal", fragment(keys, True)) for name, keys in GROUPS]
    rows += [(f"lab - {name}", "lab", fragment(keys, False)) for name, keys in GROUPS]
    jobs = [
        (label, realism, over, path, "setpoints", seed)
        for label, realism, over in rows
        for path in PATHS
        for seed in range(args.seeds)
    ]
    jobs += [
        (label, realism, over, path, "window", seed)
        for label, realism, over in rows[:2]
        for path in PATHS
        for seed in range(args.seeds)
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run, *zip(*jobs, strict=True)))
    bad = [r for r in results if r["status"] != "completed"]
    if bad:
        print(f"{len(bad)} runs did not complete: {bad[:3]}")
    print(f"{len(results)} runs, {args.seeds} seeds, {time.perf_counter() - t0:.0f} s\n")

    def table(feed: str, labels, heads) -> None:
        print(f"feed: {feed} — camera 2, mean / max over {args.seeds} seeds\n")
        print("| row | " + " | ".join(f"{p}: {h}" for p in PATHS for h in heads) + " |")
        print("|---|" + "---|" * (len(PATHS) * len(heads)))
        for label in labels:
            cells = []
            for path in PATHS:
                runs = [r for r in results if (r["label"], r["path"], r["feed"]) ==
                        (label, path, feed)]  # fmt: skip
                f = np.mean([r["figures"] for r in runs], axis=0)  # (4, 2)
                cells += [f"{f[0, 0]:.2f} / {f[0, 1]:.2f}", f"{f[1, 0]:.1f} / {f[1, 1]:.1f}",
                          f"{f[2, 0]:.2f}, {f[3, 0]:.1f}"]  # fmt: skip
            print(f"| {label} | " + " | ".join(cells) + " |")
        th = [c for p in PATHS for c in (f"{THESIS[p][0]} / {THESIS[p][1]}",
                                         f"{THESIS[p][2]} / {THESIS[p][3]}", "")]  # fmt: skip
        print("| thesis (hardware) | " + " | ".join(th) + " |\n")

    heads = ("deg", "cm", "to path deg, cm")
    table("setpoints", [r[0] for r in rows], heads)
    table("window", ["ideal", "lab"], heads)


if __name__ == "__main__":
    main()
