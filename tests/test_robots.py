"""Real robots from URDF: counts against pinocchio's own regressor rank and the published
ones (UR5 36, Panda arm 43), every result through the row-space check, the URDF and a
hand-written MDH file of the UR5 giving the same set, and the import -> run round trip."""
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from dimsym.checks.verify import check_result, coefficient_rows
from dimsym.cli import main
from dimsym.io.parse import load
from dimsym.numeric.model import _inertial_map, build_model
from dimsym.pipeline import analyze, numeric_stage

from robot_data import TALOS_FULL, TALOS_REDUCED, robot_file

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "cases" / "urdf"
PIN_TO_CONTRACT = [4, 5, 7, 6, 8, 9, 1, 2, 3, 0]  # XX XY XZ YY YZ ZZ MX MY MZ M in pinocchio's order


def result_dict(result) -> dict:
    return result.to_dict() if hasattr(result, "to_dict") else result.to_json()


def pinocchio_rank(path, couplings=(), samples=40) -> int:
    """Rank of pinocchio's joint-torque regressor of the URDF model itself (gravity -z),
    projected on the independent joints for mimic couplings (finger, master, ratio)."""
    model = pin.buildModelFromUrdf(str(path))
    data, rng = model.createData(), np.random.default_rng(5)
    G = np.eye(model.nv)
    for follower, master, ratio in couplings:
        f, m = (model.joints[model.getJointId(n)].idx_v for n in (follower, master))
        G[:, m] += ratio * G[:, f]
    free = [k for k in range(model.nv) if not any(model.joints[model.getJointId(c[0])].idx_v == k for c in couplings)]
    G = G[:, free]
    blocks = []
    for _ in range(samples):
        qi, v, a = (G.T @ rng.uniform(-np.pi, np.pi, model.nv), rng.standard_normal(len(free)),
                    rng.standard_normal(len(free)))
        Y = pin.computeJointTorqueRegressor(model, data, G @ qi, G @ v, G @ a)  # revolute/prismatic: q = v coords
        blocks.append(G.T @ Y)
    W = np.vstack(blocks)
    W = W[:, np.linalg.norm(W, axis=0) > 1e-9]
    return np.linalg.matrix_rank(W / np.linalg.norm(W, axis=0), 1e-9)


def assert_checked(mech, result):
    report = check_result(mech, result_dict(result), "<result>")
    assert report.ok, "\n".join(report.lines())


def panda_arm(tmp_path) -> Path:
    """panda.urdf without its two finger joints (the hand stays, lumped into link 8)."""
    tree = ET.parse(ROBOTS / "panda.urdf")
    root = tree.getroot()
    for joint in root.findall("joint"):
        if "finger" in joint.get("name"):
            root.remove(joint)
            root.remove(
                next(link for link in root.findall("link") if link.get("name") == joint.find("child").get("link"))
            )
    path = tmp_path / "panda_arm.urdf"
    tree.write(path)
    return path


@pytest.mark.slow
def test_ur5_36_checked():
    path = ROBOTS / "ur5_robot.urdf"
    mech = load(path)
    result = analyze(mech)
    assert result.n_base == 36 == pinocchio_rank(path)
    assert result.status_counts()["numeric"] == 0
    assert_checked(mech, result)


@pytest.mark.slow
def test_panda_arm_43_checked(tmp_path):
    path = panda_arm(tmp_path)
    mech = load(path)
    assert len(mech.moving_joints) == 7
    result = analyze(mech)
    assert result.n_base == 43 == pinocchio_rank(path)
    assert_checked(mech, result)


def test_panda_with_its_hand_mimic_finger():
    """The second finger mimics the first: the count is the rank of G^T Y on pinocchio's model."""
    path = ROBOTS / "panda.urdf"
    mech = load(path)
    assert [(c.body, c.master) for c in mech.couplings] == [("panda_rightfinger", "panda_leftfinger")]
    nb, _ = numeric_stage(mech)
    assert nb.rank == pinocchio_rank(path, [("panda_finger_joint2", "panda_finger_joint1", 1.0)])


