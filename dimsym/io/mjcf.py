"""Stage 1 for MuJoCo models: robot.xml -> the mechanism document (`dimsym.io.parse.load` validates it).

The model is compiled by the `mujoco` package (optional extra `mjcf`), which resolves
defaults, `fromto`, euler/axis-angle orientations and includes exactly as MuJoCo does,
and the frames are read from the compiled model: `body_pos`/`body_quat` place a body in
its parent, `jnt_pos`/`jnt_axis` give each joint in the body frame. MuJoCo turns a
joint about its anchor, so a body whose joint sits off the body origin becomes a
massless moving row at the anchor followed by the body's own (welded) row at
`-jnt_pos`; a body with no joint is lumped into its parent unless `keep_fixed`.
dimsym's `q = 0` is the model's reference pose (`q = qpos - qpos0`); the first
`<keyframe>`, if any, gives the nominal configuration `q0`.

Equalities: `connect` -> a spherical closure, `weld` -> a weld closure (both on bodies
or on sites), `joint` with a linear `polycoef` -> a coupling `q1 = c1 q2 + c0`.
Actuated joints are the ones an `<actuator>` drives (needed when there are loops).
"""
from __future__ import annotations

import copy
import math
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from ..errors import InputError
from .convert import SNAP_ANGLE, ZERO_LENGTH, Symbols, pinocchio_quaternion, unique_names
from .mjcf_files import compile_model, import_mujoco

if TYPE_CHECKING:
    pass

HINGE, SLIDE, BALL, FREE = 3, 2, 1, 0  # mjtJoint
CONNECT, WELD, JOINT, TENDON = 0, 1, 2, 3  # mjtEq
TRN_JOINT, TRN_JOINTINPARENT, TRN_TENDON = 0, 1, 3  # mjtTrn
WRAP_JOINT = 1  # mjtWrap
EFC_EQUALITY = 0  # mjtConstraint
OBJ_SITE = 6  # mjtObj


