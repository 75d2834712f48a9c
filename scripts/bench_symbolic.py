"""Seconds of the symbolic stage (and of the whole analysis) and numeric-weight counts per case, for this tree and for
another checkout of dimsym (`--before DIR`, e.g. main at the branch point), each case in a
fresh Python process with one BLAS thread, the two versions alternating case by case so
that both see the same load.

    python scripts/bench_symbolic.py --before ../dimsym-before [--cases curved_wrist cases/urdf/panda.urdf ...]
        [--generated chain24 tree48 ochain24 humanoid ...] [--timeout 600] [--rounds 1]
        [--save scripts/bench_symbolic.txt]

A case is a name under cases/ or a path (URDF, MJCF, YAML); --generated adds mechanisms of
scripts/bench_scale.py (chainN, treeN: MDH rows; ochainN, otreeN: origin rows; humanoid).

A version that does not finish within the timeout is shown as '>T'. Compare ratios from one
run, not seconds across runs.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from functools import partial
from pathlib import Path

import benchlib
from benchlib import ROOT

CHILD = """
import json, sys
import dimsym
result = dimsym.analyze(sys.argv[1])
c = result.status_counts()
print(json.dumps({"symbolic": result.timings["symbolic"], "total": result.timings["total"],
                  "n_base": result.n_base, "verified": c["verified"], "numeric": c["numeric"]}))
"""


def checkout_name(tree: Path) -> str:
    """The commit of a git checkout, else the folder's name (a table names no path of the run)."""
    try:
        return "commit " + subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True,
                                          text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return tree.name


def run(tree: Path, case: Path, timeout: float) -> dict | None:
    """One fresh process of `tree`'s dimsym (one BLAS thread) on `case`: its report, an error,
    or None past the timeout."""
    data = benchlib.run_child(CHILD, [case], env=benchlib.child_env(1, pythonpath=tree), timeout=timeout, cwd=tree)
    return None if "timeout" in data else data


def merged(runs: list[dict | None]) -> dict | None:
    """The runs of one version on one case as one report: the median seconds, the counts of
    the first; None if any run timed out, the first error if any failed."""
    if any(r is None for r in runs):
        return None
    failed = [r for r in runs if "error" in r]
    if failed:
        return failed[0]
    out = dict(runs[0])
    out.update({k: statistics.median(r[k] for r in runs) for k in ("symbolic", "total")})
    return out


def symbolic(data: dict | None) -> float | None:
    """The symbolic seconds of a report, None if it timed out or failed."""
    return data["symbolic"] if data is not None and "error" not in data else None


def cell(data: dict | None, key: str, timeout: float) -> str:
    if data is None:
        return f">{timeout:g}"
    if "error" in data:
        return "error"
    v = data[key]
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def generated(names: list[str], folder: Path) -> list[tuple[str, Path]]:
    """Mechanism files of scripts/bench_scale.py, written into `folder`."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import bench_scale
    out = []
    for name in names:
        if name == "humanoid":
            text = bench_scale.humanoid()
        else:
            kind, size = name.rstrip("0123456789"), int(name[len(name.rstrip("0123456789")):] or 0)
            writer = {"chain": bench_scale.mdh_mechanism, "tree": bench_scale.mdh_mechanism,
                      "ochain": bench_scale.origin_mechanism, "otree": bench_scale.origin_mechanism}[kind]
            text = writer(size, kind.endswith("tree"))
        path = folder / f"{name}.yaml"
        path.write_text(text)
        out.append((name if name != "humanoid" else "talos-like humanoid", path))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True, help="a checkout of dimsym to compare with")
    parser.add_argument("--cases", nargs="*", help="case names under cases/ or paths (default: all of cases/)")
    parser.add_argument("--generated", nargs="*", default=[], help="chainN, treeN, ochainN, otreeN, humanoid")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--rounds", type=int, default=1, help="runs of each version per case, alternating "
                                                             "(before, after; after, before; ...): medians, and "
                                                             "the ratio is the median of the rounds' ratios")
    parser.add_argument("--save", type=Path)
    args = parser.parse_args()
    names = args.cases if args.cases is not None else ([] if args.generated else
                                                       sorted(p.stem for p in (ROOT / "cases").glob("*.yaml")))
    cases = [(n, ROOT / "cases" / f"{n}.yaml" if (ROOT / "cases" / f"{n}.yaml").exists() else Path(n).resolve())
             for n in names]
    cases += generated(args.generated, Path(tempfile.mkdtemp(prefix="bench_symbolic_")))
    rounds = "one run" if args.rounds == 1 else f"median of {args.rounds} alternating runs"
    table = benchlib.Table(f"bench_symbolic: seconds of the symbolic stage, {rounds}, fresh process each, "
                           f"before = {checkout_name(args.before)}", child_blas=1)
    table.emit(f"{'case':28s} {'n_base':>6s} {'before s':>9s} {'after s':>9s} {'ratio':>7s} "
               f"{'total before':>13s} {'total after':>12s} {'numeric before':>15s} {'numeric after':>14s}")
    for name, case in cases:
        if not case.exists():
            print(f"{name}: no such case", flush=True)
            continue
        name = Path(name).stem if "/" in name else name
        # cases of this tree: the before version may not know their keys, which shows as an error
        runs = benchlib.alternate({"before": partial(run, args.before, case, args.timeout),
                                   "after": partial(run, ROOT, case, args.timeout)}, args.rounds)
        before, after = merged(runs["before"]), merged(runs["after"])
        value = benchlib.paired_ratio([symbolic(r) for r in runs["before"]], [symbolic(r) for r in runs["after"]])
        ratio = f"{value:.1f}x" if value is not None and None not in (symbolic(before), symbolic(after)) else "-"
        n_base = cell(after, "n_base", args.timeout)
        line = (f"{name:28s} {n_base:>6s} {cell(before, 'symbolic', args.timeout):>9s} "
                f"{cell(after, 'symbolic', args.timeout):>9s} {ratio:>7s} {cell(before, 'total', args.timeout):>13s} "
                f"{cell(after, 'total', args.timeout):>12s} {cell(before, 'numeric', args.timeout):>15s} "
                f"{cell(after, 'numeric', args.timeout):>14s}")
        table.emit(line)
    table.save(args.save)  # its footer says the seconds in all


if __name__ == "__main__":
    main()
