"""Stage 1 for URDF files: robot.urdf -> the mechanism document (`dimsym.io.parse.load` validates it).

The XML is read with the standard library, hardened against untrusted input: a file
above `convert.MAX_SIZE` or one that declares a DOCTYPE or an ENTITY (the way to
billion-laughs and external-entity attacks) is refused before parsing. Each joint
becomes a row whose `origin` is the joint's (named by `convert.Symbols`) and whose
`axis` is the joint's; the row's body is the joint's child link, so the body frame is
the URDF link frame. `continuous` is revolute. A link below a `fixed` joint is lumped
into its parent by default, as in pinocchio's model: it has no row, and the joints below
it are placed by the composite of the placements (named as one origin), so that a sensor
offset and the joint offset that undoes it give 0, not two lengths that a re-drawn
geometry would no longer cancel; `keep_fixed` gives it a welded row with its own parameters.
`<mimic>` on a moving joint becomes a `couplings` entry. The URDF's inertial values
play no part: base parameters depend on the kinematics only (they are checked to be numbers:
check --physics and identify read them).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import InputError
from .convert import MAX_SIZE, MAX_VALUE, Symbols, origin_transform, unique_names

JOINT_KINDS = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}


def read_xml(path: str | Path) -> ET.Element:
    """The root element of an XML file, refusing huge files and DTD declarations."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_SIZE:
            raise InputError(str(path), None, f"the file is {size} bytes; expected at most {MAX_SIZE}")
        text = path.read_bytes()
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the file ({exc.strerror})") from None
    if b"\0" in text:  # UTF-16/32 would hide the declarations from the check below
        raise InputError(str(path), None, "expected a UTF-8 (or ASCII) XML file")
    upper = text.upper()
    if b"<!DOCTYPE" in upper or b"<!ENTITY" in upper:
        raise InputError(str(path), None, "DOCTYPE and ENTITY declarations are refused (untrusted XML)")
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(str(path), None, f"not a valid XML file ({exc})", exc.position[0]) from None


class UrdfReader:
    """Attribute access on URDF elements, every failure an InputError naming the element."""

    def __init__(self, path: str):
        self.path = path

    def error(self, where: str, expected: str) -> InputError:
        return InputError(self.path, where, expected)

    def attr(self, element: ET.Element, name: str, where: str) -> str:
        value = element.get(name)
        if value is None or not value.strip():
            raise self.error(where, f"missing attribute '{name}'")
        return value.strip()

    def child_attr(self, element: ET.Element, tag: str, name: str, where: str) -> str:
        child = element.find(tag)
        if child is None:
            raise self.error(where, f"missing <{tag}>")
        return self.attr(child, name, f"{where}.{tag}")

    def numbers(self, text: str | None, count: int, where: str, default: tuple) -> tuple[float, ...]:
        if text is None:
            return default
        parts = text.split()
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) and abs(v) <= MAX_VALUE for v in values):
            raise self.error(where, f"expected {count} finite numbers below {MAX_VALUE:g} in size, got {text!r}")
        return values


def urdf_inertial(element, rd) -> tuple[float, np.ndarray, np.ndarray] | None:
    """(mass, centre of mass, inertia at it, in link axes) of a <link>, None without <inertial>;
    an InputError naming the number that is not one (urdf_document checks every link's)."""
    inertial = element.find("inertial")
    if inertial is None:
        return None
    where = f"link[{element.get('name')}].inertial"
    mass_el, inertia_el, origin = inertial.find("mass"), inertial.find("inertia"), inertial.find("origin")
    mass = 0.0 if mass_el is None else rd.numbers(mass_el.get("value"), 1, f"{where}.mass", (0.0,))[0]
    xyz = rd.numbers(None if origin is None else origin.get("xyz"), 3, f"{where}.origin.xyz", (0.0, 0.0, 0.0))
    rpy = rd.numbers(None if origin is None else origin.get("rpy"), 3, f"{where}.origin.rpy", (0.0, 0.0, 0.0))
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = (
        [0.0] * 6
        if inertia_el is None
        else [rd.numbers(inertia_el.get(k), 1, f"{where}.inertia.{k}", (0.0,))[0] for k in keys]
    )
    xx, xy, xz, yy, yz, zz = values
    R = origin_transform((0, 0, 0), rpy)[:3, :3]
    I_c = R @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ R.T
    return mass, np.array(xyz), I_c


