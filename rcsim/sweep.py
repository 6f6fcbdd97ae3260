"""Run a study (rcsim/study.py): settings × runs, results written per run as they finish.

An interrupted sweep resumes where it stopped (finished runs are files, and are not
recomputed); a run that fails is reported with its setting, index and seed in
`failures.json` and does not sink the rest. Runs are independent and seeded by their
index (controllers/mcmc/streams.py), so any split over batches, processes or machines
gives the same numbers. Engines: `local` (this machine: the kernel spreads a batch over
the cores) and `ray` (a Ray cluster, or a local Ray instance; the optional extra
`rcsim[ray]`): a user who outgrows one machine adds machines, not code.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from controllers.mcmc.engine import Mission, simulate
from controllers.mcmc.metrics import bootstrap_interval, grid_shape, kappa_at, normalise, tvd
from controllers.mcmc.streams import run_generator
from rcsim.config import ScenarioError
from rcsim.engines import LocalEngine
from rcsim.study import Setting, StudySpec

RUN_FILE = "run_{:05d}.npz"


def _write_run(folder: Path, r, keep_histograms: bool = False) -> None:
    tmp = folder / f".tmp_{r.run:05d}.npz"
    extra = {"histograms": r.histograms.astype(np.uint32)} if keep_histograms else {}
    np.savez_compressed(
        tmp,
        **extra,
        run=r.run,
        maximiser=r.maximiser,
        checkpoints=r.checkpoints,
        kappa=r.kappa,
        tvd_final=r.tvd_final,
        sample_gain=r.sample_gain,
        final=r.final.astype(np.uint32 if r.final.max() < 2**32 else np.int64),
    )
    tmp.rename(folder / RUN_FILE.format(r.run))  # atomic: a file is a finished run


def compute_batch(study_json: dict, setting_name: str, runs: list[int]) -> tuple[list, list]:
    """Compute runs of one setting: (results, failures). Pure, so any engine can run it.

    A batch that fails is split into single runs, so one bad run is reported alone.
    """
    study = StudySpec.model_validate_json(json.dumps(study_json))
    spec = next(s for s in study.settings if s.name == setting_name)
    return _compute(Setting(study, spec), runs, study.seed)


def _compute(setting: Setting, runs: list[int], seed: int) -> tuple[list, list]:
    try:
        if setting.sampler_spec.virtual is not None:
            return _virtual_runs(setting, runs, seed), []
        results = simulate(setting.sampler, setting.field_of_run, runs, setting.mission(seed))
        return results, []
    except Exception as e:
        if len(runs) == 1:
            return [], [
                {
                    "setting": setting.name,
                    "run": runs[0],
                    "seed": seed,
                    "error": f"{type(e).__name__}: {e}",
                }
            ]
    results, failures = [], []
    for r in runs:
        res, fail = _compute(setting, [r], seed)
        results += res
        failures += fail
    return results, failures


def _virtual_runs(setting: Setting, runs: list[int], seed: int) -> list:
    """VMCMC runs, two at a time: the compiled loop releases the GIL."""
    from concurrent.futures import ThreadPoolExecutor

    from controllers.mcmc.engine import run_results
    from controllers.mcmc.local_regression import tile_layout
    from controllers.mcmc.regression import RBFBasis, grid_centres
    from controllers.mcmc.vmcmc import VirtualParams, simulate_vmcmc, simulate_vmcmc_fast

    v, st = setting.sampler_spec.virtual, setting.study
    vp = VirtualParams(v.sigma_z, v.sigma_eta, v.e_conf, v.l_max)
    mission, fields = setting.mission(seed), setting.field_of_run
    if v.exact:
        basis = RBFBasis(grid_centres(setting.domain, v.bases), v.sigma_b)
        one = lambda r: simulate_vmcmc(setting.sampler, basis, vp, fields, r, mission)  # noqa: E731
    else:
        layout = tile_layout(setting.domain, v.bases, v.sigma_b, v.tile, v.margin)
        one = lambda r: simulate_vmcmc_fast(setting.sampler, layout, vp, fields, r, mission)  # noqa: E731
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        done = list(pool.map(one, runs))
    out = run_results(
        runs,
        [res.maxima for res in done],
        done[0].checkpoints,
        np.stack([res.histograms for res in done], axis=1),
        setting.domain,
        st.bins,
        setting.steps,
        setting.vehicles,
    )
    for rr, res in zip(out, done, strict=True):
        rr.sample_gain = res.sample_gain
    return out


def run_study(study: StudySpec, out: Path, batch: int = 50, log=print, engine=None) -> dict:
    """Run every setting's missing runs, then aggregate. Returns the summary."""
    engine = engine or LocalEngine(compute_batch)
    out.mkdir(parents=True, exist_ok=True)
    study_json = study.model_dump(mode="json")
    _check_resumable(out / "study.json", study_json)
    (out / "study.json").write_text(json.dumps(study_json, indent=2))
    failures: list[dict] = []
    started = time.perf_counter()
    tasks = []
    for spec in study.settings:
        folder = out / spec.name
        folder.mkdir(exist_ok=True)
        todo = [r for r in range(study.runs) if not (folder / RUN_FILE.format(r)).exists()]
        if len(todo) < study.runs:
            log(f"{spec.name}: {study.runs - len(todo)} runs done before, {len(todo)} to go")
        tasks += [(study_json, spec.name, todo[i : i + batch]) for i in range(0, len(todo), batch)]
    for n, ((_, name, runs), (results, fails)) in enumerate(engine.map(tasks), start=1):
        for r in results:  # written as each batch finishes: an interruption loses one batch
            _write_run(out / name, r, study.tvd_to_mean)
        failures += fails
        log(
            f"{name}: runs {runs[0]}-{runs[-1]} done ({n}/{len(tasks)} batches, "
            f"{time.perf_counter() - started:.1f} s)"
        )
    (out / "failures.json").write_text(json.dumps(failures, indent=2) + "\n")
    computed = sum(len(runs) for _, _, runs in tasks)
    cold = _cold_timing(out, computed, time.perf_counter() - started)
    summary = aggregate(study, out)
    summary["failures"] = len(failures)
    summary["wall_time_s"] = round(time.perf_counter() - started, 2)
    summary["compute"] = cold
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _check_resumable(path: Path, study_json: dict) -> None:
    """A folder resumes only the study it holds: its finished runs were computed with that
    study's checkpoints, grid, settings and seed. More runs (`runs`) may be asked for."""
    if not path.exists():
        return
    try:
        before = json.loads(path.read_text())
    except (OSError, ValueError):
        raise ScenarioError(f"--out: {str(path)!r} is unreadable; use a new folder") from None
    changed = sorted(
        k for k in set(before) | set(study_json)
        if k not in ("runs", "description") and before.get(k) != study_json.get(k)
    )  # fmt: skip
    if changed:
        raise ScenarioError(
            f"--out: {str(path.parent)!r} holds runs of a different study "
            f"({', '.join(changed)} changed); use a new folder to run this one"
        )


