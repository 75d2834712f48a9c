"""The base regressor: W_b phi_b equals pinocchio's RNEA torques (projected with G^T for loops)
for random standard parameters phi, with phi_b from the result's symbolic expressions."""
from functools import cache

import numpy as np
import pytest
from test_observation import MIXED, rnea_torque

import dimsym
from dimsym.numeric.loops import closed_samples
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import random_samples
from dimsym.numeric.regressor import base_regressor, base_values, coefficient_matrix, minimum_norm_standard

from conftest import CASES


@cache
def analysed(name: str):
    return dimsym.analyze(CASES / name)


def open_chain_check(result, geometry=None, seed=0):
    """max |W_b(q, qd, qdd) phi_b - RNEA(phi)| over random states and random phi (G^T RNEA on
    a tree with couplings, G the constant coupling matrix)."""
    mech = result.mechanism
    model = build_model(mech, geometry)
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal(len(mech.parameter_names))
    phi_b = base_values(result, phi, geometry)
    Wb = base_regressor(result, geometry)
    rows = [model.q_index(b) for b in Wb.coordinates]
    s = random_samples(model, 6, rng)
    errors = []
    for k in range(len(s)):
        tau = rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])
        tau = tau[rows] if s.projection is None else s.projection[k].T @ tau
        got = Wb(s.q[k][rows], s.v[k][rows], s.a[k][rows]) @ phi_b
        errors.append(np.max(np.abs(got - tau)) / max(1.0, np.max(np.abs(tau))))
    return max(errors)


@pytest.mark.parametrize("case", ["planar3r.yaml", "puma560_friction.yaml", "rx90_generic.yaml",
                                  "scara_friction.yaml", "torso_two_arms.yaml"])
def test_base_regressor_reproduces_rnea_on_open_chains_and_trees(case):
    assert open_chain_check(analysed(case)) < 1e-9


def test_base_regressor_on_a_mixed_tree_with_prismatic_fixed_and_joint_parameters(write_case):
    result = dimsym.analyze(write_case(MIXED))
    assert open_chain_check(result, seed=4) < 1e-9


def test_the_weights_hold_at_a_redrawn_geometry():
    """phi_b from the expressions at another geometry, W_b at that geometry: still RNEA."""
    result = analysed("puma560.yaml")
    geometry = {k: v * 1.37 + 0.05 for k, v in result.mechanism.geometry.items()}
    assert open_chain_check(result, geometry, seed=2) < 1e-9


def test_a_vectorised_call_stacks_the_states():
    result = analysed("planar3r.yaml")
    Wb = base_regressor(result)
    rng = np.random.default_rng(1)
    q, qd, qdd = rng.standard_normal((3, 4, 3))
    stacked = Wb(q, qd, qdd)
    assert stacked.shape == (4, 3, result.n_base)
    np.testing.assert_allclose(stacked[2], Wb(q[2], qd[2], qdd[2]))


@pytest.mark.parametrize("case", ["fourbar.yaml", "parallelogram.yaml"])
def test_base_regressor_reproduces_projected_rnea_on_closed_loops(case):
    """tau_a = G^T RNEA(q, qd, qdd) on closed states, from the actuated coordinates (the
    regressor closes the loop) and from the full tree states."""
    result = analysed(case)
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(5)
    phi = rng.standard_normal(len(mech.parameter_names))
    phi_b = base_values(result, phi)
    Wb = base_regressor(result)
    act = [model.q_index(b) for b in mech.actuated]
    s = closed_samples(model, 5, rng)
    for k in range(len(s)):
        tau = s.projection[k].T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])
        scale = max(1.0, np.max(np.abs(tau)))
        np.testing.assert_allclose(Wb(s.q[k][act], s.v[k][act], s.a[k][act]) @ phi_b / scale, tau / scale,
                                   atol=1e-8)
        np.testing.assert_allclose(s.projection[k].T @ Wb.tree(s.q[k], s.v[k], s.a[k]) @ phi_b / scale,
                                   tau / scale, atol=1e-9)


