"""Batches: serial, --jobs 2 and a Dask cluster give the same lines, files and exit status;
results are written atomically and --resume skips finished cases."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys

import pytest

import dimsym
from dimsym.batch import BatchRun, run_batch
from dimsym.cli import main
from dimsym.io.files import atomic_write
from dimsym.types import AnalysisOptions

from conftest import CASES, ROOT

CASE_FILES = ("planar2r.yaml", "planar3r.yaml", "scara.yaml")


@pytest.fixture
def folder(tmp_path):
    path = tmp_path / "cases"
    path.mkdir()
    for name in CASE_FILES:
        shutil.copy(CASES / name, path / name)
    (path / "broken.yaml").write_text("bodies: 3\n")
    return path


def untimed(text: str) -> str:
    """Lines without the seconds they took (the only thing allowed to differ)."""
    return re.sub(r"seconds=\S+|\(\d+\.\d+ s\)", "", text)


def run(folder, out, *extra) -> tuple[int, list[str], dict[str, str]]:
    lines = []
    code = run_batch(
        folder, out, AnalysisOptions(seed=0), BatchRun(*extra), echo=lambda line, **_: lines.append(untimed(line))
    )
    files = {}
    for p in sorted(out.iterdir()):
        text = p.read_text()
        if p.suffix == ".json":
            data = json.loads(text)
            data.pop("timings")
            text = json.dumps(data, sort_keys=True)
        files[p.name] = text
    return code, lines, files


@pytest.mark.slow
def test_parallel_processes_give_what_a_serial_batch_gives(folder, tmp_path):
    serial = run(folder, tmp_path / "serial", 1)
    parallel = run(folder, tmp_path / "parallel", 2)
    assert serial[0] == parallel[0] == 1
    assert serial[1] == parallel[1]
    assert serial[2] == parallel[2] and len(serial[2]) == 2 * len(CASE_FILES)
    assert serial[1][-1] == f"{len(CASE_FILES)} of {len(CASE_FILES) + 1} cases done; failed: broken.yaml"


@pytest.mark.slow
def test_a_dask_cluster_gives_what_a_serial_batch_gives(folder, tmp_path):
    distributed = pytest.importorskip("dask.distributed", reason="dask[distributed] not installed (extra 'dask')")
    serial = run(folder, tmp_path / "serial", 1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  host="127.0.0.1") as cluster:
        on_dask = run(folder, tmp_path / "dask", None, cluster.scheduler_address)
    assert serial == on_dask


def test_resume_skips_finished_cases_and_redoes_half_finished_ones(folder, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["batch", str(folder), "--out", str(out), "--jobs", "1"]) == 1
    (out / "scara.md").unlink()  # as if the batch died between scara's two files
    before = (out / "planar2r.result.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["batch", str(folder), "--out", str(out), "--jobs", "1", "--resume"]) == 1
    text = capsys.readouterr().out
    assert "skip   planar2r.yaml" in text and "ok     scara.yaml" in text and "FAILED broken.yaml" in text
    assert (out / "planar2r.result.json").stat().st_mtime_ns == before and (out / "scara.md").exists()


@pytest.mark.slow
def test_a_killed_batch_leaves_no_half_written_file(folder, tmp_path):
    """SIGKILL after the first case is done: every output is whole; a --resume run finishes."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "dimsym.cli", "batch", str(folder), "--out", str(out),
                             "--jobs", "1"], stdout=subprocess.PIPE, text=True, env=env)
    lines = [proc.stdout.readline()]
    while not lines[-1].startswith(("ok", "skip")) and lines[-1]:
        lines.append(proc.stdout.readline())
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert lines[-1].startswith("ok"), lines
    for p in out.iterdir():
        if p.name.endswith(".tmp"):
            continue
        text = p.read_text()
        assert json.loads(text)["generator"].startswith("dimsym") if p.suffix == ".json" else \
            text.startswith("<!-- written by dimsym -->")
    resumed = subprocess.run([sys.executable, "-m", "dimsym.cli", "batch", str(folder), "--out", str(out),
                              "--jobs", "1", "--resume"], capture_output=True, text=True, env=env)
    assert resumed.returncode == 1 and "skip" in resumed.stdout
    assert f"{len(CASE_FILES)} of {len(CASE_FILES) + 1} cases done" in resumed.stdout
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    path = tmp_path / "r.json"
    path.write_text("old")

    def broken_replace(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        atomic_write(path, "new")
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_jobs_must_be_positive(folder, tmp_path, capsys):
    assert main(["batch", str(folder), "--out", str(tmp_path / "o"), "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err


def test_cases_whose_output_names_would_collide_each_keep_their_result(tmp_path):
    """p.yaml and p.yml share a stem and are named by the whole file name, p_yaml and p_yml;
    p_yaml.yaml's stem is that first name too (it and p.yaml wrote one p_yaml.result.json, a
    result lost while the report said all were done). Each case now has its own files."""
    folder, out = tmp_path / "in", tmp_path / "out"
    folder.mkdir()
    for name, case in (("p.yaml", "planar2r.yaml"), ("p.yml", "planar3r.yaml"), ("p_yaml.yaml", "scara.yaml")):
        shutil.copy(CASES / case, folder / name)
    code, _, files = run(folder, out)
    results = {name: json.loads(text) for name, text in files.items() if name.endswith(".result.json")}
    assert code == 0 and len(results) == 3
    assert sorted(r["mechanism"] for r in results.values()) == sorted(
        dimsym.load(CASES / c).name for c in ("planar2r.yaml", "planar3r.yaml", "scara.yaml"))


def test_a_report_has_the_umask_s_permissions_and_a_link_stays_a_link(tmp_path):
    """Every report was written 0600 (the temporary file's mode) whatever the umask, and a report
    path that is a symbolic link was replaced by a file: now the umask decides, and the file the
    link names is written."""
    old = os.umask(0o022)
    try:
        target, link = tmp_path / "a.json", tmp_path / "link.json"
        atomic_write(target, "one\n")
        link.symlink_to(target.name)
        atomic_write(link, "two\n")
        assert link.is_symlink() and target.read_text() == "two\n"
        assert (target.stat().st_mode & 0o777) == 0o644
    finally:
        os.umask(old)
