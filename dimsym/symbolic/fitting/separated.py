"""Structured fitting of the weights that are no monomial.

Open chains (the separated fit): a weight of length dimension d >= 0 is a polynomial of
degree d in the lengths of its path (the rows between the two parameters' bodies) whose
coefficients are functions of the angles, because the regrouping moves a parameter body to
body through the rows' transforms. At a few fixed angle sets the lengths alone are
re-drawn and one least-squares solve per (dimension, path) group gives the coefficient of
every length monomial of every weight of the group; each coefficient is then matched by the
monomial search over the angles at the first set and checked at the others; the assembled
sum is verified at the fresh geometries of the monomial checks. The work is bounded (basis
sizes, angle factors) so that a weight that fits nothing costs a few solves.

Closed loops (the rational path): N / D, N a sum of admissible monomials with small rational
coefficients and D a monomial, over more re-drawn geometries (the 3-PRS has
lm^2 (1 + sin a)^2 / lr).
"""
from __future__ import annotations

import functools
import itertools
import math
import weakref
from collections import defaultdict
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Callable

import numpy as np
import sympy as sp

from ...numeric.geometry import UNDRAWABLE, Geometry, RedrawnWeights, agrees, prefetch
from ..monomials import safe_value, structural_factors
from ..algebra import (Monomial, exponent_vector, length_basis, length_monomial, monomial_count, power_products,
                       rational, simplest_first, spread, spread_exponents, trig_monomials)
from ..search import TableTooLarge, find_monomials

ANGLE_SETS = 3  # fixed angle sets of the separated fit: one to search the coefficients at, two to check
MAX_LENGTH_BASIS = 45  # length monomials of one solve (9 lengths at d = 2)
MAX_RELEVANT_BASIS = 66  # ... of the last solve, over the lengths a weight moves with (11 at d = 2)
FIT_TOL = 1e-7  # relative residual of an exact fit
TRIG_FACTORS = (4, 6, 8)  # sin/cos factors of a coefficient, tried in turn (8 only over few angles)
MAX_COEFFICIENT_ANGLES = 8  # a coefficient over more angles is not searched (12 angles: tables of 3 M entries a path)
MAX_COEFFICIENT_MATCHES = 64  # nominal matches of a coefficient tested at the other angle sets
COEFFICIENT_TOL = 1e-7  # relative agreement of a searched coefficient
TRIG_SUM_DEGREES = (2, 4)  # sin/cos degree of an angle coefficient that is a sum
MAX_JOINT_BASIS = 80  # unknowns of a fit over lengths and angles together
MAX_EACH_BASIS = 130  # unknowns of the last trig family (degree 4 in each of two angles: 81 a length monomial)
MAX_SPARSE_BASIS = 400  # length monomials a sparse fit picks its few from
GOLDEN = (5 ** 0.5 - 1) / 2  # steps of moved_by: k * GOLDEN mod 1 never repeats


@dataclass
class Unresolved:
    """A weight the monomial search left, with what the fit needs to know about it."""

    ab: tuple[int, int]
    dimension: int
    lengths: list[int]  # indices into geometry.lengths: the lengths of its path
    angles: list[int]  # indices into geometry.angles: the named angles of its path
    scale: float  # below it a value counts as zero
    checks: list[tuple[dict, float]] = field(default_factory=list)  # (geometry, weight) it must match
    rows: list[list[int]] = field(default_factory=list)  # the lengths of each row of its path, in path order
    divisor: "Divisor | None" = None  # the weight is a polynomial over this one (fit_over_divisors)

    @property
    def degree(self) -> int:
        """Length degree of the polynomial fitted: the weight's, or its numerator's over the divisor."""
        return self.dimension + (self.divisor.degree if self.divisor else 0)

    def target(self, lengths: np.ndarray, weight: float) -> float:
        """What the polynomial fit reproduces at a geometry: the weight, times the divisor there."""
        return weight * self.divisor.value(lengths) if self.divisor else weight


@dataclass(frozen=True)
class Divisor:
    """A polynomial in the lengths (rational coefficients) that a weight is a polynomial over."""

    exponents: tuple[tuple[int, ...], ...]
    coefficients: tuple[Fraction, ...]

    @property
    def degree(self) -> int:
        return sum(self.exponents[0])

    @property
    def lengths(self) -> list[int]:
        return sorted({k for e in self.exponents for k, n in enumerate(e) if n})

    def value(self, lengths: np.ndarray) -> float:
        return float(power_products(lengths, self.exponents) @ np.array([float(c) for c in self.coefficients]))

    def to_sympy(self, symbols) -> sp.Expr:
        return sp.Add(*[rational(c) * length_monomial(symbols, e)
                        for e, c in zip(self.exponents, self.coefficients)])


