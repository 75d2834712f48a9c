"""Paper-ready LaTeX: a booktabs table of the base parameters grouped by body, long
expressions broken over several lines (`aligned`), weights optionally factored.

Needs `\\usepackage{booktabs, amsmath}` in the preamble (said in the file's first lines).
A base parameter belongs to the body of its lead parameter (IA, FV, FC to the body of
their joint). Factoring (`factor=True`) applies `sympy.factor` to every symbolic weight
before the weights are grouped; numeric weights are printed as they are.
"""
from __future__ import annotations

import re
from dataclasses import replace
from typing import TYPE_CHECKING

import sympy as sp

if TYPE_CHECKING:
    from ..types import BaseParameter, Result

LINE_WIDTH = 48  # visible characters of an expression line before it is broken


def factored(p: BaseParameter) -> BaseParameter:
    """The base parameter with each symbolic weight factored (sympy.factor)."""
    terms = [t if str(t.status) == "numeric" or not isinstance(t.weight, sp.Basic) else
             replace(t, weight=sp.factor(t.weight)) for t in p.terms]
    return replace(p, terms=type(p.terms)(terms))


def factored_result(result: Result) -> Result:
    """The result with every base parameter's weights factored (for the printed outputs)."""
    return replace(result, base_parameters=type(result.base_parameters)(map(factored, result.base_parameters)))


def _visible_length(latex: str) -> int:
    """Rough printed width of a LaTeX fragment (commands and braces do not count)."""
    return len(re.sub(r"\\(mathrm|left|right|operatorname)|[{}_^\\]", "", latex))


def _pieces(p: BaseParameter) -> list[str]:
    """The lead and then one `+ w (params)` piece per weight group, in LaTeX."""
    from .render import grouped_terms, latex_name
    pieces = [latex_name(p.terms[0].parameter)]
    for sign, magnitude, params in grouped_terms(p):
        if magnitude == 1:
            pieces += [f"{sign} {latex_name(q)}" for q in params]
            continue
        inner = latex_name(params[0]) if len(params) == 1 else \
            r"\left(" + " + ".join(latex_name(q) for q in params) + r"\right)"
        mag = repr(magnitude) if isinstance(magnitude, float) else sp.latex(magnitude)
        if isinstance(magnitude, sp.Add):
            mag = rf"\left({mag}\right)"
        pieces.append(f"{sign} {mag} {inner}")
    return pieces


def broken_expression(p: BaseParameter, width: int = LINE_WIDTH) -> str:
    """The expression in math mode, over several `aligned` lines when longer than `width`."""
    lines, current = [], ""
    for piece in _pieces(p):
        if current and _visible_length(current + piece) > width:
            lines.append(current)
            current = ""
        current += ("" if not current else " ") + piece
    lines.append(current)
    if len(lines) == 1:
        return f"${lines[0]}$"
    body = r" \\ &\quad ".join(lines)
    return rf"$\begin{{aligned}}[t] &{body} \end{{aligned}}$"


def _body_of(result: Result, p: BaseParameter) -> str:
    names = result.mechanism.parameter_names
    return result.mechanism.parameters[names.index(p.lead)][1]


def grouped_by_body(result: Result) -> list[tuple[str, list[BaseParameter]]]:
    """(body, its base parameters) in the order of the bodies in the file."""
    order = [b.name for b in result.mechanism.bodies]
    groups: dict[str, list] = {}
    for p in result.base_parameters:
        groups.setdefault(_body_of(result, p), []).append(p)
    return sorted(groups.items(), key=lambda g: order.index(g[0]) if g[0] in order else len(order))


def _escape(text: str) -> str:
    """Text of the file (a mechanism's name) as LaTeX prints it: no character of it a command
    (a backslash was copied as it is: \\input{...} in a name ran in the document), and one line."""
    text = " ".join(text.split()).replace("\\", "\0")
    text = re.sub(r"([&%$#_{}])", r"\\\1", text).replace("~", r"\textasciitilde{}").replace("^", r"\^{}")
    return text.replace("\0", r"\textbackslash{}")


def to_latex_table(result: Result, factor: bool = False) -> str:
    """A booktabs `table` of the base parameters, grouped by body (module doc)."""
    from .render import latex_name
    mech = result.mechanism
    label = re.sub(r"[^a-z0-9]+", "-", mech.name.lower()).strip("-")
    lines = ["% written by dimsym", r"% needs \usepackage{booktabs, amsmath}", r"\begin{table}[htbp]",
             r"  \centering",
             rf"  \caption{{Base inertial parameters of {_escape(mech.name)}: $n_b = {result.n_base}$ of "
             rf"{result.n_standard} standard parameters{', weights factored' if factor else ''}.}}",
             rf"  \label{{tab:base-parameters-{label}}}", r"  \begin{tabular}{@{}lll@{}}", r"    \toprule",
             r"    Body & Base parameter & Expression \\", r"    \midrule"]
    for k, (body, params) in enumerate(grouped_by_body(result)):
        if k:
            lines.append(r"    \addlinespace")
        for i, p in enumerate(params):
            shown = factored(p) if factor else p
            marks = "".join(sorted({_MARK[str(t.status)] for t in p.terms if _MARK[str(t.status)]}))
            lines.append(f"    {_escape(body) if i == 0 else ''} & ${latex_name(p.name)}${marks} & "
                         rf"{broken_expression(shown)} \\")
    lines += [r"    \bottomrule", r"  \end{tabular}"]
    lines += [f"  {note}" for note in _notes(result)]
    lines.append(r"\end{table}")
    return "\n".join(lines) + "\n"


_MARK = {"verified": "", "nominal-only": r"$^\dagger$", "numeric": r"$^*$"}


def _notes(result: Result) -> list[str]:
    counts = result.status_counts()
    out = []
    if counts.get("nominal-only"):
        out.append(r"$^\dagger$ a weight matched at the nominal geometry only.")
    if counts.get("numeric"):
        out.append(r"$^*$ a numeric weight: no symbolic form was found.")
    if result.no_effect:
        out.append("No effect on the motion: " + ", ".join(f"${n}$" for n in
                                                           (_latex_param(x) for x in result.no_effect)) + ".")
    return [r"\par\smallskip\footnotesize " + " ".join(out)] if out else []


def _latex_param(name: str) -> str:
    from .render import latex_name
    return latex_name(name)
