"""Generated code from a result: standard -> base parameters, its coefficient matrix, the
minimum-norm inverse, and (Python) the base regressor.

Each language gets three functions, written from the symbolic expressions with sympy's
`cse` and printers:

- `base_parameters(phi[, c]) -> phi_b`, phi in `mechanism.parameter_names` order;
- `coefficient_matrix([c]) -> K` (n_base x n_standard, phi_b = K phi);
- `standard_from_base(phi_b[, c]) -> phi`, the standard vector of least norm with K phi = phi_b:
  phi = K^T (K K^T)^-1 phi_b (K has full row rank: the base parameters are independent).

`constants="args"`: the named lengths and angles are an argument `c` (a vector in the order of
`CONSTANTS` in the file's header); `constants="baked"`: their nominal values are printed in as
numbers (17 significant digits) and `c` is dropped. The generated base regressor (Python only,
numpy + pinocchio) always has the geometry baked in (the placements of its pinocchio model are
numbers); it takes the coordinates of `mechanism.actuated`, or, for closed loops, full tree
states and G = dq_tree/dq_actuated (closing loops is dimsym's job, not the generated file's).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy as sp
from sympy.printing.pycode import pycode

from .version import __version__

if TYPE_CHECKING:
    from .types import Result

LANGUAGES = ("python", "c", "matlab", "julia")
CONSTANT_MODES = ("args", "baked")
KEYWORDS = {  # names that cannot be variables in the generated language: renamed with a trailing _
    "python": {"and", "as", "assert", "break", "class", "continue", "def", "del", "elif", "else", "except", "False",
               "finally", "for", "from", "global", "if", "import", "in", "is", "lambda", "None", "nonlocal", "not",
               "or", "pass", "raise", "return", "True", "try", "while", "with", "yield", "np", "math", "phi", "c"},
    "c": {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum", "extern",
          "float", "for", "goto", "if", "int", "long", "register", "return", "short", "signed", "sizeof", "static",
          "struct", "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "phi", "c", "phi_b", "K",
          "sin", "cos", "tan", "sqrt", "pow"},
    "matlab": {"break", "case", "catch", "classdef", "continue", "else", "elseif", "end", "for", "function", "global",
               "if", "otherwise", "parfor", "persistent", "return", "switch", "try", "while", "phi", "c", "phib", "K",
               "i", "j", "sin", "cos", "tan", "sqrt"},
    "julia": {"begin", "while", "if", "for", "try", "return", "break", "continue", "function", "macro", "quote",
              "let", "local", "global", "const", "do", "struct", "module", "baremodule", "using", "import", "export",
              "end", "else", "elseif", "catch", "finally", "true", "false", "phi", "c", "phib", "K", "sin", "cos",
              "tan", "sqrt"},
}


@dataclass
class _Forms:
    """The expressions to print: phi_b and K, in symbols of the target language's names."""
    standard: list[str]
    base: list[str]
    constants: list[str]  # empty when baked
    inputs: dict[sp.Symbol, str]  # symbol -> its name in the generated code
    replacements: list[tuple[sp.Symbol, sp.Expr]]  # cse of phi_b
    phi_b: list[sp.Expr]
    K: sp.Matrix


def _forms(result: Result, lang: str, constants: str) -> _Forms:
    mech = result.mechanism
    standard = mech.parameter_names
    exprs = [p.expression.xreplace({sp.pi: sp.pi.evalf(17)}) for p in result.base_parameters]  # no M_PI in C99
    geometry = mech.geometry
    if constants == "baked":
        values = {sp.Symbol(n): sp.Float(v, 17) for n, v in geometry.items()}
        exprs = [sp.expand(e.subs(values)) for e in exprs]
        names = []
    else:
        names = list(geometry)
    symbols = [sp.Symbol(n) for n in standard]
    K = sp.Matrix([[e.coeff(s) for s in symbols] for e in map(sp.expand, exprs)])
    taken = set(standard) | set(names)
    prefix = next(p for p in ("t", "cse", "cse_", "cse__", "tmp") if not any(n.startswith(p) for n in taken))
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix))
    inputs = {sp.Symbol(n): n + "_" if n in KEYWORDS[lang] else n for n in (*standard, *names)}
    return _Forms(standard, [p.name for p in result.base_parameters], names, inputs, replacements, reduced, K)


