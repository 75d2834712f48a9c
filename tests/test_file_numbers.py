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


def _nominal_mismatch(result) -> float:
    """The largest difference between a verified weight's expression at the file's values and
    the numeric weight of the numeric stage, relative to it (or to 1e-6 of its parameter's
    largest weight, for weights that vanish there)."""
    geometry = result.to_dict()["geometry"]
    values = {sp.Symbol(k): v for k, v in {**geometry["lengths"], **geometry["angles"]}.items()}
    worst = 0.0
    for p in result.base_parameters:
        scale = max(abs(t.value) for t in p.terms)
        for t in p.terms:
            if t.status is Status.VERIFIED:
                v = float(sp.sympify(t.weight).subs(values))
                worst = max(worst, abs(v - t.value) / max(abs(t.value), 1e-6 * scale))
    return worst


@pytest.mark.parametrize("robot, named, exact", [
    ("romeo_small", True, 1e-9), ("romeo_laas_small", True, 1e-9), ("romeo_laas_small", False, 1e-9),
    # romeo's own numeric weights, of thousands, hold to about 1e-8 (they move that much with the seed)
    pytest.param("romeo", False, 1e-7, marks=pytest.mark.slow)])
def test_romeo_every_weight_verified_exactly_and_pinocchio_s_torques(robot, named, exact, tmp_path, capsys):
    """example-robot-data's romeo URDFs (read from the installed package). With --name-angles
    the shoulders' CAD angles (rpy triples) give weights whose angle coefficients need a trig
    family of degree 2 in each of three angles, 125 monomials a length monomial, and
    coefficients that are numbers of the file (one 3.2e-7 from 111/5, which verification at
    1e-6 would not tell from it: the expression must equal the numeric weight at the file's
    values to 1e-9). By default the angles are numbers of the file; romeo's coupled fingers
    (axes 7 degrees apart) then give weights of thousands, whose rounding is no weight. Every
    weight verified, and `check --physics` against pinocchio's own model."""
    from dimsym.cli import main

    from robot_data import robot_file
    path = robot_file(f"romeo_description/urdf/{robot}.urdf")
    result = dimsym.analyze(dimsym.load(path, name_angles=named))
    assert bool(result.mechanism.angles) == named
    assert result.status_counts()["numeric"] == 0, result.status_counts()
    assert _nominal_mismatch(result) < exact
    out = tmp_path / f"{robot}.json"
    out.write_text(result.to_json())
    assert main(["check", str(path), str(out), "--physics"] + (["--name-angles"] if named else [])) == 0
    assert "physics (pinocchio URDF model" in capsys.readouterr().out


CAD_AXIS = """<robot name="cad45"><link name="base"/>
<link name="l1"><inertial><origin xyz="0.1376 -0.0640 0.1372"/><mass value="1.780"/><inertia ixx="0.02838" ixy="-0.00018" ixz="0.00010" iyy="0.04128" iyz="-0.00094" izz="0.03849"/></inertial></link>
<link name="l2"><inertial><origin xyz="0.0345 -0.0176 0.0971"/><mass value="2.384"/><inertia ixx="0.02892" ixy="-0.00019" ixz="-0.00059" iyy="0.02469" iyz="-0.00048" izz="0.02093"/></inertial></link>
<link name="l3"><inertial><origin xyz="-0.0299 0.0213 0.1452"/><mass value="2.376"/><inertia ixx="0.05216" ixy="-0.00045" ixz="-0.00068" iyy="0.04165" iyz="0.00094" izz="0.04757"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.25 0 0" rpy="0.3 0 0"/><axis xyz="0 {c} {s}"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
<joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/><axis xyz="0 {c} {s}"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
</robot>"""


@pytest.mark.parametrize("c, s", [("0.7071068", "0.7071064"),  # 45 degrees as CAD writes it: cot^2 = 1.0000011
                                  ("0.70710677", "0.70710683"),  # as float32 writes it: cot = 0.99999992
                                  ("0.8660254", "0.5000003")])  # 30 degrees, 6e-7 off: cot^2 = 2.9999963738
def test_a_number_of_the_file_near_a_rational_is_not_taken_for_it(c, s, tmp_path):
    """An arm whose tilted axes are numbers of the file within 1e-6 of a rational's angle (a
    review's cases): a weight written with the rational passes verification at re-drawn
    geometries (1e-6) but not the numeric weight at the file's values nor the row-space check;
    every expression must equal its numeric weight there, and the set be correct."""
    path = tmp_path / "cad.urdf"
    path.write_text(CAD_AXIS.format(c=c, s=s))
    result = dimsym.analyze(path)
    assert _nominal_mismatch(result) < 1e-8
    assert check_result(result.mechanism, result.to_dict()).ok
