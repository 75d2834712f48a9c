"""Floating base (`base: floating`): the frame `base` moves on a free-flyer joint and W gets
its six equations. Checked against a hand-written Newton-Euler regressor of a free body,
against pinocchio's own free-flyer model of the same robot built from a URDF, and against
the rank of pinocchio's regressor."""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
import yaml

import dimsym
from dimsym.errors import InputError
from dimsym.io.mechanism import floating
from dimsym.io.parse import load, parse_mechanism
from dimsym.numeric.base import numeric_rank
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import draw_samples, observation_matrix, random_samples
from dimsym.pipeline import numeric_stage

from conftest import CASES

FREE_BODY = """\
name: one free body
base: floating
gravity: GRAVITY
bodies:
  - {name: b, parent: base, joint: fixed, origin: {xyz: [0, 0, 0]}}
"""

FLOATING_CHAIN = """\
name: floating 2-link chain on a free body
base: floating
gravity: GRAVITY
lengths: {L1: 0.5, D: 0.2}
bodies:
  - {name: "0", parent: base, joint: fixed, origin: {xyz: [0, 0, 0]}}
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: D, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: pi/2, a: L1, theta: q, d: 0}
"""

# The same robot written independently as a URDF (inertias at the link frames, so the
# contract's parameters of each link are pinocchio's of its joint, reordered).
FLOATING_CHAIN_URDF = """<robot name="chain">
  <link name="l0"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><limit lower="-10" upper="10" effort="1" velocity="1"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><limit lower="-10" upper="10" effort="1" velocity="1"/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"""

CONTRACT_TO_PIN = [9, 6, 7, 8, 0, 1, 3, 2, 4, 5]  # pinocchio's [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]


