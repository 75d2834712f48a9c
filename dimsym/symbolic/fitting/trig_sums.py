"""Angle coefficients that are sums of sin/cos monomials: the weight fitted over re-drawn
lengths and angles together as sum over its length monomials of (trig polynomial with small
rational coefficients), over 1 or a sin/cos monomial of one angle."""
from __future__ import annotations

import weakref
from dataclasses import replace
from fractions import Fraction

import numpy as np
import sympy as sp

from ...numeric.geometry import MATCH_TOL, Geometry, RedrawnWeights
from ..algebra import Monomial, power_products, spread_exponents, trig_monomials
from ..monomials import structural_factors
from .items import (
    FIT_TOL,
    AngleFailure,
    MovingAngles,
    Unresolved,
    shorter_factored,
    small_rational,
    to_file_digits,
)

TRIG_SUM_DEGREES = (2, 4)  # sin/cos degree of an angle coefficient that is a sum
MAX_JOINT_BASIS = 80  # unknowns of a fit over lengths and angles together
MAX_EACH_BASIS = 130  # unknowns of the last trig family (degree 4 in each of two angles: 81 a length monomial)
MAX_EACH_BASIS_AFFORDED = 400  # and where the pool affords them (an rpy triple: 125 a length monomial)
EXACT_TOL = 1e-9  # how well a sum with rational coefficients matches the checks (exact ones: 1e-13)
RATIONAL_MARGIN = 2.0  # or no worse than the sum with the numbers themselves, a fit's rounding
FIT_NOISE = 1e-6  # a coefficient this far below the largest is an ill-conditioned fit's noise
NOISY_TOL = 1e-8  # how well the rationals of such a fit, its other numbers to 12 digits, match the checks
_DESIGNS: weakref.WeakKeyDictionary[RedrawnWeights, dict] = weakref.WeakKeyDictionary()


