"""Command line: `rcsim run SCENARIO …`, `rcsim sweep STUDY …`, `rcsim list`, `rcsim show`."""

from __future__ import annotations

import argparse
import datetime as _dt
import sys
from pathlib import Path

from rcsim.record import Recorder, write_summary
from rcsim.scenario import ScenarioError, load_scenario, read_yaml, registry


def _out_dir(out: str | None, name: str) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path(out) if out else Path("runs") / f"{name}-{stamp}"


def _run(args: argparse.Namespace) -> int:
    from rcsim.heli_bed import build_bed
    from rcsim.robot_bed import RobotBed

    try:
        scenario = load_scenario(args.scenario, {"seed": args.seed, "duration": args.duration})
    except ScenarioError as e:
        print(f"rcsim: {e}", file=sys.stderr)
        return 2
    out = _out_dir(args.out, scenario.name)
    recorder = Recorder(
        out,
        f"rcsim_{scenario.name}",
        spawn=args.spawn,
        connect=args.connect,
        record_images=args.record_images,
    )
    bed = None
    code = 0
    try:
        bed = (build_bed if scenario.testbed == "heli" else RobotBed)(scenario, recorder)
        summary = bed.run(progress=None if not args.quiet else False)
        if summary["status"] == "interrupted":
            code = 130
    except Exception as e:  # the summary and recording are still written below
        print(f"rcsim: run failed: {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    finally:
        recorder.close()
        if bed is not None:
            path = write_summary(out, bed.summary())
            print(f"summary:   {path}")
        print(f"recording: {recorder.rrd_path}")
    if bed is not None and code == 0:
        print(bed.headline())
    return code


def _list(_: argparse.Namespace) -> int:
    for name in registry():
        try:
            data = read_yaml(name)[1]  # with `extends:` resolved
        except ScenarioError:
            data = {}
        print(f"{name:28s} {data.get('testbed', '?'):8s} {data.get('description', '')}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from rcsim.study import load_study
    from rcsim.sweep import run_study

    try:
        study = load_study(args.study, {"runs": args.runs, "seed": args.seed})
    except ScenarioError as e:
        print(f"rcsim: {e}", file=sys.stderr)
        return 2
    from rcsim.sweep import LocalEngine, RayEngine

    try:
        engine = RayEngine(args.address) if args.engine == "ray" else LocalEngine()
    except RuntimeError as e:
        print(f"rcsim: {e}", file=sys.stderr)
        return 2
    out = _out_dir(args.out, study.name)
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    summary = run_study(study, out, batch=args.batch, log=log, engine=engine)
    if args.record:
        from rcsim.sweep import record_first_run

        print(f"recording: {record_first_run(study, out)}")
    print(f"results:  {out}  (table.md, curves.png, summary.json; per run under <setting>/)")
    if summary["failures"]:
        print(
            f"rcsim: {summary['failures']} runs failed: see {out / 'failures.json'}",
            file=sys.stderr,
        )
        return 1
    return 0


def _show(args: argparse.Namespace) -> int:
    import yaml

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as e:
        print(f"rcsim: {e}", file=sys.stderr)
        return 2
    print(yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False), end="")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rcsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario headless and record it")
    run.add_argument("scenario", help="a name from `rcsim list` or a path to a YAML file")
    run.add_argument("--seed", type=int, help="override the scenario's seed")
    run.add_argument("--duration", type=float, help="override the duration (s of sim time)")
    run.add_argument("--out", help="output folder (default runs/<scenario>-<time>)")
    live = run.add_mutually_exclusive_group()
    live.add_argument("--spawn", action="store_true", help="open a Rerun viewer and stream to it")
    live.add_argument(
        "--connect",
        metavar="ADDR",
        help="stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy",
    )
    run.add_argument(
        "--record-images",
        action="store_true",
        help="also write every camera frame as PNG under images/",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    lst = sub.add_parser("list", help="list the shipped scenarios")
    lst.set_defaults(func=_list)
    sweep = sub.add_parser("sweep", help="run an MCMC study: settings x runs")
    sweep.add_argument("study", help="a study name from `rcsim list` or a YAML path")
    sweep.add_argument("--runs", type=int, help="override the number of runs per setting")
    sweep.add_argument("--seed", type=int, help="override the study's seed")
    sweep.add_argument("--out", help="output folder; an existing one is resumed")
    sweep.add_argument("--engine", choices=("local", "ray"), default="local")
    sweep.add_argument("--address", help="Ray cluster address (default: a local Ray instance)")
    sweep.add_argument("--batch", type=int, default=50, help="runs computed together")
    sweep.add_argument(
        "--record",
        action="store_true",
        help="a Rerun recording of run 0 of each setting (field, chains, histogram)",
    )
    sweep.add_argument("--quiet", action="store_true")
    sweep.set_defaults(func=_sweep)
    show = sub.add_parser("show", help="print a scenario with every default filled in")
    show.add_argument("scenario")
    show.set_defaults(func=_show)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
