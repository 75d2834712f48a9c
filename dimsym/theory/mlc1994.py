"""`--method mlc1994`: the closed-form base set of a serial manipulator (Theorem 5, 1994).

"An Approach to the Identifiable Parameters of a Manipulator" (1994), Sec. 3-4: the
inertia constants of the composite bodies i..n (mass m̂_i, the constant part k_i of the
first moment and U_i of the inertia tensor, both about the origin of frame E_i and in
E_i) are computed symbolically (Eqs. 12, 21, 23, 25) and the set S of Theorem 5 is
returned, each element a linear form in the standard parameters. No search, no
observation matrix: the pipeline checks the count against the rank of W, and the tests
check the set with `dimsym check` and against the Iriarte set with `dimsym equiv`.

Frames (Eqs. 10-11). The paper's normal driving-axis frame E_i is fixed on body i with z
along joint i, and E_{i-1} -> E_i is Rx(β_i) Tx(b_i) Rz(θ_i) Tz(d_i) (Khalil's MDH,
b = a, β = α). A row's joint frame J_i (parent frame * placement * joint) has z along
joint i; E_i = J_i Rz(φ_i) Tz(ζ_i) with φ_i, ζ_i constant, which leaves the z axis and
commutes with the joint. For MDH rows φ = ζ = 0; for standard DH rows (body frame =
J_i Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)) the rotation and shift along z are taken from the
body's offset, which puts E_i where the MDH frame of the same chain is. Whether E_{i-1}
-> J_i then has the form of Eq. 10-11 (x_{i-1} along the common normal: the (1,3) entry
of the rotation zero, the offset in the plane of x_{i-1} and z_i) is checked; where neither
choice gives it (MDH rows with Khalil's gamma or b, rows given by origin), E_i is the frame
on joint i's axis whose x is the common normal towards joint i+1's axis
(`_common_normal_frame`); a joint about another axis than z (URDF) is first turned onto z,
the body frame kept (`_axis_on_z`). The base frame E_0 may be any frame (only the gravity
direction is read in it). Body parameters are moved from the body frame to E_i by the
Huygens-Steiner formula (constant, linear).

Symbols the extracted text leaves ambiguous, derived again here:
- Eq. 21 (revolute joint i+1): k_i = m_i c_i + m̂_{i+1} s_{i+1} + R_b (k_{i+1})_z, s_{i+1}
  the origin of E_{i+1} in E_i and R_b the third column of the rotation E_i <- E_{i+1}
  (Eq. 27); the x, y parts of k_{i+1} turn with q_{i+1} and go to ℓ_i (Eq. 22).
  Prismatic joint i+1: k_i = m_i c_i + m̂_{i+1} b_{i+1} + R k_{i+1}, b_{i+1} = [b, 0, 0]
  (Eq. 28: the part of s_{i+1} normal to the sliding axis); the whole d_{i+1}, its
  constant offset included, is in ℓ_i (Eq. 22: m̂ [0, 0, d_{i+1}]).
- Eq. 23: U_i = J_i - m̂_{i+1} [s×]^2 + R diag(U22, U22, U33) R^T - [s×][(R_b kz)×]
  - [(R_b kz)×][s×] with U.. the entries of U_{i+1}, kz = (k_{i+1})_z and J_i body i's
  inertia about the origin of E_i (the paper's I_i - m_i [c_i×]^2). The diagonal is
  (U22, U22, U33): the part of U_{i+1} that a rotation about z leaves alone; the rest
  (U11 - U22, U12, U13, U23) turns with q_{i+1} and goes to V_i (Eq. 24).
- Eq. 25 (prismatic i+1): U_i = J_i + R U_{i+1} R^T - m̂ [b×]^2 - [b×][(R k_{i+1})×]
  - [(R k_{i+1})×][b×].
- Theorem 5 (K_i = 1 for a prismatic joint, K*_i = 1 for a revolute one): r is the first
  revolute joint, s the first revolute joint after r whose axis is not parallel to u_r
  (s = n + 1 when there is none; r = s = n + 1 without revolute joints). S holds the
  non-zero ones of (1) U_j33 and δ_j (k_j)_x, δ_j (k_j)_y, revolute r <= j < s; (2)
  U_j11 - U_j22, U_j33, U_j12, U_j13, U_j23, (k_j)_x, (k_j)_y, revolute j >= s; (3) m̂_i,
  prismatic i; (4) (k_i)_x, (k_i)_y, (k_i)_z, prismatic i > s; (5) σ_i κ_1i, σ_i κ_2i
  (Eqs. 53-54, u_r in E_i is constant there), prismatic r < i < s.
- δ_j (garbled in the text) is read from Theorem 4 and Property 4: δ_j = 0 iff gravity
  does not need (k_j)_x,y (u_j ∥ g) and the inertia matrix does not either: no prismatic
  joint k < j with u_k not parallel to u_j, and for every revolute m, r <= m < j, the
  vector between the origins of E_m and E_j zero or parallel to u_r, at every q.
  σ_i = 0 iff u_i ∥ u_r. Parallelism is decided numerically at random configurations.
- Each element is scaled so that a standard parameter (its "lead", of its own body and
  kind where possible) has weight 1: a non-zero constant factor keeps a set of MLCs one
  (Corollary 6 with a diagonal M).

Element names: UZZj (U_j33), UXXYYj (U_j11 - U_j22), UXYj, UXZj, UYZj, KXj, KYj, KZj,
MHj (m̂_j), KAj, KBj (κ_1j, κ_2j); friction parameters FVj, FCj stay single elements
(each multiplies a function of q̇_j alone). Theorem 5 does not say where a rotor inertia
IA_j joins: `_with_armature` applies Khalil's rule R-c (UZZ_r and UZZ_s, u_s normal to
u_r), every other IA_j an element of its own.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from ..errors import MechanismError
from ..io.expressions import numeric_function
from ..io.mechanism import INERTIAL, Body, Mechanism
from ..numeric.dimensions import parameter_dimensions
from ..types import Term

PARALLEL_TOL = 1e-9  # |u x v| below this at every sampled configuration: parallel
N_CONFIGURATIONS = 6  # random configurations of the parallelism tests


@dataclass
class Element:
    """One element of S: its name, the linear form, and the lead parameters to try."""

    name: str
    expr: sp.Expr
    leads: tuple[str, ...]


def theorem5_set(mech: Mechanism) -> tuple[list[tuple[str, str, list[Term]]], list[str]]:
    """(name, lead, terms) of each element of Theorem 5's set S, and notes for the report."""
    bodies = _serial_chain(mech)
    frames = _paper_frames(mech, bodies)
    composite = _composite_constants(mech, bodies, frames)
    elements = _with_armature(mech, bodies, frames, _theorem5_elements(mech, bodies, frames, composite))
    if "FO" in mech.joint_parameter_kinds and mech.options.armature and any(b.joint == "prismatic" for b in bodies):
        raise MechanismError("--method mlc1994: a friction offset on a chain with a prismatic joint and armature "
                             "may regroup with the masses it carries (gravity and the armature make a constant "
                             "force there, the SCARA's joint 3): Theorem 5 does not say where; use the default method")
    elements += [Element(n, sp.Symbol(n), (n,)) for n in mech.parameter_names if n[:2] in ("FV", "FC", "FO")]
    out = []
    for e in elements:
        row = _as_terms(mech, e)
        if row is not None:
            out.append(row)
    r, s = frames.r, frames.s
    notes = [f"Theorem 5 (1994): r = {_joint_label(bodies, r)}, s = {_joint_label(bodies, s)}"]
    return out, notes


