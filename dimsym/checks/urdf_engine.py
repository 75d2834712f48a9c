"""Pinocchio's own model of a URDF file as the engine of `dimsym check --physics`.

`pin.buildModelFromUrdf` (with a free-flyer where the result's mechanism floats), `pin.rnea`
and `pin.computeJointTorqueRegressor`; `<mimic>` joints follow their masters.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..io.mechanism import Mechanism
from .engines import (
    State,
    base_wrench,
    coordinate_labels,
    inertia_at_origin,
    no_mapping,
    parameter_vector,
    root_motion,
    root_transform,
)


@dataclass
class PinState:
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


class UrdfEngine:
    """The URDF file's dynamics in pinocchio's own model of it (`buildModelFromUrdf`), mimic
    joints following their masters; coordinates mapped by the child link's name."""

    name = "pinocchio URDF model"
    closed = False

    def __init__(self, path: str, mech: Mechanism):
        from ..io.convert import unique_names
        from ..io.urdf import read_xml
        self.path, self.mech = path, mech
        root = read_xml(path)
        links = [link.get("name") for link in root.findall("link")]
        row = dict(zip(links, unique_names(links, taken={"base"}), strict=True))
        self.link_rows = row
        joints = {j.get("name"): j for j in root.findall("joint")}
        try:
            self.pm = (pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if mech.floating
                       else pin.buildModelFromUrdf(path))
        except (RuntimeError, ValueError) as exc:
            raise InputError(path, None, f"pinocchio cannot read it: {str(exc).strip()[:200]}") from None
        pm = self.pm
        self.pd = pm.createData()
        first = 2 if mech.floating else 1
        self.row_of = {}  # pinocchio joint -> the mechanism's row of its child link
        self.mimic = []  # (joint, master joint, multiplier, offset)
        ids = {pm.names[j]: j for j in range(first, pm.njoints)}
        for name, j in ids.items():
            element = joints[name]
            self.row_of[j] = row[element.find("child").get("link")]
            mimic = element.find("mimic")
            if mimic is not None:
                self.mimic.append((j, ids[mimic.get("joint")], float(mimic.get("multiplier", 1)),
                                   float(mimic.get("offset", 0))))
        if mech.floating:
            roots = [link for link in links if link not in {j.find("child").get("link") for j in joints.values()}]
            self.root_row = row[roots[0]]
            self.row_of[1] = self.root_row
            self.T = root_transform(mech, self.root_row)
        joint_by_row = {r: j for j, r in self.row_of.items() if j >= first}
        missing = [r for r in mech.actuated if r not in joint_by_row]
        if missing:
            raise no_mapping(path, f"the coordinate {missing[0]!r} is no joint of pinocchio's model of the file")
        self.coordinates = [joint_by_row[r] for r in mech.actuated]
        self.joint_of = {r: pm.names[joint_by_row[r]] for r in mech.actuated}
        self.labels = coordinate_labels(mech, self.joint_of)
        base = list(range(6)) if mech.floating else []
        self.S = np.array(base + [pm.joints[j].idx_v for j in self.coordinates], dtype=int)
        self.n_rows, self.n_columns = len(self.S), 10 * (pm.njoints - 1)
        G = np.zeros((pm.nv, len(self.S)))  # v_tree = G v_coordinates
        G[self.S, np.arange(len(self.S))] = 1.0
        for j, master, k, _ in self._mimic_order():
            G[pm.joints[j].idx_v] = k * G[pm.joints[master].idx_v]
        self.G = G
        coupled = {pm.joints[j].idx_v for j, *_ in self.mimic}
        if set(range(pm.nv)) - set(self.S) - coupled:
            raise no_mapping(path, "pinocchio's model has joints that are neither coordinates nor mimic joints")

    def _mimic_order(self):
        pending, out = list(self.mimic), []
        while pending:
            done = {j for j, *_ in out}
            nxt = next((x for x in pending if x[1] not in {p[0] for p in pending} or x[1] in done), pending[0])
            pending.remove(nxt)
            out.append(nxt)
        return out

    def _set_joint(self, q: np.ndarray, j: int, value: float) -> None:
        joint = self.pm.joints[j]
        if joint.nq == 1:
            q[joint.idx_q] = value
        elif joint.nq == 2:  # continuous (cos, sin)
            q[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            raise no_mapping(self.path, f"joint {self.pm.names[j]!r} of pinocchio's model has {joint.nq} "
                                        "configuration numbers")

    def states(self, states: list[State]) -> list[PinState]:
        """pinocchio's q, v, a of each state (mimic joints from their masters)."""
        pm, out, n = self.pm, [], len(self.mech.actuated)
        for s in states:
            q = pin.neutral(pm)
            values = dict(zip(self.coordinates, s.q[len(s.q) - n:], strict=True))
            for j, master, k, c in self._mimic_order():
                values[j] = k * values[master] + c
            for j, value in values.items():
                self._set_joint(q, j, value)
            v, a = self.G @ s.qd, self.G @ s.qdd
            if self.mech.floating:
                X, vr, ar = root_motion(s, self.T)
                q[:7] = pin.SE3ToXYZQUAT(X)
                v[:6], a[:6] = vr.vector, ar.vector
            out.append(PinState(q, v, a))
        return out

    def _project(self, tau: np.ndarray) -> np.ndarray:
        out = self.G.T @ tau
        if self.mech.floating:
            out[:6] = base_wrench(tau[:6], self.T) if tau.ndim == 1 else \
                np.column_stack([base_wrench(c, self.T) for c in tau[:6].T])
        return out

    def torques(self, e: PinState) -> np.ndarray:
        return self._project(pin.rnea(self.pm, self.pd, e.q, e.v, e.a))

    def standard_parameters(self) -> np.ndarray:
        """phi from pinocchio's inertias of the file: each joint's (its child link with the links
        welded below it, in the link frame) on the row of its child link."""
        per_row = {}
        for j, row in self.row_of.items():
            inertia = self.pm.inertias[j]
            Ic = inertia.inertia
            per_row[row] = inertia_at_origin(inertia.mass, np.array(inertia.lever), np.eye(3), np.zeros(3)) \
                + np.r_[Ic[0, 0], Ic[0, 1], Ic[0, 2], Ic[1, 1], Ic[1, 2], Ic[2, 2], np.zeros(4)]
        return parameter_vector(self.mech, per_row)

    def reference_frames(self) -> dict[str, np.ndarray]:
        """Each link's pose in pinocchio's model of the file with every joint at 0 (4x4, by the
        row name of the link)."""
        pm, data = self.pm, self.pm.createData()
        pin.framesForwardKinematics(pm, data, pin.neutral(pm))
        out = {}
        for link, row in self.link_rows.items():
            if pm.existFrame(link, pin.FrameType.BODY):
                X = data.oMf[pm.getFrameId(link, pin.FrameType.BODY)]
                out[row] = X.homogeneous
        return out

    def regressor(self, engine_states: list[PinState], rng: np.random.Generator) -> np.ndarray:
        """pinocchio's joint torque regressor of its own model, projected as the torques."""
        return np.vstack([self._project(pin.computeJointTorqueRegressor(self.pm, self.pd, e.q, e.v, e.a))
                          for e in engine_states])