def quaternion_rotation(quat) -> np.ndarray:
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def pose_matrix(pos, quat=(1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quaternion_rotation(quat), pos
    return T


def mjcf_document(path: str | Path, merge_equal: bool = False, keep_fixed: bool = False,
                  floating_base: bool = False, name_angles: bool = False) -> dict:
    """The mechanism document (as the YAML loader gives it) of an MJCF file.

    A root body with a free joint is the floating base (`base: floating`), with its own
    parameters; `floating_base` makes the one root body float where the file has no free
    joint (and changes nothing where it has one)."""
    mujoco, path = import_mujoco(), str(path)
    m = compile_model(path)
    names = ModelNames(m, mujoco)
    symbols = Symbols(merge_equal, name_angles)
    root = floating_root(m, names, path, floating_base)
    if root is not None:
        _refuse_world_closures(m, mujoco, path, names.body[root])
    needed = needed_bodies(m, keep_fixed) | ({root} if root is not None else set())
    rows, joint_row = body_rows(m, names, symbols, path, needed, root, keep_fixed)
    closures, couplings = _equalities(m, mujoco, path, names, joint_row, symbols)
    _coupled_keyframe(m, mujoco, path, rows, couplings, names, joint_row)
    g = _gravity(m, mujoco)
    doc = {"name": _model_name(m, path),
           "gravity": g, "lengths": symbols.lengths, "angles": symbols.angles, "bodies": rows}
    if root is not None:
        doc["base"] = "floating"
    if closures:
        doc["closures"] = closures
        doc["actuated"] = _actuated(m, mujoco, path, names, joint_row, couplings)
    if couplings:
        doc["couplings"] = couplings
    if symbols.snapped or symbols.zeroed:
        doc["notes"] = symbols.snap_notes()
    return doc


def _gravity(m, mujoco) -> list[float]:
    """The gravity MuJoCo applies: `<option gravity>`, or none where `<flag gravity="disable"/>`."""
    if int(m.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY):
        return [0.0, 0.0, 0.0]
    return [float(v) for v in m.opt.gravity]


def _model_name(m, path: str) -> str:
    """The model's name, or the file's stem where the file gives none (MuJoCo's "MuJoCo Model"
    then: only that name sends us back to the file to ask)."""
    name = bytes(m.names).split(b"\0")[0].decode()
    if name != "MuJoCo Model":
        return name
    import xml.etree.ElementTree as ET
    return name if ET.parse(path).getroot().get("model") else Path(path).stem


class ModelNames:
    """Row-safe names of a model's bodies and joints; an unnamed one is named after its body:
    a body after its parent (`link2_child`), a joint after its body and kind (`pelvis_free`,
    `link3_joint`, `link3_ball`)."""

    KIND = {FREE: "free", BALL: "ball", SLIDE: "joint", HINGE: "joint"}

    def __init__(self, m, mujoco):
        given = lambda kind, i: mujoco.mj_id2name(m, kind, i)
        bodies, taken = ["base"], {"base"}
        for b in range(1, m.nbody):  # parents come first in MuJoCo's order
            raw = given(mujoco.mjtObj.mjOBJ_BODY, b) or f"{bodies[int(m.body_parentid[b])]}_child"
            bodies += unique_names([raw], taken)
            taken.add(bodies[-1])
        self.body = bodies
        raw_joints = [given(mujoco.mjtObj.mjOBJ_JOINT, j) or
                      f"{bodies[int(m.jnt_bodyid[j])]}_{self.KIND[int(m.jnt_type[j])]}" for j in range(m.njnt)]
        self.joint = unique_names(raw_joints, set(bodies))
        self.given_joint = [given(mujoco.mjtObj.mjOBJ_JOINT, j) is not None for j in range(m.njnt)]


def floating_root(m, names: ModelNames, path: str, floating_base: bool) -> int | None:
    """The root body that floats: the one with a free joint (MuJoCo allows them on root bodies
    only, as the only joint of their body), or with `floating_base` the only root body of the
    model; None on a fixed base."""
    free = [int(m.jnt_bodyid[j]) for j in range(m.njnt) if int(m.jnt_type[j]) == FREE]
    moving_roots = sorted({_root_of(m, int(m.jnt_bodyid[j])) for j in range(m.njnt)})
    if len(free) > 1:
        raise InputError(path, f"body[{names.body[free[1]]}]", "a second free body (after "
                         f"{names.body[free[0]]}): dimsym analyses one floating base; give each free body its own "
                         "file")
    if not free and not floating_base:
        return None
    if free:
        root = free[0]
    else:
        roots = sorted({_root_of(m, b) for b in range(1, m.nbody)})
        if len(roots) != 1:
            raise InputError(path, "worldbody", "--floating-base needs one root body (the one that floats), found "
                             f"{len(roots)}: {', '.join(names.body[r] for r in roots[:5])}")
        root = roots[0]
        if m.body_jntnum[root]:
            raise InputError(path, f"body[{names.body[root]}]", "--floating-base makes the root body float; expected "
                             f"a root body without joints, got {names.joint[int(m.body_jntadr[root])]} (give the "
                             "root a <freejoint/> instead, or add a jointless root body)")
    others = [r for r in moving_roots if r != root]
    if others:
        raise InputError(path, f"body[{names.body[others[0]]}]", f"a tree fixed to the world beside the floating body "
                         f"{names.body[root]}: a model with a floating base must be one tree")
    return root


def _refuse_world_closures(m, mujoco, path: str, root: str) -> None:
    """A connect or weld to the world (body2 omitted, the world body, or a site of it) on a
    floating base: the free-flyer's frame is not the world's, and a floating base with loops
    has no base regressor of its own, so such a model is refused rather than read wrongly."""
    for e in range(m.neq):
        if not m.eq_active0[e] or int(m.eq_type[e]) not in (CONNECT, WELD):
            continue
        if 0 in _equality_bodies(m, e):
            raise InputError(path, f"equality[{_equality_label(m, mujoco, e)}]",
                             f"a {'connect' if int(m.eq_type[e]) == CONNECT else 'weld'} to the world on a "
                             f"floating base (the root body {root} floats) is not supported; fix the base to the "
                             "world (remove its free joint, no --floating-base), or close the loop between two "
                             "bodies of the robot")


def _equality_bodies(m, e: int) -> tuple[int, int]:
    """The two bodies of connect or weld e (those of its sites, where it names sites; 0: the world)."""
    sites = int(m.eq_objtype[e]) == OBJ_SITE
    a, b = (int(m.site_bodyid[o]) if sites else int(o) for o in (m.eq_obj1id[e], m.eq_obj2id[e]))
    return a, b


def _equality_label(m, mujoco, e: int) -> str:
    """An equality's name, or `eq<index>` (its index among the file's equalities) where unnamed."""
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_EQUALITY, e) or f"eq{e}"


def _root_of(m, b: int) -> int:
    """The root body (a child of the world) above body b."""
    while int(m.body_parentid[b]) != 0:
        b = int(m.body_parentid[b])
    return b


def _has_loops(m) -> bool:
    """Whether the model has an active connect or weld equality (a closed loop)."""
    return any(m.eq_active0[e] and int(m.eq_type[e]) in (CONNECT, WELD) for e in range(m.neq))


def _joint_axes(m, j: int) -> list[tuple[str, list[float] | None, str]]:
    """The rows of joint j as (joint kind, unit axis, suffix): a hinge or slide is one row, a
    ball one spherical row at its anchor. In a model with loops (closed over one-variable
    joints) a ball is three hinges about x, y, z of the body frame at its anchor instead, with
    no length between them: the same base parameters (the rotations, rates and accelerations
    they reach are the ball's, and their torques map to its torque by an invertible Jacobian)."""
    kind = int(m.jnt_type[j])
    if kind == BALL and not _has_loops(m):
        return [("spherical", None, "")]
    if kind == BALL:
        return [("revolute", [1.0, 0.0, 0.0], "x"), ("revolute", [0.0, 1.0, 0.0], "y"),
                ("revolute", [0.0, 0.0, 1.0], "z")]
    return [("revolute" if kind == HINGE else "prismatic", list(m.jnt_axis[j]), "")]


def _keyframe_q0(m, j: int) -> list:
    """The first keyframe's value of joint j in dimsym's coordinates (q = qpos - qpos0): a
    ball's unit quaternion as one value [x, y, z, w] (MuJoCo's w x y z reordered; its qpos0 is
    the identity), or, read as three hinges (a model with loops), the three angles of x-y-z
    rotations from its reference orientation."""
    a = int(m.jnt_qposadr[j])
    if int(m.jnt_type[j]) != BALL:
        return [float(m.key_qpos[0][a] - m.qpos0[a])]
    if not _has_loops(m):
        return [pinocchio_quaternion(m.key_qpos[0][a:a + 4]).tolist()]
    R = quaternion_rotation(m.qpos0[a:a + 4]).T @ quaternion_rotation(m.key_qpos[0][a:a + 4])  # = Rx(x) Ry(y) Rz(z)
    return [float(np.arctan2(-R[1, 2], R[2, 2])), float(np.arcsin(np.clip(R[0, 2], -1, 1))),
            float(np.arctan2(-R[0, 1], R[0, 0]))]


def body_rows(m, names: ModelNames, symbols: Symbols, path: str, needed: set[int], root: int | None,
               keep_fixed: bool) -> tuple[list[dict], dict[int, str]]:
    """The rows of the needed bodies, parents first, and the row of each joint's variable
    (a ball joint's: its last row). MuJoCo turns a joint about its anchor `jnt_pos` (in the
    body frame), so a body whose joint sits off its origin is a massless moving row at the
    anchor followed by the body's own (welded) row back at the origin. Each anchor is named
    once (`L_<row>_anchor_<x|y|z>`; joints of a body at one point share it) and every row
    placed by it says so: the next joint of the
    body at `a_k - a_{k-1}`, the body at `-a_last`, so that re-drawn anchors move the joints and
    leave the body frame where MuJoCo has it (only the first row, at the body pose and its
    anchor, is named as one composite)."""
    rows, joint_row, taken = [], {}, set(names.body)
    frame_row = {0: "base"}  # body -> the row whose frame is the MuJoCo body frame
    anchors: dict[tuple, list] = {}  # (body, anchor): one point of a body, however many joints turn about it

    def anchor(j: int, row_name: str) -> list:
        key = (int(m.jnt_bodyid[j]), tuple(float(v) for v in m.jnt_pos[j]))
        if key not in anchors:
            anchors[key] = [_length_expression(symbols.length(f"L_{row_name}_anchor_{a}", float(v)))
                            for a, v in zip("xyz", m.jnt_pos[j])]
        return anchors[key]

    for b in sorted(needed):
        body = names.body[b]
        if b == root:  # the floating body: its frame is the free-flyer's, wherever the file puts it
            rows.append({"name": body, "parent": "base", "joint": "fixed", "origin": symbols.frame(body, np.eye(4)),
                         "massless": False})
            frame_row[b] = body
            continue
        parent, placed = frame_row[int(m.body_parentid[b])], pose_matrix(m.body_pos[b], m.body_quat[b])
        joints = list(range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]))
        parts = [(j, *axis) for j in joints for axis in _joint_axes(m, j)]
        previous: tuple[int, str] | None = None  # (joint, its first row's name): the anchor the last row stands at
        for k, (j, kind, axis, suffix) in enumerate(parts):
            last_at_origin = k == len(parts) - 1 and not np.any(m.jnt_pos[j])
            stem = f"{body}_{names.joint[j]}" if names.given_joint[j] else names.joint[j]
            row_name = body if last_at_origin else unique_names([f"{stem}_{suffix}" if suffix else stem], taken)[0]
            taken.add(row_name)
            if k == 0:
                origin = _first_row_origin(symbols, row_name, placed, m.jnt_pos[j], partial(anchor, j, row_name))
            elif previous is not None and previous[0] != j:  # the body's next joint, from the last one's anchor
                here = anchor(j, row_name)
                origin = {"xyz": [_text(h - p) for h, p in zip(here, anchor(*previous))], "rpy": [0, 0, 0]}
            else:  # the next axis of a ball joint, at its anchor
                origin = {"xyz": [0, 0, 0], "rpy": [0, 0, 0]}
            if previous is None or previous[0] != j:
                previous = (j, row_name)
            row: dict[str, object] = {"name": row_name, "parent": parent, "joint": kind, "origin": origin}
            axis = None if axis is None else symbols.axis(axis, f"joint[{names.joint[j]}].axis")
            if axis is not None and axis != [0.0, 0.0, 1.0]:
                row["axis"] = axis
            if not last_at_origin:
                row["massless"] = True
            if m.nkey:
                row["q0"] = _keyframe_q0(m, j)["xyz".index(suffix) if suffix else 0]
            rows.append(row)
            joint_row[j], parent = row_name, row_name
        if not joints:  # welded to its parent
            rows.append({"name": body, "parent": parent, "joint": "fixed", "origin": symbols.frame(body, placed),
                         "massless": not keep_fixed})
        elif parent != body and previous is not None:  # the body's own frame, back from the last joint's anchor
            rows.append({"name": body, "parent": parent, "joint": "fixed",
                         "origin": {"xyz": [_text(-a) for a in anchor(*previous)], "rpy": [0, 0, 0]}})
        frame_row[b] = body
    return rows, joint_row


