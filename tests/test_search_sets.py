"""Which constants a weight's monomial search covers (dimsym.symbolic.monomials.resolve_monomial): its
path first, then, when the tables of all the constants would be large, only the constants
the weight changes with, and none beyond the path when the path held them all."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym import pipeline
from dimsym.numeric.geometry import Geometry
from dimsym.symbolic import monomials
from dimsym.symbolic import weights as symbolic
from dimsym.symbolic.monomials import SearchedSets, WeightToMatch
from dimsym.symbolic.search import MAX_TABLE_ENTRIES, SMALL_TABLES, table_halves

from conftest import CASES

N_LENGTHS = 40  # enough for the length table of all of them to be large at d = 2
ANGLES = {"t1": 0.3, "t2": 0.7, "t3": 1.1}  # and for the angle table to be large too (no weight uses them)


def geometry() -> Geometry:
    rng = np.random.default_rng(1)
    return Geometry({f"L{k}": float(rng.uniform(0.1, 0.9)) for k in range(N_LENGTHS)}, dict(ANGLES), (), ())


def weight_and_targets(g: Geometry, weight, n_redraws: int = 3):
    """The weight (a function of the constants) at the nominal geometry and at re-drawn ones."""
    rng = np.random.default_rng(2)
    redrawn = [g.redraw(rng, wide=True) for _ in range(n_redraws)]
    return weight(g.values), [(r, weight(r)) for r in redrawn]


class _Sizes(list):
    searches: list


@pytest.fixture
def searched(monkeypatch):
    """The number of lengths of every monomial search made (and .searches: the lengths and
    length factors of each)."""
    sizes = _Sizes()
    search = monomials.find_candidates

    def recorded(target, dimension, lengths, angles, settings):
        sizes.append(len(lengths))
        searches.append((tuple(lengths), settings.length_factors))
        return search(target, dimension, lengths, angles, settings)

    searches: list[tuple] = []
    sizes.searches = searches

    monkeypatch.setattr(monomials, "find_candidates", recorded)
    return sizes


def test_the_tables_of_every_length_are_large_here():
    """Precondition of the tests below: a search over all 40 lengths and 3 angles is one that
    is narrowed (both halves large), and one over the lengths alone is not (a few entries
    matched into the large table: cheap)."""
    small, large = sorted(table_halves(N_LENGTHS, len(ANGLES), 2, 4))
    assert small > SMALL_TABLES and monomials.PATH_TABLE_ENTRIES < large <= MAX_TABLE_ENTRIES
    assert min(table_halves(N_LENGTHS, 0, 2, 4)) <= SMALL_TABLES


def test_a_large_search_with_few_entries_to_match_never_asks_what_a_weight_depends_on():
    """40 lengths and no angle: the length table is large, but a search over it is cheap,
    while finding what a weight depends on costs one re-drawn W per constant."""
    g = Geometry(dict(geometry().lengths), {}, (), ())
    value, targets = weight_and_targets(g, lambda v: v["L1"] ** 2 + v["L2"] * v["L3"])

    def never():
        raise AssertionError("asked")

    expr, _ = monomials.resolve_monomial(WeightToMatch(value, 2, targets), g,
                                         sets=SearchedSets(within={"L1", "L2", "L3"}, depends_on=never))
    assert expr is None


def test_a_sum_on_its_path_is_not_searched_beyond_the_path(searched):
    """L1^2 + L2 L3 is no monomial. It changes with L1, L2, L3 only, all on its path: no
    search over the other 37 lengths (a monomial in one of them cannot match it)."""
    g = geometry()
    value, targets = weight_and_targets(g, lambda v: v["L1"] ** 2 + v["L2"] * v["L3"])
    asked = []
    depends_on = lambda: asked.append(1) or {"L1", "L2", "L3"}  # noqa: E731
    expr, _ = monomials.resolve_monomial(WeightToMatch(value, 2, targets), g,
                                         sets=SearchedSets(within={"L1", "L2", "L3"}, depends_on=depends_on))
    assert expr is None and asked == [1]
    assert searched and max(searched) == 3
    assert len(set(searched.searches)) == len(searched.searches)  # the path once, not again as the last set


def test_without_what_it_depends_on_every_length_is_searched(searched):
    """The control of the test above: the same weight with depends_on unknown is searched
    over all 40 lengths."""
    g = geometry()
    value, targets = weight_and_targets(g, lambda v: v["L1"] ** 2 + v["L2"] * v["L3"])
    expr, _ = monomials.resolve_monomial(WeightToMatch(value, 2, targets), g,
                                         sets=SearchedSets(within={"L1", "L2", "L3"}, depends_on=lambda: None))
    assert expr is None and max(searched) == N_LENGTHS


def test_a_weight_beyond_its_path_is_found_over_what_it_depends_on(searched):
    """2 L3 L30 with L30 off the path {L1, L2, L3}: found over {L3, L30}, never over all."""
    g = geometry()
    value, targets = weight_and_targets(g, lambda v: 2 * v["L3"] * v["L30"])
    expr, _ = monomials.resolve_monomial(WeightToMatch(value, 2, targets), g,
                                         sets=SearchedSets(within={"L1", "L2", "L3"}, depends_on=lambda: {"L3", "L30"}))
    assert sp.expand(expr - 2 * sp.Symbol("L3") * sp.Symbol("L30")) == 0
    assert max(searched) == 3


def test_small_tables_never_ask_what_a_weight_depends_on():
    """With few lengths the search over all of them is cheap: depends_on is not asked."""
    g = Geometry({"A": 0.3, "B": 0.7, "C": 0.45}, {}, (), ())
    value, targets = weight_and_targets(g, lambda v: v["A"] ** 2 + v["B"] * v["C"])

    def never():
        raise AssertionError("asked")

    expr, _ = monomials.resolve_monomial(WeightToMatch(value, 2, targets), g,
                                         sets=SearchedSets(within={"A"}, depends_on=never))
    assert expr is None


def khalil_weights(mech) -> dict[tuple[str, str], sp.Expr]:
    """(base parameter, standard parameter) -> the weight of the one in the other, from
    Gautier & Khalil's rules (tests/khalil.py)."""
    from khalil import regrouped_base
    constants = {sp.Symbol(n) for n in mech.geometry}
    return {(name, str(p)): rule.diff(p) for name, rule in regrouped_base(mech).items()
            for p in rule.free_symbols - constants}


