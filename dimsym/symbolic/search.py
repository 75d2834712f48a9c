"""Symbolic search of one base-parameter weight (Iriarte, Ros, Mata 2009, Sec. 5).

A weight beta of length dimension d in {0, 1, 2} is matched against monomials

    c * prod_k lambda_k^n_k * prod_l sin(a_l)^s_l * cos(a_l)^t_l

with c a signed small rational.  Everything works on plain arrays.

Search space (the paper's, shared by both engines)
--------------------------------------------------
* alpha (Eq. 13b) = (1, sin a1, cos a1, ..., 1/sin a1, 1/cos a1, ...): all
  combinations with repetition of ``alpha_factors`` = Np entries (Eq. 14).
* lambda: all ordered tuples of ``length_factors`` = n lengths (Eq. 15); the first
  (n+d)/2 multiply and the last (n-d)/2 divide (Eq. 16).
* c: each positive coefficient; its sign is taken from the target.

After cancellation the reachable *canonical* monomials are exactly those with
lambda exponents e, sum(e) = d, |e|_1 <= n, and trigonometric exponents f,
|f|_1 <= Np (pad with the unit of alpha, or with lambda_k / lambda_k).  With no
lengths a dimensionless weight is searched over alpha alone (n is taken as 0).

Match criterion
---------------
A canonical monomial m matches when ``|m.value(...) - beta| <= rel_tol * |beta|``.
It is decided on the canonical monomial, never on a particular product order, so
that both engines return exactly the same set: each engine only proposes
candidates (with a slack far above rounding error) and the same final relative
comparison decides.

engine="enumerate" (the paper's method, the reference)
-------------------------------------------------------
A numba loop nest whose depth is a runtime parameter (odometers over the index
tuples, with prefix products so that advancing one loop costs one multiply):
every (alpha combination, lambda variation, coefficient) is compared with beta
(rel_tol + 1e-10); every hit is kept, then canonicalised, de-duplicated and
confirmed in numpy/Python.  Work per weight: C(4q+Np, Np) * N_lambda^n * N_c.

engine="indexed" (default: the recursive product search, met in the middle, numba)
-------------------------------------------------------------------------------
The product c * lambda-part * alpha-part is searched as two halves, each generated
once per geometry by a kernel and kept in a cache bounded in bytes, since the pipeline
searches many weights with the same geometry:

* L: every canonical lambda monomial (numerator multiset of size k+d, disjoint
  denominator multiset of size k, k <= (n-d)/2), each product advanced from the
  previous one by its first changed factor (prefix sums of logs), sorted by log|value|;
* A: every canonical alpha monomial (the Np-combinations without x and 1/x together)
  times every coefficient, generated the same way, sorted by log|value|.

For a weight, a third kernel takes each entry y of the smaller half and binary-searches
the window log|beta| - y + [log(1-rel_tol), log(1+rel_tol)] (+-1e-10) in the larger
one; every hit is then confirmed by the relative comparison above.  Work per weight:
min(|L|, |A|) * log(max(|L|, |A|)) plus the (few) hits.  The kernels are written twice,
with the same entries in the same order to the bit: in numpy (dimsym.symbolic.halves, what
"indexed" runs: search_indexed_numpy) and in numba (dimsym.symbolic.kernels:
search_indexed_numba, for the benchmark and the tests that compare the two). The numpy form
takes about the time of the numba one on romeo's searches, and never pays numba's import and
kernel loading (0.5-1 s a process) nor its compile on a fresh machine (about 5 s).

A search is asked with find_candidates (arrays) or find_monomials (Monomials, simplest first)
and a SearchSettings; Query is the checked form of one search that the engines take.

numba is imported when a numba kernel first runs (enumerate, search_indexed_numba), never by
importing this module nor by the default engine.
"""
from __future__ import annotations

import functools
import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..choices import ENGINES
from .algebra import Monomial, exponent_rows, power_products, simplest_first

DEFAULT_COEFFICIENTS: tuple[Fraction, ...] = tuple(
    Fraction(s) for s in ("1", "2", "3", "4", "1/2", "1/3", "1/4", "2/3", "3/2", "3/4", "4/3")
)
SMALL_TABLES = 5000  # a half up to this size is matched into any other at little cost (monomials.large_beyond_path)
MAX_TABLE_ENTRIES = 4_000_000  # a larger half (~160 MB of arrays; 95 lengths at d = 2 would be 14 M) is not built
MAX_MATCH_CELLS = 1_000_000  # nominal matches x constants tested at once (each at every re-drawn geometry)
DEFAULT_LENGTH_FACTORS = {0: 2, 1: 3, 2: 4}
# Candidate slack (relative, and absolute in log space): far above the rounding of
# products of a few factors (~1e-15), so no true match is lost before confirmation.
_SLACK = 1e-10


