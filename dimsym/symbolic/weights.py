"""The symbolic stage: numeric weights -> sympy weights, each checked at re-drawn geometries.

A weight is searched in the quantities the rows are written in (the slots: `d: -(D3 +
sin(aa)/sin(2*aa)*D4)` is one length of the search, as Iriarte's lambda are the geometric
parameters), first as a monomial (dimsym.symbolic.monomials), then by the structured fit
(dimsym.symbolic.fitting); the slot symbols are then replaced by their expressions in the named
constants and every weight is checked again at re-drawn geometries of the named constants.
The weights at a geometry come from a `beta_at` callable handed in by the pipeline: this
stage never calls the numeric stages itself. What fits nothing stays numeric: a wrong
expression is the one outcome that is never acceptable.
"""
from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from decimal import Decimal, localcontext

import numpy as np
import sympy as sp

from ..io.expressions import numeric_function
from ..numeric.geometry import Geometry, RedrawnWeights, agrees, of_columns
from ..types import AnalysisOptions, Status, Term
from .fitting import (
    MAX_LENGTH_BASIS,
    MAX_RELEVANT_BASIS,
    AngleFailure,
    FitPools,
    RationalWeight,
    Unresolved,
    fit_over_divisors,
    fit_rational,
    fit_separated,
    length_bases,
    moved_by,
    relevant_constants,
)
from .monomials import SEARCH_PARTS, SearchedSets, WeightToMatch, large_table_beyond_path, resolve_monomial
from .search import SearchSettings

ZERO_WEIGHT = 1e-9  # |beta_ij| * norm ratio below which a weight is structurally zero
END_ROWS = 4  # rows at each end of a long path a weight is fitted over before the relevance probe
RELEVANCE_BUDGET = 200  # constants moved one by one to find the ones a weight depends on (one re-drawn W each)


@dataclass(frozen=True)
class NumericWeights:
    """The numeric weights of one split: `beta` (n_independent, n_dependent), the weight of
    each dependent parameter in each independent one; `nonzero`, a boolean array of that
    shape, the weights that are not structurally zero (those searched); `dimensions`, an
    object array of that shape, the length dimension of each weight (None: it has none)."""

    beta: np.ndarray
    nonzero: np.ndarray
    dimensions: np.ndarray


@dataclass
class Space:
    """Where weights are searched: a geometry, the weights at any of its geometries, and the
    constants of each row on the path of each weight (None: found by moving each constant alone).
    quotients: weights may be quotients of polynomials (a tree with couplings)."""

    geometry: Geometry
    beta_at: Callable[[dict], np.ndarray]
    path: Callable[[int, int], list[set[str]]] | None = None
    quotients: bool = False


@dataclass
class Slots(Space):
    """The slot geometry, and each slot symbol's expression in the named constants."""

    substitution: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)


NOMINAL_EXACT = 1e-8  # how well an expression matches its numeric weight at the file's values


def _numeric(value: float, dimension, rejected=()) -> Term:
    """The term of a weight that stays a number (12 digits), with the reasons no expression was kept."""
    return Term("", sp.Float(value, 12), float(value), dimension, Status.NUMERIC, list(rejected))


def symbolic_weights(weights: NumericWeights, named: Space, rng: np.random.Generator,
                     options: AnalysisOptions | None = None, *, slots: Slots | None = None, wide_fits: bool = True
                     ) -> tuple[dict[tuple[int, int], Term], list[str]]:
    """A Term (without its parameter name) for every non-zero weight beta[a, b], and warnings.
    With `slots`, the weights are searched in the slot geometry and written in the named
    constants (searched in those when the slot geometry cannot be re-drawn). `options`: the
    engine, sin/cos factors, sums and re-draws of the analysis (default AnalysisOptions()).
    wide_fits: draw every re-drawn geometry wide (see Geometry.redraw), off for closed loops."""
    options = AnalysisOptions() if options is None else options
    if slots is not None:
        pool = RedrawnWeights(slots.geometry, slots.beta_at, rng, wide=wide_fits)
        if len(pool.take(options.redraws)) == options.redraws:
            terms, warnings = _search(weights, slots, pool, options, wide_fits)
            terms = _in_named_constants(terms, weights, slots.substitution, named, rng, options.redraws)
            terms = exact_at_nominal(terms, weights.beta, named.geometry.values)
            return terms, warnings + _vanishing_note(terms, weights.nonzero)
    pool = RedrawnWeights(named.geometry, named.beta_at, rng, wide=wide_fits)
    terms, warnings = _search(weights, named, pool, options, wide_fits)
    terms = exact_at_nominal(terms, weights.beta, named.geometry.values)
    return terms, warnings + _vanishing_note(terms, weights.nonzero)


