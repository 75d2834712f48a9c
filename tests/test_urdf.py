"""URDF reading: the kinematics are exactly the URDF's (pinocchio's own reader is the
independent check), the symbol rules of docs/FORMAT.md, and hostile files refused."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dimsym.errors import InputError
from dimsym.io import convert
from dimsym.io.parse import parse_mechanism
from dimsym.io.urdf import urdf_document
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import sample_matrix

from robot_data import TALOS_FULL, TALOS_REDUCED, robot_file

ROBOTS = Path(__file__).resolve().parent.parent / "cases" / "urdf"


def tree_mechanism(path, **options):
    """The URDF's tree (couplings left out: they project W, they do not change the tree)."""
    doc = urdf_document(path, **options)
    doc.pop("couplings", None)
    return parse_mechanism(doc, str(path))


def urdf_joint_bodies(path) -> dict[str, str]:
    """URDF joint name -> the dimsym body of its child link."""
    import xml.etree.ElementTree as ET
    root = ET.parse(path).getroot()
    return {j.get("name"): convert.sanitised(j.find("child").get("link")) for j in root.findall("joint")}


def compare_with_pinocchio(path, samples=4, keep_fixed=False):
    """dimsym's tree regressor against pinocchio's regressor of the URDF model itself, at the
    same random states: Y equal joint by joint, W = Y_urdf P, and the same rank."""
    mech = tree_mechanism(path, keep_fixed=keep_fixed)
    model = build_model(mech)
    reference = pin.buildModelFromUrdf(str(path))
    assert reference.nv == model.pin_model.nv
    child = urdf_joint_bodies(path)
    # dimsym joint index of each pinocchio-URDF joint (1..njoints-1)
    ours = [model.joint_id[child[reference.names[j]]] for j in range(1, reference.njoints)]
    vidx = [model.pin_model.joints[i].idx_v for i in ours]
    rng = np.random.default_rng(3)
    rd, dd = reference.createData(), model.pin_model.createData()
    Ws, Ys = [], []
    for _ in range(samples):
        angle, v, a = (rng.uniform(-np.pi, np.pi, reference.nv), rng.standard_normal(reference.nv),
                       rng.standard_normal(reference.nv))
        q = np.zeros(reference.nq)
        qo, vo, ao = np.zeros(model.pin_model.nq), np.zeros(model.pin_model.nv), np.zeros(model.pin_model.nv)
        for k in range(reference.njoints - 1):
            j = reference.joints[k + 1]
            t = angle[j.idx_v]  # a continuous joint is (cos, sin) in pinocchio's q
            q[j.idx_q:j.idx_q + j.nq] = [np.cos(t), np.sin(t)] if j.nq == 2 else [t]
            qo[vidx[k]], vo[vidx[k]], ao[vidx[k]] = t, v[j.idx_v], a[j.idx_v]
        Y_ref = pin.computeJointTorqueRegressor(reference, rd, q, v, a)
        Y_ours = pin.computeJointTorqueRegressor(model.pin_model, dd, qo, vo, ao)
        rows = [reference.joints[k + 1].idx_v for k in range(reference.njoints - 1)]
        cols = np.concatenate([np.arange(10 * (i - 1), 10 * i) for i in ours])
        Y_perm = np.zeros_like(Y_ours)
        Y_perm[np.ix_(vidx, cols)] = Y_ref[np.ix_(rows, range(Y_ref.shape[1]))]
        scale = max(1.0, np.abs(Y_ref).max())
        np.testing.assert_allclose(Y_ours, Y_perm, atol=1e-7 * scale)
        W = sample_matrix(model, qo, vo, ao)
        np.testing.assert_allclose(W[:, :model.parameter_map.shape[1]], Y_perm @ model.parameter_map,
                                   atol=1e-7 * scale)
        Ws.append(W)
        Ys.append(Y_ref)
    assert np.linalg.matrix_rank(np.vstack(Ws), 1e-8) == np.linalg.matrix_rank(np.vstack(Ys), 1e-8)
    return mech


@pytest.mark.parametrize("robot", ["ur5_robot", "panda", "talos_reduced", "talos_full_v2"])
def test_regressor_is_pinocchios(robot):
    shipped = {"talos_reduced": TALOS_REDUCED, "talos_full_v2": TALOS_FULL}  # from example-robot-data
    compare_with_pinocchio(robot_file(shipped[robot]) if robot in shipped else ROBOTS / f"{robot}.urdf")


def test_regressor_is_pinocchios_with_welded_bodies():
    mech = compare_with_pinocchio(ROBOTS / "ur5_robot.urdf", keep_fixed=True)
    assert any(b.joint == "fixed" and not b.massless for b in mech.bodies)