def _product_columns(cols, angle_idx: list[int], L: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Values of length monomial * sin/cos monomial (cols of (e, s, c)) at each geometry (L, A:
    its lengths and angles, one geometry a row), as arrays over all columns at once
    (fit_trig_sums asks for up to 130 columns at 134 points)."""
    A = A[:, angle_idx]
    trig = [np.concatenate((s, c)) for _, s, c in cols]
    return power_products(L, [e for e, _, _ in cols]) * power_products(np.hstack((np.sin(A), np.cos(A))), trig)


def _stacked_arrays(geometry: Geometry, points: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Geometry.arrays of each geometry, stacked: (lengths, angles), one geometry a row."""
    arrays = [geometry.arrays(g) for g in points]
    return (np.array([lengths for lengths, _ in arrays]).reshape(len(points), len(geometry.lengths)),
            np.array([angles for _, angles in arrays]).reshape(len(points), geometry.n_angles))


def _mismatch(it: Unresolved, geometry: Geometry, kept: list, den) -> tuple[float, str]:
    """The largest difference of the sum of `kept` (coefficient, length exponents, sin, cos)
    over `den` from the weight at the item's checks, relative as `agrees` takes it, and where."""
    cols, weights = [(e, s, c) for _, e, s, c in kept], np.array([float(r) for r, *_ in kept])
    L, A = _stacked_arrays(geometry, [g for g, _ in it.checks])
    D = _product_columns([(np.zeros(len(geometry.lengths)), *den)], it.angles, L, A)[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        values = (_product_columns(cols, it.angles, L, A) @ weights) / D
    targets = np.array([target for _, target in it.checks])
    errors = np.abs(values - targets) / np.maximum(np.abs(targets), it.scale)
    k = int(np.argmax(np.nan_to_num(errors, nan=np.inf)))
    return float(np.nan_to_num(errors[k], nan=np.inf)), \
        f"the fitted sum differs at check geometry {k + 1}: {values[k]:.6g} vs {targets[k]:.6g}"


def _trig_families(n_angles: int) -> list[tuple[int, bool, int]]:
    """(degree, in each angle, most unknowns) of the trig families fit_trig_sums tries, in turn."""
    families = [(degree, False, MAX_JOINT_BASIS) for degree in TRIG_SUM_DEGREES]
    # a rotation per row: degree 4 in an angle of two rows
    families.append((4 if n_angles <= 2 else 2, True, MAX_EACH_BASIS_AFFORDED))
    return families


def _trig_denominators(n_angles: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """(sin, cos exponents) of the denominators of a trig sum: 1, then sin, cos, their squares
    and products of one angle (standard DH frames divide by cos^2 of a twist), over at most 3 angles."""
    none = ((0,) * n_angles, (0,) * n_angles)
    if n_angles > 3:
        return [none]
    return [none] + [(spread_exponents((i,), (a,), n_angles), spread_exponents((j,), (a,), n_angles))
                     for a in range(n_angles) for i, j in ((0, 1), (1, 0), (0, 2), (2, 0), (1, 1))]


def fit_trig_sums(it: Unresolved, support: list[np.ndarray], geometry: Geometry, joint: RedrawnWeights,
                  monomials_in_full: bool = False, moving_angles: MovingAngles | None = None
                  ) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """The weight as sum over its length monomials of (sum of sin/cos monomials of the path's
    named angles, small rational coefficients), over 1 or a sin/cos monomial of one of them
    (standard DH frames divide by cos^2 of a twist), fitted over re-drawn lengths and angles
    together: trig degree 2, then 4, at most MAX_JOINT_BASIS unknowns, then degree 4 in each
    of up to two angles (2 in each of three; an angle met in two rows of the path enters a
    product of two rotation entries with degree 4), at most MAX_EACH_BASIS, or
    MAX_EACH_BASIS_AFFORDED where the pool of re-drawn weights affords that many. The denominators
    are solved for together (one factorisation of the family's columns, one right-hand side
    each); a family whose monomials an earlier one had (one angle or none) is not solved again.
    A failure comes with its AngleFailure: in full when every
    family and denominator was tried, none skipped for its size, and the monomial searches of
    the coefficients before them were made in full (`monomials_in_full`). Before a family of
    more than MAX_JOINT_BASIS unknowns, the angles that do not move the weight are dropped
    (`moving_angles`, when given) and the families are fitted over the others (_over_moving_angles).
    """
    why = "its angle coefficients need more than a few sin/cos monomials"
    n_a = len(it.angles)
    dens = _trig_denominators(n_a)
    tried = []
    for degree, each, most in _trig_families(n_a):
        trig = trig_monomials(n_a, degree, each, limit=most // max(1, len(support)))
        fewer = _fewer_angles(it, moving_angles) if trig is None else None
        if fewer is not None:
            return _over_moving_angles(it, fewer, support, geometry, joint, monomials_in_full)
        if trig is None or trig in tried:
            continue
        tried.append(trig)
        cols = [(e, s, c) for e in support for s, c in trig]
        if len(cols) > most or (len(cols) > MAX_EACH_BASIS and not joint.affords(len(cols) + 4)):
            continue
        fewer = _fewer_angles(it, moving_angles) if len(cols) > MAX_JOINT_BASIS else None
        if fewer is not None:
            return _over_moving_angles(it, fewer, support, geometry, joint, monomials_in_full)
        points = joint.take(len(cols) + 4)
        if len(points) < len(cols) + 4:
            return None, "lengths and angles could not be re-drawn", AngleFailure(frozenset(it.angles))
        X, D, norms, solve = _design(joint, it.angles, cols, dens, len(points))
        Y = np.array([B[it.ab] for _, B in points])[:, None] * D  # one right-hand side a denominator
        C = solve(Y) / norms[:, None]
        residual, size = np.linalg.norm(X @ C - Y, axis=0), np.linalg.norm(Y, axis=0)
        for j, den in enumerate(dens):
            if residual[j] > FIT_TOL * size[j]:
                continue
            expr, why = _trig_sum(it, cols, C[:, j], den, 1e-9 * size[j] / norms.max(), geometry) or (None, why)
            if expr is not None:
                return expr, why, None
    in_full = monomials_in_full and _sums_in_full(n_a, len(support))
    return None, why, AngleFailure(frozenset(it.angles), in_full=in_full)


def _fewer_angles(it: Unresolved, moving_angles: MovingAngles | None) -> list[int] | None:
    """The item's angles that move its weight, where some do not (None where all do, or
    `moving_angles` is not given)."""
    if moving_angles is None:
        return None
    fewer = moving_angles(it.ab, list(it.angles))
    return fewer if len(fewer) < len(it.angles) else None


def _over_moving_angles(it: Unresolved, fewer: list[int], support, geometry: Geometry, joint: RedrawnWeights,
                        monomials_in_full: bool) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """fit_trig_sums over the angles that move the weight. A coefficient that does not change
    with an angle is the same trig sum without it (the sums' monomials are independent), and
    the families over fewer angles hold those over more, and need fewer geometries of lengths
    and angles (1 - sin(r)^2 cos(p)^2 on a path of 3 angles: 45 instead of 129). A failure stands for the
    item's own angles, as fitted over all of them (in full as that would be: a fit over other
    lengths asks again where it was not)."""
    expr, why, _ = fit_trig_sums(replace(it, angles=fewer), support, geometry, joint, monomials_in_full)
    if expr is not None:
        return expr, why, None
    in_full = monomials_in_full and _sums_in_full(len(it.angles), len(support))
    return None, why, AngleFailure(frozenset(it.angles), in_full=in_full)


def _design(joint: RedrawnWeights, angles: list[int], cols, dens, n: int):
    """The columns of a trig family and of the denominators at the first n points of the joint
    pool, the columns' norms and the least-squares solve over them (min-norm, numpy's lstsq
    cutoff, from one SVD), kept with the pool: the weights of one path and support share them."""
    designs = _DESIGNS.setdefault(joint, {})
    key = (tuple(angles), tuple((tuple(map(int, e)), s, c) for e, s, c in cols), tuple(dens), n)
    if key not in designs:
        L, A = joint.arrays(n)
        XD = _product_columns(cols + [(np.zeros(L.shape[1]), *den) for den in dens], angles, L, A)
        X, D = XD[:, :len(cols)], XD[:, len(cols):]
        norms = np.linalg.norm(X, axis=0)
        U, sv, Vt = np.linalg.svd(X / norms, full_matrices=False)
        keep = sv > np.finfo(float).eps * max(X.shape) * sv[0]

        def solve(Y: np.ndarray) -> np.ndarray:
            return Vt[keep].T @ ((U[:, keep].T @ Y) / sv[keep, None])

        designs[key] = X, D, norms, solve
    return designs[key]


def _trig_sum(it: Unresolved, cols, coef: np.ndarray, den, negligible: float, geometry: Geometry
              ) -> tuple[sp.Expr | None, str] | None:
    """The exact fit `coef` of fit_trig_sums as an expression over `den`, verified at the item's
    checks (expression, 'verified'); (None, why) when the check fails or a structural factor
    makes the coefficients rationals (the monomial searches' work); None when every
    coefficient is negligible (at most `negligible`). The fit's coefficients are unique. Each
    is written as the small rational it is, where the sum with those rationals matches the
    checks to EXACT_TOL (or no worse than the numbers: a fit's own rounding); otherwise as the number it is, to 12
    digits: a number of the file (a tilted axis, an rpy triple), which may lie within 1e-7 of a
    rational (cot^2 of a CAD axis 4e-7 off 45 degrees is 1.0000011), verified at MATCH_TOL as
    every weight is; not where one is below FIT_NOISE of the largest (an ill-conditioned
    family leaves 1e-8 on the 0s, and such sums match the checks to 1e-9 all the same)."""
    terms = [(v, col) for col, v in zip(cols, coef, strict=True) if abs(v) > negligible]
    if not terms:
        return None
    denominator = geometry.ratio_denominator
    ratios = [small_rational(v, denominator) for v, _ in terms]
    if None in ratios and any(all(small_rational(x / float(f), denominator) is not None for x, _ in terms)
                              for f in structural_factors(geometry) if f != 1):
        return None, f"a coefficient {terms[ratios.index(None)][0]:.10g} is no small rational"
    numbers = [to_file_digits(x) for x, _ in terms]
    noise = min(terms, key=lambda t: abs(t[0]))[0]
    if abs(noise) < FIT_NOISE * max(abs(x) for x, _ in terms):  # an ill-conditioned family's: no number of the file
        kept, error, why = [], np.inf, f"a coefficient {noise:.3g} is the fit's noise"
    else:
        kept, error, why = _sum_and_mismatch(it, geometry, terms, numbers, den)
    if any(r is not None for r in ratios):
        rational = [r if r is not None else n for r, n in zip(ratios, numbers, strict=True)]
        kept_rational, error_rational, why_rational = _sum_and_mismatch(it, geometry, terms, rational, den)
        if error_rational <= (NOISY_TOL if error == np.inf else max(EXACT_TOL, RATIONAL_MARGIN * error)):
            kept, error, why = kept_rational, error_rational, why_rational
    return (_expression(it, geometry, kept, den), "verified") if error <= MATCH_TOL else (None, why)


def _sum_and_mismatch(it: Unresolved, geometry: Geometry, terms, values, den) -> tuple[list, float, str]:
    """The terms with these coefficients (0s dropped) and their _mismatch."""
    kept = [(r, *col) for r, (_, col) in zip(values, terms, strict=True) if r != 0]
    return kept, *_mismatch(it, geometry, kept, den)


def _expression(it: Unresolved, geometry: Geometry, kept: list, den) -> sp.Expr:
    """The sum of `kept` (coefficient, length exponents, sin, cos) over `den`, in the symbols."""
    lsyms, asyms = geometry.symbols
    names = [asyms[k] for k in it.angles]
    numerator = sp.Add(*[Monomial(r, tuple(map(int, e)), tuple(s), tuple(c)).to_sympy(lsyms, names)
                         for r, e, s, c in kept])
    expr = numerator / Monomial(Fraction(1), (), *den).to_sympy((), names) if any(map(any, den)) else numerator
    if any(isinstance(r, float) for r, *_ in kept):  # factoring over floats is slow and finds nothing
        return sp.factor_terms(expr)
    return shorter_factored(expr)


def _sums_in_full(n_angles: int, n_support: int) -> bool:
    """Whether fit_trig_sums tries every family and denominator over n angles with that many
    length monomials, none skipped for its size (so over fewer angles it finds nothing more:
    their families are within these)."""
    if n_angles > 2:  # more: no denominators past 3, degree 2 only in each of 3
        return False
    return all(len(trig_monomials(n_angles, degree, each)) * max(1, n_support) <= min(most, MAX_EACH_BASIS)
               for degree, each, most in _trig_families(n_angles))  # a pool may not afford more
