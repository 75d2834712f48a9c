"""The identified robot written back: a URDF or MJCF with the identified inertials.

- A URDF source: a copy of it with each row's link given the row's identified <inertial>
  (origin at the centre of mass, the full inertia tensor at it in link axes) and each moving
  joint with identified friction a <dynamics damping="FV" friction="FC">. A link the importer
  lumped into its parent's row (below a fixed joint) loses its <inertial>: the identified
  parameters are those of the rigid union, and belong to the row's link (splitting them
  again would need the part the data cannot see).
- An MJCF source: a copy with each row's body given <inertial pos= mass= fullinertia=>, a
  body lumped into its parent's row an explicit zero inertial (so that MuJoCo does not
  infer one from its geoms), joint `damping` (FV), `frictionloss` (FC) and `armature` (IA);
  compiler attributes that would change the written inertials (inertiafromgeom="true",
  settotalmass, boundmass, boundinertia, balanceinertia) are removed.
- A mechanism file (DH/MDH or origin rows) without loops: a URDF of its kinematics, a link
  per row (the link frame is the row's joint frame; a DH row's body frame, where its
  parameters are, is placed in it by the row's offset), joints in the table's order with the
  table's joint variable (revolute rows as `continuous`, prismatic with placeholder limits:
  the table gives none).
Closed loops of a mechanism file cannot be written (URDF holds no loop; write the loop in
MJCF and identify from that file). Numbers are written with `repr` (every digit).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .feasible import BODY, Body, body_blocks, body_parameters

if TYPE_CHECKING:
    from ..io.mechanism import Mechanism

HEADER = "<?xml version='1.0' encoding='utf-8'?>\n<!-- written by dimsym -->\n"
SUFFIXES = (".urdf", ".xml")
PRISMATIC_LIMIT = 1e3  # metres: the placeholder limits of a prismatic joint of a table
COMPILER_DROPPED = ("settotalmass", "boundmass", "boundinertia", "balanceinertia")


def _num(x: float) -> str:
    return repr(float(x))


def _nums(values) -> str:
    return " ".join(_num(v) for v in values)


def bodies_of(mech: Mechanism, phi: np.ndarray) -> dict[str, Body]:
    """The physical parameters of each row with parameters, by row name."""
    return {name: body_parameters(name, phi[k : k + BODY]) for name, k in body_blocks(mech)}


def joint_values(mech: Mechanism, phi: np.ndarray) -> dict[str, dict[str, float]]:
    """IA/FV/FC of each joint that has them, by row name."""
    out: dict[str, dict[str, float]] = {}
    n_inertial = BODY * sum(not b.massless for b in mech.bodies)
    for k, (kind, body) in enumerate(mech.parameters):
        if k >= n_inertial:
            out.setdefault(body, {})[kind] = float(phi[k])
    return out


def check_principal(bodies: dict[str, Body]) -> None:
    """Every body's principal moments positive and satisfying the triangle inequality (the
    feasible fit's margin makes it strict); anything else is a bug, said plainly."""
    for b in bodies.values():
        I1, I2, I3 = b.principal_moments
        if not (b.mass > 0 and I1 > 0 and I1 + I2 > I3):
            raise InputError(
                None,
                "--export",
                f"body {b.name}: mass {b.mass:.6g}, principal moments "
                f"{b.principal_moments.tolist()} are not physically consistent",
            )


def _inertial_urdf(b: Body, frame: np.ndarray | None = None) -> ET.Element:
    """<inertial> of a body whose frame is `frame` in the link's: at the centre of mass, link axes."""
    frame = np.eye(4) if frame is None else frame
    R, p = frame[:3, :3], frame[:3, 3]
    com, I_c = R @ b.com + p, R @ b.inertia_com @ R.T
    el = ET.Element("inertial")
    ET.SubElement(el, "origin", xyz=_nums(com), rpy="0 0 0")
    ET.SubElement(el, "mass", value=_num(b.mass))
    ET.SubElement(
        el,
        "inertia",
        ixx=_num(I_c[0, 0]),
        ixy=_num(I_c[0, 1]),
        ixz=_num(I_c[0, 2]),
        iyy=_num(I_c[1, 1]),
        iyz=_num(I_c[1, 2]),
        izz=_num(I_c[2, 2]),
    )
    return el


