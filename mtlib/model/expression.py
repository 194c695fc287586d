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
comprehensions, keyword arguments, unknown functions, and results that are complex, infinite or undefined
(``1/0``). The text's size is budgeted, each limit named in the refusal: at most ``max_length`` characters,
:data:`MAX_NODES` operations and operands, nesting of the syntax tree deeper than :data:`MAX_DEPTH` and of
function calls deeper than :data:`MAX_CALL_DEPTH` (``sin(sin(sin(...)))``: SymPy's series of such a nest
takes seconds per level); powers of exponent beyond :data:`MAX_EXPONENT` (``9**9**9`` is refused at once,
never computed) or with a fractional exponent whose denominator exceeds :data:`MAX_DENOMINATOR`
(a decimal by its digits: ``|u|**2.0000000001`` is |u|**(20000000001/10000000000), and a medium's laws raise numbers
to powers of order 1/(p − 2));
numbers beyond ``magnitude`` (1e300; a medium's numbers are held to its parameters' bounds, 1e100), literal or
evaluated (``cosh(1000)`` is checked by its value, 1e434).

:func:`time_budget` bounds one SymPy step that such an expression drives (a series, an average, a law): a step
that has not finished in :data:`STEP_SECONDS` is refused with a ValueError naming the step.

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
import functools
import math
import numbers
import re
import signal
import threading
from contextlib import contextmanager

import sympy as sp

from .energy import eps, eta, phi, u, u_x, u_xx, us, v, x

__all__ = ["parse_expression", "to_expression", "DEFAULT_FUNCTIONS", "ARITY", "DEFAULT_SYMBOLS", "MODEL_SYMBOLS",
           "MAX_DEPTH", "MAX_CALL_DEPTH", "MAX_NODES", "MAX_EXPONENT", "MAX_DENOMINATOR", "MAX_LENGTH", "STEP_SECONDS",
           "time_budget", "budgeted", "BudgetError"]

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
#: the longest text accepted (the gallery's longest medium has 39 characters)
MAX_LENGTH = 500
#: the deepest nesting of the syntax tree accepted
MAX_DEPTH = 50
#: the deepest nesting of function calls accepted: the gallery needs 2 (cosh(sqrt(6*eta)*u)); SymPy's series of W at 0
#: to order 12 takes seconds at 6 and grows steeply beyond (benchmarks/RESULTS.md, "Why the constants are what they are")
MAX_CALL_DEPTH = 6
#: the most operations and operands (syntax-tree nodes: numbers, names, operators, calls) accepted; the gallery's
#: largest medium (the stiffening one) has 22
MAX_NODES = 200
#: the largest |exponent| of a power accepted (before and after SymPy combines powers)
MAX_EXPONENT = 64
#: the largest denominator of a fractional exponent (p/q, or a decimal such as 2.37 = 237/100): SymPy keeps
#: exponents exact, and a medium's laws raise numbers to powers of order q (|u|**(2 + 1/999999) hung for minutes);
#: the gallery's fractional exponents are halves
MAX_DENOMINATOR = 1000
#: the largest magnitude of a number, literal or evaluated (a power of numbers, cosh(1000))
MAX_MAGNITUDE = 1e300
#: the wall-clock budget in seconds of one SymPy step driven by a user's expression (see :func:`time_budget`); the
#: gallery's media take well under a second per step
STEP_SECONDS = 10.0
#: SymPy's names of complex, infinite and undefined values: not names of symbols here
_RESERVED = ("I", "oo", "zoo", "nan")
_NOT_FINITE = (sp.zoo, sp.oo, -sp.oo, sp.nan)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_OPERATORS = {ast.Add: sp.Add, ast.Sub: lambda a, b: a - b, ast.Mult: sp.Mul, ast.Div: lambda a, b: a / b,
              ast.Pow: None}


class _Refused(ValueError):
    """What is not allowed, in words (the caller adds the expression and what is allowed)."""


def parse_expression(text: str, *, functions=DEFAULT_FUNCTIONS, symbols=DEFAULT_SYMBOLS,
                     max_length: int = MAX_LENGTH, magnitude: float = MAX_MAGNITUDE) -> sp.Expr:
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
    magnitude : float
        Every number, literal or evaluated (``cosh(1000)``), has a magnitude in [1/magnitude, magnitude] or is 0
        (at most :data:`MAX_MAGNITUDE`).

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
        raise ValueError(f"expression {shown}: it is {len(text)} characters long; allowed: at most {max_length}")
    magnitude = min(float(magnitude), MAX_MAGNITUDE)
    try:
        source = text.replace("^", "**").strip()
        tree = _syntax_tree(source)
        _check_size(tree)
        expr = _build(tree, source, functions, symbols, magnitude)
        _check_result(expr, magnitude)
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


