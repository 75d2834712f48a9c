"""A named constant at a special nominal value: run and check agree (they are judged by the
rank and the row space of W at a re-drawn geometry, the ground truth of a base set)."""
import json

from dimsym.cli import main

from conftest import CASES

TWISTED = """\
name: 2R whose second axis twists by al
gravity: [0, -9.81, 0]
lengths: {L1: 0.5}
angles: {al: 0}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: al, a: L1, theta: q, d: 0}
"""


def test_a_length_at_zero_is_analysed_with_a_warning_that_check_confirms(tmp_path, capsys):
    """L1 = 0: the rank stays 6 but M2 has no effect there (it regroups into ZZ1 and MX1
    elsewhere): run warns the set holds at the nominal geometry only, and check finds
    exactly that (right at the nominal geometry, outside W's row space at re-drawn ones)."""
    case, out = tmp_path / "l0.yaml", tmp_path / "l0.json"
    case.write_text((CASES / "planar2r.yaml").read_text().replace("L1: 0.5", "L1: 0"))
    assert main(["run", str(case), "--json", str(out)]) == 0
    warnings = json.loads(out.read_text())["warnings"]
    assert any("L1 = 0" in w and "holds at the nominal geometry only" in w and "M2" in w for w in warnings)
    capsys.readouterr()
    assert main(["check", str(case), str(out)]) == 1
    text = capsys.readouterr().out
    assert text.splitlines()[0].startswith("nominal geometry:") and text.splitlines()[0].endswith(": ok")
    assert "outside the row space of W" in text
    assert text.rstrip().endswith("it holds at the nominal geometry only")


def test_a_rank_that_changes_is_refused_and_check_rejects_the_nominal_set(tmp_path, capsys):
    """al = 0 makes the arm planar (rank 6); any other al gives rank 10. run refuses, naming
    the angle; the planar set (run on the same arm with a bare 0) is rejected by check."""
    case = tmp_path / "twisted.yaml"
    case.write_text(TWISTED)
    assert main(["run", str(case)]) == 2
    err = capsys.readouterr().err
    assert "angles.al" in err and "al = 0" in err and "rank 6 there but 10" in err
    planar, out = tmp_path / "planar.yaml", tmp_path / "planar.json"
    planar.write_text(TWISTED.replace("alpha: al", "alpha: 0").replace("angles: {al: 0}\n", ""))
    assert main(["run", str(planar), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["warnings"] == []
    capsys.readouterr()
    assert main(["check", str(case), str(out)]) == 1
    assert "holds at the nominal geometry only" in capsys.readouterr().out
