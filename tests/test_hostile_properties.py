"""Property tests of the hostile-input contracts (issue 28, item 8), on inputs Hypothesis draws rather than on the ones a
probe happened to try:

- a cache entry is data: whatever name a well-formed entry gives a symbol or a function, the decoder returns only plain
  names (or refuses), and a poisoned entry (its sha256 recomputed) is re-derived, never returned and never run;
- nested media up to and past the parser's limits finish within their time budget, as a result or a one-line refusal;
- magnitudes across the whole allowed range obey the quartic model's exact scaling u → u/√η, E → E/η at fixed ε/η,
  within the solves' own error estimates.

`make test` draws the same inputs every run (the "ci" profile of tests/conftest.py); `make fuzz` draws new ones.
"""
from __future__ import annotations

import json
import math
import time
import uuid

import pytest
import sympy as sp
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import mtlib
from mtlib import cache
from mtlib.model import Params
from mtlib.model import expression as E

def _fast(max_examples: int):
    return settings(max_examples=max_examples, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# --- cache entries with arbitrary names ----------------------------------------------------------------------------

#: fragments a hostile name is made of: code, look-alikes, punctuation, keywords, and plain letters
_NAME_PARTS = st.sampled_from(["x", "eta", "A", "V", "W", "B", "_", "__", "class", "lambda", "None", "(", ")", ".",
                               " ", "\n", "'", '"', ",", "and 0", "or sign", "__import__('os')", ".system('true')",
                               "\u0435", "\u0661", "1", "é", "$", ";", "\\", "*", "exec", "open"])
_NAMES = st.one_of(st.text(max_size=70), st.lists(_NAME_PARTS, max_size=8).map("".join))


def _names_in(expr) -> set:
    names = {s.name for s in expr.atoms(sp.Symbol)}
    names |= {type(f).__name__ for f in expr.atoms(sp.core.function.AppliedUndef)}
    return names


@_fast(300)
@given(name=_NAMES, kind=st.sampled_from(["Symbol", "Function"]))
@example(name="(__import__('os').system('true') and 0)", kind="Symbol")
@example(name="(__import__('os').system('true') and 0) or sign", kind="Function")
def test_a_decoded_name_is_a_plain_name_or_the_entry_is_refused(name, kind):
    term = f"Symbol({name!r})" if kind == "Symbol" else f"Function({name!r})(Symbol('x'))"
    try:
        expr = cache.from_srepr(f"Add(Symbol('x'), {term})")
    except ValueError as exc:
        assert "\n" not in str(exc)
        return
    names = _names_in(expr)
    assert all(cache.is_safe_name(n) for n in names), names
    if kind == "Function":
        assert name in cache.SREPR_FUNCTIONS
    # what the decoder lets through is safe to lambdify: checked, printed as a name, never run as code
    try:
        cache.check_lambdify_names((sp.Symbol("x"),), expr)
    except ValueError as exc:
        assert "cannot lambdify" in str(exc)
        return
    f = sp.lambdify((sp.Symbol("x"),), expr, modules="math")
    try:
        f(0.5)
    except (NameError, TypeError):
        pass  # a free name that is not an argument is looked up (a builtin or nothing), never called


@pytest.fixture(scope="module")
def cache_root(tmp_path_factory):
    return tmp_path_factory.mktemp("hostile-cache")


@_fast(60)
@given(name=_NAMES, kind=st.sampled_from(["Symbol", "Function"]))
def test_a_poisoned_entry_is_rederived_never_returned_and_never_run(name, kind, cache_root, monkeypatch):
    directory = cache_root / uuid.uuid4().hex  # a fresh directory each example (a replay must not find the last one's)
    sentinel = directory / "MARK"
    monkeypatch.setenv("MTLIB_CACHE_DIR", str(directory))
    monkeypatch.delenv("MTLIB_NO_CACHE", raising=False)
    value = {"Lambda": sp.sqrt(12 * sp.Symbol("eta", positive=True)), "pair": (sp.Symbol("x") + 1, "a")}
    calls = []

    def compute():
        calls.append(1)
        return value

    cache.disk_cached("t", (sp.Symbol("u") ** 2,), compute)
    [path] = sorted(directory.glob("*.json"))
    entry = json.loads(path.read_text())
    code = name.replace("touch", "") + f" or __import__('os').system('touch {sentinel}')"
    term = f"Symbol({code!r})" if kind == "Symbol" else f"Function({code!r})(Integer(0))"
    entry["value"] = {"dict": [[k, {"sympy": f"Add({term}, {v['sympy']})"} if "sympy" in v else v]
                               for k, v in entry["value"]["dict"]]}
    entry["sha256"] = cache._digest(entry["value"])
    path.write_text(json.dumps(entry))
    got = cache.disk_cached("t", (sp.Symbol("u") ** 2,), compute)
    assert cache._same(got, value) and len(calls) == 2  # refused as stale, re-derived
    assert not sentinel.exists()


# --- nested media up to and past the parser's limits ---------------------------------------------------------------

_CHAIN_FUNCTIONS = st.sampled_from(["sin", "tanh", "sinh", "cosh", "exp", "log", "sqrt", "Abs", "atan", "cos"])


def _medium(chain, power, outer):
    expr = "u"
    for f in chain:
        expr = f"{f}({expr})"
    return f"u**2/2 + u**4/4 + {outer}*({expr})**{power}"


# the budget's alarm may land in Hypothesis's own gc callback, where Python ignores (and reports) it; the alarm fires
# again 50 ms later in the SymPy step (mtlib.model.expression.time_budget), which is what this test checks
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@_fast(25)
@given(chain=st.lists(_CHAIN_FUNCTIONS, min_size=1, max_size=E.MAX_CALL_DEPTH + 2),
       power=st.sampled_from(["2", "3", "4", "6", "1/2", "2.0000000001"]), outer=st.sampled_from(["1", "1/10", "a"]))
@example(chain=["tanh", "sinh"] * 3, power="2", outer="1")
@example(chain=["sin"] * E.MAX_CALL_DEPTH, power="2", outer="1")
@pytest.mark.slow
def test_a_nested_medium_is_described_or_refused_within_its_budget(chain, power, outer, monkeypatch):
    monkeypatch.setattr(E, "STEP_SECONDS", 0.3)  # each SymPy step a user's medium drives: 0.3 s here, 10 s by default
    monkeypatch.setenv("MTLIB_NO_CACHE", "1")
    medium = _medium(chain, power, outer)
    t0 = time.perf_counter()
    try:
        params = Params(phi=2.5, eps=0.1, eta=1.0, medium=medium, medium_params={"a": 0.5} if outer == "a" else {})
        out = mtlib.describe(params)
    except ValueError as exc:
        assert "\n" not in str(exc).strip() and str(exc), medium
    else:
        assert out["kind"] in ("stiffening", "softening", "linear to O(u^12)"), (medium, out["kind"])
    # a guard against a hang (a few budgeted steps of 0.3 s each and the parse), not a timing
    assert time.perf_counter() - t0 < 20.0, medium


# --- magnitudes across the allowed range -----------------------------------------------------------------------------

_RATIO, _TOL = 0.1, 1e-4


@pytest.fixture(scope="module")
def unit_solutions():
    return {phi: mtlib.solve(phi=phi, eps=_RATIO, eta=1.0, tol=_TOL) for phi in (2.3, 2.5, 2.9)}


@_fast(12)
@given(phi=st.sampled_from([2.3, 2.5, 2.9]), log_eta=st.floats(min_value=-89.0, max_value=89.0))
def test_any_magnitude_obeys_the_exact_scaling_within_the_estimates(phi, log_eta, unit_solutions):
    eta = 10.0**log_eta
    sol = mtlib.solve(phi=phi, eps=_RATIO * eta, eta=eta, tol=_TOL)
    ref = unit_solutions[phi]
    assert sol.converged, sol.message
    r = math.sqrt(eta)
    err, err1 = sol.error_estimate, ref.error_estimate
    assert abs(sol.amplitude * r - ref.amplitude) <= err["amplitude"] * r + err1["amplitude"]
    assert abs(sol.energy * eta - ref.energy) <= err["energy"] * eta + err1["energy"]
    assert sol.decay_length == pytest.approx(ref.decay_length, abs=err["decay_length"] + err1["decay_length"])
    assert err["energy"] * eta <= _TOL * abs(ref.energy) * (1 + 1e-9)
