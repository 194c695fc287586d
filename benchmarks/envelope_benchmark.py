"""Envelope model vs full numerics (newton) vs variational: error against converged full numerics, and wall time.

For η = 1 and ε = 0.1, 0.01, 0.001, at φ = 2.5 (the brief's load) and φ = 2.05 (near threshold, where
the envelope model's O(φ − 2) truncation is small). The reference is ``method="newton"`` at
``tol=REFERENCE_TOL``; the timed runs use each method's default ``tol`` (1e-4) and, for the envelope,
also ``tol=1e-2`` (its model error is ~1e-2 anyway, so a finer envelope grid buys nothing).
Times: median of ``--repeat`` warm runs (kernels lambdified and derivations cached first).

    .venv/bin/python benchmarks/envelope_benchmark.py [--repeat 5] [--write]

``--write`` replaces the "Envelope model" section of benchmarks/RESULTS.md (and nothing else).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys

import mtlib
from common import timed, write_section

REFERENCE_TOL = 1e-6
FIELDS = ("amplitude", "decay_length", "energy")
RUNS = (("newton", 1e-4), ("variational", 1e-4), ("envelope", 1e-4), ("envelope", 1e-2))
SECTION = "## Envelope model"


def run(repeat: int):
    for m, tol in RUNS:  # warm the caches (lambdify, derivations) outside the timings
        mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method=m, tol=tol)
    rows = []
    for phi in (2.5, 2.05):
        for eps in (0.1, 0.01, 0.001):
            kw = dict(phi=phi, eps=eps, eta=1.0)
            ref = mtlib.solve(method="newton", tol=REFERENCE_TOL, **kw)
            out = {}
            for m, tol in RUNS:
                try:
                    r, t = timed(m, tol, repeat, **kw)
                except ValueError as exc:  # e.g. the ansatz minimiser failing near threshold
                    out[(m, tol)] = {"error": " ".join(str(exc).split(":")[0].split())}
                    continue
                est = max(r.error_estimate[k] / abs(getattr(r, k)) for k in FIELDS)
                out[(m, tol)] = dict(time=t, points=r.grid_points, converged=r.converged, estimate=est,
                                     **{k: abs(getattr(r, k) - getattr(ref, k)) / abs(getattr(ref, k)) for k in FIELDS})
            rows.append((kw, ref, out))
            print(kw, {f"{m}@{tol:g}": {k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in o.items()}
                       for (m, tol), o in out.items()}, flush=True)
    return rows


def table(rows) -> str:
    lines = ["| φ | ε | method (tol) | rel. err amplitude | rel. err decay length | rel. err energy | "
             "wall time (ms) | newton time / time | grid points |",
             "|---|---|---|---|---|---|---|---|---|"]
    for kw, ref, out in rows:
        t_newton = out[("newton", 1e-4)]["time"]
        for (m, tol), o in out.items():
            head = f"| {kw['phi']} | {kw['eps']} | {m} ({tol:g}) |"
            if "error" in o:
                lines.append(head + f" refused: {o['error']} | | | | | |")
                continue
            lines.append(head + " " + " | ".join(f"{o[k]:.1e}" for k in FIELDS)
                         + f" | {1e3 * o['time']:.1f} | {t_newton / o['time']:.1f} | {o['points']} |")
    return "\n".join(lines)


def _span(values, fmt="{:.1e}"):
    return fmt.format(min(values)) + "–" + fmt.format(max(values))


def reading(rows) -> str:
    """The conclusions, with the numbers taken from this run (nothing typed in by hand)."""
    env = ("envelope", 1e-2)
    lines = ["Reading it (numbers from this run):"]
    for phi in sorted({kw["phi"] for kw, _, _ in rows}, reverse=True):
        sub = [(kw, o) for kw, _, o in rows if kw["phi"] == phi]
        e = [o[env] for _, o in sub]
        t = phi - 2
        lines.append(f"- φ = {phi}: envelope errors, energy {_span([x['energy'] for x in e])} "
                     f"(= {_span([x['energy'] / t for x in e], '{:.2f}')} × (φ−2)), amplitude "
                     f"{_span([x['amplitude'] for x in e])}, decay length {_span([x['decay_length'] for x in e])}.")
        for kw, o in sub:
            if kw["eps"] > 0.01:
                continue
            worst = max(o[env][k] for k in FIELDS)
            ratio = o[("newton", 1e-4)]["time"] / o[env]["time"]
            ratio4 = o[("newton", 1e-4)]["time"] / o[("envelope", 1e-4)]["time"]
            verdict = ("within 1e-2 in all three fields" if worst <= 1e-2 else
                       f"NOT within 1e-2 (worst field {worst:.1e}); decay length alone "
                       f"{'is' if o[env]['decay_length'] <= 1e-2 else 'is not'} within 1e-2")
            lines.append(f"  - ε = {kw['eps']}: {verdict}; newton/envelope time {ratio:.0f}× at tol 1e-2, "
                         f"{ratio4:.0f}× at tol 1e-4 (target ≥ 10× where within tolerance).")
    est4 = max(o[("envelope", 1e-4)]["estimate"] for _, _, o in rows)
    both = [o for _, _, o in rows if "error" not in o[("variational", 1e-4)]]
    better = sum(o[env]["decay_length"] < o[("variational", 1e-4)]["decay_length"] for o in both)
    lines += [
        "- The envelope's error is its truncation, not its discretisation (its error_estimate at tol 1e-4 is at",
        f"  most {est4:.1e} relative): first order in φ − 2, nearly independent of ε. A real envelope keeps q = 1, while near",
        "  the load the local load φ − εW(X) shifts the wavenumber to √((φ − εW)/2): a relative O(φ − 2) energy",
        "  (the derivation's header counts the dropped terms as relative O(t²); this one is O(t)). So tol 1e-4",
        "  buys nothing over tol 1e-2 here, and no tol below ~1e-2 is met at φ = 2.5.",
        "- The variational ansatz is cheaper still (and better in energy at φ = 2.5), but its decay length is worse than",
        f"  the envelope's in {better} of {len(both)} rows ({_span([o[('variational', 1e-4)]['decay_length'] for o in both])} against "
        f"{_span([o[env]['decay_length'] for o in both])}): the envelope resolves the load's boundary layer.",
        "- Grid points of the envelope grow like log(1/ε) (the full numerics: like ε^(−1/2)).",
    ]
    return "\n".join(lines)


def section(rows, repeat) -> str:
    return f"""{SECTION}

`benchmarks/envelope_benchmark.py`: the reduced envelope model (`method="envelope"`) against the full
numerics (`newton`) and the variational ansatz, η = 1. Errors are relative to converged full numerics
(`newton`, tol = {REFERENCE_TOL:g}); times are medians of {repeat} warm runs (the full call: solve, refinement
solves for the error estimate, reconstruction of u = A sin x and its analysis); "grid points" is the
size of the solve (for the envelope: slow-scale nodes). {platform.machine()}, Python {platform.python_version()},
{os.cpu_count()} CPUs shared with other jobs: the times (and so the ratios) vary by up to ~±50 % between runs.

{table(rows)}

{reading(rows)}"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--write", action="store_true", help="replace the Envelope model section of RESULTS.md")
    a = ap.parse_args(argv)
    rows = run(a.repeat)
    text = section(rows, a.repeat)
    print(text)
    if a.write:
        write_section(text)


if __name__ == "__main__":
    sys.exit(main())