def verified_weights(result) -> dict[tuple[str, str], sp.Expr]:
    """(base parameter, standard parameter) -> the weight, for the verified terms."""
    return {(p.name, t.parameter): t.weight for p in result.base_parameters for t in p.terms
            if t.status.value == "verified"}


def test_a_tree_searched_over_what_each_weight_depends_on_gives_khalils_weights(monkeypatch, searched):
    """Monomials only (no fits), on the classical split. Every path table refused (PATH_TABLE_ENTRIES = 0) and every
    full one counted as large: each weight of the two-armed torso is searched over the
    constants found to move it alone. Each weight it finds is Gautier & Khalil's, and it
    finds as many as the search over every constant."""
    from test_pipeline import identical
    orders = pipeline.candidate_orders
    monkeypatch.setattr(pipeline, "candidate_orders", lambda mech: orders(mech)[:1])  # Khalil's split alone
    mech = dimsym.load(CASES / "torso_two_arms.yaml")
    usual = dimsym.analyze(mech, sums=False)
    monkeypatch.setattr(monomials, "PATH_TABLE_ENTRIES", 0)
    monkeypatch.setattr(monomials, "table_halves", lambda *args: (SMALL_TABLES + 1, SMALL_TABLES + 1))
    searched.clear()
    narrowed = dimsym.analyze(mech, sums=False)
    rules = khalil_weights(mech)
    found = verified_weights(narrowed)
    assert len(found) == len(verified_weights(usual))
    assert sum(bool(w.free_symbols) for w in found.values()) > 10
    for key, weight in found.items():
        assert identical(weight, rules[key], mech.angles), (key, weight, rules[key])
    assert max(searched) < len(mech.lengths)  # no weight depends on all four lengths


def test_with_the_open_fits_a_large_search_past_the_path_waits_for_them(monkeypatch):
    """Every search over all constants counted as large: none is made before the fits, and
    after them only for the weights they left; the set is still Khalil's."""
    from test_pipeline import identical

    from khalil import regrouped_base
    events = []
    resolve, fit_separated = symbolic.resolve_monomial, symbolic.fit_separated

    def recorded(weight, geometry, settings, sets):
        expr, rejected = resolve(weight, geometry, settings, sets)
        events.append((sets.parts, expr is not None))
        return expr, rejected

    monkeypatch.setattr(symbolic, "resolve_monomial", recorded)
    monkeypatch.setattr(symbolic, "fit_separated", lambda *args: events.append("fits") or fit_separated(*args))
    monkeypatch.setattr(monomials, "table_halves", lambda *args: (SMALL_TABLES + 1, monomials.PATH_TABLE_ENTRIES + 1))
    mech = dimsym.load(CASES / "torso_two_arms.yaml")
    result = dimsym.analyze(mech)
    fits = events.index("fits")  # the first separated fit
    searches = [e for e in events[fits:] if e != "fits"]
    assert fits > 0 and all(parts == ("path",) for parts, _ in events[:fits])
    assert all(parts == ("past",) for parts, _ in searches)
    rules = regrouped_base(mech)
    assert sorted(result.expressions) == sorted(rules)
    for key, rule in rules.items():
        assert identical(result.expressions[key], rule, mech.angles), (key, result.expressions[key], rule)
