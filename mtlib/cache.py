"""The on-disk cache of derivations: a leaf module (it imports nothing of mtlib but ``paths``).

``disk_cached(name, inputs, compute)`` memoises a derivation in :func:`mtlib.paths.cache_dir`, keyed by a
hash of ``srepr`` of its SymPy inputs and of the deriving code, so a cold derivation is paid once per
machine (and again only when the model or the code changes). The deriving code is every ``*.py`` file of
the packages in :data:`DERIVING_PACKAGES`, found by glob and hashed with its path: a new, moved or renamed
derivation file changes every key, so a stale derivation is never trusted.

**The cache holds data, not code.** An entry is a JSON file ``<key>.json``,
``{"key", "fingerprint", "sha256", "value"}``: SymPy objects are stored as ``srepr`` strings and read back
by :func:`from_srepr`, which walks the syntax tree and builds only the SymPy classes of
:data:`SREPR_CLASSES` from literal arguments (nothing is evaluated as Python); dicts, tuples and lists
are tagged, numbers and strings are JSON's own. Names are data that ``sp.lambdify`` later prints as
code, so a Symbol's name must be a plain ASCII identifier (:func:`is_safe_name`: no keyword, no leading
``_``, at most 64 characters) and a Function's one of the derivations' own (:data:`SREPR_FUNCTIONS`);
number literals are finite and at most 1e300 (no zoo or nan), text, syntax tree and nesting are
bounded; and :func:`check_lambdify_names` checks the names again right before symbolic/kernels.py
lambdifies. An entry whose key, fingerprint or content hash does not match, or that cannot be read or
decoded (any check above failing included), is ignored and recomputed (and rewritten). Pickles of older
versions (``*.pkl``) are never read. A cache directory that cannot be made, read or written means
"compute without caching", with one warning per process. The content hash detects corruption and foreign
entries; it is no signature: whoever may write the cache directory can still store a wrong (though
never executable) value, so share it only among people you trust.

>>> import sympy as sp
>>> x = sp.Symbol("x", positive=True)
>>> value = {"f": sp.exp(-x) / 2, "pair": (sp.Rational(1, 3), "text")}
>>> decode(encode(value)) == value
True
>>> from_srepr("Symbol('x', positive=True)") == x
True
>>> from_srepr("__import__('os').system('true')")
Traceback (most recent call last):
...
ValueError: srepr text: attribute access (.system) is not allowed (only calls of the SymPy classes of SREPR_CLASSES)
"""
from __future__ import annotations

import ast
import hashlib
import json
import keyword
import math
import os
import re
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

from .paths import cache_dir

#: bump to invalidate every cached derivation (in addition to the automatic source hash)
CACHE_VERSION = "3"
#: the packages (folders of mtlib) whose code derives what is cached, and this module itself
DERIVING_PACKAGES = ("model", "symbolic")
#: a cache file larger than this (bytes) is not read: no derivation comes near it
MAX_ENTRY_BYTES = 16 * 2**20
#: the SymPy classes (and functions) an entry may contain, by their srepr name
SREPR_CLASSES = ("Symbol", "Integer", "Rational", "Float", "Add", "Mul", "Pow", "exp", "log", "Abs", "sign",
                 "cosh", "sinh", "tanh", "cos", "sin", "besseli", "besselk", "Min", "Max", "Piecewise",
                 "ExprCondPair", "Equality", "Unequality", "StrictLessThan", "LessThan", "StrictGreaterThan",
                 "GreaterThan", "And", "Or", "Not", "Tuple", "Dict", "Derivative", "Function")
