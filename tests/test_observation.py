"""The model and the observation matrix: W phi equals pinocchio's RNEA torques, and the
contract's parameters sit in the body frames the rows define (hand derivations)."""
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dimsym
from dimsym.numeric.geometry import search_geometry
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import _joint_columns, draw_samples, observation_matrix, random_samples, sample_matrix

from robot_data import TALOS_REDUCED, robot_file

MIXED = """\
name: mixed tree (standard DH, prismatic, fixed, branch)
convention: dh
gravity: [0.3, -1.0, -9.81]
lengths: {L1: 0.5, L2: 0.3, D1: 0.2}
angles: {tilt: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute,  theta: q, d: D1, a: L1, alpha: tilt}
  - {name: "2", parent: "1",  joint: prismatic, theta: 0.3, d: q, a: 0.1, alpha: -pi/2}
  - {name: tool, parent: "2", joint: fixed, theta: 0.2, d: L2, a: 0, alpha: pi/3}
  - {name: "3", parent: "1",  joint: revolute,  theta: q + 0.1, d: 0, a: L2, alpha: pi/2}
options: {friction: [viscous, coulomb], armature: true}
"""


def rnea_torque(model, phi, q, v, a):
    """Pinocchio's RNEA with the inertias P phi, plus IA qdd + FV qd + FC sign(qd) + FO."""
    pm = model.pin_model.copy()
    n_inertial = model.parameter_map.shape[1]
    pin_phi = model.parameter_map @ phi[:n_inertial]
    for j in range(1, pm.njoints):  # a joint without bodies (a free-flyer alone) keeps zero inertia, not 0/0
        block = pin_phi[10 * (j - 1):10 * j]
        pm.inertias[j] = pin.Inertia.FromDynamicParameters(block) if block.any() else pin.Inertia.Zero()
    tau = pin.rnea(pm, pm.createData(), q, v, a).copy()
    extra = iter(phi[n_inertial:])
    for body in model.mechanism.joint_parameter_bodies:
        k = model.v_index(body)
        signal = {"IA": a[k], "FV": v[k], "FC": np.sign(v[k]), "FO": 1.0}
        tau[k] += sum(next(extra) * signal[kind] for kind in model.mechanism.joint_parameter_kinds)
    return tau


@pytest.mark.parametrize("text", [MIXED, MIXED.replace("convention: dh", "convention: mdh")])
def test_W_phi_equals_rnea_for_random_parameters(write_case, text):
    mech = dimsym.load(write_case(text))
    model = build_model(mech)
    rng = np.random.default_rng(3)
    samples = random_samples(model, 5, rng)
    W = observation_matrix(model, samples)
    phi = rng.standard_normal(len(mech.parameter_names))
    expected = np.concatenate([rnea_torque(model, phi, samples.q[k], samples.v[k], samples.a[k])
                               for k in range(len(samples))])
    assert W.shape == (5 * model.pin_model.nv, len(mech.parameter_names))
    np.testing.assert_allclose(W @ phi, expected, atol=1e-10)


def test_standard_dh_puts_the_body_frame_at_the_link_tip(write_case):
    """A point mass at the origin of DH frame 1 sits at the elbow, L1 from joint 1: its
    gravity torque is m g L1 cos q1 (hand derivation); in MDH it would sit on the axis."""
    path = write_case("""\
convention: dh
gravity: [0, -9.81, 0]
lengths: {L1: 0.5, L2: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute, theta: q, d: 0, a: L1, alpha: 0}
  - {name: "2", parent: "1",  joint: revolute, theta: q, d: 0, a: L2, alpha: 0}
""")
    mech = dimsym.load(path)
    model = build_model(mech)
    q1, q2 = 0.7, -0.4
    W = sample_matrix(model, np.array([q1, q2]), np.zeros(2), np.zeros(2))
    names = mech.parameter_names
    g = 9.81
    np.testing.assert_allclose(W[:, names.index("M1")], [g * 0.5 * math.cos(q1), 0.0], atol=1e-12)
    tip = [g * (0.5 * math.cos(q1) + 0.4 * math.cos(q1 + q2)), g * 0.4 * math.cos(q1 + q2)]
    np.testing.assert_allclose(W[:, names.index("M2")], tip, atol=1e-12)
    # first moment along x of frame 2 (the tip frame, x along the link): lever arm grows by MX2/M2
    np.testing.assert_allclose(W[:, names.index("MX2")], [g * math.cos(q1 + q2)] * 2, atol=1e-12)


