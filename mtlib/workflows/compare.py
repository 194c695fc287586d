"""Side-by-side comparisons for the figure notebooks: sweeps over methods, power-law fits, plot styles.

Notebooks call these instead of writing loops and fits of their own, so every figure uses the same
definitions (the ``Solution`` fields) and the same fitting.

>>> slope, err = power_law_exponent([1, 2, 4, 8], [3, 6, 12, 24])
>>> round(slope, 12), err < 1e-12
(1.0, True)
"""
from __future__ import annotations

import math

import numpy as np

from ..methods import registry
from .warm import solve_warm

#: the fields a comparison table holds for each method
FIELDS = ("amplitude", "decay_length", "wavenumber", "energy")


def style(method: str, color=None, **overrides) -> dict:
    """Matplotlib keyword arguments for a method's points or line: its registered ``style`` (the paper's
    convention: numerics filled, variational open, asymptotic dashed); squares for a method without one."""
    own = registry.get(method).style if method in registry.names() else None
    s = dict(own or dict(marker="s", linestyle="none", label=method), **overrides)
    if color is not None:
        s["color"] = color
    return s


def sweep(points, methods, warm_start=True, method_options=None, **common):
    """Solve every point (a dict of parameters merged into ``common``) with every method.

    Parameters
    ----------
    points : list of dict
        The parameters of each point, merged into ``common``.
    methods : list of str
        Registered methods; each solves the points in order (:func:`mtlib.workflows.warm.solve_warm`).
    warm_start : bool
        A method that has a registered ``warm_start`` (the variational one) starts each point from the previous
        point's state.
    method_options : dict, optional
        ``{method: {option: value}}``: options for one method only.
    **common
        Keywords of :func:`mtlib.solve` for every point and method.

    Returns
    -------
    dict
        ``{method: [Solution, ...]}`` in the order of ``points``.
    """
    out = {m: [] for m in methods}
    for m in methods:
        own = (method_options or {}).get(m, {})
        steps = solve_warm(m, [dict(common, **p, **own) for p in points], warm_start=warm_start)
        out[m].extend(step.solution for step in steps)
    return out


def table(points, results, reference=None, fields=FIELDS) -> list[dict]:
    """Rows of parameters, each method's fields, their error estimates and relative differences to ``reference``
    (default: the first of the full numerics among ``results``)."""
    if reference is None:
        reference = next((m for m in results if registry.get(m).family == "full"), None)
    rows = []
    for i, p in enumerate(points):
        row = dict(p)
        ref = results.get(reference, [None] * len(points))[i] if reference in results else None
        for m, sols in results.items():
            s = sols[i]
            for f in fields:
                val = getattr(s, f)
                row[f"{m}_{f}"] = val
                row[f"{m}_{f}_err"] = s.error_estimate.get(f, math.nan)
                if ref is not None and m != reference:
                    rv = getattr(ref, f)
                    row[f"{m}_{f}_reldiff"] = (val - rv) / rv if rv else math.nan
        rows.append(row)
    return rows


def power_law_exponent(x, y, sigma_y=None) -> tuple[float, float]:
    """Slope of log y against log x by least squares, and its standard error.

    ``sigma_y`` (absolute errors of y) weights the fit; the returned error then also includes the
    propagated uncertainty of the data, so a tolerance on the exponent can be justified from it.
    """
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    if lx.size < 2 or not (np.all(np.isfinite(lx)) and np.all(np.isfinite(ly))):
        raise ValueError("power_law_exponent needs at least two points with positive, finite x and y")
    if sigma_y is None:
        w = np.ones_like(lx)
    else:  # weights 1/σ(log y); the covariance is then that of the data, not of the residuals
        w = np.asarray(y, float) / np.maximum(np.asarray(sigma_y, float), 1e-300)
    if lx.size == 2:
        return float(np.diff(ly)[0] / np.diff(lx)[0]), 0.0
    coef, cov = np.polyfit(lx, ly, 1, w=w, cov=True if sigma_y is None else "unscaled")
    return float(coef[0]), float(math.sqrt(max(cov[0, 0], 0.0)))


def local_exponents(x, y) -> np.ndarray:
    """d log y / d log x between neighbouring points: shows where a power law holds and where it bends."""
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    return np.diff(ly) / np.diff(lx)
