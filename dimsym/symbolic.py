"""Stage 7: numeric weights -> sympy weights, each checked at re-drawn geometries.

For every non-zero beta_ij the search proposes the monomials that match its value at the
nominal geometry (also divided by sqrt(3) and sqrt(2), and, for few lengths, with two
more length factors); a candidate is kept only if it also matches the weight recomputed
at K randomly re-drawn geometries (`beta_at`, handed in by the pipeline: this stage
never calls the numeric stages itself). All candidates are checked, so the rejected
ones are listed with the reason. A weight that is no monomial (PUMA 560: D3^2 + RL3^2;
3-PRS: lm^2 (1 + sin a)^2 / lr) is fitted as N / D, N a short sum of admissible
monomials with small rational coefficients and D a monomial, over more re-drawn
geometries, and verified at fresh ones. What fits nothing stays numeric: a wrong
expression is the one outcome that is never acceptable.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from fractions import Fraction
from collections.abc import Iterable
from typing import Callable

import numpy as np
import sympy as sp

from .errors import MechanismError
from .mechanism import characteristic_length
from .search import DEFAULT_LENGTH_FACTORS, Monomial, find_monomials
from .types import AnalysisOptions, Term

MATCH_TOL = 1e-6  # relative agreement of a candidate with a re-drawn weight
MAX_CANDIDATES = 64  # nominal matches checked per weight
STRUCTURAL_FACTORS = (sp.Integer(1), sp.sqrt(3), sp.sqrt(2))  # tried in this order
COVERED_ANGLES = (0.0, math.pi / 6, math.pi / 4)  # sin, cos are rationals times STRUCTURAL_FACTORS
MAX_DENOMINATORS = 40  # monomial denominators tried for a rational weight
TRIG_DEGREES = (2, 4)  # sin/cos degree of the sums tried, the smaller first (degree 4 over D = 1 only)
MAX_BASIS = 60  # larger sum bases are not fitted (too many re-drawn geometries)
FEW_LENGTHS = 8  # up to this many named lengths, a failed search is repeated with two more length factors
ZERO_WEIGHT = 1e-9  # |beta_ij| * norm ratio below which a weight is structurally zero
UNDRAWABLE = (MechanismError, np.linalg.LinAlgError)  # a geometry where W cannot be had: draw another


@dataclass
class Geometry:
    """The named constants (lengths, then angles) with their nominal values, and the bare
    angles of the file, whose sin/cos are fixed factors of the search (never re-drawn)."""

    lengths: dict[str, float]
    angles: dict[str, float]
    structural: tuple[float, ...] = ()

    @property
    def values(self) -> dict[str, float]:
        """The named constants only: what a re-drawn geometry changes."""
        return {**self.lengths, **self.angles}

    @property
    def n_angles(self) -> int:
        return len(self.angles) + len(self.structural)

    def arrays(self, values: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Lengths, and named angles followed by the structural ones, at a geometry."""
        return (np.array([values[n] for n in self.lengths], dtype=float),
                np.array([values[n] for n in self.angles] + list(self.structural), dtype=float))

    def redraw(self, rng: np.random.Generator, spread: float = 1.0, wide: bool = False) -> dict[str, float]:
        """A random geometry. Narrow (closed loops, which must still assemble): lengths scaled
        by U(0.6, 1.6), angles moved by U(-0.4, 0.4) rad. Wide (open chains): every length
        drawn anew, log-uniform within a decade below the largest one, so that no length is
        negligible next to another (a term e^2 beside L^2 with e = L/10^4 would hide), and
        angles anywhere. `spread` narrows both when a geometry cannot be evaluated."""
        largest = characteristic_length(self.lengths.values())
        out = {}
        for n, v in self.lengths.items():
            if wide:
                drawn = largest * 10 ** rng.uniform(-1, 0)
                out[n] = (np.sign(v) or 1.0) * (abs(v) ** (1 - spread) * drawn ** spread)
            else:
                out[n] = v * (1 + spread * rng.uniform(-0.4, 0.6)) if v != 0 else spread * rng.uniform(0.05, 0.5)
        turn = np.pi if wide else 0.4
        for n, v in self.angles.items():
            out[n] = v + spread * rng.uniform(-turn, turn)
        return out

    def at(self, values: dict[str, float]) -> "Geometry":
        """The same constants with `values` as their nominal values."""
        return Geometry({n: values[n] for n in self.lengths}, {n: values[n] for n in self.angles}, self.structural)

    def searchable(self) -> tuple[list[int], list[int]]:
        """Constants the search can use at the nominal geometry: non-zero lengths, angles
        with non-zero sine and cosine (a weight cannot show a factor that is zero there)."""
        lengths, angles = self.arrays(self.values)
        return ([k for k, v in enumerate(lengths) if v != 0],
                [k for k, a in enumerate(angles) if abs(np.sin(a)) > 1e-12 and abs(np.cos(a)) > 1e-12])

    @property
    def symbols(self) -> tuple[list[sp.Symbol], list[sp.Expr]]:
        """Symbols of the named constants; the structural angles as exact multiples of pi."""
        fixed = []
        for t in self.structural:
            r = sp.nsimplify(t / np.pi, rational=True, tolerance=1e-10)
            fixed.append(r * sp.pi if r.q <= 360 else sp.Float(t))
        return [sp.Symbol(n) for n in self.lengths], [sp.Symbol(n) for n in self.angles] + fixed


