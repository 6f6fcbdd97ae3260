"""rcsim: run the thesis' test-bed scenarios headless, record them, sweep them.

Exit codes: 0 done; 1 the run (or a sweep's run) failed; 2 bad input (a scenario,
a path, an option), nothing run; 130 interrupted by Ctrl-C (SIGINT); 143 by SIGTERM.
An interrupted or failed run still writes its summary and a readable recording.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from rcsim.bed import Terminated, check_terminated, header, interruption, sigterm_as_interrupt
from rcsim.config import ScenarioError, load_scenario, read_yaml, registry

EXIT_FAILED, EXIT_BAD_INPUT, EXIT_SIGINT, EXIT_SIGTERM = 1, 2, 130, 143


def _version() -> str:
    try:
        return version("rcsim")
    except PackageNotFoundError:
        return "unknown"


def _fail(message: str) -> int:
    print(f"rcsim: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _out_dir(out: str | None, name: str) -> Path:
    """The run folder: `--out` as given (against the working directory), or
    runs/<name>-<time>. It must be a new or empty folder that can be written."""
    if out:
        path = Path(out).expanduser()
    else:
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        path = Path("runs") / f"{name}-{stamp}"
    if path.exists() and not path.is_dir():
        raise ScenarioError(f"--out: {str(path)!r} is a file, not a folder")
    if path.is_dir() and any(path.iterdir()):
        raise ScenarioError(
            f"--out: {str(path)!r} already holds a run: name a new folder (a run folder is "
            "never mixed with an earlier run's files)"
        )
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ScenarioError(f"--out: cannot create {str(path)!r}: {e.strerror}") from None
    if not os.access(path, os.W_OK):
        raise ScenarioError(f"--out: {str(path)!r} is not writable")
    return path


def _images(text: str) -> str | float:
    if text in ("every", "off"):
        return text
    try:
        period = float(text)
    except ValueError:
        period = float("nan")
    if not period > 0 or period == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: give every, off, or seconds > 0")
    return period


def positive_int(text: str) -> int:
    """An option that must be a whole number ≥ 1 (`--batch 0` would run nothing)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: must be at least 1")
    return value


def _run(args: argparse.Namespace) -> int:
    from rcsim.beds import build_bed
    from rcsim.record import Recorder, write_summary

    try:
        overrides = {"seed": args.seed, "duration": args.duration}
        if args.images is not None:
            overrides["recording"] = {"image_period": args.images}
        scenario = load_scenario(args.scenario, overrides)
        out = _out_dir(args.out, scenario.name)
    except ScenarioError as e:
        return _fail(str(e))
    recorder = Recorder(
        out,
        f"rcsim_{scenario.name}",
        spawn=args.spawn,
        connect=args.connect,
        record_images=args.record_images,
    )
    bed, code, early = None, 0, ("interrupted", "before the run started")
    with sigterm_as_interrupt():
        try:
            bed = build_bed(scenario, recorder)
            check_terminated()  # a SIGTERM during the build whose raise was lost
            summary = bed.run(progress=None if not args.quiet else False)
            if summary["status"] == "interrupted":
                code = EXIT_SIGTERM if summary["error"] == "SIGTERM" else EXIT_SIGINT
            elif summary["status"] == "failsafe":  # ran out its time, but not as the lab would
                print(f"rcsim: {summary['error']}", file=sys.stderr)
                code = EXIT_FAILED
        except KeyboardInterrupt as e:  # while the bed was being built
            print(f"rcsim: interrupted ({interruption(e)}) before the run", file=sys.stderr)
            code = EXIT_SIGTERM if isinstance(e, Terminated) else EXIT_SIGINT
            early = ("interrupted", f"{interruption(e)}, before the run started")
        except Exception as e:  # the summary and recording are still written below
            print(f"rcsim: run failed: {type(e).__name__}: {e}", file=sys.stderr)
            code = EXIT_FAILED
            early = ("failed", f"{type(e).__name__}: {e}")
        finally:
            recorder.close()
            if bed is not None:
                print(f"summary:   {write_summary(out, bed.summary())}")
                bed.close_links()
            else:  # stopped before the bed existed: the header says so
                print(f"summary:   {write_summary(out, header(scenario, *early, 0.0))}")
            print(f"recording: {recorder.rrd_path}")
    if bed is not None and (code == 0 or bed.status == "failsafe"):
        print(bed.headline())
    return code


