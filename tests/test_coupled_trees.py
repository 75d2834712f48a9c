"""Trees with couplings (URDF mimic joints) take the open-chain route: the weights are fitted
over the rows of each weight's path and of the masters' paths, and where joints turning
together on different branches make a weight a quotient (a parallel gripper: Cramer's rule
over the two pivots), over a denominator shared by the weights of one parameter. Checked
against pinocchio's own regressor of a hand-built model projected by the coupling matrix G
(rank and row space at re-drawn geometries), against dimsym check, and, for the Talos
grippers, against pinocchio's URDF reader."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
import yaml

import dimsym
from dimsym.checks.verify import check_result
from dimsym.cli import main
from dimsym.io.parse import load, parse_mechanism
from dimsym.types import Status

from robot_data import TALOS_FULL, robot_file

# A wrist (two joints) carrying the parallel gripper of the Talos in miniature: the motor and
# the inner link turn together (ratio 1) about parallel x axes through different pivots, the
# fingertip on the inner link turns back (ratio -1), so it only translates.
GRIPPER = """\
name: wrist with a parallel gripper (mimic couplings)
gravity: [0.3, -0.2, -9.81]
lengths: {H: 0.12, W: 0.05, YM: 0.021, ZM: -0.031, YI: 0.0061, ZI: -0.057, XF: 0.033, YF: 0.047, ZF: -0.066}
bodies:
  - {name: wrist1, parent: base, joint: revolute, origin: {xyz: [0, 0, H]}}
  - {name: wrist2, parent: wrist1, joint: revolute, origin: {xyz: [W, 0, 0]}, axis: [0, 1, 0]}
  - {name: motor, parent: wrist2, joint: revolute, origin: {xyz: [0, YM, ZM]}, axis: [1, 0, 0]}
  - {name: inner, parent: wrist2, joint: revolute, origin: {xyz: [0, YI, ZI]}, axis: [1, 0, 0]}
  - {name: tip, parent: inner, joint: revolute, origin: {xyz: [XF, YF, ZF]}, axis: [1, 0, 0]}
couplings:
  - {body: inner, master: motor, ratio: 1}
  - {body: tip, master: motor, ratio: -1}
