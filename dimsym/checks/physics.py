"""`dimsym check ROBOT RESULT --physics`: a result checked against the source file's own engine.

`dimsym check` re-reads the robot file with dimsym's importer, so an importer error (a frame
put in the wrong place, a body's parameters dropped) passes it. This check does not trust the
importer's dynamics: it compares

    tau_dimsym = W_b(q, qd, qdd) phi_b      (dimsym's base regressor of the result)

with the torques of the file's own engine at random states, where phi_b = K phi are the base
values (`regressor.base_values`) of the standard parameters phi read from the file's own
inertials, and it compares the rank of the engine's own regressor with the number of base
parameters of the result.

Engines:
- MJCF: MuJoCo's `mj_inverse` (`qfrc_inverse`) on a copy of the compiled model with joint
  damping, armature, friction loss, springs, gravity compensation, fluid forces and every
  constraint switched off (they are not inertial parameters). The engine's regressor is built
  by setting each moving body's standard parameters (`body_mass`, `body_ipos`, `body_iquat`,
  `body_inertia`) to random physical inertias: tau is linear in (m, m c, I_origin), so ten
  parameter sets per body, as differences from the file's own, give its ten columns by a linear
  solve. MuJoCo skips `body_ipos`/`body_iquat` of bodies compiled as `sameframe` and treats
  `body_simple` bodies and `dof_simplenum` dofs specially, so those flags are reset in the copy.
- URDF: pinocchio's own model of the file (`pin.buildModelFromUrdf`, with
  `pin.JointModelFreeFlyer()` where the result's mechanism is floating), `pin.rnea` and
  `pin.computeJointTorqueRegressor`; `<mimic>` joints follow their masters (q = k q_A + c).

Coordinates: dimsym's joint coordinate is `qpos - qpos0` (MJCF) or the URDF angle (a pinocchio
`continuous` joint is (cos q, sin q)). A floating base in dimsym is pinocchio's free-flyer
(position, quaternion x y z w, twist and wrench in the base frame). MuJoCo's free joint is
(position, quaternion w x y z), qvel = (linear velocity of the body origin in the WORLD frame,
angular velocity in the BODY frame), qacc its time derivative, and qfrc the dual split (force
in the world frame, moment about the body origin in the body frame). The conversions are
checked by a test that runs both engines on one free body.

A ball joint is a spherical row in dimsym, pinocchio's JointModelSpherical: its q is MuJoCo's
qpos reordered (w x y z there, x y z w in pinocchio; MuJoCo's qpos0 of a ball is the identity),
and its qvel, qacc and torque are MuJoCo's as they are (the child body's angular velocity,
acceleration and moment, in the body frame, in both); a test runs both engines on ball joints.
A ball read as three hinge rows (in a model with loops) is not checked. `--floating-base` on
an MJCF file without a free joint gives its root body one in MuJoCo's model too.

Joints that are not coordinates (coupled joints, the passive joints of loops) are closed with
the engine's own equality constraints (Newton steps on MuJoCo's `efc_pos`/`efc_J`), and the
engine's torques of the coordinates are the solution x of [S J^T] x = tau_tree (S selects the
coordinates, J the equality rows): G^T tau_tree for the constant G of a coupling.

States (`STATES` of them at least, more where the regressor needs rows): seeded random joint
values q, qd, qdd uniform in [-1, 1] (radians, metres; per second and per second squared), a
random base position in [-1, 1]^3 with a uniformly random orientation and twist and
acceleration in [-1, 1]; with loops, a random walk of steps of 0.02 from the nominal
configuration (each state closed from the previous one). The torques agree when, at every
coordinate, the largest difference over the states is at most `TOLERANCE` times the largest
torque of that coordinate (or 1e-6 of the largest torque of any coordinate, where that one is
smaller); the rank is decided as dimsym's (`linalg.RANK_TOL` on unit columns).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import sympy as sp

from ..errors import InputError, MechanismError
from ..io.convert import mujoco_quaternion
from ..io.mechanism import INERTIAL, Mechanism
from ..linalg import rank, unit_columns

TOLERANCE = 1e-6  # largest |tau_dimsym - tau_engine| over the states / largest |tau_engine|, per coordinate
STATES = 24  # random states at least
SEED = 0
WALK_STEP = 0.02  # per-state step of the actuated joints of a closed loop (radians or metres)
NOISE = 1e-9  # a regressor column below this fraction of the largest of its kind is rounding
SNAPPED = 2e-3  # frames farther from the file's than this are not explained by snapped angles
FRAME_FACTOR = 20.0  # relative torque error allowed per unit of frame difference (below SNAPPED)
FLOOR = 1e-6  # a coordinate's torque scale is at least this fraction of the largest
BODY_SIZE = 0.1  # metres: the random physical parameter sets of the engine regressor's columns


@dataclass
class PhysicsReport:
    """The verdict of the check against the engine."""

    engine: str  # "MuJoCo mj_inverse" or "pinocchio URDF model"
    n_states: int
    n_base: int  # expressions of the result
    rank: int  # of the engine's own regressor
    error: float  # the largest relative torque difference
    where: str  # the coordinate where it is
    frames: float = 0.0  # how far dimsym's frames are from the file's at the reference pose (frame_difference)
    frames_where: str = "-"
    notes: list[str] = field(default_factory=list)

    @property
    def tolerance(self) -> float:
        """TOLERANCE, or where dimsym's frames differ from the file's by snapped angles or zeroed
        lengths (at most SNAPPED), FRAME_FACTOR times that difference."""
        return max(TOLERANCE, FRAME_FACTOR * self.frames) if self.frames <= SNAPPED else TOLERANCE

    @property
    def ok(self) -> bool:
        return self.error <= self.tolerance and self.rank == self.n_base

    def lines(self) -> list[str]:
        frames = (f"; dimsym's frames are the file's to {self.frames:.1e} ({self.frames_where}), "
                  f"tolerance {self.tolerance:.1e}" if self.tolerance > TOLERANCE else
                  f"; tolerance {TOLERANCE:.0e}")
        head = (f"physics ({self.engine}, {self.n_states} random states): torques W_b phi_b agree to "
                f"{self.error:.1e} (largest at {self.where}{frames}), engine regressor "
                f"rank {self.rank}, n_base {self.n_base}")
        if self.ok:
            return [head + ": ok"]
        out = [head + ": MISMATCH"]
        if self.error > self.tolerance:
            out.append(f"the torques differ: largest relative error {self.error:.3e} at {self.where}")
        if self.frames > SNAPPED:
            out.append(f"dimsym's frames differ from the file's by {self.frames:.3e} at {self.frames_where} "
                       "(more than angles snapped or lengths zeroed by the importer)")
        if self.rank != self.n_base:
            out.append(f"the engine's regressor has rank {self.rank}, the result {self.n_base} base parameters")
        return out + self.notes


# ---------------------------------------------------------------------------------------------
# the result file as a Result (for base_regressor and base_values)

def result_of(mech: Mechanism, data: dict, path: str):
    """The result file as a `types.Result` whose base regressor is W[:, leads]: each base
    parameter's lead is the file's `lead` where it has weight 1 there and 0 in every other
    expression, else the first parameter that does (W_b = W[:, leads] needs K[:, leads] = I)."""
    from ..types import BaseParameter, Result, Status, Term
    from .verify import coefficient_rows
    names, coefs, _ = coefficient_rows(mech, data, path)
    params = mech.parameter_names
    at = {sp.Symbol(n): v for n, v in mech.geometry.items()}
    K = np.array([[float(c.evalf(subs=at)) for c in row] for row in coefs]).reshape(len(coefs), len(params))
    rows, used = [], set()
    for i, (name, coef) in enumerate(zip(names, coefs, strict=True)):
        alone = [k for k in range(len(params)) if K[i, k] == 1.0 and not np.delete(K[:, k], i).any()]
        given = data["base_parameters"][i].get("lead")
        lead = params.index(given) if given in params and params.index(given) in alone else (alone or [None])[0]
        if lead is None or lead in used:
            raise InputError(path, f"base_parameters[{i}]", "--physics needs each base parameter to have a lead: a "
                             "standard parameter of weight 1 in it and in no other expression")
        used.add(lead)
        terms = [Term(params[lead], sp.Integer(1), 1.0, None, Status.VERIFIED)]
        terms += [Term(params[k], coef[k], float(K[i, k]), None, Status.VERIFIED)
                  for k in range(len(params)) if k != lead and K[i, k] != 0.0]
        rows.append(BaseParameter(name, params[lead], tuple(terms)))
    # no numeric base: only the expressions are used (base_regressor, base_values)
    return Result(mech, len(params), len(rows), tuple(rows), (), None, {})  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# inertias: (m, h = m c, J about the origin) <-> MuJoCo's (mass, ipos, iquat, diagonal inertia)

def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    """The rotation of a MuJoCo quaternion (w x y z)."""
    return pin.Quaternion(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])).normalized().matrix()


def inertia_at_origin(mass: float, com: np.ndarray, rotation: np.ndarray, principal: np.ndarray) -> np.ndarray:
    """The ten standard parameters [XX XY XZ YY YZ ZZ MX MY MZ M] of a body from its mass, centre
    of mass and principal inertia (axes `rotation`), about the frame origin (XY = -int xy dm)."""
    Ic = rotation @ np.diag(principal) @ rotation.T
    J = Ic + mass * (_skew(com).T @ _skew(com))
    h = mass * np.asarray(com)
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *h, mass])


def in_frame(phi: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Standard parameters of a body re-expressed in a frame where the body's frame is T (4x4)."""
    J = np.array([[phi[0], phi[1], phi[2]], [phi[1], phi[3], phi[4]], [phi[2], phi[4], phi[5]]])
    h, m = phi[6:9], phi[9]
    R, p = T[:3, :3], T[:3, 3]
    Rh, P = R @ h, _skew(p)
    J2 = R @ J @ R.T - P @ _skew(Rh) - _skew(Rh) @ P - m * P @ P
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
    Ic = J - m * (_skew(c).T @ _skew(c))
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