def _cold_timing(out: Path, computed: int, seconds: float) -> dict:
    """The wall time spent computing the study's runs, summed over the calls that computed
    some (timing.json): a resumed or cached sweep still reports what its runs cost."""
    path = out / "timing.json"
    t = json.loads(path.read_text()) if path.exists() else {"runs_computed": 0, "seconds": 0.0}
    if computed:
        t = {"runs_computed": t["runs_computed"] + computed,
             "seconds": round(t["seconds"] + seconds, 2), "cpus": os.cpu_count()}  # fmt: skip
        path.write_text(json.dumps(t, indent=2) + "\n")
    return t


def load_runs(folder: Path, runs: int | None = None) -> dict[str, np.ndarray]:
    """The runs on disk in a setting's folder; with `runs`, only runs 0 … runs − 1 (a folder
    that once held a larger study keeps its extra runs, which are not this study's)."""
    files = sorted(folder.glob("run_*.npz"))
    if runs is not None:
        files = [f for f in files if int(f.stem.split("_")[1]) < runs]
    if not files:
        return {}
    data = [np.load(f) for f in files]
    out = {
        k: np.stack([d[k] for d in data])
        for k in ("run", "kappa", "tvd_final", "final", "checkpoints")
    }
    if all("histograms" in d.files for d in data):
        out["histograms"] = np.stack([d["histograms"] for d in data])
    # Files from before VMCMC have no sample gain.
    out["sample_gain"] = np.array(
        [float(d["sample_gain"]) if "sample_gain" in d.files else np.nan for d in data]
    )
    return out