def _used(f: _Forms, exprs) -> list[sp.Symbol]:
    """Input symbols the expressions use, in input order."""
    free = set().union(*(e.free_symbols for e in exprs if isinstance(e, sp.Basic))) if exprs else set()
    free |= {s for _, e in f.replacements for s in e.free_symbols}
    return [s for s in f.inputs if s in free]


def _renamed(expr: sp.Expr, f: _Forms) -> sp.Expr:
    return expr.xreplace({s: sp.Symbol(n) for s, n in f.inputs.items() if n != str(s)})


def comment_text(text: str) -> str:
    """Text of the file (a mechanism's name) as a generated file's comment or docstring holds it:
    one line, each character that could end a comment or string in a target language or start
    an escape (quotes, backslash, *, /, #, %, =, {, }) written as _. A name with a docstring's
    closing quotes ran as Python code when the module was imported."""
    return re.sub(r"[^\w .,:;()+\-\[\]<>@!?]", "_", " ".join(text.split()))


def _header_lines(result: Result, f: _Forms, constants: str) -> list[str]:
    mech = result.mechanism
    lines = [f"written by dimsym {__version__} from {comment_text(mech.name)}",
             f"standard parameters (phi): {' '.join(f.standard)}",
             f"base parameters (phi_b): {' '.join(f.base)}"]
    if constants == "args":
        lines.append(f"CONSTANTS (c): {' '.join(f.constants)}")
        lines.append("nominal values: " + " ".join(f"{n}={v!r}" for n, v in mech.geometry.items()))
    else:
        lines.append("named constants baked in at: " + " ".join(f"{n}={v!r}" for n, v in mech.geometry.items()))
    return lines


# ---------------------------------------------------------------- Python
def _python(result: Result, f: _Forms, constants: str) -> dict[str, str]:
    args = "phi, c" if f.constants else "phi"
    kargs = "c" if f.constants else ""
    doc = "\n".join(_header_lines(result, f, constants))
    out = [f'"""{doc}\n"""', "import math", "", "import numpy as np", "",
           f"STANDARD = {tuple(f.standard)!r}", f"BASE = {tuple(f.base)!r}", f"CONSTANTS = {tuple(f.constants)!r}",
           "", "", f"def base_parameters({args}):", '    """phi_b from phi (STANDARD order)."""']
    out += _unpack(f, f.phi_b, False, prefix="    ", first=0, brackets="[]")
    out += [f"    {sp.Symbol(str(s))} = {pycode(_renamed(e, f))}" for s, e in f.replacements]
    out += ["    return np.array([" + ", ".join(pycode(_renamed(e, f)) for e in f.phi_b) + "], dtype=float)", "", ""]
    out += [f"def coefficient_matrix({kargs}):", '    """K with phi_b = K phi."""']
    out += _unpack(f, list(f.K), True, prefix="    ", first=0, brackets="[]")
    rows = ["[" + ", ".join(pycode(_renamed(e, f)) for e in f.K.row(i)) + "]" for i in range(f.K.rows)]
    out += ["    return np.array([", *(f"        {r}," for r in rows), "    ], dtype=float)", "", ""]
    out += [f"def standard_from_base({'phi_b, c' if f.constants else 'phi_b'}):",
            '    """The standard parameters of least norm realising phi_b: K^T (K K^T)^-1 phi_b."""',
            f"    K = coefficient_matrix({kargs})",
            "    return K.T @ np.linalg.solve(K @ K.T, np.asarray(phi_b, dtype=float))", ""]
    return {"base_parameters.py": "\n".join(out)}


