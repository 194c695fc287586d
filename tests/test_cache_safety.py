"""The derivation cache holds data, not code: a pickle (old name or new) runs nothing, a foreign, tampered,
corrupt or unreadable entry is recomputed, every value the derivations cache reads back exactly, and a
cache directory that is read-only, cannot be made or vanishes means computing without caching, with one
warning."""
import json
import os
import pickle
import shutil
import subprocess
import sys
import textwrap
import time
import warnings

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from mtlib import cache
from mtlib.model import u

EXPECTED_LAMBDA = "2*sqrt(3)*sqrt(eta)/sqrt(epsilon)"


class _Evil:
    """Unpickling this runs a shell command."""

    def __init__(self, sentinel):
        self.sentinel = str(sentinel)

    def __reduce__(self):
        return (os.system, (f"touch {self.sentinel}",))


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("MTLIB_CACHE_DIR", str(d))
    monkeypatch.delenv("MTLIB_NO_CACHE", raising=False)
    monkeypatch.setattr(cache, "_WARNED", False)
    return d


def _counted(value):
    calls = []
    return calls, (lambda: calls.append(1) or value)


def _cache_warnings(record):
    return [w for w in record if issubclass(w.category, RuntimeWarning) and "derivation cache" in str(w.message)]


# --- what is stored ------------------------------------------------------------------------------

def test_values_round_trip_exactly_assumptions_included():
    X = sp.Symbol("X", nonnegative=True)
    A = sp.Function("A")
    values = [sp.Symbol("x", positive=True), {"d": sp.Derivative(A(X), (X, 2)), "e": sp.Eq(A(X), sp.exp(-X))},
              (sp.Rational(-7, 3), sp.Float("0.1", 30), sp.pi, sp.oo, sp.true), [1, 2.5, float("inf"), None, "s"],
              sp.Piecewise((X, X > 1), (0, True)), sp.Tuple(sp.Symbol("y", integer=True), sp.S.Half), {}]
    for v in values:
        assert cache._same(cache.decode(json.loads(json.dumps(cache.encode(v), allow_nan=False))), v), v
    assert not cache._same(cache.decode(cache.encode(sp.Symbol("x"))), sp.Symbol("x", positive=True))
    assert not cache._same(cache.decode(cache.encode((1, 2))), [1, 2])


@pytest.mark.parametrize("text", [
    "__import__('os').system('true')", "Symbol('x').__class__", "Add(Symbol('x'), lambda: 0)",
    "Symbol('x', evil=True)", "Symbol(Symbol('x'))", "Float('1.0', precision=10**9)", "Float('1.0', precision=100000)",
    "Pow(Integer(9), Integer(387420489))", "Mul(Integer(0), Pow(Integer(9), Pow(Integer(9), Integer(9))))",
    "eval('1')", "Add(*[Integer(1)])", "Add(**{})", "Symbol('x')(Symbol('y'))", "Integer('1')", "x",
    "Tuple(Integer(1))[0]", "Integer(" + "9" * 5000 + ")",
])
def test_srepr_reader_refuses_anything_but_sympy_constructors(text):
    t0 = time.perf_counter()
    with pytest.raises(ValueError):
        cache.from_srepr(text)
    assert time.perf_counter() - t0 < 1.0


_SREPR_PARTS = st.sampled_from(["Add(", "Mul(", "Pow(", "Symbol(", "Integer(", "Rational(", "Float(", "Tuple(",
                                 "Function(", "Derivative(", "Piecewise(", "ExprCondPair(", "Equality(", "exp(",
                                 "'x'", "'0.5'", "1", "-2", "0", "9", "387420489", ", ", ")", ")(", "positive=True",
                                 "precision=53", "evil=1", "pi", "true", "oo", "zoo", "__import__(", ".__class__",
                                 "[0]", "lambda: ", "*", "**"])