def _first_row_origin(symbols: Symbols, row: str, placed: np.ndarray, at, anchor) -> dict:
    """The origin of a body's first row, at its anchor `at` (body frame) of a body placed at
    `placed`: one composite of the two, except a component where the body's own translation
    is 0 and its rotation takes the anchor there as signed anchor components (axis-aligned):
    that one is the anchor's names (`anchor()`), so the body, back at `-anchor`, keeps its
    0 when the anchor is re-drawn."""
    T = placed @ pose_matrix(at)
    structural = [_signed_anchor(placed[i, :3], at, anchor) if abs(placed[i, 3]) < ZERO_LENGTH else None
                  for i in range(3)]
    T[:3, 3] = [0.0 if s is not None else v for s, v in zip(structural, T[:3, 3])]
    origin = symbols.frame(row, T)
    origin["xyz"] = [v if s is None else _text(s) for v, s in zip(origin["xyz"], structural)]
    return origin


def _signed_anchor(rotation_row: np.ndarray, at, anchor) -> sp.Expr | None:
    """The row times the anchor's names when the row is 0 or +-1 on each named component, else None."""
    named = [k for k in range(3) if abs(float(at[k])) >= ZERO_LENGTH]
    if not named or any(min(abs(rotation_row[k]), abs(abs(rotation_row[k]) - 1)) > SNAP_ANGLE for k in named):
        return None
    signs = {k: round(float(rotation_row[k])) for k in named}
    if not any(signs.values()):
        return sp.Integer(0)
    names = anchor()  # named only when used: an earlier new name changes the order lengths are met in
    return sum((signs[k] * names[k] for k in named), sp.Integer(0))