def _replace(parent: ET.Element, tag: str, new: ET.Element | None, first: bool = True) -> None:
    """Remove every <tag> child of parent and put `new` (if any) first (or last)."""
    for old in parent.findall(tag):
        parent.remove(old)
    if new is not None:
        parent.insert(0, new) if first else parent.append(new)


def _text(root: ET.Element) -> str:
    ET.indent(root)
    return HEADER + ET.tostring(root, encoding="unicode") + "\n"


# ---------------------------------------------------------------- URDF source
def urdf_copy(source: Path, mech: Mechanism, phi: np.ndarray, **import_options) -> tuple[str, list[str]]:
    """The source URDF with the identified inertials and friction (module doc), and the joint
    terms it set to 0."""
    from ..io.urdf import read_xml
    from .inertials import urdf_links

    root = read_xml(source)
    carried = urdf_links(source, import_options.get("keep_fixed", False), import_options.get("floating_base", False))
    bodies, joints = bodies_of(mech, phi), joint_values(mech, phi)
    for link in root.findall("link"):
        c = carried[link.get("name")]
        if c.own and c.row in bodies:
            _replace(link, "inertial", _inertial_urdf(bodies[c.row]))
        elif c.row != "base" and c.row in bodies:
            _replace(link, "inertial", None)
    zeroed: list[str] = []
    for joint in root.findall("joint"):
        child = joint.find("child").get("link")
        values = joints.get(carried[child].row, {}) if carried[child].own else {}
        zeroed += _set_dynamics(joint, values)
    return _text(root), zeroed


URDF_JOINT_TERMS = (("damping", "FV"), ("friction", "FC"))  # <dynamics> attribute, dimsym's kind
URDF_MOVING = ("revolute", "continuous", "prismatic")  # the joint types whose <dynamics> act
MJCF_JOINT_TERMS = (("damping", "FV", "dof_damping"), ("frictionloss", "FC", "dof_frictionloss"),
                    ("armature", "IA", "dof_armature"))  # joint attribute, kind, MuJoCo's compiled field


def _set_dynamics(joint: ET.Element, values: dict[str, float]) -> list[str]:
    """damping = FV, friction = FC on a joint's <dynamics> (created when needed), and 0 for
    those the file gives and the fit did not identify: the written robot's torques are then
    the identified model's (W_b phi_b), not those plus the file's. The ones set to 0, said."""
    dynamics, moving = joint.find("dynamics"), joint.get("type") in URDF_MOVING
    attrs = {k: _num(values[v]) for k, v in URDF_JOINT_TERMS if v in values}
    unknown = [k for k, v in URDF_JOINT_TERMS
               if moving and v not in values and dynamics is not None and _nonzero(dynamics.get(k))]
    zeroed = [f"{joint.get('name')} {k} {dynamics.get(k)}" for k in unknown]
    attrs.update({k: "0" for k in unknown})
    if attrs:
        if dynamics is None:
            dynamics = ET.SubElement(joint, "dynamics")
        dynamics.attrib.update(attrs)
    return zeroed


def _nonzero(text: str | None) -> bool:
    """An attribute that is there and not a number 0 (one that is no number counts)."""
    if text is None:
        return False
    try:
        return float(text) != 0
    except ValueError:
        return True


def file_joint_terms(source: Path) -> list[tuple[str, str | None, str | None]]:
    """The joint damping, friction and armature a URDF or MJCF gives (MJCF's as compiled,
    defaults included), and an MJCF's springs, gravity compensation and tendon terms
    (MJCF_PASSIVE), each as ('element attribute value', dimsym's kind or None, the row whose
    joint it is or None): what identify leaves out unless --friction and --armature ask for
    the kind at that row."""
    from ..io.urdf import read_xml

    if source.suffix.lower() == ".urdf":
        return [(f"{j.get('name')} {k} {d.get(k)}", kind, j.find("child").get("link"))
                for j in read_xml(source).findall("joint") if j.get("type") in URDF_MOVING
                for d in [j.find("dynamics")] if d is not None for k, kind in URDF_JOINT_TERMS if _nonzero(d.get(k))]
    from ..io.mjcf_files import compile_model
    from .inertials import mjcf_joint_rows

    model = compile_model(source)
    rows = mjcf_joint_rows(source, model)
    return [(_joint_term(model, j, attr, values), kind, rows.get(j))
            for j in range(model.njnt) for attr, kind, field in MJCF_JOINT_TERMS
            for values in [_dof_values(model, j, field)] if values.any()] + \
        [(text, None, None) for text in _mjcf_passive(model, None)]


