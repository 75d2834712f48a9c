"""Stage 2b: closures -> states of the closed mechanism, G and gamma.

The tree of `model.py` is cut at each closure joint. A closure adds constraint rows
r(q) = 0 between a frame A on body a and a frame B on body b (world coordinates):

| kind      | rows                                                 |
|-----------|------------------------------------------------------|
| spherical | p_a - p_b (3)                                        |
| revolute  | p_a - p_b, x_a.z_b, y_a.z_b (5)                      |
| universal | p_a - p_b, z_a.z_b (4)                               |
| prismatic | log3(R_a^T R_b), x_a.(p_b - p_a), y_a.(p_b - p_a) (5) |
| weld      | p_a - p_b, log3(R_a^T R_b) (6)                       |
| coupling  | q_B - k q_A - c (1, linear)                          |

Each row has an exact Jacobian and an exact velocity-product term J'qd, from
pinocchio's frame velocities and accelerations at zero joint acceleration, so that
qd = G qd_a and qdd = G qdd_a + gamma hold to round-off. Planar loops give redundant
rows; every solve is a least-squares one and every rank is decided by SVD on a
dimensionless J (length rows / L, prismatic columns * L).
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import pinocchio as pin
import sympy as sp

from ..errors import MechanismError
from ..io.mechanism import Frame, Mechanism
from ..linalg import RANK_TOL, rank
from .model import Model, Samples, build_model, evaluate

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
RESIDUAL_TOL = 1e-10  # every sample closes to this (metres / radians)
NEWTON_TOL = 1e-13
BRANCH_MARGIN = 0.1  # a path whose conditioning drops below this fraction of the nominal one is refused
STEP = 0.05  # continuation step: radians, or this fraction of the characteristic length
GEOMETRY_STEPS = 8  # a re-drawn geometry is reached from the file's in this many closing steps
FREED_CONDITIONING = 0.05  # a nominal configuration dimsym chooses keeps this margin from singularities
SPREAD = 0.6  # actuated coordinates are drawn in q0 +- SPREAD (rad, or fraction of L)


@dataclass
class _FrameState:
    """A closure frame in world coordinates: pose, velocities and accelerations at qdd = 0
    (classical linear acceleration of the origin), and its LOCAL_WORLD_ALIGNED Jacobian."""

    R: np.ndarray
    p: np.ndarray
    w: np.ndarray
    v: np.ndarray
    dw: np.ndarray
    dv: np.ndarray
    Jv: np.ndarray
    Jw: np.ndarray


_AT_REST = np.zeros(3)


def _frame_state(pm: pin.Model, data: pin.Data, fid: int, moving: bool = True) -> _FrameState:
    """The frame's state; at rest (`moving` False: velocities and accelerations zero, not
    computed) when only r and J are wanted, as in every closing iteration."""
    M = data.oMf[fid]
    J = pin.getFrameJacobian(pm, data, fid, LWA)
    if not moving:
        return _FrameState(M.rotation.copy(), M.translation.copy(), _AT_REST, _AT_REST, _AT_REST, _AT_REST,
                           J[:3].copy(), J[3:].copy())
    vel = pin.getFrameVelocity(pm, data, fid, LWA)
    acc = pin.getFrameClassicalAcceleration(pm, data, fid, LWA)
    return _FrameState(M.rotation.copy(), M.translation.copy(), vel.angular.copy(), vel.linear.copy(),
                       acc.angular.copy(), acc.linear.copy(), J[:3].copy(), J[3:].copy())


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors, or a (3,) x (3, n) column by column (np.cross is slow on tiny arrays)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# ---------------------------------------------------------------- constraint rows
# Each row builder returns (r, J, bias, is_length) with r = residual, J = dr/dq,
# bias = d2r/dt2 at qdd = 0 (J'qd), valid on the constraint manifold.

def _position(A: _FrameState, B: _FrameState):
    return A.p - B.p, A.Jv - B.Jv, A.dv - B.dv, [True] * 3


def _orientation(A: _FrameState, B: _FrameState):
    """log3(R_a^T R_b); its rate is Jlog3 R_b^T (w_b - w_a). On the manifold R_a = R_b and
    w_a = w_b, so the second derivative reduces to R_b^T (dw_b - dw_a)."""
    Rrel = A.R.T @ B.R
    r = pin.log3(Rrel)
    L = pin.Jlog3(Rrel) @ B.R.T
    return r, L @ (B.Jw - A.Jw), B.R.T @ (B.dw - A.dw), [False] * 3


def _dot(n: np.ndarray, m: np.ndarray, A: _FrameState, B: _FrameState):
    """n.m with n an axis of frame a and m an axis of frame b:
    rate (w_a - w_b).(n x m), second derivative below."""
    nm = _cross(n, m)
    dnm = _cross(_cross(A.w, n), m) + _cross(n, _cross(B.w, m))
    bias = (A.dw - B.dw) @ nm + (A.w - B.w) @ dnm
    return np.array([n @ m]), (nm @ (A.Jw - B.Jw))[None], np.array([bias]), [False]


def _slide(n: np.ndarray, A: _FrameState, B: _FrameState):
    """n.(p_b - p_a) with n an axis of frame a (the origin of b stays on the z axis of a)."""
    d, dd, ddd = B.p - A.p, B.v - A.v, B.dv - A.dv
    dn = _cross(A.w, n)
    ddn = _cross(A.dw, n) + _cross(A.w, dn)
    J = _cross(n, d) @ A.Jw + n @ (B.Jv - A.Jv)
    return np.array([n @ d]), J[None], np.array([ddn @ d + 2 * dn @ dd + n @ ddd]), [True]


def _rows(kind: str, A: _FrameState, B: _FrameState) -> list:
    x, y, z = A.R.T
    if kind == "spherical":
        return [_position(A, B)]
    if kind == "revolute":
        return [_position(A, B), _dot(x, B.R[:, 2], A, B), _dot(y, B.R[:, 2], A, B)]
    if kind == "universal":
        return [_position(A, B), _dot(z, B.R[:, 2], A, B)]
    if kind == "prismatic":
        return [_orientation(A, B), _slide(x, A, B), _slide(y, A, B)]
    if kind == "weld":
        return [_position(A, B), _orientation(A, B)]
    raise ValueError(f"unknown closure kind {kind!r}")


# ---------------------------------------------------------------- the constraint set
class LoopConstraints:
    """The closure constraints of a model: r(q), J(q), J'qd, and the actuated / passive split."""

    def __init__(self, model: Model):
        if model.mechanism.floating:
            raise ValueError("LoopConstraints works on the fixed-base tree (a floating base moves the loops rigidly)")
        self.model = model
        mech = model.mechanism
        self.name = mech.name
        self.pm = pin.Model(model.pin_model)  # a copy: the closure frames are ours
        self.frames: list[tuple[str, int, int]] = []
        for k, c in enumerate(mech.closures):
            fids = []
            for side, frame in (("a", c.a), ("b", c.b)):
                jid, placement = model.frame_in_joint(frame.body, evaluate(_frame_matrix(frame), model.geometry))
                fids.append(self.pm.addFrame(pin.Frame(f"closure{k}_{side}", jid, placement,
                                                       pin.FrameType.OP_FRAME)))
            self.frames.append((c.joint, *fids))
        self.data = self.pm.createData()
        self.actuated = np.array([model.q_index(b) for b in mech.actuated], dtype=int)
        moving = [b.name for b in mech.bodies if b.joint != "fixed"]
        self.passive = np.array([model.q_index(b) for b in moving if b not in mech.actuated], dtype=int)
        self.length = model.characteristic_length
        prismatic = {model.q_index(b.name) for b in mech.bodies if b.joint == "prismatic"}
        self.prismatic = np.array(sorted(prismatic), dtype=int)
        self.col_scale = np.array([self.length if i in prismatic else 1.0 for i in range(self.pm.nv)])
        self._row_scale = np.array([1 / self.length if t else 1.0 for t in self._row_kinds(model.configuration())])

    # -- evaluation
    def _parts(self, q: np.ndarray, v: np.ndarray | None) -> list:
        pin.computeJointJacobians(self.pm, self.data, q)  # also the joint placements
        if v is not None:  # velocities and accelerations (at qdd = 0) only for the bias J'v
            pin.forwardKinematics(self.pm, self.data, q, v, np.zeros(self.pm.nv))
        pin.updateFramePlacements(self.pm, self.data)
        moving = v is not None
        parts = []
        for kind, fa, fb in self.frames:
            parts += _rows(kind, _frame_state(self.pm, self.data, fa, moving),
                           _frame_state(self.pm, self.data, fb, moving))
        return parts + [self._coupling_row(q, *c) for c in self.model.resolved_couplings]

    def _coupling_row(self, q: np.ndarray, body: str, master: str, ratio: float, offset: float):
        """q_B - k q_A - c = 0: a linear constraint row, zero bias (a length when B slides)."""
        b, a = self.model.q_index(body), self.model.q_index(master)
        J = np.zeros((1, self.pm.nv))
        J[0, b], J[0, a] = 1.0, -ratio
        is_length = self.model.mechanism.body(body).joint == "prismatic"
        return np.array([q[b] - ratio * q[a] - offset]), J, np.zeros(1), [is_length]

    def _row_kinds(self, q: np.ndarray) -> list[bool]:
        """True for the rows that are lengths (positions), False for dimensionless ones."""
        return [t for p in self._parts(q, None) for t in p[3]]

    def evaluate(self, q: np.ndarray, v: np.ndarray | None = None):
        """(r, J, bias) at q (bias = J'v, zero unless v is given)."""
        parts = self._parts(q, v)
        return (np.concatenate([p[0] for p in parts]), np.vstack([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]))

    def residual(self, q: np.ndarray) -> np.ndarray:
        return self.evaluate(q)[0]

    def scaled(self, J: np.ndarray) -> np.ndarray:
        """J made dimensionless: length rows / L, prismatic columns * L."""
        return self._row_scale[:, None] * J * self.col_scale[None, :]

    def passive_conditioning(self, J: np.ndarray) -> tuple[int, float]:
        """Rank and sigma_min / sigma_max of the dimensionless passive columns of J."""
        Jp = self.scaled(J)[:, self.passive]
        if Jp.shape[1] == 0:
            return 0, 1.0
        s = np.linalg.svd(Jp, compute_uv=False)
        if s[0] == 0:
            return 0, 0.0
        return rank(s), float(s[min(len(s), Jp.shape[1]) - 1] / s[0])

    # -- solves
    def _passive_solve(self, J: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Least-squares x_p with J_p x_p = rhs (dimensionless, rank-revealing)."""
        Js = self.scaled(J)[:, self.passive]
        x, *_ = np.linalg.lstsq(Js, self._row_scale[:, None] * rhs if rhs.ndim == 2 else self._row_scale * rhs,
                                rcond=RANK_TOL)
        return x * (self.col_scale[self.passive][:, None] if x.ndim == 2 else self.col_scale[self.passive])

    def close(self, q: np.ndarray, iterations: int = 200, hold_actuated: bool = True,
              cols: np.ndarray | None = None) -> tuple[np.ndarray, float]:
        """Levenberg-Marquardt on the passive joints (on every joint when not `hold_actuated`,
        on `cols` when given). Returns the closest q found and |r| there."""
        if cols is None:
            cols = self.passive if hold_actuated else np.sort(np.concatenate([self.passive, self.actuated]))
        q = q.copy()
        r, J, _ = self.evaluate(q)
        cost, mu = r @ r, 1e-6
        for _ in range(iterations):
            if math.sqrt(cost) < NEWTON_TOL:
                break
            Js, rs = self.scaled(J)[:, cols], self._row_scale * r
            H = Js.T @ Js
            damping = mu * (np.trace(H) / max(len(H), 1) + 1e-12)
            trial = q.copy()
            trial[cols] -= np.linalg.solve(H + damping * np.eye(len(H)), Js.T @ rs) * self.col_scale[cols]
            r2, J2, _ = self.evaluate(trial)
            if r2 @ r2 < cost:
                q, r, J, cost, mu = trial, r2, J2, r2 @ r2, max(mu / 10, 1e-12)
            else:
                mu *= 10
                if mu > 1e8:
                    break
        return q, float(np.linalg.norm(r))

    def correct(self, q: np.ndarray, iterations: int = 8) -> tuple[np.ndarray, float, np.ndarray]:
        """Gauss-Newton on the passive joints from a predicted q near the manifold.
        Returns q, |r| and J there."""
        q = q.copy()
        for _ in range(iterations):
            r, J, _ = self.evaluate(q)
            if np.linalg.norm(r) < NEWTON_TOL:
                break
            q[self.passive] += self._passive_solve(J, -r)
        else:
            r, J, _ = self.evaluate(q)
        return q, float(np.linalg.norm(r)), J

    def projection(self, q: np.ndarray, J: np.ndarray | None = None) -> np.ndarray:
        """G = dq_tree/dq_actuated (nv x n_actuated): J G = 0, actuated rows = identity."""
        J = self.evaluate(q)[1] if J is None else J
        G = np.zeros((self.pm.nv, len(self.actuated)))
        G[self.actuated, np.arange(len(self.actuated))] = 1.0
        G[self.passive] = self._passive_solve(J, -J[:, self.actuated])
        return G

    def gamma(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The velocity-product part of qdd: J gamma = -J'v with gamma_actuated = 0."""
        _, J, bias = self.evaluate(q, v)
        out = np.zeros(self.pm.nv)
        out[self.passive] = self._passive_solve(J, -bias)
        return out

    # -- checks
    def check_nominal(self, q: np.ndarray, J: np.ndarray) -> None:
        """Raise MechanismError unless the actuated coordinates determine the motion at q."""
        rank_p, _ = self.passive_conditioning(J)
        n_p = len(self.passive)
        if rank_p < n_p:
            raise MechanismError(
                f"{self.name}: the actuated joints ({', '.join(self.model.mechanism.actuated)}) do not determine "
                f"the motion at the nominal configuration: the loop constraints fix only {rank_p} of the "
                f"{n_p} passive joint velocities (under-actuated, or a singular nominal configuration)")
        Js = self.scaled(J)
        full = rank(np.linalg.svd(Js, compute_uv=False))
        if full > rank_p:
            dof = self.pm.nv - full
            raise MechanismError(
                f"{self.name}: the actuated set over-determines the motion: {len(self.actuated)} actuated "
                f"joints but the closed mechanism has {dof} degree(s) of freedom at the nominal configuration")


# ---------------------------------------------------------------- sampling
def _close_with_restarts(loops: LoopConstraints, start: np.ndarray, hold_actuated: bool = True,
                         cols: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Close from `start` (moving the passive joints, every joint when not `hold_actuated`, or
    `cols`); if that stalls (q0 at a stationary point of |r|, e.g. a straight four-bar), retry
    from deterministic small perturbations of the free joints."""
    if cols is None:
        cols = loops.passive if hold_actuated else np.concatenate([loops.passive, loops.actuated])
    free = np.sort(cols)
    q, res = loops.close(start, cols=free)
    rng = np.random.default_rng(0)
    for size in (1e-3, 1e-2, 1e-1, 3e-1):
        if res <= RESIDUAL_TOL:
            break
        trial = start.copy()
        trial[free] += size * rng.standard_normal(len(free)) * loops.col_scale[free]
        q, res = min([(q, res), loops.close(trial, cols=free)], key=lambda t: t[1])
    return q, res


def nominal_configuration(loops: LoopConstraints) -> np.ndarray:
    """The loops closed from the file's q0 with the actuated joints held there: it picks the
    assembly mode. At another geometry (a re-drawn one) the nominal configuration is
    followed there from the file's geometry in small steps, so that it stays on that mode."""
    mech, geometry = loops.model.mechanism, loops.model.geometry
    if geometry == mech.geometry:
        return _nominal_at_file_geometry(loops)
    q = file_nominal(mech)[0]
    for t in np.linspace(0, 1, GEOMETRY_STEPS + 1)[1:]:
        step = {k: v + t * (geometry[k] - v) for k, v in mech.geometry.items()}
        at = loops if t == 1 else LoopConstraints(build_model(mech, step))
        q, res = at.close(q, hold_actuated=True)
        if res > RESIDUAL_TOL:
            raise MechanismError(f"{loops.name}: the nominal configuration cannot be followed from the file's "
                                 f"geometry to a re-drawn one (residual {res:.3g})")
    loops.check_nominal(q, loops.evaluate(q)[1])
    return q


def freed_nominal(mech: Mechanism) -> dict[str, float] | None:
    """The nominal configuration dimsym had to choose (each independent joint's value): when
    the loops do not close with the actuated joints at the rows' values and some of them have
    no q0 in the file (`closed_nominal`). None when the file's configuration stands."""
    if not mech.closures or all(mech.body(b).pinned for b in mech.actuated):
        return None
    model = build_model(replace(mech, base="fixed"))  # the joints close as on a fixed base
    q, freed = closed_nominal(LoopConstraints(model))
    if not freed:
        return None
    return {b: float(q[model.q_index(b)]) for b in mech.moving_joints if b not in mech.coupled}


def _nominal_at_file_geometry(loops: LoopConstraints) -> np.ndarray:
    return file_nominal(loops.model.mechanism, loops)[0]


_FILE_NOMINAL: dict[int, tuple[Mechanism, np.ndarray, tuple[str, ...]]] = {}
_FILE_NOMINAL_LOCK = threading.Lock()  # prefetch's worker threads fill it at once (a floating loop: each W a new mech)


def file_nominal(mech: Mechanism, loops: LoopConstraints | None = None) -> tuple[np.ndarray, tuple[str, ...]]:
    """closed_nominal at the file's geometry (`loops`, if given, must be at it), computed once
    per mechanism: every re-drawn geometry starts from it."""
    hit = _FILE_NOMINAL.get(id(mech))
    if hit is None or hit[0] is not mech:
        q, freed = closed_nominal(loops or LoopConstraints(build_model(mech)))
        with _FILE_NOMINAL_LOCK:
            if len(_FILE_NOMINAL) >= 16:
                _FILE_NOMINAL.pop(next(iter(_FILE_NOMINAL)))
            hit = _FILE_NOMINAL[id(mech)] = (mech, q, freed)  # holding mech keeps its id from being reused
    return hit[1].copy(), hit[2]


@lru_cache(maxsize=512)
def _cached_frame_matrix(frame: Frame) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(frame.transform())


def _frame_matrix(frame: Frame) -> sp.ImmutableMatrix:
    """A closure frame's transform as a symbolic matrix of the named constants, built once per
    frame (sympy takes longer to build it than pinocchio to use it at a geometry)."""
    return _cached_frame_matrix(frame)


def clear_caches() -> None:
    """Forget what the loops keep between geometries: the next geometry computes it afresh."""
    _FILE_NOMINAL.clear()
    _cached_frame_matrix.cache_clear()


def closed_nominal(loops: LoopConstraints) -> tuple[np.ndarray, tuple[str, ...]]:
    """The nominal configuration at the file's geometry and the actuated joints freed to reach it.

    Closes from q0 with the actuated joints held. When that fails and some actuated joints
    have no q0 in the file, those are freed too and the closed configuration nearest the
    rows' values is taken (the contract's rule for `q0`). Checks first that the loops close
    at all (every joint free) and that the actuated set determines the motion, so that each
    failure gets its own message."""
    mech = loops.model.mechanism
    start = loops.model.configuration()
    q, res = _close_with_restarts(loops, start, hold_actuated=True)
    if res <= RESIDUAL_TOL:
        loops.check_nominal(q, loops.evaluate(q)[1])
        return q, ()
    freed = tuple(b for b in mech.actuated if not mech.body(b).pinned)
    if freed:
        cols = np.sort(np.concatenate([loops.passive, [loops.model.q_index(b) for b in freed]])).astype(int)
        q, res = _nearest_closed(loops, start, cols)
        if res <= RESIDUAL_TOL:
            loops.check_nominal(q, loops.evaluate(q)[1])
            return q, freed
    q_free, res_free = _close_with_restarts(loops, start, hold_actuated=False)
    if res_free > RESIDUAL_TOL:
        raise MechanismError(
            f"{loops.name}: the loops cannot be closed at the nominal geometry (closest residual {res_free:.3g} "
            "with every joint free); check the lengths and the closure frames")
    loops.check_nominal(q_free, loops.evaluate(q_free)[1])
    held = ", ".join(f"{b} = {mech.body(b).q0:g}" for b in mech.actuated if b not in freed)
    raise MechanismError(
        f"{loops.name}: the loops cannot be closed at the nominal geometry with the actuated joints at their "
        f"q0 ({held}; closest residual {res:.3g}): that nominal configuration is outside the workspace")


def _nearest_closed(loops: LoopConstraints, target: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, float]:
    """The closed configuration nearest `target` (dimensionless joint coordinates, moving only
    `cols`) among those where the actuated joints determine the motion with a margin (passive
    conditioning >= FREED_CONDITIONING): a well-conditioned closed start, then a walk along the
    manifold (the distance gradient projected on the null space of J, corrected back) while
    the distance decreases and the margin holds."""
    q = _conditioned_start(loops, target, cols)
    if q is None:
        return target, math.inf
    scale, size = loops.col_scale[cols], STEP
    distance = np.linalg.norm((target - q)[cols] / scale)
    for _ in range(500):
        if size < 1e-9:
            break
        J = loops.scaled(loops.evaluate(q)[1])[:, cols]
        _, s, Vt = np.linalg.svd(J)
        null = Vt[rank(s):]
        step = null.T @ (null @ ((target - q)[cols] / scale))
        if np.linalg.norm(step) < 1e-12:
            break
        trial = q.copy()
        trial[cols] += step * min(1.0, size / np.abs(step).max()) * scale
        trial, res = loops.close(trial, iterations=30, cols=cols)
        trial = _wrapped(loops, trial, target)
        d_trial = np.linalg.norm((target - trial)[cols] / scale)
        if res <= RESIDUAL_TOL and d_trial < distance and _conditioning(loops, trial) >= FREED_CONDITIONING:
            q, distance, size = trial, d_trial, min(STEP, 2 * size)
        else:
            size /= 4
    return q, float(np.linalg.norm(loops.residual(q)))


def _wrapped(loops: LoopConstraints, q: np.ndarray, target: np.ndarray) -> np.ndarray:
    """q with each revolute joint turned by whole turns to within pi of the target."""
    revolute = np.ones(len(q), dtype=bool)
    revolute[loops.prismatic] = False
    out = q.copy()
    out[revolute] = target[revolute] + np.angle(np.exp(1j * (q[revolute] - target[revolute])))
    return out


def _conditioning(loops: LoopConstraints, q: np.ndarray) -> float:
    return loops.passive_conditioning(loops.evaluate(q)[1])[1]


def _conditioned_start(loops: LoopConstraints, target: np.ndarray, cols: np.ndarray) -> np.ndarray | None:
    """A closed configuration near `target` with the conditioning margin: closed from the
    target (or from deterministic perturbations of it), then, if it is too near a
    singularity, moved along the manifold up the conditioning until it has the margin."""
    rng, best = np.random.default_rng(0), (None, -1.0)
    for size in (0.0, 0.1, 0.1, 0.3, 0.3, 0.3, 1.0, 1.0, 1.0, 1.0):
        trial = target.copy()
        trial[cols] += size * rng.standard_normal(len(cols)) * loops.col_scale[cols]
        q, res = loops.close(trial, cols=cols)
        if res > RESIDUAL_TOL:
            continue
        q = _wrapped(loops, q, target)
        c = _conditioning(loops, q)
        if c >= FREED_CONDITIONING:
            return q
        best = max(best, (q, c), key=lambda t: t[1])
    return None if best[0] is None else _raise_conditioning(loops, best[0], cols)


def _raise_conditioning(loops: LoopConstraints, q: np.ndarray, cols: np.ndarray) -> np.ndarray | None:
    """Steps along the closed manifold up the passive conditioning (its gradient by finite
    differences on the tangent directions) until it reaches FREED_CONDITIONING; None if not."""
    scale, h = loops.col_scale[cols], 1e-5
    c = _conditioning(loops, q)
    for _ in range(200):
        if c >= FREED_CONDITIONING:
            return q
        J = loops.scaled(loops.evaluate(q)[1])[:, cols]
        _, s, Vt = np.linalg.svd(J)
        tangent = Vt[rank(s):]
        slopes = []
        for t in tangent:
            moved = q.copy()
            moved[cols] += h * t * scale
            moved, _ = loops.close(moved, iterations=30, cols=cols)
            slopes.append((_conditioning(loops, moved) - c) / h)
        step = np.array(slopes) @ tangent
        if not np.any(step):
            return None
        for size in (STEP, STEP / 4, STEP / 16):
            trial = q.copy()
            trial[cols] += size * step / np.abs(step).max() * scale
            trial, res = loops.close(trial, iterations=30, cols=cols)
            c_trial = _conditioning(loops, trial) if res <= RESIDUAL_TOL else -1.0
            if c_trial > c:
                q, c = trial, c_trial
                break
        else:
            return None
    return None


def continue_to(loops: LoopConstraints, q: np.ndarray, target: np.ndarray, floor: float) -> np.ndarray | None:
    """Walk the actuated joints from q to `target` in small steps (predictor G, corrector
    Newton); None when a step fails to converge or the path nears a singularity (where a
    branch change could happen)."""
    delta = target - q[loops.actuated]
    scale = loops.col_scale[loops.actuated]
    n = max(1, math.ceil(np.max(np.abs(delta) / scale) / STEP))
    J = loops.evaluate(q)[1]
    for _ in range(n):
        q = q + loops.projection(q, J) @ (delta / n)
        q_new, res, J = loops.correct(q)
        move = np.max(np.abs((q_new - q) / loops.col_scale))
        if res > RESIDUAL_TOL or move > STEP or loops.passive_conditioning(J)[1] < floor:
            return None
        q = q_new
    return q


def _draw_target(loops: LoopConstraints, q_nominal: np.ndarray, spread: float, rng) -> np.ndarray:
    scale = loops.col_scale[loops.actuated]
    return q_nominal[loops.actuated] + rng.uniform(-spread, spread, len(loops.actuated)) * scale


def closed_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """n random states of the closed mechanism on the nominal assembly mode: q closes the
    loops (|r| < 1e-10), qd = G qd_a, qdd = G qdd_a + gamma, qd_a and qdd_a ~ N(0, 1)."""
    loops = LoopConstraints(model)
    q0 = nominal_configuration(loops)
    floor = BRANCH_MARGIN * loops.passive_conditioning(loops.evaluate(q0)[1])[1]
    nv, na = loops.pm.nv, len(loops.actuated)
    Q, V, A, P = [], [], [], []
    spread, failures = SPREAD, 0
    while len(Q) < n:
        q = continue_to(loops, q0, _draw_target(loops, q0, spread, rng), floor)
        if q is None:
            failures += 1
            if failures % 20 == 0:
                spread /= 2
            if failures > 40 * max(n, 10):
                raise MechanismError(f"{model.mechanism.name}: cannot draw closed configurations near the "
                                     "nominal one (every path meets a singularity)")
            continue
        G = loops.projection(q)
        va, aa = rng.standard_normal(na), rng.standard_normal(na)
        v = G @ va
        a = G @ aa + loops.gamma(q, v)
        res = np.linalg.norm(loops.residual(q))
        if res >= RESIDUAL_TOL:
            raise MechanismError(f"{model.mechanism.name}: a sample left the constraint manifold ({res:.3g})")
        Q.append(q), V.append(v), A.append(a), P.append(G)
    return Samples(np.array(Q), np.array(V).reshape(n, nv), np.array(A).reshape(n, nv), np.array(P))