def _check_size(tree) -> None:
    """Refuse a syntax tree of more than MAX_NODES operations and operands, or with function calls nested deeper
    than MAX_CALL_DEPTH (walked without recursion: the tree may be deep)."""
    nodes, deepest, stack = 0, 0, [(tree, 0)]
    while stack:
        node, calls = stack.pop()
        if isinstance(node, (ast.expr_context, ast.operator, ast.unaryop)):
            continue
        nodes += isinstance(node, ast.expr)
        calls += isinstance(node, ast.Call)
        deepest = max(deepest, calls)
        stack.extend((child, calls) for child in ast.iter_child_nodes(node))
    if nodes > MAX_NODES:
        raise _refuse(f"it has {nodes} operations and operands", f"at most {MAX_NODES}")
    if deepest > MAX_CALL_DEPTH:
        raise _refuse(f"it nests function calls {deepest} deep (SymPy's series of such a nest takes minutes)",
                      f"function calls nested at most {MAX_CALL_DEPTH} deep, e.g. cosh(sqrt(u**2))")


def _refuse(message: str, allowed: str | None = None):
    exc = _Refused(message)
    exc.allowed = allowed
    return exc


def _build(tree, source, functions, symbols, magnitude=MAX_MAGNITUDE):
    """Walk the syntax tree depth first, building the SymPy expression of each allowed node."""
    def build(node, depth):
        if depth > MAX_DEPTH:
            raise _refuse(f"it nests deeper than {MAX_DEPTH} levels", f"at most {MAX_DEPTH} levels")
        if isinstance(node, ast.Expression):
            return build(node.body, depth + 1)
        if isinstance(node, ast.Constant):
            return _number(node.value, ast.get_source_segment(source, node), magnitude)
        if isinstance(node, ast.Name):
            return _name(node.id, functions, symbols)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            val = build(node.operand, depth + 1)
            return -val if isinstance(node.op, ast.USub) else val
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            left, right = build(node.left, depth + 1), build(node.right, depth + 1)
            if isinstance(node.op, ast.Pow):
                _check_power(left, right)
                return _checked(sp.Pow(left, right), magnitude)
            return _checked(_OPERATORS[type(node.op)](left, right), magnitude)
        if isinstance(node, ast.Call):
            name = _called(node, functions)
            return _checked(functions[name](*[build(a, depth + 1) for a in node.args]), magnitude)
        raise _refuse(_describe(node))

    return build(tree, 0)


def _number(value, literal: str | None, magnitude: float = MAX_MAGNITUDE):
    bounds = _bounds(magnitude)
    if type(value) is int:
        if abs(value) > magnitude:
            raise _refuse(f"the number {_short(value, 23)} is too large", bounds)
        return sp.Integer(value)
    if type(value) is float:
        underflow = value == 0 and re.search("[1-9]", re.split("[eE]", literal or "0")[0])
        if not (math.isfinite(value) and abs(value) <= magnitude) or underflow or (
                value and abs(value) < 1 / magnitude):
            raise _refuse(f"the number {literal or value!r} is out of range", bounds)
        return sp.Float(literal.replace("_", "") if literal else repr(value))  # its digits, as sympify reads them
    kind = {str: "a string", bytes: "bytes", complex: "a complex number"}.get(type(value), repr(value))
    raise _refuse(f"{kind} is not allowed")


def _bounds(magnitude: float) -> str:
    return f"numbers of magnitude between {1 / magnitude:.0e} and {magnitude:.0e}".replace("e-0", "e-").replace(
        "e+", "e").replace("1e00", "1")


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
    """Refuse a power SymPy would evaluate into a huge number, whose exponent is beyond MAX_EXPONENT, or a fraction
    of denominator beyond MAX_DENOMINATOR."""
    if not exp.is_Number:
        return
    if abs(exp) > MAX_EXPONENT:
        raise _refuse(f"the exponent {_short(exp, 30)} is too large", f"powers with |exponent| <= {MAX_EXPONENT}")
    _check_denominator(exp)
    if base.is_Number and base != 0 and abs(exp) * abs(_log10(base)) > math.log10(MAX_MAGNITUDE):
        raise _refuse(f"the power {_short(base, 30)}**{_short(exp, 30)} is too large",
                      "powers of numbers of magnitude <= 1e300")


