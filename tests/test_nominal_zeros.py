"""A weight that is zero at the file's geometry because of a number of the file: a hand
turned by -pi/4 about z (the MuJoCo Panda's hand in miniature; tests/test_menagerie.py runs the
shipped one) on a two-joint arm, a finger sliding in the hand. The finger's inertia regroups
into link 2 as R I R^T with R the rotation about z by yaw, so the weight of XYfinger in XYRl2 is cos(2 yaw),
0 at yaw = -pi/4 (1e-16 in floating point). The yaw is a slot of the search (re-drawn, so
that weight moves there); written in the file's constants it is 0, which is no term, and every
other weight is verified. The expected coefficients are computed here from the file's rpy."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym.checks.physics import check_physics
from dimsym.checks.verify import check_result
from dimsym.io.parse import load

LIMIT = '<limit lower="-3" upper="3" effort="10" velocity="1"/>'
HAND = f"""<robot name="turned_hand">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.05"/><mass value="1.2"/>
    <inertia ixx="0.03" ixy="0.001" ixz="0.002" iyy="0.025" iyz="0.003" izz="0.02"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0.01 0.02"/><mass value="0.9"/>
    <inertia ixx="0.02" ixy="0.002" ixz="0.001" iyy="0.018" iyz="0.001" izz="0.015"/></inertial></link>
  <link name="hand"><inertial><origin xyz="0.01 0.005 0.03"/><mass value="0.5"/>
    <inertia ixx="0.004" ixy="0.0005" ixz="0.0003" iyy="0.003" iyz="0.0002" izz="0.002"/></inertial></link>
  <link name="finger"><inertial><origin xyz="0.002 0.01 0.02"/><mass value="0.1"/>
    <inertia ixx="0.0004" ixy="0.00005" ixz="0.00003" iyy="0.0003" iyz="0.00002" izz="0.0002"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="hand_joint" type="fixed"><parent link="l2"/><child link="hand"/>
    <origin xyz="0 0 0.1" rpy="0 0 -0.7853981633974483"/></joint>
  <joint name="finger_joint" type="prismatic"><parent link="hand"/><child link="finger"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>{LIMIT}</joint>
</robot>
"""


@pytest.fixture(scope="module")
def turned(tmp_path_factory):
    path = tmp_path_factory.mktemp("turned") / "turned_hand.urdf"
    path.write_text(HAND)
    mech = load(path)
    return path, mech, dimsym.analyze(mech)


def _xy_row_of_the_turned_inertia(path) -> dict[str, float]:
    """The coefficients of XX, XY, YY of a body in XY of its parent's frame, rotated by the
    file's hand yaw: (R I R^T)[0, 1] = R00 R10 XX + (R00 R11 + R01 R10) XY + R01 R11 YY."""
    yaw = float(ET.fromstring(path.read_text()).find("joint[@name='hand_joint']/origin").get("rpy").split()[2])
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s], [s, c]])
    return {"XX": R[0, 0] * R[1, 0], "XY": R[0, 0] * R[1, 1] + R[0, 1] * R[1, 0], "YY": R[0, 1] * R[1, 1]}


def test_every_weight_is_verified_and_the_vanishing_one_is_no_term(turned):
    path, mech, result = turned
    assert result.status_counts()["numeric"] == 0 and result.status_counts()["nominal-only"] == 0
    assert not result.warnings
    lead = next(p for p in result.base_parameters if p.lead == "XYl2")
    weight = {t.parameter: float(sp.sympify(t.weight)) for t in lead.terms}
    expected = _xy_row_of_the_turned_inertia(path)
    assert abs(expected["XY"]) < 1e-15  # the weight zero at the file's yaw only
    for kind, value in expected.items():
        assert weight.get(kind + "finger", 0.0) == pytest.approx(value, abs=1e-12), kind
    assert "XYfinger" not in weight
    assert check_result(mech, result.to_dict()).ok


def test_pinocchio_s_own_model_of_the_file_gives_the_same_torques(turned):
    """check --physics: W_b phi_b against pinocchio's URDF model of the file, and its rank."""
    path, mech, result = turned
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok, "\n".join(report.lines())
    assert report.rank == result.n_base == 12
