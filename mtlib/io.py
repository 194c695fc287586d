"""Writing files: strict JSON (NaN and infinities as null), atomic writes and CSV tables.

Strict JSON (RFC 8259) has no NaN and no Infinity: :func:`strict` replaces every non-finite float
by None, :func:`dumps_strict` serialises the result. :func:`write_atomic` writes a file so that a
reader sees the old file or the new one, never half of it. :func:`write_csv` writes flat dicts as a
CSV table. A leaf module: it imports nothing of mtlib.

>>> dumps_strict({"beta": float("inf"), "eta": 1.0, "errors": [float("nan"), 2.0]})
'{"beta": null, "eta": 1.0, "errors": [null, 2.0]}'
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path


def strict(value):
    """``value`` with every NaN and infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    return value


def dumps_strict(data) -> str:
    """``data`` as strict JSON: NaN and infinities as null."""
    return json.dumps(strict(data), allow_nan=False)


def write_atomic(path, text: str, *, prefix: str | None = None, suffix: str = ".tmp", fsync: bool = False,
                 encoding: str | None = None) -> Path:
    """Write ``text`` to ``path`` atomically; return the path.

    The text goes to a temporary file in the same directory (named ``prefix``...``suffix``), with
    ``fsync`` flushed to disk, and ``os.replace`` then puts it in place: a reader sees the old file
    or the new one, never half. On any failure the temporary file is removed and the error raised.
    ``encoding`` is that of :func:`open` (None: the locale's).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=suffix)
    try:
        with os.fdopen(fd, "w", encoding=encoding) as fh:
            fh.write(text)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())  # the data is on disk before the rename makes it visible
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_csv(rows: list[dict], path, fieldnames=None) -> Path:
    """Write flat dicts as the CSV table ``path``; return the path.

    The columns are ``fieldnames``, by default every key of the rows in order of first appearance (a
    row without a key leaves its cell empty).
    """
    import csv

    fields = list(dict.fromkeys(k for r in rows for k in r)) if fieldnames is None else fieldnames
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)
