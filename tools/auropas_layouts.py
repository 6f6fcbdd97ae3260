"""The strategies over the layout family (issue 34, part 1): a table from scenario sweeps.

Reads the run summaries of sweeps such as

    ./tools/rcsim sweep ptz_patrol_rlp --set layout=0,1,...,9 --set strategy=rlp,slp,static \
        --runs 3 --engine processes --out runs/layouts
    ./tools/rcsim sweep ptz_patrol_slp --set layout=0,...,9 --set slp.speed_deg_s=0.8 \
        --runs 3 --engine processes --out runs/layouts_slp08

and prints, per strategy (a sweep setting without its layout):
- the events per camera and run (both cameras' mean) with a 95 % bootstrap interval over
  the runs, and the evaders' arrivals per hour and detections per arrival;
- how often each ranking of the strategies occurs over the layouts (each layout's
  strategies ranked by their mean events over its seeds).

    .venv/bin/python tools/auropas_layouts.py runs/layouts [runs/layouts_slp08 ...]
"""

from __future__ import annotations

import argparse
import json
import re
from collections import Counter
from itertools import groupby
from pathlib import Path

import numpy as np

from controllers.mcmc.metrics import bootstrap_interval


def runs(folders: list[Path]) -> list[dict]:
    """Every completed run: its layout, strategy label, seed, events, arrivals."""
    out = []
    for folder in folders:
        for path in sorted(folder.glob("*/seed_*.json")):
            layout = int(re.search(r"layout=(\d+)", path.parent.name).group(1))
            rest = re.sub(r"layout=\d+_?", "", path.parent.name) or folder.name
            s = json.loads(path.read_text())
            if s.get("status") != "completed":
                continue
            events = [c["detection_events"] for c in s["cameras"].values()]
            out.append({
                "layout": layout, "strategy": rest, "seed": s.get("seed"),
                "events": float(np.mean(events)),
                "per_hour": s.get("evader_arrivals_per_hour"),
                "per_arrival": s.get("detections_per_arrival"),
            })  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    args = ap.parse_args()
    rs = runs(args.folders)
    key = lambda r: r["strategy"]  # noqa: E731
    print("| strategy | runs | layouts | events per camera and run [95 %] | arrivals / h | "
          "detections per arrival [95 %] |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for name, group in groupby(sorted(rs, key=key), key=key):
        g = list(group)
        ev = np.array([r["events"] for r in g])
        pa = np.array([r["per_arrival"] for r in g if r["per_arrival"] is not None])
        lo, hi = bootstrap_interval(ev, "mean")
        plo, phi = bootstrap_interval(pa, "mean")
        print(f"| {name} | {len(g)} | {len({r['layout'] for r in g})} | {ev.mean():.1f} "
              f"[{lo:.1f}, {hi:.1f}] | {np.mean([r['per_hour'] for r in g]):.0f} | "
              f"{pa.mean():.3f} [{plo:.3f}, {phi:.3f}] |")  # fmt: skip
    layouts = sorted({r["layout"] for r in rs})
    names = sorted({r["strategy"] for r in rs})
    ranks: Counter = Counter()
    for k in layouts:
        means = {
            n: np.mean([r["events"] for r in rs if (r["layout"], r["strategy"]) == (k, n)])
            for n in names
            if any((r["layout"], r["strategy"]) == (k, n) for r in rs)
        }
        if len(means) == len(names):
            ranks[" > ".join(sorted(means, key=lambda n: -means[n]))] += 1
    print(f"\nRankings over {sum(ranks.values())} layouts (most events first):\n")
    for ranking, count in ranks.most_common():
        print(f"- {ranking}: {count}")


if __name__ == "__main__":
    main()