def relative_error(tau_d: np.ndarray, tau_e: np.ndarray, labels: list[str]) -> tuple[float, str]:
    """The largest difference over the states, per coordinate over that coordinate's largest
    engine torque (floored at FLOOR of the largest of all), and where it is."""
    scale = np.abs(tau_e).max(axis=0)
    scale = np.maximum(scale, FLOOR * max(scale.max(initial=0.0), 1e-300))
    err = np.abs(tau_d - tau_e).max(axis=0) / scale
    k = int(np.argmax(err)) if err.size else 0
    return (float(err[k]), labels[k]) if err.size else (0.0, "-")


def regressor_rank(Y: np.ndarray) -> int:
    """The rank of an engine regressor with ten columns per body ([XX..ZZ, MX..MZ, M] of each),
    as dimsym decides ranks (unit columns, linalg.RANK_TOL), after zeroing the columns whose norm
    is below NOISE of the largest of their kind (inertia, first moment, mass: one unit each),
    or whose torque at a parameter of the size the columns were drawn at (BODY_SIZE) is below
    NOISE of the largest such torque (where a whole kind has no effect, as the masses of bodies
    turning about their own origins: its largest column is rounding too): a column of no effect
    computed from differences of torques is rounding, which unit columns would make as large as
    any other."""
    norms = np.linalg.norm(Y, axis=0).reshape(-1, 10)
    kinds = [slice(0, 6), slice(6, 9), slice(9, 10)]
    torques = norms * np.repeat([BODY_SIZE ** 2, BODY_SIZE, 1.0], [6, 3, 1])
    keep = torques > NOISE * torques.max(initial=0.0)
    for k in kinds:
        keep[:, k] &= norms[:, k] > NOISE * norms[:, k].max(initial=0.0)
    Yn, _ = unit_columns(Y[:, keep.ravel()])
    return rank(np.linalg.svd(Yn, compute_uv=False)) if Yn.size else 0


