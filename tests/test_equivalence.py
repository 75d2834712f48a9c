"""Corollary 6 (1994): two base sets are equivalent iff b = M a, M constant and nonsingular.

Asserted against things built independently of the code under test: sets made by hand
from a known M (M must come out exactly), rows known to lie outside the row space, and
the PUMA 560 set with another split, whose M is checked by exact sympy algebra
(M a - b expands to zero in the standard parameters)."""
import dataclasses
import json

import pytest
import sympy as sp

import dimsym
from dimsym.cli import main
from dimsym.pipeline import candidate_orders, numeric_stage, split_by

from conftest import CASES


@pytest.fixture(scope="module")
def puma():
    mech = dimsym.load(CASES / "puma560.yaml")
    return mech, dimsym.analyze(mech)


def _data(result) -> dict:
    return result.to_dict() if hasattr(result, "to_dict") else result.to_json()


def _hand_set(exprs: dict[str, sp.Expr]) -> dict:
    return {"n_base": len(exprs), "base_parameters": [{"name": n, "expression": sp.sstr(sp.expand(e))}
                                                      for n, e in exprs.items()]}


def test_hand_made_combinations_give_m_exactly(puma):
    mech, result = puma
    a = result.expressions
    names = list(a)
    D3, RL3 = sp.symbols("D3 RL3")
    M = sp.eye(len(names))
    M[0, 1] = 1  # b0 = a0 + a1
    M[1, 2] = -1  # b1 = a1 - a2
    M[2, 2] = sp.Rational(3, 7)  # b2 = 3/7 a2
    M[6, 6] = D3  # a named-length factor
    M[8, 6] = -2 * RL3  # added with a length weight
    M[35, 0], M[35, 35] = sp.Rational(-5, 2), 2
    b = {f"B{i}": sum(M[i, j] * a[n] for j, n in enumerate(names)) for i in range(len(names))}
    eq = dimsym.equivalence(result, _hand_set(b), mech)
    assert eq.equivalent and not eq.numeric_entries
    assert sp.simplify(eq.M - M) == sp.zeros(len(names), len(names))
    assert eq.status[6][6] == "symbolic" and eq.status[2][2] == "exact"


@pytest.mark.parametrize("outsider", ["M1", "XX2"])
def test_a_row_from_outside_is_refused_and_named(puma, outsider):
    """M1 has no effect on the PUMA 560; XX2 alone is no combination of the base set
    (XXR2 = XX2 - YY2 - ...)."""
    mech, result = puma
    b = dict(result.expressions)
    replaced = "ZZR1"
    b[replaced + "'"] = sp.Symbol(outsider)
    del b[replaced]
    eq = dimsym.equivalence(result, _hand_set(b), mech)
    assert not eq.equivalent
    assert eq.not_in_a == [replaced + "'"]  # the row of B that is no combination of A
    assert eq.not_in_b == [replaced]  # and the row of A that B lost
    assert not eq.check_b.ok and eq.check_a.ok
    assert "not combinations of A: ZZR1'" in eq.verdict()


def test_a_set_of_another_size_is_not_equivalent(puma):
    mech, result = puma
    b = dict(list(result.expressions.items())[:-1])
    eq = dimsym.equivalence(result, _hand_set(b), mech)
    assert not eq.equivalent and not eq.not_in_a and eq.not_in_b == [list(result.expressions)[-1]]
    assert "sizes differ (36 and 35)" in eq.verdict()


def test_puma_set_with_another_split_is_equivalent_with_an_exact_m(puma):
    mech, result = puma
    nb, W = numeric_stage(mech)
    other = split_by(W, nb, candidate_orders(mech)[1])  # distal-first: other leads
    dependent = tuple(nb.names[k] for k in other.dependent)
    mech_b = dataclasses.replace(mech, options=dataclasses.replace(mech.options, dependent=dependent))
    result_b = dimsym.analyze(mech_b)
    assert {p.lead for p in result_b.base_parameters} != {p.lead for p in result.base_parameters}
    eq = dimsym.equivalence(_data(result), _data(result_b), mech)
    assert eq.equivalent and not eq.numeric_entries and eq.checked_at >= 3
    a = sp.Matrix(list(result.expressions.values()))
    b = sp.Matrix(list(result_b.expressions.values()))
    assert sp.simplify(sp.expand(eq.M * a - b)) == sp.zeros(len(b), 1)
    assert sp.simplify(eq.M.det()) != 0