"""
PIN_ORDER = ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")  # pinocchio's dynamic parameters
AXES = {(1, 0, 0): pin.JointModelRX, (0, 1, 0): pin.JointModelRY, (0, 0, 1): pin.JointModelRZ}


def _pinocchio_w(doc: dict, geometry: dict[str, float], rng: np.random.Generator, n: int = 40):
    """G^T Y stacked over random states, from a pinocchio model built here from the document
    (origin rows, axes x/y/z), and the name of each of its columns (pinocchio's order)."""
    model, ids, names = pin.Model(), {"base": 0}, []
    for row in doc["bodies"]:
        xyz = [float(sp.sympify(str(v)).subs(geometry)) for v in row["origin"]["xyz"]]
        joint = AXES[tuple(row.get("axis", (0, 0, 1)))]()
        ids[row["name"]] = model.addJoint(ids[row["parent"]], joint, pin.SE3(np.eye(3), np.array(xyz)), row["name"])
        model.appendBodyToJoint(ids[row["name"]], pin.Inertia.Random(), pin.SE3.Identity())
        names += [k + row["name"] for k in PIN_ORDER]
    model.gravity.linear = np.array(doc["gravity"], dtype=float)
    free = [b["name"] for b in doc["bodies"] if b["name"] not in {c["body"] for c in doc["couplings"]}]
    G = np.zeros((model.nv, len(free)))
    for j, b in enumerate(free):
        G[model.joints[ids[b]].idx_v, j] = 1
    for c in doc["couplings"]:  # masters are free here
        G[model.joints[ids[c["body"]]].idx_v] = c["ratio"] * G[model.joints[ids[c["master"]]].idx_v]
    data, blocks = model.createData(), []
    for _ in range(n):
        t, v, a = rng.uniform(-np.pi, np.pi, len(free)), rng.standard_normal(len(free)), rng.standard_normal(len(free))
        blocks.append(G.T @ pin.computeJointTorqueRegressor(model, data, G @ t, G @ v, G @ a))
    return np.vstack(blocks), names


def _rank(A: np.ndarray) -> int:
    A = A[:, np.linalg.norm(A, axis=0) > 1e-12]
    s = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
    return int((s > 1e-8 * s[0]).sum())


def _coefficients(result, names: list[str], geometry: dict[str, float]) -> np.ndarray:
    """The base parameters' coefficient rows at a geometry, in the columns `names`."""
    values = {sp.Symbol(k): v for k, v in geometry.items()}
    M = np.zeros((result.n_base, len(names)))
    for i, p in enumerate(result.base_parameters):
        for t in p.terms:
            M[i, names.index(t.parameter)] = float(t.weight.subs(values))
    return M


def _redrawn(mech, rng) -> dict[str, float]:
    return {k: v * rng.uniform(0.6, 1.6) for k, v in mech.geometry.items()}


@pytest.fixture(scope="module")
def gripper():
    doc = yaml.safe_load(GRIPPER)
    return doc, dimsym.analyze(parse_mechanism(doc))


def test_the_gripper_has_every_weight_verified_some_of_them_quotients(gripper):
    _, result = gripper
    terms = [t for p in result.base_parameters for t in p.terms]
    assert result.status_counts()["numeric"] == 0 and all(t.status is Status.VERIFIED for t in terms)
    quotients = [t for t in terms if sp.denom(sp.factor(t.weight)).is_Add]
    assert quotients, "the parallel gripper regroups through the pivots' offsets (a sum in the denominator)"
    assert all({"ZI", "ZM"} <= {str(s) for s in sp.denom(sp.factor(t.weight)).free_symbols} for t in quotients)


def test_the_gripper_set_is_a_base_set_of_pinocchios_projected_regressor(gripper):
    """At the nominal and at re-drawn geometries: rank(W) = n_base = rank(M) and every
    base parameter's coefficient row lies in the row space of W (W from pinocchio, G^T Y)."""
    doc, result = gripper
    rng = np.random.default_rng(3)
    for geometry in (result.mechanism.geometry, _redrawn(result.mechanism, rng), _redrawn(result.mechanism, rng)):
        W, names = _pinocchio_w(doc, geometry, rng)
        M = _coefficients(result, names, geometry)
        assert _rank(W) == result.n_base == _rank(M)
        assert _rank(np.vstack([W, M])) == result.n_base


def test_dimsym_check_confirms_the_gripper_set(gripper):
    _, result = gripper
    report = check_result(result.mechanism, result.to_dict())
    assert report.ok and report.redraws_done == 3


# Its second side as the Talos has it (motor_single, inner_single, fingertip_3): the side's tip
# regroups over that side's pivots, which the simplest weights of its column (their paths
# through the master's side) do not hold, so the divisor is found over the lengths found to
# move those weights alone.
TWO_SIDED = GRIPPER.replace(
    "ZF: -0.066}", "ZF: -0.066, YM2: -0.021, ZM2: -0.031, YI2: -0.0061, ZI2: -0.057, YF2: -0.047, ZF2: -0.066}"
).replace("couplings:", """\
  - {name: motor2, parent: wrist2, joint: revolute, origin: {xyz: [0, YM2, ZM2]}, axis: [1, 0, 0]}
  - {name: inner2, parent: wrist2, joint: revolute, origin: {xyz: [0, YI2, ZI2]}, axis: [1, 0, 0]}
  - {name: tip3, parent: inner2, joint: revolute, origin: {xyz: [0, YF2, ZF2]}, axis: [1, 0, 0]}
couplings:
  - {body: motor2, master: motor, ratio: -1}
  - {body: inner2, master: motor, ratio: -1}
  - {body: tip3, master: motor, ratio: 1}""")


def test_the_second_side_regroups_over_its_own_pivots_every_weight_verified():
    """Every weight verified (8 stayed numeric when divisors were sought only over the paths),
    the tip's quotients over the second side's pivots, the set a base set of pinocchio's
    projected regressor at the nominal and re-drawn geometries, and dimsym check confirms it."""
    doc = yaml.safe_load(TWO_SIDED)
    result = dimsym.analyze(parse_mechanism(doc))
    assert result.status_counts()["numeric"] == 0 and result.status_counts()["nominal-only"] == 0
    tip3 = [t for p in result.base_parameters for t in p.terms if t.parameter == "MZtip3"]
    assert any({"ZI2", "ZM2"} <= {str(s) for s in sp.denom(sp.factor(t.weight)).free_symbols} for t in tip3)
    rng = np.random.default_rng(4)
    for geometry in (result.mechanism.geometry, _redrawn(result.mechanism, rng), _redrawn(result.mechanism, rng)):
        W, names = _pinocchio_w(doc, geometry, rng)
        M = _coefficients(result, names, geometry)
        assert _rank(W) == result.n_base == _rank(M) == _rank(np.vstack([W, M]))
    assert check_result(result.mechanism, result.to_dict()).ok


GRIPPER_URDF = """<robot name="gripper">
  <link name="base_link"/><link name="wrist"/><link name="palm"/>
  <link name="motor"/><link name="inner"/><link name="tip1"/><link name="tip2"/>
  <joint name="wrist_1" type="revolute"><parent link="base_link"/><child link="wrist"/>
    <origin xyz="0 0 0.12"/><axis xyz="0 0 1"/></joint>
  <joint name="wrist_2" type="revolute"><parent link="wrist"/><child link="palm"/>
    <origin xyz="0.05 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="motor_joint" type="revolute"><parent link="palm"/><child link="motor"/>
    <origin xyz="0 0.021 -0.031"/><axis xyz="1 0 0"/></joint>
  <joint name="inner_joint" type="revolute"><parent link="palm"/><child link="inner"/>
    <origin xyz="0 0.0061 -0.057"/><axis xyz="1 0 0"/><mimic joint="motor_joint"/></joint>
  <joint name="tip1_joint" type="revolute"><parent link="inner"/><child link="tip1"/>
    <origin xyz="0.033 0.047 -0.066"/><axis xyz="1 0 0"/><mimic joint="motor_joint" multiplier="-1"/></joint>
  <joint name="tip2_joint" type="revolute"><parent link="inner"/><child link="tip2"/>
    <origin xyz="-0.033 0.047 -0.066"/><axis xyz="1 0 0"/><mimic joint="motor_joint" multiplier="-1"/></joint>
</robot>
"""
GRIPPER_URDF = GRIPPER_URDF.replace('type="revolute">', 'type="revolute"><limit lower="-3" upper="3" effort="1" '
                                    'velocity="1"/>')  # urdfdom requires limits
for _link in ("wrist", "palm", "motor", "inner", "tip1", "tip2"):  # links with mass
    GRIPPER_URDF = GRIPPER_URDF.replace(f'<link name="{_link}"/>', f'<link name="{_link}"><inertial><mass value="0.1"/>'
                                        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>'
                                        '</inertial></link>')


def test_coaxial_fingertips_are_tied_by_default_and_refused_with_no_merge_equal(tmp_path, capsys):
    """Two fingertips on one axis (equal y and z, x = +-0.033): W has a lower rank at the
    nominal geometry than where their lengths differ. By default the groups of equal lengths
    that keep the rank are tied (said in the warnings and under tied_constants), the set is
    verified and its count is the rank of pinocchio's URDF regressor projected by the mimic
    couplings; --no-merge-equal refuses the file naming the groups, as --merge-equal runs it."""
    urdf, out = tmp_path / "gripper.urdf", tmp_path / "gripper.json"
    urdf.write_text(GRIPPER_URDF)
    assert main(["run", str(urdf), "--quiet", "--no-merge-equal"]) == 2
    err = capsys.readouterr().err
    assert "nominal geometry is special" in err and "--merge-equal" in err
    assert "L_tip1_joint_y = L_tip2_joint_y" in err and "L_tip1_joint_z = L_tip2_joint_z" in err
    assert "L_tip1_joint_x" not in err  # opposite x: moving them apart keeps the rank
    assert main(["run", str(urdf), "--quiet", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert sorted(map(sorted, data["tied_constants"])) == [["L_tip1_joint_y", "L_tip2_joint_y"],
                                                           ["L_tip1_joint_z", "L_tip2_joint_z"]]
    assert "tied" in data["warnings"][0] and not data["unresolved"]
    assert data["n_base"] == _urdf_rank(urdf)
    assert main(["check", str(urdf), str(out)]) == 0
    del data["tied_constants"]  # the set holds where the tied lengths stay equal, not where they part
    out.write_text(json.dumps(data))
    assert main(["check", str(urdf), str(out)]) == 1
    data["tied_constants"] = [["L_tip1_joint_x", "L_tip2_joint_x"]]  # a tie removing a name its expressions use
    out.write_text(json.dumps(data))
    assert main(["check", str(urdf), str(out)]) == 2
    for merged in (load(urdf, merge_equal=True),):
        result = dimsym.analyze(merged)
        assert result.status_counts()["numeric"] == 0 and result.n_base == data["n_base"]
        assert check_result(merged, result.to_dict()).ok


def _urdf_rank(path) -> int:
    """Rank of pinocchio's regressor (buildModelFromUrdf) projected by the file's mimic tags."""
    model = pin.buildModelFromUrdf(str(path))
    mimic = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        tag = joint.find("mimic")
        if tag is not None and joint.get("type") != "fixed":
            mimic[joint.get("name")] = (tag.get("joint"), float(tag.get("multiplier", 1)), float(tag.get("offset", 0)))
    index = {model.names[j]: model.joints[j].idx_v for j in range(1, model.njoints)}
    free = [n for n in index if n not in mimic]
    G = np.zeros((model.nv, len(free)))
    for j, n in enumerate(free):
        G[index[n], j] = 1
    for n, (master, k, _) in mimic.items():  # the masters of these files are free joints
        G[index[n]] = k * G[index[master]]
    assert model.nq == model.nv  # revolute joints only
    offset = np.zeros(model.nq)
    for n, (_, _, c) in mimic.items():
        offset[index[n]] = c
    rng, data, blocks = np.random.default_rng(5), model.createData(), []
    for _ in range(max(30, 4 * 10 * model.njoints // len(free))):
        t, v, a = (rng.uniform(-np.pi, np.pi, len(free)), rng.standard_normal(len(free)),
                   rng.standard_normal(len(free)))
        blocks.append(G.T @ pin.computeJointTorqueRegressor(model, data, G @ t + offset, G @ v, G @ a))
    return _rank(np.vstack(blocks))


@pytest.mark.slow
def test_talos_with_its_grippers_runs_tied_by_default_with_pinocchios_rank():
    """The Talos with its mimic grippers as shipped: by default exactly its coaxial fingertip
    pairs are tied (left 1 with left 2, right 1 with right 2, in y and in z; not the fingertip 3
    that shares their values, nor left with right), n_base is the rank of pinocchio's projected
    URDF regressor, every weight is verified (the fingertip 3's quotients over its own side's
    pivots too) and dimsym check confirms the set; with every equal value merged (--merge-equal)
    every weight is verified, the grippers' quotients included."""
    path = robot_file(TALOS_FULL)
    result = dimsym.analyze(load(path))
    assert result.status_counts()["numeric"] == 0 and result.status_counts()["nominal-only"] == 0
    pairs = sorted(sorted(g) for g in result.mechanism.tied)
    assert pairs == sorted(sorted(f"L_gripper_{side}_fingertip_{k}_joint_{axis}" for k in (1, 2))
                           for side in ("left", "right") for axis in "yz")
    assert result.n_base == _urdf_rank(path) == 232
    assert check_result(load(path), result.to_dict(), redraws=1).ok
    merged = dimsym.analyze(load(path, merge_equal=True))
    assert merged.status_counts()["numeric"] == 0 and merged.status_counts()["nominal-only"] == 0
    assert merged.n_base == 232 and check_result(load(path, merge_equal=True), merged.to_dict(), redraws=1).ok


COAXIAL = """\
name: arm whose third link is driven through a massless gear stage (a coupled tree)
gravity: [0, 0, -9.81]
lengths: {L1: 0.3, L2: 0.25, D2: 0.08, D3: 0.05, L4: 0.2}
bodies:
  - {name: "1", parent: base, joint: revolute, origin: {xyz: [0, 0, L1]}}
  - {name: "2", parent: "1", joint: revolute, origin: {xyz: [L2, 0, 0], rpy: [pi/2, 0, 0]}}
  - {name: gear, parent: "2", joint: revolute, massless: true, origin: {xyz: [0, 0, D2]}}
  - {name: "3", parent: gear, joint: revolute, origin: {xyz: [0, 0, D3]}}
  - {name: "4", parent: "3", joint: revolute, origin: {xyz: [L4, 0, 0], rpy: [-pi/2, 0, 0]}}
couplings: [{body: "3", master: gear, ratio: 2}]
"""
UNCOUPLED = """\
name: the same arm with link 3 on one joint (it turns at 3 times the gear's angle)
gravity: [0, 0, -9.81]
lengths: {L1: 0.3, L2: 0.25, D2: 0.08, D3: 0.05, L4: 0.2}
bodies:
  - {name: "1", parent: base, joint: revolute, origin: {xyz: [0, 0, L1]}}
  - {name: "2", parent: "1", joint: revolute, origin: {xyz: [L2, 0, 0], rpy: [pi/2, 0, 0]}}
  - {name: "3", parent: "2", joint: revolute, origin: {xyz: [0, 0, D2 + D3]}}
  - {name: "4", parent: "3", joint: revolute, origin: {xyz: [L4, 0, 0], rpy: [-pi/2, 0, 0]}}
"""


def test_a_coupling_through_a_massless_coaxial_stage_gives_the_uncoupled_arms_set():
    """gear(q) Tz(D3) Rz(2q) = Tz(D3) Rz(3q): link 3 moves as on one joint at D2 + D3 whose
    angle is 3q, and the torque at q is 3 times that joint's, so W is the uncoupled arm's
    times a constant and the base parameters are the same expressions (every weight verified)."""
    coupled, uncoupled = (dimsym.analyze(parse_mechanism(yaml.safe_load(t))) for t in (COAXIAL, UNCOUPLED))
    assert coupled.n_base == uncoupled.n_base
    assert coupled.status_counts()["numeric"] == uncoupled.status_counts()["numeric"] == 0
    difference = {n: sp.expand(e - uncoupled.expressions[n]) for n, e in coupled.expressions.items()}
    assert difference == dict.fromkeys(uncoupled.expressions, 0)
