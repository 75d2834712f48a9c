"""The rational path of closed loops: a weight as N / D, N a sum of admissible monomials
(length monomials of its dimension times trig monomials of its relevant angles) with small
rational coefficients and D a monomial, fitted over re-drawn geometries; a loop's weight
such as lm^2 (1 + sin a)^2 / lr is one of them."""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp

from ...numeric.geometry import Geometry, RedrawnWeights, agrees
from ..algebra import Monomial, exponent_vector, monomial_count, simplest_first, spread_exponents, trig_monomials
from ..monomials import safe_value
from .items import small_rational

MAX_DENOMINATORS = 40  # monomial denominators tried for a rational weight
TRIG_DEGREES = (2, 4)  # sin/cos degree of the sums tried, the smaller first (degree 4 over D = 1 only)
MAX_BASIS = 60  # larger sum bases are not fitted (too many re-drawn geometries)


@dataclass(frozen=True)
class RationalWeight:
    """A weight the rational path fits: (a, b), its value at the geometry it is fitted
    around, its length dimension, checks beyond those of the pool ((geometry, weight) each:
    the nominal geometry, where the weight was searched at a re-drawn one) and the scale
    below which a value counts as zero."""

    ab: tuple[int, int]
    value: float
    dimension: int
    extra_checks: Sequence[tuple[dict[str, float], float]] = ()
    scale: float = 0.0


@dataclass(frozen=True)
class SumForm:
    """The form of N / D a fit tries: N a sum over the monomials of sum_basis in the
    (length, angle) indices `relevant`, of trig degree at most `trig_degree`; D a monomial
    (None: 1)."""

    relevant: tuple[list[int], list[int]]
    denominator: Monomial | None = None
    trig_degree: int = 2


def sum_basis(dimension: int, length_idx: list[int], angle_idx: list[int], n_lengths: int, n_angles: int,
              trig_degree: int = 2, limit: int | None = None) -> list[Monomial] | None:
    """Polynomial monomials of length degree `dimension` in the relevant lengths, times trig
    monomials of the relevant angles: the admissible terms of a serial-chain weight (None
    when there are more than `limit`)."""
    n_length_monomials = monomial_count(len(length_idx), dimension)
    trig = trig_monomials(len(angle_idx), trig_degree, limit=limit)
    if limit is not None and (trig is None or n_length_monomials * len(trig) > limit):
        return None
    basis = []
    for lens in itertools.combinations_with_replacement(length_idx, dimension):
        le = exponent_vector(lens, n_lengths)
        basis += [Monomial(Fraction(1), le, spread_exponents(s, angle_idx, n_angles),
                           spread_exponents(c, angle_idx, n_angles)) for s, c in trig]
    return basis


def denominators(length_idx: list[int], angle_idx: list[int], n_lengths: int, n_angles: int) -> list[Monomial]:
    """Monomial denominators tried for a rational weight N/D, simplest first: 1, then up to
    two relevant lengths times up to two sin/cos factors of one relevant angle."""
    trig = [((), (), ())] + [((a,), (s,), (c,)) for a in angle_idx for s, c in ((0, 1), (1, 0), (0, 2), (2, 0), (1, 1))]
    out = []
    for k in range(3):
        for lens in itertools.combinations_with_replacement(length_idx, k):
            for a, s, c in trig:
                out.append(Monomial(Fraction(1), exponent_vector(lens, n_lengths), spread_exponents(s, a, n_angles),
                                    spread_exponents(c, a, n_angles)))
    return simplest_first(set(out))


def fit_sum(weight: RationalWeight, form: SumForm, geometry: Geometry, points: list[tuple[dict, float]],
            fresh: list[tuple[dict, float]]) -> tuple[sp.Expr, str] | tuple[None, str]:
    """N / D of the given form, with small rational coefficients, that reproduces the weight
    at `points` (fit), at `fresh` (check) and at the nominal geometry, each (geometry, weight)."""
    n_l, n_a = len(geometry.lengths), geometry.n_angles
    denominator = form.denominator
    D = denominator or Monomial(Fraction(1), (0,) * n_l, (0,) * n_a, (0,) * n_a)
    degree = weight.dimension + sum(D.lengths)
    if degree < 0:
        return None, "no numerator of negative length degree"
    basis = sum_basis(degree, form.relevant[0], form.relevant[1], n_l, n_a, form.trig_degree, limit=MAX_BASIS)
    if basis is None:
        return None, f"a basis of more than {MAX_BASIS} terms"
    if not basis or len(points) < len(basis) + 2:
        return None, f"a basis of {len(basis)} terms needs more re-drawn geometries"
    A = np.array([[safe_value(m, geometry, g) for m in basis] for g, _ in points])
    y = np.array([t * safe_value(D, geometry, g) for g, t in points])
    if not (np.isfinite(A).all() and np.isfinite(y).all()):
        return None, "the denominator vanishes at a fit geometry"
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    terms = []
    for m, c in zip(basis, coef, strict=True):
        if abs(c) < 1e-8:
            continue
        r = small_rational(c, geometry.ratio_denominator)
        if r is None:
            return None, f"coefficient {c:.6g} of {sp.sstr(m.to_sympy(*geometry.symbols))} is no small rational"
        terms.append(Monomial(r, m.lengths, m.sines, m.cosines))
    if not terms:
        return None, "the fit is zero"
    for g, target in fresh + [(geometry.values, weight.value)]:
        d = safe_value(D, geometry, g)
        v = sum(safe_value(t, geometry, g) for t in terms) / d if d else math.nan
        if not agrees(v, target, weight.scale):
            return None, f"the fitted sum differs at a check geometry: {v:.6g} vs {target:.6g}"
    numerator = sp.Add(*[t.to_sympy(*geometry.symbols) for t in terms])
    if denominator is None or D.complexity == 0:
        return numerator, "verified"
    return sp.factor(numerator) / D.to_sympy(*geometry.symbols), "verified"


def fit_rational(weight: RationalWeight, relevant: dict[str, np.ndarray], geometry: Geometry, pool: RedrawnWeights
                 ) -> tuple[sp.Expr | None, str]:
    """A sum of monomials, then sums over monomial denominators, for one weight, over the
    constants that move it (`relevant`: each constant's mask over the weights, relevant_constants)
    and the re-drawn geometries of `pool` (its first three are the checks of the monomial search)."""
    n_l, n_a = len(geometry.lengths), geometry.n_angles
    ab, dimension = weight.ab, weight.dimension
    rel = ([k for k, n in enumerate(geometry.lengths) if relevant[n][ab]],
           [k for k, n in enumerate(geometry.angles) if relevant[n][ab]])
    why = "no admissible denominator"
    for trig_degree in TRIG_DEGREES:
        tried = denominators(*rel, n_l, n_a)[:MAX_DENOMINATORS if trig_degree == TRIG_DEGREES[0] else 1]
        for D in tried:
            degree = dimension + sum(D.lengths)
            basis = sum_basis(degree, *rel, n_l, n_a, trig_degree, limit=MAX_BASIS) if degree >= 0 else None
            if basis is None:
                why = f"a basis of more than {MAX_BASIS} terms" if degree >= 0 else why
                continue
            size = len(basis)
            points = pool.take(size + 8)
            fit, fresh = points[3:], points[:3]  # the first three were the monomial checks
            expr, why = fit_sum(weight, SumForm(rel, D, trig_degree), geometry, [(g, B[ab]) for g, B in fit],
                                [(g, B[ab]) for g, B in fresh] + list(weight.extra_checks))
            if expr is not None:
                return expr, "verified"
    return None, f"sum of monomials (over monomial denominators): {why}"
