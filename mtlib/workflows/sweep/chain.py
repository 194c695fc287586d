"""Warm-started chains: the points of one chain solved in order, in a worker, each started from its predecessor.

:func:`solve_chain` is what an executor runs: it receives plain data (method name, points, options,
the seed record), solves the points with the warm-started loop (:func:`mtlib.workflows.warm.solve_warm`) and
returns one record per point. A point that cannot be solved is recorded too, with its ``error_kind``.
"""
from __future__ import annotations

import time

from .store import RECORD_VERSION, TRANSIENT_ERRORS


def _is_buckled(rec) -> bool:
    return bool(rec) and rec.get("status") == "ok" and rec["result"].get("info", {}).get("state") == "buckled"


def solve_chain(method: str, points: list, options: dict, seed: dict | None = None) -> list[dict]:
    """Solve ``points`` in order, each warm-started from its predecessor (:func:`mtlib.workflows.warm.solve_warm`).

    Runs in the worker: it receives only plain data and imports mtlib there.

    Parameters
    ----------
    method : str
        A registered method.
    points : list of dict
        Each with ``key``, ``index`` and ``params`` (the point's keywords of :func:`mtlib.solve`).
    options : dict
        The method's options, for every point.
    seed : dict, optional
        A record the first point starts from (the last of the previous chunk of the chain).

    Returns
    -------
    list of dict
        One record a point. A point that raises is recorded with ``status`` "error", the exception's first line and
        its ``error_kind``; the next point then starts cold.
    """
    from ..warm import solve_warm

    steps = solve_warm(method, [pt["params"] for pt in points], seed=seed["result"]["info"] if _is_buckled(seed)
                       else None, errors=(Exception,), **options)  # a point that cannot be solved is a result too
    records = []
    for pt in points:
        t0 = time.perf_counter()
        step = next(steps)
        rec = {"version": RECORD_VERSION, "key": pt["key"], "index": pt["index"], "method": method,
               "params": pt["params"], "options": options, "warm_start": step.warm}
        exc = step.error
        if exc is None:
            try:
                rec.update(status="ok", result=step.solution.summary())
            except Exception as err:  # a result that cannot be recorded is an error too
                exc = err
        if exc is not None:
            rec.update(status="error", error=f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
                       error_kind="transient" if isinstance(exc, TRANSIENT_ERRORS) else "refused")
        rec["wall_time_s"] = time.perf_counter() - t0
        records.append(rec)
    return records
