"""The base regressor W_b(q, qd, qdd) with tau = W_b phi_b, and the map phi -> phi_b.

Orientation (base.py): W[:, dependent] = W[:, independent] @ beta and phi_b = phi1 + beta phi2,
so tau = W phi = W1 phi1 + W1 beta phi2 = W1 phi_b. Folding the weights in therefore leaves
exactly the independent (lead) columns: W_b = W[:, leads]. (The other orientation,
W1 + W2 beta^T, would be wrong.) The weights live in phi_b, which is computed from the
result's symbolic expressions at the geometry (`coefficient_matrix`, `base_values`).

Coordinates: the callable takes the coordinates of the actuated bodies, in the order of
`mechanism.actuated` (for an open chain: every moving joint, `coordinates`). For a closed
loop it closes the loop itself: each call follows the loop from the configuration of the
previous call (at first the nominal one, so the file's assembly mode) to the given actuated
position in small steps, then qd_tree = G qd_a and qdd_tree = G qdd_a + gamma, and returns
G^T W_tree[:, leads]. An open tree with couplings (q_B = k q_A + c) takes its free coordinates
and returns G^T W_tree[:, leads] with the constant G. A spherical joint (open trees only) is
pinocchio's JointModelSpherical: four numbers in q, its unit quaternion x y z w (the child
frame's orientation in the joint frame), and three in qd, qdd and the rows (the angular
velocity, acceleration and moment, in the child frame); q then has more entries than qd (each
body's `nq` and `dof`). A floating base (an open tree, with
couplings or not) puts the free-flyer first: q = (base position, base orientation as pinocchio's unit
quaternion x y z w, then the actuated joints), qd and qdd = (base linear and angular velocity
and acceleration in the base frame, as pinocchio's free-flyer, then the joints); the rows are
the base wrench (force, moment, in the base frame), then the joint torques (with couplings,
the free joints' coordinates and G^T W_tree rows, as on a fixed base). A floating base with
loops is refused (MechanismError). Quaternions are given of unit length (to QUATERNION_TOL).
Call it along a trajectory (samples in time order) so that consecutive
positions are near; `tree(q, v, a)` takes full tree states instead (they must close the loops).
"""
from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import sympy as sp

from ..errors import LoopsUnreachable, MechanismError
from .model import build_model

QUATERNION_TOL = 1e-6  # how far from 1 the length of a quaternion of q may be

if TYPE_CHECKING:
    from ..types import Result


def coefficient_matrix(result: Result, geometry: dict[str, float] | None = None) -> np.ndarray:
    """K (n_base x n_standard) with phi_b = K phi, the result's expressions at a geometry."""
    mech = result.mechanism
    geometry = dict(mech.geometry if geometry is None else geometry)
    subs = {sp.Symbol(n): v for n, v in geometry.items()}
    names = mech.parameter_names
    K = np.zeros((len(result.base_parameters), len(names)))
    for i, p in enumerate(result.base_parameters):
        for t in p.terms:
            weight = t.weight.subs(subs) if isinstance(t.weight, sp.Basic) else t.weight
            K[i, names.index(t.parameter)] += float(weight)
    return K


def base_values(result: Result, phi: np.ndarray, geometry: dict[str, float] | None = None) -> np.ndarray:
    """phi_b of standard parameters phi (in `mechanism.parameter_names` order)."""
    return coefficient_matrix(result, geometry) @ np.asarray(phi, dtype=float)


def minimum_norm_standard(result: Result, phi_b: np.ndarray, geometry: dict[str, float] | None = None) -> np.ndarray:
    """The standard-parameter vector of least norm realising phi_b: pinv(K) phi_b."""
    return np.linalg.pinv(coefficient_matrix(result, geometry)) @ np.asarray(phi_b, dtype=float)


