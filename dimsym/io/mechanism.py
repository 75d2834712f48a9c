"""The validated mechanism: bodies, joints, closures, couplings and named constants.

`Mechanism` and its parts are what every later stage reads (dimsym.io.parse builds them
from a file and is the one place that raises input errors); the functions here give a
mechanism changed as a whole: on a floating base, with equal constants tied, with q0
pinned, or written in slot symbols.
"""
from __future__ import annotations

import collections
import functools
import keyword
import re
from dataclasses import dataclass, field, replace

import sympy as sp

from . import expressions

INERTIAL = ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")
JOINT_KINDS = ("revolute", "prismatic", "fixed", "spherical")
IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)  # x y z w, pinocchio's order: a spherical joint's default q0
BASE_KINDS = ("fixed", "floating")
CLOSURE_KINDS = ("spherical", "revolute", "prismatic", "universal", "weld")
FRICTION_KINDS = ("viscous", "coulomb", "offset")
FRICTION_TRUE = ("viscous", "coulomb")  # what `friction: true` means (the offset is asked by name)
FRICTION_PARAMETER = {"viscous": "FV", "coulomb": "FC", "offset": "FO"}
# the reader's functions and constants, `base`, names sympy or lambdify give a meaning to, Python keywords
RESERVED = {*expressions.RESERVED_NAMES, "base", "E", "I", "S", "N", "O", "Q",
            "Integer", "Float", "Rational", "Symbol", "Add", "Mul", "Pow", *keyword.kwlist}
NAME_RE = re.compile(r"[A-Za-z0-9_]+")  # body names (the contract's cases use "1", "2"); always fullmatch
SYMBOL_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # lengths and angles; always fullmatch
Q = sp.Symbol("q")
ZERO, ONE = sp.S.Zero, sp.S.One


@dataclass(frozen=True)
class Frame:
    """A frame fixed on a body (or on `base`), given in that body's frame."""

    body: str
    xyz: tuple[sp.Expr, sp.Expr, sp.Expr]
    rpy: tuple[sp.Expr, sp.Expr, sp.Expr]

    def transform(self) -> sp.ImmutableMatrix:
        return origin_transform(self.xyz, self.rpy)


@dataclass(frozen=True)
class Closure:
    joint: str
    a: Frame
    b: Frame


@dataclass(frozen=True)
class Body:
    """One row. The body frame relative to its parent's frame is
    `placement * Joint(q) * offset`, with the joint about (or along) `axis` (z by default)."""

    name: str
    parent: str
    joint: str
    placement: sp.ImmutableMatrix  # parent body frame -> joint frame at q = 0 (named symbols only)
    offset: sp.ImmutableMatrix  # joint frame -> body frame (identity but for standard DH)
    massless: bool = False
    q0: float | tuple[float, float, float, float] = 0.0  # a spherical joint's: a unit quaternion x y z w
    pinned: bool = False  # the file gives q0 (a joint without may be freed to close the loops)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)  # unit vector of the joint in the joint frame
    slot_placement: sp.ImmutableMatrix | None = None  # placement and offset with each slot's own symbol
    slot_offset: sp.ImmutableMatrix | None = None

    @property
    def dof(self) -> int:
        """The joint's velocities: 0 fixed, 3 spherical, else 1."""
        return {"fixed": 0, "spherical": 3}.get(self.joint, 1)

    @property
    def nq(self) -> int:
        """The joint's configuration numbers: a spherical joint's unit quaternion is 4."""
        return 4 if self.joint == "spherical" else self.dof


@dataclass(frozen=True)
class Coupling:
    """`q_body = ratio * q_master + offset`: the body's joint is no independent coordinate
    (a URDF mimic joint, an MJCF joint equality). ratio and offset are expressions of the
    named constants (evaluated at each geometry)."""

    body: str
    master: str
    ratio: sp.Expr
    offset: sp.Expr


