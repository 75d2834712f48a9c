"""Closed loops: closure, projection G, gamma, and tau_a against the energy balance."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from dimsym import load
from dimsym.errors import MechanismError
from dimsym.io.mechanism import INERTIAL, with_q0
from dimsym.io.parse import parse_mechanism
from dimsym.numeric.base import numeric_rank
from dimsym.numeric.loops import (
    FREED_CONDITIONING,
    LoopConstraints,
    _conditioned_start,
    closed_samples,
    freed_nominal,
    nominal_configuration,
)
from dimsym.numeric.model import Model, build_model
from dimsym.numeric.observation import observation_matrix

CASES = Path(__file__).resolve().parents[1] / "cases"
FOURBAR = CASES / "fourbar.yaml"

# ---------------------------------------------------------------- test mechanisms, one per closure kind
SLIDER_CRANK = """
name: slider-crank (prismatic closure), vertical plane
gravity: [0, -9.81, 0]
lengths: {L1: 0.2, L2: 0.5, H: 0.05}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0, q0: 1.0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0, q0: -1.24}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: L2, theta: q, d: 0, q0: 0.24}
closures:  # the block 3 keeps the base orientation and slides on the line y = H
  - joint: prismatic
    a: {body: "3", rpy: [0, pi/2, 0]}
    b: {body: base, xyz: [0, H, 0], rpy: [0, pi/2, 0]}
actuated: ["1"]
"""

WELD_FOURBAR = """
name: four-bar whose rocker is cut in two and welded, vertical plane
gravity: [0, -9.81, 0]
lengths: {L0: 0.6, L1: 0.2, L2: 0.5, L3: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0, q0: 1.570796}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0, q0: -1.208082}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: L2, theta: q, d: 0, q0: -1.595799}
  - {name: "4", parent: base, joint: revolute, alpha: 0, a: L0, theta: q, d: 0, q0: -1.233}
closures:
  - joint: weld
    a: {body: "3", xyz: [L3, 0, 0]}
    b: {body: "4"}
actuated: ["1"]
"""

# Spatial RSUR: crank 1, spherical (s1, s2 massless) to the coupler 2, universal to the
# rocker 3 (axis along x0). The rocker pivot and the coupler's cross axis were computed
# from the tree at the q0 below, so the loop closes there (to the rounding of 1e-6).
RSUR = """
name: spatial RSUR (universal closure)
gravity: [0, 0, -9.81]
lengths: {Lc: 0.15, L2: 0.6, L3: 0.35}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0, q0: 0.3}
  - {name: s1, parent: "1", joint: revolute, alpha: 0, a: Lc, theta: q, d: 0, massless: true, q0: 0.4}
  - {name: s2, parent: s1, joint: revolute, alpha: -pi/2, a: 0, theta: q + pi/2, d: 0, massless: true, q0: -0.3}
  - {name: "2", parent: s2, joint: revolute, alpha: pi/2, a: 0, theta: q, d: 0, q0: 0.5}
  - {name: "3", parent: base, joint: revolute, origin: {xyz: [0.077002, 0.139107, -0.235337], rpy: [0, pi/2, 0]}, q0: 0.7}
closures:
  - joint: universal
    a: {body: "2", xyz: [L2, 0, 0], rpy: [-0.829003, -0.048655, 0]}
    b: {body: "3", xyz: [L3, 0, 0]}
actuated: ["1"]
"""


# The four-bar with a fourth body geared to the crank (a coupling inside a closed loop):
# still one degree of freedom, the coupling row joins the closure rows.
GEARED_FOURBAR = FOURBAR.read_text().replace("closures:", """\
  - {name: "4", parent: base, joint: revolute, alpha: 0, a: L1, theta: q, d: 0}