def _length_expression(value) -> sp.Expr:
    """What `Symbols.length` gives (0, a name, or a minus and a name) as an expression."""
    if isinstance(value, str):
        return -sp.Symbol(value[1:]) if value.startswith("-") else sp.Symbol(value)
    return sp.Integer(value)


def _text(expr: sp.Expr):
    """A document value: 0, a name, or an expression of names the mechanism reader parses."""
    return 0 if expr == 0 else str(expr)


def needed_bodies(m, keep_fixed: bool) -> set[int]:
    """Bodies with a joint at or below them, or named by an equality (the others, welded
    leaves without parameters of their own, carry nothing)."""
    needed = set(range(1, m.nbody)) if keep_fixed else set()
    for e in range(m.neq):
        if int(m.eq_type[e]) in (CONNECT, WELD):
            needed |= set(_equality_bodies(m, e))
    needed |= {b for b in range(1, m.nbody) if m.body_jntnum[b]}
    for b in sorted(needed, reverse=True):  # and every ancestor
        while b > 0:
            needed.add(b)
            b = int(m.body_parentid[b])
    return needed - {0}


def _equalities(
    m, mujoco, path: str, names: ModelNames, joint_row: dict[int, str], symbols: Symbols
) -> tuple[list, list]:
    """Closures (connect, weld) and couplings (joint, fixed tendon) from the model's active equalities."""
    closures, couplings, either_way = [], [], []
    for e in range(m.neq):
        if not m.eq_active0[e]:
            continue
        label = _equality_label(m, mujoco, e)
        where, kind, data = f"equality[{label}]", int(m.eq_type[e]), m.eq_data[e]
        a, b = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if kind in (JOINT, TENDON):
            if np.any(data[2:5]):
                raise InputError(path, f"{where}.polycoef", f"expected a linear coupling (polycoef c0 c1 0 0 0), "
                                                            f"got {' '.join(f'{float(c):g}' for c in data[:5])}")
            body, master, ratio, offset = (_joint_coupling(path, where, a, b, data) if kind == JOINT else
                                           _tendon_coupling(m, names, path, where, a, b, data))
            couplings.append({"body": joint_row[body], "master": joint_row[master], "ratio": ratio, "offset": offset})
            if kind == TENDON and b < 0:  # k1 q1 + k2 q2 = c0: either joint may follow the other
                either_way.append(couplings[-1])
            continue
        if kind not in (CONNECT, WELD):
            raise InputError(path, where, "expected a connect, weld, joint or fixed-tendon equality (flex "
                                          "equalities are not supported)")
        sites = int(m.eq_objtype[e]) == OBJ_SITE
        frames = []
        for side, obj in (("a", a), ("b", b)):
            if sites:
                body, T = int(m.site_bodyid[obj]), pose_matrix(m.site_pos[obj], m.site_quat[obj])
            elif kind == CONNECT:
                body, T = obj, pose_matrix(data[0:3] if side == "a" else data[3:6])
            else:  # weld on bodies: body2's anchor (data[0:3]) sits at relpose (data[3:10]) in body1
                body, T = obj, pose_matrix(data[3:6], data[6:10]) if side == "a" else pose_matrix(data[0:3])
            origin = symbols.frame(f"{label}_{side}", T)
            frames.append({"body": names.body[body], **origin})
        closures.append({"joint": "spherical" if kind == CONNECT else "weld", "a": frames[0], "b": frames[1]})
    return closures, _oriented(couplings, either_way)


