"""`analyze(mechanism, options) -> Result`: the stages in order, with their timings."""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import sympy as sp

from .choices import resolve_observation
from .errors import MechanismError
from .io.mechanism import Mechanism, slot_mechanism, tie_constants, tied_text, with_q0
from .io.parse import load
from .linalg import column_norms, rank, unit_columns, with_capped_blas_threads
from .numeric.base import SPLIT_ORDER, NumericBase, beta_qr, compressed, greedy_split, numeric_base, priority_order
from .numeric.dimensions import column_scales, parameter_dimensions, weight_dimension
from .numeric.geometry import Geometry, radicals, ratio_denominator, search_geometry
from .numeric.identifiability import identifiability_report
from .numeric.loops import freed_nominal
from .numeric.model import Workspace
from .numeric.observation import PART_QUANTITY, observe
from .numeric.redrawn import RedrawnObservations, run_soon
from .numeric.special import EqualConstantsTied, redrawn_rank, special_geometry
from .symbolic.weights import ZERO_WEIGHT, NumericWeights, Slots, Space, symbolic_weights
from .types import AnalysisOptions, BaseParameter, ObservationSpec, Result, Status, Term


@with_capped_blas_threads
def numeric_stage(mech: Mechanism, samples: int | None = None, seed: int = 0, observation: str | None = None,
                  part: str = "full") -> tuple[NumericBase, np.ndarray]:
    """The numeric base of `mech` at its nominal geometry, and the observation matrix."""
    W = observe(mech, None, ObservationSpec(samples, seed, resolve_observation(observation, part), part))
    return numeric_base(compressed(W), mech.parameter_names, candidate_orders(mech)[0], column_scales(mech)), W


Progress = Callable[..., None]  # progress(stage, done, total, detail=""): see analyze


@with_capped_blas_threads
def analyze(mechanism: Mechanism | str | Path, options: AnalysisOptions | None = None, *,
            progress: Progress | None = None, **overrides) -> Result:
    """Base parameters of a mechanism with symbolic, checked weights.

    options: an AnalysisOptions (default: its defaults); overrides: fields of it given by
    name (`analyze(m, redraws=5)`), validated with it. Unknown or invalid ones: ValueError.
    progress: called as progress(stage, done, total, detail) when a stage starts and as it
    goes on; stages 'load', 'numeric', 'symbolic' (done/total: candidate splits, detail:
    the split and the re-drawn geometries observed so far), then ('done', 1, 1). It prints
    nothing itself; the CLI shows it on a terminal.
    """
    options = make_options(options, **overrides)
    tell = progress or (lambda *event: None)
    clock = time.perf_counter()
    timings: dict[str, float] = {}

    def lap(stage):
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = timings.get(stage, 0.0) + now - clock
        clock = now

    tell("load", 0, 1)
    mech = load(mechanism) if isinstance(mechanism, (str, Path)) else mechanism
    nominal = freed_nominal(mech)
    if nominal is not None:  # pinned, so that every later stage starts from it
        mech = with_q0(mech, nominal)
    lap("load")
    tell("numeric", 0, 1)
    spec = options.observation_spec
    W = observe(mech, None, spec)
    rows, R = len(W), compressed(W)  # the splits and weights need W^T W only
    redrawn = run_soon(W, redrawn_rank, mech, spec) if options.redraws else None  # beside the numeric base
    del W  # tiago_dual's is 31 MiB: the reports that read W itself observe it again (seeded: the same W)
    nb = numeric_base(R, mech.parameter_names, candidate_orders(mech)[0], column_scales(mech))
    lap("numeric")
    try:
        special = special_geometry(mech, nb, spec, options.tie_equal, redrawn) if options.redraws else []
    except EqualConstantsTied as tied:
        lap("untied")
        return _analyze_tied(mech, tied.groups, options, progress, sum(timings.values()))
    if options.method == "mlc1994":  # serial chains: no nominal configuration to choose
        result = _closed_form(mech, nb, observe(mech, None, spec), options, timings, lap)
        tell("done", 1, 1)
        extra = (*mech.notes, *special)
        return dataclasses.replace(result, warnings=(*extra, *result.warnings)) if extra else result
    best = _best_split(mech, nb, R, options, tell)
    lap("symbolic")
    assert best is not None  # the classical split is always tried
    _, nb, weights, warnings, chosen = best
    warnings = [*mech.notes, *special, *warnings]  # the importer's first (values of the file it snapped)
    names = mech.parameter_names
    params = _base_parameters(mech, nb, weights)
    warnings += tilted_axes_note(mech, params)
    forced = [n for n in mech.options.dependent if names.index(n) in nb.independent]
    if forced:
        warnings.append(f"options.dependent: {', '.join(forced)} cannot be dependent (independent of the others)")
    if nominal is not None:
        warnings.append(nominal_note(mech, nominal))
    timings["total"] = sum(timings.values())
    settings = {"rows": rows, "seed": options.seed, "redraws": options.redraws, "engine": options.engine,
                "alpha_factors": options.alpha_factors, "sums": options.sums, "split": SPLIT_NAMES[chosen],
                "observation": options.observation_used, "part": options.part}
    if nb.rank == 0:
        warnings.append(f"no combination of the parameters has an effect on {PART_QUANTITY[options.part]}: "
                        "the set is empty (n_base = 0)")
    report = None
    if options.identifiability:
        values = None if options.nominal is None else _nominal_vector(names, options.nominal)
        report = identifiability_report(observe(mech, None, spec), nb, [p.name for p in params],
                                        options.observation_used, values)
    tell("done", 1, 1)
    return Result(mech, len(names), nb.rank, tuple(params), tuple(names[k] for k in nb.no_effect), nb, timings,
                  tuple(warnings), settings, options, report, nominal)


