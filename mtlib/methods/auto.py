"""``method="auto"``: the cheapest model whose *measured* error meets ``tol``, and why it was picked.

The hierarchy, cheapest first in typical cost: the asymptotic formulas, the variational ansatz, the reduced
envelope model, the full numerics (newton) at tol 1e-2, 1e-3, 1e-4 (:data:`CANDIDATES`). Their errors were
measured against converged full numerics by ``benchmarks/speed_vs_error.py --models`` and stored in
``mtlib/error_models.json``; nothing is measured at run time.

**What the models hold.** For the quartic medium the relative errors depend on φ and ε/η only (scaling
symmetry: at fixed ε/η, u ∝ η^(−1/2), E ∝ 1/η, Λ unchanged), so each candidate's relative error in amplitude,
decay length and energy is tabulated on a grid in δ = φ − 2 and r = ε/η, together with its wall time.

**Prediction.** Between grid points the measured error is interpolated bilinearly in (log δ, log r, log error)
— the errors are close to power laws in δ and r, straight lines on those axes — and multiplied by the
candidate's safety factor. The benchmark sets that factor from the held-out centres of the grid's cells, the
points farthest from any measurement: 1.25 × the worst ratio measured / interpolated there, and at least 1.25
(the margin covers the scatter between neighbouring held-out points). A corner where the candidate failed
(refused, not converged, another state) predicts ∞. The predicted time is interpolated the same way; it only
orders the candidates, so it is a power law in δ and r fitted to all the measured times (``cost_fit``): the
single timings of a shared machine scatter by ±50 %, the fit much less.

**Choice.** ``tol`` bounds the worst relative error over ``fields`` (default: amplitude, decay length,
energy). Among the candidates predicted to meet it, the cheapest predicted is run; if it does not converge,
finds the straight state, or its error estimate — its own (a reduced model's own bound, newton's refinement
estimate), raised to the measured model error where that is larger — exceeds ``tol`` in one of ``fields``, the next
is tried: a result auto calls ``converged`` carries estimates within ``tol``.
Outside the measured range (δ, ε/η), for another medium, the geometric nonlinearity, ``eps = 0``, or any
solver option or scene (``far_end=``, ``spacing=``, ...), and when no candidate is predicted to meet ``tol``, auto
runs ``newton`` at ``tol`` itself (its refinement estimate is then the error it carries) and says so.

**Result.** The :class:`~mtlib.methods.solution.Solution` of the method that ran, with ``method`` its real name
("variational", "newton", ...: the numbers are that method's), ``info["auto"]`` holding ``picked`` (the
candidate, e.g. "newton@1e-3"), ``reason``, ``predicted`` (every candidate's predicted errors, worst error,
time, and whether it meets ``tol``), ``tried``, ``fallback`` (True when the models did not decide) and the
models' provenance; ``error_estimate`` is raised to the predicted model error where that is larger (the
method's own estimate is kept in ``info["auto"]["method_error_estimate"]``); ``wall_time_s`` includes the
choice.

>>> from mtlib.model import Params
>>> r = solve_auto(Params(phi=2.15, eps=0.003, eta=1.0), tol=0.2)
>>> r.info["auto"]["picked"] in ("asymptotic", "variational"), r.info["auto"]["fallback"], r.converged
(True, False, True)
>>> solve_auto(Params(phi=2.5, eps=0.01, eta=1.0, geometric=True), tol=1e-3).info["auto"]["fallback"]
True
"""
from __future__ import annotations

import json
import math
import time
from functools import lru_cache
from pathlib import Path

from ..model import Params, check_tol
from . import registry
from .solution import ABOVE_TOL, CONVERGED

__all__ = ["solve_auto", "predict", "predict_all", "load_models", "candidates", "FIELDS", "MODELS_PATH"]

NAME = "auto"


