"""Stage 7: numeric weights -> sympy weights, each checked at re-drawn geometries.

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
from dataclasses import dataclass, field, replace
from decimal import Decimal, localcontext
from typing import Callable

import numpy as np
import sympy as sp

from .fitting import (MAX_LENGTH_BASIS, MAX_RELEVANT_BASIS, AngleFailure, FitPools, Unresolved, fit_over_divisors,
                      fit_rational, fit_separated, length_bases, moved_by, relevant_constants)
from ..numeric.geometry import UNDRAWABLE, Geometry, RedrawnWeights, agrees  # noqa: F401 (Geometry, RedrawnWeights re-exported)
from .monomials import PARTS, large_beyond_path, resolve_monomial
from ..types import AnalysisOptions, Status, Term

ZERO_WEIGHT = 1e-9  # |beta_ij| * norm ratio below which a weight is structurally zero
END_ROWS = 4  # rows at each end of a long path a weight is fitted over before the relevance probe
RELEVANCE_BUDGET = 200  # constants moved one by one to find the ones a weight depends on (one re-drawn W each)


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


def _numeric(value: float, dimension, rejected=()) -> Term:
    return Term("", sp.Float(value, 12), float(value), dimension, Status.NUMERIC, list(rejected))


def symbolic_weights(beta: np.ndarray, nonzero: np.ndarray, dimensions: np.ndarray, named: Space,
                     rng: np.random.Generator, options: AnalysisOptions = AnalysisOptions(), *,
                     slots: Slots | None = None, wide_fits: bool = True
                     ) -> tuple[dict[tuple[int, int], Term], list[str]]:
    """A Term (without its parameter name) for every non-zero weight beta[a, b], and warnings.
    With `slots`, the weights are searched in the slot geometry and written in the named
    constants (searched in those when the slot geometry cannot be re-drawn). wide_fits: draw
    every re-drawn geometry wide (see Geometry.redraw), off for closed loops."""
    redraws, engine, alpha_factors, sums = options.redraws, options.engine, options.alpha_factors, options.sums
    if slots is not None:
        pool = RedrawnWeights(slots.geometry, slots.beta_at, rng, wide=wide_fits)
        if len(pool.take(redraws)) == redraws:
            terms, warnings = _search(beta, nonzero, dimensions, slots, pool, engine, alpha_factors, sums,
                                      wide_fits, redraws)
            return _in_named_constants(terms, beta, slots.substitution, named, rng, redraws), warnings
    pool = RedrawnWeights(named.geometry, named.beta_at, rng, wide=wide_fits)
    return _search(beta, nonzero, dimensions, named, pool, engine, alpha_factors, sums, wide_fits, redraws)


def _search(beta, nonzero, dimensions, space: Space, pool: RedrawnWeights, engine, alpha_factors, sums,
            wide_fits, redraws) -> tuple[dict[tuple[int, int], Term], list[str]]:
    """Monomials first, then the structured fit, in one geometry."""
    geometry = space.geometry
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
    size = np.maximum(np.abs(beta), redrawn_size)  # below it a value counts as zero
    status = Status.VERIFIED if checks or not geometry.values else Status.NOMINAL_ONLY
    terms: dict[tuple[int, int], Term] = {}
    left: list[_Left] = []
    relevance = Relevance(geometry, pool, space.beta_at)
    open_fits = sums and bool(checks) and wide_fits and space.path is not None
    later: dict[tuple[int, int], tuple] = {}  # weights searched past their path after the fits

    def monomial(ab, value, targets, at: Geometry, parts=PARTS) -> tuple[sp.Expr | None, list[str]]:
        """resolve_monomial of one weight; with the open fits to come, a search past its path
        that would be large waits for them (they find the sums at a few solves each; what is
        left of a robot of 68 lengths is then searched there)."""
        if parts == PARTS and open_fits and large_beyond_path(at, dimensions[ab], alpha_factors):
            parts, later[ab] = ("path",), (value, targets, at)
        path = set().union(*space.path(*ab)) if space.path is not None else None
        return resolve_monomial(value, dimensions[ab], targets, at, engine, alpha_factors, size[ab], path,
                                relevance.of(ab), parts)

    alike = _alike(zip(*np.nonzero(nonzero)), beta, dimensions, checks, space.path) \
        if checks or not geometry.values else {ab: [] for ab in zip(*np.nonzero(nonzero))}
    for a, b in alike:
        targets = [(g, B[a, b]) for g, B in checks]
        expr, rejected = monomial((a, b), beta[a, b], targets, geometry)
        terms[a, b] = Term("", expr, beta[a, b], dimensions[a, b], status, rejected) if expr is not None \
            else _numeric(beta[a, b], dimensions[a, b], rejected)
        if expr is None:
            left.append(_Left((a, b), geometry, beta[a, b], [], targets))
    if len(checks) >= 2:  # a weight zero at the nominal only: searched at the first re-drawn geometry
        (g1, B1), rest = checks[0], checks[1:]
        shifted = geometry.at(g1)
        for a, b in zip(*np.nonzero(moved)):
            targets = [(g, B[a, b]) for g, B in rest] + [(geometry.values, beta[a, b])]
            expr, rejected = monomial((a, b), B1[a, b], targets, shifted)
            terms[a, b] = Term("", expr, float(beta[a, b]), dimensions[a, b], status, rejected) \
                if expr is not None else _numeric(beta[a, b], dimensions[a, b], rejected)
            if expr is None:
                left.append(_Left((a, b), shifted, B1[a, b], [(geometry.values, beta[a, b])],
                                  [(g1, B1[a, b])] + targets))
    left = [w for w in left if dimensions[w.ab] is not None]
    if sums and checks and left:
        fits = (_fit_open(left, dimensions, size, space, pool, engine, relevance)
                if wide_fits and space.path is not None
                else _fit_rational(left, dimensions, size, space, pool, around_first=wide_fits))
        for ab, (expr, why) in fits.items():
            t = terms[ab]
            terms[ab] = Term("", expr, t.value, t.dimension, Status.VERIFIED, t.rejected) if expr is not None \
                else _numeric(t.value, t.dimension, list(t.rejected) + [why])
    for ab, (value, targets, at) in later.items():
        if terms[ab].status is Status.NUMERIC:
            expr, rejected = monomial(ab, value, targets, at, ("past",))
            t = terms[ab]
            if expr is not None:
                terms[ab] = Term("", expr, t.value, t.dimension, status, list(t.rejected) + rejected)
    for lead, others in alike.items():
        terms.update({ab: _alike_term(terms[lead], float(beta[ab])) for ab in others})
    return terms, warnings


def _alike_term(lead: Term, value: float) -> Term:
    """The lead's term for a weight alike it, with its own value (its own number, if numeric)."""
    if lead.status is Status.NUMERIC:
        return _numeric(value, lead.dimension, lead.rejected)
    return replace(lead, value=value)


