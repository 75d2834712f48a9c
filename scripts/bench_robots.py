"""Real robots end to end: per robot, moving joints, standard and base counts and seconds per
stage: reading the XML into the mechanism document (parse), validating it into a Mechanism
(convert), the numeric base, the symbolic stage, the whole analysis; the status of the
weights; the process's peak resident memory and that peak less the one after the imports
(work MiB). Each robot in a fresh Python process (imports not counted; bytecode compiled once
into a temporary folder, as an installation's), with a time limit (a
robot over it shows the stages it finished and the one it was in) and a memory limit (a
MemoryError is its result: some robots' search would take the machine's memory).

    python scripts/bench_robots.py [--robots ur5_robot panda ...] [--collection | --only-collection] [--timeout S]
                                   [--memory GB] [--merge-equal] [--note TEXT] [--save FILE]
    python scripts/bench_robots.py --files tests/data/mjcf/*/*.xml --save scripts/bench_menagerie.txt
    python scripts/bench_robots.py --only-collection --batch [--save scripts/bench_batch.txt]

`--collection` adds every URDF of the installed example-robot-data (pip install -e '.[robots]'),
named <package>/<file> (two files are anymal.urdf). A file that cannot be read shows its
one-line InputError. `--batch` runs the robots as a user analyses a folder of them instead:
one `dimsym batch FOLDER --jobs 1` process on one core (the files linked into a temporary
folder under their names), timed as a whole, imports once. All numbers come from one run on
this machine (2 cores shared with other work, said with --note): compare ratios, not seconds.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import benchlib
from benchlib import ROOT

VENDORED = [ROOT / "cases" / "urdf" / f"{n}.urdf" for n in ("ur5_robot", "panda")] + \
           [ROOT / "cases" / "mjcf" / f"{n}.xml" for n in ("arm", "fourbar")]
# Run by default too, read from the installed example-robot-data (their licence headers keep
# them out of the repository): path below the distribution's robots/ folder.
INSTALLED = ["talos_data/robots/talos_reduced.urdf", "talos_data/robots/talos_full_v2.urdf"]
SLOW = 3.0  # seconds: the target for every robot of the collection
DIMSYM = "import sys; from dimsym.cli import entry; sys.argv[0] = 'dimsym'; sys.exit(entry())"  # the console script
CHILD = benchlib.PEAK_MIB + """
import json, sys, time
from dimsym.errors import InputError, MechanismError
from dimsym.io.parse import parse_mechanism, robot_document
from dimsym.pipeline import analyze
path, out = sys.argv[1], {"imports_mib": peak_mib()}
def report(**values):  # one line per finished stage: a robot stopped by the time limit keeps them
    out.update(values)
    print(json.dumps(out), flush=True)
try:
    t0 = time.perf_counter()
    doc = robot_document(path, merge_equal=sys.argv[2] == "1")
    doc.pop("notes", None)  # the importer's warnings (values snapped), which dimsym.load carries to the result
    t1 = time.perf_counter()
    mech = parse_mechanism(doc, path)
    report(joints=len(mech.moving_joints), couplings=len(mech.couplings), parse=t1 - t0,
           convert=time.perf_counter() - t1, stage="numeric")
    def progress(stage, done, total, detail=""):
        if stage != out.get("stage"):
            report(stage=stage)
    t2 = time.perf_counter()
    result = analyze(mech, progress=progress)
    report(n_standard=result.n_standard, n_base=result.n_base, numeric=result.timings.get("numeric", 0.0),
           symbolic=result.timings.get("symbolic", 0.0), analysis=time.perf_counter() - t2,
           counts=result.status_counts(), peak_mib=peak_mib(), stage="done")
except InputError as exc:
    report(error=str(exc).removeprefix(path + ": "), stage="refused")
except (MechanismError, Exception) as exc:
    report(error=f"{type(exc).__name__} in the {out.get('stage', 'reading')} stage: {exc}", stage="failed")
