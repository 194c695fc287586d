"""The Maxwell load of a medium that softens before it stiffens: the load at which the buckled and the straight rod
have equal energy, with an error that bounds it.

- ``eps=0`` (the infinite strut): the load at which the least energy per length of a periodic wave, over all
  wavelengths, is zero (:func:`mtlib.methods.periodic.strut_maxwell_load`: a Fourier series of odd harmonics, Newton in
  the load; its error from doubling the harmonics).
- ``eps > 0`` (the semi-infinite rod pushed at one end): the load at which the buckled state's energy, from the full
  numerics with its error estimate, equals the straight rod's (zero): bracketed from just below the linear threshold
  downwards, then Brent's method in the load; the error is the energy's error estimate at the root divided by the
  energy's slope there (−v(0), the shortening at the load) plus the root's tolerance.

Beside the value, the one-harmonic picture's prediction (:func:`mtlib.methods.local_wave.local_wave`: the local wave's
Maxwell load, exact as the subcriticality vanishes).

>>> m = maxwell_load(eps=0.0, medium="u**2/2 - a*u**4/4 + u**6/6", a=1.0)
>>> round(m.value, 10), m.error < 1e-12, round(m.one_harmonic, 6)
(1.8234360562, True, 1.823458)
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

from scipy.optimize import brentq

from ..methods.local_wave import local_wave, subcritical
from ..methods.periodic import strut_maxwell_load
from ..methods.registry import problem_of
from ..model import check_tol

__all__ = ["MaxwellLoad", "maxwell_load"]


@dataclass(frozen=True)
class MaxwellLoad:
    """The Maxwell load of one problem.

    Attributes
    ----------
    value, error : float
        The load, and an error that bounds it.
    one_harmonic : float
        The one-harmonic (averaged) picture's Maxwell load of the local wave.
    fold : float
        The local wave's fold (below it no buckled wave exists in that picture).
    how : str
        "periodic strut" (ε = 0) or "full numerics" (ε > 0).
    wall_time_s : float
    """

    value: float
    error: float
    one_harmonic: float
    fold: float
    how: str
    wall_time_s: float


def maxwell_load(problem=None, *, eps=None, eta=None, medium="quartic", us=None, geometric=False, tol=1e-6,
                 **keywords) -> MaxwellLoad:
    """The Maxwell load (see the module docstring).

    Parameters
    ----------
    problem : Problem, optional
        The problem whole (its load is ignored: it is the unknown); or give it by keyword, as :func:`mtlib.solve`
        takes it, without ``phi``: ``eps``, ``eta``, ``medium``, ``us``, ``geometric`` and the medium's own parameters.
    tol : float
        The relative accuracy of each full-numerics solve (ε > 0); the root is found to tol/10 in the load.

    Returns
    -------
    MaxwellLoad
        ``value`` and ``error`` (which bounds it), the one-harmonic prediction and the local fold.

    Raises
    ------
    ValueError
        A medium that is not subcritical (no Maxwell load: a stiffening one buckles supercritically, one that never
        stiffens has no bounded buckled state), a scene other than the semi-infinite rod, or a buckled state that
        ceases to exist before its energy reaches the straight rod's.
    """
    t0 = time.perf_counter()
    check_tol(tol)
    if problem is None:
        problem, rest = problem_of(2.0, eps, eta, medium, us, geometric, keywords, reserved=("tol",))
    else:
        problem, rest = problem_of(problem, eps, eta, medium, us, geometric, keywords)
    if rest:
        raise ValueError(f"unknown keyword(s) {sorted(rest)}; allowed: the medium's own parameters")
    params = problem.params
    if not problem.scene.is_default():
        raise ValueError(f"maxwell_load treats the semi-infinite rod (and the infinite strut at eps=0); this scene has "
                         f"{' and '.join(problem.scene.parts())}")
    if not subcritical(params):
        raise ValueError(f"medium {params.medium!r} is not subcritical at these parameters (it does not soften first, "
                         "or never stiffens): it has no Maxwell load")
    wave = local_wave(params)
    if params.eps == 0:
        value, error = strut_maxwell_load(params)
        how = "periodic strut"
    else:
        value, error = _rod_maxwell_load(params, tol, wave)
        how = "full numerics"
    return MaxwellLoad(value=value, error=error, one_harmonic=wave.maxwell, fold=wave.fold, how=how,
                       wall_time_s=time.perf_counter() - t0)


def _buckled_energy(params, phi, tol):
    """(the buckled state's energy, its error, v(0)) at load ``phi``, or None where the solve finds no buckled state."""
    from ..methods.full.ground_state import state_row
    from ..methods.full.solve import solve_full

    s = solve_full(replace(params, phi=phi), tol=tol)
    rows = [r for r in s.info.get("stable_states") or [state_row(s)] if r["state"] == "buckled"]
    if not rows:
        return None
    v0 = float(s.v[0]) if s.info.get("state") == "buckled" and s.v is not None else math.nan
    return rows[0]["energy"], abs(rows[0]["energy_error"] or 0.0), v0


def _rod_maxwell_load(params, tol, wave) -> tuple[float, float]:
    """The Maxwell load of the semi-infinite rod (ε > 0) by the full numerics (see the module docstring)."""
    hi = 2.0 - 1e-3
    top = _buckled_energy(params, hi, tol)
    if top is None or top[0] >= 0:
        raise ValueError(f"medium {params.medium!r} at eps={params.eps}: no buckled state of lower energy than the "
                         f"straight rod just below the threshold (phi = {hi}); no Maxwell load below it")
    step = 0.02 * (2.0 - wave.fold)
    while True:  # down from hi in growing steps; where the buckled state is gone, back to hi with a shorter step
        lo = max(hi - step, wave.fold)
        low = _buckled_energy(params, lo, tol)
        if low is None:
            if step < 1e-6:
                raise ValueError(f"medium {params.medium!r} at eps={params.eps}: the buckled state ceases to exist "
                                 f"near phi = {hi:.6g} while its energy is still below the straight rod's: no Maxwell "
                                 "load (the straight rod is never the ground state where both exist)")
            step /= 4
            continue
        if low[0] > 0:
            break
        hi, top, step = lo, low, 2 * step
    energy = {}

    def f(phi):
        e = _buckled_energy(params, phi, tol)
        if e is None:
            raise ValueError(f"the buckled state ceased to exist at phi = {phi:.6g} inside the bracket")
        energy[phi] = e
        return e[0]

    xtol = tol * hi / 10
    root = brentq(f, lo, hi, xtol=xtol, rtol=1e-15)
    e, e_err, v0 = energy.get(root) or _buckled_energy(params, root, tol)
    slope = abs(v0) if math.isfinite(v0) and v0 != 0 else abs(low[0] - top[0]) / (hi - lo)
    return root, (e_err + abs(e)) / slope + xtol
