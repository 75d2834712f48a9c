"""Renderings of a Result: the contract's JSON (as a dict), a Markdown table, the terminal table,
display math for notebooks (the paper-ready LaTeX table is latex.py's).

Pure renderers: they read a result's attributes and import no stage, so that
`types.Result` can offer them as methods (`to_dict`, `to_markdown`, `__str__`, ...).

JSON extensions beyond the contract (all optional for readers): `generator`,
`no_effect`, `warnings`, `settings`, `timings` (seconds per stage), `identifiability`
(when asked for; see dimsym/numeric/identifiability.py) and, on a term, `rejected` (candidate
expressions that failed at re-drawn geometries, and why).
"""
from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import sympy as sp

from ..version import __version__

if TYPE_CHECKING:  # annotations only: types imports this module
    from ..types import BaseParameter, Result, Term

GENERATOR = f"dimsym {__version__}"
STATUS_MARK = {"verified": "", "nominal-only": "†", "numeric": "*"}


@functools.lru_cache(maxsize=1 << 16)
def sympy_text(expr: sp.Expr) -> str:
    """sympy.sstr, once for each distinct expression: a weight is written in the JSON's term,
    grouped by it and written in its base parameter's expression, and weights alike are one
    expression (sympy's printer takes most of a large robot's writing time)."""
    return sp.sstr(expr)


def _weight_text(t: Term) -> str:
    return repr(t.value) if t.status == "numeric" else sympy_text(t.weight)


def grouped_terms(p: BaseParameter) -> list[tuple[str, sp.Expr | float, list[str]]]:
    """(sign, |weight|, parameters) after the lead, parameters with the same weight grouped."""
    groups: dict[str, tuple[sp.Expr | float, list[str]]] = {}
    for t in p.terms[1:]:
        weight = t.value if t.status == "numeric" else t.weight
        groups.setdefault(_weight_text(t), (weight, []))[1].append(t.parameter)
    out = []
    for weight, params in groups.values():
        negative = weight < 0 if isinstance(weight, float) else weight.could_extract_minus_sign()
        out.append(("-" if negative else "+", -weight if negative else weight, params))
    return out


def _render(p: BaseParameter, name, number, product, group) -> str:
    text = name(p.terms[0].parameter)
    for sign, magnitude, params in grouped_terms(p):
        if magnitude == 1:
            text += "".join(f" {sign} {name(q)}" for q in params)
            continue
        inner = name(params[0]) if len(params) == 1 else group(" + ".join(name(q) for q in params))
        mag = number(magnitude)
        text += f" {sign} {group(mag) if isinstance(magnitude, sp.Add) else mag}{product}{inner}"
    return text


def expression_text(p: BaseParameter) -> str:
    """The linear form as written in papers: the lead first, then the dependent parameters,
    those with the same weight grouped (`D3**2*(M3 + M4)`); numeric weights at full precision.
    Always sympy-parsable."""
    return _render(p, str, lambda m: repr(m) if isinstance(m, float) else sympy_text(m), "*", lambda s: f"({s})")


def expression_latex(p: BaseParameter) -> str:
    return _render(p, latex_name, lambda m: repr(m) if isinstance(m, float) else sp.latex(m), " ",
                   lambda s: rf"\left({s}\right)")


def to_dict(result: Result) -> dict:
    """The contract's result file as a dict (`Result.to_json()` gives it as text)."""
    mech = result.mechanism
    out = {
        "mechanism": mech.name,
        "generator": GENERATOR,
        "n_standard": result.n_standard,
        "n_base": result.n_base,
        "base_parameters": [
            {"name": p.name, "lead": p.lead, "expression": expression_text(p),
             "terms": [_term_json(t) for t in p.terms]}
            for p in result.base_parameters],
        "unresolved": result.unresolved,
        "no_effect": list(result.no_effect),
        "geometry": {"lengths": dict(mech.lengths), "angles": dict(mech.angles)},
        "warnings": list(result.warnings),
        "settings": result.settings,
        "timings": {k: round(v, 4) for k, v in result.timings.items()},
        **({"identifiability": result.identifiability.to_dict()} if result.identifiability else {}),
    }
    if result.nominal_configuration is not None:
        out["nominal_configuration"] = dict(result.nominal_configuration)
    if mech.tied:
        out["tied_constants"] = [list(group) for group in mech.tied]
    return out


def _term_json(t: Term) -> dict:
    out = {"parameter": t.parameter, "weight": _weight_text(t), "value": t.value,
           "dimension": t.dimension, "status": str(t.status)}
    if t.rejected:
        out["rejected"] = list(t.rejected)
    return out


