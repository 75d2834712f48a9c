"""Monomial matching: the simplest monomial of the search (dimsym.search) that matches a weight
at the nominal geometry and at every re-drawn one.

For a weight the search proposes the monomials that match its value at the nominal geometry
(also divided by sqrt(3) and sqrt(2), and, for few lengths, with two more length factors); a
candidate is kept only if it also matches the weight recomputed at the re-drawn geometries.
All candidates are checked, so the rejected ones are listed with the reason.
"""
from __future__ import annotations

import math
from typing import Callable

import sympy as sp

from .geometry import Geometry, agrees
from .search import DEFAULT_LENGTH_FACTORS, Monomial, find_monomials

MAX_CANDIDATES = 64  # nominal matches checked per weight
STRUCTURAL_FACTORS = (sp.Integer(1), sp.sqrt(3), sp.sqrt(2))  # tried in this order
FEW_LENGTHS = 8  # up to this many named lengths, a failed search is repeated with two more length factors


def check_candidate(value_at: Callable[[dict], float], target_at: list[tuple[dict, float]], scale: float
                    ) -> str | None:
    """None if the candidate matches at every re-drawn geometry, else why not."""
    for k, (g, target) in enumerate(target_at):
        v = value_at(g)
        if not agrees(v, target, scale):
            return f"differs at re-drawn geometry {k + 1}: {v:.6g} vs {target:.6g}"
    return None


def safe_value(m: Monomial, geometry: Geometry, values: dict[str, float]) -> float:
    """m at a geometry; nan where it is singular there (a negative power of a zero sine)."""
    try:
        return m.value(*geometry.arrays(values))
    except ZeroDivisionError:
        return math.nan


def to_sympy(m: Monomial, length_symbols, angle_symbols) -> sp.Expr:
    """m as a sympy expression (Monomial.to_sympy, skipping the zero exponents of many constants)."""
    factors = [sp.Rational(m.coefficient.numerator, m.coefficient.denominator)]
    factors += [s ** n for s, n in zip(length_symbols, m.lengths) if n]
    factors += [sp.sin(a) ** s for a, s in zip(angle_symbols, m.sines) if s]
    factors += [sp.cos(a) ** c for a, c in zip(angle_symbols, m.cosines) if c]
    return sp.Mul(*factors)


def tidy(expr: sp.Expr) -> sp.Expr:
    """Radicals from structural angles (sin(pi/12) = (sqrt(6) - sqrt(2))/4) collected into
    one simplified constant."""
    if not expr.free_symbols:
        return sp.radsimp(sp.expand(expr))
    constant, rest = expr.as_independent(*expr.free_symbols, as_Add=False)
    return sp.radsimp(sp.expand(constant)) * rest


def _monomial_weight(m: Monomial, geometry: Geometry, inverted: bool, factor: sp.Expr) -> sp.Expr:
    """The weight factor * m (or 1 / (factor * m) for an inverted dimension)."""
    expr = tidy(factor * to_sympy(m, *geometry.symbols))
    return 1 / expr if inverted else expr


def _monomial_value(m: Monomial, geometry: Geometry, inverted: bool, f: float) -> Callable[[dict], float]:
    """The value of that weight at a geometry."""
    def value_at(values: dict[str, float]) -> float:
        v = f * safe_value(m, geometry, values)
        return 1 / v if inverted and v != 0 else (math.nan if inverted else v)

    return value_at


def widen(m: Monomial, li: list[int], ai: list[int], n_lengths: int, n_angles: int) -> Monomial:
    """A monomial over a subset of the constants, re-indexed over all of them."""
    le, se, ce = [0] * n_lengths, [0] * n_angles, [0] * n_angles
    for k, e in zip(li, m.lengths):
        le[k] = e
    for k, s, c in zip(ai, m.sines, m.cosines):
        se[k], ce[k] = s, c
    return Monomial(m.coefficient, tuple(le), tuple(se), tuple(ce))


