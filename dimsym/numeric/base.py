"""Stage 4: W -> rank, the split phi = (phi1, phi2) and the weights beta (Iriarte Eqs. 4-6).

phi_b = phi1 + beta phi2. All decisions are taken on W with unit-norm columns, so that
the tolerances do not depend on the units of the parameters; beta is returned in the
parameters' own units.

Split rule: the columns are visited in a priority order (bodies from the base out, and
in each body XX, XY, XZ, YZ, ZZ, MX, MY before YY, MZ, M, then its IA, FV, FC); a column
is independent when it is not in the span of the independent columns before it. For
revolute joints that makes YY_j, MZ_j, M_j and IA_j the dependent ones, as in Khalil's
regrouping rules, and parameters named in `options.dependent` are visited last.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MechanismError, NonFiniteW
from ..linalg import RANK_TOL, column_norms, leading_qr, rank, solve_upper, unit_columns

ZERO_COLUMN_TOL = 1e-10  # column norm / largest column norm
SPLIT_TOL = 1e-7  # residual of a unit-norm column after projection on the independent ones
COMPRESS_ROWS = 3  # compressed: W is replaced by its R above this many rows per column (the default W has 4)
SPLIT_ORDER = ("XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY", "YY", "MZ", "M", "IA", "FV", "FC", "FO")


@dataclass
class NumericBase:
    names: list[str]
    rank: int
    no_effect: list[int]  # parameters whose column is zero
    independent: list[int]  # phi1, in priority order
    dependent: list[int]  # phi2, in priority order
    beta: np.ndarray  # (len(independent), len(dependent))
    singular_values: np.ndarray  # of W restricted to the columns with an effect, unit-norm



def priority_order(parameters: list[tuple[str, str]], bodies: list[str], last: tuple[str, ...] = (),
                   kind_order: tuple[str, ...] = SPLIT_ORDER) -> list[int]:
    """Indices of the parameters in the order the split visits them (see module doc)."""
    names = [k + b for k, b in parameters]
    key = {i: (bodies.index(b), kind_order.index(k)) for i, (k, b) in enumerate(parameters)}
    order = sorted(range(len(parameters)), key=lambda i: (names[i] in last, key[i]))
    return order


def compressed(W: np.ndarray) -> np.ndarray:
    """R of W = QR when W has more than COMPRESS_ROWS times as many rows as columns: the same
    column norms, angles, ranks and beta (R^T R = W^T W) at a fraction of the cost of the split
    on a tall W. A W of fewer rows is kept: its QR would cost about what any later QR on it
    saves. Any orthogonal reduction keeps R^T R, so a large tree's W is reduced by leading_qr
    a block of columns at a time (2.3-2.5x faster on the 96-joint chain's and tiago_dual's)."""
    return leading_qr(W, W.shape[1])[0] if W.shape[0] > COMPRESS_ROWS * W.shape[1] else W


def no_effect_columns(W: np.ndarray, scales: np.ndarray | None = None) -> list[int]:
    """Columns that are zero next to the others. `scales` (L^dimension of each parameter, L a
    characteristic length) puts columns of inertias, first moments and masses on one footing,
    so that a robot measured in large or small units loses no column."""
    norms = np.linalg.norm(W, axis=0) * (1.0 if scales is None else scales)
    return np.flatnonzero(norms <= ZERO_COLUMN_TOL * max(norms.max(initial=0.0), 1e-300)).tolist()


def numeric_rank(W: np.ndarray, scales: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """Rank of W with unit-norm columns (zero columns dropped) and its singular values."""
    zero = set(no_effect_columns(W, scales))
    keep = [k for k in range(W.shape[1]) if k not in zero]
    if not keep:
        return 0, np.zeros(0)
    U = unit_columns(W[:, keep])[0]
    R = np.linalg.qr(U, mode="r") if U.shape[0] > U.shape[1] else U  # same singular values, fewer rows
    s = np.linalg.svd(R, compute_uv=False)
    return rank(s), s


def greedy_split(W: np.ndarray, order: list[int], rank: int | None = None) -> tuple[list[int], list[int]]:
    """Independent / dependent columns, visiting `order`: a column is dependent when its
    residual after projection on the independent columns before it is below SPLIT_TOL (unit
    columns). First |R_kk| of one QR of the columns in that order (not a Gram-Schmidt loop
    column by column, which is slow on large trees): that projects on every column before, and the
    rounding of a dependent one is a direction too, which can take what a later independent
    column needs (a tree's W_hg lost MYb6, residual 0.14, so). Its independent columns are
    independent; unless they are `rank` many, each dependent one is checked against the
    independent ones before it alone (_first_off_span), and the first off their span joins them."""
    if not order:
        return [], []
    U, _ = unit_columns(W[:, order])
    R = np.linalg.qr(U, mode="r")  # not leading_qr: W lacks rank here, where a QR's later R rows are not unique
    residual = np.zeros(len(order))
    residual[:min(R.shape)] = np.abs(np.diag(R))
    independent = [p for p, r in enumerate(residual) if r > SPLIT_TOL]  # positions in order
    while rank is None or len(independent) < rank:
        joined = _first_off_span(U, independent)
        if joined is None:
            break
        independent = sorted(independent + [joined])
    kept = set(independent)
    return [order[p] for p in independent], [order[p] for p in range(len(order)) if p not in kept]


def _first_off_span(U: np.ndarray, independent: list[int]) -> int | None:
    """The first column of U (unit columns) not in `independent` whose residual on the
    independent columns before it exceeds SPLIT_TOL, or None. One QR of [U_independent
    U_rest]: the residual of a column of the rest on the first m independent columns is the
    norm of its entries of R from row m down."""
    kept = set(independent)
    rest = [p for p in range(U.shape[1]) if p not in kept]
    if not rest:
        return None
    R = np.linalg.qr(U[:, independent + rest], mode="r")[:, len(independent):]
    tails = np.vstack([np.sqrt(np.cumsum(R[::-1] ** 2, axis=0)[::-1]), np.zeros((1, len(rest)))])
    before = np.searchsorted(independent, rest)  # independent columns visited before each one
    off = np.flatnonzero(tails[np.minimum(before, len(R)), np.arange(len(rest))] > SPLIT_TOL)
    return rest[off[0]] if off.size else None


def beta_qr(W: np.ndarray, independent: list[int], dependent: list[int]) -> np.ndarray:
    """beta with W2 = W1 beta, by least squares (QR: R11 beta = R12) on unit-norm columns."""
    if not dependent:
        return np.zeros((len(independent), 0))
    R, _, norms = _split_qr(W, independent, dependent)
    return _weights(R, len(independent), norms)


def beta_split_holds(W: np.ndarray, independent: list[int], dependent: list[int], rank_tol: float = RANK_TOL,
                     columns: list[int] | None = None) -> np.ndarray:
    """beta_qr of a split taken at another geometry, with the check that the split still holds
    in W (one QR for both): the independent columns keep full rank (no |R_ii| at rank_tol of
    the largest) and every dependent one lies in their span (residual at most SPLIT_TOL, unit
    columns); otherwise the rank changed there (or W has too few rows to show it): MechanismError.
    R of [W1 W2] holds it all: R11 beta = R12, and the residuals are the column norms of R22
    (leading_qr). `columns`, when given: only those columns of beta are solved and checked, the
    others are NaN. That the other columns lie in the span too says only that W's rank is no
    higher at this geometry than at the nominal one: redrawn_rank shows it of the mechanism
    (a random geometry has the generic rank), and the first geometry of a split is solved whole.
    A NaN or inf of W in the columns solved, or a norm of one that overflows, is NonFiniteW (a
    MechanismError): no weight comes from it."""
    kept = dependent if columns is None else [dependent[c] for c in columns]
    R, residual, norms = _split_qr(W, independent, kept)
    if not (np.isfinite(R).all() and np.isfinite(residual).all() and np.isfinite(norms).all()):
        raise NonFiniteW("W is not finite at a re-drawn geometry: an expression of the file is infinite or "
                         "undefined there")  # a NaN or inf of W reaches R or the residual; a norm overflows
    r = len(independent)
    d = np.abs(np.diag(R[:, :r]))
    if len(R) < r or (d.size and d.min() <= rank_tol * d.max()) or (residual.size and residual.max() > SPLIT_TOL):
        raise MechanismError("the split of the nominal geometry does not hold at a re-drawn geometry (the rank "
                             "of W changes there): the nominal geometry is special (a named length or angle at 0?); "
                             "give generic values")
    if not dependent:
        return np.zeros((r, 0))
    if columns is None:
        return _weights(R, r, norms)
    B = np.full((r, len(dependent)), np.nan)
    B[:, columns] = _weights(R, r, norms)
    return B


def _split_qr(W: np.ndarray, independent: list[int], dependent: list[int]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """leading_qr of [W1 W2] with unit-norm columns, and those columns' norms."""
    U = W[:, independent + dependent]  # a copy, scaled in place: one W less at tiago_dual's peak
    with np.errstate(over="ignore", invalid="ignore"):  # a NaN or inf, or a norm that overflows: refused by the caller
        norms = column_norms(U)
        U /= norms
    return (*leading_qr(U, len(independent)), norms)


def _weights(R: np.ndarray, r: int, norms: np.ndarray) -> np.ndarray:
    """beta from R of [W1 W2] (R11 beta = R12), back in the parameters' units."""
    return solve_upper(R[:r, :r], R[:r, r:]) / norms[:r][:, None] * norms[r:][None, :]


def numeric_base(W: np.ndarray, names: list[str], order: list[int], scales: np.ndarray | None = None) -> NumericBase:
    """Rank, split and weights of W; `order` is the priority order of the split."""
    zero = no_effect_columns(W, scales)
    rank, s = numeric_rank(W, scales)
    independent, dependent = greedy_split(W, [k for k in order if k not in set(zero)], rank)
    if len(independent) != rank:
        raise MechanismError(f"the split found {len(independent)} independent columns but W has rank {rank}: "
                              "the observation matrix is ill-conditioned (try more samples)")
    return NumericBase(names, rank, zero, independent, dependent, beta_qr(W, independent, dependent), s)