def aggregate(study: StudySpec, out: Path) -> dict:
    """Headline numbers per setting: κ at ξ, mean TVD to the final, over mission time."""
    table = {}
    for spec in study.settings:
        setting = Setting(study, spec)
        runs = load_runs(out / setting.name, study.runs)
        if not runs:
            continue
        hours = (runs["checkpoints"][0] * setting.sampler_spec.period / 3600.0).tolist()
        kap = runs["kappa"]
        cps = range(kap.shape[1])
        table[setting.name] = {
            "runs": len(runs["run"]),
            "vehicles": setting.vehicles,
            "hours": [round(h, 3) for h in hours],
            f"kappa_at_xi_{study.xi:g}": [round(kappa_at(kap[:, j], study.xi), 6) for j in cps],
            # 95 % percentile-bootstrap intervals over runs (metrics.bootstrap_interval)
            f"kappa_at_xi_{study.xi:g}_ci95": [
                _rounded(bootstrap_interval(kap[:, j], "kappa_at", study.xi, seed=study.seed))
                for j in cps
            ],
            "mean_tvd_to_final_ci95": [
                _rounded(bootstrap_interval(runs["tvd_final"][:, j], seed=study.seed)) for j in cps
            ],
            "mean_sample_gain": (
                None
                if np.isnan(runs["sample_gain"]).all()
                else round(float(np.nanmean(runs["sample_gain"])), 4)
            ),
            "mean_tvd_to_final": [round(float(v), 6) for v in runs["tvd_final"].mean(axis=0)],
        }
        if "histograms" in runs:  # TVD of each run, at each checkpoint, to the mean final
            mean = normalise(runs["final"]).mean(axis=0)
            to_mean = tvd(runs["histograms"], mean[None, None])
            table[setting.name]["mean_tvd_to_mean"] = [
                round(float(v), 6) for v in to_mean.mean(axis=0)
            ]
    write_table(study, table, out)
    plot(study, table, out)
    return {"study": study.name, "seed": study.seed, "settings": table}


def _rounded(interval: tuple[float, float]) -> list[float]:
    return [round(interval[0], 6), round(interval[1], 6)]


def write_table(study: StudySpec, table: dict, out: Path) -> None:
    """κ at ξ per setting at every checkpoint, each with its 95 % bootstrap interval."""
    (out / "table.md").write_text("\n".join(kappa_table(study, table)) + "\n")


def kappa_table(study: StudySpec, table: dict) -> list[str]:
    """Markdown rows: κ at ξ [95 % interval] per setting and checkpoint."""
    key = f"kappa_at_xi_{study.xi:g}"
    if not table:
        return [f"# {study.name}: no runs"]
    hours = next(iter(table.values()))["hours"]
    lines = [
        f"κ at ξ = {study.xi:g} (fraction of X searched before the maximum is found by "
        f"{100 * study.xi:g} % of the runs) [95 % bootstrap interval over runs]",
        "",
        "| setting | runs | " + " | ".join(f"{h:g} h" for h in hours) + " |",
        "|---|---|" + "---|" * len(hours),
    ]
    for name, row in table.items():
        cells = [f"{v:.4f} [{lo:.4f}, {hi:.4f}]"
                 for v, (lo, hi) in zip(row[key], row[f"{key}_ci95"], strict=True)]  # fmt: skip
        lines.append(f"| {name} | {row['runs']} | " + " | ".join(cells) + " |")
    return lines


def plot(study: StudySpec, table: dict, out: Path) -> None:
    """κ at ξ and the mean TVD over mission time, one line per setting (PNG)."""
    if not table:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = f"kappa_at_xi_{study.xi:g}"
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for name, row in table.items():  # each line with its 95 % bootstrap band
        for ax, k in ((a, "mean_tvd_to_final"), (b, key)):
            line = ax.loglog(row["hours"], np.maximum(row[k], 1e-6), marker="o", label=name)
            lo, hi = np.maximum(np.array(row[f"{k}_ci95"]).T, 1e-6)
            ax.fill_between(row["hours"], lo, hi, color=line[0].get_color(), alpha=0.2)
    a.set(xlabel="mission time (h)", ylabel="mean TVD to the run's final", title=study.name)
    b.set(xlabel="mission time (h)", ylabel=f"κ at ξ = {study.xi:g}")
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "curves.png", dpi=120)
    plt.close(fig)


