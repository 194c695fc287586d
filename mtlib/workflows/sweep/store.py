"""The record store of a sweep: one JSON record per point in the output directory, written atomically.

A record is ``<key>.json``, keyed by :func:`point_key` (a hash of the point's method, parameters and
options), beside ``spec.json`` (what was asked for). :func:`load_records` reads back every complete
record and skips, with a warning, anything else found there (foreign files, FIFOs, oversized or
malformed JSON) without being stopped by it. :func:`error_kind` tells a failed point that is solved
again on resume ("transient") from one that is kept ("refused").
"""
from __future__ import annotations

import builtins
import hashlib
import json
import os
import stat
import warnings
from pathlib import Path

from ...io import write_atomic
from .spec import SweepSpec, short

#: the failures of the environment, not of the point: solved again when the sweep resumes
TRANSIENT_ERRORS = (OSError, MemoryError)  # OSError covers PermissionError, TimeoutError, ConnectionError
RECORD_VERSION = 1


def point_key(method: str, params: dict, options: dict) -> str:
    """A stable name for one point: hash of method, parameters and options (order-free).

    >>> point_key("variational", {"phi": 2.5, "eps": 0.01}, {}) == point_key("variational",
    ...                                                                {"eps": 0.01, "phi": 2.5}, {})
    True
    """
    blob = json.dumps({"method": method, "params": params, "options": options}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def write_record(out: Path, record: dict) -> Path:
    """Write ``record`` as out/<key>.json atomically: a reader sees the old file or the new one, never half."""
    out = Path(out)
    return write_atomic(out / f"{record['key']}.json", json.dumps(record), prefix=f".{record['key']}.", fsync=True)


#: the largest record file read back: a record is 1-4 kB (measured: variational 1.2 kB, newton 3.8 kB), so
#: anything larger in the output directory is no record of a sweep and is skipped unread
MAX_RECORD_BYTES = 4 * 2**20


def load_records(out) -> dict:
    """key -> record for every complete record in ``out``.

    The directory may hold anything: temporary files are not looked at, and a ``*.json`` that is no
    record is skipped with a one-line :class:`RuntimeWarning` naming it and why — one that is not a
    regular file (a FIFO, a device, a directory, a symlink to anything but a regular file: never
    opened), one larger than :data:`MAX_RECORD_BYTES` (never read), one that is not UTF-8, not JSON
    (nested too deeply included) or not shaped like a record (:func:`_record_problem`).
    """
    out = Path(out)
    records = {}
    if not out.is_dir():
        return records
    for path in sorted(out.glob("*.json")):
        if path.name == "spec.json":
            continue
        rec, why = _read_record(path)
        if why is not None:
            warnings.warn(f"sweep: skipped {str(path)!r}: {why}", RuntimeWarning, stacklevel=2)
            continue
        records[rec["key"]] = rec
    return records


def _read_record(path: Path) -> tuple[dict | None, str | None]:
    """(the record in ``path``, None) or (None, why it is not one). Opens only a regular file (a symlink is
    followed only to one), reads at most :data:`MAX_RECORD_BYTES` + 1 bytes, never blocks."""
    try:
        st = os.stat(path)  # no open: a FIFO or a device is looked at, never opened
        if not stat.S_ISREG(st.st_mode):
            return None, "not a regular file"
        if st.st_size > MAX_RECORD_BYTES:
            return None, f"larger than {MAX_RECORD_BYTES // 2**20} MB (a record is a few kB)"
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as fh:
            now = os.fstat(fh.fileno())  # the file opened is the one looked at (not swapped in between)
            if not stat.S_ISREG(now.st_mode) or (now.st_dev, now.st_ino) != (st.st_dev, st.st_ino):
                return None, "replaced while being read"
            raw = fh.read(MAX_RECORD_BYTES + 1)
    except OSError as exc:
        return None, f"cannot be read: {exc.strerror or exc}"
    if len(raw) > MAX_RECORD_BYTES:
        return None, f"larger than {MAX_RECORD_BYTES // 2**20} MB (a record is a few kB)"
    try:
        rec = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return None, "not UTF-8 text"
    except RecursionError:
        return None, "nested too deeply to be a record"
    except ValueError as exc:  # JSONDecodeError, an integer of more than 4300 digits
        return None, f"not valid JSON ({str(exc).splitlines()[0][:80]})"
    problem = _record_problem(rec)
    return (None, problem) if problem else (rec, None)


def _record_problem(rec) -> str | None:
    """Why ``rec`` (parsed JSON) is not a sweep record of this version, or None: the fields and types the
    sweep reads back (resuming, warm starts, tables) are checked here, so a foreign file cannot stop it.

    >>> _record_problem({"version": 1, "key": [1, 2]})
    "field 'key' is not a string"
    """
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not a record (an object)"
    if rec.get("version") != RECORD_VERSION:
        return f"not a record of version {RECORD_VERSION} (version={short(rec.get('version'))})"
    for name, kind, label in (("key", str, "a string"), ("method", str, "a string"), ("params", dict, "an object")):
        if name not in rec:
            return f"no field {name!r}"
        if not isinstance(rec[name], kind):
            return f"field {name!r} is not {label}"
    if not isinstance(rec.get("index"), int) or isinstance(rec.get("index"), bool):
        return "field 'index' is missing or not an integer"
    if rec.get("status") not in ("ok", "error"):
        return f"field 'status' is {short(rec.get('status'))}, not 'ok' or 'error'"
    if not isinstance(rec.get("options", {}), dict):
        return "field 'options' is not an object"
    result = rec.get("result")
    if rec["status"] == "ok" and not isinstance(result, dict):
        return "a solved record without a 'result' object"
    if result is not None and not isinstance(result, dict):
        return "field 'result' is not an object"
    if isinstance(result, dict) and not isinstance(result.get("info", {}), dict):
        return "field 'result.info' is not an object"
    return None


def error_kind(rec: dict) -> str | None:
    """None for a solved record; for a failed one "transient" (the environment failed: solved again on
    resume) or "refused" (the point fails the same way each time: kept). Records written before the
    field existed are classified by the exception class their ``error`` starts with.

    >>> error_kind({"status": "error", "error": "PermissionError: [Errno 13] ..."}), error_kind({"status": "ok"})
    ('transient', None)
    """
    if rec.get("status") == "ok":
        return None
    if rec.get("error_kind") in ("transient", "refused"):
        return rec["error_kind"]
    name = str(rec.get("error", "")).partition(":")[0].strip()
    cls = getattr(builtins, name, None)
    transient = (isinstance(cls, type) and issubclass(cls, TRANSIENT_ERRORS)) or name.endswith("MemoryError")
    return "transient" if transient else "refused"  # numpy's _ArrayMemoryError is no builtin


def output_directory(out) -> Path:
    """``out`` as a writable directory, created if need be; a ValueError saying why it cannot be."""
    out = Path(out)
    try:
        is_file = out.exists() and not out.is_dir()
        if not is_file:
            out.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ValueError(f"sweep output directory {str(out)!r} cannot be created: {reason}") from None
    if is_file:
        raise ValueError(f"sweep output {str(out)!r} is an existing file; give a directory for the records")
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"sweep output directory {str(out)!r} is not writable")
    return out


def write_spec(out: Path, spec: SweepSpec) -> None:
    """spec.json beside the records: what was asked for (atomic, like the records)."""
    write_atomic(out / "spec.json", json.dumps(spec.to_dict(), indent=1, default=str), prefix=".spec.")
