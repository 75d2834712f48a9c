"""What the engines of `dimsym check --physics` share: random states, inertias, row maps.

The two engines (checks/mujoco_engine.py, checks/urdf_engine.py) take the same seeded random
states of the mechanism's coordinates (`random_states`), move a floating root as dimsym's
free-flyer does (`root_motion`, `base_wrench`), convert inertias between (m, m c, J about the
origin) and the engines' forms, and map the engine's bodies to dimsym's rows
(`body_weights`, `parameter_vector`, `joint_rows`). The conventions are in physics.py's doc.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import MechanismError
from ..io.mechanism import INERTIAL, Mechanism

WALK_STEP = 0.02  # per-state step of the actuated joints of a closed loop (radians or metres)
BODY_SIZE = 0.1  # metres: the random physical parameter sets of the engine regressor's columns


# ---------------------------------------------------------------------------------------------
# inertias: (m, h = m c, J about the origin) <-> MuJoCo's (mass, ipos, iquat, diagonal inertia)

def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def quaternion_matrix(quat: np.ndarray) -> np.ndarray:
    """The rotation of a MuJoCo quaternion (w x y z)."""
    return pin.Quaternion(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])).normalized().matrix()


def inertia_at_origin(mass: float, com: np.ndarray, rotation: np.ndarray, principal: np.ndarray) -> np.ndarray:
    """The ten standard parameters [XX XY XZ YY YZ ZZ MX MY MZ M] of a body from its mass, centre
    of mass and principal inertia (axes `rotation`), about the frame origin (XY = -int xy dm)."""
    Ic = rotation @ np.diag(principal) @ rotation.T
    J = Ic + mass * (skew(com).T @ skew(com))
    h = mass * np.asarray(com)
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *h, mass])


def in_frame(phi: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Standard parameters of a body re-expressed in a frame where the body's frame is T (4x4)."""
    J = np.array([[phi[0], phi[1], phi[2]], [phi[1], phi[3], phi[4]], [phi[2], phi[4], phi[5]]])
    h, m = phi[6:9], phi[9]
    R, p = T[:3, :3], T[:3, 3]
    Rh, P = R @ h, skew(p)
    J2 = R @ J @ R.T - P @ skew(Rh) - skew(Rh) @ P - m * P @ P
    h2 = Rh + m * p
    return np.array([J2[0, 0], J2[0, 1], J2[0, 2], J2[1, 1], J2[1, 2], J2[2, 2], *h2, m])


def random_physical(rng: np.random.Generator, size: float) -> np.ndarray:
    """Random standard parameters of a physical body of about `size` metres: mass in [0.5, 2],
    centre of mass within `size`, principal moments from random point masses (so they satisfy
    the triangle inequality), random axes."""
    m = rng.uniform(0.5, 2.0)
    c = rng.uniform(-size, size, 3)
    u = rng.uniform(0.1, 1.0, 3) * size ** 2
    principal = m * np.array([u[1] + u[2], u[0] + u[2], u[0] + u[1]])
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return inertia_at_origin(m, c, Q, principal)


def principal_form(phi: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(mass, centre of mass, quaternion w x y z of the principal axes, principal moments) of
    standard parameters with a positive mass."""
    m, c = phi[9], phi[6:9] / phi[9]
    J = np.array([[phi[0], phi[1], phi[2]], [phi[1], phi[3], phi[4]], [phi[2], phi[4], phi[5]]])
    Ic = J - m * (skew(c).T @ skew(c))
    d, V = np.linalg.eigh(Ic)
    if np.linalg.det(V) < 0:
        V[:, 0] *= -1
    q = pin.Quaternion(V)
    return m, c, np.array([q.w, q.x, q.y, q.z]), d


# ---------------------------------------------------------------------------------------------
# states and the floating base

@dataclass
class State:
    """One state in dimsym's coordinates (BaseRegressor's q, qd, qdd)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def random_states(mech: Mechanism, n: int, rng: np.random.Generator, walk: bool) -> list[State]:
    """Seeded random states (see the module doc): independent ones, or for closed loops a
    random walk of the actuated joints from the nominal configuration (each state is closed
    from the previous one)."""
    from ..numeric.observation import random_quaternions
    bodies = [mech.body(b) for b in mech.actuated]
    n_act, nv = len(bodies), sum(b.dof for b in bodies)
    joints = np.array([0.0 if b.joint == "spherical" else b.q0 for b in bodies], dtype=float)
    out = []
    for _ in range(n):
        joints = joints + rng.uniform(-WALK_STEP, WALK_STEP, n_act) if walk else rng.uniform(-1, 1, n_act)
        q = np.concatenate([random_quaternions(1, rng)[0] if b.joint == "spherical" else [value]
                            for b, value in zip(bodies, joints, strict=True)]) if n_act else joints.copy()
        qd, qdd = rng.uniform(-1, 1, nv), rng.uniform(-1, 1, nv)
        if mech.floating:
            quat = rng.normal(size=4)
            q = np.r_[rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), q]
            qd, qdd = np.r_[rng.uniform(-1, 1, 6), qd], np.r_[rng.uniform(-1, 1, 6), qdd]
        out.append(State(q, qd, qdd))
    return out


