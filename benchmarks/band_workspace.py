"""The Newton band of a large grid: where it is assembled and whether its storage is reused (methods/full/banded.py).

On a grid of 10⁶ points (ε = 1e-4, L = 3371.6, a given spacing: the long_rods case) the band has 13 rows of 2·10⁶
entries (200 MB). Three ways of building it, each in a fresh process, inside the whole solve (which allocates and
frees many other large arrays between two Newton matrices: in a loop of matrices alone, fresh arrays cost nothing
more, because the kernel hands the freed pages straight back):

- ``workspace``: rows written in C order, copied into LAPACK's column order, both arrays the thread's workspace (mtlib);
- ``fresh``: the same, with new arrays for every matrix;
- ``lapack order``: rows written straight into a new array in LAPACK's column order.

Two solves a process, ``--repeat`` processes a way, alternated; the second solve is timed (the first fills the caches and the workspace): the whole solve, and the
assembly of the Newton matrices (``newton_system``) of the grids of more than 2·10⁵ intervals, summed.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/band_workspace.py [--write]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

VARIANTS = ("workspace", "fresh", "lapack order")


def _measure(variant: str) -> dict:
    import numpy as np

    from mtlib.methods.full import banded, discretisation
    from mtlib.methods.full.solve import solve_full
    from mtlib.model import Params

    if variant != "workspace":
        discretisation.WORKSPACE_MIN = banded.WORKSPACE_MIN = 10**12  # every matrix a new array
    if variant == "lapack order":
        discretisation.band_storage = lambda rows, ntot: np.zeros((rows, ntot), order="F")
        discretisation.lapack_order = lambda ab: ab
    spent = []
    system = discretisation.Discretisation.newton_system

    def timed_system(d, y, shift=0.0):
        t0 = time.perf_counter()
        try:
            return system(d, y, shift)
        finally:
            if d.N > 200_000:
                spent.append(time.perf_counter() - t0)

    discretisation.Discretisation.newton_system = timed_system
    out = {}
    for run in ("first", "second"):
        spent.clear()
        t0 = time.perf_counter()
        solve_full(Params(phi=2.5, eps=1e-4, eta=1.0), tol=1e-4, spacing=3371.6e-6, time_limit=600.0)
        out[run] = {"solve": time.perf_counter() - t0, "assembly": sum(spent), "matrices": len(spent)}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    ap.add_argument("--variant", choices=VARIANTS, help=argparse.SUPPRESS)  # one measurement, in this process
    args = ap.parse_args()
    if args.variant:
        print(json.dumps(_measure(args.variant)))
        return
    from common import report

    lines = ["## The Newton band of a large grid (`benchmarks/band_workspace.py`)", "",
             f"10⁶ points (ε = 1e-4, L = 3371.6, tol 1e-4, a given spacing): each way in {args.repeat} fresh processes, "
             "alternated, one BLAS thread; medians (s) of the second of two solves, of the assembly of its Newton "
             "matrices on the grids of more than 2·10⁵ intervals (summed), and of the first solve.", "",
             "| band | solve | assembly | matrices | first solve | its assembly |", "|---|---|---|---|---|---|"]
    runs = {v: [] for v in VARIANTS}
    for _ in range(args.repeat):
        for variant in VARIANTS:
            out = subprocess.run([sys.executable, __file__, "--variant", variant], capture_output=True, text=True,
                                 check=True)
            runs[variant].append(json.loads(out.stdout.strip().splitlines()[-1]))
    for variant, ms in runs.items():
        med = {(k, f): statistics.median(m[k][f] for m in ms) for k in ("first", "second") for f in ("solve", "assembly")}
        lines.append(f"| {variant} | {med['second', 'solve']:.2f} | {med['second', 'assembly']:.2f} | "
                     f"{ms[0]['second']['matrices']} | {med['first', 'solve']:.2f} | {med['first', 'assembly']:.2f} |")
        print(lines[-1], flush=True)
    report(lines, args.write)


if __name__ == "__main__":
    main()