def _joint_label(bodies: list[Body], k: int) -> str:
    return f"joint {bodies[k].name}" if k < len(bodies) else "none"


# ---------------------------------------------------------------- the chain and its frames
def _serial_chain(mech: Mechanism) -> list[Body]:
    """The bodies of a serial chain of revolute and prismatic joints, base first."""
    if mech.closures:
        raise MechanismError("--method mlc1994 (Theorem 5) is for serial manipulators; this one has closed loops")
    if getattr(mech, "couplings", ()) or getattr(mech, "base", "fixed") != "fixed":
        raise MechanismError("--method mlc1994 (Theorem 5) needs a fixed base and independent joints")
    parent = "base"
    for b in mech.bodies:
        if b.parent != parent:
            raise MechanismError(f"--method mlc1994 needs a serial chain: body {b.name} hangs on {b.parent}, "
                                 f"not on {parent}")
        if b.joint not in ("revolute", "prismatic"):
            raise MechanismError(f"--method mlc1994: body {b.name} has a {b.joint} joint; Theorem 5 covers "
                                 "revolute and prismatic joints only (weld fixed bodies into their parent)")
        parent = b.name
    return [_axis_on_z(b) for b in mech.bodies]


def _axis_on_z(body: Body) -> Body:
    """The row with its joint frame turned so that the joint acts about z (the paper's frames
    have z along the joint), the body frame kept: placement R, R^T offset with R z = axis (a
    quarter or half turn, exact, for a coordinate axis; numbers for a tilted one)."""
    a = np.array(body.axis, dtype=float)
    if np.allclose(a, [0, 0, 1], rtol=0, atol=1e-15):
        return body
    if np.allclose(a, [0, 0, -1], rtol=0, atol=1e-15):
        R = np.diag([1.0, -1.0, -1.0])
    else:
        k = np.cross([0.0, 0.0, 1.0], a)
        s, c = np.linalg.norm(k), a[2]
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]) / s
        R = np.eye(3) + s * K + (1 - c) * K @ K
    exact = np.allclose(R, np.round(R), rtol=0, atol=1e-15)
    turn = sp.eye(4)
    turn[:3, :3] = sp.Matrix(3, 3, [sp.Integer(round(v)) if exact else sp.Float(v, 17) for v in R.ravel()])
    return replace(body, placement=sp.ImmutableMatrix(body.placement * turn),
                   offset=sp.ImmutableMatrix(turn.T * body.offset), axis=(0.0, 0.0, 1.0))


