"""Expressions from text without running any Python: :func:`parse_expression`.

A medium written by a user (``mtlib solve --medium "u**2/2 + eta*u**4/4"``, a sweep spec, the API) is
untrusted text. ``sympy.sympify`` would hand it to ``eval``; here it is parsed by Python's :mod:`ast`
(nothing is executed) and the syntax tree is walked against an explicit whitelist, building the SymPy
expression node by node:

- numbers: integer and decimal literals of magnitude at most 1e300 (an integer divided by an integer
  stays an exact rational: ``u**2/2`` is ½u²);
- names: ``u`` and the medium's parameters ``eta``, ``us`` (or ``u_s``) as the model's own symbols (with
  ``symbols=MODEL_SYMBOLS`` also ``u_x``, ``u_xx``, ``v``, ``x``, ``phi``, ``eps``), ``pi`` and ``E``, and
  any other identifier ``[A-Za-z][A-Za-z0-9_]*`` as a real symbol (names beginning with ``_`` are refused);
- ``+ - * / **`` (``^`` is read as ``**``, as SymPy does), unary ``+ -``, and calls with positional
  arguments of the functions in :data:`DEFAULT_FUNCTIONS`.

Everything else is refused with a one-line ValueError: attribute access, subscripts, strings, lambdas,
comprehensions, keyword arguments, unknown functions, text longer than ``max_length``, nesting deeper
than :data:`MAX_DEPTH`, powers of exponent beyond :data:`MAX_EXPONENT` (``9**9**9`` is refused at once,
never computed), numbers beyond 1e300, and results that are complex, infinite or undefined (``1/0``).

>>> parse_expression("u**2/2 + eta*u**4/4")
eta*u**4/4 + u**2/2
>>> parse_expression("u^2/2").args
(1/2, u**2)
>>> parse_expression("__import__('os').system('true')")
Traceback (most recent call last):
...
ValueError: expression "__import__('os').system('true')": attribute access (.system) is not allowed; allowed: numbers, names, + - * / ** ^, and the functions Abs, Max, Min, abs, cos, cosh, exp, log, sign, sin, sinh, sqrt, tanh
>>> parse_expression("9**9**9")
Traceback (most recent call last):
...
ValueError: expression '9**9**9': the exponent 387420489 is too large; allowed: powers with |exponent| <= 64
"""
from __future__ import annotations

import ast
import math
import numbers
import re

import sympy as sp

from .energy import eps, eta, phi, u, u_x, u_xx, us, v, x

__all__ = ["parse_expression", "to_expression", "DEFAULT_FUNCTIONS", "ARITY", "DEFAULT_SYMBOLS", "MODEL_SYMBOLS",
           "MAX_DEPTH", "MAX_EXPONENT"]

#: the functions an expression may call, by the name it calls them
DEFAULT_FUNCTIONS = {"exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "cosh": sp.cosh, "sinh": sp.sinh,
                     "tanh": sp.tanh, "cos": sp.cos, "sin": sp.sin, "Abs": sp.Abs, "abs": sp.Abs, "sign": sp.sign,
                     "Min": sp.Min, "Max": sp.Max}
#: how many positional arguments a function takes (min, max; None: any number); others take one or more
#: (SymPy's functions take options positionally too: sqrt(u, 2) would be sqrt(u, evaluate=2))
ARITY = dict({name: (1, 1) for name in DEFAULT_FUNCTIONS}, log=(1, 2), Min=(1, None), Max=(1, None))
#: names with a fixed meaning in a medium: ``u`` and the medium parameters, the model's own symbols (the
#: same objects, so that equality holds), and the constants pi and E
DEFAULT_SYMBOLS = {"u": u, "eta": eta, "us": us, "u_s": us, "pi": sp.pi, "E": sp.E}
#: the names of every symbol of the model (the local fields and the parameters): for densities
MODEL_SYMBOLS = dict(DEFAULT_SYMBOLS, u_x=u_x, u_xx=u_xx, v=v, x=x, phi=phi, eps=eps, epsilon=eps)
#: the deepest nesting of the syntax tree accepted
MAX_DEPTH = 50
#: the largest |exponent| of a power accepted (before and after SymPy combines powers)
MAX_EXPONENT = 64
#: the largest magnitude of a number, literal or a power of numbers
MAX_MAGNITUDE = 1e300
#: SymPy's names of complex, infinite and undefined values: not names of symbols here
_RESERVED = ("I", "oo", "zoo", "nan")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_OPERATORS = {ast.Add: sp.Add, ast.Sub: lambda a, b: a - b, ast.Mult: sp.Mul, ast.Div: lambda a, b: a / b,
              ast.Pow: None}


class _Refused(ValueError):
    """What is not allowed, in words (the caller adds the expression and what is allowed)."""


