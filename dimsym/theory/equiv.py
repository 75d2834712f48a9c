"""`dimsym equiv`: are two sets of base parameters the same set in disguise (Corollary 6, 1994)?

Corollary 6 of "An Approach to the Identifiable Parameters of a Manipulator" (1994): if
S_a is a set of minimal linear combinations (MLCs) and S_b has as many elements, S_b is
one too iff b = M a with a constant nonsingular M. Each set is a coefficient matrix over
the standard parameters (a = A x, b = B x, entries functions of the named constants), so

1. both are checked as base sets by `dimsym check` (verify.check_result: the row space of
   W at the nominal and re-drawn geometries);
2. every row of B outside the row space of A (and every row of A outside that of B) at
   the nominal geometry is named: those elements are not combinations of the other set;
   a symbolic row that is a combination there but not at a re-drawn geometry is named
   as a combination "at the nominal geometry only" (a weight that holds at one geometry);
3. M solves B = M A at the nominal geometry; each entry is then recovered symbolically
   where it can be: a rational number when it is the same at every re-drawn geometry,
   otherwise by the project's monomial search and sum fit (symbolic.symbolic_weights,
   the same code that finds the weights beta), with M recomputed from A and B at
   re-drawn geometries as the target. Entries found neither way stay numeric and are
   said to be; a symbolic M is re-checked at fresh geometries: B(g) = M(g) A(g).

The rows are compared after scaling each parameter column by L^dim (L the largest named
length) and each row to unit norm; a row is outside a row space when its residual
exceeds ROW_TOL (1e-7): sets typed by hand with rounded decimals may need full precision.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
import sympy as sp

from ..checks.verify import CheckReport, check_result, coefficient_function, coefficient_rows
from ..errors import InputError
from ..io.expressions import numeric_function
from ..io.mechanism import Mechanism, characteristic_length
from ..io.parse import read_document
from ..numeric.dimensions import column_scales, parameter_dimensions
from ..numeric.geometry import UNDRAWABLE, RedrawnWeights, search_geometry
from ..symbolic.weights import NumericWeights, Space, symbolic_weights
from ..types import AnalysisOptions, ObservationSpec

ROW_TOL = 1e-7  # residual of a unit row outside the other set's row space
ZERO_ENTRY = 1e-9  # |M_ij| / L^dim below this (relative to the largest of its row) is a structural zero
CONSTANT_TOL = 1e-9  # an entry that moves less than this across geometries is a constant
CHECK_TOL = 1e-7  # B(g) - M(g) A(g), relative, at a fresh geometry


@dataclass
class Equivalence:
    """The verdict of Corollary 6 for two sets, b = M a when there is such an M."""

    names_a: list[str]
    names_b: list[str]
    check_a: CheckReport
    check_b: CheckReport
    not_in_a: list[str]  # elements of B that are not combinations of A
    not_in_b: list[str]  # elements of A that are not combinations of B
    nominal_only_a: list[str] = field(default_factory=list)  # of B, combinations of A at the nominal geometry only
    nominal_only_b: list[str] = field(default_factory=list)  # of A, combinations of B at the nominal geometry only
    M: sp.Matrix | None = None  # b = M a (rows: B's names, columns: A's)
    status: list[list[str]] = field(default_factory=list)  # per entry: zero | exact | symbolic | numeric
    values: np.ndarray | None = None  # M at the nominal geometry
    checked_at: int = 0  # fresh geometries at which B = M A was confirmed with the symbolic M
    failed_checks: list[str] = field(default_factory=list)

    @property
    def same_size(self) -> bool:
        return len(self.names_a) == len(self.names_b)

    @property
    def equivalent(self) -> bool:
        """Both are correct base sets, of one size, each a combination of the other, M checked."""
        return (self.check_a.ok and self.check_b.ok and self.same_size and not self.not_in_a
                and not self.not_in_b and not self.nominal_only_a and not self.nominal_only_b
                and self.M is not None and not self.failed_checks)

    @property
    def numeric_entries(self) -> list[tuple[str, str]]:
        return [(self.names_b[i], self.names_a[j]) for i, row in enumerate(self.status)
                for j, s in enumerate(row) if s == "numeric"]

    def row_text(self, i: int) -> str:
        """b_i as a combination of the elements of A, numeric entries marked *."""
        parts = []
        for j, name in enumerate(self.names_a):
            if self.status[i][j] == "zero":
                continue
            w = self.M[i, j]
            if self.status[i][j] == "numeric":
                text = f"[{float(w):.12g}]*"
            else:
                text = "" if w == 1 else "-" if w == -1 else f"({sp.sstr(w)})*" if isinstance(w, sp.Add) \
                    else f"{sp.sstr(w)}*"
            parts.append(text + name)
        return " + ".join(parts).replace("+ -", "- ") or "0"

    def verdict(self) -> str:
        if self.equivalent:
            kinds = {s for row in self.status for s in row} - {"zero"}
            how = "numeric in part" if "numeric" in kinds else "symbolic" if "symbolic" in kinds else "exact"
            return (f"equivalent: b = M a with a nonsingular {len(self.names_b)}x{len(self.names_a)} M ({how}; "
                    f"checked at {self.checked_at} fresh geometries)")
        why = []
        for label, rep in (("A", self.check_a), ("B", self.check_b)):
            if not rep.ok:
                why.append(f"{label} is {rep.verdict}")
        if not self.same_size:
            why.append(f"sizes differ ({len(self.names_a)} and {len(self.names_b)})")
        if self.not_in_a:
            why.append("not combinations of A: " + ", ".join(self.not_in_a))
        if self.not_in_b:
            why.append("not combinations of B: " + ", ".join(self.not_in_b))
        if self.nominal_only_a:
            why.append("combinations of A at the nominal geometry only: " + ", ".join(self.nominal_only_a))
        if self.nominal_only_b:
            why.append("combinations of B at the nominal geometry only: " + ", ".join(self.nominal_only_b))
        why += self.failed_checks
        return "NOT equivalent: " + "; ".join(why)

    def lines(self) -> list[str]:
        out = [f"A: {len(self.names_a)} elements, {self.check_a.verdict}",
               f"B: {len(self.names_b)} elements, {self.check_b.verdict}"]
        if self.M is not None:
            width = max(len(n) for n in self.names_b)
            out += ["", "b = M a (each element of B in terms of those of A):"]
            out += [f"  {n:<{width}} = {self.row_text(i)}" for i, n in enumerate(self.names_b)]
            if self.numeric_entries:
                out.append("  [x] a numeric entry: no symbolic form found; it holds at the nominal geometry")
        out += ["", self.verdict()]
        return out

    def to_dict(self) -> dict:
        out = {"equivalent": self.equivalent, "verdict": self.verdict(), "a": {"n": len(self.names_a),
               "names": self.names_a, "check": self.check_a.verdict}, "b": {"n": len(self.names_b),
               "names": self.names_b, "check": self.check_b.verdict},
               "not_combinations_of_a": self.not_in_a, "not_combinations_of_b": self.not_in_b,
               "combinations_of_a_at_nominal_only": self.nominal_only_a,
               "combinations_of_b_at_nominal_only": self.nominal_only_b}
        if self.M is not None:
            out["M"] = {"rows": self.names_b, "columns": self.names_a,
                        "entries": [[sp.sstr(self.M[i, j]) if s != "numeric" else repr(float(self.values[i, j]))
                                     for j, s in enumerate(row)] for i, row in enumerate(self.status)],
                        "status": self.status, "values": self.values.tolist(), "checked_at": self.checked_at}
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1) + "\n"


class _Set:
    """One set read from a result file: names, coefficient matrix at any geometry, symbolic rows."""

    def __init__(self, mech: Mechanism, data: dict, path: str):
        self.names, coefs, self.symbolic = coefficient_rows(mech, data, path)
        self.coefficients = coefficient_function(coefs, list(mech.geometry))
        self.data, self.path = data, path


def _as_data(result) -> tuple[dict, str]:
    """A result file's mapping from a dict, a path, or a Result (to_dict, or the older to_json)."""
    if isinstance(result, (str, Path)):
        data, _ = read_document(result, result=True)
        if not isinstance(data, dict):
            raise InputError(str(result), None, "expected a result file (a mapping with base_parameters)")
        return data, str(result)
    if isinstance(result, dict):
        return result, "<result>"
    for method in ("to_dict", "to_json"):
        data = getattr(result, method, lambda: None)()
        if isinstance(data, dict):
            return data, "<result>"
    raise TypeError("expected a result file path, its mapping, or a dimsym Result")