#: the SymPy constants an entry may contain, by their srepr name (no undefined ``nan`` or ``zoo``)
SREPR_CONSTANTS = ("pi", "E", "I", "oo", "true", "false")
#: the undefined functions (``Function('A')``) the derivations' values contain: a Function of any other name is
#: refused (SymPy's own functions are stored by class, as the names of SREPR_CLASSES)
SREPR_FUNCTIONS = ("A", "B", "V", "W")
#: the longest name a Symbol or Function may have
MAX_NAME_LENGTH = 64
#: the largest srepr text (characters), syntax tree (nodes) and nesting (of calls; of tagged JSON data) read back:
#: the derivations' largest are about 2,000 characters, 600 nodes, 10 levels of calls and 3 of data
MAX_SREPR_CHARS, MAX_SREPR_NODES, MAX_SREPR_DEPTH, MAX_DATA_DEPTH = 2**20, 200_000, 200, 32
#: the largest magnitude of a number literal read back (integers, a rational's parts, floats)
MAX_NUMBER = 10**300
#: the cache files of this module (and the pickles of older versions, which clear_cache removes)
_ENTRY_NAME = re.compile(r"^[A-Za-z0-9_]+-[0-9a-f]{24}\.(json|pkl)$")
_WARNED = False


def source_fingerprint(root: Path | None = None) -> str:
    """Hash of the deriving code under ``root`` (default: this package): every ``*.py`` of
    :data:`DERIVING_PACKAGES` with its relative path, and this file. Editing, adding, moving or renaming
    any of them changes it (stale results are worse than slow)."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    h = hashlib.sha256(CACHE_VERSION.encode())
    files = sorted(p for pkg in DERIVING_PACKAGES for p in (root / pkg).rglob("*.py")) + [root / "cache.py"]
    for path in files:
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() if path.exists() else b"")
    return h.hexdigest()[:16]


@lru_cache(maxsize=1)
def _source_fingerprint() -> str:
    return source_fingerprint()


def cache_key(name: str, inputs) -> str:
    """The cache key of derivation ``name`` applied to ``inputs`` (SymPy objects, strings, numbers).

    >>> import sympy as sp
    >>> cache_key("demo", (sp.Symbol("x"),)) == cache_key("demo", (sp.Symbol("x"),))
    True
    >>> cache_key("demo", (sp.Symbol("x"),)) == cache_key("demo", (sp.Symbol("y"),))
    False
    """
    import sympy as sp

    h = hashlib.sha256()
    h.update(name.encode())
    h.update(_source_fingerprint().encode())
    h.update(sp.srepr(inputs).encode())
    return f"{name}-{h.hexdigest()[:24]}"


# --- the format: JSON, SymPy objects as srepr strings ----------------------------------------------

def encode(value):
    """``value`` (SymPy objects, dicts, tuples, lists, strings, numbers, None) as JSON-ready data.

    Raises TypeError for anything else (such a value is not cached).
    """
    import sympy as sp

    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else {"float": repr(value)}
    if isinstance(value, sp.Basic):
        return {"sympy": sp.srepr(value)}
    if isinstance(value, dict):
        return {"dict": [[encode(k), encode(v)] for k, v in value.items()]}
    if isinstance(value, (tuple, list)):
        return {type(value).__name__: [encode(v) for v in value]}
    raise TypeError(f"a {type(value).__name__} cannot be stored in the derivation cache")


def decode(data, _depth: int = 0):
    """The value :func:`encode` stored as ``data`` (raises ValueError for anything it did not write)."""
    if _depth > MAX_DATA_DEPTH:
        raise ValueError(f"cache data nested deeper than {MAX_DATA_DEPTH} levels is not an encoded value")
    if data is None or isinstance(data, (bool, int, float, str)):
        return data
    if not (isinstance(data, dict) and len(data) == 1):
        raise ValueError(f"cache data {str(data)[:60]!r} is not an encoded value")
    (tag, item), = data.items()
    if tag == "sympy" and isinstance(item, str):
        return from_srepr(item)
    if tag == "float" and item in ("inf", "-inf", "nan"):
        return float(item)
    if tag in ("tuple", "list") and isinstance(item, list):
        items = [decode(v, _depth + 1) for v in item]
        return tuple(items) if tag == "tuple" else items
    if tag == "dict" and isinstance(item, list) and all(isinstance(p, list) and len(p) == 2 for p in item):
        return {decode(k, _depth + 1): decode(v, _depth + 1) for k, v in item}
    raise ValueError(f"cache data with tag {tag!r} is not an encoded value")


@lru_cache(maxsize=1)
def _srepr_names() -> dict:
    import sympy as sp
    from sympy.functions.elementary.piecewise import ExprCondPair

    return dict({n: getattr(sp, n) for n in SREPR_CLASSES + SREPR_CONSTANTS if n != "ExprCondPair"},
                ExprCondPair=ExprCondPair)


def from_srepr(text: str):
    """The SymPy object written by ``sp.srepr`` as ``text``, rebuilt without evaluating any Python.

    Only the names of :data:`SREPR_CLASSES` and :data:`SREPR_CONSTANTS` are known, called with literal
    arguments (numbers, strings where SymPy takes a name) and the keyword arguments srepr writes (a
    symbol's assumptions, a float's precision); anything else raises ValueError. A Symbol's name must be
    a plain identifier (:func:`is_safe_name`: ``sp.lambdify`` prints names verbatim as code), a Function's
    one of :data:`SREPR_FUNCTIONS`; numbers are finite and at most :data:`MAX_NUMBER` in magnitude, and
    the text, its syntax tree and its nesting are bounded (:data:`MAX_SREPR_CHARS` and the like).

    >>> from_srepr('Symbol("print(1) or x")')
    Traceback (most recent call last):
    ...
    ValueError: srepr text: the Symbol name 'print(1) or x' is not a plain identifier
    """
    import sympy as sp

    if not isinstance(text, str) or len(text) > MAX_SREPR_CHARS:
        raise ValueError(f"srepr text is not a string of at most {MAX_SREPR_CHARS} characters")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        raise ValueError(f"srepr text is not an expression ({type(exc).__name__})") from None
    if sum(1 for _ in ast.walk(tree)) > MAX_SREPR_NODES:
        raise ValueError(f"srepr text has more than {MAX_SREPR_NODES} syntax nodes")
    try:
        value = _srepr_node(tree.body, _srepr_names())
        if value.has(sp.zoo, sp.nan):  # 1/0 or 0*oo built from finite parts: no derivation stores it
            raise ValueError("srepr text: the value is undefined (it contains zoo or nan)")
        return value
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001  (SymPy refusing the arguments it was given: the text is not srepr's)
        raise ValueError(f"srepr text cannot be built ({type(exc).__name__})") from None


def _srepr_node(node, names, depth=0):
    if depth > MAX_SREPR_DEPTH:
        raise ValueError(f"srepr text: calls nested deeper than {MAX_SREPR_DEPTH} levels")
    if isinstance(node, ast.Name) and node.id in SREPR_CONSTANTS:
        return names[node.id]
    if not isinstance(node, ast.Call):
        raise ValueError(f"srepr text: {type(node).__name__} is not allowed (only calls of SymPy classes)")
    func = node.func
    if isinstance(func, ast.Call) and isinstance(func.func, ast.Name) and func.func.id == "Function":
        # Function('A')(X): an undefined function applied
        if node.keywords:
            raise ValueError("srepr text: an undefined function is applied with keyword arguments")
        return _srepr_node(func, names, depth + 1)(*[_srepr_node(a, names, depth + 1) for a in node.args])
    if not (isinstance(func, ast.Name) and func.id in SREPR_CLASSES):
        what = (f"a call of {func.id}" if isinstance(func, ast.Name) else
                f"attribute access (.{func.attr})" if isinstance(func, ast.Attribute) else type(func).__name__)
        raise ValueError(f"srepr text: {what} is not allowed (only calls of the SymPy classes of SREPR_CLASSES)")
    if func.id in ("Symbol", "Function", "Integer", "Rational", "Float"):
        return _srepr_atom(func.id, node, names)
    if node.keywords:
        raise ValueError(f"srepr text: {func.id} takes no keyword arguments here")
    args = [_srepr_node(a, names, depth + 1) for a in node.args]
    if func.id == "Pow":
        _check_power(*args)
    return names[func.id](*args)


def _srepr_atom(name, node, names):
    """Symbol('x', real=True), Function('A'), Integer(2), Rational(1, 2), Float('0.5', precision=53)."""
    from sympy.core.assumptions import _assume_defined

    args = [_literal(a) for a in node.args]
    kwargs = {k.arg: _literal(k.value) for k in node.keywords}
    if name in ("Symbol", "Function"):
        ok = (len(args) == 1 and isinstance(args[0], str)
              and all(k in _assume_defined and isinstance(v, bool) for k, v in kwargs.items()))
        if ok and not is_safe_name(args[0]):
            raise ValueError(f"srepr text: the {name} name {args[0][:80]!r} is not a plain identifier")
        if ok and name == "Function" and args[0] not in SREPR_FUNCTIONS:
            raise ValueError(f"srepr text: Function({args[0]!r}) is none of the derivations' functions "
                             f"{', '.join(SREPR_FUNCTIONS)} (SREPR_FUNCTIONS)")
    elif name == "Float":
        ok = (len(args) == 1 and isinstance(args[0], str) and len(args[0]) <= 400 and set(kwargs) <= {"precision"}
              and all(isinstance(v, int) and 1 <= v <= 10_000 for v in kwargs.values()))
    else:
        ok = 1 <= len(args) <= 2 and not kwargs and all(isinstance(a, int) and not isinstance(a, bool) for a in args)
    if not ok:
        raise ValueError(f"srepr text: {name} with these arguments is not what srepr writes")
    value = names[name](*args, **kwargs)
    if name == "Float" and not (value.is_finite and abs(value) <= MAX_NUMBER):
        raise ValueError(f"srepr text: Float({args[0][:40]!r}) is not a finite number of magnitude <= 1e300")
    return value


def _literal(node):
    """A number, string or bool literal (a negative number is a unary minus of one)."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        val = _literal(node.operand)
        if isinstance(val, int) and not isinstance(val, bool):
            return -val
    elif isinstance(node, ast.Constant) and isinstance(node.value, (int, str)):
        if isinstance(node.value, int) and abs(node.value) > MAX_NUMBER:
            raise ValueError("srepr text: an integer literal is larger than 1e300")
        return node.value
    raise ValueError("srepr text: an argument is not a literal number or string")