MJCF_PASSIVE = {"joint": (("stiffness", "jnt_stiffness"),), "body": (("gravcomp", "body_gravcomp"),),
                "tendon": (("damping", "tendon_damping"), ("stiffness", "tendon_stiffness"),
                           ("frictionloss", "tendon_frictionloss"), ("armature", "tendon_armature"))}
# the compiled terms no parameter of dimsym's stands for (springs, gravity compensation, a tendon's): each is off
# in check --physics' copy, and set to 0 by the export


def _mjcf_passive(model, elements: dict[str, list[ET.Element]] | None) -> list[str]:
    """The MJCF_PASSIVE terms of the compiled model that are not 0, as 'element attribute value';
    with `elements` (the joint, body and tendon elements in MuJoCo's order), each set to 0 there
    (a joint's springdamper too, which would give it stiffness and damping again)."""
    import mujoco

    kinds = {"joint": mujoco.mjtObj.mjOBJ_JOINT, "body": mujoco.mjtObj.mjOBJ_BODY, "tendon": mujoco.mjtObj.mjOBJ_TENDON}
    out = []
    for element, terms in MJCF_PASSIVE.items():
        for attr, field in terms:
            values = np.asarray(getattr(model, field, np.zeros(0)), dtype=float)
            start = 1 if element == "body" else 0  # the world body has no element
            for k in np.flatnonzero(values[start:] != 0) + start:
                name = mujoco.mj_id2name(model, kinds[element], int(k)) or f"{element} {k}"
                out.append(f"{name} {attr} {values[k]:g}")
                if elements is not None and k - start < len(elements[element]):
                    elements[element][k - start].set(attr, "0")
                    if element == "joint":
                        elements[element][k - start].set("springdamper", "0 0")
    return out


def listed(items: list[str], most: int = 6) -> str:
    """The first `most` items, and how many more."""
    more = f", and {len(items) - most} more" if len(items) > most else ""
    return ", ".join(items[:most]) + more


def joint_terms_note(source: Path, mech: Mechanism) -> str | None:
    """The joint damping, friction and armature of a URDF or MJCF that the fit leaves out (a
    kind --friction or --armature did not ask, or a joint they do not reach: a passive, coupled
    or ball joint), and an MJCF's springs, gravity compensation and tendon terms, said: the
    estimate absorbs what it can of their torques. None where there are none, or the source
    is a mechanism file."""
    from ..io.mechanism import FRICTION_PARAMETER

    if source.suffix.lower() not in SUFFIXES:
        return None
    kinds, reached = set(mech.joint_parameter_kinds), set(mech.joint_parameter_bodies)
    left = [(text, kind, row) for text, kind, row in file_joint_terms(source)
            if kind is None or kind not in kinds or row not in reached]
    if not left:
        return None
    missing = {kind for _, kind, row in left if kind is not None and row in set(mech.actuated)}
    friction = [k for k, v in FRICTION_PARAMETER.items() if v in missing]
    flags = ([f"--friction {','.join(friction)}"] if friction else []) + (["--armature"] if "IA" in missing else [])
    hint = f" ({' and '.join(flags)} identify those of the actuated joints)" if flags else ""
    return (f"{source}: the file has joint terms the fit leaves out (no parameters of it stand for them): "
            f"{listed([text for text, _, _ in left])}; the estimate absorbs what it can of their torques{hint}")


def _dof_values(model, j: int, field: str) -> np.ndarray:
    """A compiled per-dof field (dof_damping, ...) of joint j's degrees of freedom."""
    n = {0: 6, 1: 3}.get(int(model.jnt_type[j]), 1)  # free, ball, slide / hinge
    start = int(model.jnt_dofadr[j])
    return np.asarray(getattr(model, field)[start:start + n])


def _joint_term(model, j: int, attr: str, values: np.ndarray) -> str:
    """'joint attribute value' of a compiled joint term (its largest over the joint's dofs)."""
    import mujoco

    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint {j}"
    return f"{name} {attr} {float(np.abs(values).max()):g}"


