"""Monomial matching: the simplest monomial of the search (dimsym.symbolic.search) that matches a weight
at the nominal geometry and at every re-drawn one.

For a weight the search proposes the monomials that match its value at the nominal geometry
(over the constants of the weight's path first when it is short, then over all of them, or,
when the tables of all of them would be large, over those the weight changes with; also
divided by sqrt(3) or sqrt(2) where a bare angle of the file can make them; for few lengths
with two more length factors); a candidate is kept only if it also matches the weight
recomputed at the re-drawn geometries.
All candidates are tested there at once, as arrays; the simplest rejected ones are listed with
the reason, the others counted.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from ..numeric.geometry import MATCH_TOL, Geometry
from .algebra import Monomial, simplest_first, spread
from .search import (
    DEFAULT_LENGTH_FACTORS,
    DEFAULT_SEARCH,
    MAX_TABLE_ENTRIES,
    SMALL_TABLES,
    Candidates,
    SearchSettings,
    TableTooLarge,
    find_candidates,
    table_entries,
    table_halves,
)

REJECTS_LISTED = 8  # rejected candidates of a weight listed by name; the others are counted
REJECTS_COUNTED = 20_000  # up to this many (many equal lengths give millions a weight)
STRUCTURAL_FACTORS = (sp.Integer(1), sp.sqrt(3), sp.sqrt(2))  # tried in this order
FACTOR_VALUES = {f: float(f) for f in STRUCTURAL_FACTORS}  # their floats, taken once (a radical's costs 40 us)
PATH_LENGTHS = 16  # a weight's path is searched first when it has at most this many lengths
PATH_TABLE_ENTRIES = 200_000  # and its tables (built anew for each path) at most this many entries
FEW_LENGTHS = 8  # up to this many named lengths, a failed search is repeated with two more length factors
SEARCH_PARTS = ("path", "past")  # the sets of a weight's search: its path's constants, then past them

Indices = tuple[list[int], list[int]]  # (length, angle) indices of constants into Geometry.arrays


@dataclass(frozen=True)
class WeightToMatch:
    """A weight a monomial must match: its value at the geometry searched; its length
    dimension (negative: the monomial matches 1 / value; None: it has none, and no monomial
    is sought); the weights at the re-drawn geometries it must match too, (geometry, weight)
    each; and `scale`, the size below which a value counts as zero (a weight that vanishes at
    one of the geometries)."""

    value: float
    dimension: int | None
    targets: list[tuple[dict[str, float], float]]
    scale: float = 0.0

    @property
    def inverted(self) -> bool:
        """Whether the monomial matches 1 / value (a negative length dimension)."""
        return self.dimension is not None and self.dimension < 0

    @property
    def searched(self) -> float:
        """What the monomial equals at the geometry searched: the value, or its inverse."""
        return 1 / self.value if self.inverted else self.value


@dataclass(frozen=True)
class SearchedSets:
    """Which constants a weight's search covers, in turn. `within`: the constants of the
    weight's path, searched first (few constants: small tables, few coincidences), then past
    it all of them; `depends_on`, asked only when the tables of all of them would be large
    (large_beyond_path): the constants the weight changes with (None: not known), searched
    instead of all of them, and not at all when the path held them and its tables were
    searched whole (a monomial in a constant the weight does not change with cannot match at
    the re-drawn geometries). `parts`: the path, past it, or both in turn (a caller with
    something cheaper to try first asks for the two apart)."""

    within: set[str] | None = None
    depends_on: Callable[[], set[str] | None] | None = None
    parts: tuple[str, ...] = SEARCH_PARTS


PATH_THEN_ALL = SearchedSets()


def safe_value(m: Monomial, geometry: Geometry, values: dict[str, float]) -> float:
    """m at a geometry; nan where it is singular there (a negative power of a zero sine)."""
    try:
        return m.value(*geometry.arrays(values))
    except ZeroDivisionError:
        return math.nan


def tidy(expr: sp.Expr) -> sp.Expr:
    """Radicals from structural angles (sin(pi/12) = (sqrt(6) - sqrt(2))/4) collected into
    one simplified constant; in an evaluated expression, a rational one is left as it is
    (radsimp was a tenth of a long chain's monomial search)."""
    if not expr.free_symbols:
        return expr if expr.is_Rational else sp.radsimp(sp.expand(expr))
    constant, rest = expr.as_independent(*expr.free_symbols, as_Add=False)
    return expr if constant.is_Rational else sp.radsimp(sp.expand(constant)) * rest


def _monomial_weight(m: Monomial, geometry: Geometry, inverted: bool, factor: sp.Expr) -> sp.Expr:
    """The weight factor * m (or 1 / (factor * m) for an inverted dimension)."""
    expr = tidy(factor * m.to_sympy(*geometry.symbols))
    return 1 / expr if inverted else expr


def resolve_monomial(weight: WeightToMatch, geometry: Geometry, settings: SearchSettings = DEFAULT_SEARCH,
                     sets: SearchedSets = PATH_THEN_ALL) -> tuple[sp.Expr | None, list[str]]:
    """The simplest monomial that matches the weight at the geometry searched and at every
    re-drawn one (None if there is none), and the candidates rejected on the way. The
    engine and the sin/cos factors are those of `settings`; the length factors and the
    table sizes are chosen here, set by set."""
    rejected = _Rejected()
    if weight.dimension is None:
        return None, rejected.lines()
    dimension = abs(weight.dimension)
    path, past = _searched_sets(geometry, sets, dimension, settings.alpha_factors)
    in_turn = [(path, False)] if "path" in sets.parts and path is not None else []
    if "past" in sets.parts and not (path is not None and _contained(past, path) and
                                     _tabulated(path, dimension, settings.alpha_factors)):
        in_turn.append((past, True))
    for searched, whole in in_turn:
        kept = _first_in_set(weight, geometry, searched, whole, settings, rejected)
        if kept is not None:
            return kept, rejected.lines()
    return None, rejected.lines()


def _first_in_set(weight: WeightToMatch, geometry: Geometry, searched: Indices, whole: bool,
                  settings: SearchSettings, rejected: _Rejected) -> sp.Expr | None:
    """The simplest surviving monomial over one set of constants: at each number of length
    factors (_levels) and structural factor in turn, with tables of at most PATH_TABLE_ENTRIES
    (a path) or MAX_TABLE_ENTRIES (`whole`: all the constants, or those the weight depends
    on). A level whose tables are too large ends the set's search (so are the next ones'),
    said in `rejected` where the set is whole (a path too large is searched with the rest)."""
    limited = replace(settings, max_entries=MAX_TABLE_ENTRIES if whole else PATH_TABLE_ENTRIES)
    for length_factors in _levels(len(searched[0]), abs(weight.dimension)):
        level = replace(limited, length_factors=length_factors if searched[0] else None)
        for factor in structural_factors(geometry):  # sqrt(3) and sqrt(2) come from bare angles such as 2*pi/3
            try:
                kept = _first_surviving(weight, geometry, searched, level, factor, rejected)
            except TableTooLarge as too_large:
                if whole:
                    rejected.listed.append(f"not searched as a monomial: {too_large}")
                return None
            if kept is not None:
                return kept
    return None


def large_beyond_path(geometry: Geometry, dimension: int | None, alpha_factors: int) -> bool:
    """Whether matching over all the constants would be costly: both halves large (many
    entries matched into a large table; a chain without angles matches a few into any),
    though not too large to search: where depends_on is asked."""
    if dimension is None:
        return False
    every = geometry.searchable()
    small, large = sorted(table_halves(len(every[0]), len(every[1]), abs(dimension), alpha_factors))
    return small > SMALL_TABLES and PATH_TABLE_ENTRIES < large <= MAX_TABLE_ENTRIES


def large_table_beyond_path(geometry: Geometry, dimension: int | None, alpha_factors: int) -> bool:
    """Whether a search over all the constants would build a large half (though not too large
    to search), whatever the other: a table of every length of a 30-joint humanoid at d = 2
    has 2 M entries, built for a weight or two that a fit then finds."""
    if dimension is None:
        return False
    every = geometry.searchable()
    return PATH_TABLE_ENTRIES < max(table_halves(len(every[0]), len(every[1]), abs(dimension), alpha_factors)) \
        <= MAX_TABLE_ENTRIES


def _levels(n_lengths: int, dimension: int) -> list[int]:
    """The length factors a set is searched with, in turn."""
    levels = [DEFAULT_LENGTH_FACTORS[dimension]]
    if n_lengths <= FEW_LENGTHS:  # e.g. lr^2/lm^2 needs four length factors at m^0
        levels.append(levels[0] + 2)
    return levels


def _contained(inner: Indices, outer: Indices) -> bool:
    """Whether every constant of `inner` is in `outer`."""
    return set(inner[0]) <= set(outer[0]) and set(inner[1]) <= set(outer[1])


def _tabulated(searched: Indices, dimension: int, alpha_factors: int) -> bool:
    """Whether a path's search builds its tables at every level (none past PATH_TABLE_ENTRIES)."""
    li, ai = searched
    return all(table_entries(len(li), len(ai), dimension, alpha_factors, n) <= PATH_TABLE_ENTRIES
               for n in _levels(len(li), dimension))


def structural_factors(geometry: Geometry) -> list[sp.Expr]:
    """The structural factors tried, in the order of STRUCTURAL_FACTORS: 1 and the radicals
    the mechanism's bare angles can make."""
    return [f for f in STRUCTURAL_FACTORS if f == 1 or int(f**2) in geometry.radicals]


def _searched_sets(geometry: Geometry, sets: SearchedSets, dimension: int, alpha_factors: int
                   ) -> tuple[Indices | None, Indices]:
    """The (length, angle) indices searched in turn: those of the path when it holds few of
    the lengths (its tables are then small and built anew per path; None otherwise), then
    all of them, or only those the weight depends on when the tables of all of them would be
    large (and `depends_on` knows them: asked only where the search goes past the path)."""
    every = geometry.searchable()
    past = every
    if sets.depends_on is not None and "past" in sets.parts and large_beyond_path(geometry, dimension, alpha_factors):
        names = sets.depends_on()
        if names is not None:
            past = _named_among(geometry, every, names)
    if sets.within is None:
        return None, past
    li, ai = _named_among(geometry, every, sets.within)
    few = len(li) <= PATH_LENGTHS and (len(li), len(ai)) != (len(every[0]), len(every[1]))
    return ((li, ai) if few else None), past


def _named_among(geometry: Geometry, every: Indices, names: set[str]) -> Indices:
    """The indices of `every` that are constants in `names`, and every structural angle."""
    length_names, angle_names = list(geometry.lengths), list(geometry.angles)
    return ([k for k in every[0] if length_names[k] in names],
            [k for k in every[1] if k >= len(angle_names) or angle_names[k] in names])


class _Rejected:
    """The candidates a weight's search rejected: the simplest REJECTS_LISTED of them as text
    with the reason, the others counted (a symmetric robot has dozens of nominal coincidences
    a weight). A candidate met again at a later level of the search is not counted twice."""

    def __init__(self):
        self.listed: list[str] = []
        self.listed_keys: set[bytes] = set()
        self.rows: list[np.ndarray] = []  # the rejected candidates counted, as rows (factor, coefficient, exponents)
        self.uncounted = False  # more than REJECTS_COUNTED: the count is a lower bound

    def room(self) -> int:
        """How many more rejects are kept for the count."""
        return max(0, REJECTS_COUNTED - sum(len(r) for r in self.rows))

    def add(self, rows: np.ndarray, text: Callable[[int], str], total: int) -> None:
        """This batch's rejects, simplest first (`total` of them, the first len(rows) kept), and
        the line of each (built only when listed)."""
        self.uncounted |= total > len(rows)
        self.rows.append(rows)
        for i, row in enumerate(rows):
            if len(self.listed) >= REJECTS_LISTED:
                break
            key = row.tobytes()
            if key not in self.listed_keys:
                self.listed_keys.add(key)
                self.listed.append(text(i))

    def lines(self) -> list[str]:
        """The rejects listed, and a line counting the others (distinct ones only)."""
        rows = np.ascontiguousarray(np.concatenate(self.rows)) if self.rows else np.zeros((0, 1))
        keys = rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel()  # a row as bytes:
        more = np.unique(keys).size - len(self.listed_keys) if rows.size else 0  # faster than np.unique(axis=0)
        at_least = "at least " if self.uncounted else ""
        return self.listed + ([f"and {at_least}{more} more candidates that matched the nominal numbers only"]
                              if more else [])


def _first_surviving(weight: WeightToMatch, geometry: Geometry, searched: Indices, settings: SearchSettings,
                     factor: sp.Expr, rejected: _Rejected) -> sp.Expr | None:
    """The simplest nominal match (of weight / factor, over the constants `searched`) that
    also matches at every re-drawn geometry. Every nominal match is tested there at once, as
    arrays; objects are built only for the survivors and for the rejects that get listed."""
    lengths, angles = geometry.nominal
    li, ai = searched
    inverted, targets = weight.inverted, weight.targets
    found = find_candidates(weight.searched / FACTOR_VALUES[factor], abs(weight.dimension), lengths[li], angles[ai],
                            settings)
    first_bad, values = _first_disagreement(found, weight, geometry, searched, FACTOR_VALUES[factor])

    def full(i: int) -> Monomial:
        return found.monomial(i).widened(li, ai, len(lengths), len(angles))

    survivors = simplest_first(full(i) for i in np.flatnonzero(first_bad < 0))
    kept = _monomial_weight(survivors[0], geometry, inverted, factor) if survivors else None
    order = np.flatnonzero(first_bad >= 0)
    order = order[np.argsort(found.complexity()[order], kind="stable")]
    rows = _widened_rows(found, order[:rejected.room()], li, ai, len(lengths), len(angles),
                         STRUCTURAL_FACTORS.index(factor))

    def reject(i: int) -> str:
        k, at = order[i], first_bad[order[i]]
        return (f"{monomial_text(full(k), geometry, inverted, factor)}: differs at re-drawn geometry {at + 1}: "
                f"{values[at][k]:.6g} vs {targets[at][1]:.6g}")

    rejected.add(rows, reject, len(order))
    rejected.listed += [f"{monomial_text(m, geometry, inverted, factor)}: also matches at every re-drawn geometry; "
                        f"the simpler {sp.sstr(kept)} is kept" for m in survivors[1:REJECTS_LISTED + 1]]
    return kept


def _widened_rows(found: Candidates, order: np.ndarray, li, ai, n_lengths: int, n_angles: int, factor_index: int
                  ) -> np.ndarray:
    """The candidates in `order` as rows (factor, coefficient, exponents over every constant)."""
    q = len(ai)
    functions = found.functions[order]
    return np.hstack((np.full((len(order), 1), float(factor_index)), found.coefficients[order][:, None],
                      spread(found.lengths[order], li, n_lengths), spread(functions[:, :q], ai, n_angles),
                      spread(functions[:, q:], ai, n_angles)))


def _first_disagreement(found: Candidates, weight: WeightToMatch, geometry: Geometry, searched: Indices,
                        f: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """For every candidate (times f), the first re-drawn geometry where its weight differs
    from the target (-1: none), and the weights of all candidates at each re-drawn geometry."""
    li, ai = searched
    targets, inverted, scale = weight.targets, weight.inverted, weight.scale
    first_bad = np.full(len(found), -1)
    values = []
    for g, _ in targets:
        L, A = geometry.arrays(g)
        v = f * found.values_at(L[li], A[ai])
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(v != 0, 1 / v, np.nan) if inverted else v
        values.append(v)
    for k in reversed(range(len(targets))):
        t = targets[k][1]
        first_bad[~(np.abs(values[k] - t) <= MATCH_TOL * max(abs(t), scale))] = k
    return first_bad, values


def monomial_text(m: Monomial, geometry: Geometry, inverted: bool, factor: sp.Expr) -> str:
    """m as text in the style of sympy (D3*RL4**2*sin(a)), without building it in sympy."""
    lsyms, asyms = geometry.symbols
    parts = [(str(s), n) for s, n in zip(lsyms, m.lengths, strict=True) if n]
    parts += [(f"sin({a})", n) for a, n in zip(asyms, m.sines, strict=True) if n]
    parts += [(f"cos({a})", n) for a, n in zip(asyms, m.cosines, strict=True) if n]
    num = [t if n == 1 else f"{t}**{n}" for t, n in sorted(parts) if n > 0]
    den = [t if n == -1 else f"{t}**{-n}" for t, n in sorted(parts) if n < 0]
    c = m.coefficient
    head = ("-" if c < 0 else "") + ("" if abs(c) == 1 else f"{abs(c)}*") + ("" if factor == 1 else f"{factor}*")
    body = "*".join(num) or "1"
    text = head + body + ("/" + ("*".join(den) if len(den) == 1 else f"({'*'.join(den)})") if den else "")
    return f"1/({text})" if inverted else text
