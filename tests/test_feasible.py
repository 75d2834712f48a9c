"""Physically consistent identification (`identify --feasible`) and the identified robot
written back (`--export`), against independent computations: torques simulated by
pinocchio's RNEA on a model pinocchio builds itself from a URDF with known inertials (or by
MuJoCo's inverse dynamics on an MJCF), and the exported file loaded by pinocchio or MuJoCo
and its inverse dynamics compared with the predicted torques W_b phi_b."""

import csv
import json
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import dimsym
from dimsym.cli import main
from dimsym.errors import InputError
from dimsym.identification import feasible
from dimsym.identification.identify import read_trajectory
from dimsym.numeric.regressor import base_regressor, coefficient_matrix, minimum_norm_standard

from conftest import CASES

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")

# name, parent, joint type, origin xyz, origin rpy, axis, mass, com, inertia at com (xx xy xz yy yz zz)
SPATIAL = [
    (
        "l1",
        "world",
        "revolute",
        (0, 0, 0.3),
        (0, 0, 0),
        (0, 0, 1),
        3.0,
        (0.02, 0.01, 0.1),
        (0.05, 0.001, 0.002, 0.04, 0.003, 0.02),
    ),
    (
        "l2",
        "l1",
        "revolute",
        (0, 0.05, 0.2),
        (0.3, 0, 0),
        (0, 1, 0),
        2.0,
        (0.2, 0.0, 0.01),
        (0.01, 0.0, 0.001, 0.03, 0.0, 0.03),
    ),
    (
        "l3",
        "l2",
        "revolute",
        (0.4, 0, 0),
        (0, 0.2, 0.1),
        (1, 0, 0),
        1.0,
        (0.05, 0.1, 0.0),
        (0.006, 0.0005, 0.0, 0.004, 0.0, 0.005),
    ),
    (
        "tool",
        "l3",
        "fixed",
        (0.1, 0.2, 0.0),
        (0.5, 0, 0),
        None,
        0.5,
        (0.0, 0.0, 0.05),
        (0.001, 0.0, 0.0, 0.001, 0.0, 0.0005),
    ),
]
# a planar 3R in a vertical plane whose last body is nearly a point on its axis: its ZZ about
# the origin is tiny, and noise drives the least-squares estimate of it below zero
PLANAR = [
    ("a", "world", "revolute", (0, 0, 0), (0, 0, 0), (0, 0, 1), 2.0, (0.25, 0.0, 0.0), (0.001, 0, 0, 0.04, 0, 0.04)),
    ("b", "a", "revolute", (0.5, 0, 0), (0, 0, 0), (0, 0, 1), 1.5, (0.2, 0.0, 0.0), (0.001, 0, 0, 0.02, 0, 0.02)),
    ("c", "b", "revolute", (0.4, 0, 0), (0, 0, 0), (0, 0, 1), 0.2, (0.005, 0.0, 0.0), (1e-5, 0, 0, 1e-5, 0, 1e-5)),
]


def urdf_text(links, name="arm"):
    out = [f'<robot name="{name}">', '<link name="world"/>']
    for link, parent, kind, xyz, rpy, axis, mass, com, inertia in links:
        ixx, ixy, ixz, iyy, iyz, izz = inertia
        out.append(
            f'<link name="{link}"><inertial><origin xyz="{" ".join(map(str, com))}" rpy="0.1 -0.2 0.3"/>'
            f'<mass value="{mass}"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" '
            f'izz="{izz}"/></inertial></link>'
        )
        joint = [
            f'<joint name="j_{link}" type="{kind}"><parent link="{parent}"/><child link="{link}"/>',
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>',
        ]
        if axis:
            joint.append(
                f'<axis xyz="{" ".join(map(str, axis))}"/><limit lower="-10" upper="10" effort="1" velocity="1"/>'
            )
        out.append("".join(joint) + "</joint>")
    return "\n".join(out + ["</robot>"]) + "\n"


def fourier(n_joints, n, rng, amplitude=1.0, dt=0.01):
    """q, qd, qdd of a 3-harmonic Fourier series per joint, analytically differentiated."""
    t = np.arange(n) * dt
    w = 2 * np.pi * 0.2 * np.arange(1, 4)
    a, b = amplitude * rng.uniform(-0.4, 0.4, (2, n_joints, 3)) / np.arange(1, 4)
    arg = t[:, None, None] * w
    q = (a * np.sin(arg) + b * np.cos(arg)).sum(-1)
    qd = (a * w * np.cos(arg) - b * w * np.sin(arg)).sum(-1)
    qdd = -(a * w**2 * np.sin(arg) + b * w**2 * np.cos(arg)).sum(-1)
    return t, q, qd, qdd


def write_csv(path, names, t, q, qd, qdd, tau):
    header = ["t"] + [f"{s}_{b}" for b in names for s in ("q", "qd", "qdd", "tau")]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for k in range(len(t)):
            w.writerow(
                [repr(float(t[k]))] + [repr(float(x[k, j])) for j in range(len(names)) for x in (q, qd, qdd, tau)]
            )
    return path


def mujoco_data(source, csv_path, moving, n, seed, noise):
    """A CSV of the MJCF's joint torques from MuJoCo's inverse dynamics of it at a Fourier
    trajectory, with noise; and the random generator, for the checks that follow."""
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(source))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    t, q, qd, qdd = fourier(m.nv, n, rng)
    tau = np.empty_like(q)
    for k in range(len(t)):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(m, d)
        tau[k] = d.qfrc_inverse
    return write_csv(csv_path, moving, t, q, qd, qdd, tau + noise * rng.standard_normal(tau.shape)), rng