def exact_at_nominal(terms: dict[tuple[int, int], Term], beta: np.ndarray, values: dict[str, float]
                     ) -> dict[tuple[int, int], Term]:
    """The terms, each expression that misses its numeric weight at the file's values by more
    than NOMINAL_EXACT made numeric again. Verification at re-drawn geometries holds to
    MATCH_TOL (1e-6); the numeric weights at the file's values hold to 1e-12, and an expression
    with a small rational where the file has a number 1e-7 from it (cot^2 of a CAD axis 4e-7
    off 45 degrees: 1.0000011) passes the first and not the second. The miss is relative to
    the sum of the sizes of the expression's terms there (a weight that nearly cancels,
    `L6 - 0.999998731728*L7` of two lengths nearly equal, is as exact as its 12-digit
    coefficients make its terms), or to 1e-6 of the parameter's largest weight."""
    names = list(values)
    symbols = set(map(sp.Symbol, names))
    distinct = [e for e in dict.fromkeys(t.weight for t in terms.values() if t.status is not Status.NUMERIC)
                if e.free_symbols <= symbols]  # weights alike share one expression: evaluated once
    if not distinct:
        return terms
    terms_of = {e: sp.Add.make_args(e) for e in distinct}
    parts = list(dict.fromkeys(p for e in distinct for p in terms_of[e]))
    at = numeric_function([sp.Symbol(n) for n in names], parts)
    part_value = dict(zip(parts, np.asarray(at(*(values[n] for n in names)), dtype=float).reshape(-1), strict=True))
    value_of = {e: sum(part_value[p] for p in terms_of[e]) for e in distinct}
    size_of = {e: sum(abs(part_value[p]) for p in terms_of[e]) for e in distinct}
    scale = np.maximum(1.0, np.abs(beta).max(axis=1))
    out = dict(terms)
    for ab, t in terms.items():
        if t.status is Status.NUMERIC or t.weight not in value_of:
            continue
        miss = abs(value_of[t.weight] - beta[ab]) / max(size_of[t.weight], abs(beta[ab]), 1e-6 * scale[ab[0]])
        if not miss <= NOMINAL_EXACT:
            out[ab] = _numeric(t.value, t.dimension, list(t.rejected) + [
                f"{t.weight} misses the weight by {miss:.1e} at the file's values: a number of the file near a "
                "rational taken for it"])
    return out


def vanishing_at_nominal_only(nonzero: np.ndarray, redrawn: list[tuple[dict, np.ndarray]]) -> np.ndarray:
    """The mask of the weights zero at the nominal geometry (not `nonzero`) that are not zero
    at some re-drawn geometry (`redrawn`: (geometry, beta there)): above 1e-6 of the largest
    weight there, the standard below which a re-drawn weight counts as zero."""
    size = np.abs(np.array([B for _, B in redrawn])).max(axis=0) if redrawn else np.zeros_like(nonzero, float)
    return ~nonzero & (size > 1e-6 * size.max(initial=1e-300))