def _axis_part(T: sp.Matrix) -> sp.Matrix:
    """Rz(φ) Tz(ζ) of a transform whose first column lies in the xy-plane (a DH offset
    Rz(θ) Tz(d) Tx(a) Rx(α)), built from the cosine and sine in that column."""
    c, s, z = T[0, 0], T[1, 0], T[2, 3]
    return sp.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, z], [0, 0, 0, 1]])


def _xy_first_column(T: sp.Matrix, values: list[dict[str, float]], symbols) -> bool:
    """Does T's first column lie in the xy-plane (so that _axis_part is a rotation)?"""
    f = numeric_function(symbols, T[2, 0])
    return all(abs(float(f(*(v[str(x)] for x in symbols)))) < 1e-10 for v in values)


def _tidy(T: sp.Matrix) -> sp.Matrix:
    """Entries expanded, trigonometric ones simplified (sin^2 + cos^2 of a named angle)."""
    return T.applyfunc(lambda e: sp.trigsimp(sp.expand(e)) if e.has(sp.sin, sp.cos) else sp.expand(e))


def _inverse(T: sp.Matrix) -> sp.Matrix:
    R, p = T[:3, :3], T[:3, 3]
    out = sp.eye(4)
    out[:3, :3], out[:3, 3] = R.T, -R.T * p
    return out


class _Frames:
    """E_i of every joint: C[i] = E_{i-1} -> E_i at q_i = 0 (E_{-1} the base frame), body[i]
    = E_i -> body frame, and numeric axes and origins at random configurations."""

    def __init__(self, C, body, axes, origins, r, s):
        self.C, self.body, self.axes, self.origins, self.r, self.s = C, body, axes, origins, r, s


