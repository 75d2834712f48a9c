"""Stage 1: a mechanism file (YAML, JSON, TOML, URDF or MJCF) -> a validated `Mechanism`.

Every input error is raised here, as an `InputError` that names the file, the key,
the line where the YAML parser knows it, and what was expected; a URDF or MJCF file is
converted to the same document first (urdf.py, mjcf.py), and an error in that document
names the row of the user's file.
"""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import sympy as sp

from ..errors import InputError
from . import expressions
from .constant_angles import ANGLE_SLOTS, constant_angles, is_twelfths
from .mechanism import (
    BASE_KINDS,
    CLOSURE_KINDS,
    FRICTION_KINDS,
    FRICTION_TRUE,
    IDENTITY_QUATERNION,
    JOINT_KINDS,
    NAME_RE,
    RESERVED,
    SYMBOL_RE,
    Body,
    Closure,
    Coupling,
    Frame,
    Mechanism,
    Options,
    Q,
    Slot,
    dh_transform,
    mdh_transform,
    origin_transform,
)
from .reading import key_text, read_document

IDENTITY = sp.ImmutableMatrix(sp.eye(4))


class _Ctx:
    """What the parser needs to word its messages: the file and the key lines."""

    def __init__(self, path: str | None, lines: dict[tuple, int]):
        self.path, self.lines = path, lines
        self.geometry: dict[str, float] = {}  # the named constants read so far, to evaluate expressions at

    def error(self, key: tuple, expected: str) -> InputError:
        line = None
        for k in range(len(key), 0, -1):  # nearest known line
            if key[:k] in self.lines:
                line = self.lines[key[:k]]
                break
        return InputError(self.path, key_text(key), expected, line)


def parse_expression(text: Any, allowed: dict[str, sp.Symbol], ctx: _Ctx, key: tuple) -> sp.Expr:
    """A number, or an expression of the allowed names by the safe reader (dimsym.io.expressions):
    `pi`, + - * / **, sin cos tan asin acos atan atan2 sqrt exp log Abs."""
    if isinstance(text, bool) or not isinstance(text, (int, float, str)):
        raise ctx.error(key, f"expected a number or an expression, got {_short(text)}")
    if isinstance(text, (int, float)):
        if isinstance(text, float) and not math.isfinite(text):
            raise ctx.error(key, f"expected a finite number, got {_short(text)}")
        if isinstance(text, int) and abs(text) > MAX_MAGNITUDE:
            raise ctx.error(key, f"expected numbers below {MAX_MAGNITUDE:g} in size, got {_short(text)}")
        return _checked_magnitude(sp.Integer(text) if isinstance(text, int) else sp.Float(text), text, ctx, key)
    known = ", ".join(n for n in allowed if n != "q") or "none"
    try:
        expr = expressions.parse(text, allowed, max_magnitude=MAX_MAGNITUDE, at={**ctx.geometry, "q": 0.0},
                                 unknown_hint=f"known: {known} (declare lengths and angles at the top)")
    except expressions.ExpressionError as exc:
        raise ctx.error(key, str(exc)) from None
    return _checked_magnitude(expr, text, ctx, key)


MAX_MAGNITUDE = 1e6  # metres, radians, m/s^2: anything larger is a typo or a unit error
MAX_BODIES = 200  # rows and closures; named lengths and angles: five times as many


def _short(text: Any, width: int = 40) -> str:
    r = repr(text)
    return r if len(r) <= width else r[:width] + "..."


def _checked_magnitude(expr: sp.Expr, text: Any, ctx: _Ctx, key: tuple) -> sp.Expr:
    """The expression, if it evaluates (at the nominal geometry, q = 0) to a finite real value
    of sane size."""
    if any(abs(n) > MAX_MAGNITUDE for n in expr.atoms(sp.Number)):
        raise ctx.error(key, f"expected numbers below {MAX_MAGNITUDE:g} in size, got {_short(text)}")
    values = {s: sp.Float(ctx.geometry.get(str(s), 0.0)) for s in expr.free_symbols}  # q = 0
    try:
        value = complex(expr.xreplace(values).evalf(30))
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        value = math.nan
    if value.imag != 0 or not math.isfinite(value.real):
        raise ctx.error(key, f"the expression {_short(text)} is not a finite real number at the nominal geometry")
    value = value.real
    if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        raise ctx.error(key, f"expected a finite value below {MAX_MAGNITUDE:g} in size, got {_short(text)}")
    return expr