def _vanishing_note(terms: dict[tuple[int, int], Term], nonzero: np.ndarray) -> list[str]:
    """What to say of the weights that vanish at the nominal geometry only (the terms of no
    `nonzero` weight): nothing where each is verified as an expression (x5**2 - x4**2 of two
    lengths equal there), else that those stay numeric because the nominal geometry is special."""
    left = sum(not nonzero[ab] and t.status is not Status.VERIFIED for ab, t in terms.items())
    if not left:
        return []
    return [f"{left} weights that vanish at the nominal geometry do not vanish at a re-drawn one and fit no "
            "expression: the nominal geometry is special; give the file generic values"]


def _search(weights: NumericWeights, space: Space, pool: RedrawnWeights, options: AnalysisOptions, wide_fits: bool
            ) -> tuple[dict[tuple[int, int], Term], list[str]]:
    """Monomials first, then the structured fit, in one geometry; the weights alike share
    their lead's search (group_alike)."""
    search = _WeightSearch(weights, space, pool, options, wide_fits)
    pairs = zip(*np.nonzero(weights.nonzero), strict=True)
    alike = group_alike(pairs, weights.beta, weights.dimensions, search.checks, space.path) \
        if search.checks or not space.geometry.values else {ab: [] for ab in pairs}
    search.search_leads(alike)
    search.search_moved()
    search.fit_left()
    search.search_later()
    for lead, others in alike.items():
        search.terms.update({ab: alike_term(search.terms[lead], float(weights.beta[ab])) for ab in others})
    return search.terms, search.warnings


@dataclass
class _Unmatched:
    """A weight no monomial matched: searched at `geometry` where it is `value`, and checked at
    `extra` (the nominal geometry, when it was searched at a re-drawn one)."""

    ab: tuple[int, int]
    geometry: Geometry
    value: float
    extra: list[tuple[dict, float]]
    targets: list[tuple[dict, float]]  # every re-drawn geometry of the checks, with the weight there


