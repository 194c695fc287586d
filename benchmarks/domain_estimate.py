"""The domain part of the full numerics' error estimate against the domain error it estimates.

Two measurements behind ``solve._domain_part`` and ``DOMAIN_SAFETY``:

1. **The oscillation.** At φ = 3.7, ε = 0.02, η = 50 (tol 1e-2: the scene's rod and the reported spacing), the decay
   length on rods of L … L + λ/2 (steps of λ/16), each against a rod three times longer on the same grid, in the same
   fit window: the far end's reflection reaches the fit window's crests with the phase 2qL.
2. **The estimate against the actual domain error**, for ten parameter sets: the actual error is the change of the
   reported fields when the scene's rod is made three times longer on the reported grid (the solve's own pipeline,
   without refinement, in the solve's fit window); the estimate's domain part is ``info["levels"]["domain_error"]``;
   the single-length change it replaced is |Q_2L − Q_L| on the coarsest grid (``levels["doubled_domain"]`` against
   ``levels["domain_base"]``). Each is relative to the field; ratios > 1 are under-estimates. Where the actual change
   is far below tol (1e-9 and less), it is the round-off of the minimisers, not a domain error.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/domain_estimate.py [--write]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from mtlib.methods.full.solve import DOMAIN_SAFETY, solve_full  # noqa: E402
from mtlib.model import Params  # noqa: E402

from common import report  # noqa: E402

OSCILLATION = (3.7, 0.02, 50.0, 1e-2)
CASES = [(3.7, 0.02, 50.0, 1e-2), (3.7, 0.02, 50.0, 1e-3), (2.5, 0.1, 1.0, 1e-2), (2.5, 0.1, 1.0, 1e-4),
         (2.5, 0.01, 1.0, 1e-2), (2.5, 0.01, 1.0, 1e-4), (2.05, 0.1, 1.0, 1e-3), (3.0, 0.003, 3.0, 1e-2),
         (2.3, 0.05, 20.0, 1e-3), (2.08, 0.001, 0.8, 1e-2), (4.0, 0.01, 1.0, 1e-3)]
FIELDS = ("decay_length", "amplitude", "energy")


def _scene_rod(p, tol):
    s = solve_full(p, tol=tol)
    return s, s.domain_length, s.domain_length / (s.grid_points - 1), s.info["fit_window"]


def _on(p, tol, length, h, window):
    return solve_full(p, tol=tol, length=length, spacing=h, refine=False, fit_window=window)


def oscillation_rows():
    phi, eps, eta, tol = OSCILLATION
    p = Params(phi=phi, eps=eps, eta=eta)
    s, L, h, window = _scene_rod(p, tol)
    far = _on(p, tol, 3 * L, h, window)
    lam = 2 * math.pi / s.wavenumber
    rows = [f"### The decay length's domain error against the rod's length (φ = {phi}, ε = {eps}, η = {eta}, "
            f"tol {tol:g}: L = {L:.1f}, h = {h:.3f}, λ = {lam:.3f})", "",
            "| L − L₀ | rel. error of the decay length (against 3L₀) |", "|---|---|"]
    for k in range(9):
        near = _on(p, tol, L + k * lam / 16, h, window)
        rows.append(f"| {k}λ/16 | {(near.decay_length - far.decay_length) / far.decay_length:+.2e} |")
    return rows


def case_rows():
    rows = ["### The domain part against the actual domain error", "",
            "| φ | ε | η | tol | L | field | actual | estimate (domain part) | actual / estimate | single length | "
            "actual / single length |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    worst = {"estimate": 0.0, "single": 0.0}
    for phi, eps, eta, tol in CASES:
        p = Params(phi=phi, eps=eps, eta=eta)
        s, L, h, window = _scene_rod(p, tol)
        near, far = _on(p, tol, L, h, window), _on(p, tol, 3 * L, h, window)
        lv = s.info["levels"]
        for f in FIELDS:
            scale = abs(getattr(s, f))
            actual = abs(getattr(near, f) - getattr(far, f)) / scale
            est = lv["domain_error"][f] / scale
            single = abs(lv["doubled_domain"][f] - lv["domain_base"][f]) / scale
            r_est, r_single = actual / est if est else math.inf, actual / single if single else math.inf
            if actual > 1e-8:  # below, the minimisers' round-off
                worst["estimate"], worst["single"] = max(worst["estimate"], r_est), max(worst["single"], r_single)
            rows.append(f"| {phi} | {eps} | {eta} | {tol:g} | {L:.0f} | {f} | {actual:.1e} | {est:.1e} | {r_est:.2f} | "
                        f"{single:.1e} | {r_single:.2f} |")
    rows += ["", f"Where the actual change exceeds 1e-8: actual / estimate at most {worst['estimate']:.2f} (the domain "
                 f"part includes the factor DOMAIN_SAFETY = {DOMAIN_SAFETY:g}); actual / single-length change at most "
                 f"{worst['single']:.2f}."]
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    t0 = time.perf_counter()
    body = oscillation_rows() + [""] + case_rows()
    lines = ["## The domain part of the error estimate (`benchmarks/domain_estimate.py`)", "",
             "The actual domain error is the reported fields' change when the scene's rod is made three times longer "
             "on the reported grid; see the script's docstring. One BLAS thread; the whole run took "
             f"{time.perf_counter() - t0:.0f} s.", ""] + body
    report(lines, args.write)


if __name__ == "__main__":
    main()