def _oriented(couplings: list[dict], either_way: list[dict]) -> list[dict]:
    """The couplings, each of `either_way` (a tendon over two joints, which says nothing of
    which follows) turned round where its follower already follows another coupling and its
    master does not: a joint follows one master, and the tendon's other joint then follows it."""
    for c in either_way:
        followers = {o["body"] for o in couplings if o is not c}
        if c["body"] in followers and c["master"] not in followers:
            c["body"], c["master"] = c["master"], c["body"]
            c["ratio"], c["offset"] = 1.0 / c["ratio"], -c["offset"] / c["ratio"]
    return couplings


def _joint_coupling(path: str, where: str, a: int, b: int, data) -> tuple[int, int, float, float]:
    """A joint equality `q_a = c0 + c1 q_b` (MuJoCo's, relative to qpos0) as (a, b, c1, c0)."""
    if b < 0:
        raise InputError(path, where, "a joint equality needs joint2 (a joint held at a constant is not a coupling)")
    return a, b, float(data[1]), float(data[0])


def _tendon_joints(m, names: ModelNames, path: str, t: int, where: str) -> list[tuple[int, float]]:
    """The (joint, coefficient) pairs of fixed tendon t (its length is sum c_j q_j)."""
    adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
    if any(int(m.wrap_type[w]) != WRAP_JOINT for w in range(adr, adr + num)):
        raise InputError(path, where, f"tendon {_tendon_name(m, t)} is a spatial tendon; only fixed tendons "
                                      "(<fixed> with <joint> entries) are read")
    pairs = [(int(m.wrap_objid[w]), float(m.wrap_prm[w])) for w in range(adr, adr + num)]
    for j, _ in pairs:
        if int(m.jnt_type[j]) not in (HINGE, SLIDE):
            raise InputError(path, where, f"tendon {_tendon_name(m, t)} runs over the {names.KIND[int(m.jnt_type[j])]} "
                                          f"joint {names.joint[j]}; expected hinge or slide joints")
    pairs = [(j, c) for j, c in pairs if c != 0.0]
    if not pairs:
        raise InputError(path, where, f"tendon {_tendon_name(m, t)} has no joint with a non-zero coefficient")
    return pairs


