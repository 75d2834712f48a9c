"""Tests of the symbolic-search stage (dimsym.symbolic.search): hand examples, engine agreement, properties."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from dimsym.symbolic.algebra import Monomial
from dimsym.symbolic.search import DEFAULT_COEFFICIENTS, SearchSettings, find_monomials

LAM = np.array([0.7, 1.3, 0.45, 0.83])
ANG = np.array([0.3, 1.1])
ENGINES = ("indexed", "enumerate")


def mono(c, lengths, sines, cosines) -> Monomial:
    return Monomial(Fraction(c), tuple(lengths), tuple(sines), tuple(cosines))


def search_both(target, d, lengths, angles, **kw) -> list[Monomial]:
    """Both engines' results; asserts they are identical and returns them."""
    a = find_monomials(target, d, lengths, angles, SearchSettings(engine="indexed", **kw))
    b = find_monomials(target, d, lengths, angles, SearchSettings(engine="enumerate", **kw))
    assert a == b
    return a


def check_wellformed(found, target, lengths, angles, rel_tol=1e-9) -> None:
    """Distinct, sorted simplest first, and every one a real match."""
    assert len(set(found)) == len(found)
    assert found == sorted(found, key=lambda m: (m.complexity, m))
    for m in found:
        assert abs(m.value(lengths, angles) - target) <= rel_tol * abs(target)


# ------------------------------------------------------------- hand examples

@pytest.mark.parametrize("engine", ENGINES)
def test_square_of_a_length(engine):
    found = find_monomials(0.7**2, 2, LAM, ANG, SearchSettings(engine=engine))
    assert found[0] == mono(1, (2, 0, 0, 0), (0, 0), (0, 0))
    check_wellformed(found, 0.49, LAM, ANG)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_times_rl4_d1(engine):
    # the weight 2*RL4 of an MZ-type parameter (Khalil's RL4: one named length), d = 1
    lengths = np.array([0.35, 0.62, 1.08])            # D3, RL4, L2
    found = find_monomials(2 * lengths[1], 1, lengths, ANG, SearchSettings(engine=engine))
    assert found[0] == mono(2, (0, 1, 0), (0, 0), (0, 0))
    check_wellformed(found, 2 * lengths[1], lengths, ANG)
    # the dimension constrains the search: D3 * RL4 is not a d = 1 weight
    assert find_monomials(lengths[0] * lengths[1], 1, lengths, ANG, SearchSettings(engine=engine)) == []


@pytest.mark.parametrize("engine", ENGINES)
def test_inverted_tan_squared(engine):
    # beta = -tan(a1)^2 / lm has dimension m^-1; the caller searches 1/beta at d = 1
    lm, a = LAM[0], ANG[0]
    beta = -math.tan(a) ** 2 / lm
    found = find_monomials(1 / beta, 1, LAM, ANG, SearchSettings(engine=engine))
    assert found[0] == mono(-1, (1, 0, 0, 0), (-2, 0), (2, 0))
    check_wellformed(found, 1 / beta, LAM, ANG)


@pytest.mark.parametrize("engine", ENGINES)
def test_sin_squared_over_cos(engine):
    target = math.sin(ANG[1]) ** 2 / math.cos(ANG[1])
    expected = mono(1, (0, 0, 0, 0), (0, 2), (0, -1))
    assert find_monomials(target, 0, LAM, ANG, SearchSettings(engine=engine))[0] == expected
    # three alpha factors are needed: not reachable with two
    assert expected not in find_monomials(target, 0, LAM, ANG, SearchSettings(engine=engine, alpha_factors=2))


@pytest.mark.parametrize("engine", ENGINES)
def test_half_coefficient(engine):
    target = -0.5 * LAM[0] * LAM[3] * math.cos(ANG[0])
    found = find_monomials(target, 2, LAM, ANG, SearchSettings(engine=engine))
    assert found[0] == mono(Fraction(-1, 2), (1, 0, 0, 1), (0, 0), (1, 0))
    assert find_monomials(target, 2, LAM, ANG, SearchSettings(engine=engine, coefficients=(Fraction(1),))) == []


