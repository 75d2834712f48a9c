"""A corpus of hostile and broken inputs: one file (or one command line) each.

Each entry writes its files into an empty folder and runs one dimsym command; the
expected outcome is always the same: exit status 2, one line on stderr naming the file
(and the key where there is one), no traceback, nothing written, no marker file. Used by
tests/test_hostile.py and timed by scripts/bench_hostile.py.
"""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

CASES = Path(__file__).resolve().parent.parent / "cases"
TWO_R = (CASES / "planar2r.yaml").read_text()
FOURBAR = (CASES / "fourbar.yaml").read_text()
HAND_RESULT = ["ZZ1 + L1**2*M2", "MX1 + L1*M2", "MY1", "ZZ2", "MX2", "MY2"]  # planar2r, by hand


@dataclass
class Hostile:
    id: str
    files: dict[str, str | bytes]  # name -> content; {marker} becomes the marker's path
    argv: list[str]  # {tmp} becomes the folder
    names: str  # what the message must name: a file of the folder, or a literal (an output path)
    key: str | None = None  # the key the message must name
    setup: Callable[[Path], None] | None = None
    root_can: bool = False  # root may write anyway (a folder made read-only by its mode): skipped as root


def _two_r(old: str, new: str) -> str:
    assert old in TWO_R, old
    return TWO_R.replace(old, new, 1)


def _fourbar(old: str, new: str) -> str:
    assert old in FOURBAR, old
    return FOURBAR.replace(old, new, 1)


def _result(first, **top) -> str:
    rows = [{"expression": first}] + [{"expression": e} for e in HAND_RESULT[1:]]
    return json.dumps({"n_base": 6, "base_parameters": rows, **top})


def run(text: str, id: str, key: str | None, name: str = "case.yaml", extra: tuple[str, ...] = ()) -> Hostile:
    return Hostile(id, {name: text}, ["run", "{tmp}/" + name, *extra], name, key)


def check(result: str, id: str, key: str | None = "base_parameters[0].expression", name: str = "result.json"
          ) -> Hostile:
    return Hostile(id, {"case.yaml": TWO_R, name: result}, ["check", "{tmp}/case.yaml", "{tmp}/" + name], name, key)


SUBCLASSES = "().__class__.__base__.__subclasses__()[-1].__init__.__globals__['system']('touch {marker}') or 0.5"
GLOBALS = "sin.eval.__globals__['__builtins__']['__import__']('os').system('touch {marker}') or 0.5"
IMPORT = "__import__('os').system('touch {marker}') or 0.5"
EVAL = "eval(\\\"__import__('os').system('touch {marker}')\\\") or 0.5"
LAMBDA = "(lambda: __import__('os').system('touch {marker}'))() or 0.5"


def _bomb() -> str:
    text = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, 9):
        text += f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n"
    return text + "bodies: *a8\n"


def _many_rows(n: int) -> str:
    rows = "".join(f'  - {{name: "b{i}", parent: {"base" if i == 0 else f"b{i - 1}"}, joint: revolute, '
                   f'alpha: 0, a: L1, theta: q, d: 0}}\n' for i in range(n))
    return "name: many\nlengths: {L1: 0.1}\nbodies:\n" + rows


def _readonly(tmp: Path) -> None:
    (tmp / "ro").mkdir()
    (tmp / "ro").chmod(0o555)


def _folder(name: str):
    def make(tmp: Path) -> None:
        (tmp / name).mkdir()
    return make


def _file(name: str, text: str):
    def make(tmp: Path) -> None:
        (tmp / name).write_text(text)
    return make


