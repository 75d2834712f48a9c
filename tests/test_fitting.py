"""The structured fit of the symbolic stage on weights made up here (beta_at a formula), where
what a weight depends on is known exactly."""
from __future__ import annotations

import itertools

import numpy as np
import sympy as sp

from dimsym.numeric.geometry import Geometry
from dimsym.symbolic.weights import NumericWeights, Space, symbolic_weights
from dimsym.types import Status

ROWS, OFF_PATH = 14, 16  # a path of 14 rows of two lengths (406 monomials of degree 2), and lengths beyond it


def _pair_rows() -> list[set[str]]:
    """A path of ROWS rows of two lengths each: L1 L2, L3 L4, ..."""
    return [{f"L{2 * r + 1}", f"L{2 * r + 2}"} for r in range(ROWS)]


def _weight_over_pair_rows(expected: sp.Expr, lengths: dict):
    """symbolic_weights of one weight of dimension 2 given as a formula on the path of
    _pair_rows, and every geometry it was evaluated at."""
    value = sp.lambdify([sp.Symbol(n) for n in lengths], expected)
    seen: list[dict] = []

    def beta_at(g: dict) -> np.ndarray:
        seen.append(dict(g))
        return np.array([[value(*(g[n] for n in lengths))]])

    terms, _ = symbolic_weights(NumericWeights(beta_at(lengths), np.array([[True]]), np.array([[2]], dtype=object)),
                                Space(Geometry(lengths, {}), beta_at, lambda a, b: _pair_rows()),
                                np.random.default_rng(0))
    return terms[0, 0], seen


def test_a_weight_across_a_long_path_is_found_over_the_constants_its_path_moves():
    """(L3 + L7 + L12)^2 + L1^2 spans the path (neither end's rows hold it all) and its path has
    more monomials than any solve takes: only moving constants one at a time finds what it
    depends on. The path's constants suffice, so none of the others is ever moved alone."""
    lengths = {f"L{k}": round(0.1 + 0.013 * k, 4) for k in range(1, 2 * ROWS + OFF_PATH + 1)}
    L = {n: sp.Symbol(n) for n in lengths}
    expected = (L["L3"] + L["L7"] + L["L12"]) ** 2 + L["L1"] ** 2
    term, seen = _weight_over_pair_rows(expected, lengths)
    assert term.status is Status.VERIFIED, term.rejected
    assert sp.expand(term.weight - expected) == 0
    moved_alone = _moved_alone(seen)
    assert moved_alone and moved_alone <= set().union(*_pair_rows())


def test_a_weight_over_eleven_of_its_paths_lengths_is_found_by_the_last_larger_solve():
    """(X2 + ... + X11 + Z11)^2-like: a weight over 11 lengths of a 14-row path with products of
    far rows (as ZZR1's weights of the 96-joint origin-row tree): no tier of at most 45
    monomials holds it, nor the four rows at either end; over the 11 lengths it moves with, the
    last solve (66 monomials) finds it."""
    lengths = {f"L{k}": round(0.1 + 0.013 * k, 4) for k in range(1, 2 * ROWS + 1)}
    L = {n: sp.Symbol(n) for n in lengths}
    moving = [L[f"L{k}"] for k in (1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21)]
    expected = sum(moving[:6]) ** 2 + sum(moving[6:]) ** 2 + moving[0] * moving[-1]
    term, _ = _weight_over_pair_rows(expected, lengths)
    assert term.status is Status.VERIFIED, term.rejected
    assert sp.expand(term.weight - expected) == 0


def test_a_weight_whose_path_holds_no_constant_is_found_over_the_constants_that_move_it():
    """(L1 + L2)^2 + L3^2 on a path whose rows hold no named constant (bare numbers; an
    unusual split draws on rows beyond the path): the paths give nothing to probe, so the
    constants beyond them must be, as they were before the probe began with the paths."""
    lengths = {"L1": 0.21, "L2": 0.34, "L3": 0.47}
    L1, L2, L3 = sp.symbols("L1 L2 L3")
    expected = (L1 + L2) ** 2 + L3 ** 2
    value = sp.lambdify([L1, L2, L3], expected)

    def beta_at(g: dict) -> np.ndarray:
        return np.array([[value(g["L1"], g["L2"], g["L3"])]])

    terms, _ = symbolic_weights(NumericWeights(beta_at(lengths), np.array([[True]]), np.array([[2]], dtype=object)),
                                Space(Geometry(lengths, {}), beta_at, lambda a, b: [set(), set()]),
                                np.random.default_rng(0))
    term = terms[0, 0]
    assert term.status is Status.VERIFIED, term.rejected
    assert sp.expand(term.weight - expected) == 0