SMALL = """<robot name="small bot">
  <link name="world"/><link name="l-1"/><link name="2"/><link name="tool"/><link name="fixed_arm"/><link name="tip"/>
  <joint name="j1" type="continuous"><parent link="world"/><child link="l-1"/>
    <origin xyz="0.1 1e-12 -0.3" rpy="1.57 0 0.4"/><axis xyz="-1 0 0"/></joint>
  <joint name="j 2" type="prismatic"><parent link="l-1"/><child link="2"/>
    <origin xyz="0.3 0 0.1" rpy="0 3.14159 -0.5235988"/><axis xyz="0 0.6 0.8"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="2" offset="0.5"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="2"/><child link="tool"/><origin xyz="0 0 0.05"/></joint>
  <joint name="weld" type="fixed"><parent link="2"/><child link="fixed_arm"/><origin xyz="0.2 0 0"/></joint>
  <joint name="j3" type="revolute"><parent link="fixed_arm"/><child link="tip"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


def test_unaligned_axes_are_pinocchios(tmp_path):
    """-x and (0, 0.6, 0.8) axes, a prismatic joint, a welded body, exact angles (no snapping)."""
    exact = (
        SMALL.replace("1.57 ", f"{np.pi / 2!r} ")
        .replace("3.14159", repr(np.pi))
        .replace("-0.5235988", repr(-np.pi / 6))
    )
    path = tmp_path / "exact.urdf"
    path.write_text(exact)
    compare_with_pinocchio(path)
    compare_with_pinocchio(path, keep_fixed=True)


@pytest.mark.parametrize("row, expected", [
    ("joint: revolute, theta: q, axis: [0, 0, 2]", "expected a unit vector"),
    ("joint: revolute, theta: q, axis: [1, 0]", "expected a list of three numbers"),
    ("joint: revolute, theta: q, axis: [L1, 0, 0]", "unknown name"),
    ("joint: fixed, theta: 0, axis: [0, 0, 1]", "a fixed joint has no axis")])
def test_bad_axis_key(write_case, row, expected):
    from dimsym.io.parse import load
    path = write_case("lengths: {L1: 1}\nbodies:\n  - {name: a, parent: base, alpha: 0, a: 0, d: L1, " + row + "}\n"
                      "  - {name: b, parent: a, joint: revolute, alpha: 0, a: 0, d: 0, theta: q}\n")
    with pytest.raises(InputError, match=expected):
        load(path)


def small(tmp_path, text=SMALL, **options):
    path = tmp_path / "small.urdf"
    path.write_text(text)
    return urdf_document(path, **options)


def test_symbol_rules(tmp_path):
    doc = small(tmp_path)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert list(rows) == ["l_1", "_2", "tip"]  # sanitised; the lumped links have no row
    j1 = rows["l_1"]
    assert j1["joint"] == "revolute" and j1["parent"] == "base" and j1["axis"] == [-1.0, 0.0, 0.0]
    assert j1["origin"]["xyz"] == ["L_j1_x", 0, "L_j1_z"]
    j2 = rows["_2"]
    assert j2["origin"] == {"xyz": ["L_j_2_x", 0, "L_j_2_z"], "rpy": [0, "pi", "-pi/6"]}
    assert j2["axis"] == pytest.approx([0, 0.6, 0.8])
    assert rows["tip"]["axis"] == [1.0, 0.0, 0.0]  # URDF's default axis
    assert rows["tip"]["parent"] == "_2" and rows["tip"]["origin"] == {"xyz": ["L_weld_x", 0, 0], "rpy": [0, 0, 0]}
    assert doc["lengths"] == {"L_j1_x": 0.1, "L_j1_z": -0.3, "L_j_2_x": 0.3, "L_j_2_z": 0.1, "L_weld_x": 0.2}
    assert doc["angles"] == {}  # 0.4 is a number of the file
    assert j1["origin"]["rpy"] == ["pi/2", 0, 0.4]
    assert doc["couplings"] == [{"body": "_2", "master": "l_1", "ratio": 2.0, "offset": 0.5}]
    named = {r["name"]: r for r in small(tmp_path, name_angles=True)["bodies"]}
    assert named["l_1"]["origin"]["rpy"] == ["pi/2", 0, "A_j1_yaw"]


CAD_NOISE = """<robot name="cad"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="continuous"><parent link="a"/><child link="b"/>
  <origin xyz="0.1 7.4e-09 -4.7e-10" rpy="4.64506e-08 1.06465 7.88574e-08"/><axis xyz="0 -1 -4.37114e-08"/></joint>
<joint name="j2" type="continuous"><parent link="b"/><child link="c"/>
  <origin xyz="0.2 0 0.05" rpy="0 0 0"/><axis xyz="0.121869 -0.992546 -4.37114e-08"/></joint>
