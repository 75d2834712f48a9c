"""Time the corpus of hostile inputs (tests/hostile_corpus.py) through `dimsym.cli.main`.

Prints the total, the exit statuses seen, and the slowest cases. Run from the repository
root: `python scripts/bench_hostile.py` (one process; the first case pays the imports).
"""
from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
from pathlib import Path

import benchlib
from benchlib import ROOT

sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from dimsym.cli import main  # noqa: E402

from hostile_corpus import CORPUS  # noqa: E402
from test_hostile import prepare  # noqa: E402


def time_case(case) -> tuple[float, int, str]:
    with tempfile.TemporaryDirectory() as tmp:
        argv, _ = prepare(case, Path(tmp))
        err = io.StringIO()
        start = time.perf_counter()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
        seconds = time.perf_counter() - start
        for p in Path(tmp).rglob("*"):
            if p.is_dir():
                p.chmod(0o755)
    return seconds, code, err.getvalue().strip().replace(tmp, "<tmp>")  # no path of this run in the table


def main_bench() -> None:
    import dimsym.io.mechanism  # noqa: F401  (sympy) imported before the clock, as a session would
    table = benchlib.Table("bench_hostile: seconds of one run of each hostile input through dimsym.cli.main, "
                           "in this process")
    rows = []
    start = time.perf_counter()
    for case in CORPUS:
        if case.root_can and os.geteuid() == 0:
            continue
        rows.append((case.id, *time_case(case)))
    total = time.perf_counter() - start
    codes = sorted({r[2] for r in rows})
    table.emit(f"{len(rows)} hostile inputs in {total:.2f} s (mean {total / len(rows) * 1e3:.0f} ms); "
               f"exit statuses {codes}", "slowest:")
    for name, seconds, _, message in sorted(rows, key=lambda r: -r[1])[:8]:
        table.emit(f"  {seconds * 1e3:8.0f} ms  {name:32s} {message[:90]}")
    table.save(None)  # the footer: load average at the end


if __name__ == "__main__":
    main_bench()