@dataclass(frozen=True)
class AngleFailure:
    """A weight whose length polynomial fitted exactly but whose angle coefficients then fitted
    nothing, over these named angles. The coefficients of a polynomial in the lengths are
    unique, so a fit over other lengths with the same angles (the end-row windows, the
    relevance probe) asks the same question again. `in_full`: every search of these angles
    was made in full, none stopped at a limit, so fits over fewer of them are within it;
    `final`: no fit over any angles can answer it (an exact trig sum of it, which any
    expression the searches write would give, has coefficients that no structural factor
    makes small rationals)."""

    angles: frozenset[int]
    in_full: bool = False
    final: bool = False

    def answers(self, angles) -> bool:
        """Whether a fit over `angles` would ask again what this failure answered."""
        asked = frozenset(angles)
        return self.final or asked == self.angles or (self.in_full and asked <= self.angles)


def length_bases(it: Unresolved, n_lengths: int, most: int = MAX_LENGTH_BASIS
                 ) -> list[tuple[list[tuple[int, ...]], tuple[int, ...]]]:
    """(numerator monomials, denominator exponents) tried for a weight, in turn, each basis at
    most `most`: for d = 2 the squares and the products within a row, then also the
    products of neighbouring rows, then every monomial of degree d of its path (the regrouping
    moves a parameter one row at a time, so the short forms are the common ones); then, over a
    length of the two end rows (standard DH frames sit at a link's far end), every numerator of
    degree d + 1."""
    none = (0,) * n_lengths
    full = length_basis(it.degree, it.lengths, n_lengths, most) or []
    tiers = [(full, none)]
    if it.degree == 2:
        def product(k, l):
            return exponent_vector((k, l), n_lengths)
        within = list(dict.fromkeys(product(k, l) for r in it.rows for i, k in enumerate(r) for l in r[i:]))
        near = list(dict.fromkeys(within + [product(k, l) for r, s in zip(it.rows, it.rows[1:]) for k in r for l in s]))
        tiers = [(within, none), (near, none), (full, none)]
    ends = dict.fromkeys((it.rows[0] + it.rows[-1]) if it.rows else [])
    over = length_basis(it.degree + 1, it.lengths, n_lengths, most) or []
    for k in ends if it.divisor is None and over else ():
        tiers.append((over, exponent_vector((k,), n_lengths)))
    out = []
    for basis, den in tiers:
        if basis and len(basis) <= most and (not out or den != none or len(basis) > len(out[-1][0])):
            out.append((basis, den))
    return out


MovingAngles = Callable[[tuple[int, int], list[int]], list[int]]  # the angles (indices) of a list that move a weight


class FitPools:
    """The re-drawn geometries of the separated fits of one search, shared by all of them:
    pools of signed lengths at fixed angle sets (drawn when first needed) and one pool of
    lengths and angles together; `moving_angles`, when given, tells which of a weight's angles
    move it (fit_trig_sums asks it before its largest family). Each pool draws from a stream of
    its own (Generator.spawn, which leaves `rng` as it is), so what one fit asks of its pool
    moves no other pool's geometries (romeo's weights at the edge of the fits' tolerance came
    and went with the size of the joint pool)."""

    def __init__(self, geometry: Geometry, beta_at: Callable[[dict], np.ndarray], rng: np.random.Generator,
                 moving_angles: MovingAngles | None = None):
        self.geometry, self.beta_at, self.rng = geometry, beta_at, rng.spawn(1)[0]
        self.moving_angles = moving_angles
        self.angle_sets: list[dict[str, float]] = []
        self.pools: list[RedrawnWeights] = []
        self.joint = RedrawnWeights(geometry, beta_at, self.rng.spawn(1)[0], wide=True)

    def sets(self, n: int) -> tuple[list[dict[str, float]], list[RedrawnWeights]]:
        """The first n angle sets and their pools of re-drawn lengths."""
        while len(self.pools) < n:
            A = {k: v for k, v in self.geometry.redraw(self.rng, wide=True).items() if k in self.geometry.angles}
            self.angle_sets.append(A)
            self.pools.append(RedrawnWeights(self.geometry, self.beta_at, self.rng.spawn(1)[0], wide=True, angles=A,
                                             signs=True))
        return self.angle_sets[:n], self.pools[:n]