def assert_mujoco_torques_are(model, result, phi_b, rng, states=3):
    """MuJoCo's inverse dynamics of a compiled (exported) model equals W_b phi_b at random states."""
    import mujoco

    data = mujoco.MjData(model)
    for _ in range(states):
        data.qpos[:], data.qvel[:], data.qacc[:] = rng.uniform(-1, 1, (3, model.nv))
        mujoco.mj_inverse(model, data)
        np.testing.assert_allclose(data.qfrc_inverse, base_regressor(result)(data.qpos, data.qvel, data.qacc) @ phi_b,
                                   rtol=1e-7, atol=1e-7)


def urdf_data(tmp_path, links, n=400, noise=0.0, seed=0, amplitude=1.0):
    """A URDF with known inertials and a CSV of torques from pinocchio's own model of it."""
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(urdf_text(links))
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    rng = np.random.default_rng(seed)
    t, q, qd, qdd = fourier(model.nq, n, rng, amplitude)
    tau = np.array([pin.rnea(model, data, q[k], qd[k], qdd[k]) for k in range(n)])
    tau += noise * rng.standard_normal(tau.shape)
    names = [model.names[j][2:] for j in range(1, model.njoints)]  # j_<link> -> the row's name
    return urdf, write_csv(tmp_path / "data.csv", names, t, q, qd, qdd, tau)


def run(args, capsys=None):
    code = main([str(a) for a in args])
    return code, (capsys.readouterr() if capsys else None)


def psd(body: dict) -> float:
    """The smallest eigenvalue of a body's pseudo-inertia, from the JSON's mass, com, inertia_origin."""
    m, c, inertia = body["mass"], np.array(body["com"]), np.array(body["inertia_origin"])
    J = np.zeros((4, 4))
    J[:3, :3], J[:3, 3], J[3, :3], J[3, 3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia, m * c, m * c, m
    return np.linalg.eigvalsh(J).min()


def triangle(moments) -> bool:
    I1, I2, I3 = np.sort(moments)
    return I1 > 0 and I1 + I2 > I3


def exported_urdf_inertias(path):
    """(mass, principal moments) of each link of an exported URDF that has an inertial."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        i = el.find("inertia").attrib
        tensor = [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
        out[link.get("name")] = (float(el.find("mass").get("value")), np.linalg.eigvalsh(np.array(tensor, dtype=float)))
    return out


def predicted(result, phi_b, q, qd, qdd):
    return base_regressor(result)(q, qd, qdd) @ phi_b


# ---------------------------------------------------------------- the parameters' geometry
def test_pseudo_inertia_of_a_uniform_box_and_a_body_breaking_the_triangle_inequality():
    """A uniform box (sides 0.1, 0.2, 0.3, mass 2, centre at (0.1, 0, 0)): its pseudo-inertia is
    the integral of [x 1][x 1]^T, computed here from its second moments; a body whose
    principal moments break the triangle inequality is not consistent."""
    m, c, sides = 2.0, np.array([0.1, 0.0, 0.0]), np.array([0.1, 0.2, 0.3])
    second = m * sides**2 / 12  # integral of x_i^2 dm about the centre
    I_c = np.diag([second[1] + second[2], second[0] + second[2], second[0] + second[1]])
    I_o = I_c + m * (c @ c * np.eye(3) - np.outer(c, c))
    phi = np.array([I_o[0, 0], I_o[0, 1], I_o[0, 2], I_o[1, 1], I_o[1, 2], I_o[2, 2], *(m * c), m])
    J = np.zeros((4, 4))
    J[:3, :3] = np.diag(second) + m * np.outer(c, c)
    J[:3, 3] = J[3, :3] = m * c
    J[3, 3] = m
    np.testing.assert_allclose(feasible.pseudo_inertia(phi), J, atol=1e-15)
    assert feasible.consistent(phi)
    body = feasible.body_parameters("box", phi)
    np.testing.assert_allclose(body.inertia_com, I_c, atol=1e-15)
    np.testing.assert_allclose(body.com, c)
    bad = phi.copy()
    bad[[0, 3]] = I_o[0, 0] * 0.1, I_o[1, 1] * 0.1  # XX + YY < ZZ at the centre
    assert not feasible.consistent(bad)
    assert not feasible.consistent(np.r_[phi[:9], -1.0])


# ---------------------------------------------------------------- the fit
def test_feasible_fit_of_a_spatial_urdf_arm_and_its_export(tmp_path, capsys):
    """Noisy RNEA data of a spatial 3-joint arm with a lumped tool: the feasible bodies are
    consistent, the torque error is the unconstrained one within 1 %, and the exported URDF,
    read by pinocchio, gives W_b phi_b at random states."""
    urdf, data = urdf_data(tmp_path, SPATIAL, noise=0.02)
    out, robot = tmp_path / "fit.json", tmp_path / "identified.urdf"
    code, cap = run(["identify", urdf, data, "--feasible", "--json", out, "--export", robot], capsys)
    assert code == 0, cap.err
    doc = json.loads(out.read_text())
    fit = doc["feasible"]
    assert set(doc["standard_parameters"]) == {"l1", "l2", "l3"}
    for body in doc["standard_parameters"].values():
        assert body["mass"] > 0 and psd(body) > 0 and triangle(body["principal_moments"])
        assert set(body) >= {"mass", "com", "inertia_com", "inertia_origin"}
    assert fit["unconstrained_relative_error"] <= fit["relative_error"] <= 1.01 * fit["unconstrained_relative_error"]
    assert fit["prior"].startswith("the inertials of")
    result = dimsym.analyze(urdf)
    phi = np.array([fit["standard_vector"][n] for n in result.mechanism.parameter_names])
    phi_b = np.array([p["value"] for p in fit["base_parameters"]])
    np.testing.assert_allclose(coefficient_matrix(result) @ phi, phi_b, rtol=1e-12, atol=1e-12)
    model = pin.buildModelFromUrdf(str(robot))
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2, 2, (3, model.nq))
        np.testing.assert_allclose(
            pin.rnea(model, model.createData(), q, qd, qdd), predicted(result, phi_b, q, qd, qdd), rtol=1e-9, atol=1e-9
        )
    inertias = exported_urdf_inertias(robot)
    assert set(inertias) == {"l1", "l2", "l3"}  # the tool is lumped into l3: its inertial moved there
    assert all(m > 0 and triangle(moments) for m, moments in inertias.values())
    assert "wrote" in cap.out and robot.read_text().startswith("<?xml")


def test_weighted_feasible_fit_weights_the_rows_as_wls(tmp_path, capsys):
    """With --weighted the feasible fit weights each joint's rows by 1 / its noise, as WLS: with
    noise levels 200x apart, the feasible base values are WLS's to a small part of their
    distance from OLS's (it fitted OLS's rows), and the exported robot reproduces them.
    Without --weighted, a note says that OLS's std assume one noise level."""
    urdf, data = urdf_data(tmp_path, SPATIAL, n=600)
    rng = np.random.default_rng(11)
    rows = list(csv.reader(data.open()))
    for j, sigma in enumerate((0.5, 0.01, 0.0025)):
        k = rows[0].index(f"tau_{SPATIAL[j][0]}")
        for row in rows[1:]:
            row[k] = repr(float(row[k]) + sigma * rng.standard_normal())
    with data.open("w", newline="") as f:
        csv.writer(f).writerows(rows)
    code, cap = run(["identify", urdf, data], capsys)  # OLS: a note says its std assume one noise level
    assert code == 0 and "noise levels differ" in cap.out and "--weighted gives WLS" in cap.out
    out, robot = tmp_path / "fit.json", tmp_path / "identified.urdf"
    code, cap = run(["identify", urdf, data, "--weighted", "--feasible", "--json", out, "--export", robot], capsys)
    assert code == 0 and "noise levels differ" not in cap.out, cap.err
    doc = json.loads(out.read_text())
    values = {key: np.array([p["value"] for p in doc[key]]) for key in ("ordinary_least_squares",
                                                                          "weighted_least_squares")}
    ols, wls = values["ordinary_least_squares"], values["weighted_least_squares"]
    found = np.array([p["value"] for p in doc["feasible"]["base_parameters"]])
    assert doc["method"] == "WLS" and np.linalg.norm(found - wls) < 0.05 * np.linalg.norm(wls - ols)
    result = dimsym.analyze(urdf)
    model, rng = pin.buildModelFromUrdf(str(robot)), np.random.default_rng(5)
    q, qd, qdd = rng.uniform(-2, 2, (3, model.nq))
    np.testing.assert_allclose(pin.rnea(model, model.createData(), q, qd, qdd), predicted(result, found, q, qd, qdd),
                               rtol=1e-9, atol=1e-9)


