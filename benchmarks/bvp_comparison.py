"""Full numerics against scipy's solve_bvp: mtlib.solve and the BVP peer (benchmarks/bvp_peer.py) at the same
tolerance levels, timed alternately, errors against a solve_bvp reference at tol 1e-11.

For each case: the reference is solve_bvp at tol 1e-11 (1e-10 where solve_bvp cannot reach 1e-11) on L = 18ℓ (ℓ = bvp_peer.decay_length, = √(12η/ε) except
near the onset), checked against the same on 12ℓ. Then for each level, mtlib.solve(tol=level) and the peer's
solve_bvp(tol=level) on 12ℓ are run alternately ``--repeat`` times (median wall time): the relative errors of the
energy and of max|u| against the reference, mtlib's own error_estimate (relative), and the time ratio.
mtlib is skipped below tol 1e-6 unless ``--all`` (it may be slow there).

Second table, at equal accuracy: for each case and target accuracy a in LEVELS, each solver's tol is the loosest on
the ladder 10^(-k/2) (k = 2 … 22) whose actual relative error (the larger of E's and max|u|'s, against the reference)
is ≤ a (the cost grows as tol tightens); each ladder is run once (untimed screening, from the loosest tol down until
every level is met). The chosen pairs are then timed alternately ``--repeat`` times (medians), and the table says
whether mtlib's own error estimate is at or above its actual error in E and in max|u|.

mtlib's per-scene caches (the onset load of a grid, the kernels bound to a parameter set) are cleared before every
timed mtlib call, so each repeat costs what a new parameter set costs in a warm process (the densities are lambdified
once per medium, with the parameters as arguments, and stay warm as they do for any new parameter set); one untimed
warm-up call of each method precedes the timing of a case.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bvp_comparison.py [--quick] [--all] [--write]
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import mtlib  # noqa: E402
from mtlib.methods.full import discretisation as _disc, scene as _scene  # noqa: E402

import bvp_peer  # noqa: E402
from common import write_section  # noqa: E402

CASES = [("Fig 1", 0.1, 1.0, 2.5), ("ε = 0.01", 0.01, 1.0, 2.5), ("near onset", 0.1, 1.0, 2.01)]
LEVELS = (1e-4, 1e-6, 1e-8, 1e-10)
#: the tol ladder of the equal-accuracy table, loosest first: 10^(-k/2), k = 2 … 22
LADDER = tuple(10.0 ** (-k / 2) for k in range(2, 23))
REF_TOL = 1e-11
#: mtlib's Richardson extrapolation at L = 150 for Fig 1 (a cross-check of the solve_bvp reference)
MTLIB_FIG1 = {"energy": -0.2202958328967, "amplitude": 0.65817685620}


def _rel(a, b):
    return abs(a - b) / abs(b)


def reference(eps, eta, phi):
    """solve_bvp at tol 1e-10 on 12ℓ and 18ℓ, each continued to REF_TOL (from its own 1e-10 solution, at most
    2.5× its nodes: below ~1e-11 solve_bvp's residual estimate hits round-off and it then adds nodes without
    end, e.g. ε = 0.01). If the continuation fails, the 1e-10 solution is the reference (``ref_tol``)."""
    from scipy.integrate import solve_bvp

    ell = bvp_peer.decay_length(phi, eps, eta)
    fun, jac, bc, bcj = bvp_peer.euler_lagrange(phi, eps, eta)
    out = {}
    for k in (12, 18):
        t0 = time.perf_counter()
        sol, m = bvp_peer.solve(phi, eps, eta, 1e-10, length=k * ell, max_nodes=10**6)
        if m["status"] != 0:
            raise RuntimeError(f"reference solve_bvp at {k}ℓ, tol 1e-10, did not converge: {m}")
        m["ref_tol"] = 1e-10
        fine = solve_bvp(fun, bc, sol.x, sol.y, fun_jac=jac, bc_jac=bcj, tol=REF_TOL,
                         max_nodes=int(2.5 * sol.x.size))
        if fine.status == 0:
            m.update(bvp_peer.measure(fine, phi, eps, eta), ref_tol=REF_TOL)
        m["time"] = time.perf_counter() - t0
        out[k] = m
    return out


def _mtlib_call(eps, eta, phi, tol):
    _scene._onset_of.cache_clear()
    _disc.build_kernels.cache_clear()
    t0 = time.perf_counter()
    s = mtlib.solve(phi=phi, eps=eps, eta=eta, tol=tol)
    return s, time.perf_counter() - t0


def _bvp_call(eps, eta, phi, tol):
    t0 = time.perf_counter()
    _, m = bvp_peer.solve(phi, eps, eta, tol)
    return m, time.perf_counter() - t0


def _screen_row(solver, eps, eta, phi, tol, R):
    """One untimed run of ``solver`` at ``tol``: its errors against the reference R (and mtlib's estimates)."""
    if solver == "mtlib":
        s, dt = _mtlib_call(eps, eta, phi, tol)
        row = dict(energy=s.energy, amplitude=s.amplitude, ok=bool(s.converged), size=f"{len(s.x)} points",
                   est_E=s.error_estimate["energy"] / abs(s.energy),
                   est_A=s.error_estimate["amplitude"] / abs(s.amplitude))
    else:
        m, dt = _bvp_call(eps, eta, phi, tol)
        row = dict(energy=m["energy"], amplitude=m["amplitude"], ok=m["status"] == 0, size=f"{m['nodes']} nodes")
    row.update(tol=tol, time=dt, err_E=_rel(row["energy"], R["energy"]), err_A=_rel(row["amplitude"], R["amplitude"]))
    row["err"] = max(row["err_E"], row["err_A"])
    return row


def screen_ladder(solver, eps, eta, phi, R, log, time_cap=60.0):
    """The ladder run loosest first, until a converged run meets the tightest level (or a run takes > time_cap)."""
    rows = []
    for tol in LADDER:
        row = _screen_row(solver, eps, eta, phi, tol, R)
        rows.append(row)
        if (row["ok"] and row["err"] <= min(LEVELS)) or row["time"] > time_cap:
            break
    log(f"  {solver} ladder: " + ", ".join(f"{r['tol']:.1e}->{r['err']:.1e}" for r in rows))
    return rows


def _loosest_meeting(rows, level):
    return next((r for r in rows if r["ok"] and r["err"] <= level), None)


def equal_accuracy(eps, eta, phi, R, repeat, log):
    """Per level: each solver's loosest ladder tol meeting it, and the two timed alternately ``repeat`` times."""
    ladders = {solver: screen_ladder(solver, eps, eta, phi, R, log) for solver in ("mtlib", "solve_bvp")}
    timed, rows = {}, []
    for level in LEVELS:
        m, b = (_loosest_meeting(ladders[solver], level) for solver in ("mtlib", "solve_bvp"))
        row = {"level": level, "mtlib": m, "solve_bvp": b}
        if m is not None and b is not None:
            key = (m["tol"], b["tol"])
            if key not in timed:
                tm, tb = [], []
                for _ in range(repeat):
                    tm.append(_mtlib_call(eps, eta, phi, m["tol"])[1])
                    tb.append(_bvp_call(eps, eta, phi, b["tol"])[1])
                timed[key] = (statistics.median(tm), statistics.median(tb))
            row["time_mtlib"], row["time_bvp"] = timed[key]
            row["ratio"] = row["time_mtlib"] / row["time_bvp"]
        rows.append(row)
        log(f"  level {level:.0e}: " + ", ".join(f"{k} tol {r['tol']:.1e}" if r else f"{k} not reached"
                                                for k, r in (("mtlib", m), ("solve_bvp", b))))
    return rows


def run_case(name, eps, eta, phi, repeat, all_levels, log, equal_tol=True):
    ref = reference(eps, eta, phi)
    R = ref[18]
    agree = {"energy": _rel(ref[12]["energy"], R["energy"]), "amplitude": _rel(ref[12]["amplitude"], R["amplitude"])}
    log(f"{name}: reference 18ℓ = {R['length']:.1f}: E = {R['energy']:.13g}, max|u| = {R['amplitude']:.12g} "
        f"(tol {R['ref_tol']:.0e}, {R['nodes']} nodes, {R['time']:.1f} s); 12ℓ vs 18ℓ: rel. diff E {agree['energy']:.1e}, "
        f"max|u| {agree['amplitude']:.1e}")
    _mtlib_call(eps, eta, phi, 1e-4)
    _bvp_call(eps, eta, phi, 1e-4)
    accuracy = equal_accuracy(eps, eta, phi, R, repeat, log)
    rows = []
    for tol in (LEVELS if equal_tol else ()):
        do_mtlib = all_levels or tol >= 1e-6
        tm, tb, s, m = [], [], None, None
        for _ in range(repeat):
            if do_mtlib:
                s, dt = _mtlib_call(eps, eta, phi, tol)
                tm.append(dt)
            m, dt = _bvp_call(eps, eta, phi, tol)
            tb.append(dt)
        b = {"method": "solve_bvp", "time": statistics.median(tb), "size": f"{m['nodes']} nodes",
             "err_E": _rel(m["energy"], R["energy"]), "err_A": _rel(m["amplitude"], R["amplitude"]),
             "est_E": None, "est_A": None, "ratio": None, "ok": m["status"] == 0}
        rows.append((tol, b))
        if do_mtlib:
            mt = {"method": "mtlib", "time": statistics.median(tm), "size": f"{len(s.x)} points",
                  "err_E": _rel(s.energy, R["energy"]), "err_A": _rel(s.amplitude, R["amplitude"]),
                  "est_E": s.error_estimate["energy"] / abs(s.energy),
                  "est_A": s.error_estimate["amplitude"] / abs(s.amplitude),
                  "ratio": statistics.median(tm) / b["time"], "ok": bool(s.converged)}
            rows.append((tol, mt))
        else:
            rows.append((tol, {"method": "mtlib", "skipped": True}))
        log(f"  tol {tol:.0e} done: bvp {b['time']:.3f} s" + (f", mtlib {rows[-1][1]['time']:.3f} s" if do_mtlib else ""))
    return {"name": name, "params": (eps, eta, phi), "ref": ref, "agree": agree, "rows": rows, "accuracy": accuracy}


def _e(x):
    return "–" if x is None else f"{x:.1e}"


def _cell(row):
    return "not reached" if row is None else f"{row['tol']:.1e} ({row['size']})"


def accuracy_table(results, repeat):
    """The equal-accuracy table (see the module docstring) as markdown lines."""
    rows = [(r, a) for r in results for a in r["accuracy"]]
    ratios = [a["ratio"] for _, a in rows if "ratio" in a]
    bounds = [a["mtlib"]["est_E"] >= a["mtlib"]["err_E"] and a["mtlib"]["est_A"] >= a["mtlib"]["err_A"]
              for _, a in rows if a["mtlib"] is not None]
    out = ["", "### At equal accuracy", "",
           "For each target accuracy a, each solver at the loosest tol of the ladder 10^(−k/2) whose actual relative "
           "error (the larger of E's and max\\|u\\|'s, against the reference) is ≤ a; times are medians of "
           f"{repeat} alternated pairs. 'est. ≥ err.' says whether mtlib's own error estimate is at or above its "
           "actual error in both E and max\\|u\\|. "
           f"mtlib ≤ 0.5× solve_bvp in {sum(x <= 0.5 for x in ratios)} of {len(ratios)} timed rows; mtlib's estimate "
           f"bounds its error in {sum(bounds)} of {len(bounds)} rows.", "",
           "| case | a | mtlib tol (size) | mtlib error E / max\\|u\\| | est. ≥ err. | mtlib (s) | solve_bvp tol (nodes) "
           "| solve_bvp error E / max\\|u\\| | solve_bvp (s) | mtlib / solve_bvp |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r, a in rows:
        m, b = a["mtlib"], a["solve_bvp"]
        below = " (below the reference's 12ℓ/18ℓ spread)" if a["level"] < max(r["agree"].values()) else ""
        me = "–" if m is None else f"{_e(m['err_E'])} / {_e(m['err_A'])}"
        be = "–" if b is None else f"{_e(b['err_E'])} / {_e(b['err_A'])}"
        est = "–" if m is None else ("yes" if m["est_E"] >= m["err_E"] and m["est_A"] >= m["err_A"] else
                                     f"no (est. {_e(m['est_E'])} / {_e(m['est_A'])})")
        tm = f"{a['time_mtlib']:.3f}" if "ratio" in a else "–"
        tb = f"{a['time_bvp']:.3f}" if "ratio" in a else "–"
        ratio = f"{a['ratio']:.2f}×" if "ratio" in a else "–"
        out.append(f"| {r['name']} | {a['level']:.0e}{below} | {_cell(m)} | {me} | {est} | {tm} | {_cell(b)} | {be} | "
                   f"{tb} | {ratio} |")
    return out


def table(results, repeat, all_levels, total):
    out = ["## Full numerics against scipy's solve_bvp", "",
           "`benchmarks/bvp_comparison.py`: `mtlib.solve(tol=…)` (default method) against the peer a user without "
           "mtlib would write (`benchmarks/bvp_peer.py`: the Euler–Lagrange equation as a 6-dimensional BVP for "
           "`scipy.integrate.solve_bvp` with analytic Jacobians, ansatz start, domain 12ℓ, energy by exact "
           "Gauss quadrature of the dense output, max|u| by root finding on u'). "
           f"Wall time: median of {repeat} alternated runs (mtlib, solve_bvp, mtlib, …), mtlib's per-scene caches "
           "cleared before each call. Errors are relative, against solve_bvp at tol 1e-11 on 18ℓ; "
           "'est.' is mtlib's own `error_estimate` (relative). "
           + ("" if all_levels else "mtlib is not run below tol 1e-6 (`--all` to include it). ")
           + f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} CPUs, "
           f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}; the whole run took {total:.0f} s.", ""]
    out.append("| case | reference tol (nodes) | reference E | reference max\\|u\\| | 12ℓ vs 18ℓ: E | 12ℓ vs 18ℓ: max\\|u\\| |")
    out.append("|---|---|---|---|---|---|")
    for r in results:
        eps, eta, phi = r["params"]
        R = r["ref"][18]
        out.append(f"| {r['name']} (ε={eps:g}, η={eta:g}, φ={phi:g}; 18ℓ = {R['length']:.0f}) | {R['ref_tol']:.0e} ({R['nodes']}) | {R['energy']:.12g} | "
                   f"{R['amplitude']:.11g} | {_e(r['agree']['energy'])} | {_e(r['agree']['amplitude'])} |")
    fig1 = next((r for r in results if r["name"] == "Fig 1"), None)
    if fig1:
        R = fig1["ref"][18]
        out += ["", f"Fig 1 cross-check against mtlib's Richardson extrapolation at L = 150 "
                f"(E = {MTLIB_FIG1['energy']}, max|u| = {MTLIB_FIG1['amplitude']}): "
                f"rel. diff E {_rel(R['energy'], MTLIB_FIG1['energy']):.1e}, "
                f"max|u| {_rel(R['amplitude'], MTLIB_FIG1['amplitude']):.1e}."]
    out += accuracy_table(results, repeat)
    if not any(r["rows"] for r in results):
        return "\n".join(out) + "\n"
    bound = [(row["est_E"] >= row["err_E"], row["est_A"] >= row["err_A"]) for r in results for _, row in r["rows"]
             if row["method"] == "mtlib" and not row.get("skipped")]
    out += ["", "### At equal tol", "", f"Both solvers at the same tol; mtlib's estimate at or above its actual error in "
            f"{sum(a + b for a, b in bound)} of {2 * len(bound)} checks (E and max\\|u\\|).", "",
            "| case | tol | method | size | time (s) | rel. err E | rel. err max\\|u\\| | est. E | est. max\\|u\\| "
            "| mtlib / solve_bvp |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        for tol, row in r["rows"]:
            if row.get("skipped"):
                out.append(f"| {r['name']} | {tol:.0e} | mtlib | – | not run | – | – | – | – | – |")
                continue
            flag = "" if row["ok"] else " (not converged)"
            ratio = "" if row["ratio"] is None else f"{row['ratio']:.1f}×"
            out.append(f"| {r['name']} | {tol:.0e} | {row['method']}{flag} | {row['size']} | {row['time']:.3f} | "
                       f"{_e(row['err_E'])} | {_e(row['err_A'])} | {_e(row['est_E'])} | {_e(row['est_A'])} | {ratio} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 repeats instead of --repeat")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--all", action="store_true", help="also run mtlib at tol 1e-8 and 1e-10")
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    ap.add_argument("--accuracy-only", action="store_true", help="only the equal-accuracy table (a check; no --write)")
    ap.add_argument("--case", choices=[c[0] for c in CASES], help="one case only (a check; no --write)")
    args = ap.parse_args()
    if args.write and (args.accuracy_only or args.case):
        ap.error("--write needs the whole run (no --accuracy-only, no --case)")
    repeat = 2 if args.quick else args.repeat
    t0 = time.perf_counter()
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    cases = [c for c in CASES if args.case is None or c[0] == args.case]
    results = [run_case(*c, repeat=repeat, all_levels=args.all, log=log, equal_tol=not args.accuracy_only)
               for c in cases]
    text = table(results, repeat, args.all, time.perf_counter() - t0)
    print(text)
    if args.write:
        write_section(text)


if __name__ == "__main__":
    main()
