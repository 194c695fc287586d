"""The ``mtlib sweep`` command: a JSON spec file run as a sweep, its records and a results.csv on disk.

:func:`run_spec` reads the spec file (bounded in size, strict about its shape), applies ``--set``
overrides (:func:`parse_override`), names the output directory after the spec (inside
results/sweeps/ unless given), runs the sweep and writes the table of its records beside them.
"""
from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

from ...io import write_csv
from .driver import run
from .spec import MAX_POINTS, NAME_PATTERN, SweepSpec
from .store import error_kind
from .tables import table


def parse_override(text: str) -> tuple[str, object]:
    """``KEY=JSON`` (a spec key, or ``fixed.NAME`` / ``grid.NAME`` / ``options.NAME``) -> (key, value).

    >>> parse_override("fixed.phi=3.0"), parse_override("method=asymptotic")
    (('fixed.phi', 3.0), ('method', 'asymptotic'))
    """
    if "=" not in text:
        raise ValueError(f"override {text!r} must look like KEY=VALUE, e.g. fixed.phi=3.0 or method=asymptotic")
    key, raw = text.split("=", 1)
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw  # a bare word, e.g. method=asymptotic
    return key.strip(), value


def run_spec(path, *, out=None, workers=None, scheduler=None, progress=True, overrides=(),
             retry_errors=False) -> dict:
    """Run the JSON spec file ``path`` (the ``mtlib sweep`` command) and write results.csv beside the records.

    Parameters
    ----------
    path : path
        The spec: ``{"grid": {axis: values}, "fixed": {...}, "method": ..., "options": {...}, ...}``;
        without a ``name``, the file's stem (characters outside :data:`NAME_PATTERN` as "_").
    out : path, optional
        The records' directory (default ``results/sweeps/<spec name>``).
    workers, scheduler, progress, retry_errors
        As for :func:`run`.
    overrides : sequence of str
        ``KEY=JSON`` entries replacing entries of the spec (``mtlib sweep --set``).

    Returns
    -------
    dict
        A JSON-ready summary: name, points, computed, resumed, errors and transient_errors (counts),
        out and table (paths), wall_time_s.
    """
    path = Path(path)
    data = _read_spec_file(path)
    data.setdefault("name", _name_from(path.stem))
    for text in overrides:
        key, value = parse_override(text)
        section, _, sub = key.partition(".")
        if sub:
            data.setdefault(section, {})
            if not isinstance(data[section], dict):
                raise ValueError(f"override {text!r}: spec entry {section!r} is not a mapping")
            data[section][sub] = value
        else:
            data[key] = value
    spec_workers = data.get("workers", 1)
    spec = SweepSpec.from_dict(data)
    out = Path(out) if out else _default_out(spec.name)
    t0 = time.perf_counter()
    records = run(spec, out, workers=workers or spec_workers, scheduler=scheduler, progress=progress,
                  retry_errors=retry_errors)
    wall = time.perf_counter() - t0
    rows = table(records)
    csv_path = out / "results.csv"
    write_csv(rows, csv_path)
    return {"name": spec.name, "points": len(records), "computed": sum(not r["resumed"] for r in records),
            "resumed": sum(r["resumed"] for r in records), "errors": sum(r["status"] != "ok" for r in records),
            "transient_errors": sum(error_kind(r) == "transient" for r in records),
            "out": str(out), "table": str(csv_path), "wall_time_s": wall}


#: the largest spec file read (a spec of MAX_POINTS values is ~2 MB)
MAX_SPEC_BYTES = 16 * 2**20


def _read_spec_file(path: Path) -> dict:
    """The JSON object in ``path``; a one-line ValueError if it cannot be read, is too large or is not one."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"sweep spec {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:  # a NUL in the path
        raise ValueError(f"sweep spec {str(path)!r} cannot be read: {exc}") from None
    if len(raw) > MAX_SPEC_BYTES:
        raise ValueError(f"sweep spec {str(path)!r} is larger than {MAX_SPEC_BYTES // 2**20} MB; a sweep of "
                         f"at most {MAX_POINTS} points needs far less (use linspace/geomspace axes)")
    try:
        data = json.loads(raw)
    except RecursionError:
        raise ValueError(f"sweep spec {str(path)!r} is nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, bad UTF-8, an integer of more than 4300 digits
        raise ValueError(f"sweep spec {str(path)!r} is not valid JSON: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ValueError(f"sweep spec {str(path)!r} must be a JSON object")
    return data


def _name_from(stem: str) -> str:
    """A valid sweep name made from a file's stem: other characters as "_", at most 100, "sweep" if none.

    >>> _name_from("my sweep (v2)"), _name_from("..."), _name_from("eta-scan.v1")
    ('my_sweep__v2_', 'sweep', 'eta-scan.v1')
    """
    name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip("._-")[:100]
    return name if NAME_PATTERN.fullmatch(name) else "sweep"


def _default_out(name: str) -> Path:
    """results/sweeps/<name>; a ValueError if that would lie outside results/sweeps/ (``name`` is
    checked against :data:`NAME_PATTERN` already: this is the second lock)."""
    from ...paths import output_dir

    root = os.path.abspath(output_dir("results") / "sweeps")
    out = os.path.abspath(os.path.join(root, name))
    if os.path.dirname(out) != root:
        raise ValueError(f"sweep name={name!r} would write outside {root}; give a plain name")
    return Path(out)