def _constant(value: Any, ctx: _Ctx, key: tuple) -> float:
    expr = parse_expression(value, {}, ctx, key)
    return float(expr)


def _mapping(value, ctx, key, allowed: set, required: frozenset | set = frozenset()) -> dict:
    if value is None and not key:
        raise ctx.error(key, "the file is empty; expected a mapping with name and bodies (docs/FORMAT.md)")
    if not isinstance(value, dict):
        what = "nothing" if value is None else f"a {type(value).__name__}"
        raise ctx.error(key, f"expected a mapping, got {what}")
    unknown = sorted(set(value) - allowed, key=str)
    if unknown:
        raise ctx.error(key + (unknown[0],), f"unknown key; expected one of {', '.join(sorted(allowed))}")
    missing = sorted(required - set(value))
    if missing:
        raise ctx.error(key, f"missing key '{missing[0]}'")
    return value


def _name(value, ctx, key) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if not isinstance(value, str) or not NAME_RE.fullmatch(value):
        raise ctx.error(key, f"expected a name of letters, digits and _, got {_short(value)}")
    return value


def _symbol_table(data, ctx, section) -> dict[str, float]:
    raw = data.get(section) or {}
    raw = _mapping(raw, ctx, (section,), set(raw) if isinstance(raw, dict) else set())
    if len(raw) > 5 * MAX_BODIES:
        raise ctx.error((section,), f"expected at most {5 * MAX_BODIES} named {section}, got {len(raw)}")
    out = {}
    for name, value in raw.items():
        if not isinstance(name, str) or not SYMBOL_RE.fullmatch(name) or name in RESERVED or name.startswith("__"):
            raise ctx.error((section, name), "expected an identifier (a letter or _, then letters, digits, _) that "
                                             "is not reserved (q, pi, the functions sin cos tan asin acos atan "
                                             "atan2 sqrt exp log Abs, base, E, I, S, N, O, Q, sympy's Integer, "
                                             "Float, Rational, Symbol, Add, Mul, Pow, a Python keyword, or a name "
                                             f"starting with __), got {_short(name)}")
        out[name] = _constant(value, ctx, (section, name))
    return out


def _q_slot(expr: sp.Expr, ctx, key) -> sp.Expr:
    """The constant offset of a slot written `q + offset`."""
    offset = sp.expand(expr - Q)
    if offset.has(Q):
        raise ctx.error(key, f"the joint variable must appear as q plus a constant offset, got {_short(str(expr))}")
    return offset


def _dh_body_transform(row, ctx, key, convention, syms, freed) -> tuple[sp.ImmutableMatrix, ...]:
    """Placement and offset of a DH row, and the same with each slot value as `slot` gives it."""
    keys = {"alpha", "a", "theta", "d"} | ({"gamma", "b"} if convention == "mdh" else set())
    allowed = {**syms, "q": Q}
    vals = {}
    for k in keys:
        if k in row:
            vals[k] = parse_expression(row[k], allowed, ctx, key + (k,))
        elif k in ("gamma", "b"):
            vals[k] = sp.Integer(0)
        else:
            raise ctx.error(key, f"missing key '{k}' (a {convention} row gives alpha, a, theta, d, or origin)")
    joint = row["joint"]
    slot = {"revolute": "theta", "prismatic": "d"}.get(joint)
    for k, v in vals.items():
        if v.has(Q) and k != slot:
            want = f"q belongs in '{slot}' for a {joint} joint" if slot else "a fixed joint has no variable q"
            raise ctx.error(key + (k,), want)
    if slot and not vals[slot].has(Q):
        raise ctx.error(key + (slot,), f"a {joint} joint needs its variable q in '{slot}' (e.g. q or q - pi/2)")
    if slot:
        vals[slot] = _q_slot(vals[slot], ctx, key + (slot,))
    return (*_dh_transforms(vals, convention), *_dh_transforms(
        {k: freed(k, v, "angle" if k in ANGLE_SLOTS else "length") for k, v in vals.items()}, convention))


