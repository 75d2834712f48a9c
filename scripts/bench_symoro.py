"""dimsym against OpenSYMORO (Khalil's symbolic grouping rules) on the same robots: whole-process
seconds and peak memory of `dimsym run CASE` and of OpenSYMORO's `Robot.compute_baseparams()`
on a Robot built from the same case file, paired and alternated, beside the imports of a dimsym
run alone (no work: the floor of its time and memory).

    python scripts/bench_symoro.py --source DIR [--cases puma560 humanoid] [--rounds 7]
                                   [--scratch DIR] [--save scripts/bench_symoro.txt]

OpenSYMORO is public Python 2 code (github.com/symoro/symoro; `git clone` it anywhere and pass
the folder as --source, or set OPENSYMORO_SRC). It is not part of dimsym and not installed: this
script copies its two packages (`pysymoro`, `symoroutils`) into a scratch folder and ports them
there with the standard library's 2to3 (`python -m lib2to3 -w -n`; nothing is edited by hand),
then runs them from that folder with this Python and its sympy. Without the source (or without
lib2to3, gone from Python 3.13) the script says how to get it and skips.

The OpenSYMORO child builds its `Robot` from the case's MDH rows: `parent` gives `ant`, a
revolute joint `sigma` 0 and `theta` = th<j> plus the row's theta offset, dimsym's `a` and `d`
are Khalil's `d` and `r`, `gamma` and `b` as they are; a fixed base (`sigma[0]` = 2), gravity on
z, the actuator inertias IA<j> only where the case's options ask for armature (dimsym adds them
only then), so that both group the same standard parameters. Its whole process is timed: Python
start, imports, building the Robot, `compute_baseparams()` (which writes its equations to a file
below HOME, set to the scratch folder). Both children cap BLAS at one thread and read every
module's bytecode from the scratch folder (compiled by one run of each before the rounds, as an
installed package's is at install). Each round runs
the two of a case back to back, the order flipped every round; the ratio is the median of the
per-round ratios. The base counts of both are printed: the same count is the same work.

All numbers come from one run on this machine (shared, at the load average printed): compare
the ratios, not seconds across tables.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import benchlib
from benchlib import ROOT

PACKAGES = ("pysymoro", "symoroutils")
HOW_TO_GET = ("OpenSYMORO's source is needed: git clone https://github.com/symoro/symoro DIR, then "
              "python scripts/bench_symoro.py --source DIR (or OPENSYMORO_SRC=DIR); skipped")
DIMSYM = "import sys; from dimsym.cli import entry; sys.argv[0] = 'dimsym'; entry()"  # the console script
IMPORTS = "import os, dimsym.cli, dimsym.io.parse, dimsym.pipeline; os._exit(0)"  # what a run imports, no work
SYMORO = r"""
import json, sys
import sympy
from pysymoro.robot import Robot
from symoroutils import tools
rows, armature = json.load(open(sys.argv[1])), sys.argv[2] == "1"
n = len(rows)
robo = Robot(sys.argv[3], n, n, n, False, structure=tools.TREE if any(r["ant"] != j for j, r in enumerate(rows))
             else tools.SIMPLE)
def value(text, j):
    return sympy.sympify(text, locals={"q": sympy.Symbol(f"th{j}")})
robo.ant = [-1] + [r["ant"] for r in rows]
robo.sigma = [2] + [r["sigma"] for r in rows]
robo.mu = [0] + [1] * n
for key in ("alpha", "d", "theta", "r", "gamma", "b"):
    setattr(robo, key, [0] + [value(r[key], j) for j, r in enumerate(rows, start=1)])
if not armature:
    robo.IA = [0] * (n + 1)
