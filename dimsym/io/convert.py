"""Robot descriptions (URDF, MJCF) -> the mechanism document, the dict the YAML loader gives.

Both readers produce rows with numeric origins; this module names their constants:
- a translation component within `ZERO_LENGTH` of 0 is 0; any other is a named length
  `L_<row>_<x|y|z>`;
- a joint axis component within `SNAP_ANGLE` of 0 is 0 (the axis is then re-normalised);
- an rpy angle within `SNAP_ANGLE` of a multiple of pi/12 is snapped to it and written as
  an expression of pi (structural, never re-drawn); any other is a number of the file (its
  sin and cos numbers of the weights), or with `name_angles` a named angle
  `A_<row>_<roll|pitch|yaw>` (re-drawn: the weights are then written in it);
- with `merge_equal`, lengths of equal magnitude share one symbol (the first one's name,
  with a minus sign where the value is negative), and so do equal angles.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

ZERO_LENGTH = 1e-6  # metres: below a micrometre a translation is 0 (CAD exports write 0 as 7.4e-09, -4.7e-10)
SNAP_ANGLE = 1e-3  # radians: URDFs write pi/2 as 1.5708, 1.57079632, even 1.57
MERGE_TOL = 1e-12  # relative: two values are "equal" for merge_equal
SNAP_NOTICE = 1e-9  # radians: a snap that moves an angle or axis farther than rounding changes the model (said)
ZERO_NOTICE = 1e-7  # metres: a translation zeroed that is larger than a CAD export's rounding of 0 (said)
MAX_SIZE = 16 * 1024 * 1024  # bytes: a robot description larger than this is refused
MAX_VALUE = 1e6  # metres, radians: the mechanism loader's bound on the values of a file
AXIS_NAMES, RPY_NAMES = ("x", "y", "z"), ("roll", "pitch", "yaw")


def sanitised(name: str) -> str:
    """A name of the format's alphabet `[A-Za-z_][A-Za-z0-9_]*` from any URDF/MJCF name."""
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return out if re.match(r"[A-Za-z_]", out) else "_" + out


def unique_names(names: list[str], taken: set[str] | frozenset[str] = frozenset()) -> list[str]:
    """Sanitised names, made distinct (a suffix _2, _3, ...) and different from `taken`."""
    seen, out = set(taken), []
    for raw in names:
        base = sanitised(raw)
        name, k = base, 2
        while name in seen:
            name, k = f"{base}_{k}", k + 1
        seen.add(name)
        out.append(name)
    return out


def pi_multiple(value: float, tol: float = SNAP_ANGLE) -> str | None:
    """`value` written as a multiple of pi/12 (`pi/2`, `-5*pi/12`, `0`) when it is one within tol."""
    k = round(value / (math.pi / 12))
    if abs(value - k * math.pi / 12) > tol:
        return None
    f = Fraction(k, 12)
    if f == 0:
        return "0"
    num = {1: "pi", -1: "-pi"}.get(f.numerator, f"{f.numerator}*pi")
    return num if f.denominator == 1 else f"{num}/{f.denominator}"


def snapped_angle(value: float) -> float:
    """The angle on its multiple of pi/12 when `pi_multiple` snaps it, else as it is."""
    return round(value / (math.pi / 12)) * (math.pi / 12) if pi_multiple(value) is not None else value


