"""Weights searched in the slot quantities of the rows (issue 8): rows whose values are
expressions of the named constants, named angles in offsets and origins, bare decimals.

Every result is checked against the row space of an observation matrix built by
tests/khalil.py (pinocchio, independent of dimsym's numeric stages) at the nominal and at
re-drawn geometries of the named constants, and the MDH ones against Khalil's rules
(test_pipeline.py runs those on every MDH case file)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

sys.path.insert(0, str(Path(__file__).parent))
import dimsym  # noqa: E402
from dimsym.checks.verify import check_result  # noqa: E402
from dimsym.io.mechanism import slot_mechanism  # noqa: E402

import khalil  # noqa: E402

CASES = Path(__file__).resolve().parent.parent / "cases"
SLOT_CASES = ["curved_wrist", "offsets", "arm7_angles", "urdf_like", "tree_origins", "decimals"]


def redrawn(mech, seed: int) -> dict[str, float]:
    """Lengths in [0.1, 1] m (signs kept), angles in (-pi, pi)."""
    rng = np.random.default_rng(seed)
    out = {n: float(np.sign(v) or 1.0) * float(rng.uniform(0.1, 1.0)) for n, v in mech.lengths.items()}
    out.update({n: float(rng.uniform(-np.pi, np.pi)) for n in mech.angles})
    return out


def row_space_ok(mech, expressions: dict, seeds=(1, 2), numeric: set = frozenset()) -> bool:
    """rank([W; M]) == rank(W) == rank(M) == n_base at the nominal and re-drawn geometries,
    W from tests/khalil.py's own pinocchio regressor; the expressions in `numeric` (with a
    numeric weight) hold at the nominal geometry only and are checked there alone."""
    n_base = len(expressions)
    for k, geometry in enumerate([mech.geometry] + [redrawn(mech, s) for s in seeds]):
        if k == 1:
            expressions = {n: e for n, e in expressions.items() if n not in numeric}
        W = khalil.regressor(mech, geometry=geometry, seed=30 + k)
        M = khalil.coefficient_matrix(expressions, mech.parameter_names, geometry)
        scale = khalil.column_scale(W)
        Ws, Ms = W / scale, M / scale
        Ms /= np.linalg.norm(Ms, axis=1, keepdims=True)
        ranks = khalil.numeric_rank(Ws), khalil.numeric_rank(Ms), khalil.numeric_rank(np.vstack([Ws, Ms]))
        if ranks != (n_base, len(expressions), n_base):
            return False
    return True


@pytest.mark.parametrize("case", SLOT_CASES)
def test_slot_cases_are_symbolic_and_in_the_row_space(case):
    mech = dimsym.load(CASES / f"{case}.yaml")
    result = dimsym.analyze(mech)
    assert result.status_counts()["numeric"] == result.status_counts()["nominal-only"] == 0, result.unresolved
    assert all(not str(s).startswith("_") for e in result.expressions.values() for s in e.free_symbols)
    assert row_space_ok(mech, result.expressions)
    assert check_result(mech, result.to_dict()).ok


def test_the_row_space_check_sees_a_wrong_slot_weight():
    """Control: the curved wrist's d4 entering squared in ZZR-type weights; doubling one
    such weight must leave the row space."""
    mech = dimsym.load(CASES / "curved_wrist.yaml")
    expressions = dict(dimsym.analyze(mech).expressions)
    key = next(k for k, e in expressions.items() if e.has(sp.Symbol("D4")))
    expressions[key] += sp.Symbol("D4") ** 2 * sp.Symbol("M6")
    assert not row_space_ok(mech, expressions, seeds=(3,))


def test_slots_are_the_row_values_that_are_not_bare_constants():
    mech = dimsym.load(CASES / "curved_wrist.yaml")
    slots = {s.name: s for s in mech.slots}
    D3, D4, aa = sp.symbols("D3 D4 aa")
    assert sp.simplify(slots["_d_4"].expression - (-(D3 + sp.sin(aa) / sp.sin(2 * aa) * D4))) == 0
    assert slots["_alpha_4"].kind == "angle" and slots["_alpha_4"].expression == 2 * aa
    assert "_alpha_1" not in slots and "_d_1" not in slots  # pi/2 is structural, D1 a bare named length
    decimals = {s.name: s.expression for s in dimsym.load(CASES / "decimals.yaml").slots}
    assert decimals["_d_4"] == sp.Rational(10915, 100000)  # exactly the decimal of the file
    assert slot_mechanism(dimsym.load(CASES / "puma560.yaml")) is None  # nothing to re-write
    assert slot_mechanism(dimsym.load(CASES / "fourbar.yaml")) is None  # loops keep their constants


def test_bare_decimals_are_written_as_given():
    """UR-like DH: MZR5 = MZ5 + MZ6 + d6 M6 with d6 = 0.0823 of the file (hand derivation:
    body 6's frame is d6 along z of frame 5), and its square is exact."""
    result = dimsym.analyze(CASES / "decimals.yaml")
    got = result.expressions
    assert (
        sp.expand(got["MZR5"] - (sp.Symbol("MZ5") + sp.Symbol("MZ6") + sp.Float("0.0823", 15) * sp.Symbol("M6"))) == 0
    )
    assert "0.00677329*M6" in sp.sstr(got["XXR5"])  # 0.0823**2, not 0.006773289999...


# ------------------------------------------------------------------ random robots
def random_robot(seed: int) -> str:
    """A random serial or tree chain (MDH, DH or origin rows) with named lengths and angles,
    slots that are combinations of them and bare decimals."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 6))
    style = ("mdh", "dh", "origin")[seed % 3]
    lengths = {f"L{k}": round(float(rng.uniform(0.1, 0.5)), 3) for k in range(1, 5)}
    angles = {f"t{k}": round(float(rng.uniform(0.2, 1.3)) * (1 if rng.random() < 0.5 else -1), 3) for k in range(1, 3)}
    L, T = list(lengths), list(angles)

    def length():
        return str(rng.choice(["0", L[rng.integers(4)], f"{L[rng.integers(4)]} + {L[rng.integers(4)]}",
                               f"{round(float(rng.uniform(0.05, 0.3)), 3)}"], p=[0.3, 0.35, 0.15, 0.2]))

    def angle():
        return str(rng.choice(["0", "pi/2", "-pi/2", T[rng.integers(2)], f"{T[rng.integers(2)]} + pi/2"],
                              p=[0.25, 0.25, 0.2, 0.2, 0.1]))

    rows = []
    for j in range(1, n + 1):
        parent = (
            "base" if j == 1 else (str(j - 1) if rng.random() < 0.75 or j < 3 else str(int(rng.integers(1, j - 1))))
        )
        offset = rng.choice(["q", f"q + {T[rng.integers(2)]}"], p=[0.8, 0.2])
        if style == "origin":
            xyz, rpy = [length() for _ in range(3)], [angle() for _ in range(3)]
            rows.append(f'  - {{name: "{j}", parent: "{parent}", joint: revolute, origin: '
                        f'{{xyz: [{", ".join(xyz)}], rpy: [{", ".join(rpy)}]}}}}')
        else:
            rows.append(f'  - {{name: "{j}", parent: "{parent}", joint: revolute, alpha: "{angle()}", '
                        f'a: "{length()}", theta: "{offset}", d: "{length()}"}}')
    rows = [r.replace('parent: "base"', "parent: base") for r in rows]
    head = f"name: random {seed}\nconvention: {'dh' if style == 'dh' else 'mdh'}\ngravity: [0, 0, -9.81]\n"
    return (head + f"lengths: {lengths}\nangles: {angles}\nbodies:\n" + "\n".join(rows) + "\n").replace("'", "")


def _random_case(seed, write_case):
    mech = dimsym.load(write_case(random_robot(seed), f"random{seed}.yaml"))
    result = dimsym.analyze(mech)
    numeric = {u["base"] for u in result.unresolved}
    assert row_space_ok(mech, result.expressions, numeric=numeric), random_robot(seed)  # nothing wrong
    return result.status_counts()["numeric"]


SYMBOLIC_STYLES = ("mdh", "dh", "origin")  # the styles whose weights must all be symbolic


@pytest.mark.parametrize("seed", range(6))
def test_random_robots_have_right_and_symbolic_weights(seed, write_case):
    numeric = _random_case(seed, write_case)
    if ("mdh", "dh", "origin")[seed % 3] in SYMBOLIC_STYLES:
        assert numeric == 0, random_robot(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6, 30))
def test_more_random_robots(seed, write_case):
    """Origin rows with several rotated rows included (seed 8: the weight of YY4 in ZZR1 is
    of degree 4 in t2, which turns two rows, and 2 in t1)."""
    numeric = _random_case(seed, write_case)
    if ("mdh", "dh", "origin")[seed % 3] in SYMBOLIC_STYLES:
        assert numeric == 0, random_robot(seed)