class _WeightSearch:
    """The search of one split's weights in one geometry, in the order of _search; `terms`
    is what it found so far, `warnings` what it has to say about the geometry."""

    def __init__(self, weights: NumericWeights, space: Space, pool: RedrawnWeights, options: AnalysisOptions,
                 wide_fits: bool):
        self.weights, self.space, self.pool, self.wide_fits = weights, space, pool, wide_fits
        self.settings = SearchSettings(engine=options.engine, alpha_factors=options.alpha_factors)
        self.sums = options.sums
        geometry, beta = space.geometry, weights.beta
        self.checks = pool.take(options.redraws)
        self.warnings = []
        if geometry.values and len(self.checks) < options.redraws:
            self.warnings.append(f"only {len(self.checks)} of {options.redraws} re-drawn geometries could be "
                                 "evaluated: " + "; ".join(sorted(set(pool.failures))[:3]))
        redrawn_size = np.abs(np.array([B for _, B in self.checks])).max(axis=0) if self.checks \
            else np.zeros_like(beta)
        self.moved = vanishing_at_nominal_only(weights.nonzero, self.checks)
        self.size = np.maximum(np.abs(beta), redrawn_size)  # below it a value counts as zero
        self.status = Status.VERIFIED if self.checks or not geometry.values else Status.NOMINAL_ONLY
        self.terms: dict[tuple[int, int], Term] = {}
        self.left: list[_Unmatched] = []
        self.relevance = Relevance(geometry, pool, space.beta_at)
        self.open_fits = options.sums and bool(self.checks) and wide_fits and space.path is not None
        self.later: dict[tuple[int, int], tuple] = {}  # weights searched past their path after the fits

    def monomial(self, ab: tuple[int, int], value: float, targets: list[tuple[dict, float]], at: Geometry,
                 parts: tuple[str, ...] = SEARCH_PARTS) -> tuple[sp.Expr | None, list[str]]:
        """resolve_monomial of one weight; with the open fits to come, a search past its path
        that would build a large table waits for them (they find the sums at a few solves each;
        what they leave is then searched there)."""
        dimension = self.weights.dimensions[ab]
        large = large_table_beyond_path(at, dimension, self.settings.alpha_factors)
        if parts == SEARCH_PARTS and self.open_fits and large:
            parts, self.later[ab] = ("path",), (value, targets, at)
        path = set().union(*self.space.path(*ab)) if self.space.path is not None else None
        return resolve_monomial(WeightToMatch(value, dimension, targets, self.size[ab]), at, self.settings,
                                SearchedSets(path, self.relevance.of(ab), parts))

    def found(self, ab: tuple[int, int], expr: sp.Expr | None, value: float, rejected: list[str]) -> None:
        """The term of a weight its monomial search gave (numeric where it gave none)."""
        dimension = self.weights.dimensions[ab]
        self.terms[ab] = Term("", expr, value, dimension, self.status, rejected) if expr is not None \
            else _numeric(self.weights.beta[ab], dimension, rejected)

    def search_leads(self, leads: Iterable[tuple[int, int]]) -> None:
        """The monomial search of each lead weight at the geometry searched."""
        beta, geometry = self.weights.beta, self.space.geometry
        for a, b in leads:
            targets = [(g, B[a, b]) for g, B in self.checks]
            expr, rejected = self.monomial((a, b), beta[a, b], targets, geometry)
            self.found((a, b), expr, beta[a, b], rejected)
            if expr is None:
                self.left.append(_Unmatched((a, b), geometry, beta[a, b], [], targets))

    def search_moved(self) -> None:
        """The weights zero at the nominal geometry only, searched at the first re-drawn one."""
        if len(self.checks) < 2:
            return
        beta, geometry = self.weights.beta, self.space.geometry
        (g1, B1), rest = self.checks[0], self.checks[1:]
        shifted = geometry.at(g1)
        for a, b in zip(*np.nonzero(self.moved), strict=True):
            targets = [(g, B[a, b]) for g, B in rest] + [(geometry.values, beta[a, b])]
            expr, rejected = self.monomial((a, b), B1[a, b], targets, shifted)
            self.found((a, b), expr, float(beta[a, b]), rejected)
            if expr is None:
                self.left.append(_Unmatched((a, b), shifted, B1[a, b], [(geometry.values, beta[a, b])],
                                            [(g1, B1[a, b])] + targets))

    def fit_left(self) -> None:
        """The structured fit of the weights no monomial matched: the separated fits of open
        chains where each weight has a path, the rational path otherwise."""
        left = [w for w in self.left if self.weights.dimensions[w.ab] is not None]
        if not (self.sums and self.checks and left):
            return
        open_chain = self.wide_fits and self.space.path is not None
        fits = _OpenFits(self).fitted(left) if open_chain else _fit_rational(left, self)
        for ab, (expr, why) in fits.items():
            t = self.terms[ab]
            self.terms[ab] = Term("", expr, t.value, t.dimension, Status.VERIFIED, t.rejected) if expr is not None \
                else _numeric(t.value, t.dimension, list(t.rejected) + [why])

    def search_later(self) -> None:
        """The searches past their paths that waited for the fits, of the weights they left."""
        for ab, (value, targets, at) in self.later.items():
            if self.terms[ab].status is Status.NUMERIC:
                expr, rejected = self.monomial(ab, value, targets, at, ("past",))
                t = self.terms[ab]
                if expr is not None:
                    self.terms[ab] = Term("", expr, t.value, t.dimension, self.status, list(t.rejected) + rejected)


def alike_term(lead: Term, value: float) -> Term:
    """The lead's term for a weight alike it, with its own value (its own number, if numeric)."""
    if lead.status is Status.NUMERIC:
        return _numeric(value, lead.dimension, lead.rejected)
    return Term(lead.parameter, lead.weight, value, lead.dimension, lead.status, lead.rejected)  # not replace(): slower