@dataclass(frozen=True)
class Slot:
    """A row value that is neither a bare named constant nor structural (0, a multiple of pi/2):
    `d: -(D3 + sin(aa)/sin(2*aa)*D4)`, an offset `q + th1 - pi/2`, `xyz: [L1 + L2, ...]`, a bare
    number `d: 0.109`. The symbolic search takes it as a length or angle of its own (Iriarte's
    lambda and alpha are the quantities the rows are written in) and substitutes `expression`
    (in the named constants, exact) for display."""

    name: str  # _<key>_<body>: never a name of the file (those start with a letter)
    kind: str  # length | angle
    expression: sp.Expr


@dataclass(frozen=True)
class Options:
    friction: tuple[str, ...] = ()
    armature: bool = False
    joint_parameters: str = "actuated"  # actuated | all
    dependent: tuple[str, ...] = ()


@dataclass(frozen=True)
class Mechanism:
    name: str
    convention: str
    gravity: tuple[float, float, float]
    lengths: dict[str, float]
    angles: dict[str, float]
    bodies: tuple[Body, ...]  # parents before children
    closures: tuple[Closure, ...] = ()
    actuated: tuple[str, ...] = ()
    options: Options = field(default_factory=Options)
    path: str | None = None
    bare_angles: tuple[float, ...] = ()  # constant angles of the rows (the search decides which it uses)
    base: str = "fixed"  # fixed | floating (the frame `base` moves on a free-flyer joint)
    couplings: tuple[Coupling, ...] = ()

    @property
    def floating(self) -> bool:
        return self.base == "floating"

    @property
    def coupled(self) -> tuple[str, ...]:
        """Bodies whose joint follows another's through a coupling."""
        return tuple(c.body for c in self.couplings)
    slots: tuple[Slot, ...] = ()  # row values the symbolic search takes as quantities of their own
    tied: tuple[tuple[str, ...], ...] = ()  # groups of equal named constants written as their first (tie_constants)
    file_rotations: tuple[float, ...] = ()  # rpy entries that are numbers of the file, no multiple of pi/12
    notes: tuple[str, ...] = ()  # the importer's warnings about the robot file (values snapped), for the result

    @property
    def symbols(self) -> dict[str, sp.Symbol]:
        """The named constants, lengths first, in file order."""
        return {n: sp.Symbol(n) for n in (*self.lengths, *self.angles)}

    @property
    def geometry(self) -> dict[str, float]:
        """The nominal values of the named constants."""
        return {**self.lengths, **self.angles}

    def body(self, name: str) -> Body:
        return self._bodies[name]

    @functools.cached_property
    def subtree_rows(self) -> dict[str, int]:
        """For each body, how many rows of a dynamic sample see the parameters of its subtree:
        those of the coordinates of its joints and of its ancestors' (a coupled joint's torque
        is in its master's row) and the six of a floating base (observation.known_split_sample_count)."""
        master = {c.body: c.master for c in self.couplings}

        def row(name: str) -> set[str]:
            """The coordinate whose row has the torque of a body's joint (none for a fixed one)."""
            seen = {name}
            while name in master and master[name] not in seen:
                name = master[name]
                seen.add(name)
            return set() if self.body(name).joint == "fixed" else {name}

        path: dict[str, set[str]] = {}  # the rows of a body's joint and its ancestors'
        for b in self.bodies:  # parents before children
            path[b.name] = path.get(b.parent, set()) | row(b.name)
        inside: dict[str, set[str]] = collections.defaultdict(set)  # the rows of the subtree's joints
        for b in reversed(self.bodies):  # children before parents
            inside[b.name] |= row(b.name)
            inside[b.parent] |= inside[b.name]
        return {b.name: sum(self.body(n).dof for n in path[b.name] | inside[b.name]) + 6 * self.floating
                for b in self.bodies}

    @functools.cached_property
    def _bodies(self) -> dict[str, Body]:
        return {b.name: b for b in self.bodies}

    @functools.cached_property
    def _row_names(self) -> dict[str, frozenset[str]]:
        """The named constants in each body's row (its placement and its joint offset)."""
        return {b.name: frozenset(str(s) for m in (b.placement, b.offset) for s in m.free_symbols) for b in self.bodies}

    def path_rows(self, a: str, b: str) -> list[set[str]]:
        """The names in each row on the tree path between bodies a and b (their own rows
        included), in path order: the quantities through which the regrouping moves a
        parameter from one body to the other. A coupled body moves with its master, so the
        rows from it to its master (down chains of couplings) follow."""
        return [set(self._row_names[n]) for n in self.path_bodies(a, b)]

    def path_bodies(self, a: str, b: str) -> list[str]:
        """The bodies whose rows path_rows gives, in path order."""
        rows = self._tree_path(a, b)
        master = {c.body: c.master for c in self.couplings}
        for n in rows:  # grows while it runs: the masters' paths, and their masters'
            if n in master:
                rows += [m for m in self._tree_path(n, master[n]) if m not in rows]
        return rows

    def _tree_path(self, a: str, b: str) -> list[str]:
        """The bodies on the tree path from a to b, both included (not their common ancestor
        unless it is one of them)."""
        ca, cb = self._ancestry[a], self._ancestry[b]
        common = set(ca) & set(cb)
        rows = [n for n in ca if n not in common or n == a] + [n for n in reversed(cb) if n not in common or n == b]
        return list(dict.fromkeys(rows))

    @functools.cached_property
    def _ancestry(self) -> dict[str, tuple[str, ...]]:
        """Each body and its ancestors up to the base, body first (a long chain's weights ask
        thousands of paths)."""
        out: dict[str, tuple[str, ...]] = {"base": ()}
        for b in self.bodies:
            walk = [b.name]
            while walk[-1] not in out:
                walk.append(self.body(walk[-1]).parent)
            for n in reversed(walk[:-1]):
                out[n] = (n,) + out[self.body(n).parent]
        return out

    @property
    def moving_joints(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bodies if b.joint != "fixed")

    @property
    def joint_parameter_bodies(self) -> tuple[str, ...]:
        """Bodies whose joint gets IA/FV/FC parameters when they are enabled (a spherical joint
        has none: its friction is no one number of the joint)."""
        bodies = self.moving_joints if self.options.joint_parameters == "all" else self.actuated
        return tuple(b for b in bodies if self.body(b).joint != "spherical")

    @property
    def spherical(self) -> tuple[str, ...]:
        """Bodies on spherical joints."""
        return tuple(b.name for b in self.bodies if b.joint == "spherical")

    @property
    def parameters(self) -> list[tuple[str, str]]:
        """(kind, body) of each standard parameter, in the order of the observation matrix
        columns: the inertial ones of each body with mass, then IA/FV/FC of each joint."""
        return list(self._parameters)

    @functools.cached_property
    def _parameters(self) -> tuple[tuple[str, str], ...]:  # built once: asked at every observation and fit
        out = [(p, b.name) for b in self.bodies if not b.massless for p in INERTIAL]
        return tuple(out + [(p, b) for b in self.joint_parameter_bodies for p in self.joint_parameter_kinds])

    @property
    def joint_parameter_kinds(self) -> tuple[str, ...]:
        kinds = ("IA",) if self.options.armature else ()
        return kinds + tuple(FRICTION_PARAMETER[f] for f in self.options.friction)

    @property
    def parameter_names(self) -> list[str]:
        return list(self._parameter_names)

    @functools.cached_property
    def _parameter_names(self) -> tuple[str, ...]:
        return tuple(kind + body for kind, body in self._parameters)


