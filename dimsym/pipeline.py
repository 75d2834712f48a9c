"""`analyze(mechanism, options) -> Result`: the stages in order, with their timings."""
from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import os
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import sympy as sp

from .numeric.base import (SPLIT_ORDER, NumericBase, beta_qr, beta_split_holds, compressed, greedy_split, no_effect_columns,
                   numeric_base, numeric_rank, priority_order)
from .numeric.dimensions import column_scales, parameter_dimensions, weight_dimension
from .errors import InputError, MechanismError
from .linalg import (RANK_TOL, WELL_CONDITIONED, column_norms, rank, unit_columns, with_capped_blas_threads,
                     worker_threads)
from .numeric.identifiability import identifiability_report
from .numeric.loops import freed_nominal
from .io.mechanism import Mechanism, load, slot_mechanism, tie_constants, tied_text, with_q0
from .numeric.model import build_model
from .choices import resolve_observation
from .numeric.observation import PART_QUANTITY, observe, tight_subtree_of_split
from .numeric.geometry import Geometry, radicals, search_geometry
from .symbolic.weights import UNDRAWABLE, ZERO_WEIGHT, Slots, Space, symbolic_weights
from .types import AnalysisOptions, BaseParameter, Result, Status, Term


@with_capped_blas_threads
def numeric_stage(mech: Mechanism, samples: int | None = None, seed: int = 0, observation: str | None = None,
                  part: str = "full") -> tuple[NumericBase, np.ndarray]:
    """The numeric base of `mech` at its nominal geometry, and the observation matrix."""
    W = observe(mech, None, samples, seed, resolve_observation(observation, part), part)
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
    clock, timings = time.perf_counter(), {}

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
    W = observe(mech, None, options.samples, options.seed, options.observation_used, options.part)
    redrawn = _soon(W, _redrawn_rank, mech, options) if options.redraws else None  # beside the numeric base
    R = compressed(W)  # the splits and weights need W^T W only
    nb = numeric_base(R, mech.parameter_names, candidate_orders(mech)[0], column_scales(mech))
    lap("numeric")
    try:
        special = special_geometry(mech, nb, options, redrawn) if options.redraws else []
    except EqualConstantsTied as tied:
        lap("untied")
        return _analyze_tied(mech, tied.groups, options, progress, sum(timings.values()))
    if options.method == "mlc1994":  # serial chains: no nominal configuration to choose
        result = _closed_form(mech, nb, W, options, timings, lap)
        tell("done", 1, 1)
        return dataclasses.replace(result, warnings=(*special, *result.warnings)) if special else result
    orders = candidate_orders(mech)
    observed = _RedrawnObservations(mech, nb, options)
    slotted = slot_mechanism(mech)
    slot_observed = None if slotted is None else (slotted, _RedrawnObservations(slotted, nb, options))
    best, tried = None, []
    for k, order in enumerate(orders):
        observed.tell = lambda n, k=k: tell("symbolic", k, len(orders), f"{SPLIT_NAMES[k]} split, "
                                                                         f"re-drawn geometry {n}")
        tell("symbolic", k, len(orders), f"{SPLIT_NAMES[k]} split")
        split = nb if k == 0 else split_by(R, nb, order)
        if split is None or set(split.dependent) in tried:
            continue  # the same phi2 as a split tried: the same weights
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
    lap("symbolic")
    _, nb, weights, warnings, chosen = best
    warnings = special + warnings
    names = mech.parameter_names
    params = _assemble(mech, nb, weights)
    warnings += tilted_axes_note(mech, params)
    forced = [n for n in mech.options.dependent if names.index(n) in nb.independent]
    if forced:
        warnings.append(f"options.dependent: {', '.join(forced)} cannot be dependent (independent of the others)")
    if nominal is not None:
        warnings.append(nominal_note(mech, nominal))
    timings["total"] = sum(timings.values())
    settings = {"rows": len(W), "seed": options.seed, "redraws": options.redraws, "engine": options.engine,
                "alpha_factors": options.alpha_factors, "sums": options.sums, "split": SPLIT_NAMES[chosen],
                "observation": options.observation_used, "part": options.part}
    if nb.rank == 0:
        warnings.append(f"no combination of the parameters has an effect on {PART_QUANTITY[options.part]}: "
                        "the set is empty (n_base = 0)")
    report = None
    if options.identifiability:
        values = None if options.nominal is None else _nominal_vector(names, options.nominal)
        report = identifiability_report(W, nb, [p.name for p in params], options.observation_used, values)
    tell("done", 1, 1)
    return Result(mech, len(names), nb.rank, params, [names[k] for k in nb.no_effect], nb, timings, warnings,
                  settings, options, report, nominal)