def _dh_transforms(vals: dict[str, sp.Expr], convention: str) -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]:
    al, a, th, d = vals["alpha"], vals["a"], vals["theta"], vals["d"]
    if convention == "mdh":
        return mdh_transform(vals["gamma"], vals["b"], al, a, th, d), IDENTITY
    return IDENTITY, dh_transform(th, d, a, al)


def _frame(value, ctx, key, syms, body_names) -> Frame:
    value = _mapping(value, ctx, key, {"body", "xyz", "rpy"}, {"body"})
    body = _name(value["body"], ctx, key + ("body",))
    if body != "base" and body not in body_names:
        raise ctx.error(key + ("body",), f"unknown body '{body}'; expected base or one of {', '.join(body_names)}")
    return Frame(body, _triple(value.get("xyz", [0, 0, 0]), ctx, key + ("xyz",), syms),
                 _triple(value.get("rpy", [0, 0, 0]), ctx, key + ("rpy",), syms))


def _triple(value, ctx, key, syms):
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ctx.error(key, f"expected a list of three values, got {_short(value)}")
    return tuple(parse_expression(v, syms, ctx, key + (i,)) for i, v in enumerate(value))


def _body(row, i, ctx, convention, syms, slots: list[Slot]) -> Body:
    key = ("bodies", i)
    allowed = {"name", "parent", "joint", "alpha", "a", "theta", "d", "origin", "massless", "q0", "axis"}
    if convention == "mdh":
        allowed |= {"gamma", "b"}
    row = _mapping(row, ctx, key, allowed, {"name", "parent", "joint"})
    name = _name(row["name"], ctx, key + ("name",))
    if name == "base":
        raise ctx.error(key + ("name",), "'base' is the fixed base; give the body another name")
    parent = _name(row["parent"], ctx, key + ("parent",))
    joint = row["joint"]
    if joint not in JOINT_KINDS:
        raise ctx.error(key + ("joint",), f"expected one of {', '.join(JOINT_KINDS)}, got {_short(joint)}")

    def freed(slot_key: str, value: sp.Expr, kind: str) -> sp.Expr:
        return _slot_value(value, kind, f"_{slot_key}_{name}", slots)

    dh_keys = sorted(set(row) & {"alpha", "a", "theta", "d", "gamma", "b"})
    if joint == "spherical" and dh_keys:
        raise ctx.error(key + (dh_keys[0],), "a spherical joint row is placed by origin (a DH row has one joint "
                                             "variable q)")
    if "origin" in row or joint == "spherical":
        if dh_keys:
            raise ctx.error(key + (dh_keys[0],), "a row gives either DH keys or origin, not both")
        frame = _mapping(row.get("origin", {}), ctx, key + ("origin",), {"xyz", "rpy"})
        xyz = _triple(frame.get("xyz", [0, 0, 0]), ctx, key + ("origin", "xyz"), syms)
        rpy = _triple(frame.get("rpy", [0, 0, 0]), ctx, key + ("origin", "rpy"), syms)
        placement, offset = origin_transform(xyz, rpy), IDENTITY
        free_placement = origin_transform([freed(k, v, "length") for k, v in zip("xyz", xyz)],
                                          [freed(k, v, "rpy") for k, v in zip(("roll", "pitch", "yaw"), rpy)])
        free_offset = offset
    else:
        placement, offset, free_placement, free_offset = _dh_body_transform(row, ctx, key, convention, syms, freed)
    massless = row.get("massless", False)
    if not isinstance(massless, bool):
        raise ctx.error(key + ("massless",), f"expected true or false, got {_short(massless)}")
    q0 = _quaternion(row.get("q0"), ctx, key + ("q0",)) if joint == "spherical" else \
        _constant(row.get("q0", 0), ctx, key + ("q0",))
    if joint == "fixed" and "q0" in row:
        raise ctx.error(key + ("q0",), "a fixed joint has no variable to set")
    axis = _axis(row, joint, ctx, key)
    return Body(name, parent, joint, placement, offset, massless, q0, "q0" in row, axis, free_placement, free_offset)