def _check_denominator(exp) -> None:
    """Refuse a numeric exponent that is a fraction of denominator beyond MAX_DENOMINATOR (a decimal by its digits:
    2.37 is 237/100, 2.0000000001 is 20000000001/10000000000)."""
    if exp.is_Integer or not exp.is_Number:
        return
    shown = _short(exp, 30) if exp.is_Rational else repr(float(exp))
    q = exp.q if exp.is_Rational else sp.Rational(repr(float(exp))).q
    if q > MAX_DENOMINATOR:
        near = round(float(exp))
        hint = f" (it is {float(exp) - near:+.1e} from the integer {near})" if abs(float(exp) - near) < 1e-3 else ""
        raise _refuse(f"the exponent {shown} is a fraction of denominator {_short(q, 20)}{hint}: SymPy "
                      f"keeps exponents exact, and the laws of the medium would raise numbers to powers of that order",
                      f"integer exponents, or fractions p/q with q <= {MAX_DENOMINATOR} such as 5/2 or 2.25")


def _checked(value, magnitude: float = MAX_MAGNITUDE):
    """``value``, unless it is a number (exp(1e300), 1e-200*1e-200), or evaluates to one (cosh(1000)), of magnitude
    beyond [1/magnitude, magnitude] (infinities and NaN are left to :func:`_check_result`, which says so)."""
    if not (value.is_Number or (value.is_number and not value.is_Atom)) or value.has(*_NOT_FINITE):
        return value
    log = _log10(value) if value.is_Number else _evaluated_log10(value)
    if log is None:
        return value  # 0
    if not math.isfinite(log):
        raise _refuse(f"the number {_short(value, 30)} is infinite or undefined", "real, finite expressions")
    if abs(log) > math.log10(magnitude) + 1 or (abs(log) > math.log10(magnitude) - 1 and not _within(value, magnitude)):
        about = f"1e{log:.0f}" if abs(log) < 1e6 else f"10**({log:.3g})"
        raise _refuse(f"the number {_short(value, 30)} (about {about}) is out of range", _bounds(magnitude))
    return value


def _evaluated_log10(value) -> float | None:
    """log10 |value| of a numeric expression (cosh(1000)), from its value at 15 digits; None where it is 0."""
    num = sp.N(value, 15)
    if num.has(*_NOT_FINITE):
        return math.inf
    parts = [q for q in num.as_real_imag() if q.is_Number and q != 0]
    if not parts:
        return None if num == 0 else math.inf  # evalf gave no number: undefined
    return max(_log10(q) for q in parts)


def _within(value, magnitude: float) -> bool:
    """Whether |value| lies in [1/magnitude, magnitude] exactly (only asked near a bound: it evaluates)."""
    num = abs(sp.N(value, 20))
    return bool(sp.Float(1 / magnitude, 20) <= num <= sp.Float(magnitude, 20))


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


