"""The one rank rule, the one column scaling and the BLAS thread cap."""
import os
import subprocess
import sys

import numpy as np
import pytest

from dimsym.linalg import (
    RANK_TOL,
    TALL_BLOCK_ROWS,
    blas_thread_cap,
    matrix_rank,
    rank,
    reduced_system,
    solve_upper,
    unit_columns,
)
from dimsym.numeric.base import greedy_split


def test_rank_counts_singular_values_above_the_tolerance():
    assert rank(np.array([1.0, 0.5, 2 * RANK_TOL, 0.5 * RANK_TOL])) == 3
    assert rank(np.zeros(3)) == rank(np.zeros(0)) == 0
    rng = np.random.default_rng(0)
    A = rng.standard_normal((40, 5)) @ rng.standard_normal((5, 9))  # rank 5 by construction
    assert matrix_rank(A) == 5 and matrix_rank(np.zeros((0, 3))) == 0


def test_unit_columns_keep_zero_and_listed_columns_as_they_are():
    W = np.array([[3.0, 0.0, 1e-20], [4.0, 0.0, 0.0]])
    U, norms = unit_columns(W, zero=[2])
    assert np.allclose(U[:, 0], [0.6, 0.8]) and np.all(U[:, 1] == 0) and U[0, 2] == 1e-20
    assert np.allclose(norms, [5.0, 1.0, 1.0])


def test_thread_cap_reads_the_environment(monkeypatch):
    monkeypatch.delenv("DIMSYM_BLAS_THREADS", raising=False)
    assert blas_thread_cap() == 1
    monkeypatch.setenv("DIMSYM_BLAS_THREADS", "3")
    assert blas_thread_cap() == 3
    monkeypatch.setenv("DIMSYM_BLAS_THREADS", "off")
    assert blas_thread_cap() is None


PROBE = """
import json, sys
from threadpoolctl import threadpool_info
import numpy as np
import dimsym
from dimsym import pipeline
seen = []
stage = pipeline.numeric_base
def spy(*args, **kwargs):
    seen.append(max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"))
    return stage(*args, **kwargs)
pipeline.numeric_base = spy
before = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
dimsym.analyze(sys.argv[1], redraws=0, sums=False)
after = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
print(json.dumps({"before": before, "inside": seen[0], "after": after}))
"""