def test_a_ratio_of_constants_beyond_the_path_is_not_missed_by_moving_them_together():
    """(X00 + X07) / X14, of dimension 0, beyond a path of P1, P2: moving the 21 constants past
    the path together must move it, so each step must differ (equal steps keep a ratio of
    lengths: steps repeating every 7 names kept this one and dropped the weight)."""
    lengths = {"P1": 0.3, "P2": 0.45, **{f"X{k:02d}": round(0.12 + 0.017 * k, 4) for k in range(21)}}
    X00, X07, X14 = sp.symbols("X00 X07 X14")
    expected = (X00 + X07) / X14
    value = sp.lambdify([X00, X07, X14], expected)

    def beta_at(g: dict) -> np.ndarray:
        return np.array([[value(g["X00"], g["X07"], g["X14"])]])

    terms, _ = symbolic_weights(NumericWeights(beta_at(lengths), np.array([[True]]), np.array([[0]], dtype=object)),
                                Space(Geometry(lengths, {}), beta_at, lambda a, b: [{"P1"}, {"P2"}]),
                                np.random.default_rng(0))
    term = terms[0, 0]
    assert term.status is Status.VERIFIED, term.rejected
    assert sp.simplify(term.weight - expected) == 0


def test_a_path_without_lengths_is_said_to_have_none():
    """A weight of dimension 2 whose path holds no length has no polynomial there; the reason
    must say so, not that its path has too many monomials."""
    from dimsym.symbolic.fitting import MAX_LENGTH_BASIS, FitPools, Unresolved, fit_separated
    g = Geometry({"L1": 0.3}, {})
    it = Unresolved((0, 0), 2, [], [], 1.0)
    pools = FitPools(g, lambda v: np.array([[v["L1"] ** 2]]), np.random.default_rng(0))
    (expr, why), = fit_separated([it], pools).values()
    assert expr is None and f"more than {MAX_LENGTH_BASIS}" not in why and "no length" in why


def _trig_items(expressions: list[sp.Expr], lengths: dict, angles: dict, rng):
    """An Unresolved of dimension 1 for each weight given as a formula (beta[0, k] the k-th),
    with three checks, and the pool of lengths and angles re-drawn together that
    fit_trig_sums fits over."""
    from dimsym.numeric.geometry import RedrawnWeights
    from dimsym.symbolic.fitting import Unresolved
    values = [sp.lambdify([sp.Symbol(n) for n in {**lengths, **angles}], e) for e in expressions]
    geometry = Geometry(lengths, angles)

    def beta_at(g: dict) -> np.ndarray:
        return np.array([[value(*(g[n] for n in geometry.values)) for value in values]])

    checks = RedrawnWeights(geometry, beta_at, rng, wide=True).take(3)
    items = [Unresolved((0, k), 1, list(range(len(lengths))), list(range(len(angles))), 1.0,
                        [(g, B[0, k]) for g, B in checks]) for k in range(len(expressions))]
    return items, geometry, RedrawnWeights(geometry, beta_at, rng, wide=True)


def _trig_item(expected: sp.Expr, lengths: dict, angles: dict, rng):
    """_trig_items of one weight."""
    (it,), geometry, joint = _trig_items([expected], lengths, angles, rng)
    return it, geometry, joint


def test_a_trig_sum_over_a_denominator_is_found_with_every_denominator_solved_at_once():
    """L1 (sin(a) + 2 cos(b)^2) / cos(a)^2: the denominators share one solve of the family's
    columns (one right-hand side each), and the fit over cos(a)^2 is still the one found."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, a, b = sp.symbols("L1 a b")
    expected = L1 * (sp.sin(a) + 2 * sp.cos(b) ** 2) / sp.cos(a) ** 2
    it, geometry, joint = _trig_item(expected, {"L1": 0.4}, {"a": 0.3, "b": 1.1}, np.random.default_rng(1))
    expr, why, final = fit_trig_sums(it, [np.array([1])], geometry, joint)
    assert expr is not None, why
    assert sp.simplify(expr - expected) == 0


def _moving_angles_of(expected: sp.Expr, geometry: Geometry, asked: list):
    """A moving_angles that reads the angles a formula has (and records what it was asked)."""
    names = list(geometry.angles)

    def moving(ab, angles):
        asked.append(list(angles))
        return [k for k in angles if sp.Symbol(names[k]) in expected.free_symbols]
    return moving


def test_a_trig_sum_of_fewer_angles_than_its_path_is_fitted_over_those_it_moves_with():
    """L1 (1 - sin(r)^2 cos(p)^2) on a path of three angles r, p, y (romeo's tilted shoulder
    axes): over all three only degree 2 in each fits it, 125 unknowns at 129 geometries of
    lengths and angles; over the two it moves with (moving_angles, asked once, before that
    family), total degree 4 does, 41 unknowns at 45. The same weight either way."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, r, p = sp.symbols("L1 r p")
    expected = L1 * (1 - sp.sin(r) ** 2 * sp.cos(p) ** 2)
    found = []
    for narrow in (False, True):
        it, geometry, joint = _trig_item(expected, {"L1": 0.4}, {"r": 0.3, "p": 1.1, "y": 0.7},
                                         np.random.default_rng(4))
        asked = []
        moving = _moving_angles_of(expected, geometry, asked) if narrow else None
        expr, why, failure = fit_trig_sums(it, [np.array([1])], geometry, joint, moving_angles=moving)
        assert expr is not None and sp.simplify(expr - expected) == 0, why
        found.append((expr, len(joint.points), asked))
    assert found[0][0] == found[1][0]
    assert found[0][1] == 129 and found[1][1] == 45 and found[1][2] == [[0, 1, 2]]