def fit_separated(items: list[Unresolved], geometry: Geometry, beta_at: Callable[[dict], np.ndarray],
                  rng: np.random.Generator, engine: str = "indexed", pools: FitPools | None = None,
                  failures: dict[tuple[int, int], AngleFailure] | None = None, most: int = MAX_LENGTH_BASIS
                  ) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
    """(expression, 'verified') or (None, why not) for each item (see the module doc); `pools`:
    re-drawn geometries to share with other fits (default: drawn for this call); `failures`,
    when given, receives the AngleFailure of each weight whose angle coefficients fit nothing;
    `most`: the length monomials of a solve at most."""
    out: dict[tuple[int, int], tuple[sp.Expr | None, str]] = {}
    n_l = len(geometry.lengths)
    groups: dict[tuple, list[Unresolved]] = defaultdict(list)
    for it in items:
        if it.dimension < 0:
            out[it.ab] = (None, "a negative length dimension is no polynomial")
        elif not length_bases(it, n_l, most):
            out[it.ab] = (None, f"more than {most} length monomials on its path" if it.lengths
                          else f"no length on its path for a weight of length dimension {it.dimension}")
        else:
            groups[(it.dimension, tuple(it.lengths), tuple(map(tuple, it.rows)), it.divisor)].append(it)
    if not groups:
        return out
    named_angles = list(geometry.angles)
    n_sets = ANGLE_SETS if any(it.angles for g in groups.values() for it in g) else 1  # no angle: one set
    shared = pools or FitPools(geometry, beta_at, rng)
    angle_sets, pools = shared.sets(n_sets)
    joint = shared.joint  # lengths and angles together
    for group in groups.values():
        pending = list(group)
        for basis, den in length_bases(group[0], n_l, most):
            coefficients = _solve_at_sets(basis, den, pending, pools)
            if coefficients is None:
                break
            still = []
            for j, it in enumerate(pending):
                per_set = [c[j] for c in coefficients]
                if any(c is None for c in per_set):
                    still.append(it)
                else:
                    out[it.ab] = _assemble(it, basis, den, per_set, angle_sets, geometry, named_angles, engine,
                                           joint, failures, shared.moving_angles)
            pending = still
            if not pending:
                break
        pending = _sparse(pending, pools, geometry, angle_sets, named_angles, engine, joint, out, shared.moving_angles)
        for it in pending:
            out[it.ab] = (None, "no polynomial of its dimension in the lengths of its path (within "
                                f"{most} monomials, over at most one length of its end rows), "
                                "or its lengths could not be re-drawn alone")
    return out


MAX_DIVISOR_BASIS = 60  # unknowns of the linearised fit w D = N that finds a divisor
DIVISOR_SEEDS = 2  # weights of one column a divisor is sought from


def find_divisor(it: Unresolved, geometry: Geometry, pool: RedrawnWeights) -> Divisor | None:
    """A polynomial D of degree 1 in the lengths of the item's path such that the weight
    times D is a polynomial N of degree d + 1 there: the linearised fit w D - N = 0 over
    re-drawn lengths, whose solutions must form one line (D is then unique up to a factor),
    scaled to small rational coefficients. None if there is none (or the path has named angles)."""
    if it.angles or it.dimension < 0:
        return None
    n_l = len(geometry.lengths)
    numerator = length_basis(it.dimension + 1, it.lengths, n_l, MAX_DIVISOR_BASIS)
    denominator = length_basis(1, it.lengths, n_l)
    if numerator is None or len(denominator) < 2 or len(numerator) + len(denominator) > MAX_DIVISOR_BASIS:
        return None
    unknowns = len(numerator) + len(denominator)
    points = pool.take(unknowns + 6)
    if len(points) < unknowns + 6:
        return None
    L = np.array([geometry.arrays(g)[0] for g, _ in points])
    y = np.array([B[it.ab] for _, B in points])
    A = np.hstack([power_products(L, numerator), -y[:, None] * power_products(L, denominator)])
    norms = np.linalg.norm(A, axis=0)
    if not norms.all():
        return None
    _, sv, Vt = np.linalg.svd(A / norms, full_matrices=False)
    if len(sv) < unknowns or sv[-1] > FIT_TOL * sv[0] or sv[-2] <= 1e3 * sv[-1]:
        return None  # no exact quotient, or no unique one
    d = (Vt[-1] / norms)[len(numerator):]
    keep = np.abs(d) > 1e-9 * np.abs(d).max()
    if keep.sum() < 2:
        return None  # a monomial divisor: the polynomial fit tries those
    coefficients = [_rational(x) for x in d[keep] / np.abs(d[keep]).min()]
    if any(c is None for c in coefficients):
        return None
    return Divisor(tuple(e for e, k in zip(denominator, keep) if k), tuple(coefficients))