def _best_split(mech: Mechanism, nb: NumericBase, R: np.ndarray, options: AnalysisOptions, tell: Progress):
    """(score, split, weights, warnings, index) of the simplest candidate split, the classical
    one first: the first with every weight symbolic stands, and the others are tried only
    where the classical one leaves few weights unresolved (see SPLIT_RETRY_*)."""
    spec = options.observation_spec
    orders = candidate_orders(mech)
    workspace = Workspace(mech)  # pinocchio's, for every W of the splits
    observed = RedrawnObservations(mech, nb, spec, workspace)
    slotted = slot_mechanism(mech)  # the same tree: the same workspace
    slot_observed = None if slotted is None else (slotted, RedrawnObservations(slotted, nb, spec, workspace))
    best, tried = None, []
    for k, order in enumerate(orders):
        def told(n: int, k: int = k) -> None:
            tell("symbolic", k, len(orders), f"{SPLIT_NAMES[k]} split, re-drawn geometry {n}")
        observed.tell = told
        tell("symbolic", k, len(orders), f"{SPLIT_NAMES[k]} split")
        split = nb if k == 0 else split_by(R, nb, order)
        if split is None or set(split.dependent) in tried:
            continue  # the same phi2 as a split tried: the same weights
        if k > 0 and weight_count(split, R) > SPLIT_RETRY_WEIGHTS:
            continue  # a split of that many weights costs more than the first did and is seldom simpler
        tried.append(set(split.dependent))
        weights, warnings = _symbolic_stage(mech, split, R, observed, options, slot_observed)
        score = _complexity(weights)
        if best is None or score < best[0]:
            best = (score, split, weights, warnings, k)
        if score[:2] == (0, 0):  # the first split with every weight symbolic stands (classical first)
            break
        if k == 0 and (score[0] + score[1] > max(SPLIT_RETRY_MOST, SPLIT_RETRY_SHARE * len(weights))
                       or len(weights) > SPLIT_RETRY_WEIGHTS or _numeric_through_couplings(mech, split, weights)):
            break  # that many unresolved weights are beyond the fits, not a matter of the split; or
            # the mechanism is so large that each other split would cost what the first did; or
            # what is left are weights through couplings
    return best