def equivalence(result_a, result_b, mechanism: Mechanism, *, redraws: int = 3, seed: int = 0,
                samples: int | None = None, engine: str = "indexed") -> Equivalence:
    """Corollary 6 for two sets of base parameters of `mechanism`: b = M a?"""
    (data_a, path_a), (data_b, path_b) = _as_data(result_a), _as_data(result_b)
    a, b = _Set(mechanism, data_a, path_a), _Set(mechanism, data_b, path_b)
    spec = ObservationSpec(samples, seed)
    check_a = check_result(mechanism, data_a, path_a, redraws=redraws, spec=spec)
    check_b = check_result(mechanism, data_b, path_b, redraws=redraws, spec=spec)
    scale = column_scales(mechanism)
    A, B = a.coefficients(mechanism.geometry) * scale, b.coefficients(mechanism.geometry) * scale
    out = Equivalence(a.names, b.names, check_a, check_b, _outside(B, A, b.names), _outside(A, B, a.names))
    for g in _redrawn(mechanism, redraws, seed):  # symbolic rows must be combinations at every geometry
        Ag, Bg = a.coefficients(g) * scale, b.coefficients(g) * scale
        if not (np.isfinite(Ag).all() and np.isfinite(Bg).all()):
            continue
        if all(a.symbolic):  # a numeric row of A holds at the nominal geometry only
            _add_new(out.nominal_only_a, _outside(Bg, Ag, b.names), b.symbolic, b.names, out.not_in_a)
        if all(b.symbolic):
            _add_new(out.nominal_only_b, _outside(Ag, Bg, a.names), a.symbolic, a.names, out.not_in_b)
    if out.not_in_a or np.linalg.matrix_rank(_unit_rows(A), ROW_TOL) < len(a.names):
        return out  # no M: some b is no combination of A, or A's rows are dependent
    out.values = _solve(A, B)
    if out.same_size and np.linalg.matrix_rank(out.values, ROW_TOL) < len(a.names):
        out.failed_checks.append("M is singular")
    _symbolic_M(out, a, b, mechanism, redraws, seed, engine)
    return out


