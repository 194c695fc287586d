"""Speed against accuracy of the full numerics: banded Newton vs the paper's CG vs L-BFGS.

Run:  .venv/bin/python benchmarks/solver_benchmark.py [--quick]
Prints markdown tables (paste them into benchmarks/RESULTS.md, section "Full numerics").

1. Time to accuracy at (ε, η, φ) = (0.1, 1, 2.5) and (0.01, 1, 2.5): every method solves the same
   discretised problem (same domain, same grid, same start: the asymptotic ansatz) on grids
   h = 0.2 … 0.025; the errors of amplitude and decay length are relative to a Newton reference
   at h = 0.005 on the same domain (analysed in the same fit window). For each accuracy target,
   the fastest run of each method that reaches it. CG and L-BFGS get a time limit per solve.
2. Scaling with N: Newton from the ansatz at fixed h = 0.05 on domains L = N h (ε = 0.01), for
   N = 1e3 … ~1e6; t(2N)/t(N), and the peak memory (tracemalloc) at the largest N.
   (Fixed h keeps the conditioning of the discrete operator, ~h⁻⁴, fixed; see RESULTS.md.)
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import tracemalloc

from scipy.interpolate import CubicSpline

from mtlib import analysis
from mtlib.model import Params
from mtlib.methods.full.scene import asymptotic_estimates, choose_scene
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.minimise import newton_minimise, scipy_minimise

TARGETS = (1e-2, 1e-3, 1e-4)


def run(method, d, y0, time_limit):
    t = time.perf_counter()
    if method == "newton":
        r = newton_minimise(d, y0, check_stability=False)
    else:
        r = scipy_minimise(d, y0, algorithm={"cg": "CG", "lbfgs": "L-BFGS-B"}[method], gtol=1e-8, maxiter=10**7, time_limit=time_limit,
                           check_stability=False)
    return r, time.perf_counter() - t


def accuracy_table(eps, spacings, time_limit, ref_spacing):
    p = Params(phi=2.5, eps=eps, eta=1.0)
    est = asymptotic_estimates(p)
    L = choose_scene(p, 1e-5)["length"]
    dref = Discretisation(p, L, int(round(L / ref_spacing)))
    rref, _ = run("newton", dref, dref.initial_guess(est["psi"], est["Lambda"]), None)
    ref = analysis.analyse(dref.x, dref.full_u(rref.y))
    window = ref["fit_window"]
    rows = []
    for h in spacings:
        d = Discretisation(p, L, int(round(L / h)))
        y0 = d.initial_guess(est["psi"], est["Lambda"])
        for method in ("newton", "cg", "lbfgs"):
            if method != "newton" and h < min(spacings[:3]):
                continue  # the baselines cannot finish the finer grids within the time budget
            r, t = run(method, d, y0, time_limit)
            q = analysis.analyse(d.x, d.full_u(r.y), window=window)
            ea = abs(q["amplitude"] / ref["amplitude"] - 1)
            el = abs(q["decay_length"] / ref["decay_length"] - 1) if math.isfinite(q["decay_length"]) else math.inf
            rows.append(dict(method=method, h=h, N=d.N, time=t, err_amp=ea, err_decay=el, converged=r.converged,
                             evals=len(r.history), gnorm=r.gradient_norm))
            print(f"  eps={eps} h={h} {method:6s} N={d.N:6d} t={t:7.3f}s amp err {ea:.1e} decay err {el:.1e} "
                  f"converged={r.converged} |g|={r.gradient_norm:.1e}", file=sys.stderr, flush=True)
    return L, rows


def fastest(rows, method, target):
    ok = [r for r in rows if r["method"] == method and max(r["err_amp"], r["err_decay"]) <= target]
    return min(ok, key=lambda r: r["time"]) if ok else None


def scaling(sizes, h=0.05):
    p = Params(phi=2.5, eps=0.01, eta=1.0)
    est = asymptotic_estimates(p)
    out = []
    for N in sizes:
        big = N == sizes[-1]
        if big:
            tracemalloc.start()
        t = time.perf_counter()
        # as solve_full does: the ansatz solved on a 4x coarser grid, then interpolated (grid sequencing)
        dc = Discretisation(p, N * h, N // 4)
        rc = newton_minimise(dc, dc.initial_guess(est["psi"], est["Lambda"]), check_stability=False)
        d = Discretisation(p, N * h, N)
        y0 = CubicSpline(dc.x, dc.full_u(rc.y))(d.x)[1:-1]
        r = newton_minimise(d, y0, check_stability=False)
        iterations = f"{rc.iterations} + {r.iterations}"
        t = time.perf_counter() - t
        peak = tracemalloc.get_traced_memory()[1] / 2**20 if big else math.nan
        if big:
            tracemalloc.stop()
        out.append(dict(N=N, time=t, iterations=iterations, converged=r.converged, peak_mb=peak))
        print(f"  N={N:8d} t={t:7.3f}s it={iterations} converged={r.converged}", file=sys.stderr, flush=True)
    return out


def continuation_table(phis=(2.1, 2.3, 2.5, 2.7, 2.9, 3.1, 3.3, 3.5, 3.7, 4.0), repeat=3):
    """A load sweep warm-started by the load predictor (mtlib.workflows.warm.solve_warm with load_predictor) against
    cold solves, same answers."""
    import statistics

    import mtlib
    from mtlib.workflows.warm import load_predictor, solve_warm

    print("### Continuation in φ against cold solves (10 loads φ = 2.1 … 4.0 unless said, η = 1, tol = 1e-4, "
          f"median of {repeat})\n")
    print("| ε | branch (s) | 10 cold solves (s) | cold / branch | largest energy difference |")
    print("|---|---|---|---|---|")
    fig2 = (2.02, 2.05, 2.1, 2.2, 2.35, 2.5, 2.75, 3.0, 3.5, 4.0)  # the load sweep of Fig. 2 (notebook 03)
    cases = ((0.1, 0.1, phis), (0.01, 0.01, phis), (0.001, 0.001, phis), ("0.1, Fig. 2 loads 2.02 … 4.0", 0.1, fig2))
    for label, e, loads in cases:
        tb, tc = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            b = [st.solution for st in solve_warm("newton", [dict(phi=p) for p in loads], predictor=load_predictor,
                                                  eps=e, eta=1.0)]
            tb.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            c = [mtlib.solve(phi=p, eps=e, eta=1.0) for p in loads]
            tc.append(time.perf_counter() - t0)
        diff = max(abs(x.energy - y.energy) for x, y in zip(b, c))
        mb, mc = statistics.median(tb), statistics.median(tc)
        print(f"| {label} | {mb:.2f} | {mc:.2f} | {mc / mb:.2f} | {diff:.0e} |")
    print()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes and time limits (a smoke run)")
    ap.add_argument("--part", choices=("all", "accuracy", "scaling", "continuation"), default="all")
    args = ap.parse_args(argv)
    time_limit = 5.0 if args.quick else 12.0
    spacings = (0.2, 0.1, 0.05, 0.025)
    sizes = [1000 * 2**k for k in range(6 if args.quick else 11)]
    print("## Full numerics\n")
    print("Machine: this container (2 cores); one run each, wall-clock seconds. "
          f"Baselines (scipy CG = the paper's method, L-BFGS) are stopped after {time_limit:g} s per solve.\n")
    if args.part == "continuation":
        return continuation_table()
    for eps in ((0.1, 0.01) if args.part in ("all", "accuracy") else ()):
        L, rows = accuracy_table(eps, spacings, time_limit, 0.005)
        print(f"### Time to accuracy: ε = {eps}, η = 1, φ = 2.5 (domain L = {L:.1f}, same grid and start for all)\n")
        print("| h | N | method | time (s) | rel. err amplitude | rel. err decay length | converged |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['h']} | {r['N']} | {r['method']} | {r['time']:.3f} | {r['err_amp']:.1e} | {r['err_decay']:.1e} "
                  f"| {r['converged']} |")
        print("\n| target (max of both rel. errors) | newton (s) | cg (s) | lbfgs (s) | cg / newton | lbfgs / newton |")
        print("|---|---|---|---|---|---|")
        for target in TARGETS:
            fn, fc, fl = (fastest(rows, m, target) for m in ("newton", "cg", "lbfgs"))

            def cell(f):
                return f"{f['time']:.3f} (h={f['h']})" if f else "not reached"

            def ratio(f):
                if f is None:
                    return "cg/lbfgs did not reach it" if fn else "—"
                return f"{f['time'] / fn['time']:.0f}×" if fn else "—"

            print(f"| {target:.0e} | {cell(fn)} | {cell(fc)} | {cell(fl)} | {ratio(fc)} | {ratio(fl)} |")
        best = {m: min((max(r['err_amp'], r['err_decay']) for r in rows if r['method'] == m), default=math.nan)
                for m in ("cg", "lbfgs")}
        print(f"\nBest accuracy reached within the time limit: cg {best['cg']:.1e}, lbfgs {best['lbfgs']:.1e}.\n")
    if args.part == "accuracy":
        return
    sc = scaling(sizes)
    print("### Scaling with N (Newton, ε = 0.01, fixed h = 0.05, L = N h; ansatz on N/4 points, then N)\n")
    print("| N | time (s) | t(2N)/t(N) | Newton iterations (N/4 + N) | converged |")
    print("|---|---|---|---|---|")
    for i, r in enumerate(sc):
        ratio = f"{r['time'] / sc[i - 1]['time']:.2f}" if i else "—"
        print(f"| {r['N']} | {r['time']:.3f} | {ratio} | {r['iterations']} | {r['converged']} |")
    print(f"\nPeak traced memory (numpy arrays) at N = {sc[-1]['N']}: {sc[-1]['peak_mb']:.0f} MiB.\n")


if __name__ == "__main__":
    main()