@pytest.mark.parametrize("engine", ENGINES)
def test_pure_number_without_lengths(engine):
    assert find_monomials(1.5, 0, np.array([]), np.array([]), SearchSettings(engine=engine)) == [
        mono(Fraction(3, 2), (), (), ())]
    target = -4 * math.sin(0.4)
    found = find_monomials(target, 0, np.array([]), np.array([0.4]), SearchSettings(engine=engine))
    assert found[0] == mono(-4, (), (1,), (0,))
    assert find_monomials(1.5, 1, np.array([]), np.array([0.4]), SearchSettings(engine=engine)) == []


def test_negative_length_and_angle_signs():
    lam, ang = np.array([-0.6, 1.17]), np.array([2.0])  # cos(2.0) < 0
    target = 3 * lam[0] * lam[1] * math.cos(2.0)        # positive, two negative factors
    assert search_both(target, 2, lam, ang)[0] == mono(3, (1, 1), (0,), (1,))
    target = 3 * lam[0] * lam[1]                         # negative, one negative factor
    assert search_both(target, 2, lam, ang)[0] == mono(3, (1, 1), (0,), (0,))
    assert search_both(-target, 2, lam, ang)[0] == mono(-3, (1, 1), (0,), (0,))


def test_special_inputs():
    assert find_monomials(0.0, 1, LAM, ANG) == []
    assert find_monomials(math.nan, 1, LAM, ANG) == []
    assert find_monomials(math.inf, 0, LAM, ANG, SearchSettings(engine="enumerate")) == []
    with pytest.raises(ValueError):
        find_monomials(1.0, 3, LAM, ANG)
    with pytest.raises(ValueError):
        find_monomials(1.0, -1, LAM, ANG)
    with pytest.raises(ValueError):
        find_monomials(1.0, 1, LAM, ANG, SearchSettings(length_factors=4))  # parity of d
    with pytest.raises(ValueError):
        SearchSettings(engine="fast")


def test_max_matches_keeps_the_simplest():
    lam = np.array([0.8, 0.8, 1.1])
    every = find_monomials(0.64, 2, lam, ANG)
    assert len(every) > 3
    assert find_monomials(0.64, 2, lam, ANG, max_matches=3) == every[:3]


# ------------------------------------------------------- engine agreement

GRID = [
    # (lengths, angles, monomial, alpha_factors, length_factors)
    (LAM, ANG, mono(1, (2, 0, 0, 0), (0, 0), (0, 0)), 3, None),
    (LAM, ANG, mono(Fraction(2, 3), (1, 1, 0, -1), (1, 0), (0, -1)), 3, None),
    (LAM, ANG, mono(-3, (0, 1, 0, 0), (0, -1), (-1, 0)), 2, 3),
    (LAM, ANG, mono(Fraction(3, 4), (1, 0, 0, -1), (0, 2), (1, 0)), 3, 2),
    (LAM, ANG, mono(1, (1, 1, -1, 0), (0, 0), (0, 0)), 2, 3),
    (LAM, ANG, mono(1, (3, 1, 0, -2), (0, 0), (0, 0)), 1, 6),   # |e|_1 = 6: needs n = 6
    (np.array([1.4]), np.array([]), mono(Fraction(1, 4), (1,), (), ()), 4, 5),
]


@pytest.mark.parametrize("lengths, angles, m, np_alpha, n", GRID)
def test_engines_agree_on_grid(lengths, angles, m, np_alpha, n):
    d = sum(m.lengths)
    target = m.value(lengths, angles)
    found = search_both(target, d, lengths, angles, alpha_factors=np_alpha, length_factors=n)
    assert m in found
    check_wellformed(found, target, lengths, angles)


def test_limits_exclude_equally():
    # L0 L1 L2 / L3^2 has d = 1 and |e|_1 = 5: out of reach with n = 3, found with n = 5
    m = mono(1, (1, 1, 1, -2), (0, 0), (0, 0))
    target = m.value(LAM, ANG)
    assert m not in search_both(target, 1, LAM, ANG, alpha_factors=1, length_factors=3)
    assert m in search_both(target, 1, LAM, ANG, alpha_factors=1, length_factors=5)


def test_equal_lengths_give_every_match():
    lam = np.array([0.8, 0.8, 1.1])
    found = search_both(0.64, 2, lam, ANG, alpha_factors=2)
    for e in [(2, 0, 0), (1, 1, 0), (0, 2, 0)]:
        assert mono(1, e, (0, 0), (0, 0)) in found
    check_wellformed(found, 0.64, lam, ANG)


