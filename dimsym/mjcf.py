"""Stage 1 for MuJoCo models: robot.xml -> the mechanism document (`mechanism.load` validates it).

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

from pathlib import Path

import numpy as np

from .convert import MAX_SIZE, Symbols, unique_names, unit_axis
from .errors import InputError

HINGE, SLIDE, BALL, FREE = 3, 2, 1, 0  # mjtJoint
CONNECT, WELD, JOINT = 0, 1, 2  # mjtEq
OBJ_SITE = 6  # mjtObj


def _mujoco():
    try:
        import mujoco
    except ModuleNotFoundError:
        raise InputError(None, None, "reading MJCF needs the mujoco package: pip install 'dimsym[mjcf]'") from None
    return mujoco


def compile_model(path: str | Path):
    """The compiled MuJoCo model of an MJCF file (size-limited; MuJoCo's errors as InputError)."""
    mujoco, path = _mujoco(), Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the file ({exc.strerror})") from None
    if size > MAX_SIZE:
        raise InputError(str(path), None, f"the file is {size} bytes; expected at most {MAX_SIZE}")
    text = path.read_bytes().upper()
    if b"\0" in text:
        raise InputError(str(path), None, "expected a UTF-8 (or ASCII) XML file")
    if b"<!DOCTYPE" in text or b"<!ENTITY" in text:
        raise InputError(str(path), None, "DOCTYPE and ENTITY declarations are refused (untrusted XML)")
    _check_file_references(path)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(str(path), None, f"MuJoCo cannot compile it: {str(exc).strip()}".replace("\n", " ")) from None


def _check_file_references(path: Path) -> None:
    """MuJoCo reads every file an MJCF names (`<include>`, meshes, textures, height fields):
    an untrusted model may name only regular files of bounded size inside its own folder,
    so it can neither read elsewhere on the machine nor hang on a device such as /dev/zero."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(str(path), None, f"not a valid XML file ({exc})") from None
    folder = path.resolve().parent
    for element in root.iter():
        for attribute in ("meshdir", "texturedir", "assetdir"):
            if element.get(attribute) is not None:
                raise InputError(str(path), f"{element.tag}.{attribute}", "asset folders are refused; keep the "
                                 "files beside the model and name them relative to it")
        name = element.get("file")
        if name is None:
            continue
        target = (folder / name).resolve()
        if folder not in target.parents or not target.is_file() or target.stat().st_size > MAX_SIZE:
            raise InputError(str(path), f"{element.tag}.file", f"{name!r}: expected a regular file of at most "
                             f"{MAX_SIZE} bytes inside the model's folder")


def _rotation(quat) -> np.ndarray:
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _pose(pos, quat=(1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _rotation(quat), pos
    return T


def mjcf_document(path: str | Path, merge_equal: bool = False, keep_fixed: bool = False,
                  floating_base: bool = False) -> dict:
    """The mechanism document (as the YAML loader gives it) of an MJCF file."""
    mujoco, path = _mujoco(), str(path)
    m = compile_model(path)
    name = lambda kind, i: mujoco.mj_id2name(m, kind, i) or f"{kind.name[6:].lower()}{i}"
    body_names = ["base"] + unique_names([name(mujoco.mjtObj.mjOBJ_BODY, i) for i in range(1, m.nbody)],
                                         taken={"base"})
    joint_names = [name(mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    symbols, rows = Symbols(merge_equal), []
    frame_row = {0: "base"}  # body -> the row whose frame is the MuJoCo body frame
    joint_row: dict[int, str] = {}
    q0 = m.key_qpos[0] - m.qpos0 if m.nkey else None
    taken = set(body_names)
    needed = _needed_bodies(m, keep_fixed)
    for b in range(1, m.nbody):
        if b not in needed:
            continue
        parent, T = frame_row[int(m.body_parentid[b])], _pose(m.body_pos[b], m.body_quat[b])
        joints = list(range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])) if m.body_jntnum[b] else []
        for k, j in enumerate(joints):
            kind = int(m.jnt_type[j])
            if kind not in (HINGE, SLIDE):
                what = "free (a floating body)" if kind == FREE else "ball"
                raise InputError(path, f"joint[{joint_names[j]}]", f"{what} joints are not supported; "
                                                                   "expected hinge or slide joints")
            T = T @ _pose(m.jnt_pos[j])
            last_at_origin = k == len(joints) - 1 and not np.any(m.jnt_pos[j])
            row_name = body_names[b] if last_at_origin else unique_names([f"{body_names[b]}_{joint_names[j]}"], taken)[0]
            taken.add(row_name)
            row = {"name": row_name, "parent": parent, "joint": "revolute" if kind == HINGE else "prismatic",
                   "origin": symbols.frame(row_name, T)}
            axis = unit_axis(m.jnt_axis[j], f"joint[{joint_names[j]}].axis")
            if axis != [0.0, 0.0, 1.0]:
                row["axis"] = axis
            if not last_at_origin:
                row["massless"] = True
            if q0 is not None:
                row["q0"] = float(q0[m.jnt_qposadr[j]])
            rows.append(row)
            joint_row[j], parent, T = row_name, row_name, _pose(-m.jnt_pos[j])
        if not joints or parent != body_names[b]:  # the body's own frame: welded to the last joint row
            row = {"name": body_names[b], "parent": parent, "joint": "fixed", "origin": symbols.frame(body_names[b], T)}
            if not joints:
                row["massless"] = not keep_fixed
            rows.append(row)
        frame_row[b] = body_names[b]
    closures, couplings = _equalities(m, mujoco, path, body_names, joint_names, joint_row, symbols)
    g = [float(v) for v in m.opt.gravity]
    doc = {"name": bytes(m.names).split(b"\0")[0].decode() or Path(path).stem,
           "gravity": g, "lengths": symbols.lengths, "angles": symbols.angles, "bodies": rows}
    if floating_base:
        doc["base"] = "floating"
    if closures:
        doc["closures"] = closures
        actuated = [joint_row[int(j)] for j, t in zip(m.actuator_trnid[:, 0], m.actuator_trntype) if t == 0]
        if not actuated:
            raise InputError(path, "actuator", "a model with loops (equality connect/weld) must name its actuated "
                                               "joints with <actuator> elements")
        doc["actuated"] = list(dict.fromkeys(actuated))
    if couplings:
        doc["couplings"] = couplings
    return doc


def _needed_bodies(m, keep_fixed: bool) -> set[int]:
    """Bodies with a joint at or below them, or named by an equality (the others, welded
    leaves without parameters of their own, carry nothing)."""
    needed = set(range(1, m.nbody)) if keep_fixed else set()
    for e in range(m.neq):
        if int(m.eq_type[e]) in (CONNECT, WELD):
            sites = int(m.eq_objtype[e]) == OBJ_SITE
            needed |= {int(m.site_bodyid[o]) if sites else int(o) for o in (m.eq_obj1id[e], m.eq_obj2id[e])}
    needed |= {b for b in range(1, m.nbody) if m.body_jntnum[b]}
    for b in sorted(needed, reverse=True):  # and every ancestor
        while b > 0:
            needed.add(b)
            b = int(m.body_parentid[b])
    return needed - {0}


def _equalities(m, mujoco, path, body_names, joint_names, joint_row, symbols) -> tuple[list, list]:
    """Closures (connect, weld) and couplings (joint) from the model's active equalities."""
    closures, couplings = [], []
    for e in range(m.neq):
        if not m.eq_active0[e]:
            continue
        label = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_EQUALITY, e) or f"eq{e}"
        where, kind, data = f"equality[{label}]", int(m.eq_type[e]), m.eq_data[e]
        a, b = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if kind == JOINT:
            if b < 0:
                raise InputError(path, where, "a joint equality needs joint2 (a joint held at a constant is not a coupling)")
            if np.any(data[2:5]):
                raise InputError(path, f"{where}.polycoef", f"expected a linear coupling (polycoef c0 c1 0 0 0), "
                                                            f"got {list(data[:5])}")
            couplings.append({"body": joint_row[a], "master": joint_row[b], "ratio": float(data[1]),
                              "offset": float(data[0])})
            continue
        if kind not in (CONNECT, WELD):
            raise InputError(path, where, "expected a connect, weld or joint equality (tendon and flex equalities "
                                          "are not supported)")
        sites = int(m.eq_objtype[e]) == OBJ_SITE
        frames = []
        for side, obj in (("a", a), ("b", b)):
            if sites:
                body, T = int(m.site_bodyid[obj]), _pose(m.site_pos[obj], m.site_quat[obj])
            elif kind == CONNECT:
                body, T = obj, _pose(data[0:3] if side == "a" else data[3:6])
            else:  # weld on bodies: body2's pose in body1 is relpose
                body, T = obj, _pose(data[3:6], data[6:10]) if side == "a" else np.eye(4)
            origin = symbols.frame(f"{label}_{side}", T)
            frames.append({"body": body_names[body], **origin})
        closures.append({"joint": "spherical" if kind == CONNECT else "weld", "a": frames[0], "b": frames[1]})
    return closures, couplings