@pytest.mark.slow
def test_panda_with_its_hand_is_symbolic_and_checked():
    """Every weight symbolic and verified, the hand's -pi/4 row included: the fingers' first
    moments regroup into link 7 through sqrt(2)/2 (L_finger1 + L_finger2)."""
    mech = load(ROBOTS / "panda.urdf")
    result = analyze(mech)
    assert result.status_counts()["numeric"] == result.status_counts()["nominal-only"] == 0
    assert any(t.weight.has(sp.sqrt(2)) and len(t.weight.free_symbols) == 2
               for p in result.base_parameters for t in p.terms)
    assert_checked(mech, result)


def test_talos_rank_is_pinocchios():
    for path in (robot_file(TALOS_REDUCED), robot_file(TALOS_FULL)):
        mech = load(path)
        mimics = [(j.get("name"), j.find("mimic").get("joint"), float(j.find("mimic").get("multiplier")))
                  for j in ET.parse(path).getroot().findall("joint")
                  if j.find("mimic") is not None and j.get("type") != "fixed"]
        assert len(mech.couplings) == len(mimics)
        assert numeric_stage(mech)[0].rank == pinocchio_rank(path, mimics, samples=12)


def test_ur5_mdh_file_is_the_same_robot():
    """Every joint axis of cases/ur5.yaml is the URDF's axis line, at q = 0 and a random q."""
    urdf = pin.buildModelFromUrdf(str(ROBOTS / "ur5_robot.urdf"))
    mdh = build_model(load(ROOT / "cases" / "ur5.yaml")).pin_model
    du, dm = urdf.createData(), mdh.createData()
    for q in (np.zeros(6), np.random.default_rng(1).uniform(-np.pi, np.pi, 6)):
        pin.computeJointJacobians(urdf, du, q)
        pin.forwardKinematics(mdh, dm, q)
        for j in range(1, 7):
            axis = pin.getJointJacobian(urdf, du, j, pin.ReferenceFrame.WORLD)[3:, urdf.joints[j].idx_v]
            np.testing.assert_allclose(axis, dm.oMi[j].rotation[:, 2], atol=1e-8)  # the URDF writes pi/2 as 1.570796325
            np.testing.assert_allclose(np.cross(du.oMi[j].translation - dm.oMi[j].translation, axis), 0, atol=1e-9)


def coefficient_matrix(mech, result) -> np.ndarray:
    _, coefs, _ = coefficient_rows(mech, result_dict(result), "<result>")
    values = {sp.Symbol(n): v for n, v in mech.geometry.items()}
    return np.array([[float(c.subs(values)) for c in row] for row in coefs])


@pytest.mark.slow
def test_ur5_urdf_and_mdh_sets_are_equivalent():
    """Same n_base and the same row space once each MDH body's parameters are re-expressed in
    the URDF link frame of the same body: rank([M_urdf A; M_mdh]) == n_base."""
    a_mech, b_mech = load(ROBOTS / "ur5_robot.urdf"), load(ROOT / "cases" / "ur5.yaml")
    a, b = analyze(a_mech), analyze(b_mech)
    assert a.n_base == b.n_base == 36
    urdf, mdh = build_model(a_mech), build_model(b_mech)
    du, dm = urdf.pin_model.createData(), mdh.pin_model.createData()
    pin.forwardKinematics(urdf.pin_model, du, np.zeros(6))
    pin.forwardKinematics(mdh.pin_model, dm, np.zeros(6))
    massive = [body.name for body in a_mech.bodies if not body.massless]
    A = np.zeros((10 * len(massive), 10 * len(massive)))
    for k, (ua, mb) in enumerate(zip(massive, [body.name for body in b_mech.bodies])):
        T = (du.oMi[urdf.joint_id[ua]].inverse() * dm.oMi[mdh.joint_id[mb]]).homogeneous
        A[10 * k:10 * k + 10, 10 * k:10 * k + 10] = _inertial_map(T)[PIN_TO_CONTRACT]
    Ma, Mb = coefficient_matrix(a_mech, a) @ A, coefficient_matrix(b_mech, b)
    Ma /= np.linalg.norm(Ma, axis=1, keepdims=True)
    Mb /= np.linalg.norm(Mb, axis=1, keepdims=True)
    rank = lambda M: np.linalg.matrix_rank(M, 1e-8)
    assert rank(Ma) == rank(Mb) == rank(np.vstack([Ma, Mb])) == 36


