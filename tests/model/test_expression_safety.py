"""No code runs from a medium string: parse_expression reads text through a whitelist of its syntax tree,
and every entry point that takes a medium (API, Params, symbolic helpers, CLI, sweep spec, --set) uses it.

"Nothing ran" is checked two ways: the payloads would create a sentinel file, and an audit hook records
every ``eval``/``exec`` of source text (code compiled from a string, as ``sympify`` does) and every
process start while a parse is running.
"""
import json
import subprocess
import sys
import time

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import mtlib
from mtlib.model import MEDIA, Params, effective_eta, eta, parse, u, us
from mtlib.model.expression import DEFAULT_FUNCTIONS, parse_expression

# --- the detector -------------------------------------------------------------------------------

_WATCH = {"on": False, "events": []}
_RUNS_CODE = ("os.system", "os.exec", "os.posix_spawn", "os.spawn", "subprocess.Popen", "os.fork")


def _audit(event, args):
    if not _WATCH["on"]:
        return
    if event == "exec" and getattr(args[0], "co_filename", "") == "<string>":  # eval/exec of text
        _WATCH["events"].append(event)
    elif event.startswith(_RUNS_CODE):
        _WATCH["events"].append(event)
    elif event == "open" and isinstance(args[1], str) and any(c in args[1] for c in "wax+"):
        _WATCH["events"].append(f"open for writing {args[0]}")


sys.addaudithook(_audit)  # a hook cannot be removed; it does nothing unless _WATCH["on"]


class _Watched:
    """``with _Watched() as seen:`` ... ``seen`` lists the code-running events inside."""

    def __enter__(self):
        _WATCH["events"] = []
        _WATCH["on"] = True
        return _WATCH["events"]

    def __exit__(self, *exc):
        _WATCH["on"] = False
        return False


def test_the_detector_sees_sympify_run_code():
    with _Watched() as seen:
        sp.sympify("1 + 1")
    assert "exec" in seen


# --- the payloads -------------------------------------------------------------------------------

def _payloads(sentinel):
    s = str(sentinel)
    return [f"__import__('os').system('touch {s}')",
            f"__import__('os').system('touch {s}') or u**2/2+eta*u**4/4",
            "().__class__.__bases__[0].__subclasses__()",
            "lambda: 0",
            f"open('{s}','w')",
            f"eval(\"open('{s}','w')\")",
            f"exec(\"open('{s}','w')\")",
            "u.__class__",
            "[c for c in ().__class__.__base__.__subclasses__()]",
            "u**2/2 + u.__dict__",
            "u**2/2 + eta[0]",
            "Symbol('x')",
            "exp(u, evaluate=False)",
            "9**9**9",
            "0*9**9**9",
            "u**2/2 + 2**(2**(2**(2**10)))",
            "u" * 1000,
            "(" * 240 + "u" + ")" * 240]


@pytest.fixture
def sentinel(tmp_path, monkeypatch):
    jail = tmp_path / "jail"
    jail.mkdir()
    monkeypatch.chdir(jail)  # a payload that writes a relative file would write it here
    path = jail / "PWNED"
    yield path
    assert not path.exists(), "a payload ran"
    assert not any(jail.iterdir()), f"a payload wrote {list(jail.iterdir())}"


def test_payloads_are_refused_fast_and_run_nothing(sentinel):
    for text in _payloads(sentinel):
        t0 = time.perf_counter()
        with _Watched() as seen, pytest.raises(ValueError) as exc:
            parse_expression(text)
        assert time.perf_counter() - t0 < 1.0, text
        assert not seen, (text, seen)
        message = str(exc.value)
        assert "\n" not in message and "allowed" in message, message


@pytest.mark.parametrize("text, extra", [
    ("u**2/2 + eta*u**4/4", {}),
    ("(cosh(sqrt(6*eta)*u)-1)/(6*eta)", {}),
    ("us**2/4*(1/Abs(u/us+1)+1/Abs(u/us-1)-2)", {}),
    ("u_s**2/2*log(1 + u**2/u_s**2)", {}),
    ("u**2/2 + a*u**4/4 + b*u**6/6", {"a": sp.Symbol("a", real=True), "b": sp.Symbol("b", real=True)}),
    ("u^2/2 + 0.25*u^4", {}),
])
def test_valid_media_parse_to_what_sympify_gave(text, extra):
    expected = sp.sympify(text, locals=dict({"u": u, "eta": eta, "us": us, "u_s": us}, **extra))  # trusted text
    got = parse_expression(text)
    assert got == expected and sp.srepr(got) == sp.srepr(expected)