def tilted_axes_note(mech: Mechanism, params: list[BaseParameter]) -> list[str]:
    """Why numeric weights between bodies with a joint axis off the coordinate axes stay so
    (romeo_laas_small: 13 such axes, every one of its 666 numeric weights across one): the
    axis is numbers of the file, not named constants, and the search writes weights in the
    named constants with small rational coefficients."""
    tilted = [b.name for b in mech.bodies if b.joint != "fixed" and sum(c != 0 for c in b.axis) > 1]
    if not tilted:
        return []
    body = {k + b: b for k, b in mech.parameters}
    across = sum(bool(set(mech.path_bodies(body[p.lead], body[t.parameter])) & set(tilted))
                 for p in params for t in p.terms if t.status is Status.NUMERIC)
    if not across:
        return []
    names = ", ".join(tilted[:4]) + (f" and {len(tilted) - 4} more" if len(tilted) > 4 else "")
    return [f"{across} numeric weights are between bodies with a joint axis off the coordinate axes ({names}): "
            "an axis is numbers of the file, not named constants, and weights are written in the named constants "
            "with small rational coefficients (a tilt given as named angles of the row's rpy, about z, is re-drawn "
            "and searched)"]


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
        raise ValueError(f"unknown analysis option(s) {', '.join(unknown)}; expected {', '.join(AnalysisOptions.names())}")
    options = AnalysisOptions() if options is None else options
    return dataclasses.replace(options, **overrides) if overrides else options


def _closed_form(mech: Mechanism, nb: NumericBase, W: np.ndarray, options: AnalysisOptions, timings: dict,
                 lap) -> Result:
    """Theorem 5's set (1994) as the result; W only gives the rank it is compared with."""
    from .theory.mlc1994 import theorem5_set
    rows, notes = theorem5_set(mech)
    lap("symbolic")
    params = [BaseParameter(name, lead, terms) for name, lead, terms in rows]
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
    return Result(mech, len(names), len(params), params, [names[k] for k in nb.no_effect], nb, timings, warnings,
                  settings, options)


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


def _redrawn_rank(mech: Mechanism, options: AnalysisOptions) -> tuple[int, list[int]] | None:
    """The rank and the parameters with no effect of W at a re-drawn geometry (seeded); None
    where there are no named constants, or no geometry near the nominal one can be evaluated."""
    geometry = search_geometry(mech)
    if not geometry.values:
        return None
    rng, scales = np.random.default_rng(options.seed + 5), column_scales(mech)
    for attempt in range(4):
        g = geometry.redraw(rng, spread=0.8 ** attempt, wide=not mech.closures)
        try:
            Wg = compressed(observe(mech, g, options.samples, options.seed, options.observation_used, options.part))
            return numeric_rank(Wg, scales)[0], no_effect_columns(Wg, scales)
        except UNDRAWABLE:
            continue
    return None  # the symbolic stage says so


