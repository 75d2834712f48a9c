"""What a W of many samples costs (as `--samples` may ask, up to a W of 2 GiB): seconds and
peak memory (tracemalloc, numpy's allocations) of the observation matrix of a tree with
welded bodies and friction, against W's own size, one run each in this process.

    python scripts/bench_large_w.py [--samples 2000 20000 100000] [--save]

The peak counts W itself: 1.0 would be no temporaries at all. Compare ratios, not seconds.
"""
from __future__ import annotations

import argparse
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import benchlib
from benchlib import ROOT

sys.path.insert(0, str(ROOT))  # this checkout's dimsym

from dimsym.io.parse import parse_mechanism  # noqa: E402
from dimsym.numeric.model import build_model  # noqa: E402
from dimsym.numeric.observation import observation_matrix, random_samples  # noqa: E402

OUT = Path(__file__).with_name("bench_large_w.txt")
ARM = {"name": "arm with welded bodies and friction", "lengths": {"L1": 0.3, "L2": 0.25, "L3": 0.2, "W1": 0.05},
       "bodies": [{"name": "1", "parent": "base", "joint": "revolute", "alpha": 0, "a": 0, "theta": "q", "d": "L1"},
                  {"name": "2", "parent": "1", "joint": "revolute", "alpha": "pi/2", "a": 0, "theta": "q", "d": 0},
                  {"name": "w2", "parent": "2", "joint": "fixed", "alpha": 0, "a": "W1", "theta": 0, "d": "W1"},
                  {"name": "3", "parent": "2", "joint": "revolute", "alpha": 0, "a": "L2", "theta": "q", "d": 0},
                  {"name": "w3", "parent": "3", "joint": "fixed", "alpha": "pi/2", "a": "W1", "theta": 0, "d": 0},
                  {"name": "4", "parent": "3", "joint": "revolute", "alpha": "-pi/2", "a": "L3", "theta": "q",
                   "d": 0}],
       "options": {"friction": True}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[2000, 20000, 100000])
    ap.add_argument("--save", action="store_true", help=f"also write the table to {OUT.name}")
    args = ap.parse_args()
    model = build_model(parse_mechanism(ARM))
    observation_matrix(model, random_samples(model, 2, np.random.default_rng(0)))  # first-call costs out
    table = benchlib.Table("bench_large_w: one run each, in this process; peak = tracemalloc's peak while W is built")
    table.emit(f"{'samples':>8} {'rows':>8} {'W MB':>8} {'peak MB':>8} {'peak / W':>8} {'seconds':>8}")
    for n in args.samples:
        samples = random_samples(model, n, np.random.default_rng(0))
        tracemalloc.start()
        start = time.perf_counter()
        W = observation_matrix(model, samples)
        seconds = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        table.emit(f"{n:>8} {len(W):>8} {W.nbytes / 2**20:>8.1f} {peak / 2**20:>8.1f} {peak / W.nbytes:>8.2f} "
                   f"{seconds:>8.2f}")
    table.save(OUT if args.save else None)


if __name__ == "__main__":
    main()