def origin_transform(xyz, rpy) -> np.ndarray:
    """The 4x4 placement of an origin with the numbers as `Symbols.origin` reads them
    (translations below ZERO_LENGTH 0, angles snapped): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp_, sy) = (np.cos([snapped_angle(float(a)) for a in rpy]),
                                   np.sin([snapped_angle(float(a)) for a in rpy]))
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                 [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                 [-sp_, cp * sr, cp * cr]]
    T[:3, 3] = [float(v) if abs(float(v)) >= ZERO_LENGTH else 0.0 for v in xyz]
    return T


def rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put the whole turn in yaw
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


@dataclass
class Symbols:
    """Named lengths and angles of a converted robot, in the order they were met."""

    merge_equal: bool = False
    name_angles: bool = False
    lengths: dict[str, float] = field(default_factory=dict)
    angles: dict[str, float] = field(default_factory=dict)
    snapped: dict[str, float] = field(default_factory=dict)  # what a snap moved -> by how much (radians)
    zeroed: dict[str, float] = field(default_factory=dict)  # the translations set to 0 -> their magnitude (metres)

    def length(self, name: str, value: float):
        """0, or the named length (an existing one of equal magnitude if merging)."""
        if abs(value) < ZERO_LENGTH:
            if abs(value) > ZERO_NOTICE:
                row, which = name.removeprefix("L_").rsplit("_", 1)
                what = f"the {which} of {row}"
                self.zeroed[what] = max(self.zeroed.get(what, 0.0), abs(value))
            return 0
        if self.merge_equal:
            for other, v in self.lengths.items():
                if abs(abs(value) - v) <= MERGE_TOL * max(abs(value), v):
                    return other if value > 0 else f"-{other}"
            name = self._fresh(name)
            self.lengths[name] = abs(value)
            return name if value > 0 else f"-{name}"
        name = self._fresh(name)
        self.lengths[name] = value
        return name

    def angle(self, name: str, value: float):
        """A multiple of pi/12 written with pi, else the number itself, or with name_angles
        the named angle (merged when asked)."""
        snapped = pi_multiple(value)
        if snapped is not None:
            row, which = name.removeprefix("A_").rsplit("_", 1)
            self._moved(f"the {which} of {row}", abs(value - snapped_angle(value)))
            return 0 if snapped == "0" else snapped
        if not self.name_angles:
            return value
        if self.merge_equal:
            for other, v in self.angles.items():
                if abs(value - v) <= MERGE_TOL * max(abs(value), abs(v)):
                    return other
        name = self._fresh(name)
        self.angles[name] = value
        return name

    def axis(self, values, what: str) -> list[float]:
        """`unit_axis` of the values, the snap's move (the angle between the axes) recorded."""
        axis = unit_axis(values, what)
        given = np.asarray(values, dtype=float) / np.linalg.norm(values)
        self._moved(what, math.atan2(float(np.linalg.norm(np.cross(given, axis))), float(given @ axis)))
        return axis

    def transform(self, row: str, xyz, rpy) -> np.ndarray:
        """`origin_transform` of a lumped origin (placed in the rows below it), its snaps recorded."""
        for which, value in zip(RPY_NAMES, rpy):
            if pi_multiple(float(value)) is not None:
                self._moved(f"the {which} of {row}", abs(float(value) - snapped_angle(float(value))))
        return origin_transform(xyz, rpy)

    def _moved(self, what: str, change: float) -> None:
        if change > SNAP_NOTICE:
            self.snapped[what] = max(self.snapped.get(what, 0.0), change)

    def snap_notes(self) -> list[str]:
        """The warning that snapped values changed the model (none where they only rounded):
        angles and axes moved to a coordinate axis or a multiple of pi/12, translations below
        ZERO_LENGTH set to 0."""
        if not self.snapped and not self.zeroed:
            return []
        moved = [f"{what} by {change:.1e} rad" for what, change in sorted(self.snapped.items(), key=lambda i: -i[1])]
        moved += [f"{what} ({size:.1e} m)" for what, size in sorted(self.zeroed.items(), key=lambda i: -i[1])]
        shown = ", ".join(moved[:4])
        more = f" and {len(moved) - 4} more" if len(moved) > 4 else ""
        zeroed = f"translations below {ZERO_LENGTH:g} m to 0"
        if not self.snapped:
            what = f"set the file's {zeroed}"
        else:
            what = "snapped values of the file to a coordinate axis or a multiple of pi/12"
            what += f" and set {zeroed}" if self.zeroed else ""
        return [f"the importer {what} (docs/FORMAT.md): {shown}{more}; "
                "the result is for the snapped model, which may have fewer base parameters than the file's (to "
                "analyse the file's own values, write the mechanism out with `dimsym import` and put them back in "
                "the YAML, which is not snapped)"]

    def _fresh(self, name: str) -> str:
        name, k, base = sanitised(name), 2, sanitised(name)
        while name in self.lengths or name in self.angles:
            name, k = f"{base}_{k}", k + 1
        return name

    def origin(self, row: str, xyz, rpy) -> dict:
        """The `origin` of a row: named or zero translations, snapped or named angles."""
        return {"xyz": [self.length(f"L_{row}_{a}", float(v)) for a, v in zip(AXIS_NAMES, xyz)],
                "rpy": [self.angle(f"A_{row}_{a}", float(v)) for a, v in zip(RPY_NAMES, rpy)]}

    def frame(self, row: str, T: np.ndarray) -> dict:
        """The origin of a row whose placement is the numeric 4x4 transform T."""
        return self.origin(row, T[:3, 3], rpy_from_matrix(T[:3, :3]))

    def below(self, row: str, lumped: str, above: np.ndarray, own: np.ndarray) -> dict:
        """The origin of a row placed by `own` in a lumped link that sits at `above` in the
        row's parent: the composite, named after the row, except the components the row's
        own origin adds nothing to, named after the lumped joint (`lumped`) and shared by
        every row below it (two joints at one lumped point stay at one point when re-drawn)."""
        T = above @ own
        moved = np.abs(above[:3, :3] @ own[:3, 3]) >= ZERO_LENGTH
        turned = not np.allclose(own[:3, :3], np.eye(3), rtol=0, atol=1e-15)
        return {
            "xyz": [
                self.length(f"L_{row}_{a}", float(v)) if m else self._shared(self.length, f"L_{lumped}_{a}", float(v))
                for a, v, m in zip(AXIS_NAMES, T[:3, 3], moved)
            ],
            "rpy": [
                self.angle(f"A_{row}_{a}", v) if turned else self._shared(self.angle, f"A_{lumped}_{a}", v)
                for a, v in zip(RPY_NAMES, rpy_from_matrix(T[:3, :3]))
            ],
        }

    def _shared(self, make, name: str, value: float):
        """The symbol `name` again when it already stands for this value, else `make`'s."""
        for table in (self.lengths, self.angles):
            if (
                not self.merge_equal
                and name in table
                and abs(table[name] - value) <= MERGE_TOL * max(abs(value), 1e-300)
            ):
                return name
        return make(name, value)


