"""Weights whose coefficients are numbers of the file: a joint axis tilted by an angle that is
no multiple of pi/12 gives coefficients such as cot(10 deg), which no small rational is.

The tilted arm (tests/data/tilted/tilted_arm.urdf, written for this test): a vertical first
joint, then two joints about the axis (0, cos a, sin a), a = 10 deg, the three links apart
along x by the named lengths L_j2_x and L_j3_x. Regrouping the inertia of a body turning
about that axis into its own frame moves YY by the axis' tilt, so the weights of YY are
cot(a), cot(a)^2 and 1/sin(a)^2 (times the named lengths where they cross a joint); the
numbers are read here from the file, not from dimsym.
"""
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.types import Status

ARM = Path(__file__).parent / "data" / "tilted" / "tilted_arm.urdf"


def _file_angle() -> float:
    """The tilt of the joints' axis from the file: atan2(z, y) of <axis xyz="0 y z">."""
    axis = ET.parse(ARM).getroot().find("joint[@name='j2']/axis").get("xyz").split()
    return math.atan2(float(axis[2]), float(axis[1]))


@pytest.fixture(scope="module")
def result():
    return dimsym.analyze(ARM)


def test_every_weight_of_the_tilted_arm_is_verified(result):
    assert result.n_base == 15  # pinocchio's rank, checked below through the row space
    assert all(t.status is Status.VERIFIED for p in result.base_parameters for t in p.terms)
    assert check_result(result.mechanism, result.to_dict()).ok


def test_the_coefficients_are_the_file_angle_s_cotangents(result):
    a = _file_angle()
    expected = {1 / math.tan(a), 1 / math.tan(a) ** 2, 1 / math.sin(a) ** 2, 1 / math.tan(a) ** 2 - 1}
    floats = {abs(float(n)) for p in result.base_parameters for t in p.terms
              for n in sp.sympify(t.weight).atoms(sp.Float)}
    assert floats, "a tilted axis gives coefficients that are numbers of the file"
    for f in floats:
        assert min(abs(f - e) / e for e in expected) < 1e-10, f


def test_a_weight_across_the_tilted_joint_is_written_in_the_named_length(result):
    """ZZR of link 1 holds YY of link 3 with cot(a)^2, and M of link 3 with L_j2_x^2 + cot(a)^2 L_j3_x^2."""
    cot2 = 1 / math.tan(_file_angle()) ** 2
    lead = next(p for p in result.base_parameters if p.lead == "ZZl1")
    weight = {t.parameter: sp.sympify(t.weight) for t in lead.terms}
    at = {sp.Symbol("L_j2_x"): 0.7, sp.Symbol("L_j3_x"): 1.3}
    assert float(weight["YYl3"]) == pytest.approx(cot2, rel=1e-10)
    assert float(weight["Ml3"].subs(at)) == pytest.approx(0.7 ** 2 + cot2 * 1.3 ** 2, rel=1e-10)


def test_pinocchio_s_own_model_of_the_file_gives_the_same_torques(result, tmp_path, capsys):
    """dimsym check --physics: torques W_b phi_b against pinocchio's URDF model of the file."""
    from dimsym.cli import main
    out = tmp_path / "result.json"
    out.write_text(result.to_json())
    assert main(["check", str(ARM), str(out), "--physics"]) == 0
    assert "physics (pinocchio URDF model" in capsys.readouterr().out


@pytest.mark.parametrize("x, expected", [(1 / math.tan(math.radians(10)), 5.67128181962),
                                         (-math.sqrt(2) * 0.3, -0.424264068712),
                                         (0.9999997607, None),  # an inexact 1, not a number of the file
                                         (2 / 3 + 4e-7, None), (139.0001623, 139.0001623)])
def test_a_coefficient_is_a_number_of_the_file_unless_it_is_near_a_small_rational(x, expected):
    from dimsym.symbolic.fitting.items import file_number
    assert file_number(x) == expected