def characteristic_length(lengths) -> float:
    """The largest named length (absolute), or 1 m when there is none: the scale of prismatic
    strokes, loop residuals, re-drawn lengths and parameter columns."""
    return max([abs(v) for v in lengths] + [0.0]) or 1.0


# ---------------------------------------------------------------- transforms
# 4x4 homogeneous transforms of sympy entries, as nested lists, multiplied by `chain`.
def _rx(t) -> list[list]:
    c, s = sp.cos(t), sp.sin(t)
    return [[ONE, ZERO, ZERO, ZERO], [ZERO, c, -s, ZERO], [ZERO, s, c, ZERO], [ZERO, ZERO, ZERO, ONE]]


def _ry(t) -> list[list]:
    c, s = sp.cos(t), sp.sin(t)
    return [[c, ZERO, s, ZERO], [ZERO, ONE, ZERO, ZERO], [-s, ZERO, c, ZERO], [ZERO, ZERO, ZERO, ONE]]


def _rz(t) -> list[list]:
    c, s = sp.cos(t), sp.sin(t)
    return [[c, -s, ZERO, ZERO], [s, c, ZERO, ZERO], [ZERO, ZERO, ONE, ZERO], [ZERO, ZERO, ZERO, ONE]]


def _translation(x, y, z) -> list[list]:
    return [[ONE, ZERO, ZERO, x], [ZERO, ONE, ZERO, y], [ZERO, ZERO, ONE, z], [ZERO, ZERO, ZERO, ONE]]


