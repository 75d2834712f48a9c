"""The safe expression reader: the grammar, its limits, and that no text runs code."""
from __future__ import annotations

import math

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dimsym.errors import InputError
from dimsym.io import expressions
from dimsym.io.expressions import ExpressionError, parse, read_expression

L1, L2, Q = sp.symbols("L1 L2 q")
NAMES = {"L1": L1, "L2": L2, "q": Q}
VALUES = {"L1": 0.7318, "L2": 1.2913, "q": 0.4271}  # values at which texts are compared


def injections(marker) -> list[str]:
    """Texts that run a shell command under eval/parse_expr (an empty __builtins__ does not stop them)."""
    cmd = f"touch {marker}"
    return [
        f"().__class__.__base__.__subclasses__()[-1].__init__.__globals__['system']('{cmd}') or 0.5",
        f"sin.eval.__globals__['__builtins__']['__import__']('os').system('{cmd}') or 0.5",
        f"__import__('os').system('{cmd}')",
        f"eval(\"__import__('os').system('{cmd}')\")",
        f"exec(\"import os; os.system('{cmd}')\")",
        f"[c for c in ().__class__.__bases__[0].__subclasses__() if c.__name__ == 'Popen'][0](['touch', '{marker}'])",
        f"(lambda: __import__('os').system('{cmd}'))()",
        f"getattr(__import__('os'), 'system')('{cmd}')",
        f"Symbol('x').__class__.__init__.__globals__['__builtins__']['exec'](\"import os;os.system('{cmd}')\")",
        f"L1 + Integer.__new__.__globals__['__builtins__']['__import__']('os').system('{cmd}')",
        f"sin(x=__import__('os').system('{cmd}'))",
        f"{{'a': __import__('os').system('{cmd}')}}",
        f"f'{{__import__(\"os\").system(\"{cmd}\")}}'",
        f"(x := __import__('os')) and x.system('{cmd}')",
        f"L1 if __import__('os').system('{cmd}') else L2",
    ]


def test_no_injection_runs(tmp_path):
    marker = tmp_path / "marker"
    for text in injections(marker):
        with pytest.raises(ExpressionError):
            parse(text, NAMES)
    assert not marker.exists()