class TableTooLarge(ValueError):
    """The search would build a half larger than its cap, or match more than MAX_MATCH_CELLS."""


@dataclass(frozen=True)
class SearchSettings:
    """How a weight is searched: the engine and the limits of the search space.

    engine: one of choices.ENGINES; alpha_factors: the sin/cos factors of a monomial (Np);
    length_factors: its length factors (n; None: DEFAULT_LENGTH_FACTORS of the dimension);
    coefficients: the positive coefficients c (each also negated); rel_tol: the relative
    agreement of a match; max_entries: the largest half the indexed engine builds (a search
    that needs a larger one raises TableTooLarge). ValueError for an unknown engine or a
    negative alpha_factors or rel_tol.
    """

    engine: str = "indexed"
    alpha_factors: int = 4
    length_factors: int | None = None
    coefficients: Sequence[Fraction] = DEFAULT_COEFFICIENTS
    rel_tol: float = 1e-9
    max_entries: int = MAX_TABLE_ENTRIES

    def __post_init__(self):
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, not {self.engine!r}")
        if self.alpha_factors < 0 or self.rel_tol < 0:
            raise ValueError("alpha_factors and rel_tol must be non-negative")


DEFAULT_SEARCH = SearchSettings()


# ----------------------------------------------------------------- inputs

def _as_vector(x: np.ndarray, name: str) -> np.ndarray:
    v = np.ascontiguousarray(x, dtype=np.float64)
    if v.ndim != 1 or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a 1-D array of finite floats")
    return v


def _check_inputs(lengths: np.ndarray, angles: np.ndarray) -> None:
    if np.any(lengths == 0):
        raise ValueError("lengths must be non-zero")
    if np.any(np.sin(angles) == 0) or np.any(np.cos(angles) == 0):
        raise ValueError("angles must have non-zero sine and cosine")


def _coefficients(coefficients: Sequence[Fraction]) -> tuple[Fraction, ...]:
    """Positive coefficients as Fractions, duplicates removed (order kept); the default ones
    as they are (rebuilt, they cost more than the search of a small weight, and the tables
    cached under them would be matched element by element)."""
    if coefficients is DEFAULT_COEFFICIENTS:
        return DEFAULT_COEFFICIENTS
    out = tuple(dict.fromkeys(Fraction(c) for c in coefficients))
    if not out or any(c <= 0 for c in out):
        raise ValueError("coefficients must be a non-empty sequence of positive numbers")
    return out


def _length_factors(dimension: int, length_factors: int | None, n_lengths: int) -> int:
    n = DEFAULT_LENGTH_FACTORS[dimension] if length_factors is None else int(length_factors)
    if n < dimension or (n - dimension) % 2:
        raise ValueError(f"length_factors={n} must be >= {dimension} with the parity of the dimension")
    return n if n_lengths else 0


@dataclass(frozen=True, eq=False)
class Query:
    """One search with its inputs checked (Query.of): the target, its length dimension d, the
    lengths (N,) and angles (q,) searched over, and the search space: alpha_factors (Np),
    length_factors (n, 0 without lengths), the distinct positive coefficients and rel_tol."""

    target: float
    dimension: int
    lengths: np.ndarray
    angles: np.ndarray
    alpha_factors: int
    length_factors: int
    coefficients: tuple[Fraction, ...]
    rel_tol: float

    @classmethod
    def of(cls, target: float, dimension: int, lengths: np.ndarray, angles: np.ndarray,
           settings: SearchSettings = DEFAULT_SEARCH) -> Query:
        """The search of `target` with `settings`. ValueError for a dimension other than 0, 1
        or 2, lengths or angles that are no 1-D arrays of finite floats, a zero length, an angle
        of zero sine or cosine, coefficients that are not positive, or length_factors below
        the dimension or of the other parity."""
        if isinstance(dimension, bool) or dimension not in DEFAULT_LENGTH_FACTORS:
            raise ValueError(f"dimension must be 0, 1 or 2, not {dimension!r}")
        dimension = int(dimension)
        lengths, angles = _as_vector(lengths, "lengths"), _as_vector(angles, "angles")
        _check_inputs(lengths, angles)
        coefficients = _coefficients(settings.coefficients)
        n = _length_factors(dimension, settings.length_factors, lengths.size)
        return cls(float(target), dimension, lengths, angles, settings.alpha_factors, n, coefficients,
                   settings.rel_tol)

    @property
    def unmatchable(self) -> bool:
        """Whether no monomial can match: a zero or non-finite target, or lengths asked for and none given."""
        t = self.target
        return t == 0 or not math.isfinite(t) or (self.dimension > 0 and self.lengths.size == 0)

    def no_candidates(self) -> Candidates:
        """The empty result of this search."""
        return _no_candidates(self.lengths.size, self.angles.size, self.coefficients)

    def table_entries(self) -> int:
        """Entries of the larger half the indexed engine builds for this search."""
        return table_entries(self.lengths.size, self.angles.size, self.dimension, self.alpha_factors,
                             self.length_factors, len(self.coefficients))


