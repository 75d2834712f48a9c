"""The one reader of expressions written in files: text -> sympy, from a whitelist only.

Files are untrusted, so no text is ever given to `eval`, `sympify` or `parse_expr`.
The text is parsed by Python's `ast` (which runs nothing) and a sympy object is built
node by node from this grammar only:

    expr   := number | name | expr op expr | (+|-) expr | ( expr ) | func(expr, ...)
    op     := + - * / **
    func   := sin cos tan asin acos atan sqrt exp log Abs (one argument), atan2 (two)
    name   := pi, q where the caller allows it, or a name the caller defines

Every other construct (attributes, subscripts, strings, keywords, lambdas, comparisons,
`^`, `//`, `%`, ...) is refused. Limits keep any text cheap to read: its length, the
number of AST nodes, the nesting depth, exponents (a number of size <= MAX_EXPONENT;
a constant power is bounded *before* sympy evaluates it, so `10**10**10` is refused at
once), the number of terms the expression could expand to, and the size of every number
and constant sub-expression. Every constant sub-expression must be real and finite:
`sqrt(-1) - sqrt(-1)` is refused at `sqrt(-1)`, although the difference would be 0.
A refusal is an `ExpressionError` (a ValueError) whose message names the offending
token; `read_expression` turns it into an `InputError` naming the file and key.
"""
from __future__ import annotations

import ast
import math
import sys
import threading
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import sympy as sp

from ..errors import InputError

MAX_LENGTH = 10_000  # characters
MAX_NODES = 5_000  # AST nodes
MAX_DEPTH = 40  # nested operations (a chain a + b + c ... counts once)
MAX_EXPONENT = 32  # |exponent| of any power
MAX_ROOT = 32  # denominator of a rational exponent: sympy collects the perfect powers of a number's factors
# for x**(p/q) in integers of about q digits (12**(7001/9973) holds 2**4029 * 3**7001)
MAX_TERMS = 5_000  # terms the expression may expand to
MAX_MAGNITUDE = 1e12  # default bound on every number and constant sub-expression

FUNCTIONS: dict[str, tuple[Callable, int]] = {
    "sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1), "asin": (sp.asin, 1), "acos": (sp.acos, 1),
    "atan": (sp.atan, 1), "atan2": (sp.atan2, 2), "sqrt": (sp.sqrt, 1), "exp": (sp.exp, 1), "log": (sp.log, 1),
    "Abs": (sp.Abs, 1)}
CONSTANTS = {"pi": sp.pi}
RESERVED_NAMES = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | {"q"}
Q = sp.Symbol("q")
_RECURSION_LOCK = threading.Lock()

_FORBIDDEN = {  # the words of the refusal for constructs that are not in the grammar
    ast.Attribute: "attribute access", ast.Subscript: "subscripts", ast.Lambda: "lambdas",
    ast.ListComp: "comprehensions", ast.SetComp: "comprehensions", ast.DictComp: "comprehensions",
    ast.GeneratorExp: "comprehensions", ast.Compare: "comparisons", ast.BoolOp: "and/or",
    ast.IfExp: "if/else", ast.NamedExpr: ":=", ast.Starred: "*arguments", ast.List: "lists",
    ast.Tuple: "a comma outside a call", ast.Dict: "dicts", ast.Set: "sets", ast.JoinedStr: "strings",
    ast.Await: "await", ast.Yield: "yield", ast.YieldFrom: "yield", ast.Slice: "slices"}
_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_OTHER_OPERATORS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitXor: "^ (write ** for a power)",
                    ast.BitAnd: "&", ast.BitOr: "|", ast.LShift: "<<", ast.RShift: ">>",
                    ast.Invert: "~", ast.Not: "not"}


class ExpressionError(ValueError):
    """Text that is not an expression of the grammar, or one that exceeds a limit."""


def _short(text: Any, width: int = 40) -> str:
    r = repr(text)
    return r if len(r) <= width else r[:width] + "..."


def parse(text: str, names: Mapping[str, sp.Expr] | None = None, *, max_magnitude: float = MAX_MAGNITUDE,
          unknown_hint: str = "", at: Mapping[str, float] | None = None) -> sp.Expr:
    """The sympy value of `text`, built from the whitelist; ExpressionError otherwise.

    names: the names the text may use (besides `pi`), mapped to their sympy objects;
    max_magnitude: bound on every number and constant sub-expression; unknown_hint: added
    to the message for an unknown name (say which names are known); at: values of the
    names (the nominal geometry) at which every sub-expression must be real and finite
    too (`acos(L2)**2` with L2 = 1.3 is refused, although the square is real)."""
    tree = _syntax_tree(text)
    _check_shape(tree)
    names = dict(names or {})
    used = set(_names_used(tree))
    unknown = sorted(used - set(names) - set(CONSTANTS))
    if unknown:
        raise ExpressionError(f"unknown name(s) {', '.join(unknown)} in {_short(text)}"
                              + (f"; {unknown_hint}" if unknown_hint else ""))
    at = at or {}
    values = {names[n]: sp.Float(at[n]) for n in used if n in names and n in at}  # of the names it uses only
    return _Builder(names, max_magnitude, values).build(tree.body).expr