</robot>"""


def test_cad_noise_is_zero(tmp_path):
    """Exported noise: translations below 1e-6 m and axis components below 1e-3 are 0, as rpy
    noise is snapped; the rest of the axis is kept (0.121869 is a 7 degree tilt) and the
    robot is pinocchio's URDF model with the noise written as 0."""
    doc = small(tmp_path, CAD_NOISE)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert rows["b"]["origin"]["xyz"] == ["L_j1_x", 0, 0] and rows["b"]["axis"] == [0.0, -1.0, 0.0]
    assert rows["c"]["axis"] == pytest.approx([0.121869 / 0.99999, -0.992546 / 0.99999, 0.0], abs=1e-5)
    assert rows["c"]["axis"][2] == 0.0 and np.linalg.norm(rows["c"]["axis"]) == pytest.approx(1.0, abs=1e-15)
    clean = CAD_NOISE.replace("7.4e-09 -4.7e-10", "0 0").replace("-4.37114e-08", "0").replace(
        "4.64506e-08 1.06465 7.88574e-08", "0 1.06465 0")
    path = tmp_path / "clean.urdf"
    path.write_text(clean)
    compare_with_pinocchio(path)  # the clean file's regressor is pinocchio's ...
    noisy = tmp_path / "noisy.urdf"
    noisy.write_text(CAD_NOISE)
    assert urdf_document(noisy)["bodies"] == urdf_document(path)["bodies"]  # ... and the noisy file reads the same


FOLDED = """<robot name="folded"><link name="w"/><link name="s"/><link name="b"/><link name="c"/><link name="d"/>
<link name="e"/>
<joint name="sensor" type="fixed"><parent link="w"/><child link="s"/><origin xyz="0 0 0.0665"/></joint>
<joint name="j" type="continuous"><parent link="s"/><child link="b"/><origin xyz="0 0 -0.0665" rpy="-1.5708 0 0"/></joint>
<joint name="f1" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0.1 0.2 0" rpy="2.618 0 0"/></joint>
<joint name="f2" type="fixed"><parent link="c"/><child link="d"/><origin xyz="0 0.3 0" rpy="0 0 1.5708"/></joint>
<joint name="k" type="continuous"><parent link="d"/><child link="e"/><axis xyz="0 1 0"/></joint>
<link name="e2"/><link name="e3"/>
<joint name="k2" type="continuous"><parent link="d"/><child link="e2"/><axis xyz="1 0 0"/></joint>
<joint name="k3" type="continuous"><parent link="d"/><child link="e3"/><origin xyz="0.4 0 0"/></joint>
</robot>"""


def test_lumped_links_fold_into_the_rows_below(tmp_path):
    """A link below fixed joints has no row: the joints below it are placed by the composite
    (pinocchio's model), so a sensor offset and the joint offset that undoes it are 0 (two
    lengths would be re-drawn apart: a special nominal geometry, as on the iCub's hips)."""
    doc = small(tmp_path, FOLDED)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert list(rows) == ["b", "e", "e2", "e3"] and {rows[n]["parent"] for n in ("e", "e2", "e3")} == {"b"}
    assert rows["b"]["origin"] == {"xyz": [0, 0, 0], "rpy": ["-pi/2", 0, 0]}
    # k and k2 sit at the lumped point itself: one set of symbols, named after f2, shared
    assert rows["e"]["origin"] == rows["e2"]["origin"] == {"xyz": ["L_f2_x", "L_f2_y", "L_f2_z"],
                                                          "rpy": ["pi", "-pi/6", "-pi/2"]}
    Rx = lambda t: pin.utils.rotate("x", t)  # noqa: E731
    assert np.allclose(pin.utils.rotate("z", -np.pi / 2) @ pin.utils.rotate("y", -np.pi / 6) @ Rx(np.pi),
                       Rx(5 * np.pi / 6) @ pin.utils.rotate("z", np.pi / 2))  # that rpy is f1's then f2's rotation
    c, s = np.cos(5 * np.pi / 6), np.sin(5 * np.pi / 6)  # f1's rotation carries f2's offset
    assert [doc["lengths"][f"L_f2_{a}"] for a in "xyz"] == pytest.approx([0.1, 0.2 + 0.3 * c, 0.3 * s], abs=1e-15)
    # k3's own offset, along the lumped link's x, is the carrier's (0, cos, sin): those components are k3's
    assert rows["e3"]["origin"]["xyz"] == ["L_f2_x", "L_k3_y", "L_k3_z"]
    exact = FOLDED.replace("1.5708", repr(np.pi / 2)).replace("2.618", repr(5 * np.pi / 6))
    path = tmp_path / "exact.urdf"
    path.write_text(exact)
    compare_with_pinocchio(path)


