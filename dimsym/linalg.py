"""dimsym's numerical conventions, in one place: the rank tolerance, the column scaling and
the BLAS thread cap.

Every rank (of W, of a result file's coefficient rows, of a loop Jacobian made
dimensionless) is decided by `rank` on singular values with the one `RANK_TOL`; every
matrix whose columns have different units is compared with unit-norm columns
(`unit_columns`), so that tolerances do not depend on the units of the parameters.
dimsym's matrices are small (hundreds of columns), where a multi-threaded BLAS on a loaded
machine costs far more than it gains: `capped_blas_threads` runs analyze and check on one
BLAS thread (environment DIMSYM_BLAS_THREADS=N for N, =off to leave BLAS as it is). The
re-drawn geometries' W are computed on `worker_threads()` threads instead, each on one BLAS
thread (DIMSYM_WORKERS=N).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Iterable
from contextlib import contextmanager

import numpy as np

RANK_TOL = 1e-9  # singular value / largest: below it, a direction is numerically absent
WELL_CONDITIONED = 1e-6  # |R_ii| / largest of a QR at least this: a solve with it keeps about ten digits


def rank(singular_values: np.ndarray, tol: float = RANK_TOL) -> int:
    """The number of singular values above tol times the largest (0 for an empty or zero matrix)."""
    s = np.asarray(singular_values)
    return int(np.sum(s > tol * s[0])) if s.size and s[0] > 0 else 0


def solve_upper(R: np.ndarray, B: np.ndarray, block: int = 128) -> np.ndarray:
    """X with R X = B for an upper-triangular R (from a QR), by back substitution a block of
    rows at a time: np.linalg.solve alone would factor R as a full matrix, three times the work."""
    X = np.empty((R.shape[1],) + B.shape[1:])
    for end in range(R.shape[1], 0, -block):
        start = max(0, end - block)
        X[start:end] = np.linalg.solve(R[start:end, start:end], B[start:end] - R[start:end, end:] @ X[end:])
    return X


STAIRCASE_WORK = 3e8  # rows x columns^2 of a matrix from which leading_qr works a block of columns at a time
STAIRCASE_ZEROS = 0.4  # ... where at least this share of its leading columns' entries is zero (a dense one of
# that size is 1.3-1.8x slower so; the re-drawn W of the large robots are 50-91 % zeros)
STAIRCASE_BLOCK = 64  # columns of such a block (32: faster on the 96-joint chain, slower on tiago_dual; 128: slower)


def leading_qr(A: np.ndarray, leading: int) -> tuple[np.ndarray, np.ndarray]:
    """(R1, residual) of A = QR: R1 the rows of R of the first `leading` columns, (min(rows,
    leading), columns), and the norms of the residual of each later column after projection
    on those (the column norms of R22; the distance to their span where they have full
    rank, which the caller checks on R1's diagonal). A large A with many zeros
    (STAIRCASE_WORK, STAIRCASE_ZEROS) is reduced by _staircase_qr: where the leading columns
    have full rank, the same R1 up to the signs of its rows; with every column leading, an R
    of the same R^T R = A^T A whatever the rank (it is an orthogonal reduction)."""
    if 0 < leading <= A.shape[0] and A.shape[0] * A.shape[1] ** 2 >= STAIRCASE_WORK:
        nonzero = A[:, :leading] != 0
        if np.count_nonzero(nonzero) <= (1 - STAIRCASE_ZEROS) * nonzero.size:
            found = _staircase_qr(A, nonzero)
            if found is not None:
                return found
    R = np.linalg.qr(A, mode="r")
    return R[:leading], np.linalg.norm(R[leading:, leading:], axis=0)


def _staircase_qr(A: np.ndarray, nonzero: np.ndarray, block: int = STAIRCASE_BLOCK
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """leading_qr by Householder reflections a block of the leading columns at a time, each on
    the rows that reach the block only: the rows left over by the blocks before, and those
    whose first non-zero entry is in it. A row of a tree's W is zero left of the columns of the
    first body its joint moves (columns in priority order, base out), so most rows join late:
    the 96-joint chain's W is half zeros, tiago_dual's 91 % (about twice as fast as a dense QR of
    either). None where fewer rows reach a block than it has columns (the leading columns
    lack rank: a dense QR tells how much). `nonzero`: A's non-zero entries in the leading columns."""
    columns, leading = A.shape[1], nonzero.shape[1]
    first = np.where(nonzero.any(axis=1), nonzero.argmax(axis=1), leading)
    order = np.argsort(first, kind="stable")
    first = first[order]
    R = np.zeros((leading, columns))
    left = np.zeros((0, columns))  # rows reduced by the blocks before: their columns from `start` on (zero before)
    joined = 0  # rows of A (in `order`) taken so far
    for start in range(0, leading, block):
        end, width = min(leading, start + block), min(block, leading - start)
        reach = int(np.searchsorted(first, end))
        active = np.vstack([left, A[order[joined:reach], start:]])
        joined = reach
        if len(active) < width:
            return None
        R[start:end, start:], left = _householder(active, width)
    remaining = np.vstack([left, A[order[joined:], leading:]])
    return R, np.linalg.norm(remaining, axis=0)


def _householder(M: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Q^T M for the Q of M's first `width` columns (rows >= width): its first `width` rows
    (R's, upper triangular on those columns) and the rest's later columns. numpy's QR gives
    the reflectors (mode "raw", LAPACK's geqrf); they are applied to the later columns at once
    as Q = I - V T^-1 V^T, T = diag(1/tau) + the strict upper part of V^T V (the UT transform
    of Joffrain et al., 2006): a small inverse and three products, no Q formed."""
    raw, tau = np.linalg.qr(M[:, :width], mode="raw")
    factored = raw.T  # R on and above the diagonal, the reflectors' vectors below
    V = np.tril(factored, -1)
    V[np.arange(width), np.arange(width)] = 1.0
    identity = tau == 0  # a column already reduced: no reflection
    V[:, identity] = 0.0
    T = np.triu(V.T @ V, 1)
    T[np.diag_indices(width)] = 1.0 / np.where(identity, 1.0, tau)
    later = M[:, width:]
    reduced = later - V @ (np.linalg.inv(T).T @ (V.T @ later))  # T^-1 is LAPACK's T of the compact WY form
    return np.hstack([np.triu(factored[:width]), reduced[:width]]), reduced[width:]


TALL_BLOCK_ROWS = 2048  # rows of a block of reduced_system (at least 4x the columns): 2048-4096 were 2.5-3x
# faster than one QR of a 140 000 x 63 and a 1 400 000 x 63 matrix (a block stays in cache)


def reduced_system(W: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R and Q^T y of W = QR: the least squares of W x = y are those of R x = Q^T y
    (|W x - y|^2 = |R x - Q^T y|^2 + a constant), and W's singular values are R's. From the
    QR of [W y] a block of rows at a time, then of the blocks' R stacked (an orthogonal
    reduction: the same R^T R, no Q formed; a measured log of 140 000 rows, whose SVD took
    10x the time and a U as large as W)."""
    n, rows = W.shape[1], max(TALL_BLOCK_ROWS, 4 * (W.shape[1] + 1))
    blocks = [np.linalg.qr(np.column_stack([W[i:i + rows], y[i:i + rows]]), mode="r")
              for i in range(0, max(len(W), 1), rows)]
    R = np.linalg.qr(np.vstack(blocks), mode="r") if len(blocks) > 1 else blocks[0]
    return R[:n, :n], R[:n, n]


def matrix_rank(A: np.ndarray) -> int:
    """The numerical rank of A by `rank`."""
    return rank(np.linalg.svd(A, compute_uv=False)) if A.size else 0


def column_norms(W: np.ndarray, zero: Iterable[int] = ()) -> np.ndarray:
    """The norm of each column of W, with 1 for zero columns and those listed in `zero`
    (so that dividing by it leaves them as they are)."""
    norms = np.linalg.norm(W, axis=0)
    norms[list(zero)] = 1.0
    return np.where(norms > 0, norms, 1.0)


def unit_columns(W: np.ndarray, zero: Iterable[int] = ()) -> tuple[np.ndarray, np.ndarray]:
    """W with unit-norm columns, and the norms it was divided by (see column_norms)."""
    norms = column_norms(W, zero)
    return W / norms, norms


WORKERS_VARIABLE = "DIMSYM_WORKERS"


def worker_threads() -> int:
    """Threads that compute the observation matrices of re-drawn geometries at once: 2 (one
    builds a W, whose pinocchio calls hold the GIL, while the other's QR runs without it; more
    gain little, since building W is serial) where a CPU is free beside this process, else 1;
    DIMSYM_WORKERS=N for N whatever the load. Free: the 1-minute load average at most the CPU
    count less a half (this process's own work counts about 1): with a CPU busy elsewhere, two
    threads lose to one. 1 in the processes of a parallel batch, which use the CPUs already."""
    text = os.environ.get(WORKERS_VARIABLE)
    if text is not None:
        try:
            return max(1, int(text))
        except ValueError:
            pass
    cpus = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except OSError:  # not on this system: as if idle
        load = 0.0
    return 2 if cpus >= 2 and load <= cpus - 0.5 else 1


BLAS_THREADS_VARIABLE = "DIMSYM_BLAS_THREADS"


def blas_thread_cap() -> int | None:
    """The BLAS threads dimsym's linear algebra may use: 1, DIMSYM_BLAS_THREADS=N, or None (=off)."""
    text = os.environ.get(BLAS_THREADS_VARIABLE, "1").strip().lower()
    if text in ("off", "default", "none"):
        return None
    try:
        return max(1, int(text))
    except ValueError:
        return 1


@contextmanager
def capped_blas_threads():
    """Inside: BLAS (numpy's OpenBLAS/MKL) on at most `blas_thread_cap()` threads."""
    cap = blas_thread_cap()
    if cap is None:
        yield
        return
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=cap, user_api="blas"):
        yield


def with_capped_blas_threads(function):
    """`function` run inside capped_blas_threads()."""
    @functools.wraps(function)
    def capped(*args, **kwargs):
        with capped_blas_threads():
            return function(*args, **kwargs)
    return capped