def test_the_built_in_media_read_back_from_their_text():
    for name in ("quartic", "exponential", "stiffening", "softening"):
        expr = MEDIA[name].expression
        assert parse(str(expr)).expression == expr  # the same symbols (assumptions included)


def test_exact_rationals_and_the_model_symbols():
    expr = parse_expression("u**2/2")
    assert expr == u**2 / 2 and expr.args[0] == sp.Rational(1, 2)
    assert parse_expression("eta").is_positive and parse_expression("us") == parse_expression("u_s") == us
    assert parse_expression("pi*E") == sp.pi * sp.E
    assert parse_expression("abs(u)") == sp.Abs(u)


@pytest.mark.parametrize("text, word", [
    ("u.__class__", "attribute"), ("u[0]", "subscript"), ("lambda: 0", "lambda"),
    ("[u for u in ()]", "comprehension"), ("exp(u, x=1)", "keyword"), ("'u'", "string"), ("_u", "'_'"),
    ("gamma(u)", "unknown"), ("u" * 501, "500"), ("-" * 60 + "u", "50 levels"), ("u**65", "64"),
    ("1e301*u", "1e300"), ("10**301", "64"), ("1/0 + u", "division by zero"), ("I*u", "I"), ("u < 1", "comparison"),
    ("exp", "without its argument"), ("u @ u", "MatMult"), ("exp(1e300)", "magnitude"),
])
def test_each_refusal_says_what_is_wrong_in_one_line(text, word):
    with pytest.raises(ValueError) as exc:
        parse_expression(text)
    assert word in str(exc.value) and "\n" not in str(exc.value)


def test_a_function_outside_the_whitelist_is_refused_and_one_inside_it_allowed():
    assert parse_expression("cos(u)", functions={"cos": sp.cos}) == sp.cos(u)
    with pytest.raises(ValueError, match="the function exp is unknown; allowed: .*functions cos$"):
        parse_expression("exp(u)", functions={"cos": sp.cos})


# --- every entry point --------------------------------------------------------------------------

def _medium_payloads(sentinel):
    return [p for p in _payloads(sentinel) if len(p) <= 200][:9] + ["0*9**9**9"]


def _entry_points(text):
    """Every API call that takes a medium or an expression's text."""
    from mtlib import symbolic
    from mtlib.interfaces.explorer import draw

    return [lambda: mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=text),
            lambda: Params(phi=2.5, eps=0.1, eta=1.0, medium=text), lambda: effective_eta(text),
            lambda: symbolic.energy_terms(text), lambda: symbolic.ansatz_integral(text),
            lambda: symbolic.ansatz_boundary_value(text), lambda: symbolic.ansatz_shortening_profile(text),
            lambda: effective_eta((text,)), lambda: draw(medium=text)]


def test_api_entry_points_refuse_the_payloads(sentinel):
    for call in _entry_points("u.x"):  # the lazy imports (methods, pyplot) first: the clock and hook are for parsing
        with pytest.raises(ValueError):
            call()
    for text in _medium_payloads(sentinel):
        with _Watched() as seen:
            for call in _entry_points(text):
                t0 = time.perf_counter()
                with pytest.raises(ValueError):
                    call()
                assert time.perf_counter() - t0 < 1.0, text
        assert not seen, (text, seen)


@pytest.mark.slow
def test_cli_refuses_a_payload_in_one_line_with_status_2(sentinel):
    for text in (_payloads(sentinel)[1], "0*9**9**9"):
        out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1",
                              "--medium", text], capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and out.stdout == "", (text, out)
        assert out.stderr.count("\n") == 1 and out.stderr.startswith("mtlib: error:") and "Traceback" not in out.stderr


