"""The shared runner of the benchmark scripts: the machine beside each table, child processes,
paired runs and the output file.

A benchmark script defines what it measures and the lines of its table; this module gives it

- `Table`: prints each line as it comes and keeps it; its header says the machine (CPU model,
  count, Python), the load average when the table starts and when it is saved, and the BLAS
  threads (the caps a child gets, and the pool of this process);
- `child_env` and `run_child`: a fresh Python process running a snippet, with its BLAS threads
  capped, a time limit and optionally a memory limit, whose last stdout line is its JSON report;
- `run_process`: any command as a whole process, its wall seconds and its own peak resident
  memory (that one process's, not the largest child's so far nor its parent's);
- `alternate` and `paired_ratio`: runs of two or more variants interleaved round by round (the
  order flipped every round), so that each pair sees the same load, and the median of the
  per-round ratios, which is what a table of a loaded, shared machine can compare.

Seconds from one run on a shared machine say little alone: compare the ratios within a table.
"""
from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BLAS_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
LOADED = 0.5  # a 1-minute load average above this before the benchmark starts: other work runs, "loaded"


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux, platform.processor() elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def usable_cpus() -> int:
    """CPUs this process may run on (the affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def load_average() -> tuple[float, float, float]:
    try:
        return os.getloadavg()
    except OSError:  # not available on this OS
        return (float("nan"),) * 3


def own_blas_threads() -> str:
    """The BLAS pools of this process as threadpoolctl sees them (after importing numpy)."""
    try:
        import numpy  # noqa: F401  (loads the BLAS library threadpoolctl reports)
        from threadpoolctl import threadpool_info
    except ImportError:
        return "unknown (numpy or threadpoolctl missing)"
    pools = [f"{p.get('internal_api', p.get('user_api'))} {p['num_threads']}" for p in threadpool_info()
             if p.get("user_api") == "blas"]
    return ", ".join(pools) or "none loaded"


def machine_line(child_blas: int | None = None) -> str:
    """One line: CPU model and counts, Python, and the BLAS threads (children's cap and own pool)."""
    caps = f"children capped at {child_blas} ({', '.join(BLAS_VARIABLES)})" if child_blas else "children not capped"
    set_here = {v: os.environ[v] for v in BLAS_VARIABLES if v in os.environ}
    env = f"; set in this environment: {', '.join(f'{k}={v}' for k, v in set_here.items())}" if set_here else ""
    return (f"machine: {cpu_model()}, {os.cpu_count()} CPUs ({usable_cpus()} usable), python "
            f"{platform.python_version()}; BLAS threads: {caps}, this process {own_blas_threads()}{env}")


def is_loaded(load: float | None = None) -> bool:
    """Whether other work keeps the machine busy: the 1-minute load average above LOADED."""
    return (load_average()[0] if load is None else load) > LOADED


class Table:
    """The lines of one benchmark's output: printed as they come, written by `save`.

    `title` is the benchmark's own first line (what it measures); the machine line and the
    load average at the start follow it, and `save` adds the load average at the end."""

    def __init__(self, title: str, child_blas: int | None = None):
        self.started = time.perf_counter()
        self.load_start = load_average()
        self.lines: list[str] = []
        self.emit(title)
        self.emit(machine_line(child_blas))
        self.emit(f"load average at the start: {self._load(self.load_start)}"
                  + (" (loaded: other work ran; compare ratios, not seconds)" if is_loaded(self.load_start[0]) else ""))

    @staticmethod
    def _load(values: Sequence[float]) -> str:
        return " / ".join(f"{v:.2f}" for v in values) + " (1, 5, 15 min)"

    def emit(self, *lines: str) -> None:
        for line in lines:
            print(line, flush=True)
            self.lines.append(line)

    def footer(self) -> str:
        return (f"load average at the end: {self._load(load_average())}; "
                f"{time.perf_counter() - self.started:.0f} s in all")

    def save(self, path: str | Path | None) -> None:
        """Print the footer and, with a path, write every line to it."""
        self.emit(self.footer())
        if path:
            Path(path).write_text("\n".join(self.lines) + "\n")


def child_env(blas_threads: int | None = 1, pythonpath: str | Path | None = None, **extra: str) -> dict[str, str]:
    """This environment with the BLAS pools capped (None: left as they are), PYTHONPATH set
    to one checkout if given, and `extra` variables."""
    env = dict(os.environ)
    if blas_threads is not None:
        env.update({v: str(blas_threads) for v in BLAS_VARIABLES})
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    env.update(extra)
    return env


def with_bytecode(env: dict[str, str], folder: str | Path) -> dict[str, str]:
    """`env` with every module's bytecode read from and written to `folder` (PYTHONPYCACHEPREFIX),
    as an installed package runs: where the environment sets PYTHONDONTWRITEBYTECODE, each run
    would otherwise compile the checkout's modules from their sources (0.1-0.2 s for dimsym's).
    Run each command once before timing it, to compile them."""
    env = {k: v for k, v in env.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(folder)
    return env


PEAK_MIB = """
def peak_mib():
    # this process's own peak (VmHWM): ru_maxrss would count the parent's memory copied at fork
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
"""  # source of peak_mib() for the code of a child (run_child): its own peak memory in MiB


def run_child(code: str, args: Sequence[str | Path] = (), env: dict[str, str] | None = None,
              timeout: float | None = None, memory_gb: float | None = None, cwd: str | Path = ROOT) -> dict[str, Any]:
    """Run `python -c code *args` and return its last stdout line read as JSON, with `process`
    (wall seconds of the whole process). A child stopped by `timeout` returns its last report
    (if any) with `timeout` set; one that printed no JSON returns `error` (its last stderr
    line). `memory_gb` caps its address space (a MemoryError is then its own report)."""
    def limit() -> None:
        cap = int(memory_gb * 2 ** 30)
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    command = [sys.executable, "-c", code, *map(str, args)]
    start = time.perf_counter()
    stopped = False
    try:
        out = subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                             preexec_fn=limit if memory_gb else None)
        stdout, stderr = out.stdout, out.stderr
    except subprocess.TimeoutExpired as exc:
        stopped = True
        stdout = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        stderr = exc.stderr.decode() if isinstance(exc.stderr, bytes) else (exc.stderr or "")
    report: dict[str, Any] = {}
    for line in reversed(stdout.strip().splitlines()):
        try:
            report = json.loads(line)
            break
        except ValueError:
            continue
    if not report and not stopped:
        report = {"error": (stderr.strip().splitlines() or ["no output"])[-1]}
    report["process"] = time.perf_counter() - start
    if stopped:
        report["timeout"] = timeout
    return report


# Forks and runs the command, then writes its wall seconds, exit code and peak memory (KiB) to
# argv[1]. Linux counts in a process's peak the memory of the process it was forked from (the
# copy lives until exec): measured from a launcher of a few MiB, a command started by a large
# parent (a test run, a notebook) is not charged with the parent's memory.
LAUNCHER = """
import json, os, sys, time
start = time.perf_counter()
pid = os.fork()
if pid == 0:
    try:
        os.execvp(sys.argv[2], sys.argv[2:])
    finally:
        os._exit(127)
_, status, usage = os.wait4(pid, 0)
with open(sys.argv[1], "w") as out:
    json.dump({"wall": time.perf_counter() - start, "returncode": os.waitstatus_to_exitcode(status),
               "peak_kib": usage.ru_maxrss}, out)
"""


def run_process(command: Sequence[str | Path], env: dict[str, str] | None = None, cwd: str | Path = ROOT,
                timeout: float | None = None) -> dict[str, Any]:
    """Run `command` to its end and return `wall` (seconds of the whole process), `peak_mib`
    (its maximum resident set, MiB, its own: see LAUNCHER), `returncode` (negative: the signal
    that ended it), `stdout` and `stderr`; a command still running after `timeout` seconds is
    killed with its launcher (returncode None, no wall or peak)."""
    import signal
    import tempfile
    with tempfile.TemporaryDirectory() as folder:
        report, out, err = (Path(folder) / n for n in ("report.json", "stdout", "stderr"))
        with out.open("w") as stdout, err.open("w") as stderr:
            child = subprocess.Popen([sys.executable, "-c", LAUNCHER, report, *map(str, command)], env=env, cwd=cwd,
                                     stdout=stdout, stderr=stderr, start_new_session=True)
            try:
                child.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(child.pid, signal.SIGKILL)
                child.wait()
        done = json.loads(report.read_text()) if report.exists() else {"wall": None, "returncode": None,
                                                                        "peak_kib": None}
        return {"wall": done["wall"], "peak_mib": done["peak_kib"] / 1024 if done["peak_kib"] else None,
                "returncode": done["returncode"], "stdout": out.read_text(), "stderr": err.read_text()}


def alternate(variants: dict[str, Callable[[], Any]], rounds: int = 1) -> dict[str, list[Any]]:
    """Run every variant once per round, in the given order on even rounds and reversed on odd
    ones (A B, B A, A B ...), so that a change of load reaches them alike; each variant's results
    in round order."""
    names = list(variants)
    out: dict[str, list[Any]] = {n: [] for n in names}
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            out[name].append(variants[name]())
    return out


def paired_ratio(numerators: Sequence[float | None], denominators: Sequence[float | None]) -> float | None:
    """The median of the per-round ratios numerator/denominator (rounds where either is missing
    or the denominator is not positive left out), or None if no round is left."""
    ratios = [a / b for a, b in zip(numerators, denominators, strict=True)
              if a is not None and b is not None and b > 0]
    return statistics.median(ratios) if ratios else None