def summary_line(result: Result) -> str:
    c = result.status_counts()
    part = result.settings.get("part", "full")
    return (f"{result.mechanism.name}{'' if part == 'full' else f' [{part}]'}: n_standard={result.n_standard} "
            f"n_base={result.n_base} "
            f"weights verified={c['verified']} nominal-only={c['nominal-only']} numeric={c['numeric']} "
            f"seconds={result.timings.get('total', 0.0):.2f}")


def to_text(result: Result) -> str:
    """The terminal table: one base parameter a line, unresolved weights marked."""
    width = max((len(p.name) for p in result.base_parameters), default=4)
    lines = [summary_line(result), ""]
    for p in result.base_parameters:
        marks = "".join(sorted({STATUS_MARK[t.status] for t in p.terms}))
        lines.append(f"{p.name:<{width}} = {expression_text(p)}{'  ' + marks if marks else ''}")
    lines += _footnotes(result) + identifiability_text(result)
    return "\n".join(lines)


def _footnotes(result: Result) -> list[str]:
    out = []
    c = result.status_counts()
    if c["nominal-only"]:
        out.append("† a weight matched at the nominal geometry only (re-drawn geometries could not be evaluated)")
    if c["numeric"]:
        out.append("* a numeric weight: no symbolic form was found; it holds at the nominal geometry only")
    if result.no_effect:
        out.append(f"no effect on {_quantity(result)}: " + ", ".join(result.no_effect))
    out += [f"warning: {w}" for w in result.warnings]
    return ([""] if out else []) + out


_QUANTITY = {"full": "the motion", "inertia": "the inertia matrix", "gravity": "the gravity load"}  # by part


def _quantity(result: Result) -> str:
    return _QUANTITY[result.settings.get("part", "full")]


def _part_title(result: Result) -> str:
    part = result.settings.get("part", "full")
    return "" if part == "full" else f" ({part} part: {_quantity(result)} alone)"


def identifiability_text(result: Result, markdown: bool = False) -> list[str]:
    """The identifiability numbers as lines (a Markdown table when `markdown`)."""
    idf = result.identifiability
    if idf is None:
        return []
    head = (f"identifiability from {idf.rows} rows of the '{idf.observation}' observation (random excitation): "
            f"condition number {idf.condition:.4g} (unit-norm columns: {idf.scaled_condition:.4g})")
    spectrum = "singular values: " + ", ".join(f"{v:.4g}" for v in idf.singular_values)
    scaled = "unit-norm columns: " + ", ".join(f"{v:.4g}" for v in idf.scaled_singular_values)
    rel = idf.relative_std is not None
    if markdown:
        lines = ["", "## Identifiability", "", head, "", spectrum, "", scaled, "",
                 "| base parameter | std under unit torque noise | inflation |" + (" relative std |" if rel else ""),
                 "|---|---|---|" + ("---|" if rel else "")]
        row = "| `{}` | {:.4g} | {:.4g} |"
    else:
        lines = ["", head, spectrum, scaled, "std under unit torque noise (inflation):"]
        row = "  {:<12} {:.4g} ({:.4g})"
    for k, (n, sd, f) in enumerate(zip(idf.names, idf.std, idf.inflation)):
        extra = ""
        if rel:
            r = idf.relative_std[k]
            extra = (" {} |" if markdown else " relative {}").format("—" if r is None else f"{r:.3g}")
        lines.append(row.format(n, sd, f) + extra)
    return lines


def to_markdown(result: Result) -> str:
    lines = ["<!-- written by dimsym -->", f"# Base parameters of {result.mechanism.name}{_part_title(result)}", "",
             f"n_standard = {result.n_standard}, n_base = {result.n_base}", "",
             "| base parameter | expression | status |", "|---|---|---|"]
    for p in result.base_parameters:
        statuses = sorted({t.status for t in p.terms[1:]}) or ["—"]
        lines.append(f"| `{p.name}` | `{expression_text(p)}` | {', '.join(statuses)} |")
    return "\n".join(lines + _footnotes(result) + identifiability_text(result, markdown=True)) + "\n"


def latex_name(name: str) -> str:
    head = name.rstrip("0123456789_") or name
    tail = name[len(head):]
    return rf"\mathrm{{{head}}}_{{{tail}}}" if tail else rf"\mathrm{{{head}}}"


def to_latex_math(result: Result) -> str:
    """The base parameters as one display-math block, for notebooks (`Result._repr_latex_`)."""
    rows = [rf"{latex_name(p.name)} &= {expression_latex(p)}" for p in result.base_parameters]
    return "$$\\begin{aligned}" + r" \\ ".join(rows) + r"\end{aligned}$$"
