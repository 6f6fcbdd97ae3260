"""Run every shipped scenario briefly and keep its summary, or compare two such sets.

A refactor that changes no physics or control must leave every same-seed summary
identical, timing aside. This runs each scenario of `rcsim list` (not the MCMC studies)
through the command line for a few simulated seconds and writes `<name>.json` under
OUT; `--against DIR` then compares with a set written earlier (e.g. by the previous
commit) and prints every difference.

    .venv/bin/python tools/compare_summaries.py --out /tmp/before
    ... change the code ...
    .venv/bin/python tools/compare_summaries.py --out /tmp/after --against /tmp/before
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Simulated seconds per test bed: long enough that every task fires and the helicopters
# pass their settle time (5 s) so the RMS figures exist.
DURATION = {"robot": 20.0, "heli": 8.0, "auropas": 20.0}
LONGER = {"heli_moves_switching": 32.0}  # past both of its switches (14 s, 30 s)
# Keys that are not results: the wall clock, and the header added by the bed shape.
IGNORED = {"timing", "schema_version", "testbed", "description"}


def scenarios() -> list[tuple[str, str]]:
    import yaml

    out = []
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        bed = data.get("testbed")
        if bed is None and "extends" in data:  # a variant: its parent's bed
            parent = yaml.safe_load((ROOT / "scenarios" / f"{data['extends']}.yaml").read_text())
            bed = parent.get("testbed")
        if bed in DURATION:
            out.append((path.stem, bed))
    return out


def run_all(out: Path, only: list[str] | None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rcsim = ROOT / ".venv" / "bin" / "rcsim"
    for name, bed in scenarios():
        if only and name not in only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            seconds = LONGER.get(name, DURATION[bed])
            cmd = [str(rcsim), "run", name, "--duration", str(seconds), "--out", tmp]
            proc = subprocess.run([*cmd, "--quiet"], capture_output=True, text=True)
            summary = Path(tmp) / "summary.json"
            if not summary.is_file():
                print(f"{name}: no summary (exit {proc.returncode})\n{proc.stderr}")
                continue
            (out / f"{name}.json").write_text(summary.read_text())
            print(f"{name}: exit {proc.returncode}")


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in IGNORED}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


def _diff(a, b, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'after' if k in b else 'before'}")
            else:
                out += _diff(a[k], b[k], f"{path}.{k}")
        return out
    return [] if a == b else [f"{path}: {a!r} -> {b!r}"]


def compare(before: Path, after: Path) -> int:
    bad = 0
    for f in sorted(before.glob("*.json")):
        g = after / f.name
        if not g.is_file():
            print(f"{f.stem}: missing after")
            bad += 1
            continue
        d = _diff(_strip(json.loads(f.read_text())), _strip(json.loads(g.read_text())))
        print(f"{f.stem}: {'identical' if not d else f'{len(d)} differences'}")
        for line in d[:20]:
            print(f"  {line}")
        bad += bool(d)
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="folder for the summaries")
    ap.add_argument("--against", type=Path, help="a folder written earlier to compare with")
    ap.add_argument("--only", nargs="*", help="these scenarios only")
    args = ap.parse_args()
    run_all(args.out, args.only)
    return 1 if args.against and compare(args.against, args.out) else 0


if __name__ == "__main__":
    sys.exit(main())