def _mech(text, gravity=(0, 0, -9.81)):
    return parse_mechanism(yaml.safe_load(text.replace("GRAVITY", str(list(gravity)))))


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _newton_euler_columns(R, v, w, dv, dw, g):
    """The wrench on a free body about its frame origin, in its frame, linear in
    [XX XY XZ YY YZ ZZ MX MY MZ M] (a hand derivation, no pinocchio):
    with the origin's classical acceleration a = dv + w x v and gravity in the body frame
    gb = R^T g,   f = m (a - gb) + dw x h + w x (w x h),   n = J dw + w x J w + h x (a - gb)."""
    a, gb = dv + np.cross(w, v), R.T @ g
    cols = np.zeros((6, 10))
    for k, entry in enumerate([(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]):
        J = np.zeros((3, 3))
        J[entry], J[entry[::-1]] = 1.0, 1.0
        cols[3:, k] = J @ dw + np.cross(w, J @ w)
    for k in range(3):
        h = np.eye(3)[k]
        cols[:3, 6 + k] = np.cross(dw, h) + np.cross(w, np.cross(w, h))
        cols[3:, 6 + k] = np.cross(h, a - gb)
    cols[:3, 9] = a - gb
    return cols


@pytest.mark.parametrize("gravity", [(0, 0, -9.81), (0, 0, 0)])
def test_free_body_rows_are_the_newton_euler_equations(gravity):
    model = build_model(_mech(FREE_BODY, gravity))
    S = random_samples(model, 6, np.random.default_rng(1))
    W = observation_matrix(model, S)
    assert W.shape == (36, 10)
    for k in range(6):
        R = pin.Quaternion(S.q[k, 3:7]).matrix()  # pinocchio stores (x, y, z, w)
        v, w, dv, dw = S.v[k, :3], S.v[k, 3:], S.a[k, :3], S.a[k, 3:]
        np.testing.assert_allclose(W[6 * k:6 * k + 6], _newton_euler_columns(R, v, w, dv, dw, np.array(gravity)),
                                   atol=1e-10)


@pytest.mark.parametrize("gravity", [(0, 0, -9.81), (0, 0, 0)])
def test_a_free_body_has_all_ten_parameters_identifiable(gravity):
    """From the Newton-Euler rows above: M multiplies a - gb, each first moment h_k a column
    with dw x e_k in the force, each inertia entry J_ij a column J_ij dw + ... in the moment
    only. For random (v, w, dv, dw) these ten columns are independent: rank 10, so every
    parameter is its own base parameter. Gravity enters only through a - gb and the base
    acceleration dv is drawn in every direction, so without gravity the rank is the same
    (unlike a fixed base, where gravity alone reveals the first moments of a static arm)."""
    result = dimsym.analyze(_mech(FREE_BODY, gravity))
    assert result.n_standard == result.n_base == 10
    assert not result.no_effect
    assert all(len(p.terms) == 1 for p in result.base_parameters)


def _urdf_model(tmp_path):
    path = tmp_path / "chain.urdf"
    path.write_text(FLOATING_CHAIN_URDF)
    return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


@pytest.mark.parametrize("gravity", [(0, 0, -9.81), (0.0, 3.0, -9.0)])
def test_floating_chain_equals_pinocchios_free_flyer_regressor(tmp_path, gravity):
    """W (the six base rows and the two joint rows) equals pinocchio's regressor of the
    URDF model built with a FreeFlyer root, parameters reordered body by body."""
    model = build_model(_mech(FLOATING_CHAIN, gravity))
    ref = _urdf_model(tmp_path)
    ref.gravity = pin.Motion(np.array(gravity), np.zeros(3))
    data = ref.createData()
    S = random_samples(model, 5, np.random.default_rng(2))
    W = observation_matrix(model, S)
    perm = np.zeros((30, 30))
    for b in range(3):
        perm[10 * b + np.arange(10), 10 * b + np.array(CONTRACT_TO_PIN)] = 1.0
    for k in range(5):
        Y = pin.computeJointTorqueRegressor(ref, data, S.q[k], S.v[k], S.a[k])
        np.testing.assert_allclose(W[8 * k:8 * k + 8], Y @ perm, atol=1e-10)


def test_floating_chain_base_count_is_pinocchios_rank(tmp_path):
    """n_base equals the rank of pinocchio's stacked free-flyer regressor (random states of
    its own), with and without gravity (the free-flyer's acceleration absorbs gravity)."""
    ref = _urdf_model(tmp_path)
    data, rng = ref.createData(), np.random.default_rng(5)
    Y = []
    for _ in range(40):
        q = pin.randomConfiguration(ref, -np.ones(ref.nq), np.ones(ref.nq))
        q[3:7] /= np.linalg.norm(q[3:7])
        Y.append(pin.computeJointTorqueRegressor(ref, data, q, rng.standard_normal(ref.nv),
                                                 rng.standard_normal(ref.nv)).copy())
    rank = numeric_rank(np.vstack(Y))[0]
    with_g, without_g = (dimsym.analyze(_mech(FLOATING_CHAIN, g)) for g in ((0, 0, -9.81), (0, 0, 0)))
    assert with_g.n_base == without_g.n_base == rank
    assert rank > 20  # a fixed base would lose the base body's 10 and more
    assert with_g.status_counts()["numeric"] == 0


def test_a_fixed_base_chain_loses_what_the_floating_one_keeps():
    """The same chain bolted down: the base body has no effect and the first link keeps
    only what its rotation about z reveals."""
    fixed = dimsym.analyze(_mech(FLOATING_CHAIN.replace("base: floating\n", "")))
    free = dimsym.analyze(_mech(FLOATING_CHAIN))
    assert fixed.n_base < free.n_base
    assert {f"{k}0" for k in ("XX", "M", "MX")} <= set(fixed.no_effect)


def test_floating_helper_and_refusals(write_case):
    fixed = _mech(FLOATING_CHAIN.replace("base: floating\n", ""))
    assert not fixed.floating and floating(fixed).floating
    assert build_model(floating(fixed)).pin_model.nv == 8
    with pytest.raises(InputError, match="base.*expected one of fixed, floating"):
        dimsym.load(write_case(FREE_BODY.replace("floating", "flying").replace("GRAVITY", "[0, 0, -9.81]")))


def _floating_fourbar():
    data = yaml.safe_load((CASES / "fourbar.yaml").read_text())
    data["base"] = "floating"
    data["bodies"].insert(0, {"name": "frame", "parent": "base", "joint": "fixed", "origin": {"xyz": [0, 0, 0]}})
    return parse_mechanism(data)


def _closure_residual(model, q, v, a):
    """The four-bar's revolute closure (rocker tip on the pivot at (L0, 0, 0) of the frame
    `base`) in the floating model, by pinocchio's kinematics alone: the origin gap, its
    velocity and classical acceleration, and the products x.z, y.z of the two axes."""
    pm = pin.Model(model.pin_model)
    L0, L3 = model.geometry["L0"], model.geometry["L3"]
    tip = pm.addFrame(pin.Frame("tip", model.joint_id["3"], pin.SE3(np.eye(3), np.array([L3, 0, 0])),
                                pin.FrameType.OP_FRAME))
    pivot = pm.addFrame(pin.Frame("pivot", model.joint_id["frame"], pin.SE3(np.eye(3), np.array([L0, 0, 0])),
                                  pin.FrameType.OP_FRAME))
    d = pm.createData()
    pin.forwardKinematics(pm, d, q, v, a)
    pin.updateFramePlacements(pm, d)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    A, B = d.oMf[tip], d.oMf[pivot]
    gap = A.translation - B.translation
    dgap = (pin.getFrameVelocity(pm, d, tip, world).linear - pin.getFrameVelocity(pm, d, pivot, world).linear)
    ddgap = (pin.getFrameClassicalAcceleration(pm, d, tip, world).linear
             - pin.getFrameClassicalAcceleration(pm, d, pivot, world).linear)
    axes = [A.rotation[:, 0] @ B.rotation[:, 2], A.rotation[:, 1] @ B.rotation[:, 2]]
    return np.concatenate([gap, dgap, ddgap, axes])


def test_closed_loops_on_a_floating_base_close_in_the_floating_model():
    """A floating four-bar: the joints move as on a fixed base and the free-flyer freely; the
    closure, its velocity and its acceleration vanish in the floating model's own kinematics
    (pinocchio, world frame), so the rigid-motion argument of the sampler holds."""
    model = build_model(_floating_fourbar())
    S = draw_samples(model, 6, np.random.default_rng(3))
    assert S.projection.shape == (6, 9, 7)  # six base coordinates and the crank
    assert np.ptp(S.q[:, :3], axis=0).min() > 0.1 and np.abs(S.v[:, :6]).max() > 0.5
    for q, v, a in zip(S.q, S.v, S.a):
        np.testing.assert_allclose(_closure_residual(model, q, v, a), 0, atol=1e-9)
    W = observation_matrix(model, S)
    assert W.shape == (6 * 7, 40)



def test_a_floating_loop_does_not_see_gravity():
    """On a fixed base gravity decides the four-bar's count (8 vertical, 4 horizontal); on a
    floating one the free-flyer's acceleration, drawn in every direction, absorbs it (as
    for the free body above), so the count is the same without gravity."""
    with_g = _floating_fourbar()
    without_g = dataclasses.replace(with_g, gravity=(0.0, 0.0, 0.0))
    rank = numeric_stage(without_g)[0].rank
    result = dimsym.analyze(with_g)
    assert result.n_base == rank > numeric_stage(load(CASES / "fourbar.yaml"))[0].rank + 10
    assert result.status_counts()["numeric"] == 0


def test_couplings_on_a_floating_base_keep_the_six_base_rows():
    text = FLOATING_CHAIN + 'couplings: [{body: "2", master: "1", ratio: -1}]\n'
    model = build_model(_mech(text))
    S = random_samples(model, 3, np.random.default_rng(0))
    assert list(model.free_velocities) == [0, 1, 2, 3, 4, 5, 6]
    np.testing.assert_allclose(S.v[:, 7], -S.v[:, 6])
    assert observation_matrix(model, S).shape == (21, 30)
