"""The robot bed's MCMC runs beside their idealised twin (thesis §4.5.3, Figs. 4.14–4.15).

A comparison file (`testbed: robot_mcmc`) names a robot-bed scenario with `planner: mcmc`
and how many runs of it to make. `rcsim sweep` then

1. runs the bed scenario for seeds s … s + runs − 1 through the scenario sweep (this
   machine's cores, or Ray; resumable: a run on disk is not run again);
2. runs the twin — the same sampler, field, domain and histogram on point vehicles with
   r_D = 5 cm, through the MCMC engine: one long run of 7 vehicles × 4218 steps (Fig. 4.14
   left) and `twin_runs` runs as long as the bed's;
3. writes comparison.md / comparison.json and the figures: the 24 × 17 histograms (bed
   summed over its runs, as the thesis' right panel), ξ(κ) at 5/10/20/30 min, κ at ξ = 95 %
   over time.

The thesis' 11 hardware runs stop at different times (battery), so its ξ(κ) at a time is
over {11, 10, 7, 5, 5, 3, 1} runs at [5, 10, 15, 20, 25, 30, 40] min; here every run lasts
the full duration, and the table says how many runs each figure has.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.metrics import bootstrap_interval, kappa_at, success_rate
from rcsim.config import load_scenario
from rcsim.config.base import (
    PositiveFloat,
    ScenarioError,
    Seed,
    Strict,
    read_yaml,
    validate,
)
from rcsim.engines import ProcessEngine
from rcsim.world import platform_geometry

# §4.5.3: hardware runs available at each time (min → runs).
THESIS_OBSERVATIONS = {5: 11, 10: 10, 15: 7, 20: 5, 25: 5, 30: 3, 40: 1}


class ComparisonSpec(Strict):
    testbed: Literal["robot_mcmc"]
    name: str
    description: str = ""
    scenario: str = "epuck_mcmc"  # a robot-bed scenario with planner: mcmc
    seed: Seed = 0
    runs: Annotated[int, Field(ge=1)] = 11  # the thesis' hardware runs
    duration: PositiveFloat | None = None  # s per bed run; default: the scenario's
    twin_runs: Annotated[int, Field(ge=1)] = 200
    twin_long_steps: Annotated[int, Field(ge=1)] = 4218  # Fig. 4.14 left, per vehicle
    minutes: list[PositiveFloat] = [5.0, 10.0, 20.0, 30.0]  # Fig. 4.15 left
    # The bed runs' imperfections (None: the scenario's own); the twin has none.
    realism: Literal["ideal", "lab"] | None = None


def load_comparison(name_or_path: str | Path, overrides: dict | None = None) -> ComparisonSpec:
    path, data = read_yaml(name_or_path, overrides)
    spec = validate(ComparisonSpec, data, str(path))
    bed = load_scenario(spec.scenario, {"realism": spec.realism})
    if bed.testbed != "robot" or bed.planner != "mcmc" or bed.field is None:
        raise ScenarioError(f"{path}: scenario: {spec.scenario!r} is not a robot-bed MCMC run")
    duration = spec.duration or bed.duration
    if max(spec.minutes) * 60.0 > duration + 1e-9:
        raise ScenarioError(
            f"{path}: minutes: {max(spec.minutes)} min is beyond the runs' {duration:.0f} s"
        )
    return spec


def twin(spec: ComparisonSpec, log=print) -> dict:
    """The point-vehicle twin through the engine: its long histogram and κ per minute."""
    from rcsim.beds.robot.field import bed_field, bed_sampler

    bed = load_scenario(spec.scenario)
    m, fs, period = bed.mcmc, bed.field, bed.navigation.T_nav
    bounds = platform_geometry().search_bounds
    sampler = bed_sampler(m, period, bounds)

    def field_of_run(rg):  # fixed sources, or random ones from the run's own stream
        return bed_field(fs, bounds, rg)

    n = bed.robots.count
    started = time.perf_counter()
    long = simulate(
        sampler, field_of_run, [0], Mission(n, spec.twin_long_steps, spec.seed, fs.sensor_sigma,
                                            tuple(fs.bins))
    )[0]  # fmt: skip
    duration = spec.duration or bed.duration
    minutes = np.arange(1, int(duration // 60) + 1)
    cps = np.floor(minutes * 60.0 / period + 1e-9).astype(np.int64)
    per_minute = {}
    for key, grid in (("kappa_per_minute", fs.kappa_bins), ("kappa_fine_per_minute", fs.bins)):
        runs = simulate(
            sampler,
            field_of_run,
            list(range(spec.twin_runs)),
            Mission(n, int(cps[-1]), spec.seed, fs.sensor_sigma, tuple(grid), cps),
        )
        per_minute[key] = np.array([r.kappa for r in runs]).tolist()  # (runs, minutes)
    log(f"twin: {spec.twin_runs} runs + 1 long run in {time.perf_counter() - started:.1f} s")
    return {
        "long_histogram": long.final.tolist(),
        "long_kappa_fine": float(long.kappa[-1]),
        **per_minute,
        "wall_time_s": round(time.perf_counter() - started, 2),
    }


def bed_runs(spec: ComparisonSpec, out: Path, engine=None, log=print) -> list[dict]:
    """The bed's runs through the scenario sweep (resumable), their summaries."""
    from rcsim.scenario_sweep import run_one, sweep_scenario

    grid = {} if spec.realism is None else {"realism": [spec.realism]}
    sweep_scenario(
        spec.scenario,
        out / "bed",
        spec.runs,
        spec.seed,
        spec.duration,
        grid,
        engine or ProcessEngine(run_one),
        log,
    )
    setting = "base" if spec.realism is None else f"realism={spec.realism}"
    files = [out / "bed" / setting / f"seed_{spec.seed + k}.json" for k in range(spec.runs)]
    return [json.loads(f.read_text()) for f in files]


