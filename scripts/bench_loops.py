"""Closed loops: what caching the geometry-independent work saves, one run per setting.

    python scripts/bench_loops.py [cases ...] [--before CHECKOUT] [--save]

For each case, `analyze` with dimsym.numeric.loops' caches off (every re-drawn geometry closes the
file's loops again and builds its LoopConstraints from sympy transforms) and on, in this
order, in one process after a warm-up; prints the seconds of each stage, the number of
LoopConstraints built, and the ratio. The results must be the same (asserted). With
--before, the same analysis by the dimsym of another checkout (e.g. a worktree of the
commit before these changes), in a fresh process after a warm-up, for the whole change.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import benchlib
from benchlib import ROOT

sys.path.insert(0, str(ROOT))  # the dimsym of this checkout

import dimsym  # noqa: E402
from dimsym.numeric import loops  # noqa: E402

OUT = Path(__file__).with_name("bench_loops.txt")
CASES = ("delta", "gough_stewart")


def run(case: Path, cached: bool) -> tuple[dict, int, dict]:
    """One analysis of `case`; without `cached`, the loops' caches are cleared before every
    use of the file's nominal configuration, so that each geometry computes it afresh."""
    loops.clear_caches()
    built = [0]
    init, file_nominal = loops.LoopConstraints.__init__, loops.file_nominal
    if not cached:
        loops.file_nominal = lambda *args: (loops.clear_caches(), file_nominal(*args))[1]

    def counting(self, model):
        built[0] += 1
        init(self, model)

    loops.LoopConstraints.__init__ = counting
    try:
        start = time.perf_counter()
        result = dimsym.analyze(case)
        timings = dict(result.timings, wall=time.perf_counter() - start)
    finally:
        loops.LoopConstraints.__init__, loops.file_nominal = init, file_nominal
    return timings, built[0], result.to_dict()["base_parameters"]


BEFORE = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import dimsym
dimsym.analyze(sys.argv[2].replace(sys.argv[3], "fourbar"))
start = time.perf_counter()
result = dimsym.analyze(sys.argv[2])
print(json.dumps(dict(result.timings, wall=time.perf_counter() - start)))
"""


def git_commit(checkout: str) -> str:
    """The short commit of a checkout (not its path: the table must not name this machine's folders)."""
    import subprocess
    out = subprocess.run(["git", "-C", checkout, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def before(checkout: str, case: Path) -> dict:
    """The other checkout's timings of `case`, in a fresh process (BLAS as this environment sets it)."""
    data = benchlib.run_child(BEFORE, [checkout, case, case.stem], env=benchlib.child_env(None))
    if "error" in data:
        sys.exit(f"{case.name} with {checkout}: {data['error']}")
    return data


def main() -> None:
    args = sys.argv[1:]
    checkout = args[args.index("--before") + 1] if "--before" in args else None
    names = [a for a in args if not a.startswith("--") and a != checkout] or CASES
    table = benchlib.Table("bench_loops: seconds of one run each, in this process (--before: a fresh one)")
    dimsym.analyze(ROOT / "cases" / "fourbar.yaml")  # warm-up: imports, numba kernels
    table.emit(f"{'case':<15} {'caches':<7} {'load':>6} {'numeric':>8} {'symbolic':>9} {'total':>7} "
               f"{'loops built':>12}")
    for name in names:
        case = ROOT / "cases" / f"{name}.yaml"
        rows = {}
        for cached in (False, True):
            t, n, params = rows[cached] = run(case, cached)
            table.emit(f"{name:<15} {'on' if cached else 'off':<7} {t['load']:>6.2f} {t['numeric']:>8.2f} "
                       f"{t['symbolic']:>9.2f} {t['total']:>7.2f} {n:>12}")
        if checkout:
            t = before(checkout, case)
            table.emit(f"{name:<15} {'before':<7} {t['load']:>6.2f} {t['numeric']:>8.2f} {t['symbolic']:>9.2f} "
                       f"{t['total']:>7.2f}   (checkout {git_commit(checkout)})")
            table.emit(f"{name:<15} before/now total {t['total'] / rows[True][0]['total']:.2f}x")
        assert rows[False][2] == rows[True][2], f"{name}: the caches changed the result"
        table.emit(f"{name:<15} off/on  total {rows[False][0]['total'] / rows[True][0]['total']:.2f}x, "
                   f"LoopConstraints built {rows[False][1]} -> {rows[True][1]}; same base parameters")
    table.save(OUT if "--save" in sys.argv else None)


if __name__ == "__main__":
    main()