def test_a_trig_sum_that_moves_with_every_angle_of_its_path_is_fitted_over_all_of_them():
    """L1 (1 - sin(r)^2 cos(p)^2 cos(y)^2) moves with its three angles: nothing to drop, the
    largest family is fitted as without moving_angles (degree 2 in each, 129 geometries)."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, r, p, y = sp.symbols("L1 r p y")
    expected = L1 * (1 - sp.sin(r) ** 2 * sp.cos(p) ** 2 * sp.cos(y) ** 2)
    it, geometry, joint = _trig_item(expected, {"L1": 0.4}, {"r": 0.3, "p": 1.1, "y": 0.7}, np.random.default_rng(4))
    expr, why, failure = fit_trig_sums(it, [np.array([1])], geometry, joint,
                                       moving_angles=_moving_angles_of(expected, geometry, []))
    assert expr is not None and sp.simplify(expr - expected) == 0, why
    assert len(joint.points) == 129


def test_a_failure_over_the_angles_a_weight_moves_with_stands_for_the_angles_of_its_path():
    """L1 exp(sin(r)) on a path of r, p, y: fitted over r alone it fits no trig sum; the failure
    is kept for {r, p, y}, in full as the fit over those three would be (not: over three
    angles the families stop at limits of their size), so a later fit over other lengths
    with the same angles is not skipped for it."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, r = sp.symbols("L1 r")
    expected = L1 * sp.exp(sp.sin(r))
    it, geometry, joint = _trig_item(expected, {"L1": 0.4}, {"r": 0.3, "p": 1.1, "y": 0.7}, np.random.default_rng(5))
    expr, why, failure = fit_trig_sums(it, [np.array([1])], geometry, joint, monomials_in_full=True,
                                       moving_angles=_moving_angles_of(expected, geometry, []))
    assert expr is None and failure.angles == frozenset({0, 1, 2}) and not failure.in_full