def _alike(pairs, beta: np.ndarray, dimensions: np.ndarray, checks, path) -> dict[tuple, list[tuple]]:
    """The weights grouped by their values (10 digits) at the nominal geometry and at every
    re-drawn one, and their dimension: each group's lead (the one of the shortest path) is
    searched for all, since an expression that matches it at those geometries matches the
    others there, the standard of any check. On a chain the masses beyond a body regroup
    with one weight: the 5593 weights of a 48-joint chain are 406 functions."""
    groups: dict[tuple, list[tuple]] = defaultdict(list)
    for a, b in pairs:
        values = [beta[a, b]] + [B[a, b] for _, B in checks]
        groups[(dimensions[a, b],) + tuple(float(f"{v:.10g}") for v in values)].append((a, b))
    out = {}
    for members in groups.values():
        lead = min(members, key=lambda ab: len(path(*ab))) if path is not None else members[0]
        out[lead] = [ab for ab in members if ab != lead]
    return out


class Relevance:
    """The constants each weight changes with, found by moving each constant alone around the
    first re-drawn geometry (relevant_constants: no length is tiny there), each constant once
    for a whole search, when first asked (one re-drawn W each)."""

    def __init__(self, geometry: Geometry, pool: RedrawnWeights, beta_at: Callable[[dict], np.ndarray]):
        self.geometry, self.pool, self.beta_at = geometry, pool, beta_at
        self.known: dict[str, np.ndarray] = {}

    def probe(self, names: set[str]) -> dict[str, np.ndarray]:
        """For each constant of `names`, the mask of the weights it moves (those not probed yet
        are moved now; none without a re-drawn geometry: the checks' geometries, none drawn for this)."""
        missing = set(names) - set(self.known)
        if missing and self.pool.points:
            g1, B1 = self.pool.points[0]
            self.known.update(relevant_constants(self.geometry.at(g1), B1, self.beta_at, missing))
        return {n: self.known[n] for n in names if n in self.known}

    def moved_together(self, names: set[str]) -> np.ndarray:
        """The mask of the weights that moving the constants `names` together moves (one W)."""
        g1, B1 = self.pool.points[0]
        return moved_by(self.geometry.at(g1), B1, self.beta_at, names)

    def of(self, ab: tuple[int, int]) -> Callable[[], set[str] | None]:
        """For one weight, what resolve_monomial asks: the names of the constants it changes with
        (None: not known, when there are more than RELEVANCE_BUDGET constants or no re-drawn geometry)."""
        def names() -> set[str] | None:
            every = set(self.geometry.values)
            if len(every) > RELEVANCE_BUDGET or not self.pool.points:
                return None
            return {n for n, mask in self.probe(every).items() if mask[ab]}
        return names