def read_expression(text: str, names: Mapping[str, sp.Expr] | None = None, *, file: str | None = None,
                    key: str | None = None, line: int | None = None, **limits) -> sp.Expr:
    """`parse`, with a refusal raised as an InputError naming the file and the key."""
    try:
        return parse(text, names, **limits)
    except ExpressionError as exc:
        raise InputError(file, key, str(exc), line) from None


def constant_call_arguments(text: str, functions: tuple[str, ...], names: Mapping[str, sp.Expr] | None = None,
                            ) -> list[sp.Expr]:
    """The values of the arguments of calls to `functions` in `text` that use no name but
    pi (the bare angles inside sin/cos/tan), found in the syntax tree, before sympy
    rewrites `cos(5*pi/12)` into radicals."""
    tree = _syntax_tree(text)
    _check_shape(tree)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in functions:
            for arg in node.args:
                if set(_names_used(arg)) <= set(CONSTANTS):
                    out.append(_Builder(dict(names or {}), MAX_MAGNITUDE).build(arg).expr)
    return out


# ---------------------------------------------------------------- shape checks
def numeric_function(args, expr) -> Callable:
    """sympy.lambdify(args, expr, modules="numpy") without its `from numpy import *`, which
    imports numpy's lazy submodules (testing, f2py, ma, random: 60-80 ms a process): the
    namespace is the numpy module itself, so the printer and the generated code are those of
    modules="numpy", and the functions the same numpy functions."""
    import numpy as np
    return sp.lambdify(args, expr, modules=[np])


def _syntax_tree(text: str) -> ast.Expression:
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression (text), got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expected an expression of at most {MAX_LENGTH} characters, got {len(text)}")
    if not text.strip():
        raise ExpressionError("expected an expression, got empty text")
    if "\x00" in text:
        raise ExpressionError("expected an expression, got a NUL character")
    with _RECURSION_LOCK:  # threads (a Dask worker) must not restore each other's limit
        limit = sys.getrecursionlimit()  # ast construction recurses once per operator of a chain a + b + ...,
        sys.setrecursionlimit(limit + MAX_LENGTH)  # from the current depth: give it room for MAX_LENGTH
        try:
            with warnings.catch_warnings():  # "invalid decimal literal" and the like: the refusal says it
                warnings.simplefilter("ignore")
                return ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"cannot read the expression {_short(text)} ({exc.msg})") from None
        except (RecursionError, MemoryError, ValueError):
            raise ExpressionError(f"cannot read the expression {_short(text)} (too deeply nested)") from None
        finally:
            sys.setrecursionlimit(limit)


def _names_used(tree: ast.AST) -> list[str]:
    """The names a tree uses as values (not the functions it calls)."""
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    return [n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and id(n) not in called]


def _check_shape(tree: ast.Expression) -> None:
    """Node count, nesting depth (a chain of the same operator counts once) and the
    constructs allowed, walked without recursion."""
    count, stack = 0, [(tree.body, 1)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ExpressionError(f"expected an expression of at most {MAX_NODES} elements")
        if depth > MAX_DEPTH:
            raise ExpressionError(f"expected an expression nested at most {MAX_DEPTH} deep")
        _check_node(node)
        kind = _chain_kind(node)
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.operator, ast.unaryop, ast.expr_context)):
                continue
            same_chain = kind is not None and _chain_kind(child) == kind
            stack.append((child, depth if same_chain else depth + 1))


def _chain_kind(node: ast.AST) -> str | None:
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        return "+"
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
        return "*"
    return None