def parse_expression(text: str, *, functions=DEFAULT_FUNCTIONS, symbols=DEFAULT_SYMBOLS,
                     max_length: int = 500) -> sp.Expr:
    """The SymPy expression written by ``text``, built from its syntax tree without evaluating Python.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"(cosh(sqrt(6*eta)*u) - 1)/(6*eta)"``.
    functions : mapping, optional
        Name -> SymPy function that may be called (default :data:`DEFAULT_FUNCTIONS`).
    symbols : mapping, optional
        Name -> SymPy object for names with a fixed meaning (default :data:`DEFAULT_SYMBOLS`); any other
        allowed name is ``sp.Symbol(name, real=True)``.
    max_length : int
        The longest text accepted.

    Raises
    ------
    ValueError
        One line: what in ``text`` is not allowed, and what is.
    """
    if not isinstance(text, str):
        raise ValueError(f"an expression must be a string, not {type(text).__name__}")
    shown = repr(text) if len(text) <= 60 else repr(text[:57] + "...")
    allowed = "numbers, names, + - * / ** ^, and the functions " + ", ".join(sorted(functions))
    if len(text) > max_length:
        raise ValueError(f"expression {shown} is {len(text)} characters long; allowed: at most {max_length}")
    try:
        source = text.replace("^", "**").strip()
        expr = _build(_syntax_tree(source), source, functions, symbols)
        _check_result(expr)
    except _Refused as exc:
        limit = getattr(exc, "allowed", None)
        raise ValueError(f"expression {shown}: {exc}; allowed: {limit or allowed}") from None
    except Exception as exc:  # noqa: BLE001  (SymPy refusing the arguments of a function, say: still one line)
        reason = (str(exc).splitlines() or [""])[0][:100]
        raise ValueError(f"expression {shown} cannot be built ({type(exc).__name__}: {reason}); "
                         f"allowed: {allowed}") from None
    return expr


def to_expression(value, *, symbols=MODEL_SYMBOLS) -> sp.Basic:
    """``value`` as a SymPy object: text through :func:`parse_expression`, a SymPy object as it is, a real
    number as a SymPy number; anything else is refused (``sympify`` of a tuple evaluates the text inside it,
    even with ``strict=True``).

    >>> to_expression("u_x**2/2") == u_x**2 / 2, to_expression(3)
    (True, 3)
    >>> to_expression(("u",))
    Traceback (most recent call last):
    ...
    ValueError: ('u',) is not an expression: give a SymPy expression, a real number or the text of an expression
    """
    if isinstance(value, str):
        return parse_expression(value, symbols=symbols)
    if isinstance(value, sp.Basic):
        return value
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return sp.sympify(value, strict=True)
    raise ValueError(f"{str(value)[:60]} is not an expression: give a SymPy expression, a real number or the text "
                     "of an expression")


def _syntax_tree(text: str):
    try:
        return ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        what = exc.msg if isinstance(exc, SyntaxError) else type(exc).__name__
        raise _Refused(f"it is not a formula ({what})") from None


def _refuse(message: str, allowed: str | None = None):
    exc = _Refused(message)
    exc.allowed = allowed
    return exc


def _build(tree, source, functions, symbols):
    """Walk the syntax tree depth first, building the SymPy expression of each allowed node."""
    def build(node, depth):
        if depth > MAX_DEPTH:
            raise _refuse(f"it nests deeper than {MAX_DEPTH} levels", f"at most {MAX_DEPTH} levels")
        if isinstance(node, ast.Expression):
            return build(node.body, depth + 1)
        if isinstance(node, ast.Constant):
            return _number(node.value, ast.get_source_segment(source, node))
        if isinstance(node, ast.Name):
            return _name(node.id, functions, symbols)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            val = build(node.operand, depth + 1)
            return -val if isinstance(node.op, ast.USub) else val
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            left, right = build(node.left, depth + 1), build(node.right, depth + 1)
            if isinstance(node.op, ast.Pow):
                _check_power(left, right)
                return _checked(sp.Pow(left, right))
            return _checked(_OPERATORS[type(node.op)](left, right))
        if isinstance(node, ast.Call):
            name = _called(node, functions)
            return _checked(functions[name](*[build(a, depth + 1) for a in node.args]))
        raise _refuse(_describe(node))

    return build(tree, 0)


def _number(value, literal: str | None):
    if type(value) is int:
        if abs(value) > MAX_MAGNITUDE:
            raise _refuse(f"the number {str(value)[:20]}... is too large", "numbers of magnitude <= 1e300")
        return sp.Integer(value)
    if type(value) is float:
        underflow = value == 0 and re.search("[1-9]", re.split("[eE]", literal or "0")[0])
        if not (math.isfinite(value) and abs(value) <= MAX_MAGNITUDE) or underflow or (
                value and abs(value) < 1 / MAX_MAGNITUDE):
            raise _refuse(f"the number {literal or value!r} is out of range",
                          "numbers of magnitude between 1e-300 and 1e300")
        return sp.Float(literal.replace("_", "") if literal else repr(value))  # its digits, as sympify reads them
    kind = {str: "a string", bytes: "bytes", complex: "a complex number"}.get(type(value), repr(value))
    raise _refuse(f"{kind} is not allowed")