@dataclass
class _Left:
    """A weight no monomial matched: searched at `geometry` where it is `value`, and checked at
    `extra` (the nominal geometry, when it was searched at a re-drawn one)."""

    ab: tuple[int, int]
    geometry: Geometry
    value: float
    extra: list[tuple[dict, float]]
    targets: list[tuple[dict, float]]  # every re-drawn geometry of the checks, with the weight there


def _fit_open(left: list[_Left], dimensions, size, space: Space, pool: RedrawnWeights, engine, relevance: Relevance):
    """The separated fit of every weight left, grouped by dimension and path; a weight of a
    long path it leaves is fitted over the END_ROWS rows at either end of its path (what the
    regrouping carries down a chain arrives with weight 1, as the masses summed into MR_j,
    so a weight sees the rows next to its bodies: on a 48-joint chain every one of 1763
    such weights did), which is verified like any fit at geometries where every constant
    moves; the weights still left are tried once more over the constants that move them,
    found by moving each alone: those of their paths, then, when they are few, the others
    for the weights that moving those together moves (an unusual split draws on rows beyond
    the path); where weights may be quotients, those are first tried as polynomials over a
    denominator shared by the weights of one parameter (fit_over_divisors). A weight whose
    angle coefficients failed is not fitted again over the same angles (the coefficients
    are the same whatever the lengths fitted over: the same search), nor over fewer where
    every search was made in full, nor at all once the failure is final (romeo: tilted joint
    axes put numbers of the file in its coefficients)."""
    geometry = space.geometry
    angle_names = list(geometry.angles)

    def moving_angles(ab: tuple[int, int], angles: list[int]) -> list[int]:
        """The angles of the list (into geometry.angles) that move the weight (relevance probe)."""
        masks = relevance.probe({angle_names[k] for k in angles})
        return [k for k in angles if angle_names[k] not in masks or masks[angle_names[k]][ab]]

    pools = FitPools(geometry, space.beta_at, pool.rng, moving_angles)

    def item(w: _Left, rows: list[set[str]]) -> Unresolved:
        names = set().union(*rows)
        length_rows = [[k for k, n in enumerate(geometry.lengths) if n in r] for r in rows]
        return Unresolved(w.ab, int(dimensions[w.ab]), [k for k, n in enumerate(geometry.lengths) if n in names],
                          [k for k, n in enumerate(geometry.angles) if n in names], float(size[w.ab]),
                          w.targets + [(w.geometry.values, w.value)] + w.extra, [r for r in length_rows if r])

    failed: dict[tuple[int, int], list[AngleFailure]] = defaultdict(list)

    def fit_anew(its: list[Unresolved], most: int = MAX_LENGTH_BASIS) -> dict[tuple[int, int], tuple]:
        """fit_separated of the items that do not ask again what their weight's angle
        coefficients failed on (AngleFailure.answers); the failures are kept."""
        new = [it for it in its if not any(f.answers(it.angles) for f in failed[it.ab])]
        found: dict[tuple[int, int], AngleFailure] = {}
        fits = fit_separated(new, geometry, space.beta_at, pool.rng, engine, pools, found, most)
        for ab, failure in found.items():
            failed[ab].append(failure)
        return fits

    def left_open(weights: list[_Left]) -> list[_Left]:
        """The weights not fitted yet that some fit may still find."""
        return [w for w in weights if out[w.ab][0] is None and not any(f.final for f in failed[w.ab])]

    items = [item(w, space.path(*w.ab)) for w in left]
    out = fit_anew(items)
    if space.quotients:
        out.update(fit_over_divisors([it for it in items if out[it.ab][0] is None], geometry, pools, engine))
    again = left_open(left)
    for end in (slice(None, END_ROWS), slice(-END_ROWS, None)):
        long = [w for w in again if len(space.path(*w.ab)) > END_ROWS]
        if not long:
            break
        fits = fit_anew([item(w, space.path(*w.ab)[end]) for w in long])
        out.update({ab: fit for ab, fit in fits.items() if fit[0] is not None})
        again = left_open(again)
    relevant: dict[str, np.ndarray] = {}

    def moving(w: _Left) -> Unresolved:
        """The item over the constants found so far to move the weight, one row."""
        return item(w, [{n for n, mask in relevant.items() if mask[w.ab]}])

    on_paths = set().union(*(set().union(*space.path(*w.ab)) for w in again))
    for names in (on_paths, set(geometry.values) - on_paths):  # the paths' constants first: a few of many
        if not names:  # paths of bare numbers: the constants beyond them are still probed
            continue
        if not again or len(relevant) + len(names) > RELEVANCE_BUDGET:
            break
        if relevant and not names <= set(relevance.known):  # beyond the paths: only for the weights
            beyond = relevance.moved_together(names)  # that those constants, moved together, move
            again = [w for w in again if beyond[w.ab]]
            if not again:
                break
        relevant.update(relevance.probe(names))
        second = fit_anew([moving(w) for w in again])
        out.update({ab: fit for ab, fit in second.items() if fit[0] is not None})
        again = left_open(again)
    if relevant:  # the last try: one larger solve, for the weights whose moving lengths are too many for one
        n_l = len(geometry.lengths)
        over = [it for it in map(moving, left_open(left))
                if it.dimension >= 0 and not length_bases(it, n_l) and length_bases(it, n_l, MAX_RELEVANT_BASIS)]
        last = fit_anew(over, MAX_RELEVANT_BASIS)
        out.update({ab: fit for ab, fit in last.items() if fit[0] is not None})
    return out