def special_geometry(mech: Mechanism, nb: NumericBase, options: AnalysisOptions,
                     redrawn: Callable[[], tuple[int, list[int]] | None] | None = None) -> list[str]:
    """Compare W at a re-drawn geometry with the nominal one (`redrawn`: _redrawn_rank, as
    _soon started it). The same rank and parameters with no effect: nothing to say. A
    different rank (a named length at 0 aligning two axes) is refused: the set would be a
    base set at the nominal geometry alone. The same rank but other parameters with no
    effect: a warning that the result holds at the nominal geometry only, as `dimsym check`
    then finds."""
    found = redrawn() if redrawn is not None else _redrawn_rank(mech, options)
    if found is None:
        return []
    geometry = search_geometry(mech)
    rank, zero = found
    if rank == nb.rank and zero == nb.no_effect:
        return []
    suspects = [(f"lengths.{n}", f"{n} = 0") for n, v in mech.lengths.items() if v == 0] + \
               [(f"angles.{n}", f"{n} = {v:g}") for n, v in mech.angles.items()
                if min(abs(math.sin(v)), abs(math.cos(v))) < 1e-12]
    where = ", ".join(s for _, s in suspects) or "the nominal values of the named lengths and angles"
    if rank != nb.rank:
        key = suspects[0][0] if len(suspects) == 1 else "lengths/angles"
        tied = _equal_values_that_keep_the_rank(mech, nb, geometry, options) if not suspects else None
        if tied and options.tie_equal:
            raise EqualConstantsTied(tied)
        if tied:
            names = tied_text(tied, mech)
            raise InputError(mech.path, "lengths/angles",
                             f"the nominal geometry is special: W has rank {nb.rank} there but {rank} at a re-drawn "
                             f"geometry, and {nb.rank} again when named constants of equal value stay equal ({names}):"
                             " those are one quantity of the design (coaxial joints, a symmetric part), so give each "
                             "group one symbol (for a URDF or MJCF file: --merge-equal), or leave out --no-merge-equal")
        raise InputError(mech.path, key, f"the nominal geometry is special ({where}): W has rank {nb.rank} there "
                                         f"but {rank} at a re-drawn geometry, so its base parameters would hold "
                                         "there alone; give the named constants generic values (a value meant to "
                                         "stay fixed is written as a bare number in the rows)")
    names = mech.parameter_names
    gained = [names[k] for k in nb.no_effect if k not in zero]
    lost = [names[k] for k in zero if k not in nb.no_effect]
    which = gained or lost
    verb = "has" if len(which) == 1 else "have"
    what = (f"{', '.join(gained)} {verb} no effect there but an effect at a re-drawn geometry" if gained else
            f"{', '.join(lost)} {verb} an effect there but none at a re-drawn geometry")
    return [f"the nominal geometry is special ({where}): {what}; the result holds at the nominal geometry "
            "only (dimsym check does not confirm it elsewhere)"]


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


class EqualConstantsTied(Exception):
    """The nominal geometry is special only because these groups of equal named constants are
    one quantity each: `analyze` starts again with them tied (tie_constants)."""

    def __init__(self, groups: list[list[str]]):
        super().__init__("; ".join(" = ".join(g) for g in groups))
        self.groups = groups


def equal_value_groups(mech: Mechanism) -> list[list[str]]:
    """Named lengths of equal magnitude (relative 1e-12, as --merge-equal compares them), and
    named angles of equal value: the groups of two or more, in file order."""
    groups: list[list[str]] = []
    for values, magnitude in ((mech.lengths, abs), (mech.angles, lambda v: v)):
        for name, v in values.items():
            if v == 0:
                continue
            group = next((g for g in groups if g[0] in values and
                          abs(magnitude(values[g[0]]) - magnitude(v)) <= 1e-12 * abs(v)), None)
            if group is None:
                groups.append([name])
            else:
                group.append(name)
    return [g for g in groups if len(g) > 1]


def _tied(g: dict[str, float], mech: Mechanism, groups: list[list[str]]) -> dict[str, float]:
    """A re-drawn geometry with each group equal again (a length keeps its own sign)."""
    g = dict(g)
    for first, *rest in groups:
        for name in rest:
            g[name] = math.copysign(abs(g[first]), mech.lengths[name]) if name in mech.lengths else g[first]
    return g


