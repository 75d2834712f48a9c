"""Spherical joints (an MJCF ball): one row, pinocchio's JointModelSpherical, q a unit
quaternion x y z w, qd and qdd the angular velocity and acceleration in the child frame.

Shown against independent things: the base set of the same mechanism written as three revolute
rows about x, y, z at one point (the former reading, whose base parameters are the ball's),
MuJoCo's own rank (tests/mujoco_rank.py) and MuJoCo's mj_inverse torques in identification data
written here from MuJoCo's qpos, qvel, qacc."""
import copy
import csv

import numpy as np
import pytest
import sympy as sp

from dimsym.errors import InputError
from dimsym.io.parse import parse_mechanism
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import random_samples
from dimsym.numeric.regressor import base_regressor
from dimsym.pipeline import analyze

mujoco = pytest.importorskip("mujoco", reason="the MJCF reader needs the optional extra dimsym[mjcf]")

from test_physics import BALLS  # noqa: E402  (a ball-jointed arm, its shoulder off the body origin)

from dimsym.io.mjcf import mjcf_document  # noqa: E402  (after the skip)


@pytest.fixture(scope="module")
def balls(tmp_path_factory):
    path = tmp_path_factory.mktemp("balls") / "balls.xml"
    path.write_text(BALLS)
    doc = mjcf_document(path)
    mech = parse_mechanism(doc, str(path))
    return path, doc, mech, analyze(mech, redraws=1)


def as_three_hinges(doc: dict) -> dict:
    """The document with each spherical row written as three revolute rows about x, y, z at its
    frame, no length between them, the last one the row itself (the names of the children's
    parent and of every constant unchanged)."""
    doc = copy.deepcopy(doc)
    rows = []
    for row in doc["bodies"]:
        if row["joint"] != "spherical":
            rows.append(row)
            continue
        name, at = row["name"], {"xyz": [0, 0, 0], "rpy": [0, 0, 0]}
        rows += [{"name": f"{name}_hx", "parent": row["parent"], "joint": "revolute", "origin": row["origin"],
                  "axis": [1, 0, 0], "massless": True},
                 {"name": f"{name}_hy", "parent": f"{name}_hx", "joint": "revolute", "origin": at, "axis": [0, 1, 0],
                  "massless": True},
                 {"name": name, "parent": f"{name}_hy", "joint": "revolute", "origin": at,
                  "massless": row.get("massless", False)}]
    doc["bodies"] = rows
    return doc


def _same(one: sp.Expr, other: sp.Expr) -> bool:
    """Equal expressions, up to the last of the 12 digits of a number of the file (the lower
    arm's 0.2 degree roll makes coefficients such as 0.00698130283044, fitted each time)."""
    return all(abs(float(c)) < 1e-10 for c in sp.expand(one - other).as_coefficients_dict().values())


def test_the_ball_has_the_three_hinges_base_parameters_and_mujocos_rank(balls):
    """Same count, same expressions (each weight verified) as three intersecting hinges, and
    n_base is the rank of MuJoCo's own regressor."""
    from mujoco_rank import mujoco_rank
    path, doc, mech, result = balls
    assert [mech.body(b).joint for b in mech.actuated] == ["spherical", "revolute", "spherical"]
    hinges = analyze(parse_mechanism(as_three_hinges(doc), str(path)), redraws=1)
    assert (result.n_standard, result.n_base) == (hinges.n_standard, hinges.n_base) == (30, mujoco_rank(path)[0])
    ours, theirs = result.expressions, hinges.expressions
    assert set(ours) == set(theirs) and all(_same(ours[n], theirs[n]) for n in ours)
    assert result.status_counts()["verified"] > 10 and not result.unresolved


def test_random_states_and_the_regressor_take_unit_quaternions(balls):
    _, _, mech, result = balls
    model = build_model(mech)
    q = random_samples(model, 50, np.random.default_rng(1)).q[:, model.q_indices(["upper_shoulder"])]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    assert abs(q.mean(axis=0)).max() < 0.2  # spread over every orientation, not about the identity
    Wb = base_regressor(result)
    assert (len(Wb.model.q_indices(mech.actuated)), len(Wb.model.v_indices(mech.actuated))) == (9, 7)
    good = np.r_[0, 0, 0, 1, 0.3, 0.6, 0, 0.8, 0]
    assert Wb(good, np.ones(7), np.ones(7)).shape == (7, result.n_base)
    with pytest.raises(ValueError, match="unit quaternions"):
        Wb(good * 2, np.ones(7), np.ones(7))
    with pytest.raises(ValueError, match="expected q of 9 and qd, qdd of 7"):
        Wb(np.ones(7), np.ones(7), np.ones(7))


def test_the_generated_regressor_takes_a_quaternion(balls, tmp_path):
    from test_codegen import import_file

    from dimsym.codegen import generate
    _, _, mech, result = balls
    (tmp_path / "base_regressor.py").write_text(generate(result, "python")["base_regressor.py"])
    module = import_file(tmp_path / "base_regressor.py")
    Wb, rng = base_regressor(result), np.random.default_rng(2)
    for _ in range(3):
        quat = rng.standard_normal((2, 4))
        q = np.r_[quat[0] / np.linalg.norm(quat[0]), rng.uniform(-1, 1), quat[1] / np.linalg.norm(quat[1])]
        qd, qdd = rng.standard_normal(7), rng.standard_normal(7)
        np.testing.assert_allclose(module.base_regressor(q, qd, qdd), Wb(q, qd, qdd), atol=1e-12)