symo, base = robo.compute_baseparams()
count = sum(1 for j in range(1, n + 1) for p in list(base.get_inert_param(j)) + [base.IA[j]] if p != 0)
print(json.dumps({"n_base": count}))
"""


def source_folder(given: str | None) -> Path | None:
    """The OpenSYMORO checkout (--source, else OPENSYMORO_SRC), or None if it is not there."""
    folder = given or os.environ.get("OPENSYMORO_SRC")
    if not folder or not all((Path(folder) / p).is_dir() for p in PACKAGES):
        return None
    return Path(folder)


def source_revision(source: Path) -> str:
    """The checkout's commit, if it is a git checkout."""
    try:
        return subprocess.run(["git", "-C", str(source), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown revision"


def port(source: Path, scratch: Path) -> Path:
    """Copy OpenSYMORO's packages into `scratch`/opensymoro and port them to Python 3 there with
    2to3; the folder to put on PYTHONPATH."""
    target = scratch / "opensymoro"
    shutil.rmtree(target, ignore_errors=True)
    for package in PACKAGES:
        shutil.copytree(source / package, target / package, ignore=shutil.ignore_patterns("tests", "*.pyc"))
    done = subprocess.run([sys.executable, "-W", "ignore", "-m", "lib2to3", "-w", "-n", *PACKAGES], cwd=target,
                          capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"2to3 failed on OpenSYMORO: {done.stderr.strip().splitlines()[-1:]}")
    return target


def mdh_rows(case: Path) -> tuple[list[dict], bool]:
    """The case's bodies as OpenSYMORO's table (one dict a joint, expressions as text), and
    whether it asks for armature."""
    import yaml
    doc = yaml.safe_load(case.read_text())
    if doc.get("convention") != "mdh":
        sys.exit(f"{case.name}: only MDH cases are translated for OpenSYMORO")
    index = {"base": 0}
    rows = []
    for j, body in enumerate(doc["bodies"], start=1):
        if body.get("joint") != "revolute":
            sys.exit(f"{case.name}: body {body['name']}: only revolute joints are translated for OpenSYMORO")
        index[str(body["name"])] = j
        rows.append({"ant": index[str(body["parent"])], "sigma": 0, "alpha": str(body.get("alpha", 0)),
                     "d": str(body.get("a", 0)), "theta": str(body.get("theta", "q")), "r": str(body.get("d", 0)),
                     "gamma": str(body.get("gamma", 0)), "b": str(body.get("b", 0))})
    return rows, bool((doc.get("options") or {}).get("armature"))


def dimsym_run(case: Path, env: dict[str, str]) -> dict:
    """`dimsym run CASE` as a whole process: seconds, peak MiB and n_base from its first line."""
    done = benchlib.run_process([sys.executable, "-c", DIMSYM, "run", case], env=env)
    if done["returncode"]:
        sys.exit(f"dimsym run {case.name} failed: {done['stderr'].strip().splitlines()[-1:]}")
    first = done["stdout"].splitlines()[0]
    n_base = int(first.split("n_base=")[1].split()[0])
    return {"wall": done["wall"], "peak_mib": done["peak_mib"], "n_base": n_base}


def symoro_run(table: Path, armature: bool, name: str, env: dict[str, str]) -> dict:
    """OpenSYMORO's compute_baseparams on the translated table, as a whole process."""
    done = benchlib.run_process([sys.executable, "-c", SYMORO, table, "1" if armature else "0", name], env=env)
    if done["returncode"]:
        sys.exit(f"OpenSYMORO on {name} failed: {done['stderr'].strip().splitlines()[-3:]}")
    return {"wall": done["wall"], "peak_mib": done["peak_mib"], "n_base": json.loads(done["stdout"].splitlines()[-1])
            ["n_base"]}


def imports_run(env: dict[str, str]) -> dict:
    """The imports of `dimsym run` alone (the cli, the reader, the stages), as a whole process."""
    done = benchlib.run_process([sys.executable, "-c", IMPORTS], env=env)
    if done["returncode"]:
        sys.exit(f"dimsym's imports failed: {done['stderr'].strip().splitlines()[-1:]}")
    return {"wall": done["wall"], "peak_mib": done["peak_mib"]}


def measure(case: Path, ported: Path, scratch: Path, rounds: int) -> dict[str, list[dict]]:
    """The paired, alternated rounds of one case, dimsym's imports alone among them."""
    rows, armature = mdh_rows(case)
    table = scratch / f"{case.stem}.json"
    table.write_text(json.dumps(rows))
    bytecode = scratch / "bytecode"
    dimsym_env = benchlib.with_bytecode(benchlib.child_env(1, pythonpath=ROOT), bytecode)
    symoro_env = benchlib.with_bytecode(benchlib.child_env(1, pythonpath=ported, HOME=str(scratch)), bytecode)
    variants = {"dimsym": lambda: dimsym_run(case, dimsym_env),
                "OpenSYMORO": lambda: symoro_run(table, armature, case.stem, symoro_env),
                "imports": lambda: imports_run(dimsym_env)}
    for variant in variants.values():  # not timed: each compiles its modules' bytecode once
        variant()
    return benchlib.alternate(variants, rounds)


def line(case: str, runs: dict[str, list[dict]]) -> str:
    ours, theirs, imports = runs["dimsym"], runs["OpenSYMORO"], runs["imports"]

    def median(rs, key):
        return statistics.median(r[key] for r in rs)
    ratio = benchlib.paired_ratio([r["wall"] for r in ours], [r["wall"] for r in theirs])
    memory = benchlib.paired_ratio([r["peak_mib"] for r in ours], [r["peak_mib"] for r in theirs])
    spread = f"{min(r['wall'] for r in ours):.2f}-{max(r['wall'] for r in ours):.2f}"
    floor = benchlib.paired_ratio([r["wall"] for r in imports], [r["wall"] for r in theirs])
    above = statistics.median(a["peak_mib"] - b["peak_mib"] for a, b in zip(ours, imports, strict=True))
    return (f"| {case} | {median(ours, 'wall'):.2f} ({spread}) | {median(theirs, 'wall'):.2f} | {ratio:.2f} | "
            f"{median(imports, 'wall'):.2f} ({floor:.2f}) | {median(ours, 'peak_mib'):.0f} | "
            f"{median(theirs, 'peak_mib'):.0f} | {memory:.2f} | {above:.0f} | "
            f"{ours[0]['n_base']} / {theirs[0]['n_base']} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", help="an OpenSYMORO checkout (default: OPENSYMORO_SRC)")
    parser.add_argument("--cases", nargs="*", default=["puma560", "humanoid"], help="case names in cases/")
    parser.add_argument("--rounds", type=int, default=7, help="paired rounds per case (default 7)")
    parser.add_argument("--scratch", help="folder for the port and OpenSYMORO's output (default: a temporary one)")
    parser.add_argument("--save", help="also write the table to this file")
    args = parser.parse_args()
    source = source_folder(args.source)
    if source is None:
        print(HOW_TO_GET)
        return
    try:
        with warnings.catch_warnings():  # deprecated since 3.9: the port is all it is used for
            warnings.simplefilter("ignore", DeprecationWarning)
            import lib2to3  # noqa: F401  (removed in Python 3.13)
    except ImportError:
        print("this Python has no lib2to3 (removed in 3.13) to port OpenSYMORO: run with Python 3.12 or older; skipped")
        return
    with tempfile.TemporaryDirectory() as temporary:
        scratch = Path(args.scratch or temporary).resolve()
        scratch.mkdir(parents=True, exist_ok=True)
        ported = port(source, scratch)
        table = benchlib.Table(f"bench_symoro: `dimsym run CASE` against OpenSYMORO ({source_revision(source)}, 2to3 "
                               f"port) compute_baseparams() on the same case, whole process each, {args.rounds} paired "
                               f"rounds alternated; seconds and peak MiB are medians, ratios dimsym / OpenSYMORO are "
                               f"medians of the rounds' ratios", child_blas=1)
        table.emit("", "| case | dimsym s (range) | OpenSYMORO s | time ratio | dimsym's imports alone s (ratio to "
                   "OpenSYMORO) | dimsym MiB | OpenSYMORO MiB | memory ratio | dimsym MiB above its imports | "
                   "n_base dimsym / OpenSYMORO |", "|" + "---|" * 10)
        for name in args.cases:
            table.emit(line(name, measure(ROOT / "cases" / f"{name}.yaml", ported, scratch, args.rounds)))
        table.save(args.save)


if __name__ == "__main__":
    main()