def _axis(row, joint, ctx, key) -> tuple[float, float, float]:
    """The row's joint axis: a unit vector of constants in the joint frame (default z)."""
    if "axis" not in row:
        return (0.0, 0.0, 1.0)
    if joint in ("fixed", "spherical"):
        raise ctx.error(key + ("axis",), f"a {joint} joint has no axis")
    value = row["axis"]
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ctx.error(key + ("axis",), f"expected a list of three numbers (a unit vector), got {_short(value)}")
    axis = tuple(_constant(v, ctx, key + ("axis", i)) for i, v in enumerate(value))
    norm = math.sqrt(sum(v * v for v in axis))
    if abs(norm - 1) > AXIS_TOL:
        raise ctx.error(key + ("axis",), f"expected a unit vector, got {_short(value)} (length {norm:.6g})")
    x, y, z = (v / norm for v in axis)
    return x, y, z


AXIS_TOL = 1e-6  # how far from 1 the length of a written axis may be (rounding of printed unit vectors)
QUATERNION_TOL = 1e-6  # likewise for a spherical joint's q0


def _quaternion(value, ctx, key) -> tuple[float, float, float, float]:
    """A spherical joint's q0: a unit quaternion [x, y, z, w] (pinocchio's order; default the
    identity), normalised."""
    if value is None:
        return IDENTITY_QUATERNION
    if not isinstance(value, (list, tuple)) or len(value) != 4:
        raise ctx.error(key, f"expected a unit quaternion [x, y, z, w] (four numbers), got {_short(value)}")
    quaternion = tuple(_constant(v, ctx, key + (i,)) for i, v in enumerate(value))
    norm = math.sqrt(sum(v * v for v in quaternion))
    if abs(norm - 1) > QUATERNION_TOL:
        raise ctx.error(key, f"expected a unit quaternion [x, y, z, w], got {_short(value)} (length {norm:.6g})")
    x, y, z, w = (v / norm for v in quaternion)
    return x, y, z, w


def _slot_value(value: sp.Expr, kind: str, name: str, slots: list[Slot]) -> sp.Expr:
    """`value` itself when it is a bare named constant (or minus one), or structural (0; an angle
    that is a multiple of pi/2, which decides which axes are parallel, or such a multiple plus
    or minus a named angle; an rpy entry that is a number of the file and no multiple of
    pi/12), else the symbol of a new Slot (kind: length, angle, or rpy for an rpy entry).
    An rpy number made a slot would be re-drawn, and a weight over a few rpy triples is then
    a trig sum over all their angles, which no fit holds; fixed, its sin and cos are numbers
    of the weights."""
    if isinstance(value, sp.Symbol) or value == 0 or (-value).is_Symbol:
        return value
    if kind == "rpy":
        if not value.free_symbols and not is_twelfths(float(value)):
            return value
        kind = "angle"
    if kind == "angle" and len(value.free_symbols) <= 1:  # +-th + k pi/2: sin, cos are +-those of th
        (name_symbol,) = value.free_symbols or {None}
        rest = value if name_symbol is None else value - value.coeff(name_symbol) * name_symbol
        unit = 1 if name_symbol is None else value.coeff(name_symbol)
        if unit in (1, -1) and not rest.free_symbols and abs(math.remainder(float(rest), math.pi / 2)) < 1e-12:
            return value
    slots.append(Slot(name, kind, _exact_decimal(value)))
    return sp.Symbol(name)


def _exact_decimal(value: sp.Expr) -> sp.Expr:
    """A decimal of the file (0.109) as the exact rational it denotes (109/1000)."""
    if isinstance(value, sp.Float):
        return sp.Rational(repr(float(value)))
    return value.xreplace({f: sp.Rational(repr(float(f))) for f in value.atoms(sp.Float)})


def _sorted_bodies(bodies: list[Body], ctx) -> tuple[Body, ...]:
    names = [b.name for b in bodies]
    for i, b in enumerate(bodies):
        if names.count(b.name) > 1:
            raise ctx.error(("bodies", i, "name"), f"the body name '{b.name}' is used twice")
        if b.parent != "base" and b.parent not in names:
            raise ctx.error(("bodies", i, "parent"), f"unknown parent '{b.parent}'; expected base or a body name")
    placed, order, pending = {"base"}, [], list(bodies)
    while pending:  # file order, each body after its parent
        ready = next((b for b in pending if b.parent in placed), None)
        if ready is None:
            i = names.index(pending[0].name)
            raise ctx.error(("bodies", i, "parent"), "the parents form a cycle; close loops with `closures`")
        order.append(ready)
        placed.add(ready.name)
        pending.remove(ready)
    return tuple(order)


