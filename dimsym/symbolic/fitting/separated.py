"""The separated fit of open chains.

A weight of length dimension d >= 0 is a polynomial of degree d in the lengths of its path
(the rows between the two parameters' bodies) whose coefficients are functions of the
angles, because the regrouping moves a parameter body to body through the rows' transforms.
At a few fixed angle sets the lengths alone are re-drawn and one least-squares solve per
(dimension, path) group gives the coefficient of every length monomial of every weight of
the group; each coefficient is then matched by the monomial search over the angles at the
first set and checked at the others (or fitted as a trig sum, trig_sums.py); the assembled
sum is verified at the fresh geometries of the monomial checks. Where a solve would draw more
geometries than are drawn, each weight's few monomials are first chosen at those (_few_terms).
The work is bounded (basis sizes, angle factors) so that a weight that fits nothing costs a
few solves.
"""
from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp

from ...numeric.geometry import Geometry, RedrawnWeights, agrees
from ..algebra import Monomial, exponent_vector, length_basis, length_monomial, power_products, spread
from ..monomials import FACTOR_VALUES, structural_factors
from ..search import SearchSettings, TableTooLarge, find_monomials
from .items import FIT_TOL, AngleFailure, FitPools, MovingAngles, Unresolved, shorter_factored, small_rational
from .trig_sums import fit_trig_sums

ANGLE_SETS = 3  # fixed angle sets of the separated fit: one to search the coefficients at, two to check
MAX_LENGTH_BASIS = 45  # length monomials of one solve (9 lengths at d = 2)
MAX_RELEVANT_BASIS = 66  # ... of the last solve, over the lengths a weight moves with (11 at d = 2)
TRIG_FACTORS = (4, 6, 8)  # sin/cos factors of a coefficient, tried in turn (8 only over few angles)
MAX_COEFFICIENT_ANGLES = 8  # a coefficient over more angles is not searched (12 angles: tables of 3 M entries a path)
MAX_COEFFICIENT_MATCHES = 64  # nominal matches of a coefficient tested at the other angle sets
COEFFICIENT_TOL = 1e-7  # relative agreement of a searched coefficient
MAX_SPARSE_BASIS = 400  # length monomials a sparse fit picks its few from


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
        def product(a, b):
            return exponent_vector((a, b), n_lengths)
        within = list(dict.fromkeys(product(a, b) for r in it.rows for i, a in enumerate(r) for b in r[i:]))
        neighbours = zip(it.rows, it.rows[1:], strict=False)
        near = list(dict.fromkeys(within + [product(a, b) for r, s in neighbours for a in r for b in s]))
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


@dataclass(frozen=True)
class LengthFit:
    """A weight's exact fit over a basis of length monomials: `basis`, the exponents of the
    numerator monomials over all lengths; `denominator`, the exponents of the length monomial
    the weight was multiplied by; `per_set`, at each angle set, the coefficient of each
    monomial of the basis, (len(basis),)."""

    basis: list[tuple[int, ...]]
    denominator: tuple[int, ...]
    per_set: list[np.ndarray]


@dataclass(frozen=True, eq=False)
class _CoefficientSearch:
    """How the angle coefficients of one fit_separated are written: the geometry, the engine
    of the monomial search, the fixed angle sets the coefficients were solved at, the pool
    of lengths and angles re-drawn together (for trig sums) and, when given, the probe of the
    angles that move a weight."""

    geometry: Geometry
    engine: str
    angle_sets: list[dict[str, float]]
    joint: RedrawnWeights
    moving_angles: MovingAngles | None

    def angle_indices(self, it: Unresolved) -> list[int]:
        """The angles a coefficient of the item is a function of: the named ones of its path,
        then every structural one (indices into Geometry.arrays' angles)."""
        return list(it.angles) + list(range(len(self.geometry.angles), self.geometry.n_angles))


