"""A measured log: reading and checking the CSV file of `dimsym identify` (untrusted input).

Data (CSV, untrusted): a header, then one row per sample, in time order. Columns, for each
actuated body <b> (its name in the mechanism file): `q_<b>`, `qd_<b>`, `qdd_<b>`, `tau_<b>`
(radians or metres, per second, per second squared, N m or N), and optionally `t` (seconds).
Instead of `tau_<b>` a log may hold the motor current `i_<b>` (A, or any unit the drive gain
k_b turns into torque: tau_b = k_b i_b); k_b is given (`Drives`) or identified with the
parameters (`estimate`). Any other column is refused. When `qd_<b>` or `qdd_<b>` is missing it
is derived from `q_<b>` and `t` (dimsym.identification.signals: resampled onto a uniform grid if the stamps are
uneven, zero-phase Butterworth low-pass, central differences; dimsym.identification.preprocess applies it).
Limits: MAX_BYTES, MAX_ROWS, MAX_COLUMNS; a non-numeric or non-finite cell (NaN included) is an
InputError naming the file, the line and the column.

A floating base (`base: floating`) adds its own columns, all required (none is derived):
`q_base_x, _y, _z` and the unit quaternion `q_base_qx, _qy, _qz, _qw` (pinocchio's free-flyer
configuration; normalised when within QUATERNION_TOL of unit length), `qd_base_vx, _vy, _vz,
_wx, _wy, _wz` and `qdd_base_...` (its twist and acceleration in the base frame), and
`tau_base_fx, _fy, _fz, _mx, _my, _mz`, the wrench the world exerts on the base in the base
frame (zero for a robot in free flight). Its six equations come first.

A spherical joint's body <b> has, instead of the four columns of one variable, its unit
quaternion `q_<b>_qx, _qy, _qz, _qw` (x y z w, pinocchio's order: the child frame's orientation
in the joint frame; normalised as the base's), its angular velocity and acceleration in the
child frame `qd_<b>_wx, _wy, _wz` and `qdd_<b>_wx, _wy, _wz`, all required (none is derived),
and the moment on the child `tau_<b>_mx, _my, _mz` (or the currents `i_<b>_mx, ...`): three
equations, named `<b>_mx`, `<b>_my`, `<b>_mz`.
"""
from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from .signals import Applied

MAX_BYTES = 64 * 2 ** 20
MAX_ROWS = 200_000
MAX_COLUMNS = 1_000
MAX_CELL = 64  # characters in one cell
MAX_VALUE = 1e12  # in size, a measurement (all but t): 1e300 overflowed the least squares to inf and NaN
SIGNALS = ("q", "qd", "qdd", "tau")
CURRENT = "i"  # the prefix of a motor current column, instead of tau
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
BASE_COLUMNS = {"q": ("x", "y", "z", "qx", "qy", "qz", "qw"), "qd": TWIST, "qdd": TWIST,
                "tau": ("fx", "fy", "fz", "mx", "my", "mz")}  # a floating base's, after "<signal>_base_"
SPHERICAL_COLUMNS = {s: c[3:] for s, c in BASE_COLUMNS.items()}  # a spherical joint's, after "<signal>_<b>_"
QUATERNION_TOL = 1e-3  # a base orientation further from unit length is refused


@dataclass
class Trajectory:
    """Measured samples, one row per sample, one column per actuated coordinate."""
    coordinates: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    t: np.ndarray | None = None
    derived: tuple[str, ...] = ()  # columns computed from q and t
    floating: bool = False  # the first 7 columns of q and 6 of qd, qdd, tau are the base's
    current: tuple[int, ...] = ()  # the columns of tau that hold motor currents (i_<b>), not torques
    applied: Applied | None = None  # what dimsym.identification.signals did to the log (None: used as read)
    spherical: tuple[str, ...] = ()  # the coordinates on spherical joints (4 columns of q, 3 of qd, qdd, tau)

    def __len__(self) -> int:
        return len(self.q)

    @property
    def equations(self) -> tuple[str, ...]:
        """The name of each column of tau: the base wrench's, then the coordinates'."""
        return equations(self.coordinates, self.floating, self.spherical)


def equations(coordinates: tuple[str, ...], floating: bool = False, spherical: tuple[str, ...] = ()
              ) -> tuple[str, ...]:
    """The name of each equation (column of tau): the base wrench's six `base_fx` ...
    `base_mz`, then one a coordinate, three `<b>_mx, _my, _mz` a spherical one."""
    base = tuple(f"base_{c}" for c in BASE_COLUMNS["tau"] if floating)
    return base + tuple(f"{b}_{c}" if b in spherical else b for b in coordinates
                        for c in (SPHERICAL_COLUMNS["tau"] if b in spherical else ("",)))


def _base_columns() -> list[str]:
    return [f"{s}_base_{c}" for s, components in BASE_COLUMNS.items() for c in components]


