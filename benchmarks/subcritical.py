"""Subcritical buckling (issue 30): the softening sextic W = u²/2 − a u⁴/4 + u⁶/6 through solve and maxwell_load,
speed against error, beside solve_bvp.

Run:  .venv/bin/python benchmarks/subcritical.py [--write]

1. The strut's Maxwell load (ε = 0): ``mtlib.maxwell_load`` (odd harmonics, Newton in the load) against the peer a
   user would write, solve_bvp on a half period with the optimal wavelength's condition H = 0 and zero energy, the
   load and the half period unknown, started from the one-harmonic wave at the one-harmonic Maxwell load (the
   averaged picture's, computed in closed form; not from mtlib's answer).
2. The semi-infinite rod's ground state (φ = 2.5, ε = 0.1, a = 0.5) by ``mtlib.solve`` at tol 1e-4 … 1e-8: time, the
   estimate and the actual error against tol 1e-10.
3. The rod's Maxwell load (ε = 0.01, a = 1) at tol 1e-4 and 1e-6, against tol 1e-8.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.join(HERE, "..", "tests")]  # the tests' independent solve_bvp check is the peer

from common import report  # noqa: E402
from euler_lagrange import strut_maxwell  # noqa: E402

import mtlib  # noqa: E402

SEXTIC = "u**2/2 - a*u**4/4 + u**6/6"


def _median_time(f, repeat=5):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def bvp_strut_maxwell(a, tol=1e-10):
    """The peer: solve_bvp on a half period (tests/euler_lagrange.py's ``strut_maxwell``, the tests' check too), started
    from the one-harmonic wave at the one-harmonic Maxwell load (closed forms, not mtlib's answer)."""
    phi0 = math.sqrt(4 - 27 * a**2 / 40)
    return strut_maxwell(lambda u: u - a * u**3 + u**5, lambda u: u**2 / 2 - a * u**4 / 4 + u**6 / 6, phi0,
                         math.sqrt(phi0 / 2), [math.sqrt(0.9 * a)], tol=tol)


def strut_table(repeat):
    lines = ["| a | mtlib φ_M ± error | mtlib (s) | solve_bvp φ_M (nodes) | solve_bvp (s) | difference | mtlib / solve_bvp |",
             "|---|---|---|---|---|---|---|"]
    for a in (0.25, 0.5, 1.0):
        m, tm = _median_time(lambda: mtlib.maxwell_load(eps=0.0, medium=SEXTIC, a=a), repeat)
        (phi_b, status, nodes), tb = _median_time(lambda: bvp_strut_maxwell(a), repeat)
        ok = "" if status == 0 else f" (status {status})"
        lines.append(f"| {a} | {m.value:.13f} ± {m.error:.0e} | {tm:.3f} | {phi_b:.13f} ({nodes}){ok} | {tb:.3f} | "
                     f"{abs(m.value - phi_b):.1e} | {tm / tb:.2f}× |")
    return lines


def rod_table(repeat):
    kw = dict(phi=2.5, eps=0.1, medium=SEXTIC, a=0.5)
    ref = mtlib.solve(tol=1e-10, **kw)
    lines = ["| tol | time (s) | grid points | est. / actual error of E | est. / actual error of max\\|u\\| |",
             "|---|---|---|---|---|"]
    for tol in (1e-4, 1e-6, 1e-8):
        s, t = _median_time(lambda: mtlib.solve(tol=tol, **kw), repeat)
        e_act, a_act = abs(s.energy - ref.energy), abs(s.amplitude - ref.amplitude)
        lines.append(f"| {tol:.0e} | {t:.3f} | {s.grid_points} | {s.error_estimate['energy']:.1e} / {e_act:.1e} | "
                     f"{s.error_estimate['amplitude']:.1e} / {a_act:.1e} |")
    return lines, ref


def rod_maxwell_table():
    ref = mtlib.maxwell_load(eps=0.01, medium=SEXTIC, a=1.0, tol=1e-8)
    lines = ["| tol | φ_M ± error | time (s) | actual error (against tol 1e-8) | error bounds it |", "|---|---|---|---|---|"]
    for tol in (1e-4, 1e-6):
        t0 = time.perf_counter()
        m = mtlib.maxwell_load(eps=0.01, medium=SEXTIC, a=1.0, tol=tol)
        t = time.perf_counter() - t0
        actual = abs(m.value - ref.value)
        lines.append(f"| {tol:.0e} | {m.value:.8f} ± {m.error:.1e} | {t:.2f} | {actual:.1e} | "
                     f"{'yes' if actual <= m.error + ref.error else 'no'} |")
    return lines, ref


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    strut = strut_table(args.repeat)
    rod, ref = rod_table(args.repeat)
    maxwell, mref = rod_maxwell_table()
    lines = ["## Subcritical buckling: the softening sextic", "",
             "`benchmarks/subcritical.py`: W = u²/2 − a u⁴/4 + u⁶/6; medians of "
             f"{args.repeat} calls (one process, warm caches).", "",
             "**The strut's Maxwell load** (ε = 0): `mtlib.maxwell_load` against solve_bvp (tol 1e-10) on a half period "
             "from the one-harmonic wave.", "", *strut, "",
             f"**The semi-infinite rod's ground state** (φ = 2.5, ε = 0.1, a = 0.5; reference tol 1e-10: "
             f"E = {ref.energy:.12f}, max|u| = {ref.amplitude:.10f}).", "", *rod, "",
             f"**The rod's Maxwell load** (ε = 0.01, a = 1; reference tol 1e-8: {mref.value:.9f} ± {mref.error:.0e}).",
             "", *maxwell]
    report(lines, args.write)


if __name__ == "__main__":
    main()
