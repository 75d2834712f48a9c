"""`analyze(mechanism, **options) -> Result`: the stages in order, with their timings."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp

from .base import (SPLIT_ORDER, NumericBase, beta_qr, greedy_split, no_effect_columns, numeric_base, numeric_rank,
                   priority_order)
from .dimensions import column_scales, parameter_dimensions, weight_dimension
from .errors import InputError, MechanismError
from .mechanism import Mechanism, load
from .model import build_model
from .observation import default_sample_count, draw_samples, minimum_sample_count, observation_matrix
from .search import ENGINES
from .symbolic import ZERO_WEIGHT, Geometry, Term, symbolic_weights


@dataclass
class BaseParameter:
    name: str  # the lead parameter, with R (Khalil's "regrouped") when others join it: ZZR1
    lead: str
    terms: list[Term]  # the lead first (weight 1), then the dependent parameters

    @property
    def expression(self) -> sp.Expr:
        return sp.Add(*[t.weight * sp.Symbol(t.parameter) for t in self.terms])


@dataclass
class Result:
    mechanism: Mechanism
    n_standard: int
    n_base: int
    base_parameters: list[BaseParameter]
    no_effect: list[str]  # standard parameters with no effect on the motion at all
    numeric: NumericBase
    timings: dict[str, float]
    warnings: list[str] = field(default_factory=list)
    settings: dict = field(default_factory=dict)

    @property
    def expressions(self) -> dict[str, sp.Expr]:
        return {p.name: p.expression for p in self.base_parameters}

    @property
    def unresolved(self) -> list[dict]:
        return [{"base": p.name, "parameter": t.parameter, "value": t.value}
                for p in self.base_parameters for t in p.terms if t.status == "numeric"]

    def status_counts(self) -> dict[str, int]:
        counts = {"verified": 0, "nominal-only": 0, "numeric": 0}
        for p in self.base_parameters:
            for t in p.terms[1:]:
                counts[t.status] += 1
        return counts

    def to_json(self) -> dict:
        from .report import to_json
        return to_json(self)

    def to_markdown(self) -> str:
        from .report import to_markdown
        return to_markdown(self)

    def to_latex(self) -> str:
        from .report import to_latex
        return to_latex(self)


def observe(mech: Mechanism, geometry: dict[str, float] | None, n_samples: int | None, seed: int) -> np.ndarray:
    """The stacked observation matrix of `mech` at a geometry, from seeded random states."""
    model = build_model(mech, geometry)
    n = default_sample_count(model) if n_samples is None else n_samples
    if n < minimum_sample_count(model):
        raise InputError(mech.path, "samples", f"{n} samples give too few rows for {len(mech.parameter_names)} "
                                               f"parameters: at least {minimum_sample_count(model)} are needed "
                                               f"(default {default_sample_count(model)})")
    return observation_matrix(model, draw_samples(model, n, np.random.default_rng(seed)))


def numeric_stage(mech: Mechanism, samples: int | None = None, seed: int = 0) -> tuple[NumericBase, np.ndarray]:
    """The numeric base of `mech` at its nominal geometry, and the observation matrix."""
    W = observe(mech, None, samples, seed)
    return numeric_base(W, mech.parameter_names, candidate_orders(mech)[0], column_scales(mech)), W


def analyze(mechanism: Mechanism | str | Path, *, samples: int | None = None, seed: int = 0, redraws: int = 3,
            engine: str = "indexed", alpha_factors: int = 4, sums: bool = True, method: str = "iriarte") -> Result:
    """Base parameters of a mechanism with symbolic, checked weights.

    samples: random states stacked in W (default: rows >= 4x columns); seed: for every
    random draw; redraws: geometries at which each weight is re-checked (K >= 3 advised);
    engine: 'indexed' (default) or 'enumerate' (the published search); alpha_factors:
    how many sin/cos factors a monomial may have; sums: fit non-monomial weights as sums;
    method: 'iriarte' (default: numeric base, dimensional search) or 'mlc1994' (the closed
    form of Theorem 5 for serial chains, dimsym/mlc1994.py; search options unused).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    clock, timings = time.perf_counter(), {}

    def lap(stage):
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = timings.get(stage, 0.0) + now - clock
        clock = now

    mech = load(mechanism) if isinstance(mechanism, (str, Path)) else mechanism
    lap("load")
    nb, W = numeric_stage(mech, samples, seed)
    lap("numeric")
    if method == "mlc1994":
        return _closed_form(mech, nb, W, seed, timings, lap)
    observed = _RedrawnObservations(mech, nb, samples, seed)
    best = None
    for k, order in enumerate(candidate_orders(mech)):
        split = nb if k == 0 else split_by(W, nb, order)
        if split is None:
            continue
        weights, warnings = _symbolic_stage(mech, split, W, observed, redraws, engine, alpha_factors, sums, seed)
        score = _complexity(weights)
        if best is None or score < best[0]:
            best = (score, split, weights, warnings, k)
        if score[:2] == (0, 0):  # the first split with every weight symbolic stands (classical first)
            break
    lap("symbolic")
    _, nb, weights, warnings, chosen = best
    names = mech.parameter_names
    params = _assemble(mech, nb, weights)
    forced = [n for n in mech.options.dependent if names.index(n) in nb.independent]
    if forced:
        warnings.append(f"options.dependent: {', '.join(forced)} cannot be dependent (independent of the others)")
    timings["total"] = sum(timings.values())
    settings = {"rows": len(W), "seed": seed, "redraws": redraws, "engine": engine,
                "alpha_factors": alpha_factors, "split": SPLIT_NAMES[chosen]}
    return Result(mech, len(names), nb.rank, params, [names[k] for k in nb.no_effect], nb, timings, warnings, settings)