def structural_angles(bare_angles: Iterable[float]) -> tuple[float, ...]:
    """The bare angles of a file whose sin and cos join the search as fixed factors (never
    re-drawn): each reduced to its representative in (0, pi/4], which gives +-sin, +-cos of
    it; those in COVERED_ANGLES are left out (the structural factors give their values)."""
    out = set()
    for value in bare_angles:
        t = value % (math.pi / 2)
        t = min(t, math.pi / 2 - t)
        if not any(abs(t - c) < 1e-12 for c in COVERED_ANGLES):
            out.add(round(t, 12))
    return tuple(sorted(out))


def search_geometry(mech) -> Geometry:
    """The geometry the search works in for a mechanism: its named constants, and the bare
    angles of its rows that join the search (structural_angles)."""
    return Geometry(dict(mech.lengths), dict(mech.angles), structural_angles(mech.bare_angles))


class RedrawnWeights:
    """The weights beta recomputed at re-drawn geometries, drawn on demand and shared by all
    weights of a mechanism. A geometry at which `beta_at` fails (a loop that does not
    assemble) is replaced by a nearer one."""

    def __init__(self, geometry: Geometry, beta_at: Callable[[dict], np.ndarray], rng: np.random.Generator,
                 wide: bool = False):
        self.geometry, self.beta_at, self.rng = geometry, beta_at, rng
        self.wide = wide  # draw every geometry wide (see Geometry.redraw)
        self.points: list[tuple[dict[str, float], np.ndarray]] = []
        self.failures: list[str] = []

    @property
    def possible(self) -> bool:
        return bool(self.geometry.values)

    def take(self, k: int) -> list[tuple[dict[str, float], np.ndarray]]:
        """At least k re-drawn geometries with their weights (fewer only if none can be drawn)."""
        while self.possible and len(self.points) < k:
            point = self._draw()
            if point is None:
                break
            self.points.append(point)
        return self.points[:k]

    def _draw(self):
        for attempt in range(12):
            g = self.geometry.redraw(self.rng, spread=0.8 ** attempt, wide=self.wide)
            try:
                return g, self.beta_at(g)
            except UNDRAWABLE as exc:
                self.failures.append(str(exc))
        return None


def _agrees(a: float, b: float, scale: float) -> bool:
    return abs(a - b) <= MATCH_TOL * max(abs(b), scale)


def _check_candidate(value_at: Callable[[dict], float], target_at: list[tuple[dict, float]], scale: float) -> str | None:
    """None if the candidate matches at every re-drawn geometry, else why not."""
    for k, (g, target) in enumerate(target_at):
        v = value_at(g)
        if not _agrees(v, target, scale):
            return f"differs at re-drawn geometry {k + 1}: {v:.6g} vs {target:.6g}"
    return None


def _safe_value(m: Monomial, geometry: Geometry, values: dict[str, float]) -> float:
    """m at a geometry; nan where it is singular there (a negative power of a zero sine)."""
    try:
        return m.value(*geometry.arrays(values))
    except ZeroDivisionError:
        return math.nan


def _tidy(expr: sp.Expr) -> sp.Expr:
    """Radicals from structural angles (sin(pi/12) = (sqrt(6) - sqrt(2))/4) collected into
    one simplified constant."""
    if not expr.free_symbols:
        return sp.radsimp(sp.expand(expr))
    constant, rest = expr.as_independent(*expr.free_symbols, as_Add=False)
    return sp.radsimp(sp.expand(constant)) * rest


def _monomial_weight(m: Monomial, geometry: Geometry, inverted: bool, factor: sp.Expr
                     ) -> tuple[sp.Expr, Callable[[dict], float]]:
    """The weight factor * m (or 1 / (factor * m) for an inverted dimension) and its value."""
    expr = _tidy(factor * m.to_sympy(*geometry.symbols))
    expr = 1 / expr if inverted else expr
    f = float(factor)

    def value_at(values: dict[str, float]) -> float:
        v = f * _safe_value(m, geometry, values)
        return 1 / v if inverted and v != 0 else (math.nan if inverted else v)

    return expr, value_at


