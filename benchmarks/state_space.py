"""The state space tools against the plain alternatives, side by side in one run.

1. Cost per branch point: pseudo-arclength continuation (``mtlib.branch``'s fixed-grid core,
   :func:`mtlib.methods.full.arclength.continue_branch`) against a cold Newton minimisation from the adiabatic start
   at each of the same loads on the same grid (the quartic medium, ε = 0.1, η = 1, φ from 2.5 towards the onset;
   h = 0.1). Median of 5 alternated runs; the ratio is per point.
2. Deflation against random multistart at the Fig 1 load (on the start grid of tol 1e-4): deflation's search
   (:func:`mtlib.workflows.states._search`) against Newton on ∇E = 0 (:func:`equilibrium_newton`) from random starts
   ψ e^{−x/ℓ} sin(qx + θ) (ψ ∈ [0.05, 1], ℓ ∈ [3, 40], q ∈ [0.8, 1.3], θ ∈ [0, 2π), seeded), run for the same wall
   time; how many distinct buckled equilibria (up to the mirror u → −u, not domain modes) each finds, and which.
   Deflation runs as ``mtlib.states`` does: its four physical starts, then its seeded random ones, each deflated;
   and, for comparison, the four physical starts alone.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/state_space.py [--write]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from mtlib.methods.full.arclength import continue_branch  # noqa: E402
from mtlib.methods.full.deflation import equilibrium_newton  # noqa: E402
from mtlib.methods.full.discretisation import Discretisation  # noqa: E402
from mtlib.methods.full.minimise import newton_minimise  # noqa: E402
from mtlib.methods.full.scene import adiabatic_profile  # noqa: E402
from mtlib.model import Params  # noqa: E402
from mtlib.workflows import states as W  # noqa: E402

from common import report  # noqa: E402

EPS, ETA, L, H = 0.1, 1.0, 126.0, 0.1


def _disc(phi):
    return Discretisation(Params(phi=phi, eps=EPS, eta=ETA), L, int(round(L / H)))


def _adiabatic(d, phi):
    u = adiabatic_profile(d.x, phi, EPS, ETA, d.h)["u"]
    u[[0, -1]] = 0.0
    return u[1:-1].copy()


def branch_vs_cold(repeat=5):
    d0 = _disc(2.5)
    y0 = newton_minimise(d0, _adiabatic(d0, 2.5)).y
    arc_t, cold_t = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        b = continue_branch(_disc, y0, 2.5, (2.0, 2.5), ds=0.05, direction=-1.0, with_morse=False)
        arc_t.append(time.perf_counter() - t)
        phis = [p.lam for p in b.points[1:]]
        t = time.perf_counter()
        iters = 0
        for phi in phis:
            d = _disc(phi)
            r = newton_minimise(d, _adiabatic(d, phi), check_stability=False)
            iters += r.iterations
        cold_t.append(time.perf_counter() - t)
    n = len(phis)
    return dict(points=n, arc=statistics.median(arc_t) / n, cold=statistics.median(cold_t) / n,
                cold_iterations=iters / n, stop=b.stop, last=phis[-1])


def _distinct(d, ys):
    out = []
    for y in ys:
        if W._is_known(d, y, [np.zeros(d.size)] + out):
            continue
        u = d.full_u(y)
        if np.max(np.abs(u[int(0.9 * u.size):])) > W.DOMAIN_MODE_FAR_END * np.max(np.abs(u)):
            continue  # a mode of the finite domain
        out.append(y)
    return out


def deflation_vs_multistart(seed=1):
    params = Params(phi=2.5, eps=EPS, eta=ETA)
    t = time.perf_counter()
    d, roots, rounds, _ = W._search(params, 1e-4, 6)
    t_defl = time.perf_counter() - t
    found_defl = _distinct(d, roots)
    t = time.perf_counter()
    _, roots_phys, _, _ = W._search(params, 1e-4, 6, random_starts=0)
    t_phys = time.perf_counter() - t
    rng = np.random.default_rng(seed)
    roots_ms, starts, t0 = [], 0, time.perf_counter()
    while time.perf_counter() - t0 < t_defl:
        psi, ell, q, th = rng.uniform(0.05, 1), rng.uniform(3, 40), rng.uniform(0.8, 1.3), rng.uniform(0, 2 * math.pi)
        y0 = d.initial_guess(psi, ell, wavenumber=q, phase=th)
        r = equilibrium_newton(d, y0, maxiter=40)
        starts += 1
        if r.converged:
            roots_ms.append(r.y)
    found_ms = _distinct(d, roots_ms)
    energies = lambda ys: sorted(round(d.energy(y), 4) for y in ys)  # noqa: E731
    return dict(time=t_defl, deflation=energies(found_defl), multistart=energies(found_ms), starts=starts,
                converged=len(roots_ms), physical=energies(_distinct(d, roots_phys)), time_physical=t_phys,
                random=W.RANDOM_STARTS)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    b = branch_vs_cold()
    m = deflation_vs_multistart()
    lines = ["## State space: branches and deflation", "", "`benchmarks/state_space.py` (one run; x86_64, Python 3.11, 2 CPUs, OPENBLAS_NUM_THREADS=1).", "",
             f"**Cost per branch point** (quartic, ε = {EPS}, η = {ETA}, L = {L}, h = {H}; φ from 2.5 towards the onset, "
             f"{b['points']} points down to φ = {b['last']:.4f}, then: {b['stop']}; medians of 5 alternated runs):", "",
             "| method | per point (ms) | ratio |", "|---|---|---|",
             f"| pseudo-arclength (secant predictor, corrector) | {1e3 * b['arc']:.1f} | 1 |",
             f"| cold Newton from the adiabatic start at the same φ ({b['cold_iterations']:.1f} steps a point) | "
             f"{1e3 * b['cold']:.1f} | {b['cold'] / b['arc']:.1f}× |", "",
             f"**Deflation against random multistart** (Fig 1, the start grid of tol 1e-4; both for {m['time']:.2f} s): "
             "distinct buckled equilibria found (energies; up to the mirror, domain modes left out).", "",
             "| search | starts | distinct states (energies) |", "|---|---|---|",
             f"| deflation, 4 physical starts only ({m['time_physical']:.2f} s) | 4 | {len(m['physical'])}: {m['physical']} |",
             f"| mtlib.states: deflation from 4 physical starts, then Newton from {m['random']} seeded random ones | {4 + m['random']} | "
             f"{len(m['deflation'])}: {m['deflation']} |",
             f"| random multistart, Newton on ∇E = 0 ({m['converged']} of {m['starts']} converged) | {m['starts']} | "
             f"{len(m['multistart'])}: {m['multistart']} |", ""]
    report(lines, args.write)


if __name__ == "__main__":
    main()
