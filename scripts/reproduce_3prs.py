"""Reproduce the 3-PRS base parameters of Iriarte, Ros, Mata (2009), Table 1 and Eq. 17.

Runs dimsym.analyze on cases/prs3.yaml (how Table 1 is read is written in that file) with
the paper's dependent set phi2 = (Iyy3, mx3, m3) imposed through options.dependent, and
prints the 19 x 3 weights of Eq. 17 next to ours, at the nominal geometry (alpha = pi/6,
lm = 0.2, lr = 0.4: the paper gives no lengths) and at a re-drawn one (alpha = 0.45,
lm = 0.25, lr = 0.45), where our weights are re-fitted from W, not taken from the search.

What the comparison shows (the script prints the evidence for each point):
1. The count (19), the list phi1, the m3 column and the leg-3 rows (m6, Izz7, mx7) of
   the Iyy3 column match exactly, at both geometries; so do all 28 zero weights.
2. The Iyy3 column of Eq. 17 cannot be right as printed: the dependent combinations
   are point masses moved between the platform and the rod tips, so in any column
   other than m3 the slider-mass weights (m1, m4, m6) must add up to zero (the platform
   part of that combination has no mass). The printed ones add up to
   (2/cos(alpha) - 1/cos(alpha)^2)/lm^2 != 0. Ours are 1/(2 lm^2 cos^2), twice, and
   -1/(lm^2 cos^2): the m6 row of the paper and ours agree, m1 and m4 do not. This is
   the paper's (or its text extraction's) error, not the reading: it holds for every
   placement of the joints on the platform.
3. The mx3 column passes that test, but no placement of the two other joints in the
   platform plane reproduces it (a least-squares fit of the five moment equations
   leaves a residual), so it is not a reading of the (unstated) platform frame either.
   Our mx3 column follows our frame choice (x parallel to the base x at the nominal
   pose, which Table 1 does not fix), so it is not expected to match.
5. (last line) dimsym.equivalence (Corollary 6 of the 1994 paper) says the same in one
   line: Eq. 17's set is no base set, and names its rows that are no combination of ours
   at the nominal geometry and those that are combinations there only.
4. Ixx3 and Izz3 in the Iyy3 column: the paper's 1/tan^2(alpha) and 1/sin(alpha)
   equal ours at alpha = pi/6 (3 and 2) but not elsewhere: with the joints on a
   circle in the slider planes the true weights are (1 + sin a)^2 / cos^2 a and
   2 sin a / (1 - sin a), not products; the published products hold at pi/6 only
   (the paper's search matches numbers at one geometry). Whether the paper's robot
   has another platform whose weights are products, Table 1 does not say.
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import sympy as sp

import dimsym
from dimsym.numeric.observation import observe
from dimsym.types import ObservationSpec

CASE = Path(__file__).resolve().parents[1] / "cases" / "prs3.yaml"
lm, lr, al = sp.symbols("lm lr alpha")
c, s, t = sp.cos(al), sp.sin(al), sp.tan(al)

# Eq. 17 as read from the text extraction: row -> weights of (Iyy3, mx3, m3).
PAPER = {
    "m1": (1 / (lm**2 * c), -t**2 / lm, 1),
    "Izz2": (lr**2 / (lm**2 * c), -lr**2 * t**2 / lm, lr**2),
    "mx2": (lr / (lm**2 * c), -lr * t**2 / lm, lr),
    "my2": (0, 0, 0),
    "Ixx3": (1 / t**2, -lm * t**2, 0),
    "Ixy3": (-t, lm * t, 0),
    "Ixz3": (0, 0, 0),
    "Iyz3": (0, 0, 0),
    "Izz3": (1 / s, -lm * t**2, 0),
    "my3": (s / (lm * c**2), -s / c**2, 0),
    "mz3": (0, 0, 0),
    "m4": (1 / (lm**2 * c), -1 / lm, 0),
    "Izz5": (lr**2 / (lm**2 * c), -lr**2 / lm, 0),
    "mx5": (lr / (lm**2 * c), -lr / lm, 0),
    "my5": (0, 0, 0),
    "m6": (-1 / (lm**2 * c**2), 1 / (lm * c**2), 0),
    "Izz7": (-lr**2 / (lm * c)**2, lr**2 / (lm * c**2), 0),
    "mx7": (-lr / (lm**2 * c**2), lr / (lm * c**2), 0),
    "my7": (0, 0, 0),
}
PHI2 = ("Iyy3", "mx3", "m3")
NAMES = {"m": "M", "mx": "MX", "my": "MY", "mz": "MZ", "Ixx": "XX", "Ixy": "XY", "Ixz": "XZ", "Iyy": "YY",
         "Iyz": "YZ", "Izz": "ZZ"}
REDRAWN = {"lm": 0.25, "lr": 0.45, "alpha": 0.45}


def ours(name: str) -> str:
    """The contract name of a paper parameter: Izz2 -> ZZ2."""
    kind = name.rstrip("0123456789")
    return NAMES[kind] + name[len(kind):]


def paper_value(expr, geometry: dict) -> float:
    return float(sp.sympify(expr).subs({lm: geometry["lm"], lr: geometry["lr"], al: geometry["alpha"]}))


def refit(mech, result, geometry: dict) -> dict[tuple[str, str], float]:
    """Our weights at a geometry, by least squares W_phi1 beta = W_phi2 on a fresh W."""
    names = mech.parameter_names
    leads = [p.lead for p in result.base_parameters]
    deps = sorted({t.parameter for p in result.base_parameters for t in p.terms[1:]}, key=names.index)
    W = observe(mech, geometry, ObservationSpec(seed=5))
    beta, *_ = np.linalg.lstsq(W[:, [names.index(n) for n in leads]], W[:, [names.index(n) for n in deps]],
                               rcond=None)
    return {(lead, dep): beta[i, j] for i, lead in enumerate(leads) for j, dep in enumerate(deps)}


def mass_sums() -> None:
    print("\nPoint-mass test: in the Iyy3 and mx3 columns the slider-mass weights (m1 + m4 + m6) must vanish")
    for k, col in enumerate(PHI2[:2]):
        total = sp.simplify(PAPER["m1"][k] + PAPER["m4"][k] + PAPER["m6"][k])
        print(f"  paper, {col} column: {total}  = {paper_value(total, {'lm': 0.2, 'lr': 0.4, 'alpha': np.pi / 6}):.4g}"
              f" at the nominal geometry  -> {'consistent' if total == 0 else 'INCONSISTENT'}")


def planar_fit() -> float:
    """Least-squares residual of the paper's mx3 column as point masses w_k (its slider
    weights) at p1 = 0, p2, p3 in the platform plane: sum w p = (mx, my) entries,
    sum w y^2 = Ixx entry, sum w x^2 = Iyy entry (0), -sum w x y = Ixy entry."""
    g = {lm: 1.0, lr: 1.0, al: np.pi / 6}
    w = np.array([float(sp.sympify(PAPER[r][1]).subs(g)) for r in ("m1", "m4", "m6")])
    target = np.array([1.0, -float(PAPER["my3"][1].subs(g)), -float(PAPER["Ixx3"][1].subs(g)), 0.0,
                       -float(PAPER["Ixy3"][1].subs(g))])

    def residual(x):
        X, Y = np.array([0, x[0], x[2]]), np.array([0, x[1], x[3]])
        return np.array([w @ X, w @ Y, w @ Y**2, w @ X**2, -(w @ (X * Y))]) - target

    best = np.inf
    for x in np.random.default_rng(0).uniform(-3, 3, (200, 4)):
        for _ in range(100):  # Gauss-Newton with a finite-difference Jacobian
            r = residual(x)
            J = np.array([(residual(x + 1e-7 * e) - r) / 1e-7 for e in np.eye(4)]).T
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
            x = x + step
            if np.linalg.norm(step) < 1e-12:
                break
        best = min(best, float(np.linalg.norm(residual(x))))
    return best


def paper_set(result) -> dict:
    """Eq. 17 as a result file: each row phi1 + its three printed weights times (Iyy3, mx3, m3),
    plus the rod masses that Eq. 17 does not print, with our weight 1."""
    params = {p: sp.Symbol(p) for p in ("YY3", "MX3", "M3")}
    rows = []
    for row, weights in PAPER.items():
        expr = sp.Symbol(ours(row)) + sum(w * params[ours(c)] for w, c in zip(weights, PHI2))
        base = next(p for p in result.base_parameters if p.lead == ours(row))
        expr += sum(t.weight * sp.Symbol(t.parameter) for t in base.terms[1:] if t.parameter not in params)
        rows.append({"name": row, "expression": sp.sstr(expr)})
    return {"n_base": len(rows), "base_parameters": rows}


def paper_equivalence(mech, result) -> str:
    """One line: is Eq. 17's set ours in disguise (b = M a), and which rows are not combinations."""
    eq = dimsym.equivalence(result, paper_set(result), mech, redraws=3)
    return eq.verdict()