def test_minimum_norm_standard_realises_the_base_values():
    result = analysed("puma560.yaml")
    K = coefficient_matrix(result)
    phi_b = np.random.default_rng(0).standard_normal(result.n_base)
    phi = minimum_norm_standard(result, phi_b)
    np.testing.assert_allclose(K @ phi, phi_b, atol=1e-10)
    # least norm: no component in the null space of K
    null = np.linalg.svd(K)[2][result.n_base:]
    assert np.max(np.abs(null @ phi)) < 1e-10


def test_base_regressor_reproduces_projected_rnea_on_a_coupled_tree(write_case):
    """The miniature Talos gripper (mimic couplings, ratios 1 and -1, an offset added here):
    W_b(q, qd, qdd) phi_b == G^T RNEA(q_tree, G qd, G qdd), with q_tree from the couplings."""
    from test_coupled_trees import GRIPPER
    result = dimsym.analyze(write_case(GRIPPER.replace("ratio: -1}", "ratio: -1, offset: 0.2}")))
    assert base_regressor(result).coordinates == ("wrist1", "wrist2", "motor")
    assert open_chain_check(result, seed=7) < 1e-9


@pytest.mark.parametrize("gravity", ["[0, 0, -9.81]", "[0.3, -1.2, -9.5]"])
def test_base_regressor_of_a_floating_base_reproduces_rnea_with_its_base_wrench(write_case, gravity):
    """A floating chain (and the two-armed torso, set floating): W_b(q, qd, qdd) phi_b is
    pinocchio's RNEA with a free-flyer, the base wrench (6 rows) and the joint torques, for
    random standard parameters and random states."""
    from test_floating import FLOATING_CHAIN

    from dimsym.io.mechanism import floating
    for result in (dimsym.analyze(write_case(FLOATING_CHAIN.replace("GRAVITY", gravity))),
                   dimsym.analyze(floating(dimsym.load(CASES / "torso_two_arms.yaml")))):
        mech = result.mechanism
        model = build_model(mech)
        rng = np.random.default_rng(5)
        phi = rng.standard_normal(len(mech.parameter_names))
        Wb = base_regressor(result)
        q_rows = [model.q_index(b) for b in Wb.coordinates]
        v_rows = list(range(6)) + [model.v_index(b) for b in Wb.coordinates]
        s = random_samples(model, 5, rng)
        for k in range(len(s)):
            tau = rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])[v_rows]
            q = np.concatenate([s.q[k][:7], s.q[k][q_rows]])
            got = Wb(q, s.v[k][v_rows], s.a[k][v_rows]) @ base_values(result, phi)
            assert np.max(np.abs(got - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))
        with pytest.raises(ValueError, match="floating base takes q of"):
            Wb(s.q[0][q_rows], s.v[0][v_rows], s.a[0][v_rows])


def test_base_regressor_of_a_floating_tree_with_couplings_reproduces_projected_rnea(write_case):
    """The miniature Talos gripper (mimic couplings, an offset) on a floating base:
    W_b(q, qd, qdd) phi_b == G^T RNEA(q_tree, G qd, G qdd), the free-flyer's six first."""
    from test_coupled_trees import GRIPPER

    from dimsym.io.mechanism import floating
    result = dimsym.analyze(floating(dimsym.load(write_case(GRIPPER.replace("ratio: -1}",
                                                                            "ratio: -1, offset: 0.2}")))))
    model = build_model(result.mechanism)
    Wb = base_regressor(result)
    rng = np.random.default_rng(6)
    phi = rng.standard_normal(result.n_standard)
    free = list(model.free_velocities)
    G = model.coupling_matrix()[:, list(range(6)) + [free.index(model.v_index(b)) for b in Wb.coordinates]]
    s = random_samples(model, 5, rng)  # coupled already: q_B = k q_A + c, v = G v_free
    q_rows = list(range(7)) + [model.q_index(b) for b in Wb.coordinates]
    v_rows = list(range(6)) + [model.v_index(b) for b in Wb.coordinates]
    for k in range(len(s)):
        tau = G.T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])
        got = Wb(s.q[k][q_rows], s.v[k][v_rows], s.a[k][v_rows]) @ base_values(result, phi)
        assert np.max(np.abs(got - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))


def test_a_floating_base_with_loops_is_refused_plainly():
    from test_floating import _floating_fourbar

    from dimsym.errors import MechanismError
    result = dimsym.analyze(_floating_fourbar())
    with pytest.raises(MechanismError, match="floating base with closed loops"):
        base_regressor(result)