def fit_separated(items: list[Unresolved], pools: FitPools, engine: str = "indexed",
                  failures: dict[tuple[int, int], AngleFailure] | None = None, most: int = MAX_LENGTH_BASIS
                  ) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
    """(expression, 'verified') or (None, why not) for each item (see the module doc), over
    the re-drawn geometries of `pools` (shared with the other fits of a search); `failures`,
    when given, receives the AngleFailure of each weight whose angle coefficients fit nothing;
    `most`: the length monomials of a solve at most."""
    geometry = pools.geometry
    out, groups = _grouped(items, len(geometry.lengths), most)
    if not groups:
        return out
    n_sets = ANGLE_SETS if any(it.angles for g in groups.values() for it in g) else 1  # no angle: one set
    angle_sets, set_pools = pools.sets(n_sets)
    search = _CoefficientSearch(geometry, engine, angle_sets, pools.joint, pools.moving_angles)
    for group in groups.values():
        out.update(_fit_group(group, set_pools, search, most, failures))
    return out


def _grouped(items: list[Unresolved], n_lengths: int, most: int
             ) -> tuple[dict[tuple[int, int], tuple[None, str]], dict[tuple, list[Unresolved]]]:
    """The items no polynomial can fit, with the reason, and the others grouped by dimension,
    path and divisor (one solve fits every weight of a group)."""
    out: dict[tuple[int, int], tuple[None, str]] = {}
    groups: dict[tuple, list[Unresolved]] = defaultdict(list)
    for it in items:
        if it.dimension < 0:
            out[it.ab] = (None, "a negative length dimension is no polynomial")
        elif not length_bases(it, n_lengths, most):
            out[it.ab] = (None, f"more than {most} length monomials on its path" if it.lengths
                          else f"no length on its path for a weight of length dimension {it.dimension}")
        else:
            groups[(it.dimension, tuple(it.lengths), tuple(map(tuple, it.rows)), it.divisor)].append(it)
    return out, groups


def _fit_group(group: list[Unresolved], set_pools: list[RedrawnWeights], search: _CoefficientSearch, most: int,
               failures: dict[tuple[int, int], AngleFailure] | None
               ) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
    """The weights of one group fitted over each basis of length_bases in turn (those an
    earlier basis did not fit exactly), then the sparse fit; an AngleFailure kept in
    `failures` (not for an item over a divisor: it asks another question than the same weight
    without it)."""
    out: dict[tuple[int, int], tuple[sp.Expr | None, str]] = {}

    def written(it: Unresolved, fit: LengthFit) -> None:
        expr, why, failure = _from_length_fit(it, fit, search)
        if expr is None and failures is not None and it.divisor is None:
            failures[it.ab] = failure
        out[it.ab] = expr, why

    tiers = length_bases(group[0], len(search.geometry.lengths), most)
    few, pending = _few_terms(group, tiers, set_pools, search.geometry)
    for it, fit in few:
        written(it, fit)
    for basis, den in tiers if pending else ():
        coefficients = _solve_at_sets(basis, den, pending, set_pools)
        if coefficients is None:
            break
        still = []
        for j, it in enumerate(pending):
            per_set = [c[j] for c in coefficients]
            if any(c is None for c in per_set):
                still.append(it)
            else:
                written(it, LengthFit(basis, den, per_set))
        pending = still
        if not pending:
            break
    found, pending = _sparse(pending, set_pools, search)
    out.update(found)
    for it in pending:
        out[it.ab] = (None, "no polynomial of its dimension in the lengths of its path (within "
                            f"{most} monomials, over at most one length of its end rows), "
                            "or its lengths could not be re-drawn alone")
    return out


