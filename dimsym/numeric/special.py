"""Is the nominal geometry special? W there against W at a re-drawn geometry.

A named length at 0 that aligns two axes, or equal named constants that are one quantity of
the design (coaxial joints, a symmetric part), give W a lower rank at the nominal geometry
than at generic ones: a base set found there would hold there alone. `special_geometry`
refuses such a file, or warns where only the parameters with no effect differ, or raises
`EqualConstantsTied` with the groups of equal constants whose tie keeps the nominal rank,
so that the analysis runs again with them tied.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import InputError
from ..io.mechanism import Mechanism, tied_text
from ..types import ObservationSpec
from .base import NumericBase, compressed, no_effect_columns, numeric_rank
from .dimensions import column_scales
from .geometry import UNDRAWABLE, Geometry, search_geometry
from .observation import observe


def redrawn_rank(mech: Mechanism, spec: ObservationSpec) -> tuple[int, list[int]] | None:
    """The rank and the parameters with no effect of W at a re-drawn geometry (seeded); None
    where there are no named constants, or no geometry near the nominal one can be evaluated."""
    geometry = search_geometry(mech)
    if not geometry.values:
        return None
    rng, scales = np.random.default_rng(spec.seed + 5), column_scales(mech)
    for attempt in range(4):
        g = geometry.redraw(rng, spread=0.8 ** attempt, wide=not mech.closures)
        try:
            Wg = compressed(observe(mech, g, spec))
            return numeric_rank(Wg, scales)[0], no_effect_columns(Wg, scales)
        except UNDRAWABLE:
            continue
    return None  # the symbolic stage says so


def special_geometry(mech: Mechanism, nb: NumericBase, spec: ObservationSpec, tie_equal: bool = True,
                     redrawn: Callable[[], tuple[int, list[int]] | None] | None = None) -> list[str]:
    """Compare W at a re-drawn geometry with the nominal one (`redrawn`: redrawn_rank, maybe
    started early by run_soon). The same rank and parameters with no effect: nothing to say. A
    different rank (a named length at 0 aligning two axes) is refused: the set would be a
    base set at the nominal geometry alone. The same rank but other parameters with no
    effect: a warning that the result holds at the nominal geometry only, as `dimsym check`
    then finds."""
    found = redrawn() if redrawn is not None else redrawn_rank(mech, spec)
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
        tied = _equal_values_that_keep_the_rank(mech, nb, geometry, spec) if not suspects else None
        if tied and tie_equal:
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


class EqualConstantsTied(Exception):
    """The nominal geometry is special only because these groups of equal named constants are
    one quantity each: the analysis starts again with them tied (tie_constants)."""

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


def _groups_kept_equal(g: dict[str, float], mech: Mechanism, groups: list[list[str]]) -> dict[str, float]:
    """A re-drawn geometry with each group equal again (a length keeps its own sign)."""
    g = dict(g)
    for first, *rest in groups:
        for name in rest:
            g[name] = math.copysign(abs(g[first]), mech.lengths[name]) if name in mech.lengths else g[first]
    return g


def _equal_values_that_keep_the_rank(mech: Mechanism, nb: NumericBase, geometry: Geometry,
                                     spec: ObservationSpec) -> list[list[str]] | None:
    """When W at re-drawn geometries that keep equal named values equal has the nominal rank:
    the groups of equal values that must stay equal for it (each untied alone raises the
    rank, found by halving: a set of groups untied together that keeps the rank holds none;
    all of them when no single one does), each without the members that, untied alone, keep
    the rank (`_without_bystanders`), split into pairs where pairs keep it (`_in_pairs`).
    None when tying does not keep the rank."""
    groups = equal_value_groups(mech)
    if not groups:
        return None
    rng, scales = np.random.default_rng(spec.seed + 6), column_scales(mech)

    def rank_with(tied_groups):
        g = _groups_kept_equal(geometry.redraw(rng, wide=not mech.closures), mech, tied_groups)
        try:
            W = compressed(observe(mech, g, spec))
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