@pytest.mark.parametrize("text, value", [
    ("1 + 2*3", 7), ("2**-1", 0.5), ("-(-L1)", VALUES["L1"]), ("+L1 - L2/2", VALUES["L1"] - VALUES["L2"] / 2),
    ("L1 - (2 - (3 - L1))", 1), ("L1/(2/(3/L1))", 1.5), ("sqrt(2)/2", math.sqrt(2) / 2),
    ("atan2(1, 2)", math.atan2(1, 2)), ("Abs(-3)", 3), ("exp(1) * log(2)", math.e * math.log(2)),
    ("asin(0.5) + acos(0.5) + atan(1) + tan(0.3)", math.pi / 2 + math.pi / 4 + math.tan(0.3)),
    ("q - pi/2", VALUES["q"] - math.pi / 2), ("L1**2.0", VALUES["L1"] ** 2), ("2**pi", 2 ** math.pi),
    ("(L1**32)**32", VALUES["L1"] ** 1024), ("1e-300", 1e-300), (" L1 ", VALUES["L1"]),
    ("+".join(["L1"] * 2000), 2000 * VALUES["L1"]),  # a long chain is not deep
])
def test_the_grammar_reads_what_it_should(text, value):
    expr = parse(text, NAMES)
    assert float(expr.subs(VALUES)) == pytest.approx(value, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize(
    "text, words",
    [
        ("10**10**10", "below 1e+12"),
        ("9**9**9**9", "below 1e+12"),
        ("L1**10**10", "exponents of at most"),
        ("L1**100", "exponents of at most"),
        ("L1**L2", "must be a number"),
        ("sqrt(-1) - sqrt(-1)", "'sqrt(-1)' is not real"),
        ("sin(sqrt(-1))", "is not real"),
        ("(-8)**(1/3)", "is not real"),
        ("asin(2)", "is not real"),
        ("log(-1)", "is not real"),
        ("L1*sqrt(-1)", "is not real"),
        ("1/0", "not finite"),
        ("L1/0", "not finite"),
        ("0/0", "not finite"),
        ("log(0)", "not finite"),
        ("tan(pi/2)", "not finite"),
        ("atan2(0, 0)", "not finite"),
        ("exp(exp(100))", "below"),
        ("exp(1e12)", "below"),
        ("1e999", "finite numbers"),
        ("1" + "0" * 400, "below"),
        ("1j", "not allowed"),
        ("'a'", "strings"),
        ("True", "not allowed"),
        ("None", "not allowed"),
        ("().__class__", ".__class__"),
        ("sin.eval", ".eval"),
        ("[1][0]", "subscripts"),
        ("(1, 2)", "comma"),
        ("lambda: 1", "lambdas"),
        ("[x for x in L1]", "comprehensions"),
        ("1 < 2", "comparisons"),
        ("L1 if L2 else 1", "if/else"),
        ("(x := 1)", ":="),
        ("L1 and L2", "and/or"),
        ("not L1", "not"),
        ("~1", "~"),
        ("2^3", "write **"),
        ("1 // 2", "//"),
        ("1 % 2", "%"),
        ("L1 @ L2", "@"),
        ("sin(x=1)", "keyword"),
        ("sin(*[1])", "*arguments"),
        ("sin()", "takes 1 argument"),
        ("atan2(1)", "takes 2 arguments"),
        ("eval('1')", "calls of eval"),
        ("L1(2)", "calls of L1"),
        ("sin + 1", "unknown name(s) sin"),
        ("x + y", "unknown name(s) x, y"),
        ("E", "unknown name"),
        ("I", "unknown name"),
        ("", "empty"),
        ("   ", "empty"),
        ("1;2", "cannot read"),
        ("import os", "cannot read"),
        ("1 +", "cannot read"),
        ("\x00", "NUL"),
        ("a" * 20000, "at most 10000 characters"),
        ("-" * 60 + "1", "nested at most"),
        ("(" * 300 + "1" + ")" * 300, "cannot read"),
        ("sin(" * 50 + "1" + ")" * 50, "nested at most"),
        ("((L1 + L2 + 1)**32)**32", "expand to more than"),
        ("*".join(["(L1 + L2)"] * 20), "expand to more than"),
        ("+".join(["1"] * 4999), "at most 5000 elements"),
    ],
)
def test_refusals_name_the_offending_token(text, words):
    with pytest.raises(ExpressionError) as info:
        parse(text, NAMES)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_read_expression_names_the_file_and_the_key():
    with pytest.raises(InputError) as info:
        read_expression("L1.__class__", NAMES, file="robot.yaml", key="bodies[2].a", line=7)
    assert str(info.value).startswith("robot.yaml:7: bodies[2].a: not allowed in an expression: attribute access")


def test_sub_expressions_must_be_real_at_the_nominal_geometry():
    assert parse("acos(L2)**2", NAMES) == sp.acos(L2) ** 2  # no values: nothing to say
    for text in ("acos(L2)**2", "sqrt(L1 - 1)**2", "log(L1 - 0.7318)", "1/(L1 - 0.7318)"):
        with pytest.raises(ExpressionError, match="at the nominal geometry"):
            parse(text, NAMES, at=VALUES)


def test_a_divisor_zero_at_the_nominal_geometry_is_refused_behind_a_zero_factor():
    """sympy writes 0 * x as 0: the divisor, zero there, went unchecked and 0 / atan2(0, L1) read
    as 0 (found by the property test below)."""
    for text in ("0 / atan2(0, L1)", "0 * L2 / (L1 - 0.7318)"):
        with pytest.raises(ExpressionError, match="at the nominal geometry"):
            parse(text, NAMES, at=VALUES)
    assert parse("0 / L1", NAMES, at=VALUES) == 0


def test_the_divisor_of_a_divisor_is_checked_though_it_multiplies():
    """a / (b / c) is read as a c / b, where c multiplies: pi / (pi / 0) read as 0 (the property
    test below found -((pi) / ((pi) / (0)))); each part of a divisor is now checked as one,
    constant or zero at the nominal geometry."""
    with pytest.raises(ExpressionError, match="not finite"):
        parse("-((pi) / ((pi) / (0)))", NAMES)
    with pytest.raises(ExpressionError, match="at the nominal geometry"):
        parse("L2 / (L2 / (L1 - 0.7318))", NAMES, at=VALUES)
    assert parse("L1 / (L2 / 3)", NAMES, at=VALUES) == 3 * L1 / NAMES["L2"]


@pytest.mark.parametrize("text", ["(((1/2)**32)**32)**32", "L1 * ((((1/3)**32)**32)**32)**32",
                                  "(((L2*1000)**32)**32)**32"])
def test_a_number_beyond_floating_point_is_refused_before_its_digits_grow(text):
    """Each power may multiply a number's digits by 32 and the magnitude bound sees only constant
    values, not 2**-1024 nor the coefficients of a product: two more powers on the first text held
    2**(2**30) and the reader ran out of memory (a file hung `dimsym run`)."""
    with pytest.raises(ExpressionError, match="beyond the range of floating point"):
        parse(text, NAMES, at=VALUES)
    assert parse("((1/2)**32)**32 * L1", NAMES, at=VALUES) == sp.Rational(1, 2 ** 1024) * L1  # 5.6e-309


@pytest.mark.parametrize("text", ["exp(exp(exp(exp(L2))))", "sin(exp(exp(exp(exp(L1)))))",
                                  "exp(exp(exp(exp(exp(exp(L1))))))"])
def test_a_value_beyond_floating_point_at_the_nominal_geometry_is_refused(text):
    """math refuses exp(exp(exp(exp(L2)))) at L2 = 1.29 (OverflowError), sympy read it, and the next
    exp made mpmath raise an OverflowError out of the reader (a traceback) or, from exp(exp(exp(exp(1)))),
    compute for ever."""
    with pytest.raises(InputError, match="not finite at the nominal geometry"):
        read_expression(text, NAMES, file="f.yaml", key="k", at=VALUES)
    assert parse("exp(exp(exp(L1)))", NAMES, at=VALUES) == sp.exp(sp.exp(sp.exp(L1)))


def test_q_only_where_the_caller_allows_it():
    assert parse("q + 1", NAMES) == Q + 1
    with pytest.raises(ExpressionError, match="unknown name"):
        parse("q + 1", {"L1": L1})


def test_bare_angles_are_found_before_sympy_rewrites_them():
    args = expressions.constant_call_arguments("L1*cos(5*pi/12) + sin(L1) + tan(2)", ("sin", "cos", "tan"), NAMES)
    assert sorted(float(a) for a in args) == pytest.approx([5 * math.pi / 12, 2])


def test_limits_hold_against_a_deep_text_without_recursion_errors():
    for text in ("(" * 9000, "-" * 9000 + "1", "1+" * 4999 + "1", "sin(" * 1500 + "1" + ")" * 1500, "(" * 100_000):
        with pytest.raises(ExpressionError):
            parse(text, NAMES)


# ---------------------------------------------------------------- properties
class Trusted:
    """An expression of the whitelist with its value computed by Python's math module."""

    def __init__(self, text: str, fn, leaf: bool = False):
        self.text, self.fn, self.leaf = text, fn, leaf

    def value(self, env: dict) -> tuple[float, float, bool]:
        """(value, the largest magnitude met, ill-conditioned); raises where math does."""
        return self.fn(env)


def _leaf(text: str, v_of) -> Trusted:
    def fn(env):
        v = float(v_of(env))
        return v, abs(v), False
    return Trusted(text, fn, leaf=True)


class IllConditioned(Exception):
    """Floating point cannot tell which side of a domain boundary the exact value is on."""


BOUNDARIES = {"sqrt": (0.0,), "log": (0.0,), "asin": (-1.0, 1.0), "acos": (-1.0, 1.0)}


def _unary(name: str, f, a: Trusted) -> Trusted:
    def fn(env):
        x, scale, ill = a.value(env)
        if any(abs(x - b) < 1e-9 * max(1.0, scale) for b in BOUNDARIES.get(name, ())):
            raise IllConditioned
        v = f(x)
        if isinstance(v, complex):
            raise ValueError("complex")
        return v, max(scale, abs(v)), ill or not math.isfinite(v)
    return Trusted(f"{name}({a.text})" if name != "-" else f"-({a.text})", fn)


def _binary(op: str, a: Trusted, b: Trusted) -> Trusted:
    def fn(env):
        x, sx, ix = a.value(env)
        y, sy, iy = b.value(env)
        scale = max(sx, sy)
        ill = ix or iy
        if op == "+":
            v = x + y
        elif op == "-":
            v = x - y
        elif op == "*":
            v = x * y
        elif op == "/":
            v = x / y
            ill = ill or abs(y) < 1e-6 * max(1.0, scale)
        elif op == "**":
            if abs(x) < 1e-9 * max(1.0, scale) or (x < 0 and 0 < abs(y - round(y)) < 1e-9):
                raise IllConditioned  # which side of 0, or whether the exponent is a whole number
            v = math.pow(x, y)
            ill = ill or (x != 0 and abs(x) < 1e-6 and y < 0)
        else:
            if abs(x) < 1e-9 * max(1.0, scale) and y <= 0:  # at the branch cut (-0.0 gives -pi)
                raise IllConditioned
            v = math.atan2(x, y)
        return v, max(scale, abs(v)), ill
    text = f"atan2({a.text}, {b.text})" if op == "atan2" else f"({a.text}) {op} ({b.text})"
    return Trusted(text, fn)


FUNCS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
         "atan": math.atan, "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "Abs": abs}
numbers = st.one_of(st.integers(-20, 20), st.sampled_from([0.5, 0.25, 1.5, 2.75, 1e-3, 3e5]))
leaves = st.one_of(
    numbers.map(lambda n: _leaf(repr(n), lambda env, n=n: n)),
    st.sampled_from(["L1", "L2", "q"]).map(lambda n: _leaf(n, lambda env, n=n: env[n])),
    st.just(_leaf("pi", lambda env: math.pi)))
small_exponents = st.sampled_from([-2, -1, 0, 1, 2, 3, 0.5, 1.5]).map(lambda n: _leaf(repr(n), lambda env, n=n: n))


def _trees(children):
    return st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*", "/"]), children, children).map(lambda t: _binary(*t)),
        st.tuples(children, st.one_of(small_exponents, children)).map(lambda t: _binary("**", *t)),
        st.tuples(children, children).map(lambda t: _binary("atan2", *t)),
        st.tuples(st.sampled_from(sorted(FUNCS)), children).map(lambda t: _unary(t[0], FUNCS[t[0]], t[1])),
        children.map(lambda a: _unary("-", lambda x: -x, a)))


