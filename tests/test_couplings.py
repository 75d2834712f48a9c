"""Couplings `q_B = k q_A + c` (URDF mimic joints, MJCF joint equalities): validated by the
loader, projected with a constant G (W = G^T W_tree), checked against a hand derivation
of the reduced system and against the energy balance computed by pinocchio."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
import yaml
from test_loops import _physical_parameters

import dimsym
from dimsym.errors import InputError
from dimsym.io.parse import parse_mechanism
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import observation_matrix, random_samples

COUPLED_2R = """\
name: planar 2R, joint 2 geared to joint 1, vertical plane
gravity: [0, -9.81, 0]
lengths: {L1: 0.5}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0}
couplings: [{body: "2", master: "1", ratio: RATIO, offset: OFFSET}]
"""


def _coupled(ratio, offset):
    return parse_mechanism(yaml.safe_load(COUPLED_2R.replace("RATIO", str(ratio)).replace("OFFSET", str(offset))))


@pytest.mark.parametrize("ratio, offset", [(1, 0), (2, 0.3), (-0.5, 0)])
def test_coupled_2r_has_the_hand_derived_base_set(ratio, offset):
    """With q1 = t, q2 = k t + c the arm has one coordinate t; link 2 turns at (1 + k) t'.
    T = 1/2 t'^2 [ZZ1 + L1^2 M2 + (1 + k)^2 ZZ2 + 2 (1 + k) L1 (MX2 cos q2 - MY2 sin q2)]
    V = g [MX1 sin t + MY1 cos t + L1 M2 sin t + MX2 sin(t + q2) + MY2 cos(t + q2)].
    tau = d/dt dL/dt' - dL/dt is a combination of five independent functions of (t, t', t''),
    with coefficients ZZ1 + (1 + k)^2 ZZ2 + L1^2 M2, MX1 + L1 M2, MY1, MX2, MY2: these are
    the base parameters (every other parameter has no effect)."""
    result = dimsym.analyze(_coupled(ratio, offset))
    L1, k = sp.Symbol("L1"), sp.nsimplify(ratio)
    P = {n: sp.Symbol(n) for n in result.mechanism.parameter_names}
    expected = {"ZZR1": P["ZZ1"] + (1 + k) ** 2 * P["ZZ2"] + L1 ** 2 * P["M2"], "MXR1": P["MX1"] + L1 * P["M2"],
                "MY1": P["MY1"], "MX2": P["MX2"], "MY2": P["MY2"]}
    assert result.n_base == 5
    assert {n: sp.expand(e - expected[n]) for n, e in result.expressions.items()} == dict.fromkeys(expected, 0)
    assert result.status_counts()["numeric"] == 0


def test_the_projection_is_constant_and_the_samples_follow_the_master():
    model = build_model(_coupled(2, 0.3))
    S = random_samples(model, 8, np.random.default_rng(0))
    np.testing.assert_allclose(S.q[:, 1], 2 * S.q[:, 0] + 0.3, atol=1e-15)
    np.testing.assert_allclose(S.v[:, 1], 2 * S.v[:, 0], atol=1e-15)
    np.testing.assert_allclose(S.a[:, 1], 2 * S.a[:, 0], atol=1e-15)
    assert S.projection.shape == (8, 2, 1)
    np.testing.assert_array_equal(S.projection, np.tile([[1.0], [2.0]], (8, 1, 1)))
    assert observation_matrix(model, S).shape == (8, 20)


CHAIN = """\
name: spatial chain, a chain of couplings (5 follows 4 follows 2), a prismatic follower
gravity: [0.2, -1.0, -9.81]
lengths: {L1: 0.4, L2: 0.3, D: 0.1}
angles: {tilt: 0.3}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: D}
  - {name: "2", parent: "1", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: 0}
  - {name: "3", parent: "2", joint: prismatic, alpha: pi/2, a: L1, theta: 0.2, d: q}
  - {name: "4", parent: "3", joint: revolute, alpha: tilt, a: L2, theta: q, d: 0}
  - {name: "5", parent: "4", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: D}
couplings:
  - {body: "4", master: "2", ratio: -1.5, offset: 0.1}
  - {body: "5", master: "4", ratio: L1/L2}
  - {body: "3", master: "1", ratio: 0.05, offset: D}
