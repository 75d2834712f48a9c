"""End to end on the shipped cases, against independent answers: hand derivations, the
published RX-90 set, the reference base-parameter counts and the row space of W."""
import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.errors import InputError
from dimsym.pipeline import numeric_stage

from conftest import CASES

S = sp.symbols
# base-parameter counts of tests/data/reference/README.md (rank of W, g along -z0)
REFERENCE_COUNTS = {
    "puma560": 36, "puma560_friction": 52, "puma560_dh": 36, "puma560_dh_friction": 52,
    "rx90": 36, "rx90_friction": 52, "rx90_generic": 36, "rx90_generic_friction": 52,
    "stanford": 33, "stanford_friction": 49, "scara": 8, "scara_friction": 19,
    "kuka_iiwa": 43, "kuka_iiwa_friction": 62,
    "planar2r": 6, "planar2r_horizontal": 4, "planar3r": 9, "planar3r_horizontal": 7,
}
OPEN_CASES = sorted(p.stem for p in CASES.glob("*.yaml") if not dimsym.load(p).closures)


def expressions(result) -> dict[str, sp.Expr]:
    return {k: sp.expand(v) for k, v in result.expressions.items()}


def test_planar_2r_matches_the_hand_derivation():
    L1, M2, ZZ1, MX1 = S("L1 M2 ZZ1 MX1")
    got = expressions(dimsym.analyze(CASES / "planar2r.yaml"))
    assert got == {"ZZR1": ZZ1 + L1**2 * M2, "MXR1": MX1 + L1 * M2, "MY1": S("MY1"),
                   "ZZ2": S("ZZ2"), "MX2": S("MX2"), "MY2": S("MY2")}


def test_planar_3r_matches_the_hand_derivation():
    """Masses of the distal links move to the proximal joints: Chen's mass transfer."""
    L1, L2, M2, M3 = S("L1 L2 M2 M3")
    got = expressions(dimsym.analyze(CASES / "planar3r.yaml"))
    assert got["ZZR1"] == sp.expand(S("ZZ1") + L1**2 * (M2 + M3))
    assert got["MXR1"] == sp.expand(S("MX1") + L1 * (M2 + M3))
    assert got["ZZR2"] == S("ZZ2") + L2**2 * M3
    assert got["MXR2"] == S("MX2") + L2 * M3
    assert set(got) == {"ZZR1", "MXR1", "MY1", "ZZR2", "MXR2", "MY2", "ZZ3", "MX3", "MY3"}


