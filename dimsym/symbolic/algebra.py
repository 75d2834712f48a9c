"""Monomials as exponent vectors: their values, their sympy form and the arithmetic on them.

A monomial over n lengths and q angles is c * prod_k L_k^n_k * prod_l sin(a_l)^s_l cos(a_l)^t_l,
held as its coefficient c and the exponent vectors n, s, t. The search, the matching and the
fits build, evaluate and write their monomials here, so that a monomial means one thing
everywhere: an index multiset becomes an exponent vector, a vector over some of the
constants is spread over all of them, a set of exponent rows is evaluated at points, and a
monomial is written in sympy, each in one place.
"""
from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import numpy.typing as npt
import sympy as sp


@dataclass(frozen=True, order=True)
class Monomial:
    """c * prod lengths^n * prod sin^s cos^t, with net (cancelled) exponents."""

    coefficient: Fraction | float  # a float only where it is a number of the file (fit_trig_sums)
    lengths: tuple[int, ...]
    sines: tuple[int, ...]
    cosines: tuple[int, ...]

    def value(self, lengths: np.ndarray, angles: np.ndarray) -> float:
        """Numeric value at the given lengths and angles (radians)."""
        v = float(self.coefficient)
        for x, n in zip(lengths, self.lengths, strict=True):
            if n:
                v *= float(x) ** n
        for a, s, t in zip(angles, self.sines, self.cosines, strict=True):
            if s:
                v *= math.sin(a) ** s
            if t:
                v *= math.cos(a) ** t
        return v

    @property
    def complexity(self) -> int:
        """Number of factors: sum of |exponents|, +1 for a coefficient other than +-1."""
        n = sum(map(abs, self.lengths)) + sum(map(abs, self.sines)) + sum(map(abs, self.cosines))
        return n + (abs(self.coefficient) != 1)

    def to_sympy(self, length_symbols: Sequence[sp.Expr], angle_symbols: Sequence[sp.Expr]) -> sp.Expr:
        """The monomial as a sympy expression in the given symbols (an angle may be a number,
        such as a structural pi/12), multiplied factor by factor in the order of the constants:
        sympy distributes a number over a sum of radicals in some orders, not in others, so
        one order gives one form of each expression."""
        expr = sympy_coefficient(self.coefficient)
        for sym, n in zip(length_symbols, self.lengths, strict=True):
            if n:
                expr *= sym**n
        for sym, s, t in zip(angle_symbols, self.sines, self.cosines, strict=True):
            if s or t:
                expr *= sp.sin(sym) ** s * sp.cos(sym) ** t
        return expr

    def widened(self, length_positions: Sequence[int], angle_positions: Sequence[int], n_lengths: int,
                n_angles: int) -> Monomial:
        """The monomial over a subset of the constants (at those positions) re-indexed over all of them."""
        return Monomial(self.coefficient, spread_exponents(self.lengths, length_positions, n_lengths),
                        spread_exponents(self.sines, angle_positions, n_angles),
                        spread_exponents(self.cosines, angle_positions, n_angles))


def simplest_first(monomials: Iterable[Monomial]) -> list[Monomial]:
    """The monomials sorted by complexity, then by their fields: the order every result is given in."""
    return sorted(monomials, key=lambda m: (m.complexity, m))


FILE_NUMBER_DIGITS = 12  # significant digits of a coefficient that is a number of the file


def sympy_coefficient(c: Fraction | float) -> sp.Expr:
    """A coefficient in sympy: a Fraction as a Rational, exactly; a float (a number of the
    file, such as cot of a tilted axis' angle) as a Float of FILE_NUMBER_DIGITS digits."""
    if isinstance(c, Fraction):
        return sp.Rational(c.numerator, c.denominator)
    return sp.Float(c, FILE_NUMBER_DIGITS)


def length_monomial(symbols: Sequence[sp.Symbol], exponents: Iterable[int]) -> sp.Expr:
    """prod symbols^exponents (coefficient 1, no angle)."""
    return Monomial(Fraction(1), tuple(int(n) for n in exponents), (), ()).to_sympy(symbols, ())


# ------------------------------------------------------------- exponent vectors

def exponent_vector(indices: Iterable[int], size: int) -> tuple[int, ...]:
    """The exponents, over `size` constants, of the product of the constants `indices` (a
    multiset: an index repeated is a power)."""
    out = [0] * size
    for k in indices:
        out[k] += 1
    return tuple(out)