FLIP_Y = np.array([1.0, -1.0])  # (x, y) → (x, −y): north up in a 2-D view (y down)


def study_blueprint(names: list[str]):
    """A tab per setting: its run 0's chains and paths on the field (x east, y north), and
    the run's final histogram."""
    import rerun.blueprint as rrb

    tabs = [
        rrb.Horizontal(
            rrb.Spatial2DView(
                origin=name,
                name=f"{name}: run 0 on the field",
                contents=[f"{name}/field", f"{name}/chains", f"{name}/paths/**"],
            ),
            rrb.Spatial2DView(origin=f"{name}/histogram", name=f"{name}: histogram"),
            name=name,
        )
        for name in names
    ]
    return rrb.Blueprint(rrb.Tabs(*tabs) if len(tabs) > 1 else tabs[0], collapse_panels=True)


def record_first_run(study: StudySpec, out: Path, max_steps: int = 20_000, every: int = 10) -> Path:
    """A Rerun recording of run 0 of each setting: its field, its chains, its histogram.

    Run 0 is simulated again (the same numbers as its file: runs are seeded by index) for
    at most `max_steps` steps; positions are logged every `every` steps on `sim_time`.
    """
    import rerun as rr

    from rcsim.record import Recorder

    rec = Recorder(out, f"rcsim_{study.name}")
    try:
        for spec in study.settings:
            setting = Setting(study, spec)
            dom, p = setting.domain, setting.sampler_spec
            xmin, xmax, ymin, ymax = dom.bounds
            g = np.linspace(0, 1, 200)
            gx, gy = np.meshgrid(xmin + g * (xmax - xmin), ymin + g * (ymax - ymin), indexing="xy")
            pts = np.stack([gx, gy], axis=-1)
            field = setting.field_of_run(run_generator(study.seed, 0))
            values = np.where(dom.contains(pts), field(pts), 0.0)
            # A 2-D view's y points down: everything is logged at (x, −y) in metres, so
            # north is up and the chains lie on the field image.
            image = rr.Image((255 * values[::-1]).astype(np.uint8))
            rec.log(f"{spec.name}/field", image, static=True)
            rec.log(f"{spec.name}/field", rr.Transform3D(translation=[xmin, -ymax, 0.0],
                    scale=[(xmax - xmin) / len(g), (ymax - ymin) / len(g), 1.0]),
                    static=True)  # fmt: skip
            trail: list[np.ndarray] = []
            radius = max(xmax - xmin, ymax - ymin) / 150

            def trace(k0, pos, name=spec.name, trail=trail, period=p.period, radius=radius):
                for k in range(0, len(pos), every):
                    rec.set_time((k0 + k + 1) * period)
                    rec.log(f"{name}/chains", rr.Points2D(pos[k] * FLIP_Y, radii=radius))
                trail.append(pos[::every])

            steps = min(setting.steps, max_steps)
            mission = Mission(setting.vehicles, steps, study.seed, setting.sensor_sigma, study.bins)
            res = simulate(setting.sampler, setting.field_of_run, [0], mission, trace=trace)[0]
            h = res.final.reshape(grid_shape(study.bins)).T[::-1].astype(float)
            rec.log(
                f"{spec.name}/histogram",
                rr.Image((255 * h / max(h.max(), 1.0)).astype(np.uint8)),
                static=True,
            )
            path = np.concatenate(trail)
            for v in range(setting.vehicles):
                strip = rr.LineStrips2D([path[:, v] * FLIP_Y], radii=radius / 4)
                rec.log(f"{spec.name}/paths/{v}", strip, static=True)
        rec.send_blueprint(study_blueprint([spec.name for spec in study.settings]))
    finally:
        rec.close()
    return rec.rrd_path
