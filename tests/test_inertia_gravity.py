"""The inertia/gravity split of the 1994 MLC paper (Theorems 2, 3, 4).

- `hg` (upper-triangular entries of H(q) and tau_g(q), friction rows appended) gives the
  same numeric base as the inverse dynamics on every shipped case (Theorems 2 and 3);
- Theorem 2: the full set's count is that of the independent elements of the inertia and
  gravity sets together, and they span the same row space;
- Theorem 4: the gravity set against the paper's closed form, computed here from the rows
  of the file (own forward kinematics and composite-body recursion, no dimsym model);
- by hand: a planar arm in a vertical plane (first moments of each body), and one in a
  horizontal plane (nothing: an empty set, n_base 0, that `check --part gravity` accepts).
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
import yaml

import dimsym
from dimsym.checks.verify import check_result
from dimsym.numeric.base import numeric_base
from dimsym.numeric.dimensions import column_scales
from dimsym.numeric.model import Samples, build_model
from dimsym.numeric.observation import default_sample_count, draw_samples, observation_matrix
from dimsym.pipeline import candidate_orders
from dimsym.types import ObservationSpec

from conftest import CASES

SLOW = {"humanoid", "delta", "gough_stewart", "rrr3"}
ALL_CASES = [pytest.param(p, id=p.stem, marks=[pytest.mark.slow] if p.stem in SLOW else [])
             for p in sorted(CASES.glob("*.yaml"))]
TOL = 1e-8


def coefficient_matrix(nb) -> np.ndarray:
    """Rows e_i + sum_j beta_ij e_j of the numeric base parameters, in the standard parameters."""
    M = np.zeros((len(nb.independent), len(nb.names)))
    for a, i in enumerate(nb.independent):
        M[a, i] = 1.0
        M[a, nb.dependent] = nb.beta[a]
    return M


def rank(A: np.ndarray) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A / np.maximum(np.linalg.norm(A, axis=1, keepdims=True), 1e-300), compute_uv=False)
    return int(np.sum(s > TOL * s[0])) if s[0] > 0 else 0


def observations(mech):
    """The numeric bases of the dynamic, hg, inertia and gravity observations, each from the
    first of the same random states (as many as its default count)."""
    model = build_model(mech)
    kinds = [("dynamic", "dynamic", "full"), ("hg", "hg", "full"), ("inertia", "hg", "inertia"),
             ("gravity", "hg", "gravity")]
    counts = {kind: default_sample_count(model, obs, part) for kind, obs, part in kinds}
    samples = draw_samples(model, max(counts.values()), np.random.default_rng(0))
    order, scales = candidate_orders(mech)[0], column_scales(mech)
    out = {}
    for kind, obs, part in kinds:
        n = counts[kind]
        first = Samples(samples.q[:n], samples.v[:n], samples.a[:n],
                        None if samples.projection is None else samples.projection[:n])
        out[kind] = numeric_base(observation_matrix(model, first, obs, part), mech.parameter_names, order, scales)
    return out


@pytest.mark.parametrize("path", ALL_CASES)
def test_hg_has_the_dynamic_base_and_theorem_2_holds(path):
    mech = dimsym.load(path)
    nb = observations(mech)
    dyn, hg = nb["dynamic"], nb["hg"]
    assert (hg.rank, hg.no_effect, hg.independent, hg.dependent) == (dyn.rank, dyn.no_effect, dyn.independent,
                                                                      dyn.dependent)
    np.testing.assert_allclose(hg.beta, dyn.beta, rtol=1e-8, atol=1e-8 * max(1.0, np.abs(dyn.beta).max(initial=0)))
    # Theorem 2: the independent elements of [w_I; w_S] (with friction, which is neither, alone) are a base set
    names = mech.parameter_names
    friction = np.eye(len(names))[[k for k, n in enumerate(names) if n[:2] in ("FV", "FC") and k not in dyn.no_effect]]
    parts = np.vstack([coefficient_matrix(nb["inertia"]), coefficient_matrix(nb["gravity"]), friction])
    full = coefficient_matrix(dyn)
    assert rank(parts) == dyn.rank
    assert rank(np.vstack([parts, full])) == dyn.rank  # the same row space, not only the same count


@pytest.mark.parametrize("case", ["planar2r", "puma560", "scara_friction", "tree_origins", "torso_two_arms",
                                  pytest.param("fourbar", marks=pytest.mark.slow)])
def test_hg_gives_the_same_symbolic_set(case):
    """The trees need more configurations at a re-drawn geometry than rows (2x the columns) say:
    tree_origins' W_hg has rank 42 of 43 at 4 configurations (one H and tau_g each), 43 at 6."""
    default = dimsym.analyze(CASES / f"{case}.yaml", redraws=2)
    hg = dimsym.analyze(CASES / f"{case}.yaml", redraws=2, observation="hg")
    assert hg.settings["observation"] == "hg" and default.settings["observation"] == "dynamic"
    assert {p.name: sp.simplify(p.expression) for p in hg.base_parameters} == \
        {p.name: sp.simplify(p.expression) for p in default.base_parameters}
    assert [t.status for p in hg.base_parameters for t in p.terms] == \
        [t.status for p in default.base_parameters for t in p.terms]