def _tendon_name(m, t: int) -> str:
    import mujoco
    return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"


def _tendon_coupling(
    m, names: ModelNames, path: str, where: str, a: int, b: int, data
) -> tuple[int, int, float, float]:
    """A fixed-tendon equality `L_a = c0 + c1 L_b` as a coupling of two joints: tendon a over
    two joints and no tendon b (`k1 q1 + k2 q2 = c0`), or two tendons of one joint each."""
    first = _tendon_joints(m, names, path, a, where)
    second = _tendon_joints(m, names, path, b, where) if b >= 0 else []
    if b < 0 and len(first) == 2:
        (j1, k1), (j2, k2) = first
        return j1, j2, -k2 / k1, float(data[0]) / k1
    if len(first) == 1 and len(second) == 1:
        (j1, k1), (j2, k2) = first[0], second[0]
        return j1, j2, float(data[1]) * k2 / k1, float(data[0]) / k1
    raise InputError(path, where, "expected a tendon equality that couples two joints: one fixed tendon over two "
                                  "joints (tendon2 absent) or two fixed tendons of one joint each")


def _masters(couplings: list[dict]) -> dict[str, str]:
    """Each coupled row's independent coordinate (following chains of couplings)."""
    master = {c["body"]: c["master"] for c in couplings}

    def follow(row: str) -> str:
        seen = {row}
        while row in master and master[row] not in seen:
            row = master[row]
            seen.add(row)
        return row
    return {row: follow(row) for row in master}