def urdf_document(path: str | Path, merge_equal: bool = False, keep_fixed: bool = False,  # noqa: C901
                  floating_base: bool = False, name_angles: bool = False) -> dict:
    """The mechanism document (as the YAML loader gives it) of a URDF file; `floating_base`
    puts the root link on a free-flyer joint (`base: floating`) instead of the fixed base."""
    path = str(path)
    root, rd = read_xml(path), UrdfReader(path)
    if root.tag != "robot":
        raise rd.error(root.tag, "expected a URDF file (a <robot> element at the top)")
    links = [rd.attr(link, "name", "link") for link in root.findall("link")]
    if not links:
        raise rd.error("robot", "expected at least one <link> (the file describes no robot)")
    for link_element in root.findall("link"):  # the base parameters do not use them, check --physics and
        urdf_inertial(link_element, rd)  # identify do: a mass="nan" passed, pinocchio's reader printing its errors
    twice = next((n for n in links if links.count(n) > 1), None)
    if twice is not None:  # urdfdom refuses it too; the error named a joint's link as unknown
        raise rd.error(f"link[{twice}]", "given twice; expected each link once")
    joints = root.findall("joint")
    child_of: dict[str, str] = {}
    rows_in: list[tuple] = []
    seen: set[str] = set()
    for element in joints:
        name = rd.attr(element, "name", "joint")
        where = f"joint[{name}]"
        if name in seen:
            raise rd.error(where, "given twice; expected each joint once (a mimic or a closure names it)")
        seen.add(name)
        kind = rd.attr(element, "type", where)
        if kind not in JOINT_KINDS:
            raise rd.error(f"{where}.type", f"expected revolute, continuous, prismatic or fixed, got {kind!r} "
                                            "(planar and floating joints are not supported)")
        parent, child = (rd.child_attr(element, t, "link", where) for t in ("parent", "child"))
        for link in (parent, child):
            if link not in links:
                raise rd.error(where, f"unknown link '{link}'")
        if child in child_of:
            raise rd.error(where, f"the link '{child}' is already the child of joint '{child_of[child]}'")
        child_of[child] = name
        rows_in.append((element, name, JOINT_KINDS[kind], parent, child))
    roots = [link for link in links if link not in child_of]
    if len(roots) != 1:
        raise rd.error("link", f"expected one root link (the fixed base), found {len(roots)}: {', '.join(roots[:5])}")
    if not floating_base and all(r[2] == "fixed" for r in rows_in):
        raise rd.error(
            "joint",
            "expected at least one revolute, continuous or prismatic joint: rigidly joined "
            "links on a fixed base have no dynamics (--floating-base analyses them as one free body)",
        )
    body = dict(zip(links, unique_names(links, taken={"base"})))
    rows = []
    if floating_base:  # the root link is the floating body, with its own parameters
        rows.append({"name": body[roots[0]], "parent": "base", "joint": "fixed",
                     "origin": {"xyz": [0, 0, 0], "rpy": [0, 0, 0]}})
    else:
        body[roots[0]] = "base"
    symbols = Symbols(merge_equal, name_angles)
    joint_rows = dict(zip([r[1] for r in rows_in], unique_names([r[1] for r in rows_in])))
    mimics: list = []
    lumped: dict[str, tuple] = {}  # lumped: link below fixed joints -> (the row carrying it, its frame in that row's)
    for element, name, kind, parent, child in tree_order(rows_in, roots[0], rd):
        where, origin = f"joint[{name}]", element.find("origin")
        xyz = rd.numbers(None if origin is None else origin.get("xyz"), 3, f"{where}.origin.xyz", (0.0, 0.0, 0.0))
        rpy = rd.numbers(None if origin is None else origin.get("rpy"), 3, f"{where}.origin.rpy", (0.0, 0.0, 0.0))
        carrier, above, lumped_joint = lumped.get(parent, (body[parent], None, None))
        if kind == "fixed" and not keep_fixed:  # no row: its placement goes into the rows below it
            own = symbols.transform(joint_rows[name], xyz, rpy)
            lumped[child] = (carrier, own if above is None else above @ own, joint_rows[name])
            continue
        row = {"name": body[child], "parent": carrier, "joint": kind,
               "origin": symbols.origin(joint_rows[name], xyz, rpy) if above is None else
               symbols.below(joint_rows[name], lumped_joint, above, symbols.transform(joint_rows[name], xyz, rpy))}
        if kind == "fixed":
            row["massless"] = False
        else:
            axis_element = element.find("axis")
            written = rd.numbers(None if axis_element is None else axis_element.get("xyz"), 3, f"{where}.axis.xyz",
                                 (1.0, 0.0, 0.0))  # the URDF default
            try:
                axis = symbols.axis(written, f"{where}.axis.xyz")
            except ValueError as exc:
                raise rd.error(f"{where}.axis.xyz", str(exc).split(": ", 1)[1]) from None
            if axis != [0.0, 0.0, 1.0]:
                row["axis"] = axis
            mimic = element.find("mimic")
            if mimic is not None:
                mimics.append((name, body[child], mimic))
        rows.append(row)
    couplings = _couplings(mimics, {r[1]: r for r in rows_in}, body, rd)
    doc = {"name": root.get("name") or Path(path).stem, "gravity": [0, 0, -9.81],
           "lengths": symbols.lengths, "angles": symbols.angles, "bodies": rows}
    if floating_base:
        doc["base"] = "floating"
    if couplings:
        doc["couplings"] = couplings
    if symbols.snapped or symbols.zeroed:
        doc["notes"] = symbols.snap_notes()
    return doc