def tilted_axes_note(mech: Mechanism, params: list[BaseParameter]) -> list[str]:
    """Why numeric weights between bodies with a joint axis off the coordinate axes stay so:
    the axis is numbers of the file, which the fits write as coefficients (cot of a tilt)
    only within sums of a few sin/cos monomials of the named angles."""
    tilted = [b.name for b in mech.bodies if b.joint not in ("fixed", "spherical") and sum(c != 0 for c in b.axis) > 1]
    if not tilted:
        return []
    body = {k + b: b for k, b in mech.parameters}
    across = sum(bool(set(mech.path_bodies(body[p.lead], body[t.parameter])) & set(tilted))
                 for p in params for t in p.terms if t.status is Status.NUMERIC)
    if not across:
        return []
    names = ", ".join(tilted[:4]) + (f" and {len(tilted) - 4} more" if len(tilted) > 4 else "")
    return [f"{across} numeric weights are between bodies with a joint axis off the coordinate axes ({names}): "
            "the axis is numbers of the file, written as coefficients where a sum of few sin/cos monomials of the "
            "named angles holds them, and these need more"]


def _nominal_vector(names: list[str], nominal: dict[str, float]) -> np.ndarray:
    """The nominal values in the standard parameters' order, NaN where none is given."""
    unknown = sorted(set(nominal) - set(names))
    if unknown:
        raise ValueError(f"nominal: unknown parameter(s) {', '.join(unknown[:5])}")
    return np.array([float(nominal.get(n, np.nan)) for n in names])


def nominal_note(mech: Mechanism, nominal: dict[str, float]) -> str:
    """What to tell the user about a nominal configuration dimsym chose."""
    freed = [b for b in mech.actuated if b in nominal]
    values = ", ".join(f"{b}: {v:.10g}" for b, v in nominal.items())
    return (f"the loops do not close with the actuated joints at the rows' values, so {', '.join(freed)} "
            f"were freed; the nominal configuration taken (reached from the rows' values along the closed "
            f"configurations, keeping a margin from singularities) is {{{values}}}; write these as q0 to pin it")


def make_options(options: AnalysisOptions | None = None, **overrides) -> AnalysisOptions:
    """`options` (default: the defaults) with the fields named in `overrides` replaced, validated."""
    unknown = sorted(set(overrides) - set(AnalysisOptions.names()))
    if unknown:
        raise ValueError(
            f"unknown analysis option(s) {', '.join(unknown)}; expected {', '.join(AnalysisOptions.names())}"
        )
    options = AnalysisOptions() if options is None else options
    return dataclasses.replace(options, **overrides) if overrides else options


def _closed_form(mech: Mechanism, nb: NumericBase, W: np.ndarray, options: AnalysisOptions, timings: dict,
                 lap) -> Result:
    """Theorem 5's set (1994) as the result; W only gives the rank it is compared with."""
    from .theory.mlc1994 import theorem5_set
    rows, notes = theorem5_set(mech)
    lap("symbolic")
    params = [BaseParameter(name, lead, tuple(terms)) for name, lead, terms in rows]
    wrong = [f"it gives {len(params)} elements but W has rank {nb.rank}"] if len(params) != nb.rank else []
    outside = _outside_row_space(mech, W, params)
    if outside:
        wrong.append("elements outside the row space of W at the nominal geometry: " + ", ".join(outside[:6]))
    if wrong:  # a set its own derivation got wrong is never printed as one
        raise MechanismError(f"{mech.name}: --method mlc1994: Theorem 5's set does not fit this mechanism ("
                             + "; ".join(wrong) + "); use the default method")
    warnings: list[str] = []
    timings["total"] = sum(timings.values())
    settings = {"rows": len(W), "seed": options.seed, "method": "mlc1994", "theorem5": "; ".join(notes)}
    names = mech.parameter_names
    return Result(mech, len(names), len(params), tuple(params), tuple(names[k] for k in nb.no_effect), nb, timings,
                  tuple(warnings), settings, options)


