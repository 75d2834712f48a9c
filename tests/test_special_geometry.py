"""A named constant at a special nominal value: run and check agree (they are judged by the
rank and the row space of W at a re-drawn geometry, the ground truth of a base set)."""
import copy
import json
import math

import pytest

import dimsym
from dimsym.checks import verify
from dimsym.checks.verify import check_result
from dimsym.cli import main
from dimsym.errors import MechanismError
from dimsym.types import ObservationSpec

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


# A tree whose twists t2 + pi/2 (bodies 2 and 5) the re-draws of `check` (seed 0) put at 0.0016 rad
# in their second geometry: the false alarm of a review (check called run's verified set wrong).
NEAR_SPECIAL = """\
name: tree with twists near pi/2
convention: mdh
gravity: [0, 0, -9.81]
lengths: {L1: 0.331, L2: 0.587, L3: 0.094, L4: 0.384}
angles: {t1: 1.661, t2: -0.177}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: t1 + pi/2, a: L4 + L3, theta: q, d: 0.247}
  - {name: "2", parent: "1", joint: revolute, alpha: t2 + pi/2, a: L4, theta: q, d: L1}
  - {name: "3", parent: "1", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: L1}
  - {name: "4", parent: "3", joint: revolute, alpha: -pi/2, a: L3, theta: q, d: 0.105}
  - {name: "5", parent: "1", joint: revolute, alpha: t2 + pi/2, a: L2, theta: q, d: L4}
"""


@pytest.fixture(scope="module")
def near_special(tmp_path_factory):
    """The tree's inertia part as `dimsym run --part inertia` gives it: (mechanism, result file)."""
    path = tmp_path_factory.mktemp("near_special") / "tree.yaml"
    path.write_text(NEAR_SPECIAL)
    result = dimsym.analyze(path, part="inertia")
    assert result.status_counts()["numeric"] == result.status_counts()["nominal-only"] == 0  # all verified
    return result.mechanism, result.to_dict()


def test_a_geometry_near_a_special_one_is_drawn_again_not_a_verdict(near_special):
    """check (seed 0) re-draws t2 at -pi/2 + 0.0016, where the W of the inertia part has s_27 at
    1.5e-7 of s_1 and run's rows were 1.6e-6 off its computed row space (the test is at 3.6e-9):
    the set was called wrong. That geometry is drawn again, and the set, verified by run and
    in W's row space at every geometry that can judge, is correct."""
    mech, data = near_special
    report = check_result(mech, data, spec=ObservationSpec(observation="hg", part="inertia"))
    assert report.ok, report.lines()
    assert report.redraws_done == 3
    assert any("drawn again" in n and "row space" in n for n in report.notes), report.notes


def _judge(near_special, t2):
    """The tree's set checked at the nominal geometry with t2 moved (None: the nominal one)."""
    mech, data = near_special
    names, coefs, _ = verify.coefficient_rows(mech, data, "<result>")
    coefficients = verify.coefficient_function(coefs, list(mech.geometry), len(mech.parameter_names))
    claimed = verify.ClaimedSet(mech, names, coefficients, ObservationSpec(observation="hg", part="inertia"))
    nominal = claimed.check_at(mech.geometry, label="nominal")
    return claimed.check_at({**mech.geometry, "t2": t2}, label="moved", nominal=nominal)


@pytest.mark.parametrize("delta, why", [(1.6e-3, "row space"), (1e-4, "rank 23")])
def test_a_twist_near_zero_cannot_judge(near_special, delta, why):
    """A twist of 0.0016 rad: W's row space is known to about 5e-6 (s_28 / s_27), far coarser
    than the residual test; 1e-4: the rank is 23, not 27. Either is an undrawable geometry
    (MechanismError, which the pool replaces), not a verdict."""
    with pytest.raises(MechanismError, match=why):
        _judge(near_special, -math.pi / 2 + delta)


def test_a_twist_away_from_zero_judges_and_the_set_is_in_the_row_space(near_special):
    """The same set at twists of 0.3 rad: W judges, every expression is in its row space."""
    check = _judge(near_special, -math.pi / 2 + 0.3)
    assert check.consistent(len(near_special[1]["base_parameters"])) and not check.outside


@pytest.mark.parametrize("old, new, caught", [
    ("(L1**2 + L3**2)*M4", "(L1**2 + 100001*L3**2/100000)*M4", "nominal"),  # a weight 1e-5 off
    (" + 2*L1*MZ3", "", "nominal"),  # a term dropped
    ("(L1**2 + L3**2)*M4", "(L1**2 + 500*L3**3/47)*M4", "re-drawn"),  # right at the nominal L3 = 47/500 only
])
def test_a_wrong_set_is_still_wrong_where_a_geometry_is_drawn_again(near_special, old, new, caught):
    """ZZR1 changed (its terms left out, so that the row space test alone judges it): outside
    W's row space at the nominal geometry, or at every re-drawn one for a weight right at the
    nominal geometry only, though the geometry near a special one is drawn again."""
    mech, data = near_special
    data = copy.deepcopy(data)
    row = next(r for r in data["base_parameters"] if r["name"] == "ZZR1")
    del row["terms"]
    assert check_result(
        mech, data, spec=ObservationSpec(observation="hg", part="inertia")
    ).ok  # the control: the row as run wrote it
    assert old in row["expression"]
    row["expression"] = row["expression"].replace(old, new)
    report = check_result(mech, data, spec=ObservationSpec(observation="hg", part="inertia"))
    assert report.wrong and not report.ok
    assert any("drawn again" in n for n in report.notes)
    outside = [c.outside for c in report.checks]
    if caught == "nominal":
        assert outside[0] == ["ZZR1"]
    else:
        assert report.nominal_only and outside == [[]] + [["ZZR1"]] * 3


def test_a_set_no_re_drawn_geometry_can_judge_is_not_confirmed(near_special, monkeypatch):
    """With margins that let no re-drawn W judge (every one has some uncertainty), the correct
    set is neither correct nor wrong: not confirmed, with the reason in the notes."""
    monkeypatch.setattr(verify, "JUDGE_MARGIN", 0.0)
    monkeypatch.setattr(verify, "NOMINAL_MARGIN", 0.0)
    mech, data = near_special
    report = check_result(mech, data, spec=ObservationSpec(observation="hg", part="inertia"))
    assert report.redraws_done == 0 and not report.ok and not report.wrong
    assert report.verdict.startswith("not confirmed")
    assert any("cannot judge the set" in line for line in report.lines())
    assert any("drawn again" in n and "row space" in n for n in report.notes)