def sample_count(n_rows: int, n_columns: int) -> int:
    """States enough for rows >= 2x the engine regressor's columns, and at least STATES."""
    return max(STATES, -(-2 * n_columns // max(n_rows, 1)))


# ---------------------------------------------------------------------------------------------
# the check

def check_physics(path: str | Path, mech: Mechanism, data: dict, result_path: str, seed: int = SEED) -> PhysicsReport:
    """Check a result file against the robot file's own engine (MJCF: MuJoCo; URDF: pinocchio)."""
    result = result_of(mech, data, result_path)
    if Path(path).suffix.lower() == ".urdf":
        engine = UrdfEngine(str(path), mech)
    elif Path(path).suffix.lower() == ".xml":
        engine = MujocoEngine(str(path), mech)
    else:
        raise InputError(str(path), "--physics", "expected a URDF (.urdf) or MJCF (.xml) robot file: a mechanism "
                                                 "file has no engine of its own")
    return compare(engine, result, seed)


def compare(engine, result, seed: int = SEED) -> PhysicsReport:
    """Torques of the result's base regressor against the engine's, and the engine's rank."""
    from ..numeric.regressor import base_regressor, base_values
    mech = result.mechanism
    rng = np.random.default_rng(seed)
    n = sample_count(engine.n_rows, engine.n_columns)
    states = random_states(mech, n, rng, walk=engine.closed)
    engine_states = engine.states(states)  # closed by the engine; raises where it cannot
    phi = engine.standard_parameters()
    phi_b = base_values(result, phi)
    Wb = base_regressor(result)
    tau_d = np.array([Wb(s.q, s.qd, s.qdd) @ phi_b for s in states])
    tau_e = np.array([engine.torques(e) for e in engine_states])
    error, where = relative_error(tau_d, tau_e, engine.labels)
    Y = engine.regressor(engine_states, rng)
    frames, frames_where = frame_difference(mech, engine.reference_frames())
    return PhysicsReport(engine.name, n, len(result.base_parameters), regressor_rank(Y), error, where,
                         frames, frames_where)


def frame_difference(mech: Mechanism, engine_frames: dict[str, np.ndarray]) -> tuple[float, str]:
    """How far dimsym's body frames are from the engine's with every tree joint at 0 (the file's
    reference pose; a floating base at the world origin): the largest of the rotation angle
    between the two (radians) and the distance between the origins over the model's size, and
    the body where it is. The importer snaps angles within 1e-3 rad of multiples of pi/12 and
    zeroes lengths below 1e-6 m, so a few 1e-6 are expected; an importer error is far more."""
    from ..numeric.model import build_model
    model = build_model(mech)
    pm = model.pin_model
    data = pm.createData()
    pin.framesForwardKinematics(pm, data, pin.neutral(pm))
    ours = {name: data.oMf[pm.getFrameId(name)] for name in engine_frames if pm.existFrame(name)}
    size = max([np.linalg.norm(T[:3, 3]) for T in engine_frames.values()] + [0.1])
    worst, where = 0.0, "-"
    for name, X in ours.items():
        T = engine_frames[name]
        angle = float(np.linalg.norm(pin.log3(X.rotation.T @ T[:3, :3])))
        offset = float(np.linalg.norm(X.translation - T[:3, 3])) / size
        if max(angle, offset) > worst:
            worst, where = max(angle, offset), name
    return worst, where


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


def _labels(mech: Mechanism, joint_of: dict[str, str]) -> list[str]:
    """A name for each row of the torques: the base wrench's six, then each coordinate (with
    the engine's joint name)."""
    base = [f"base {k} {a}" for k in ("force", "moment") for a in "xyz"] if mech.floating else []
    return base + [f"{r}{suffix} (joint {joint_of[r]})" for r in mech.actuated
                   for suffix in ([" x", " y", " z"] if mech.body(r).joint == "spherical" else [""])]


def _root_transform(mech: Mechanism, root_row: str) -> np.ndarray:
    """The root body's frame in dimsym's free-flyer base frame (the row's placement there)."""
    from ..numeric.model import build_model
    model = build_model(mech)
    if model.joint_id.get(root_row) != 1:
        raise no_mapping(mech.path or mech.name, f"the floating body {root_row!r} is not on the free-flyer")
    return model.body_in_joint[root_row]


# ---------------------------------------------------------------------------------------------
# MuJoCo

HINGE, SLIDE, BALL, FREE = 3, 2, 1, 0  # mjtJoint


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

        from ..io.mjcf import ModelNames, compile_model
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
        self.labels = _labels(mech, {r: self._joint_name(j) for r, j in self.joint_of.items()})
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
            self.T = _root_transform(mech, self.names[root])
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
            R = _quat_matrix(e.qpos[int(self.m.jnt_qposadr[self.free_joint]) + 3:][:4])
            tau[:6] = base_wrench(np.r_[R.T @ tau[:3], tau[3:6]], self.T)
        return tau

    def body_parameters(self, b: int, model=None) -> np.ndarray:
        """The ten standard parameters of MuJoCo body b in its own frame (from the file's model)."""
        m = self.m if model is None else model
        return inertia_at_origin(float(m.body_mass[b]), np.array(m.body_ipos[b]), _quat_matrix(m.body_iquat[b]),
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
            self.T = _root_transform(mech, self.root_row)
        joint_by_row = {r: j for j, r in self.row_of.items() if j >= first}
        missing = [r for r in mech.actuated if r not in joint_by_row]
        if missing:
            raise no_mapping(path, f"the coordinate {missing[0]!r} is no joint of pinocchio's model of the file")
        self.coordinates = [joint_by_row[r] for r in mech.actuated]
        self.joint_of = {r: pm.names[joint_by_row[r]] for r in mech.actuated}
        self.labels = _labels(mech, self.joint_of)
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