def _common_normal_frame(T: sp.Matrix, values: list[dict[str, float]], symbols) -> sp.Matrix | None:
    """Rz(φ) Tz(ζ) that puts a frame on joint i's axis (z, through the origin) where its x axis
    is the common normal towards joint i+1's axis (through T's origin p, along T's z axis u)
    and its origin the normal's foot: the modified-DH frame of a chain given by origin rows.
    Skew axes: x = z × u / |z × u|, ζ = (p_z - u_z u·p) / (1 - u_z²). Parallel axes: x along
    the offset (p_x, p_y, 0), ζ = 0. None where the axes are parallel at some geometries and
    not at others, or coincide (the identity candidate is the frame then)."""
    u, p = T[:3, 2], T[:3, 3]
    f = numeric_function(symbols, sp.Matrix([u[0] ** 2 + u[1] ** 2, p[0] ** 2 + p[1] ** 2]))
    spread = [np.array(f(*(v[str(x)] for x in symbols)), dtype=float).ravel() for v in values]
    skew = [s[0] > 1e-12 for s in spread]
    if any(skew) and not all(skew):
        return None
    if all(skew):
        rho = sp.sqrt(sp.trigsimp(sp.expand(u[0] ** 2 + u[1] ** 2)))
        c, s = -u[1] / rho, u[0] / rho
        z = sp.trigsimp(sp.expand((p[2] - u[2] * (u.T * p)[0]) / rho ** 2))
    elif all(sp_[1] > 1e-12 for sp_ in spread):
        r = sp.sqrt(sp.trigsimp(sp.expand(p[0] ** 2 + p[1] ** 2)))
        c, s, z = p[0] / r, p[1] / r, sp.Integer(0)
    else:
        return None
    return sp.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, z], [0, 0, 0, 1]])


def _mdh_form(T: sp.Matrix, values: list[dict[str, float]], symbols) -> bool:
    """Does T = Rx(β) Tx(b) Rz(θ) Tz(d)? Its rotation's (1,3) entry is 0 and its offset lies in
    the plane of x and the new z axis (checked at the nominal and at other geometries)."""
    f = numeric_function(symbols, sp.Matrix([T[0, 2], T[1, 3] * T[2, 2] - T[2, 3] * T[1, 2]]))
    return all(np.allclose(np.array(f(*(v[str(x)] for x in symbols)), dtype=float), 0, atol=1e-10)
               for v in values)


def _paper_frames(mech: Mechanism, bodies: list[Body]) -> _Frames:
    symbols = [sp.Symbol(n) for n in mech.geometry]
    rng = np.random.default_rng(1994)
    values = [dict(mech.geometry)] + [{n: v * rng.uniform(0.5, 1.5) + rng.uniform(0.1, 0.3) for n, v in
                                       mech.geometry.items()} for _ in range(2)]
    n = len(bodies)
    Z = [sp.eye(4)] * n
    for i in range(n - 1):  # E_i's rotation and shift along z_i: what puts E_i -> J_{i+1} in MDH form
        nxt = bodies[i + 1].placement
        candidates = [sp.eye(4)] + ([_axis_part(bodies[i].offset)] if _xy_first_column(bodies[i].offset, values,
                                                                                          symbols) else [])
        normal = _common_normal_frame(_tidy(bodies[i].offset * nxt), values, symbols)
        candidates += [normal] if normal is not None else []
        Z[i] = next((z for z in candidates if _mdh_form(_tidy(_inverse(z) * bodies[i].offset * nxt),
                                                         values, symbols)), None)
        if Z[i] is None:
            raise MechanismError(f"--method mlc1994: joints {bodies[i].name} -> {bodies[i + 1].name} cannot be "
                                 "written in the paper's normal driving-axis frames (Eqs. 10-11: x along the "
                                 "common normal, Rx(b) Tx(b) Rz Tz); write the rows in MDH or DH without "
                                 "gamma, b or origin")
    C = [_tidy(bodies[0].placement * Z[0])]
    C += [_tidy(_inverse(Z[i - 1]) * bodies[i - 1].offset * bodies[i].placement * Z[i]) for i in range(1, n)]
    to_body = [_tidy(_inverse(Z[i]) * b.offset) for i, b in enumerate(bodies)]
    axes, origins = _sample_axes(mech, bodies, C, symbols, rng)
    r, s = _r_and_s(bodies, axes)
    return _Frames(C, to_body, axes, origins, r, s)