def spherical_columns(body: str, signal: str) -> list[str]:
    """The columns of one signal (q, qd, qdd, tau) of a spherical joint's body."""
    return [f"{signal}_{body}_{c}" for c in SPHERICAL_COLUMNS[signal]]


def _owned_columns(coordinates: tuple[str, ...], floating: bool, spherical: tuple[str, ...]) -> dict[str, str]:
    """Every column a log may have, and whose it is (a body's, the base's, the time's); a body
    whose columns would be another's is refused."""
    owned = {"t": "the time"}
    if floating:
        owned.update({c: "the floating base" for c in _base_columns()})
    for b in coordinates:
        if b in spherical:
            columns = [c for s in SIGNALS for c in spherical_columns(b, s)] + \
                [f"{CURRENT}_{b}_{c}" for c in SPHERICAL_COLUMNS["tau"]]
        else:
            columns = [f"{s}_{b}" for s in SIGNALS + (CURRENT,)]
        for c in columns:
            if c in owned:
                raise InputError(None, f"body {b}", f"its column {c} would be {owned[c]}'s; rename the body")
            owned[c] = f"body {b}"
    return owned


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a bounded CSV file."""
    name = str(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(name, None, f"cannot read the data file ({exc.strerror})") from None
    if size > MAX_BYTES:
        raise InputError(name, None, f"is {size} bytes; expected a data file of at most {MAX_BYTES} bytes")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(name, None, f"cannot read the data file as UTF-8 text ({exc})") from None
    csv.field_size_limit(MAX_CELL * 4)
    lines = text.split("\n")  # read_text ends every line with \n; str.splitlines splits at \v, \f, \x85, \u2028 too,
    if lines[-1] == "":  # which moved every later line's number on
        lines.pop()
    reader = csv.reader(lines)
    try:
        header = next(reader, None)
        if not header:
            raise InputError(name, None, "expected a header line (q_<body>, qd_<body>, ..., tau_<body>, t)", line=1)
        rows = []
        for row in reader:
            if len(rows) >= MAX_ROWS:
                raise InputError(name, None, f"more than {MAX_ROWS} samples; expected at most {MAX_ROWS}")
            rows.append(row)
    except csv.Error as exc:
        raise InputError(name, None, f"not a CSV file ({exc})", line=reader.line_num) from None
    return [h.strip() for h in header], rows


def _checked_header(name: str, header: list[str], coordinates: tuple[str, ...], floating: bool = False,
                    spherical: tuple[str, ...] = ()) -> None:
    if len(header) > MAX_COLUMNS:
        raise InputError(name, None, f"{len(header)} columns; expected at most {MAX_COLUMNS}", line=1)
    try:
        allowed = _owned_columns(coordinates, floating, spherical)
    except InputError as exc:
        raise InputError(name, exc.key, exc.expected) from None
    for column in header:
        if column not in allowed:
            raise InputError(name, f"column {column[:MAX_CELL]!r}",
                             f"unknown; expected t and q_/qd_/qdd_/tau_ (or i_) of {', '.join(coordinates)}",
                             line=1)
        if header.count(column) > 1:
            raise InputError(name, f"column {column}", "given twice", line=1)
    for b in spherical:
        _checked_spherical(name, header, b)
    for b in (c for c in coordinates if c not in spherical):
        if f"q_{b}" not in header or (f"tau_{b}" not in header and f"{CURRENT}_{b}" not in header):
            column = f"q_{b}" if f"q_{b}" not in header else f"tau_{b}"
            raise InputError(name, f"column {column}", f"missing; every actuated body needs q_{b} and "
                                                       f"tau_{b} (or the motor current {CURRENT}_{b})", line=1)
        if f"tau_{b}" in header and f"{CURRENT}_{b}" in header:
            raise InputError(name, f"column {CURRENT}_{b}", f"given with tau_{b}; expected one of them", line=1)
        if (f"qd_{b}" not in header or f"qdd_{b}" not in header) and "t" not in header:
            raise InputError(name, f"column qd_{b}/qdd_{b}", "missing, and no t column to derive them from q", line=1)
    for column in _base_columns() if floating else ():
        if column not in header:
            raise InputError(name, f"column {column}", "missing; a floating base needs its pose (unit quaternion), "
                                                       "twist, acceleration and wrench: q_/qd_/qdd_/tau_base_*", line=1)


def _checked_spherical(name: str, header: list[str], b: str) -> None:
    """A spherical joint's columns: its quaternion, angular velocity and acceleration, and a
    torque (or current) of each of its three equations."""
    for column in [c for s in ("q", "qd", "qdd") for c in spherical_columns(b, s)]:
        if column not in header:
            raise InputError(name, f"column {column}", f"missing; the spherical joint of {b} needs its unit "
                             f"quaternion, angular velocity and acceleration: q_/qd_/qdd_{b}_* (none is derived)",
                             line=1)
    for c in SPHERICAL_COLUMNS["tau"]:
        tau, current = f"tau_{b}_{c}", f"{CURRENT}_{b}_{c}"
        if (tau in header) == (current in header):
            raise InputError(name, f"column {tau}", f"{'given with' if tau in header else 'missing, nor'} {current}; "
                                                    "expected one of them", line=1)


def _numbers(name: str, header: list[str], rows: list[list[str]]) -> np.ndarray:
    """The cells as numbers, each parsed by float(), at once (a tenth of the time of a loop over
    the cells); where one fails, `_cell_by_cell` finds and names it."""
    width, chained = len(header), itertools.chain.from_iterable
    if all(len(row) == width for row in rows) and max(map(len, chained(rows)), default=0) <= MAX_CELL:
        try:
            values = np.fromiter(map(float, chained(rows)), float, len(rows) * width).reshape(len(rows), width)
        except ValueError:
            return _cell_by_cell(name, header, rows)
        measured = [k for k, c in enumerate(header) if c != "t"]
        if np.isfinite(values).all() and not (np.abs(values[:, measured]) > MAX_VALUE).any():
            return values
    return _cell_by_cell(name, header, rows)


def _cell_by_cell(name: str, header: list[str], rows: list[list[str]]) -> np.ndarray:
    """The cells as numbers, cell by cell, raising at the first that is not one (or a row of
    another width): what `_numbers` does where a cell fails, to say which."""
    values = np.empty((len(rows), len(header)))
    for i, row in enumerate(rows):
        line = i + 2
        if len(row) != len(header):
            raise InputError(name, None, f"{len(row)} cells; expected {len(header)} (one per header column)", line=line)
        for j, cell in enumerate(row):
            try:
                if len(cell) > MAX_CELL:
                    raise ValueError
                value = float(cell)
            except ValueError:
                raise InputError(name, f"column {header[j]}", f"expected a number, got {cell[:MAX_CELL]!r}",
                                 line=line) from None
            if not math.isfinite(value):
                raise InputError(name, f"column {header[j]}", f"expected a finite number, got {cell!r}", line=line)
            if abs(value) > MAX_VALUE and header[j] != "t":
                raise InputError(name, f"column {header[j]}", f"expected a measurement below {MAX_VALUE:g} in size "
                                                             f"(SI units), got {cell!r}", line=line)
            values[i, j] = value
    return values


@dataclass
class Log:
    """A data file as read and checked: its columns by name, rows in time order."""
    source: str
    header: list[str]
    columns: dict[str, np.ndarray]
    coordinates: tuple[str, ...]
    floating: bool = False
    first_line: int = 2  # the file line of the first row (a hold-out part starts further down)
    spherical: tuple[str, ...] = ()  # the coordinates on spherical joints

    def __len__(self) -> int:
        return len(next(iter(self.columns.values())))

    @property
    def t(self) -> np.ndarray | None:
        return self.columns.get("t")

    def rows(self, start: int, stop: int) -> Log:
        """The samples start..stop-1, as a log of their own."""
        return Log(self.source, self.header, {c: v[start:stop] for c, v in self.columns.items()}, self.coordinates,
                   self.floating, self.first_line + start, self.spherical)


def read_mechanism_log(path: str | Path, mech) -> Log:
    """read_log for a mechanism's actuated coordinates, floating base and spherical joints."""
    return read_log(path, tuple(mech.actuated), mech.floating, tuple(b for b in mech.spherical if b in mech.actuated))