def _check_node(node: ast.AST) -> None:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            what = f"strings ({_short(node.value)})" if isinstance(node.value, (str, bytes)) else _short(node.value)
            raise ExpressionError(f"not allowed in an expression: {what}; expected real numbers")
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _OPERATORS:
            raise ExpressionError(f"the operator {_OTHER_OPERATORS.get(type(node.op), '?')} is not allowed; "
                                  "expected + - * / **")
    elif isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.UAdd, ast.USub)):
            raise ExpressionError(f"the operator {_OTHER_OPERATORS.get(type(node.op), '?')} is not allowed")
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            target = node.func.id if isinstance(node.func, ast.Name) else "an expression"
            raise ExpressionError(f"calls of {target} are not allowed; expected one of {' '.join(FUNCTIONS)}")
        if node.keywords:
            raise ExpressionError(f"{node.func.id}() takes no keyword arguments")
        want = FUNCTIONS[node.func.id][1]
        if len(node.args) != want and not any(isinstance(a, ast.Starred) for a in node.args):
            raise ExpressionError(f"{node.func.id}() takes {want} argument{'s' if want > 1 else ''}, "
                                  f"got {len(node.args)}")
    elif not isinstance(node, ast.Name):
        raise ExpressionError(f"not allowed in an expression: {_FORBIDDEN.get(type(node), type(node).__name__)}"
                              + _token(node))


def _token(node: ast.AST) -> str:
    if isinstance(node, ast.Attribute):
        return f" (.{node.attr})"
    try:
        return f" ({_short(ast.unparse(node), 30)})"
    except (RecursionError, ValueError):
        return ""


# ---------------------------------------------------------------- building
class _Value:
    """A built sub-expression, its numeric value when it is constant, and how many terms
    it could expand to."""

    __slots__ = ("expr", "value", "terms")

    def __init__(self, expr: sp.Expr, value: float | None, terms: int):
        self.expr, self.value, self.terms = expr, value, terms


class _Builder:
    def __init__(self, names: dict[str, sp.Expr], max_magnitude: float, at: dict | None = None):
        self.names, self.bound, self.at = names, max_magnitude, at or {}

    def build(self, node: ast.AST) -> _Value:
        if isinstance(node, ast.Constant):
            return self._number(node.value)
        if isinstance(node, ast.Name):
            expr = CONSTANTS.get(node.id, self.names.get(node.id))
            return self._checked(expr, node.id, terms=1)
        if isinstance(node, ast.UnaryOp):
            inner = self.build(node.operand)
            return inner if isinstance(node.op, ast.UAdd) else self._checked(-inner.expr, node, inner.terms)
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
            parts = [self.build(n) if sign > 0 else self._negated(self.build(n)) for sign, n, _ in _chain(node, "+")]
            return self._checked(sp.Add(*[p.expr for p in parts]), node, _capped(sum(p.terms for p in parts)))
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
            parts = [(sign, divisor, self.build(n)) for sign, n, divisor in _chain(node, "*")]
            # each part of a divisor checked as one (at the nominal geometry too): a zero factor would hide it
            # (0 / atan2(0, L1)), and so would the chain, where the divisor of a divisor multiplies (pi / (pi / 0))
            inverses = [self._checked(sp.Pow(p.expr, -1), node, p.terms).expr if divisor else None
                        for _, divisor, p in parts]
            factors = [p.expr if sign > 0 else inverse for (sign, _, p), inverse in zip(parts, inverses)]
            return self._checked(sp.Mul(*factors), node, _capped(math.prod(p.terms for _, _, p in parts)))
        if isinstance(node, ast.BinOp):  # the only other operator the shape check lets through: **
            return self._power(self.build(node.left), self.build(node.right), node)
        if isinstance(node, ast.Call):
            func, _ = FUNCTIONS[node.func.id]
            args = [self.build(a) for a in node.args]
            return self._checked(func(*[a.expr for a in args]), node, 1)
        raise ExpressionError(f"{type(node).__name__} is not allowed in an expression")  # unreachable by the checks

    def _negated(self, v: _Value) -> _Value:
        return _Value(-v.expr, None if v.value is None else -v.value, v.terms)

    def _number(self, value: int | float) -> _Value:
        if isinstance(value, float) and not math.isfinite(value):
            raise ExpressionError(f"expected finite numbers, got {_short(value)}")
        if isinstance(value, int) and value.bit_length() > 64 or abs(value) > self.bound:
            raise ExpressionError(f"expected values below {self.bound:g} in size, got {_short(value)}")
        expr = sp.Integer(value) if isinstance(value, int) else sp.Float(value)
        return _Value(expr, float(value), 1)

    def _power(self, base: _Value, exponent: _Value, node: ast.AST) -> _Value:
        if exponent.value is None:
            raise ExpressionError(f"the exponent of {_source(node)} must be a number, got {exponent.expr}")
        e = exponent.value
        if base.value is not None and base.value != 0 and e * math.log10(abs(base.value)) > math.log10(self.bound):
            raise ExpressionError(f"expected values below {self.bound:g} in size, got {_source(node)}")
        if abs(e) > MAX_EXPONENT:
            raise ExpressionError(f"expected exponents of at most {MAX_EXPONENT} in size, got {_short(e)} "
                                  f"in {_source(node)}")
        if isinstance(exponent.expr, sp.Rational) and exponent.expr.q > MAX_ROOT:
            raise ExpressionError(f"expected a rational exponent with a denominator of at most {MAX_ROOT}, got "
                                  f"{_short(exponent.expr)} in {_source(node)}")
        n = int(abs(e))
        terms = _capped(math.comb(base.terms + n - 1, n)) if n >= 1 and base.terms > 1 else base.terms
        return self._checked(sp.Pow(base.expr, exponent.expr), node, terms)

    def _checked(self, expr: sp.Expr, node: ast.AST | str, terms: int) -> _Value:
        """The sub-expression, if it is finite and real when constant and not too large."""
        def where():
            return node if isinstance(node, str) else _source(node)
        if terms > MAX_TERMS:
            raise ExpressionError(f"{where()} could expand to more than {MAX_TERMS} terms")
        if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
            raise ExpressionError(f"{where()} is not finite (a division by zero or an infinite value)")
        if expr.free_symbols:
            if expr.has(sp.I):
                raise ExpressionError(f"{where()} is not real")
            _check_doubles(expr, where)
            if self.at and not math.isfinite(_real_value(_at(expr, self.at, where), where, " at the nominal geometry")):
                raise ExpressionError(f"{where()} is not finite at the nominal geometry")  # math refuses exp(800)
            return _Value(expr, None, terms)
        value = _real_value(expr, where)
        if abs(value) > self.bound:
            raise ExpressionError(f"expected values below {self.bound:g} in size, got {where()}")
        _check_doubles(expr, where)  # the bound sees no tiny value: ((1/2)**32)**32 ... held 2**(2**30)
        return _Value(expr, value, terms)


