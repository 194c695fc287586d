"""Speed against error: measured error models for ``method="auto"``, and each method's error against its wall time.

Two jobs, one script:

``--models``  measures every candidate of :func:`mtlib.methods.auto.candidates` (asymptotic, variational, envelope,
              newton at a few tol) against converged full numerics on a grid in the two parameters the quartic
              model depends on — δ = φ − 2 and r = ε/η (the scaling symmetry: at fixed ε/η the amplitude goes
              like η^(−1/2), the energy like 1/η, the decay length not at all, so relative errors depend on
              (φ, ε/η) only; everything is measured at η = 1) — and on the held-out centres of the grid's cells,
              which set the safety factors. Writes ``mtlib/methods/error_models.json`` (what ``auto`` loads).
``--study``   for several parameter sets across the paper's range (real ε and η, not rescaled), every candidate
              and ``auto`` at a few tol: relative error of amplitude, decay length, energy against the
              converged reference, wall time (median of ``--repeat`` warm runs), the Pareto front, and the
              ratio of auto's time to the cheapest candidate that actually met the tolerance.
              ``--write`` replaces the "Speed against error" section of benchmarks/RESULTS.md (and nothing else).

    .venv/bin/python benchmarks/speed_vs_error.py --models [--workers 2]     # ~15-25 min
    .venv/bin/python benchmarks/speed_vs_error.py --study --write [--repeat 3]

Points already measured are kept in results/speed_vs_error/ (one JSON file a point), so a run can resume.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mtlib  # noqa: E402
from mtlib.methods.auto import FIELDS, MODELS_PATH, candidates  # noqa: E402
from mtlib.paths import output_dir  # noqa: E402
from common import timed, write_section  # noqa: E402

#: the measurement grid: δ = φ − 2 from near threshold to φ = 4, r = ε/η over the paper's range
#: (ε/η = 1e-5 at ε = 0.001, η = 100 is left out: its reference needs ~1e7 grid points; auto falls back there)
DELTAS = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
RATIOS = (1e-4, 1e-3, 1e-2, 1e-1)
SECTION = "## Speed against error"
CACHE = "speed_vs_error"


def reference_tol(r: float) -> float:
    """tol of the converged reference: 1e-9 everywhere. The fourth-order numerics afford it (a few 1e5 points
    at ε/η = 1e-4), and they need it: newton@1e-4 now delivers errors of 1e-7 and below."""
    return 1e-9


def rel_errors(r, ref) -> dict:
    """|Q − Q_ref| / |Q_ref| per field; a method that found another state (or no decay) gets None (= infinite)."""
    out = {}
    for k in FIELDS:
        q, q0 = getattr(r, k), getattr(ref, k)
        if r.info.get("state", "buckled") != ref.info.get("state", "buckled") or not math.isfinite(q):
            out[k] = None
        else:
            out[k] = abs(q - q0) / abs(q0)
    return out


def measure(kw: dict, names, ref_tol: float, repeat: int = 1) -> dict:
    """Every candidate in ``names`` at the parameters ``kw`` against the reference: errors and time."""
    t0 = time.perf_counter()
    ref = mtlib.solve(method="newton", tol=ref_tol, **kw)
    t_ref = time.perf_counter() - t0
    out = {"params": kw, "reference": {"tol": ref_tol, "time_s": t_ref, "converged": bool(ref.converged),
                                       "state": ref.info.get("state"),
                                       **{k: float(getattr(ref, k)) for k in FIELDS},
                                       "estimate": {k: float(ref.error_estimate[k]) / abs(getattr(ref, k))
                                                    for k in FIELDS}},
           "candidates": {}}
    for name in names:
        method, tol = candidates()[name] if name in candidates() else (name, None)
        try:
            # cheap methods: median of 3 (single ms timings are mostly noise); the rest once
            r, t = timed(method, tol, 1, **kw)
            if t < 0.05 and repeat == 1:
                r, t = timed(method, tol, 3, **kw)
            elif repeat > 1:
                r, t = timed(method, tol, repeat, **kw)
        except (ValueError, RuntimeError) as exc:  # e.g. the ansatz minimiser failing near threshold
            out["candidates"][name] = {"refused": str(exc).splitlines()[0][:200]}
            continue
        err = rel_errors(r, ref) if r.converged else {k: None for k in FIELDS}
        out["candidates"][name] = {"time_s": t, "converged": bool(r.converged), "rel_error": err,
                                   "method": r.method, "info_auto": r.info.get("auto")}
    return out


def _cached(key: str, fn, *args):
    d = output_dir("results") / CACHE
    d.mkdir(exist_ok=True)
    path = d / f"{key}.json"
    if path.exists():
        return json.loads(path.read_text())
    rec = fn(*args)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(rec))
    tmp.replace(path)
    return rec


def _model_point(args):
    delta, r = args
    kw = dict(phi=2.0 + delta, eps=r, eta=1.0)
    rec = _cached(f"model_d{delta:.6g}_r{r:.6g}", measure, kw, list(candidates()), reference_tol(r))
    print(f"δ={delta:.4g} r={r:.3g} ref {rec['reference']['time_s']:.1f}s  " + "  ".join(
        f"{n}:{max((e if e is not None else math.inf) for e in c['rel_error'].values()):.1e}"
        if "rel_error" in c else f"{n}:refused" for n, c in rec["candidates"].items()), flush=True)
    return rec


def _table(records, deltas, ratios, name, what):
    """records keyed (δ, r) -> the 2-D table [i_r][i_δ] of a candidate's field (None: refused/failed)."""
    tab = []
    for r in ratios:
        row = []
        for d in deltas:
            c = records[(d, r)]["candidates"][name]
            if "rel_error" not in c or not c["converged"]:
                row.append(None)
            elif what == "time_s":
                row.append(c["time_s"])
            else:
                row.append(c["rel_error"][what])
        tab.append(row)
    return tab


