"""Weights that are quotients N / D of polynomials in the lengths (coupled trees): the
divisor D found from one weight by a linearised fit, then each weight of its parameter
fitted as a polynomial over it by the separated fit."""
from __future__ import annotations

from collections import defaultdict
from dataclasses import replace

import numpy as np
import sympy as sp

from ...numeric.geometry import Geometry, RedrawnWeights
from ..algebra import length_basis, power_products
from .items import FIT_TOL, Divisor, FitPools, Unresolved, small_rational
from .separated import fit_separated

MAX_DIVISOR_BASIS = 60  # unknowns of the linearised fit w D = N that finds a divisor
DIVISOR_SEEDS = 2  # weights of one column a divisor is sought from
DIVISOR_DEGREES = (1, 2)  # length degrees of the divisors sought, the lower first


def find_divisor(it: Unresolved, geometry: Geometry, pool: RedrawnWeights) -> Divisor | None:
    """A polynomial D in the lengths of the item's path, of degree 1 or else 2, such that the
    weight times D is a polynomial N of degree d + deg D there (divisor_of_degree). Two
    joints that turn together on different branches divide by a difference of their pivots
    (degree 1), three by the area their pivots span (degree 2). None if there is none (or the
    path has named angles)."""
    for degree in DIVISOR_DEGREES:
        found = divisor_of_degree(it, geometry, pool, degree)
        if found is not None:
            return found
    return None


def divisor_of_degree(it: Unresolved, geometry: Geometry, pool: RedrawnWeights, degree: int) -> Divisor | None:
    """The divisor D of that degree: from the linearised fit w D - N = 0 over re-drawn lengths,
    whose solutions must form one line (D is then unique up to a factor), scaled to small
    rational coefficients. None if there is none."""
    if it.angles or it.dimension < 0:
        return None
    n_l = len(geometry.lengths)
    numerator = length_basis(it.dimension + degree, it.lengths, n_l, MAX_DIVISOR_BASIS)
    denominator = length_basis(degree, it.lengths, n_l, MAX_DIVISOR_BASIS)
    if numerator is None or denominator is None or len(denominator) < 2 \
            or len(numerator) + len(denominator) > MAX_DIVISOR_BASIS:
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
    coefficients = [small_rational(x, geometry.ratio_denominator) for x in d[keep] / np.abs(d[keep]).min()]
    if any(c is None for c in coefficients):
        return None
    return Divisor(tuple(e for e, k in zip(denominator, keep, strict=True) if k), tuple(coefficients))


def fit_over_divisors(items: list[Unresolved], pools: FitPools, engine: str = "indexed"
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
    geometry = pools.geometry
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
            fits = fit_separated(over, pools, engine)
            out.update({ab: fit for ab, fit in fits.items() if fit[0] is not None})
    return out