couplings: [{body: "4", master: "1", ratio: -1.5, offset: 0.2}]
closures:""")


def _random_spatial(kind: str, seed: int):
    """A random spatial loop with one degree of freedom: two branches from the base (MDH
    rows with random alpha, a, d, one prismatic joint), joined by a `kind` closure whose
    frames are put where the tree places them at q0, so the loop closes there exactly."""
    rng = np.random.default_rng(seed)
    n = {"spherical": 3, "universal": 4, "revolute": 5, "prismatic": 5, "weld": 6}[kind] + 1
    k = n // 2
    rows = []
    for i in range(n):
        prismatic = i == n - 1
        rows.append({"name": f"b{i}", "parent": "base" if i in (0, k) else f"b{i - 1}",
                     "joint": "prismatic" if prismatic else "revolute",
                     "alpha": float(rng.uniform(-1.5, 1.5)), "a": float(rng.uniform(0.1, 0.4)),
                     "theta": float(rng.uniform(-1, 1)) if prismatic else "q",
                     "d": "q" if prismatic else float(rng.uniform(-0.2, 0.2)),
                     "q0": float(rng.uniform(0.2, 0.4) if prismatic else rng.uniform(-1.5, 1.5))})
    data = {"name": f"random spatial loop, {kind} closure", "gravity": [0, 0, -9.81], "bodies": rows}
    tree = build_model(parse_mechanism(data))
    d = tree.pin_model.createData()
    pin.forwardKinematics(tree.pin_model, d, tree.configuration())
    pin.updateFramePlacements(tree.pin_model, d)
    oA, oB = (d.oMf[tree.pin_model.getFrameId(f"b{j}")] for j in (k - 1, n - 1))
    local_a = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), rng.uniform(-0.1, 0.1, 3))
    relative = {"spherical": pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), np.zeros(3)),
                "revolute": pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.7), np.zeros(3)),
                "universal": pin.SE3(pin.rpy.rpyToMatrix(np.pi / 2, 0, 0.4), np.zeros(3)),
                "prismatic": pin.SE3(np.eye(3), np.array([0, 0, 0.15])),
                "weld": pin.SE3.Identity()}[kind]
    local_b = oB.inverse() * oA * local_a * relative

    def frame(body, M):
        return {"body": body, "xyz": M.translation.tolist(), "rpy": pin.rpy.matrixToRpy(M.rotation).tolist()}

    data["closures"] = [{"joint": kind, "a": frame(f"b{k - 1}", local_a), "b": frame(f"b{n - 1}", local_b)}]
    data["actuated"] = ["b0"]
    return parse_mechanism(data)


def _parse(text: str, **changes):
    data = yaml.safe_load(text)
    data.update(changes)
    return parse_mechanism(data)


def _model(source):
    if isinstance(source, tuple):
        return build_model(_random_spatial(*source))
    return build_model(load(source) if isinstance(source, Path) else _parse(source))


KINDS = {
    "revolute": FOURBAR,
    "revolute-and-coupling": GEARED_FOURBAR,
    "prismatic": SLIDER_CRANK,
    "weld": WELD_FOURBAR,
    "universal": RSUR,
    "spherical": CASES / "rps3.yaml",
    **{f"spatial-{kind}": (kind, 1) for kind in ("spherical", "universal", "revolute", "prismatic", "weld")},
}


@pytest.fixture(scope="module", params=sorted(KINDS))
def loop_case(request):
    model = _model(KINDS[request.param])
    loops = LoopConstraints(model)
    samples = closed_samples(model, 6, np.random.default_rng(7))
    return model, loops, samples


# ---------------------------------------------------------------- helpers
def _closed_path(loops: LoopConstraints, q: np.ndarray, va: np.ndarray, aa: np.ndarray, ts) -> list[np.ndarray]:
    """q(t) on the manifold with q_a(t) = q_a + t va + t^2/2 aa, by small continuation steps."""
    out = []
    for t in ts:
        qt, n = q.copy(), 20
        for k in range(1, n + 1):
            s = t * k / n
            target = q[loops.actuated] + s * va + 0.5 * s * s * aa
            qt = qt + loops.projection(qt) @ (target - qt[loops.actuated])
            qt, res, _ = loops.correct(qt, iterations=20)
            assert res < 1e-12
        out.append(qt)
    return out


def _physical_parameters(model, rng) -> np.ndarray:
    """Contract parameters of random physically consistent bodies (about each body frame)."""
    mech = model.mechanism
    phi = []
    for b in mech.bodies:
        if b.massless:
            continue
        m, c = rng.uniform(0.5, 2.0), rng.uniform(-0.2, 0.2, 3)
        A = rng.standard_normal((3, 3)) * 0.1
        J = A @ A.T + 0.01 * np.eye(3) + m * (c @ c * np.eye(3) - np.outer(c, c))
        values = {"XX": J[0, 0], "XY": J[0, 1], "XZ": J[0, 2], "YY": J[1, 1], "YZ": J[1, 2], "ZZ": J[2, 2],
                  "MX": m * c[0], "MY": m * c[1], "MZ": m * c[2], "M": m}
        phi += [values[k] for k in INERTIAL]
    return np.array(phi + [0.0] * (len(mech.parameter_names) - len(phi)))


def _energy_model(model, phi) -> pin.Model:
    pm = pin.Model(model.pin_model)
    inertial = model.parameter_map @ phi[:model.parameter_map.shape[1]]
    for j in range(1, pm.njoints):
        block = inertial[10 * (j - 1):10 * j]
        pm.inertias[j] = pin.Inertia.FromDynamicParameters(block) if block[0] > 0 else pin.Inertia.Zero()
    return pm


def _derivative(f, h: float):
    """Sixth-order central first derivative at 0."""
    return (f(3 * h) - 9 * f(2 * h) + 45 * f(h) - 45 * f(-h) + 9 * f(-2 * h) - f(-3 * h)) / (60 * h)


# ---------------------------------------------------------------- the sampled states
def test_samples_close_and_project(loop_case):
    model, loops, S = loop_case
    assert S.q.shape == (6, model.pin_model.nq) and S.projection.shape == (6, model.pin_model.nv, len(loops.actuated))
    for q, v, a, G in zip(S.q, S.v, S.a, S.projection):
        r, J, bias = loops.evaluate(q, v)
        assert np.linalg.norm(r) < 1e-10
        np.testing.assert_array_equal(G[loops.actuated], np.eye(len(loops.actuated)))
        assert np.abs(J @ G).max() < 1e-10
        assert np.abs(J @ v).max() < 1e-10
        assert np.abs(J @ a + bias).max() < 1e-9  # J qdd + J'qd = 0


def test_samples_move_every_passive_joint(loop_case):
    """Samples are spread out, not the nominal configuration repeated."""
    _, loops, S = loop_case
    assert np.all(np.ptp(S.q[:, loops.actuated], axis=0) > 1e-3)
    assert np.all(np.ptp(S.q[:, loops.passive], axis=0) > 1e-6)


def test_bias_is_the_derivative_of_the_jacobian(loop_case):
    """J'qd from pinocchio's accelerations against d/dh J(q + h qd) qd."""
    _, loops, S = loop_case
    q, v = S.q[0], S.v[0]
    _, _, bias = loops.evaluate(q, v)
    numeric = _derivative(lambda h: loops.evaluate(q + h * v)[1] @ v, 1e-4)
    np.testing.assert_allclose(bias, numeric, atol=1e-7 * max(1.0, np.abs(bias).max()))


def test_acceleration_matches_the_manifold(loop_case):
    """qdd = G qdd_a + gamma against a finite difference of the closed path q(t)."""
    _, loops, S = loop_case
    rng = np.random.default_rng(3)
    q = S.q[1]
    va, aa = rng.standard_normal(len(loops.actuated)), rng.standard_normal(len(loops.actuated))
    G = loops.projection(q)
    v = G @ va
    a = G @ aa + loops.gamma(q, v)
    h = 2.5e-4
    qm2, qm1, qp1, qp2 = _closed_path(loops, q, va, aa, [-2 * h, -h, h, 2 * h])
    numeric_v = (qm2 - 8 * qm1 + 8 * qp1 - qp2) / (12 * h)
    numeric_a = (-qm2 + 16 * qm1 - 30 * q + 16 * qp1 - qp2) / (12 * h * h)
    np.testing.assert_allclose(v, numeric_v, atol=1e-7 * max(1.0, np.abs(v).max()))
    np.testing.assert_allclose(a, numeric_a, atol=1e-5 * max(1.0, np.abs(a).max()))
    assert np.abs(a - G @ aa).max() > 1e-3  # gamma is not negligible here, so the check bites


def test_actuated_torques_balance_the_energy(loop_case):
    """tau_a . qd_a = d(T + V)/dt along a trajectory of the closed mechanism, with random
    physical inertial parameters: checks G, gamma and the projected W together."""
    model, loops, S = loop_case
    rng = np.random.default_rng(11)
    phi = _physical_parameters(model, rng)
    pm = _energy_model(model, phi)
    data = pm.createData()
    q = S.q[2]
    va, aa = rng.standard_normal(len(loops.actuated)), rng.standard_normal(len(loops.actuated))
    G = loops.projection(q)
    v = G @ va
    a = G @ aa + loops.gamma(q, v)
    from dimsym.numeric.model import Samples
    W = observation_matrix(model, Samples(q[None], v[None], a[None], G[None]))
    power = (W @ phi) @ va
    h = 5e-4
    ts = [k * h for k in (-3, -2, -1, 1, 2, 3)]
    path = dict(zip(ts, _closed_path(loops, q, va, aa, ts)))
    path[0.0] = q

    def energy(t):
        qt = path[t]
        vt = loops.projection(qt) @ (va + t * aa)
        return pin.computeKineticEnergy(pm, data, qt, vt) + pin.computePotentialEnergy(pm, data, qt)

    dE = _derivative(energy, h)
    assert abs(power - dE) < 1e-6 * max(1.0, abs(power))
    assert abs(power) > 1e-2


def test_a_coupling_inside_a_loop_holds_on_every_sample():
    model = _model(GEARED_FOURBAR)
    S = closed_samples(model, 10, np.random.default_rng(1))
    i1, i4 = model.q_index("1"), model.q_index("4")
    np.testing.assert_allclose(S.q[:, i4], -1.5 * S.q[:, i1] + 0.2, atol=1e-12)
    np.testing.assert_allclose(S.projection[:, i4], -1.5 * S.projection[:, i1], atol=1e-12)
    np.testing.assert_allclose(S.a[:, i4], -1.5 * S.a[:, i1], atol=1e-12)
    assert observation_matrix(model, S).shape == (10, 40)


# ---------------------------------------------------------------- four-bar counts and branches
def _rank(model, n=40, seed=0) -> int:
    return numeric_rank(observation_matrix(model, closed_samples(model, n, np.random.default_rng(seed))))[0]


def test_fourbar_base_counts():
    assert _rank(_model(FOURBAR)) == 8
    assert _rank(_model(CASES / "fourbar_horizontal.yaml")) == 4


PARALLELOGRAM_FOURBAR = """
name: four-bar with parallelogram proportions (L0 = L2, L1 = L3), vertical plane
gravity: [0, -9.81, 0]
lengths: {L0: 0.5, L1: 0.2, L2: 0.5, L3: 0.2}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0, q0: 1.2}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0, q0: -1.1}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0, a: L2, theta: q, d: 0, q0: 1.1}
closures:
  - joint: revolute
    a: {body: "3", xyz: [L3, 0, 0]}
    b: {body: base, xyz: [L0, 0, 0]}