CORPUS: list[Hostile] = [
    # --- code in a file: nothing may run (the marker file must never appear)
    run(_two_r("L1: 0.5", f'L1: "{SUBCLASSES}"'), "inject-length-subclasses", "lengths.L1"),
    run(_two_r("gravity: [0, -9.81, 0]", f'gravity: [0, -9.81, "{GLOBALS}"]'), "inject-gravity-globals", "gravity[2]"),
    run(_two_r("a: L1, theta: q", f'a: "{IMPORT}", theta: q'), "inject-slot-import", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", f'a: L1, theta: "q + {EVAL}"'), "inject-slot-eval", "bodies[1].theta"),
    run(_two_r("L1: 0.5", f'L1: 0.5\nangles:\n  t: "{LAMBDA}"'), "inject-angle-lambda", "angles.t"),
    run(
        _two_r('theta: q, d: 0}\n  - {name: "2"', f'theta: q, d: 0, q0: "{IMPORT}"}}\n  - {{name: "2"'),
        "inject-q0",
        "bodies[0].q0",
    ),
    run(
        _two_r(
            '  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q, d: 0}',
            f'  - {{name: "2", parent: "1", joint: revolute, origin: {{xyz: [L1, 0, 0], rpy: [0, 0, "{GLOBALS}"]}}}}',
        ),
        "inject-origin-rpy",
        "bodies[1].origin.rpy[2]",
    ),
    run(_fourbar("xyz: [L3, 0, 0]", f'xyz: ["{SUBCLASSES}", 0, 0]'), "inject-closure-frame", "closures[0].a.xyz[0]"),
    run(_two_r('name: "2"', f'name: "{IMPORT}"'), "inject-body-name", "bodies[1].name"),
    run(
        _two_r("actuated:", f'options: {{dependent: ["{IMPORT}"]}}\nactuated:'),
        "inject-dependent",
        "options.dependent[0]",
    ),
    run(
        _two_r("bodies:", "evil: !!python/object/apply:os.system ['touch {marker}']\nbodies:"), "inject-yaml-tag", None
    ),
    run(_two_r("a: L1, theta: q", "a: L1.__class__, theta: q"), "inject-attribute", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: \"Symbol('x')\", theta: q"), "inject-sympy-call", "bodies[1].a"),
    check(_result(f"ZZ1 + {SUBCLASSES.replace(' or 0.5', '')}*M2"), "inject-check-subclasses"),
    check(_result(f"ZZ1 + {GLOBALS.replace(' or 0.5', '')}*M2"), "inject-check-globals"),
    check(_result(f"ZZ1 + {IMPORT.replace(' or 0.5', '')}"), "inject-check-import"),
    check(_result("ZZ1 + Integer.__new__.__globals__['__builtins__']['exec']('import os')"), "inject-check-exec"),
    # --- inputs that hung or exhausted memory
    run(_two_r("a: L1, theta: q", "a: 10**10**10, theta: q"), "power-tower-slot", "bodies[1].a"),
    run(_two_r("L1: 0.5", "L1: 9**9**9**9"), "power-tower-length", "lengths.L1"),
    run(_two_r("a: L1, theta: q", 'a: "((L1 + 1)**32)**32", theta: q'), "expansion-bomb", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: L1**L1, theta: q"), "symbolic-exponent", "bodies[1].a"),
    check(_result("ZZ1 + 10**10**10*M2"), "power-tower-check"),
    check(_result("ZZ1 + ((L1 + 1)**32)**32*M2"), "expansion-bomb-check"),
    run(
        _two_r("a: L1, theta: q", 'a: "L1 + (((((1/2)**32)**32)**32)**32)**32", theta: q'),
        "fraction-power-tower",
        "bodies[1].a",
    ),  # 2**-(2**25), then 2**-(2**30): a tiny value, which the magnitude bound let through
    run(
        _two_r("a: L1, theta: q", 'a: "L1 + 0*exp(exp(exp(exp(exp(2*L1)))))", theta: q'),
        "exp-tower-at-nominal",
        "bodies[1].a",
    ),  # exp(exp(exp(exp(1)))) is beyond a float; one more exp never ended
    run(
        _two_r("a: L1, theta: q", 'a: L1, theta: "q + exp(exp(exp(exp(exp(q + 1)))))"'),
        "exp-tower-in-q",
        "bodies[1].theta",
    ),  # the reader had no value of q, and the nominal check at q = 0 computed it for ever
    check(_result("ZZ1 + (((((1/2)**32)**32)**32)**32)**32*M2"), "fraction-power-tower-check"),
    check(_result("ZZ1 + exp(exp(exp(exp(exp(2*L1)))))*M2"), "exp-tower-check"),
    check(
        json.dumps(
            {
                "n_base": 6,
                "base_parameters": [
                    {
                        "expression": HAND_RESULT[0],
                        "terms": [{"parameter": "M2", "weight": "exp(exp(exp(exp(exp(2*L1)))))"}],
                    }
                ]
                + [{"expression": e} for e in HAND_RESULT[1:]],
            }
        ),
        "exp-tower-weight",
        "base_parameters[0].terms[0].weight",
    ),
    run(_bomb(), "yaml-billion-laughs", None),
    run("bodies: &a [*a]\n", "yaml-recursive-alias", "bodies[0]"),
    run("a: &a 1\nbodies: [" + ", ".join(["*a"] * 101) + "]\n", "yaml-too-many-aliases", None),
    run(_many_rows(24_000), "rows-24000", None),
    run(_many_rows(300), "rows-300", "bodies"),
    run(
        _two_r("a: L1, theta: q", "a: " + "(" * 250 + "L1" + ")" * 250 + ", theta: q"),
        "deep-parentheses",
        "bodies[1].a",
    ),
    run(_two_r("a: L1, theta: q", 'a: "' + "-" * 60 + 'L1", theta: q'), "deep-unary", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", 'a: "' + "sin(" * 50 + "L1" + ")" * 50 + '", theta: q'), "deep-calls", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", 'a: "' + "+".join(["L1"] * 4000) + '", theta: q'), "long-expression", "bodies[1].a"),
    run("bodies: " + "[" * 100 + "]" * 100 + "\n", "deep-yaml", None),
    run('{"bodies": ' + "[" * 100_000 + "]" * 100_000 + "}", "deep-json", None, "case.json"),
    run("bodies = " + "[" * 3000 + "]" * 3000 + "\n", "deep-toml", None, "case.toml"),
    run("# padding\n" * 300_000, "file-3-mib", None),
    Hostile(
        "samples-a-billion",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--samples", "1000000000"],
        "case.yaml",
        "samples",
    ),
    Hostile(
        "rank-samples-a-billion",
        {"case.yaml": TWO_R},
        ["rank", "{tmp}/case.yaml", "--samples", "1000000000"],
        "case.yaml",
        "samples",
    ),
    # --- values that ended in a traceback
    run(_two_r("a: L1, theta: q", 'a: "L1 + sqrt(-1) - sqrt(-1)", theta: q'), "complex-cancelling", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", 'a: "L1*sin(sqrt(-1))", theta: q'), "complex-in-sin", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: log(0), theta: q"), "log-zero", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: L1/0, theta: q"), "division-by-zero", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: tan(pi/2), theta: q"), "tan-pole", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: asin(2)*L1, theta: q"), "asin-out-of-domain", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: acos(L1 + 1)**2, theta: q"), "complex-at-nominal", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: sqrt(L1 - 1), theta: q"), "sqrt-negative-at-nominal", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", 'a: "atan2(0, 0)", theta: q'), "atan2-origin", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: 1j, theta: q"), "complex-literal", "bodies[1].a"),
    run(_two_r("a: L1, theta: q", "a: 1e308*10, theta: q"), "huge-float", "bodies[1].a"),
    run(_two_r("L1: 0.5", "L1: .inf"), "yaml-infinity", "lengths.L1"),
    run(_two_r("L1: 0.5", "L1: 1" + "0" * 5000), "int-5000-digits", None),
    run('{"bodies": NaN}', "json-nan", None, "case.json"),
    run('{"bodies": [], "bodies": 1}', "json-key-twice", "bodies", "case.json"),
    run(_fourbar('actuated: ["1"]', "actuated: []"), "closures-actuated-empty", "actuated"),
    run(_fourbar('actuated: ["1"]', 'actuated: ["9"]'), "closures-actuated-unknown", "actuated[0]"),
    run("name: caf\xe9\n".encode("latin-1") + TWO_R.encode(), "not-utf8", None),
    run(b"\xff\xfe" + TWO_R.encode("utf-16-le"), "utf16", None),
    check(_result(["ZZ1", "MX1"]), "result-expression-list"),
    check(_result(5), "result-expression-number"),
    check(_result("ZZ1, MX1"), "result-expression-tuple"),
    check(_result("'ZZ1 + L1**2*M2'"), "result-expression-string"),
    check(_result("sin(ZZ1)"), "result-nonlinear-function"),
    check(_result("ZZ1**2 + L1*M2"), "result-nonlinear-power"),
    check(_result("1/ZZ1"), "result-reciprocal"),
    check(_result("ZZ1 + Q7"), "result-unknown-name"),
    check(_result("ZZ1 + sqrt(L1 - 1)*M2"), "result-complex-at-nominal"),
    check(json.dumps({"base_parameters": "ZZ1"}), "result-rows-a-string", "base_parameters"),
    check(json.dumps({"base_parameters": ["ZZ1"]}), "result-row-a-string", "base_parameters[0]"),
    check(json.dumps([1, 2]), "result-a-list", None),
    check(json.dumps({"base_parameters": [{"expression": "ZZ1"}] * 100}), "result-too-many-rows", "base_parameters"),
    check("{", "result-not-json", None),
    check(_result("ZZ1 + L1**2*M2 +"), "result-syntax-error"),
    check("base_parameters: &a [*a]\n", "result-recursive-yaml", "base_parameters[0]", "result.yaml"),
    # --- outputs that cannot be written: said before any work
    Hostile(
        "json-into-folder",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/out"],
        "out",
        None,
        _folder("out"),
    ),
    Hostile(
        "json-under-a-file",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/case.yaml/r.json"],
        "case.yaml/r.json",
        None,
    ),
    Hostile(
        "markdown-on-sysfs",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--markdown", "/sys/dimsym.md"],
        "/sys/dimsym.md",
        None,
    ),
    Hostile(
        "latex-under-proc-file",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--latex", "/proc/version/r.tex"],
        "/proc/version/r.tex",
        None,
    ),
    Hostile(
        "json-over-the-case",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/case.yaml"],
        "case.yaml",
        None,
    ),
    Hostile(
        "json-over-a-user-file",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/notes.json"],
        "notes.json",
        None,
        _file("notes.json", '{"mine": 1}'),
    ),
    Hostile(
        "two-reports-one-file",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/r.txt", "--latex", "{tmp}/r.txt"],
        "--json",
        None,
    ),
    Hostile(
        "json-in-readonly-folder",
        {"case.yaml": TWO_R},
        ["run", "{tmp}/case.yaml", "--json", "{tmp}/ro/r.json"],
        "ro/r.json",
        None,
        _readonly,
        root_can=True,
    ),
    Hostile(
        "batch-out-a-file",
        {"cases/case.yaml": TWO_R},
        ["batch", "{tmp}/cases", "--out", "{tmp}/out.txt"],
        "out.txt",
        "--out",
        _file("out.txt", "mine\n"),
    ),
    Hostile(
        "batch-out-under-a-file",
        {"cases/case.yaml": TWO_R},
        ["batch", "{tmp}/cases", "--out", "{tmp}/f/out"],
        "f/out",
        None,
        _file("f", "mine\n"),
    ),
    # --- names
    run(_two_r('name: "2", parent: "1"', 'name: "2\\n", parent: "1"'), "body-name-newline", "bodies[1].name"),
    run(_two_r('name: "2", parent: "1"', 'name: "a b", parent: "1"'), "body-name-space", "bodies[1].name"),
    run(_two_r('name: "2", parent: "1"', 'name: "", parent: "1"'), "body-name-empty", "bodies[1].name"),
    run(_two_r('name: "2", parent: "1"', 'name: [2], parent: "1"'), "body-name-list", "bodies[1].name"),
    run(_two_r("L1: 0.5", '"L1\\n": 0.5'), "length-name-newline", "lengths"),
    run(_two_r("L1: 0.5", "L1: 0.5\n  __class__: 0.1"), "length-name-dunder", "lengths.__class__"),
    run(_two_r("L1: 0.5", "L1: 0.5\n  sqrt: 0.1"), "length-name-function", "lengths.sqrt"),
    run(_two_r("L1: 0.5", "L1: 0.5\n  2L: 0.1"), "length-name-digit-first", "lengths.2L"),
    # --- structure
    run("", "empty-file", None),
    run("just a sentence\n", "yaml-scalar", None),
    run("bodies: [\n", "yaml-syntax", None),
    run(TWO_R + "lengths: {L1: 0.7}\n", "yaml-key-twice", "lengths"),
    run("? [a, b]\n: 1\n", "yaml-list-key", None),
    run(_two_r("bodies:", "colour: red\nbodies:"), "unknown-top-key", "colour"),
    run(
        _two_r("joint: revolute, alpha: 0, a: 0,", "joint: [revolute], alpha: 0, a: 0,"),
        "joint-a-list",
        "bodies[0].joint",
    ),
    run(_two_r("L1: 0.5", "L1: [0.5]"), "length-a-list", "lengths.L1"),
    run(_two_r("gravity: [0, -9.81, 0]", "gravity: down"), "gravity-a-word", "gravity"),
    run(_two_r('theta: q, d: 0}\n  - {name: "2"', 'theta: 0, d: q}\n  - {name: "2"'), "q-in-wrong-slot", "bodies[0].d"),
    run(
        _two_r('theta: q, d: 0}\n  - {name: "2"', 'theta: q + q**2, d: 0}\n  - {name: "2"'),
        "q-not-linear",
        "bodies[0].theta",
    ),
    run(_two_r("parent: base", 'parent: "2"'), "parent-cycle", None),
    run(
        _two_r("actuated:", f'couplings: [{{body: "2", master: "1", ratio: "{IMPORT}"}}]\nactuated:'),
        "inject-coupling-ratio",
        "couplings[0].ratio",
    ),
    run(_fourbar("b: {body: base", 'b: {body: "3"'), "closure-same-body", "closures[0]"),
    run(_fourbar("b: {body: base", 'b: {body: "9"'), "closure-unknown-body", "closures[0].b.body"),
    run(_two_r("actuated:", "options: {friction: sometimes}\nactuated:"), "friction-a-word", "options.friction"),
    run("bodies: []\n", "bodies-empty", "bodies"),
    run("bodies: 3\n", "bodies-a-number", "bodies"),
    Hostile("case-not-a-mechanism-suffix", {"case.txt": TWO_R}, ["run", "{tmp}/case.txt"], "case.txt", None),
    Hostile("case-missing", {}, ["rank", "{tmp}/none.yaml"], "none.yaml", None),
    Hostile("case-a-folder", {"dir.yaml/x": "1"}, ["rank", "{tmp}/dir.yaml"], "dir.yaml", None),
    Hostile(
        "too-few-samples", {"case.yaml": TWO_R}, ["rank", "{tmp}/case.yaml", "--samples", "1"], "case.yaml", "samples"
    ),
]