def resolve_monomial(value: float, dimension: int | None, targets: list[tuple[dict, float]], geometry: Geometry,
                     engine: str, alpha_factors: int, scale: float = 0.0) -> tuple[sp.Expr | None, list[str]]:
    """The simplest monomial that matches the weight at the nominal and every re-drawn geometry
    (None if there is none), and the candidates rejected on the way. `scale` is the size below
    which a target counts as zero (a weight that vanishes at one of the geometries)."""
    rejected: list[str] = []
    if dimension is None:
        return None, rejected
    inverted = dimension < 0
    target = 1 / value if inverted else value
    seen: set = set()
    n_lengths = len(geometry.searchable()[0])
    levels = [DEFAULT_LENGTH_FACTORS[abs(dimension)]]
    if n_lengths <= FEW_LENGTHS:  # e.g. lr^2/lm^2 needs four length factors at m^0
        levels.append(levels[0] + 2)
    for length_factors in levels:
        for factor in STRUCTURAL_FACTORS:  # sqrt(3) and sqrt(2) come from bare angles such as 2*pi/3
            kept = _first_surviving(target / float(factor), abs(dimension), targets, geometry, engine,
                                    alpha_factors, length_factors, inverted, factor, rejected, seen, scale)
            if kept is not None:
                return kept, rejected
    return None, rejected


def _first_surviving(target, dimension, targets, geometry: Geometry, engine, alpha_factors, length_factors,
                     inverted, factor, rejected: list[str], seen: set, scale: float) -> sp.Expr | None:
    """The simplest nominal match that also matches at every re-drawn geometry; every other
    candidate goes into `rejected` with the reason (as text: only the kept one is built in sympy)."""
    lengths, angles = geometry.arrays(geometry.values)
    li, ai = geometry.searchable()
    found = [widen(m, li, ai, len(lengths), len(angles))
             for m in find_monomials(target, dimension, lengths[li], angles[ai], engine=engine,
                                     alpha_factors=alpha_factors, length_factors=length_factors if li else None)]
    kept = kept_text = None
    for m in found[:MAX_CANDIDATES]:  # simplest first; all are checked so that the rejects are listed
        if (factor, m) in seen:
            continue  # rejected at a lower level of the search already
        seen.add((factor, m))
        value_at = _monomial_value(m, geometry, inverted, float(factor))
        why = check_candidate(value_at, targets, scale)
        if why is None and kept is None:
            kept = _monomial_weight(m, geometry, inverted, factor)
            kept_text = sp.sstr(kept)
        elif why is None:
            rejected.append(f"{monomial_text(m, geometry, inverted, factor)}: also matches at every re-drawn "
                            f"geometry; the simpler {kept_text} is kept")
        else:
            rejected.append(f"{monomial_text(m, geometry, inverted, factor)}: {why}")
    return kept


def monomial_text(m: Monomial, geometry: Geometry, inverted: bool, factor: sp.Expr) -> str:
    """m as text in the style of sympy (D3*RL4**2*sin(a)), without building it in sympy."""
    lsyms, asyms = geometry.symbols
    parts = [(str(s), n) for s, n in zip(lsyms, m.lengths) if n]
    parts += [(f"sin({a})", n) for a, n in zip(asyms, m.sines) if n]
    parts += [(f"cos({a})", n) for a, n in zip(asyms, m.cosines) if n]
    num = [t if n == 1 else f"{t}**{n}" for t, n in sorted(parts) if n > 0]
    den = [t if n == -1 else f"{t}**{-n}" for t, n in sorted(parts) if n < 0]
    c = m.coefficient
    head = ("-" if c < 0 else "") + ("" if abs(c) == 1 else f"{abs(c)}*") + ("" if factor == 1 else f"{factor}*")
    body = "*".join(num) or "1"
    text = head + body + ("/" + ("*".join(den) if len(den) == 1 else f"({'*'.join(den)})") if den else "")
    return f"1/({text})" if inverted else text