def xi_curve(kappas: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """ξ(κ) on κ levels a bin apart (Fig. 4.15 left)."""
    levels = np.arange(0.0, 1.0 + resolution / 2, resolution)
    return levels, np.array([success_rate(kappas, lv) for lv in levels])


def compare(spec: ComparisonSpec, out: Path, engine=None, log=print) -> dict:
    """Bed runs, twin, and the side-by-side: comparison.json, comparison.md, figures."""
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    bed_summaries = bed_runs(spec, out, engine, log)
    done = [s for s in bed_summaries if s["status"] == "completed"]
    tw = twin(spec, log)
    bed = load_scenario(spec.scenario, {"realism": spec.realism})
    bins, xi = tuple(bed.field.bins), bed.field.xi
    coarse = tuple(bed.field.kappa_bins)
    tables = {}
    for key in ("kappa_per_minute", "kappa_fine_per_minute"):
        bed_k = np.array([s["field"][key] for s in done]) if done else np.zeros((0, 0))
        tables[key] = (bed_k, np.array(tw[key]), rows_of(spec, bed_k, np.array(tw[key]), xi))
    bed_k, twin_k, rows = tables["kappa_per_minute"]
    hist_bed = np.sum([s["field"]["histogram"]["counts"] for s in done], axis=0) if done else None
    contacts = [s["robot_contacts"] for s in done]
    gaps = [s["separation"]["min_seen_cm"] for s in done]
    result = {
        "comparison": spec.name,
        "scenario": spec.scenario,
        "realism": spec.realism or bed.realism,
        "bed_runs": len(bed_summaries),
        "bed_completed": len(done),
        "bed_robot_contacts": int(np.sum(contacts)) if contacts else None,
        "bed_min_separation_cm": float(np.min(gaps)) if gaps else None,
        "bed_forced_turns": int(np.sum([s["mcmc"]["forced_turns_near_robots"] for s in done])),
        "bed_cornered": int(np.sum([s["mcmc"]["cornered"] for s in done])),
        "bed_real_time_factor": [s["timing"]["real_time_factor"] for s in done],
        "bed_samples": int(hist_bed.sum()) if hist_bed is not None else 0,
        "twin_runs": spec.twin_runs,
        "twin_long_samples": int(np.sum(tw["long_histogram"])),
        "twin_long_kappa_fine": tw["long_kappa_fine"],
        "bed_summed_kappa_fine": None,
        "kappa_bins": list(coarse),
        "rows": rows,
        "bins": list(bins),
        "rows_fine": tables["kappa_fine_per_minute"][2],
        "xi": xi,
        "wall_time_s": None,
    }
    # a bed run's own maxima where there is one (a field of random sources is its run's)
    maxima = np.asarray(done[0]["field"]["maxima_m"] if done else bed_maxima(bed))
    hist_twin = np.asarray(tw["long_histogram"])
    result["area_share_near"] = float(np.mean(near_bins(maxima, bins)))
    result["near_radius_cm"] = 100 * NEAR
    result["twin_maximiser_rank_fine"] = maximiser_rank(hist_twin, maxima, bins)
    result["twin_share_near"] = near_share(hist_twin, maxima, bins)
    if hist_bed is not None:
        from controllers.mcmc.metrics import bin_index, kappa_tied

        target = bin_index(maxima, platform_geometry().search_bounds, bins)
        result["bed_summed_kappa_fine"] = float(
            kappa_tied(hist_bed, target, 1.0, float(len(hist_bed)), np.ones(len(hist_bed), bool))
        )
        result["bed_maximiser_rank_fine"] = maximiser_rank(hist_bed, maxima, bins)
        result["bed_share_near"] = near_share(hist_bed, maxima, bins)
    result["wall_time_s"] = round(time.perf_counter() - started, 1)
    (out / "comparison.json").write_text(
        json.dumps({**result, "bed_histogram": None if hist_bed is None else hist_bed.tolist(),
                    "twin_long_histogram": tw["long_histogram"]}, indent=1) + "\n"
    )  # fmt: skip
    write_figures(
        spec, out, bins, coarse, xi, hist_bed, np.array(tw["long_histogram"]), bed_k, twin_k
    )
    write_markdown(result, out / "comparison.md")
    return result


NEAR = 0.30  # m: the neighbourhood of a maximiser whose share of the samples is reported


def bed_maxima(scenario) -> list:
    """The scenario's tied maxima (controllers/mcmc/fields.py), largest first (m)."""
    from rcsim.beds.robot.field import bed_field

    return bed_field(scenario.field, platform_geometry().search_bounds,
                     np.random.default_rng(scenario.seed)).maxima()  # fmt: skip


def _centres(bins) -> np.ndarray:
    """The bins' centres (m), in the histograms' order (x-major, as bin_index)."""
    xmin, xmax, ymin, ymax = platform_geometry().search_bounds
    cx = xmin + (np.arange(bins[0]) + 0.5) * (xmax - xmin) / bins[0]
    cy = ymin + (np.arange(bins[1]) + 0.5) * (ymax - ymin) / bins[1]
    return np.stack(np.meshgrid(cx, cy, indexing="ij"), axis=-1).reshape(-1, 2)


def near_bins(maxima: np.ndarray, bins, radius: float = NEAR) -> np.ndarray:
    """The bins whose centres lie within `radius` of any of the maxima."""
    c = _centres(bins)
    d = np.hypot(c[:, None, 0] - maxima[None, :, 0], c[:, None, 1] - maxima[None, :, 1])
    return d.min(axis=1) <= radius


def near_share(hist: np.ndarray, maxima: np.ndarray, bins) -> float:
    """The share of the samples within NEAR of a maximiser (the area's: `near_bins`' mean)."""
    h = np.asarray(hist, dtype=float)
    return float(h[near_bins(maxima, bins)].sum() / max(h.sum(), 1.0))


def maximiser_rank(hist: np.ndarray, maxima: np.ndarray, bins) -> int:
    """Where the best-placed maximiser's bin stands among the histogram's bins by count:
    1 + the bins holding more samples (1: the histogram's peak is a maximiser's bin)."""
    from controllers.mcmc.metrics import bin_index

    h = np.asarray(hist)
    best = h[bin_index(maxima, platform_geometry().search_bounds, bins)].max()
    return 1 + int(np.sum(h > best))


def rows_of(spec: ComparisonSpec, bed_k: np.ndarray, twin_k: np.ndarray, xi: float) -> list:
    """Per time of Fig. 4.15: κ at ξ, ξ(5 %), ξ(10 %) and the median κ of the bed's runs, the
    twin's, and the twin's first as many runs as the bed has."""
    rows = []
    for minutes in spec.minutes:
        j = int(minutes) - 1
        row = {"minutes": minutes, "thesis_runs": THESIS_OBSERVATIONS.get(int(minutes))}
        for name, k in (("bed", bed_k), ("twin", twin_k), ("twin_same_count", twin_k[: spec.runs])):
            if k.size and j < k.shape[1]:
                row[name] = {
                    "runs": int(k.shape[0]),
                    "kappa_at_xi": kappa_at(k[:, j], xi),
                    "xi_at_kappa_5pct": success_rate(k[:, j], 0.05),
                    "xi_at_kappa_10pct": success_rate(k[:, j], 0.10),
                    "median_kappa": float(np.median(k[:, j])),
                    # 95 % percentile-bootstrap intervals over runs (metrics.bootstrap_interval)
                    "median_kappa_interval": bootstrap_interval(
                        k[:, j], "kappa_at", 0.5, seed=spec.seed
                    ),
                    "xi_at_kappa_5pct_interval": bootstrap_interval(
                        (k[:, j] <= 0.05).astype(float), seed=spec.seed
                    ),
                }
        rows.append(row)
    return rows


def write_figures(spec, out: Path, bins, coarse, xi, hist_bed, hist_twin, bed_k, twin_k) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bounds = platform_geometry().search_bounds
    extent = [100 * (b - bounds[0 if i < 2 else 2]) for i, b in enumerate(bounds)]
    panels = [("twin: 7 point vehicles", hist_twin)]
    if hist_bed is not None:
        panels.append((f"bed: {spec.runs} runs × 7 robots", hist_bed))
    f, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8), squeeze=False)
    for ax, (title, h) in zip(axes[0], panels, strict=True):
        p = np.asarray(h, float).reshape(bins) / max(np.sum(h), 1)
        im = ax.imshow(100 * p.T, origin="lower", extent=extent, cmap="viridis")
        ax.set(title=f"{title} ({int(np.sum(h))} samples)", xlabel="x (cm)", ylabel="y (cm)")
        f.colorbar(im, ax=ax, label="% of samples")
    f.tight_layout()
    f.savefig(out / "fig_4_14.png", dpi=110)
    plt.close(f)
    f, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    res = 1.0 / (coarse[0] * coarse[1])
    for minutes in spec.minutes:
        j = int(minutes) - 1
        for k, style, who in ((bed_k, "-", "bed"), (twin_k, ":", "twin")):
            if k.size and j < k.shape[1]:
                lv, rate = xi_curve(k[:, j], res)
                a1.step(100 * lv, 100 * rate, style, where="post", label=f"{who} {minutes:g} min")
    a1.plot([0, 100], [0, 100], "k--", lw=0.8)
    a1.axhline(100 * xi, color="k", ls="-.", lw=0.8)
    a1.set(xlabel="κ (%)", ylabel="ξ(κ) (%)", xlim=(0, 60),
           title=f"Fig. 4.15 left (κ on {coarse[0]} × {coarse[1]} bins)")  # fmt: skip
    a1.legend(fontsize=7)
    for k, style, who in ((bed_k, "o-", f"bed ({len(bed_k)} runs)"),
                          (twin_k, ".:", f"twin ({len(twin_k)} runs)")):  # fmt: skip
        if k.size:
            t = np.arange(1, k.shape[1] + 1)
            a2.plot(t, [100 * kappa_at(k[:, j], xi) for j in range(k.shape[1])], style,
                    label=who)  # fmt: skip
    a2.set(xlabel="time (min)", ylabel=f"κ at ξ = {100 * xi:g} % (%)", title="Fig. 4.15 right")
    a2.legend()
    f.tight_layout()
    f.savefig(out / "fig_4_15.png", dpi=110)
    plt.close(f)


