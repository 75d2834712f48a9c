"""Stage 2: a `Mechanism` at a geometry -> a pinocchio model and the parameter map.

The contract's inertial parameters of a body are about the origin of the body's own
frame. Pinocchio's are about the frame of the joint that carries the body. They
differ for standard DH (the body frame sits at the distal end of the link) and for
bodies welded to a parent by a `fixed` joint (carried by the parent's joint), so
the model keeps the linear map `phi_pin = P @ phi_contract`.
"""
from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache, cached_property, lru_cache

import numpy as np
import pinocchio as pin
import sympy as sp

from ..io.expressions import numeric_function
from ..io.mechanism import Mechanism, characteristic_length


@dataclass
class Model:
    """A pinocchio model of the tree (closures are not joints here) at one geometry."""

    mechanism: Mechanism
    geometry: dict[str, float]
    pin_model: pin.Model
    joint_id: dict[str, int]  # body -> pinocchio joint that carries it (0: the base)
    body_in_joint: dict[str, np.ndarray]  # body -> 4x4 body frame in that joint's frame
    parameter_map: np.ndarray  # (10 * njoints, n_inertial): pinocchio parameters from the contract's
    column_joint: np.ndarray  # for each column of it, the joint block (index - 1) its body is on; -1: none

    def in_contract_columns(self, Y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Y @ parameter_map (rows of pinocchio parameters to the contract's columns), through
        the map's few non-zeros per column (one for a body on its own joint, ten for a welded
        one), where a dense product would multiply mostly zeros at every sample.
        `out`: where to write it (a block of W's rows)."""
        rows, values = self._sparse_map
        if not rows.size:
            product = Y @ self.parameter_map
            if out is None:
                return product
            out[...] = product
            return out
        out = np.empty((len(Y), len(rows))) if out is None else out
        np.take(Y, rows[:, 0], axis=1, out=out, mode="clip")  # take: a third of the time of Y[:, rows[:, 0]];
        out *= values[:, 0]  # clip (the rows are valid) writes into out directly, raise would buffer it
        term = np.empty_like(out) if rows.shape[1] > 1 else None
        for k in range(1, rows.shape[1]):
            np.take(Y, rows[:, k], axis=1, out=term, mode="clip")
            term *= values[:, k]
            out += term
        return out

    @cached_property
    def _sparse_map(self) -> tuple[np.ndarray, np.ndarray]:
        """For each column of parameter_map, the rows of its non-zeros (padded) and their values,
        read in the 10 rows of the joint that carries the column's body (column_joint)."""
        P, joint = self.parameter_map, self.column_joint
        moving = joint >= 0
        rows = np.where(moving[:, None], 10 * joint[:, None] + np.arange(10), 0)
        values = np.where(moving[:, None], P[rows, np.arange(P.shape[1])[:, None]], 0.0)
        order = np.argsort(values == 0, axis=1, kind="stable")  # the non-zeros first, in row order
        k = int((values != 0).sum(axis=1).max(initial=0))
        return np.take_along_axis(rows, order, 1)[:, :k], np.take_along_axis(values, order, 1)[:, :k]

    @property
    def characteristic_length(self) -> float:
        """The characteristic length at this model's geometry."""
        return characteristic_length(self.geometry[n] for n in self.mechanism.lengths)

    def q_index(self, body: str) -> int:
        """Index of a moving body's joint variable in q."""
        return self.pin_model.joints[self.joint_id[body]].idx_q

    def v_index(self, body: str) -> int:
        """Index of a moving body's joint velocity in v (q_index less 1 on a floating base)."""
        return self.pin_model.joints[self.joint_id[body]].idx_v

    def q_indices(self, bodies) -> np.ndarray:
        """The indices in q of the joints of these moving bodies, in order (a spherical joint's
        unit quaternion x y z w is four)."""
        joints = [self.pin_model.joints[self.joint_id[b]] for b in bodies]
        return np.array([j.idx_q + k for j in joints for k in range(j.nq)], dtype=int)

    def v_indices(self, bodies) -> np.ndarray:
        """The indices in v of the joints of these moving bodies, in order (a spherical joint's
        angular velocity is three)."""
        joints = [self.pin_model.joints[self.joint_id[b]] for b in bodies]
        return np.array([j.idx_v + k for j in joints for k in range(j.nv)], dtype=int)

    @property
    def free_velocities(self) -> np.ndarray:
        """Indices in v of the independent coordinates of the tree: the free-flyer's six and
        every joint that no coupling drives."""
        coupled = {self.v_index(b) for b in self.mechanism.coupled}
        return np.array([i for i in range(self.pin_model.nv) if i not in coupled], dtype=int)

    def coupling_matrix(self) -> np.ndarray:
        """G = dv/dv_free (nv x len(free_velocities)), constant: identity on the free
        coordinates, q_B = k q_A + c followed down chains of couplings."""
        nv, free = self.pin_model.nv, self.free_velocities
        G = np.zeros((nv, len(free)))
        G[free, np.arange(len(free))] = 1.0
        for body, master, ratio, _ in self.resolved_couplings:
            G[self.v_index(body)] = ratio * G[self.v_index(master)]
        return G

    def couple(self, q: np.ndarray) -> np.ndarray:
        """q (one configuration, or one a row) with every coupled joint set from its master
        (masters first)."""
        q = np.array(q, dtype=float)
        for body, master, ratio, offset in self.resolved_couplings:
            q[..., self.q_index(body)] = ratio * q[..., self.q_index(master)] + offset
        return q

    @cached_property
    def resolved_couplings(self) -> list[tuple[str, str, float, float]]:
        """(body, master, ratio, offset) at this geometry, each master before the bodies it drives."""
        pending = {c.body: c for c in self.mechanism.couplings}
        out = []
        while pending:  # the parser refused cycles
            body = next(b for b, c in pending.items() if c.master not in pending)
            c = pending.pop(body)
            out.append((body, c.master, self._value(c.ratio), self._value(c.offset)))
        return out

    def _value(self, expr: sp.Expr) -> float:
        """A constant expression of the named constants at this geometry (a bare number,
        as most couplings are, without substitution: models are built for every re-draw)."""
        if not expr.free_symbols:
            return float(expr)
        return float(expr.subs({s: self.geometry[s.name] for s in expr.free_symbols}))

    def frame_in_joint(self, body: str, local: np.ndarray) -> tuple[int, pin.SE3]:
        """The joint carrying `body` and a frame given in body coordinates, placed in that joint."""
        if body == "base":
            return 0, _se3(local)
        return self.joint_id[body], _se3(self.body_in_joint[body] @ local)

    def configuration(self, q_by_body: dict[str, float] | None = None) -> np.ndarray:
        """A tree configuration vector from per-body joint values (default: each body's q0)."""
        q = pin.neutral(self.pin_model)
        for b in self.mechanism.bodies:
            if b.joint != "fixed":
                q[self.q_indices([b.name])] = (q_by_body or {}).get(b.name, b.q0)
        return self.couple(q)


@cache
def _lambdified(matrix: sp.ImmutableMatrix, names: tuple[str, ...]):
    return numeric_function([sp.Symbol(n) for n in names], matrix)


def evaluate(matrix: sp.ImmutableMatrix, geometry: dict[str, float]) -> np.ndarray:
    """A symbolic matrix of the named constants, evaluated at a geometry."""
    names = tuple(geometry)
    return np.asarray(_lambdified(matrix, names)(*(geometry[n] for n in names)), dtype=float)


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def transfer(T: np.ndarray, J: np.ndarray, h: np.ndarray, m: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Inertia about the origin, first moment and mass of a body, re-expressed in a frame
    in which the body's frame is T: J' = R J R^T - [p][Rh] - [Rh][p] - m [p]^2."""
    R, p = T[:3, :3], T[:3, 3]
    Rh, P = R @ h, _skew(p)
    return R @ J @ R.T - P @ _skew(Rh) - _skew(Rh) @ P - m * P @ P, Rh + m * p, m


_INERTIA_ENTRIES = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))  # XX XY XZ YY YZ ZZ
_PIN_INERTIA = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))  # Ixx Ixy Iyy Ixz Iyz Izz


def _inertial_map(T: np.ndarray) -> np.ndarray:
    """_body_map of T, computed once per distinct transform (most bodies sit at their joint's
    frame, or at one of a few frames; the map is built at every re-drawn geometry)."""
    return _body_map(np.ascontiguousarray(T, dtype=float).tobytes())


@lru_cache(maxsize=4096)
def _body_map(T_bytes: bytes) -> np.ndarray:
    T = np.frombuffer(T_bytes).reshape(4, 4)
    out = _transfer_map(T)
    out.flags.writeable = False
    return out


def _transfer_map(T: np.ndarray) -> np.ndarray:
    """10x10 map from a body's [XX XY XZ YY YZ ZZ MX MY MZ M] to pinocchio's
    [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] in the frame where the body frame is T:
    `transfer` applied to each unit parameter, written out (R E R^T for the inertias,
    -([p][R e] + [R e][p]) for the first moments, -m [p]^2 and p for the mass)."""
    R, p = T[:3, :3], T[:3, 3]
    P = _skew(p)
    J = np.empty((10, 3, 3))  # J' of each unit parameter
    for k, (r, c) in enumerate(_INERTIA_ENTRIES):
        J[k] = np.outer(R[:, r], R[:, c])
        if r != c:
            J[k] += J[k].T
    for i in range(3):
        S = _skew(R[:, i])
        J[6 + i] = -(P @ S + S @ P)
    J[9] = -P @ P
    out = np.zeros((10, 10))
    out[0, 9] = 1.0
    out[1:4, 6:9], out[1:4, 9] = R, p
    out[4:, :] = np.array([J[:, r, c] for r, c in _PIN_INERTIA])
    return out


_ALIGNED = {"revolute": (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ),
            "prismatic": (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ)}


def joint_model(kind: str, axis: tuple[float, float, float]):
    """Pinocchio's joint for a revolute or prismatic joint about (along) a unit axis: the
    aligned models for +x, +y, +z, the unaligned ones for any other direction (as
    pinocchio's own URDF reader chooses); `JointModelSpherical` for a spherical one (three
    rotations about one point, no axis). One object per kind and axis, shared: addJoint
    copies it (a model is built at every re-drawn geometry)."""
    return _joint_model(kind, tuple(float(c) for c in axis))


@lru_cache(maxsize=1024)
def _joint_model(kind: str, axis: tuple[float, float, float]):
    if kind == "spherical":
        return pin.JointModelSpherical()
    k = next((k for k, unit in enumerate(np.eye(3)) if np.array_equal(np.asarray(axis), unit)), None)
    if k is not None:
        return _ALIGNED[kind][k]()
    unaligned = pin.JointModelRevoluteUnaligned if kind == "revolute" else pin.JointModelPrismaticUnaligned
    return unaligned(np.asarray(axis, dtype=float))


@lru_cache(maxsize=64)
def _lambdified_rows(matrices: tuple[sp.ImmutableMatrix, ...], names: tuple[str, ...]) -> tuple[Callable, np.ndarray]:
    """One generated function of the distinct entries of the matrices, and where each entry of
    them, in order, is among its values: tiago_dual's 3 232 entries are 19 distinct numbers and
    153 expressions of the named constants, generated 4x faster than the matrices whole (the
    same code for each entry, so the same values to the bit)."""
    entries = [e for m in matrices for e in m]
    distinct = list(dict.fromkeys(entries))
    position = {e: k for k, e in enumerate(distinct)}
    return (numeric_function([sp.Symbol(n) for n in names], distinct),
            np.array([position[e] for e in entries], dtype=np.int64))


def row_transforms(mech: Mechanism, geometry: dict[str, float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(placement, offset) of every body at a geometry, from one generated function (a model is
    built at every re-drawn geometry: evaluating 2 matrices a body one by one cost more than
    the rest of the model). Where an expression is undefined there, its entries are NaN, without
    a warning: the W of that geometry is refused (base.beta_split_holds, or the parameters
    with no effect change)."""
    names = tuple(geometry)
    matrices = tuple(m for b in mech.bodies for m in (b.placement, b.offset))
    function, index = _lambdified_rows(matrices, names)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):  # sqrt(L1 - L2) where L2 > L1: NaN, and
        values = np.array(function(*(geometry[n] for n in names)), dtype=float)[index]  # the geometry is refused
    arrays = values.reshape(len(matrices), 4, 4)  # homogeneous transforms, each
    return list(zip(arrays[0::2], arrays[1::2], strict=True))


def build_model(mech: Mechanism, geometry: dict[str, float] | None = None) -> Model:
    """The pinocchio tree of `mech` at `geometry` (default: the nominal one)."""
    geometry = dict(mech.geometry if geometry is None else geometry)
    model = pin.Model()
    model.gravity = pin.Motion(np.array(mech.gravity), np.zeros(3))
    joint_id = {"base": model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "floating_base")
                if mech.floating else 0}
    body_in_joint = {"base": np.eye(4)}
    transforms = row_transforms(mech, geometry)
    for b, (placement, offset) in zip(mech.bodies, transforms):
        to_joint = body_in_joint[b.parent] @ placement
        if b.joint == "fixed":
            joint_id[b.name] = joint_id[b.parent]
            body_in_joint[b.name] = to_joint @ offset
        else:
            joint_id[b.name] = model.addJoint(joint_id[b.parent], joint_model(b.joint, b.axis), _se3(to_joint), b.name)
            body_in_joint[b.name] = offset
        model.addFrame(pin.Frame(b.name, joint_id[b.name], _se3(body_in_joint[b.name]), pin.FrameType.OP_FRAME))
    massive = [b for b in mech.bodies if not b.massless]
    P = np.zeros((10 * (model.njoints - 1), 10 * len(massive)))
    column_joint = np.full(10 * len(massive), -1)
    for k, b in enumerate(massive):
        j = joint_id[b.name]
        if j > 0:  # a body welded to a fixed base moves nothing
            P[10 * (j - 1):10 * j, 10 * k:10 * k + 10] = _inertial_map(body_in_joint[b.name])
            column_joint[10 * k:10 * k + 10] = j - 1
    del joint_id["base"], body_in_joint["base"]
    return Model(mech, geometry, model, joint_id, body_in_joint, P, column_joint)



class Workspace:
    """pinocchio's Data for the models of one tree, shared by the W of an analysis, one W at
    a time: a re-drawn geometry moves placements only, the slot form of a mechanism has its
    tree, and pinocchio holds the GIL as it builds W (the threads that prefetch W gain by
    their QRs, which run beside it). A Data holds tensors of nv^3 second derivatives (35 MiB
    of tiago_dual's): one a thread was three."""

    def __init__(self, mech: Mechanism):
        self.mech, self.lock = mech, threading.Lock()
        self._data = None

    @contextmanager
    def data(self) -> Iterator:
        """The Data, held by this thread until the block ends (made when first asked)."""
        with self.lock:
            if self._data is None:
                self._data = build_model(self.mech).pin_model.createData()
            yield self._data


@dataclass
class Samples:
    """States of the tree, stacked: one row of q, v, a per sample. For closed loops,
    `projection[k]` is G = dq_tree/dq_actuated at sample k (None for open chains)."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    projection: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.q)