def _joint(body: Body, q: float) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    if body.joint == "revolute":
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    return np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, q], [0, 0, 0, 1.0]])


def _sample_axes(mech, bodies, C, symbols, rng) -> tuple[np.ndarray, np.ndarray]:
    """Joint axes u_i and origins of E_i in the base frame at random configurations
    (configuration, joint, xyz), at the nominal geometry."""
    nominal = [mech.geometry[str(x)] for x in symbols]
    Cn = [np.array(numeric_function(symbols, c)(*nominal), dtype=float) for c in C]
    axes = np.zeros((N_CONFIGURATIONS, len(bodies), 3))
    origins = np.zeros_like(axes)
    for k in range(N_CONFIGURATIONS):
        T = np.eye(4)
        for i, b in enumerate(bodies):
            T = T @ Cn[i] @ _joint(b, rng.uniform(-np.pi, np.pi))
            axes[k, i], origins[k, i] = T[:3, 2], T[:3, 3]
    return axes, origins


def _parallel(u: np.ndarray, v: np.ndarray) -> bool:
    """u ∥ v at every sampled configuration (arrays of shape (configurations, 3)); a zero
    vector (no gravity) counts as parallel to everything."""
    return bool(np.all(np.linalg.norm(np.cross(u, v), axis=-1) <= PARALLEL_TOL * np.maximum(
        np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1), 1e-300)) or not np.any(v))


def _r_and_s(bodies: list[Body], axes: np.ndarray) -> tuple[int, int]:
    n = len(bodies)
    revolute = [i for i, b in enumerate(bodies) if b.joint == "revolute"]
    if not revolute:
        return n, n
    r = revolute[0]
    s = next((j for j in revolute if j > r and not _parallel(axes[:, j], axes[:, r])), n)
    return r, s


# ---------------------------------------------------------------- composite-body constants
def _skew(v) -> sp.Matrix:
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _body_in_E(mech: Mechanism, body: Body, to_body: sp.Matrix) -> tuple[sp.Expr, sp.Matrix, sp.Matrix]:
    """m, first moment h and inertia J about the origin of E_i, in E_i, from the contract's
    parameters in the body frame (Huygens-Steiner, constant transform E_i -> body frame)."""
    if body.massless:
        return sp.Integer(0), sp.zeros(3, 1), sp.zeros(3, 3)
    P = {k: sp.Symbol(k + body.name) for k in INERTIAL}
    J = sp.Matrix([[P["XX"], P["XY"], P["XZ"]], [P["XY"], P["YY"], P["YZ"]], [P["XZ"], P["YZ"], P["ZZ"]]])
    h = sp.Matrix([P["MX"], P["MY"], P["MZ"]])
    m = P["M"]
    R, p = to_body[:3, :3], to_body[:3, 3]
    hE = R * h
    JE = R * J * R.T - m * _skew(p) ** 2 - _skew(p) * _skew(hE) - _skew(hE) * _skew(p)
    return m, (hE + m * p).applyfunc(sp.expand), JE.applyfunc(sp.expand)


@dataclass
class Composite:
    m: list[sp.Expr]  # m̂_i
    k: list[sp.Matrix]  # k_i
    U: list[sp.Matrix]  # U_i


