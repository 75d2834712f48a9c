"""What the fits share: the weight left to fit (Unresolved), the divisor of a quotient, the
failure of a weight's angle coefficients (AngleFailure), the pools of re-drawn geometries
(FitPools), and the tests of the numbers an exact fit gives."""
from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import sympy as sp

from ...numeric.geometry import Geometry, RedrawnWeights
from ..algebra import FILE_NUMBER_DIGITS, length_monomial, power_products, sympy_coefficient

FIT_TOL = 1e-7  # relative residual of an exact fit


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
    divisor: Divisor | None = None  # the weight is a polynomial over this one (fit_over_divisors)

    @property
    def degree(self) -> int:
        """Length degree of the polynomial fitted: the weight's, or its numerator's over the divisor."""
        return self.dimension + (self.divisor.degree if self.divisor else 0)

    def target(self, lengths: np.ndarray, weight: float) -> float:
        """What the polynomial fit reproduces at a geometry: the weight, times the divisor there."""
        return weight * self.divisor.value(lengths) if self.divisor else weight


@dataclass(frozen=True)
class Divisor:
    """A polynomial in the lengths (rational coefficients) that a weight is a polynomial over:
    sum of coefficients[i] * prod lengths^exponents[i], each exponent tuple over all lengths."""

    exponents: tuple[tuple[int, ...], ...]
    coefficients: tuple[Fraction, ...]

    @property
    def degree(self) -> int:
        """Its degree in the lengths (every term has the same)."""
        return sum(self.exponents[0])

    @property
    def lengths(self) -> list[int]:
        """The indices of the lengths it is a polynomial in."""
        return sorted({k for e in self.exponents for k, n in enumerate(e) if n})

    def value(self, lengths: np.ndarray) -> float:
        """Its value at the lengths (n_lengths,) of a geometry."""
        return float(power_products(lengths, self.exponents) @ np.array([float(c) for c in self.coefficients]))

    def to_sympy(self, symbols: list[sp.Symbol]) -> sp.Expr:
        """It as a sympy expression in the length symbols."""
        return sp.Add(*[sympy_coefficient(c) * length_monomial(symbols, e)
                        for e, c in zip(self.exponents, self.coefficients, strict=True)])


@dataclass(frozen=True)
class AngleFailure:
    """A weight whose length polynomial fitted exactly but whose angle coefficients then fitted
    nothing, over these named angles. The coefficients of a polynomial in the lengths are
    unique, so a fit over other lengths with the same angles (the end-row windows, the
    relevance probe) asks the same question again. `in_full`: every search of these angles
    was made in full, none stopped at a limit, so fits over fewer of them are within it."""

    angles: frozenset[int]
    in_full: bool = False

    def answers(self, angles) -> bool:
        """Whether a fit over `angles` would ask again what this failure answered."""
        asked = frozenset(angles)
        return asked == self.angles or (self.in_full and asked <= self.angles)


MovingAngles = Callable[[tuple[int, int], list[int]], list[int]]  # the angles (indices) of a list that move a weight


class FitPools:
    """The re-drawn geometries of the separated fits of one search, shared by all of them:
    pools of signed lengths at fixed angle sets (drawn when first needed) and one pool of
    lengths and angles together; `moving_angles`, when given, tells which of a weight's angles
    move it (fit_trig_sums asks it before its largest family). Each pool draws from a stream of
    its own (Generator.spawn, which leaves `rng` as it is), so what one fit asks of its pool
    moves no other pool's geometries (a weight at the edge of the fits' tolerance would
    otherwise come and go with the size of another pool). `entries`: the weights the fits
    ask, the only ones the pools keep (None: all)."""

    def __init__(self, geometry: Geometry, beta_at: Callable[[dict], np.ndarray], rng: np.random.Generator,
                 moving_angles: MovingAngles | None = None, entries: list[tuple[int, int]] | None = None):
        self.geometry, self.beta_at, self.rng = geometry, beta_at, rng.spawn(1)[0]
        self.moving_angles, self.entries = moving_angles, entries
        self.angle_sets: list[dict[str, float]] = []
        self.pools: list[RedrawnWeights] = []
        self.joint = RedrawnWeights(geometry, beta_at, self.rng.spawn(1)[0], wide=True, entries=entries)

    def sets(self, n: int) -> tuple[list[dict[str, float]], list[RedrawnWeights]]:
        """The first n angle sets and their pools of re-drawn lengths."""
        while len(self.pools) < n:
            A = {k: v for k, v in self.geometry.redraw(self.rng, wide=True).items() if k in self.geometry.angles}
            self.angle_sets.append(A)
            self.pools.append(RedrawnWeights(self.geometry, self.beta_at, self.rng.spawn(1)[0], wide=True, angles=A,
                                             signs=True, entries=self.entries))
        return self.angle_sets[:n], self.pools[:n]


@functools.lru_cache(maxsize=4096)
def shorter_factored(expr: sp.Expr) -> sp.Expr:
    """The expression or its sp.factor, whichever is shorter; kept per expression, since the
    same weight is fitted again by each split a robot tries and a factorisation is slow."""
    return min((expr, sp.factor(expr)), key=sp.count_ops)


def to_file_digits(x: float) -> float:
    """x rounded to FILE_NUMBER_DIGITS significant digits, as a number of the file is written."""
    return float(f"{x:.{FILE_NUMBER_DIGITS}g}")


RATIONAL_TOL = 1e-7  # relative (above 1) distance of an exact fit's coefficient from the rational it is


def small_rational(x: float, ratio_denominator: int = 1) -> Fraction | None:
    """x as a fraction of denominator at most 12, or dividing the square of the coupling
    ratios' `ratio_denominator` (Geometry.ratio_denominator: 529/100 from a multiplier 1.3),
    if it is one (to RATIONAL_TOL); None otherwise: the coefficients an exact fit of a
    weight can have."""
    small = _small_fraction_near(x, RATIONAL_TOL)
    if small is not None or ratio_denominator == 1:
        return small
    most = ratio_denominator ** 2
    f = Fraction(x).limit_denominator(most)
    return f if most % f.denominator == 0 and abs(float(f) - x) <= RATIONAL_TOL * max(1.0, abs(x)) else None


def _small_fraction_near(x: float, tolerance: float) -> Fraction | None:
    """The fraction of denominator at most 12 nearest x, if within `tolerance` of it
    (relative above 1)."""
    f = Fraction(x).limit_denominator(12)
    return f if abs(float(f) - x) <= tolerance * max(1.0, abs(x)) else None