# ---------------------------------------------------------------- C
def _c(result: Result, f: _Forms, constants: str) -> dict[str, str]:
    nb, ns = len(f.base), len(f.standard)
    c_arg = ", const double *c" if f.constants else ""
    comment = "\n".join(" * " + line for line in _header_lines(result, f, constants))
    proto = [f"void base_parameters(const double *phi{c_arg}, double *phi_b);",
             f"void coefficient_matrix({'const double *c, ' if f.constants else ''}double *K);",
             f"int standard_from_base(const double *phi_b{c_arg}, double *phi);"]
    header = "\n".join([f"/*\n{comment}\n */", "#ifndef DIMSYM_BASE_PARAMETERS_H", "#define DIMSYM_BASE_PARAMETERS_H",
                        f"#define DIMSYM_N_STANDARD {ns}", f"#define DIMSYM_N_BASE {nb}",
                        f"#define DIMSYM_N_CONSTANTS {len(f.constants)}", *proto, "#endif", ""])
    body = [f"/*\n{comment}\n */", "#include <math.h>", '#include "base_parameters.h"', "",
            f"void base_parameters(const double *phi{c_arg}, double *phi_b)", "{"]
    body += _c_unpack(f, f.phi_b)
    body += [f"    const double {s} = {sp.ccode(_renamed(e, f))};" for s, e in f.replacements]
    body += [f"    phi_b[{i}] = {sp.ccode(_renamed(e, f))};" for i, e in enumerate(f.phi_b)]
    body += ["}", "", "/* row-major, n_base x n_standard */",
             f"void coefficient_matrix({'const double *c, ' if f.constants else ''}double *K)", "{"]
    body += _c_unpack(f, list(f.K), matrix=True)
    body += [f"    K[{i * ns + j}] = {sp.ccode(_renamed(f.K[i, j], f))};"
             for i in range(nb) for j in range(ns) if f.K[i, j] != 0]
    body += ["}", "", _C_INVERSE.format(nb=nb, ns=ns, c_arg=c_arg, c_pass_k="c, " if f.constants else ""), ""]
    return {"base_parameters.h": header, "base_parameters.c": "\n".join(body)}


def _c_unpack(f: _Forms, exprs, matrix: bool = False) -> list[str]:
    lines = _unpack(f, exprs, matrix, prefix="    const double ", first=0, end=";", brackets="[]")
    if matrix:
        lines.insert(0, f"    for (int k = 0; k < {len(f.base) * len(f.standard)}; k++) K[k] = 0.0;")
    return lines


_C_INVERSE = """/* phi = K^T y with (K K^T) y = phi_b, Gaussian elimination with partial pivoting.
   Returns 0, or -1 when K K^T is singular (it is not for a base set). */
int standard_from_base(const double *phi_b{c_arg}, double *phi)
{{
    static double K[{nb} * {ns}], A[{nb} * {nb}], y[{nb}];
    coefficient_matrix({c_pass_k}K);
    for (int i = 0; i < {nb}; i++) {{
        y[i] = phi_b[i];
        for (int j = 0; j < {nb}; j++) {{
            double s = 0.0;
            for (int k = 0; k < {ns}; k++) s += K[i * {ns} + k] * K[j * {ns} + k];
            A[i * {nb} + j] = s;
        }}
    }}
    for (int p = 0; p < {nb}; p++) {{
        int best = p;
        for (int i = p + 1; i < {nb}; i++)
            if (fabs(A[i * {nb} + p]) > fabs(A[best * {nb} + p])) best = i;
        if (A[best * {nb} + p] == 0.0) return -1;
        if (best != p) {{
            for (int j = 0; j < {nb}; j++) {{
                double t = A[p * {nb} + j]; A[p * {nb} + j] = A[best * {nb} + j]; A[best * {nb} + j] = t;
            }}
            double t = y[p]; y[p] = y[best]; y[best] = t;
        }}
        for (int i = p + 1; i < {nb}; i++) {{
            double m = A[i * {nb} + p] / A[p * {nb} + p];
            for (int j = p; j < {nb}; j++) A[i * {nb} + j] -= m * A[p * {nb} + j];
            y[i] -= m * y[p];
        }}
    }}
    for (int i = {nb} - 1; i >= 0; i--) {{
        double s = y[i];
        for (int j = i + 1; j < {nb}; j++) s -= A[i * {nb} + j] * y[j];
        y[i] = s / A[i * {nb} + i];
    }}
    for (int k = 0; k < {ns}; k++) {{
        double s = 0.0;
        for (int i = 0; i < {nb}; i++) s += K[i * {ns} + k] * y[i];
        phi[k] = s;
    }}
    return 0;
}}"""