def _check_result(expr, magnitude: float = MAX_MAGNITUDE) -> None:
    if not isinstance(expr, sp.Expr):
        raise _refuse(f"the result {_short(expr)} is not an expression")
    if expr.has(sp.I, sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise _refuse(f"the result {_short(expr)} is complex, infinite or undefined (a division by zero?)",
                      "real, finite expressions")
    for p in expr.atoms(sp.Pow):
        if p.exp.is_Number and abs(p.exp) > MAX_EXPONENT:
            raise _refuse(f"the power {_short(p)} has an exponent beyond {MAX_EXPONENT}",
                          f"powers with |exponent| <= {MAX_EXPONENT}")
        _check_denominator(p.exp)
    for part in _numeric_parts(expr):
        _checked(part, magnitude)
        num = sp.N(part, 15)
        if not num.is_real and num.is_number and abs(sp.im(num)) > 1e-12 * abs(num):
            raise _refuse(f"the number {_short(part, 30)} is complex ({_short(num, 40)})", "real, finite expressions")


def _numeric_parts(expr):
    """The largest subexpressions of ``expr`` that are numbers (no free symbols), constants such as pi included."""
    stack = [expr]
    while stack:
        node = stack.pop()
        if node.is_number:
            yield node
        else:
            stack.extend(a for a in node.args if isinstance(a, sp.Expr))


# --- the time budget of a SymPy step --------------------------------------------------------------

class BudgetError(ValueError):
    """A SymPy step driven by a user's expression that did not finish within its time budget."""


class _OutOfTime(BaseException):
    """Raised by the alarm inside a budgeted step: a BaseException, so that no ``except Exception`` on the way (SymPy's
    own, or a fallback of mtlib's) takes it for the step's failure and goes on unbounded; the outermost budget turns it
    into a :class:`BudgetError`."""


_RUNNING: list = []  # the main thread's budgeted steps running (outermost first); the alarm is the outermost's
_FIRED: list = []  # the steps that were running when the alarm fired


#: after the budget's alarm, it fires again every this many seconds until the block has ended: an exception raised in a
#: garbage-collector callback or a __del__ is printed and dropped by Python, and the step would run on unbounded
REARM_SECONDS = 0.05


def _alarm(signum, frame):
    if not _FIRED:
        _FIRED[:] = _RUNNING
    signal.setitimer(signal.ITIMER_REAL, REARM_SECONDS)
    raise _OutOfTime()


def _main_thread_posix() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def _alarm_free() -> bool:
    """Whether no one else's SIGALRM handler or real-time timer is set (then this budget may use them)."""
    handler = signal.getsignal(signal.SIGALRM)
    return handler in (signal.SIG_DFL, signal.SIG_IGN, None) and signal.getitimer(signal.ITIMER_REAL)[0] == 0


@contextmanager
def time_budget(step: str, seconds: float | None = None):
    """Run the block as the SymPy step ``step`` (e.g. ``"leading term (series of W at u = 0)"``) of a user's medium,
    refusing it with a :class:`BudgetError` (a ValueError) if it has not finished within ``seconds`` (default
    :data:`STEP_SECONDS`, read at the call): "the medium's <step> did not finish in N s: simplify the expression".

    The clock is a real-time alarm (``signal.setitimer``), so a SymPy call that never returns is interrupted too (between
    two bytecodes: one C call, a huge integer power say, is not; the parser's limits keep those small). It is armed only
    in the main thread of a POSIX process where no other SIGALRM handler or timer is set; elsewhere the block runs
    unbounded, the parser's size limits its only bound. A budget inside a budget runs within the outer one's time; the
    refusal names the innermost step running when the time ran out.

    >>> with time_budget("demonstration", 5):
    ...     sp.series(sp.cosh(u), u, 0, 4)
    1 + u**2/2 + O(u**4)
    """
    if not _main_thread_posix() or not (_RUNNING or _alarm_free()):
        yield
        return
    if _RUNNING:  # inside another budget: its alarm is running
        _RUNNING.append(step)
        try:
            yield
        finally:
            _RUNNING.pop()
        return
    seconds = STEP_SECONDS if seconds is None else float(seconds)
    previous = signal.signal(signal.SIGALRM, _alarm)
    _RUNNING.append(step)
    try:
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    except _OutOfTime:
        name = (_FIRED or [step])[-1]
        raise BudgetError(f"the medium's {name} did not finish in {seconds:g} s: simplify the expression (fewer "
                          f"nested functions, lower powers); allowed: SymPy steps of at most {seconds:g} s") from None
    finally:
        _RUNNING.clear()
        _FIRED.clear()
        signal.signal(signal.SIGALRM, previous)


def budgeted(step: str):
    """Decorate a function of hashable arguments so that each call runs under :func:`time_budget` (``step`` names it);
    a call that ran out of time is refused again at once with the same message (one medium is asked the same question
    many times in a solve: each would wait the whole budget). ``cache_clear()`` forgets those refusals (and clears the
    wrapped function's own cache, where it has one)."""
    def wrap(fn):
        refused: dict = {}

        @functools.wraps(fn)
        def run(*args, **kwargs):
            try:
                key = (args, tuple(sorted(kwargs.items())))
                message = refused.get(key)
            except TypeError:  # unhashable: no memory of refusals
                key = message = None
            if message is not None:
                raise BudgetError(message)
            try:
                with time_budget(step):
                    return fn(*args, **kwargs)
            except BudgetError as exc:
                if key is not None and len(refused) < 1024:
                    refused[key] = str(exc)
                raise

        def cache_clear():
            refused.clear()
            if callable(getattr(fn, "cache_clear", None)):
                fn.cache_clear()

        run.cache_clear = cache_clear
        return run
    return wrap