def root_motion(state: State, T: np.ndarray) -> tuple[pin.SE3, pin.Motion, pin.Motion]:
    """The placement, twist and spatial acceleration (body frame) of the root body whose frame
    is T in dimsym's free-flyer base frame, from a floating state (pinocchio's convention)."""
    base = pin.XYZQUATToSE3(np.r_[state.q[:3], state.q[3:7] / np.linalg.norm(state.q[3:7])])
    X = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
    v, a = pin.Motion(state.qd[:6]), pin.Motion(state.qdd[:6])
    return base * X, X.actInv(v), X.actInv(a)


def base_wrench(wrench_root: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The wrench on the root body (body frame, about its origin) as dimsym's base rows."""
    X = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
    return X.act(pin.Force(wrench_root)).vector


def body_weights(mech: Mechanism, names: dict[int, str], parent: list[int]) -> dict[int, str]:
    """For each engine body, the row of the mechanism its inertia belongs to: its own where that
    row has parameters, else its parent's (a body welded to its parent is lumped into it);
    bodies welded to the fixed world belong to none."""
    massive = {b.name for b in mech.bodies if not b.massless}
    out = {}
    for b in names:
        a = b
        while a > 0 and names.get(a) not in massive:
            a = parent[a]
        if a > 0:
            out[b] = names[a]
    return out


def parameter_vector(mech: Mechanism, per_row: dict[str, np.ndarray]) -> np.ndarray:
    """phi in `mech.parameter_names` order from ten parameters per row (joint parameters 0)."""
    index = {kind: k for k, kind in enumerate(INERTIAL)}
    phi = np.zeros(len(mech.parameters))
    for i, (kind, body) in enumerate(mech.parameters):
        if kind in index and body in per_row:
            phi[i] = per_row[body][index[kind]]
    return phi


def joint_rows(mech: Mechanism, own_row: str, stop: set[str]) -> list[str]:
    """The moving rows from the row `own_row` up to (not including) the first row in `stop`, in
    order from the parent down: the rows of one engine body's joints."""
    out, r = [], own_row
    while r not in stop and r != "base":
        body = mech.body(r)
        if body.joint != "fixed":
            out.append(r)
        r = body.parent
    return out[::-1]


def no_mapping(path: str, what: str) -> MechanismError:
    return MechanismError(f"--physics: {path}: {what}")


def coordinate_labels(mech: Mechanism, joint_of: dict[str, str]) -> list[str]:
    """A name for each row of the torques: the base wrench's six, then each coordinate (with
    the engine's joint name)."""
    base = [f"base {k} {a}" for k in ("force", "moment") for a in "xyz"] if mech.floating else []
    return base + [f"{r}{suffix} (joint {joint_of[r]})" for r in mech.actuated
                   for suffix in ([" x", " y", " z"] if mech.body(r).joint == "spherical" else [""])]


def root_transform(mech: Mechanism, root_row: str) -> np.ndarray:
    """The root body's frame in dimsym's free-flyer base frame (the row's placement there)."""
    from ..numeric.model import build_model
    model = build_model(mech)
    if model.joint_id.get(root_row) != 1:
        raise no_mapping(mech.path or mech.name, f"the floating body {root_row!r} is not on the free-flyer")
    return model.body_in_joint[root_row]


# ---------------------------------------------------------------------------------------------
# MuJoCo