# ---------------------------------------------------------------- MATLAB / Octave and Julia
def _unpack(f: _Forms, exprs, matrix: bool, *, prefix: str = "  ", first: int = 1, end: str = "",
            brackets: str = "()") -> list[str]:
    """The lines that take each symbol the expressions use from its input vector: `phi` (the
    standard parameters, not used by the matrix K) or `c` (the named constants), indexed from
    `first` in the target language's brackets; `prefix` starts each line (indent, C type)."""
    lines, (o, c) = [], brackets
    for s in _used(f, exprs if matrix else f.phi_b):
        if str(s) in f.standard and not matrix:
            lines.append(f"{prefix}{f.inputs[s]} = phi{o}{f.standard.index(str(s)) + first}{c}{end}")
        elif str(s) in f.constants:
            lines.append(f"{prefix}{f.inputs[s]} = c{o}{f.constants.index(str(s)) + first}{c}{end}")
    return lines


def _matlab(result: Result, f: _Forms, constants: str) -> dict[str, str]:
    comment = ["% " + line for line in _header_lines(result, f, constants)]
    c_arg = ", c" if f.constants else ""
    k_arg = "c" if f.constants else ""
    nb, ns = len(f.base), len(f.standard)
    bp = [f"function phib = base_parameters(phi{c_arg})", *comment, "  % phi_b from phi (standard order)"]
    bp += _unpack(f, f.phi_b, False, end=";")
    bp += [f"  {s} = {sp.octave_code(_renamed(e, f))};" for s, e in f.replacements]
    bp += [f"  phib = zeros({nb}, 1);"]
    bp += [f"  phib({i + 1}) = {sp.octave_code(_renamed(e, f))};" for i, e in enumerate(f.phi_b)]
    bp += ["end", ""]
    km = [f"function K = coefficient_matrix({k_arg})", *comment, "  % K with phi_b = K phi"]
    km += _unpack(f, list(f.K), True, end=";")
    km += [f"  K = zeros({nb}, {ns});"]
    km += [f"  K({i + 1}, {j + 1}) = {sp.octave_code(_renamed(f.K[i, j], f))};"
           for i in range(nb) for j in range(ns) if f.K[i, j] != 0]
    km += ["end", ""]
    inv = [f"function phi = standard_from_base(phib{c_arg})", *comment,
           "  % the standard parameters of least norm realising phib: K' (K K')^-1 phib",
           f"  K = coefficient_matrix({k_arg});", "  phi = K' * ((K * K') \\ phib(:));", "end", ""]
    return {"base_parameters.m": "\n".join(bp), "coefficient_matrix.m": "\n".join(km),
            "standard_from_base.m": "\n".join(inv)}


def _julia(result: Result, f: _Forms, constants: str) -> dict[str, str]:
    comment = ["# " + line for line in _header_lines(result, f, constants)]
    c_arg = ", c" if f.constants else ""
    k_arg = "c" if f.constants else ""
    nb, ns = len(f.base), len(f.standard)
    out = [
        *comment,
        "module DimsymBaseParameters",
        "",
        "export base_parameters, coefficient_matrix, standard_from_base",
        "",
        '"phi_b from phi (standard order)"',
        f"function base_parameters(phi{c_arg})",
    ]
    out += _unpack(f, f.phi_b, False, brackets="[]")
    out += [f"  {s} = {sp.julia_code(_renamed(e, f))}" for s, e in f.replacements]
    out += [f"  phib = zeros({nb})"]
    out += [f"  phib[{i + 1}] = {sp.julia_code(_renamed(e, f))}" for i, e in enumerate(f.phi_b)]
    out += ["  return phib", "end", "", "\"K with phi_b = K phi\"", f"function coefficient_matrix({k_arg})"]
    out += _unpack(f, list(f.K), True, brackets="[]")
    out += [f"  K = zeros({nb}, {ns})"]
    out += [f"  K[{i + 1}, {j + 1}] = {sp.julia_code(_renamed(f.K[i, j], f))}"
            for i in range(nb) for j in range(ns) if f.K[i, j] != 0]
    out += ["  return K", "end", "", "\"the standard parameters of least norm realising phib: K' (K K')^-1 phib\"",
            f"function standard_from_base(phib{c_arg})", f"  K = coefficient_matrix({k_arg})",
            "  return K' * ((K * K') \\ phib)", "end", "", "end # module", ""]
    return {"base_parameters.jl": "\n".join(out)}


