"""The constant angles of a validated mechanism document: those the symbolic search may use
as fixed sin/cos factors (bare_angles), and the rpy entries that are numbers of the file
(file_rotations, for `run --file-numbers trig`)."""
from __future__ import annotations

import math

import sympy as sp

from . import expressions
from .mechanism import Q

ANGLE_SLOTS = ("alpha", "theta", "gamma")


def bare_angles(data: dict, syms: dict[str, sp.Symbol]) -> tuple[float, ...]:
    """Bare angles of a validated document: constant DH angles, rpy entries that are multiples
    of pi/12, and the constant arguments of sin/cos/tan in any expression of the rows and
    closures (which of them the search uses is the symbolic stage's decision:
    geometry.structural_angles). Other rpy entries (0.3: a CAD rotation, of three angles
    compounded) are no factors of monomials: the weights carry them as coefficients."""
    found: set[float] = set()
    names = {**syms, "q": Q}

    def visit(value, is_angle, twelfths_only=False):
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            return
        text = str(value)
        found.update(float(a) for a in expressions.constant_call_arguments(text, ("sin", "cos", "tan"), names))
        if is_angle:
            expr = expressions.parse(text, names)
            if not expr.free_symbols and (not twelfths_only or is_twelfths(float(expr))):
                found.add(float(expr))

    for row in data["bodies"]:
        for k in ("alpha", "a", "theta", "d", "gamma", "b"):
            visit(row.get(k), k in ANGLE_SLOTS)
    for frame in _frames(data):
        for v in frame.get("xyz", []):
            visit(v, False)
        for v in frame.get("rpy", []):
            visit(v, True, twelfths_only=True)
    return tuple(sorted({round(v, 12) for v in found}))


def file_rotations(data: dict, syms: dict[str, sp.Symbol]) -> tuple[float, ...]:
    """The rpy entries of a validated document's rows and closures that are numbers of the
    file, no multiple of pi/12 (fixed rotations, whose sin/cos the weights carry as numbers)."""
    found = []
    for frame in _frames(data):
        for v in frame.get("rpy", []):
            if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                continue
            expr = expressions.parse(str(v), {**syms, "q": Q})
            if not expr.free_symbols and not is_twelfths(float(expr)):
                found.append(float(expr))
    return tuple(dict.fromkeys(found))


def _frames(data: dict) -> list[dict]:
    """The frames of the rows (origin) and of the closures (a, b) of a document."""
    return [r.get("origin", {}) for r in data["bodies"]] + \
        [c[side] for c in data.get("closures") or [] for side in ("a", "b")]


def is_twelfths(angle: float) -> bool:
    """Whether an angle is a multiple of pi/12 (to rounding)."""
    return abs(math.remainder(angle, math.pi / 12)) < 1e-12