def _composite_constants(mech: Mechanism, bodies: list[Body], frames: _Frames) -> Composite:
    """m̂_i, k_i, U_i of Eqs. 12, 21, 23, 25, from the last body inwards."""
    n = len(bodies)
    own = [_body_in_E(mech, b, frames.body[i]) for i, b in enumerate(bodies)]
    m, k, U = [None] * n, [None] * n, [None] * n
    m[-1], k[-1], U[-1] = own[-1]
    for i in range(n - 2, -1, -1):
        mi, hi, Ji = own[i]
        C = frames.C[i + 1]
        R, s = C[:3, :3], C[:3, 3]
        Rb = R[:, 2]
        m[i] = sp.expand(mi + m[i + 1])
        if bodies[i + 1].joint == "revolute":
            kz = Rb * k[i + 1][2]
            k[i] = hi + m[i + 1] * s + kz
            Un = U[i + 1]
            U[i] = (Ji - m[i + 1] * _skew(s) ** 2 + R * sp.diag(Un[1, 1], Un[1, 1], Un[2, 2]) * R.T
                    - _skew(s) * _skew(kz) - _skew(kz) * _skew(s))
        else:
            b = s - (s.dot(Rb)) * Rb  # Eq. 28: the part of s normal to the sliding axis
            Rk = R * k[i + 1]
            k[i] = hi + m[i + 1] * b + Rk
            U[i] = Ji + R * U[i + 1] * R.T - m[i + 1] * _skew(b) ** 2 - _skew(b) * _skew(Rk) - _skew(Rk) * _skew(b)
        k[i], U[i] = k[i].applyfunc(sp.expand), U[i].applyfunc(sp.expand)
    return Composite(m, k, U)


# ---------------------------------------------------------------- Theorem 5
def _delta(j: int, bodies: list[Body], frames: _Frames, gravity: np.ndarray) -> bool:
    """δ_j of Theorem 5 for revolute r <= j < s (see the module docstring)."""
    axes, origins, r = frames.axes, frames.origins, frames.r
    g = np.broadcast_to(gravity, axes[:, j].shape)
    if not _parallel(axes[:, j], g):
        return True
    if any(b.joint == "prismatic" and not _parallel(axes[:, k], axes[:, j]) for k, b in enumerate(bodies[:j])):
        return True
    for m in range(r, j):
        if bodies[m].joint == "revolute":
            d = origins[:, j] - origins[:, m]
            if np.any(np.linalg.norm(d, axis=1) > PARALLEL_TOL) and not _parallel(d, axes[:, r]):
                return True
    return False


def _u_r_in(i: int, frames: _Frames) -> sp.Matrix:
    """u_r in E_i for r < i < s: the joints between turn about u_r, so it is constant; it is
    computed at q = 0 from the constant transforms."""
    R = sp.eye(3)
    for k in range(frames.r + 1, i + 1):
        R = R * frames.C[k][:3, :3]
    return (R.T * sp.Matrix([0, 0, 1])).applyfunc(sp.simplify)


def _theorem5_elements(mech: Mechanism, bodies: list[Body], frames: _Frames, c: Composite) -> list[Element]:
    r, s = frames.r, frames.s
    gravity = np.array(mech.gravity, dtype=float)
    out = []
    for j, b in enumerate(bodies):
        name, U, k = b.name, c.U[j], c.k[j]
        if b.joint == "revolute":
            out.append(Element(f"UZZ{name}", U[2, 2], (f"ZZ{name}", f"YY{name}", f"XX{name}")))
            if j >= s:
                out += [Element(f"UXXYY{name}", U[0, 0] - U[1, 1], (f"XX{name}", f"YY{name}")),
                        Element(f"UXY{name}", U[0, 1], (f"XY{name}",)),
                        Element(f"UXZ{name}", U[0, 2], (f"XZ{name}", f"YZ{name}")),
                        Element(f"UYZ{name}", U[1, 2], (f"YZ{name}", f"XZ{name}"))]
            if j >= s or _delta(j, bodies, frames, gravity):
                out += [Element(f"KX{name}", k[0], (f"MX{name}", f"MY{name}", f"MZ{name}")),
                        Element(f"KY{name}", k[1], (f"MY{name}", f"MX{name}", f"MZ{name}"))]
        else:
            out.append(Element(f"MH{name}", c.m[j], (f"M{name}",)))
            if j > s:
                out += [Element(f"K{x}{name}", k[a], (f"M{x}{name}",)) for a, x in enumerate("XYZ")]
            elif r < j < s and not _parallel(frames.axes[:, j], frames.axes[:, r]):
                u = _u_r_in(j, frames)
                kappa1 = -u[1] * k[0] + u[0] * k[1]
                kappa2 = -u[2] * (u[0] * k[0] + u[1] * k[1]) + (1 - u[2] ** 2) * k[2]
                moments = (f"MX{name}", f"MY{name}", f"MZ{name}")
                out += [Element(f"KA{name}", sp.expand(kappa1), moments),
                        Element(f"KB{name}", sp.expand(kappa2), (moments[2], *moments[:2]))]
    return out


