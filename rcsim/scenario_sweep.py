"""Monte Carlo validation of any scenario: seeds × a grid of its fields, each run's summary
kept, a table of the figures across runs with their spread.

`rcsim sweep heli_hover_lti --runs 20 --set controller.horizon=7,18` flies the scenario
for seeds s, s+1, … s+19 at each horizon. A run is a pure function of (scenario, setting,
seed), so runs go to any engine (this machine, or Ray) and an interrupted sweep resumes:
a run whose summary is on disk is not run again.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import numpy as np
import yaml

from rcsim.config import ScenarioError, parse_scenario, read_yaml
from rcsim.config.base import merged
from rcsim.engines import LocalEngine


def parse_grid(items: list[str]) -> dict[str, list]:
    """`--set field.path=v1,v2` options as {path: [values]} (values parsed as YAML)."""
    grid = {}
    for item in items:
        path, sep, values = item.partition("=")
        if not sep or not path:
            raise ScenarioError(f"--set {item!r}: expected FIELD=VALUE[,VALUE...]")
        grid[path] = [yaml.safe_load(v) for v in values.split(",")]
    return grid


def _nested(path: str, value) -> dict:
    out: dict = value
    for key in reversed(path.split(".")):
        out = {key: out}
    return out


def settings(base: dict, grid: dict[str, list]) -> list[tuple[str, dict]]:
    """(name, scenario mapping) for every point of the grid (one, "base", without one)."""
    if not grid:
        return [("base", base)]
    out = []
    for combo in itertools.product(*grid.values()):
        data, parts = base, []
        for path, value in zip(grid, combo, strict=True):
            data = merged(data, _nested(path, value))
            parts.append(f"{path.split('.')[-1]}={value}")
        out.append(("_".join(parts).replace("/", "-"), data))
    return out


def run_one(data: dict, seed: int, duration: float | None, source: str) -> dict:
    """One run without recording: its summary (a failure is a summary with its error)."""
    from rcsim.bed import Terminated, header
    from rcsim.beds import build_bed

    scenario = parse_scenario({**data, "seed": seed}, source)
    try:
        bed = build_bed(scenario)
    except Exception as e:  # a failed build is a failed run, not a failed sweep
        return header(scenario, "failed", f"{type(e).__name__}: {e}", 0.0)
    try:
        summary = bed.run(duration, progress=False)
    except Exception:
        return bed.summary()
    if summary["status"] == "interrupted":  # the sweep stops; the run is not a result
        raise (Terminated if "SIGTERM" in (summary["error"] or "") else KeyboardInterrupt)(
            summary["error"]
        )
    return summary


def numeric_leaves(d, prefix: str = "") -> dict[str, float]:
    """Every finite number of a summary (timing and the header left out), by dotted path."""
    out = {}
    # Raw data (a histogram's counts, a κ per minute) are not figures to tabulate.
    skip = {
        "timing", "seed", "schema_version", "sim_time_s", "histogram", "kappa_per_minute",
        "kappa_fine_per_minute",
    }  # fmt: skip
    if isinstance(d, dict):
        for k, v in d.items():
            if k not in skip:
                out.update(numeric_leaves(v, f"{prefix}{k}."))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.update(numeric_leaves(v, f"{prefix}{i}."))
    elif isinstance(d, bool) or d is None:
        pass
    elif isinstance(d, int | float) and math.isfinite(d):
        out[prefix[:-1]] = float(d)
    return out


def spread(summaries: list[dict]) -> dict[str, dict]:
    """Per figure: mean, standard deviation, min, max and the runs that have it."""
    values: dict[str, list[float]] = {}
    for s in summaries:
        for k, v in numeric_leaves(s).items():
            values.setdefault(k, []).append(v)
    out = {}
    for k, v in values.items():
        a = np.array(v)
        out[k] = {
            "n": len(a),
            "mean": round(float(a.mean()), 6),
            "std": round(float(a.std(ddof=1)), 6) if len(a) > 1 else 0.0,
            "min": round(float(a.min()), 6),
            "max": round(float(a.max()), 6),
        }
    return out


def sweep_scenario(
    name_or_path: str,
    out: Path,
    runs: int,
    seed: int | None,
    duration: float | None,
    grid: dict[str, list],
    engine=None,
    log=print,
) -> dict:
    """Run every setting × seed missing under `out`, then aggregate. Returns the summary."""
    path, base = read_yaml(name_or_path)
    first = base.get("seed", 0) if seed is None else seed
    from rcsim.config.user_class import absolute_user_paths

    points = [(name, absolute_user_paths(d)) for name, d in settings(base, grid)]
    for name, data in points:  # refuse a bad grid point before any run starts
        parse_scenario({**data, "seed": first}, f"{path} [{name}]")
    engine = engine or LocalEngine(run_one)
    started = time.perf_counter()
    tasks, where = [], {}
    for name, data in points:
        for k in range(runs):
            file = out / name / f"seed_{first + k}.json"
            if file.is_file():
                continue
            task = (data, first + k, duration, f"{path} [{name}]")
            tasks.append(task)
            where[id(task)] = file
    out.mkdir(parents=True, exist_ok=True)
    log(f"{len(tasks)} runs to go ({len(points) * runs - len(tasks)} done before)")
    for n, (task, summary) in enumerate(engine.map(tasks), start=1):
        file = where[id(task)]
        file.parent.mkdir(parents=True, exist_ok=True)
        tmp = file.with_suffix(".tmp")
        tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
        tmp.rename(file)  # atomic: a file is a finished run
        log(f"{file.parent.name} seed {task[1]}: {summary['status']} ({n}/{len(tasks)})")
    table = {}
    for name, _ in points:
        summaries = [json.loads(f.read_text()) for f in sorted((out / name).glob("seed_*.json"))]
        statuses = [s["status"] for s in summaries]
        table[name] = {
            "runs": len(summaries),
            "failed": statuses.count("failed"),
            "failsafe": statuses.count("failsafe"),
            "figures": spread([s for s in summaries if s["status"] == "completed"]),
        }
    summary = {
        "scenario": base.get("name"),
        "seeds": [first, first + runs - 1],
        "grid": grid,
        "settings": table,
        "wall_time_s": round(time.perf_counter() - started, 2),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_table(summary, out / "table.md")
    return summary


def write_table(summary: dict, path: Path) -> None:
    """Markdown: per setting, every figure's mean ± std [min, max]."""
    lines = [f"# {summary['scenario']}: seeds {summary['seeds'][0]}–{summary['seeds'][1]}", ""]
    for name, row in summary["settings"].items():
        lines += [
            f"## {name} ({row['runs']} runs, {row['failed']} failed, "
            f"{row.get('failsafe', 0)} failsafe)",
            "",
            "| figure | mean | std | min | max |",
            "|---|---|---|---|---|",
        ]
        for k, f in row["figures"].items():
            lines.append(f"| {k} | {f['mean']:g} | {f['std']:g} | {f['min']:g} | {f['max']:g} |")
        lines.append("")
    path.write_text("\n".join(lines))
