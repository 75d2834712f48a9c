"""Seconds of the issue-9 part 2 features, from one run: loops written without any q0 (the
nominal configuration dimsym chooses, then the whole analysis) and floating bases.

    PYTHONPATH=. python scripts/bench_floating.py > scripts/bench_floating.txt

Compare rows of one run only (the machine's load changes the seconds, not the ratios much).
"""
from __future__ import annotations

import time
from pathlib import Path

import yaml

import dimsym
from dimsym.io.mechanism import floating
from dimsym.io.parse import parse_mechanism
from dimsym.numeric.loops import freed_nominal

import benchlib

CASES = Path(__file__).resolve().parents[1] / "cases"


def _without_q0(name: str):
    data = yaml.safe_load((CASES / name).read_text())
    for row in data["bodies"]:
        row.pop("q0", None)
    return parse_mechanism(data)


def _row(table: benchlib.Table, label: str, mech, extra: str = "") -> None:
    start = time.perf_counter()
    result = dimsym.analyze(mech)
    counts = result.status_counts()
    table.emit(f"| {label} | {result.n_standard} | {result.n_base} | {counts['verified']}/{counts['numeric']} | "
               f"{extra}{time.perf_counter() - start:.2f} |")


def main() -> None:
    table = benchlib.Table("bench_floating: seconds of one analysis each, in this process")
    table.emit("", "| case | n_standard | n_base | weights verified/numeric | seconds (analysis) |",
               "|---|---|---|---|---|")
    for name in ("rrr3.yaml", "rps3.yaml", "gough_stewart.yaml"):
        _row(table, name, dimsym.load(CASES / name))
        mech = _without_q0(name)
        start = time.perf_counter()
        freed_nominal(mech)
        _row(table, f"{name} without q0", mech, f"nominal search {time.perf_counter() - start:.2f} s; ")
    for name in ("puma560.yaml", "humanoid.yaml", "fourbar.yaml"):
        _row(table, name, dimsym.load(CASES / name))
        _row(table, f"{name} on a floating base", floating(dimsym.load(CASES / name)))
    table.save(None)  # the footer: load average at the end


if __name__ == "__main__":
    main()