def is_safe_name(name) -> bool:
    """``name`` is a plain name: an ASCII Python identifier (no look-alike letters), no keyword, not beginning
    with ``_`` (no dunders), at most :data:`MAX_NAME_LENGTH` characters. ``sp.lambdify`` prints the names of
    symbols and functions verbatim into the Python it runs: a plain name is all such text may be.

    >>> [is_safe_name(n) for n in ("eta", "u_s", "Lambda", "lambda", "__class__", "\\u0435ta", "a b", "x" * 65)]
    [True, True, True, False, False, False, False, False]
    """
    return (isinstance(name, str) and 0 < len(name) <= MAX_NAME_LENGTH and name.isascii() and name.isidentifier()
            and not keyword.iskeyword(name) and not name.startswith("_"))


def check_lambdify_names(*objects) -> None:
    """Raise ValueError unless ``objects`` (SymPy objects, or lists, tuples and dicts of them) are safe to hand to
    ``sp.lambdify``: every symbol has a plain name (:func:`is_safe_name`; a Dummy is printed by number) and no
    undefined function is applied (it would be printed as a call of a bare name, looked up among Python's
    builtins). Called right before each ``lambdify`` of an expression that came from the cache or from text.

    >>> import sympy as sp
    >>> check_lambdify_names([sp.exp(-sp.Symbol("x"))], (sp.Symbol("x"),))
    >>> check_lambdify_names(sp.Symbol("open") + sp.Function("open")(1))
    Traceback (most recent call last):
    ...
    ValueError: cannot lambdify: the undefined function open(1) would be called by its bare name
    """
    import sympy as sp
    from sympy.core.function import AppliedUndef

    pending = list(objects)
    while pending:
        obj = pending.pop()
        if isinstance(obj, dict):
            pending.extend(obj.keys())
            pending.extend(obj.values())
        elif isinstance(obj, (list, tuple)):
            pending.extend(obj)
        elif hasattr(obj, "atoms"):  # sp.Basic, and SymPy's matrices
            for f in obj.atoms(AppliedUndef):
                raise ValueError(f"cannot lambdify: the undefined function {str(f)[:80]} would be called by its "
                                 "bare name")
            for s in obj.atoms(sp.Symbol):
                if not isinstance(s, sp.Dummy) and not is_safe_name(s.name):
                    raise ValueError(f"cannot lambdify: the symbol name {s.name[:80]!r} is not a plain identifier")


