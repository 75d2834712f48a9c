"""MuJoCo as the engine of `dimsym check --physics`: `mj_inverse` on a copy of the file's model.

Joint damping, armature, friction loss, springs, gravity compensation, fluid forces and every
constraint are switched off in the copy (they are not inertial parameters); the engine's
regressor comes from setting each moving body's inertial to random physical ones. The
coordinates and the free joint's conventions are in physics.py's doc.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..io.convert import mujoco_quaternion
from ..io.mechanism import Mechanism
from ..io.mjcf import BALL, FREE
from .engines import (
    BODY_SIZE,
    State,
    base_wrench,
    body_weights,
    coordinate_labels,
    in_frame,
    inertia_at_origin,
    joint_rows,
    no_mapping,
    parameter_vector,
    principal_form,
    quaternion_matrix,
    random_physical,
    root_motion,
    root_transform,
)


@dataclass
class MujocoState:
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    J: np.ndarray | None  # the equality constraints' Jacobian there (None: no constraint)


class MujocoEngine:
    """The MJCF file's own dynamics: `mj_inverse` on a copy of MuJoCo's compiled model with every
    force that is not inertial switched off (module doc); coordinates mapped by body name."""

    name = "MuJoCo mj_inverse"

    def __init__(self, path: str, mech: Mechanism):
        import mujoco

        from ..io.mjcf import ModelNames
        from ..io.mjcf_files import compile_model
        self.mujoco, self.path, self.mech = mujoco, path, mech
        self.m = m = _floating(compile_model(path), path, mech)
        self.mi, self.mc = self._inverse_model(), self._constraint_model()
        self.di, self.dc = mujoco.MjData(self.mi), mujoco.MjData(self.mc)
        # the rows' names of the bodies (the format's naming; a wrong pairing shows in the torques)
        model_names = ModelNames(m, mujoco)
        self.names, self.joint_names = dict(enumerate(model_names.body)), [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or model_names.joint[j] for j in range(m.njnt)]
        del self.names[0]
        self.parent = [int(p) for p in m.body_parentid]
        self.joint_of = self._coordinates()
        self.labels = coordinate_labels(mech, {r: self._joint_name(j) for r, j in self.joint_of.items()})
        self.moving = [b for b in range(1, m.nbody) if int(m.body_weldid[b]) != 0]
        self.n_columns, self.n_rows = 10 * len(self.moving), len(self.labels)
        self.closed = bool(self.passive.size) and bool(mech.closures)

    def _joint_name(self, j: int) -> str:
        """The file's name of joint j, or the importer's for an unnamed one (`hand_ball`)."""
        return self.joint_names[j]

    def _inverse_model(self):
        """A copy for mj_inverse: no damping, armature, friction loss, springs, gravity
        compensation, fluid forces or constraints; inertias read from the body fields."""
        mujoco, mi = self.mujoco, _copy(self.m)
        for name in ("dof_damping", "dof_armature", "dof_frictionloss", "jnt_stiffness", "tendon_stiffness",
                     "tendon_damping", "tendon_frictionloss", "tendon_armature", "body_gravcomp"):
            if hasattr(mi, name):
                getattr(mi, name)[:] = 0
        mi.opt.density, mi.opt.viscosity, mi.opt.wind[:] = 0.0, 0.0, 0.0
        mi.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
                                   | mujoco.mjtDisableBit.mjDSBL_DAMPER | mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        mi.body_sameframe[:] = 0  # else body_ipos/body_iquat of such bodies are ignored
        mi.body_simple[:] = 0
        mi.dof_simplenum[:] = 0
        return mi

    def _constraint_model(self):
        """A copy whose only constraint rows are the equalities, with a dense Jacobian."""
        mujoco, mc = self.mujoco, _copy(self.m)
        mc.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
                                   | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
        mc.opt.jacobian = int(mujoco.mjtJacobian.mjJAC_DENSE)
        return mc

    def _coordinates(self) -> dict[str, int]:
        """dimsym's coordinate rows -> MuJoCo joints, and the free joint; sets the dof selection
        S (the free joint's six, then the coordinates) and the passive dofs."""
        m, mech, path = self.m, self.mech, self.path
        kinds = [int(t) for t in m.jnt_type]
        free = [j for j in range(m.njnt) if kinds[j] == FREE]
        self.free_joint = None
        if mech.floating:
            if len(free) != 1 or self.parent[int(m.jnt_bodyid[free[0]])] != 0:
                raise no_mapping(path, "a floating base is checked against MuJoCo where the file has one free "
                                       f"joint on a root body; it has {len(free)}")
            self.free_joint, root = free[0], int(m.jnt_bodyid[free[0]])
            self.T = root_transform(mech, self.names[root])
        elif free:
            raise no_mapping(path, "the file has a free joint but the result's mechanism has a fixed base")
        rows = {b.name for b in mech.bodies}
        row_joint = {}
        for b in range(1, m.nbody):
            joints = [j for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]) if kinds[j] != FREE]
            if not joints:
                continue
            if self.names[b] not in rows:
                raise no_mapping(path, f"body {self.names[b]!r} (with joints) has no row in the mechanism")
            stop, a = {"base"}, self.parent[b]
            while a > 0:
                stop.add(self.names[a])
                a = self.parent[a]
            found = joint_rows(mech, self.names[b], stop)
            if len(found) != len(joints):
                raise no_mapping(path, f"body {self.names[b]!r} has {len(joints)} joints in the file and "
                                       f"{len(found)} moving rows in the mechanism (a ball read as three hinge "
                                       "rows, in a model with loops, is not checked)")
            for r, j in zip(found, joints, strict=True):
                if (kinds[j] == BALL) != (mech.body(r).joint == "spherical"):
                    raise no_mapping(path, f"joint {self._joint_name(j)!r} of the file is a "
                                           f"{'ball' if kinds[j] == BALL else 'one-variable'} joint, its row "
                                           f"{r!r} a {mech.body(r).joint} one")
                row_joint[r] = j
        missing = [r for r in mech.actuated if r not in row_joint]
        if missing:
            raise no_mapping(path, f"the coordinate {missing[0]!r} is no joint of the file")
        self.part = {r: row_joint[r] for r in mech.actuated}  # row -> its MuJoCo joint
        base = list(range(int(m.jnt_dofadr[self.free_joint]), int(m.jnt_dofadr[self.free_joint]) + 6)) \
            if self.free_joint is not None else []
        self.S = np.array(base + [int(m.jnt_dofadr[j]) + k for j in self.part.values()
                                  for k in range(3 if kinds[j] == BALL else 1)], dtype=int)
        self.passive = np.array([d for d in range(m.nv) if d not in set(self.S)], dtype=int)
        if any(kinds[int(m.dof_jntid[d])] == BALL for d in self.passive):
            raise no_mapping(path, "a passive ball joint (in a loop or coupled) is not checked against MuJoCo")
        self.passive_qpos = np.array([int(m.jnt_qposadr[int(m.dof_jntid[d])]) for d in self.passive], dtype=int)
        if self.passive.size and not m.neq:
            raise no_mapping(path, "joints that are no coordinate and no equality constraint drives")
        return dict(self.part)

    # states

    def _start(self) -> np.ndarray:
        return (self.m.key_qpos[0] if self.m.nkey else self.m.qpos0).copy()

    def states(self, states: list[State]) -> list[MujocoState]:
        """MuJoCo's qpos, qvel, qacc of each state, the passive joints closed by the equality
        constraints (from the previous state)."""
        out, qpos = [], self._start()
        for s in states:
            qpos, qvel, qacc = self._set(s, qpos)
            J = None
            if self.passive.size:
                qpos, qvel, qacc, J = self._close(qpos, qvel, qacc)
            out.append(MujocoState(qpos.copy(), qvel, qacc, J))
        return out

    def _set(self, s: State, previous: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The coordinates of a state written into MuJoCo's vectors (free joint converted)."""
        m, qpos = self.m, previous.copy()
        qvel, qacc = np.zeros(m.nv), np.zeros(m.nv)
        k = 0
        if self.free_joint is not None:
            X, v, a = root_motion(s, self.T)
            adr, dof = int(m.jnt_qposadr[self.free_joint]), int(m.jnt_dofadr[self.free_joint])
            qpos[adr:adr + 7] = np.r_[X.translation, mujoco_quaternion(pin.SE3ToXYZQUAT(X)[3:])]
            R = X.rotation
            qvel[dof:dof + 6] = np.r_[R @ v.linear, v.angular]
            qacc[dof:dof + 6] = np.r_[R @ (a.linear + np.cross(v.angular, v.linear)), a.angular]
            k = 7
        i, iv = k, 6 if self.free_joint is not None else 0  # where each joint's q, qd are in the state
        for r in self.mech.actuated:
            j = self.part[r]
            adr, dof = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
            if int(m.jnt_type[j]) == BALL:  # MuJoCo's w x y z; its qvel, qacc are pinocchio's
                qpos[adr:adr + 4] = mujoco_quaternion(s.q[i:i + 4])
                qvel[dof:dof + 3], qacc[dof:dof + 3] = s.qd[iv:iv + 3], s.qdd[iv:iv + 3]
                i, iv = i + 4, iv + 3
            else:
                qpos[adr] = m.qpos0[adr] + s.q[i]
                qvel[dof], qacc[dof] = s.qd[iv], s.qdd[iv]
                i, iv = i + 1, iv + 1
        return qpos, qvel, qacc

    def _equalities(self, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's equality residuals and their Jacobian (rows) at qpos."""
        mujoco, mc, dc = self.mujoco, self.mc, self.dc
        dc.qpos[:] = qpos
        mujoco.mj_fwdPosition(mc, dc)
        rows = np.flatnonzero(dc.efc_type[:dc.nefc] == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
        J = np.array(dc.efc_J[:dc.nefc * mc.nv]).reshape(dc.nefc, mc.nv)[rows]
        return np.array(dc.efc_pos[rows]), J

    def _close(self, qpos, qvel, qacc):
        """Newton steps on the passive joints until the equalities hold (to 1e-12), then the
        passive velocities and accelerations that keep them (J qvel = 0, J qacc = -Jdot qvel,
        Jdot qvel by central differences along qvel)."""
        P, Pq = self.passive, self.passive_qpos
        r, J = self._equalities(qpos)
        for _ in range(60):
            if np.abs(r).max(initial=0.0) < 1e-12:
                break
            step = np.linalg.lstsq(J[:, P], -r, rcond=None)[0]
            for _ in range(20):  # halved until the residual decreases (a step across a near-singular pose)
                trial = qpos.copy()
                trial[Pq] += step
                r2, J2 = self._equalities(trial)
                if np.linalg.norm(r2) < np.linalg.norm(r):
                    break
                step /= 2
            qpos, r, J = trial, r2, J2
        else:
            raise no_mapping(self.path, f"the equality constraints do not close (residual {np.abs(r).max():.1e}) "
                                        "at a state of the check")
        A = np.delete(np.arange(self.m.nv), P)
        qvel[P] = np.linalg.lstsq(J[:, P], -J[:, A] @ qvel[A], rcond=None)[0]
        eps, Jv = 1e-5, []
        for sign in (1, -1):
            q = qpos.copy()
            self.mujoco.mj_integratePos(self.mc, q, qvel, sign * eps)
            Jv.append(self._equalities(q)[1] @ qvel)
        Jdot_v = (Jv[0] - Jv[1]) / (2 * eps)
        qacc[P] = np.linalg.lstsq(J[:, P], -Jdot_v - J[:, A] @ qacc[A], rcond=None)[0]
        return qpos, qvel, qacc, J

    # torques, parameters, regressor

    def torques(self, e: MujocoState) -> np.ndarray:
        """qfrc_inverse projected on the coordinates (the module doc), free joint as dimsym's."""
        mujoco, di = self.mujoco, self.di
        di.qpos[:], di.qvel[:], di.qacc[:] = e.qpos, e.qvel, e.qacc
        mujoco.mj_inverse(self.mi, di)
        tau = np.array(di.qfrc_inverse)
        if e.J is not None:
            A = np.zeros((self.m.nv, len(self.S)))
            A[self.S, np.arange(len(self.S))] = 1.0
            tau = np.linalg.lstsq(np.hstack([A, e.J.T]), tau, rcond=None)[0][:len(self.S)]
        else:
            tau = tau[self.S]
        if self.free_joint is not None:
            R = quaternion_matrix(e.qpos[int(self.m.jnt_qposadr[self.free_joint]) + 3:][:4])
            tau[:6] = base_wrench(np.r_[R.T @ tau[:3], tau[3:6]], self.T)
        return tau

    def body_parameters(self, b: int, model=None) -> np.ndarray:
        """The ten standard parameters of MuJoCo body b in its own frame (from the file's model)."""
        m = self.m if model is None else model
        return inertia_at_origin(float(m.body_mass[b]), np.array(m.body_ipos[b]), quaternion_matrix(m.body_iquat[b]),
                                 np.array(m.body_inertia[b]))

    def standard_parameters(self) -> np.ndarray:
        """phi of the mechanism from the file's own inertials: each body's in the frame of the
        row it belongs to (body_weights), placed by MuJoCo's kinematics at qpos0."""
        mujoco, m = self.mujoco, self.m
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        by_name = {n: b for b, n in self.names.items()}
        per_row: dict[str, np.ndarray] = {}
        for b, row in body_weights(self.mech, self.names, self.parent).items():
            a = by_name[row]
            T = np.linalg.inv(_pose(d.xpos[a], d.xmat[a])) @ _pose(d.xpos[b], d.xmat[b])
            per_row[row] = per_row.get(row, np.zeros(10)) + in_frame(self.body_parameters(b), T)
        return parameter_vector(self.mech, per_row)

    def reference_frames(self) -> dict[str, np.ndarray]:
        """Each body's world pose (4x4, by its row's name) with every joint at qpos0 and the free
        joint at the world origin."""
        mujoco, m = self.mujoco, self.m
        d = mujoco.MjData(m)
        d.qpos[:] = m.qpos0
        if self.free_joint is not None:
            adr = int(m.jnt_qposadr[self.free_joint])
            d.qpos[adr:adr + 7] = [0, 0, 0, 1, 0, 0, 0]
        mujoco.mj_kinematics(m, d)
        return {name: _pose(d.xpos[b], d.xmat[b]) for b, name in self.names.items()}

    def _set_body(self, b: int, phi: np.ndarray) -> None:
        mass, com, quat, principal = principal_form(phi)
        mi = self.mi
        mi.body_mass[b], mi.body_ipos[b], mi.body_iquat[b], mi.body_inertia[b] = mass, com, quat, principal

    def regressor(self, engine_states: list[MujocoState], rng: np.random.Generator) -> np.ndarray:
        """The engine's own regressor at the states (rows) of each moving body's ten standard
        parameters (columns): ten random physical parameter sets per body, as differences from
        the file's, solved for the columns."""
        mi = self.mi
        def stack() -> np.ndarray:
            return np.concatenate([self.torques(e) for e in engine_states])
        tau0, blocks = stack(), []
        for b in self.moving:
            saved = (float(mi.body_mass[b]), mi.body_ipos[b].copy(), mi.body_iquat[b].copy(), mi.body_inertia[b].copy())
            phi0 = self.body_parameters(b, mi)
            sets = [random_physical(rng, BODY_SIZE) for _ in range(10)]
            D = []
            for phi in sets:
                self._set_body(b, phi)
                D.append(stack() - tau0)
            mi.body_mass[b], mi.body_ipos[b], mi.body_iquat[b], mi.body_inertia[b] = saved
            blocks.append(np.array(D).T @ np.linalg.inv(np.array(sets) - phi0).T)
        return np.hstack(blocks) if blocks else np.zeros((len(tau0), 0))


def _floating(m, path: str, mech: Mechanism):
    """The compiled model, its one root body given a free joint where the mechanism floats and
    the file has none (`--floating-base`: the root body moves), so that MuJoCo's model floats too."""
    import mujoco
    if not mech.floating or any(int(t) == FREE for t in m.jnt_type):
        return m
    roots = [b for b in range(1, m.nbody) if int(m.body_parentid[b]) == 0]
    if len(roots) != 1 or m.body_jntnum[roots[0]]:
        raise no_mapping(path, "--floating-base is checked against MuJoCo where the file has one root body "
                               "without joints (it is given a free joint)")
    spec = mujoco.MjSpec.from_file(path)  # the file compile_model has read and checked
    body = spec.worldbody.first_body()
    body.add_freejoint()
    return spec.compile()


def _copy(model):
    """An independent copy of a compiled MuJoCo model."""
    import copy
    return copy.deepcopy(model)


def _pose(pos, xmat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(xmat).reshape(3, 3), pos
    return T


# ---------------------------------------------------------------------------------------------
# URDF through pinocchio's own reader