def _product(A: list[list], B: list[list]) -> list[list]:
    """A B with the terms sympy's own matrix product forms (its non-zero products, summed by
    one Add in the order of k), so the same expressions, floats rounded alike; no Matrix is
    built on the way (a 96-row file's parse was half matrix construction)."""
    return [[sp.Add(*[a * B[k][j] for k, a in enumerate(row) if a != 0 and B[k][j] != 0])
             for j in range(4)] for row in A]


def chain(*factors: list[list]) -> sp.ImmutableMatrix:
    """The product of transforms (`_rx`, `_translation`, ...), left to right."""
    out = factors[0]
    for f in factors[1:]:
        out = _product(out, f)
    return sp.ImmutableMatrix(out)


def origin_transform(xyz, rpy) -> sp.ImmutableMatrix:
    """The translation xyz, then the URDF rotation rpy: fixed-axis roll about x, then pitch
    about y, then yaw about z (Rz(yaw) Ry(pitch) Rx(roll))."""
    return chain(_translation(*xyz), _rz(rpy[2]), _ry(rpy[1]), _rx(rpy[0]))


def mdh_transform(gamma, b, alpha, a, theta, d) -> sp.ImmutableMatrix:
    """Khalil's modified DH row: Rz(gamma) Tz(b) Rx(alpha) Tx(a) Rz(theta) Tz(d)."""
    return chain(_rz(gamma), _translation(ZERO, ZERO, b), _rx(alpha), _translation(a, ZERO, ZERO), _rz(theta),
                 _translation(ZERO, ZERO, d))