# ---------------------------------------------------------------- Theorem 4, from the file's rows
def _slot(value, lengths) -> float | str:
    """A slot of the test's own MDH reader: a number, a named length, 'q', or +-pi/k."""
    if isinstance(value, (int, float)):
        return float(value)
    text = str(value).replace(" ", "")
    if text == "q":
        return "q"
    if text in lengths:
        return float(lengths[text])
    sign = -1.0 if text.startswith("-") else 1.0
    text = text.lstrip("-")
    if text == "pi":
        return sign * math.pi
    if text.startswith("pi/"):
        return sign * math.pi / float(text[3:])
    raise ValueError(f"the test's reader does not know {value!r}")


def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


class SerialArm:
    """An open MDH chain read from a case file: frame i in frame i-1 is Rx(alpha) Tx(a) Rz(theta) Tz(d)
    (the paper's normal driving-axis frames, Eqs. 10-11, with b = a, beta = alpha)."""

    def __init__(self, path: Path):
        data = yaml.safe_load(path.read_text())
        lengths = data.get("lengths") or {}
        self.gravity = np.array(data["gravity"], dtype=float)
        self.rows = []
        for k, row in enumerate(data["bodies"]):
            assert row["parent"] == ("base" if k == 0 else data["bodies"][k - 1]["name"])
            assert not {"gamma", "b", "origin"} & set(row) and data["convention"] == "mdh"
            slots = {key: _slot(row[key], lengths) for key in ("alpha", "a", "theta", "d")}
            self.rows.append((row["name"], row["joint"], slots))

    def rotation(self, k: int, q: float) -> np.ndarray:
        _, joint, s = self.rows[k]
        return _rx(s["alpha"]) @ _rz(q if joint == "revolute" else s["theta"])

    def axes(self, q: np.ndarray) -> list[np.ndarray]:
        """The joint axes u_i in the base frame at configuration q."""
        R, out = np.eye(3), []
        for k in range(len(self.rows)):
            R = R @ self.rotation(k, q[k])
            out.append(R[:, 2])
        return out

    def gravity_set(self, names: list[str]) -> np.ndarray:
        """Theorem 4's F^g as coefficient rows over the standard parameters `names`."""
        n, index = len(self.rows), {p: k for k, p in enumerate(names)}

        def unit(p):
            e = np.zeros(len(names))
            e[index[p]] = 1.0
            return e

        body = [r[0] for r in self.rows]
        revolute = [r[1] == "revolute" for r in self.rows]
        m_hat = [sum(unit("M" + body[j]) for j in range(i, n)) for i in range(n)]  # Eq. 12
        k = [None] * n  # Eq. 21: the constant part of the composite first moment about origin i, frame i
        k[n - 1] = np.array([unit(p + body[n - 1]) for p in ("MX", "MY", "MZ")])
        for i in range(n - 2, -1, -1):
            _, joint, s = self.rows[i + 1]
            own = np.array([unit(p + body[i]) for p in ("MX", "MY", "MZ")])
            alpha = s["alpha"]
            R_b = np.array([0.0, -math.sin(alpha), math.cos(alpha)])  # Eq. 27, third column of R
            if joint == "revolute":  # s_{i+1} constant; only the z part of k_{i+1} survives the rotation
                s_next = np.array([s["a"], -s["d"] * math.sin(alpha), s["d"] * math.cos(alpha)])
                k[i] = own + np.outer(s_next, m_hat[i + 1]) + np.outer(R_b, k[i + 1][2])
            else:  # d is the joint variable: only b = a stays; R is constant
                assert s["d"] == "q"
                R = _rx(alpha) @ _rz(s["theta"])
                k[i] = own + np.outer([s["a"], 0, 0], m_hat[i + 1]) + R @ k[i + 1]
        rng = np.random.default_rng(5)
        configurations = [rng.uniform(-math.pi, math.pi, n) for _ in range(8)]
        axes = [self.axes(q) for q in configurations]
        g = self.gravity / np.linalg.norm(self.gravity)
        parallel = lambda u, v: np.linalg.norm(np.cross(u, v)) < 1e-9
        rev = [i for i in range(n) if revolute[i]]
        r = rev[0] if rev else n
        s_ = next((i for i in rev if i > r and not all(parallel(A[i], A[r]) for A in axes)), n)
        rows = []
        for i in range(n):
            if revolute[i]:
                delta = 0 if r <= i < s_ and parallel(axes[0][i], g) else 1
                rows += [k[i][0], k[i][1]] if delta else []
            else:
                sigma = 0 if all(abs(A[i] @ g) < 1e-9 for A in axes) else 1
                rows += [m_hat[i]] if sigma else []
        return np.array([row for row in rows if np.any(row)]).reshape(-1, len(names))