class BaseRegressor:
    """tau = W_b(q, qd, qdd) @ phi_b at one geometry (see the module doc for the coordinates).

    What the generated Python regressor (dimsym.codegen) copies: `q_rows`, the rows of
    pinocchio's q of the coordinates; `inertial_map` (pinocchio's inertial parameters x the
    base parameters' inertial leads) and `inertial_columns`, the base columns they fill;
    `joint_columns`, (base column, velocity index, kind) of each friction or armature lead;
    `coupling`, G of an open tree's couplings (v_tree = G v_coordinates), None without.
    """

    def __init__(self, result: Result, geometry: dict[str, float] | None = None):
        self.result = result
        self.mechanism = mech = result.mechanism
        if mech.floating and mech.closures:
            raise MechanismError(f"{mech.name}: the base regressor does not yet take a floating base with "
                                 "closed loops (a floating open tree, with couplings or not, and fixed-base "
                                 "trees and loops it does)")
        self.model = build_model(mech, geometry)
        self.names = [p.name for p in result.base_parameters]
        self.coordinates = tuple(mech.actuated)
        self.closed = bool(mech.closures)
        self._data = self.model.pin_model.createData()
        self._rows = self.model.v_indices(self.coordinates)
        self.q_rows = self.model.q_indices(self.coordinates)
        pm = self.model.pin_model
        self._quaternions = [pm.joints[j].idx_q + (3 if pm.joints[j].nq == 7 else 0) for j in range(1, pm.njoints)
                             if pm.joints[j].nq in (4, 7)]  # where each unit quaternion of q starts
        self._select_columns([mech.parameter_names.index(p.lead) for p in result.base_parameters])
        self._q_last: np.ndarray | None = None
        self.coupling: np.ndarray | None = None
        if mech.couplings and not self.closed:  # v_tree = G v_coordinates, G constant; rows G^T W_tree
            free = list(self.model.free_velocities)
            base = list(range(6)) if mech.floating else []  # a free-flyer's six are free coordinates too
            self.coupling = self.model.coupling_matrix()[:, base + [free.index(k) for k in self._rows]]

    def _select_columns(self, leads: list[int]) -> None:
        """Pinocchio's regressor times these columns of the parameter map, plus the joint columns."""
        P = self.model.parameter_map
        n_inertial = P.shape[1]
        inertial = [k for k in leads if k < n_inertial]
        self.inertial_map = P[:, inertial]
        self.inertial_columns = np.array([leads.index(k) for k in inertial], dtype=int)
        kinds, bodies = self.mechanism.joint_parameter_kinds, self.mechanism.joint_parameter_bodies
        # (base column, joint index in v, signal kind) for each lead that is IA, FV or FC
        self.joint_columns = [(leads.index(k), self.model.v_index(bodies[(k - n_inertial) // len(kinds)]),
                        kinds[(k - n_inertial) % len(kinds)]) for k in leads if k >= n_inertial]
        self.n_base = len(leads)

    def tree(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """W_b of a tree state (nv x n_base), before any projection on the actuated coordinates."""
        pm = self.model.pin_model
        Y = pin.computeJointTorqueRegressor(pm, self._data, q, v, a).reshape(pm.nv, -1)
        out = np.zeros((pm.nv, self.n_base))
        out[:, self.inertial_columns] = Y @ self.inertial_map
        signal = {"IA": a, "FV": v, "FC": np.sign(v), "FO": np.ones_like(v)}
        for col, k, kind in self.joint_columns:
            out[k, col] = signal[kind][k]
        return out

    def trees(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """`tree` of N tree states given as rows, (N, nv, n_base), in one matrix product (the
        excitation design evaluates W at thousands of states an iteration)."""
        pm = self.model.pin_model
        Y = np.empty((len(q), pm.nv, 10 * (pm.njoints - 1)))
        for k in range(len(q)):  # pinocchio returns its own buffer: copied at once
            Y[k] = pin.computeJointTorqueRegressor(pm, self._data, q[k], v[k], a[k])
        out = np.zeros((len(q), pm.nv, self.n_base))
        out[:, :, self.inertial_columns] = Y @ self.inertial_map
        signal = {"IA": a, "FV": v, "FC": np.sign(v)}
        for col, k, kind in self.joint_columns:
            out[:, k, col] = signal[kind][:, k]
        return out

    def __call__(self, q, qd, qdd) -> np.ndarray:
        """W_b at the actuated coordinates: (n_act x n_base) for one state, (N, n_act, n_base)
        for N states given as rows (taken in order: loops are followed from one to the next)."""
        q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
        if q.ndim == 2:
            return np.stack([self(q[k], qd[k], qdd[k]) for k in range(len(q))])
        if self.mechanism.floating:
            return self._floating(q, qd, qdd)
        if self.closed:
            qt, G, vt, at = self.close(q, qd, qdd)
            return G.T @ self.tree(qt, vt, at)
        if (q.shape, qd.shape, qdd.shape) != ((len(self.q_rows),), (len(self._rows),), (len(self._rows),)):
            raise ValueError(f"expected q of {len(self.q_rows)} and qd, qdd of {len(self._rows)} (the coordinates "
                             f"{', '.join(self.coordinates)}; a spherical joint's q is a unit quaternion x y z w); "
                             f"got {q.size}, {qd.size}, {qdd.size}")
        qt = pin.neutral(self.model.pin_model)
        qt[self.q_rows] = q
        self._check_unit(qt)
        if not self.mechanism.couplings:
            vt, at = np.zeros(self.model.pin_model.nv), np.zeros(self.model.pin_model.nv)
            vt[self._rows], at[self._rows] = qd, qdd
            return self.tree(qt, vt, at)[self._rows]
        G = self.coupling  # an open tree with couplings: q_B = k q_A + c
        assert G is not None
        return G.T @ self.tree(self.model.couple(qt), G @ qd, G @ qdd)

    def _check_unit(self, qt: np.ndarray) -> None:
        """ValueError for a quaternion of q off unit length by more than QUATERNION_TOL."""
        for k in self._quaternions:
            norm = float(np.linalg.norm(qt[k:k + 4]))
            if abs(norm - 1) > QUATERNION_TOL:
                raise ValueError(f"expected unit quaternions (x y z w) in q; got one of length {norm:.6g}")

    def _floating(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """W_b of a floating open tree: the free-flyer's 7 + 6 + 6 coordinates first (module doc)."""
        nq, nv = len(self.q_rows), len(self._rows)
        if (q.shape, qd.shape, qdd.shape) != ((7 + nq,), (6 + nv,), (6 + nv,)):
            raise ValueError(f"a floating base takes q of {7 + nq} (base position, unit quaternion x y z w, "
                             f"the joints' {nq}) and qd, qdd of {6 + nv} (base twist, the joints' {nv}); got "
                             f"{q.size}, {qd.size}, {qdd.size}")
        pm = self.model.pin_model
        qt = pin.neutral(pm)
        qt[:7], qt[self.q_rows] = q[:7], q[7:]
        self._check_unit(qt)
        if self.mechanism.couplings:  # the coupled joints follow their masters; rows G^T W_tree
            G = self.coupling
            assert G is not None
            return G.T @ self.tree(self.model.couple(qt), G @ qd, G @ qdd)
        vt, at = np.zeros(pm.nv), np.zeros(pm.nv)
        for full, given in ((vt, qd), (at, qdd)):
            full[:6], full[self._rows] = given[:6], given[6:]
        return self.tree(qt, vt, at)[np.r_[0:6, self._rows]]

    def close(self, q_a: np.ndarray, qd_a: np.ndarray, qdd_a: np.ndarray):
        """The closed tree state at actuated (q, qd, qdd): (q_tree, G, qd_tree, qdd_tree)."""
        from .loops import continue_to
        loops = self._loops
        target = np.asarray(q_a, dtype=float)
        qt = None if self._q_last is None else continue_to(loops, self._q_last, target, self._floor)
        if qt is None:  # the first call, or a jump from the previous sample: from the nominal configuration
            qt = continue_to(loops, self._q_nominal, target, self._floor)
        if qt is None:
            position = np.round(q_a, 6).tolist()
            raise LoopsUnreachable(f"{self.mechanism.name}: the loops cannot be followed to the actuated position "
                                   f"{position} (a singularity on the way, or a jump from the previous sample; "
                                   "give samples in time order)", position)
        self._q_last = qt
        G = loops.projection(qt)
        vt = G @ qd_a
        return qt, G, vt, G @ qdd_a + loops.gamma(qt, vt)

    @cached_property
    def _loops(self):
        from .loops import LoopConstraints
        return LoopConstraints(self.model)

    @cached_property
    def _q_nominal(self) -> np.ndarray:
        from .loops import nominal_configuration
        return nominal_configuration(self._loops)

    @cached_property
    def _floor(self) -> float:
        from .loops import BRANCH_MARGIN
        return BRANCH_MARGIN * self._loops.passive_conditioning(self._loops.evaluate(self._q_nominal)[1])[1]


def base_regressor(result: Result, geometry: dict[str, float] | None = None) -> BaseRegressor:
    """The base regressor of a result: `W_b(q, qd, qdd) @ phi_b == tau` (see the module doc)."""
    return BaseRegressor(result, geometry)