def _widen(m: Monomial, li: list[int], ai: list[int], n_lengths: int, n_angles: int) -> Monomial:
    """A monomial over a subset of the constants, re-indexed over all of them."""
    le, se, ce = [0] * n_lengths, [0] * n_angles, [0] * n_angles
    for k, e in zip(li, m.lengths):
        le[k] = e
    for k, s, c in zip(ai, m.sines, m.cosines):
        se[k], ce[k] = s, c
    return Monomial(m.coefficient, tuple(le), tuple(se), tuple(ce))


def resolve_weight(value: float, dimension: int | None, targets: list[tuple[dict, float]], geometry: Geometry,
                   options: AnalysisOptions, scale: float = 0.0) -> Term | None:
    """The simplest monomial that matches the weight at the nominal and every re-drawn geometry,
    as a Term without its parameter name; None if there is none. `scale` is the size below
    which a target counts as zero (a weight that vanishes at one of the geometries)."""
    if dimension is None:
        return None
    inverted = dimension < 0
    target = 1 / value if inverted else value
    rejected, seen = [], set()
    n_lengths = len(geometry.searchable()[0])
    levels = [DEFAULT_LENGTH_FACTORS[abs(dimension)]]
    if n_lengths <= FEW_LENGTHS:  # e.g. lr^2/lm^2 needs four length factors at m^0
        levels.append(levels[0] + 2)
    for length_factors in levels:
        for factor in STRUCTURAL_FACTORS:  # sqrt(3) and sqrt(2) come from bare angles such as 2*pi/3
            kept = _first_surviving(target / float(factor), abs(dimension), targets, geometry, options,
                                    length_factors, inverted, factor, rejected, seen, scale)
            if kept is not None:
                status = "verified" if targets or not geometry.values else "nominal-only"
                return Term("", kept, value, dimension, status, rejected)
    return Term("", sp.Float(value, 12), value, dimension, "numeric", rejected) if rejected else None


def _first_surviving(target, dimension, targets, geometry: Geometry, options: AnalysisOptions, length_factors,
                     inverted, factor, rejected: list[str], seen: set, scale: float) -> sp.Expr | None:
    """The simplest nominal match that also matches at every re-drawn geometry; every other
    candidate goes into `rejected` with the reason."""
    lengths, angles = geometry.arrays(geometry.values)
    li, ai = geometry.searchable()
    found = [_widen(m, li, ai, len(lengths), len(angles))
             for m in find_monomials(target, dimension, lengths[li], angles[ai], engine=options.engine,
                                     alpha_factors=options.alpha_factors,
                                     length_factors=length_factors if li else None)]
    kept = None
    for m in found[:MAX_CANDIDATES]:  # simplest first; all are checked so that the rejects are listed
        if (factor, m) in seen:
            continue  # rejected at a lower level of the search already
        seen.add((factor, m))
        expr, value_at = _monomial_weight(m, geometry, inverted, factor)
        why = _check_candidate(value_at, targets, scale)
        if why is None and kept is None:
            kept = expr
        elif why is None:
            rejected.append(f"{sp.sstr(expr)}: also matches at every re-drawn geometry; the simpler "
                            f"{sp.sstr(kept)} is kept")
        else:
            rejected.append(f"{sp.sstr(expr)}: {why}")
    return kept


# ---------------------------------------------------------------- sums of monomials
def _trig_monomials(n_angles: int, max_degree: int = 2) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """(sin exponents, cos exponents) with sin^2 + cos^2 = 1 used to keep them independent:
    per angle s^i c^j with j <= 1 (c^2 = 1 - s^2), total degree <= max_degree."""
    per_angle = [(i, j) for j in (0, 1) for i in range(max_degree + 1 - j)]
    out = []
    for combo in itertools.product(per_angle, repeat=n_angles):
        if sum(s + c for s, c in combo) <= max_degree:
            out.append((tuple(s for s, _ in combo), tuple(c for _, c in combo)))
    return out