def test_import_then_run_is_running_the_urdf(tmp_path, capsys):
    source, target = ROBOTS / "ur5_robot.urdf", tmp_path / "ur5.yaml"
    assert main(["import", str(source), "-o", str(target)]) == 0
    assert "L_elbow_joint_z: 0.425" in target.read_text()
    direct, imported = analyze(load(source), redraws=1), analyze(load(target), redraws=1)
    da, db = result_dict(direct), result_dict(imported)
    for key in ("n_standard", "n_base", "no_effect", "unresolved", "geometry"):
        assert da[key] == db[key]
    assert [p["expression"] for p in da["base_parameters"]] == [p["expression"] for p in db["base_parameters"]]
    capsys.readouterr()
    assert main(["import", str(source), "-o", str(target)]) == 2  # never over an existing file silently
    assert "--force" in capsys.readouterr().err
    assert main(["import", str(source), "-o", str(target), "--force", "--merge-equal"]) == 0
    capsys.readouterr()
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    for bad, words in ((folder, "is a folder"), (Path("/proc/ur5.yaml"), "cannot be written")):
        assert main(["import", str(source), "-o", str(bad), "--force"]) == 2  # were tracebacks
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err


def test_import_options_and_refusals(tmp_path, capsys):
    source = tmp_path / "talos_reduced.urdf"  # a copy: the refusal below must not touch the installed file
    source.write_bytes(robot_file(TALOS_REDUCED).read_bytes())
    merged, separate, kept = (tmp_path / f"{n}.yaml" for n in ("merged", "separate", "kept"))
    assert main(["import", str(source), "-o", str(merged), "--merge-equal"]) == 0
    assert main(["import", str(source), "-o", str(separate)]) == 0
    assert main(["import", str(source), "-o", str(kept), "--keep-fixed"]) == 0
    lm, ls, lk = (load(p) for p in (merged, separate, kept))
    assert len(lm.lengths) < len(ls.lengths)  # a symmetric humanoid: left and right share lengths
    assert len(lk.parameter_names) > len(ls.parameter_names)
    assert main(["import", str(source), "-o", str(source)]) == 2
    assert main(["import", str(tmp_path / "kept.yaml"), "-o", str(tmp_path / "x.yaml")]) == 2
    assert "expected a URDF" in capsys.readouterr().err


def test_run_and_batch_take_urdf(tmp_path, capsys):
    folder = tmp_path / "robots"
    folder.mkdir()
    (folder / "ur5.urdf").write_bytes((ROBOTS / "ur5_robot.urdf").read_bytes())
    (folder / "broken.urdf").write_text("<robot><link name='a'/><link name='b'/></robot>")
    assert main(["batch", str(folder), "--out", str(tmp_path / "out"), "--redraws", "1"]) == 1
    out = capsys.readouterr().out
    assert "ok     ur5.urdf: " in out and "n_base=36" in out and "FAILED broken.urdf" in out
    assert main(["rank", str(folder / "ur5.urdf")]) == 0
    assert "n_standard=60 n_base=36" in capsys.readouterr().out
    result = tmp_path / "out" / "ur5.result.json"
    assert main(["check", str(folder / "ur5.urdf"), str(result), "--redraws", "1"]) == 0


def test_floating_base_flag_is_pinocchios_free_flyer():
    """--floating-base: the root link rides the free flyer with its own parameters; the rank of W
    equals that of pinocchio's regressor of the URDF on a free flyer."""
    path = ROBOTS / "ur5_robot.urdf"
    mech = load(path, floating_base=True)
    assert mech.base == "floating"
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data, rng = model.createData(), np.random.default_rng(4)
    blocks = []
    for _ in range(30):
        q = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
        blocks.append(pin.computeJointTorqueRegressor(model, data, q, rng.standard_normal(model.nv),
                                                      rng.standard_normal(model.nv)))
    W = np.vstack(blocks)
    W = W[:, np.linalg.norm(W, axis=0) > 1e-9]
    assert numeric_stage(mech)[0].rank == np.linalg.matrix_rank(W / np.linalg.norm(W, axis=0), 1e-9)