def _redrawn(mech: Mechanism, k: int, seed: int) -> list[dict[str, float]]:
    """k re-drawn geometries (none without named constants)."""
    geometry = search_geometry(mech)
    rng = np.random.default_rng(seed + 13)
    return [geometry.redraw(rng, wide=not mech.closures) for _ in range(k)] if geometry.values else []


def _add_new(into: list[str], names: list[str], symbolic: list[bool], all_names: list[str], known: list[str]):
    """Names of symbolic rows outside at a re-drawn geometry that are not known already."""
    for n in names:
        if n not in into and n not in known and symbolic[all_names.index(n)]:
            into.append(n)


def _unit_rows(X: np.ndarray) -> np.ndarray:
    return X / np.maximum(np.linalg.norm(X, axis=1, keepdims=True), 1e-300)


def _outside(X: np.ndarray, Y: np.ndarray, names: list[str]) -> list[str]:
    """Names of the rows of X outside the row space of Y (both scaled, rows made unit)."""
    Yu = _unit_rows(Y)
    _, s, Vt = np.linalg.svd(Yu, full_matrices=False)
    V = Vt[s > ROW_TOL * s[0]] if s.size and s[0] > 0 else Vt[:0]
    Xu = _unit_rows(X)
    residual = np.linalg.norm(Xu - (Xu @ V.T) @ V, axis=1)
    return [n for n, r, x in zip(names, residual, np.linalg.norm(X, axis=1)) if r > ROW_TOL or x == 0]


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """M with B = M A (A's rows independent)."""
    return np.linalg.lstsq(A.T, B.T, rcond=None)[0].T


def _row_dimensions(s: _Set, mech: Mechanism, geometry: dict[str, float]) -> list[int | None]:
    """The length dimension of each row's linear form (kg m^d), from how its coefficients
    scale when every length is doubled: a row that is no homogeneous form gets None."""
    dims = parameter_dimensions(mech)
    doubled = {n: (2 * v if n in mech.lengths else v) for n, v in geometry.items()}
    C1, C2 = s.coefficients(geometry), s.coefficients(doubled)
    out = []
    for c1, c2 in zip(C1, C2):
        found = set()
        for k in np.nonzero(np.abs(c1) > 1e-12 * max(np.abs(c1).max(), 1e-300))[0]:
            ratio = c2[k] / c1[k]
            if dims[k] is None or ratio <= 0:
                found.add(None)
                continue
            e = math.log2(ratio)
            found.add(round(e) + dims[k] if abs(e - round(e)) < 1e-6 else None)
        out.append(found.pop() if len(found) == 1 else None)
    return out


