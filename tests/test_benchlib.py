"""The benchmark harness's pure parts (scripts/benchlib.py): the order of alternating runs,
the paired ratio, the header lines and a child's report; nothing here is timed."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
import benchlib  # noqa: E402


def test_alternate_flips_the_order_every_round():
    calls = []

    def variant(name):
        return lambda: calls.append(name) or len(calls)

    out = benchlib.alternate({"a": variant("a"), "b": variant("b")}, rounds=3)
    assert calls == ["a", "b", "b", "a", "a", "b"]
    assert out == {"a": [1, 4, 5], "b": [2, 3, 6]}


def test_paired_ratio_is_the_median_of_the_rounds_ratios_and_skips_missing_ones():
    assert benchlib.paired_ratio([2.0, 9.0, 3.0], [1.0, 3.0, 1.0]) == 3.0  # ratios 2, 3, 3
    assert benchlib.paired_ratio([2.0, None, 4.0, 5.0], [1.0, 1.0, 1.0, 0.0]) == 3.0  # rounds 2 and 4 left out
    assert benchlib.paired_ratio([None], [1.0]) is None
    with pytest.raises(ValueError):
        benchlib.paired_ratio([1.0], [1.0, 2.0])


def test_a_table_says_the_machine_and_load_and_writes_its_lines(tmp_path, capsys):
    table = benchlib.Table("bench_x: what it measures", child_blas=1)
    table.emit("row 1")
    path = tmp_path / "out.txt"
    table.save(path)
    lines = path.read_text().splitlines()
    assert lines[0] == "bench_x: what it measures" and lines[3] == "row 1"
    assert lines[1].startswith("machine: ") and f"{benchlib.os.cpu_count()} CPUs" in lines[1]
    assert "children capped at 1 (OPENBLAS_NUM_THREADS" in lines[1]
    assert lines[2].startswith("load average at the start: ") and lines[-1].startswith("load average at the end: ")
    assert capsys.readouterr().out.splitlines() == lines


def test_run_child_reads_the_last_json_line_or_the_error():
    env = benchlib.child_env(1, EXTRA_FOR_TEST="7")
    ok = benchlib.run_child('import json, os, sys; print("noise"); print(json.dumps({"n": 1}));'
                            'print(json.dumps({"n": int(sys.argv[1]) + int(os.environ["EXTRA_FOR_TEST"]),'
                            '"blas": os.environ["OPENBLAS_NUM_THREADS"]})); print("trailing")', ["2"], env=env)
    assert ok["n"] == 9 and ok["blas"] == "1" and ok["process"] > 0
    bad = benchlib.run_child("raise SystemExit('no report from this child')", env=env)
    assert bad["error"] == "no report from this child"


def test_run_process_reports_its_own_peak_memory_and_output():
    big = benchlib.run_process([sys.executable, "-c", "b = bytearray(80 * 2 ** 20); b[::4096] = b'x' * len(b[::4096])"])
    small = benchlib.run_process([sys.executable, "-c", "import sys; print('out'); sys.exit(3)"])
    assert big["returncode"] == 0 and big["peak_mib"] > 80
    assert small["returncode"] == 3 and small["stdout"] == "out\n" and small["peak_mib"] < big["peak_mib"] - 40
    assert small["wall"] > 0


def test_run_process_does_not_charge_a_command_with_its_parents_memory():
    parent = bytearray(200 * 2 ** 20)
    parent[::4096] = b"x" * len(parent[::4096])  # resident in this process, as a test run's imports are
    small = benchlib.run_process([sys.executable, "-c", "pass"])
    assert small["peak_mib"] < 100
    del parent


def test_the_opensymoro_bench_reads_a_case_as_khalils_table():
    import bench_symoro
    rows, armature = bench_symoro.mdh_rows(benchlib.ROOT / "cases" / "puma560.yaml")
    assert [r["ant"] for r in rows] == [0, 1, 2, 3, 4, 5] and not armature
    assert (rows[2]["d"], rows[2]["r"], rows[2]["alpha"], rows[2]["theta"]) == ("D3", "RL3", "0", "q")
    rows, _ = bench_symoro.mdh_rows(benchlib.ROOT / "cases" / "humanoid.yaml")
    assert rows[2]["ant"] == 2 and rows[2]["gamma"] == "pi/2"  # h1 on t2, turned by gamma
    assert bench_symoro.source_folder("/nonexistent") is None