def _options(data, ctx) -> Options:
    raw = _mapping(data.get("options") or {}, ctx, ("options",),
                   {"friction", "armature", "joint_parameters", "dependent"})
    friction = raw.get("friction", [])
    if friction is True:
        friction = list(FRICTION_TRUE)
    if friction is False or friction is None:
        friction = []
    if not isinstance(friction, list) or any(f not in FRICTION_KINDS for f in friction):
        raise ctx.error(
            ("options", "friction"), f"expected a list of {', '.join(FRICTION_KINDS)}, got {_short(friction)}"
        )
    armature = raw.get("armature", False)
    if not isinstance(armature, bool):
        raise ctx.error(("options", "armature"), f"expected true or false, got {_short(armature)}")
    jp = raw.get("joint_parameters", "actuated")
    if jp not in ("actuated", "all"):
        raise ctx.error(("options", "joint_parameters"), f"expected actuated or all, got {_short(jp)}")
    dependent = raw.get("dependent", [])
    if not isinstance(dependent, list) or not all(isinstance(d, str) for d in dependent):
        raise ctx.error(("options", "dependent"), f"expected a list of parameter names, got {_short(dependent)}")
    ordered = tuple(f for f in FRICTION_KINDS if f in friction)
    return Options(ordered, armature, jp, tuple(dependent))