def _few_terms(group: list[Unresolved], tiers: list[tuple[list[tuple[int, ...]], tuple[int, ...]]],
               set_pools: list[RedrawnWeights], geometry: Geometry
               ) -> tuple[list[tuple[Unresolved, LengthFit]], list[Unresolved]]:
    """The weights of a group fitted without the geometries their solves would add to the
    first angle set: where the largest numerator-only basis needs more than are drawn, the
    few monomials that reproduce each weight exactly at those drawn (_forward), solved again
    at every angle set, as the fit over the first basis that holds them (a polynomial's
    coefficients are unique: the solves would find these). The fits, and the weights left
    to the solves."""
    plain = [basis for basis, den in tiers if not any(den)]
    n = len(set_pools[0].points)
    if not plain or n < 8 or n >= len(plain[-1]) + 3:
        return [], list(group)
    lengths = set_pools[0].arrays(n)[0]
    X = power_products(lengths, plain[-1])
    none = (0,) * len(geometry.lengths)
    fits, left = [], []
    for it in group:
        y = _targets([it], set_pools[0].points, lengths)[:, 0]
        terms = {plain[-1][k] for k in _forward(X, y, n - 4)}
        basis = next((b for b in plain if terms <= set(b)), []) if terms else []
        at = [k for k, e in enumerate(basis) if e in terms]
        per_set = _on_support([basis[k] for k in at], it, set_pools) if at else None
        if per_set is None:
            left.append(it)
        else:
            fits.append((it, LengthFit(basis, none, [spread(c, at, len(basis)) for c in per_set])))
    return fits, left


def _forward(X: np.ndarray, y: np.ndarray, max_terms: int) -> list[int]:
    """The columns of X that reproduce y exactly, chosen one at a time, each the one whose part
    orthogonal to those chosen best reduces the residual (orthogonal least squares: the squares
    of a basis are alike, where matching pursuit's choices go astray), less those of negligible
    coefficient (as _solve_at_sets' support); none if max_terms do not."""
    norms = np.linalg.norm(X, axis=0)
    X = X / norms
    chosen: list[int] = []
    r, Q = y.copy(), np.zeros((len(y), 0))
    while len(chosen) < max_terms and np.linalg.norm(r) > FIT_TOL * np.linalg.norm(y):
        P = X - Q @ (Q.T @ X)
        left = np.linalg.norm(P, axis=0)
        left[chosen] = 0.0
        k = int(np.argmax(np.abs(P.T @ r) / np.where(left > 1e-10, left, np.inf)))
        if left[k] <= 1e-10:
            return []
        chosen.append(k)
        q = P[:, k] / left[k]
        Q, r = np.column_stack([Q, q]), r - q * (q @ r)
    if np.linalg.norm(r) > FIT_TOL * np.linalg.norm(y):
        return []
    c = np.linalg.lstsq(X[:, chosen], y, rcond=None)[0] / norms[chosen]
    return [k for k, ck in zip(chosen, c, strict=True) if abs(ck) > 1e-9 * np.abs(c).max()]


def _on_support(basis: list[tuple[int, ...]], it: Unresolved, set_pools: list[RedrawnWeights]
                ) -> list[np.ndarray] | None:
    """The item's coefficients of the monomials `basis` at each angle set, or None where one
    set does not reproduce it exactly (or its geometries cannot be drawn), each on
    len(basis) + 3 of the set's geometries. On the first set those are among the ones the
    support was chosen at (_few_terms): the evidence is the other sets' and the item's own
    checks, as for a full solve's three spare geometries."""
    per_set = []
    for pool in set_pools:
        points, lengths = _points_and_lengths(pool, len(basis) + 3)
        c = _solve(basis, (0,) * lengths.shape[1], [it], points, lengths)[0] if len(points) == len(basis) + 3 else None
        if c is None:
            return None
        per_set.append(c)
    return per_set