def _actuated(m, mujoco, path: str, names: ModelNames, joint_row: dict[int, str], couplings: list[dict]) -> list[str]:
    """The independent coordinates the model's actuators drive (needed when there are loops): a
    joint's, its master's where the joint is coupled, and a fixed tendon's where all its joints
    follow one coordinate (a coupled actuation: its force f acts on that coordinate as
    f * sum c_j dq_j/dq)."""
    master = _masters(couplings)
    coordinate = lambda j: master.get(joint_row[j], joint_row[j])
    actuated = []
    for i in range(m.nu):
        label = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"actuator{i}"
        where, kind, target = f"actuator[{label}]", int(m.actuator_trntype[i]), int(m.actuator_trnid[i, 0])
        if kind in (TRN_JOINT, TRN_JOINTINPARENT) and int(m.jnt_type[target]) in (BALL, FREE):
            raise InputError(path, where, f"an actuator on the {names.KIND[int(m.jnt_type[target])]} joint "
                                          f"{names.joint[target]} is not read (where there are loops, actuators on "
                                          "hinge and slide joints and on fixed tendons name the actuated joints)")
        if kind in (TRN_JOINT, TRN_JOINTINPARENT):
            actuated.append(coordinate(target))
        elif kind == TRN_TENDON:
            driven = sorted({coordinate(j) for j, _ in _tendon_joints(m, names, path, target, where)})
            if len(driven) != 1:
                _refuse_tendon_across_a_loop(m, mujoco, path, names, target, where)
                raise InputError(path, where, f"its tendon {_tendon_name(m, target)} moves {len(driven)} independent "
                                 f"coordinates ({', '.join(driven)}); one actuator driving several is not supported: "
                                 "couple them with a joint or tendon equality, or give each its own actuator")
            actuated.append(driven[0])
        else:
            raise InputError(path, where, "expected an actuator on a joint or a fixed tendon (slider-crank, site and "
                                          "body transmissions are not read)")
    if not actuated:
        raise InputError(path, "actuator", "a model with loops (equality connect/weld) must name its actuated "
                                           "joints with <actuator> elements on joints or fixed tendons")
    actuated = list(dict.fromkeys(actuated))
    return actuated + _spring_coordinates(m, mujoco, joint_row, actuated)


def _refuse_tendon_across_a_loop(m, mujoco, path: str, names: ModelNames, t: int, where: str) -> None:
    """Refuse an actuator on tendon t over two joints of one closed loop: the loop, not an
    equality, makes them dependent, and the tendon's transmission to the loop's one coordinate
    changes with the configuration (not read)."""
    joints = [j for j, _ in _tendon_joints(m, names, path, t, where)]
    for e in range(m.neq):
        if not (m.eq_active0[e] and int(m.eq_type[e]) in (CONNECT, WELD)):
            continue
        in_loop = [j for j in joints if j in _loop_joints(m, e)]
        if len(in_loop) > 1:
            listed, first = " and ".join(names.joint[j] for j in in_loop), names.joint[in_loop[0]]
            raise InputError(path, where, f"its tendon {_tendon_name(m, t)} runs over joints {listed} of the loop "
                             f"closed by equality[{_equality_label(m, mujoco, e)}]; a tendon actuator across the "
                             "joints of one loop is not supported (its transmission changes with the configuration): "
                             f"actuate one of the loop's joints instead (e.g. a motor on joint {first})")


