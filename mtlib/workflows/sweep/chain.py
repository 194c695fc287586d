"""Warm-started chains: the points of one chain solved in order, in a worker, each started from its predecessor.

:func:`solve_chain` is what an executor runs: it receives plain data (method name, points, options,
the seed record), solves each point with :func:`mtlib.methods.registry.solve` and returns one record
per point. A point that cannot be solved is recorded too, with its ``error_kind``.
"""
from __future__ import annotations

import time

from .spec import warm_start
from .store import RECORD_VERSION, TRANSIENT_ERRORS


def _is_buckled(rec) -> bool:
    return bool(rec) and rec.get("status") == "ok" and rec["result"].get("info", {}).get("state") == "buckled"


def solve_chain(method: str, points: list, options: dict, seed: dict | None = None) -> list[dict]:
    """Solve ``points`` in order (each a dict with ``key`` and ``params``), warm-starting each from
    the previous one's record (the first from ``seed``, a record, when given). Returns the records.

    Runs in the worker: it receives only plain data and imports mtlib there. A point that raises is
    recorded with ``status`` "error", the exception's first line and its ``error_kind``.
    """
    from ...methods import registry

    warm = warm_start(method)
    prev = seed
    records = []
    for pt in points:
        kwargs = dict(pt["params"], **options)
        started = {}
        if warm is not None and _is_buckled(prev):
            try:
                started = warm(prev)
            except (KeyError, IndexError, TypeError, ValueError):  # a seed read from disk without the fields
                pass  # a cold start: slower, never wrong
        kwargs.update(started)
        t0 = time.perf_counter()
        rec = {"version": RECORD_VERSION, "key": pt["key"], "index": pt["index"], "method": method,
               "params": pt["params"], "options": options, "warm_start": bool(started)}
        try:
            sol = registry.solve(method=method, **kwargs)
            rec.update(status="ok", result=sol.summary())
        except Exception as exc:  # a point that cannot be solved is a result too
            rec.update(status="error", error=f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
                       error_kind="transient" if isinstance(exc, TRANSIENT_ERRORS) else "refused")
        rec["wall_time_s"] = time.perf_counter() - t0
        records.append(rec)
        prev = rec
    return records