"""
HEADER = ("| robot | joints | coupled | n_std | n_base | parse s | convert s | numeric s | symbolic s "
          "| analysis s | verified | nominal-only | numeric | peak MiB | work MiB |")


def collection(needed: bool = True) -> list[Path]:
    """Every URDF of the installed example-robot-data (exits if it is absent and `needed`)."""
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        if not needed:
            return []
        sys.exit("--collection needs example-robot-data: pip install -e '.[robots]'")
    return sorted(Path(dist.locate_file(f)) for f in dist.files or [] if str(f).endswith(".urdf"))


def installed_defaults() -> list[Path]:
    """The INSTALLED robots found in example-robot-data (none if it is absent: said on stderr)."""
    files = collection(needed=False)
    found = [next((p for p in files if p.as_posix().endswith("/" + rel)), None) for rel in INSTALLED]
    missing = [rel for rel, p in zip(INSTALLED, found, strict=True) if p is None]
    if missing:
        print(f"not in the installed example-robot-data (pip install -e '.[robots]'): {', '.join(missing)}",
              file=sys.stderr)
    return [p for p in found if p is not None]


def robot_name(path: Path) -> str:
    """The stem of a vendored or default file, or <package>/<stem> for the collection's (which
    may be installed inside this checkout, in its .venv: names must not collide)."""
    if path in VENDORED or any(path.as_posix().endswith("/" + rel) for rel in INSTALLED):
        return path.stem
    return f"{path.parent.parent.name.removesuffix('_description')}/{path.stem}"


def measure(path: Path, timeout: float, merge_equal: bool = False, memory_gb: float = 6.0,
            env: dict[str, str] | None = None) -> dict:
    """The child's last report, with `timeout` set when the time limit stopped it; the child
    may use `memory_gb` of address space (beyond it, a MemoryError is its report); `env`: the
    child's environment (default: one BLAS thread)."""
    r = benchlib.run_child(CHILD, [path, "1" if merge_equal else "0"], env=env or benchlib.child_env(1),
                           timeout=timeout, memory_gb=memory_gb)
    if "error" in r and "stage" not in r:  # no report at all: the child died
        r["stage"] = "failed"
    r["wall"] = r.pop("process")
    return r


def row(name: str, r: dict) -> str:
    """One table line: the numbers, or how far the robot got."""
    def cell(key, fmt):
        return format(r[key], fmt) if key in r else "-"
    if r.get("stage") in ("refused", "failed"):
        return f"| {name} | {r['stage']}: {r['error'][:240]} |"
    if "timeout" in r:
        return (f"| {name} | {cell('joints', 'd')} | {cell('couplings', 'd')} | - | - | {cell('parse', '.3f')} | "
                f"{cell('convert', '.3f')} | over {r['timeout']:.0f} s in the {r.get('stage', 'import')} stage |")
    c = r["counts"]
    return (f"| {name} | {r['joints']} | {r['couplings']} | {r['n_standard']} | {r['n_base']} | {r['parse']:.3f} | "
            f"{r['convert']:.3f} | {r['numeric']:.2f} | {r['symbolic']:.2f} | {r['analysis']:.2f} | "
            f"{c['verified']} | {c['nominal-only']} | {c['numeric']} | {r['peak_mib']:.0f} | "
            f"{r['peak_mib'] - r['imports_mib']:.0f} |")


def summary(results: dict[str, dict], seconds: float) -> list[str]:
    """Counts of the outcomes, and the robots over SLOW seconds with their stage split."""
    done = {n: r for n, r in results.items() if r.get("stage") == "done"}
    symbolic_all = [n for n, r in done.items() if r["counts"]["numeric"] == 0 and r["counts"]["nominal-only"] == 0]
    lines = [f"{len(results)} robots in {seconds:.0f} s: {len(done)} analysed ({len(symbolic_all)} with every weight "
             f"verified), {sum('timeout' in r for r in results.values())} over the time limit, "
             f"{sum(r.get('stage') == 'refused' for r in results.values())} refused with an InputError, "
             f"{sum(r.get('stage') == 'failed' for r in results.values())} failed"]
    lines.append(f"analysis seconds summed over the robots analysed: {sum(r['analysis'] for r in done.values()):.1f}; "
                 f"peak memory at most {max((r['peak_mib'] for r in done.values()), default=0):.0f} MiB, at most "
                 f"{max((r['peak_mib'] - r['imports_mib'] for r in done.values()), default=0):.0f} MiB above the "
                 f"imports' {min((r['imports_mib'] for r in done.values()), default=0):.0f}-"
                 f"{max((r['imports_mib'] for r in done.values()), default=0):.0f} MiB")
    slow = [(n, r) for n, r in results.items() if "timeout" in r or r.get("analysis", 0) > SLOW]
    if slow:
        lines.append(f"over {SLOW:.0f} s: " + "; ".join(
            f"{n} (over {r['timeout']:.0f} s, in {r.get('stage')})" if "timeout" in r else
            f"{n} ({r['analysis']:.1f} s: numeric {r['numeric']:.1f}, symbolic {r['symbolic']:.1f})" for n, r in slow))
    return lines