def fit_over_divisors(items: list[Unresolved], geometry: Geometry, pools: FitPools, engine: str = "indexed"
                      ) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
    """Weights that are quotients N / D (coupled trees: joints that turn together on different
    branches regroup parameters through the inverse of a matrix of their placements, as
    Cramer's rule divides by a determinant). The weights of one dependent parameter share
    their denominator: D is found from its simplest weight (find_divisor), then each weight
    of the column is fitted as a polynomial over D (fit_separated) and verified as N / D.
    Only the weights it finds are returned."""
    out: dict[tuple[int, int], tuple[sp.Expr | None, str]] = {}
    by_column: dict[int, list[Unresolved]] = defaultdict(list)
    for it in items:
        by_column[it.ab[1]].append(it)
    _, (pool,) = pools.sets(1)
    for column in by_column.values():
        tried: list[Divisor] = []
        for seed in sorted(column, key=lambda it: (it.dimension, len(it.lengths)))[:DIVISOR_SEEDS]:
            if seed.ab in out:
                continue
            D = find_divisor(seed, geometry, pool)
            if D is None or D in tried:
                continue
            tried.append(D)
            over = [replace(it, lengths=sorted(set(it.lengths) | set(D.lengths)), rows=it.rows + [D.lengths],
                            divisor=D) for it in column if it.ab not in out]
            fits = fit_separated(over, geometry, pools.beta_at, pools.rng, engine, pools)
            out.update({ab: fit for ab, fit in fits.items() if fit[0] is not None})
    return out


def _sparse(pending: list[Unresolved], pools, geometry: Geometry, angle_sets, named_angles, engine, joint,
            out: dict, moving_angles: MovingAngles | None = None) -> list[Unresolved]:
    """Weights whose path has too many length monomials for a full solve: the few monomials of
    the full basis that reproduce the weight exactly (orthogonal matching pursuit on the
    geometries drawn already), solved again at every angle set; the weights left."""
    n_l = len(geometry.lengths)
    still = []
    for it in pending:
        full = length_basis(it.degree, it.lengths, n_l, MAX_SPARSE_BASIS)
        n = len(pools[0].points)  # the geometries drawn already at the first angle set
        if full is None or len(full) <= MAX_LENGTH_BASIS or n < 8:
            still.append(it)
            continue
        support = _pursuit(full, it, geometry, pools[0].points, max_terms=n - 4)
        if support is None:
            still.append(it)
            continue
        basis = [full[k] for k in support]
        den = (0,) * n_l
        per_set = [_solve(basis, den, [it], *_points_and_lengths(p, len(basis) + 3))[0] for p in pools]
        if any(c is None for c in per_set):
            still.append(it)
        else:
            out[it.ab] = _assemble(it, basis, den, per_set, angle_sets, geometry, named_angles, engine, joint,
                                   moving_angles=moving_angles)
    return still


def _pursuit(basis, it: Unresolved, geometry: Geometry, points, max_terms: int) -> list[int] | None:
    """Indices of a few columns that reproduce the weight exactly at `points` (greedy), or None."""
    L = np.array([geometry.arrays(g)[0] for g, _ in points])
    X = power_products(L, basis)
    y = np.array([it.target(x, B[it.ab]) for x, (_, B) in zip(L, points)])
    X = X / np.linalg.norm(X, axis=0)
    chosen: list[int] = []
    r = y.copy()
    for _ in range(max_terms):
        k = int(np.argmax(np.abs(X.T @ r)))
        if k in chosen:
            return None
        chosen.append(k)
        c, *_ = np.linalg.lstsq(X[:, chosen], y, rcond=None)
        r = y - X[:, chosen] @ c
        if np.linalg.norm(r) <= FIT_TOL * np.linalg.norm(y):
            return chosen
    return None


def _solve_at_sets(basis, den, group: list[Unresolved], pools: list[RedrawnWeights]
                   ) -> list[list[np.ndarray | None]] | None:
    """_solve at each angle set: over the whole basis at the first, over the monomials some
    weight of the group has there at the others (a coefficient that vanishes at random
    angles is zero: the few terms need few re-drawn geometries, a third of the W of a robot
    with named angles), each vector of coefficients over the whole basis. None when the
    geometries cannot be drawn."""
    first, lengths = _points_and_lengths(pools[0], len(basis) + 3)
    if len(first) < len(basis) + 3:
        return None
    out = [_solve(basis, den, group, first, lengths)]
    found = [c for c in out[0] if c is not None]
    support = sorted({int(k) for c in found for k in np.flatnonzero(np.abs(c) > 1e-9 * np.abs(c).max(initial=0))})
    if not support:  # no weight fits at the first set (or all fit 0): nothing to solve at the others
        return out + [[None] * len(group) for _ in pools[1:]]
    for pool in pools[1:]:
        points, lengths = _points_and_lengths(pool, len(support) + 3)
        if len(points) < len(support) + 3:
            return None
        on_support = _solve([basis[k] for k in support], den, group, points, lengths)
        out.append([None if c is None else spread(c, support, len(basis)) for c in on_support])
    return out