SERIAL = ["planar2r", "planar2r_horizontal", "planar3r", "planar3r_horizontal", "puma560", "rx90", "rx90_generic",
          "stanford", "scara", "kuka_iiwa", "puma560_friction", "stanford_friction", "scara_friction"]


@pytest.mark.parametrize("case", SERIAL)
def test_gravity_set_is_theorem_4s(case):
    path = CASES / f"{case}.yaml"
    mech = dimsym.load(path)
    F = SerialArm(path).gravity_set(mech.parameter_names)
    nb = observations(mech)["gravity"]
    M = coefficient_matrix(nb)
    assert len(F) == nb.rank  # Theorem 4's count
    assert rank(F) == len(F)  # its elements are independent
    assert rank(np.vstack([F, M])) == nb.rank  # and span the row space of tau_g


def test_theorem_4_sees_a_prismatic_joint_perpendicular_to_gravity(write_case):
    """A horizontal prismatic joint on a vertical revolute one: u_2 is always perpendicular to
    g, so sigma_2 = 0 and the mass of body 2 is not in the gravity set; the first revolute joint
    is parallel to g, so delta_1 = 0: tau_g is zero and the set is empty. With gravity
    perpendicular to joint 1, delta_1 = 1 brings (k_1)_x, (k_1)_y and u_2 is no longer always
    perpendicular to g (sigma_2 = 1): three."""
    text = """\
name: RP, {what}
convention: mdh
gravity: {gravity}
lengths: {{L: 0.4}}
bodies:
  - {{name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}}
  - {{name: "2", parent: "1", joint: prismatic, alpha: pi/2, a: L, theta: 0, d: q}}
"""
    cases = [("vertical axis", "[0, 0, -9.81]", 0), ("axis in the horizontal", "[0, -9.81, 0]", 3)]
    for what, gravity, expected in cases:
        path = write_case(text.format(what=what, gravity=gravity))
        mech = dimsym.load(path)
        F = SerialArm(path).gravity_set(mech.parameter_names)
        nb = observations(mech)["gravity"]
        assert len(F) == nb.rank == expected
        assert rank(np.vstack([F, coefficient_matrix(nb)])) == expected