def parse_mechanism(data: Any, path: str | None = None, lines: dict | None = None) -> Mechanism:  # noqa: C901
    """Validate a parsed document against the contract and build a `Mechanism`."""
    ctx = _Ctx(path, lines or {})
    data = _mapping(data, ctx, (), {"name", "convention", "gravity", "lengths", "angles", "bodies",
                                    "closures", "actuated", "options", "base", "couplings",
                                    "limits"}, {"bodies"})  # limits: read by dimsym excite (limits.py)
    base = data.get("base", "fixed")
    if base not in BASE_KINDS:
        raise ctx.error(("base",), f"expected one of {', '.join(BASE_KINDS)}, got {_short(base)}")
    convention = data.get("convention", "mdh")
    if convention not in ("mdh", "dh"):
        raise ctx.error(("convention",), f"expected mdh or dh, got {_short(convention)}")
    gravity = data.get("gravity", [0, 0, -9.81])
    if not isinstance(gravity, list) or len(gravity) != 3:
        raise ctx.error(("gravity",), f"expected a list of three numbers (m/s^2), got {_short(gravity)}")
    gravity = tuple(_constant(g, ctx, ("gravity", i)) for i, g in enumerate(gravity))
    lengths = _symbol_table(data, ctx, "lengths")
    angles = _symbol_table(data, ctx, "angles")
    ctx.geometry = {**lengths, **angles}
    for n in angles:
        if n in lengths:
            raise ctx.error(("angles", n), f"'{n}' is already a length")
    syms = {n: sp.Symbol(n) for n in (*lengths, *angles)}
    rows = data["bodies"]
    if not isinstance(rows, list) or not rows:
        raise ctx.error(("bodies",), "expected a non-empty list of body rows")
    if len(rows) > MAX_BODIES:
        raise ctx.error(("bodies",), f"expected at most {MAX_BODIES} body rows, got {len(rows)} (W has ten "
                                     "columns a body, and the analysis grows with their square)")
    slots: list[Slot] = []
    bodies = _sorted_bodies([_body(r, i, ctx, convention, syms, slots) for i, r in enumerate(rows)], ctx)
    names = [b.name for b in bodies]
    closures_raw = data.get("closures") or []
    if not isinstance(closures_raw, list):
        raise ctx.error(("closures",), "expected a list of closures")
    if len(closures_raw) > MAX_BODIES:
        raise ctx.error(("closures",), f"expected at most {MAX_BODIES} closures, got {len(closures_raw)}")
    closures = []
    for i, c in enumerate(closures_raw):
        key = ("closures", i)
        c = _mapping(c, ctx, key, {"joint", "a", "b"}, {"joint", "a", "b"})
        if c["joint"] not in CLOSURE_KINDS:
            raise ctx.error(key + ("joint",), f"expected one of {', '.join(CLOSURE_KINDS)}, got {_short(c['joint'])}")
        a, b = (_frame(c[s], ctx, key + (s,), syms, names) for s in ("a", "b"))
        if a.body == b.body:
            raise ctx.error(key, f"a closure joins two different bodies, got '{a.body}' twice")
        closures.append(Closure(c["joint"], a, b))
    moving = [b.name for b in bodies if b.joint != "fixed"]
    spherical = _spherical_without_loops(bodies, rows, closures, ctx)
    couplings = _couplings(data.get("couplings"), ctx, syms, moving, spherical)
    coupled = {c.body for c in couplings}
    for i, row in enumerate(rows):
        if row.get("q0") is not None and str(row["name"]) in coupled:
            raise ctx.error(("bodies", i, "q0"), "a coupled joint follows its master; give q0 to the master")
    if "actuated" in data:
        actuated = data["actuated"]
        if not isinstance(actuated, list):
            raise ctx.error(("actuated",), "expected a list of body names")
        actuated = [_name(a, ctx, ("actuated", i)) for i, a in enumerate(actuated)]
        if not actuated and moving:
            raise ctx.error(("actuated",), f"expected at least one actuated body, one of {', '.join(moving)}")
        for i, a in enumerate(actuated):
            if a not in moving:
                raise ctx.error(
                    ("actuated", i), f"'{a}' is not a body with a moving joint; expected one of {', '.join(moving)}"
                )
            if actuated.count(a) > 1:
                raise ctx.error(("actuated", i), f"'{a}' is named twice")
            if a in coupled:
                raise ctx.error(("actuated", i), f"'{a}' follows another joint through a coupling; "
                                                 "it cannot be actuated")
        free = [m for m in moving if m not in coupled]
        if not closures and sorted(actuated) != sorted(free):
            raise ctx.error(("actuated",), "an open chain is actuated at every moving joint that is not "
                                           f"coupled: expected {', '.join(free)}")
    elif closures:
        raise ctx.error(("actuated",), "a mechanism with closures must name its actuated bodies")
    else:
        actuated = [m for m in moving if m not in coupled]
    if not moving and base != "floating":
        raise ctx.error(("bodies",), "no body has a moving joint")
    options = _options(data, ctx)
    name = data.get("name") or (Path(path).stem if path else "mechanism")
    bare, rotations = constant_angles(data, syms)
    mech = Mechanism(str(name), convention, gravity, lengths, angles, bodies, tuple(closures),
                     tuple(actuated), options, path, bare, base, couplings, tuple(slots), file_rotations=rotations)
    names = mech.parameter_names
    if not names:
        raise ctx.error(("bodies",), "every body is massless and no joint parameters are enabled: nothing to identify")
    clash = next((n for n in names if names.count(n) > 1), None)
    if clash:
        raise ctx.error(("bodies",), f"two parameters would both be named {clash}; rename a body")
    known = set(names)
    for section, table in (("lengths", lengths), ("angles", angles)):
        for n in table:
            if n in known:
                raise ctx.error((section, n), f"'{n}' is also the name of a standard parameter; rename it")
    for i, d in enumerate(options.dependent):
        if d not in known:
            raise ctx.error(("options", "dependent", i), f"'{d}' is not a standard parameter of this mechanism")
    return mech


def _spherical_without_loops(bodies, rows: list, closures: list, ctx) -> list[str]:
    """The bodies on spherical joints, refused where there are closures (loops are closed over
    one-variable joints)."""
    spherical = [b.name for b in bodies if b.joint == "spherical"]
    if spherical and closures:
        row = next(i for i, r in enumerate(rows) if str(r["name"]) == spherical[0])
        raise ctx.error(("bodies", row, "joint"), "a spherical joint in a mechanism with closures: loops are closed "
                                                  "over one-variable joints; write it as three revolute rows about "
                                                  "x, y, z at one point")
    return spherical