def read_log(path: str | Path, coordinates: tuple[str, ...], floating: bool = False,
             spherical: tuple[str, ...] = ()) -> Log:
    """The checked columns of a data file (module doc): header, numbers, times; `spherical`
    names the coordinates on spherical joints."""
    path = Path(path)
    header, rows = _read_rows(path)
    _checked_header(str(path), header, coordinates, floating, spherical)
    values = _numbers(str(path), header, rows)
    if len(values) < 3:
        raise InputError(str(path), None, f"{len(values)} samples; expected at least 3")
    column = {c: values[:, k] for k, c in enumerate(header)}
    t = column.get("t")
    if t is not None and np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise InputError(str(path), "column t", "expected strictly increasing times", line=k + 3)
    return Log(str(path), header, column, tuple(coordinates), floating, 2, tuple(spherical))


def unit_quaternions(name: str, quaternions: np.ndarray, owner: str = "base", first_line: int = 2) -> np.ndarray:
    """The orientations (rows) of the base or of a spherical joint's body `owner` normalised;
    InputError for one off unit length by more than QUATERNION_TOL."""
    norms = np.linalg.norm(quaternions, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1) > QUATERNION_TOL)
    if bad.size:
        raise InputError(name, f"columns q_{owner}_qx..q_{owner}_qw", f"expected a unit quaternion, got one of "
                                                                     f"length {norms[bad[0]]:.6g}",
                         line=int(bad[0]) + first_line)
    return quaternions / norms[:, None]