def group_alike(pairs: Iterable[tuple[int, int]], beta: np.ndarray, dimensions: np.ndarray,
                checks: list[tuple[dict, np.ndarray]], path: Callable[[int, int], list[set[str]]] | None
                ) -> dict[tuple, list[tuple]]:
    """The weights (a, b) of `pairs` grouped by their values (10 digits) at the nominal
    geometry and at every re-drawn one (`checks`: (geometry, beta there)), and their
    dimension: each group's lead (the one of the shortest path) is searched for all, since an
    expression that matches it at those geometries matches the others there, the standard of
    any check. On a chain the masses beyond a body regroup with one weight: most weights of a
    long chain are alike. Returns lead -> the others of its group."""
    groups: dict[tuple, list[tuple]] = defaultdict(list)
    pairs = list(pairs)
    a, b = np.array(pairs, dtype=np.int64).reshape(-1, 2).T
    values = np.column_stack([beta[a, b]] + [B[a, b] for _, B in checks]).tolist()  # a row a weight, as floats
    for ab, dimension, row in zip(pairs, dimensions[a, b].tolist(), values, strict=True):
        groups[(dimension,) + tuple(float(f"{v:.10g}") for v in row)].append(ab)
    out = {}
    for members in groups.values():
        lead = min(members, key=lambda ab: len(path(*ab))) if path is not None else members[0]
        out[lead] = [ab for ab in members if ab != lead]
    return out


class Relevance:
    """The constants each weight changes with, found by moving each constant alone around the
    first re-drawn geometry (relevant_constants: no length is tiny there), each constant once
    for a whole search, when first asked (one re-drawn W each). Asked for some `columns` of
    beta (the weights the fits left), only those are solved at each moved geometry; a mask is
    read only at the columns it was found for (`covered`), and found again for others."""

    def __init__(self, geometry: Geometry, pool: RedrawnWeights, beta_at: Callable[[dict], np.ndarray]):
        self.geometry, self.pool, self.beta_at = geometry, pool, beta_at
        self.known: dict[str, np.ndarray] = {}
        self.covered: dict[str, set[int] | None] = {}  # the columns of each known mask (None: all)

    def probe(self, names: set[str], columns: list[int] | None = None) -> dict[str, np.ndarray]:
        """For each constant of `names`, the mask of the weights it moves, exact at `columns`
        (default all; those not probed yet, or not at those columns, are moved now; none
        without a re-drawn geometry: the checks' geometries, none drawn for this)."""
        missing = {n for n in names if not self._covers(n, columns)}
        if missing and self.pool.points:
            g1, B1 = self.pool.points[0]
            found = relevant_constants(self.geometry.at(g1), B1, of_columns(self.beta_at, columns), missing)
            for n, mask in found.items():
                if columns is None or n not in self.known:
                    self.known[n], self.covered[n] = mask, None if columns is None else set(columns)
                else:
                    self.known[n][:, columns] = mask[:, columns]
                    self.covered[n] = None if self.covered[n] is None else self.covered[n] | set(columns)
        return {n: self.known[n] for n in names if n in self.known}

    def moved_together(self, names: set[str], columns: list[int] | None = None) -> np.ndarray:
        """The mask of the weights that moving the constants `names` together moves (one W),
        exact at `columns` (default all)."""
        g1, B1 = self.pool.points[0]
        return moved_by(self.geometry.at(g1), B1, of_columns(self.beta_at, columns), names)

    def of(self, ab: tuple[int, int]) -> Callable[[], set[str] | None]:
        """For one weight, what resolve_monomial asks: the names of the constants it changes with
        (None: not known, when there are more than RELEVANCE_BUDGET constants or no re-drawn geometry;
        probed at every column unless the fits' probes hold the weight's column already)."""
        def names() -> set[str] | None:
            every = set(self.geometry.values)
            if len(every) > RELEVANCE_BUDGET or not self.pool.points:
                return None
            column = [ab[1]]
            held = all(self._covers(n, column) for n in every)
            return {n for n, mask in self.probe(every, column if held else None).items() if mask[ab]}
        return names

    def _covers(self, name: str, columns: list[int] | None) -> bool:
        if name not in self.known:
            return False
        covered = self.covered[name]
        return covered is None or (columns is not None and set(columns) <= covered)


