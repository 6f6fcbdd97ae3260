"""Run a study (rcsim/study.py): settings × runs, results written per run as they finish.

An interrupted sweep resumes where it stopped (finished runs are files, and are not
recomputed); a run that fails is reported with its setting, index and seed in
`failures.json` and does not sink the rest. Runs are independent and seeded by their
index (controllers/mcmc/streams.py), so any split over batches, processes or machines
gives the same numbers. Engines: `local` (this machine: the kernel spreads a batch over
the cores), `ray` (a Ray cluster; optional extra, not yet wired, see docs/mcmc.md).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from controllers.mcmc.engine import simulate
from controllers.mcmc.metrics import kappa_at
from rcsim.study import Setting, StudySpec

RUN_FILE = "run_{:05d}.npz"


def _write_run(folder: Path, r) -> None:
    tmp = folder / f".tmp_{r.run:05d}.npz"
    np.savez_compressed(
        tmp,
        run=r.run,
        maximiser=r.maximiser,
        checkpoints=r.checkpoints,
        kappa=r.kappa,
        tvd_final=r.tvd_final,
        final=r.final.astype(np.uint32 if r.final.max() < 2**32 else np.int64),
    )
    tmp.rename(folder / RUN_FILE.format(r.run))  # atomic: a file is a finished run


def _compute(setting: Setting, runs: list[int], seed: int, folder: Path, failures: list) -> None:
    st = setting.study
    try:
        results = simulate(
            setting.sampler,
            setting.field_of_run,
            runs,
            setting.vehicles,
            setting.steps,
            seed,
            st.sensor_sigma,
            st.bins,
            setting.checkpoints,
        )
    except Exception as e:
        if len(runs) == 1:
            failures.append(
                {
                    "setting": setting.name,
                    "run": runs[0],
                    "seed": seed,
                    "error": f"{type(e).__name__}: {e}",
                }
            )
            return
        for r in runs:
            _compute(setting, [r], seed, folder, failures)
        return
    for r in results:
        _write_run(folder, r)


def run_study(study: StudySpec, out: Path, batch: int = 50, log=print) -> dict:
    """Run every setting's missing runs, then aggregate. Returns the summary."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.json").write_text(json.dumps(study.model_dump(mode="json"), indent=2))
    failures: list[dict] = []
    started = time.perf_counter()
    for spec in study.settings:
        setting = Setting(study, spec)
        folder = out / setting.name
        folder.mkdir(exist_ok=True)
        todo = [r for r in range(study.runs) if not (folder / RUN_FILE.format(r)).exists()]
        if len(todo) < study.runs:
            log(f"{setting.name}: {study.runs - len(todo)} runs done before, {len(todo)} to go")
        for i in range(0, len(todo), batch):
            t0 = time.perf_counter()
            _compute(setting, todo[i : i + batch], study.seed, folder, failures)
            done = min(i + batch, len(todo))
            log(
                f"{setting.name}: {done}/{len(todo)} runs "
                f"({time.perf_counter() - t0:.1f} s for {min(batch, len(todo) - i)})"
            )
    (out / "failures.json").write_text(json.dumps(failures, indent=2) + "\n")
    summary = aggregate(study, out)
    summary["failures"] = len(failures)
    summary["wall_time_s"] = round(time.perf_counter() - started, 2)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def load_runs(folder: Path) -> dict[str, np.ndarray]:
    files = sorted(folder.glob("run_*.npz"))
    if not files:
        return {}
    data = [np.load(f) for f in files]
    return {
        k: np.stack([d[k] for d in data])
        for k in ("run", "kappa", "tvd_final", "final", "checkpoints")
    }


def aggregate(study: StudySpec, out: Path) -> dict:
    """Headline numbers per setting: κ at ξ, mean TVD to the final, over mission time."""
    table = {}
    for spec in study.settings:
        setting = Setting(study, spec)
        runs = load_runs(out / setting.name)
        if not runs:
            continue
        hours = (runs["checkpoints"][0] * setting.sampler_spec.period / 3600.0).tolist()
        kap = runs["kappa"]
        table[setting.name] = {
            "runs": len(runs["run"]),
            "vehicles": setting.vehicles,
            "hours": [round(h, 3) for h in hours],
            f"kappa_at_xi_{study.xi:g}": [
                round(kappa_at(kap[:, j], study.xi), 6) for j in range(kap.shape[1])
            ],
            "mean_tvd_to_final": [round(float(v), 6) for v in runs["tvd_final"].mean(axis=0)],
        }
    write_table(study, table, out)
    plot(study, table, out)
    return {"study": study.name, "seed": study.seed, "settings": table}


def write_table(study: StudySpec, table: dict, out: Path) -> None:
    key = f"kappa_at_xi_{study.xi:g}"
    lines = [
        f"# {study.name}: κ at ξ = {study.xi:g} (fraction of X searched)",
        "",
        "| setting | runs | "
        + " | ".join(f"{h:g} h" for h in next(iter(table.values()))["hours"])
        + " |"
        if table
        else "",
    ]
    if table:
        lines.append("|---|---|" + "---|" * len(next(iter(table.values()))["hours"]))
        for name, row in table.items():
            lines.append(
                f"| {name} | {row['runs']} | " + " | ".join(f"{v:.4f}" for v in row[key]) + " |"
            )
    (out / "table.md").write_text("\n".join(lines) + "\n")


def plot(study: StudySpec, table: dict, out: Path) -> None:
    """κ at ξ and the mean TVD over mission time, one line per setting (PNG)."""
    if not table:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = f"kappa_at_xi_{study.xi:g}"
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for name, row in table.items():
        a.loglog(row["hours"], np.maximum(row["mean_tvd_to_final"], 1e-6), marker="o", label=name)
        b.loglog(row["hours"], np.maximum(row[key], 1e-6), marker="o", label=name)
    a.set(xlabel="mission time (h)", ylabel="mean TVD to the run's final", title=study.name)
    b.set(xlabel="mission time (h)", ylabel=f"κ at ξ = {study.xi:g}")
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "curves.png", dpi=120)
    plt.close(fig)