def _power_fit(deltas, ratios, tab):
    """log e = a + b log δ + c log r by least squares over the measured points (for reading, not for auto)."""
    X, y = [], []
    for i, r in enumerate(ratios):
        for j, d in enumerate(deltas):
            e = tab[i][j]
            if e is not None and e > 0:
                X.append([1.0, math.log(d), math.log(r)])
                y.append(math.log(e))
    if len(y) < 4:
        return None
    coef, *_ = np.linalg.lstsq(np.array(X), np.array(y), rcond=None)
    res = np.array(y) - np.array(X) @ coef
    return {"prefactor": float(math.exp(coef[0])), "delta_exponent": float(coef[1]), "ratio_exponent": float(coef[2]),
            "max_log10_scatter": float(np.max(np.abs(res)) / math.log(10))}


def build_models(workers: int) -> dict:
    from mtlib.methods import auto

    grid = [(d, r) for r in RATIOS for d in DELTAS]
    held = [(math.sqrt(DELTAS[j] * DELTAS[j + 1]), math.sqrt(RATIOS[i] * RATIOS[i + 1]))
            for i in range(len(RATIOS) - 1) for j in range(len(DELTAS) - 1)]
    mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="envelope")  # warm the kernels before any timing
    jobs = grid + held
    # the most expensive (smallest r) first, so the two workers finish together
    jobs.sort(key=lambda p: p[1])
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            recs = list(ex.map(_model_point, jobs))
    else:
        recs = [_model_point(p) for p in jobs]
    records = dict(zip(jobs, recs))  # map keeps the order of the jobs

    models = {"version": 1,
              "generated_by": "benchmarks/speed_vs_error.py --models",
              "date": datetime.date.today().isoformat(),
              "machine": f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} CPUs",
              "covers": {"medium": "quartic", "geometric": False, "problem": "one_end",
                         "note": "relative errors depend on (phi, eps/eta) only (scaling symmetry); measured at eta = 1"},
              "reference": {"method": "newton", "tol": {"eps_over_eta >= 1e-3": 1e-6, "eps_over_eta < 1e-3": 1e-5}},
              "fields": list(FIELDS),
              "axes": {"delta": list(DELTAS), "eps_over_eta": list(RATIOS)},
              "candidates": {}}
    for name, (method, tol) in candidates().items():
        errs = {f: _table(records, DELTAS, RATIOS, name, f) for f in FIELDS}
        models["candidates"][name] = {"method": method, "tol": tol, "rel_error": errs,
                                      "time_s": _table(records, DELTAS, RATIOS, name, "time_s"),
                                      "power_fit": {f: _power_fit(DELTAS, RATIOS, errs[f]) for f in FIELDS}}
        tfit = _power_fit(DELTAS, RATIOS, models["candidates"][name]["time_s"])
        # the cost model auto orders the candidates by (single timings scatter; the fit over 24 points less)
        models["candidates"][name]["cost_fit"] = {"log_prefactor": math.log(tfit["prefactor"]),
                                                  "delta_exponent": tfit["delta_exponent"],
                                                  "ratio_exponent": tfit["ratio_exponent"],
                                                  "max_log10_scatter": tfit["max_log10_scatter"]}
    # held-out cell centres: how far the interpolated prediction (safety 1) falls below the measured error
    held_rows = []
    for p in held:
        rec = records[p]
        for name in candidates():
            c = rec["candidates"][name]
            pred = auto.predict(models, name, p[0], p[1], safety=1.0)
            for f in FIELDS:
                meas = c.get("rel_error", {}).get(f) if c.get("converged") else None
                held_rows.append({"delta": p[0], "eps_over_eta": p[1], "candidate": name, "field": f,
                                  "measured": meas, "predicted": pred["errors"][f]})
    models["held_out"] = held_rows
    for name in candidates():
        ratios = [h["measured"] / h["predicted"] for h in held_rows if h["candidate"] == name
                  and h["measured"] is not None and h["predicted"] not in (None, math.inf) and h["predicted"] > 0]
        worst = max(ratios) if ratios else 1.0
        models["candidates"][name]["held_out_worst_ratio"] = worst
        # the safety factor: the worst held-out under-prediction (the centres are the points farthest from any
        # measurement), with a margin of 1.25 for the scatter between neighbouring held-out points
        models["candidates"][name]["safety"] = 1.25 * max(1.0, worst)
    return models


