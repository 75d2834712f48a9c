"""The corpus of hostile inputs (tests/hostile_corpus.py) through the command line: every
one exits 2 with one line naming the file and the key, no traceback, nothing written and
no marker file. In-process (a subprocess costs a second); a few go through a real
process for the guarantees only a process shows (exit code, traceback, imports)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dimsym.cli import main

from hostile_corpus import CORPUS, TWO_R, Hostile

ROOT = Path(__file__).resolve().parent.parent


def prepare(case: Hostile, tmp: Path) -> tuple[list[str], Path]:
    """Write the case's files into tmp; its command line and the marker's path."""
    marker = tmp / "marker"
    for name, content in case.files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content.replace("{marker}", str(marker)))
    if case.setup:
        case.setup(tmp)
    return [a.replace("{tmp}", str(tmp)) for a in case.argv], marker


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


def expected_name(case: Hostile, tmp: Path) -> str:
    return case.names if case.names.startswith(("/", "-")) else str(tmp / case.names)


def test_the_corpus_is_large_and_its_ids_are_unique():
    assert len(CORPUS) >= 60
    assert len({c.id for c in CORPUS}) == len(CORPUS)


@pytest.mark.parametrize("case", CORPUS, ids=[c.id for c in CORPUS])
def test_a_hostile_input_is_one_clear_line_and_exit_2(case, tmp_path, capsys):
    if case.root_can and os.geteuid() == 0:
        pytest.skip("root writes into a folder whatever its mode")
    argv, marker = prepare(case, tmp_path)
    before = snapshot(tmp_path)
    try:
        assert main(argv) == 2
    finally:
        for p in tmp_path.rglob("*"):  # give back what setup made read-only
            if p.is_dir():
                p.chmod(0o755)
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("dimsym: "), captured.err
    assert expected_name(case, tmp_path) in lines[0]
    if case.key:
        assert f": {case.key}" in lines[0] or f" {case.key}:" in lines[0], lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert captured.out == ""
    assert snapshot(tmp_path) == before
    assert not marker.exists()


PROCESS_CASES = ["inject-slot-import", "complex-cancelling", "closures-actuated-empty", "yaml-recursive-alias",
                 "not-utf8", "result-expression-tuple"]


@pytest.mark.parametrize("case_id", PROCESS_CASES)
def test_a_real_process_exits_2_without_a_traceback(case_id, tmp_path):
    case = next(c for c in CORPUS if c.id == case_id)
    argv, marker = prepare(case, tmp_path)
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", *argv], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and not marker.exists()


@pytest.mark.parametrize("args, code, absent", [
    (["--help"], 0, ("sympy", "pinocchio", "numba")), (["--version"], 0, ("sympy", "pinocchio", "numba")),
    (["run", "{tmp}/bad.yaml"], 2, ("sympy", "pinocchio", "numba")),
    (["rank", "{tmp}/none.yaml"], 2, ("sympy", "pinocchio", "numba")),
    (["run", "{tmp}/evil.yaml"], 2, ("pinocchio", "numba")),  # validation needs sympy, not the rest
    (["check", "{tmp}/evil.yaml", "{tmp}/bad.yaml"], 2, ("sympy", "pinocchio", "numba"))])
def test_help_version_and_bad_files_do_not_import_the_heavy_modules(args, code, absent, tmp_path):
    (tmp_path / "bad.yaml").write_text("bodies: [\n")
    (tmp_path / "evil.yaml").write_text(TWO_R.replace("a: L1,", "a: L1.__class__,"))
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    probe = (f"import sys\nfrom dimsym.cli import main\ntry:\n    code = main({argv!r})\nexcept SystemExit as e:\n"
             f"    code = e.code\nprint(code, *[m for m in {absent!r} if m in sys.modules])\n")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.split()[-1:] == [str(code)], proc.stdout + proc.stderr


def test_batch_calls_a_bad_file_a_bad_file(tmp_path, capsys):
    """A file that is not UTF-8 or hostile fails the batch (exit 1) as the file's fault,
    never as an internal error; the good case still runs."""
    folder = tmp_path / "cases"
    folder.mkdir()
    shutil.copy(ROOT / "cases" / "planar2r.yaml", folder / "good.yaml")
    (folder / "latin.yaml").write_bytes("name: caf\xe9\n".encode("latin-1") + TWO_R.encode())
    (folder / "evil.yaml").write_text(TWO_R.replace("a: L1,", f"a: \"__import__('os').system('touch {tmp_path}/m')\","))
    assert main(["batch", str(folder), "--out", str(tmp_path / "out"), "--jobs", "1"]) == 1
    out = capsys.readouterr().out
    assert "ok     good.yaml" in out and "FAILED latin.yaml" in out and "FAILED evil.yaml" in out
    assert "internal error" not in out and "UTF-8" in out
    assert not (tmp_path / "m").exists()
