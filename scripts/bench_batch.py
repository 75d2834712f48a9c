"""Batch of every case in cases/: serial against --jobs 2 against a local Dask cluster of 2
workers, in one run; wall-clock seconds and ratios, and whether the outputs agree.

    python scripts/bench_batch.py [--cases DIR] [--out FILE]

Each run writes into a fresh temporary folder; the seconds include starting the worker
processes (spawned, one BLAS thread each) but not starting the Dask cluster.
"""
from __future__ import annotations

import argparse
import json
import re
import tempfile
import time
from pathlib import Path

from dimsym.batch import BatchRun, run_batch
from dimsym.types import AnalysisOptions

import benchlib
from benchlib import ROOT


def timed_batch(folder: Path, jobs: int | None, scheduler: str | None = None):
    lines = []
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        code = run_batch(folder, Path(out), AnalysisOptions(), BatchRun(jobs, scheduler),
                         echo=lambda line, **_: lines.append(re.sub(r"seconds=\S+|\(\d+\.\d+ s\)", "", line)))
        seconds = time.perf_counter() - start
        files = {}
        for p in sorted(Path(out).iterdir()):
            text = p.read_text()
            if p.suffix == ".json":
                data = json.loads(text)
                data.pop("timings")
                text = json.dumps(data, sort_keys=True)
            files[p.name] = text
    return seconds, (code, lines, files)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default=str(ROOT / "cases"))
    p.add_argument("--out", default=str(ROOT / "scripts" / "bench_batch.txt"))
    args = p.parse_args()
    folder = Path(args.cases)
    table = benchlib.Table(f"bench_batch: every case of {folder.name}/, one run per runner, wall-clock seconds "
                           "(worker processes one BLAS thread each)")
    rows = []
    serial_s, serial = timed_batch(folder, 1)
    rows.append(("serial", serial_s, True))
    jobs_s, jobs = timed_batch(folder, 2)
    rows.append(("--jobs 2", jobs_s, jobs == serial))
    try:
        from dask.distributed import LocalCluster
    except ImportError:
        rows.append(("dask 2 workers", None, None))
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                          host="127.0.0.1") as cluster:
            dask_s, on_dask = timed_batch(folder, None, cluster.scheduler_address)
        rows.append(("dask 2 workers", dask_s, on_dask == serial))
    n_cases = len(serial[1]) - 1
    table.emit(f"{n_cases} cases", f"{'runner':<16} {'seconds':>8} {'serial/this':>12} {'same outputs':>13}")
    for name, seconds, same in rows:
        if seconds is None:
            table.emit(f"{name:<16} {'-':>8} {'-':>12} {'dask absent':>13}")
        else:
            table.emit(f"{name:<16} {seconds:8.1f} {serial_s / seconds:12.2f} {str(same):>13}")
    table.save(args.out)


if __name__ == "__main__":
    main()