def sum_basis(dimension: int, length_idx: list[int], angle_idx: list[int], n_lengths: int, n_angles: int,
              trig_degree: int = 2) -> list[Monomial]:
    """Polynomial monomials of length degree `dimension` in the relevant lengths, times trig
    monomials of the relevant angles: the admissible terms of a serial-chain weight."""
    basis = []
    for lens in itertools.combinations_with_replacement(length_idx, dimension):
        le = [0] * n_lengths
        for k in lens:
            le[k] += 1
        for s_rel, c_rel in _trig_monomials(len(angle_idx), trig_degree):
            se, ce = [0] * n_angles, [0] * n_angles
            for a, s, c in zip(angle_idx, s_rel, c_rel):
                se[a], ce[a] = s, c
            basis.append(Monomial(Fraction(1), tuple(le), tuple(se), tuple(ce)))
    return basis


def _rational(x: float) -> Fraction | None:
    f = Fraction(x).limit_denominator(12)
    return f if abs(float(f) - x) <= 1e-7 * max(1.0, abs(x)) else None


def denominators(length_idx: list[int], angle_idx: list[int], n_lengths: int, n_angles: int) -> list[Monomial]:
    """Monomial denominators tried for a rational weight N/D, simplest first: 1, then up to
    two relevant lengths times up to two sin/cos factors of one relevant angle."""
    trig = [None] + [(a, s, c) for a in angle_idx for s, c in ((0, 1), (1, 0), (0, 2), (2, 0), (1, 1))]
    out = []
    for k in range(3):
        for lens in itertools.combinations_with_replacement(length_idx, k):
            for t in trig:
                le, se, ce = [0] * n_lengths, [0] * n_angles, [0] * n_angles
                for i in lens:
                    le[i] += 1
                if t is not None:
                    se[t[0]], ce[t[0]] = t[1], t[2]
                out.append(Monomial(Fraction(1), tuple(le), tuple(se), tuple(ce)))
    return sorted(set(out), key=lambda m: (m.complexity, m))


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
    basis = sum_basis(degree, relevant[0], relevant[1], n_l, n_a, trig_degree)
    if not basis or len(points) < len(basis) + 2:
        return None, f"a basis of {len(basis)} terms needs more re-drawn geometries"
    A = np.array([[_safe_value(m, geometry, g) for m in basis] for g, _ in points])
    y = np.array([t * _safe_value(D, geometry, g) for g, t in points])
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
        d = _safe_value(D, geometry, g)
        v = sum(_safe_value(t, geometry, g) for t in terms) / d if d else math.nan
        if not _agrees(v, target, scale):
            return None, f"the fitted sum differs at a check geometry: {v:.6g} vs {target:.6g}"
    numerator = sp.Add(*[t.to_sympy(*geometry.symbols) for t in terms])
    if denominator is None or D.complexity == 0:
        return numerator, "verified"
    return sp.factor(numerator) / D.to_sympy(*geometry.symbols), "verified"


def relevant_constants(geometry: Geometry, beta_nominal: np.ndarray, beta_at: Callable[[dict], np.ndarray]
                       ) -> dict[str, np.ndarray]:
    """For each named constant, a mask of the weights that change when it alone changes."""
    out = {}
    for name, v in geometry.values.items():
        g = dict(geometry.values)
        g[name] = v * 1.1 if name in geometry.lengths and v != 0 else v + 0.1
        try:
            b = beta_at(g)
        except UNDRAWABLE:
            out[name] = np.ones_like(beta_nominal, dtype=bool)  # cannot tell: keep it
            continue
        out[name] = np.abs(b - beta_nominal) > 1e-7 * np.maximum(np.abs(beta_nominal), np.abs(b))
    return out