def _points_and_lengths(pool: RedrawnWeights, k: int) -> tuple[list, np.ndarray]:
    """The first k points of a pool and their lengths, one point a row."""
    points = pool.take(k)
    return points, pool.arrays(len(points))[0]


def _solve(basis, den, group: list[Unresolved], points, lengths: np.ndarray) -> list[np.ndarray | None]:
    """Coefficients of the length monomials of each weight of the group times the denominator,
    at one angle set (None for a weight the fit does not reproduce exactly); `lengths`: those of
    the points, one a row (RedrawnWeights.arrays: the fits ask for the same points thousands of times)."""
    X = power_products(lengths, basis)
    Y = np.array([[it.target(x, B[it.ab]) for it in group] for x, (_, B) in zip(lengths, points)]) * \
        power_products(lengths, [den])
    norms = np.linalg.norm(X, axis=0)
    C, *_ = np.linalg.lstsq(X / norms, Y, rcond=None)
    C = C / norms[:, None]
    residual = np.linalg.norm(X @ C - Y, axis=0)
    size = np.maximum(np.linalg.norm(Y, axis=0), 1e-300)
    return [C[:, j] if residual[j] <= FIT_TOL * size[j] else None for j in range(len(group))]


def _assemble(it: Unresolved, basis, den, per_set, angle_sets, geometry: Geometry, named_angles, engine,
              joint: RedrawnWeights, failures: dict | None = None, moving_angles: MovingAngles | None = None
              ) -> tuple[sp.Expr | None, str]:
    """_angle_coefficients, its failure kept in `failures` (an item over a divisor asks another
    question than the same weight without it: not kept)."""
    expr, why, failure = _angle_coefficients(it, basis, den, per_set, angle_sets, geometry, named_angles, engine,
                                             joint, moving_angles)
    if expr is None and failures is not None and it.divisor is None:
        failures[it.ab] = failure
    return expr, why


def _angle_coefficients(it: Unresolved, basis, den, per_set, angle_sets, geometry: Geometry, named_angles, engine,
                        joint: RedrawnWeights, moving_angles: MovingAngles | None = None
                        ) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """The sum of (monomial in the angles) * (length monomial), verified at the item's checks;
    when a coefficient is no monomial in the angles, a sum of them (fit_trig_sums); with the
    AngleFailure of a failure."""
    typical = max(abs(v) for v in geometry.lengths.values()) if geometry.lengths else 1.0
    idx = list(it.angles) + list(range(len(named_angles), geometry.n_angles))
    den = np.array(den)
    support = [(k, e) for k, e in enumerate(basis)
               if max(abs(c[k]) for c in per_set) * typical ** (it.degree + den.sum())
               > 1e-9 * max(it.scale, 1e-300) * typical ** (it.degree - it.dimension)]
    asked = AngleFailure(frozenset(it.angles))
    if not support:
        return None, "the fit is zero", asked

    limited = []  # a monomial search that stopped at a limit of its own (fewer angles might not)

    def angle_terms(factor) -> list | None:
        """(monomial in the angles idx, length exponents) of each term, every coefficient over
        `factor`; None if one is no such monomial."""
        terms = []
        for k, e in support:
            trig, complete = _angle_function([c[k] / float(factor) for c in per_set], idx, angle_sets, geometry,
                                             named_angles, engine)
            if trig is None:
                limited.append(not complete)
                return None
            terms.append((trig, np.array(e) - den))
        return terms

    # sqrt(2)/2 (L1 + L2) behind a pi/4 row: every coefficient over a structural factor
    found = next(((f, t) for f in structural_factors(geometry) if (t := angle_terms(f)) is not None), None)
    if found is None:
        if it.divisor is not None:
            return None, "a coefficient of its numerator is no monomial in the angles", asked
        return fit_trig_sums(it, [np.array(e) - den for _, e in support], geometry, joint, not any(limited),
                             moving_angles)
    factor, angle_part = found
    divisor = it.divisor.value if it.divisor else (lambda lengths: 1.0)
    why = _verify(it, geometry, lambda lengths, angles: float(factor) * sum(
        m.value(np.zeros(0), angles[idx]) * float(power_products(lengths, [e])[0]) for m, e in angle_part) / divisor(lengths))
    if why:
        return None, why, asked
    lsyms, asyms = geometry.symbols
    expr = factor * sp.Add(*[m.to_sympy([], [asyms[k] for k in idx]) * length_monomial(lsyms, e)
                             for m, e in angle_part])
    if it.divisor is None:  # factored only over a radical (sp.factor on every fit: 3 s of the Talos' 400)
        return (expr if factor == 1 else _shorter_factored(expr)), "verified", None
    return min((expr / it.divisor.to_sympy(lsyms), sp.factor(expr) / sp.factor(it.divisor.to_sympy(lsyms))),
               key=sp.count_ops), "verified", None