def _couplings(raw, ctx, syms, moving: list[str], spherical: list[str]) -> tuple[Coupling, ...]:
    """`couplings: [{body: B, master: A, ratio: k, offset: c}]`, q_B = k q_A + c: both moving
    joints, each body coupled once, no body its own master through a chain."""
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise ctx.error(("couplings",), "expected a list of {body, master, ratio, offset}")
    out: list[Coupling] = []
    for i, c in enumerate(raw):
        key = ("couplings", i)
        c = _mapping(c, ctx, key, {"body", "master", "ratio", "offset"}, {"body", "master"})
        body, master = (_name(c[k], ctx, key + (k,)) for k in ("body", "master"))
        for k, name in (("body", body), ("master", master)):
            if name in spherical:
                raise ctx.error(key + (k,), f"'{name}' is on a spherical joint; a coupling joins two one-variable "
                                            "joints (revolute or prismatic)")
            if name not in moving:
                raise ctx.error(key + (k,), f"'{name}' is not a body with a moving joint; expected one of "
                                            f"{', '.join(moving)}")
        if body == master:
            raise ctx.error(key + ("master",), f"'{body}' cannot follow itself")
        if any(o.body == body for o in out):
            raise ctx.error(key + ("body",), f"'{body}' is coupled twice")
        ratio = parse_expression(c.get("ratio", 1), syms, ctx, key + ("ratio",))
        if ratio == 0:
            raise ctx.error(key + ("ratio",), "a ratio of 0 fixes the joint; write it as a fixed joint")
        offset = parse_expression(c.get("offset", 0), syms, ctx, key + ("offset",))
        out.append(Coupling(body, master, ratio, offset))
    masters = {c.body: c.master for c in out}
    for i, c in enumerate(out):
        seen, m = {c.body}, c.master
        while m in masters:
            if m in seen:
                raise ctx.error(("couplings", i), f"the couplings form a cycle through '{c.body}'")
            seen.add(m)
            m = masters[m]
    return tuple(out)


ROBOT_SUFFIXES = (".urdf", ".xml")  # robot descriptions, converted on reading (urdf.py, mjcf.py)


def load(path: str | Path, **import_options) -> Mechanism:
    """Read and validate a mechanism file, or a URDF (.urdf) or MJCF (.xml) robot converted on
    the way; `import_options` (merge_equal, keep_fixed, floating_base, name_angles, friction,
    armature: robot_document) apply to those."""
    suffix = Path(path).suffix.lower()
    if suffix in ROBOT_SUFFIXES:
        doc = robot_document(path, **import_options)
        notes = tuple(doc.pop("notes", ()))  # the importer's warnings, carried to the result's
        try:
            mech = parse_mechanism(doc, str(path))
        except InputError as exc:
            raise _named_in_source(exc, doc) from None
        return dataclasses.replace(mech, notes=notes) if notes else mech
    data, lines = read_document(path)
    return parse_mechanism(data, str(path), lines)


def _named_in_source(exc: InputError, doc: dict) -> InputError:
    """An error in an imported document, its key named by the row (a body or joint of the
    user's file) instead of a position in a document the user never wrote."""
    found = re.fullmatch(r"(bodies|closures|couplings)\[(\d+)\](.*)", exc.key or "")
    if not found:
        return exc
    section, index, rest = found.group(1), int(found.group(2)), found.group(3)
    entry = doc[section][index]
    label = {"bodies": lambda: f"row {entry['name']}", "couplings": lambda: f"coupling of {entry['body']}",
             "closures": lambda: f"closure {entry['a']['body']}-{entry['b']['body']}"}[section]()
    return InputError(exc.file, label + rest, exc.expected + " (in dimsym's reading of the file, which `dimsym "
                      "import` writes out)", exc.line)


def robot_document(path: str | Path, friction: tuple[str, ...] = (), armature: bool = False,
                   **import_options) -> dict:
    """The mechanism document of a URDF or MJCF file (the dict a YAML file would give);
    `friction` and `armature` become its options (a mechanism file's options.friction and
    options.armature: the joint parameters identify estimates)."""
    if Path(path).suffix.lower() == ".urdf":
        from .urdf import urdf_document
        doc = urdf_document(path, **import_options)
    else:
        from .mjcf import mjcf_document
        doc = mjcf_document(path, **import_options)
    if friction or armature:
        doc["options"] = {**(doc.get("options") or {}), "friction": list(friction), "armature": armature}
    return doc