@pytest.mark.parametrize("setting, inside", [(None, 1), ("off", "before")])
def test_analyze_runs_on_one_blas_thread_and_restores_the_pool(setting, inside, tmp_path):
    """In a fresh interpreter with BLAS free to use every core: 1 thread inside analyze, the
    pool as it was after it (and untouched with DIMSYM_BLAS_THREADS=off)."""
    import json

    from conftest import CASES
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "DIMSYM_BLAS_THREADS")}
    env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = "2"  # a pool of 2 even on a 1-core runner
    env["PYTHONPATH"] = str(CASES.parent)  # this checkout's dimsym
    if setting:
        env["DIMSYM_BLAS_THREADS"] = setting
    out = subprocess.run([sys.executable, "-c", PROBE, str(CASES / "planar2r.yaml")], env=env, cwd=tmp_path,
                         capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["before"] == got["after"] == 2
    assert got["inside"] == (got["before"] if inside == "before" else inside)


@pytest.mark.parametrize("n", [5, 128, 300])
def test_solve_upper_solves_a_triangular_system_across_its_blocks(n):
    rng = np.random.default_rng(n)
    R = np.triu(rng.standard_normal((n, n))) + n * np.eye(n)
    B = rng.standard_normal((n, 7))
    X = solve_upper(R, B)
    np.testing.assert_allclose(R @ X, B, atol=1e-10)
    np.testing.assert_allclose(X, np.linalg.solve(R, B), atol=1e-10)


def test_greedy_split_finds_the_columns_that_combine_earlier_ones():
    """Columns 2 and 5 are combinations of the columns visited before them (5 of 0 and 3),
    column 4 is a multiple of 2; the visiting order decides which of 1 and 4's pair is kept."""
    rng = np.random.default_rng(0)
    A = rng.standard_normal((40, 4))
    W = np.column_stack([A[:, 0], A[:, 1], 2 * A[:, 0] - A[:, 1], A[:, 2], 3 * A[:, 1], A[:, 0] + 1e3 * A[:, 2]])
    assert greedy_split(W, [0, 1, 2, 3, 4, 5]) == ([0, 1, 3], [2, 4, 5])
    assert greedy_split(W, [4, 0, 1, 3, 2, 5]) == ([4, 0, 3], [1, 2, 5])
    assert greedy_split(W[:2], [0, 1, 2, 3]) == ([0, 1], [2, 3])  # two rows span at most two columns


def _residuals_against_earlier_independent(W, order):
    """The split by its definition, column by column: the least-squares residual of each unit
    column on the independent ones visited before it."""
    U = W / np.linalg.norm(W, axis=0)
    independent, dependent = [], []
    for k in order:
        if independent:
            x = np.linalg.lstsq(U[:, independent], U[:, k], rcond=None)[0]
            residual = np.linalg.norm(U[:, k] - U[:, independent] @ x)
        else:
            residual = 1.0
        (independent if residual > 1e-7 else dependent).append(k)
    return independent, dependent


def test_a_dependent_columns_rounding_does_not_hide_a_later_independent_one():
    """Column 1 is column 0 up to 1e-12: dependent, but its residual has a direction that
    the QR of all columns in order spends a row on, so that with three rows column 3 (off
    the plane of 0 and 2) looked dependent too; it is checked against 0 and 2 alone."""
    rng = np.random.default_rng(1)
    a, b, c, e = rng.standard_normal((4, 3))
    W = np.column_stack([a, 2 * a + 1e-12 * e, b, c])
    assert greedy_split(W, [0, 1, 2, 3]) == _residuals_against_earlier_independent(W, [0, 1, 2, 3]) \
        == ([0, 2, 3], [1])


def _staircase(rows: int, leading: int, dependent: int, seed: int = 0) -> np.ndarray:
    """A matrix shaped like a tree's W: each row zero left of its first column (more rows than
    columns reach every column, so the leading ones have full rank), rows shuffled; `dependent`
    later columns are combinations of the leading ones plus a little of their own."""
    rng = np.random.default_rng(seed)
    A1 = rng.standard_normal((rows, leading))
    first = np.maximum(0, (np.arange(rows) * 0.95 * leading / rows).astype(int) - rng.integers(0, 3, rows))
    A1[np.arange(leading)[None, :] < first[:, None]] = 0.0
    A2 = A1 @ rng.standard_normal((leading, dependent)) * (rng.random((leading, dependent)) < 0.1).any(0)
    A2 += 1e-3 * rng.standard_normal(A2.shape)
    return rng.permutation(np.hstack([A1, A2]))


@pytest.mark.parametrize("seed", [0, 1])
def test_leading_qr_of_a_large_staircase_equals_a_dense_qr(seed):
    from dimsym.linalg import STAIRCASE_WORK, STAIRCASE_ZEROS, leading_qr
    A = _staircase(760, 620, 60, seed)
    assert A.shape[0] * A.shape[1] ** 2 >= STAIRCASE_WORK and (A[:, :620] == 0).mean() >= STAIRCASE_ZEROS  # blocked
    R1, residual = leading_qr(A, 620)
    R = np.linalg.qr(A, mode="r")
    signs = np.sign(np.diag(R1[:, :620])) * np.sign(np.diag(R[:620, :620]))
    assert np.allclose(R1 * signs[:, None], R[:620], atol=1e-10 * np.abs(R).max())
    assert np.allclose(residual, np.linalg.norm(R[620:, 620:], axis=0), rtol=1e-9)
    assert residual.min() > 1e-4  # the later columns' own part, seen


@pytest.mark.parametrize("lacking", ["a zero column", "few rows reach the first block"])
def test_leading_qr_shows_where_the_leading_columns_lack_rank(lacking):
    from dimsym.linalg import leading_qr
    A = _staircase(760, 620, 60)
    if lacking == "a zero column":
        A[:, 100] = 0.0
    else:  # 30 rows reach the first 64 columns: beta_split_holds' check, on a dense QR
        A[np.flatnonzero(A[:, :64].any(axis=1))[30:], :64] = 0.0
    R1, _ = leading_qr(A, 620)
    d = np.abs(np.diag(R1[:, :620]))
    assert d.min() <= 1e-12 * d.max()  # beta_split_holds refuses the split there


def test_leading_qr_of_a_large_dense_matrix_or_of_no_leading_columns_is_numpys():
    from dimsym.linalg import leading_qr
    A = np.random.default_rng(3).standard_normal((760, 680))  # no zeros: blocks would be slower
    R1, residual = leading_qr(A, 620)
    R = np.linalg.qr(A, mode="r")
    assert np.array_equal(R1, R[:620]) and np.array_equal(residual, np.linalg.norm(R[620:, 620:], axis=0))
    R0, residual0 = leading_qr(_staircase(760, 620, 60), 0)
    assert R0.shape == (0, 680) and residual0.shape == (680,)


def test_compressed_keeps_the_gram_matrix_of_a_tall_staircase_that_lacks_rank():
    """compressed reduces a tall tree-shaped W in blocks (leading_qr with every column leading):
    its R need not be numpy's where W lacks rank, but R^T R = W^T W, and so the singular values."""
    from dimsym.linalg import STAIRCASE_WORK, STAIRCASE_ZEROS
    from dimsym.numeric.base import compressed
    staircase = _staircase(760, 620, 60)
    A = np.vstack([staircase, np.random.default_rng(4).permutation(staircase) * 0.5])  # more rows, the same span
    A = np.vstack([A, A[::-1] * 0.25])  # 3040 rows, 4.5 times the columns: compressed
    A[:, 50] = A[:, 49] - A[:, 10]  # a leading column that depends on earlier ones: rank 679
    assert A.shape[0] * A.shape[1] ** 2 >= STAIRCASE_WORK and (A == 0).mean() >= STAIRCASE_ZEROS  # blocked
    assert np.linalg.matrix_rank(A) == 679
    R = compressed(A)
    assert R.shape == (680, 680) and np.allclose(np.tril(R, -1), 0.0)
    assert np.allclose(R.T @ R, A.T @ A, atol=1e-12 * np.abs(A.T @ A).max())
    s, s_dense = np.linalg.svd(R, compute_uv=False), np.linalg.svd(A, compute_uv=False)
    assert np.allclose(s, s_dense, atol=1e-12 * s_dense[0]) and np.sum(s > 1e-9 * s[0]) == 679


def test_beta_of_some_columns_is_that_column_of_the_whole_beta_and_checked_alone():
    """beta_split_holds with `columns` solves and checks those columns of beta only (the
    others NaN): each is the whole solve's to rounding; a kept column out of the span of the
    independent ones is refused, one that is not kept is not read (redrawn_rank shows W's rank)."""
    from dimsym.errors import MechanismError
    from dimsym.numeric.base import beta_split_holds
    rng = np.random.default_rng(5)
    W1 = rng.standard_normal((40, 12))
    W = np.hstack([W1, W1 @ rng.standard_normal((12, 6))])
    independent, dependent = list(range(12)), list(range(12, 18))
    whole = beta_split_holds(W, independent, dependent)
    some = beta_split_holds(W, independent, dependent, columns=[1, 4])
    assert np.allclose(some[:, [1, 4]], whole[:, [1, 4]], rtol=1e-12, atol=1e-12)
    assert np.isnan(np.delete(some, [1, 4], axis=1)).all()
    W[:, 12 + 2] += rng.standard_normal(40)  # dependent column 2 leaves the span
    with pytest.raises(MechanismError):
        beta_split_holds(W, independent, dependent)
    with pytest.raises(MechanismError):
        beta_split_holds(W, independent, dependent, columns=[2, 4])
    assert np.allclose(beta_split_holds(W, independent, dependent, columns=[1, 4])[:, [1, 4]], whole[:, [1, 4]])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, "overflow"])
