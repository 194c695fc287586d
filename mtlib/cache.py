"""The on-disk cache of derivations: a leaf module (it imports nothing of mtlib but ``paths``).

``disk_cached(name, inputs, compute)`` memoises a derivation in :func:`mtlib.paths.cache_dir`, keyed by a
hash of ``srepr`` of its SymPy inputs and of the deriving code, so a cold derivation is paid once per
machine (and again only when the model or the code changes). The deriving code is every ``*.py`` file of
the packages in :data:`DERIVING_PACKAGES`, found by glob and hashed with its path: a new, moved or renamed
derivation file changes every key, so a stale derivation is never trusted.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from functools import lru_cache
from pathlib import Path

from .paths import cache_dir

#: bump to invalidate every cached derivation (in addition to the automatic source hash)
CACHE_VERSION = "2"
#: the packages (folders of mtlib) whose code derives what is cached, and this module itself
DERIVING_PACKAGES = ("model", "symbolic")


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


def disk_cached(name: str, inputs, compute):
    """``compute()``, memoised in ``cache_dir()/<key>.pkl``; the key hashes ``srepr(inputs)``.

    A corrupt or unreadable cache file is recomputed (and rewritten), never trusted. Files are
    written atomically so notebooks and tests running at the same time never read half a file.
    Set ``MTLIB_NO_CACHE=1`` to bypass the cache (e.g. to time a cold derivation).
    """
    if os.environ.get("MTLIB_NO_CACHE"):
        return compute()
    path = cache_dir() / f"{cache_key(name, inputs)}.pkl"
    if path.exists():
        try:
            with open(path, "rb") as fh:
                return pickle.load(fh)
        except Exception:  # noqa: BLE001  (any unpickling problem means: recompute)
            pass
    value = compute()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".pkl")
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except Exception:  # noqa: BLE001  (unpicklable or unwritable: the value is still good, just not cached)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return value


def clear_cache() -> int:
    """Delete every cached derivation; return how many files were removed."""
    n = 0
    for path in cache_dir().glob("*.pkl"):
        path.unlink(missing_ok=True)
        n += 1
    return n


