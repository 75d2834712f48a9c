"""`dimsym check`: is a result file (any, not only dimsym's) a correct set of base parameters?

At the nominal geometry and at randomly re-drawn ones, the coefficient matrix M of the
expressions and the observation matrix W must have the same row space:
rank([W; M]) == rank(W) == rank(M) == n_base. An expression whose coefficients are
bare decimals (numeric weights) can only hold at the nominal geometry and is checked
there alone. Every expression outside the row space of W is named.

A re-drawn geometry judges only where W determines its row space (_can_judge): near a
special geometry (a twist re-drawn at 0.0016 rad) a correct set's rows lie off W's
computed row space by W's rounding over its smallest kept singular value, and such a
geometry is drawn again instead of calling the set wrong.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp

from ..errors import InputError, MechanismError
from ..io import expressions
from ..io.mechanism import Mechanism, tie_constants, tied_text
from ..io.parse import ROBOT_SUFFIXES
from ..linalg import RANK_TOL, matrix_rank, rank, unit_columns, with_capped_blas_threads
from ..numeric.base import compressed, no_effect_columns
from ..numeric.dimensions import column_scales
from ..types import ObservationSpec

RESULT_MAGNITUDE = 1e12  # bound on every number of a result file's expressions
JUDGE_MARGIN = 0.1  # a re-drawn geometry judges where W's row space is known to this fraction of the residual test
NOMINAL_MARGIN = 10  # ... or no more than this many times less well than at the nominal geometry


@dataclass
class GeometryCheck:
    label: str
    rank_W: int
    rank_M: int
    rank_WM: int
    outside: list[str]  # expressions not in the row space of W
    n_rows: int = 0  # expressions checked here
    uncertainty: float = 0.0  # of W's computed row space (row_space_uncertainty)

    def consistent(self, rank: int) -> bool:
        """Ranks as for a correct set: W of the expected rank, M independent, [W; M] no larger."""
        return self.rank_W == rank and self.rank_M == self.n_rows and self.rank_WM == self.rank_W


@dataclass
class CheckReport:
    n_base_claimed: int | None
    n_expressions: int
    numeric_only: list[str]  # expressions with decimal weights, checked at the nominal geometry alone
    redraws_wanted: int = 0  # re-drawn geometries the symbolic expressions must be checked at
    checks: list[GeometryCheck] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    disagreeing: list[str] = field(default_factory=list)  # terms whose weight is not the expression's

    @property
    def redraws_done(self) -> int:
        return len(self.checks) - 1

    @property
    def wrong(self) -> bool:
        """A check failed: counts, ranks, an expression outside the row space of W, or terms
        that say otherwise than their expression."""
        return (self.n_base_claimed not in (None, self.n_expressions) or any(c.outside for c in self.checks)
                or bool(self.disagreeing)
                or not all(c.consistent(self.n_expressions) for c in self.checks))

    @property
    def nominal_only(self) -> bool:
        """Right at the nominal geometry, wrong at a re-drawn one (a special nominal geometry)."""
        nominal, redrawn = self.checks[0], self.checks[1:]
        return (not nominal.outside and nominal.consistent(self.n_expressions)
                and any(c.outside or not c.consistent(self.n_expressions) for c in redrawn))

    @property
    def ok(self) -> bool:
        return not self.wrong and self.redraws_done >= self.redraws_wanted

    @property
    def verdict(self) -> str:
        if self.ok:
            return "correct set of base parameters"
        if self.wrong and self.nominal_only:
            return "NOT a correct set of base parameters: it holds at the nominal geometry only"
        if self.wrong:
            return "NOT a correct set of base parameters"
        return "not confirmed: correct at the nominal geometry, but not checked at re-drawn geometries"

    def lines(self) -> list[str]:
        out = []
        for c in self.checks:
            state = "ok" if not c.outside else "outside the row space of W: " + ", ".join(c.outside)
            if not c.outside and not c.consistent(self.n_expressions):
                state = (f"ranks not those of a base set of {self.n_expressions} ({c.n_rows} expressions "
                         "checked here)")
            out.append(f"{c.label}: rank W={c.rank_W} rank M={c.rank_M} rank [W; M]={c.rank_WM}: {state}")
        if self.n_base_claimed is not None and self.n_base_claimed != self.n_expressions:
            out.append(f"n_base says {self.n_base_claimed} but the file has {self.n_expressions} expressions")
        if self.numeric_only:
            out.append("checked at the nominal geometry only (numeric weights): " + ", ".join(self.numeric_only))
        out += self.notes
        out += [f"terms and expression disagree: {d}" for d in self.disagreeing]
        if self.redraws_done < self.redraws_wanted:
            out.append(f"only {self.redraws_done} of {self.redraws_wanted} re-drawn geometries could be evaluated "
                       "(loops that do not close, coefficients not real there, or a W that cannot judge the set: "
                       "see the notes above): "
                       "the symbolic expressions are unchecked")
        out.append(self.verdict)
        return out


def coefficient_rows(mech: Mechanism, data: dict, path: str) -> tuple[list[str], list[sp.Expr], list[bool]]:
    """Names, coefficient vectors (sympy, in the standard parameters' order) and whether each
    expression is symbolic (no decimal weights), from a result file's base_parameters."""
    params = {n: sp.Symbol(n) for n in mech.parameter_names}
    local = {**{n: sp.Symbol(n) for n in mech.geometry}, **params}
    for count in ("n_base", "n_standard"):  # a claim of another type was ignored ("nine", 1e300, true, -1)
        value = data.get(count)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            raise InputError(path, count, f"expected a whole number >= 0, got {str(value)[:40]!r}")
    rows = data.get("base_parameters")
    if rows == [] and data.get("n_base") == 0:  # an empty set (a part nothing affects) is claimed explicitly
        return [], [], []
    if not isinstance(rows, list) or not rows:
        raise InputError(path, "base_parameters", "expected a non-empty list of base parameters "
                                                  "(an empty one only with n_base: 0)")
    claimed = data.get("n_standard")
    if isinstance(claimed, int) and not isinstance(claimed, bool) and claimed != len(params):
        raise InputError(path, "n_standard", f"expected {len(params)}, the standard parameters of this case, got "
                                             f"{claimed}: the result is of another mechanism (another file, or "
                                             "the same with other import options: give check those run had, "
                                             "--floating-base, --keep-fixed, --friction, --armature)")
    _same_named_angles(mech, data, path)
    if len(rows) > len(params):
        raise InputError(path, "base_parameters", f"expected at most {len(params)} base parameters (the "
                                                  f"mechanism has {len(params)} standard ones), got {len(rows)}")
    names, coefs, symbolic = [], [], []
    for i, row in enumerate(rows):
        key = f"base_parameters[{i}].expression"
        if not isinstance(row, dict) or not isinstance(row.get("expression"), str):
            got = type(row.get("expression")).__name__ if isinstance(row, dict) else type(row).__name__
            raise InputError(path, key if isinstance(row, dict) else f"base_parameters[{i}]",
                             f"expected a mapping with an expression string, got {got}")
        expr = expressions.read_expression(
            row["expression"], local, file=path, key=key, max_magnitude=RESULT_MAGNITUDE, at=mech.geometry,
            unknown_hint="expected the mechanism's parameter names and named lengths/angles (a result of a "
                         "URDF or MJCF file run with --name-angles or --merge-equal is checked with them too)")
        coef = _linear_coefficients(expr, params)
        if coef is None:
            raise InputError(path, key, "expected a linear form in the standard parameters")
        name = row.get("name")
        if name is not None and (not isinstance(name, str) or not name.isprintable() or not 0 < len(name) <= 256
                                 or name in names):  # MJCF rows' names reach 66 characters
            raise InputError(path, f"base_parameters[{i}].name", "expected a name of printable characters (at most "
                                                                 f"256), once in the file, got {str(name)[:40]!r}")
        names.append(f"#{i + 1}" if name is None else name)  # printed by check and equiv
        coef = [_exact_decimals(c) for c in coef]
        coefs.append(coef)
        decimals = any(isinstance(a, sp.Float) for c in coef for a in c.atoms(sp.Number))
        marked = _statuses(row)
        symbolic.append(not ({"numeric", "nominal-only"} & marked) if marked else not decimals)
    return names, coefs, symbolic


def _same_named_angles(mech: Mechanism, data: dict, path: str) -> None:
    """Refuse a result of a robot file (URDF, MJCF) whose geometry names none of the
    mechanism's named angles: the file read without --name-angles (its rotations numbers of
    the file), whose expressions would hold at the file's values only and read as a wrong
    set. (A mechanism file's named angles are the user's: a result without them is judged.)"""
    geometry = data.get("geometry")
    claimed = geometry.get("angles") if isinstance(geometry, dict) else None
    robot_file = Path(mech.path or "").suffix.lower() in ROBOT_SUFFIXES
    if robot_file and mech.angles and isinstance(claimed, dict) and not set(claimed) & set(mech.angles):
        names = ", ".join(list(mech.angles)[:3]) + (", ..." if len(mech.angles) > 3 else "")
        raise InputError(path, "geometry.angles", f"expected the mechanism's named angles ({names}), got "
                                                  f"{len(claimed)} of them: the result is of another mechanism, "
                                                  "or of this file read with other import options (give check "
                                                  "those its run had; --name-angles names a robot file's rotations)")


def terms_disagreeing(mech: Mechanism, data: dict, path: str, coefs: list[list[sp.Expr]]) -> list[str]:
    """Each term whose weight is not its row's expression coefficient of its parameter at the
    nominal geometry (a file edited in one place and not the other: code pasted from the terms
    would not be what was checked), as a line; a malformed term is an InputError. Rows without
    terms, and parameters no term lists, are not compared."""
    names = mech.parameter_names
    constants = {n: sp.Symbol(n) for n in mech.geometry}
    at = {sp.Symbol(n): v for n, v in mech.geometry.items()}
    out = []
    for i, (row, coef) in enumerate(zip(data.get("base_parameters") or [], coefs)):
        terms = row.get("terms")
        for k, t in enumerate(terms if isinstance(terms, list) else []):
            key = f"base_parameters[{i}].terms[{k}]"
            if not (isinstance(t, dict) and isinstance(t.get("parameter"), str) and isinstance(t.get("weight"), str)):
                raise InputError(path, key, "expected a mapping with parameter and weight strings")
            if t["parameter"] not in names:
                raise InputError(path, key + ".parameter",
                                 f"expected a standard parameter, got {t['parameter'][:40]!r}")
            weight = expressions.read_expression(t["weight"], constants, file=path, key=key + ".weight",
                                                 max_magnitude=RESULT_MAGNITUDE, at=mech.geometry,
                                                 unknown_hint="expected the mechanism's named lengths and angles")
            given = complex(weight.evalf(subs=at))
            expected = complex(coef[names.index(t["parameter"])].evalf(subs=at))
            if not abs(given - expected) <= 1e-9 * max(1.0, abs(expected)):
                out.append(f"{key}: {t['parameter']} has weight {t['weight'][:60]} ({given.real:.6g}) but "
                           f"{expected.real:.6g} in the expression of {row.get('name', f'#{i + 1}')}")
    return out


def _exact_decimals(expr: sp.Expr) -> sp.Expr:
    """Decimals that are plainly exact (1.0, 2.0, 0.5, 0.25) made exact, so that they do not
    make an expression numeric."""
    def exact(f: sp.Float):
        r = sp.Rational(float(f)).limit_denominator(12)
        return r if float(r) == float(f) else f
    return expr.xreplace({f: exact(f) for f in expr.atoms(sp.Float)})


def _statuses(row: dict) -> set[str]:
    """The statuses of a row's terms (the contract's), empty for a hand-written row. A row
    with a numeric or nominal-only term holds at the nominal geometry only; one without
    statuses is taken as numeric when it has decimals."""
    terms = row.get("terms")
    if not isinstance(terms, list):
        return set()
    return {t["status"] for t in terms if isinstance(t, dict) and isinstance(t.get("status"), str) and t["status"]}


def _linear_coefficients(expr: sp.Expr, params: dict[str, sp.Symbol]) -> list[sp.Expr] | None:
    """The coefficient of each standard parameter in a linear form, None if it is not one."""
    index = {p: k for k, p in enumerate(params.values())}
    coef = [sp.Integer(0)] * len(index)
    for term in sp.Add.make_args(sp.expand(expr)):
        found = [p for p in term.free_symbols if p in index]
        if len(found) != 1:
            return None
        weight = term / found[0]
        if weight.has(found[0]):  # ZZ1**2, 1/ZZ1, sin(ZZ1)
            return None
        coef[index[found[0]]] += weight
    return coef


def coefficient_function(coefs: list[list[sp.Expr]], names: list[str],
                         n_columns: int = 0) -> Callable[[dict[str, float]], np.ndarray]:
    """geometry (the named constants `names` -> values) -> the coefficient matrix of `coefs`
    (rows x standard parameters; n_columns where there is no row), lambdified once, not a
    substitution per entry; nan where a coefficient is not a finite real number there."""
    if not coefs:
        return lambda g: np.zeros((0, n_columns))
    f = expressions.numeric_function([sp.Symbol(n) for n in names], sp.Matrix(coefs))
    shape = (len(coefs), len(coefs[0]) if coefs else 0)

    def at(g):
        with np.errstate(all="ignore"):
            M = np.array(f(*(g[n] for n in names)), dtype=complex).reshape(shape)
        return np.where(np.isfinite(M) & (M.imag == 0), M.real, np.nan)
    return at




def row_space_uncertainty(s: np.ndarray, r: int) -> float:
    """How far the row space of W's first r right singular vectors may be from the true one,
    estimated as Wedin's bound on the sine of the angle: W's rounding over its smallest kept
    singular value, s_r+1 / s_r, the largest dropped one standing for the rounding (0 when
    none is dropped: the row space is everything)."""
    return float(s[r] / s[r - 1]) if 0 < r < len(s) else 0.0


def _can_judge(r: int, uncertainty: float, tolerance: float, nominal: GeometryCheck) -> None:
    """Raise MechanismError (the pool then draws another geometry) where a re-drawn W cannot
    judge a set. Its rank below the nominal geometry's: it is special (W's rank is largest at
    generic geometries; a higher one is judged: it makes the nominal geometry special). Its
    row space less certain than JUDGE_MARGIN of the residual test `tolerance` and than
    NOMINAL_MARGIN times the nominal geometry's (which judges whatever it is): a correct row
    is off W's computed row space by up to about that uncertainty (at most 0.92 of it where it
    was above 1e-12: 23 of 1188 re-drawn geometries of random robots, three parts), and near
    a special geometry (a twist of 0.0016 rad: s_r 1.5e-7 of s_1, uncertainty 4.9e-6) that is
    far above the test. Neither depends on the set, so no wrong set passes by it: it is wrong
    at generic geometries, which judge, and a set checked at fewer judging geometries than
    asked is not confirmed."""
    if r < nominal.rank_W:
        raise MechanismError(f"W has rank {r} at this geometry, {nominal.rank_W} at the nominal one: a special "
                             "geometry cannot judge the set")
    if uncertainty > max(JUDGE_MARGIN * tolerance, NOMINAL_MARGIN * nominal.uncertainty):
        raise MechanismError(f"W determines its row space to {uncertainty:.1e} only at this geometry (s_{r + 1} / "
                             f"s_{r}; {nominal.uncertainty:.1e} at the nominal one), too coarse for the residual "
                             f"test at {tolerance:.1e}: it is near a special one")


@dataclass(frozen=True)
class ClaimedSet:
    """A result's set as checked: its base parameters' names and their coefficient rows."""

    mech: Mechanism
    names: list[str]
    coefficients: Callable[[dict[str, float]], np.ndarray]  # geometry -> (n_base, n_standard), nan where not real
    spec: ObservationSpec

    def check_at(self, geometry: dict[str, float], keep: list[int] | None = None, label: str = "",
                 nominal: GeometryCheck | None = None) -> GeometryCheck:
        """The ranks and the expressions (rows `keep`, default all) outside W's row space at a
        geometry. With the `nominal` geometry's check (at a re-drawn one), a geometry that
        cannot judge the set raises MechanismError (_can_judge)."""
        from ..numeric.observation import (
            observe,  # here, not at the top: a bad result file is refused before pinocchio loads
        )
        keep = list(range(len(self.names))) if keep is None else keep
        mech, names, coefficients = self.mech, self.names, self.coefficients
        W = compressed(observe(mech, geometry, self.spec))  # the same row space, fewer rows
        Wn, D = unit_columns(W, zero=no_effect_columns(W, column_scales(mech)))
        M = coefficients(geometry)[keep] / D  # rows of M in the scaled coordinates
        if not np.isfinite(M).all():  # a coefficient not real here: this geometry cannot judge the set
            raise MechanismError("the coefficients of an expression are not finite real numbers at this geometry")
        M = unit_columns(M.T)[0].T  # unit rows
        _, s, Vt = np.linalg.svd(Wn, full_matrices=False)
        r = rank(s)
        tolerance, uncertainty = RANK_TOL * s[0], row_space_uncertainty(s, r)  # the tolerance as the rank test's
        if nominal is not None:
            _can_judge(r, uncertainty, tolerance, nominal)
        residual = np.linalg.norm(M - (M @ Vt[:r].T) @ Vt[:r], axis=1)
        outside = [names[k] for k, res in zip(keep, residual) if res > tolerance]
        return GeometryCheck(label, r, matrix_rank(M), matrix_rank(np.vstack([Wn, M])), outside, len(keep), uncertainty)


def tied_as_the_result(mech: Mechanism, data: dict, path: str) -> Mechanism:
    """The mechanism with the groups of equal constants the result file says it tied
    (`tied_constants`) tied the same way: its expressions are written in the first of each."""
    groups = data.get("tied_constants", [])
    known = set(mech.geometry)
    if not isinstance(groups, list) or not all(
            isinstance(g, list) and len(g) > 1 and all(isinstance(n, str) and n in known for n in g) for g in groups):
        raise InputError(path, "tied_constants", "expected a list of groups, each two or more named constants of the "
                                                 "mechanism")
    seen = [n for g in groups for n in g]
    if len(seen) != len(set(seen)):
        raise InputError(path, "tied_constants", "expected each named constant in one group at most")
    for g in groups:
        values = [abs(mech.lengths[n]) if n in mech.lengths else mech.angles[n] for n in g]
        if len({n in mech.lengths for n in g}) > 1 or max(values) - min(values) > 1e-9 * max(map(abs, values)):
            raise InputError(path, "tied_constants", f"{' = '.join(g)}: expected constants of equal magnitude, got "
                                                     f"{', '.join(f'{v:g}' for v in values)} (lengths of "
                                                     "equal magnitude or angles of equal value)")
    return tie_constants(mech, groups) if groups else mech


@with_capped_blas_threads
def check_result(mech: Mechanism, data: dict, path: str = "<result>", *, redraws: int = 3,
                 spec: ObservationSpec | None = None) -> CheckReport:
    """Check a result file's expressions against W at the nominal and re-drawn geometries.

    spec: the observation of W (default: ObservationSpec(), inverse dynamics); its part
    'inertia' or 'gravity' checks a set of that part against the rows of H or tau_g alone
    (the 'hg' observation); its seed also seeds the re-drawn geometries."""
    spec = spec or ObservationSpec()
    seed, part = spec.seed, spec.part
    original, mech = mech, tied_as_the_result(mech, data, path)
    names, coefs, symbolic = coefficient_rows(mech, data, path)  # a bad file is refused before pinocchio loads
    disagreeing = terms_disagreeing(mech, data, path, coefs)
    coefficients = coefficient_function(coefs, list(mech.geometry), len(mech.parameter_names))
    bad = np.flatnonzero(~np.isfinite(coefficients(mech.geometry)).all(axis=1))
    if bad.size:
        raise InputError(path, f"base_parameters[{bad[0]}].expression", "expected coefficients that are finite "
                                                                       "real numbers at the nominal geometry")
    claimed = data.get("n_base")
    from ..numeric.geometry import Geometry, RedrawnWeights
    geometry = Geometry(dict(mech.lengths), dict(mech.angles))
    keep = [k for k, s in enumerate(symbolic) if s]
    report = CheckReport(claimed if isinstance(claimed, int) else None, len(names),
                         [n for n, s in zip(names, symbolic) if not s],
                         redraws if geometry.values and keep else 0, disagreeing=disagreeing)
    if mech.tied:
        report.notes.append("checked with the named constants the file ties kept equal "
                            f"({tied_text(mech.tied, original)})")
    settings = data.get("settings")
    claimed_part = settings.get("part") if isinstance(settings, dict) else None
    if isinstance(claimed_part, str) and claimed_part != part:
        report.notes.append(f"the file's settings say part {claimed_part[:20]!r}; checked here as part {part!r} "
                            f"(dimsym check --part {claimed_part[:20]} checks it as such)")
    claimed = ClaimedSet(mech, names, coefficients, spec)
    nominal = claimed.check_at(mech.geometry, label="nominal geometry")
    report.checks.append(nominal)
    pool = RedrawnWeights(geometry, lambda g: claimed.check_at(g, keep, nominal=nominal),
                          np.random.default_rng(seed + 7), wide=not mech.closures)
    for k, (_, check) in enumerate(pool.take(report.redraws_wanted)):
        check.label = f"re-drawn geometry {k + 1}"
        report.checks.append(check)
    report.notes += [f"a re-drawn geometry was drawn again: {reason}" for reason in dict.fromkeys(pool.failures)]
    return report