actuated: ["1"]
"""


def _with_q0(text: str, q2: float, q3: float):
    data = yaml.safe_load(text)
    data["bodies"][1]["q0"], data["bodies"][2]["q0"] = q2, q3
    return build_model(parse_mechanism(data))


def test_parallelogram_and_crossed_modes_differ():
    """The nominal configuration picks the assembly mode and every sample stays on it."""
    parallel = _with_q0(PARALLELOGRAM_FOURBAR, -1.1, 1.1)  # coupler near horizontal: parallelogram
    crossed = _with_q0(PARALLELOGRAM_FOURBAR, -2.0223, 1.9416)  # coupler crossing the ground link
    Sp = closed_samples(parallel, 40, np.random.default_rng(0))
    Sc = closed_samples(crossed, 40, np.random.default_rng(0))
    coupler_p = Sp.q[:, 0] + Sp.q[:, 1]  # absolute coupler angle: constant 0 on the parallelogram branch
    coupler_c = Sc.q[:, 0] + Sc.q[:, 1]
    assert np.abs(np.angle(np.exp(1j * coupler_p))).max() < 1e-9
    assert np.abs(np.angle(np.exp(1j * coupler_c))).min() > 1e-2
    rank_p = numeric_rank(observation_matrix(parallel, Sp))[0]
    rank_c = numeric_rank(observation_matrix(crossed, Sc))[0]
    assert rank_p != rank_c
    assert rank_c == 8  # the crossed mode is a generic four-bar


# ---------------------------------------------------------------- mechanisms that cannot be analysed
def test_links_that_cannot_close():
    text = FOURBAR.read_text().replace("L0: 0.6", "L0: 1.5")  # L0 > L1 + L2 + L3
    model = build_model(_parse(text))
    with pytest.raises(MechanismError, match="cannot be closed at the nominal geometry"):
        closed_samples(model, 5, np.random.default_rng(0))


def test_under_actuated():
    text = (CASES / "fivebar.yaml").read_text()
    model = build_model(_parse(text, actuated=["1"]))
    with pytest.raises(MechanismError, match=r"do not determine the motion.*fix only 2 of the 3"):
        closed_samples(model, 5, np.random.default_rng(0))


def test_over_actuated():
    model = build_model(_parse(FOURBAR.read_text(), actuated=["1", "2"]))
    with pytest.raises(MechanismError, match="over-determines"):
        closed_samples(model, 5, np.random.default_rng(0))


def test_nominal_configuration_keeps_the_file_q0():
    """Closing from q0 moves only the passive joints."""
    model = _model(FOURBAR)
    loops = LoopConstraints(model)
    q = nominal_configuration(loops)
    np.testing.assert_array_equal(q[loops.actuated], model.configuration()[loops.actuated])
    np.testing.assert_allclose(q, model.configuration(), atol=1e-5)  # the file gives closed q0


# ---------------------------------------------------------------- the closed-loop cases
CLOSED_CASES = sorted(p.name for p in CASES.glob("*.yaml") if load(p).closures)


def test_the_closed_cases_are_there():
    assert {"fourbar.yaml", "fourbar_horizontal.yaml", "parallelogram.yaml", "fivebar.yaml", "rrr3.yaml", "rps3.yaml",
            "prs3.yaml", "delta.yaml", "gough_stewart.yaml"} <= set(CLOSED_CASES)


@pytest.mark.parametrize("name", CLOSED_CASES)
def test_case_closes_and_gives_a_consistent_rank(name):
    """Each case closes at its nominal q0 (the file's passive q0 are already closed values,
    far from singular) and two independent sample sets span the same row space of W."""
    model = _model(CASES / name)
    loops = LoopConstraints(model)
    q = nominal_configuration(loops)
    assert np.linalg.norm(loops.residual(q)) < 1e-10
    assert np.abs(q - model.configuration()).max() < 1e-5
    assert loops.passive_conditioning(loops.evaluate(q)[1])[1] > 1e-2
    n = max(30, 4 * len(model.mechanism.parameter_names) // len(loops.actuated))
    W0, W1 = (observation_matrix(model, closed_samples(model, n, np.random.default_rng(s))) for s in (0, 1))
    r0, r1, r01 = numeric_rank(W0)[0], numeric_rank(W1)[0], numeric_rank(np.vstack([W0, W1]))[0]
    assert r0 == r1 == r01 > 0


@pytest.mark.parametrize("name, n_base", [("prs3.yaml", 19), ("fivebar.yaml", 11), ("rrr3.yaml", 19)])
def test_case_counts(name, n_base):
    """Counts known independently: 19 for the 3-PRS (Iriarte et al. 2009, Eq. 17); for
    planar linkages in a vertical plane, 4 parameters a link less one a revolute joint
    (Chen et al., Prop. 1 of paper 002): five-bar 16 - 5, 3-RRR 28 - 9."""
    assert _rank(_model(CASES / name), n=100) == n_base


def _assembly_side(model: Model, q: np.ndarray) -> float:
    """Which of the two four-bar assemblies: the side of the coupler relative to the line
    from the crank tip to the ground pivot (sign of a cross product)."""
    g = model.geometry
    a = g["L1"] * np.array([np.cos(q[0]), np.sin(q[0])])
    b = a + g["L2"] * np.array([np.cos(q[0] + q[1]), np.sin(q[0] + q[1])])
    d = np.array([g["L0"], 0.0])
    u, w = d - a, b - a
    return np.sign(u[0] * w[1] - u[1] * w[0])


@pytest.mark.parametrize("q2, q3", [(-1.1, 1.1), (-2.0223, 1.9416)])
def test_a_redrawn_geometry_keeps_the_assembly_mode(q2, q3):
    """A re-drawn geometry is reached from the file's by closing in small steps, so the
    nominal configuration there is on the same assembly mode as the file's."""
    nominal = _with_q0(PARALLELOGRAM_FOURBAR, q2, q3)
    side = _assembly_side(nominal, nominal_configuration(LoopConstraints(nominal)))
    rng = np.random.default_rng(5)
    for _ in range(4):
        g = {k: v * rng.uniform(0.85, 1.15) for k, v in nominal.geometry.items()}
        redrawn = build_model(nominal.mechanism, g)
        q = nominal_configuration(LoopConstraints(redrawn))
        assert _assembly_side(redrawn, q) == side


