"""Does the full numerics' error estimate bound its actual error for media other than the paper's quartic?

For each medium, load φ, coupling ε and tol, ``mtlib.solve`` (the default method, the scene's own rod) against an
independent solver: scipy's solve_bvp (tol 1e-10) on the Euler–Lagrange equation u'''' + (P u')' + W'(u) = 0 on the
same rod continued by 0.6 of its length (tests/euler_lagrange.py, which the tests use too), so the reference also
carries the domain error of the scene's length. The table gives, per medium, the largest actual / estimate of E and of
max|u| over the cases (≤ 1: the estimate bounds the error), and the cases where it does not.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/media_bounds.py [--write]     # ~5 min
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.join(HERE, "..", "tests")]

import sympy as sp  # noqa: E402

import mtlib  # noqa: E402
from mtlib.model import Params, parse, u  # noqa: E402

from common import report  # noqa: E402
from euler_lagrange import euler_lagrange  # noqa: E402  (tests/euler_lagrange.py)

MEDIA = {"quartic (η = 1)": ("u**2/2 + eta*u**4/4", {"eta": 1.0}),
         "sextic": ("u**2/2 + u**6/6", {}),
         "quartic + sextic (η = 0.01)": ("u**2/2 + eta*u**4/4 + u**6/6", {"eta": 0.01}),
         "own parameters (a = 0.5, b = 0.2)": ("u**2/2 + a*u**4/4 + b*u**6/6", {"a": 0.5, "b": 0.2}),
         "cosh (η = 1)": ("(cosh(sqrt(6*eta)*u) - 1)/(6*eta)", {"eta": 1.0}),
         "Fung (k = 0.5)": ("(exp(k*u**2) - 1)/(2*k)", {"k": 0.5}),
         "Fung (k = 1)": ("(exp(k*u**2) - 1)/(2*k)", {"k": 1.0})}
LOADS, COUPLINGS, TOLS = (2.1, 2.5, 3.5), (0.1, 0.01), (1e-3, 1e-5, 1e-7)
#: the reference's rod: the scene's, continued by this share of its length
EXTEND = 0.6


def _force_law(medium, kw, phi, eps):
    p = Params(phi=phi, eps=eps, medium=medium, **{k: v for k, v in kw.items() if k in ("eta", "us")},
               medium_params={k: v for k, v in kw.items() if k not in ("eta", "us")})
    W = parse(medium).expression.subs(p.medium_type.values(p))
    dW, Wf = sp.lambdify(u, sp.diff(W, u), "numpy"), sp.lambdify(u, W, "numpy")
    return (lambda x, uu: dW(uu) + 0 * x), (lambda x, uu: Wf(uu) + 0 * x)


def case(name, phi, eps, tol):
    medium, kw = MEDIA[name]
    s = mtlib.solve(phi=phi, eps=eps, medium=medium, tol=tol, **kw)
    if s.info.get("state") != "buckled":
        return None
    amp, energy = euler_lagrange(s, phi, eps, *_force_law(medium, kw, phi, eps), extend=EXTEND, tol=1e-10)
    return dict(medium=name, phi=phi, eps=eps, tol=tol,
                A=abs(s.amplitude - amp) / s.error_estimate["amplitude"],
                E=abs(s.energy - energy) / s.error_estimate["energy"],
                relA=abs(s.amplitude - amp) / amp, relE=abs(s.energy - energy) / abs(energy))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    rows = []
    for name, phi, eps, tol in itertools.product(MEDIA, LOADS, COUPLINGS, TOLS):
        r = case(name, phi, eps, tol)
        if r is not None:
            rows.append(r)
            print(f"  {name}, φ = {phi}, ε = {eps}, tol {tol:g}: actual/estimate E {r['E']:.2f}, max|u| {r['A']:.2f}",
                  file=sys.stderr)
    lines = ["## The full numerics' error estimate for other media (`benchmarks/media_bounds.py`)", "",
             f"`mtlib.solve` (default method, the scene's rod) against solve_bvp (tol 1e-10) on the Euler–Lagrange "
             f"equation on the same rod continued by {EXTEND:g} of its length; φ = {', '.join(map(str, LOADS))}, "
             f"ε = {', '.join(map(str, COUPLINGS))}, tol = {', '.join(f'{t:g}' for t in TOLS)}. Largest actual / "
             "estimate over the cases (≤ 1: the estimate bounds the error), and the largest relative error.", "",
             "| medium | cases | E: actual / estimate | max\\|u\\|: actual / estimate | largest relative error E, "
             "max\\|u\\| |", "|---|---|---|---|---|"]
    for name in MEDIA:
        mine = [r for r in rows if r["medium"] == name]
        if mine:
            lines.append(f"| {name} | {len(mine)} | {max(r['E'] for r in mine):.2f} | {max(r['A'] for r in mine):.2f} "
                         f"| {max(r['relE'] for r in mine):.1e}, {max(r['relA'] for r in mine):.1e} |")
    misses = [r for r in rows if max(r["A"], r["E"]) > 1]
    lines += ["", f"{len(rows)} cases; the estimate is below the actual error in {len(misses)}"
              + (": " + "; ".join(f"{r['medium']}, φ = {r['phi']}, ε = {r['eps']}, tol {r['tol']:g} "
                                  f"(E {r['E']:.2f}, max|u| {r['A']:.2f})" for r in misses) if misses else "") + "."]
    report(lines, args.write)


if __name__ == "__main__":
    main()
