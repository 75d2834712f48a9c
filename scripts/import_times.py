"""Where the start-up of `dimsym run CASE` goes: `python -X importtime` of the whole run, each
module's own import time summed by package (dimsym by subpackage), the median of a few fresh
processes, and what the run imports that no package of dimsym needs at import.

    python scripts/import_times.py [--case puma560] [--runs 5] [--root CHECKOUT] [--save FILE]

--root runs another checkout of dimsym (an earlier commit, unpacked with `git archive`) to
compare. Imports made during the run (lambdify's, sympy's lazy ones) count as well: they are
what a user waits for. Bytecode is compiled by a first run (not counted) into a temporary
folder, as an installed package's is at install. One BLAS thread; all numbers from one run
on this machine.
"""
from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import benchlib
from benchlib import ROOT

RUN = "import sys; from dimsym.cli import entry; sys.argv[0] = 'dimsym'; entry()"
LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)")


def package(module: str) -> str:
    """The package a module's own time is charged to: dimsym's subpackage, else the top level."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "dimsym" and len(parts) > 1 else parts[0]


def one_run(root: Path, case: Path, env: dict[str, str]) -> dict[str, float]:
    """Milliseconds of own import time by package in one fresh `dimsym run`."""
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", RUN, "run", str(case)], capture_output=True,
                         text=True, env=env, cwd=root)
    if out.returncode:
        sys.exit(f"dimsym run {case.name} failed: {out.stderr.strip().splitlines()[-1:]}")
    totals: dict[str, float] = defaultdict(float)
    for line in out.stderr.splitlines():
        match = LINE.match(line)
        if match:
            totals[package(match[4])] += int(match[1]) / 1000
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="puma560", help="a case of cases/ (default puma560)")
    parser.add_argument("--runs", type=int, default=5, help="fresh processes (default 5)")
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout of dimsym to run (default: this one)")
    parser.add_argument("--top", type=int, default=14, help="packages listed (default 14)")
    parser.add_argument("--save", help="also write the table to this file")
    args = parser.parse_args()
    case = ROOT / "cases" / f"{args.case}.yaml"
    table = benchlib.Table(f"import_times: own import time by package of `dimsym run cases/{case.name}` "
                           f"(python -X importtime), median of {args.runs} fresh processes, ms; checkout "
                           f"{'this one' if args.root == ROOT else args.root.name}", child_blas=1)
    with tempfile.TemporaryDirectory() as bytecode:
        env = benchlib.with_bytecode(benchlib.child_env(1, pythonpath=args.root.resolve()), bytecode)
        one_run(args.root.resolve(), case, env)  # not counted: compiles the bytecode
        runs = [one_run(args.root.resolve(), case, env) for _ in range(args.runs)]
    names = sorted(set().union(*runs), key=lambda n: -statistics.median(r.get(n, 0.0) for r in runs))
    medians = {n: statistics.median(r.get(n, 0.0) for r in runs) for n in names}
    total = statistics.median(sum(r.values()) for r in runs)
    table.emit("", "| package | ms | share |", "|---|---|---|")
    for name in names[:args.top]:
        table.emit(f"| {name} | {medians[name]:.0f} | {medians[name] / total:.0%} |")
    rest = sum(medians[n] for n in names[args.top:])
    table.emit(f"| {len(names) - args.top} others | {rest:.0f} | {rest / total:.0%} |",
               f"| all imports | {total:.0f} | 100% |")
    table.save(args.save)


if __name__ == "__main__":
    main()