def _check_power(base, exp) -> None:
    """Refuse a power of two numbers that SymPy would evaluate to a huge number (e.g. 9**387420489)."""
    if base.is_Number and exp.is_Rational and (abs(exp.p) > 64 or exp.q > 64):
        raise ValueError(f"srepr text: the power of numbers {base}**{exp} is too large to evaluate")


def _same(a, b) -> bool:
    """``a`` and ``b`` are the same value: the same types throughout and equal (NaN equal to NaN)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(k, kb) and _same(a[k], b[kb]) for k, kb in zip(a, b))
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


# --- the files -----------------------------------------------------------------------------------

def _digest(encoded) -> str:
    blob = json.dumps(encoded, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()


def _warn_once(message: str) -> None:
    global _WARNED
    if not _WARNED:
        _WARNED = True
        warnings.warn(message, RuntimeWarning, stacklevel=3)


_MISSING = object()


def _read(path: Path, key: str):
    """The value stored in ``path`` for ``key``, or _MISSING (absent, unreadable, corrupt or foreign)."""
    try:
        if not path.is_file() or path.stat().st_size > MAX_ENTRY_BYTES:
            return _MISSING
        entry = json.loads(path.read_text(encoding="utf-8"))
        if not (isinstance(entry, dict) and set(entry) == {"key", "fingerprint", "sha256", "value"}
                and entry["key"] == key and entry["fingerprint"] == _source_fingerprint()
                and entry["sha256"] == _digest(entry["value"])):
            return _MISSING
        return decode(entry["value"])
    except Exception:  # noqa: BLE001  (whatever is wrong with an entry means: recompute, never trust)
        return _MISSING


def _write(directory: Path, key: str, value) -> None:
    """Store ``value`` as ``directory/<key>.json`` atomically; a value that does not round-trip exactly
    is not stored, an unwritable directory is warned about once."""
    try:
        encoded = encode(value)
        exact = _same(decode(encoded), value)
    except Exception:  # noqa: BLE001  (a value that cannot be stored and read back is not cached)
        exact = False
    if not exact:
        warnings.warn(f"derivation {key} is not cached: its value cannot be stored exactly as data", RuntimeWarning)
        return
    text = json.dumps({"key": key, "fingerprint": _source_fingerprint(), "sha256": _digest(encoded),
                       "value": encoded}, allow_nan=False)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, directory / f"{key}.json")
        tmp = None
    except OSError as exc:
        _warn_once(f"the derivation cache {directory} cannot be written ({exc.strerror or exc}): "
                   "computing without caching")
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def disk_cached(name: str, inputs, compute):
    """``compute()``, memoised in ``cache_dir()/<key>.json``; the key hashes ``srepr(inputs)``.

    A corrupt, foreign or unreadable entry is recomputed (and rewritten), never trusted; a cache directory
    that cannot be made or written means computing without caching (one warning per process). Files are
    written atomically so notebooks and tests running at the same time never read half a file. Set
    ``MTLIB_NO_CACHE=1`` to bypass the cache (e.g. to time a cold derivation).
    """
    if os.environ.get("MTLIB_NO_CACHE"):
        return compute()
    key = cache_key(name, inputs)
    try:
        directory = cache_dir()
    except OSError as exc:
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        _warn_once(f"the derivation cache{where} cannot be made ({exc.strerror or exc}): computing without caching")
        return compute()
    value = _read(directory / f"{key}.json", key)
    if value is _MISSING:
        value = compute()
        _write(directory, key, value)
    return value


def clear_cache() -> int:
    """Delete every cached derivation (and older versions' pickles); return how many files were removed."""
    try:
        paths = [p for p in cache_dir().iterdir() if _ENTRY_NAME.match(p.name)]
    except OSError:
        return 0
    n = 0
    for path in paths:
        try:
            path.unlink()
            n += 1
        except OSError:
            pass
    return n