def test_cli_equiv_table_json_and_exit_codes(tmp_path, capsys):
    case = str(CASES / "planar2r.yaml")
    a = tmp_path / "a.json"
    main(["run", case, "--json", str(a)])
    hand = {"base_parameters": [{"name": n, "expression": e} for n, e in (
        ("P1", "ZZ1 + L1**2*M2 + 2*ZZ2"), ("P2", "L1*(MX1 + L1*M2)"), ("P3", "MY1"), ("P4", "ZZ2"),
        ("P5", "MX2 - MY2"), ("P6", "MY2"))]}
    b = tmp_path / "b.json"
    b.write_text(json.dumps(hand))
    capsys.readouterr()
    assert main(["equiv", case, str(a), str(b)]) == 0
    text = capsys.readouterr().out
    assert "P1 = ZZR1 + 2*ZZ2" in text and "P2 = L1*MXR1" in text and "P5 = MX2 - MY2" in text
    assert "equivalent: b = M a" in text
    out = tmp_path / "eq.json"
    assert main(["equiv", case, str(a), str(b), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["equivalent"] and data["M"]["entries"][1][1] == "L1" and data["M"]["status"][1][1] == "symbolic"
    hand["base_parameters"][2]["expression"] = "MY1 + XX2"
    b.write_text(json.dumps(hand))
    capsys.readouterr()
    assert main(["equiv", case, str(a), str(b), "--json", "-"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert not data["equivalent"] and data["not_combinations_of_a"] == ["P3"]
    assert main(["equiv", case, str(a), str(tmp_path / "missing.json")]) == 2


def test_a_row_right_at_the_nominal_geometry_only_is_named(puma):
    """The PUMA file has D3 = RL4 = 0.4318: MX2 + RL4*(M3 + ... + M6) equals MXR2 there, nowhere else."""
    mech, result = puma
    b = dict(result.expressions)
    D3, RL4 = sp.symbols("D3 RL4")
    b["MXR2"] = b["MXR2"].subs(D3, RL4)
    eq = dimsym.equivalence(result, _hand_set(b), mech)
    assert not eq.equivalent and not eq.not_in_a
    assert eq.nominal_only_a == ["MXR2"] and eq.nominal_only_b == ["MXR2"]
    assert "combinations of A at the nominal geometry only: MXR2" in eq.verdict()


def test_entries_of_numeric_rows_stay_numeric_and_are_said_to_be(puma):
    """The mass-first distal-first split of the PUMA 560 leaves numeric weights: the rows of
    M for those base parameters hold at the nominal geometry only and are marked so."""
    mech, result = puma
    nb, W = numeric_stage(mech)
    other = split_by(W, nb, candidate_orders(mech)[3])
    mech_b = dataclasses.replace(mech, options=dataclasses.replace(
        mech.options, dependent=tuple(nb.names[k] for k in other.dependent)))
    result_b = dimsym.analyze(mech_b)
    numeric_rows = {p.name for p in result_b.base_parameters if any(t.status == "numeric" for t in p.terms)}
    assert numeric_rows
    eq = dimsym.equivalence(result, result_b, mech)
    assert eq.equivalent
    assert {b for b, _ in eq.numeric_entries} == numeric_rows
    text = "\n".join(eq.lines())
    assert "[x] a numeric entry" in text and "numeric in part" in text


def test_the_python_api_is_the_function_even_after_its_module_is_imported():
    """`dimsym.equivalence` is the function, whatever was imported before (a module of the
    same name would shadow it)."""
    import importlib
    importlib.import_module("dimsym.theory.equiv")
    assert callable(dimsym.equivalence) and dimsym.equivalence.__name__ == "equivalence"


def test_equiv_reads_a_robot_file_with_the_import_options_run_had(tmp_path):
    """A result of an MJCF run with --friction could not be compared: equiv had no import options,
    and its error named those of check. It has them now."""
    from dimsym.cli import main
    pytest.importorskip("mujoco")
    source, out = CASES / "mjcf" / "arm.xml", tmp_path / "a.json"
    assert main(["run", str(source), "--friction", "viscous", "--json", str(out), "--redraws", "1"]) == 0
    assert main(["equiv", str(source), str(out), str(out), "--friction", "viscous"]) == 0
    assert main(["equiv", str(source), str(out), str(out)]) == 2