def _symbolic_M(out: Equivalence, a: _Set, b: _Set, mech: Mechanism, redraws: int, seed: int, engine: str) -> None:
    """Recover the entries of M symbolically (rationals, then the weight search), check them."""
    scale = column_scales(mech)
    nominal = dict(mech.geometry)

    def M_at(g: dict[str, float]) -> np.ndarray:
        return _solve(a.coefficients(g) * scale, b.coefficients(g) * scale)

    geometry = search_geometry(mech)
    rng = np.random.default_rng(seed + 11)
    pool = RedrawnWeights(geometry, M_at, rng, wide=not mech.closures)
    points = pool.take(max(redraws, 3)) if geometry.values else []
    generic = points[0][0] if points else nominal
    da, db = _row_dimensions(a, mech, generic), _row_dimensions(b, mech, generic)
    L = characteristic_length(mech.lengths.values())
    dims = np.array([[None if x is None or y is None else x - y for y in da] for x in db], dtype=object)
    numeric_rows = {i for i, sym in enumerate(b.symbolic) if not sym}
    all_numeric = not all(a.symbolic)  # a numeric row of A mixes into every entry
    size = np.abs(out.values)  # rows with numeric weights hold at the nominal geometry only
    for _, Mg in points if not all_numeric else []:
        size = np.maximum(size, np.where([[i not in numeric_rows] for i in range(len(size))], np.abs(Mg), 0.0))
    units = np.array([[L ** d if d is not None else 1.0 for d in row] for row in dims], dtype=float)
    rel = size / units
    nonzero = rel > ZERO_ENTRY * np.maximum(rel.max(axis=1, keepdims=True), 1e-300)
    n_b, n_a = out.values.shape
    M = sp.zeros(n_b, n_a)
    status = [["zero"] * n_a for _ in range(n_b)]
    search = np.zeros_like(nonzero)
    for i, j in zip(*np.nonzero(nonzero)):
        value = out.values[i, j]
        if all_numeric or i in numeric_rows:
            M[i, j], status[i][j] = sp.Float(value, 15), "numeric"
            continue
        exact = _constant_rational(value, [Mg[i, j] for _, Mg in points])
        if exact is not None:
            M[i, j], status[i][j] = exact, "exact"
        elif points:
            search[i, j] = True
        else:  # no named constants: a constant that is no small rational
            M[i, j], status[i][j] = sp.Float(value, 15), "numeric"
    if search.any():
        at_nominal = search & (np.abs(out.values) / units > ZERO_ENTRY * rel.max(axis=1, keepdims=True))
        terms, _ = symbolic_weights(NumericWeights(np.where(search, out.values, 0.0), at_nominal,
                                                   np.where(search, dims, None)),
                                    Space(geometry, lambda g: np.where(search, M_at(g), 0.0)),
                                    np.random.default_rng(seed + 12),
                                    AnalysisOptions(redraws=redraws, engine=engine), wide_fits=not mech.closures)
        for (i, j), t in terms.items():
            symbolic = t.status == "verified"
            M[i, j] = t.weight if symbolic else sp.Float(out.values[i, j], 15)
            status[i][j] = "symbolic" if symbolic else "numeric"
    out.M, out.status = M, status
    _check_M(out, a, b, mech, pool, redraws, scale)


def _constant_rational(value: float, others: list[float]) -> sp.Rational | None:
    """A small rational that the entry equals at every geometry, None if it is no such constant."""
    if any(abs(v - value) > CONSTANT_TOL * max(1.0, abs(value)) for v in others):
        return None
    f = Fraction(value).limit_denominator(1000)
    return sp.Rational(f.numerator, f.denominator) if abs(float(f) - value) <= 1e-9 * max(1.0, abs(value)) else None


def _check_M(out: Equivalence, a: _Set, b: _Set, mech: Mechanism, pool: RedrawnWeights, redraws: int,
             scale: np.ndarray) -> None:
    """B(g) = M(g) A(g) with the recovered M, at the nominal geometry (every entry) and at
    fresh re-drawn ones (the rows without numeric entries)."""
    symbols = [sp.Symbol(n) for n in mech.geometry]
    f = numeric_function(symbols, out.M)
    symbolic_rows = [i for i, row in enumerate(out.status) if "numeric" not in row and b.symbolic[i]]
    fresh = pool.take(2 * max(redraws, 3))[max(redraws, 3):] if symbolic_rows and all(a.symbolic) else []
    for label, g, rows in [("nominal", dict(mech.geometry), range(len(b.names)))] + \
            [(f"fresh geometry {k + 1}", g, symbolic_rows) for k, (g, _) in enumerate(fresh)]:
        rows = list(rows)
        try:
            M = np.array(f(*(g[n] for n in mech.geometry)), dtype=float).reshape(out.values.shape)
        except (ZeroDivisionError, *UNDRAWABLE):
            continue
        if label == "nominal":
            M = np.where(np.array(out.status) == "numeric", out.values, M)
        A, B = a.coefficients(g) * scale, b.coefficients(g) * scale
        err = np.linalg.norm(B[rows] - M[rows] @ A, axis=1) / np.maximum(np.linalg.norm(B[rows], axis=1), 1e-300)
        bad = [b.names[i] for i, e in zip(rows, err) if not e <= CHECK_TOL]
        if bad:
            out.failed_checks.append(f"b = M a fails at the {label} for {', '.join(bad)}")
        elif label != "nominal":
            out.checked_at += 1
