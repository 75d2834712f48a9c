"""Paper-ready LaTeX: a booktabs table grouped by body, long expressions broken without
losing a term, factored weights on request; compiled with pdflatex when it is installed."""
import re
import shutil
import subprocess
from dataclasses import replace

import pytest
import sympy as sp
from test_regressor import analysed

from dimsym.cli import main
from dimsym.report.latex import broken_expression, factored_result, to_latex_table
from dimsym.report.render import expression_latex, latex_name

from conftest import CASES


def rows(tex: str) -> list[list[str]]:
    """The table rows between \\midrule and \\bottomrule, split into their three cells."""
    body = tex.split(r"\midrule")[1].split(r"\bottomrule")[0]
    out = []
    for line in body.splitlines():
        line = line.strip()
        if line and line != r"\addlinespace":
            assert line.endswith(r"\\"), line
            cells = [c.strip() for c in (" " + line[:-2]).split(" & ", 2)]
            out.append(cells)
    return out


@pytest.mark.parametrize("case", ["puma560.yaml", "torso_two_arms_friction.yaml", "fourbar.yaml"])
def test_table_groups_the_base_parameters_by_body(case):
    result = analysed(case)
    tex = to_latex_table(result)
    for rule in (r"\toprule", r"\midrule", r"\bottomrule"):
        assert tex.count(rule) == 1
    for env in ("table", "tabular", "aligned"):
        assert tex.count(rf"\begin{{{env}}}") == tex.count(rf"\end{{{env}}}")
    table = rows(tex)
    assert len(table) == result.n_base
    # the body cell opens each group, once, in the order of the bodies in the file
    labels = [r[0] for r in table if r[0]]
    order = [b.name for b in result.mechanism.bodies]
    assert labels == sorted(set(labels), key=order.index)
    # every row's parameter belongs to the body of its group, and every base parameter is there once
    by_cell = {f"${latex_name(p.name)}$": p for p in result.base_parameters}
    names, body, seen = result.mechanism.parameter_names, None, []
    for label, name_cell, _ in table:
        body = label or body
        p = by_cell[re.sub(r"\$\^.*\$$", "", name_cell)]
        assert result.mechanism.parameters[names.index(p.lead)][1] == body
        seen.append(p.name)
    assert sorted(seen) == sorted(p.name for p in result.base_parameters)


def squashed(text: str) -> str:
    for junk in (r"\begin{aligned}[t] &", r"\end{aligned}", r"\\ &\quad", "$"):
        text = text.replace(junk, "")
    return re.sub(r"\s+", "", text)


@pytest.mark.parametrize("case", ["puma560.yaml", "torso_two_arms_friction.yaml"])
def test_long_expressions_are_broken_without_losing_a_term(case):
    result = analysed(case)
    broken = 0
    for p in result.base_parameters:
        text = broken_expression(p)
        assert squashed(text) == squashed(expression_latex(p))
        broken += r"\begin{aligned}" in text
    assert broken > 0
    zzr1 = broken_expression(result.base_parameters[0], width=30)
    assert zzr1.count(r"\\ &\quad") >= 2


def test_factor_prints_sympy_factor_of_each_weight():
    result = analysed("planar3r.yaml")
    L1, L2 = sp.symbols("L1 L2")
    zzr1 = result.base_parameters[0]
    expanded = L1 ** 2 + 2 * L1 * L2 + L2 ** 2  # a weight as a search might print it
    tampered = replace(zzr1, terms=type(zzr1.terms)([zzr1.terms[0]] + [replace(t, weight=expanded)
                                                                         for t in zzr1.terms[1:]]))
    result = replace(result, base_parameters=type(result.base_parameters)([tampered, *result.base_parameters[1:]]))
    plain = to_latex_table(result)
    assert sp.latex(expanded) in plain
    assert r"\left(L_{1} + L_{2}\right)^{2}" in to_latex_table(result, factor=True)
    assert r"\left(L_{1} + L_{2}\right)^{2}" in factored_result(result).to_latex()


def test_cli_run_factor(tmp_path, capsys):
    tex = tmp_path / "r.tex"
    assert main(["run", str(CASES / "puma560.yaml"), "--latex", str(tex), "--factor"]) == 0
    assert r"\begin{tabular}" in tex.read_text() and "ZZR1 = " in capsys.readouterr().out


def test_the_table_compiles_with_pdflatex(tmp_path):
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        pytest.skip("pdflatex not installed: the LaTeX was checked for structure only")
    (tmp_path / "table.tex").write_text(to_latex_table(analysed("puma560.yaml"), factor=True))
    (tmp_path / "paper.tex").write_text("\\documentclass{article}\n\\usepackage{booktabs, amsmath}\n"
                                        "\\begin{document}\n\\input{table.tex}\n\\end{document}\n")
    proc = subprocess.run([pdflatex, "-interaction=nonstopmode", "-halt-on-error", "paper.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert (tmp_path / "paper.pdf").exists()


def test_a_backslash_or_line_break_of_the_name_is_printed_not_run():
    """The mechanism's name is free text: a backslash in it reached the table as a command
    (\\input{...} ran in the document); now it is \\textbackslash{}, and the name one line."""
    result = analysed("planar2r.yaml")
    named = replace(result, mechanism=replace(result.mechanism, name="arm \\input{secret} \\end{table}\n% x"))
    caption = next(line for line in to_latex_table(named).splitlines() if r"\caption" in line)
    assert r"\textbackslash{}input\{secret\} \textbackslash{}end\{table\} \% x" in caption
    assert r"\input" not in caption and r"\end{table}" not in caption