class _OpenFits:
    """The separated fits of the weights an open chain's monomial search left, in turn:
    grouped by dimension and path; a weight of a long path they leave is fitted over the
    END_ROWS rows at either end of its path (what the regrouping carries down a chain arrives
    with weight 1, as the masses summed into MR_j, so a weight sees the rows next to its
    bodies), which is verified like any fit at geometries where every constant moves; the
    weights still left are tried once more over the constants that move them, found by
    moving each alone: those of their paths, then, when they are few, the others for the
    weights that moving those together moves (an unusual split draws on rows beyond the path);
    last, one larger solve over those constants. Where weights may be quotients, they are first
    tried as polynomials over a denominator shared by the weights of one parameter
    (fit_over_divisors). A weight whose angle coefficients failed is not fitted again over the
    same angles (the coefficients are the same whatever the lengths fitted over: the same
    search), nor over fewer where every search was made in full."""

    def __init__(self, search: _WeightSearch):
        self.space, self.engine, self.relevance = search.space, search.settings.engine, search.relevance
        self.dimensions, self.size = search.weights.dimensions, search.size
        geometry = self.space.geometry
        self.angle_names = list(geometry.angles)
        self.pools = FitPools(geometry, self.space.beta_at, search.pool.rng, self.moving_angles,
                              [w.ab for w in search.left])
        self.failed: dict[tuple[int, int], list[AngleFailure]] = defaultdict(list)
        self.out: dict[tuple[int, int], tuple[sp.Expr | None, str]] = {}
        self.relevant: dict[str, np.ndarray] = {}  # the masks of the constants moved alone so far
        self.columns = sorted({w.ab[1] for w in search.left})  # of beta: those of the weights fitted here

    def fitted(self, left: list[_Unmatched]) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
        """(expression, 'verified') or (None, why) for each weight of `left`."""
        items = [self.item(w, self.space.path(*w.ab)) for w in left]
        self.out = self.fit_anew(items)
        if self.space.quotients:
            self.out.update(fit_over_divisors([it for it in items if self.out[it.ab][0] is None], self.pools,
                                              self.engine))
        again = self.over_end_rows(self.left_open(left))
        self.over_moving_constants(again)
        if self.relevant:
            self.over_many_moving_lengths(left)
        return self.out

    def moving_angles(self, ab: tuple[int, int], angles: list[int]) -> list[int]:
        """The angles of the list (into geometry.angles) that move the weight (relevance probe)."""
        masks = self.relevance.probe({self.angle_names[k] for k in angles}, self.columns)
        return [k for k in angles if self.angle_names[k] not in masks or masks[self.angle_names[k]][ab]]

    def item(self, w: _Unmatched, rows: list[set[str]]) -> Unresolved:
        """The weight to fit over the constants of `rows`."""
        geometry = self.space.geometry
        names = set().union(*rows)
        length_rows = [[k for k, n in enumerate(geometry.lengths) if n in r] for r in rows]
        return Unresolved(w.ab, int(self.dimensions[w.ab]), [k for k, n in enumerate(geometry.lengths) if n in names],
                          [k for k, n in enumerate(geometry.angles) if n in names], float(self.size[w.ab]),
                          w.targets + [(w.geometry.values, w.value)] + w.extra, [r for r in length_rows if r])

    def moving(self, w: _Unmatched) -> Unresolved:
        """The item over the constants found so far to move the weight, one row."""
        return self.item(w, [{n for n, mask in self.relevant.items() if mask[w.ab]}])

    def fit_anew(self, its: list[Unresolved], most: int = MAX_LENGTH_BASIS) -> dict[tuple[int, int], tuple]:
        """fit_separated of the items that do not ask again what their weight's angle
        coefficients failed on (AngleFailure.answers); the failures are kept."""
        new = [it for it in its if not any(f.answers(it.angles) for f in self.failed[it.ab])]
        found: dict[tuple[int, int], AngleFailure] = {}
        fits = fit_separated(new, self.pools, self.engine, found, most)
        for ab, failure in found.items():
            self.failed[ab].append(failure)
        return fits

    def keep_found(self, fits: dict[tuple[int, int], tuple]) -> None:
        """The fits that found an expression, kept (a failure does not replace an earlier reason)."""
        self.out.update({ab: fit for ab, fit in fits.items() if fit[0] is not None})

    def left_open(self, weights: list[_Unmatched]) -> list[_Unmatched]:
        """The weights not fitted yet that some fit may still find."""
        return [w for w in weights if self.out[w.ab][0] is None]

    def over_end_rows(self, again: list[_Unmatched]) -> list[_Unmatched]:
        """The weights of long paths fitted over the END_ROWS rows at either end; those left."""
        path = self.space.path
        for end in (slice(None, END_ROWS), slice(-END_ROWS, None)):
            long = [w for w in again if len(path(*w.ab)) > END_ROWS]
            if not long:
                break
            self.keep_found(self.fit_anew([self.item(w, path(*w.ab)[end]) for w in long]))
            again = self.left_open(again)
        return again

    def over_moving_constants(self, again: list[_Unmatched]) -> None:
        """The weights left fitted over the constants found to move them alone: those of their
        paths first (a few of many), then the others, within RELEVANCE_BUDGET constants."""
        on_paths = set().union(*(set().union(*self.space.path(*w.ab)) for w in again))
        for names in (on_paths, set(self.space.geometry.values) - on_paths):
            if not names:  # paths of bare numbers: the constants beyond them are still probed
                continue
            if not again or len(self.relevant) + len(names) > RELEVANCE_BUDGET:
                break
            if self.relevant and not names <= set(self.relevance.known):  # beyond the paths: only for the
                beyond = self.relevance.moved_together(names, self.columns)  # weights those, moved together, move
                again = [w for w in again if beyond[w.ab]]
                if not again:
                    break
            self.relevant.update(self.relevance.probe(names, self.columns))
            items = [self.moving(w) for w in again]
            self.keep_found(self.fit_anew(items))
            if self.space.quotients:
                self.keep_found(fit_over_divisors([it for it in items if self.out[it.ab][0] is None], self.pools,
                                                  self.engine))
            again = self.left_open(again)

    def over_many_moving_lengths(self, left: list[_Unmatched]) -> None:
        """The last try: one larger solve, for the weights whose moving lengths are too many for one."""
        n_l = len(self.space.geometry.lengths)
        over = [it for it in map(self.moving, self.left_open(left))
                if it.dimension >= 0 and not length_bases(it, n_l) and length_bases(it, n_l, MAX_RELEVANT_BASIS)]
        self.keep_found(self.fit_anew(over, MAX_RELEVANT_BASIS))