"""


def _derivative(f, h: float):
    """Sixth-order central first derivative at 0."""
    return (f(3 * h) - 9 * f(2 * h) + 45 * f(h) - 45 * f(-h) + 9 * f(-2 * h) - f(-3 * h)) / (60 * h)


@pytest.mark.parametrize("text", [CHAIN, COUPLED_2R.replace("RATIO", "2").replace("OFFSET", "0.3")])
def test_free_torques_balance_the_energy(text):
    """tau_free . qd_free = d(T + V)/dt along q_free(t) = q + t v + t^2/2 a, the tree following
    the couplings, T and V from pinocchio with random physical parameters: checks G and W."""
    mech = parse_mechanism(yaml.safe_load(text))
    model = build_model(mech)
    rng = np.random.default_rng(4)
    phi = _physical_parameters(model, rng)
    pm = pin.Model(model.pin_model)
    inertial = model.parameter_map @ phi
    for j in range(1, pm.njoints):
        pm.inertias[j] = pin.Inertia.FromDynamicParameters(inertial[10 * (j - 1):10 * j])
    data = pm.createData()
    S = random_samples(model, 1, rng)
    G, free = model.coupling_matrix(), model.free_velocities
    q, vf, af = S.q[0], S.v[0][free], S.a[0][free]
    power = (observation_matrix(model, S) @ phi) @ vf

    def energy(t):
        qt = q.copy()
        qt[free] = q[free] + t * vf + 0.5 * t * t * af  # a fixed-base tree: q and v share indices
        qt = model.couple(qt)
        return pin.computeKineticEnergy(pm, data, qt, G @ (vf + t * af)) + pin.computePotentialEnergy(pm, data, qt)

    dE = _derivative(energy, 1e-3)
    assert abs(power - dE) < 1e-7 * max(1.0, abs(power))
    assert abs(power) > 1e-2


def test_a_chain_of_couplings_composes_the_ratios():
    model = build_model(parse_mechanism(yaml.safe_load(CHAIN)))
    G = model.coupling_matrix()
    assert list(model.free_velocities) == [0, 1]
    np.testing.assert_allclose(G, [[1, 0], [0, 1], [0.05, 0], [0, -1.5], [0, -1.5 * 0.4 / 0.3]])
    q = model.couple(np.array([0.2, 0.4, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(q, [0.2, 0.4, 0.05 * 0.2 + 0.1, -1.5 * 0.4 + 0.1, (-1.5 * 0.4 + 0.1) * 0.4 / 0.3])


@pytest.mark.parametrize("couplings, actuated, key, words", [
    ([{"body": "3", "master": "1"}], None, "couplings[0].body", "not a body with a moving joint"),
    ([{"body": "2", "master": "2"}], None, "couplings[0].master", "cannot follow itself"),
    ([{"body": "2", "master": "1"}, {"body": "2", "master": "1"}], None, "couplings[1].body", "coupled twice"),
    ([{"body": "2", "master": "1"}, {"body": "1", "master": "2"}], None, "couplings[0]", "cycle"),
    ([{"body": "2", "master": "1", "ratio": 0}], None, "couplings[0].ratio", "fixed joint"),
    ([{"body": "2", "master": "1", "ratio": "k"}], None, "couplings[0].ratio", "unknown name"),
    ([{"body": "2", "master": "1", "gain": 2}], None, "couplings[0].gain", "unknown key"),
    ([{"body": "2", "master": "1"}], ["1", "2"], "actuated[1]", "cannot be actuated"),
    ({"body": "2"}, None, "couplings", "expected a list"),
])
def test_bad_couplings_are_refused(write_case, couplings, actuated, key, words):
    data = yaml.safe_load(COUPLED_2R.replace("RATIO", "1").replace("OFFSET", "0"))
    data["bodies"].append({"name": "3", "parent": "2", "joint": "fixed", "alpha": 0, "a": 0, "theta": 0, "d": 0})
    data["couplings"] = couplings
    if actuated:
        data["actuated"] = actuated
    path = write_case(yaml.safe_dump(data))
    with pytest.raises(InputError) as info:
        dimsym.load(path)
    assert key in str(info.value) and words in str(info.value)


def test_a_coupled_joint_takes_no_q0(write_case):
    data = yaml.safe_load(COUPLED_2R.replace("RATIO", "1").replace("OFFSET", "0"))
    data["bodies"][1]["q0"] = 0.2
    with pytest.raises(InputError, match=r"bodies\[1\]\.q0.*give q0 to the master"):
        dimsym.load(write_case(yaml.safe_dump(data)))