def _sparse(pending: list[Unresolved], set_pools: list[RedrawnWeights], search: _CoefficientSearch
            ) -> tuple[dict[tuple[int, int], tuple[sp.Expr | None, str]], list[Unresolved]]:
    """Weights whose path has too many length monomials for a full solve: the few monomials of
    the full basis that reproduce the weight exactly (orthogonal matching pursuit on the
    geometries drawn already), solved again at every angle set. The fits, and the weights left."""
    geometry = search.geometry
    n_l = len(geometry.lengths)
    out, still = {}, []
    for it in pending:
        full = length_basis(it.degree, it.lengths, n_l, MAX_SPARSE_BASIS)
        n = len(set_pools[0].points)  # the geometries drawn already at the first angle set
        if full is None or len(full) <= MAX_LENGTH_BASIS or n < 8:
            still.append(it)
            continue
        support = _pursuit(full, it, set_pools[0].points, set_pools[0].arrays(n)[0], max_terms=n - 4)
        if support is None:
            still.append(it)
            continue
        basis = [full[k] for k in support]
        per_set = _on_support(basis, it, set_pools)
        if per_set is None:
            still.append(it)
        else:
            out[it.ab] = _from_length_fit(it, LengthFit(basis, (0,) * n_l, per_set), search)[:2]
    return out, still


def _pursuit(basis, it: Unresolved, points, L: np.ndarray, max_terms: int) -> list[int] | None:
    """Indices of a few columns that reproduce the weight exactly at `points` (greedy), or None;
    `L`: their lengths, one point a row. Matching pursuit, not _forward's orthogonal least
    squares: _forward here finds supports for more weights that later searches resolve anyway,
    and solving them at every angle set cost more (the 48-joint origin-row tree of
    scripts/bench_scale.py 1.2-1.3x slower in three paired runs, its result the same)."""
    X = power_products(L, basis)
    y = _targets([it], points, L)[:, 0]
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
    angles is zero: the few terms need few re-drawn geometries, each a W to compute), each
    vector of coefficients over the whole basis. None when the geometries cannot be drawn."""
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


def _targets(group: list[Unresolved], points, lengths: np.ndarray) -> np.ndarray:
    """Each weight's target at each point (a row a point, a column a weight); `lengths`: the
    points', one a row."""
    return np.array([[it.target(x, B[it.ab]) for it in group] for x, (_, B) in zip(lengths, points, strict=True)])


def _solve(basis, den, group: list[Unresolved], points, lengths: np.ndarray) -> list[np.ndarray | None]:
    """Coefficients of the length monomials of each weight of the group times the denominator,
    at one angle set (None for a weight the fit does not reproduce exactly); `lengths`: those of
    the points, one a row (RedrawnWeights.arrays: the fits ask for the same points thousands of times)."""
    X = power_products(lengths, basis)
    Y = _targets(group, points, lengths) * power_products(lengths, [den])
    norms = np.linalg.norm(X, axis=0)
    C, *_ = np.linalg.lstsq(X / norms, Y, rcond=None)
    C = C / norms[:, None]
    residual = np.linalg.norm(X @ C - Y, axis=0)
    size = np.maximum(np.linalg.norm(Y, axis=0), 1e-300)
    return [C[:, j] if residual[j] <= FIT_TOL * size[j] else None for j in range(len(group))]


def _from_length_fit(it: Unresolved, fit: LengthFit, search: _CoefficientSearch
                     ) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """The sum of (monomial in the angles) * (length monomial) over the fit's monomials,
    verified at the item's checks; when a coefficient is no monomial in the angles, a sum of
    them (fit_trig_sums); with the AngleFailure of a failure."""
    geometry = search.geometry
    idx = search.angle_indices(it)
    den = np.array(fit.denominator)
    support = _support(it, fit, geometry)
    asked = AngleFailure(frozenset(it.angles))
    if not support:
        return None, "the fit is zero", asked

    limited = []  # a monomial search that stopped at a limit of its own (fewer angles might not)

    def angle_terms(factor) -> list | None:
        """(monomial in the angles idx, length exponents) of each term, every coefficient over
        `factor`; None if one is no such monomial."""
        terms = []
        for k, e in support:
            trig, complete = _angle_function([c[k] / FACTOR_VALUES[factor] for c in fit.per_set], idx, search)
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
        return fit_trig_sums(it, [np.array(e) - den for _, e in support], geometry, search.joint, not any(limited),
                             search.moving_angles)
    return _verified_sum(it, *found, idx, geometry)