def dh_transform(theta, d, a, alpha) -> sp.ImmutableMatrix:
    """A standard DH row: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    return chain(_rz(theta), _translation(ZERO, ZERO, d), _translation(a, ZERO, ZERO), _rx(alpha))


# ---------------------------------------------------------------- parsing
def floating(mech: Mechanism) -> Mechanism:
    """The same mechanism on a floating base (the frame `base` on a free-flyer joint)."""
    return replace(mech, base="floating")


def tie_constants(mech: Mechanism, groups: list[list[str]]) -> Mechanism:
    """The same mechanism with each group of equal named constants written as its first: the
    others replaced by it (a length of the opposite sign by its negative) wherever they occur,
    and dropped from `lengths`/`angles`. Equal constants that are one quantity of the design
    (coaxial joints, a symmetric part) move together when the geometry is re-drawn."""
    rule: dict[sp.Symbol, sp.Expr] = {}
    for first, *rest in groups:
        for name in rest:
            same_sign = name in mech.angles or (mech.lengths[name] > 0) == (mech.lengths[first] > 0)
            rule[sp.Symbol(name)] = sp.Symbol(first) if same_sign else -sp.Symbol(first)
    gone = {str(s) for s in rule}
    tie = lambda e: None if e is None else e.xreplace(rule)
    bodies = tuple(replace(b, placement=tie(b.placement), offset=tie(b.offset), slot_placement=tie(b.slot_placement),
                           slot_offset=tie(b.slot_offset)) for b in mech.bodies)
    frame = lambda f: replace(f, xyz=tuple(tie(v) for v in f.xyz), rpy=tuple(tie(v) for v in f.rpy))
    closures = tuple(replace(c, a=frame(c.a), b=frame(c.b)) for c in mech.closures)
    couplings = tuple(replace(c, ratio=tie(c.ratio), offset=tie(c.offset)) for c in mech.couplings)
    slots = tuple(replace(s, expression=tie(s.expression)) for s in mech.slots)
    constant = {sp.Symbol(s.name): s.expression for s in slots if not s.expression.free_symbols}
    if constant:  # `B1 - B2` tied is 0: structural again, no quantity of the search
        slots = tuple(s for s in slots if sp.Symbol(s.name) not in constant)
        bodies = tuple(replace(b, slot_placement=_substituted(b.slot_placement, constant),
                               slot_offset=_substituted(b.slot_offset, constant)) for b in bodies)
    return replace(mech, bodies=bodies, closures=closures, couplings=couplings, slots=slots,
                   lengths={n: v for n, v in mech.lengths.items() if n not in gone},
                   angles={n: v for n, v in mech.angles.items() if n not in gone},
                   tied=mech.tied + tuple(tuple(g) for g in groups))


def _substituted(matrix, values: dict) -> sp.ImmutableMatrix | None:
    return None if matrix is None else sp.ImmutableMatrix(matrix.xreplace(values))


def tied_text(groups, mech: Mechanism) -> str:
    """`A = B = -C; ...`: each group of tied constants, a length of the opposite sign to the
    group's first with its minus (as tie_constants writes it)."""
    def member(first: str, name: str) -> str:
        opposite = name in mech.lengths and (mech.lengths[name] > 0) != (mech.lengths[first] > 0)
        return f"-{name}" if opposite else name
    text = "; ".join(" = ".join(member(g[0], n) for n in g) for g in groups[:4])
    return text + (f"; ... ({len(groups)} groups)" if len(groups) > 4 else "")


def with_q0(mech: Mechanism, values: dict[str, float]) -> Mechanism:
    """The same mechanism with these joint values as q0, given as if the file wrote them."""
    bodies = tuple(replace(b, q0=values[b.name], pinned=True) if b.name in values else b for b in mech.bodies)
    return replace(mech, bodies=bodies)


def slot_mechanism(mech: Mechanism) -> Mechanism | None:
    """`mech` with its rows written in slot symbols, each slot a named constant of its own at its
    nominal value: the geometry the weights are searched in. None when there is no slot, or
    when there are closures (a loop holds only at related values, so slots cannot move alone)."""
    if not mech.slots or mech.closures:
        return None
    bodies = tuple(replace(b, placement=b.slot_placement, offset=b.slot_offset) for b in mech.bodies)
    used = {str(s) for b in bodies for m in (b.placement, b.offset) for s in m.free_symbols} | \
           {str(s) for c in mech.couplings for e in (c.ratio, c.offset) for s in e.free_symbols}
    nominal = {s.name: float(s.expression.subs(mech.geometry)) for s in mech.slots}
    lengths = {**{n: v for n, v in mech.lengths.items() if n in used},
               **{s.name: nominal[s.name] for s in mech.slots if s.kind == "length"}}
    angles = {**{n: v for n, v in mech.angles.items() if n in used},
              **{s.name: nominal[s.name] for s in mech.slots if s.kind == "angle"}}
    return replace(mech, lengths=lengths, angles=angles, bodies=bodies, bare_angles=(), slots=())