# ---------------------------------------------------------------- by hand
def test_planar_arm_in_a_vertical_plane_by_hand():
    """U = g [MX1 s1 + MY1 c1 + L1 M2 s1 + MX2 s12 + MY2 c12] (gravity along -y, frames MDH):
    tau_g = dU/dq sees exactly MX1 + L1 M2, MY1, MX2 and MY2."""
    result = dimsym.analyze(CASES / "planar2r.yaml", part="gravity")
    L1, MX1, MY1, MX2, MY2, M2 = sp.symbols("L1 MX1 MY1 MX2 MY2 M2")
    assert result.n_base == 4 and result.settings["part"] == "gravity"
    assert {sp.expand(p.expression) for p in result.base_parameters} == {MX1 + L1 * M2, MY1, MX2, MY2}
    assert all(t.status == "verified" for p in result.base_parameters for t in p.terms)
    report = check_result(result.mechanism, result.to_dict(), spec=ObservationSpec(observation="hg", part="gravity"))
    assert report.ok
    assert not check_result(result.mechanism, result.to_dict()).ok  # not a set of the full dynamics


def test_planar_arm_in_a_horizontal_plane_has_an_empty_gravity_set(tmp_path):
    result = dimsym.analyze(CASES / "planar2r_horizontal.yaml", part="gravity")
    data = result.to_dict()
    assert result.n_base == 0 and data["base_parameters"] == [] and data["n_base"] == 0
    assert len(data["no_effect"]) == result.n_standard
    assert any("empty" in w for w in data["warnings"])
    assert check_result(result.mechanism, data, spec=ObservationSpec(observation="hg", part="gravity")).ok
    full = check_result(result.mechanism, data)
    assert not full.ok  # the motion does depend on the parameters
    assert any("--part gravity" in line for line in full.lines())  # the file's settings say which part it is
    path = tmp_path / "empty.json"
    path.write_text(json.dumps(data))
    from dimsym.cli import main
    assert main(["check", str(CASES / "planar2r_horizontal.yaml"), str(path), "--part", "gravity"]) == 0
    assert main(["check", str(CASES / "planar2r_horizontal.yaml"), str(path)]) == 1


def test_inertia_part_of_the_planar_arm_by_hand():
    """H of the planar 2R (MDH, body frames at the joints): h11 = ZZ1 + ZZ2 + L1^2 M2 + 2 L1 (MX2 c2 - MY2 s2),
    h12 = ZZ2 + L1 (MX2 c2 - MY2 s2), h22 = ZZ2: the inertia part is ZZ1 + L1^2 M2, ZZ2, MX2, MY2."""
    result = dimsym.analyze(CASES / "planar2r.yaml", part="inertia")
    L1, ZZ1, ZZ2, MX2, MY2, M2 = sp.symbols("L1 ZZ1 ZZ2 MX2 MY2 M2")
    assert {sp.expand(p.expression) for p in result.base_parameters} == {ZZ1 + L1 ** 2 * M2, ZZ2, MX2, MY2}
    assert check_result(result.mechanism, result.to_dict(), spec=ObservationSpec(observation="hg", part="inertia")).ok


def test_friction_belongs_to_neither_part_and_armature_to_inertia():
    mech = dimsym.load(CASES / "planar2r_friction.yaml")
    names = mech.parameter_names
    nb = observations(mech)
    for part in ("inertia", "gravity"):
        assert {n for n in names if n[:2] in ("FV", "FC")} <= {names[k] for k in nb[part].no_effect}
    full = {names[k] for k in nb["hg"].independent}
    assert {n for n in names if n[:2] in ("FV", "FC")} <= full
    armature = [n for n in names if n.startswith("IA")]
    if armature:
        assert not set(armature) & {names[k] for k in nb["inertia"].no_effect}
        assert set(armature) <= {names[k] for k in nb["gravity"].no_effect}


def test_a_part_needs_the_hg_observation():
    with pytest.raises(ValueError, match="hg"):
        dimsym.analyze(CASES / "planar2r.yaml", part="gravity", observation="dynamic")
    with pytest.raises(ValueError, match="part"):
        dimsym.analyze(CASES / "planar2r.yaml", part="coriolis")


