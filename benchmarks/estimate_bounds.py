"""How far each reduced method's error estimate is from its actual error (against the full numerics at tol 1e-6):
actual / estimate per field, the largest over the fields and the cases. Values <= 1 mean the estimate bounds the error.

    python benchmarks/estimate_bounds.py [--write]     # ~1 min; --write records the table in RESULTS.md
"""
from __future__ import annotations

import sys
import warnings

import mtlib
from common import write_section  # benchmarks/common.py (the script's folder is on sys.path)

FIELDS = ("energy", "amplitude", "decay_length", "wavenumber")
MEDIA = {"quartic": {"eta": 1.0}, "u**2/2+eta*u**4/4+u**6/6": {"eta": 0.1}, "exponential": {"eta": 1.0},
         "u**2/2+u**6/6": {}}
METHODS = ("envelope", "variational", "asymptotic")


def ratios():
    rows = []
    for eps in (0.01, 0.1):
        for phi in (2.05, 2.2, 2.5, 3.0, 4.0):
            for medium, kw in MEDIA.items():
                ref = mtlib.solve(phi=phi, eps=eps, medium=medium, tol=1e-6, **kw)
                for m in METHODS:
                    try:
                        s = mtlib.solve(phi=phi, eps=eps, medium=medium, method=m, tol=1e-3, **kw)
                    except ValueError:
                        continue
                    r = {f: abs(getattr(s, f) - getattr(ref, f)) / s.error_estimate[f] for f in FIELDS
                         if s.error_estimate[f] == s.error_estimate[f]}  # NaN: not estimated (a straight answer)
                    rows.append(dict(eps=eps, phi=phi, medium=medium, method=m, **r))
    return rows


def table(rows) -> str:
    lines = ["| method | cases | largest actual / estimate: " + " | ".join(FIELDS) + " |",
             "|---|---|" + "---|" * len(FIELDS)]
    for m in METHODS:
        sel = [r for r in rows if r["method"] == m]
        worst = [max((r[f] for r in sel if f in r), default=float("nan")) for f in FIELDS]
        lines.append(f"| {m} | {len(sel)} | " + " | ".join(f"{w:.2f}" for w in worst) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    warnings.simplefilter("ignore")
    rows = ratios()
    text = ("Each reduced method (tol 1e-3) against newton at tol 1e-6, for ε = 0.01, 0.1; φ = 2.05, 2.2, 2.5, 3, 4; "
            "the quartic, quartic + sextic (η = 0.1), exponential and sextic media, where the method answers. "
            "A value <= 1 means the method's error_estimate bounds its actual error in every case.\n\n" + table(rows))
    print(text)
    if "--write" in sys.argv:
        write_section("## Error estimates of the reduced methods (`benchmarks/estimate_bounds.py`)\n\n" + text)