# ---------------------------------------------------------------- MJCF source
def _xml_bodies(root: ET.Element) -> list[ET.Element]:
    """The <body> elements under <worldbody> in document order (through <frame> elements):
    MuJoCo numbers its bodies so."""
    out = []

    def visit(element):
        for child in element:
            if child.tag == "body":
                out.append(child)
            if child.tag in ("body", "frame"):
                visit(child)

    for world in root.findall("worldbody"):
        visit(world)
    return out


def _xml_joints(bodies: list[ET.Element]) -> list[ET.Element]:
    """The <joint> elements of the bodies, in MuJoCo's joint order (body by body)."""
    return [j for b in bodies for j in b if j.tag in ("joint", "freejoint")]


def mjcf_copy(source: Path, mech: Mechanism, phi: np.ndarray, **import_options) -> tuple[str, list[str]]:
    """The source MJCF with the identified inertials and joint friction (module doc), and the
    joint terms it set to 0."""
    from ..io.mjcf_files import compile_model
    from ..io.urdf import read_xml
    from .inertials import mjcf_bodies, mjcf_joint_rows

    model, root = compile_model(source), read_xml(source)
    elements = _xml_bodies(root)
    if (
        len(elements) != model.nbody - 1
        or len(_xml_joints(elements)) != model.njnt
        or any(root.find(f".//{tag}") is not None for tag in ("include", "replicate", "attach"))
    ):
        raise InputError(
            str(source),
            "--export",
            "its bodies cannot be matched one to one with the compiled "
            "model's (include, replicate or attach): export is not supported",
        )
    keep_fixed, floating = import_options.get("keep_fixed", False), import_options.get("floating_base", False)
    bodies = bodies_of(mech, phi)
    for element, c in zip(elements, mjcf_bodies(model, keep_fixed, floating, str(source))[1:], strict=True):
        if c.own and c.row in bodies:
            b = bodies[c.row]
            c_I = b.inertia_com
            _replace(
                element,
                "inertial",
                ET.Element(
                    "inertial",
                    pos=_nums(b.com),
                    mass=_num(b.mass),
                    fullinertia=_nums([c_I[0, 0], c_I[1, 1], c_I[2, 2], c_I[0, 1], c_I[0, 2], c_I[1, 2]]),
                ),
            )
        elif c.row != "base" and c.row in bodies:
            _replace(element, "inertial", ET.Element("inertial", pos="0 0 0", mass="0", diaginertia="0 0 0"))
    joint_elements = _xml_joints(elements)
    zeroed = _mjcf_friction(joint_elements, model, mjcf_joint_rows(source, model, keep_fixed, floating),
                            joint_values(mech, phi))
    tendons = [t for group in root.findall("tendon") for t in group if t.tag in ("fixed", "spatial")]
    zeroed += _mjcf_passive(model, {"joint": joint_elements, "body": elements,
                                    "tendon": tendons if len(tendons) == model.ntendon else []})
    for compiler in root.findall("compiler"):
        for attr in COMPILER_DROPPED:
            compiler.attrib.pop(attr, None)
        if compiler.get("inertiafromgeom") == "true":
            compiler.set("inertiafromgeom", "auto")
    return _text(root), zeroed


def _mjcf_friction(elements: list[ET.Element], model, joint_rows: dict[int, str], joints: dict[str, dict]
                   ) -> list[str]:
    """damping = FV, frictionloss = FC, armature = IA on each hinge and slide joint (a ball's
    three rows have no one scalar to go to), and 0 on every joint (but a <freejoint>) for
    those the compiled file gives and the fit did not identify, as _set_dynamics. The ones
    set to 0, said."""
    zeroed = []
    for j, element in enumerate(elements):
        identified = joints.get(joint_rows[j], {}) if j in joint_rows else {}
        for attr, kind, field in MJCF_JOINT_TERMS:
            if kind in identified:
                element.set(attr, _num(identified[kind]))
            elif element.tag == "joint" and (values := _dof_values(model, j, field)).any():
                element.set(attr, "0")
                zeroed.append(_joint_term(model, j, attr, values))
            if attr == "damping" and element.tag == "joint" and element.get("damping") is not None:
                element.set("springdamper", "0 0")  # else it sets the damping again from the new inertia
    return zeroed