def test_a_fixed_body_moves_with_its_parent(write_case):
    """A mass welded by a fixed joint at distance L2 along x of body 1 (MDH) acts like
    a point mass of body 1 at x = L2: col(M1) + L2 col(MX1) + L2^2 (col(YY1) + col(ZZ1))."""
    path = write_case("""\
convention: mdh
gravity: [0, -9.81, 0]
lengths: {L1: 0.5, L2: 0.3}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0}
  - {name: lump, parent: "1", joint: fixed, alpha: 0, a: L2, theta: 0, d: 0}
""")
    mech = dimsym.load(path)
    model = build_model(mech)
    rng = np.random.default_rng(0)
    W = observation_matrix(model, random_samples(model, 6, rng))
    n = mech.parameter_names
    np.testing.assert_allclose(W[:, n.index("Mlump")], W[:, n.index("M1")] + 0.3 * W[:, n.index("MX1")]
                               + 0.09 * (W[:, n.index("YY1")] + W[:, n.index("ZZ1")]), atol=1e-12)
    np.testing.assert_allclose(W[:, n.index("ZZlump")], W[:, n.index("ZZ1")], atol=1e-12)


@pytest.mark.parametrize("case", ["tree_origins.yaml", "fourbar.yaml", "delta.yaml", "talos_reduced"])
@pytest.mark.parametrize("observation", ["dynamic", "hg"])
def test_one_workspace_serves_the_models_of_every_geometry(case, observation):
    """W of a re-drawn geometry with pinocchio's workspace of the nominal model (as the symbolic
    stage computes it) is W with the geometry's own workspace, to the bit."""
    path = robot_file(TALOS_REDUCED) if case == "talos_reduced" else Path(__file__).parent.parent / "cases" / case
    mech = dimsym.load(path)
    data = build_model(mech).pin_model.createData()
    g = search_geometry(mech).redraw(np.random.default_rng(1), wide=not mech.closures)
    model = build_model(mech, g)
    samples = draw_samples(model, 4, np.random.default_rng(2))
    own = observation_matrix(model, samples, observation)
    assert np.array_equal(observation_matrix(model, samples, observation, data=data), own)


def test_w_of_many_samples_costs_little_more_memory_than_w(write_case):
    """A tree with a welded body (ten pinocchio rows per column) and joint parameters, many
    samples (as --samples may ask, up to a W of 2 GiB): W is pinocchio's regressor of each
    sample mapped to the contract's columns, and building it takes little more memory than W
    (mapped a block of samples at a time; mapped whole, the temporaries took 3.4x W)."""
    model = build_model(dimsym.load(write_case(MIXED)))
    samples = random_samples(model, 20000, np.random.default_rng(0))
    data = model.pin_model.createData()
    tracemalloc.start()
    try:
        W = observation_matrix(model, samples, data=data)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1.5 * W.nbytes
    nv = model.pin_model.nv
    for k in (0, 1, 9999, 19999):
        q, v, a = samples.q[k], samples.v[k], samples.a[k]
        Y = pin.computeJointTorqueRegressor(model.pin_model, data, q, v, a).reshape(nv, -1)
        np.testing.assert_allclose(W[k * nv:(k + 1) * nv], np.hstack([Y @ model.parameter_map,
                                                                      _joint_columns(model, v, a)]),
                                   rtol=1e-13, atol=1e-13 * np.abs(W).max())