# ---------------------------------------------------------------- the base regressor (Python)
def regressor_python(result: Result) -> str:
    """A standalone module (numpy + pinocchio) with `base_regressor(q, qd, qdd[, G])`."""
    from .numeric.regressor import BaseRegressor
    reg = BaseRegressor(result)
    pm, mech = reg.model.pin_model, result.mechanism
    body_of = {reg.model.joint_id[b.name]: b for b in mech.bodies if b.joint != "fixed"}
    joints = []
    for j in range(2 if mech.floating else 1, pm.njoints):  # a floating base's free-flyer is FLOATING
        placement, b = pm.jointPlacements[j], body_of[j]
        joints.append((int(pm.parents[j]), b.joint, [float(x) for x in b.axis], placement.rotation.tolist(),
                       placement.translation.tolist(), pm.names[j]))
    coordinates = reg.model.v_indices(reg.coordinates).tolist()
    couplings = [(reg.model.q_index(body), reg.model.q_index(master), ratio, offset)
                 for body, master, ratio, offset in reg.model.resolved_couplings] if not reg.closed else []
    coupling = reg.coupling.tolist() if couplings else None
    lines = [
        f'"""Base regressor of {comment_text(result.mechanism.name)}, written by dimsym {__version__}: '
        'tau = W_b @ phi_b.',
        "",
        f"phi_b order (BASE): {' '.join(reg.names)}",
        "Geometry baked in: " + " ".join(f"{n}={v!r}" for n, v in result.mechanism.geometry.items()),
        "Open chains: q, qd, qdd are the coordinates of COORDINATES (the actuated bodies; with",
        "couplings, the free ones: the coupled joints follow, q_B = k q_A + c, and the rows are G^T W_tree).",
        "Closed loops: q, qd, qdd are full tree states (TREE order, closing the loops) and G the",
        "projection dq_tree/dq_actuated; the result is G^T W_tree.",
        "Floating base: q = (base position, unit quaternion x y z w, joints), qd and qdd = (base",
        "twist in the base frame, joints); the rows are the base wrench, then the joint torques",
        "(with couplings: the free joints, rows G^T W_tree).",
        "A spherical joint (open trees) takes four numbers in q, its unit quaternion x y z w, and",
        "three in qd, qdd and the rows: angular velocity, acceleration and moment in its child frame.",
        '"""',
        "import numpy as np",
        "import pinocchio as pin",
        "",
        f"BASE = {tuple(reg.names)!r}",
        f"COORDINATES = {tuple(reg.coordinates)!r}",
        f"TREE = {tuple(pm.names[j] for j in range(1, pm.njoints))!r}",
        f"CLOSED = {reg.closed!r}",
        f"FLOATING = {mech.floating!r}",
        f"GRAVITY = {list(map(float, pm.gravity.linear))!r}",
        f"JOINTS = {joints!r}  # parent, revolute|prismatic|spherical, axis, rotation, translation, name",
        f"COUPLINGS = {couplings!r}  # q index, its master's, ratio, offset (masters first)",
        f"_G = {'None' if coupling is None else f'np.array({coupling!r})'}",
        f"_ROWS = {coordinates!r}",
        f"_Q_ROWS = {reg.q_rows.tolist()!r}",
        f"_SLOT = {reg.inertial_columns.tolist()!r}",
        f"_MAP = np.array({reg.inertial_map.tolist()!r})",
        f"_JOINT_COLUMNS = {[(int(c), int(k), kind) for c, k, kind in reg.joint_columns]!r}",
        _REGRESSOR_BODY,
    ]
    return "\n".join(lines)


