"""Seconds of the symbolic stage (and of the whole analysis) and numeric-weight counts per case, for this tree and for
another checkout of dimsym (`--before DIR`, e.g. main at the branch point), each case in a
fresh Python process with one BLAS thread, the two versions alternating case by case so
that both see the same load.

    python scripts/bench_symbolic.py --before /tmp/dimsym-before [--cases curved_wrist cases/urdf/panda.urdf ...]
        [--generated chain24 tree48 ochain24 humanoid ...] [--timeout 600] [--save scripts/bench_symbolic.txt]

A case is a name under cases/ or a path (URDF, MJCF, YAML); --generated adds mechanisms of
scripts/bench_scale.py (chainN, treeN: MDH rows; ochainN, otreeN: origin rows; humanoid).

A version that does not finish within the timeout is shown as '>T'. Compare ratios from one
run, not seconds across runs.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHILD = """
import json, sys
import dimsym
result = dimsym.analyze(sys.argv[1])
c = result.status_counts()
print(json.dumps({"symbolic": result.timings["symbolic"], "total": result.timings["total"],
                  "n_base": result.n_base, "verified": c["verified"], "numeric": c["numeric"]}))
"""


def run(tree: Path, case: Path, timeout: float) -> dict | None:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, str(case)], env=env, capture_output=True, text=True,
                             timeout=timeout, cwd=tree)
    except subprocess.TimeoutExpired:
        return None
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "failed"}
    return json.loads(out.stdout.strip().splitlines()[-1])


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
    parser.add_argument("--save", type=Path)
    args = parser.parse_args()
    names = args.cases if args.cases is not None else ([] if args.generated else
                                                       sorted(p.stem for p in (ROOT / "cases").glob("*.yaml")))
    cases = [(n, ROOT / "cases" / f"{n}.yaml" if (ROOT / "cases" / f"{n}.yaml").exists() else Path(n).resolve())
             for n in names]
    cases += generated(args.generated, Path(tempfile.mkdtemp(prefix="bench_symbolic_")))
    lines = [f"bench_symbolic: python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load "
             f"{os.getloadavg()[0]:.1f}; seconds of the symbolic stage, one run, before = {args.before}",
             f"{'case':28s} {'n_base':>6s} {'before s':>9s} {'after s':>9s} {'ratio':>7s} "
             f"{'total before':>13s} {'total after':>12s} {'numeric before':>15s} {'numeric after':>14s}"]
    print("\n".join(lines), flush=True)
    for name, case in cases:
        if not case.exists():
            print(f"{name}: no such case", flush=True)
            continue
        name = Path(name).stem if "/" in name else name
        before = run(args.before, case, args.timeout)  # cases of this tree: the before version may not know
        after = run(ROOT, case, args.timeout)          # their keys, which shows as an error
        ratio = (f"{before['symbolic'] / after['symbolic']:.1f}x" if before and after and "error" not in before
                 and "error" not in after and after["symbolic"] > 0 else "-")
        n_base = cell(after, "n_base", args.timeout)
        line = (f"{name:28s} {n_base:>6s} {cell(before, 'symbolic', args.timeout):>9s} "
                f"{cell(after, 'symbolic', args.timeout):>9s} {ratio:>7s} {cell(before, 'total', args.timeout):>13s} "
                f"{cell(after, 'total', args.timeout):>12s} {cell(before, 'numeric', args.timeout):>15s} "
                f"{cell(after, 'numeric', args.timeout):>14s}")
        lines.append(line)
        print(line, flush=True)
    if args.save:
        args.save.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    start = time.perf_counter()
    main()
    print(f"({time.perf_counter() - start:.0f} s)")