def test_feasible_where_least_squares_is_not_physical(tmp_path):
    """The planar 3R whose last body is nearly a point on its axis, excited little and measured
    with noise: the least-squares base values are realised by no consistent standard vector
    (its minimum-norm standard vector has a pseudo-inertia with a negative eigenvalue), the
    feasible fit's bodies are consistent and its torque error is close to the unconstrained one."""
    urdf, data = urdf_data(tmp_path, PLANAR, n=300, noise=0.05, seed=0, amplitude=0.3)
    result = dimsym.analyze(urdf)
    mech = result.mechanism
    W, y = feasible.stacked(result, read_trajectory(data, tuple(mech.actuated)))
    ols = np.linalg.lstsq(W, y, rcond=None)[0]
    standard = minimum_norm_standard(result, ols)
    blocks = feasible.body_blocks(mech)
    assert not all(feasible.consistent(standard[k : k + 10]) for _, k in blocks)
    prob = feasible.problem(result, W, y)
    assert feasible.realise(prob, ols, feasible.FeasibleOptions()) is None
    fit = feasible.fit(result, W, y)
    assert not fit.unconstrained_consistent
    assert all(feasible.consistent(fit.standard[k : k + 10]) for _, k in blocks)
    assert all(b.mass > 0 and triangle(b.principal_moments) for b in fit.bodies)
    assert fit.relative_error <= 1.05 * fit.unconstrained_error
    np.testing.assert_allclose(fit.base, coefficient_matrix(result) @ fit.standard, rtol=1e-12, atol=1e-14)


def test_export_without_feasible_refuses_an_inconsistent_estimate(tmp_path, capsys):
    urdf, data = urdf_data(tmp_path, PLANAR, n=300, noise=0.05, seed=0, amplitude=0.3)
    robot = tmp_path / "out.urdf"
    code, cap = run(["identify", urdf, data, "--export", robot], capsys)
    assert code == 2 and "add --feasible" in cap.err and cap.err.count("\n") == 1 and not robot.exists()