def tree_order(rows_in: list[tuple], root: str, rd: UrdfReader) -> list[tuple]:
    """The joints, each after the joint of its parent link (file order otherwise)."""
    by_parent: dict[str, list[tuple]] = {}
    for r in rows_in:
        by_parent.setdefault(r[3], []).append(r)
    order, stack = [], [root]
    while stack:
        link = stack.pop()
        children = by_parent.get(link, [])
        order += children
        stack += [r[4] for r in reversed(children)]
    if len(order) != len(rows_in):
        raise rd.error("joint", "the joints do not form a tree below the root link (a loop of links?)")
    return order


def _ending_in(name: str, joints: dict[str, tuple]) -> str:
    """The joints whose names end in `name` after a separator, as the end of a message: a mimic
    that names `index_q1` where the joints are `Left_index_q1` and `Right_index_q1` left out a
    prefix, and which joint it means is the file's to say."""
    similar = sorted(j for j in joints if j.endswith(name) and j[-len(name) - 1] in "_-./:")
    if not similar:
        return ""
    return f"; {', '.join(similar)} end in that name: a prefix left out? name the joint meant"


def _couplings(mimics: list, joints: dict[str, tuple], body: dict[str, str], rd: UrdfReader) -> list[dict]:
    """`q_B = multiplier * q_A + offset` for each mimic joint B of a moving joint A."""
    out = []
    for name, child_body, mimic in mimics:
        where = f"joint[{name}].mimic"
        master = rd.attr(mimic, "joint", where)
        if master not in joints:
            raise rd.error(f"{where}.joint", f"expected the name of a joint of the robot, got {master!r} "
                                             f"(no such joint{_ending_in(master, joints)})")
        if joints[master][2] == "fixed":
            raise rd.error(f"{where}.joint", f"expected a moving joint, got the fixed joint {master!r}")
        ratio, = rd.numbers(mimic.get("multiplier"), 1, f"{where}.multiplier", (1.0,))
        if ratio == 0:  # as a mechanism file's coupling ratio
            raise rd.error(f"{where}.multiplier", "expected a non-zero multiplier (a joint that never moves is a "
                                                  "fixed joint: write it so)")
        offset, = rd.numbers(mimic.get("offset"), 1, f"{where}.offset", (0.0,))
        out.append({"body": child_body, "master": body[joints[master][4]], "ratio": ratio, "offset": offset})
    return out

