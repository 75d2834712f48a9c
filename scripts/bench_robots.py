"""Real robots end to end: per robot, moving joints, standard and base counts and seconds per
stage: reading the XML into the mechanism document (parse), validating it into a Mechanism
(convert), the numeric base, the symbolic stage, the whole analysis; and the status of the
weights. Each robot in a fresh Python process (imports not counted).

    python scripts/bench_robots.py [--robots ur5_robot panda ...] [--collection] [--merge-equal] [--save FILE]

`--collection` adds every URDF of the installed example-robot-data (pip install -e '.[robots]').
All numbers come from one run on this machine (2 cores shared with other work): compare
ratios, not seconds.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENDORED = [ROOT / "cases" / "urdf" / f"{n}.urdf" for n in ("ur5_robot", "panda", "talos_reduced", "talos_full_v2")] + \
           [ROOT / "cases" / "mjcf" / f"{n}.xml" for n in ("arm", "fourbar")]
CHILD = """
import json, sys, time
from dimsym.mechanism import parse_mechanism, robot_document
from dimsym.pipeline import analyze
path = sys.argv[1]
t0 = time.perf_counter()
doc = robot_document(path, merge_equal=sys.argv[2] == "1")
t1 = time.perf_counter()
mech = parse_mechanism(doc, path)
t2 = time.perf_counter()
try:
    result = analyze(mech)
except Exception as exc:
    print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}))
    raise SystemExit(0)
t3 = time.perf_counter()
print(json.dumps({"joints": len(mech.moving_joints), "couplings": len(getattr(mech, "couplings", ())),
                  "n_standard": result.n_standard, "n_base": result.n_base, "parse": t1 - t0, "convert": t2 - t1,
                  "numeric": result.timings.get("numeric", 0.0), "symbolic": result.timings.get("symbolic", 0.0),
                  "analysis": t3 - t2, "counts": result.status_counts()}))
"""


def collection() -> list[Path]:
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        sys.exit("--collection needs example-robot-data: pip install -e '.[robots]'")
    return sorted(Path(dist.locate_file(f)) for f in dist.files or [] if str(f).endswith(".urdf"))


def measure(path: Path, timeout: float, merge_equal: bool = False) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    try:
        out = subprocess.run([sys.executable, "-c", CHILD, str(path), "1" if merge_equal else "0"], env=env, capture_output=True, text=True,
                             timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"error": f"over {timeout:.0f} s"}
    lines = out.stdout.strip().splitlines()
    if not lines:
        return {"error": (out.stderr.strip().splitlines() or ["no output"])[-1]}
    return json.loads(lines[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", help="vendored robot stems (default: all vendored)")
    parser.add_argument("--collection", action="store_true", help="every URDF of example-robot-data too")
    parser.add_argument("--timeout", type=float, default=300, help="seconds per robot before giving up")
    parser.add_argument("--merge-equal", action="store_true", help="import with one symbol for equal lengths")
    parser.add_argument("--save", help="also write the table to this file")
    args = parser.parse_args()
    robots = [p for p in VENDORED if not args.robots or p.stem in args.robots]
    if args.collection:
        robots += collection()
    lines = [f"bench_robots: python {sys.version.split()[0]}, {os.cpu_count()} CPUs, BLAS threads 1; seconds of "
             "one run, fresh process each (imports excluded)" + (", --merge-equal" if args.merge_equal else ""),
             f"| {'robot':<28} | joints | coupled | n_std | n_base | parse s | convert s | numeric s | symbolic s "
             "| analysis s | verified | nominal-only | numeric |",
             "|" + "---|" * 13]
    print(*lines, sep="\n", flush=True)
    for path in robots:
        r = measure(path, args.timeout, args.merge_equal)
        if "error" in r:
            line = f"| {path.stem:<28} | " + f"error: {r['error']}"[:200] + " |"
        else:
            c = r["counts"]
            line = (f"| {path.stem:<28} | {r['joints']:>6} | {r['couplings']:>7} | {r['n_standard']:>5} | "
                    f"{r['n_base']:>6} | {r['parse']:>7.3f} | {r['convert']:>9.3f} | {r['numeric']:>9.2f} | "
                    f"{r['symbolic']:>10.2f} | {r['analysis']:>10.2f} | {c['verified']:>8} | "
                    f"{c['nominal-only']:>12} | {c['numeric']:>7} |")
        print(line, flush=True)
        lines.append(line)
    if args.save:
        Path(args.save).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