@pytest.mark.parametrize("column", [3, 12 + 2])
def test_a_nan_or_inf_of_a_redrawn_w_gives_no_weight(bad, column):
    """A W with a NaN or inf in an independent or a solved dependent column, or one whose norm
    overflows (entries of 1e160), is refused (it gave NaN weights as a split that holds),
    silently (no RuntimeWarning); in a column not solved (`columns`) it is not read."""
    import warnings

    from dimsym.errors import NonFiniteW
    from dimsym.numeric.base import beta_split_holds
    rng = np.random.default_rng(6)
    W1 = rng.standard_normal((40, 12))
    W = np.hstack([W1, W1 @ rng.standard_normal((12, 6))])
    independent, dependent = list(range(12)), list(range(12, 18))
    whole = beta_split_holds(W, independent, dependent)
    if bad == "overflow":
        W[:, column] *= 1e160
    else:
        W[7, column] = bad
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(NonFiniteW, match="not finite"):
            beta_split_holds(W, independent, dependent)
        if column >= 12:
            kept = beta_split_holds(W, independent, dependent, columns=[0, 5])
            assert np.allclose(kept[:, [0, 5]], whole[:, [0, 5]])


@pytest.mark.parametrize("rows", [5, 40, TALL_BLOCK_ROWS, 3 * TALL_BLOCK_ROWS + 17])
def test_reduced_system_has_the_least_squares_and_singular_values_of_w(rows):
    """R and Q^T y by blocks of rows: the least-squares solution and residual of numpy's lstsq,
    W's singular values, and R^T R = W^T W (fewer rows than columns: the rows there are)."""
    rng = np.random.default_rng(rows)
    W = rng.standard_normal((rows, 9)) * np.logspace(0, 3, 9)
    y = W @ rng.standard_normal(9) + rng.standard_normal(rows)
    R, c = reduced_system(W, y)
    assert R.shape == (min(rows, 9), 9) and np.allclose(np.tril(R, -1), 0)
    assert np.allclose(R.T @ R, W.T @ W, rtol=1e-12, atol=1e-9 * np.abs(W.T @ W).max())
    assert np.allclose(R.T @ c, W.T @ y, rtol=1e-12, atol=1e-9 * np.abs(W.T @ y).max())
    assert np.allclose(np.linalg.svd(R, compute_uv=False), np.linalg.svd(W, compute_uv=False), rtol=1e-10)
    if rows >= 9:
        x = np.linalg.solve(R, c)
        expected, residual = np.linalg.lstsq(W, y, rcond=None)[:2]
        assert np.allclose(x, expected, rtol=1e-9, atol=1e-12)
        if rows > 9:
            assert np.isclose(np.sum((W @ x - y) ** 2), residual[0], rtol=1e-9)