def test_command_line_parts(tmp_path, capsys):
    from dimsym.cli import main
    case = str(CASES / "scara.yaml")
    out = tmp_path / "inertia.json"
    assert main(["run", case, "--part", "inertia", "--json", str(out), "--redraws", "2"]) == 0
    assert json.loads(out.read_text())["settings"]["part"] == "inertia"
    assert main(["check", case, str(out), "--part", "inertia", "--redraws", "2"]) == 0
    assert main(["check", case, str(out), "--part", "gravity", "--redraws", "2"]) == 1
    capsys.readouterr()
    assert main(["rank", case, "--part", "gravity"]) == 0
    nb = observations(dimsym.load(case))["gravity"]
    assert f"n_base={nb.rank}" in capsys.readouterr().out
    assert main(["run", case, "--part", "gravity", "--observation", "dynamic"]) == 2
    assert main(["check", case, str(out), "--part", "inertia", "--observation", "dynamic"]) == 2


FLOATING_AND_COUPLED = {
    "floating": """\
name: floating 2-link chain
base: floating
gravity: [0, 0, -9.81]
lengths: {L1: 0.5, D: 0.2}
bodies:
  - {name: "0", parent: base, joint: fixed, origin: {xyz: [0, 0, 0]}}
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: D, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: pi/2, a: L1, theta: q, d: 0}
options: {friction: true, armature: true}
""",
    "coupled": """\
name: coupled 3R
gravity: [0, -9.81, 0]
lengths: {L1: 0.5, L2: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: 0, a: L1, theta: q, d: 0}
  - {name: "3", parent: "2", joint: revolute, alpha: pi/2, a: L2, theta: q, d: 0}
couplings: [{body: "3", master: "2", ratio: 2, offset: 0.1}]
""",
}


@pytest.mark.parametrize("name", FLOATING_AND_COUPLED)
def test_hg_on_a_floating_base_and_couplings(write_case, name):
    """The free-flyer's six equations are rows of H and tau_g too; a coupling projects H and tau_g by its G."""
    mech = dimsym.load(write_case(FLOATING_AND_COUPLED[name]))
    nb = observations(mech)
    dyn, hg = nb["dynamic"], nb["hg"]
    assert (hg.rank, hg.no_effect, hg.independent, hg.dependent) == (dyn.rank, dyn.no_effect, dyn.independent,
                                                                      dyn.dependent)
    np.testing.assert_allclose(hg.beta, dyn.beta, rtol=1e-8, atol=1e-8)
    parts = np.vstack([coefficient_matrix(nb["inertia"]), coefficient_matrix(nb["gravity"])])
    names = mech.parameter_names
    friction = np.eye(len(names))[[k for k, n in enumerate(names) if n[:2] in ("FV", "FC")]]
    assert rank(np.vstack([parts, friction])) == dyn.rank == rank(np.vstack([parts, friction, coefficient_matrix(dyn)]))


def test_hg_rows_are_pinocchios_crba_and_gravity(write_case):
    """W_hg phi equals the upper triangle of pinocchio's CRBA H(q) (plus IA on the diagonal),
    its generalized gravity, and FV qd + FC sign(qd), for random parameters (a mixed tree)."""
    import pinocchio as pin
    from test_observation import MIXED
    mech = dimsym.load(write_case(MIXED))
    model = build_model(mech)
    rng = np.random.default_rng(4)
    samples = draw_samples(model, 3, rng)
    W = observation_matrix(model, samples, "hg")
    phi = rng.standard_normal(len(mech.parameter_names))
    masses = [k for k, n in enumerate(mech.parameter_names) if n[0] == "M" and n[1] not in "XYZ"]
    phi[masses] = rng.uniform(1, 2, len(masses))  # CRBA composes inertias through their centres of mass
    pm = model.pin_model.copy()
    n_inertial = model.parameter_map.shape[1]
    pin_phi = model.parameter_map @ phi[:n_inertial]
    for j in range(1, pm.njoints):
        pm.inertias[j] = pin.Inertia.FromDynamicParameters(pin_phi[10 * (j - 1):10 * j])
    data = pm.createData()
    joint = dict(zip(mech.joint_parameter_bodies, phi[n_inertial:].reshape(-1, 3)))  # IA, FV, FC each
    expected = []
    for q, v in zip(samples.q, samples.v):
        H = pin.crba(pm, data, q).copy()
        H = np.triu(H) + np.triu(H, 1).T
        friction = np.zeros(pm.nv)
        for body, (ia, fv, fc) in joint.items():
            k = model.q_index(body)
            H[k, k] += ia
            friction[k] = fv * v[k] + fc * np.sign(v[k])
        expected += [H[i, j] for j in range(pm.nv) for i in range(j + 1)]
        expected += list(pin.computeGeneralizedGravity(pm, data, q)) + list(friction)
    np.testing.assert_allclose(W @ phi, expected, atol=1e-10)