def _verify(it: Unresolved, geometry: Geometry, value_at) -> str | None:
    """None if value_at(lengths, angles) matches the weight at each of the item's checks."""
    for k, (g, target) in enumerate(it.checks):
        lengths, angles = geometry.arrays(g)
        try:
            v = value_at(lengths, angles)
        except ZeroDivisionError:
            v = math.nan
        if not agrees(v, target, it.scale):
            return f"the fitted sum differs at check geometry {k + 1}: {v:.6g} vs {target:.6g}"
    return None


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


def _verify_columns(it: Unresolved, geometry: Geometry, cols, weights: np.ndarray, den) -> str | None:
    """None if sum(weights * cols) / den matches the weight at each of the item's checks."""
    L, A = _stacked_arrays(geometry, [g for g, _ in it.checks])
    D = _product_columns([(np.zeros(len(geometry.lengths)), *den)], it.angles, L, A)[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        values = (_product_columns(cols, it.angles, L, A) @ weights) / D
    for k, (v, (_, target)) in enumerate(zip(values, it.checks)):
        if not agrees(v, target, it.scale):
            return f"the fitted sum differs at check geometry {k + 1}: {v:.6g} vs {target:.6g}"
    return None


def _trig_families(n_angles: int) -> list[tuple[int, bool, int]]:
    """(degree, in each angle, most unknowns) of the trig families fit_trig_sums tries, in turn."""
    families = [(degree, False, MAX_JOINT_BASIS) for degree in TRIG_SUM_DEGREES]
    # a rotation per row: degree 4 in an angle of two rows
    families.append((4 if n_angles <= 2 else 2, True, MAX_EACH_BASIS))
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
    product of two rotation entries with degree 4), at most MAX_EACH_BASIS. The denominators
    are solved for together (one factorisation of the family's columns, one right-hand side
    each); a family whose monomials an earlier one had (one angle or none) is not solved again.
    A failure comes with its AngleFailure: final when an exact fit's coefficients are no small
    rationals, nor over any structural factor (they are unique, so no other family,
    denominator or set of angles can give one: the search ends there); in full when every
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
        if trig is None or trig in tried:
            continue
        tried.append(trig)
        cols = [(e, s, c) for e in support for s, c in trig]
        if len(cols) > most:
            continue
        if moving_angles is not None and len(cols) > MAX_JOINT_BASIS:
            fewer = moving_angles(it.ab, list(it.angles))
            if len(fewer) < n_a:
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
            expr, why, unique = _trig_sum(it, cols, C[:, j], den, 1e-9 * size[j] / norms.max(), geometry) \
                or (None, why, False)
            if expr is not None:
                return expr, why, None
            if unique:
                return None, why, AngleFailure(frozenset(it.angles), final=True)
    in_full = monomials_in_full and _sums_in_full(n_a, len(support))
    return None, why, AngleFailure(frozenset(it.angles), in_full=in_full)


def _over_moving_angles(it: Unresolved, fewer: list[int], support, geometry: Geometry, joint: RedrawnWeights,
                        monomials_in_full: bool) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """fit_trig_sums over the angles that move the weight. A coefficient that does not change
    with an angle is the same trig sum without it (the sums' monomials are independent), and
    the families over fewer angles hold those over more (romeo's shoulders, 1 - sin(r)^2 cos(p)^2
    of 3 angles: 45 geometries of lengths and angles instead of 129). A failure stands for the
    item's own angles, as fitted over all of them (in full as that would be: a fit over other
    lengths asks again where it was not), final where the fit was exact (its coefficients unique)."""
    expr, why, failure = fit_trig_sums(replace(it, angles=fewer), support, geometry, joint, monomials_in_full)
    if expr is not None:
        return expr, why, None
    in_full = monomials_in_full and _sums_in_full(len(it.angles), len(support))
    return None, why, AngleFailure(frozenset(it.angles), in_full=in_full, final=failure.final)


_DESIGNS: "weakref.WeakKeyDictionary[RedrawnWeights, dict]" = weakref.WeakKeyDictionary()


