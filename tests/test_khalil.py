"""The case files against Gautier & Khalil's closed-form regrouping (tests/khalil.py).

Three checks: the published RX-90 set, the reference counts of base parameters, and
the row space of the regrouped expressions against a pinocchio observation matrix.
"""
from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

sys.path.insert(0, str(Path(__file__).parent))
import dimsym  # noqa: E402

import khalil  # noqa: E402

CASES = Path(__file__).resolve().parent.parent / "cases"
REFERENCE = Path(__file__).resolve().parent / "data" / "reference" / "README.md"  # source: tests/data/README.md

# Base-parameter counts: (inertial, + IA, + IA + FV + FC). Spatial robots and the
# inertial planar counts are those of tests/data/reference/README.md. The planar
# +IA counts follow rule R-c: only IA1 merges (into ZZR1), since a planar chain has no
# r2; friction adds 2n.
SERIAL_MDH = {
    "planar2r": (6, 7, 11),
    "planar2r_horizontal": (4, 5, 9),
    "planar3r": (9, 11, 17),
    "planar3r_horizontal": (7, 9, 15),
    "scara": (8, 11, 19),
    "stanford": (33, 37, 49),
    "puma560": (36, 40, 52),
    "rx90": (36, 40, 52),
    "rx90_generic": (36, 40, 52),
    "kuka_iiwa": (43, 48, 62),
}
# Standard-DH files: other frames, same counts as the MDH twins; checked by rank only.
DH = {"planar2r_dh": (6, 7, 11), "puma560_dh": (36, 40, 52)}
# The tree: ZZR of the torso + 17 per arm (3 for the yaw link, parallel to the torso
# axis, 7 each for pitch and elbow), the serial rules applied branch by branch.
TREE = {"torso_two_arms": 35}

# The published RX-90 set (tests/data/reference/README.md), inertial part, written out by hand.
_MR3 = "(M3 + M4 + M5 + M6)"
_MR4 = "(M4 + M5 + M6)"
RX90_PUBLISHED = {
    "ZZR1": f"ZZ1 + YY2 + YY3 + D3**2*{_MR3}",
    "XXR2": f"XX2 - YY2 - D3**2*{_MR3}", "XY2": "XY2", "XZR2": "XZ2 - D3*MZ3", "YZ2": "YZ2",
    "ZZR2": f"ZZ2 + D3**2*{_MR3}", "MXR2": f"MX2 + D3*{_MR3}", "MY2": "MY2",
    "XXR3": f"XX3 - YY3 + YY4 + 2*RL4*MZ4 + RL4**2*{_MR4}", "XY3": "XY3", "XZ3": "XZ3", "YZ3": "YZ3",
    "ZZR3": f"ZZ3 + YY4 + 2*RL4*MZ4 + RL4**2*{_MR4}", "MX3": "MX3", "MYR3": f"MY3 + MZ4 + RL4*{_MR4}",
    "XXR4": "XX4 - YY4 + YY5", "XY4": "XY4", "XZ4": "XZ4", "YZ4": "YZ4", "ZZR4": "ZZ4 + YY5",
    "MX4": "MX4", "MYR4": "MY4 - MZ5",
    "XXR5": "XX5 - YY5 + YY6", "XY5": "XY5", "XZ5": "XZ5", "YZ5": "YZ5", "ZZR5": "ZZ5 + YY6",
    "MX5": "MX5", "MYR5": "MY5 + MZ6",
    "XXR6": "XX6 - YY6", "XY6": "XY6", "XZ6": "XZ6", "YZ6": "YZ6", "ZZ6": "ZZ6", "MX6": "MX6", "MY6": "MY6",
}


def rx90_published(armature: bool, friction: bool) -> dict[str, sp.Expr]:
    """The published set, with IA1, IA2 in ZZR1, ZZR2 and IA3..IA6, FV, FC alone."""
    out = {k: sp.sympify(v) for k, v in RX90_PUBLISHED.items()}
    if armature:
        out["ZZR1"] += sp.Symbol("IA1")
        out["ZZR2"] += sp.Symbol("IA2")
        out.update({f"IA{j}": sp.Symbol(f"IA{j}") for j in range(3, 7)})
    if friction:
        out.update({f"{k}{j}": sp.Symbol(f"{k}{j}") for j in range(1, 7) for k in ("FV", "FC")})
    return out


