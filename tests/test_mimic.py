"""Weights of joints coupled by URDF <mimic> multipliers, written with the file's numbers.

The gripper (tests/data/mimic/mimic_gripper.urdf, written for this test): a palm on two
wrist joints carries a drive (the master) and fingers that follow it, all about the palm's z
axis: a finger, two parallel links and a tip at multiplier -0.5 (the tip turns back on the
finger, so it only translates) and a finger of its own at 1.3. What the tests expect is
derived here from the file's numbers, not from dimsym:

- A body turning about the palm's z at rate k relative to the palm (k q_drive) enters the
  equations with its ZZ as a + k b + k^2 c (its rotation seen by the palm's rows, by the
  drive's row, and its own acceleration in the drive's row), so the ZZ of a body at a fourth
  rate regroups into those at three others by Lagrange interpolation over the rates: the
  weights are rationals of the multipliers (13/25 from 1.3 and -0.5).
- The translating tip's first moments are carried by the first moments of the three bodies
  that turn at the finger's rate, through the 3x3 system of their pivots (x_i, y_i, 1):
  Cramer's rule, whose determinant is twice the area of their triangle (pr2's gripper).
"""
import xml.etree.ElementTree as ET
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.errors import InputError
from dimsym.io.parse import load
from dimsym.numeric.geometry import ratio_denominator
from dimsym.symbolic.fitting.items import small_rational
from dimsym.types import Status

GRIPPER = Path(__file__).parent / "data" / "mimic" / "mimic_gripper.urdf"
TURNING = ("palm", "drive", "l_finger", "l_parallel", "r_parallel", "l_tip", "r_finger")  # about the palm's z


def _rates() -> dict[str, Fraction]:
    """Each body's rate about the palm's z relative to the palm, in units of the drive's: the
    sum over the joints from the palm of (multiplier, as the file's decimal) * (axis z sign)."""
    joints = {j.find("child").get("link"): j for j in ET.parse(GRIPPER).getroot().findall("joint")}

    def rate(link: str) -> Fraction:
        if link == "palm":
            return Fraction(0)
        joint = joints[link]
        mimic = joint.find("mimic")
        own = Fraction(mimic.get("multiplier")) if mimic is not None else Fraction(1)
        sign = Fraction(joint.find("axis").get("xyz").split()[2])
        return rate(joint.find("parent").get("link")) + own * sign

    return {b: rate(b) for b in TURNING}


def _lagrange(nodes: dict[str, Fraction], at: Fraction) -> dict[str, Fraction]:
    """The Lagrange basis over the nodes' rates, at `at`: the weights w with
    sum w_j (1, k_j, k_j^2) = (1, at, at^2)."""
    out = {}
    for j, kj in nodes.items():
        w = Fraction(1)
        for m, km in nodes.items():
            if m != j:
                w *= (at - km) / (kj - km)
        out[j] = w
    return out


@pytest.fixture(scope="module")
def result():
    return dimsym.analyze(GRIPPER)


def _weights(result) -> dict[tuple[str, str], sp.Expr]:
    """(lead, parameter) -> weight."""
    return {(p.lead, t.parameter): sp.sympify(t.weight) for p in result.base_parameters for t in p.terms}


def test_every_weight_of_the_gripper_is_verified(result):
    terms = [t for p in result.base_parameters for t in p.terms]
    assert all(t.status is Status.VERIFIED for t in terms)
    assert check_result(result.mechanism, result.to_dict()).ok


def test_pinocchio_s_own_model_of_the_file_gives_the_same_torques(result, tmp_path, capsys):
    """dimsym check --physics: W_b phi_b against pinocchio's URDF model, mimic joints projected."""
    from dimsym.cli import main
    out = tmp_path / "result.json"
    out.write_text(result.to_json())
    assert main(["check", str(GRIPPER), str(out), "--physics"]) == 0
    assert "physics (pinocchio URDF model" in capsys.readouterr().out