def _design(joint: RedrawnWeights, angles: list[int], cols, dens, n: int):
    """The columns of a trig family and of the denominators at the first n points of the joint
    pool, the columns' norms and the least-squares solve over them (min-norm, numpy's lstsq
    cutoff, from one SVD), kept with the pool: the weights of one path and support share them
    (romeo: 748 fits over 240 designs)."""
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
              ) -> tuple[sp.Expr | None, str, bool] | None:
    """The exact fit `coef` of fit_trig_sums as an expression over `den`, verified at the item's
    checks (expression, 'verified', False); (None, why, unique) when a coefficient is no small
    rational (unique: nor over any structural factor) or the check fails; None when every
    coefficient is negligible (at most `negligible`)."""
    terms = [(v, col) for col, v in zip(cols, coef) if abs(v) > negligible]
    if not terms:
        return None
    ratios = [_rational(v) for v, _ in terms]
    if None in ratios:
        v = terms[ratios.index(None)][0]
        over_factor = any(all(_rational(x / float(f)) is not None for x, _ in terms)
                          for f in structural_factors(geometry) if f != 1)
        return None, f"a coefficient {v:.10g} is no small rational", not over_factor
    kept = [(r, *col) for r, (_, col) in zip(ratios, terms)]
    weights = np.array([float(r) for r, *_ in kept])
    why = _verify_columns(it, geometry, [(e, s, c) for _, e, s, c in kept], weights, den)
    if why is not None:
        return None, why, False
    lsyms, asyms = geometry.symbols
    names = [asyms[k] for k in it.angles]
    numerator = sp.Add(*[Monomial(r, tuple(map(int, e)), tuple(s), tuple(c)).to_sympy(lsyms, names)
                         for r, e, s, c in kept])
    expr = numerator / Monomial(Fraction(1), (), *den).to_sympy((), names) if any(map(any, den)) else numerator
    return _shorter_factored(expr), "verified", False


@functools.lru_cache(maxsize=4096)
def _shorter_factored(expr: sp.Expr) -> sp.Expr:
    """The expression or its sp.factor, whichever is shorter: the same weight is fitted again
    by each split a robot tries (tiago_pro: 405 fits of 204 expressions, 14 ms a factor)."""
    return min((expr, sp.factor(expr)), key=sp.count_ops)


def _angle_function(values, idx: list[int], angle_sets, geometry: Geometry, named_angles, engine
                    ) -> tuple[Monomial | None, bool]:
    """A monomial in the sin/cos of the angles idx (named ones of the path, then the
    structural ones) with the given values at the angle sets, or None; and whether the search
    was made in full (no limit of the number of angles, of a table or of the matches kept
    stopped it: over fewer angles it finds nothing more)."""
    def at(A):
        return np.array([A[n] for n in named_angles] + list(geometry.structural), dtype=float)[idx]

    A0 = at(angle_sets[0])
    if any(abs(math.sin(a)) <= 1e-9 or abs(math.cos(a)) <= 1e-9 for a in A0) or len(idx) > MAX_COEFFICIENT_ANGLES:
        return None, False
    if not idx:  # a constant: a small rational
        r = Fraction(values[0]).limit_denominator(12)
        return (Monomial(r, (), (), ()) if abs(float(r) - values[0]) <= 1e-7 * abs(values[0]) else None), True
    complete = True
    for factors in TRIG_FACTORS:
        if factors > 4 and len(idx) > {6: 5, 8: 3}[factors]:
            return None, False
        try:
            found = find_monomials(values[0], 0, np.zeros(0), A0, engine=engine, alpha_factors=factors,
                                   rel_tol=COEFFICIENT_TOL, max_matches=MAX_COEFFICIENT_MATCHES)
        except TableTooLarge:  # too many angles on the path for these factors
            return None, False
        complete = complete and len(found) < MAX_COEFFICIENT_MATCHES
        for m in found:
            if all(abs(m.value(np.zeros(0), at(A)) - v) <= 1e-6 * max(abs(v), 1e-300)
                   for A, v in zip(angle_sets[1:], values[1:])):
                return m, complete
    return None, complete


def _sums_in_full(n_angles: int, n_support: int) -> bool:
    """Whether fit_trig_sums tries every family and denominator over n angles with that many
    length monomials, none skipped for its size (so over fewer angles it finds nothing more:
    their families are within these)."""
    if n_angles > 2:  # more: no denominators past 3, degree 2 only in each of 3
        return False
    return all(len(trig_monomials(n_angles, degree, each)) * max(1, n_support) <= most
               for degree, each, most in _trig_families(n_angles))


# ---------------------------------------------------------------- the rational path (closed loops)
MAX_DENOMINATORS = 40  # monomial denominators tried for a rational weight
TRIG_DEGREES = (2, 4)  # sin/cos degree of the sums tried, the smaller first (degree 4 over D = 1 only)
MAX_BASIS = 60  # larger sum bases are not fitted (too many re-drawn geometries)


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