def _equal_values_that_keep_the_rank(mech: Mechanism, nb: NumericBase, geometry: Geometry,
                                     options: AnalysisOptions) -> list[list[str]] | None:
    """When W at re-drawn geometries that keep equal named values equal has the nominal rank:
    the groups of equal values that must stay equal for it (each untied alone raises the
    rank, found by halving: a set of groups untied together that keeps the rank holds none;
    all of them when no single one does), each without the members that, untied alone, keep
    the rank (`_without_bystanders`), split into pairs where pairs keep it (`_in_pairs`).
    None when tying does not keep the rank."""
    groups = equal_value_groups(mech)
    if not groups:
        return None
    rng, scales = np.random.default_rng(options.seed + 6), column_scales(mech)

    def rank_with(tied_groups):
        g = _tied(geometry.redraw(rng, wide=not mech.closures), mech, tied_groups)
        try:
            W = compressed(observe(mech, g, options.samples, options.seed, options.observation_used, options.part))
        except UNDRAWABLE:
            return None
        return numeric_rank(W, scales)[0]

    if rank_with(groups) != nb.rank:
        return None

    def needed(untied: list[list[str]]) -> list[list[str]]:
        if rank_with([g for g in groups if g not in untied]) in (nb.rank, None):
            return []
        if len(untied) == 1:
            return untied
        half = len(untied) // 2
        return needed(untied[:half]) + needed(untied[half:])

    return _in_pairs(_without_bystanders(needed(groups) or groups, rank_with, nb.rank), rank_with, nb.rank) or None


RankWith = Callable[[list[list[str]]], "int | None"]  # W's rank at a re-drawn geometry keeping these groups tied


def _without_bystanders(groups: list[list[str]], rank_with: RankWith, rank: int) -> list[list[str]]:
    """Each group without the members that, untied alone, keep the rank (a length that only
    happens to equal two coaxial offsets); a group left with one member is none."""
    kept = [list(g) for g in groups]
    for k in range(len(kept)):
        for name in list(kept[k]):
            fewer = [n for n in kept[k] if n != name]
            if rank_with(kept[:k] + ([fewer] if len(fewer) > 1 else []) + kept[k + 1:]) == rank:
                kept[k] = fewer
    return [g for g in kept if len(g) > 1]


def _in_pairs(groups: list[list[str]], rank_with: RankWith, rank: int) -> list[list[str]]:
    """The groups split into pairs that stay equal apart from the rest, where that keeps the
    rank (two coaxial joints on the left hand, two on the right: their four equal lengths
    are two quantities); a larger quantity sharing its value with another stays one group."""
    def pairs(group: list[str], others: list[list[str]]) -> list[list[str]]:
        if len(group) < 4:
            return [group]
        for other in group[1:]:
            pair, rest = [group[0], other], [n for n in group if n not in (group[0], other)]
            if rank_with(others + [pair, rest]) == rank:
                return [pair] + pairs(rest, others + [pair])
        return [group]

    split: list[list[str]] = []
    for k, group in enumerate(groups):
        split += pairs(group, split + groups[k + 1:])
    return split

THREADED_WORK = 1e8  # rows x columns^2 of W (its QR's work) from which a second W is computed on a thread: two W at
# once took 0.98 of the time of one after the other at 7e7 (g1 with hands), 0.66 at romeo's 2e8, 0.61 at tiago_dual's
# 8e8; below, the threads contend for the GIL (a loop of 130 columns took 1.6x as long)


def _large(W: np.ndarray) -> bool:
    """Whether W is large enough for a second one on a thread to gain (THREADED_WORK)."""
    return W.shape[0] * W.shape[1] ** 2 >= THREADED_WORK


def _soon(W: np.ndarray, function: Callable, *args) -> Callable[[], object]:
    """function(*args) started now on a worker thread where W (of the size the function will
    observe) is large enough for threads to gain, else run when asked: what it returns, or
    raises, when asked (tiago_dual's re-drawn W of special_geometry beside its numeric base)."""
    workers = worker_threads()
    if workers >= 2 and _large(W):
        try:
            return _executor(workers).submit(function, *args).result
        except RuntimeError:  # no thread can start (the interpreter shuts down): when asked, as on one
            pass
    return lambda: function(*args)