def test_a_weight_that_fits_no_trig_sum_costs_one_solve_per_family_of_distinct_monomials(monkeypatch):
    """L1 exp(sin(a)) is no trig sum: over one angle the trig families of degree 4 and of degree
    4 in each angle are the same monomials, so two factorisations in all (one a family, each
    for every denominator at once), where each denominator of each family was a solve of its
    own (18)."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, a = sp.symbols("L1 a")
    it, geometry, joint = _trig_item(L1 * sp.exp(sp.sin(a)), {"L1": 0.4}, {"a": 0.3}, np.random.default_rng(2))
    solves = []
    svd = np.linalg.svd
    monkeypatch.setattr(np.linalg, "svd", lambda *args, **kw: solves.append(1) or svd(*args, **kw))
    expr, why, final = fit_trig_sums(it, [np.array([1])], geometry, joint)
    assert expr is None and "sin/cos monomials" in why
    assert len(solves) == 2


def _long_path_weight(expected: sp.Expr, lengths: dict, angles: dict, rows: int):
    """symbolic_weights of one weight of dimension 1 given as a formula, its path `rows` rows of
    the constants in turn; also every geometry it was evaluated at and the items fitted."""
    from dimsym.symbolic import weights as symbolic
    names = list(lengths) + list(angles)
    value = sp.lambdify([sp.Symbol(n) for n in names], expected)
    seen: list[dict] = []
    geometry = Geometry(lengths, angles)

    def beta_at(g: dict) -> np.ndarray:
        seen.append(dict(g))
        return np.array([[value(*(g[n] for n in names))]])

    def path(a: int, b: int) -> list[set[str]]:
        return [set(names[r::rows]) for r in range(rows)]

    fitted: list[list] = []
    fit_separated = symbolic.fit_separated

    def counted(items, *args):
        fitted.append(list(items))
        return fit_separated(items, *args)

    import pytest
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(symbolic, "fit_separated", counted)
        weights = NumericWeights(beta_at(geometry.values), np.array([[True]]), np.array([[1]], dtype=object))
        terms, _ = symbolic_weights(weights, Space(geometry, beta_at, path), np.random.default_rng(0))
    return terms[0, 0], seen, fitted


def _moved_alone(seen: list[dict]) -> set[str]:
    return {next(iter(d)) for g, h in itertools.combinations(seen, 2) if len(d := {n for n in g if g[n] != h[n]}) == 1}


def test_a_weight_whose_exact_trig_sum_has_no_rational_coefficient_is_fitted_once():
    """L1 (1 + 0.123456 sin(a)) on a path of 6 rows: its length polynomial fits exactly and its
    trig sum too, with a coefficient no structural factor makes a small rational: a number of
    the file, written as such and verified. One fit, and no constant is moved alone (each such
    move is a W)."""
    L1, a = sp.symbols("L1 a")
    lengths = {f"L{k}": round(0.2 + 0.037 * k, 4) for k in range(1, 7)}
    term, seen, fitted = _long_path_weight(L1 * (1 + sp.Float("0.123456") * sp.sin(a)), lengths, {"a": 0.7}, 6)
    assert term.status is Status.VERIFIED
    assert sp.simplify(term.weight - L1 * (1 + sp.Rational(123456, 10 ** 6) * sp.sin(a))) == 0
    assert [len(items) for items in fitted if items] == [1]
    assert not _moved_alone(seen)


def test_a_weight_whose_angle_coefficients_fit_nothing_after_searches_in_full_is_fitted_once():
    """L1 exp(sin(a)) on a path of 7 rows, a its only angle: its length polynomial fits exactly,
    and its angle coefficient fits no monomial and no trig sum, every search of one angle made
    in full (no limit of tables, matches or basis sizes met); the end-row windows and the
    relevance probe fit over fewer of the path's constants, within those searches: one fit.
    (It is still probed: a constant beyond the path, which no search of it had, may move it.)"""
    L1, a = sp.symbols("L1 a")
    lengths = {f"L{k}": round(0.2 + 0.037 * k, 4) for k in range(1, 7)}
    term, seen, fitted = _long_path_weight(L1 * sp.exp(sp.sin(a)), lengths, {"a": 0.7}, 7)
    assert term.status is Status.NUMERIC
    assert [len(items) for items in fitted if items] == [1]


def test_a_weight_whose_angle_coefficients_fail_is_not_fitted_again_over_the_same_angles():
    """L1 exp(sin(a) sin(b) sin(c)): over three angles the trig sums stop at limits of their
    sizes, so fewer angles might do; but the window of the last END_ROWS rows holds all three,
    the same search of the same coefficients: not fitted; the first rows' window is."""
    from dimsym.symbolic.weights import END_ROWS
    L1, a, b, c = sp.symbols("L1 a b c")
    lengths = {f"L{k}": round(0.2 + 0.037 * k, 4) for k in range(1, 7)}
    angles = {"a": 0.7, "b": 1.2, "c": 0.4}
    term, seen, fitted = _long_path_weight(L1 * sp.exp(sp.sin(a) * sp.sin(b) * sp.sin(c)), lengths, angles, 9)
    assert term.status is Status.NUMERIC
    assert END_ROWS == 4  # the last window: rows 5 to 8, L6 and the three angles
    assert [[it.angles for it in items] for items in fitted[1:3]] == [[[]], []]  # fitted: the windows


def test_the_weights_of_one_path_and_support_share_the_design_of_their_trig_sums(monkeypatch):
    """Two weights of one path, L1 (sin(a) + cos(b)) and L1 (1 - sin(a) cos(b)) / cos(b)^2, over
    the same joint pool and length support: the design of the family that fits both (its
    columns and their factorisation) is made once, and each weight is found as it is."""
    from dimsym.symbolic.fitting import fit_trig_sums
    L1, a, b = sp.symbols("L1 a b")
    expected = [L1 * (sp.sin(a) + sp.cos(b)), L1 * (1 - sp.sin(a) * sp.cos(b)) / sp.cos(b) ** 2]
    items, geometry, joint = _trig_items(expected, {"L1": 0.4}, {"a": 0.3, "b": 1.1}, np.random.default_rng(3))
    factorisations = []
    svd = np.linalg.svd
    monkeypatch.setattr(np.linalg, "svd", lambda *args, **kw: factorisations.append(1) or svd(*args, **kw))
    found = [fit_trig_sums(it, [np.array([1])], geometry, joint)[0] for it in items]
    assert all(sp.simplify(f - e) == 0 for f, e in zip(found, expected))
    assert len(factorisations) == 1