# ------------------------------------------------------------------ loading the variants
def with_options(mech, friction: bool):
    """The mechanism with friction switched off (keeps its armature setting)."""
    return mech if friction else dataclasses.replace(mech, options=dataclasses.replace(mech.options, friction=()))


VARIANTS = ("inertial", "armature", "full")


@functools.cache
def load(name: str, variant: str = "inertial"):
    """cases/<name>.yaml, or its _friction companion with (full) or without friction."""
    if variant == "inertial":
        return dimsym.load(CASES / f"{name}.yaml")
    return with_options(dimsym.load(CASES / f"{name}_friction.yaml"), variant == "full")


@functools.cache
def base(name: str, variant: str = "inertial") -> dict[str, sp.Expr]:
    return khalil.regrouped_base(load(name, variant))


def redrawn(mech, seed: int) -> dict[str, float]:
    """A random admissible geometry: lengths in [0.1, 1] m, angles in (-pi, pi)."""
    rng = np.random.default_rng(seed)
    out = {n: float(rng.uniform(0.1, 1.0)) for n in mech.lengths}
    out.update({n: float(rng.uniform(-np.pi, np.pi)) for n in mech.angles})
    return out


def row_space_ranks(mech, expressions: dict, geometry: dict, seed: int) -> tuple[int, int, int]:
    """(rank W, rank M, rank [W; M]) at `geometry`, columns scaled by W's column norms,
    rows of M normalised, relative SVD tolerance."""
    W = khalil.regressor(mech, geometry=geometry, seed=seed)
    assert W.shape[0] >= 3 * W.shape[1]
    M = khalil.coefficient_matrix(expressions, mech.parameter_names, geometry)
    scale = khalil.column_scale(W)
    Ws, Ms = W / scale, M / scale
    Ms /= np.linalg.norm(Ms, axis=1, keepdims=True)
    return khalil.numeric_rank(Ws), khalil.numeric_rank(Ms), khalil.numeric_rank(np.vstack([Ws, Ms]))


# ------------------------------------------------------------------ tests
# Rows of the reference table -> the cases they count: (case, column). A row with "a / b"
# gives the horizontal variant (axes parallel to g) first, the vertical plane second.
REFERENCE_ROWS = {
    "PUMA 560": [("puma560", None)], "Stäubli RX-90": [("rx90", None), ("rx90_generic", None)],
    "Stanford arm": [("stanford", None)], "SCARA RRPR": [("scara", None)],
    "KUKA LWR4+ / iiwa": [("kuka_iiwa", None)],
    "planar 2R": [("planar2r_horizontal", 0), ("planar2r", 1)],
    "planar 3R": [("planar3r_horizontal", 0), ("planar3r", 1)],
}


def reference_table() -> dict[str, list[str]]:
    """The counts table of the reference README: robot cell -> the other cells."""
    rows = {}
    for line in REFERENCE.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.lstrip().startswith("|") and len(cells) == 4 and cells[1][:1].isdigit():
            rows[cells[0]] = cells[1:]
    return rows


def test_expected_counts_are_the_references():
    """SERIAL_MDH's counts are those of the copied reference table, row by row (the planar
    +IA and friction columns are empty there: derived by rule R-c above)."""
    table = reference_table()
    checked = set()
    for row, cases in REFERENCE_ROWS.items():
        cells = next(v for k, v in table.items() if k.startswith(row))
        for case, side in cases:
            published = [c.split("/")[side].strip() if side is not None else c for c in cells if c]
            assert [int(c) for c in published] == list(SERIAL_MDH[case][:len(published)]), (row, case)
            checked.add(case)
    assert checked == set(SERIAL_MDH)


def test_friction_files_are_companions():
    """Each _friction file has the same geometry as its base file, IA and FV/FC on."""
    for name in [*SERIAL_MDH, *DH]:
        plain, full = load(name), load(name, "full")
        assert plain.bodies == full.bodies and plain.lengths == full.lengths and plain.gravity == full.gravity
        assert full.options.armature and full.options.friction == ("viscous", "coulomb")
        assert not plain.options.armature and not plain.options.friction