def _fit_rational(left: list[_Left], dimensions, size, space: Space, pool: RedrawnWeights, around_first: bool):
    """The rational path, weight by weight (closed loops, and weights with no tree path such
    as the entries of an equivalence matrix), its relevant constants found around the geometry
    each weight was searched at (around the first re-drawn one when `around_first`: no length
    is tiny there)."""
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
        out[w.ab] = fit_rational(w.value, int(dimensions[w.ab]), w.ab, relevant[id(w.geometry)], w.geometry, pool,
                                 extra_checks=w.extra, scale=float(size[w.ab]))
    return out


# ---------------------------------------------------------------- back to the named constants
def _in_named_constants(terms: dict[tuple[int, int], Term], beta: np.ndarray, substitution: dict,
                        named: Space, rng: np.random.Generator, redraws: int) -> dict[tuple[int, int], Term]:
    """Each weight found in the slot geometry, written in the named constants and checked at
    re-drawn geometries of those (and at the nominal one); one that differs stays numeric."""
    pool = RedrawnWeights(named.geometry, named.beta_at, rng, wide=True)
    checks = [(named.geometry.values, beta)] + pool.take(redraws)
    rewritten: dict[sp.Expr, sp.Expr] = {}  # weights alike share one expression: written and evaluated once
    for t in terms.values():
        if t.status is not Status.NUMERIC and t.weight not in rewritten:
            rewritten[t.weight] = written(t.weight.xreplace(substitution))
    found = {ab: rewritten[t.weight] for ab, t in terms.items() if t.status is not Status.NUMERIC}
    symbols = [sp.Symbol(n) for n in named.geometry.values]
    keys, distinct = list(found), list(dict.fromkeys(rewritten.values()))
    f = sp.lambdify(symbols, distinct, modules="numpy")
    position = {e: k for k, e in enumerate(distinct)}
    at = np.array([position[found[k]] for k in keys], dtype=int)
    values = [np.array(f(*(g[n] for n in named.geometry.values)), dtype=float).reshape(len(distinct))[at]
              for g, _ in checks]
    size = np.abs(np.array([B for _, B in checks])).max(axis=0)
    status = Status.VERIFIED if len(checks) > 1 or not named.geometry.values else Status.NOMINAL_ONLY
    out = dict(terms)
    for j, ab in enumerate(keys):
        t = terms[ab]
        bad = next((k for k, (v, (_, B)) in enumerate(zip(values, checks)) if not agrees(v[j], B[ab], size[ab])), None)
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