class _RedrawnObservations:
    """W at re-drawn geometries, computed once and shared by every candidate split, and the
    weights of a split there (`beta`). The split is known, so W needs rows for its rank only
    (known_split_sample_count: a W of half the rows or fewer, the cost of a fit's geometry), and
    is used only where its independent columns are WELL_CONDITIONED, and, where a tight subtree
    set its rows, where its weights agree with a full W's at the first geometry. Where that W does not show
    the split, W is observed with more samples, for good: the fewest of a full W (joints that
    mimic others leave a hand's fingers one row a sample), then the nominal W's own count (the
    hg rows of a configuration are far from independent: a tree's W_hg can miss its rank at the
    fewest configurations that rows alone would give)."""

    ROWS = ("rank", "fewest", "default")  # the samples of W, fewest first (see observe)
    AGREEMENT = 1e-8  # relative, each weight: the short W's beta against the fewest samples' (_accurate)

    def __init__(self, mech: Mechanism, nb: NumericBase, options: AnalysisOptions):
        self.mech, self.nb, self.options = mech, nb, options
        self.cache: dict[tuple, np.ndarray] = {}
        self.betas: dict[tuple, np.ndarray] = {}
        self.rows = "rank" if options.samples is None else "default"  # given samples: those at every level
        model = build_model(mech)
        self.data = model.pin_model.createData()  # one workspace for every geometry's W
        tight = tight_subtree_of_split(model, nb.independent, options.observation_used, options.part)
        self.unproven = self.few_rows and tight is not None  # the short W's accuracy: see _accurate
        self.scales = column_scales(mech)  # of the no-effect check, the same at every geometry
        self.tell = lambda n: None  # progress: told the count of geometries observed
        self.observed = 0  # W computed, those dropped for more samples included (the count told)
        self.ahead: dict[tuple, object] = {}  # prefetched: (geometry, rows[, split]) -> W, beta or what it raised
        self.local = threading.local()  # a worker thread's pinocchio workspace

    @property
    def few_rows(self) -> bool:
        return self.rows == "rank"

    def __call__(self, geometry: dict[str, float]) -> np.ndarray:
        key = _key(geometry)
        if key not in self.cache:
            W = self._ahead((key, self.rows))
            self.cache[key] = self._observed(geometry, self.rows, self.data) if W is None else W
            self.observed += 1
            self.tell(self.observed)
        return self.cache[key]

    def beta(self, geometry: dict[str, float], split: NumericBase) -> np.ndarray:
        """The weights of `split` at a re-drawn geometry; MechanismError where its rank changes
        (beta_split_holds: one QR for the weights and that check)."""
        key = (_key(geometry), tuple(split.independent))
        if key not in self.betas:
            W = self(geometry)  # a geometry without W (loops that do not close) fails with any rows
            try:
                B = self._ahead((*key, self.rows))
                B = self._weights(W, split, self.rows) if B is None else B
                if self.unproven:
                    self.unproven = False
                    self._accurate(geometry, split, W, B)
                self.betas[key] = B
            except MechanismError:
                if self.rows == "default":
                    raise
                self.rows, self.cache = self.ROWS[self.ROWS.index(self.rows) + 1], {}  # more samples, for good
                self.ahead.clear()
                return self.beta(geometry, split)
        return self.betas[key]

    def weights_of(self, split: NumericBase) -> "_SplitWeights":
        """beta(., split) as the symbolic stage asks it: one geometry at a time, or many ahead."""
        return _SplitWeights(self, split)

    def prefetch(self, geometries: Iterable[dict[str, float]], split: NumericBase) -> None:
        """W and the weights of `split` at the geometries not known yet, with the rows of now,
        computed on worker_threads() threads (one builds W, whose pinocchio calls hold the GIL,
        while another's QR runs without it: romeo's re-drawn W in 0.66 of the time) and kept for
        __call__ and beta, which use them exactly as what they would have computed. The
        geometries are read only as far as they are used: none on one thread."""
        workers, rows, split_key = worker_threads(), self.rows, tuple(split.independent)
        if workers < 2:
            return
        geometries = iter(geometries)
        if not self.cache:  # one W of now's rows tells whether threads gain: the first one asked
            first = next(geometries, None)
            if first is None:
                return
            try:
                self(first)
            except Exception as exc:  # noqa: BLE001 (raised where it is asked, not computed again)
                self.ahead[_key(first), rows] = exc
                return
            geometries = itertools.chain([first], geometries)
        if not _large(next(iter(self.cache.values()))):
            return
        todo = {_key(g): g for g in geometries if (_key(g), split_key) not in self.betas}
        todo = {k: g for k, g in todo.items() if (k, split_key, rows) not in self.ahead}
        try:
            outcomes = _executor(workers).map(lambda kg: self._outcome(kg[1], self.cache.get(kg[0]), split, rows),
                                              todo.items())
        except RuntimeError:  # no thread takes work (the interpreter shuts down: a thread outliving the main one)
            return
        for k, (W, B) in zip(todo, outcomes):
            if k not in self.cache:
                self.ahead[k, rows] = W
            self.ahead[k, split_key, rows] = B

    def _ahead(self, key: tuple):
        """What prefetch computed for `key` (None: nothing): returned once, or raised if it raised."""
        outcome = self.ahead.pop(key, None)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    def _outcome(self, geometry: dict[str, float], W: np.ndarray | None, split: NumericBase, rows: str) -> tuple:
        """(W, beta) at a geometry on a worker thread, each replaced by the exception it raised."""
        if W is None:
            if not hasattr(self.local, "data"):
                self.local.data = build_model(self.mech).pin_model.createData()
            try:
                W = self._observed(geometry, rows, self.local.data)
            except Exception as exc:  # noqa: BLE001 (raised again where it is used, as it would have been)
                return exc, exc
        try:
            return W, self._weights(W, split, rows)
        except Exception as exc:  # noqa: BLE001
            return W, exc

    def _observed(self, geometry: dict[str, float], rows: str, data) -> np.ndarray:
        """W at a geometry with the samples of `rows` (see ROWS); MechanismError where the
        parameters with no effect are others than at the nominal geometry."""
        o = self.options
        few = self.nb.independent if rows == "rank" else None
        Wg = compressed(observe(self.mech, geometry, o.samples, o.seed, o.observation_used, o.part,
                                independent=few, fewest=rows != "default", data=data))
        if no_effect_columns(Wg, self.scales) != self.nb.no_effect:
            raise MechanismError("the parameters with no effect change at a re-drawn geometry: the nominal "
                                 "geometry is special (a named length or angle at 0?); give generic values")
        return Wg

    @staticmethod
    def _weights(W: np.ndarray, split: NumericBase, rows: str) -> np.ndarray:
        return beta_split_holds(W, split.independent, split.dependent, WELL_CONDITIONED if rows == "rank" else RANK_TOL)

    def _accurate(self, geometry: dict[str, float], split: NumericBase, W: np.ndarray, B: np.ndarray) -> None:
        """MechanismError unless beta from the short W agrees with beta from the fewest samples of a
        full W, to AGREEMENT in each weight, at the first geometry: asked where a tight subtree set
        the short W's rows, whose margin is a count (a W of romeo's at 18 samples for its 20 passed
        the conditioning test, its beta 1e-7 off: the fits' own tolerance). One W more for the
        analysis; the weights that join none of the columns' scale (scaled below 1e-6) are not compared."""
        o = self.options
        full = compressed(observe(self.mech, geometry, o.samples, o.seed, o.observation_used, o.part, fewest=True,
                                  data=self.data))
        try:
            reference = beta_split_holds(full, split.independent, split.dependent, RANK_TOL)
        except MechanismError:
            return  # the full W cannot tell either: the short one stands
        norms = column_norms(W)
        scaled = np.abs(reference) * norms[split.independent][:, None] / norms[split.dependent]
        weights = scaled > 1e-6
        error = np.abs(B - reference)[weights] / np.abs(reference)[weights]
        if error.size and error.max() > self.AGREEMENT:
            raise MechanismError(f"the short W's weights are {error.max():.1e} off those of a full W")