def _loop_joints(m, e: int) -> set[int]:
    """The joints of the loop closed by connect or weld e: those on the tree path between its two bodies."""
    def chain(b: int) -> list[int]:
        bodies: list[int] = []
        while b != 0:
            bodies, b = bodies + [b], int(m.body_parentid[b])
        return bodies

    first, second = (chain(b) for b in _equality_bodies(m, e))
    bodies = set(first) ^ set(second)
    return {j for b in bodies for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])}


def _spring_coordinates(m, mujoco, joint_row: dict[int, str], actuated: list[str]) -> list[str]:
    """Spring-loaded joints (stiffness > 0) that the actuators leave free, as further independent
    coordinates (their generalized force is the spring's): an underactuated gripper such as the
    Robotiq 2F-85 holds its followers by springs. MuJoCo's own equality Jacobian at qpos0 says
    which are free: each is added, in file order, where it raises the rank of the Jacobian
    stacked on the coordinates chosen so far, until they determine the motion."""
    model = copy.copy(m)  # a dense Jacobian, equalities only
    model.opt.jacobian = int(mujoco.mjtJacobian.mjJAC_DENSE)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    equality = data.efc_J.reshape(-1, model.nv)[: data.nefc][data.efc_type[: data.nefc] == EFC_EQUALITY]
    dof = {row: int(m.jnt_dofadr[j]) for j, row in joint_row.items() if int(m.jnt_type[j]) in (HINGE, SLIDE)}
    rank = lambda rows: np.linalg.matrix_rank(np.vstack([equality, np.eye(model.nv)[[dof[r] for r in rows]]]))
    chosen, added = list(actuated), []
    for j in range(m.njnt):
        row = joint_row.get(j)
        if m.jnt_stiffness[j] > 0 and row in dof and row not in chosen and rank(chosen) < model.nv:
            if rank(chosen + [row]) > rank(chosen):
                chosen.append(row)
                added.append(row)
    return added


def _coupled_keyframe(m, mujoco, path: str, rows: list[dict], couplings: list[dict], names: ModelNames,
                      joint_row: dict[int, str]) -> None:
    """A keyframe's value of a coupled joint is its master's through the coupling: checked, then
    left to the master (the mechanism takes q0 on independent coordinates only)."""
    if not m.nkey:
        return
    by_name = {r["name"]: r for r in rows}
    joint_of = {row: names.joint[j] for j, row in joint_row.items()}
    key = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_KEY, 0) or "0"
    value = {r["name"]: r["q0"] for r in rows if "q0" in r}  # all read before any is left to its master
    for name, q0 in value.items():
        if not all(math.isfinite(v) for v in np.ravel(q0)):
            raise InputError(path, f"keyframe[{key}]", f"joint {joint_of.get(name, name)}: expected a finite value, "
                                                       f"got {q0}")
    for c in couplings:
        expected = c["ratio"] * value[c["master"]] + c["offset"]
        if abs(value[c["body"]] - expected) > 1e-6 * max(1.0, abs(expected)):
            raise InputError(path, f"keyframe[{key}]", f"joint {joint_of[c['body']]} is at {value[c['body']]:.9g} from "
                             f"its reference, but its equality with joint {joint_of[c['master']]} (at "
                             f"{value[c['master']]:.9g}) puts it at {expected:.9g}; expected a keyframe that "
                             "satisfies the equality")
        by_name[c["body"]].pop("q0", None)