def test_export_without_feasible_writes_a_consistent_estimate(tmp_path, capsys):
    """Noise-free data: the least-squares base values are the true ones, which the file's own
    inertials realise; the export writes a consistent realisation of exactly them."""
    urdf, data = urdf_data(tmp_path, SPATIAL)
    robot, out = tmp_path / "out.urdf", tmp_path / "out.json"
    code, cap = run(["identify", urdf, data, "--export", robot, "--json", out], capsys)
    assert code == 0, cap.err
    result = dimsym.analyze(urdf)
    phi_b = np.array([p["value"] for p in json.loads(out.read_text())["base_parameters"]])
    model = pin.buildModelFromUrdf(str(robot))
    rng = np.random.default_rng(2)
    q, qd, qdd = rng.uniform(-2, 2, (3, model.nq))
    np.testing.assert_allclose(
        pin.rnea(model, model.createData(), q, qd, qdd), predicted(result, phi_b, q, qd, qdd), rtol=1e-7, atol=1e-8
    )


def test_a_mechanism_file_with_friction_exported_as_urdf(tmp_path, capsys):
    """The PUMA 560 (MDH, armature, viscous and Coulomb friction): data from pinocchio's RNEA of
    a model built from known physical inertias (set on pinocchio's joints directly) plus
    friction; the feasible friction is >= 0, the URDF written from the table has the table's
    joints and joint variable, pinocchio reads its damping and friction, and its RNEA plus the
    joint terms gives W_b phi_b."""
    from dimsym.numeric.model import build_model

    case = CASES / "puma560_friction.yaml"
    mech = dimsym.load(case)
    model = build_model(mech).pin_model.copy()
    rng = np.random.default_rng(4)
    for j in range(1, model.njoints):  # MDH: body frame = joint frame
        model.inertias[j] = pin.Inertia(
            rng.uniform(1, 5), rng.uniform(-0.1, 0.1, 3), np.diag(rng.uniform(0.05, 0.1, 3))
        )
    ia, fv, fc = rng.uniform(0.1, 0.5, (3, model.nv))
    t, q, qd, qdd = fourier(model.nq, 600, rng)
    tau = np.array([pin.rnea(model, model.createData(), q[k], qd[k], qdd[k]) for k in range(len(t))])
    tau += ia * qdd + fv * qd + fc * np.sign(qd) + 0.01 * rng.standard_normal(tau.shape)
    data = write_csv(tmp_path / "puma.csv", list(mech.actuated), t, q, qd, qdd, tau)
    robot, out = tmp_path / "puma.urdf", tmp_path / "puma.json"
    code, cap = run(["identify", case, data, "--feasible", "--export", robot, "--json", out], capsys)
    assert code == 0, cap.err
    fit = json.loads(out.read_text())["feasible"]
    joints = fit["joint_parameters"]
    assert all(v >= 0 for v in joints.values()) and set(joints) == {
        f"{k}{b}" for k in ("IA", "FV", "FC") for b in mech.actuated
    }
    exported = pin.buildModelFromUrdf(str(robot))
    assert [exported.names[j] for j in range(1, exported.njoints)] == [f"joint_{b}" for b in mech.actuated]
    np.testing.assert_allclose(exported.damping, [joints[f"FV{b}"] for b in mech.actuated], rtol=1e-15)
    np.testing.assert_allclose(exported.friction, [joints[f"FC{b}"] for b in mech.actuated], rtol=1e-15)
    result = dimsym.analyze(case)
    phi_b = np.array([p["value"] for p in fit["base_parameters"]])
    armature = np.array([joints[f"IA{b}"] for b in mech.actuated])
    for _ in range(4):
        x, xd, xdd = rng.uniform(-2, 2, (3, 6))
        qc = np.concatenate([[np.cos(v), np.sin(v)] for v in x])  # continuous joints: cos, sin
        expected = (
            pin.rnea(exported, exported.createData(), qc, xd, xdd)
            + armature * xdd
            + exported.damping * xd
            + exported.friction * np.sign(xd)
        )
        np.testing.assert_allclose(expected, predicted(result, phi_b, x, xd, xdd), rtol=1e-8, atol=1e-8)


def test_a_standard_dh_table_exported_as_urdf(tmp_path, capsys):
    """Standard DH puts the body frame at the link's far end: the URDF's link frame is the joint
    frame and the inertial is moved by the row's offset. Its RNEA gives W_b phi_b."""
    from test_observation import rnea_torque

    from dimsym.numeric.model import build_model

    case = CASES / "puma560_dh.yaml"
    result = dimsym.analyze(case)
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(6)
    phi = np.zeros(result.n_standard)
    for _, k in feasible.body_blocks(mech):  # consistent bodies: a point mass and a small sphere
        m, c = rng.uniform(1, 3), rng.uniform(-0.2, 0.2, 3)
        I_o = 0.01 * m * np.eye(3) + m * (c @ c * np.eye(3) - np.outer(c, c))
        phi[k : k + 10] = [I_o[0, 0], I_o[0, 1], I_o[0, 2], I_o[1, 1], I_o[1, 2], I_o[2, 2], *(m * c), m]
    t, q, qd, qdd = fourier(6, 500, rng)
    tau = np.array([rnea_torque(model, phi, q[k], qd[k], qdd[k]) for k in range(len(t))])
    data = write_csv(
        tmp_path / "dh.csv", list(mech.actuated), t, q, qd, qdd, tau + 0.01 * rng.standard_normal(tau.shape)
    )
    robot, out = tmp_path / "dh.urdf", tmp_path / "dh.json"
    code, cap = run(["identify", case, data, "--feasible", "--export", robot, "--json", out], capsys)
    assert code == 0, cap.err
    phi_b = np.array([p["value"] for p in json.loads(out.read_text())["feasible"]["base_parameters"]])
    exported = pin.buildModelFromUrdf(str(robot))
    for _ in range(4):
        x, xd, xdd = rng.uniform(-2, 2, (3, 6))
        qc = np.concatenate([[np.cos(v), np.sin(v)] for v in x])
        np.testing.assert_allclose(
            pin.rnea(exported, exported.createData(), qc, xd, xdd),
            predicted(result, phi_b, x, xd, xdd),
            rtol=1e-8,
            atol=1e-8,
        )
    assert all(m > 0 and triangle(moments) for m, moments in exported_urdf_inertias(robot).values())