def symbolic_weights(beta: np.ndarray, nonzero: np.ndarray, dimensions: np.ndarray, geometry: Geometry,
                     beta_at: Callable[[dict], np.ndarray], rng: np.random.Generator,
                     options: AnalysisOptions = AnalysisOptions(), *, wide_fits: bool = True
                     ) -> tuple[dict[tuple[int, int], Term], list[str]]:
    """A Term (without its parameter name) for every non-zero weight beta[a, b], and warnings.
    wide_fits: draw every re-drawn geometry wide (see Geometry.redraw), which exposes small
    terms and keeps sum fits well conditioned; off for closed loops, which may not assemble."""
    pool = RedrawnWeights(geometry, beta_at, rng, wide=wide_fits)
    redraws, sums = options.redraws, options.sums
    checks = pool.take(redraws)
    warnings = []
    if geometry.values and len(checks) < redraws:
        warnings.append(f"only {len(checks)} of {redraws} re-drawn geometries could be evaluated: "
                        + "; ".join(sorted(set(pool.failures))[:3]))
    redrawn_size = np.abs(np.array([B for _, B in checks])).max(axis=0) if checks else np.zeros_like(beta)
    moved = ~nonzero & (redrawn_size > 1e-6 * redrawn_size.max(initial=1e-300))  # zero at the nominal only
    if moved.any():
        warnings.append("weights that vanish at the nominal geometry do not vanish at a re-drawn one: "
                        "the nominal geometry is special; give the file generic values")
    terms, relevant = {}, None
    size = np.maximum(np.abs(beta), redrawn_size)  # below it a value counts as zero
    for a, b in zip(*np.nonzero(nonzero)):
        targets = [(g, B[a, b]) for g, B in checks]
        term = resolve_weight(beta[a, b], dimensions[a, b], targets, geometry, options, size[a, b])
        if (term is None or term.status == "numeric") and sums and checks and dimensions[a, b] is not None:
            if relevant is None:  # around a wide re-drawn geometry when there is one: no length is tiny there
                base = (geometry.at(checks[0][0]), checks[0][1]) if wide_fits else (geometry, beta)
                relevant = relevant_constants(*base, beta_at)
            term = _sum_term(beta[a, b], dimensions[a, b], (a, b), relevant, geometry, pool, term,
                             scale=size[a, b])
        terms[a, b] = term or Term("", sp.Float(beta[a, b], 12), beta[a, b], dimensions[a, b], "numeric")
    terms.update(_weights_zero_at_nominal(beta, moved, redrawn_size, dimensions, geometry, checks, pool, beta_at,
                                          options))
    return terms, warnings


def _weights_zero_at_nominal(beta, moved, scale, dimensions, geometry: Geometry, checks, pool, beta_at,
                             options: AnalysisOptions) -> dict[tuple[int, int], Term]:
    """Weights that vanish at the nominal geometry only (a named angle at pi/2, say) are
    searched at the first re-drawn geometry and checked at the others and at the nominal
    one (where they must vanish): otherwise their expressions would be missing."""
    if len(checks) < 2:
        return {}
    (g1, B1), rest = checks[0], checks[1:]
    shifted = geometry.at(g1)
    out, relevant = {}, None
    for a, b in zip(*np.nonzero(moved)):
        ab = (a, b)
        targets = [(g, B[ab]) for g, B in rest] + [(geometry.values, beta[ab])]
        term = resolve_weight(B1[ab], dimensions[ab], targets, shifted, options, scale[ab])
        if (term is None or term.status == "numeric") and options.sums and dimensions[ab] is not None:
            relevant = relevant if relevant is not None else relevant_constants(shifted, B1, beta_at)
            term = _sum_term(B1[ab], dimensions[ab], ab, relevant, shifted, pool, term,
                             extra_checks=[(geometry.values, beta[ab])], scale=scale[ab])
        term = term or Term("", sp.Float(beta[ab], 12), beta[ab], dimensions[ab], "numeric")
        out[ab] = Term("", term.weight if term.status != "numeric" else sp.Float(beta[ab], 12), float(beta[ab]),
                       dimensions[ab], term.status, term.rejected)
    return out


def _sum_term(value, dimension, ab, relevant, geometry: Geometry, pool: RedrawnWeights, term: Term | None,
              extra_checks: list[tuple[dict, float]] = (), scale: float = 0.0) -> Term | None:
    """Try a sum of monomials, then sums over monomial denominators, for one weight; keep the
    rejected monomials for the report."""
    n_l, n_a = len(geometry.lengths), geometry.n_angles
    rel = ([k for k, n in enumerate(geometry.lengths) if relevant[n][ab]],
           [k for k, n in enumerate(geometry.angles) if relevant[n][ab]])
    why = "no admissible denominator"
    for trig_degree in TRIG_DEGREES:
        tried = denominators(*rel, n_l, n_a)[:MAX_DENOMINATORS if trig_degree == TRIG_DEGREES[0] else 1]
        for D in tried:
            degree = dimension + sum(D.lengths)
            size = len(sum_basis(degree, *rel, n_l, n_a, trig_degree)) if degree >= 0 else 0
            if degree < 0 or size > MAX_BASIS:
                why = f"a basis of {size} terms is larger than {MAX_BASIS}" if degree >= 0 else why
                continue
            points = pool.take(size + 8)
            fit, fresh = points[3:], points[:3]  # the first three were the monomial checks
            expr, why = fit_sum(value, dimension, rel, geometry, [(g, B[ab]) for g, B in fit],
                                [(g, B[ab]) for g, B in fresh] + list(extra_checks), D, scale, trig_degree)
            if expr is not None:
                return Term("", expr, value, dimension, "verified", term.rejected if term else ())
    rejected = list(term.rejected if term else ()) + [f"sum of monomials (over monomial denominators): {why}"]
    return Term("", sp.Float(value, 12), value, dimension, "numeric", rejected)