@pytest.mark.slow
def test_a_sweep_spec_and_set_override_run_nothing(sentinel, tmp_path):
    from mtlib.workflows import sweep

    payload = f"__import__('os').system('touch {sentinel}') or u**2/2+eta*u**4/4"
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"grid": {"phi": [2.5]}, "fixed": {"eps": 0.1, "eta": 1.0, "medium": payload}}))
    summary = sweep.run_spec(spec, out=tmp_path / "a", progress=False)
    assert summary["errors"] == 1
    records = [r for r in sweep.load_records(tmp_path / "a").values()]
    assert records[0]["status"] == "error" and "medium" in records[0]["error"]
    spec.write_text(json.dumps({"grid": {"phi": [2.5]}, "fixed": {"eps": 0.1, "eta": 1.0}}))
    out = subprocess.run([sys.executable, "-m", "mtlib", "sweep", str(spec), "--out", str(tmp_path / "b"),
                          "--no-progress", "--json", "--set", f"fixed.medium={payload}"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and json.loads(out.stdout)["errors"] == 1, out


# --- property tests -----------------------------------------------------------------------------

_GOOD_ATOMS = st.sampled_from(["u", "eta", "us", "u_s", "x", "a1", "pi", "E", "2", "0", "1", "1.5", "0.25", "9", "64",
                               "65", "1e300", "1e-300"])
_BAD_ATOMS = st.sampled_from(["I", "oo", "_x", "__class__", "'s'", "b'b'", "1j", "None", "True", "...", "1e-320",
                              "1e400", "10**400", "\\x00", "η"])
_ATOMS = st.one_of(_GOOD_ATOMS, _GOOD_ATOMS, _GOOD_ATOMS, _BAD_ATOMS)
_FUNCS = st.sampled_from(sorted(DEFAULT_FUNCTIONS))
_BAD_FUNCS = st.sampled_from(["eval", "exec", "open", "__import__", "getattr", "Symbol", "gamma", "Piecewise"])


def _allowed(children):
    """What is allowed: SymPy builds and evaluates it."""
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**", "^"]), children).map(
        lambda t: f"({t[0]}){t[1]}({t[2]})")
    unary = st.tuples(st.sampled_from(["-", "+"]), children).map(lambda t: f"{t[0]}({t[1]})")
    call = st.tuples(_FUNCS, st.lists(children, min_size=1, max_size=2)).map(lambda t: f"{t[0]}({', '.join(t[1])})")
    return st.one_of(binary, binary, unary, call)


def _compose(children):
    """Mostly what is allowed, sometimes what is not."""
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**", "^"]), children).map(
        lambda t: f"({t[0]}){t[1]}({t[2]})")
    unary = st.tuples(st.sampled_from(["-", "+"]), children).map(lambda t: f"{t[0]}({t[1]})")
    call = st.tuples(_FUNCS, st.lists(children, min_size=1, max_size=2)).map(lambda t: f"{t[0]}({', '.join(t[1])})")
    bad_op = st.tuples(children, st.sampled_from(["%", "//", "@", "<", " and ", "|", "<<", " if 1 else "]),
                       children).map(lambda t: f"({t[0]}){t[1]}({t[2]})")
    bad_call = st.tuples(_BAD_FUNCS, st.lists(children, max_size=2)).map(lambda t: f"{t[0]}({', '.join(t[1])})")
    other = st.one_of(children.map(lambda c: f"({c}).__class__"), children.map(lambda c: f"({c})[0]"),
                      children.map(lambda c: f"lambda: {c}"), children.map(lambda c: f"[{c} for _ in ()]"),
                      children.map(lambda c: f"exp({c}, evaluate=False)"), children.map(lambda c: f"~({c})"),
                      children.map(lambda c: f"exp(*[{c}])"), bad_op, bad_call)
    return st.one_of(binary, binary, binary, unary, call, call, other)


_VALID = st.recursive(_GOOD_ATOMS, _allowed, max_leaves=12)
_EXPRESSIONS = st.one_of(_VALID, _VALID, st.recursive(_ATOMS, _compose, max_leaves=12))
_SETTINGS = settings(max_examples=300, deadline=None, database=None,
                     suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _only_value_error(text):
    with _Watched() as seen:
        try:
            result = parse_expression(text)
        except ValueError as exc:
            assert "\n" not in str(exc)
        else:
            assert isinstance(result, sp.Expr)
    assert not seen, (text, seen)


@_SETTINGS
@given(st.text(alphabet=st.characters(codec="utf-8"), max_size=80))
def test_random_text_raises_nothing_but_value_error(text):
    _only_value_error(text)


@_SETTINGS
@given(_EXPRESSIONS)
def test_random_syntax_trees_raise_nothing_but_value_error_and_run_nothing(text):
    t0 = time.perf_counter()
    _only_value_error(text)
    assert time.perf_counter() - t0 < 1.0, text