def _alpha_vector(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """alpha of Eq. (13b) and its exponent matrix E (4q+1, 2q): columns sin_l, cos_l."""
    q = angles.size
    s, c = np.sin(angles), np.cos(angles)
    fun = np.empty(2 * q)
    fun[0::2], fun[1::2] = s, c
    alpha = np.concatenate(([1.0], fun, 1.0 / fun))
    E = np.zeros((4 * q + 1, 2 * q), dtype=np.int64)
    cols = np.array([k for k in range(q) for _ in (0, 1)], dtype=np.int64)
    cols[1::2] += q                                   # cos_l -> column q + l
    E[1 + np.arange(2 * q), cols] = 1
    E[1 + 2 * q + np.arange(2 * q), cols] = -1
    return alpha, E


def _function_values(angles: np.ndarray) -> np.ndarray:
    """(sin a_1..sin a_q, cos a_1..cos a_q): the columns of the trigonometric exponents."""
    return np.concatenate((np.sin(angles), np.cos(angles)))


# ------------------------------------------------------- canonical results

@dataclass(frozen=True)
class Candidates:
    """Distinct canonical monomials that match a target, as arrays, one row each: what
    find_monomials turns into Monomials, kept as arrays so that a caller can test all of
    them at other geometries at once and build objects only for the few it keeps."""

    coefficients: np.ndarray  # signed, float
    coefficient_index: np.ndarray  # into `coefs`
    lengths: np.ndarray  # (k, N) exponents
    functions: np.ndarray  # (k, 2q) exponents of sin a_1..sin a_q, cos a_1..cos a_q
    coefs: tuple[Fraction, ...]

    def __len__(self) -> int:
        return self.coefficients.size

    def values_at(self, lengths: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Every candidate's value at a geometry (inf or nan where one is singular there)."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            v = self.coefficients * power_products(np.asarray(lengths, float), self.lengths)
            return v * power_products(_function_values(np.asarray(angles, float)), self.functions)

    def complexity(self) -> np.ndarray:
        """Monomial.complexity of every candidate."""
        return (np.abs(self.lengths).sum(axis=1) + np.abs(self.functions).sum(axis=1)
                + (np.abs(self.coefficients) != 1))

    def simplest(self, limit: int | None = None) -> list[Monomial]:
        """The candidates as Monomials, simplest first (algebra.simplest_first); the first
        `limit` of them (all: None)."""
        return simplest_first(self.monomial(i) for i in range(len(self)))[:limit]

    def monomial(self, i: int) -> Monomial:
        """Candidate i as a Monomial."""
        q = self.functions.shape[1] // 2
        sign = -1 if self.coefficients[i] < 0 else 1
        row = self.functions[i].tolist()
        return Monomial(sign * self.coefs[int(self.coefficient_index[i])], tuple(self.lengths[i].tolist()),
                        tuple(row[:q]), tuple(row[q:]))


def _no_candidates(n_lengths: int, n_angles: int, coefs: tuple[Fraction, ...]) -> Candidates:
    return Candidates(np.zeros(0), np.zeros(0, np.int64), np.zeros((0, n_lengths), np.int64),
                      np.zeros((0, 2 * n_angles), np.int64), coefs)


def _confirmed(query: Query, coef_idx: np.ndarray, lam_exp: np.ndarray, fun_exp: np.ndarray) -> Candidates:
    """De-duplicate canonical candidates (coefficient index (k,), length exponents (k, N),
    trig exponents (k, 2q)), attach the sign and confirm each one."""
    target, lengths, angles, coefs = query.target, query.lengths, query.angles, query.coefficients
    n, q = lengths.size, angles.size
    rows = np.column_stack((coef_idx, lam_exp, fun_exp)).astype(np.int64).reshape(-1, 1 + n + 2 * q)
    if rows.shape[0] == 0:
        return _no_candidates(n, q, coefs)
    rows = np.unique(rows, axis=0)
    neg = np.concatenate((lengths < 0, _function_values(angles) < 0))
    odd = rows[:, 1:][:, neg].sum(axis=1) % 2 == 1
    sign = np.where(odd != (target < 0), -1.0, 1.0)
    c = sign * np.array([float(x) for x in coefs])[rows[:, 0]]
    found = Candidates(c, rows[:, 0], rows[:, 1:1 + n], rows[:, 1 + n:], coefs)
    ok = np.abs(found.values_at(lengths, angles) - target) <= query.rel_tol * abs(target)
    return Candidates(c[ok], rows[ok, 0], rows[ok, 1:1 + n], rows[ok, 1 + n:], coefs)


TABLE_CACHE_BYTES = 16 * 2**20  # half tables kept (60 lengths at d = 2: 26 MB in numpy); past it, built again
# (romeo's searches rebuild none more at 8 MiB, and thrash at 4: 4x the tables, 10 s more)


def _bounded_cache(function):
    """Memoise a table builder, least recently used first out once the tables kept exceed
    TABLE_CACHE_BYTES: the pipeline searches many weights over a few (sub)sets of the same
    constants, but tables range from bytes (a weight's path) to ~100 MB (every length)."""
    tables: OrderedDict = OrderedDict()  # key -> (arrays, bytes)
    kept = [0]

    @functools.wraps(function)
    def cached(*key):
        if key in tables:
            tables.move_to_end(key)
            return tables[key][0]
        value = function(*key)
        tables[key] = value, sum(a.nbytes for a in value)
        kept[0] += tables[key][1]
        while len(tables) > 1 and kept[0] > TABLE_CACHE_BYTES:
            kept[0] -= tables.popitem(last=False)[1][1]
        return value

    def cache_clear():
        tables.clear()
        kept[0] = 0

    cached.cache_clear = cache_clear
    return cached


# ------------------------------------------------ engine="enumerate" (numba)

def _kernels(form: str = "numba"):
    """The kernels of one form: dimsym.symbolic.kernels (numba, imported with it when a search
    first needs a kernel) or dimsym.symbolic.halves (the same functions in numpy)."""
    if form == "numpy":
        from . import halves
        return halves
    from . import kernels
    return kernels


def search_enumerate(query: Query) -> Candidates:
    """engine="enumerate": the paper's loop nest over every (alpha combination, lambda
    variation, coefficient), in numba; the matches confirmed."""
    lengths, angles, n_alpha, n = query.lengths, query.angles, query.alpha_factors, query.length_factors
    alpha, E = _alpha_vector(angles)
    n_num = (n + query.dimension) // 2
    cvals = np.array([float(c) for c in query.coefficients])
    cap = 4096
    while True:
        oa, ol = np.empty((cap, n_alpha), np.int64), np.empty((cap, n), np.int64)
        oc = np.empty(cap, np.int64)
        count = _kernels().enumerate_kernel(alpha, lengths, cvals, n_num, abs(query.target), query.rel_tol + _SLACK,
                                            (oa, ol, oc))
        if count <= cap:
            break
        _check_hits(count, n_alpha + n + 1)  # before the buffer for them is allocated
        cap = count
    oa, ol, oc = oa[:count], ol[:count], oc[:count]
    fun_exp = E[oa].sum(axis=1) if n_alpha else np.zeros((count, 2 * angles.size), np.int64)
    lam_exp = exponent_rows(ol[:, :n_num], ol[:, n_num:], lengths.size)
    return _confirmed(query, oc, lam_exp, fun_exp)


# ------------------------------------------------------ engine="indexed" (numba)

def table_entries(n_lengths: int, n_angles: int, dimension: int, alpha_factors: int, length_factors: int | None = None,
                  n_coefficients: int = len(DEFAULT_COEFFICIENTS)) -> int:
    """Entries of the larger half the indexed engine would build for a search (what
    max_entries bounds): a caller can tell a search's cost before asking for it."""
    return max(table_halves(n_lengths, n_angles, dimension, alpha_factors, length_factors, n_coefficients))


def table_halves(n_lengths: int, n_angles: int, dimension: int, alpha_factors: int, length_factors: int | None = None,
                 n_coefficients: int = len(DEFAULT_COEFFICIENTS)) -> tuple[int, int]:
    """Entries of the length half and of the angle half of a search (at most): the larger is
    built once and kept, each entry of the smaller is matched into it."""
    n = _length_factors(dimension, length_factors, n_lengths)
    return (_length_capacity(n_lengths, dimension, (n - dimension) // 2),
            _alpha_capacity(n_angles, alpha_factors) * n_coefficients)


def _length_capacity(N: int, d: int, m: int) -> int:
    """How many (numerator, denominator) multiset pairs length_half visits at most."""
    return sum(math.comb(N + k + d - 1, k + d) * math.comb(N + k - 1, k) if N else int(k + d == 0)
               for k in range(m + 1))


@_bounded_cache
def _length_half(lengths_bytes: bytes, d: int, n: int, form: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The lambda half, sorted by log|value|: (logs, numerators, denominators), from the kernel
    of `form`."""
    lengths = np.frombuffer(lengths_bytes, dtype=np.float64)
    m = (n - d) // 2
    logs, num, den = _kernels(form).length_half(np.log(np.abs(lengths)), d, m, _length_capacity(lengths.size, d, m))
    order = np.argsort(logs)  # the order of equal logs is no matter: every pair in a window is matched
    return logs[order], num[order], den[order]


def _alpha_capacity(n_angles: int, n_alpha: int) -> int:
    """Entries of an alpha half of n_angles angles within n_alpha factors at most, one coefficient."""
    return math.comb(4 * n_angles + n_alpha, n_alpha)


def _log_coefficients(coefs: tuple[Fraction, ...]) -> np.ndarray:
    return np.log(np.array([float(c) for c in coefs]))


@_bounded_cache
def _alpha_half(angles_bytes: bytes, n_alpha: int, coefs: tuple[Fraction, ...], form: str
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The alpha half x coefficients, sorted by log|value|: (logs, exponent rows, row of each
    entry, coefficient of each entry), from the kernel of `form`."""
    angles = np.frombuffer(angles_bytes, dtype=np.float64)
    log_functions = np.log(np.abs(_function_values(angles)))
    logs, exps, index = _kernels(form).alpha_half(log_functions, n_alpha, _log_coefficients(coefs),
                                                  _alpha_capacity(angles.size, n_alpha))
    order = np.argsort(logs)  # not stable, which is faster: every pair in a window is matched whatever its order
    return logs[order], exps, index[0][order], index[1][order]


def search_indexed_numba(query: Query) -> tuple[Candidates, dict[str, int]]:
    """Meet in the middle with the numba kernels; also returns the work done (half sizes, probes, hits)."""
    return _search_indexed(query, "numba")


def _search_indexed(query: Query, form: str) -> tuple[Candidates, dict[str, int]]:
    """Meet in the middle with the kernels of `form` (numba or numpy: the same matches); also
    returns the work done (half sizes, probes, hits).
    The coefficients join the smaller half: the alpha half where the lambda half is the larger,
    the lambda half where it has few entries, as in a weight's angle coefficients (no length:
    one entry), whose alpha half would otherwise hold every alpha monomial once a coefficient
    (many large tables to sort and copy)."""
    k = _kernels(form)
    d, n, n_alpha, coefs = query.dimension, query.length_factors, query.alpha_factors, query.coefficients
    lengths, angles = query.lengths, query.angles
    window, width = _log_window(query.target, query.rel_tol), lengths.size + 2 * angles.size
    l_logs, num, den = _length_half(lengths.tobytes(), d, n, form)
    if l_logs.size * len(coefs) <= _alpha_capacity(angles.size, n_alpha):
        a_logs, a_exp, a_row, _ = _alpha_half(angles.tobytes(), n_alpha, (Fraction(1),), form)
        with_c = (l_logs[:, None] + _log_coefficients(coefs)[None, :]).ravel()  # entry i * len(coefs) + c
        order = np.argsort(with_c, kind="stable")  # sorted, should _matched take it as the larger half
        lci, ai = _matched(with_c[order], a_logs, window, width, k.match_halves)
        li, coef_idx = np.divmod(order[lci], len(coefs))
    else:
        a_logs, a_exp, a_row, a_coef = _alpha_half(angles.tobytes(), n_alpha, coefs, form)
        li, ai = _matched(l_logs, a_logs, window, width, k.match_halves)
        coef_idx = a_coef[ai]
    lam_exp = k.length_exponents(num, den, li, lengths.size)
    found = _confirmed(query, coef_idx, lam_exp, a_exp[a_row[ai]])
    stats = {"length_table": l_logs.size, "alpha_table": a_logs.size,
             "probes": min(l_logs.size, a_logs.size), "hits": li.size}
    return found, stats


def _matched(l_logs: np.ndarray, a_logs: np.ndarray, window: tuple[float, float], width: int, match
             ) -> tuple[np.ndarray, np.ndarray]:
    """(length row, alpha row) of every pair whose log sum falls in `window`, each entry of the
    smaller half probing the larger with `match(big, small, lo, hi) -> (i_small, i_big)` (the
    kernel or its numpy form); refused before any pair is stored when they are too many."""
    lo, hi = window
    lengths_probe = l_logs.size <= a_logs.size
    small, big = (l_logs, a_logs) if lengths_probe else (a_logs, l_logs)
    _check_hits(_match_count(big, small, lo, hi), width)
    i_small, i_big = match(big, small, lo, hi)
    return (i_small, i_big) if lengths_probe else (i_big, i_small)


def _match_count(big: np.ndarray, small: np.ndarray, lo: float, hi: float) -> int:
    """How many pairs lo <= small[i] + big[j] <= hi there are (big sorted), without listing them."""
    starts = np.searchsorted(big, lo - small, side="left")
    ends = np.searchsorted(big, hi - small, side="right")
    return int(np.maximum(ends - starts, 0).sum())


def _check_hits(hits: int, width: int) -> None:
    """TableTooLarge when the nominal matches would take more than MAX_MATCH_CELLS cells as
    exponent rows (constants of few distinct values, with structural factors, can give
    millions of matches of one weight, gigabytes of rows)."""
    if hits * max(width, 1) > MAX_MATCH_CELLS:
        raise TableTooLarge(f"{hits:,} monomials match the weight at the nominal geometry (too many to test: "
                            "its constants take too few distinct values)")


def _log_window(target: float, rel_tol: float) -> tuple[float, float]:
    """The window of log|m| around log|target| that a candidate must fall in (with slack)."""
    t = math.log(abs(target))
    lo = (math.log1p(-rel_tol) if rel_tol < 1 else -math.inf) + t - _SLACK
    return lo, math.log1p(rel_tol) + t + _SLACK


def search_indexed_numpy(query: Query) -> tuple[Candidates, dict[str, int]]:
    """Meet in the middle with the numpy kernels (dimsym.symbolic.halves); also returns the work done."""
    return _search_indexed(query, "numpy")


def search_indexed(query: Query) -> tuple[Candidates, dict[str, int]]:
    """engine="indexed": the numpy form, which never imports numba (tests/test_kernels.py: the
    numba form gives the same matches)."""
    return search_indexed_numpy(query)


# ------------------------------------------------------------------ API

def find_candidates(target: float, dimension: int, lengths: np.ndarray, angles: np.ndarray,
                    settings: SearchSettings = DEFAULT_SEARCH) -> Candidates:
    """Every distinct canonical monomial within the search limits that equals `target` to
    rel_tol, as arrays (unordered): `lengths` (N,) and `angles` (q,, radians) are the values
    of the constants at the geometry `target` was taken at. ValueError for inputs Query.of
    refuses; TableTooLarge when a half would have more than settings.max_entries entries."""
    query = Query.of(target, dimension, lengths, angles, settings)
    if query.unmatchable:
        return query.no_candidates()
    if settings.engine == "enumerate":
        return search_enumerate(query)
    entries = query.table_entries()
    if entries > settings.max_entries:
        raise TableTooLarge(f"a search over {query.lengths.size} lengths and {query.angles.size} angles would build a "
                            f"table of {entries:,} entries (at most {settings.max_entries:,})")
    return search_indexed(query)[0]


def find_monomials(target: float, dimension: int, lengths: np.ndarray, angles: np.ndarray,
                   settings: SearchSettings = DEFAULT_SEARCH, max_matches: int = 1000) -> list[Monomial]:
    """find_candidates as Monomials, sorted simplest first (complexity, then dataclass order);
    at most `max_matches` (the simplest ones) are returned."""
    if max_matches < 0:
        raise ValueError("max_matches must be non-negative")
    return find_candidates(target, dimension, lengths, angles, settings).simplest(max_matches)