def _support(it: Unresolved, fit: LengthFit, geometry: Geometry) -> list[tuple[int, tuple[int, ...]]]:
    """(index, exponents) of the monomials of the fit's basis whose coefficient is not
    negligible at some angle set (relative to the weight's scale, at typical lengths)."""
    typical = max(abs(v) for v in geometry.lengths.values()) if geometry.lengths else 1.0
    den = np.array(fit.denominator)
    return [(k, e) for k, e in enumerate(fit.basis)
            if max(abs(c[k]) for c in fit.per_set) * typical ** (it.degree + den.sum())
            > 1e-9 * max(it.scale, 1e-300) * typical ** (it.degree - it.dimension)]


def _verified_sum(it: Unresolved, factor: sp.Expr, angle_part: list[tuple[Monomial, np.ndarray]], idx: list[int],
                  geometry: Geometry) -> tuple[sp.Expr | None, str, AngleFailure | None]:
    """factor * sum of (angle monomial over the angles idx) * (length exponents) (over the
    item's divisor), verified at the item's checks, as an expression."""
    divisor = it.divisor.value if it.divisor else (lambda lengths: 1.0)
    why = _verify(it, geometry, lambda lengths, angles: FACTOR_VALUES[factor] * sum(
        m.value(np.zeros(0), angles[idx]) * float(power_products(lengths, [e])[0]) for m, e in angle_part)
        / divisor(lengths))
    if why:
        return None, why, AngleFailure(frozenset(it.angles))
    lsyms, asyms = geometry.symbols
    expr = factor * sp.Add(*[m.to_sympy([], [asyms[k] for k in idx]) * length_monomial(lsyms, e)
                             for m, e in angle_part])
    if it.divisor is None:  # factored only over a radical: sp.factor on every fit would cost more than the fits
        return (expr if factor == 1 else shorter_factored(expr)), "verified", None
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


def _angle_function(values: list[float], idx: list[int], search: _CoefficientSearch) -> tuple[Monomial | None, bool]:
    """A monomial in the sin/cos of the angles idx (named ones of the path, then the
    structural ones) with the given values at the angle sets, or None; and whether the search
    was made in full (no limit of the number of angles, of a table or of the matches kept
    stopped it: over fewer angles it finds nothing more)."""
    named_angles, structural = list(search.geometry.angles), list(search.geometry.structural)

    def at(A):
        return np.array([A[n] for n in named_angles] + structural, dtype=float)[idx]

    A0 = at(search.angle_sets[0])
    if any(abs(math.sin(a)) <= 1e-9 or abs(math.cos(a)) <= 1e-9 for a in A0) or len(idx) > MAX_COEFFICIENT_ANGLES:
        return None, False
    if not idx:  # a constant: a small rational, or one of the coupling ratios (Geometry.ratio_denominator)
        r: Fraction | None = Fraction(values[0]).limit_denominator(12)
        if abs(float(r) - values[0]) > 1e-7 * abs(values[0]):
            r = small_rational(values[0], search.geometry.ratio_denominator) if search.geometry.ratio_denominator > 1 \
                else None
        return (Monomial(r, (), (), ()) if r is not None else None), True
    complete = True
    for factors in TRIG_FACTORS:
        if factors > 4 and len(idx) > {6: 5, 8: 3}[factors]:
            return None, False
        settings = SearchSettings(engine=search.engine, alpha_factors=factors, rel_tol=COEFFICIENT_TOL)
        try:
            found = find_monomials(values[0], 0, np.zeros(0), A0, settings, MAX_COEFFICIENT_MATCHES)
        except TableTooLarge:  # too many angles on the path for these factors
            return None, False
        complete = complete and len(found) < MAX_COEFFICIENT_MATCHES
        for m in found:
            if all(abs(m.value(np.zeros(0), at(A)) - v) <= 1e-6 * max(abs(v), 1e-300)
                   for A, v in zip(search.angle_sets[1:], values[1:], strict=False)):
                return m, complete
    return None, complete