def _list(_: argparse.Namespace) -> int:
    print(f"{'NAME':28s} {'TESTBED':8s} DESCRIPTION")
    for name in registry():
        try:
            data = read_yaml(name)[1]  # with `extends:` resolved
        except ScenarioError:
            data = {}
        print(f"{name:28s} {data.get('testbed', '?'):8s} {data.get('description', '')}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    try:
        testbed = read_yaml(args.target)[1].get("testbed")
    except ScenarioError as e:
        return _fail(str(e))
    with sigterm_as_interrupt():
        try:
            if testbed == "mcmc":
                return _sweep_study(args)
            if testbed == "robot_mcmc":
                return _sweep_comparison(args)
            return _sweep_scenario(args)
        except KeyboardInterrupt as e:
            print(f"rcsim: sweep interrupted ({interruption(e)}); rerun with the same --out "
                  "to resume", file=sys.stderr)  # fmt: skip
            return EXIT_SIGTERM if isinstance(e, Terminated) else EXIT_SIGINT


def _engine_error(e: RuntimeError) -> int:
    return _fail(str(e))


def _sweep_scenario(args: argparse.Namespace) -> int:
    from rcsim.engines import engine as make_engine
    from rcsim.scenario_sweep import parse_grid, run_one, sweep_scenario

    name = Path(args.target).stem
    try:
        grid = parse_grid(args.set or [])
        engine = make_engine(args.engine, run_one, args.address)
    except ScenarioError as e:
        return _fail(str(e))
    except RuntimeError as e:
        return _engine_error(e)
    out = Path(args.out) if args.out else _out_dir(None, f"{name}-sweep")
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    try:
        summary = sweep_scenario(
            args.target, out, args.runs or 10, args.seed, args.duration, grid, engine, log
        )
    except ScenarioError as e:
        return _fail(str(e))
    print(f"results:  {out}  (table.md, summary.json; per run <setting>/seed_<n>.json)")
    failed = sum(row["failed"] for row in summary["settings"].values())
    if failed:
        print(f"rcsim: {failed} runs failed: see their summaries", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _load_with_engine(load, kind: str, fn, args: argparse.Namespace):
    """(spec, engine, out, log) of a study or comparison, or the exit code of bad input."""
    from rcsim.engines import engine as make_engine

    try:
        spec = load()
        engine = make_engine(kind, fn, args.address)
    except ScenarioError as e:
        return _fail(str(e))
    except RuntimeError as e:
        return _engine_error(e)
    out = Path(args.out) if args.out else _out_dir(None, spec.name)
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    return spec, engine, out, log


def _sweep_comparison(args: argparse.Namespace) -> int:
    from rcsim.robot_mcmc_study import compare, load_comparison
    from rcsim.scenario_sweep import run_one

    if args.set:
        return _fail("--set is for scenarios; a comparison names its scenario")
    kind = "processes" if args.engine == "local" else args.engine
    made = _load_with_engine(
        lambda: load_comparison(
            args.target, {"runs": args.runs, "seed": args.seed, "duration": args.duration}
        ),
        kind,
        run_one,
        args,
    )
    if isinstance(made, int):
        return made
    spec, engine, out, log = made
    result = compare(spec, out, engine, log)
    print(f"results:  {out}  (comparison.md, fig_4_14.png, fig_4_15.png; bed runs in bed/)")
    if result["bed_completed"] < result["bed_runs"]:
        print("rcsim: some bed runs did not complete: see bed/base/", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _sweep_study(args: argparse.Namespace) -> int:
    from rcsim.study import load_study
    from rcsim.sweep import compute_batch, run_study

    if args.set or args.duration is not None:
        return _fail("--set and --duration are for scenarios; a study lists its settings")
    made = _load_with_engine(
        lambda: load_study(args.target, {"runs": args.runs, "seed": args.seed}),
        args.engine,
        compute_batch,
        args,
    )
    if isinstance(made, int):
        return made
    study, engine, out, log = made
    try:
        summary = run_study(study, out, batch=args.batch, log=log, engine=engine)
    except ScenarioError as e:
        return _fail(str(e))
    if args.record:
        from rcsim.sweep import record_first_run

        print(f"recording: {record_first_run(study, out)}")
    print(f"results:  {out}  (table.md, curves.png, summary.json; per run under <setting>/)")
    if summary["failures"]:
        print(
            f"rcsim: {summary['failures']} runs failed: see {out / 'failures.json'}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return 0


# The scenario line that plugs in each template, and a shipped scenario to try it on.
TEMPLATE_USE = {
    "planner": ("Planner", "planner: {{python: {path}:Planner}}", "epuck_mcmc"),
    "estimator": ("Estimator", "estimator: {{python: {path}:Estimator}}", "epuck_random_walk"),
    "flight_controller": (
        "Flight",
        "controller: {{user: {{python: {path}:Flight}}}}",
        "heli_hover_lti",
    ),
    "patrol": ("Patrol", "strategy: {{python: {path}:Patrol}}", "ptz_patrol_rlp"),
}


def _init_controller(args: argparse.Namespace) -> int:
    from importlib.resources import files

    out = Path(args.out or f"{args.role}.py")
    if out.exists():
        return _fail(f"{out}: exists; not overwritten")
    try:
        out.write_text(files("rcsim.templates").joinpath(f"{args.role}.py").read_text())
    except OSError as e:
        return _fail(f"{out}: cannot be written: {e.strerror}")
    _, line, scenario = TEMPLATE_USE[args.role]
    path = out if out.is_absolute() or "/" in str(out) else Path(".") / out
    print(f"wrote {out}; plug it into a scenario (extends: {scenario}) with")
    print("  " + line.format(path=f"./{path}" if not str(path).startswith((".", "/")) else path))
    return 0


def _show(args: argparse.Namespace) -> int:
    import yaml

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as e:
        return _fail(str(e))
    print(yaml.safe_dump(scenario.model_dump(mode="json"), sort_keys=False), end="")
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rcsim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--version", action="version", version=f"rcsim {_version()}")
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario headless and record it")
    run.add_argument("scenario", help="a name from `rcsim list`, or a path to a YAML file")
    run.add_argument("--seed", type=int, help="override the scenario's seed (>= 0)")
    run.add_argument("--duration", type=float, help="override the duration (s of sim time)")
    run.add_argument("--out", help="a new or empty output folder (default runs/<scenario>-<time>)")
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
    run.add_argument(
        "--images",
        type=_images,
        metavar="every|SECONDS|off",
        help="camera images in the recording: every frame, one each SECONDS, or none "
        "(default: the scenario's recording.image_period, 10 s)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)

    lst = sub.add_parser("list", help="list the shipped scenarios and studies")
    lst.set_defaults(func=_list)

    sweep = sub.add_parser(
        "sweep",
        help="Monte Carlo: a scenario over seeds (x a grid of its fields), or an MCMC study",
        description="A scenario runs --runs seeds from its own (or --seed) at each point of "
        "the --set grid, each run's summary kept, a table of every figure's spread; an MCMC "
        "study (testbed: mcmc) runs its settings x runs. An existing --out is resumed.",
    )
    sweep.add_argument("target", help="a scenario or study name from `rcsim list`, or a path")
    sweep.add_argument("--runs", type=positive_int, help="runs per setting (scenario default 10)")
    sweep.add_argument("--seed", type=int, help="the first seed (default: the file's)")
    sweep.add_argument("--duration", type=float, help="scenarios: s of sim time per run")
    sweep.add_argument(
        "--set",
        action="append",
        metavar="FIELD=V1,V2",
        help="scenarios: a field to vary, e.g. controller.horizon=7,18 (repeatable: a grid)",
    )
    sweep.add_argument("--out", help="output folder; an existing one is resumed")
    sweep.add_argument(
        "--engine",
        choices=("local", "processes", "ray"),
        default="local",
        help="local: this process; processes: a worker per core (bed sweeps); ray: a Ray "
        "cluster (--address) or a local Ray instance",
    )
    sweep.add_argument("--address", help="Ray cluster address (default: a local Ray instance)")
    sweep.add_argument(
        "--batch", type=positive_int, default=50, help="studies: runs computed together"
    )
    sweep.add_argument(
        "--record",
        action="store_true",
        help="studies: a Rerun recording of run 0 of each setting (field, chains, histogram)",
    )
    sweep.add_argument("--quiet", action="store_true", help="no progress lines")
    sweep.set_defaults(func=_sweep)

    show = sub.add_parser("show", help="print a scenario with every default filled in")
    show.add_argument("scenario", help="a name from `rcsim list`, or a path to a YAML file")
    show.set_defaults(func=_show)

    init = sub.add_parser(
        "init-controller",
        help="write a minimal working controller for a role (docs/controllers.md)",
    )
    init.add_argument("role", choices=sorted(TEMPLATE_USE), help="the role the class fills")
    init.add_argument("--out", help="the file to write (default: ./<role>.py; never overwritten)")
    init.set_defaults(func=_init_controller)

    ctl = sub.add_parser("controller", help="a role's controller in its own process")
    csub = ctl.add_subparsers(dest="action", required=True)
    serve = csub.add_parser(
        "serve",
        help="serve a class in a role over Zenoh, for a scenario whose remote: names the link",
        description="Import CLASS (module:Class or file.py:Class), check it against the role, "
        "and answer the simulator's calls over Zenoh until the run's end (docs/controllers.md, "
        "'A controller in its own process').",
    )
    serve.add_argument("spec", metavar="CLASS", help="module:Class or ./file.py:Class")
    serve.add_argument("--role", required=True,
                       choices=("planner", "estimator", "flight_controller", "patrol"))  # fmt: skip
    serve.add_argument(
        "--listen", default="tcp/127.0.0.1:7447", help="the Zenoh locator to listen on"
    )
    serve.add_argument("--key", help="the key to answer on (default rcsim/controller)")
    serve.add_argument("--keep", action="store_true", help="serve run after run, not one")
    serve.set_defaults(func=_serve)
    return p


def _serve(args: argparse.Namespace) -> int:
    from rcsim.remote import endpoint_ok
    from rcsim.remote_server import serve

    if not endpoint_ok(args.listen):
        return _fail(f"--listen: {args.listen!r} is no Zenoh locator: write tcp/<host>:<port>")
    try:
        return serve(args.spec, args.role, args.listen, args.key, args.keep)
    except ScenarioError as e:
        return _fail(str(e))


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