METHODS = ("iriarte", "mlc1994")


def _closed_form(mech: Mechanism, nb: NumericBase, W: np.ndarray, seed: int, timings: dict, lap) -> Result:
    """Theorem 5's set (1994) as the result; W only gives the rank it is compared with."""
    from .mlc1994 import theorem5_set
    rows, notes = theorem5_set(mech)
    lap("symbolic")
    params = [BaseParameter(name, lead, terms) for name, lead, terms in rows]
    warnings = []
    if len(params) != nb.rank:
        warnings.append(f"Theorem 5 gives {len(params)} elements but W has rank {nb.rank}")
    outside = _outside_row_space(mech, W, params)
    if outside:
        warnings.append("Theorem 5 elements outside the row space of W at the nominal geometry: " + ", ".join(outside))
    timings["total"] = sum(timings.values())
    settings = {"rows": len(W), "seed": seed, "method": "mlc1994", "theorem5": "; ".join(notes)}
    names = mech.parameter_names
    return Result(mech, len(names), len(params), params, [names[k] for k in nb.no_effect], nb, timings, warnings,
                  settings)


def _outside_row_space(mech: Mechanism, W: np.ndarray, params: list[BaseParameter]) -> list[str]:
    """Names of the base parameters whose coefficient rows (at the nominal geometry) are not
    combinations of the rows of W: `dimsym check` does this at re-drawn geometries too."""
    names, values = mech.parameter_names, {sp.Symbol(n): v for n, v in mech.geometry.items()}
    P = np.zeros((len(params), len(names)))
    for i, p in enumerate(params):
        for t in p.terms:
            P[i, names.index(t.parameter)] = float(t.weight.subs(values))
    norms = np.linalg.norm(W, axis=0)
    norms[norms == 0] = 1.0
    _, s, Vt = np.linalg.svd(W / norms, full_matrices=False)
    V = Vt[s > 1e-9 * s[0]]
    P = P / norms
    P /= np.maximum(np.linalg.norm(P, axis=1, keepdims=True), 1e-300)
    return [p.name for p, row in zip(params, P) if np.linalg.norm(row - (row @ V.T) @ V) > 1e-7]