# ---------------------------------------------------------------- MJCF
def test_mjcf_arm_identified_from_mujoco_and_exported(tmp_path, capsys):
    """The MJCF arm (a hinge off its body origin, a slide, two hinges in one body, a welded
    tool): torques from MuJoCo's inverse dynamics of the file, noise; the exported MJCF,
    compiled by MuJoCo, gives W_b phi_b at random states and its inertias are consistent."""
    mujoco = pytest.importorskip("mujoco")
    source = tmp_path / "arm.xml"
    source.write_text((CASES / "mjcf" / "arm.xml").read_text())
    result = dimsym.analyze(source)
    moving = [b.name for b in result.mechanism.bodies if b.joint != "fixed"]
    assert list(result.mechanism.actuated) == moving  # the joints in MuJoCo's order
    data, rng = mujoco_data(source, tmp_path / "arm.csv", moving, 500, 7, 0.005)
    robot, out = tmp_path / "identified.xml", tmp_path / "arm.json"
    code, cap = run(["identify", source, data, "--feasible", "--export", robot, "--json", out], capsys)
    assert code == 0, cap.err
    fit = json.loads(out.read_text())["feasible"]
    assert fit["relative_error"] <= 1.01 * fit["unconstrained_relative_error"]
    phi_b = np.array([p["value"] for p in fit["base_parameters"]])
    e = mujoco.MjModel.from_xml_path(str(robot))
    ed = mujoco.MjData(e)
    for _ in range(4):
        ed.qpos[:], ed.qvel[:], ed.qacc[:] = rng.uniform(-1, 1, (3, e.nv))
        mujoco.mj_inverse(e, ed)
        np.testing.assert_allclose(
            ed.qfrc_inverse, predicted(result, phi_b, ed.qpos, ed.qvel, ed.qacc), rtol=1e-7, atol=1e-7
        )
    moving_bodies = [b for b in range(1, e.nbody) if e.body_mass[b] > 0]
    assert all(triangle(e.body_inertia[b]) for b in moving_bodies)
    assert e.body_mass[e.nbody - 1] == 0  # the tool, lumped into the wrist's row


# ---------------------------------------------------------------- other structures
def test_floating_base_urdf_feasible_and_exported(tmp_path):
    """The spatial arm on a free-flyer: the base wrench and the joint torques from pinocchio's
    RNEA with a free-flyer; the exported URDF on a free-flyer gives W_b phi_b."""
    from dimsym.identification.export import export_text
    from dimsym.identification.identify import Trajectory
    from dimsym.identification.inertials import file_prior

    urdf = tmp_path / "robot.urdf"
    urdf.write_text(urdf_text(SPATIAL))
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    rng = np.random.default_rng(9)
    n = 60
    q = np.array([pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(n)])
    v, a = rng.uniform(-1, 1, (2, n, model.nv))
    tau = np.array([pin.rnea(model, model.createData(), q[k], v[k], a[k]) for k in range(n)])
    tau += 0.01 * rng.standard_normal(tau.shape)
    mech = dimsym.load(urdf, floating_base=True)
    result = dimsym.analyze(mech)
    W, y = feasible.stacked(result, Trajectory(tuple(mech.actuated), q, v, a, tau, floating=True))
    prior = file_prior(urdf, mech, floating_base=True)
    fit = feasible.fit(result, W, y, feasible.FeasibleOptions(prior=prior, prior_source="file"))
    assert all(b.mass > 0 and triangle(b.principal_moments) for b in fit.bodies) and len(fit.bodies) == 4
    robot = tmp_path / "floating.urdf"
    robot.write_text(export_text(urdf, mech, fit.standard, floating_base=True)[0])
    exported = pin.buildModelFromUrdf(str(robot), pin.JointModelFreeFlyer())
    for k in range(3):
        np.testing.assert_allclose(
            pin.rnea(exported, exported.createData(), q[k], v[k], a[k]),
            base_regressor(result)(q[k], v[k], a[k]) @ fit.base,
            rtol=1e-8,
            atol=1e-8,
        )


def test_closed_loop_feasible_and_its_export_refused(tmp_path, capsys):
    """The four-bar (a mechanism file with a loop): the feasible fit works through the loop's
    base regressor; URDF cannot hold the loop, so the export is refused before the fit."""
    from test_observation import rnea_torque

    from dimsym.identification.identify import Trajectory
    from dimsym.numeric.loops import closed_samples
    from dimsym.numeric.model import build_model

    result = dimsym.analyze(CASES / "fourbar.yaml")
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(8)
    phi = np.zeros(result.n_standard)
    for _, k in feasible.body_blocks(mech):
        m = rng.uniform(0.5, 1.5)
        phi[k : k + 10] = [0.03 * m, 0, 0, 0.03 * m, 0, 0.03 * m, 0.1 * m, 0, 0, m]
    s = closed_samples(model, 80, rng)
    act = [model.q_index(b) for b in mech.actuated]
    tau = np.array([s.projection[k].T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k]) for k in range(len(s))])
    data = Trajectory(tuple(mech.actuated), s.q[:, act], s.v[:, act], s.a[:, act], tau)
    W, y = feasible.stacked(result, data)
    fit = feasible.fit(result, W, y)
    assert all(feasible.consistent(fit.standard[k : k + 10]) for _, k in feasible.body_blocks(mech))
    assert fit.relative_error < 1e-5  # noise-free, and consistent parameters made the data
    csv_path = write_csv(
        tmp_path / "loop.csv", list(mech.actuated), np.arange(len(s)) * 0.01, s.q[:, act], s.v[:, act], s.a[:, act], tau
    )
    code, cap = run(
        ["identify", CASES / "fourbar.yaml", csv_path, "--feasible", "--export", tmp_path / "l.urdf"], capsys
    )
    assert code == 2 and "closed loop cannot be written as URDF" in cap.err and not (tmp_path / "l.urdf").exists()


