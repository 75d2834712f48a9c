"""The structured fits of the weights that are no monomial.

Takes a weight the monomial search left (its value, length dimension and path, the weights
at re-drawn geometries it must match, and a `beta_at` callable that gives the weights at any
geometry) and gives an expression verified at those geometries, or the reason there is none:
a polynomial in the lengths whose coefficients are monomials or sums of sin/cos of the angles
(open chains), the same over a divisor shared by a parameter's weights (coupled trees), or a
sum of monomials over a monomial denominator (closed loops). Also the probe that tells which
constants a weight changes with.
"""
from .divisors import fit_over_divisors
from .items import AngleFailure, FitPools, Unresolved
from .rational import RationalWeight, fit_rational
from .relevance import moved_by, relevant_constants
from .separated import MAX_LENGTH_BASIS, MAX_RELEVANT_BASIS, fit_separated, length_bases
from .trig_sums import fit_trig_sums

__all__ = ["MAX_LENGTH_BASIS", "MAX_RELEVANT_BASIS", "AngleFailure", "FitPools", "RationalWeight", "Unresolved",
           "fit_over_divisors", "fit_rational", "fit_separated", "fit_trig_sums", "length_bases", "moved_by",
           "relevant_constants"]
