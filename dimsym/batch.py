"""`dimsym batch`: every case of a folder, serially, in parallel processes or on a Dask cluster.

Whatever runs the cases, the output is the same: one line per case in case order (`ok`,
`FAILED` with the reason, or `skip` with --resume), then the summary line, and exit status 1
when a case failed. A bad file is a failed case and the batch goes on; so is an internal error.
Results are written atomically (files.atomic_write), the `.md` after the `.result.json`: a case
counts as finished, for --resume, when both exist and were written by dimsym.

Parallel processes are spawned (not forked) with BLAS/OpenMP threads capped at one through
environment variables set before the worker imports numpy; Dask workers are already running,
so there the cap is threadpoolctl's (when installed) around each case.
"""
from __future__ import annotations

import functools
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InputError, MechanismError
from .io.files import write_output, written_by_dimsym

if TYPE_CHECKING:
    from .types import AnalysisOptions

CASE_SUFFIXES = (".yaml", ".yml", ".json", ".toml", ".urdf", ".xml")  # robots with default import options
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS", "DIMSYM_WORKERS")


@dataclass(frozen=True)
class Outcome:
    case: str  # file name
    ok: bool
    line: str  # the line printed for it
    record: dict = field(default_factory=dict)  # its `--jsonl` line: path, status, summary or error


def cases_in(folder: Path) -> list[Path]:
    """The mechanism files of a folder (result files excluded), sorted."""
    if not folder.is_dir():
        raise InputError(str(folder), None, "expected a folder of mechanism files")
    cases = sorted(p for p in folder.iterdir()
                   if p.is_file() and p.suffix.lower() in CASE_SUFFIXES and not p.name.endswith(".result.json"))
    if not cases:
        raise InputError(str(folder), None, f"no mechanism files ({', '.join(CASE_SUFFIXES)}) in the folder")
    return cases


def output_stems(cases: list[Path]) -> dict[Path, str]:
    """One output name per case, distinct (letter case aside: a file system may not tell them
    apart): the stem, or the whole file name where stems collide, with _2, _3, ... where that
    is taken too (p.yaml and p.yml beside p_yaml.yaml wrote one p_yaml result for two cases)."""
    stems = [c.stem for c in cases]
    out: dict[Path, str] = {}
    used: set[str] = set()
    for c in cases:
        name = c.stem if stems.count(c.stem) == 1 else c.name.replace(".", "_")
        unique, k = name, 2
        while unique.lower() in used:
            unique, k = f"{name}_{k}", k + 1
        used.add(unique.lower())
        out[c] = unique
    return out


def outputs(out: Path, stem: str) -> tuple[Path, Path]:
    return out / f"{stem}.result.json", out / f"{stem}.md"


def finished(out: Path, stem: str) -> bool:
    """Both outputs of a case are there and dimsym's (the .md is written last)."""
    return all(p.is_file() and written_by_dimsym(p) for p in outputs(out, stem))


def _remove_stale_temporaries(out: Path, stem: str) -> None:
    """Temporary files a killed batch left (atomic_write's names: .<file>.<random>.tmp)."""
    for target in outputs(out, stem):
        for temp in out.glob(f".{target.name}.*.tmp"):
            temp.unlink(missing_ok=True)


def run_case(case: str, out: str, stem: str, options: AnalysisOptions) -> Outcome:
    """Analyse one case and write its outputs; never raises (a failure is an Outcome)."""
    from .io.parse import load
    from .pipeline import analyze
    from .report.render import summary_line
    path, start = Path(case), time.perf_counter()
    try:
        with _thread_cap():
            result = analyze(load(path), options)
        json_path, md_path = outputs(Path(out), stem)
        write_output(json_path, result.to_json(), (path,))
        write_output(md_path, result.to_markdown(), (path,))
        record = {**_summary(result), "path": str(path), "status": "ok", "result": str(json_path)}
        return Outcome(path.name, True, f"ok     {path.name}: {summary_line(result)}", _timed(record, start))
    except (InputError, MechanismError) as exc:
        return Outcome(path.name, False, f"FAILED {path.name}: {exc} ({time.perf_counter() - start:.2f} s)",
                       _timed({"path": str(path), "status": "failed", "error": str(exc)}, start))
    except Exception as exc:  # a bug must not stop the batch; it is reported as one
        message = f"internal error {type(exc).__name__}: {exc} (please report it)"
        return Outcome(path.name, False, f"FAILED {path.name}: {message}",
                       _timed({"path": str(path), "status": "failed", "error": message}, start))


