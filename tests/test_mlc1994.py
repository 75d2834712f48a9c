"""--method mlc1994: Theorem 5's closed-form set (1994) against independent evidence.

Each serial case: the count equals the rank of W (and the reference table), `dimsym check`
accepts the set at re-drawn geometries, and `dimsym equiv` finds it equivalent to the
Iriarte set (two independent methods, one a numeric search, one a closed form, giving the
same identifiable space). The planar 2R set is compared with the hand derivation term by
term; chains built to reach the theorem's other branches (a prismatic joint between r and
s, one before r, a named twist angle) are checked the same way."""
import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.cli import main
from dimsym.errors import MechanismError
from dimsym.pipeline import numeric_stage

from conftest import CASES

REFERENCE = {"planar2r": 6, "planar2r_dh": 6, "planar2r_horizontal": 4, "planar3r": 9, "planar3r_horizontal": 7,
             "scara": 8, "stanford": 33, "puma560": 36, "puma560_dh": 36, "rx90": 36, "rx90_generic": 36,
             "kuka_iiwa": 43}
SLOW = {"puma560", "puma560_dh", "kuka_iiwa", "rx90_generic"}


def _data(result) -> dict:
    return result.to_dict() if hasattr(result, "to_dict") else result.to_json()


def _cross_check(mech, expected: int | None = None):
    closed = dimsym.analyze(mech, method="mlc1994")
    rank = numeric_stage(mech)[0].rank
    assert closed.n_base == len(closed.base_parameters) == rank
    if expected is not None:
        assert rank == expected
    assert not closed.warnings  # the count and the row space of W at the nominal geometry
    report = check_result(mech, _data(closed))
    assert report.ok, report.lines()
    eq = dimsym.equivalence(dimsym.analyze(mech), closed, mech)
    assert eq.equivalent, eq.verdict()
    return closed, eq


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in SLOW else c for c in REFERENCE])
def test_theorem5_is_a_base_set_equivalent_to_the_iriarte_set(case):
    _cross_check(dimsym.load(CASES / f"{case}.yaml"), REFERENCE[case])


def test_planar2r_set_is_the_hand_derivation():
    """Composite body 1 about O1: ZZ1 + ZZ2 + L1^2 M2 and first moment MX1 + L1 M2."""
    result = dimsym.analyze(CASES / "planar2r.yaml", method="mlc1994")
    L1, ZZ1, ZZ2, M2, MX1, MY1, MX2, MY2 = sp.symbols("L1 ZZ1 ZZ2 M2 MX1 MY1 MX2 MY2")
    assert result.expressions == {"UZZ1": ZZ1 + ZZ2 + L1**2 * M2, "KX1": MX1 + L1 * M2, "KY1": MY1,
                                  "UZZ2": ZZ2, "KX2": MX2, "KY2": MY2}


RPRR = """
name: R P R R, prismatic between r and s, named twist
convention: mdh
gravity: [0, 0, -9.81]
lengths: {L3: 0.3, D4: 0.25, R2: 0.1}
angles: {tw: 0.7}
bodies:
  - {name: "1", parent: base, joint: revolute,  alpha: 0,     a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: prismatic, alpha: -pi/2, a: 0,  theta: 0, d: q, q0: 0.4}
  - {name: "3", parent: "2",  joint: revolute,  alpha: tw,    a: L3, theta: q, d: R2}
  - {name: "4", parent: "3",  joint: revolute,  alpha: pi/2,  a: D4, theta: q, d: 0}
actuated: ["1", "2", "3", "4"]
"""

PRR = """
name: P R R, a horizontal slider before two vertical revolutes
convention: mdh
gravity: [0, 0, -9.81]
lengths: {L2: 0.4}
bodies:
  - {name: "1", parent: base, joint: prismatic, alpha: pi/2, a: 0,  theta: 0, d: q}
  - {name: "2", parent: "1",  joint: revolute,  alpha: -pi/2, a: 0, theta: q, d: 0}
  - {name: "3", parent: "2",  joint: revolute,  alpha: 0,    a: L2, theta: q, d: 0}
actuated: ["1", "2", "3"]
"""


def test_a_prismatic_joint_between_r_and_s_gives_the_kappa_elements(write_case):
    closed, _ = _cross_check(dimsym.load(write_case(RPRR)))
    names = [p.name for p in closed.base_parameters]
    assert "KA2" in names and "KB2" in names and "MH2" in names  # item 5 and item 3 of Theorem 5


def test_a_slider_before_r_makes_delta_one(write_case):
    """Joint 2 is vertical (parallel to g) but the slider in front of it is not: (k_2)_x,y stay."""
    closed, _ = _cross_check(dimsym.load(write_case(PRR)))
    names = [p.name for p in closed.base_parameters]
    assert {"KX2", "KY2", "MH1"} <= set(names)