def write_markdown(r: dict, path: Path) -> None:
    pct = lambda v: "–" if v is None else f"{100 * v:.1f} %"  # noqa: E731

    def with_ci(row: dict, key: str) -> str:
        if row.get(key) is None:
            return "–"
        lo, hi = row[f"{key}_interval"]
        return f"{pct(row[key])} [{100 * lo:.0f}, {100 * hi:.0f}]"

    q = f"κ@ξ{100 * r['xi']:g}"
    kb, fb = r["kappa_bins"], r["bins"]
    lines = [
        f"# {r['comparison']}: {r['scenario']} on the bed beside its point-vehicle twin",
        "",
        f"Bed: {r['bed_completed']}/{r['bed_runs']} runs completed, {r['bed_samples']} samples; "
        f"robot contacts {r['bed_robot_contacts']}, closest centres "
        f"{r['bed_min_separation_cm']} cm, forced turns {r['bed_forced_turns']}, cornered "
        f"{r['bed_cornered']}. Twin: {r['twin_runs']} runs, and one long run of "
        f"{r['twin_long_samples']} samples (κ on {fb[0]} × {fb[1]} bins "
        f"{pct(r['twin_long_kappa_fine'])}; the bed's summed histogram: "
        f"{pct(r['bed_summed_kappa_fine'])}).",
        "",
        f"The maximiser's bin ranks {r.get('bed_maximiser_rank_fine', '–')} among the bed's "
        f"summed {fb[0]} × {fb[1]} bins by count ({r['twin_maximiser_rank_fine']} in the twin's "
        f"long run); within {r['near_radius_cm']:g} cm of a maximiser lie "
        f"{pct(r.get('bed_share_near'))} of the bed's samples and {pct(r['twin_share_near'])} of "
        f"the twin's, on {pct(r['area_share_near'])} of the area.",
    ]
    for title, rows in (
        (f"κ on {kb[0]} × {kb[1]} bins (1 bin = {100 / (kb[0] * kb[1]):.1f} % of X, "
         "Fig. 4.15's resolution)", r["rows"]),
        (f"κ on {fb[0]} × {fb[1]} bins (1 bin = {100 / (fb[0] * fb[1]):.2f} % of X, "
         "Fig. 4.14's grid)", r["rows_fine"]),
    ):  # fmt: skip
        lines += [
            "",
            f"## {title}",
            "",
            f"| min | thesis runs | bed runs | bed {q} | bed ξ(5 %) [95 %] | bed ξ(10 %) | "
            f"bed median κ [95 %] | twin {q} | twin ξ(5 %) [95 %] | twin ξ(10 %) | "
            f"twin median κ [95 %] | twin {q}, first runs as many as the bed's |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for row in rows:
            b, t, t11 = row.get("bed", {}), row.get("twin", {}), row.get("twin_same_count", {})
            lines.append(
                f"| {row['minutes']:g} | {row['thesis_runs']} | {b.get('runs', '–')} | "
                f"{pct(b.get('kappa_at_xi'))} | {with_ci(b, 'xi_at_kappa_5pct')} | "
                f"{pct(b.get('xi_at_kappa_10pct'))} | {with_ci(b, 'median_kappa')} | "
                f"{pct(t.get('kappa_at_xi'))} | {with_ci(t, 'xi_at_kappa_5pct')} | "
                f"{pct(t.get('xi_at_kappa_10pct'))} | {with_ci(t, 'median_kappa')} | "
                f"{pct(t11.get('kappa_at_xi'))} |"
            )
    lines += ["", "Figures: fig_4_14.png (histograms), fig_4_15.png (ξ(κ), κ at ξ over time).", ""]
    path.write_text("\n".join(lines))