_REGRESSOR_BODY = '''

_ALIGNED = {"revolute": (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ),
            "prismatic": (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ)}


def _joint(kind, axis):
    if kind == "spherical":
        return pin.JointModelSpherical()
    for k, unit in enumerate(np.eye(3)):
        if np.array_equal(np.array(axis), unit):
            return _ALIGNED[kind][k]()
    unaligned = pin.JointModelRevoluteUnaligned if kind == "revolute" else pin.JointModelPrismaticUnaligned
    return unaligned(np.array(axis))


def _model():
    model = pin.Model()
    model.gravity = pin.Motion(np.array(GRAVITY), np.zeros(3))
    if FLOATING:
        model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "floating_base")
    for parent, kind, axis, rotation, translation, name in JOINTS:
        model.addJoint(parent, _joint(kind, axis), pin.SE3(np.array(rotation), np.array(translation)), name)
    return model


MODEL = _model()
_DATA = MODEL.createData()


def tree_regressor(q, v, a):
    """W_b of a tree state, every tree coordinate (nv x n_base)."""
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    Y = pin.computeJointTorqueRegressor(MODEL, _DATA, q, v, a).reshape(MODEL.nv, -1)
    out = np.zeros((MODEL.nv, len(BASE)))
    out[:, _SLOT] = Y @ _MAP
    signal = {"IA": a, "FV": v, "FC": np.sign(v), "FO": np.ones_like(v)}
    for col, k, kind in _JOINT_COLUMNS:
        out[k, col] = signal[kind][k]
    return out


def base_regressor(q, qd, qdd, G=None):
    """W_b with tau = W_b @ phi_b (see the module doc for the coordinates)."""
    if CLOSED:
        if G is None:
            raise ValueError("a closed mechanism needs G = dq_tree/dq_actuated")
        return np.asarray(G).T @ tree_regressor(q, qd, qdd)
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    full = [pin.neutral(MODEL), np.zeros(MODEL.nv), np.zeros(MODEL.nv)]
    if FLOATING:
        full[0][:7], full[0][_Q_ROWS] = q[:7], q[7:]
        if _G is not None:
            for k, master, ratio, offset in COUPLINGS:
                full[0][k] = ratio * full[0][master] + offset
            return _G.T @ tree_regressor(full[0], _G @ qd, _G @ qdd)
        for x, given in zip(full[1:], (qd, qdd)):
            x[:6], x[_ROWS] = given[:6], given[6:]
        return tree_regressor(*full)[list(range(6)) + _ROWS]
    full[0][_Q_ROWS], full[1][_ROWS], full[2][_ROWS] = q, qd, qdd
    if _G is None:
        return tree_regressor(*full)[_ROWS]
    for k, master, ratio, offset in COUPLINGS:
        full[0][k] = ratio * full[0][master] + offset
    return _G.T @ tree_regressor(full[0], _G @ qd, _G @ qdd)
'''

GENERATORS = {"python": _python, "c": _c, "matlab": _matlab, "julia": _julia}


def generate(result: Result, lang: str, constants: str = "args") -> dict[str, str]:
    """File name -> text of the generated code for one language (see the module doc)."""
    if lang not in GENERATORS:
        raise ValueError(f"lang must be one of {', '.join(LANGUAGES)}, got {lang!r}")
    if constants not in CONSTANT_MODES:
        raise ValueError(f"constants must be one of {', '.join(CONSTANT_MODES)}, got {constants!r}")
    files = GENERATORS[lang](result, _forms(result, lang, constants), constants)
    if lang == "python":
        files["base_regressor.py"] = regressor_python(result)
    return files

