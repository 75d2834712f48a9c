"""Symbols: numeric weights beta -> sympy expressions, each checked at re-drawn geometries.

Takes the numeric base and the named geometry and gives one expression per weight: a monomial
of named lengths and sin/cos of named angles (the indexed search), or a fitted sum, or the
number itself marked numeric. Every expression is confirmed at randomly re-drawn geometries
before it is given. Imports `dimsym.io` and `dimsym.numeric`.
"""