# A random tree (origin rows, a welded body, friction) whose inertia part W_hg has rank 36 of 82
# columns: the QR of its columns in the classical order lost MYb6 (residual 0.14 on the independent
# columns before it) in the rounding of the dependent columns visited earlier.
R108 = """\
name: random 108
gravity: [1.2, -3.0, -9.0]
lengths: {L1: 0.451, L2: 0.584, L3: 0.387, L4: 0.552, L5: 0.36, L6: 0.069, L7: 0.453, L8: 0.133, L9: 0.388,
          L10: 0.125, L11: 0.189, L12: 0.08, L13: 0.151, L14: 0.134, L15: 0.068, L16: 0.485, L17: 0.393,
          L18: 0.062, L19: 0.31, L20: 0.382}
angles: {t2: 1.088, t4: 0.23, t5: 0.691, t9: 0.709, t10: 0.301}
bodies:
  - {name: b1, parent: base, joint: revolute, origin: {xyz: [L1, L2, 0], rpy: [-pi/2, 0.4, -pi/2]}}
  - {name: b2, parent: b1, joint: revolute, origin: {xyz: [L3 + L4, L5, L6*cos(t2)], rpy: [-pi/2, pi/6, 0]}}
  - {name: b3, parent: b1, joint: fixed, origin: {xyz: [0, 0, L7], rpy: [0, pi/2, t4]}}
  - {name: b4, parent: b2, joint: revolute, origin: {xyz: [L8, L9, L10 + L11], rpy: [-pi/2, pi/2, t5]}}
  - {name: b5, parent: b3, joint: revolute, origin: {xyz: [L12, L13, 0], rpy: [0.4, 0, 0.4]}}
  - {name: b6, parent: b3, joint: revolute, origin: {xyz: [L14, L15, L16], rpy: [pi/6, t9, pi/2]}}
  - {name: b7, parent: b6, joint: revolute, origin: {xyz: [L17 + L18, L19, L20], rpy: [pi/2, t10 - pi/2, 0.4]}}
options: {friction: true}
"""


def test_the_split_of_a_part_follows_its_definition_whatever_the_rounding(write_case):
    """Each parameter of the inertia part's split is independent exactly when its unit column
    is off the span of the independent ones before it (least squares on W_hg itself)."""
    from dimsym.numeric.base import compressed, greedy_split, no_effect_columns, numeric_rank
    from dimsym.numeric.observation import observe
    mech = dimsym.load(write_case(R108))
    W = observe(mech, None, ObservationSpec(seed=0, observation="hg", part="inertia"))
    zero = set(no_effect_columns(W, column_scales(mech)))
    order = [k for k in candidate_orders(mech)[0] if k not in zero]
    U = np.zeros(W.shape)
    U[:, order] = W[:, order] / np.linalg.norm(W[:, order], axis=0)
    independent = []
    for k in order:
        x = np.linalg.lstsq(U[:, independent], U[:, k], rcond=None)[0] if independent else None
        if not independent or np.linalg.norm(U[:, k] - U[:, independent] @ x) > 1e-7:
            independent.append(k)
    assert len(independent) == numeric_rank(W, column_scales(mech))[0] == 36
    assert greedy_split(compressed(W), order)[0] == greedy_split(compressed(W), order, 36)[0] == independent