class _RedrawnObservations:
    """W at re-drawn geometries, computed once and shared by every candidate split."""

    def __init__(self, mech: Mechanism, nb: NumericBase, samples: int | None, seed: int):
        self.mech, self.nb, self.samples, self.seed = mech, nb, samples, seed
        self.cache: dict[tuple, np.ndarray] = {}

    def __call__(self, geometry: dict[str, float]) -> np.ndarray:
        key = tuple(sorted(geometry.items()))
        if key not in self.cache:
            Wg = observe(self.mech, geometry, self.samples, self.seed)
            scales = column_scales(self.mech)
            rank = numeric_rank(Wg, scales)[0]
            if no_effect_columns(Wg, scales) != self.nb.no_effect or rank != self.nb.rank:
                raise MechanismError(f"the rank ({self.nb.rank} at the nominal geometry, {rank} here) or the "
                                     "parameters with no effect change at a re-drawn geometry: the nominal "
                                     "geometry is special (a named length or angle at 0?); give generic values")
            self.cache[key] = Wg
        return self.cache[key]


def _symbolic_stage(mech, nb: NumericBase, W, observed, redraws, engine, alpha_factors, sums, seed):
    """Symbolic weights of one split, checked at the re-drawn geometries."""
    norms = np.linalg.norm(W, axis=0)
    dims = parameter_dimensions(mech)
    dim = np.array([[weight_dimension(dims[i], dims[j]) for j in nb.dependent] for i in nb.independent], dtype=object)
    scaled = np.abs(nb.beta) * norms[nb.independent][:, None] / np.maximum(norms[nb.dependent][None, :], 1e-300)
    geometry = Geometry(dict(mech.lengths), dict(mech.angles), mech.structural_angles)
    return symbolic_weights(nb.beta, scaled > ZERO_WEIGHT, dim.reshape(nb.beta.shape), geometry,
                            lambda g: beta_qr(observed(g), nb.independent, nb.dependent),
                            np.random.default_rng(seed + 1), redraws=redraws, engine=engine,
                            alpha_factors=alpha_factors, sums=sums, wide_fits=not mech.closures)


def _complexity(weights: dict[tuple[int, int], Term]) -> tuple[int, int, int, int]:
    """How far a split is from simple: numeric weights, nominal-only ones, sums, terms."""
    terms = list(weights.values())
    return (sum(t.status == "numeric" for t in terms), sum(t.status == "nominal-only" for t in terms),
            sum(isinstance(t.weight, sp.Add) for t in terms), len(terms))


SPLIT_NAMES = ("classical", "distal-first", "mass-first", "mass-first distal-first")


def candidate_orders(mech: Mechanism) -> list[list[int]]:
    """Priority orders of the split, the classical one (Khalil's sets) first. The others are
    tried only when it leaves numeric weights (Proposition 9 of Iriarte et al.: the choice
    of phi2 decides whether the weights are products). A file's options.dependent fixes it."""
    bodies = [b.name for b in mech.bodies]
    classical = priority_order(mech.parameters, bodies, mech.options.dependent)
    if mech.options.dependent:
        return [classical]
    mass_first = ("M", "MX", "MY", "MZ") + tuple(k for k in SPLIT_ORDER if k not in ("M", "MX", "MY", "MZ"))
    return [classical, priority_order(mech.parameters, bodies[::-1]),
            priority_order(mech.parameters, bodies, kind_order=mass_first),
            priority_order(mech.parameters, bodies[::-1], kind_order=mass_first)]


def split_by(W: np.ndarray, nb: NumericBase, order: list[int]) -> NumericBase | None:
    """The numeric base of W for another priority order (None if it is not admissible)."""
    independent, dependent = greedy_split(W, [k for k in order if k not in set(nb.no_effect)])
    if len(independent) != nb.rank:
        return None
    return NumericBase(nb.names, nb.rank, nb.no_effect, independent, dependent,
                       beta_qr(W, independent, dependent), nb.singular_values)


def _assemble(mech: Mechanism, nb: NumericBase, weights: dict) -> list[BaseParameter]:
    """Base parameters in the order of the standard ones, each lead first."""
    names, params = mech.parameter_names, []
    for a, i in sorted(enumerate(nb.independent), key=lambda x: x[1]):
        terms = [Term(names[i], sp.Integer(1), 1.0, 0, "verified")]
        for b, j in sorted(enumerate(nb.dependent), key=lambda x: x[1]):
            if (a, b) in weights:
                t = weights[a, b]
                terms.append(Term(names[j], t.weight, float(t.value), t.dimension, t.status, t.rejected))
        kind, body = mech.parameters[i]
        params.append(BaseParameter(kind + ("R" if len(terms) > 1 else "") + body, names[i], terms))
    return params