def _key(geometry: dict[str, float]) -> tuple:
    return tuple(sorted(geometry.items()))


@dataclasses.dataclass(frozen=True)
class _SplitWeights:
    """The weights of one split at re-drawn geometries (a `beta_at` of the symbolic stage), with
    prefetch (geometry.prefetch)."""

    observed: _RedrawnObservations
    split: NumericBase

    def __call__(self, geometry: dict[str, float]) -> np.ndarray:
        return self.observed.beta(geometry, self.split)

    def prefetch(self, geometries: Iterable[dict[str, float]]) -> None:
        self.observed.prefetch(geometries, self.split)


@functools.lru_cache(maxsize=None)
def _executor(workers: int):
    """The worker threads of prefetch (one pool of each size, kept for the process; a forked
    child makes its own: it inherits the pools but not their threads, and would wait forever).
    Imported here: importing concurrent.futures' threads registers an exit hook, which fails
    once the interpreter shuts down (RuntimeError)."""
    from concurrent.futures import ThreadPoolExecutor
    return ThreadPoolExecutor(workers, thread_name_prefix="dimsym-redrawn")


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_executor.cache_clear)


def _symbolic_stage(mech, nb: NumericBase, W, observed, options: AnalysisOptions, slot_observed=None):
    """Symbolic weights of one split, checked at the re-drawn geometries. `observed` is the W
    at re-drawn geometries; `slot_observed` the slot mechanism and its own, when the rows have slots."""
    norms = column_norms(W)
    dims = parameter_dimensions(mech)
    dim = np.array([[weight_dimension(dims[i], dims[j]) for j in nb.dependent] for i in nb.independent], dtype=object)
    scaled = np.abs(nb.beta) * norms[nb.independent][:, None] / norms[nb.dependent][None, :]  # beta of unit columns
    slots = None
    if slot_observed is not None:
        slotted, at_slots = slot_observed
        slots = Slots(Geometry(dict(slotted.lengths), dict(slotted.angles), radicals=radicals(mech)),
                      at_slots.weights_of(nb), _paths(slotted, nb),
                      bool(mech.couplings), {sp.Symbol(s.name): s.expression for s in mech.slots})
    named = Space(search_geometry(mech),
                  observed.weights_of(nb), _paths(mech, nb),
                  bool(mech.couplings))
    return symbolic_weights(nb.beta, scaled > ZERO_WEIGHT, dim.reshape(nb.beta.shape), named,
                            np.random.default_rng(options.seed + 1), options, slots=slots,
                            wide_fits=not mech.closures)