def _fit_rational(left: list[_Unmatched], search: _WeightSearch) -> dict[tuple[int, int], tuple[sp.Expr | None, str]]:
    """The rational path, weight by weight (closed loops, and weights with no tree path such
    as the entries of an equivalence matrix), its relevant constants found around the geometry
    each weight was searched at (around the first re-drawn one when the geometries are drawn
    wide: no length is tiny there)."""
    space, pool, around_first = search.space, search.pool, search.wide_fits
    relevant: dict[int, dict] = {}
    out = {}
    for w in left:
        if id(w.geometry) not in relevant:
            if around_first and w.geometry is space.geometry:
                g1, B1 = pool.points[0]
                relevant[id(w.geometry)] = relevant_constants(space.geometry.at(g1), B1, space.beta_at)
            else:
                at = w.geometry.values
                relevant[id(w.geometry)] = relevant_constants(w.geometry, space.beta_at(at), space.beta_at)
        weight = RationalWeight(w.ab, w.value, int(search.weights.dimensions[w.ab]), w.extra, float(search.size[w.ab]))
        out[w.ab] = fit_rational(weight, relevant[id(w.geometry)], w.geometry, pool)
    return out


# ---------------------------------------------------------------- back to the named constants
def _in_named_constants(terms: dict[tuple[int, int], Term], weights: NumericWeights, substitution: dict,
                        named: Space, rng: np.random.Generator, redraws: int) -> dict[tuple[int, int], Term]:
    """Each weight found in the slot geometry, written in the named constants and checked at
    re-drawn geometries of those (and at the nominal one); one that differs stays numeric.
    A weight that moved with a slot alone and is 0 in the named constants (a slot angle at
    a quarter-turn: cos(2*yaw) at yaw = -pi/4), where the weights of the named constants say
    it is zero at every geometry, is no term, as any weight zero there."""
    pool = RedrawnWeights(named.geometry, named.beta_at, rng, wide=True)
    checks = [(named.geometry.values, weights.beta)] + pool.take(redraws)
    rewritten: dict[sp.Expr, sp.Expr] = {}  # weights alike share one expression: written and evaluated once
    for t in terms.values():
        if t.status is not Status.NUMERIC and t.weight not in rewritten:
            rewritten[t.weight] = written(t.weight.xreplace(substitution))
    found = {ab: rewritten[t.weight] for ab, t in terms.items() if t.status is not Status.NUMERIC}
    moved = vanishing_at_nominal_only(weights.nonzero, checks[1:])
    zero = {ab for ab, e in found.items() if e == 0 and not weights.nonzero[ab] and not moved[ab]}
    if zero and len(checks) > 1:
        terms = {ab: t for ab, t in terms.items() if ab not in zero}
        found = {ab: e for ab, e in found.items() if ab not in zero}
    symbols = [sp.Symbol(n) for n in named.geometry.values]
    keys, distinct = list(found), list(dict.fromkeys(rewritten.values()))
    f = numeric_function(symbols, distinct)
    position = {e: k for k, e in enumerate(distinct)}
    at = np.array([position[found[k]] for k in keys], dtype=int)
    values = [np.array(f(*(g[n] for n in named.geometry.values)), dtype=float).reshape(len(distinct))[at]
              for g, _ in checks]
    size = np.abs(np.array([B for _, B in checks])).max(axis=0)
    status = Status.VERIFIED if len(checks) > 1 or not named.geometry.values else Status.NOMINAL_ONLY
    out = dict(terms)
    for j, ab in enumerate(keys):
        t = terms[ab]
        bad = next((k for k, (v, (_, B)) in enumerate(zip(values, checks, strict=True))
                    if not agrees(v[j], B[ab], size[ab])), None)
        if bad is None:
            out[ab] = Term("", found[ab], t.value, t.dimension, status, t.rejected)
        else:
            where = "the nominal geometry" if bad == 0 else f"re-drawn geometry {bad} of the named constants"
            out[ab] = _numeric(t.value, t.dimension, list(t.rejected) + [f"{sp.sstr(found[ab])}: differs at {where}"])
    return out


def written(expr: sp.Expr) -> sp.Expr:
    """A weight for display: as substituted or expanded, whichever is shorter, with the exact
    decimals of the file (109/1000) written as decimals (0.109)."""
    forms = [expr, sp.expand(expr)]
    return _decimals(min(forms, key=sp.count_ops))


def _decimals(expr: sp.Expr) -> sp.Expr:
    """Rationals whose denominator is 2^i 5^j with j > 0 (decimals of the file and their
    products) as Floats of their exact digits; 1/2, 1/3, ... stay rationals."""
    swap = {}
    for r in expr.atoms(sp.Rational):
        q = int(r.q)
        twos = fives = 0
        while q % 2 == 0:
            q, twos = q // 2, twos + 1
        while q % 5 == 0:
            q, fives = q // 5, fives + 1
        if q == 1 and fives > 0:
            with localcontext() as ctx:
                ctx.prec = 60
                text = format(Decimal(int(r.p)) / Decimal(int(r.q)), "f")
            digits = len(text.replace("-", "").replace(".", "").lstrip("0"))
            swap[r] = sp.Float(text, max(digits, 15))  # full precision: printed inside a sum, its zeros go
    return expr.xreplace(swap)