def _with_armature(mech: Mechanism, bodies: list[Body], frames: _Frames, elements: list[Element]) -> list[Element]:
    """The rotor inertia IA_j of each joint: joined to UZZ_j where the link's own inertia about
    its axis enters the dynamics only as IA_j does, through q''_j alone (Khalil's rule R-c: the
    first revolute joint r, and s where u_s is normal to u_r at every configuration, since then
    the link's angular velocity has q'_s as its only component along u_s); otherwise an element
    of its own (it multiplies q''_j in joint j's equation alone, which no other parameter does)."""
    names = set(mech.parameter_names)
    normal = lambda j: bool(np.all(np.abs(np.einsum("ki,ki->k", frames.axes[:, j], frames.axes[:, frames.r]))
                                   <= PARALLEL_TOL))
    out = list(elements)
    for j, b in enumerate(bodies):
        armature = f"IA{b.name}"
        if armature not in names:
            continue
        joins = b.joint == "revolute" and (j == frames.r or (j == frames.s and normal(j)))
        k = next((i for i, e in enumerate(out) if e.name == f"UZZ{b.name}"), None) if joins else None
        if k is None:
            out.append(Element(armature, sp.Symbol(armature), (armature,)))
        else:
            out[k] = Element(out[k].name, out[k].expr + sp.Symbol(armature), out[k].leads)
    return out


def _simplify(c: sp.Expr) -> sp.Expr:
    """Simplified, a float that is a whole number (1.0 from a tilted frame's cos^2 + sin^2) an integer."""
    c = sp.simplify(c) if c.has(sp.sin, sp.cos) else sp.factor(c)
    return c.xreplace({f: sp.Integer(round(float(f))) for f in c.atoms(sp.Float) if abs(f - round(f)) < 1e-12})


def _linear_coefficients(expr: sp.Expr, mech: Mechanism) -> dict[str, sp.Expr]:
    """The coefficient of each standard parameter in a linear form (one pass over its terms)."""
    params = {sp.Symbol(n): n for n in mech.parameter_names}
    out: dict[str, sp.Expr] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        (p,) = [x for x in term.free_symbols if x in params]
        out[params[p]] = out.get(params[p], sp.Integer(0)) + term / p
    return out


def _as_terms(mech: Mechanism, e: Element) -> tuple[str, str, list[Term]] | None:
    """(name, lead, terms) with the lead's weight made 1; None for an element that is zero."""
    coefs = {p: w for p, w in ((p, _simplify(c)) for p, c in _linear_coefficients(e.expr, mech).items()) if w != 0}
    if not coefs:
        return None
    number = [p for p in (*e.leads, *coefs) if p in coefs and coefs[p].is_number]
    lead = number[0] if number else next(p for p in (*e.leads, *coefs) if p in coefs)
    scale = coefs[lead]
    dims = dict(zip(mech.parameter_names, parameter_dimensions(mech)))
    values = {sp.Symbol(n): v for n, v in mech.geometry.items()}
    terms = []
    for p in [lead] + [p for p in mech.parameter_names if p in coefs and p != lead]:
        w = _simplify(coefs[p] / scale)
        dim = None if dims[lead] is None or dims[p] is None else dims[lead] - dims[p]
        terms.append(Term(p, w, float(w.subs(values)), dim, "verified"))
    return e.name, lead, terms