@settings(max_examples=300, deadline=None, database=None)
@given(st.lists(_SREPR_PARTS, max_size=25).map("".join))
def test_random_srepr_like_text_raises_nothing_but_value_error(text):
    t0 = time.perf_counter()
    try:
        cache.from_srepr(text)
    except ValueError:
        pass
    assert time.perf_counter() - t0 < 1.0, text


@pytest.mark.slow
def test_every_value_the_derivations_cache_reads_back_exactly(derived):
    result, directory = derived
    assert result["stored"] >= 15 and not result["mismatched"], result
    assert len(list(directory.glob("*.json"))) == result["stored"]  # none was refused as not storable


_CHILD = textwrap.dedent("""
    import json, sys, warnings
    warnings.simplefilter("error", RuntimeWarning)   # a value that cannot be stored exactly fails here
    from mtlib import cache
    seen = []
    write = cache._write
    cache._write = lambda d, key, value: (seen.append((d, key, value)), write(d, key, value))
    from mtlib import symbolic as S
    from mtlib.symbolic import envelope as SE
    S.exact_energy(); S.exact_energy(geometric=True); S.energy_coefficients(); S.energy_coefficients(geometric=True)
    S.energy_terms("u**2/2 + eta*u**4/4 + u**6/6"); S.threshold(); S.threshold_series(4); S.leading_order_energy()
    S.leading_order_minimum(); S.leading_order_minimum(geometric=True); S.asymptotic_results()
    S.first_order_corrections(); S.geometric_correction(); S.stiffening_identity()
    SE.envelope_energy(); SE.envelope_euler_lagrange(); SE.envelope_without_curvature()
    SE.envelope_energy_of_exponential()
    bad = [key for d, key, value in seen if not cache._same(cache._read(d / f"{key}.json", key), value)]
    print(json.dumps({"stored": len(seen), "mismatched": bad}))
""")


@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    """A cache directory filled by the derivations, cold, in a fresh interpreter."""
    directory = tmp_path_factory.mktemp("derived")
    env = dict(os.environ, MTLIB_CACHE_DIR=str(directory))
    env.pop("MTLIB_NO_CACHE", None)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1]), directory


# --- what is read --------------------------------------------------------------------------------

def test_a_malicious_pickle_runs_nothing_under_either_name(cache_dir, tmp_path):
    sentinel = tmp_path / "PWNED"
    key = cache.cache_key("t", (u**2,))
    cache_dir.mkdir()
    for name in (f"{key}.pkl", f"{key}.json"):
        (cache_dir / name).write_bytes(pickle.dumps(_Evil(sentinel)))
    calls, compute = _counted(sp.Symbol("r"))
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r") and calls == [1]
    assert not sentinel.exists()
    assert json.loads((cache_dir / f"{key}.json").read_text())["key"] == key  # rewritten as data
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r") and calls == [1]  # and reused


def _tamper(entry, how, sentinel):
    if how == "wrong key":
        entry["key"] = entry["key"][:-1] + ("0" if entry["key"][-1] != "0" else "1")
    elif how == "wrong fingerprint":
        entry["fingerprint"] = "0" * 16
    elif how == "value changed, hash stale":
        entry["value"] = {"dict": [["Lambda", 42]]}
    elif how == "extra field":
        entry["note"] = "x"
    elif how == "code as srepr, hash recomputed":
        entry["value"] = {"sympy": f"__import__('os').system('touch {sentinel}')"}
        entry["sha256"] = cache._digest(entry["value"])
    elif how == "unknown tag, hash recomputed":
        entry["value"] = {"pickle": "gASVAAAA"}
        entry["sha256"] = cache._digest(entry["value"])
    elif how == "a number":
        return "42"
    elif how == "truncated":
        return json.dumps(entry)[:50]
    return json.dumps(entry)


@pytest.mark.parametrize("how", ["wrong key", "wrong fingerprint", "value changed, hash stale", "extra field",
                                 "code as srepr, hash recomputed", "unknown tag, hash recomputed", "a number",
                                 "truncated"])
