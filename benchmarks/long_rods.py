"""Weak coupling (long rods): the time of one solve and the Newton steps on each grid, ε = 1e-3, 1e-4, 1e-5; and a
grid of a million points (ε = 1e-4 at a given spacing of L/1e6).

Issue 12 asks ε = 1e-5 < 4 s and 10⁶ points < 3 s. Each case is solved ``--repeat`` times in one process (the first, which fills the
caches, is dropped); the table gives the median wall time, the grid, the steps of each minimisation in the order the
pipeline runs them (start, level 0 on large grids, reported, doubled domain ...), and the error estimate.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/long_rods.py [--write]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import mtlib  # noqa: E402

from common import report  # noqa: E402

#: (ε, spacing): the scene's own spacing, or the million-point grid of ε = 1e-4 (L = 3371.6)
CASES = [(1e-3, None), (1e-4, None), (1e-5, None), (1e-4, 3371.6e-6)]


def _solve(eps, spacing=None):
    t0 = time.perf_counter()
    extra = {} if spacing is None else dict(spacing=spacing, time_limit=600.0)
    s = mtlib.solve(phi=2.5, eps=eps, eta=1.0, tol=1e-4, **extra)
    return time.perf_counter() - t0, s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=4)
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    lines = ["## Weak coupling: long rods (`benchmarks/long_rods.py`)", "",
             f"φ = 2.5, η = 1, tol 1e-4, default method; median of {args.repeat - 1} solves after a first that fills "
             "the caches; one BLAS thread.", "",
             "| ε | spacing | time (s) | points | length | Newton steps per grid (intervals: steps) | est. max\\|u\\| (rel.) |",
             "|---|---|---|---|---|---|---|"]
    for eps, spacing in CASES:
        times = []
        for k in range(args.repeat):
            t, s = _solve(eps, spacing)
            if k:
                times.append(t)
        steps = [(n, i) for n, _, i in s.info["minimisations"]]
        row = (f"| {eps:g} | {'scene' if spacing is None else f'{spacing:.3g}'} | {statistics.median(times):.2f} | "
               f"{s.grid_points} | {s.domain_length:.0f} | "
               f"{', '.join(f'{n}: {i}' for n, i in steps)} | {s.error_estimate['amplitude'] / s.amplitude:.1e} |")
        print(row, flush=True)
        lines.append(row)
    report(lines, args.write)


if __name__ == "__main__":
    main()