def test_merge_equal_and_keep_fixed(tmp_path):
    doc = small(tmp_path, merge_equal=True, keep_fixed=True)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert rows["l_1"]["origin"]["xyz"] == ["L_j1_x", 0, "-L_j1_z"]  # 0.1 and |-0.3|
    assert rows["_2"]["origin"]["xyz"] == ["L_j1_z", 0, "L_j1_x"]  # 0.3 and 0.1 again
    assert doc["lengths"] == {"L_j1_x": 0.1, "L_j1_z": 0.3, "L_tool_joint_z": 0.05, "L_weld_x": 0.2}
    assert rows["tool"]["massless"] is False and rows["fixed_arm"]["massless"] is False


def test_pi_multiples():
    assert convert.pi_multiple(1.570796325) == "pi/2"
    assert convert.pi_multiple(-3.14159) == "-pi"
    assert convert.pi_multiple(5 * np.pi / 12 + 1e-4) == "5*pi/12"
    assert convert.pi_multiple(2 * np.pi / 3) == "2*pi/3"
    assert convert.pi_multiple(0.0004) == "0"
    assert convert.pi_multiple(0.4) is None


@pytest.mark.parametrize("text, expected", [
    ('<!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="x">&a;</robot>', "DOCTYPE and ENTITY"),
    ("<robot><link name='a'>", "not a valid XML"),
    ("<sdf/>", "expected a URDF file"),
    ("<robot><link name='a'/><link name='b'/></robot>", "expected one root link"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='planar'><parent link='a'/><child link='b'/>"
     "</joint></robot>", "joint[j].type: expected revolute"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/><child link='c'/>"
     "</joint></robot>", "joint[j]: unknown link 'c'"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
     "<origin xyz='0 nan 0'/></joint></robot>", "joint[j].origin.xyz: expected 3 finite numbers"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
     "<axis xyz='0 0 0'/></joint></robot>", "joint[j].axis.xyz: expected a non-zero axis"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
     "<mimic joint='k'/></joint></robot>", "joint[j].mimic.joint: expected the name of a joint of the robot, got 'k'"),
    ("<robot><link name='a'/><link name='b'/><link name='c'/><joint name='f' type='fixed'><parent link='a'/>"
     "<child link='b'/></joint><joint name='j' type='revolute'><parent link='b'/><child link='c'/>"
     "<mimic joint='f'/></joint></robot>", "joint[j].mimic.joint: expected a moving joint, got the fixed joint 'f'"),
    ("<robot name='empty'/>", "robot: expected at least one <link>"),  # ur3.urdf of example-robot-data
    ("<robot name='r'><link name='a'/></robot>", "joint: expected at least one revolute"),  # a lone quadrotor body
    ("<robot><link name='a'/><link name='b'/><joint name='f' type='fixed'><parent link='a'/><child link='b'/>"
     "</joint></robot>", "rigidly joined links on a fixed base have no dynamics (--floating-base"),
    # were accepted, or named another element (a review's finds):
    ("<robot><link name='a'/><link name='b'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "link[b]: given twice"),
    ("<robot><link name='a'/><link name='b'/><link name='c'/><joint name='j' type='revolute'><parent link='a'/>"
     "<child link='b'/></joint><joint name='j' type='revolute'><parent link='b'/><child link='c'/></joint></robot>",
     "joint[j]: given twice"),
    ("<robot><link name='a'/><link name='b'/><link name='c'/><joint name='j' type='revolute'><parent link='a'/>"
     "<child link='b'/></joint><joint name='k' type='revolute'><parent link='b'/><child link='c'/>"
     "<mimic joint='j' multiplier='0'/></joint></robot>", "joint[k].mimic.multiplier: expected a non-zero"),
    ("<robot><link name='a'/><link name='b'><inertial><mass value='nan'/></inertial></link><joint name='j' "
     "type='revolute'><parent link='a'/><child link='b'/></joint></robot>", "link[b].inertial.mass"),
])
def test_bad_urdf(tmp_path, text, expected):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(InputError, match=None) as err:
        urdf_document(path)
    assert expected in str(err.value) and str(path) in str(err.value)


def test_utf16_urdf_refused(tmp_path):
    path = tmp_path / "wide.urdf"
    path.write_text('<!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="x">&a;</robot>', encoding="utf-16")
    with pytest.raises(InputError, match="UTF-8"):
        urdf_document(path)


def test_huge_urdf_refused_before_parsing(tmp_path, monkeypatch):
    monkeypatch.setattr("dimsym.io.urdf.MAX_SIZE", 100)
    path = tmp_path / "big.urdf"
    path.write_text("<robot>" + " " * 200 + "</robot>")
    with pytest.raises(InputError, match="expected at most 100"):
        urdf_document(path)