whitelisted = st.recursive(leaves, _trees, max_leaves=12)


def _sympy_value(expr: sp.Expr) -> complex:
    return complex(expr.xreplace({NAMES[n]: sp.Float(v) for n, v in VALUES.items()}).evalf(30))


@settings(max_examples=200, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(whitelisted)
def test_a_whitelisted_expression_reads_as_its_trusted_value_or_is_refused(tree):
    try:
        expr = parse(tree.text, NAMES, at=VALUES)
    except ExpressionError:
        return  # a refusal (a limit, a constant that is not real) is always allowed
    try:
        value, scale, ill = tree.value(VALUES)
    except IllConditioned:
        return
    except (ValueError, ZeroDivisionError, OverflowError):  # math refuses: the reader's value is not real
        with pytest.raises((TypeError, ValueError, OverflowError)):
            v = _sympy_value(expr)
            if v.imag == 0 and math.isfinite(v.real):
                raise AssertionError(f"{tree.text} read as {v} where math refuses it") from None
            raise ValueError from None
        return
    if ill or not math.isfinite(value):
        return
    got = _sympy_value(expr)
    assert abs(got.imag) <= 1e-9 * max(1.0, scale)
    assert abs(got.real - value) <= 1e-7 * max(1.0, scale), tree.text


plain = st.recursive(
    st.one_of(st.integers(-9, 9).map(lambda n: _leaf(str(n), lambda env, n=n: n)),
              st.sampled_from(["L1", "L2"]).map(lambda n: _leaf(n, lambda env, n=n: env[n]))),
    lambda c: st.tuples(st.sampled_from(["+", "-", "*"]), c, c).map(lambda t: _binary(*t)), max_leaves=8)


@settings(max_examples=200, deadline=2000)
@given(plain)
def test_plain_polynomials_are_always_read(tree):
    """The refusals above are not the whole story: sums and products of small numbers and
    names are never refused, and read as their value."""
    try:
        value, scale, _ = tree.value(VALUES)
    except IllConditioned:
        return
    got = _sympy_value(parse(tree.text, NAMES))
    assert got.real == pytest.approx(value, rel=1e-9, abs=1e-9 * max(1.0, scale))


TOKENS = ["1", "9", "0", "10", "2.5", "1e308", "L1", "q", "pi", "x", "sin", "atan2", "sqrt", "log", "exp",
          "(", ")", ",", "+", "-", "*", "/", "**", "^", ".", "[", "]", "'", "__class__", "lambda", ":", " ",
          "=", "j", "e", "_", "\n", "\\", "#", "%", "//", "@", "{", "}", "<", "not", "if", "else"]


@settings(max_examples=300, deadline=2000)
@given(st.one_of(st.lists(st.sampled_from(TOKENS), max_size=40).map("".join), st.text(max_size=60)))
def test_any_text_is_read_or_refused_never_anything_else(text):
    """Read, or refused with an InputError of one line; never another exception (the
    deadline bounds the time of each example)."""
    try:
        expr = read_expression(text, NAMES, file="f.yaml", key="k")
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("f.yaml: k: ")
        return
    assert isinstance(expr, sp.Expr)


@settings(max_examples=200, deadline=2000)
@given(st.lists(st.sampled_from(["9", "99", "L1", "(L1 + L2)", "2.5", "pi", "-9"]), min_size=2, max_size=8),
       st.lists(st.sampled_from(["**", "*", "+"]), min_size=7, max_size=7))
def test_towers_of_powers_are_cheap(atoms, ops):
    text = atoms[0] + "".join(op + a for op, a in zip(ops, atoms[1:]))
    try:
        parse(text, NAMES)
    except ExpressionError:
        pass


@pytest.mark.parametrize("text", ["12**(7001/9973)", "L1*(1/12)**(7001/9973)", "99**(9**-9)*L1"])
def test_a_root_of_a_large_order_is_refused(text):
    """12**(p/q) makes sympy collect the perfect powers of 12's factors: 2**(2p mod q) * 3**p,
    integers of q digits (a result file's 12**(700000000001/999999999989) exhausted the
    memory of `dimsym check`; the suite's tower test met one). Roots up to the 32nd stay."""
    with pytest.raises(ExpressionError, match="denominator"):
        parse(text, NAMES)
    assert parse("L1**(1/3) * 12**(5/32)", NAMES) == L1 ** sp.Rational(1, 3) * 12 ** sp.Rational(5, 32)