def _rational(x: float) -> Fraction | None:
    f = Fraction(x).limit_denominator(12)
    return f if abs(float(f) - x) <= 1e-7 * max(1.0, abs(x)) else None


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


def fit_sum(value: float, dimension: int, relevant: tuple[list[int], list[int]], geometry: Geometry,
            points: list[tuple[dict, float]], fresh: list[tuple[dict, float]],
            denominator: Monomial | None = None, scale: float = 0.0, trig_degree: int = 2
            ) -> tuple[sp.Expr, str] | tuple[None, str]:
    """N / D: N a sum of admissible monomials with small rational coefficients, D a monomial
    (default 1), that reproduces the weight at `points` (fit), at `fresh` (check) and at the
    nominal geometry."""
    n_l, n_a = len(geometry.lengths), geometry.n_angles
    D = denominator or Monomial(Fraction(1), (0,) * n_l, (0,) * n_a, (0,) * n_a)
    degree = dimension + sum(D.lengths)
    if degree < 0:
        return None, "no numerator of negative length degree"
    basis = sum_basis(degree, relevant[0], relevant[1], n_l, n_a, trig_degree, limit=MAX_BASIS)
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
    for m, c in zip(basis, coef):
        if abs(c) < 1e-8:
            continue
        r = _rational(c)
        if r is None:
            return None, f"coefficient {c:.6g} of {sp.sstr(m.to_sympy(*geometry.symbols))} is no small rational"
        terms.append(Monomial(r, m.lengths, m.sines, m.cosines))
    if not terms:
        return None, "the fit is zero"
    for g, target in fresh + [(geometry.values, value)]:
        d = safe_value(D, geometry, g)
        v = sum(safe_value(t, geometry, g) for t in terms) / d if d else math.nan
        if not agrees(v, target, scale):
            return None, f"the fitted sum differs at a check geometry: {v:.6g} vs {target:.6g}"
    numerator = sp.Add(*[t.to_sympy(*geometry.symbols) for t in terms])
    if denominator is None or D.complexity == 0:
        return numerator, "verified"
    return sp.factor(numerator) / D.to_sympy(*geometry.symbols), "verified"


def relevant_constants(geometry: Geometry, beta_nominal: np.ndarray, beta_at: Callable[[dict], np.ndarray],
                       names: set[str] | None = None) -> dict[str, np.ndarray]:
    """For each named constant (of `names`, default all), a mask of the weights that change
    when it alone changes."""
    probed = [n for n in geometry.values if names is None or n in names]
    if len(probed) > 1:
        prefetch(beta_at, (_moved(geometry, [n]) for n in probed))
    return {n: moved_by(geometry, beta_nominal, beta_at, [n]) for n in probed}


def _moved(geometry: Geometry, names) -> dict[str, float]:
    """The geometry with the constants `names` moved, each by its own step (equal steps could
    keep a ratio of two lengths)."""
    g = dict(geometry.values)
    for k, name in enumerate(sorted(names)):
        step = 0.1 + 0.1 * (k * GOLDEN % 1)  # no two alike (k % 7 kept L_k / L_k+7)
        g[name] = g[name] * (1 + step) if name in geometry.lengths and g[name] != 0 else g[name] + step
    return g


def moved_by(geometry: Geometry, beta_nominal: np.ndarray, beta_at: Callable[[dict], np.ndarray],
             names) -> np.ndarray:
    """A mask of the weights that change when the constants `names` change together (_moved);
    all True where that geometry cannot be drawn (cannot tell)."""
    try:
        b = beta_at(_moved(geometry, names))
    except UNDRAWABLE:
        return np.ones_like(beta_nominal, dtype=bool)
    return np.abs(b - beta_nominal) > 1e-7 * np.maximum(np.abs(beta_nominal), np.abs(b))


def fit_rational(value, dimension, ab, relevant, geometry: Geometry, pool: RedrawnWeights,
                 extra_checks: list[tuple[dict, float]] = (), scale: float = 0.0) -> tuple[sp.Expr | None, str]:
    """A sum of monomials, then sums over monomial denominators, for one weight."""
    n_l, n_a = len(geometry.lengths), geometry.n_angles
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
            expr, why = fit_sum(value, dimension, rel, geometry, [(g, B[ab]) for g, B in fit],
                                [(g, B[ab]) for g, B in fresh] + list(extra_checks), D, scale, trig_degree)
            if expr is not None:
                return expr, "verified"
    return None, f"sum of monomials (over monomial denominators): {why}"