def batch(robots: list[Path], table: benchlib.Table, timeout: float) -> None:
    """The robots through one `dimsym batch --jobs 1` process, one core: its wall seconds and
    peak memory, and its verdict line."""
    with tempfile.TemporaryDirectory() as folder:
        cases, out = Path(folder) / "cases", Path(folder) / "out"
        cases.mkdir()
        for path in robots:
            (cases / (robot_name(path).replace("/", "__") + path.suffix)).symlink_to(path)
        env = benchlib.child_env(1, pythonpath=ROOT, DIMSYM_WORKERS="1")
        command = [sys.executable, "-c", DIMSYM, "batch", cases, "--out", out, "--jobs", "1"]
        done = benchlib.run_process(command, env, timeout=timeout)
    if done["wall"] is None:
        table.emit(f"over {timeout:.0f} s: stopped")
        return
    verdict = (done["stderr"].strip().splitlines() or done["stdout"].strip().splitlines() or [""])[-1]
    table.emit(f"{len(robots)} files in one `dimsym batch --jobs 1` process, one core: {done['wall']:.1f} s wall, "
               f"peak {done['peak_mib']:.0f} MiB, exit status {done['returncode']}", verdict)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", help="robots by name or file stem (default: the vendored and the "
                                                    "two Talos files, and the whole collection with --collection)")
    parser.add_argument("--files", nargs="+", type=Path, default=[],
                        help="these robot files (URDF, MJCF) instead of the vendored and Talos ones")
    parser.add_argument("--collection", action="store_true", help="every URDF of example-robot-data too")
    parser.add_argument("--only-collection", action="store_true", help="the collection without the vendored files "
                                                                     "(the Talos files keep their stems)")
    parser.add_argument("--timeout", type=float, default=300, help="seconds per robot before giving up")
    parser.add_argument("--memory", type=float, default=6.0, help="GB of address space per robot (default 6)")
    parser.add_argument("--merge-equal", action="store_true", help="import with one symbol for equal lengths")
    parser.add_argument("--batch", action="store_true", help="the robots through one `dimsym batch --jobs 1` process")
    parser.add_argument("--note", default="", help="said in the header (e.g. what else ran on the machine)")
    parser.add_argument("--save", help="also write the table to this file")
    args = parser.parse_args()
    robots = args.files or ([] if args.only_collection else VENDORED + installed_defaults())
    if args.collection or args.only_collection:
        robots = list(dict.fromkeys(robots + collection()))  # the defaults once, under their stems
    robots = [p for p in robots if not args.robots or {p.stem, robot_name(p)} & set(args.robots)]
    table = benchlib.Table("bench_robots --batch: one process for all the robots (imports included)" if args.batch else
                           f"bench_robots: seconds of one run, fresh process each (imports excluded), at most "
                           f"{args.timeout:.0f} s and {args.memory:g} GB per robot"
                           + (", --merge-equal" if args.merge_equal else "") + (f"; {args.note}" if args.note else ""),
                           child_blas=1)
    if args.batch:
        batch(robots, table, args.timeout * len(robots))
        table.save(args.save)
        return
    table.emit("", HEADER, "|" + "---|" * 15)
    with tempfile.TemporaryDirectory() as bytecode:  # compiled by the first robot, as an installation's
        env = benchlib.with_bytecode(benchlib.child_env(1), bytecode)
        results, start = {}, time.perf_counter()
        for path in robots:
            name = robot_name(path)
            results[name] = measure(path, args.timeout, args.merge_equal, args.memory, env)
            table.emit(row(name, results[name]))
        table.emit("", *summary(results, time.perf_counter() - start))
    table.save(args.save)


if __name__ == "__main__":
    main()