@pytest.mark.parametrize("name", ["rx90", "rx90_generic"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_rx90_published_set(name, variant):
    """regrouped_base reproduces the published RX-90 set, expression by expression."""
    expected = rx90_published(variant != "inertial", variant == "full")
    got = base(name, variant)
    assert sorted(got) == sorted(expected)
    for key, expr in expected.items():
        assert sp.expand(got[key] - expr) == 0, (key, got[key], expr)


@pytest.mark.parametrize("name", list(SERIAL_MDH))
@pytest.mark.parametrize("variant", VARIANTS)
def test_counts_serial(name, variant):
    """The number of regrouped parameters equals the reference count."""
    expected = SERIAL_MDH[name][VARIANTS.index(variant)]
    assert len(base(name, variant)) == expected


def test_count_tree():
    assert len(base("torso_two_arms")) == TREE["torso_two_arms"]


@pytest.mark.parametrize("name", list(DH))
@pytest.mark.parametrize("variant", VARIANTS)
def test_counts_dh_by_rank(name, variant):
    """Standard-DH files: the rank of the observation matrix is the MDH twin's count."""
    mech = load(name, variant)
    W = khalil.regressor(mech)
    assert khalil.numeric_rank(W / khalil.column_scale(W)) == DH[name][VARIANTS.index(variant)]


ROW_SPACE_CASES = [(n, v) for n in SERIAL_MDH for v in ("inertial", "full")] + [("torso_two_arms", "inertial")]


@pytest.mark.parametrize("name,variant", ROW_SPACE_CASES)
def test_row_space(name, variant):
    """rank([W; M]) == rank(W) == rank(M) == n_base at the nominal and 3 re-drawn geometries."""
    mech, expressions = load(name, variant), base(name, variant)
    geometries = [mech.geometry] + [redrawn(mech, seed) for seed in (1, 2, 3)]
    for k, geometry in enumerate(geometries):
        ranks = row_space_ranks(mech, expressions, geometry, seed=10 + k)
        assert ranks == (len(expressions),) * 3, (geometry, ranks)


def test_row_space_check_detects_a_wrong_expression():
    """Control: a wrong weight (D3**2 M3 doubled in ZZR1) must break the row-space check."""
    mech = load("rx90_generic")
    wrong = dict(base("rx90_generic"))
    wrong["ZZR1"] += sp.Symbol("D3") ** 2 * sp.Symbol("M3")
    rank_w, rank_m, rank_wm = row_space_ranks(mech, wrong, redrawn(mech, 5), seed=7)
    assert rank_w == rank_m == len(wrong) and rank_wm == rank_w + 1


# A chain no case file covers: a prismatic joint with a constant theta (Rule 2, general
# theta_j), a fixed tool body (Rule 3) carrying one more revolute, named angles.
SKEWED = """
name: RRP with a skewed prismatic joint and a fixed tool
convention: mdh
gravity: [0, 0, -9.81]
lengths: {L2: 0.3, L5: 0.2, LT: 0.15, RT: 0.1}
angles: {beta: 0.4, gam: 0.7}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: 0}
  - {name: "3", parent: "2", joint: prismatic, alpha: pi/2, a: L2, theta: beta, d: q}
  - {name: tool, parent: "3", joint: fixed, alpha: gam, a: LT, theta: pi/6, d: RT}
  - {name: "5", parent: tool, joint: revolute, alpha: -pi/2, a: L5, theta: q, d: 0}
options: {friction: [viscous, coulomb], armature: true}
"""


@pytest.mark.parametrize("friction", [False, True])
def test_row_space_general_prismatic_and_fixed(tmp_path, friction):
    path = tmp_path / "skewed.yaml"
    path.write_text(SKEWED)
    mech = with_options(dimsym.load(path), friction)
    expressions = khalil.regrouped_base(mech)
    assert not any(k.endswith("tool") for k in expressions)  # Rule 3 moved the fixed body away
    for k, geometry in enumerate([mech.geometry] + [redrawn(mech, seed) for seed in (1, 2, 3)]):
        ranks = row_space_ranks(mech, expressions, geometry, seed=20 + k)
        assert ranks == (len(expressions),) * 3, (geometry, ranks)
