"""Reproduce the MCMC studies of thesis Chapters 3–4 into docs/reproduction/mcmc.md.

Each figure's study is a file in scenarios/ (mcmc_fig_*.yaml) at the thesis' size; by
default it runs reduced (fewer runs, shorter missions: minutes on 2 cores), `--full` runs
the thesis' run counts and mission times, `--largest` the figures too big for 2 cores
(Figs. 3.11, 3.12, 4.6, 4.10: hours to days; docs/mcmc.md has their Ray recipe) at the
largest size run here (10–25 minutes each on 2 cores). Results go to
runs/reproduce/<size>/<figure>/ (a resumable sweep), plots and the report to
docs/reproduction/.

    python tools/reproduce_mcmc.py [--full [KEY ...]] [--largest KEY ...] [--only 3.14 4.4]
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from controllers.mcmc.metrics import (
    bootstrap_interval,
    grid_shape,
    kappa_at,
    normalise,
    success_rate,
    tvd,
)
from rcsim.study import Setting, StudySpec, load_study
from rcsim.sweep import kappa_table, load_runs, run_study

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Figure:
    key: str
    study: str
    plots: tuple[str, ...]  # "tvd", "kappa", "map", "xi_time", "xi_vehicles"
    reduced: dict  # study overrides for the default, reduced run
    reading: str  # what the thesis reads off the figure
    groups: tuple[tuple[str, ...], ...] = ()  # settings plotted together (default: all)
    full: dict | None = None  # study overrides at full size (checkpoints the thesis reads)
    largest: dict | None = None  # the largest size run on 2 cores, for a study too big there


FIGURES = [
    Figure(
        "3.11",
        "mcmc_fig_3_11",
        ("map", "tvd"),
        {"runs": 20, "mission_time_h": 2000, "checkpoints_h": [1, 10, 100, 1000, 2000]},
        "The mean distribution approximates the field (3.38): all three maxima are "
        "captured and the strongest source (470, −320) holds the most mass; every run "
        "converges to the mean at the same rate, linear on the log-log TVD plot.",
        largest={"runs": 16},  # of 200, at the full 100 000 h: 29 G vehicle-steps
    ),
    Figure(
        "3.12",
        "mcmc_fig_3_12",
        ("map",),
        {"runs": 10, "mission_time_h": 500, "checkpoints_h": [500]},
        "g2 acts as a threshold: for g2 > 0.3 the first source (w = 0.3) is no longer "
        "located, for g2 > 0.7 the second neither; g1 = 0 is a random walk (uniform).",
        largest={"runs": 25},  # of 200, at the full 10 000 h: 27 G vehicle-steps
    ),
    Figure(
        "3.14",
        "mcmc_fig_3_14",
        ("tvd", "kappa"),
        {"runs": 100, "mission_time_h": 500, "checkpoints_h": [1, 5, 10, 50, 100, 500]},
        "Figs. 3.14/3.18: r_D = 6 m performs almost as the ideal case; r_D = 30 m does "
        "not work reliably (a turn cannot be told from a straight move). Measurement "
        "noise slows the optimisation less than strong process noise.",
        (("rD_0", "rD_6", "rD_15", "rD_30"), ("rD_0", "sigma_0.1", "sigma_0.25", "sigma_0.5")),
    ),
    Figure(
        "3.16",
        "mcmc_fig_3_16",
        ("xi_vehicles", "xi_time"),
        {"runs": 100, "mission_time_h": 200, "checkpoints_h": [0.1, 1, 5, 10, 100, 200]},
        "Figs. 3.16/3.17: more vehicles raise ξ(κ) towards the upper-left corner; "
        "vehicles and mission time are roughly exchangeable (5 vehicles after 200 h ≈ "
        "200 vehicles after 5 h), given a minimal mission time (mixing).",
        full={"checkpoints_h": [0.1, 1, 5, 10, 100, 200, 1000]},  # 200 h: §3.4.3's figures
    ),
    Figure(
        "4.1",
        "mcmc_fig_4_1",
        ("tvd", "kappa"),
        {"runs": 100, "mission_time_h": 500, "checkpoints_h": [1, 5, 10, 40, 50, 100, 500]},
        "Figs. 4.1/4.2: variable velocity converges almost as Alg. 3.1 and improves its "
        "optimisation (κ at ξ = 90 %); a higher acceptance c is better, σ_v matters little.",
        (
            ("alg_3.1", "VV"),
            ("VV", "VV_sigma_0.1", "VV_sigma_0.5", "VV_sigma_1"),
            ("VV", "VV_c_0.1", "VV_c_0.5", "VV_c_1"),
        ),
        full={"checkpoints_h": [1, 5, 10, 20, 40, 50, 100, 200, 500, 1000, 2000, 5000]},
    ),
    Figure(
        "4.4",
        "mcmc_fig_4_4",
        ("tvd", "kappa"),
        {"runs": 100, "mission_time_h": 500, "checkpoints_h": [1, 5, 10, 50, 100, 500]},
        "Figs. 4.4/4.5: the bias speeds up optimisation, convergence is slower for "
        "smaller σ_bias; an optimum lies in [15°, 90°]; NH with VV is best.",
    ),
    Figure(
        "4.8",
        "mcmc_fig_4_8",
        ("tvd", "kappa"),
        {"runs": 20},
        "VMCMC reaches a given κ in less real time than its base algorithms: VMCMC-NH-VV "
        "needs only 5 h for κ < 1 %; VMCMC-VV has κ < 1 % after 40 h where VV alone has 7 % "
        "(Figs. 4.8-4.10).",
    ),
    Figure(
        "4.10",
        "mcmc_fig_4_10",
        ("tvd", "kappa"),
        {"runs": 50, "mission_time_h": 200, "checkpoints_h": [1, 5, 10, 50, 100, 200]},
        "Sharing the best measurement (Alg. 4.4) speeds up convergence markedly, more so "
        "with more vehicles; its optimisation performance drops somewhat against NH alone.",
        (
            ("alg_3.1_V5", "NH_V5", "NH_share_V5"),
            ("NH_V10", "NH_share_V10", "NH_V100", "NH_share_V100"),
        ),
        largest={"runs": 40},  # of 500, at the full 5000 h: 8.5 G vehicle-steps
    ),
    Figure(
        "4.6",
        "mcmc_fig_4_6",
        ("map",),
        {"runs": 10, "mission_time_h": 500, "checkpoints_h": [500]},
        "NH concentrates the mass around the global maximum; with VV even more so.",
        largest={"runs": 2},  # of 500, at the full 100 000 h: 7.2 G vehicle-steps
    ),
]


# What the thesis prints in its text (κ at ξ = 90 %), set beside ours: (figure, setting,
# hours, as printed, the value, "=" or "<").
THESIS_POINTS = [
    ("3.16", "V_1", 200.0, "1 vehicle: κ = 32 % after 200 h (§3.4.3)", 0.32, "="),
    ("3.16", "V_200", 1.0, "200 vehicles: κ = 40 % after 1 h (§3.4.3)", 0.40, "="),
    ("4.1", "VV", 40.0, "Alg. 4.1: κ = 7 % after 40 h (§4.3.3, against VMCMC-VV)", 0.07, "="),
    ("4.8", "VMCMC-VV", 40.0, "VMCMC-VV: κ < 1 % after 40 h (§4.3.3)", 0.01, "<"),
    ("4.8", "VMCMC-NH-VV", 5.0, "VMCMC-NH-VV: κ < 1 % after 5 h (§4.3.3)", 0.01, "<"),
]


def verdict(value: float, rel: str, lo: float, hi: float) -> str:
    """Whether our interval [lo, hi] bears out the thesis' figure: for a value, whether it
    lies inside; for a bound ("κ < 1 %"), whether the whole interval lies below it (yes), on
    or above it (no), or spans it (open: these runs cannot tell)."""
    if rel == "=":
        return "yes" if lo <= value <= hi else "no"
    return "yes" if hi < value else "no" if lo >= value else "open: the interval spans it"


def thesis_rows(fig: Figure, study: StudySpec, table: dict) -> list[str]:
    """Thesis (as printed) | ours with its 95 % interval and run count | inside? — from the
    sweep's table (rcsim.sweep.aggregate), which holds every checkpoint's κ and interval."""
    key = f"kappa_at_xi_{study.xi:g}"
    rows = []
    for fig_key, name, hours, printed, value, rel in THESIS_POINTS:
        row = table.get(name)
        if fig_key != fig.key or row is None:
            continue
        h = np.array(row["hours"])
        j = int(np.argmin(abs(h - hours)))
        if abs(h[j] - hours) > 1e-3:  # the table's hours are rounded to 3 decimals
            rows.append(f"| {printed} | not at this size (checkpoints {h.tolist()} h) | – |")
            continue
        ours, (lo, hi) = row[key][j], row[f"{key}_ci95"][j]
        rows.append(
            f"| {printed} | {100 * ours:.2f} % [{100 * lo:.2f}, {100 * hi:.2f}] "
            f"({row['runs']} runs × {row['vehicles']}) | {verdict(value, rel, lo, hi)} |"
        )
    if not rows:
        return []
    head = ["| the thesis prints | ours [95 % interval] (runs × vehicles) "
            "| thesis inside? (a bound: ours below it?) |", "|---|---|---|"]  # fmt: skip
    return [*head, *rows, ""]


def resized(study: StudySpec, fig: Figure, size: str) -> StudySpec:
    """The study at the thesis' size (with the figure's full-size checkpoints), at the
    largest size run here, or reduced."""
    over = {"full": fig.full or {}, "largest": fig.largest, "reduced": fig.reduced}[size]
    return study.model_validate({**study.model_dump(), **over}) if over else study


def _curves(study, settings, runs, key, ax, title):
    for name in settings:
        r = runs[name]
        hours = (
            r["checkpoints"][0]
            * Setting(study, next(s for s in study.settings if s.name == name)).sampler_spec.period
            / 3600
        )
        if key == "tvd":
            y = np.maximum(r["tvd_final"].mean(axis=0), 1e-6)
            if "histograms" in r:  # Fig. 3.11's red lines: every run to the mean final
                mean = normalise(r["final"]).mean(axis=0)
                to_mean = tvd(r["histograms"], mean[None, None]).mean(axis=0)
                ax.loglog(
                    hours,
                    np.maximum(to_mean, 1e-6),
                    "--",
                    marker="s",
                    ms=3,
                    label=f"{name}, to the mean",
                )
            band = [bootstrap_interval(r["tvd_final"][:, j], seed=study.seed)
                    for j in range(r["tvd_final"].shape[1])]  # fmt: skip
        else:
            y = np.maximum(
                [kappa_at(r["kappa"][:, j], study.xi) for j in range(r["kappa"].shape[1])], 1e-5
            )
            band = [bootstrap_interval(r["kappa"][:, j], "kappa_at", study.xi, seed=study.seed)
                    for j in range(r["kappa"].shape[1])]  # fmt: skip
        lo, hi = np.maximum(np.array(band).T, 1e-6 if key == "tvd" else 1e-5)
        if key == "tvd":  # the last checkpoint is the final itself: TVD 0, off a log axis
            hours, y, lo, hi = hours[:-1], y[:-1], lo[:-1], hi[:-1]
        line = ax.loglog(hours, y, marker="o", ms=3, label=name)
        ax.fill_between(hours, lo, hi, color=line[0].get_color(), alpha=0.2, lw=0)
    ax.set(
        xlabel="mission time (h)",
        title=title,
        ylabel="mean TVD to the run's final" if key == "tvd" else f"κ at ξ = {study.xi:g}",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def plot_figure(fig: Figure, study: StudySpec, out: Path, img: Path) -> list[str]:
    runs = {s.name: load_runs(out / s.name, study.runs) for s in study.settings}
    names = [s.name for s in study.settings]
    groups = fig.groups or (tuple(names),)
    files = []
    for plot in fig.plots:
        if plot in ("tvd", "kappa"):
            f, axes = plt.subplots(1, len(groups), figsize=(5 * len(groups), 4), squeeze=False)
            for ax, group in zip(axes[0], groups, strict=True):
                _curves(study, group, runs, plot, ax, f"Fig. {fig.key}")
        elif plot == "map":
            f, axes = plt.subplots(1, len(names), figsize=(4 * len(names), 4), squeeze=False)
            for ax, name in zip(axes[0], names, strict=True):
                h = runs[name]["final"].astype(float)
                mean = (h / h.sum(axis=1, keepdims=True)).mean(axis=0)
                ax.imshow(
                    np.log10(mean.reshape(grid_shape(study.bins)).T + 1e-7),
                    origin="lower",
                    extent=study.domain.build().bounds,
                    cmap="viridis",
                )
                ax.set(title=name, xlabel="x (m)", ylabel="y (m)")
        elif plot in ("xi_time", "xi_vehicles"):
            f, ax = plt.subplots(figsize=(5, 4))
            grid = np.linspace(0, 1, 201)
            if plot == "xi_vehicles":  # ξ(κ) after 5 h (or the nearest checkpoint) per V
                for name in names:
                    r = runs[name]
                    hours = r["checkpoints"][0] * study.sampler.period / 3600
                    j = int(np.argmin(abs(hours - 5.0)))
                    ax.plot(grid, [success_rate(r["kappa"][:, j], g) for g in grid], label=name)
                ax.set_title(f"ξ(κ) after {hours[j]:g} h")
            else:  # ξ(κ) of 5 vehicles at each checkpoint
                r = runs["V_5"]
                hours = r["checkpoints"][0] * study.sampler.period / 3600
                for j, h in enumerate(hours):
                    ax.plot(
                        grid, [success_rate(r["kappa"][:, j], g) for g in grid], label=f"{h:g} h"
                    )
                ax.set_title("ξ(κ), 5 vehicles")
            ax.plot([0, 1], [0, 1], "k--", lw=0.8)
            ax.axhline(0.9, color="k", ls="-.", lw=0.8)
            ax.set(xlabel="κ", ylabel="ξ(κ)", xscale="log", xlim=(1e-4, 1))
            ax.legend(fontsize=7)
        f.tight_layout()
        path = img / f"fig_{fig.key.replace('.', '_')}_{plot}.png"
        f.savefig(path, dpi=110)
        plt.close(f)
        files.append(path.name)
    return files


def headline(study: StudySpec, table: dict) -> list[str]:
    """Per setting its size, final κ and, for a study with more than one checkpoint, the
    mean TVD to the run's final at the first (with one checkpoint it is 0 by definition);
    each figure with its 95 % bootstrap interval over runs — from the sweep's table."""
    key = f"kappa_at_xi_{study.xi:g}"
    several = any(len(row["hours"]) > 1 for row in table.values())
    rows = [
        "| setting | runs × vehicles | hours | κ at ξ = 90 % (final) [95 %] |"
        + (" mean TVD at the first checkpoint [95 %] |" if several else "")
        + " sample gain (VMCMC, Fig. 4.9) |",
        "|---|---|---|---|" + ("---|" if several else "") + "---|",
    ]
    for name, row in table.items():
        lo, hi = row[f"{key}_ci95"][-1]
        cells = [
            name,
            f"{row['runs']} × {row['vehicles']}",
            f"{row['hours'][-1]:g}",
            f"{row[key][-1]:.4f} [{lo:.4f}, {hi:.4f}]",
        ]
        if several:
            tlo, thi = row["mean_tvd_to_final_ci95"][0]
            cells.append(f"{row['mean_tvd_to_final'][0]:.3f} [{tlo:.3f}, {thi:.3f}]")
        gain = row["mean_sample_gain"]
        cells.append("–" if gain is None else f"{gain:.1f}")
        rows.append("| " + " | ".join(cells) + " |")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--full",
        nargs="*",
        metavar="KEY",
        help="the thesis' run counts and times: every figure, or these (the rest reduced)",
    )
    parser.add_argument(
        "--largest",
        nargs="*",
        default=[],
        metavar="KEY",
        help="these figures at the largest size run on 2 cores (3.11, 3.12, 4.6, 4.10)",
    )
    parser.add_argument(
        "--only",
        nargs="*",
        help="figure keys, e.g. 3.14 4.4: their sections replaced, the others kept as they are",
    )
    parser.add_argument("--runs-dir", default=str(ROOT / "runs" / "reproduce"))
    args = parser.parse_args()
    have = [f.key for f in FIGURES if f.largest is not None]
    for key in args.largest:
        if key not in have:
            parser.error(f"--largest: Fig. {key} has no largest size (these do: {have})")
    docs = ROOT / "docs" / "reproduction"
    img = docs / "img"
    img.mkdir(parents=True, exist_ok=True)
    sections: dict[str, list[str]] = {}
    sizes: dict[str, str] = {}
    for fig in FIGURES:
        if args.only and fig.key not in args.only:
            continue
        full = args.full is not None and (not args.full or fig.key in args.full)
        size = "largest" if fig.key in args.largest else "full" if full else "reduced"
        thesis = load_study(fig.study)
        study = resized(thesis, fig, size)
        out = Path(args.runs_dir) / size / fig.study
        summary = run_study(study, out, log=lambda m: None)
        cold = summary["compute"]  # what computing the runs cost, however often resumed
        files = plot_figure(fig, study, out, img)
        print(f"Fig. {fig.key}: {cold['seconds']:.0f} s for {cold['runs_computed']} runs")
        label = LABEL.get(size) or LARGEST.format(study.runs, thesis.runs)
        steps = sum(
            row["runs"] * row["vehicles"] * Setting(study, spec).steps
            for spec in study.settings
            for row in [summary["settings"].get(spec.name)]
            if row
        )
        sizes[fig.key] = size
        sections[fig.key] = [
            f"## Fig. {fig.key} — `scenarios/{fig.study}.yaml` ({label})",
            "",
            f"**Thesis:** {fig.reading}",
            "",
            f"Computed cold in {cold['seconds']:.0f} s on {cold.get('cpus', '?')} cores "
            f"({cold['runs_computed']} runs; the study is {steps / 1e6:.0f} M vehicle-steps).",
            "",
            *thesis_rows(fig, study, summary["settings"]),
            *headline(study, summary["settings"]),
            "",
            *kappa_table(study, summary["settings"]),
            "",
            *[f"![Fig. {fig.key}](img/{f})" for f in files],
            "",
        ]
    doc = docs / "mcmc.md"
    if args.only and doc.exists():  # the other figures' sections as they were made
        for key, (size, lines) in read_sections(doc.read_text()).items():
            if key not in sections:
                sections[key], sizes[key] = lines, size
    order = [f.key for f in FIGURES if f.key in sections]
    full = [k for k in order if sizes[k] == "full"]
    largest = [k for k in order if sizes[k] == "largest"]
    text = [
        "# Reproduction of the MCMC studies (thesis Ch. 3–4)",
        "",
        "Made by `tools/reproduce_mcmc.py"
        + ("" if not full else " --full " + " ".join(full))
        + ("" if not largest else " --largest " + " ".join(largest))
        + "`. Reduced runs use fewer runs and shorter missions than the thesis (each "
        "section says which); `--full` runs the thesis' sizes; `--largest` the studies too "
        "big for 2 cores (hours to days; docs/mcmc.md gives their Ray recipe) with fewer "
        "runs at the thesis' mission time, 10–25 minutes each here. VMCMC (Figs. 4.8–4.10) "
        "runs on the tiled regression (docs/mcmc.md). Every κ and TVD figure carries its "
        "95 % percentile-bootstrap interval over runs, as `value [low, high]` and as bands "
        "in the plots; the per-checkpoint table lists every checkpoint; the timings are "
        "those of computing the runs (cold), kept with the runs when a sweep resumes. Where "
        "the thesis prints a number in its text, it is set beside ours with the interval "
        "and the run count behind it.",
        "",
        *[line for key in order for line in sections[key]],
    ]
    doc.write_text("\n".join(text) + "\n")
    print(f"wrote {doc}")


LABEL = {"full": "full size", "reduced": "reduced"}  # a section's size, as its title says it
LARGEST = "the largest run here: {} runs of the thesis' {}"
TITLE = re.compile(r"## Fig\. (\S+) — .*\((.*)\)$")


def read_sections(text: str) -> dict[str, tuple[str, list[str]]]:
    """A reproduction's sections by figure key: (size, lines), the size read from the title
    (`full size`, `reduced`, `the largest run here: …`)."""
    out: dict[str, tuple[str, list[str]]] = {}
    key = None
    for line in text.splitlines():
        title = TITLE.match(line)
        if title:
            key, label = title.groups()
            size = {v: k for k, v in LABEL.items()}.get(label, "largest")
            out[key] = (size, [])
        if key is not None:
            out[key][1].append(line)
    return out


if __name__ == "__main__":
    main()
