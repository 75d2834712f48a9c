#!/usr/bin/env python3
"""Benchmark of dimsym.symbolic.search: the paper's enumeration, the indexed engine's numba kernels
and the same indexed search in numpy (dimsym.symbolic.halves: what `analyze` runs).

All run in this process on the same inputs (random lengths in [0.05, 2], random
angles, targets that are random monomials of the search space).  Times are per weight
with the kernels loaded; "cold" for an indexed engine is the first weight of a new
geometry (its two halves are built then), "warm" the following weights.  Rows where
the enumeration would take more than --limit seconds are not run: their time is
extrapolated from the candidate count at the measured enumeration rate (marked ~).

    python3 scripts/bench_search.py [--quick] [--save] [--limit SECONDS]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from fractions import Fraction
from pathlib import Path

import numba
import numpy as np

import benchlib

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the dimsym of this checkout
from dimsym.symbolic import kernels  # noqa: E402
from dimsym.symbolic.algebra import Monomial  # noqa: E402
from dimsym.symbolic.search import (  # noqa: E402
    DEFAULT_COEFFICIENTS,
    DEFAULT_LENGTH_FACTORS,
    Query,
    SearchSettings,
    search_enumerate,
    search_indexed_numba,
    search_indexed_numpy,
)

KEY = (12, 3, 4, 4)
OUT = Path(__file__).with_name("bench_search.txt")


def random_geometry(rng: np.random.Generator, n_lengths: int, n_angles: int) -> tuple[np.ndarray, np.ndarray]:
    """Lengths in [0.05, 2]; angles at least 0.1 rad away from multiples of pi/2."""
    lam = rng.uniform(0.05, 2.0, n_lengths)
    ang = rng.integers(-2, 2, n_angles) * math.pi / 2 + rng.uniform(0.1, math.pi / 2 - 0.1, n_angles)
    return lam, ang


def random_monomial(rng: np.random.Generator, n_lengths: int, n_angles: int, d: int,
                    n_alpha: int, n: int) -> Monomial:
    """A random raw candidate of Eq. (16) (alpha combination, length variation, coefficient)."""
    lam_exp = [0] * n_lengths
    for j, k in enumerate(rng.integers(0, n_lengths, n)):
        lam_exp[k] += 1 if j < (n + d) // 2 else -1
    fun = [0] * (2 * n_angles)                       # sines then cosines
    for i in rng.integers(0, 4 * n_angles + 1, n_alpha):
        if i:
            power, f = (1, i - 1) if i <= 2 * n_angles else (-1, i - 1 - 2 * n_angles)
            fun[(f % 2) * n_angles + f // 2] += power
    c = DEFAULT_COEFFICIENTS[rng.integers(len(DEFAULT_COEFFICIENTS))] * int(rng.choice([-1, 1]))
    return Monomial(Fraction(c), tuple(lam_exp), tuple(fun[:n_angles]), tuple(fun[n_angles:]))


ENGINES = {"enumerate": lambda q: (search_enumerate(q), None), "indexed-numba": search_indexed_numba,
           "indexed-numpy": search_indexed_numpy}  # each form of the indexed engine forced


def enumerate_candidates(n_lengths: int, n_angles: int, alpha_factors: int, length_factors: int,
                         n_coefficients: int) -> int:
    """Number of (alpha combination, lambda variation, coefficient) the paper's search compares."""
    n_alpha = 4 * n_angles + 1
    return math.comb(n_alpha + alpha_factors - 1, alpha_factors) * n_lengths**length_factors * n_coefficients


def timed(fn, *args, **kw):
    t = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t


def query(target: float, d: int, lam, ang, n_alpha: int = 4, n: int | None = None) -> Query:
    return Query.of(target, d, lam, ang, SearchSettings(alpha_factors=n_alpha, length_factors=n))


def search(engine: str, target: float, d: int, lam, ang, n_alpha: int = 4, n: int | None = None,
           limit: int | None = None) -> list[Monomial]:
    """The matches of `target` by one engine (ENGINES), simplest first (the first `limit`)."""
    return ENGINES[engine](query(target, d, lam, ang, n_alpha, n))[0].simplest(limit)


def measure_rate() -> float:
    """Enumeration candidates per second (warm), on a mid-size case."""
    rng = np.random.default_rng(1)
    lam, ang = random_geometry(rng, 8, 2)
    target = random_monomial(rng, 8, 2, 2, 3, 4).value(lam, ang)
    _, t = timed(search, "enumerate", target, 2, lam, ang, 3, 4)
    return enumerate_candidates(8, 2, 3, 4, len(DEFAULT_COEFFICIENTS)) / t


