"""Where the time of one full-numerics solve goes: its stages and the parts of a Newton step, timed inside the solve.

Two cases: Fig 1 (ε = 0.1, η = 1, φ = 2.5) at tol 0.1, the cheapest solve of the solve_bvp comparison's a = 1e-4 row,
and the long_rods case of 10⁶ points (ε = 1e-4 at a given spacing of L/10⁶). The functions of each stage are wrapped
with timers for the run (nested stages are counted in their own line and in the enclosing one: Lanczos inside the
minimisations, the Newton matrix and LAPACK's banded LU inside the factorisation; LAPACK's banded solves, wherever they
are called, in a line of their own). Fig 1: ``--repeat`` solves with the per-scene caches
cleared before each, as in bvp_comparison.py; 10⁶ points: the second of two solves. Totals are per solve; the step
parts are per call.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/solve_stages.py [--write]
"""
from __future__ import annotations

import argparse
import collections
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from scipy.linalg import lapack  # noqa: E402

import mtlib  # noqa: E402
from mtlib.methods import newton  # noqa: E402
from mtlib.methods.full import (codegen, discretisation, estimate, minimise, options, scene, sequencing,  # noqa: E402
                                solve, verdict)

from common import report  # noqa: E402

#: (label, where it is looked up (modules or a class), attribute): what is timed; a function imported into several
#: modules is wrapped in each of them
STAGES = [
    ("minimisations (Newton, with the start's Lanczos)", (options,), "newton_minimise"),
    ("  Newton steps", (newton,), "_iteration"),
    ("    Newton step (factorisation + banded solve)", (minimise.NewtonProblem,), "newton_step"),
    ("    factorisation (Newton matrix + LU)", (discretisation.Discretisation,), "factor"),
    ("      Newton matrix", (discretisation.Discretisation,), "newton_system"),
    ("      banded LU (LAPACK dgbtrf)", (lapack,), "dgbtrf"),
    ("    energy (trial point)", (discretisation.Discretisation,), "energy"),
    ("    energy and gradient", (discretisation.Discretisation,), "energy_and_gradient"),
    ("  Lanczos (start grid)", (minimise,), "smallest_eigenvalue"),
    ("banded solves (LAPACK dgbtrs: Newton's, Lanczos's, the stability check's)", (lapack,), "dgbtrs"),
    ("profile analyses", (estimate,), "_quantities"),
    ("moving profiles between grids", (estimate, sequencing, verdict), "resample"),
    ("extending profiles to other grids", (estimate, sequencing), "extend"),
    ("stability on the reported grid", (solve,), "stability"),
    ("onset load", (solve,), "cached_onset"),
    ("extrapolation", (estimate,), "_extrapolate"),
]


def _instrument():
    """Wrap every stage with a timer; returns (totals, counts, undo)."""
    totals, counts, undo = collections.defaultdict(float), collections.Counter(), []
    for label, owners, name in STAGES:
        original = getattr(owners[0], name)

        def timed(*a, _f=original, _label=label, **k):
            t = time.perf_counter()
            try:
                return _f(*a, **k)
            finally:
                totals[_label] += time.perf_counter() - t
                counts[_label] += 1

        for owner in owners:
            undo.append((owner, name, getattr(owner, name)))
            setattr(owner, name, timed)
    return totals, counts, undo


def _fig1():
    scene._onset_of.cache_clear()
    codegen.build_kernels.cache_clear()
    return mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=0.1)


def _million():
    return mtlib.solve(phi=2.5, eps=1e-4, eta=1.0, tol=1e-4, spacing=3371.6e-6, time_limit=600.0)


def _measure(call, repeat):
    call()  # caches, imports
    totals, counts, undo = _instrument()
    try:
        t0 = time.perf_counter()
        for _ in range(repeat):
            s = call()
        wall = (time.perf_counter() - t0) / repeat
    finally:
        for owner, name, original in undo:
            setattr(owner, name, original)
    return s, wall, {k: v / repeat for k, v in totals.items()}, {k: counts[k] / repeat for k in counts}, totals, counts


def _table(title, unit, scale, result):
    s, wall, per_solve, calls, totals, counts = result
    steps = sum(k for _, _, k in s.info["minimisations"])
    lines = [f"**{title}**: {wall * scale:.3g} {unit} a solve (timers included), {len(s.info['minimisations'])} "
             f"minimisations, {steps} Newton steps; grids (intervals: steps): "
             + ", ".join(f"{n}: {k}" for n, _, k in s.info["minimisations"]), "",
             f"| stage | {unit} a solve | calls a solve | per call ({'µs' if unit == 'ms' else 'ms'}) |",
             "|---|---|---|---|"]
    per_call = 1e6 if unit == "ms" else 1e3
    for label, _, _ in STAGES:
        if label in per_solve:
            lines.append(f"| {label} | {per_solve[label] * scale:.3g} | {calls[label]:.3g} | "
                         f"{totals[label] / counts[label] * per_call:.3g} |")
    kernels = sum(per_solve.get(label, 0.0) for label in KERNELS)
    lines += ["", f"Without the kernels of the Newton steps (the Newton matrix, the energies, the gradients: "
                  f"{kernels * scale:.3g} {unit}), a solve would still take {(wall - kernels) * scale:.3g} {unit}, "
                  f"{(wall - kernels) / wall:.2f} of its time: what a compiled energy, gradient and matrix alone "
                  "could not remove."]
    return lines + [""]


#: the stages that compiled kernels of the energy, its gradient and the Newton matrix would replace
KERNELS = ("      Newton matrix", "    energy (trial point)", "    energy and gradient")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=40, help="Fig 1 solves timed")
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    lines = ["## Where a solve's time goes (`benchmarks/solve_stages.py`)", "",
             "Stages timed inside the solve (nested stages count in their own line and in the enclosing one); one "
             "BLAS thread. See the script's docstring.", ""]
    lines += _table(f"Fig 1 at tol 0.1 (mean of {args.repeat} solves, per-scene caches cleared)", "ms", 1e3,
                    _measure(_fig1, args.repeat))
    lines += _table("10⁶ points (ε = 1e-4, a given spacing; the second of two solves)", "s", 1.0, _measure(_million, 1))
    report(lines, args.write)


if __name__ == "__main__":
    main()