def _outside_row_space(mech: Mechanism, W: np.ndarray, params: list[BaseParameter]) -> list[str]:
    """Names of the base parameters whose coefficient rows (at the nominal geometry) are not
    combinations of the rows of W: `dimsym check` does this at re-drawn geometries too."""
    names, values = mech.parameter_names, {sp.Symbol(n): v for n, v in mech.geometry.items()}
    P = np.zeros((len(params), len(names)))
    for i, p in enumerate(params):
        for t in p.terms:
            P[i, names.index(t.parameter)] = float(t.weight.subs(values))
    Wn, norms = unit_columns(W)
    _, s, Vt = np.linalg.svd(Wn, full_matrices=False)
    V = Vt[:rank(s)]
    P = unit_columns((P / norms).T)[0].T  # unit rows in the scaled coordinates
    return [p.name for p, row in zip(params, P) if np.linalg.norm(row - (row @ V.T) @ V) > 1e-7]


def _analyze_tied(mech: Mechanism, groups: list[list[str]], options: AnalysisOptions,
                  progress: Progress | None, spent: float) -> Result:
    """The analysis with these groups of equal constants tied (and only these: a constant that
    merely shares a value stays its own, so no expression writes one length for another);
    `spent`: the seconds of the analysis that found the nominal geometry special."""
    result = analyze(tie_constants(mech, groups), options, progress=progress)
    note = (f"named constants of equal value tied, each group one quantity of the design (the nominal geometry is "
            f"special where they differ): {tied_text(groups, mech)}; --no-merge-equal refuses the file instead")
    timings = {**result.timings, "untied": spent, "total": result.timings["total"] + spent}
    return dataclasses.replace(result, warnings=(note, *result.warnings), timings=timings)


def _unit_column_weights(nb: NumericBase, W: np.ndarray) -> np.ndarray:
    """|beta| of a split in W's unit columns (independent x dependent), each row divided by
    its largest where that is above 1: a weight above ZERO_WEIGHT is one the symbolic stage
    writes. A base parameter with weights of thousands (romeo's fingers, coupled about
    axes 7 degrees apart: 8887) carries rounding of that size times 1e-15 in its other
    weights, which are zeros (they change with the seed)."""
    norms = column_norms(W)
    scaled = np.abs(nb.beta) * norms[nb.independent][:, None] / norms[nb.dependent][None, :]
    return scaled / np.maximum(1.0, scaled.max(axis=1, initial=0.0))[:, None]


def weight_count(nb: NumericBase, W: np.ndarray) -> int:
    """How many weights the symbolic stage would write for this split of W."""
    return int(np.count_nonzero(_unit_column_weights(nb, W) > ZERO_WEIGHT))


def _symbolic_stage(mech, nb: NumericBase, W, observed, options: AnalysisOptions, slot_observed=None):
    """Symbolic weights of one split, checked at the re-drawn geometries. `observed` is the W
    at re-drawn geometries; `slot_observed` the slot mechanism and its own, when the rows have slots."""
    dims = parameter_dimensions(mech)
    dim = np.array([[weight_dimension(dims[i], dims[j]) for j in nb.dependent] for i in nb.independent], dtype=object)
    scaled = _unit_column_weights(nb, W)
    slots = None
    if slot_observed is not None:
        slotted, at_slots = slot_observed
        slots = Slots(Geometry(dict(slotted.lengths), dict(slotted.angles), radicals=radicals(mech),
                               ratio_denominator=ratio_denominator(mech)),
                      at_slots.weights_of(nb), _paths(slotted, nb),
                      bool(mech.couplings), {sp.Symbol(s.name): s.expression for s in mech.slots})
    named = Space(search_geometry(mech),
                  observed.weights_of(nb), _paths(mech, nb),
                  bool(mech.couplings))
    return symbolic_weights(NumericWeights(nb.beta, scaled > ZERO_WEIGHT, dim.reshape(nb.beta.shape)), named,
                            np.random.default_rng(options.seed + 1), options, slots=slots,
                            wide_fits=not mech.closures)