def _tol_text(tol: float) -> str:
    mantissa, exponent = f"{tol:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def candidates() -> dict:
    """The candidates, from the registry (every method's ``auto_tols``): name -> (method, the tol it is run
    with). A method with one tolerance is named by itself, one with several as ``method@tol``
    (``newton@1e-3``); each needs its measured model in ``error_models.json`` to be considered. They are
    listed in the models file's order (cheapest first), unmeasured ones last."""
    out = {}
    for m in registry.methods():
        for tol in m.auto_tols:
            out[m.name if len(m.auto_tols) == 1 else f"{m.name}@{_tol_text(tol)}"] = (m.name, tol)
    order = list(load_models()["candidates"])
    return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))

#: the fields whose relative errors the models hold (the default of ``fields=``)
FIELDS = ("amplitude", "decay_length", "energy")
MODELS_PATH = Path(__file__).with_name("error_models.json")
#: measured errors below this are taken as this in the log interpolation (a reference is good to ~1e-8)
ERROR_FLOOR = 1e-9


@lru_cache(maxsize=4)
def _load(path: str) -> dict:
    with open(path) as fh:
        return json.load(fh)


def load_models(path=None) -> dict:
    """The measured error models (``mtlib/error_models.json`` unless ``path`` is given)."""
    return _load(str(path or MODELS_PATH))


def _corners(axis, value):
    """Indices of the grid values that bound ``value`` on a log axis (one index on a grid value), or None outside."""
    lo, hi = axis[0], axis[-1]
    if not (lo * (1 - 1e-9) <= value <= hi * (1 + 1e-9)):
        return None
    for k, a in enumerate(axis):
        if abs(value - a) <= 1e-9 * a:
            return [k]
    k = max(i for i, a in enumerate(axis) if a < value)
    return [k, k + 1]


def _weights(axis, value, idx):
    if len(idx) == 1:
        return [1.0]
    a, b = math.log(axis[idx[0]]), math.log(axis[idx[1]])
    w = (math.log(value) - a) / (b - a)
    return [1 - w, w]


def predict(models: dict, name: str, delta: float, ratio: float, *, safety=None) -> dict:
    """Predicted relative errors (``errors``: field -> value, ∞ where a corner failed) and wall time
    (``time_s``) of candidate ``name`` at δ = φ − 2, r = ε/η; None for both outside the measured range.

    ``safety`` overrides the candidate's stored factor (the benchmark uses 1 to measure the raw prediction).
    """
    cand = models["candidates"][name]
    ax_d, ax_r = models["axes"]["delta"], models["axes"]["eps_over_eta"]
    i_d, i_r = _corners(ax_d, delta), _corners(ax_r, ratio)
    if i_d is None or i_r is None:
        return {"errors": {f: None for f in models["fields"]}, "time_s": None, "in_range": False}
    s = cand.get("safety", 2.0) if safety is None else safety
    w_d, w_r = _weights(ax_d, delta, i_d), _weights(ax_r, ratio, i_r)
    corners = [(i, j, wi * wj) for i, wi in zip(i_r, w_r) for j, wj in zip(i_d, w_d)]

    def loglinear(table):
        vals = [(table[i][j], w) for i, j, w in corners]
        if any(v is None for v, _ in vals):
            return math.inf  # a corner where the candidate failed: no prediction, so never "meets tol"
        return math.exp(sum(w * math.log(max(v, ERROR_FLOOR)) for v, w in vals))

    errors = {f: s * loglinear(cand["rel_error"][f]) for f in models["fields"]}
    fit = cand.get("cost_fit")
    if fit:  # a power law fitted to all the measured times: single timings are noisy, the fit is not
        time_s = math.exp(fit["log_prefactor"] + fit["delta_exponent"] * math.log(delta)
                          + fit["ratio_exponent"] * math.log(ratio))
    else:
        time_s = loglinear(cand["time_s"])
    return {"errors": errors, "time_s": time_s, "in_range": True}