# ---------------------------------------------------------------- a nominal configuration dimsym chooses
def _without_q0(name: str, keep: tuple[str, ...] = ()) -> dict:
    data = yaml.safe_load((CASES / name).read_text())
    for row in data["bodies"]:
        if row["name"] not in keep:
            row.pop("q0", None)
    return data


@pytest.mark.parametrize("name", ["rrr3.yaml", "gough_stewart.yaml"])
def test_loops_without_q0_close_at_a_chosen_configuration(name):
    """Every q0 removed: the rows' values (all 0) do not close, so the actuated joints are
    freed; the configuration taken closes when written back as q0 (without any closing), it
    is no farther from the rows' values than the closed one dimsym started its walk from,
    and the rank of W is the file's."""
    mech = parse_mechanism(_without_q0(name))
    with pytest.raises(MechanismError):  # as before, with the actuated joints held at 0
        nominal_configuration(LoopConstraints(build_model(dataclasses.replace(
            mech, bodies=tuple(dataclasses.replace(b, pinned=True) for b in mech.bodies)))))
    values = freed_nominal(mech)
    assert set(values) == set(mech.moving_joints)
    pinned = build_model(with_q0(mech, values))
    loops = LoopConstraints(pinned)
    assert np.linalg.norm(loops.residual(pinned.configuration())) < 1e-10
    assert loops.passive_conditioning(loops.evaluate(pinned.configuration())[1])[1] >= FREED_CONDITIONING
    assert freed_nominal(mech) == values  # deterministic: re-drawn geometries start from the same one
    n = max(30, 4 * len(mech.parameter_names) // len(mech.actuated))
    assert _rank(pinned, n) == _rank(_model(CASES / name), n)


@pytest.mark.parametrize("name", ["rrr3.yaml", "rps3.yaml"])
def test_the_chosen_configuration_is_the_nearest_with_a_margin(name):
    """Without q0 the configuration taken is the end of a walk along the closed manifold
    towards the rows' values: either a stationary point of the distance (no component of its
    gradient along the manifold) or a point where the walk met the margin from singularities
    (rows' values of 0 stretch legs straight, a singularity). It is nearer than the closed
    configuration the walk started from."""
    mech = parse_mechanism(_without_q0(name))
    model = build_model(with_q0(mech, freed_nominal(mech)))
    loops = LoopConstraints(model)
    q, target = model.configuration(), build_model(mech).configuration()
    _, s, Vt = np.linalg.svd(loops.scaled(loops.evaluate(q)[1]))
    tangent = Vt[int(np.sum(s > 1e-8 * s[0])):]
    assert tangent.shape[0] == len(mech.actuated)
    stationary = np.linalg.norm(tangent @ (target - q)) < 1e-6 * np.linalg.norm(target - q)
    margin = loops.passive_conditioning(loops.evaluate(q)[1])[1]
    assert stationary or FREED_CONDITIONING <= margin < 1.001 * FREED_CONDITIONING
    start = _conditioned_start(LoopConstraints(build_model(mech)), target, np.arange(len(q)))
    assert np.linalg.norm(target - q) < np.linalg.norm(target - start)


def test_every_actuated_q0_given_and_not_closing_is_still_an_error():
    data = _without_q0("rrr3.yaml", keep=("a1", "a2", "a3"))
    for row in data["bodies"]:
        if row["name"] in ("a1", "a2", "a3"):
            row["q0"] = 0.0  # each actuated link along its base radius: the platform is out of reach
    mech = parse_mechanism(data)
    assert freed_nominal(mech) is None
    with pytest.raises(MechanismError, match="outside the workspace"):
        closed_samples(build_model(mech), 5, np.random.default_rng(0))


def test_a_file_whose_q0_close_keeps_them():
    assert freed_nominal(load(CASES / "rrr3.yaml")) is None
    assert freed_nominal(load(FOURBAR)) is None