def test_quarter_pi_gives_every_match():
    lam, ang = np.array([0.9, 1.7]), np.array([math.pi / 4, 0.5])
    target = lam[0] * math.sin(math.pi / 4)
    found = search_both(target, 1, lam, ang)
    for s, t in [(1, 0), (0, 1), (2, -1), (-1, 2)]:
        assert mono(1, (1, 0), (s, 0), (t, 0)) in found
    for s, t in [(3, 0), (2, 1), (1, 2), (0, 3)]:   # 2 sin^3 = sin at pi/4
        assert mono(2, (1, 0), (s, 0), (t, 0)) in found
    assert mono(Fraction(1, 2), (1, 0), (-1, 0), (0, 0)) in found
    check_wellformed(found, target, lam, ang)


# ------------------------------------------------------------ properties

@st.composite
def geometry_and_monomial(draw):
    """Random lengths and angles and a random raw product within the search limits."""
    nl = draw(st.integers(1, 6))
    q = draw(st.integers(0, 3))
    lam = np.array(draw(st.lists(st.floats(0.05, 2.0), min_size=nl, max_size=nl)))
    quarter = st.integers(-2, 1)
    offset = st.floats(0.1, math.pi / 2 - 0.1)
    ang = np.array([draw(quarter) * math.pi / 2 + draw(offset) for _ in range(q)])
    d = draw(st.integers(0, 2))
    n_alpha = draw(st.integers(0, 3))
    n = d + 2 * draw(st.integers(0, 1))
    # a raw Eq. (16) candidate: alpha indices and an ordered tuple of lengths
    a_idx = draw(st.lists(st.integers(0, 4 * q), min_size=n_alpha, max_size=n_alpha))
    l_idx = draw(st.lists(st.integers(0, nl - 1), min_size=n, max_size=n))
    lam_exp = [0] * nl
    for j, k in enumerate(l_idx):
        lam_exp[k] += 1 if j < (n + d) // 2 else -1
    sines, cosines = [0] * q, [0] * q
    for i in a_idx:
        if i == 0:
            continue
        power, f = (1, i - 1) if i <= 2 * q else (-1, i - 1 - 2 * q)
        (sines if f % 2 == 0 else cosines)[f // 2] += power
    c = draw(st.sampled_from(DEFAULT_COEFFICIENTS)) * draw(st.sampled_from([1, -1]))
    return lam, ang, mono(c, lam_exp, sines, cosines), d, n_alpha, n


@settings(max_examples=50, deadline=None)
@given(geometry_and_monomial())
def test_random_monomial_is_found(case):
    lam, ang, m, d, n_alpha, n = case
    target = m.value(lam, ang)
    kw = dict(alpha_factors=n_alpha, length_factors=n)
    found = find_monomials(target, d, lam, ang, SearchSettings(**kw), max_matches=10**6)
    assert m in found
    check_wellformed(found, target, lam, ang)
    if lam.size <= 4:
        assert found == find_monomials(target, d, lam, ang, SearchSettings(engine="enumerate", **kw), max_matches=10**6)


@settings(max_examples=30, deadline=None)
@given(geometry_and_monomial())
def test_to_sympy_evaluates_to_value(case):
    lam, ang, m, *_ = case
    ls = sympy.symbols(f"L0:{lam.size}")
    gs = sympy.symbols(f"g0:{ang.size}")
    expr = m.to_sympy(ls, gs)
    subs = dict(zip(ls, lam.tolist())) | dict(zip(gs, ang.tolist()))
    assert float(expr.subs(subs)) == pytest.approx(m.value(lam, ang), rel=1e-12)


def test_complexity():
    assert mono(1, (2, 0), (0,), (0,)).complexity == 2
    assert mono(-1, (1, 0), (-2,), (2,)).complexity == 5
    assert mono(Fraction(-1, 2), (0, 0), (0,), (0,)).complexity == 1


def test_a_search_too_large_to_tabulate_is_refused_before_it_allocates():
    """200 lengths at d = 2 would be a half of 270 M entries (about 10 GB): refused at once."""
    from dimsym.symbolic.search import MAX_TABLE_ENTRIES, TableTooLarge
    lengths = np.linspace(0.1, 2.0, 200)
    with pytest.raises(TableTooLarge, match="entries"):
        find_monomials(0.5, 2, lengths, ANG)
    assert len(find_monomials(0.5, 2, lengths[:40], ANG)) >= 0  # 40 lengths: 0.5 M entries, searched
    assert MAX_TABLE_ENTRIES < 270_000_000