def _coverage(params: Params, options: dict, models: dict):
    """Why the models do not cover this problem (a sentence), or None when they do."""
    cov = models["covers"]
    if params.medium != cov["medium"]:
        return f"medium {params.medium!r} is not modelled (the error models cover {cov['medium']!r} only)"
    if params.geometric != cov["geometric"]:
        return "the geometric nonlinearity is not modelled"
    if params.eps <= 0:
        return "eps = 0 is not modelled (no decay)"
    options = {k: v for k, v in options.items() if k not in BUDGET_OPTIONS}
    if options:
        return f"solver option(s) {sorted(options)} are not modelled (the models hold each method's defaults)"
    delta, ratio = params.phi - 2.0, params.eps / params.eta
    ax_d, ax_r = models["axes"]["delta"], models["axes"]["eps_over_eta"]
    if _corners(ax_d, delta) is None:
        return f"φ − 2 = {delta:.3g} is outside the measured range [{ax_d[0]:g}, {ax_d[-1]:g}]"
    if _corners(ax_r, ratio) is None:
        return f"ε/η = {ratio:.3g} is outside the measured range [{ax_r[0]:g}, {ax_r[-1]:g}]"
    return None


def predict_all(params: Params, *, tol: float, fields=FIELDS, models=None) -> dict:
    """Every candidate's prediction at ``params``: name -> {errors, worst, time_s, meets}; {} when not covered."""
    models = models or load_models()
    if _coverage(params, {}, models) is not None:
        return {}
    out = {}
    for name in models["candidates"]:
        p = predict(models, name, params.phi - 2.0, params.eps / params.eta)
        worst = max(p["errors"][f] for f in fields)
        out[name] = {"errors": p["errors"], "worst": worst, "time_s": p["time_s"], "meets": worst <= tol}
    return out


def _raise_to_model_error(sol, predicted: dict) -> None:
    """Every number carries its error: the measured model error (``predicted["errors"]``) where it exceeds the
    method's own estimate."""
    for f in FIELDS:
        e, val, own = predicted["errors"][f], getattr(sol, f), sol.error_estimate.get(f)
        if own is not None and math.isfinite(e) and math.isfinite(val):
            sol.error_estimate[f] = max(own if math.isfinite(own) else 0.0, e * abs(val))


def _relative_estimate(sol, fields) -> float:
    out = 0.0
    for f in fields:
        est, val = sol.error_estimate.get(f, math.nan), getattr(sol, f)
        rel = est / abs(val) if val else math.inf
        out = max(out, rel if math.isfinite(rel) else math.inf)
    return out


def _fallback() -> str:
    """The method auto runs when the models do not decide: the first of the full numerics."""
    return next(m.name for m in registry.methods() if m.family == "full")


#: options that bound a solve's cost, not its answer: passed to the full numerics' candidates, not modelled
BUDGET_OPTIONS = ("time_limit",)


def _run(method: str, params: Params, tol: float, options: dict):
    if registry.get(method).family != "full":  # the reduced models take milliseconds: no budget to pass
        options = {k: v for k, v in options.items() if k not in BUDGET_OPTIONS}
    return registry.run(method, params, tol=tol, **options)