def mujoco_log(path, mech, rng, n: int = 40) -> tuple[list[str], np.ndarray]:
    """A data file's header and rows at random states, torques by MuJoCo's mj_inverse alone: a
    ball's q is MuJoCo's qpos (w x y z) written x y z w, its qd, qdd MuJoCo's qvel, qacc."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    header, rows = [], []
    for b in mech.actuated:
        if mech.body(b).joint == "spherical":
            header += [f"q_{b}_q{c}" for c in "xyzw"] + [f"{s}_{b}_w{c}" for s in ("qd", "qdd") for c in "xyz"] + \
                [f"tau_{b}_m{c}" for c in "xyz"]
        else:
            header += [f"{s}_{b}" for s in ("q", "qd", "qdd", "tau")]
    for _ in range(n):
        quat = rng.standard_normal((2, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        d.qpos[:] = np.r_[quat[0], rng.uniform(-1, 1), quat[1]]  # shoulder, elbow, wrist in MuJoCo's order
        d.qvel[:], d.qacc[:] = rng.standard_normal(7), rng.standard_normal(7)
        mujoco.mj_inverse(m, d)
        tau, v, a = d.qfrc_inverse, d.qvel, d.qacc
        rows.append(np.r_[quat[0][[1, 2, 3, 0]], v[:3], a[:3], tau[:3], d.qpos[4], v[3], a[3], tau[3],
                          quat[1][[1, 2, 3, 0]], v[4:], a[4:], tau[4:]])
    return header, np.array(rows)


def test_identify_reads_a_ball_joints_columns_against_mujoco(balls, tmp_path):
    """Exact torques of MuJoCo give the base values of the file's own inertials."""
    from dimsym.identification.identify import identify
    from dimsym.identification.inertials import mjcf_prior
    from dimsym.numeric.regressor import base_values
    path, _, mech, result = balls
    header, rows = mujoco_log(path, mech, np.random.default_rng(3))
    data = tmp_path / "log.csv"
    with open(data, "w", newline="") as file:
        csv.writer(file).writerows([header, *rows.tolist()])
    ident = identify(result, data)
    assert ident.coordinates[:3] == ("upper_shoulder_mx", "upper_shoulder_my", "upper_shoulder_mz")
    expected = base_values(result, mjcf_prior(path, mech))
    np.testing.assert_allclose(ident.estimate.values, expected, rtol=1e-7, atol=1e-9 * abs(expected).max())


def test_a_ball_joints_data_columns_are_all_required(balls, tmp_path):
    from dimsym.identification.logs import read_mechanism_log
    path, _, mech, _ = balls
    header, rows = mujoco_log(path, mech, np.random.default_rng(4), n=4)
    for drop, message in (("qd_hand_wy", "needs its unit quaternion, angular velocity"),
                          ("tau_hand_mz", "missing, nor i_hand_mz")):
        data = tmp_path / f"without_{drop}.csv"
        kept = [k for k, h in enumerate(header) if h != drop]
        with open(data, "w", newline="") as file:
            csv.writer(file).writerows([[header[k] for k in kept], *rows[:, kept].tolist()])
        with pytest.raises(InputError, match=message) as info:
            read_mechanism_log(data, mech)
        assert info.value.line == 1 and drop in str(info.value)


SPHERE = {"name": "s", "bodies": [{"name": "arm", "parent": "base", "joint": "spherical",
                                   "origin": {"xyz": [0, 0, "L"]}}], "lengths": {"L": 0.5}}


def spherical_document(**row) -> dict:
    doc = copy.deepcopy(SPHERE)
    doc["bodies"][0].update(row)
    return doc


@pytest.mark.parametrize("change, key, message", [
    ({"axis": [1, 0, 0]}, "bodies[0].axis", "a spherical joint has no axis"),
    ({"alpha": 0, "a": 0, "theta": 0, "d": 0}, "bodies[0].a", "placed by origin"),
    ({"q0": [0, 0, 0, 2]}, "bodies[0].q0", "expected a unit quaternion"),
    ({"q0": 0.3}, "bodies[0].q0", "four numbers"),
])
def test_a_spherical_row_is_checked(change, key, message):
    with pytest.raises(InputError, match=message) as info:
        parse_mechanism(spherical_document(**change), "s.yaml")
    assert info.value.key == key


def test_a_spherical_joint_takes_no_loop_coupling_or_joint_parameters():
    mech = parse_mechanism({**spherical_document(q0=[0, 0, 1, 0]), "options": {"friction": True}}, "s.yaml")
    assert mech.body("arm").q0 == (0, 0, 1, 0) and mech.parameter_names[-1] == "Marm"  # no FVarm, FCarm
    doc = spherical_document()
    doc["bodies"].append({"name": "tip", "parent": "arm", "joint": "revolute", "origin": {"xyz": [0, 0, "L"]}})
    with pytest.raises(InputError, match="on a spherical joint; a coupling joins") as info:
        parse_mechanism({**doc, "couplings": [{"body": "tip", "master": "arm"}]}, "s.yaml")
    assert info.value.key == "couplings[0].master"
    with pytest.raises(InputError, match="spherical joint in a mechanism with closures") as info:
        parse_mechanism({**doc, "closures": [{"joint": "spherical", "a": {"body": "tip"}, "b": {"body": "base"}}],
                         "actuated": ["tip"]}, "s.yaml")
    assert info.value.key == "bodies[0].joint"