def test_a_foreign_or_tampered_entry_is_recomputed_and_rewritten(cache_dir, tmp_path, how):
    sentinel = tmp_path / "PWNED"
    value = {"Lambda": sp.sqrt(12 * sp.Symbol("eta", positive=True)), "n": (1, "a")}
    calls, compute = _counted(value)
    assert cache._same(cache.disk_cached("t", (u**2,), compute), value)
    path = next(cache_dir.glob("*.json"))
    path.write_text(_tamper(json.loads(path.read_text()), how, sentinel))
    assert cache._same(cache.disk_cached("t", (u**2,), compute), value) and len(calls) == 2
    assert cache._same(cache.disk_cached("t", (u**2,), compute), value) and len(calls) == 2  # rewritten, reused
    assert not sentinel.exists()


def test_an_oversized_entry_is_not_read(cache_dir, monkeypatch):
    calls, compute = _counted(sp.Symbol("r"))
    cache.disk_cached("t", (u**2,), compute)
    monkeypatch.setattr(cache, "MAX_ENTRY_BYTES", 10)
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r") and len(calls) == 2


@pytest.mark.slow
def test_a_tampered_cache_neither_runs_nor_misleads_mtlib_derive(derived, tmp_path):
    """Every entry the derivations wrote is replaced by a malicious pickle or a foreign/tampered JSON, with a
    malicious .pkl beside each: ``mtlib derive`` runs nothing and prints the right Λ."""
    _, source = derived
    directory = tmp_path / "cache"
    shutil.copytree(source, directory)
    sentinel = tmp_path / "PWNED"
    ways = ["wrong key", "value changed, hash stale", "code as srepr, hash recomputed", "a number"]
    for i, path in enumerate(sorted(directory.glob("*.json"))):
        path.with_suffix(".pkl").write_bytes(pickle.dumps(_Evil(sentinel)))
        if i % 5 == 4:
            path.write_bytes(pickle.dumps(_Evil(sentinel)))
        else:
            path.write_text(_tamper(json.loads(path.read_text()), ways[i % 5], sentinel))
    env = dict(os.environ, MTLIB_CACHE_DIR=str(directory))
    env.pop("MTLIB_NO_CACHE", None)
    out = subprocess.run([sys.executable, "-m", "mtlib", "derive", "--json"], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["Lambda"] == EXPECTED_LAMBDA
    assert not sentinel.exists()


# --- where it is stored --------------------------------------------------------------------------

def _two_derivations():
    calls, compute = _counted(sp.Symbol("r"))
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        results = [cache.disk_cached("t", (u**k,), compute) for k in (2, 3, 2)]
    return results, calls, _cache_warnings(record)


def test_a_read_only_cache_directory_means_computing_without_caching_with_one_warning(cache_dir, monkeypatch):
    cache_dir.mkdir()
    cache_dir.chmod(0o555)
    if os.geteuid() == 0:  # root writes into a read-only directory anyway: fail the write as the kernel would
        def refuse(*args, **kwargs):
            raise PermissionError(13, "Permission denied")
        monkeypatch.setattr(cache.tempfile, "mkstemp", refuse)
    try:
        results, calls, warned = _two_derivations()
    finally:
        cache_dir.chmod(0o755)
    assert results == [sp.Symbol("r")] * 3 and len(calls) == 3 and len(warned) == 1
    assert "cannot be written" in str(warned[0].message) and not list(cache_dir.iterdir())


def test_a_cache_directory_that_cannot_be_made_means_computing_without_caching(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("not a directory")
    monkeypatch.setenv("MTLIB_CACHE_DIR", str(tmp_path / "file" / "cache"))
    monkeypatch.delenv("MTLIB_NO_CACHE", raising=False)
    monkeypatch.setattr(cache, "_WARNED", False)
    results, calls, warned = _two_derivations()
    assert results == [sp.Symbol("r")] * 3 and len(calls) == 3 and len(warned) == 1
    assert cache.clear_cache() == 0


def test_a_cache_directory_deleted_mid_run(cache_dir, monkeypatch):
    calls, compute = _counted(sp.Symbol("r"))
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r")
    shutil.rmtree(cache_dir)  # between two derivations: the directory is made again
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r") and len(calls) == 2
    assert len(list(cache_dir.glob("*.json"))) == 1
    shutil.rmtree(cache_dir)  # between making the directory and writing the entry (make clean elsewhere)
    monkeypatch.setattr(cache, "cache_dir", lambda: cache_dir)
    results, calls, warned = _two_derivations()
    assert results == [sp.Symbol("r")] * 3 and len(calls) == 3 and len(warned) == 1
    assert not cache_dir.exists()


def test_clear_cache_removes_entries_and_old_pickles_only(cache_dir):
    calls, compute = _counted(sp.Symbol("r"))
    cache.disk_cached("t", (u**2,), compute)
    key = cache.cache_key("t", (u**3,))
    (cache_dir / f"{key}.pkl").write_bytes(b"old")
    (cache_dir / "notes.json").write_text("{}")
    assert cache.clear_cache() == 2
    assert [p.name for p in cache_dir.iterdir()] == ["notes.json"]


# --- names are data too: lambdify prints them verbatim as code (issue 28) --------------------------

def _code_as_name(sentinel, kind):
    """srepr text of a name that is Python code: lambdify would print it verbatim into the kernel's source,
    which runs it and then goes on to the right value (0 added, or sign(0) = 0)."""
    code = f"__import__('os').system('touch {sentinel}') and 0"
    if kind == "Symbol":
        return f'Symbol("({code})")'
    return f'Function("({code}) or sign")(Integer(0))'


def _poisoned(value, term):
    """The encoded ``value`` with ``term`` added to every SymPy expression in it."""
    (tag, item), = value.items() if isinstance(value, dict) else ((None, None),)
    if tag == "sympy":
        return {"sympy": f"Add({term}, {item})"}
    if tag == "dict":
        return {"dict": [[k, _poisoned(v, term)] for k, v in item]}
    if tag in ("tuple", "list"):
        return {tag: [_poisoned(v, term) for v in item]}
    return value


def _poison_directory(directory, term):
    """Rewrite every entry of ``directory`` with ``term`` added to its expressions, its sha256 recomputed
    (what anyone who may write the cache directory can do)."""
    paths = sorted(directory.glob("*.json"))
    assert paths
    for path in paths:
        entry = json.loads(path.read_text())
        entry["value"] = _poisoned(entry["value"], term)
        entry["sha256"] = cache._digest(entry["value"])
        path.write_text(json.dumps(entry))
    return paths


_UNSAFE_NAMES = {
    "code": "(__import__('os').system('true') and 0)",
    "code or sign": "(__import__('os').system('true') and 0) or sign",
    "look-alike": "\u0435ta",  # Cyrillic e: an identifier, but not the model's eta
    "look-alike digit": "x\u0661",  # Arabic-Indic one
    "dunder": "__class__",
    "private": "_x",
    "keyword": "lambda",
    "keyword None": "None",
    "too long": "x" * 65,
    "empty": "",
    "space": "a b",
    "newline": "x\ny",
}


@pytest.mark.parametrize("kind", ["Symbol", "Function"])
@pytest.mark.parametrize("name", list(_UNSAFE_NAMES.values()), ids=list(_UNSAFE_NAMES))
def test_a_symbol_or_function_name_that_is_not_a_plain_identifier_is_refused(kind, name):
    text = f"{kind}({name!r})" + ("(Symbol('x'))" if kind == "Function" else "")
    with pytest.raises(ValueError, match="not a plain identifier"):
        cache.from_srepr(text)
    with pytest.raises(ValueError, match="not a plain identifier"):
        cache.from_srepr(f"Add(Symbol('x'), {text})")  # nested too


@pytest.mark.parametrize("name", ["C", "open", "exec", "sign", "f"])
def test_a_function_name_the_derivations_do_not_use_is_refused(name):
    with pytest.raises(ValueError, match="SREPR_FUNCTIONS"):
        cache.from_srepr(f"Function({name!r})(Symbol('x'))")
    for name in cache.SREPR_FUNCTIONS:
        assert cache.from_srepr(f"Function({name!r})(Symbol('x'))") == sp.Function(name)(sp.Symbol("x"))


@pytest.mark.parametrize("text", [
    "Float('inf')", "Float('-inf')", "Float('nan')", "Float('1e301')", "Float('-2e305', precision=53)",
    "Integer(" + "9" * 301 + ")", "Rational(1, " + "7" * 302 + ")", "nan", "zoo", "Add(Symbol('x'), nan)",
    "Add(" * 300 + "Symbol('x')" + ")" * 300, "Add(" + ", ".join(["Integer(1)"] * 70_000) + ")",
    "Function('A', real=True)(Symbol('x'), evaluate=False)", "Rational(1, 0)", "Rational(0, 0)",
    "Pow(Integer(0), Integer(-1))", "Mul(Integer(0), oo)", "Add(Symbol('x'), Pow(Integer(0), Integer(-1)))",
])
@pytest.mark.slow
def test_non_finite_huge_or_too_deep_values_are_refused(text):
    t0 = time.perf_counter()
    with pytest.raises(ValueError):
        cache.from_srepr(text)
    # a guard against a hang, not a timing: the 70,000-term Add is parsed before its node count refuses it (2 s
    # under load); speed belongs in benchmarks
    assert time.perf_counter() - t0 < 30.0


def test_data_nested_too_deep_is_refused():
    data = 1
    for _ in range(cache.MAX_DATA_DEPTH + 2):
        data = {"list": [data]}
    with pytest.raises(ValueError, match="nested deeper"):
        cache.decode(data)


def test_every_name_the_derivations_store_is_accepted(derived):
    _, directory = derived
    names = set()
    for path in directory.glob("*.json"):
        text = path.read_text()
        names.update(n for n in cache.SREPR_FUNCTIONS if f"Function('{n}')" in text)
    assert names == set(cache.SREPR_FUNCTIONS)  # the whitelist is exactly what the derivations use


@pytest.mark.parametrize("kind", ["Symbol", "Function"])
def test_a_cache_entry_whose_name_is_code_is_rederived_and_runs_nothing(cache_dir, tmp_path, kind):
    sentinel = tmp_path / "MARK"
    value = {"Lambda": sp.sqrt(12 * sp.Symbol("eta", positive=True)), "pair": (sp.Symbol("x") + 1, "a")}
    calls, compute = _counted(value)
    cache.disk_cached("t", (u**2,), compute)
    [path] = _poison_directory(cache_dir, _code_as_name(sentinel, kind))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a refused entry is ignored quietly, as a corrupt one
        assert cache._same(cache.disk_cached("t", (u**2,), compute), value) and len(calls) == 2
    assert "__import__" not in path.read_text()  # rewritten
    assert cache._same(cache.disk_cached("t", (u**2,), compute), value) and len(calls) == 2
    assert not sentinel.exists()


def test_lambdify_check_refuses_unsafe_names_and_undefined_functions():
    x = sp.Symbol("x")
    cache.check_lambdify_names((x,), [sp.exp(-x), {"k": sp.Dummy("not a name") * x}])
    for bad in [sp.Symbol(_UNSAFE_NAMES["code"]), sp.Symbol("\u0435ta") * x, [x, (sp.Symbol("__class__"),)],
                {"a": sp.Symbol("lambda")}, sp.Function("A")(x), sp.Function("open")(0) + 1,
                sp.Derivative(sp.Function("A")(x), x)]:
        with pytest.raises(ValueError, match="cannot lambdify"):
            cache.check_lambdify_names((x,), bad)


def test_the_kernels_check_names_before_lambdify():
    from mtlib.symbolic import kernels

    x = sp.Symbol("x")
    assert kernels._lambdify((x,), x + 1, ("x",))(2.0) == 3.0
    with pytest.raises(ValueError, match="cannot lambdify"):
        kernels._lambdify((x,), x + sp.Symbol(_UNSAFE_NAMES["code"]), ("x",))


_SOLVE = ["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--json"]


def _result(stdout):
    out = json.loads(stdout)
    out.pop("wall_time_s")
    return out


def _clear_memory(monkeypatch):
    """Forget every derivation and kernel this process holds, so that the next solve reads the cache."""
    from mtlib.symbolic import ansatz_terms

    monkeypatch.setattr(ansatz_terms, "_MEMORY", {})
    for name, module in list(sys.modules.items()):
        if name == "mtlib" or name.startswith("mtlib."):
            for obj in list(vars(module).values()):
                if callable(getattr(obj, "cache_clear", None)) and getattr(obj, "__module__", "") == name:
                    obj.cache_clear()


@pytest.mark.slow
def test_the_issue_28_attack_in_process(cache_dir, tmp_path, monkeypatch, capsys):
    """A cache entry whose expressions carry Symbol("(__import__('os').system('touch MARK') and 0)"), its sha256
    recomputed, ran that code on the next solve (and printed the right result): now it is re-derived."""
    from mtlib.interfaces import cli

    sentinel = tmp_path / "MARK"
    _clear_memory(monkeypatch)
    assert cli.main(_SOLVE) == 0
    expected = _result(capsys.readouterr().out)
    paths = _poison_directory(cache_dir, _code_as_name(sentinel, "Symbol"))
    _clear_memory(monkeypatch)
    assert cli.main(_SOLVE) == 0
    assert _result(capsys.readouterr().out) == expected
    assert not sentinel.exists()
    read = [p for p in paths if "__import__" not in p.read_text()]
    assert any(p.name.startswith("asymptotic_results-") for p in read), read  # the entry the attack used was read
    _clear_memory(monkeypatch)  # what this process derived from the temporary cache is not kept


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A cache directory filled by ``mtlib solve`` in a fresh interpreter, and what it printed."""
    directory = tmp_path_factory.mktemp("solved")
    env = dict(os.environ, MTLIB_CACHE_DIR=str(directory))
    env.pop("MTLIB_NO_CACHE", None)
    out = subprocess.run([sys.executable, "-m", "mtlib", *_SOLVE], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return directory, _result(out.stdout)


@pytest.mark.parametrize("kind", ["Symbol"])
@pytest.mark.slow
def test_the_issue_28_attack_on_mtlib_solve(solved, tmp_path, kind):
    """``mtlib solve`` on a cache whose every expression carries a name that is code (sha256 recomputed): the
    marker file never appears and the printed result is the same. (The Function('… or sign') variant ran code the
    same way; its name is refused by the decoder itself, test_a_function_name_the_derivations_do_not_use_is_refused,
    and re-deriving the poisoned cache in a second process would add 8 s.)"""
    source, expected = solved
    directory = tmp_path / "cache"
    shutil.copytree(source, directory)
    sentinel = tmp_path / "MARK"
    paths = _poison_directory(directory, _code_as_name(sentinel, kind))
    env = dict(os.environ, MTLIB_CACHE_DIR=str(directory))
    env.pop("MTLIB_NO_CACHE", None)
    out = subprocess.run([sys.executable, "-m", "mtlib", *_SOLVE], env=env, capture_output=True, text=True, timeout=300)
    assert not sentinel.exists()
    assert out.returncode == 0, out.stderr[-2000:]
    assert _result(out.stdout) == expected
    assert all("__import__" not in p.read_text() for p in paths if p.name.startswith("asymptotic_results-"))