def _name(name: str, functions, symbols):
    if name in symbols:
        return symbols[name]
    if name.startswith("_"):
        raise _refuse(f"the name {name} begins with '_'", "names [A-Za-z][A-Za-z0-9_]*")
    if not _NAME.match(name):
        raise _refuse(f"the name {name!r} has characters outside [A-Za-z0-9_]", "names [A-Za-z][A-Za-z0-9_]*")
    if name in functions:
        raise _refuse(f"the function {name} is used without its argument", f"a call such as {name}(u)")
    if name in _RESERVED:
        raise _refuse(f"the name {name} (SymPy's complex, infinite or undefined value) is not allowed",
                      "real symbols other than " + ", ".join(_RESERVED))
    return sp.Symbol(name, real=True)


def _called(node: ast.Call, functions) -> str:
    """The name of the allowed function ``node`` calls (positional arguments only), or refuse."""
    func = node.func
    if not isinstance(func, ast.Name):
        raise _refuse(_describe(func))
    if func.id not in functions:
        raise _refuse(f"the function {func.id} is unknown")
    if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
        raise _refuse(f"{func.id}() is called with keyword or starred arguments", "positional arguments only")
    low, high = ARITY.get(func.id, (1, None))
    if not low <= len(node.args) <= (high or len(node.args)):
        takes = f"{low}" if low == high else f"{low} to {high}" if high else f"{low} or more"
        raise _refuse(f"{func.id}() is called with {len(node.args)} arguments", f"{func.id} takes {takes}")
    return func.id


def _describe(node) -> str:
    """What a refused node is, in words."""
    if isinstance(node, ast.Attribute):
        return f"attribute access (.{node.attr}) is not allowed"
    kinds = {ast.Subscript: "a subscript", ast.Lambda: "a lambda", ast.ListComp: "a comprehension",
             ast.SetComp: "a comprehension", ast.DictComp: "a comprehension", ast.GeneratorExp: "a comprehension",
             ast.Compare: "a comparison", ast.BoolOp: "a logical operator", ast.IfExp: "a conditional",
             ast.Tuple: "a tuple", ast.List: "a list", ast.Dict: "a dict", ast.Set: "a set",
             ast.JoinedStr: "a string", ast.NamedExpr: "an assignment", ast.Call: "a call of a call"}
    if isinstance(node, ast.BinOp):
        return f"the operator {type(node.op).__name__} is not allowed"
    if isinstance(node, ast.UnaryOp):
        return f"the unary operator {type(node.op).__name__} is not allowed"
    return f"{kinds.get(type(node), type(node).__name__)} is not allowed"


def _check_power(base, exp) -> None:
    """Refuse a power SymPy would evaluate into a huge number, or whose exponent is beyond MAX_EXPONENT."""
    if not exp.is_Number:
        return
    if abs(exp) > MAX_EXPONENT:
        raise _refuse(f"the exponent {_short(exp, 30)} is too large", f"powers with |exponent| <= {MAX_EXPONENT}")
    if base.is_Number and base != 0 and abs(exp) * abs(_log10(base)) > math.log10(MAX_MAGNITUDE):
        raise _refuse(f"the power {_short(base, 30)}**{_short(exp, 30)} is too large",
                      "powers of numbers of magnitude <= 1e300")


def _checked(value):
    """``value``, unless it is a number beyond what a double holds (exp(1e300), 1e-200*1e-200)."""
    if value.is_Number and value != 0 and abs(_log10(value)) > math.log10(MAX_MAGNITUDE) + 1:
        raise _refuse(f"a number of magnitude 1e{_log10(value):.3g} arises", "numbers of magnitude between "
                      "1e-300 and 1e300")
    return value


def _short(obj, n: int = 60) -> str:
    text = str(obj)
    return text if len(text) <= n else text[: n - 3] + "..."


def _log10(number) -> float:
    """log10 |number| of a nonzero SymPy number, within one unit (without evaluating it)."""
    if number.is_Rational:
        return (abs(number.p).bit_length() - number.q.bit_length()) * math.log10(2)
    if number.is_Float:
        _sign, man, exp2, bc = number._mpf_
        return (exp2 + bc) * math.log10(2) if man else math.inf  # no mantissa: an infinity or NaN
    return math.log10(abs(complex(number))) if number.is_finite else math.inf


def _check_result(expr) -> None:
    if not isinstance(expr, sp.Expr):
        raise _refuse(f"the result {_short(expr)} is not an expression")
    if expr.has(sp.I, sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise _refuse(f"the result {_short(expr)} is complex, infinite or undefined (a division by zero?)",
                      "real, finite expressions")
    for p in expr.atoms(sp.Pow):
        if p.exp.is_Number and abs(p.exp) > MAX_EXPONENT:
            raise _refuse(f"the power {_short(p)} has an exponent beyond {MAX_EXPONENT}",
                          f"powers with |exponent| <= {MAX_EXPONENT}")