FRICTION = {"planar2r_friction": 11, "planar3r_horizontal_friction": 15, "scara_friction": 19,
            "stanford_friction": 49, "rx90_friction": 52, "puma560_friction": 52}


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in ("rx90_friction", "puma560_friction")
                                  else c for c in FRICTION])
def test_theorem5_with_armature_and_friction_is_the_iriarte_set(case):
    """IA joins UZZ of r, and of s where u_s is normal to u_r (Khalil's R-c: the RX-90's ZZR1 and
    ZZR2 hold IA1 and IA2), every other IA and each FV, FC is an element of its own."""
    closed, _ = _cross_check(dimsym.load(CASES / f"{case}.yaml"), FRICTION[case])
    joined = {p.name: {t.parameter for t in p.terms} for p in closed.base_parameters}
    if case == "rx90_friction":
        assert "IA1" in joined["UZZ1"] and "IA2" in joined["UZZ2"] and joined["IA3"] == {"IA3"}


@pytest.mark.parametrize("case, why", [
    ("torso_two_arms.yaml", "serial chain"), ("fourbar.yaml", "closed loops")])
def test_what_theorem5_does_not_cover_is_refused(case, why):
    with pytest.raises(MechanismError, match=why):
        dimsym.analyze(CASES / case, method="mlc1994")


@pytest.mark.parametrize("source", ["gamma_b", "urdf_like.yaml", "urdf/ur5_robot.urdf"])
def test_chains_not_in_normal_frames_are_converted(write_case, source):
    """Rows with Khalil's gamma and b, origin rows with named rpy, a URDF whose joints turn about
    y: each joint frame is turned and shifted along its axis onto the common normal (the
    modified-DH frame), and the set is Theorem 5's, equivalent to the default method's."""
    if source == "gamma_b":
        path = write_case(PRR.replace("a: L2, theta: q, d: 0}", "a: L2, theta: q, d: 0, gamma: 0.3, b: 0.1}"))
    else:
        path = CASES / source
    closed, _ = _cross_check(dimsym.load(path))
    assert not any(f.atoms(sp.Float) and any(float(x) == int(x) for x in f.atoms(sp.Float))
                   for p in closed.base_parameters for f in [p.expression])  # no 1.0*L**2


def test_a_closed_form_that_does_not_fit_is_refused(monkeypatch):
    """A Theorem 5 set that W does not confirm (here its last element dropped) is never printed."""
    import dimsym.theory.mlc1994 as mlc
    real = mlc.theorem5_set
    monkeypatch.setattr(mlc, "theorem5_set", lambda mech: (real(mech)[0][:-1], real(mech)[1]))
    with pytest.raises(MechanismError, match="Theorem 5's set does not fit"):
        dimsym.analyze(CASES / "planar2r.yaml", method="mlc1994")


COAXIAL = """
name: two coaxial revolutes and a third one
convention: mdh
gravity: GRAVITY
lengths: {D2: 0.2, L3: 0.35}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: 0,  theta: q, d: D2}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: L3, theta: q, d: 0}
actuated: ["1", "2", "3"]
"""


@pytest.mark.parametrize("gravity, delta2", [("[0, 0, -9.81]", 0), ("[0, -9.81, 0]", 1)])
def test_coaxial_joints_along_gravity_make_delta_zero(write_case, gravity, delta2):
    """Joint 2 sits on joint 1's axis (offset D2 along it): with the axes along g, neither
    gravity nor the inertia matrix sees (k_2)_x,y (δ_2 = 0); across g, gravity does."""
    closed, _ = _cross_check(dimsym.load(write_case(COAXIAL.replace("GRAVITY", gravity))))
    names = {p.name for p in closed.base_parameters}
    assert ({"KX2", "KY2"} <= names) == bool(delta2) and {"KX3", "KY3"} <= names


def test_cli_run_mlc1994_writes_a_file_that_check_and_equiv_accept(tmp_path, capsys):
    case = str(CASES / "scara.yaml")
    closed, search = tmp_path / "t5.json", tmp_path / "iriarte.json"
    assert main(["run", case, "--method", "mlc1994", "--json", str(closed)]) == 0
    assert "UZZ1 = " in capsys.readouterr().out
    assert main(["check", case, str(closed)]) == 0
    assert main(["run", case, "--json", str(search)]) == 0
    capsys.readouterr()
    assert main(["equiv", case, str(search), str(closed)]) == 0
    assert "equivalent: b = M a" in capsys.readouterr().out
