"""Physically consistent identification: standard parameters that fit the measured torques
through the base regressor and that a real body can have.

Why: least squares gives the base parameters phi_b; a standard vector realising them (say the
minimum-norm one) may have a negative mass or an inertia no mass distribution has, and then
it cannot be loaded into a simulator or a controller. Here the standard parameters phi are
the unknowns, the torques are fitted through tau ~ W_b K phi (K = `coefficient_matrix`,
phi_b = K phi), and each body with mass is constrained to be physically realisable
(Wensing, Kim & Slotine 2017): its 4x4 pseudo-inertia

    J = [[Sigma, h], [h^T, m]],  Sigma = tr(I)/2 * 1 - I  (I, h = m c, m about the body frame)

is positive semidefinite (equivalently m >= 0 and the principal moments about the centre of
mass satisfy the triangle inequality), with a margin so that an exported body is strictly
realisable: m >= MASS_FLOOR * M_ref and J - m * (SPREAD * L)^2 diag(1, 1, 1, 0) >= 0 (every
second moment about the centre of mass at least m (SPREAD L)^2), L the mechanism's
characteristic length, M_ref = rms(tau) / (9.81 m/s^2 * L) a mass scale of the data.
Armature and the viscous and Coulomb coefficients are >= 0; other joint parameters (a
constant offset) are free.

The problem is convex (a second-order cone and one 4x4 semidefinite cone a body), solved by
cvxpy with Clarabel (extra `feasible`). Objective, in parameters p = phi / s made
dimensionless by s (module `scales`: L^2 for inertias, L for first moments, 1 for masses,
the time scale sqrt(L / 9.81) for friction):

    |W_b K s p - tau|^2 + mu |p - p0|^2,   mu = regularisation * s_min(A)^2,  A = W_b K diag(s)

s_min(A) the smallest of A's n_base singular values (the least excited base direction). The
data fix the directions they excite (along each, the pull of the prior is at most
`regularisation` of the data's: default REGULARISATION, the same for any units of mass); the
regularisation alone fixes the others,
which no data can see (K has a null space: parameters that only act in combination), toward
the prior p0: the file's own inertials where it has them (URDF <inertial>, MJCF body
inertia), else 0 (the small-norm standard vector; a DH table has no inertials). An optional
bound |p - p0| <= distance * |p0| keeps the estimate near the prior. The data term is
reduced by a QR factorisation of W_b (n_base rows), so the solve does not grow with samples;
the linear algebra runs on one BLAS thread (linalg.capped_blas_threads: W_b is thin).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..linalg import reduced_system, with_capped_blas_threads

if TYPE_CHECKING:
    from ..io.mechanism import Mechanism
    from ..types import Result

REGULARISATION = 1e-3  # mu relative to the data term's curvature along its least excited direction
MASS_FLOOR = 1e-6  # every mass at least this times M_ref
SPREAD = 1e-3  # every radius of gyration about the centre of mass at least this times L
G0 = 9.81  # the acceleration scale of the units (whatever the mechanism's gravity)
NONNEGATIVE = ("IA", "FV", "FC")  # joint parameters that are >= 0 (armature, viscous, Coulomb)
BODY = 10  # XX XY XZ YY YZ ZZ MX MY MZ M of one body
SOLVER_TOL = 1e-9


def _cvxpy():
    """cvxpy, or one clear InputError when the optional extra is not installed."""
    try:
        import clarabel  # noqa: F401
        import cvxpy
    except ImportError:
        raise InputError(None, "--feasible", "needs cvxpy and clarabel (pip install 'dimsym[feasible]')") from None
    return cvxpy


@dataclass(frozen=True)
class FeasibleOptions:
    """How the feasible fit is regularised: the weight (relative, module doc), the prior
    standard vector (NaN where there is none: 0 is used), and an optional bound on the
    distance to the prior (relative to its norm)."""

    regularisation: float = REGULARISATION
    prior: np.ndarray | None = None
    distance: float | None = None
    prior_source: str = "none (small norm)"


@dataclass
class Body:
    """The physical parameters of one body, in its body frame (the mechanism's row)."""

    name: str
    mass: float
    com: np.ndarray  # the centre of mass, m
    inertia_com: np.ndarray  # 3x3 about the centre of mass, axes of the body frame
    inertia_origin: np.ndarray  # 3x3 about the body frame's origin

    @property
    def principal_moments(self) -> np.ndarray:
        return np.linalg.eigvalsh(self.inertia_com)


@dataclass
class FeasibleFit:
    """The feasible standard parameters, their base values and both torque errors."""

    names: list[str]  # the standard parameters (mechanism.parameter_names)
    standard: np.ndarray
    base_names: list[str]
    base: np.ndarray  # K phi
    bodies: list[Body]
    joints: dict[str, float]  # IA/FV/FC/... of each joint, by parameter name
    relative_error: float  # |tau - W_b phi_b| / |tau|, the feasible phi_b
    unconstrained_error: float  # the same for the least-squares phi_b
    unconstrained_consistent: bool  # the least-squares phi_b is realised by a feasible phi
    options: FeasibleOptions
    status: str
    seconds: float
    notes: list[str] = field(default_factory=list)


# ---------------------------------------------------------------- the parameters' geometry
def pseudo_inertia_map() -> np.ndarray:
    """B (16 x 10) with vec(J) = B [XX XY XZ YY YZ ZZ MX MY MZ M] (row-major 4x4 J)."""
    B = np.zeros((4, 4, BODY))
    half = 0.5 * np.array([[-1, 1, 1], [1, -1, 1], [1, 1, -1]])  # Sigma_ii from XX, YY, ZZ
    for i in range(3):
        B[i, i, [0, 3, 5]] = half[i]
    for k, (r, c) in zip((1, 2, 4), ((0, 1), (0, 2), (1, 2)), strict=True):
        B[r, c, k] = B[c, r, k] = -1.0
    for i in range(3):
        B[i, 3, 6 + i] = B[3, i, 6 + i] = 1.0
    B[3, 3, 9] = 1.0
    return B.reshape(16, BODY)


def pseudo_inertia(phi10: np.ndarray) -> np.ndarray:
    """The 4x4 pseudo-inertia of one body's ten standard parameters."""
    return (pseudo_inertia_map() @ np.asarray(phi10, dtype=float)).reshape(4, 4)


def body_parameters(name: str, phi10: np.ndarray) -> Body:
    """Mass, centre of mass and inertias (about the centre of mass and the origin) of a body."""
    XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M = (float(v) for v in phi10)
    I_o = np.array([[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]])
    c = np.array([MX, MY, MZ]) / M if M > 0 else np.zeros(3)
    I_c = I_o - M * (c @ c * np.eye(3) - np.outer(c, c))
    return Body(name, M, c, I_c, I_o)


def consistent(phi10: np.ndarray, tol: float = 1e-9) -> bool:
    """Is this body physically realisable: mass > 0 and the pseudo-inertia PSD (within tol of
    its scale)?"""
    J = pseudo_inertia(phi10)
    scale = max(np.abs(J).max(), 1e-300)
    return phi10[9] > 0 and np.linalg.eigvalsh(J).min() >= -tol * scale


def body_blocks(mech: Mechanism) -> list[tuple[str, int]]:
    """(body name, index of its XX in the standard vector) of every body with parameters."""
    names = mech.parameter_names
    return [(b.name, names.index(f"XX{b.name}")) for b in mech.bodies if not b.massless]


def joint_entries(mech: Mechanism) -> list[tuple[str, int, str, str]]:
    """(parameter name, index, kind, joint kind) of every joint parameter (IA, FV, FC, ...)."""
    names, n_inertial = mech.parameter_names, BODY * sum(not b.massless for b in mech.bodies)
    return [
        (n, k, kind, mech.body(body).joint)
        for k, (n, (kind, body)) in enumerate(zip(names, mech.parameters, strict=True))
        if k >= n_inertial
    ]


def scales(mech: Mechanism, length: float) -> np.ndarray:
    """The unit of each standard parameter (mass 1): L^2 for inertias, L for first moments,
    the time scale T = sqrt(L / G0) for friction (a revolute joint's FV is kg m^2 / s, ...)."""
    L, T = length, math.sqrt(length / G0)
    s = np.ones(len(mech.parameter_names))
    for _, k in body_blocks(mech):
        s[k : k + 6], s[k + 6 : k + 9] = L**2, L
    for _, k, kind, joint in joint_entries(mech):
        reach = L**2 if joint == "revolute" else L  # torque per force: the joint's lever
        s[k] = {"IA": reach, "FV": reach / T}.get(kind, reach / T**2)
    return s


# ---------------------------------------------------------------- the convex problem
@dataclass
class _Problem:
    """The reduced data term (R, c: |R K s p - c|^2 + const = |W_b K s p - tau|^2), the
    scales and the mechanism: everything the cone programme needs."""

    mech: Mechanism
    K: np.ndarray
    s: np.ndarray
    R: np.ndarray
    c: np.ndarray
    length: float
    mass_ref: float

    @property
    def A(self) -> np.ndarray:
        return self.R @ self.K * self.s


def _constraints(cp, prob: _Problem, phi) -> list:
    """Every body's pseudo-inertia (with its margin) PSD and its mass above the floor; the
    nonnegative joint parameters >= 0."""
    B = pseudo_inertia_map()
    D = np.diag([1.0, 1.0, 1.0, 0.0]).reshape(16) * (SPREAD * prob.length) ** 2
    out = []
    for _, k in body_blocks(prob.mech):
        block = phi[k : k + BODY]
        J = cp.reshape(B @ block - D * block[9], (4, 4), order="C")
        out += [0.5 * (J + J.T) >> 0, block[9] >= MASS_FLOOR * prob.mass_ref]
    out += [phi[k] >= 0 for _, k, kind, _ in joint_entries(prob.mech) if kind in NONNEGATIVE]
    return out


def _prior(prob: _Problem, options: FeasibleOptions) -> np.ndarray:
    """p0: the prior in scaled units, 0 where it has no value."""
    if options.prior is None:
        return np.zeros(len(prob.s))
    return np.nan_to_num(np.asarray(options.prior, dtype=float), nan=0.0) / prob.s


def _solve(cp, problem, what: str) -> str:
    try:
        problem.solve(solver="CLARABEL", tol_gap_abs=SOLVER_TOL, tol_gap_rel=SOLVER_TOL, tol_feas=SOLVER_TOL)
    except cp.error.SolverError as exc:
        raise InputError(None, "--feasible", f"the solver failed on {what} ({exc})") from None
    return str(problem.status)


def _least_curvature(A: np.ndarray) -> float:
    """The curvature of the data term along the least excited base direction: the smallest
    singular value of A above numpy's rank threshold, squared."""
    s = np.linalg.svd(A, compute_uv=False)
    seen = s[s > s[0] * max(A.shape) * np.finfo(float).eps * 10] if s.size and s[0] > 0 else s[:0]
    return float(seen[-1] ** 2) if seen.size else 1.0


@with_capped_blas_threads
def solve_fit(prob: _Problem, options: FeasibleOptions) -> tuple[np.ndarray, str]:
    """The feasible phi minimising the data term plus the regularisation (module doc)."""
    cp = _cvxpy()
    A, n = prob.A, len(prob.s)
    norm = max(np.linalg.norm(prob.c), 1e-300)
    mu = options.regularisation * _least_curvature(A)
    p, p0 = cp.Variable(n), _prior(prob, options)
    residual = cp.hstack([(A / norm) @ p - prob.c / norm, (math.sqrt(mu) / norm) * (p - p0)])
    constraints = _constraints(cp, prob, cp.multiply(prob.s, p))
    if options.distance is not None:
        constraints.append(cp.norm(p - p0) <= options.distance * max(np.linalg.norm(p0), 1e-12))
    problem = cp.Problem(cp.Minimize(cp.norm(residual)), constraints)
    status = _solve(cp, problem, "the fit")
    if p.value is None or status not in ("optimal", "optimal_inaccurate"):
        raise InputError(
            None,
            "--feasible",
            f"no physically consistent parameters found (solver: {status}); "
            "with --prior-distance, allow a larger distance",
        )
    return prob.s * p.value, status


@with_capped_blas_threads
def realise(prob: _Problem, phi_b: np.ndarray, options: FeasibleOptions) -> np.ndarray | None:
    """A physically consistent phi with K phi = phi_b exactly (the nearest to the prior), or
    None when there is none: whether the unconstrained estimate is itself consistent."""
    cp = _cvxpy()
    n = len(prob.s)
    p, p0 = cp.Variable(n), _prior(prob, options)
    scale = np.maximum(np.abs(prob.K * prob.s).max(axis=1), 1e-300)
    constraints = _constraints(cp, prob, cp.multiply(prob.s, p))
    constraints.append(((prob.K * prob.s) / scale[:, None]) @ p == phi_b / scale)
    problem = cp.Problem(cp.Minimize(cp.norm(p - p0)), constraints)
    status = _solve(cp, problem, "the unconstrained estimate's realisation")
    if p.value is None or status not in ("optimal", "optimal_inaccurate"):
        return None
    phi = prob.s * p.value
    residual = np.abs(prob.K @ phi - phi_b).max() / max(np.abs(phi_b).max(), 1e-300)
    return phi if residual < 1e-6 else None


# ---------------------------------------------------------------- the fit
@with_capped_blas_threads
def problem(result: Result, W: np.ndarray, y: np.ndarray, weights: np.ndarray | None = None) -> _Problem:
    """The problem of a stacked base regressor W (rows: equations, columns: result's base
    parameters) and the measured torques y; `weights`, one a row: the fit's (identify
    --weighted: 1 / the joint's noise), the mass floor's scale from y itself."""
    from ..io.mechanism import characteristic_length
    from ..numeric.regressor import coefficient_matrix

    mech = result.mechanism
    length = characteristic_length(mech.lengths.values())
    R, c = reduced_system(W, y) if weights is None else reduced_system(W * weights[:, None], y * weights)
    mass_ref = max(float(np.sqrt(np.mean(y**2))) / (G0 * length), 1e-300)
    return _Problem(mech, coefficient_matrix(result), scales(mech, length), R, c, length, mass_ref)


@with_capped_blas_threads
def fit(result: Result, W: np.ndarray, y: np.ndarray, options: FeasibleOptions = FeasibleOptions(),
        weights: np.ndarray | None = None) -> FeasibleFit:
    """The feasible identification of a stacked regressor (N*n_eq x n_base) and torques, each
    row weighted by `weights` where given (identify --weighted); the torque errors are of the
    torques as measured, the unconstrained one of the least squares of the same weights."""
    start = time.perf_counter()
    prob = problem(result, W, y, weights)
    phi, status = solve_fit(prob, options)
    mech, K = result.mechanism, prob.K
    phi_b = K @ phi
    ols = np.linalg.lstsq(prob.R, prob.c, rcond=None)[0]  # the least-squares phi_b, from the QR
    norm = max(np.linalg.norm(y), 1e-300)
    ols_error = float(np.linalg.norm(y - W @ ols))
    consistent_ols = realise(prob, ols, options) is not None
    bodies = [body_parameters(name, phi[k : k + BODY]) for name, k in body_blocks(mech)]
    joints = {n: float(phi[k]) for n, k, _, _ in joint_entries(mech)}
    notes = (
        []
        if consistent_ols
        else [
            "the unconstrained estimate is not physically consistent: no standard "
            "parameters with a positive mass and a PSD pseudo-inertia realise it"
        ]
    )
    return FeasibleFit(
        mech.parameter_names,
        phi,
        [p.name for p in result.base_parameters],
        phi_b,
        bodies,
        joints,
        float(np.linalg.norm(y - W @ phi_b) / norm),
        ols_error / norm,
        consistent_ols,
        options,
        status,
        time.perf_counter() - start,
        notes,
    )


@with_capped_blas_threads
def stacked(result: Result, data) -> tuple[np.ndarray, np.ndarray]:
    """The stacked base regressor and torques of a trajectory (identify.Trajectory)."""
    from ..numeric.regressor import base_regressor

    blocks = base_regressor(result)(data.q, data.qd, data.qdd)
    N, n_eq, n_base = blocks.shape
    return blocks.reshape(N * n_eq, n_base), np.asarray(data.tau, dtype=float).reshape(N * n_eq)


# ---------------------------------------------------------------- output
def _matrix(M: np.ndarray) -> list[list[float]]:
    return [[float(v) for v in row] for row in M]


def to_dict(fit_: FeasibleFit) -> dict:
    """The JSON of the feasible fit: `standard_parameters` per body and the `feasible` block."""
    bodies = {
        b.name: {
            "mass": b.mass,
            "com": [float(v) for v in b.com],
            "inertia_com": _matrix(b.inertia_com),
            "inertia_origin": _matrix(b.inertia_origin),
            "principal_moments": [float(v) for v in b.principal_moments],
        }
        for b in fit_.bodies
    }
    o = fit_.options
    return {
        "standard_parameters": bodies,
        "feasible": {
            "base_parameters": [
                {"name": n, "value": float(v)} for n, v in zip(fit_.base_names, fit_.base, strict=True)
            ],
            "standard_vector": dict(zip(fit_.names, map(float, fit_.standard), strict=True)),
            "joint_parameters": fit_.joints,
            "relative_error": fit_.relative_error,
            "unconstrained_relative_error": fit_.unconstrained_error,
            "unconstrained_consistent": fit_.unconstrained_consistent,
            "regularisation": o.regularisation,
            "prior": o.prior_source,
            "prior_distance": o.distance,
            "margins": {"mass_floor": MASS_FLOOR, "spread": SPREAD},
            "solver": f"cvxpy + Clarabel ({fit_.status})",
            "seconds": fit_.seconds,
            "notes": fit_.notes,
        },
    }


def to_text(fit_: FeasibleFit) -> str:
    """The table of the feasible fit: each body's mass, centre of mass and principal moments."""
    lines = [
        f"physically consistent fit (cvxpy + Clarabel, {fit_.seconds:.2f} s, prior: {fit_.options.prior_source}): "
        f"relative torque error {fit_.relative_error:.4g} (unconstrained {fit_.unconstrained_error:.4g})",
        "",
        f"{'body':<12} {'mass':>11} {'com':>32} {'principal moments at com':>36}",
    ]
    for b in fit_.bodies:
        com = " ".join(f"{v:10.4g}" for v in b.com)
        moments = " ".join(f"{v:11.4g}" for v in b.principal_moments)
        lines.append(f"{b.name:<12} {b.mass:>11.5g} {com:>32} {moments:>36}")
    if fit_.joints:
        lines.append("joint parameters: " + ", ".join(f"{n}={v:.5g}" for n, v in fit_.joints.items()))
    lines += fit_.notes
    return "\n".join(lines)
