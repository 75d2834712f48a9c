"""`dimsym check ROBOT RESULT --physics`: a result checked against the source file's own engine.

`dimsym check` re-reads the robot file with dimsym's importer, so an importer error (a frame
put in the wrong place, a body's parameters dropped) passes it. This check does not trust the
importer's dynamics: it compares

    tau_dimsym = W_b(q, qd, qdd) phi_b      (dimsym's base regressor of the result)

with the torques of the file's own engine at random states, where phi_b = K phi are the base
values (`regressor.base_values`) of the standard parameters phi read from the file's own
inertials, and it compares the rank of the engine's own regressor with the number of base
parameters of the result (beside the columns of the joint parameters where the result has
them, `joint_columns`: those are no inertial parameters, switched off in the engine).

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

from ..errors import InputError
from ..io.mechanism import Mechanism
from ..linalg import rank, unit_columns
from .engines import BODY_SIZE, random_states
from .mujoco_engine import MujocoEngine
from .urdf_engine import UrdfEngine

TOLERANCE = 1e-6  # largest |tau_dimsym - tau_engine| over the states / largest |tau_engine|, per coordinate
STATES = 24  # random states at least
SEED = 0
NOISE = 1e-9  # a regressor column below this fraction of the largest of its kind is rounding
SNAPPED = 2e-3  # frames farther from the file's than this are not explained by snapped angles
FRAME_FACTOR = 20.0  # relative torque error allowed per unit of frame difference (below SNAPPED)
FLOOR = 1e-6  # a coordinate's torque scale is at least this fraction of the largest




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


def relative_error(tau_d: np.ndarray, tau_e: np.ndarray, labels: list[str]) -> tuple[float, str]:
    """The largest difference over the states, per coordinate over that coordinate's largest
    engine torque (floored at FLOOR of the largest of all), and where it is."""
    scale = np.abs(tau_e).max(axis=0)
    scale = np.maximum(scale, FLOOR * max(scale.max(initial=0.0), 1e-300))
    err = np.abs(tau_d - tau_e).max(axis=0) / scale
    k = int(np.argmax(err)) if err.size else 0
    return (float(err[k]), labels[k]) if err.size else (0.0, "-")


def joint_columns(mech: Mechanism, states: list) -> np.ndarray | None:
    """The columns of the joint parameters (IA qdd, FV qd, FC sign(qd), FO at each joint's own
    coordinate) at the states, stacked as the engine's regressor rows; None without any. They
    are no inertial parameters: the engine's copy has them switched off, and these are their
    definition, not the engine's."""
    parameters = [(kind, body) for kind, body in mech.parameters if kind in ("IA", "FV", "FC", "FO")]
    if not parameters:
        return None
    bodies = [mech.body(b) for b in mech.actuated]
    start = np.cumsum([6 if mech.floating else 0] + [b.dof for b in bodies])
    row = {b.name: int(start[k]) for k, b in enumerate(bodies)}
    n_rows = int(start[-1])
    blocks = []
    for s in states:
        J = np.zeros((n_rows, len(parameters)))
        for c, (kind, body) in enumerate(parameters):
            k = row[body]
            J[k, c] = {"IA": s.qdd[k], "FV": s.qd[k], "FC": np.sign(s.qd[k]), "FO": 1.0}[kind]
        blocks.append(J)
    return np.vstack(blocks)


def regressor_rank(Y: np.ndarray, joints: np.ndarray | None = None) -> int:
    """The rank of an engine regressor with ten columns per body ([XX..ZZ, MX..MZ, M] of each),
    as dimsym decides ranks (unit columns, linalg.RANK_TOL), after zeroing the columns whose norm
    is below NOISE of the largest of their kind (inertia, first moment, mass: one unit each),
    or whose torque at a parameter of the size the columns were drawn at (BODY_SIZE) is below
    NOISE of the largest such torque (where a whole kind has no effect, as the masses of bodies
    turning about their own origins: its largest column is rounding too): a column of no effect
    computed from differences of torques is rounding, which unit columns would make as large as
    any other. `joints`: the joint parameters' columns (joint_columns), with the others."""
    norms = np.linalg.norm(Y, axis=0).reshape(-1, 10)
    kinds = [slice(0, 6), slice(6, 9), slice(9, 10)]
    torques = norms * np.repeat([BODY_SIZE ** 2, BODY_SIZE, 1.0], [6, 3, 1])
    keep = torques > NOISE * torques.max(initial=0.0)
    for k in kinds:
        keep[:, k] &= norms[:, k] > NOISE * norms[:, k].max(initial=0.0)
    Yn, _ = unit_columns(Y[:, keep.ravel()] if joints is None else np.hstack([Y[:, keep.ravel()], joints]))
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
    return PhysicsReport(engine.name, n, len(result.base_parameters), regressor_rank(Y, joint_columns(mech, states)),
                         error, where, frames, frames_where)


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


