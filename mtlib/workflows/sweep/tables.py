"""Sweep records as a table: one flat row per point (parameters, status, result fields) for a CSV file."""
from __future__ import annotations

import math

from .store import error_kind

#: the result fields a sweep table holds for each point
TABLE_FIELDS = ("amplitude", "envelope_prefactor", "decay_length", "wavenumber", "energy", "converged", "wall_time_s")


def table(records: list[dict], fields=TABLE_FIELDS) -> list[dict]:
    """Flat rows (parameters, status, result fields) for :func:`mtlib.paths.save_table`."""
    rows = []
    for rec in records:
        row = dict(rec["params"], method=rec["method"], status=rec["status"])
        res = rec.get("result") or {}
        for f in fields:
            row[f] = res.get(f, math.nan)
        if rec["status"] != "ok":
            row["error"] = rec.get("error", "")
            row["error_kind"] = error_kind(rec)
        rows.append(row)
    return rows