# ---------------------------------------------------------------- refusals
@pytest.mark.parametrize(
    "extra, words",
    [
        (["--export", "{tmp}/out.txt"], "expected a .urdf or an .xml"),
        (["--export", "{tmp}/out.xml"], "the source is URDF"),
        (["--export", "{urdf}"], "over an input file"),
        (["--export", "{tmp}/mine.urdf"], "not written by dimsym"),
        (["--regularisation", "0.1"], "expected --feasible"),
    ],
)
def test_bad_export_requests_are_one_line_errors(tmp_path, capsys, extra, words):
    urdf, data = urdf_data(tmp_path, SPATIAL, n=50)
    (tmp_path / "mine.urdf").write_text("<robot/>\n")
    args = [a.format(tmp=tmp_path, urdf=urdf) for a in extra]
    code, cap = run(["identify", urdf, data, *args], capsys)
    assert code == 2 and words in cap.err and cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert (tmp_path / "mine.urdf").read_text() == "<robot/>\n" and urdf.read_text() == urdf_text(SPATIAL)


def test_a_negative_regularisation_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as info:
        main(["identify", "case.yaml", "data.csv", "--feasible", "--regularisation", "-1"])
    assert info.value.code == 2 and "expected a finite number >= 0" in capsys.readouterr().err


