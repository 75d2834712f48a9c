"""The command line: outputs, exit codes, clear errors, nothing of the user's overwritten."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from dimsym.cli import main

from conftest import CASES


def test_run_prints_the_table_and_writes_the_contract_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(out), "--markdown", str(tmp_path / "r.md"),
                 "--latex", str(tmp_path / "r.tex")]) == 0
    text = capsys.readouterr().out
    assert "ZZR1 = ZZ1 + L1**2*M2" in text and "n_base=6" in text
    data = json.loads(out.read_text())
    assert data["n_standard"] == 20 and data["n_base"] == 6 and data["unresolved"] == []
    zzr1 = next(p for p in data["base_parameters"] if p["name"] == "ZZR1")
    assert {t["parameter"]: (t["weight"], t["dimension"], t["status"]) for t in zzr1["terms"]} == {
        "ZZ1": ("1", 0, "verified"), "M2": ("L1**2", 2, "verified")}
    assert r"$\mathrm{ZZR}_{1}$ & $\mathrm{ZZ}_{1} + L_{1}^{2} \mathrm{M}_{2}$ \\" in (tmp_path / "r.tex").read_text()
    assert "| `ZZR1` | `ZZ1 + L1**2*M2` | verified |" in (tmp_path / "r.md").read_text()


def test_bad_file_exits_2_with_file_key_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((CASES / "planar2r.yaml").read_text().replace("joint: revolute", "joint: hinge", 1))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "bodies[0].joint" in err and "expected one of" in err
    assert "Traceback" not in err


def test_the_entry_point_has_no_traceback_on_a_missing_file(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", "rank", str(tmp_path / "none.yaml")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "cannot read the file" in proc.stderr and "Traceback" not in proc.stderr


def test_batch_goes_on_past_a_bad_file_and_says_which(tmp_path, capsys):
    folder = tmp_path / "cases"
    folder.mkdir()
    for name in ("planar2r.yaml", "scara.yaml"):
        shutil.copy(CASES / name, folder / name)
    (folder / "broken.yaml").write_text("bodies: 3\n")
    assert main(["batch", str(folder), "--out", str(tmp_path / "out")]) == 1
    text = capsys.readouterr().out
    assert "FAILED broken.yaml" in text and "ok     planar2r.yaml" in text and "ok     scara.yaml" in text
    assert "failed: broken.yaml" in text
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "planar2r.md", "planar2r.result.json", "scara.md", "scara.result.json"]


def test_reports_never_overwrite_a_file_dimsym_did_not_write(tmp_path, capsys):
    mine = tmp_path / "notes.json"
    mine.write_text('{"my": "data"}')
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(mine)]) == 2
    assert mine.read_text() == '{"my": "data"}'
    assert "not overwriting" in capsys.readouterr().err
    ours = tmp_path / "r.json"
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(ours)]) == 0
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(ours)]) == 0  # its own output: replaced


def test_rank_names_the_parameters_with_no_effect(capsys):
    assert main(["rank", str(CASES / "planar2r_horizontal.yaml")]) == 0
    out = capsys.readouterr().out
    assert "n_standard=20 n_base=4" in out
    assert "MX1" in out.split("no effect:")[1] and "ZZ1" not in out.split("no effect:")[1]


@pytest.mark.parametrize("tamper, code", [(None, 0), ("ZZ1 + L1*M2", 1)])
def test_check_accepts_a_correct_file_and_rejects_a_wrong_one(tmp_path, capsys, tamper, code):
    out = tmp_path / "r.json"
    main(["run", str(CASES / "planar2r.yaml"), "--json", str(out)])
    if tamper:
        data = json.loads(out.read_text())
        data["base_parameters"][0]["expression"] = tamper
        out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["check", str(CASES / "planar2r.yaml"), str(out)]) == code
    text = capsys.readouterr().out
    assert ("NOT a correct" in text) == bool(tamper)


def test_check_reads_a_result_file_larger_than_a_mechanism_file_may_be(tmp_path, capsys):
    """A result file is dimsym's own output (tiago_dual's is 2.1 MiB): `check` reads it back
    with the result bounds, not the 2 MiB of a mechanism file (JSON's whitespace pads it here)."""
    from dimsym.io.reading import MAX_FILE_BYTES
    out = tmp_path / "r.json"
    main(["run", str(CASES / "planar2r.yaml"), "--json", str(out)])
    out.write_text(out.read_text() + " " * (MAX_FILE_BYTES + 1))
    capsys.readouterr()
    assert main(["check", str(CASES / "planar2r.yaml"), str(out)]) == 0
    assert "NOT a correct" not in capsys.readouterr().out


def test_check_names_a_term_whose_weight_is_not_its_expressions(tmp_path, capsys):
    """planar2r: ZZR1 = ZZ1 + L1**2*M2; a file whose terms say L1*M2 contradicts itself."""
    out = tmp_path / "r.json"
    main(["run", str(CASES / "planar2r.yaml"), "--json", str(out)])
    data = json.loads(out.read_text())
    term = next(t for t in data["base_parameters"][0]["terms"] if t["parameter"] == "M2")
    assert term["weight"] == "L1**2"
    term["weight"] = "L1"
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["check", str(CASES / "planar2r.yaml"), str(out)]) == 1
    text = capsys.readouterr().out
    assert "terms and expression disagree: base_parameters[0].terms[" in text and "M2 has weight L1" in text
    term["weight"] = "__import__('os')"
    out.write_text(json.dumps(data))
    assert main(["check", str(CASES / "planar2r.yaml"), str(out)]) == 2  # read by the safe reader: refused


