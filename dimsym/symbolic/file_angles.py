"""Coefficients that are numbers of the file written as sin/cos of the file's angles
(`dimsym run --file-numbers trig`): `0.0301546849673*YY2` as `sin(0.1745)**2*YY2` where
the number is such a monomial of the angles the file holds.

The file's angles are its rotations that are numbers (rpy entries no multiple of pi/12) and
the tilt of each joint axis in a coordinate plane (atan2 of its two components: cos and sin
of it are the file's components). A 12-digit coefficient is rewritten where a monomial of up
to four sin/cos factors of them (1/sin and 1/cos among them, a small rational before it)
equals it to 1e-10; the others stay numbers. The angles are fixed, so the form changes
nothing the checks see: the rewritten weight has the same value, to that tolerance. A form
found so is one that holds the number, not a derivation: where a sum of several angles'
products makes a coefficient, it stays a number.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import sympy as sp

from ..io.mechanism import Mechanism
from ..types import Result, Term
from .algebra import sympy_coefficient
from .search import SearchSettings, TableTooLarge, find_monomials

MATCH = 1e-10  # relative agreement of a monomial of the file's angles with a coefficient (12 digits)
FILE_DECIMAL_DIGITS = 8  # a coefficient with at most this many significant digits is a decimal of the file


def file_angles(mech: Mechanism) -> list[float]:
    """The file's rotations that are numbers, then the tilts of the axes in a coordinate plane."""
    out = list(mech.file_rotations)
    for body in mech.bodies:
        nonzero = [i for i, c in enumerate(body.axis) if c != 0]
        if len(nonzero) == 2:
            i, j = nonzero
            out.append(math.atan2(body.axis[j], body.axis[i]))
    return list(dict.fromkeys(float(f"{a:.12g}") for a in out))  # printed as the file writes them, 12 digits at most


def with_file_angles(result: Result) -> Result:
    """The result with its coefficients that are numbers of the file written as monomials of
    the file's angles where one equals them (see the module)."""
    angles = file_angles(result.mechanism)
    if not angles:
        return result
    rewrite = _Rewriter(angles)
    params = [replace(p, terms=tuple(rewrite.term(t) for t in p.terms)) for p in result.base_parameters]
    return replace(result, base_parameters=type(result.base_parameters)(params),
                   settings={**result.settings, "file_numbers": "trig"})


class _Rewriter:
    """The coefficient -> monomial rule of one mechanism's angles, each number searched once."""

    def __init__(self, angles: list[float]):
        self.values = np.array(angles)
        self.factors = [(sp.sin(a, evaluate=False), sp.cos(a, evaluate=False))
                        for a in (sp.Float(repr(v), "") for v in angles)]
        self.found: dict[sp.Float, sp.Expr] = {}

    def term(self, t: Term) -> Term:
        floats = [f for f in t.weight.atoms(sp.Float) if not _file_decimal(f)]
        rule = {f: self.monomial(f) for f in floats}
        rule = {f: m for f, m in rule.items() if m is not None}
        return replace(t, weight=t.weight.xreplace(rule)) if rule else t

    def monomial(self, number: sp.Float) -> sp.Expr | None:
        if number not in self.found:
            self.found[number] = self._search(float(number))
        return self.found[number]

    def _search(self, value: float) -> sp.Expr | None:
        for factors in (4, 3, 2, 1):  # fewer factors where the file has many angles
            try:
                found = find_monomials(value, 0, np.zeros(0), self.values,
                                       SearchSettings(alpha_factors=factors, rel_tol=MATCH), 1)
            except TableTooLarge:
                continue
            if not found:  # a match is within MATCH of the value (the search's own criterion)
                return None
            m = found[0]
            expr = sympy_coefficient(m.coefficient)
            for (sin, cos), s, c in zip(self.factors, m.sines, m.cosines, strict=True):
                expr *= sin ** s * cos ** c
            return expr
        return None


def _file_decimal(number: sp.Float) -> bool:
    """A decimal as a file writes it (0.109, a length's square 0.011881): not a fitted coefficient."""
    return float(f"{float(number):.{FILE_DECIMAL_DIGITS}g}") == float(number)