# ---------------------------------------------------------------- mechanism file
def table_urdf(mech: Mechanism, phi: np.ndarray) -> str:
    """A URDF of a mechanism file's kinematics with the identified inertials (module doc)."""
    from ..numeric.model import row_transforms

    if mech.closures or mech.couplings:
        raise InputError(mech.path, "--export", "loops and couplings are not written to URDF (check_mechanism)")
    bodies, joints = bodies_of(mech, phi), joint_values(mech, phi)
    root = ET.Element("robot", name=mech.name)
    ET.SubElement(root, "link", name="base")
    offsets = {"base": np.eye(4)}
    for b, (placement, offset) in zip(mech.bodies, row_transforms(mech, mech.geometry), strict=True):
        link = ET.SubElement(root, "link", name=b.name)
        if b.name in bodies:
            link.append(_inertial_urdf(bodies[b.name], offset))
        _table_joint(root, b, offsets[b.parent] @ placement, joints.get(b.name, {}))
        offsets[b.name] = offset
    return _text(root)


def _table_joint(root: ET.Element, b, origin: np.ndarray, values: dict[str, float]) -> None:
    """The URDF joint of a row: its origin in the parent's link frame, axis, type."""
    from ..io.convert import rpy_from_matrix

    kind = {"revolute": "continuous", "prismatic": "prismatic", "fixed": "fixed"}[b.joint]
    joint = ET.SubElement(root, "joint", name=f"joint_{b.name}", type=kind)
    ET.SubElement(joint, "parent", link=b.parent)
    ET.SubElement(joint, "child", link=b.name)
    ET.SubElement(joint, "origin", xyz=_nums(origin[:3, 3]), rpy=_nums(rpy_from_matrix(origin[:3, :3])))
    if b.joint != "fixed":
        ET.SubElement(joint, "axis", xyz=_nums(b.axis))
    if b.joint == "prismatic":
        ET.SubElement(
            joint, "limit", lower=_num(-PRISMATIC_LIMIT), upper=_num(PRISMATIC_LIMIT), effort="0", velocity="0"
        )
    _set_dynamics(joint, values)


# ---------------------------------------------------------------- the entry
def check_suffix(source: Path, target: Path) -> None:
    """Refuse, before any work, an export the source's format cannot give."""
    suffix, kind = target.suffix.lower(), source.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(str(target), "--export", "expected a .urdf or an .xml (MJCF) file name")
    if kind in SUFFIXES and suffix != kind:
        raise InputError(
            str(target),
            "--export",
            f"the source is {'URDF' if kind == '.urdf' else 'MJCF'}: "
            f"export to a {kind} file (no conversion between the formats)",
        )
    if kind not in SUFFIXES and suffix != ".urdf":
        raise InputError(str(target), "--export", "a mechanism file is written as URDF (.urdf)")


def check_mechanism(source: Path, target: Path, mech: Mechanism) -> None:
    """Refuse a mechanism file whose structure URDF cannot hold (loops, couplings, spherical joints)."""
    if source.suffix.lower() in SUFFIXES:
        return
    if mech.closures:
        raise InputError(
            str(target),
            "--export",
            "a closed loop cannot be written as URDF (it holds trees only); "
            "write the mechanism in MJCF and identify from that file",
        )
    if mech.couplings:
        raise InputError(str(target), "--export", "couplings of a mechanism file are not written to URDF")
    if mech.spherical:
        raise InputError(str(target), "--export", f"URDF has no spherical joint ({mech.spherical[0]} turns on "
                                                  "one); write the mechanism in MJCF (a ball joint) and identify "
                                                  "from that file")


def export_text(source: Path, mech: Mechanism, phi: np.ndarray, **import_options) -> tuple[str, list[str]]:
    """The exported file's text for identified standard parameters phi (consistent), and the
    joint terms of the source it set to 0 ('joint attribute value', _set_dynamics)."""
    check_principal(bodies_of(mech, phi))
    kind = source.suffix.lower()
    if kind == ".urdf":
        return urdf_copy(source, mech, phi, **import_options)
    if kind == ".xml":
        return mjcf_copy(source, mech, phi, **import_options)
    return table_urdf(mech, phi), []