def bench_row(rng, n_lengths: int, q: int, n_alpha: int, n: int, rate: float, limit: float,
              n_warm: int = 20) -> dict:
    """One table row: both engines on the same geometry and targets."""
    d = n % 2 if n % 2 else 2
    lam, ang = random_geometry(rng, n_lengths, q)
    monos = [random_monomial(rng, n_lengths, q, d, n_alpha, n) for _ in range(n_warm + 1)]
    targets = [m.value(lam, ang) for m in monos]
    first_query = query(targets[0], d, lam, ang, n_alpha, n)
    (first, stats), t_cold = timed(search_indexed_numba, first_query)
    _, t_np_cold = timed(search_indexed_numpy, first_query)
    found_idx, found_np, work = [], [], []
    t0 = time.perf_counter()
    for t in targets[1:]:
        found_idx.append(search("indexed-numba", t, d, lam, ang, n_alpha, n))
    t_warm = (time.perf_counter() - t0) / n_warm
    t0 = time.perf_counter()
    for t in targets[1:]:
        found_np.append(search("indexed-numpy", t, d, lam, ang, n_alpha, n))
    t_np_warm = (time.perf_counter() - t0) / n_warm
    for t in targets[1:]:
        _, s = search_indexed_numba(query(t, d, lam, ang, n_alpha, n))
        work.append(s["probes"] + s["hits"])
    cand = enumerate_candidates(n_lengths, q, n_alpha, n, len(DEFAULT_COEFFICIENTS))
    est = cand / rate
    row = dict(n_lengths=n_lengths, q=q, n_alpha=n_alpha, n=n, cand=cand, tables=stats,
               work=float(np.mean(work)), t_cold=t_cold, t_warm=t_warm, t_np_cold=t_np_cold,
               t_np_warm=t_np_warm, same_np=found_np == found_idx,
               found=all(m in f for m, f in zip(monos[1:], found_idx)))
    if est > limit:
        row.update(t_enum=est, extrapolated=True, same=None)
        return row
    k = 3 if est < 1 else 1
    same, t_enum = True, 0.0
    for t, f in zip(targets[1:k + 1], found_idx):
        r, dt = timed(search, "enumerate", t, d, lam, ang, n_alpha, n)
        same &= r == f
        t_enum += dt / k
    row.update(t_enum=t_enum, extrapolated=False, same=same)
    return row


def ratio(a: float, b: float) -> str:
    x = a / b
    return f"{x:.2f}" if x < 10 else f"{x:.0f}"


def format_row(r: dict) -> str:
    key = (r["n_lengths"], r["q"], r["n_alpha"], r["n"]) == KEY
    tilde = "~" if r["extrapolated"] else " "
    same = "n/a" if r["same"] is None else ("yes" if r["same"] else "NO")
    tables = f'{r["tables"]["length_table"]}x{r["tables"]["alpha_table"]}'
    return (f'{r["n_lengths"]:>3} {r["q"]:>2} {r["n_alpha"]:>2} {r["n"]:>2} | {r["cand"]:>10.3g} '
            f'{tilde}{r["t_enum"]:>9.3g} | {tables:>15} {r["work"]:>8.0f} {r["t_cold"]:>9.2e} '
            f'{r["t_warm"]:>9.2e} | {r["t_np_cold"]:>9.2e} {r["t_np_warm"]:>9.2e} '
            f'{ratio(r["t_np_warm"], r["t_warm"]):>6} | {tilde}{ratio(r["t_enum"], r["t_warm"]):>8} {tilde}'
            f'{ratio(r["t_enum"], r["t_cold"]):>7} | {same:>4} {"yes" if r["same_np"] else "NO":>4} '
            f'{"yes" if r["found"] else "NO":>5}' + ("  <- key" if key else ""))


HEADER = ("  Nl  q Np  n |  enum cand   enum s/w | tables LxA      idx work  jit cold  jit warm"
          " |   np cold   np warm np/jit |  x(warm)  x(cold) | same   np found")