def unit_axis(values, what: str) -> list[float]:
    """A joint axis normalised, components within SNAP_ANGLE of 0 made 0 (an axis within
    1e-3 rad of a coordinate plane is in it, as rpy angles are snapped: URDFs exported from
    CAD write [0, -1, -4.37114e-08] with rpy 4.6e-08 that the snap makes 0, and keeping
    one without the other tilts the axis). A zero vector raises ValueError worded with `what`."""
    v = np.asarray(values, dtype=float)
    norm = float(np.linalg.norm(v))
    if not math.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"{what}: expected a non-zero axis, got {list(values)}")
    v = np.where(np.abs(v / norm) > SNAP_ANGLE, v / norm, 0.0)
    return [float(c) for c in v / np.linalg.norm(v)]


def document_text(doc: dict, source: str) -> str:
    """The mechanism document as an editable YAML file (rows one per line)."""
    import yaml

    def flow(value):
        text = yaml.safe_dump(value, default_flow_style=True, width=10_000, sort_keys=False)
        return text.removesuffix("...\n").strip()  # a bare scalar is dumped as a document

    lines = [f"# Imported by dimsym from {source}.",
             "# Lengths L_<row>_<x|y|z> are the non-zero translations of the joint origins. Rotations",
             "# that are multiples of pi/12 are written with pi, the others as the file's numbers (fixed,",
             "# never re-drawn), or with --name-angles as named angles A_<row>_<roll|pitch|yaw>.",
             "# Rename, merge or fix them as you see fit.",
             *(f"# Warning: {note}" for note in doc.get("notes", ())),
             f"name: {flow(doc['name'])}"]
    for key in ("convention", "base", "gravity"):
        if key in doc:
            lines.append(f"{key}: {flow(doc[key])}")
    for key in ("lengths", "angles"):
        if doc.get(key):
            lines.append(f"{key}:")
            lines += [f"  {n}: {flow(v)}" for n, v in doc[key].items()]
    for key in ("bodies", "closures", "couplings"):
        if doc.get(key):
            lines.append(f"{key}:")
            lines += [f"  - {flow(row)}" for row in doc[key]]
    for key in ("actuated", "options"):
        if key in doc:
            lines.append(f"{key}: {flow(doc[key])}")
    return "\n".join(lines) + "\n"


def pinocchio_quaternion(wxyz) -> np.ndarray:
    """A MuJoCo quaternion (w x y z: a ball joint's or free joint's qpos) in pinocchio's order
    (x y z w), normalised."""
    w, x, y, z = np.asarray(wxyz, dtype=float) / np.linalg.norm(wxyz)
    return np.array([x, y, z, w])


def mujoco_quaternion(xyzw) -> np.ndarray:
    """A pinocchio quaternion (x y z w) in MuJoCo's order (w x y z)."""
    x, y, z, w = np.asarray(xyzw, dtype=float)
    return np.array([w, x, y, z])