def _numeric_through_couplings(mech: Mechanism, nb: NumericBase, weights: dict[tuple[int, int], Term]) -> bool:
    """Whether every weight left numeric (and none nominal-only) has a coupled joint on its
    path: such weights are quotients of the coupling's geometry, which another split does
    not remove, so the other splits are not tried."""
    if not mech.couplings or any(t.status is Status.NOMINAL_ONLY for t in weights.values()):
        return False
    numeric = [ab for ab, t in weights.items() if t.status is Status.NUMERIC]
    coupled, body = set(mech.coupled), [b for _, b in mech.parameters]
    return bool(numeric) and all(coupled & set(mech.path_bodies(body[nb.independent[a]], body[nb.dependent[b]]))
                                 for a, b in numeric)


def _paths(mech: Mechanism, nb: NumericBase):
    """(a, b) -> the constants of each row between the bodies of phi1_a and phi2_b."""
    body = [b for _, b in mech.parameters]
    cache: dict[tuple[str, str], list[set[str]]] = {}

    def path(a: int, b: int) -> list[set[str]]:
        key = (body[nb.independent[a]], body[nb.dependent[b]])
        if key not in cache:
            cache[key] = mech.path_rows(*key)
        return cache[key]

    return path


def _complexity(weights: dict[tuple[int, int], Term]) -> tuple[int, int, int, int]:
    """How far a split is from simple: numeric weights, nominal-only ones, sums, terms."""
    terms = list(weights.values())
    return (sum(t.status is Status.NUMERIC for t in terms), sum(t.status is Status.NOMINAL_ONLY for t in terms),
            sum(isinstance(t.weight, sp.Add) for t in terms), len(terms))


SPLIT_RETRY_MOST, SPLIT_RETRY_SHARE = 12, 0.05  # other splits are tried only when the classical one leaves few
SPLIT_RETRY_WEIGHTS = 1500  # ... and has at most this many weights (beyond, each other split costs what the first did)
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
    independent, dependent = greedy_split(W, [k for k in order if k not in set(nb.no_effect)], nb.rank)
    if len(independent) != nb.rank:
        return None
    return NumericBase(nb.names, nb.rank, nb.no_effect, independent, dependent,
                       beta_qr(W, independent, dependent), nb.singular_values)


def _base_parameters(mech: Mechanism, nb: NumericBase, weights: dict) -> list[BaseParameter]:
    """Base parameters in the order of the standard ones, each lead first; a regrouped one is
    named as Khalil's, ZZR1, unless that is a standard parameter's name (of a body R1) or a base
    parameter's already: then ZZR_1 (ZZR__1, ...), each name once."""
    names, params = mech.parameter_names, []
    taken = set(names)
    for a, i in sorted(enumerate(nb.independent), key=lambda x: x[1]):
        terms = [Term(names[i], sp.Integer(1), 1.0, 0, Status.VERIFIED)]
        for b, j in sorted(enumerate(nb.dependent), key=lambda x: x[1]):
            if (a, b) in weights:
                t = weights[a, b]
                terms.append(Term(names[j], t.weight, float(t.value), t.dimension, t.status, t.rejected))
        kind, body = mech.parameters[i]
        name, marker = names[i], "R"
        while len(terms) > 1 and (name == names[i] or name in taken):
            name, marker = kind + marker + body, marker + "_"
        taken.add(name)
        params.append(BaseParameter(name, names[i], tuple(terms)))
    return params