def test_check_reads_a_hand_written_result_file(tmp_path, capsys):
    """A result file that dimsym did not write: the shared example's hand derivation."""
    hand = {"n_base": 6, "base_parameters": [{"expression": e} for e in (
        "ZZ1 + L1**2*M2", "MX1 + L1*M2", "MY1", "ZZ2", "MX2", "MY2")]}
    path = tmp_path / "hand.json"
    path.write_text(json.dumps(hand))
    assert main(["check", str(CASES / "planar2r.yaml"), str(path)]) == 0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"base_parameters": [{"expression": "ZZ1 + Q7"}]}))
    assert main(["check", str(CASES / "planar2r.yaml"), str(bad)]) == 2
    assert "base_parameters[0].expression" in capsys.readouterr().err


def test_loops_that_cannot_close_exit_2_naming_the_file(tmp_path, capsys):
    bad = tmp_path / "fourbar.yaml"
    bad.write_text((CASES / "fourbar.yaml").read_text().replace("L0: 0.6", "L0: 1.5"))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "cannot be closed at the nominal geometry" in err


NOT_CLOSING_AWAY_FROM_NOMINAL = """\
name: four-bar whose ground pivot tilts with tw (closes only at tw = 0)
gravity: [0, -9.81, 0]
lengths: {L0: 0.5, L1: 0.2, L2: 0.5, L3: 0.4}
angles: {tw: 0}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0, q0: 1.570796}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0, q0: -1.0}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: L2, theta: q, d: 0, q0: -1.5}
closures:
  - {joint: revolute, a: {body: "3", xyz: [L3, 0, 0]}, b: {body: base, xyz: [L0, 0, 0], rpy: [tw, 0, 0]}}
actuated: ["1"]
"""


def test_check_does_not_confirm_what_it_could_not_check_at_redrawn_geometries(tmp_path, capsys):
    """Re-drawn geometries of this file cannot be closed: run marks the weights nominal-only
    and check refuses to call the set correct (exit 1), saying why."""
    case, out = tmp_path / "fb.yaml", tmp_path / "fb.json"
    case.write_text(NOT_CLOSING_AWAY_FROM_NOMINAL)
    assert main(["run", str(case), "--json", str(out)]) == 0
    assert "nominal-only=0" not in capsys.readouterr().out
    assert main(["check", str(case), str(out)]) == 1
    text = capsys.readouterr().out
    assert "only 0 of 3 re-drawn geometries" in text and "not confirmed" in text


@pytest.mark.parametrize("tamper", ["1.0*RL4**2", "RL4**2.0"])
def test_check_is_not_fooled_by_decimals_in_a_wrong_expression(tmp_path, capsys, tamper):
    """D3 = RL4 in rx90.yaml: a swapped length matches at the nominal geometry only; a
    decimal 1.0 or 2.0 must not turn the re-drawn checks off."""
    out = tmp_path / "r.json"
    main(["run", str(CASES / "rx90.yaml"), "--json", str(out)])
    data = json.loads(out.read_text())
    zzr1 = data["base_parameters"][0]
    assert "D3**2" in zzr1["expression"]
    zzr1["expression"] = zzr1["expression"].replace("D3**2", tamper)
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["check", str(CASES / "rx90.yaml"), str(out)]) == 1
    assert "NOT a correct set" in capsys.readouterr().out


def test_too_few_samples_are_refused(capsys):
    assert main(["run", str(CASES / "puma560.yaml"), "--samples", "5"]) == 2
    assert "too few rows" in capsys.readouterr().err


def test_batch_keeps_cases_that_share_a_stem_apart(tmp_path, capsys):
    folder = tmp_path / "cases"
    folder.mkdir()
    shutil.copy(CASES / "planar2r.yaml", folder / "robot.yaml")
    shutil.copy(CASES / "scara.yaml", folder / "robot.yml")
    assert main(["batch", str(folder), "--out", str(tmp_path / "out")]) == 0
    names = {json.loads((tmp_path / "out" / f"{s}.result.json").read_text())["mechanism"]
             for s in ("robot_yaml", "robot_yml")}
    assert names == {"planar 2R, vertical plane", "SCARA RRPR"}


def test_a_key_given_twice_is_refused(tmp_path, capsys):
    bad = tmp_path / "dup.yaml"
    bad.write_text((CASES / "planar2r.yaml").read_text() + "lengths: {L1: 0.7}\n")
    assert main(["rank", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "lengths" in err and "given twice" in err


def test_the_entry_point_writes_everything_before_it_leaves(tmp_path):
    """entry() leaves with os._exit: the table on stdout and the result file must be whole."""
    out = tmp_path / "planar2r.result.json"
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", "run", str(CASES / "planar2r.yaml"), "--json", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "ZZR1" in proc.stdout
    assert json.loads(out.read_text())["base_parameters"]


@pytest.mark.parametrize("closed, args, status", [(1, ["rank", str(CASES / "planar2r.yaml")], 0),
                                                   (2, ["rank", "none.yaml"], 2)])
def test_the_entry_point_keeps_the_exit_status_with_a_stream_closed(closed, args, status):
    """`dimsym rank x >&-` (or 2>&-): Python then has no sys.stdout (sys.stderr); entry() must
    still leave with the command's status, not an AttributeError's 1."""
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", *args], capture_output=closed != 1,
                          preexec_fn=lambda: os.close(closed), text=True)
    assert proc.returncode == status, proc.stderr
