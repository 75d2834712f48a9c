"""The indexed search's kernels in numpy: `length_half`, `alpha_half`, `match_halves` and
`length_exponents` with the outputs of dimsym.symbolic.kernels' (the same entries in the same order,
the same log values to the bit: each product is summed factor by factor from 0, as the
kernels' prefix sums do), without numba's import, its kernel loading (0.5-1 s a process) or
its compile (about 5 s where no cache is warm). Index tuples are kept in the smallest integer
type that holds them (a 60-length table at d = 2: 26 MB instead of the kernels' 82 MB).
"""
from __future__ import annotations

import itertools

import numpy as np

MASK_BITS = 64  # functions of alpha up to this many are told apart by the bits of one integer


def index_type(n_items: int) -> type[np.integer]:
    """The smallest unsigned type that holds the indices 0..n_items (n_items is the padding)."""
    return np.uint8 if n_items < 2**8 else np.uint16 if n_items < 2**16 else np.uint32


def multisets(n_items: int, size: int) -> np.ndarray:
    """All sorted index tuples of `size` items of range(n_items), in lexicographic order (the
    kernels' odometer order), shape (C(n_items + size - 1, size), size): item f followed by
    each tuple of one item fewer that starts at f or later (a tail of those tuples)."""
    dtype = index_type(n_items)
    if size == 0 or n_items == 0:
        return np.zeros((int(size == 0), size), dtype)
    items = np.arange(n_items)
    out = items.astype(dtype)[:, None]
    for width in range(2, size + 1):
        offsets = np.searchsorted(out[:, 0], items)  # where the tuples starting at f or later begin
        counts = out.shape[0] - offsets
        tails = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts - offsets, counts)
        longer = np.empty((tails.size, width), dtype)
        longer[:, 0] = np.repeat(items, counts)
        longer[:, 1:] = out[tails]
        out = longer
    return out


def _summed(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """values[index].sum(axis=1), summed column by column from 0 (the kernels' order)."""
    out = np.zeros(index.shape[0])
    for column in index.T:
        out += values[column]
    return out


def length_half(log_lengths: np.ndarray, d: int, m: int, capacity: int | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """kernels.length_half: every canonical lambda monomial of dimension d with up to m divided
    lengths, as (log |value|, numerator, denominator), index tuples padded with N; `capacity`
    is not needed here (the kernels allocate it ahead)."""
    N, p = log_lengths.size, m + d
    logs, nums, dens = [], [], []
    for k in range(m + 1):
        a, b = multisets(N, k + d), multisets(N, k)
        disjoint = np.ones((a.shape[0], b.shape[0]), dtype=bool)
        for i, j in itertools.product(range(k + d), range(k)):
            disjoint &= a[:, i, None] != b[None, :, j]
        ia, ib = np.nonzero(disjoint)
        del disjoint
        logs.append(_summed(log_lengths, a)[ia] - _summed(log_lengths, b)[ib])
        nums.append(np.pad(a[ia], ((0, 0), (0, p - k - d)), constant_values=N))
        dens.append(np.pad(b[ib], ((0, 0), (0, m - k)), constant_values=N))
    return np.concatenate(logs), np.concatenate(nums), np.concatenate(dens)


def alpha_half(log_functions: np.ndarray, n_alpha: int, log_coefficients: np.ndarray, capacity: int | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """kernels.alpha_half: every canonical alpha monomial of up to n_alpha factors of
    (1, f_1..f_2q, 1/f_1..1/f_2q), never a factor with its inverse, times every coefficient:
    (log |value|, exponents over f, [row; coefficient index] of each entry)."""
    n_f = log_functions.size
    signed = np.concatenate((np.zeros(1), log_functions, -log_functions))
    combos = multisets(signed.size, n_alpha)
    if n_f <= MASK_BITS:
        combos = combos[_without_inverse_pairs(combos, n_f)]
    unit = np.zeros((signed.size, n_f), np.int8)  # the exponents of each factor of alpha
    unit[1 + np.arange(n_f), np.arange(n_f)] = 1
    unit[1 + n_f + np.arange(n_f), np.arange(n_f)] = -1
    exps = np.zeros((combos.shape[0], n_f), np.int8)
    for column in combos.T:
        exps += unit[column]
    if n_f > MASK_BITS:  # x and 1/x together cancel: fewer exponents than factors
        canonical = np.abs(exps).sum(axis=1) == np.count_nonzero(combos, axis=1)
        combos, exps = combos[canonical], exps[canonical]
    logs = _summed(signed, combos)
    n_c = log_coefficients.size
    out_logs = (logs[:, None] + log_coefficients[None, :]).ravel()
    index = np.stack((np.repeat(np.arange(logs.size), n_c), np.tile(np.arange(n_c), logs.size)))
    return out_logs, exps, index


def _without_inverse_pairs(combos: np.ndarray, n_f: int) -> np.ndarray:
    """The combinations of alpha's factors (0 the unit, 1..n_f the functions, n_f+1..2n_f
    their inverses) with no function and its inverse together, by bit masks."""
    bits = np.left_shift(np.uint64(1), np.arange(n_f, dtype=np.uint64))
    functions = np.concatenate((np.zeros(1, np.uint64), bits, np.zeros(n_f, np.uint64)))
    inverses = np.concatenate((np.zeros(1 + n_f, np.uint64), bits))
    seen, inverted = np.zeros(combos.shape[0], np.uint64), np.zeros(combos.shape[0], np.uint64)
    for column in combos.T:
        seen |= functions[column]
        inverted |= inverses[column]
    return (seen & inverted) == 0


def match_halves(big: np.ndarray, small: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """kernels.match_halves: pairs (i_small, i_big) with lo <= small[i] + big[j] <= hi, big
    sorted, in the order of small then big."""
    starts = np.searchsorted(big, lo - small, side="left")
    ends = np.searchsorted(big, hi - small, side="right")
    counts = np.maximum(ends - starts, 0)
    i_small = np.repeat(np.arange(small.size), counts)
    offsets = np.arange(i_small.size) - np.repeat(np.cumsum(counts) - counts, counts)
    return i_small, np.repeat(starts, counts) + offsets


def length_exponents(num: np.ndarray, den: np.ndarray, rows: np.ndarray, n_lengths: int) -> np.ndarray:
    """kernels.length_exponents: net length exponents of the lambda monomials `rows`."""
    out = np.zeros((rows.size, n_lengths + 1), np.int64)
    r = np.arange(rows.size)
    for column in num[rows].T:  # one entry per row and column: no index repeats within an update
        out[r, column] += 1
    for column in den[rows].T:
        out[r, column] -= 1
    return out[:, :n_lengths]