def _summary(result) -> dict:
    """The summary fields of a result, for its `--jsonl` line."""
    return {"mechanism": result.mechanism.name, "n_standard": result.n_standard, "n_base": result.n_base,
            "weights": result.status_counts(), "nominal_configuration": result.nominal_configuration}


def _timed(record: dict, start: float) -> dict:
    return {**record, "seconds": round(time.perf_counter() - start, 4)}


class _thread_cap:
    """threadpoolctl's limit of one BLAS thread, when it is installed (a no-op otherwise)."""

    def __enter__(self):
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            self.limit = None
        else:
            self.limit = threadpool_limits(1)
        return self

    def __exit__(self, *exc):
        if self.limit is not None:
            self.limit.restore_original_limits()


def _cap_environment() -> None:
    """Worker initialiser: one BLAS thread (the variables are inherited from the parent too)."""
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"


def _serial(jobs):
    for args in jobs:
        yield run_case(*args)


def _processes(jobs, n: int):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
    _cap_environment()  # spawned children read these before they import numpy
    try:
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_cap_environment) as pool:
            futures = [pool.submit(run_case, *args) for args in jobs]
            for args, future in zip(jobs, futures):
                yield _collect(args, future.result)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _dask(jobs, address: str):
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError(None, "--scheduler", "needs dask.distributed (pip install 'dimsym[dask]')") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(None, "--scheduler", f"cannot reach the Dask scheduler at {address!r} ({exc})") from None
    futures = [client.submit(run_case, *args, pure=False) for args in jobs]
    return _results_then_close(client, jobs, futures)


def _results_then_close(client, jobs, futures):
    with client:
        for args, future in zip(jobs, futures):
            yield _collect(args, future.result)


def _collect(args, get) -> Outcome:
    """A worker's outcome; a worker that died is a failed case, like any other failure."""
    try:
        return get()
    except Exception as exc:
        name = Path(args[0]).name
        message = f"internal error {type(exc).__name__}: {exc} (worker lost)"
        return Outcome(name, False, f"FAILED {name}: {message}",
                       {"path": str(args[0]), "status": "failed", "error": message})


@dataclass(frozen=True)
class BatchRun:
    """How a batch runs: `jobs` processes (None: one a core) or on the Dask `scheduler`;
    `resume` skips the cases finished earlier; `jsonl` prints one JSON line per case."""

    jobs: int | None = None
    scheduler: str | None = None
    resume: bool = False
    jsonl: bool = False


def run_batch(folder: Path, out: Path, options: AnalysisOptions, how: BatchRun = BatchRun(), echo=print) -> int:
    """Every case of `folder` (module doc); returns the exit status. With `how.jsonl`, stdout
    gets one JSON line per case as it finishes (its Outcome.record) and the human lines
    (`echo`) go to stderr."""
    jobs, scheduler, resume, jsonl = how.jobs, how.scheduler, how.resume, how.jsonl
    if jsonl and echo is print:
        echo = functools.partial(print, file=sys.stderr)
    cases = cases_in(folder)
    todo, outcomes = [], {}
    for case, stem in output_stems(cases).items():
        _remove_stale_temporaries(out, stem)
        if resume and finished(out, stem):
            outcomes[case.name] = Outcome(case.name, True, f"skip   {case.name}: finished earlier (--resume)",
                                          {"path": str(case), "status": "skipped"})
        else:
            todo.append((str(case), str(out), stem, options))
    n = jobs if jobs is not None else (os.cpu_count() or 1)
    if scheduler:
        results = _dask(todo, scheduler)
    elif n <= 1 or len(todo) <= 1:
        results = _serial(todo)
    else:
        results = _processes(todo, min(n, len(todo)))
    pending = iter(results)
    for case in cases:  # in case order, each as soon as it and those before it are done
        if case.name not in outcomes:
            outcomes[case.name] = next(pending)
        echo(outcomes[case.name].line, flush=True)
        if jsonl:
            print(json.dumps(outcomes[case.name].record), flush=True)
    failed = [c.name for c in cases if not outcomes[c.name].ok]
    echo(
        f"{len(cases) - len(failed)} of {len(cases)} cases done" + (f"; failed: {', '.join(failed)}" if failed else "")
    )
    return 1 if failed else 0
