"""The one home of the result types and of the analysis options.

`Status` of a weight, `Term` (one dependent parameter and its weight), `BaseParameter`,
`Result` (what `analyze` returns) and `AnalysisOptions` (how it analyses, validated once
when built). The renderings of a `Result` are `report`'s; its methods call them.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import TYPE_CHECKING

import sympy as sp

from .choices import ENGINES, METHODS, OBSERVATIONS, PARTS, resolve_observation
from .report import latex
from .report import render as report

if TYPE_CHECKING:
    from .io.mechanism import Mechanism
    from .numeric.base import NumericBase
    from .numeric.identifiability import Identifiability


class Status(str, Enum):
    """How far a weight is confirmed; serialised as its value."""

    VERIFIED = "verified"  # matched at the nominal and at every re-drawn geometry
    NOMINAL_ONLY = "nominal-only"  # matched at the nominal geometry only (re-draws could not be evaluated)
    NUMERIC = "numeric"  # no symbolic form found: the number, valid at the nominal geometry

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Term:
    """One parameter of a base parameter with its weight (`parameter` is empty while the
    symbolic stage works on index pairs)."""

    parameter: str
    weight: sp.Expr  # symbolic, or the number itself when status is numeric
    value: float  # the numeric weight at the nominal geometry
    dimension: int | None  # length exponent of the weight; None with friction
    status: Status
    rejected: tuple[str, ...] = ()  # candidates that failed, and why

    def __post_init__(self):
        if type(self.status) is not Status:  # a long chain makes tens of thousands of Terms
            object.__setattr__(self, "status", Status(self.status))
        if type(self.rejected) is not tuple:
            object.__setattr__(self, "rejected", tuple(self.rejected))


@dataclass(frozen=True)
class BaseParameter:
    name: str  # the lead parameter, with R (Khalil's "regrouped") when others join it: ZZR1
    lead: str
    terms: tuple[Term, ...]  # the lead first (weight 1), then the dependent parameters

    def __post_init__(self):
        object.__setattr__(self, "terms", tuple(self.terms))

    @property
    def expression(self) -> sp.Expr:
        return sp.Add(*[t.weight * sp.Symbol(t.parameter) for t in self.terms])


class OptionError(ValueError):
    """An analysis option out of its range; `option` names it."""

    def __init__(self, option: str, expected: str, got):
        self.option = option
        super().__init__(f"{option} must be {expected}, got {got!r}")


def _whole(name: str, value, minimum: int, optional: bool = False, maximum: int | None = None) -> None:
    if optional and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum or \
            (maximum is not None and value > maximum):
        most = f" and <= {maximum}" if maximum is not None else ""
        raise OptionError(name, f"a whole number >= {minimum}{most}" + (" or None" if optional else ""), value)


MAX_REDRAWS = 100  # re-drawn geometries a weight is checked at (3 is the default): 10^9 ran for hours


@dataclass(frozen=True)
class AnalysisOptions:
    """How `analyze` works; every value is checked here, once (ValueError naming the option).

    method: 'iriarte' (default: numeric base, dimensional search) or 'mlc1994' (the closed
    form of Theorem 5 for serial chains, dimsym/theory/mlc1994.py; the search options unused);
    engine: 'indexed' (default) or 'enumerate' (the published search); alpha_factors: how
    many sin/cos factors a monomial may have; sums: fit non-monomial weights as sums;
    redraws: geometries at which each weight is re-checked (K >= 3 advised); samples: random
    states stacked in W (None: rows >= 4x columns); seed: of every random draw;
    observation: 'dynamic' (inverse dynamics at random states) or 'hg' (inertia matrix and
    gravity load at random configurations; same base set); None: 'dynamic', or 'hg' for a
    part (`observation_used`); part: 'full', 'inertia' (H alone) or 'gravity' (tau_g
    alone), which need 'hg' and the iriarte method; identifiability: add the singular
    values and standard deviations of the base regressor; nominal: values of (some of) the
    standard parameters, for relative standard deviations (with identifiability); tie_equal:
    where the nominal geometry is special only because named constants of equal value are one
    quantity of the design, tie them (one symbol a group, said in the warnings and the result's
    `tied_constants`) instead of refusing the file.
    """

    engine: str = "indexed"
    alpha_factors: int = 4
    sums: bool = True
    redraws: int = 3
    samples: int | None = None
    seed: int = 0
    method: str = "iriarte"
    observation: str | None = None
    part: str = "full"
    identifiability: bool = False
    nominal: dict | None = None
    tie_equal: bool = True

    def __post_init__(self):
        if self.engine not in ENGINES:
            raise OptionError("engine", f"one of {', '.join(ENGINES)}", self.engine)
        if self.method not in METHODS:
            raise OptionError("method", f"one of {', '.join(METHODS)}", self.method)
        if not isinstance(self.sums, bool):
            raise OptionError("sums", "True or False", self.sums)
        _whole("alpha_factors", self.alpha_factors, 0)
        _whole("redraws", self.redraws, 0, maximum=MAX_REDRAWS)
        _whole("samples", self.samples, 0, optional=True)
        _whole("seed", self.seed, 0)
        if self.part not in PARTS:
            raise OptionError("part", f"one of {', '.join(PARTS)}", self.part)
        if self.observation not in (None, *OBSERVATIONS):
            raise OptionError("observation", f"one of {', '.join(OBSERVATIONS)} or None", self.observation)
        if self.part != "full" and self.observation == "dynamic":
            raise OptionError("observation", f"'hg' (or None) with part {self.part!r}", self.observation)
        if self.method == "mlc1994" and (self.part != "full" or self.identifiability):
            raise OptionError("method", "'iriarte' for a part or identifiability numbers", self.method)
        if not isinstance(self.identifiability, bool):
            raise OptionError("identifiability", "True or False", self.identifiability)
        if not isinstance(self.tie_equal, bool):
            raise OptionError("tie_equal", "True or False", self.tie_equal)
        if self.nominal is not None and not (isinstance(self.nominal, dict) and all(
                isinstance(k, str) and isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) < 1e12
                for k, v in self.nominal.items())):
            raise OptionError("nominal", "a mapping of parameter names to finite numbers", self.nominal)

    @property
    def observation_used(self) -> str:
        """The observation the analysis builds: `observation`, or its default for the part."""
        return resolve_observation(self.observation, self.part)

    @property
    def observation_spec(self) -> ObservationSpec:
        """The observation of W these options ask for, at every geometry."""
        return ObservationSpec(self.samples, self.seed, self.observation_used, self.part)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


@dataclass(frozen=True)
class ObservationSpec:
    """What W observes and from which random states: the same at every geometry of an analysis.

    samples: states stacked (None: the default count, or the fewest where `observe` is asked
    for them); seed: of the states' draw; observation: 'dynamic' or 'hg'; part: 'full',
    'inertia' or 'gravity' (a part needs 'hg').
    """

    samples: int | None = None
    seed: int = 0
    observation: str = "dynamic"
    part: str = "full"

    def __post_init__(self):
        if self.observation not in OBSERVATIONS or self.part not in PARTS or (
                self.part != "full" and self.observation != "hg"):
            raise ValueError(f"observation {self.observation!r} with part {self.part!r}: expected one of "
                             f"{OBSERVATIONS}, a part of {PARTS}, and a part other than 'full' only with 'hg'")


@dataclass(frozen=True)
class Result:
    """What `analyze` found: the base parameters with their weights, and how it got them."""

    mechanism: Mechanism
    n_standard: int
    n_base: int
    base_parameters: tuple[BaseParameter, ...]
    no_effect: tuple[str, ...]  # standard parameters with no effect on the motion at all
    numeric: NumericBase
    timings: dict[str, float]
    warnings: tuple[str, ...] = ()
    settings: dict = field(default_factory=dict)
    options: AnalysisOptions = AnalysisOptions()
    identifiability: Identifiability | None = None  # with AnalysisOptions.identifiability
    nominal_configuration: dict[str, float] | None = None  # chosen by dimsym when the file's q0 did not close

    def __post_init__(self):
        for name in ("base_parameters", "no_effect", "warnings"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    @property
    def expressions(self) -> dict[str, sp.Expr]:
        return {p.name: p.expression for p in self.base_parameters}

    @property
    def unresolved(self) -> list[dict]:
        return [{"base": p.name, "parameter": t.parameter, "value": t.value}
                for p in self.base_parameters for t in p.terms if t.status is Status.NUMERIC]

    def status_counts(self) -> dict[str, int]:
        counts = {s.value: 0 for s in Status}
        for p in self.base_parameters:
            for t in p.terms[1:]:
                counts[t.status.value] += 1
        return counts

    def to_dict(self) -> dict:
        """The contract's result as a dict (see report.to_dict)."""
        return report.to_dict(self)

    def to_json(self, indent: int | None = 1) -> str:
        """The contract's result file, as text."""
        return json.dumps(self.to_dict(), indent=indent) + "\n"

    def to_markdown(self) -> str:
        return report.to_markdown(self)

    def to_latex(self) -> str:
        """A booktabs table of the base parameters grouped by body (latex.to_latex_table)."""
        return latex.to_latex_table(self)

    def __str__(self) -> str:
        return report.to_text(self)

    def __repr__(self) -> str:
        counts = " ".join(f"{k}={v}" for k, v in self.status_counts().items())
        return (f"<Result {self.mechanism.name}: n_standard={self.n_standard} n_base={self.n_base} "
                f"weights {counts}>")

    def _repr_latex_(self) -> str:
        return report.to_latex_math(self)