def rx90_published(armature: bool) -> dict[str, sp.Expr]:
    """Khalil's regrouped RX-90 set as published (tests/data/reference/README.md)."""
    D3, RL4 = S("D3 RL4")
    P = {n: sp.Symbol(n) for n in [f"{k}{j}" for j in range(1, 7) for k in
                                   ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M", "IA")]}
    m36, m46 = sum(P[f"M{j}"] for j in range(3, 7)), sum(P[f"M{j}"] for j in range(4, 7))
    ia = (lambda j: P[f"IA{j}"]) if armature else (lambda j: 0)
    out = {"ZZR1": P["ZZ1"] + P["YY2"] + P["YY3"] + D3**2 * m36 + ia(1),
           "XXR2": P["XX2"] - P["YY2"] - D3**2 * m36, "XY2": P["XY2"], "XZR2": P["XZ2"] - D3 * P["MZ3"],
           "YZ2": P["YZ2"], "ZZR2": P["ZZ2"] + D3**2 * m36 + ia(2), "MXR2": P["MX2"] + D3 * m36, "MY2": P["MY2"],
           "XXR3": P["XX3"] - P["YY3"] + P["YY4"] + 2 * RL4 * P["MZ4"] + RL4**2 * m46,
           "XY3": P["XY3"], "XZ3": P["XZ3"], "YZ3": P["YZ3"],
           "ZZR3": P["ZZ3"] + P["YY4"] + 2 * RL4 * P["MZ4"] + RL4**2 * m46, "MX3": P["MX3"],
           "MYR3": P["MY3"] + P["MZ4"] + RL4 * m46,
           "XXR4": P["XX4"] - P["YY4"] + P["YY5"], "ZZR4": P["ZZ4"] + P["YY5"], "MYR4": P["MY4"] - P["MZ5"],
           "XXR5": P["XX5"] - P["YY5"] + P["YY6"], "ZZR5": P["ZZ5"] + P["YY6"], "MYR5": P["MY5"] + P["MZ6"],
           "XXR6": P["XX6"] - P["YY6"], "ZZ6": P["ZZ6"], "MX6": P["MX6"], "MY6": P["MY6"]}
    for j in (4, 5, 6):
        out.update({f"XY{j}": P[f"XY{j}"], f"XZ{j}": P[f"XZ{j}"], f"YZ{j}": P[f"YZ{j}"], f"MX{j}": P[f"MX{j}"]})
    if armature:
        out.update({f"IA{j}": P[f"IA{j}"] for j in range(3, 7)})
    return {k: sp.expand(v) for k, v in out.items()}


@pytest.mark.parametrize("case", ["rx90", "rx90_generic"])
def test_rx90_reproduces_the_published_set(case):
    """rx90.yaml has D3 = RL4 = 0.45: D3^2, D3*RL4 and RL4^2 all match at the nominal
    geometry, and the re-drawn geometries must pick the right one."""
    result = dimsym.analyze(CASES / f"{case}.yaml")
    assert expressions(result) == rx90_published(armature=False)
    assert result.status_counts()["verified"] == sum(len(p.terms) - 1 for p in result.base_parameters)


def test_rx90_with_armature_merges_ia1_and_ia2():
    mech = dimsym.load(CASES / "rx90_friction.yaml")
    got = expressions(dimsym.analyze(mech))
    published = rx90_published(armature=True)
    assert {k: v for k, v in got.items() if not k.startswith(("FV", "FC"))} == published
    assert sorted(k for k in got if k.startswith(("FV", "FC"))) == sorted(
        f"{p}{j}" for p in ("FV", "FC") for j in range(1, 7)
    )


def test_puma560_sums_of_squares_come_out_right():
    """The paper's search fails on the PUMA 560 (sums of squared lengths). Here such a
    weight is either exact or numeric, never a wrong monomial."""
    D3, RL3, D4, RL4 = S("D3 RL3 D4 RL4")
    result = dimsym.analyze(CASES / "puma560.yaml")
    assert result.n_base == 36
    got = expressions(result)
    assert got["ZZR1"].coeff(S("M3")) == D3**2 + RL3**2
    assert sp.expand(got["XXR3"].coeff(S("M4")) - (RL4**2 - D4**2)) == 0
    assert result.status_counts()["numeric"] == 0


@pytest.mark.parametrize("case", OPEN_CASES)
def test_every_open_case_is_fully_verified_and_a_correct_set(case):
    result = dimsym.analyze(CASES / f"{case}.yaml")
    if case in REFERENCE_COUNTS:
        assert result.n_base == REFERENCE_COUNTS[case]
    counts = result.status_counts()
    assert counts["nominal-only"] == counts["numeric"] == 0, result.unresolved
    report = check_result(result.mechanism, json.loads(result.to_json()))
    assert report.ok, report.lines()


def _beta_svd(W: np.ndarray, independent: list[int], dependent: list[int]) -> np.ndarray:
    """beta from the null space of W as in the paper: beta = -V21 V22^-1 (Eqs. 4-6)."""
    cols = independent + dependent
    norms = np.linalg.norm(W[:, cols], axis=0)
    _, _, Vt = np.linalg.svd(W[:, cols] / norms)
    V2 = Vt[len(independent):].T  # null space: the last n - r right singular vectors
    V21, V22 = V2[:len(independent)], V2[len(independent):]
    return -V21 @ np.linalg.inv(V22) / norms[:len(independent)][:, None] * norms[len(independent):][None, :]


def test_svd_and_qr_weights_agree():
    """The QR weights of the pipeline equal the paper's, from W's null space by SVD."""
    nb, W = numeric_stage(dimsym.load(CASES / "puma560_friction.yaml"))
    np.testing.assert_allclose(_beta_svd(W, nb.independent, nb.dependent), nb.beta, atol=1e-9)


def test_a_forced_dependent_set_is_honoured(write_case):
    text = (CASES / "planar2r.yaml").read_text() + "options: {dependent: [ZZ1]}\n"
    result = dimsym.analyze(write_case(text))
    got = expressions(result)
    L1, M2 = S("L1 M2")
    assert "ZZ1" not in {p.lead for p in result.base_parameters}
    assert got["MR2"] == S("M2") + S("ZZ1") / L1**2  # the weight of m^-2, found by inversion
    assert check_result(result.mechanism, result.to_dict()).ok


def test_check_names_a_wrong_expression():
    mech = dimsym.load(CASES / "planar2r.yaml")
    data = dimsym.analyze(mech).to_dict()
    data["base_parameters"][0]["expression"] = "ZZ1 + L1*M2"  # a dimensionally wrong weight
    report = check_result(mech, data)
    assert not report.ok
    assert all("ZZR1" in c.outside for c in report.checks)


SERIAL_MDH = [c for c in OPEN_CASES if dimsym.load(CASES / f"{c}.yaml").convention == "mdh"]


@pytest.mark.parametrize("case", SERIAL_MDH)
def test_searched_expressions_equal_khalils_closed_form_rules(case):
    """tests/khalil.py applies Gautier & Khalil's regrouping rules symbolically, with no
    numeric base and no search: every searched expression must equal its rule."""
    from khalil import regrouped_base
    mech = dimsym.load(CASES / f"{case}.yaml")
    rules = regrouped_base(mech)
    got = dimsym.analyze(mech).expressions
    assert sorted(got) == sorted(rules)
    for key, rule in rules.items():
        assert identical(got[key], rule, mech.angles), (key, got[key], rule)


def long_chain(n: int) -> str:
    """An n-joint MDH chain with twists -pi/2, pi/2, 0, pi/2 in turn and every a_j, d_j a
    named length of its own (values from a seeded draw)."""
    rng = np.random.default_rng(3)
    lengths, rows = {}, []
    for j in range(1, n + 1):
        lengths[f"D{j}"] = round(float(rng.uniform(0.05, 0.4)), 4)
        a = "0"
        if j > 1:
            lengths[f"A{j}"] = round(float(rng.uniform(0.05, 0.4)), 4)
            a = f"A{j}"
        parent = "base" if j == 1 else f"b{j - 1}"
        twist = ("pi/2", "-pi/2", "pi/2", "0")[j % 4]
        rows.append(f"  - {{name: b{j}, parent: {parent}, joint: revolute, alpha: {twist}, a: {a}, "
                    f"theta: q, d: D{j}}}")
    values = [f"  {k}: {v}" for k, v in lengths.items()]
    return "\n".join([f"name: chain{n}", "convention: mdh", "gravity: [0, 0, -9.81]", "lengths:", *values,
                      "bodies:", *rows]) + "\n"


@pytest.mark.slow
def test_a_long_chain_equals_khalils_rules(write_case):
    """16 joints: the weight of M16 in ZZR1 is a sum over the first lengths only, on a path of
    31 lengths (496 monomials of degree 2); every weight must still come out as its rule."""
    from khalil import regrouped_base
    mech = dimsym.load(write_case(long_chain(16)))
    rules = regrouped_base(mech)
    result = dimsym.analyze(mech)
    assert all(t.status.value == "verified" for p in result.base_parameters for t in p.terms)
    got = result.expressions
    assert sorted(got) == sorted(rules)
    for key, rule in rules.items():
        assert identical(got[key], rule, mech.angles), (key, got[key], rule)


def identical(a: sp.Expr, b: sp.Expr, angles) -> bool:
    """a == b as functions (sin^2 + cos^2 = 1 allowed): with sin t = 2u/(1+u^2) and
    cos t = (1-u^2)/(1+u^2) for each named angle t, a - b cancels to 0."""
    d = sp.expand(a - b)
    if d == 0:
        return True
    half = {}
    for t in angles:
        u = sp.Symbol(f"u_{t}")
        half[sp.sin(sp.Symbol(t))] = 2 * u / (1 + u**2)
        half[sp.cos(sp.Symbol(t))] = (1 - u**2) / (1 + u**2)
    return sp.cancel(sp.together(d.xreplace(half))) == 0


def test_origin_rows_give_the_same_base_set_as_mdh(write_case):
    """The planar 2R written with URDF-style origins (xyz, rpy) instead of MDH keys."""
    text = """\
gravity: [0, -9.81, 0]
lengths: {L1: 0.5}
bodies:
  - {name: "1", parent: base, joint: revolute, origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}}
  - {name: "2", parent: "1", joint: revolute, origin: {xyz: [L1, 0, 0]}}
"""
    got = expressions(dimsym.analyze(write_case(text)))
    assert got == expressions(dimsym.analyze(CASES / "planar2r.yaml"))


def test_massless_bodies_have_no_parameters(write_case):
    text = (CASES / "planar3r.yaml").read_text().replace(
        'theta: q, d: 0}\n  - {name: "3"', 'theta: q, d: 0, massless: true}\n  - {name: "3"')
    result = dimsym.analyze(write_case(text))
    assert not any(n.endswith("2") for n in result.mechanism.parameter_names)
    # with no parameters on body 2 to take it, the mass of body 3 stays a base parameter alone
    assert expressions(result) == {n: S(n) for n in ("ZZ1", "MX1", "MY1", "ZZ3", "MX3", "MY3", "M3")}
    assert check_result(result.mechanism, result.to_dict()).ok


def test_without_redraws_a_match_is_nominal_only():
    result = dimsym.analyze(CASES / "planar2r.yaml", redraws=0)
    assert result.status_counts() == {"verified": 0, "nominal-only": 2, "numeric": 0}


def test_a_bare_number_is_a_structural_constant_written_as_given(write_case):
    """Bare numbers are structural: a: 0.37 is no named length, so by the hand derivation
    ZZR1 = ZZ1 + 0.37^2 M2 and MXR1 = MX1 + 0.37 M2, with 0.37^2 written exactly (0.1369)."""
    text = (CASES / "planar2r.yaml").read_text().replace("a: L1", "a: 0.37")
    result = dimsym.analyze(write_case(text))
    assert result.status_counts()["numeric"] == 0
    got = result.expressions
    assert got["ZZR1"] == S("ZZ1") + sp.Float("0.1369", 15) * S("M2")
    assert got["MXR1"] == S("MX1") + sp.Float("0.37", 15) * S("M2")
    assert "0.1369*M2" in sp.sstr(got["ZZR1"])
    assert check_result(result.mechanism, result.to_dict()).ok


def test_coincident_lengths_are_decided_at_redrawn_geometries_and_listed():
    result = dimsym.analyze(CASES / "rx90.yaml")  # D3 = RL4
    zzr3 = next(p for p in result.base_parameters if p.name == "ZZR3")
    m4 = next(t for t in zzr3.terms if t.parameter == "M4")
    assert m4.weight == S("RL4")**2
    assert any(r.startswith("D3**2:") and "re-drawn" in r for r in m4.rejected)
    assert any(r.startswith("D3*RL4:") and "re-drawn" in r for r in m4.rejected)


CLOSED_CASES = sorted(p.stem for p in CASES.glob("*.yaml") if dimsym.load(p).closures)


def test_four_bar_matches_the_mass_transfer_derivation():
    """Chen's mass transfer by hand: the rocker's first moment MX3 is a point mass MX3/L3 at
    the ground pivot (no effect) minus the same at the rocker's joint with the coupler; that
    mass and M3 move to the coupler tip (L2), then with M2 to the crank tip (L1)."""
    L1, L2, L3 = S("L1 L2 L3")
    M2, M3, MX3 = S("M2 M3 MX3")
    tip_mass = M3 - MX3 / L3
    want = {"ZZR1": S("ZZ1") + L1**2 * (M2 + tip_mass), "MXR1": S("MX1") + L1 * (M2 + tip_mass), "MY1": S("MY1"),
            "ZZR2": S("ZZ2") + L2**2 * tip_mass, "MXR2": S("MX2") + L2 * tip_mass, "MY2": S("MY2"),
            "ZZR3": S("ZZ3") - L3 * MX3, "MY3": S("MY3")}
    assert expressions(dimsym.analyze(CASES / "fourbar.yaml")) == {k: sp.expand(v) for k, v in want.items()}


@pytest.mark.parametrize("case", CLOSED_CASES)
def test_every_closed_case_is_a_correct_set(case):
    """Loops go through the same stages: every symbolic weight re-checked, the set checked
    against the row space of the projected W at re-drawn (re-closed) geometries."""
    result = dimsym.analyze(CASES / f"{case}.yaml")
    counts = result.status_counts()
    assert counts["nominal-only"] == counts["numeric"] == 0, result.unresolved
    report = check_result(result.mechanism, result.to_dict())
    assert report.ok, report.lines()


def test_a_simpler_split_replaces_the_classical_one_when_weights_stay_numeric(monkeypatch):
    """Without sums the PUMA 560's classical split leaves its sums of squares numeric; the
    pipeline then tries the other admissible splits and keeps the one with fewest numeric
    weights (Prop. 9 of Iriarte et al.: phi2 decides the structure of the weights)."""
    from dimsym import pipeline
    chosen = dimsym.analyze(CASES / "puma560.yaml", sums=False)
    all_orders = pipeline.candidate_orders
    monkeypatch.setattr(pipeline, "candidate_orders", lambda mech: all_orders(mech)[:1])
    classical = dimsym.analyze(CASES / "puma560.yaml", sums=False)
    assert classical.settings["split"] == "classical"
    assert chosen.settings["split"] != "classical"
    assert chosen.status_counts()["numeric"] < classical.status_counts()["numeric"]
    assert chosen.n_base == classical.n_base == 36
    assert check_result(chosen.mechanism, chosen.to_dict()).ok


def test_a_single_joint_pendulum(write_case):
    """One revolute joint about a horizontal axis: ZZ, MX, MY are all that the motion shows."""
    path = write_case("gravity: [0, -9.81, 0]\n"
                      "bodies: [{name: a, parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0, q0: pi/2}]\n")
    result = dimsym.analyze(path)
    assert expressions(result) == {"ZZa": S("ZZa"), "MXa": S("MXa"), "MYa": S("MYa")}


def test_five_bar_matches_the_mass_transfer_derivation():
    """By hand: the first moment MX4 of the right distal link is a point mass MX4/L4 at its
    tip, the closure joint, which rides on the tip of link 2 (L2), minus the same at its
    base on the tip of crank 3 (L3); link masses move to the crank tips."""
    L1, L2, L3, L4 = S("L1 L2 L3 L4")
    M2, M4, MX4 = S("M2 M4 MX4")
    mu = MX4 / L4
    want = {"ZZR1": S("ZZ1") + L1**2 * (M2 + mu), "MXR1": S("MX1") + L1 * (M2 + mu), "MY1": S("MY1"),
            "ZZR2": S("ZZ2") + L2**2 * mu, "MXR2": S("MX2") + L2 * mu, "MY2": S("MY2"),
            "ZZR3": S("ZZ3") + L3**2 * (M4 - mu), "MXR3": S("MX3") + L3 * (M4 - mu), "MY3": S("MY3"),
            "ZZR4": S("ZZ4") - L4 * MX4, "MY4": S("MY4")}
    assert expressions(dimsym.analyze(CASES / "fivebar.yaml")) == {k: sp.expand(v) for k, v in want.items()}


def test_a_named_angle_at_a_special_value_still_gets_complete_expressions(write_case):
    """al = pi/2 at the nominal geometry zeroes every cos(al) weight there; they are searched
    at a re-drawn geometry instead, and the set equals Khalil's rules for any al."""
    from khalil import regrouped_base
    path = write_case("""\
gravity: [0, 0, -9.81]
lengths: {L: 0.4, D: 0.3}
angles: {al: pi/2}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: al, a: L, theta: q, d: D}
  - {name: "3", parent: "2", joint: revolute, alpha: al, a: L, theta: q, d: D}
""")
    result = dimsym.analyze(path)
    assert result.status_counts()["numeric"] == result.status_counts()["nominal-only"] == 0
    rules = regrouped_base(result.mechanism)
    got = result.expressions
    assert set(got) == set(rules)
    assert all(sp.simplify(got[k] - rules[k]) == 0 for k in rules)
    assert check_result(result.mechanism, result.to_dict()).ok


MIXED_SCALES = """\
gravity: [0, 0, -9.81]
lengths: {L1: 1.0, e: 0.0001, L2: 0.7}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0,     a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: -pi/2, a: e,  theta: q, d: L1}
  - {name: "3", parent: "2",  joint: revolute, alpha: pi/2,  a: L2, theta: q, d: e}
"""


def test_a_tiny_length_beside_large_ones_is_not_dropped(write_case):
    """e^2 is 1e-8 of L1^2 at the nominal geometry: below numeric precision there. Re-drawn
    geometries of open chains draw every length anew within a decade, where it shows."""
    from khalil import regrouped_base
    result = dimsym.analyze(write_case(MIXED_SCALES))
    got = expressions(result)
    assert got == {k: sp.expand(v) for k, v in regrouped_base(result.mechanism).items()}
    assert got["ZZR1"].coeff(S("M2")) == S("L1")**2 + S("e")**2


def test_named_angles_at_zero_and_pi_over_2(write_case):
    """sin(a2) = 0 at the nominal geometry: a candidate with 1/sin(a2) found at a re-drawn
    geometry is rejected there, not a division by zero; the set is still correct."""
    path = write_case("""\
gravity: [0, 0, -9.81]
lengths: {L1: 0.3, L2: 0.25}
angles: {a1: pi/2, a2: 0}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0,  a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: a1, a: L1, theta: q, d: 0}
  - {name: "3", parent: "2",  joint: revolute, alpha: a2, a: L2, theta: q, d: 0}
""")
    for sums in (False, True):
        result = dimsym.analyze(path, sums=sums)
        assert not check_result(result.mechanism, result.to_dict()).wrong


def test_a_length_of_1e5_loses_no_parameter(write_case):
    """Zero columns are judged with the columns in one unit (L^dimension): ZZ1 stays."""
    big = expressions(dimsym.analyze(write_case((CASES / "planar2r.yaml").read_text().replace("L1: 0.5", "L1: 1e5"))))
    assert big == expressions(dimsym.analyze(CASES / "planar2r.yaml"))


def test_check_rejects_a_set_whose_rank_changes_at_redrawn_geometries(write_case):
    path = write_case("""\
gravity: [0, 0, -9.81]
angles: {tilt: 0}
bodies:
  - {name: "0", parent: base, joint: fixed, alpha: tilt, a: 0, theta: 0, d: 0, massless: true}
  - {name: "1", parent: "0",  joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
""")
    with pytest.raises(InputError, match="angles.tilt: the nominal geometry is special"):
        dimsym.analyze(path)  # run refuses it: the rank changes away from tilt = 0 (tests/test_special_geometry.py)
    result = dimsym.analyze(path, redraws=0)  # no re-drawn geometry asked for: ZZ1 alone; tilted, MX1 and MY1 appear
    report = check_result(result.mechanism, result.to_dict())
    assert not report.ok
    assert any("ranks not those of a base set" in line for line in report.lines())


def test_check_keeps_numeric_rows_to_the_nominal_geometry_even_when_rational():
    """--no-sums leaves the PUMA's sums of squares numeric; with these lengths some are
    rationals (0.26): check must still treat them as numeric (their terms say so)."""
    text = (CASES / "puma560.yaml").read_text()
    for old, new in (("D3: 0.4318", "D3: 0.3"), ("RL3: 0.15005", "RL3: 0.4"), ("RL4: 0.4318", "RL4: 0.5"),
                     ("D4: 0.0203", "D4: 0.1")):
        assert old in text
        text = text.replace(old, new)
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.yaml"
        path.write_text(text)
        result = dimsym.analyze(path, sums=False)
        assert result.status_counts()["numeric"] > 0
        report = check_result(result.mechanism, result.to_dict())
        assert report.ok and report.numeric_only


def test_weights_alike_at_every_geometry_share_one_search():
    """group_alike groups weights by their values at the nominal and every re-drawn geometry and
    by dimension; one differing anywhere, or of another dimension, is a group of its own;
    the lead is the weight of the shortest path."""
    from dimsym.symbolic.weights import group_alike
    beta = np.array([[2.0, 2.0, 2.0, 2.0]])
    redrawn = [({}, np.array([[3.0, 3.0, 3.0, 5.0]])), ({}, np.array([[7.0, 7.0, 7.0, 7.0]]))]
    dims = np.array([[2, 2, 1, 2]], dtype=object)
    rows = {0: 5, 1: 2, 2: 1, 3: 1}
    groups = group_alike([(0, b) for b in range(4)], beta, dims, redrawn, lambda a, b: [set()] * rows[b])
    assert groups == {(0, 1): [(0, 0)], (0, 2): [], (0, 3): []}


def test_a_shared_search_gives_each_weight_its_own_expression(write_case, monkeypatch):
    """On a 10-joint chain the masses beyond a body regroup with one weight, so far fewer
    searches than weights run; every weight must still be the one its own search finds
    (equal as functions) and agree with Khalil's rules."""
    import dimsym.symbolic.weights as symbolic

    from khalil import regrouped_base
    mech = dimsym.load(write_case(long_chain(10)))
    leads = []
    grouped = symbolic.group_alike
    monkeypatch.setattr(symbolic, "group_alike", lambda *a: leads.append(g := grouped(*a)) or g)
    shared = dimsym.analyze(mech)
    monkeypatch.setattr(symbolic, "group_alike", lambda pairs, *a: {ab: [] for ab in pairs})
    alone = dimsym.analyze(mech)
    n_weights = sum(len(p.terms) - 1 for p in shared.base_parameters)
    assert len(leads[0]) < n_weights / 2
    rules = regrouped_base(mech)
    for key, expr in shared.expressions.items():
        assert identical(expr, alone.expressions[key], mech.angles), key
        assert identical(expr, rules[key], mech.angles), key


def test_a_numeric_weight_alike_another_shows_its_own_number():
    """A weight that stays numeric is written as its own value, not its lead's (alike to 10 digits only)."""
    from dimsym.symbolic.weights import alike_term
    from dimsym.types import Status, Term
    lead = Term("", sp.Float(0.123456789012, 12), 0.123456789012, 1, Status.NUMERIC, ("why",))
    term = alike_term(lead, 0.123456789013)
    assert (
        term.value == 0.123456789013 and abs(float(term.weight) - 0.123456789013) < 1e-13 and term.rejected == ("why",)
    )
    found = Term("", sp.Symbol("L1"), 0.5, 1, Status.VERIFIED)
    assert alike_term(found, 0.5000000000001).weight == sp.Symbol("L1")