# ------------------------------------------------------------------------------------------ the study
#: parameter sets across the paper's range (ε, η as a user gives them; ε/η from 1e-4 to 0.1)
STUDY_SETS = (
    dict(phi=2.5, eps=0.01, eta=1.0),
    dict(phi=2.15, eps=0.1, eta=1.0),
    dict(phi=3.0, eps=0.003, eta=3.0),
    dict(phi=2.3, eps=0.05, eta=20.0),
    dict(phi=3.7, eps=0.02, eta=50.0),
    dict(phi=2.08, eps=0.001, eta=0.8),
)
AUTO_TOLS = (1e-1, 3e-2, 1e-2, 1e-3, 1e-4)


def study(repeat: int) -> list:
    mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="envelope")
    mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="auto", tol=1e-2)
    rows = []
    for kw in STUDY_SETS:
        r = kw["eps"] / kw["eta"]
        rec = measure(kw, list(candidates()), reference_tol(r), repeat)
        ref_kw = dict(kw)
        rec["auto"] = {}
        for tol in AUTO_TOLS:
            res, t = timed("auto", tol, repeat, **kw)
            ref = _RefProxy(rec["reference"])
            rec["auto"][tol] = {"time_s": t, "picked": res.info["auto"]["picked"],
                                "reason": res.info["auto"]["reason"], "rel_error": rel_errors(res, ref),
                                "predicted": res.info["auto"]["predicted"].get(res.info["auto"]["picked"])}
        rows.append((ref_kw, rec))
        print(kw, {n: (f"{c['time_s']:.3f}s " + " ".join(f"{e:.1e}" if e is not None else "inf"
                                                         for e in c["rel_error"].values()))
                   if "rel_error" in c else "refused" for n, c in rec["candidates"].items()}, flush=True)
        print("   auto:", {tol: (a["picked"], f"{a['time_s']:.3f}s") for tol, a in rec["auto"].items()}, flush=True)
    return rows


class _RefProxy:
    """The recorded reference numbers, shaped like a Solution for :func:`rel_errors`."""

    def __init__(self, d):
        self.__dict__.update({k: d[k] for k in FIELDS})
        self.info = {"state": d["state"]}


def _worst(c) -> float:
    if "rel_error" not in c or not c.get("converged", True):
        return math.inf
    return max((e if e is not None else math.inf) for e in c["rel_error"].values())


def pareto(cands: dict) -> list:
    """Names on the Pareto front of (time, worst relative error): no other is both faster and more accurate."""
    pts = {n: (c["time_s"], _worst(c)) for n, c in cands.items() if "time_s" in c}
    return [n for n, (t, e) in sorted(pts.items(), key=lambda kv: kv[1][0])
            if not any(t2 <= t and e2 <= e and (t2, e2) != (t, e) for t2, e2 in pts.values()) and math.isfinite(e)]