def test_the_zz_weights_are_the_lagrange_basis_of_the_multipliers(result):
    rates = _rates()
    assert rates["l_finger"] == Fraction(-1, 2) and rates["r_finger"] == Fraction(13, 10)
    weights = _weights(result)
    leads = {b for b in TURNING if any(lead == "ZZ" + b for lead, _ in weights)}
    assert leads == {"palm", "drive", "l_finger"}  # three distinct rates: 0, 1, -1/2
    nodes = {b: rates[b] for b in leads}
    for body in set(TURNING) - leads:
        for lead, w in _lagrange(nodes, rates[body]).items():
            written = weights.get(("ZZ" + lead, "ZZ" + body), sp.Integer(0))
            assert written == sp.Rational(w.numerator, w.denominator), (lead, body, written, w)
    assert weights[("ZZdrive", "ZZr_finger")] == sp.Rational(39, 25)  # 1.3 * 1.8 / 1.5, printed exactly


def test_the_tip_s_first_moments_are_cramer_s_rule_over_the_three_pivots(result):
    weights = _weights(result)
    symbols = {s.name: s for w in weights.values() for s in w.free_symbols}
    rng = np.random.default_rng(5)
    pivots = ("l_finger", "l_parallel", "r_parallel")
    for _ in range(3):
        at = {s: result.mechanism.geometry[n] * rng.uniform(0.6, 1.6) for n, s in symbols.items()}
        value = {n: at[s] for n, s in symbols.items()}
        A = np.array([[value[f"L_{b}_x"] for b in pivots], [value[f"L_{b}_y"] for b in pivots], [1.0, 1.0, 1.0]])
        for moment, rhs_row in (("MX", 0), ("MY", 1)):
            for axis in ("x", "y"):
                rhs = np.zeros(3)
                rhs[rhs_row] = value[f"L_l_tip_{axis}"]
                expected = np.linalg.solve(A, rhs)
                first = "MX" if axis == "x" else "MY"
                got = [float(weights.get((first + b, moment + "l_tip"), sp.Integer(0)).subs(at)) for b in pivots]
                assert got == pytest.approx(expected, rel=1e-10, abs=1e-12), (moment, axis)


def test_the_ratio_denominator_is_the_file_s_decimals(tmp_path):
    assert ratio_denominator(load(GRIPPER)) == 10  # -0.5 and 1.3: 1/2 and 13/10
    text = GRIPPER.read_text().replace('multiplier="1.3"', 'multiplier="1.0472"')
    path = tmp_path / "g.urdf"
    path.write_text(text)
    assert ratio_denominator(load(path)) == 2  # 1.0472 = 1309/1250 is no simple rational


@pytest.mark.parametrize("x, denominator, expected", [
    (5.29, 10, Fraction(529, 100)), (5.29, 1, None), (0.52 + 3e-8, 10, Fraction(13, 25)),
    (0.52 + 1e-5, 10, None), (1 / 3, 10, Fraction(1, 3)), (0.01, 10, Fraction(1, 100)), (1.0472, 10, None)])
def test_a_coefficient_is_a_rational_of_the_coupling_ratios_only_where_it_is_one(x, denominator, expected):
    assert small_rational(x, denominator) == expected


def test_a_mimic_naming_a_joint_without_its_prefix_is_refused_naming_the_candidates(tmp_path):
    """alex_psyonic_hands: `<mimic joint="index_q1">` in a robot of Left_index_q1 and Right_index_q1."""
    joint = ("<joint name='{0}' type='revolute'><parent link='{1}'/><child link='{2}'/><axis xyz='0 0 1'/>"
             "<limit lower='-1' upper='1' effort='1' velocity='1'/>{3}</joint>")
    links = "".join(f"<link name='{n}'/>" for n in ("base", "l1", "l2", "r1"))
    text = (f"<robot name='hands'>{links}" + joint.format("Left_q1", "base", "l1", "")
            + joint.format("Left_q2", "l1", "l2", "<mimic joint='q1'/>") + joint.format("Right_q1", "base", "r1", "")
            + "</robot>")
    path = tmp_path / "hands.urdf"
    path.write_text(text)
    with pytest.raises(InputError, match="got 'q1' .no such joint; Left_q1, Right_q1 end in that name"):
        load(path)
