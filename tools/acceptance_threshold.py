"""Why a maximum away from the edges is missed, on the robot bed's twin (issue 33, part 1):
κ over runs for the acceptance's threshold g2 of (3.40) and its slope g1, on a field with
one source at the search space's centre and on the shipped field (4.45).

The acceptance α = 1 − (1 − 1/(1 + e^{−g1 (ȳ − g2)})) λ/(1 + δ) keeps a chain's heading
where ȳ is below g2 and draws a new one above it, so a chain samples a peak only if it
redraws inside it: where {C ≥ g2} is narrower than a step it crosses in one step and
goes on. The thesis' bed settings (g1 = 12, g2 = 0.51) put that set within 11 cm of a
source like (4.45)'s strongest (C = e^{−0.06 d}), half the 20-cm step; (4.45)'s own
maximum, 40 cm from two walls, is found because the walls' forced turns send the chains
back across it. The rule tried here: g2 = the field's value one step (v̄T) from its
maximum, so a chain crossing the peak redraws about twice inside it (0.30 for both
fields).

Printed per (field, g1, g2, sampler): the median κ (8 × 6 bins) at 5 / 10 / 30 min and
ξ(κ ≤ 5 %), over `--runs` twin runs (tools/local_trap.py's `sampler_runs`).

    python tools/acceptance_threshold.py [--runs 200]
"""

from __future__ import annotations

import argparse

import local_trap
import numpy as np

from controllers.mcmc.metrics import bootstrap_interval, kappa_at

CENTRAL = {"sources": [[120, 87.5]], "weights": [1.0], "rates": [0.06]}  # cm, (4.45)'s kind
SETTINGS = [(12.0, 0.51), (12.0, 0.30), (12.0, 0.15), (30.0, 0.30)]  # (g1, g2); thesis first
SAMPLERS = {"Alg. 3.1": {}, "Alg. 4.4 (NH, sharing)": {"bias": {}, "share_best": True}}
MINUTES = (5.0, 10.0, 30.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    local_trap.SCENARIO = "epuck_mcmc"
    heads = " | ".join(f"{m:g} min" for m in MINUTES)
    print(f"median κ [95 %], ξ(κ ≤ 5 %) over {args.runs} twin runs\n")
    print(f"| field | g1 | g2 | sampler | {heads} |")
    print("|---|---|---|---|" + "---|" * len(MINUTES))
    for name, field in (("centre (120, 87.5) cm", {"field": CENTRAL}), ("(4.45)", {})):
        for g1, g2 in SETTINGS:
            for sampler, ext in SAMPLERS.items():
                over = {**field, "mcmc": {"g1": g1, "g2": g2, **ext}}
                k, _ = local_trap.sampler_runs(over, args.runs, MINUTES, args.seed)
                cells = []
                for j in range(len(MINUTES)):
                    lo, hi = bootstrap_interval(k[:, j], "kappa_at", xi=0.5)
                    cells.append(f"{kappa_at(k[:, j], 0.5):.2f} [{lo:.2f}, {hi:.2f}], "
                                 f"{np.mean(k[:, j] <= 0.05):.0%}")  # fmt: skip
                print(f"| {name} | {g1:g} | {g2:g} | {sampler} | " + " | ".join(cells) + " |",
                      flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