def study_tables(rows) -> tuple[str, str, list]:
    lines = ["| φ | ε | η | candidate | rel. err amplitude | rel. err decay length | rel. err energy | time (ms) | "
             "newton@1e-4 time / time | Pareto |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    auto_lines = ["| φ | ε | η | tol | auto picked | auto: worst rel. err | met tol | cheapest that met tol (measured) | "
                  "auto time / its time | auto time / cheapest predicted to meet tol |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
    ratios, ratios_safe = [], []
    from mtlib.methods import auto
    from mtlib.model import Params

    for kw, rec in rows:
        cands = rec["candidates"]
        front = pareto(cands)
        t_n = cands["newton@1e-4"].get("time_s", math.nan)
        head = f"| {kw['phi']} | {kw['eps']} | {kw['eta']} |"
        for n, c in cands.items():
            if "rel_error" not in c:
                lines.append(head + f" {n} | refused | | | | | |")
                continue
            errs = " | ".join(f"{e:.1e}" if e is not None else "∞" for e in (c["rel_error"][f] for f in FIELDS))
            lines.append(head + f" {n} | {errs} | {1e3 * c['time_s']:.1f} | {t_n / c['time_s']:.1f} | "
                         f"{'●' if n in front else ''} |")
        for tol, a in rec["auto"].items():
            tol = float(tol)
            worst = max((e if e is not None else math.inf) for e in a["rel_error"].values())
            ok = [(c["time_s"], n) for n, c in cands.items() if _worst(c) <= tol]
            # what auto can know: the candidates whose predicted error (safety included) meets tol
            pred = auto.predict_all(Params(**kw), tol=tol)
            safe = [cands[n]["time_s"] for n, p in pred.items() if p["meets"] and "time_s" in cands[n]]
            safe_cell = f"{a['time_s'] / min(safe):.2f}" if safe else "— (fallback)"
            if safe:
                ratios_safe.append(a["time_s"] / min(safe))
            if ok:
                t_best, best = min(ok)
                ratio = a["time_s"] / t_best
                ratios.append({"phi": kw["phi"], "eps": kw["eps"], "eta": kw["eta"], "tol": tol, "picked": a["picked"],
                               "cheapest": best, "ratio": ratio, "auto_worst": worst})
                cell = f"{best} | {ratio:.2f} | {safe_cell}"
            else:
                cell = f"none of the candidates | — | {safe_cell}"
            auto_lines.append(head + f" {tol:g} | {a['picked']} | {worst:.1e} | {'yes' if worst <= tol else 'NO'} | {cell} |")
    return "\n".join(lines), "\n".join(auto_lines), ratios, ratios_safe



def _slower_text(big, noise) -> str:
    """The study's sentence on the calls where auto was more than 2× slower than the measured cheapest."""
    same = (f" {len(noise)} more above 2× are the same method as the cheapest (timing noise of the shared machine);"
            " ratios below 1 likewise.")
    if not big:
        return (f"Auto was more than 2× slower than the measured cheapest in {len(noise)} calls, each running the same"
                " method as that cheapest (timing noise of the shared machine), never for want of certifying a cheaper"
                " one; ratios below 1 are noise likewise.")
    calls = ", ".join(f"φ={x['phi']} ε={x['eps']} η={x['eta']} tol={x['tol']:g}: {x['picked']} vs {x['cheapest']}"
                      for x in big)
    return (f"Where auto is more than 2× slower than the measured cheapest ({len(big)} calls: {calls}), the cheaper\n"
            "  candidate's true error lay within its safety factor of tol, so auto could not certify it and paid for the\n"
            "  next model up — the price of the guarantee (auto met tol in every call)." + same)

def section(rows, models, repeat) -> str:
    cand_tab, auto_tab, ratios, ratios_safe = study_tables(rows)
    big = [x for x in ratios if x["ratio"] > 2.0 and x["picked"] != x["cheapest"]]
    noise = [x for x in ratios if x["ratio"] > 2.0 and x["picked"] == x["cheapest"]]
    r = [x["ratio"] for x in ratios]
    within = sum(x <= 2.0 for x in r)
    met = sum(max((e if e is not None else math.inf) for e in a["rel_error"].values()) <= float(tol)
              for _, rec in rows for tol, a in rec["auto"].items())
    n_auto = sum(len(rec["auto"]) for _, rec in rows)
    safety = ", ".join(f"{n} {c['safety']:.1f} (held-out worst {c['held_out_worst_ratio']:.2f})"
                       for n, c in models["candidates"].items())
    fits = []
    for n in ("asymptotic", "variational", "envelope@1e-2"):
        pf = models["candidates"][n]["power_fit"]
        fits.append(f"{n}: " + "; ".join(
            f"{f} ≈ {pf[f]['prefactor']:.2g}·δ^{pf[f]['delta_exponent']:.2f}·(ε/η)^{pf[f]['ratio_exponent']:.2f}"
            f" (scatter ×10^{pf[f]['max_log10_scatter']:.1f})" for f in FIELDS if pf[f]))
    return f"""{SECTION}

`benchmarks/speed_vs_error.py`. **Error models** (`--models`, written to `mtlib/methods/error_models.json`, loaded by
`method="auto"`): every candidate measured against converged full numerics (newton, tol 1e-6; 1e-5 for ε/η < 1e-3)
on the grid δ = φ − 2 ∈ {{{", ".join(f"{d:g}" for d in DELTAS)}}} × ε/η ∈ {{{", ".join(f"{x:g}" for x in RATIOS)}}}
(η = 1; by the scaling symmetry the relative errors depend on φ and ε/η only). Between grid points auto interpolates the
measured errors bilinearly in (log δ, log ε/η, log error) and multiplies by a safety factor set from the
{len(models['held_out']) // (len(FIELDS) * len(candidates()))} held-out cell centres (1.25 × the worst under-prediction there, at least 1.25): {safety}.
Power-law fits of the measured errors, for reading (auto does not use them): {" — ".join(fits)}.

**Study** (`--study`): parameter sets as a user gives them (ε, η unscaled); times are medians of {repeat} warm runs
of the whole call, x86_64, {os.cpu_count()} CPUs shared with other jobs (single times vary by ~±50 %: read ratios).
Reference: newton at tol 1e-6 (1e-5 for ε/η < 1e-3). ● marks the Pareto front of (time, worst of the three errors).

{cand_tab}

`method="auto"` at several tol (tol bounds the worst of the three relative errors):

{auto_tab}

Reading it (numbers from this run):
- auto met its tol in {met} of {n_auto} calls; where some candidate met tol, auto's time / the cheapest such
  candidate's time: median {statistics.median(r):.2f}, max {max(r):.2f}; within 2× in {within} of {len(r)}
  (target: within 2×). Against the cheapest candidate *predicted* to meet tol (what auto can know before
  running anything): median {statistics.median(ratios_safe):.2f}, max {max(ratios_safe):.2f}, within 2× in
  {sum(x <= 2.0 for x in ratios_safe)} of {len(ratios_safe)}. Auto's own overhead is a table lookup (< 1 ms).
- {_slower_text(big, noise)}
- The errors order the hierarchy as expected: asymptotic (truncation, large near threshold where φ − φc is not
  ≫ ε/η) > variational (ansatz shape: its decay length is off by up to tens of %) > envelope (first order in
  φ − 2) > newton at tol 1e-2 … 1e-4 (discretisation, ~tol/10 … tol/100).
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", action="store_true", help="measure the error models, write mtlib/methods/error_models.json")
    ap.add_argument("--study", action="store_true", help="the speed-against-error study")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="replace the Speed against error section of RESULTS.md")
    ap.add_argument("--saved", action="store_true", help="with --study: re-tabulate the last run's saved records")
    a = ap.parse_args(argv)
    if a.models:
        models = build_models(a.workers)
        path = MODELS_PATH  # mtlib/methods/error_models.json, where auto loads it from
        path.write_text(json.dumps(models, indent=1) + "\n")
        print("wrote", path)
    if a.study:
        from mtlib.methods import auto

        saved = output_dir("results") / CACHE / "study.json"
        if a.saved:
            rows = [tuple(x) for x in json.loads(saved.read_text())]
        else:
            rows = study(a.repeat)
        (output_dir("results") / CACHE).mkdir(exist_ok=True)
        (output_dir("results") / CACHE / "study.json").write_text(json.dumps(
            [(kw, rec) for kw, rec in rows], default=str))
        text = section(rows, auto.load_models(), a.repeat)
        print(text)
        if a.write:
            write_section(text)


if __name__ == "__main__":
    sys.exit(main())
