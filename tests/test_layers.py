"""Data flows one way: no part of dimsym imports one downstream of it (read from the source).

A part is a subpackage of dimsym (io, numeric, ...) or a top-level module (types, pipeline, ...).
"""
import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "dimsym"

# Upstream first: file -> mechanism -> numbers -> symbols -> checks and theory -> the pipeline
# -> what users do with a result -> the faces. `report` renders a Result from its attributes
# alone, so it sits below `types`, whose Result offers the renderings as methods.
LAYERS = ["errors", "version", "choices", "linalg", "report", "types", "io", "numeric", "symbolic", "checks",
          "theory", "pipeline", "regressor", "codegen", "identification", "batch", "cli", "__init__"]


def _modules() -> list[str]:
    """Every module as a dotted name under dimsym ('io.mjcf', 'pipeline', 'io', '__init__')."""
    out = []
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = p.relative_to(PACKAGE).with_suffix("").parts
        out.append(".".join(parts[:-1]) if parts[-1] == "__init__" and len(parts) > 1 else ".".join(parts))
    return out


def _path(module: str) -> Path:
    if module == "__init__":
        return PACKAGE / "__init__.py"
    p = PACKAGE.joinpath(*module.split("."))
    return p / "__init__.py" if p.is_dir() else p.with_suffix(".py")


def _part(module: str) -> str:
    return module.split(".")[0]


def _type_checking(node: ast.If) -> bool:
    t = node.test
    return (
        isinstance(t, ast.Name)
        and t.id == "TYPE_CHECKING"
        or isinstance(t, ast.Attribute)
        and t.attr == "TYPE_CHECKING"
    )


def _resolve(module: str, level: int, name: str | None) -> str:
    """The dotted name (under dimsym) of `from <level dots><name> import ...` written in `module`."""
    package = module.split(".")[:-1] if _path(module).name != "__init__.py" else module.split(".")
    if module == "__init__":
        package = []
    base = package[: len(package) - (level - 1)]
    return ".".join(base + ([name] if name else [])) or "__init__"


def imported(module: str) -> set[str]:
    """dimsym modules `module` imports anywhere (also inside functions), except under
    `if TYPE_CHECKING:` (annotations, never run)."""
    tree = ast.parse(_path(module).read_text())
    skip = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and _type_checking(node)
            for child in node.body for n in ast.walk(child)}
    known = set(_modules())
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.level:
            target = _resolve(module, node.level, node.module)
            for a in node.names:  # `from . import x` names a module where x is one
                sub = f"{target}.{a.name}" if target != "__init__" else a.name
                out.add(sub if sub in known else target)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("dimsym"):
            out.add(node.module.partition(".")[2] or "__init__")
        elif isinstance(node, ast.Import):
            out |= {a.name.partition(".")[2] for a in node.names if a.name.startswith("dimsym.")}
    return out - {module}


@pytest.mark.parametrize("module", _modules())
def test_every_module_imports(module):
    importlib.import_module("dimsym" if module == "__init__" else f"dimsym.{module}")


def test_every_part_has_its_place_in_the_layers():
    assert sorted({_part(m) for m in _modules()} - set(LAYERS)) == []


def test_every_subpackage_says_what_it_takes_and_gives():
    for init in PACKAGE.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert len(doc.split()) >= 25, f"{init.parent.name}/__init__.py: a paragraph on what it takes and gives"


@pytest.mark.parametrize("module", _modules())
def test_no_module_imports_a_part_downstream_of_it(module):
    here = LAYERS.index(_part(module))
    downstream = {m for m in imported(module) if LAYERS.index(_part(m)) > here}
    assert not downstream, f"{module} imports {sorted(downstream)}, downstream of it"


def test_no_import_cycle_among_all_modules():
    graph = {m: imported(m) & set(_modules()) for m in _modules()}
    state: dict[str, int] = {}

    def visit(m, path):
        if state.get(m) == 1:
            pytest.fail("import cycle: " + " -> ".join(path[path.index(m):] + [m]))
        if state.get(m) == 2:
            return
        state[m] = 1
        for n in sorted(graph[m]):
            visit(n, path + [m])
        state[m] = 2

    for m in graph:
        visit(m, [])


def test_the_reader_sees_every_form_of_import():
    """The reader must not miss an import in a function body or a `from . import x`, and
    must skip the TYPE_CHECKING block (report names types there only)."""
    assert "numeric.loops" in imported("numeric.observation")  # imported inside draw_samples
    assert "report.render" in imported("types")  # from .report import render
    assert "symbolic.kernels" in imported("symbolic.search")  # from . import kernels
    assert "types" not in imported("report.render")
    assert {"numeric.observation", "numeric.geometry"} <= imported("checks.verify")
    assert "pipeline" not in imported("checks.verify")


def _calls(module: str) -> set[str]:
    tree = ast.parse(_path(module).read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            names.add(f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else "")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sympy.parsing"):
            names.add("sympy.parsing")
    return names


def test_one_expression_reader():
    """Text becomes a sympy expression in dimsym/io/expressions.py alone (the safe reader): no
    other module parses text with sympy or Python."""
    readers = {"eval", "exec", "sympify", "parse_expr", "S", "sympy.parsing", "literal_eval"}
    for module in _modules():
        if module != "io.expressions":
            assert not (_calls(module) & readers), f"{module} reads text itself: {_calls(module) & readers}"


def test_one_rank_tolerance_and_one_column_scaling():
    """Ranks are decided by linalg.rank (RANK_TOL) and columns scaled by linalg.unit_columns:
    no module keeps its own tolerance or counts singular values itself."""
    for module in _modules():
        if module == "linalg":
            continue
        text = _path(module).read_text()
        assert "RANK_TOL =" not in text and "def _unit_columns" not in text, module
        assert "np.sum(s >" not in text, f"{module} counts singular values itself"


MAX_MODULE_LINES = 600
MAX_PARAMETERS = 7  # positional and keyword-only ones, not self/cls, *args, **kwargs


def test_no_module_is_over_600_lines():
    long = {m: n for m in _modules() if (n := len(_path(m).read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"over {MAX_MODULE_LINES} lines: {long}"


def _functions(module: str):
    for node in ast.walk(ast.parse(_path(module).read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def test_no_function_takes_more_than_seven_parameters():
    """Options travel as one frozen object, not as loose arguments."""
    wide = []
    for module in _modules():
        for f in _functions(module):
            a = f.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")]
            if len(names) > MAX_PARAMETERS:
                wide.append(f"{module}.{f.name} ({len(names)})")
    assert not wide, wide


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_no_private_name_is_used_outside_its_module():
    """Neither `from m import _x` nor `m._x` of a dimsym module: what two modules share is
    public in the lower one."""
    known = set(_modules())
    found = []
    for module in known:
        tree = ast.parse(_path(module).read_text())
        aliases = {}  # local name -> dimsym module it names
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("dimsym")):
                target = _resolve(module, node.level, node.module) if node.level else \
                    (node.module.partition(".")[2] or "__init__")
                for a in node.names:
                    sub = f"{target}.{a.name}" if target != "__init__" else a.name
                    if sub in known:
                        aliases[a.asname or a.name] = sub
                    elif _private(a.name):
                        found.append(f"{module}: from {target} import {a.name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases:
                found.append(f"{module}: {node.value.id}.{node.attr}")
    assert not found, found