def solve_auto(params: Params, *, tol: float = 1e-4, fields=FIELDS, models=None, **options):
    """Solve with the cheapest candidate predicted (by the measured error models) to meet ``tol``.

    ``fields``: which relative errors ``tol`` bounds (a subset of amplitude, decay_length, energy);
    ``models``: a models dict or path (default ``mtlib/error_models.json``); other options go to newton
    (and make auto fall back to it: the models hold each method's defaults). See the module docstring.
    """
    t0 = time.perf_counter()
    check_tol(tol)
    fields = tuple(fields)
    if not fields or any(f not in FIELDS for f in fields):
        raise ValueError(f"parameter fields={fields!r} is out of range; allowed: a non-empty subset of {list(FIELDS)}")
    if models is None or isinstance(models, (str, Path)):
        models = load_models(models)
    provenance = {"models": str(MODELS_PATH.name), "generated": models.get("date"),
                  "safety": {n: c.get("safety") for n, c in models["candidates"].items()}}
    why_not = _coverage(params, options, models)
    predicted = {} if why_not else predict_all(params, tol=tol, fields=fields, models=models)
    tried = []
    sol, picked, reason = None, None, None
    if why_not is None:
        meeting = sorted((p["time_s"], name) for name, p in predicted.items() if p["meets"])
        for _, name in meeting:
            method, run_tol = candidates()[name]
            try:
                s = _run(method, params, run_tol, {k: v for k, v in options.items() if k in BUDGET_OPTIONS})
            except (ValueError, RuntimeError) as exc:
                tried.append({"candidate": name, "rejected": f"refused: {str(exc).splitlines()[0][:160]}"})
                continue
            problem = None
            own = dict(s.error_estimate)
            _raise_to_model_error(s, predicted[name])
            if s.status not in (CONVERGED, ABOVE_TOL):  # above its run tol is judged against tol below
                problem = "did not converge"
            elif s.info.get("state", "buckled") != "buckled":
                # the measured range is all above the onset: the reference is buckled there
                problem = f"found the {s.info.get('state')} state, while the measured range is buckled"
            elif _relative_estimate(s, fields) > tol:
                problem = (f"its estimate {_relative_estimate(s, fields):.2g} (its own, or the measured model error "
                           "where larger) exceeds tol")
            if problem:
                tried.append({"candidate": name, "rejected": problem})
                continue
            tried.append({"candidate": name, "accepted": True})
            sol, picked = s, name
            sol.status = CONVERGED  # every estimate over ``fields`` is <= tol (checked above)
            note, sol.above_tol_note = sol.above_tol_note, ""  # the verdict at the candidate's run tol, not auto's
            if note:
                sol.message = sol.message.replace(f"; {note}", "").replace(note, "")
            p = predicted[name]
            n_meet = len(meeting)
            cheaper = [n for n, q in predicted.items() if q["time_s"] < p["time_s"] and not q["meets"]]
            reason = (f"{name}: predicted worst relative error {p['worst']:.2g} ≤ tol {tol:g} over {list(fields)}; "
                      f"the cheapest predicted ({p['time_s'] * 1e3:.3g} ms) of {n_meet} candidates that meet tol"
                      + (f"; cheaper but predicted above tol: {', '.join(cheaper)}" if cheaper else "")
                      + (f"; rejected after running: {', '.join(t['candidate'] for t in tried[:-1])}"
                         if len(tried) > 1 else ""))
            break
        if sol is None:
            why_not = (f"no measured candidate is predicted to meet tol {tol:g} (best: "
                       f"{min(predicted.items(), key=lambda kv: kv[1]['worst'])[0]} at "
                       f"{min(p['worst'] for p in predicted.values()):.2g})"
                       if not tried else "every candidate predicted to meet tol was rejected after running")
    fallback = sol is None
    if fallback:
        picked = _fallback()
        sol = _run(picked, params, tol, options)
        reason = f"fallback to {picked} at tol {tol:g} (its refinement estimate is the error it carries): {why_not}"
    if fallback:
        own = dict(sol.error_estimate)
    sol.info["auto"] = {"picked": picked, "method": sol.method, "tol": tol, "fields": list(fields),
                        "reason": reason, "fallback": fallback, "predicted": predicted, "tried": tried,
                        "method_error_estimate": own, **provenance}
    sol.message = f"auto: {reason}" + (f"; {sol.message}" if sol.message else "")
    sol.wall_time_s = time.perf_counter() - t0
    return sol


registry.register(registry.Method(
    name=NAME, rank=90, family="meta", run=solve_auto, scenes=registry.every_scene,
    summary="the cheapest method predicted by measured error models to meet tol (falls back to the full numerics)"))