def _real_value(expr: sp.Expr, where: Callable[[], str], at: str = "") -> float:
    """The value of a constant sub-expression; refused when it is not a real number."""
    if isinstance(expr, sp.Number):
        if not expr.is_finite:
            raise ExpressionError(f"{where()} is not finite{at}")
        return float(expr)
    if expr.free_symbols:  # names without values (q at the nominal geometry): nothing to say
        return 0.0
    try:
        re, im = expr.evalf(30).as_real_imag()
        re, im = float(re), float(im)
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        raise ExpressionError(f"{where()} does not evaluate to a number{at}") from None
    if not math.isfinite(re) or not math.isfinite(im):
        raise ExpressionError(f"expected a finite value, got {where()}{at}")
    if abs(im) > 1e-12 * max(1.0, abs(re)) or (im != 0 and expr.has(sp.I)):
        raise ExpressionError(f"{where()} is not real{at}")
    return re


def _check_doubles(expr: sp.Expr, where: Callable[[], str]) -> None:
    """Refused unless every number in the expression fits a float (a fraction: its numerator
    and denominator), checked at each step: each power may multiply their digits by 32."""
    for n in expr.atoms(sp.Number):
        fits = max(abs(n.p), n.q).bit_length() <= 1075 if isinstance(n, sp.Rational) else math.isfinite(float(n))
        if not fits:  # 1075 bits: 2**-1074 is the smallest double
            raise ExpressionError(f"{where()} holds a number beyond the range of floating point")


def _at(expr: sp.Expr, values: dict, where: Callable[[], str]) -> sp.Expr:
    """The expression at the nominal geometry, evaluated by sympy as the values replace the names."""
    try:
        return expr.xreplace(values)
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):  # mpmath: 'too many digits in integer'
        raise ExpressionError(f"{where()} does not evaluate to a number at the nominal geometry") from None


def _chain(node: ast.BinOp, kind: str) -> list[tuple[int, ast.AST, bool]]:
    """The operands of a chain a + b - c (or a * b / c) with their signs, left to right,
    collected without recursion, and whether each is part of a divisor (in a / (b / c), b
    and c: c multiplies, but b / c must be defined and not zero)."""
    out, stack = [], [(1, node, False)]
    while stack:
        sign, n, divisor = stack.pop()
        if _chain_kind(n) == kind:
            inverse = isinstance(n.op, (ast.Sub, ast.Div))
            stack.append((-sign if inverse else sign, n.right, divisor or isinstance(n.op, ast.Div)))
            stack.append((sign, n.left, divisor))
        else:
            out.append((sign, n, divisor))
    return out


def _capped(n: int) -> int:
    return min(n, MAX_TERMS + 1)


def _source(node: ast.AST) -> str:
    try:
        return _short(ast.unparse(node), 50)
    except (RecursionError, ValueError):
        return "an expression"