def big_case(rng, n_weights: int) -> list[str]:
    """60 named lengths, 4 angles, weights of mixed dimension, default limits: the indexed
    engine (numba) and its numpy form on the same weights."""
    lam, ang = random_geometry(rng, 60, 4)
    dims = [i % 3 for i in range(n_weights)]
    monos = [random_monomial(rng, 60, 4, d, 4, DEFAULT_LENGTH_FACTORS[d]) for d in dims]
    out = []
    for engine in ("indexed-numba", "indexed-numpy"):
        t0, found, n_matches = time.perf_counter(), 0, 0
        per_d = dict.fromkeys((0, 1, 2), 0.0)
        for d, m in zip(dims, monos):
            res, dt = timed(search, engine, m.value(lam, ang), d, lam, ang, limit=1000)
            per_d[d] += dt
            found += m in res
            n_matches += len(res)
        total = time.perf_counter() - t0
        out.append(f"60 lengths, 4 angles, {n_weights} weights (d = 0/1/2 mixed), {engine}, Np = 4, "
                   f"n = 2/3/4: {total:.2f} s in total (halves included; "
                   f"d0 {per_d[0]:.2f} s, d1 {per_d[1]:.2f} s, d2 {per_d[2]:.2f} s); "
                   f"generating monomial found {found}/{n_weights}; "
                   f"{n_matches / n_weights:.1f} matches per weight on average")
    return out


def configs(quick: bool) -> list[tuple[int, int, int, int]]:
    if quick:
        return [(nl, q, p, n) for nl in (4, 8, 12) for q, p in ((1, 2), (3, 4)) for n in (3, 4)]
    return [(nl, q, p, n) for nl in (4, 8, 12, 16, 24, 32)
            for q, p in ((1, 2), (2, 3), (3, 4), (4, 5)) for n in (3, 4)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smaller run")
    ap.add_argument("--save", action="store_true", help=f"also write the output to {OUT.name}")
    ap.add_argument("--limit", type=float, default=None,
                    help="extrapolate enumerate rows above this many seconds (default 30, quick 3)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    limit = args.limit if args.limit is not None else (3.0 if args.quick else 30.0)
    table = benchlib.Table(f"bench_search{' --quick' if args.quick else ''}: numpy {np.__version__}, "
                           f"numba {numba.__version__}, single thread, in this process")

    def emit(s: str = "") -> None:
        table.emit(s)

    lam, ang = random_geometry(np.random.default_rng(2), 4, 1)
    _, t_e = timed(search, "enumerate", float(lam[0]), 1, lam, ang)
    jit = "numba cache load" if kernels.enumerate_kernel.stats.cache_hits else "JIT compile"
    _, t_i = timed(search, "indexed-numba", float(lam[0]), 1, lam, ang)
    jit_i = "numba cache load" if kernels.length_half.stats.cache_hits else "JIT compile"
    _, t_n = timed(search, "indexed-numpy", float(lam[0]), 1, lam, ang)
    emit(f"cold first call: enumerate {t_e:.3f} s ({jit}), indexed (numba) {t_i:.3f} s ({jit_i}), "
         f"indexed numpy {t_n:.3f} s; kernels {'cached' if kernels.CACHED else 'UNCACHED'}")
    rate = measure_rate()
    emit(f"enumeration rate (warm): {rate:.3g} candidates/s; rows above {limit:g} s are "
         f"extrapolated from their candidate count (~)")
    emit("columns: Nl lengths, q angles, Np alpha factors, n length factors (d = 1 for n = 3, "
         "d = 2 for n = 4); enum cand = C(4q+Np, Np) Nl^n 11; s/w = seconds per weight; tables = "
         "canonical length x alpha*coefficient entries; idx work = probes + window hits per weight; "
         "jit = indexed engine (numba kernels), np = the same search in numpy, np/jit = numpy time / "
         "numba time (warm); x = speed-up enumerate time / indexed (numba) time; same = identical match "
         "sets enumerate vs indexed, np = numpy vs numba; found = the generating monomial is among the "
         "indexed matches")
    emit(HEADER)
    rng = np.random.default_rng(args.seed)
    key = None
    for cfg in configs(args.quick):
        row = bench_row(rng, *cfg, rate=rate, limit=limit)
        key = row if cfg == KEY else key
        emit(format_row(row))
    emit()
    if key is not None:
        emit(f"key row (Nl = 12, q = 3, Np = 4, n = 4): indexed is {ratio(key['t_enum'], key['t_warm'])}x "
             f"faster than enumerate per weight with its tables cached, "
             f"{ratio(key['t_enum'], key['t_cold'])}x on the first weight of a geometry (tables built)")
    for s in big_case(rng, 30 if args.quick else 100):
        emit(s)
    table.save(OUT if args.save else None)


if __name__ == "__main__":
    main()
