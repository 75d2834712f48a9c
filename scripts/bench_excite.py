"""Time `dimsym excite` on the 7-joint KUKA iiwa (cases/kuka_iiwa.yaml): seconds, the two
condition numbers and log det(W_b^T W_b), per optimiser, criterion, grid and iteration limit
(target: under 2 min on one core).

    OMP_NUM_THREADS=1 python scripts/bench_excite.py [--optimizer slsqp trust-constr] [--iterations N ...]
        [--criterion cond logdet] [--grid G ...] [--out scripts/bench_excite.txt]

Each row is a fresh design in this process after one analysis (the analysis' seconds are
printed once); `seconds` is the whole design: optimisation, CSV samples, condition numbers.
Set OMP_NUM_THREADS=1 in the shell for one core (numpy reads it when it loads its BLAS).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import dimsym
from dimsym.identification.excite import ExciteOptions, design
from dimsym.identification.limits import joint_limits
from dimsym.pipeline import analyze

import benchlib

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default=str(ROOT / "cases" / "kuka_iiwa.yaml"))
    p.add_argument("--optimizer", nargs="+", default=["slsqp"])
    p.add_argument("--iterations", nargs="+", type=int, default=[ExciteOptions().iterations])
    p.add_argument("--criterion", nargs="+", default=["cond"])
    p.add_argument("--grid", type=int, nargs="+", default=[ExciteOptions().grid])
    p.add_argument("--out", help="write the table here too")
    args = p.parse_args()
    table = benchlib.Table("bench_excite: seconds of one design each (in this process), condition numbers of W_b "
                           "over the CSV's rows, log det(W_b^T W_b)")
    start = time.perf_counter()
    mech = dimsym.load(args.case)
    result = analyze(mech)
    table.emit(f"{mech.name}: {len(mech.actuated)} joints, n_base {result.n_base}, load and analysis "
               f"{time.perf_counter() - start:.2f} s",
               f"{'optimizer':<13} {'criterion':<9} {'grid':>4} {'max it':>6} {'it':>4} {'seconds':>8} "
               f"{'initial cond':>13} {'cond':>9} {'ratio':>6} {'initial logdet':>14} {'logdet':>8}")
    for optimizer in args.optimizer:
        for criterion in args.criterion:
            for iterations, grid in ((i, g) for i in args.iterations for g in args.grid):
                options = ExciteOptions(optimizer=optimizer, iterations=iterations, criterion=criterion, grid=grid)
                limits = joint_limits(args.case, mech, options.given_limits())
                t0 = time.perf_counter()
                ex = design(result, limits, options)
                seconds = time.perf_counter() - t0
                table.emit(f"{optimizer:<13} {criterion:<9} {grid:>4} {iterations:>6} {ex.optimizer['iterations']:>4} "
                           f"{seconds:>8.1f} {ex.initial_condition_number:>13.4g} {ex.condition_number:>9.4g} "
                           f"{ex.initial_condition_number / ex.condition_number:>6.2f} {ex.initial_log_det:>14.2f} "
                           f"{ex.log_det:>8.2f}")
    table.save(args.out)


if __name__ == "__main__":
    main()