def main() -> int:
    mech = dimsym.load(CASE)
    mech = dataclasses.replace(mech, options=dataclasses.replace(mech.options, dependent=("YY3", "MX3", "M3")))
    result = dimsym.analyze(mech)
    nominal = dict(mech.geometry)
    by_lead = {p.lead: p for p in result.base_parameters}
    print(f"3-PRS ({CASE.name}): {result.n_base} base parameters (paper: 19), n_standard = {result.n_standard}")
    leads = [p.lead for p in result.base_parameters]
    paper_leads = [ours(n) for n in PAPER]
    print(f"phi1: ours {'==' if sorted(leads) == sorted(paper_leads) else '!='} paper's: {', '.join(leads)}")
    extra = {t.parameter for p in result.base_parameters for t in p.terms[1:]} - {ours(n) for n in PHI2}
    print(f"other dependent parameters (not printed in Eq. 17, weight 1 on a slider mass): {', '.join(sorted(extra))}")
    redrawn = refit(mech, result, REDRAWN)
    print(f"\nweights beta (paper's expression | its value at the nominal / re-drawn geometry | ours)\n"
          f"nominal: alpha = pi/6, lm = {nominal['lm']}, lr = {nominal['lr']};  re-drawn: {REDRAWN}")
    header = f"{'row':5} {'col':5} {'paper':>24} {'nominal':>9} {'ours':>9} {'re-drawn':>9} {'ours':>9}  our weight"
    print(header + "\n" + "-" * len(header))
    counts = {"both": 0, "nominal only": 0, "no": 0}
    for row, weights in PAPER.items():
        base = by_lead.get(ours(row))
        for col, expr in zip(PHI2, weights):
            term = next((t for t in base.terms if t.parameter == ours(col)), None) if base else None
            ours_nom = term.value if term else 0.0
            ours_new = redrawn.get((ours(row), ours(col)), 0.0)
            p_nom, p_new = paper_value(expr, nominal), paper_value(expr, REDRAWN)
            same = [abs(a - b) <= 1e-6 * max(1.0, abs(b)) for a, b in ((p_nom, ours_nom), (p_new, ours_new))]
            verdict = "both" if all(same) else "nominal only" if same[0] else "no"
            if max(abs(p_nom), abs(ours_nom), abs(p_new), abs(ours_new)) > 1e-9:
                counts[verdict] += 1
            mark = {"both": "=", "nominal only": "~", "no": "x"}[verdict]
            weight = f"{term.weight} [{term.status}]" if term else "0"
            print(f"{row:5} {col:5} {str(sp.sympify(expr)):>24} {p_nom:9.4f} {ours_nom:9.4f} {p_new:9.4f} "
                  f"{ours_new:9.4f} {mark} {weight}")
    print(f"\nnon-zero weights: = equal at both geometries: {counts['both']}, ~ equal at alpha = pi/6 only: "
          f"{counts['nominal only']}, x different: {counts['no']} (the zeros agree everywhere)")
    mass_sums()
    print(f"  ours, YY3 column: {sum(redrawn.get((n, 'YY3'), 0.0) for n in ('M1', 'M4', 'M6')):.2e}, "
          f"MX3 column: {sum(redrawn.get((n, 'MX3'), 0.0) for n in ('M1', 'M4', 'M6')):.2e} (re-drawn geometry)")
    print(f"\nmx3 column as point masses in the platform plane, best least-squares residual: {planar_fit():.3g} "
          "(0 if some placement of the joints reproduced it)")
    a = REDRAWN["alpha"]
    print("\nIxx3, Izz3 in the Iyy3 column at the re-drawn alpha: ours "
          f"{redrawn[('XX3', 'YY3')]:.6f}, {redrawn[('ZZ3', 'YY3')]:.6f}; (1+sin a)^2/cos^2 a = "
          f"{(1 + np.sin(a))**2 / np.cos(a)**2:.6f}, 2 sin a/(1 - sin a) = {2 * np.sin(a) / (1 - np.sin(a)):.6f}; "
          f"paper 1/tan^2 a = {1 / np.tan(a)**2:.6f}, 1/sin a = {1 / np.sin(a):.6f}")
    print("\nCorollary 6 (dimsym.equivalence), A = ours, B = Eq. 17: " + paper_equivalence(mech, result))
    if result.warnings:
        print("\npipeline warnings:", *result.warnings, sep="\n  ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