def test_a_missing_solver_is_said(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(InputError, match=r"pip install 'dimsym\[feasible\]'"):
        feasible._cvxpy()


def test_mjcf_friction_written_to_the_joints(tmp_path):
    """The MJCF arm with armature, viscous and Coulomb friction identified (options given
    through the API: the importer adds none): torques from MuJoCo with joint armature and
    damping; the exported joints carry the feasible IA, FV, FC as armature, damping and
    frictionloss, and MuJoCo's inverse dynamics of the export (its friction-loss constraint
    force replaced by FC sign(qd)) gives W_b phi_b."""
    import dataclasses

    from dimsym.identification.export import export_text
    from dimsym.identification.identify import Trajectory
    from dimsym.io.mechanism import Options

    mujoco = pytest.importorskip("mujoco")
    source = tmp_path / "arm.xml"
    source.write_text(
        (CASES / "mjcf" / "arm.xml").read_text().replace('type="hinge"', 'type="hinge" damping="0.3" armature="0.05"')
    )
    m = mujoco.MjModel.from_xml_path(str(source))
    d = mujoco.MjData(m)
    mech = dimsym.load(source)
    mech = dataclasses.replace(mech, options=Options(friction=("viscous", "coulomb"), armature=True))
    result = dimsym.analyze(mech)
    rng = np.random.default_rng(11)
    t, q, qd, qdd = fourier(m.nv, 400, rng)
    tau = np.empty_like(q)
    for k in range(len(t)):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(m, d)
        tau[k] = d.qfrc_inverse
    W, y = feasible.stacked(
        result, Trajectory(tuple(mech.actuated), q, qd, qdd, tau + 0.002 * rng.standard_normal(tau.shape))
    )
    fit = feasible.fit(result, W, y)
    assert all(v >= 0 for v in fit.joints.values())
    robot = tmp_path / "out.xml"
    robot.write_text(export_text(source, mech, fit.standard)[0])
    e = mujoco.MjModel.from_xml_path(str(robot))
    rows = list(mech.actuated)  # the joints' rows in MuJoCo's joint order (all hinges and the slide)
    for attr, kind in (("dof_damping", "FV"), ("dof_frictionloss", "FC"), ("dof_armature", "IA")):
        np.testing.assert_allclose(getattr(e, attr), [fit.joints[f"{kind}{r}"] for r in rows], rtol=1e-15)
    hinge = [int(e.jnt_type[j]) == 3 for j in range(e.njnt)]
    np.testing.assert_allclose(
        [fit.joints[f"FV{r}"] for r, h in zip(rows, hinge, strict=True) if h], 0.3, rtol=0.05
    )  # the file's
    ed = mujoco.MjData(e)
    for _ in range(4):
        ed.qpos[:], ed.qvel[:], ed.qacc[:] = rng.uniform(-1, 1, (3, e.nv))
        mujoco.mj_inverse(e, ed)
        expected = ed.qfrc_inverse + ed.qfrc_constraint + e.dof_frictionloss * np.sign(ed.qvel)
        np.testing.assert_allclose(
            expected, base_regressor(result)(ed.qpos, ed.qvel, ed.qacc) @ fit.base, rtol=1e-7, atol=1e-7
        )


def test_mjcf_joint_terms_through_the_command_line(tmp_path, capsys):
    """An MJCF whose hinges have damping and armature, torques from MuJoCo's inverse dynamics
    of it. Without --friction/--armature the fit leaves them out: a note says so, and the
    export sets them to 0 (it kept the file's, on top of inertials that had absorbed part of
    them: its torques were not the identified W_b phi_b). With --friction viscous --armature
    they are identified (the torque error falls to the noise) and written, the file's damping
    found again; either export's MuJoCo inverse dynamics is W_b phi_b of its fit."""
    mujoco = pytest.importorskip("mujoco")
    source = tmp_path / "arm.xml"
    source.write_text(
        (CASES / "mjcf" / "arm.xml").read_text().replace('type="hinge"', 'type="hinge" damping="0.3" armature="0.05"')
    )
    moving = [b.name for b in dimsym.load(source).bodies if b.joint != "fixed"]
    data, rng = mujoco_data(source, tmp_path / "arm.csv", moving, 500, 13, 0.002)
    errors = {}
    for label, flags in (("left out", []), ("identified", ["--friction", "viscous", "--armature"])):
        robot, out = tmp_path / f"{label[0]}.xml", tmp_path / f"{label[0]}.json"
        code, cap = run(["identify", source, data, *flags, "--feasible", "--export", robot, "--json", out], capsys)
        assert code == 0, cap.err
        fit = json.loads(out.read_text())["feasible"]
        errors[label] = fit["relative_error"]
        e = mujoco.MjModel.from_xml_path(str(robot))
        hinges = [j for j in range(e.njnt) if int(e.jnt_type[j]) == 3]
        if label == "left out":
            assert "the fit leaves out" in cap.err and "damping 0.3" in cap.err and "armature 0.05" in cap.err
            assert "set to 0" in cap.out and not e.dof_damping.any() and not e.dof_armature.any()
        else:
            assert "leaves out" not in cap.err
            np.testing.assert_allclose(e.dof_damping[[int(e.jnt_dofadr[j]) for j in hinges]], 0.3, rtol=0.05)
        mech = dimsym.load(source, friction=("viscous",) if flags else (), armature=bool(flags))
        result, phi_b = dimsym.analyze(mech), np.array([p["value"] for p in fit["base_parameters"]])
        assert_mujoco_torques_are(e, result, phi_b, rng)
    assert errors["identified"] < 0.2 * errors["left out"]


def test_mjcf_springs_and_gravity_compensation_are_noted_and_written_as_0(tmp_path, capsys):
    """A joint's stiffness, a springdamper (which MuJoCo turns into stiffness and damping from the
    inertia at compile time) and a body's gravcomp have no parameter of dimsym's: they were
    neither noted nor zeroed, and a kept springdamper set damping again on the export's new
    inertia. Now each is noted, set to 0 (springdamper="0 0"), and the export's MuJoCo inverse
    dynamics is W_b phi_b."""
    mujoco = pytest.importorskip("mujoco")
    text = (CASES / "mjcf" / "arm.xml").read_text()
    text = text.replace('type="hinge"', 'type="hinge" stiffness="3"', 1).replace(
        'name="elbow" type="hinge"', 'name="elbow" type="hinge" springdamper="0.2 0.5"').replace(
        '<body name="upper"', '<body name="upper" gravcomp="0.5"')
    source = tmp_path / "arm.xml"
    source.write_text(text)
    moving = [b.name for b in dimsym.load(source).bodies if b.joint != "fixed"]
    data, rng = mujoco_data(source, tmp_path / "arm.csv", moving, 400, 17, 0.002)
    robot, out = tmp_path / "out.xml", tmp_path / "out.json"
    code, cap = run(["identify", source, data, "--feasible", "--export", robot, "--json", out], capsys)
    assert code == 0, cap.err
    assert "stiffness 3" in cap.err and "gravcomp 0.5" in cap.err and "set to 0" in cap.out
    e = mujoco.MjModel.from_xml_path(str(robot))
    assert not e.jnt_stiffness.any() and not e.dof_damping.any() and not e.body_gravcomp.any()
    result = dimsym.analyze(source)
    phi_b = np.array([p["value"] for p in json.loads(out.read_text())["feasible"]["base_parameters"]])
    assert_mujoco_torques_are(e, result, phi_b, rng)


def test_urdf_dynamics_the_fit_leaves_out_are_written_as_0(tmp_path, capsys):
    """A URDF joint's <dynamics damping friction> that the fit does not identify: said by a note,
    and 0 in the export (the file's values kept would add torques the identified model does not
    have); with --friction viscous the damping is the identified FV and the friction 0."""
    urdf, data = urdf_data(tmp_path, SPATIAL, noise=0.01)
    text = urdf.read_text().replace('<child link="l2"/>', '<child link="l2"/><dynamics damping="0.7" friction="0.2"/>')
    urdf.write_text(text)
    for flags in ([], ["--friction", "viscous"]):
        robot = tmp_path / f"out{len(flags)}.urdf"
        code, cap = run(["identify", urdf, data, *flags, "--feasible", "--export", robot], capsys)
        assert code == 0, cap.err
        dynamics = ET.parse(robot).getroot().find("joint[@name='j_l2']/dynamics")
        assert dynamics.get("friction") == "0" and "j_l2 friction 0.2" in cap.err + cap.out
        if flags:
            assert float(dynamics.get("damping")) >= 0 and "j_l2 damping" not in cap.err
        else:
            assert dynamics.get("damping") == "0" and "j_l2 damping 0.7" in cap.err and "set to 0" in cap.out


def test_an_identified_offset_the_export_cannot_hold_is_said(tmp_path, capsys):
    """URDF and MJCF have no place for a friction offset FO: the export left it out without a
    word, and the written robot lacked its constant torques."""
    urdf, data = urdf_data(tmp_path, SPATIAL, noise=0.01)
    code, cap = run(["identify", urdf, data, "--friction", "offset", "--feasible", "--export", tmp_path / "o.urdf"],
                    capsys)
    assert code == 0 and "friction offset (FO) has no place in URDF or MJCF: not written" in cap.out, cap.err


def test_friction_flags_on_a_mechanism_file_are_refused(capsys):
    """A mechanism file gives its joint parameters in its options: the flags are refused there."""
    code, cap = run(["run", CASES / "puma560.yaml", "--friction", "viscous"], capsys)
    assert code == 2 and "options.friction" in cap.err and cap.err.count("\n") == 1
    with pytest.raises(SystemExit) as info:
        main(["run", str(CASES / "mjcf" / "arm.xml"), "--friction", "viscous,dry"])
    assert info.value.code == 2 and "expected a comma list of viscous, coulomb, offset" in capsys.readouterr().err


def test_prior_distance_bounds_the_estimate_and_prior_none_ignores_the_file(tmp_path):
    """--prior-distance D keeps the scaled distance to the file's inertials within D times their
    norm (a prior far from the data's parameters: the bound is active, and the fit worse than
    without it); --prior none regularises toward 0 instead."""
    from dimsym.identification.inertials import file_prior
    from dimsym.io.mechanism import characteristic_length

    urdf, data = urdf_data(tmp_path, SPATIAL, noise=0.01)
    result = dimsym.analyze(urdf)
    mech = result.mechanism
    W, y = feasible.stacked(result, read_trajectory(data, tuple(mech.actuated)))
    prior = 1.5 * file_prior(urdf, mech)  # every body 50 % heavier than the one that made the data
    s = feasible.scales(mech, characteristic_length(mech.lengths.values()))
    free = feasible.fit(result, W, y, feasible.FeasibleOptions(prior=prior))
    bounded = feasible.fit(result, W, y, feasible.FeasibleOptions(prior=prior, distance=0.1))
    distance = np.linalg.norm((bounded.standard - prior) / s) / np.linalg.norm(prior / s)
    assert (
        distance <= 0.1 * (1 + 1e-6) and np.linalg.norm((free.standard - prior) / s) / np.linalg.norm(prior / s) > 0.1
    )
    assert bounded.relative_error > 1.5 * free.relative_error
    out = tmp_path / "none.json"
    assert main(["identify", str(urdf), str(data), "--feasible", "--prior", "none", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["feasible"]["prior"].startswith("none")


def test_feasible_fits_the_data_identify_fits(tmp_path):
    """With a hold-out part and decimation, the feasible fit sees identify's fit rows: its
    unconstrained error is identify's own fit error, over the same samples."""
    urdf, data = urdf_data(tmp_path, SPATIAL, n=600, noise=0.02)
    out = tmp_path / "o.json"
    args = ["identify", urdf, data, "--feasible", "--holdout", "0.3", "--decimate", "2", "--json", out]
    assert main([str(a) for a in args]) == 0
    doc = json.loads(out.read_text())
    assert doc["fit"]["samples"] < 0.7 * 600
    assert doc["feasible"]["unconstrained_relative_error"] == pytest.approx(doc["fit"]["relative_error"], rel=1e-9)
    checked = doc["feasible"]["validation"]  # the hold-out part, predicted by both estimates
    assert checked["unconstrained_relative_error"] == pytest.approx(doc["validation"]["relative_error"], rel=1e-9)
    assert checked["relative_error"] <= 1.05 * checked["unconstrained_relative_error"]


def test_an_mjcf_closed_loop_is_written_back(tmp_path):
    """The MJCF four-bar (a connect equality closes the loop): the feasible fit through the
    loop's regressor, exported as a copy of the MJCF; MuJoCo compiles it, and the inertias it
    compiled, read back on the rows, give the feasible base values."""
    from test_observation import rnea_torque

    from dimsym.identification.export import export_text
    from dimsym.identification.identify import Trajectory
    from dimsym.identification.inertials import file_prior
    from dimsym.numeric.loops import closed_samples
    from dimsym.numeric.model import build_model
    from dimsym.numeric.regressor import coefficient_matrix

    pytest.importorskip("mujoco")
    source = tmp_path / "fourbar.xml"
    source.write_text((CASES / "mjcf" / "fourbar.xml").read_text())
    result = dimsym.analyze(source)
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(12)
    phi = np.zeros(result.n_standard)
    for _, k in feasible.body_blocks(mech):
        m = rng.uniform(0.5, 1.5)
        phi[k : k + 10] = [0.03 * m, 0, 0, 0.03 * m, 0, 0.03 * m, 0.1 * m, 0, 0, m]
    s = closed_samples(model, 80, rng)
    act = [model.q_index(b) for b in mech.actuated]
    tau = np.array([s.projection[k].T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k]) for k in range(len(s))])
    W, y = feasible.stacked(result, Trajectory(tuple(mech.actuated), s.q[:, act], s.v[:, act], s.a[:, act], tau))
    fit = feasible.fit(result, W, y)
    robot = tmp_path / "out.xml"
    robot.write_text(export_text(source, mech, fit.standard)[0])
    written = file_prior(robot, mech)
    np.testing.assert_allclose(coefficient_matrix(result) @ np.nan_to_num(written), fit.base, rtol=1e-9, atol=1e-12)
    assert dimsym.load(robot).closures == mech.closures
