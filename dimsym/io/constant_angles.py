"""The constant angles of a validated mechanism document: those the symbolic search may use
as fixed sin/cos factors (bare angles), and the rpy entries that are numbers of the file
(file rotations, for `run --file-numbers trig`)."""
from __future__ import annotations

import math

import sympy as sp

from . import expressions
from .mechanism import Q

ANGLE_SLOTS = ("alpha", "theta", "gamma")


def constant_angles(data: dict, syms: dict[str, sp.Symbol]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(bare angles, file rotations) of a validated document, read in one pass.

    Bare angles: constant DH angles, rpy entries that are multiples of pi/12, and the constant
    arguments of sin/cos/tan in any expression of the rows and closures (which of them the
    search uses is the symbolic stage's decision: geometry.structural_angles). File rotations:
    the other constant rpy entries (0.3: a CAD rotation, of three angles compounded), no
    factors of monomials but numbers the weights carry as coefficients (and that
    `run --file-numbers trig` writes them with)."""
    bare: set[float] = set()
    rotations: list[float] = []
    names = {**syms, "q": Q}

    def constant(value, is_angle) -> float | None:
        """The value of a constant angle entry (None for others); its constant sin/cos/tan
        arguments go to the bare angles."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            return None
        text = str(value)
        bare.update(float(a) for a in expressions.constant_call_arguments(text, ("sin", "cos", "tan"), names))
        if not is_angle:
            return None
        expr = expressions.parse(text, names)
        return None if expr.free_symbols else float(expr)

    for row in data["bodies"]:
        for k in ("alpha", "a", "theta", "d", "gamma", "b"):
            if (angle := constant(row.get(k), k in ANGLE_SLOTS)) is not None:
                bare.add(angle)
    for frame in _frames(data):
        for v in frame.get("xyz", []):
            constant(v, False)
        for v in frame.get("rpy", []):
            angle = constant(v, True)
            if angle is not None and is_twelfths(angle):
                bare.add(angle)
            elif angle is not None:
                rotations.append(angle)
    return tuple(sorted({round(v, 12) for v in bare})), tuple(dict.fromkeys(rotations))


def _frames(data: dict) -> list[dict]:
    """The frames of the rows (origin) and of the closures (a, b) of a document."""
    return [r.get("origin", {}) for r in data["bodies"]] + \
        [c[side] for c in data.get("closures") or [] for side in ("a", "b")]


def is_twelfths(angle: float) -> bool:
    """Whether an angle is a multiple of pi/12 (to rounding)."""
    return abs(math.remainder(angle, math.pi / 12)) < 1e-12