def exponent_rows(numerators: np.ndarray, denominators: np.ndarray, size: int) -> np.ndarray:
    """Net exponents (k, size) of k quotients of products: row i multiplies the constants
    numerators[i] (k, p) and divides by denominators[i] (k, m); the index `size` pads a
    tuple (a factor 1) and is dropped. kernels.length_exponents is this in numba."""
    out = np.zeros((len(numerators), size + 1), np.int64)
    rows = np.arange(len(numerators))
    for j in range(numerators.shape[1]):
        np.add.at(out, (rows, numerators[:, j]), 1)
    for j in range(denominators.shape[1]):
        np.add.at(out, (rows, denominators[:, j]), -1)
    return out[:, :size]


def spread(values: np.ndarray, positions: Sequence[int], size: int) -> np.ndarray:
    """`values` (..., len(positions)), whose last axis runs over some of `size` entries, as
    (..., size): each at its position, zero elsewhere (exponents over some constants as
    exponents over all of them; coefficients over a support as a vector over a basis)."""
    values = np.asarray(values)
    out = np.zeros(values.shape[:-1] + (size,), dtype=values.dtype)
    out[..., np.asarray(positions, dtype=np.int64)] = values
    return out


def spread_exponents(exponents: Sequence[int], positions: Sequence[int], size: int) -> tuple[int, ...]:
    """spread of one exponent vector, as a tuple (the fields of a Monomial)."""
    out = [0] * size
    for k, n in zip(positions, exponents, strict=True):
        out[k] = n
    return tuple(out)


def power_products(bases: np.ndarray, exponents: npt.ArrayLike) -> np.ndarray:
    """prod_k bases[k] ** exponents[j, k] for every row j of `exponents` (m, n): at one point,
    `bases` (n,), gives (m,); at p points, `bases` (p, n), gives (p, m). Only the columns some
    row uses are raised (a basis over a few of many lengths); their product is taken in the
    order of the columns."""
    B = np.atleast_2d(bases)
    E = np.asarray(exponents, dtype=np.int64)
    E = E.reshape(len(E), B.shape[1])
    used = np.flatnonzero(E.any(axis=0))
    out = np.prod(B[:, None, used] ** E[None, :, used], axis=2)
    return out[0] if np.ndim(bases) == 1 else out


# ------------------------------------------------------------- bases of monomials

def monomial_count(n_variables: int, degree: int) -> int:
    """Monomials of exactly `degree` in n variables (1 of degree 0, even in none)."""
    return math.comb(n_variables + degree - 1, degree) if n_variables else int(degree == 0)


def length_basis(degree: int, lengths: list[int], n_lengths: int, limit: int | None = None
                 ) -> list[tuple[int, ...]] | None:
    """Exponent tuples (over n_lengths) of the monomials of `degree` in the lengths `lengths`;
    None when there are more than `limit` (counted before any is built: 95 lengths have 147 k
    of degree 3)."""
    if limit is not None and monomial_count(len(lengths), degree) > limit:
        return None
    return list(_length_basis(degree, tuple(lengths), n_lengths))


@functools.lru_cache(maxsize=32)  # each exponent tuple spans every length: 256 bases held 13 MiB of tiago_dual's
def _length_basis(degree: int, lengths: tuple[int, ...], n_lengths: int) -> tuple[tuple[int, ...], ...]:
    return tuple(exponent_vector(combo, n_lengths)
                 for combo in itertools.combinations_with_replacement(lengths, degree))


@functools.lru_cache(maxsize=1024)
def trig_monomials(n_angles: int, max_degree: int = 2, each: bool = False, limit: int | None = None
                   ) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...] | None:
    """(sin exponents, cos exponents) over n angles, with sin^2 + cos^2 = 1 used to keep them
    independent: per angle s^i c^j with j <= 1 (c^2 = 1 - s^2), total degree <= max_degree
    (each: the degree in each angle <= max_degree, the trig polynomials of that degree in every
    angle). None when there are more than `limit` (counted while generated: 12 angles have
    5^12 of them of degree 4 in each). Kept per arguments: the fits ask for the same ones
    again and again."""
    per_angle = [(i, j) for j in (0, 1) for i in range(max_degree + 1 - j)]
    out: list = []

    def extend(sines: tuple, cosines: tuple, left: int) -> bool:
        if len(sines) == n_angles:
            out.append((sines, cosines))
            return limit is None or len(out) <= limit
        return all(extend(sines + (i,), cosines + (j,), left if each else left - i - j)
                   for i, j in per_angle if each or i + j <= left)

    return tuple(out) if extend((), (), max_degree) else None