def _numeric_through_couplings(mech: Mechanism, nb: NumericBase, weights: dict[tuple[int, int], Term]) -> bool:
    """Whether every weight left numeric (and none nominal-only) has a coupled joint on its
    path: such weights are quotients of the coupling's geometry, which another split does
    not remove (pr2's 24 and tiago_pro's 52 stayed numeric under every split, and tiago_pro
    spent 14 of its 20 s on the three other splits)."""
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
SPLIT_RETRY_WEIGHTS = 1500  # ... and has at most this many weights (a 96-joint tree: 2696, each other split 40 s)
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


def _assemble(mech: Mechanism, nb: NumericBase, weights: dict) -> list[BaseParameter]:
    """Base parameters in the order of the standard ones, each lead first."""
    names, params = mech.parameter_names, []
    for a, i in sorted(enumerate(nb.independent), key=lambda x: x[1]):
        terms = [Term(names[i], sp.Integer(1), 1.0, 0, Status.VERIFIED)]
        for b, j in sorted(enumerate(nb.dependent), key=lambda x: x[1]):
            if (a, b) in weights:
                t = weights[a, b]
                terms.append(Term(names[j], t.weight, float(t.value), t.dimension, t.status, t.rejected))
        kind, body = mech.parameters[i]
        params.append(BaseParameter(kind + ("R" if len(terms) > 1 else "") + body, names[i], terms))
    return params
