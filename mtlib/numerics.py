"""The full numerics: minimise the discretised energy, with scene sizing, refinement error estimates,
onset detection, several starts, and the paper's conjugate gradient as a baseline.

``solve_full(params, *, tol, method, **options) -> Solution`` is what ``mtlib.solve`` calls for
the methods "newton" (default: exact banded Newton, see :mod:`mtlib.numerics_discrete`),
"cg" (the paper's nonlinear conjugate gradient) and "lbfgs".

The pipeline of one solve:

1. **Scene** (``choose_scene``): the expected decay length Λ = √(12η/ε) (η the medium's
   effective quartic coefficient, corrected for the geometric nonlinearity) and the wavelength
   2π fix the domain L = Λ ln(10/tol) + 2·2π (so the envelope has fallen below tol/10 of the
   amplitude at the far end) and the grid: h = min(0.2, 5√tol) for the coarse level, h/2 for the
   reported one (the second-order error constant is ≈ 0.1–0.2 h² in relative terms).
2. **Onset** (``onset_load``): if φ does not exceed the load at which the discretised straight
   rod loses stability, the answer is u ≡ 0 (``info['state'] = 'straight'``, converged).
3. **Starts** on a cheap grid (h = 0.2): the asymptotic ansatz ψ e^{-x/Λ} sin x and a
   longer-decaying variant (2Λ), plus ``initial=`` (x, u) if given (warm start); each minimised
   and checked for stability; the lowest energy wins, and starts that ended in a different state
   are reported.
4. **Grid sequencing**: the chosen state is interpolated to the coarse and the reported grids
   (Newton needs a few steps on each). The far end is checked: if |u| in the last 10 % of the
   rod exceeds tol·amplitude, L is doubled (up to ``max_length``).
5. **Error estimate**: the coarse grid (h), the reported grid (h/2) and a doubled domain (2L at h)
   give, for every quantity Q, |Q_{h/2} − Q_h|/3 (Richardson, second order) + |Q_{2L} − Q_L|,
   all analysed in the same fit window.

>>> from mtlib.model import Params
>>> s = solve_full(Params(phi=2.5, eps=0.1, eta=1.0), tol=1e-3)
>>> s.converged, s.info["state"], round(s.amplitude, 2)
(True, 'buckled', 0.66)
>>> s.error_estimate["amplitude"] < 1e-3 * s.amplitude
True
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline

from . import analysis
from .model import Params
from .numerics_discrete import PROBLEMS, Discretisation
from .numerics_solvers import (certify_positive_definite, newton_minimise, onset_load, scipy_minimise,
                               smallest_eigenvalue)
from .result import Solution

__all__ = ["solve_full", "choose_scene", "asymptotic_estimates", "onset_load", "discrete_onset",
           "Discretisation", "METHODS", "ERROR_FIELDS"]

METHODS = ("newton", "cg", "lbfgs")
#: quantities that carry an error estimate
ERROR_FIELDS = ("energy", "amplitude", "envelope_prefactor", "decay_length", "wavenumber")
#: the grid of the starts and of the stability check
START_SPACING = 0.2
#: iteration budget of the screening starts (all but the first), per minimiser
SCREENING_BUDGET = {"newton": 25, "cg": 20000, "lbfgs": 20000}


@lru_cache(maxsize=1)
def _asymptotic_functions():
    """Lambdified asymptotic formulas of ``mtlib.symbolic`` (Λ, ψ, φc)."""
    import sympy as sp

    from . import model as M
    from .symbolic import asymptotic_results

    res = asymptotic_results()
    args = (M.phi, M.eps, M.eta)
    return {k: sp.lambdify(args, res[k], modules="math") for k in ("Lambda", "psi", "phi_c")}


def asymptotic_estimates(params: Params) -> dict:
    from .symbolic import asymptotic_eta

    """The asymptotic Λ, ψ and φc for ``params`` (η: the medium's effective quartic coefficient).

    ψ is NaN below the asymptotic threshold; Λ is infinite for ε = 0.

    >>> e = asymptotic_estimates(Params(phi=2.5, eps=0.01, eta=1.0))
    >>> round(e["Lambda"], 3), round(e["phi_c"], 5)
    (34.641, 2.00333)
    """
    f = _asymptotic_functions()
    eta = params.eta_effective
    if eta <= 0:
        raise ValueError(f"medium {params.medium!r} softens (effective eta = {eta:g} <= 0): the buckling is subcritical "
                         "and the small-slope model has no bounded buckled state to size a scene for; use a medium "
                         "that stiffens (effective eta > 0), see mtlib.media.describe")
    eta = asymptotic_eta(params)
    if params.eps == 0:
        lam, phic = math.inf, 2.0
    else:
        lam = float(f["Lambda"](params.phi, params.eps, eta))
        phic = float(f["phi_c"](params.phi, params.eps, eta))
    psi = math.sqrt(4 * (params.phi - phic) / (3 * eta)) if params.phi > phic else math.nan
    return {"Lambda": lam, "psi": psi, "phi_c": phic, "eta": eta}


def choose_scene(params: Params, tol: float, *, max_length=2e4) -> dict:
    """Domain length and grid for ``params`` at relative accuracy ``tol`` (see the module docstring).

    >>> sc = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-4)
    >>> round(sc["length"], 1), sc["spacing"]
    (146.8, 0.025)
    """
    if not (0 < tol < 1):
        raise ValueError(f"parameter tol={tol!r} is out of range; allowed: 0 < tol < 1")
    est = asymptotic_estimates(params)
    lam = est["Lambda"]
    # Near the onset the decay length is set by the distance to it, not by ε/η: the envelope's
    # curvature term A'² against (φ−2)A²/4 gives a length ~2/√(φ−2), which outgrows √(12η/ε) for
    # φ − 2 ≲ ε/(3η). A domain sized from √(12η/ε) alone is then too short, and its own (L-dependent)
    # onset sits close enough to φ to change the answer; 8/(φ−2) keeps a factor √2 in hand.
    if params.phi > 2 and math.isfinite(lam):
        lam = math.sqrt(lam**2 + 8.0 / (params.phi - 2.0))
    wavelength = 2 * math.pi
    length = min(lam * math.log(10 / tol) + 2 * wavelength, max_length) if math.isfinite(lam) else max_length
    coarse = min(START_SPACING, 5 * math.sqrt(tol))
    return {"length": float(length), "coarse_spacing": coarse, "spacing": coarse / 2,
            "expected_decay_length": lam, "wavelength": wavelength, "max_length": max_length}


def adiabatic_profile(x, phi, eps, eta, spacing=0.0, *, onset=2.0, stretch=1.0, amplitude_cap=None) -> dict:
    """The buckled state in the local (adiabatic) approximation, sampled at ``x``: a start that has
    the right phase over hundreds of wavelengths.

    A wave A sin θ(x) under the local compression P(x) = φ − ε∫₀ˣ v has the energy per unit length
    ¼A²(Q² + 1 − P Q) + (3/32)ηA⁴ (Q = q² in the continuum), so Q = P/2 and A² = (4/3η)(P²/4 − 1);
    the mean shortening ⟨½u'²⟩ = ¼qA² then closes P'' = εP(P²/4 − 1)/(6η), whose solution decaying
    to P = 2 is exact in closed form: (P−2)/(P+2) = r₀ e^{−x/ℓ}, r₀ = (φ−2)/(φ+2), ℓ = √(3η/ε)
    (so A ∝ e^{−x/Λ}, Λ = 2ℓ = √(12η/ε), the paper's decay length, with A(0)² = 16r₀/(3η(1−r₀)²)).

    Why this and not ψe^{−x/Λ} sin x: the local wavenumber runs from √(φ/2) at the load to 1 in the
    tail, and on a grid of spacing h the discrete wave has (4/h²)sin²(qh/2) = Q instead of q² = Q:
    a fixed q = 1 is out of phase by O(Λ) radians when Λ ≫ 1, which Newton can only unwind one
    damped step at a time (the cause of the non-convergence at ε/η = 1e-4). ``spacing`` > 0 gives the
    grid's own wavenumber; ``stretch`` multiplies ℓ (a longer-decaying start); ``onset`` is used just
    above a discrete onset below 2 (r₀ from φ − onset then); ``amplitude_cap`` bounds A (a stiffening
    medium's singular strain).

    >>> a = adiabatic_profile(np.array([0.0, 10.0]), 2.5, 0.01, 1.0)
    >>> round(float(a["A"][0]), 4), round(float(a["q"][0]), 4), round(a["decay_length"], 2)
    (0.866, 1.118, 34.64)
    """
    x = np.asarray(x, dtype=float)
    excess = max(phi - 2.0, phi - onset, 1e-8)
    r0 = excess / (4.0 + excess)
    ell = stretch * math.sqrt(3 * eta / eps) if eps > 0 else math.inf
    r = r0 * np.exp(-x / ell)
    P = 2 * (1 + r) / (1 - r)
    A = np.sqrt(16 * r / (3 * eta)) / (1 - r)
    if amplitude_cap is not None:
        A = np.minimum(A, amplitude_cap)
    Q = P / 2
    if spacing > 0:
        q = (2 / spacing) * np.arcsin(np.minimum(0.5 * spacing * np.sqrt(Q), 1.0))
    else:
        q = np.sqrt(Q)
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(x))]) if x.size > 1 else 0 * x
    return {"u": A * np.sin(theta), "A": A, "q": q, "theta": theta, "P": P, "decay_length": 2 * ell}


def _adiabatic_start(d: Discretisation, params: Params, est: dict, onset: float, stretch=1.0):
    """The adiabatic profile on d's grid as an optimisation vector (mirrored for the symmetric problem)."""
    cap = 0.8 * params.us if params.medium == "stiffening" else None
    prof = adiabatic_profile(d.x, params.phi, _eps_for_scene(params, est, d.length), est["eta"], d.h,
                             onset=onset, stretch=stretch, amplitude_cap=cap)["u"]
    if d.problem == "symmetric":
        prof = prof + prof[::-1]
    prof[[0, -1]] = 0.0
    y = prof[1:-1]
    return np.concatenate([y, [0.0]]) if d.free_shift else y.copy()


def _eps_for_scene(params, est, length):
    # without coupling (ε = 0) nothing sets a decay length: use one that fits the domain
    return params.eps if params.eps > 0 else 12 * est["eta"] / (length / 4) ** 2


def _phase_warp(params, est, h_from, h_to):
    """A map X(x) with u_to(x) ≈ u_from(X(x)): the same phase on two grids whose discrete waves differ.

    Each grid's wave obeys (4/h²)sin²(qh/2) = Q(x) (see ``adiabatic_profile``), so a profile copied
    point by point between grids h and h/2 slips by O(h²)·L radians — many wavelengths on a long rod.
    Q(x) from the adiabatic profile is enough: the ratio q_to/q_from depends on Q only weakly.
    Returns None when the spacings agree (nothing to correct).
    """
    if abs(h_from - h_to) <= 1e-12 * h_to:
        return None

    def warp(x):
        eps = _eps_for_scene(params, est, max(float(x[-1]), 1.0))
        ratio = (adiabatic_profile(x, params.phi, eps, est["eta"], h_to)["q"]
                 / adiabatic_profile(x, params.phi, eps, est["eta"], h_from)["q"])
        return x[0] + np.concatenate([[0.0], np.cumsum(0.5 * (ratio[1:] + ratio[:-1]) * np.diff(x))])

    return warp


def _intervals(length, spacing):
    return max(8, int(math.ceil(length / spacing)))


@lru_cache(maxsize=256)
def _onset_of(params_at_zero_load: Params, length: float, intervals: int, problem: str) -> float:
    return onset_load(Discretisation(params_at_zero_load, length, intervals, problem))


def _cached_onset(params: Params, length, intervals, problem) -> float:
    """``onset_load`` of a grid, cached: it does not depend on φ (H(φ) = A − φK at u = 0), so a load
    sweep or a continuation on one scene computes it once."""
    return _onset_of(replace(params, phi=0.0), float(length), int(intervals), problem)


def discrete_onset(params: Params, length: float, spacing: float, problem="one_end") -> float:
    """The onset load of the straight rod on the grid (length, spacing): see ``onset_load``."""
    return onset_load(Discretisation(params, length, _intervals(length, spacing), problem))


def _resample(x_from, u_from, d: Discretisation, warp=None, *, from_both_ends=True):
    """Interpolate a profile onto d's grid (zero beyond its end: the far field is quiet).

    ``warp`` (from ``_phase_warp``) maps d's nodes to the points of the source profile that carry
    the same phase; for the symmetric problem it is applied from each end towards the middle.
    """
    spline = CubicSpline(x_from, u_from, bc_type="natural")
    xs = d.x
    if warp is not None:
        if d.problem == "symmetric" and from_both_ends:
            half = d.x <= d.length / 2
            xs = np.empty_like(d.x)
            xs[half] = warp(d.x[half])
            xs[~half] = x_from[-1] - warp((d.length - d.x[~half])[::-1])[::-1]
        else:
            xs = warp(d.x)
    inside = (xs >= x_from[0]) & (xs <= x_from[-1])
    u = np.where(inside, spline(np.clip(xs, x_from[0], x_from[-1])), 0.0)
    y = u[1:-1]
    return np.concatenate([y, [0.0]]) if d.free_shift else y


def _extend(x_from, u_from, d: Discretisation, warp=None):
    """Start for a longer domain: the one-end profile continued by zero; for the symmetric problem
    the half at x = 0 placed at both ends with the original parity (mirror-symmetric or not)."""
    if d.problem != "symmetric":
        return _resample(x_from, u_from, d, warp)
    length = x_from[-1]
    half = x_from <= length / 2
    parity = 1.0 if np.sum(u_from * u_from[::-1]) >= 0 else -1.0
    left = d.full_u(_resample(x_from[half], u_from[half], d, warp, from_both_ends=False))
    u = left + parity * left[::-1]
    y = u[1:-1]
    return np.concatenate([y, [0.0]]) if d.free_shift else y


def _minimise(d, y0, method, check_stability, options):
    if method == "newton":
        return newton_minimise(d, y0, check_stability=check_stability,
                               maxiter=options.get("maxiter", 100), time_limit=options.get("time_limit"))
    return scipy_minimise(d, y0, method=method, check_stability=check_stability,
                          maxiter=options.get("maxiter", 20000), time_limit=options.get("time_limit"),
                          gtol=options.get("gtol", 1e-6))


def _quantities(d, r, window):
    u = d.full_u(r["y"])
    a = analysis.analyse(d.x, u, window=window)
    a["energy"] = r["energy"]
    return a


def _same_state(d, ya, yb, rel=1e-3):
    """Whether two minimisers are the same state up to the mirror symmetry u -> -u."""
    ua, ub = d.full_u(ya), d.full_u(yb)
    scale = max(np.max(np.abs(ua)), np.max(np.abs(ub)), 1e-300)
    return min(np.max(np.abs(ua - ub)), np.max(np.abs(ua + ub))) <= rel * scale


def _straight(params, d, tol, method, t0, onset, est, scene, problem):
    x = d.x
    zero = np.zeros_like(x)
    info = dict(state="straight", onset_load=onset, phi_c_asymptotic=est["phi_c"],
                onset_minus_phi_c=onset - est["phi_c"], problem=problem, scene=scene,
                lambda_min=None, message_detail="phi <= onset load of the discretised straight rod")
    err = {k: 0.0 for k in ERROR_FIELDS}
    err["decay_length"] = err["wavenumber"] = math.nan
    return Solution(params=params, method=method, x=x, u=zero, v=zero.copy(), energy=0.0, amplitude=0.0,
                    envelope_prefactor=0.0, decay_length=math.nan, wavenumber=math.nan, converged=True,
                    error_estimate=err, grid_points=x.size, domain_length=d.length,
                    wall_time_s=time.perf_counter() - t0,
                    message=(f"straight rod: phi={params.phi} <= onset {onset:.6f} of the discretised problem "
                             f"(asymptotic phi_c = {est['phi_c']:.6f})"), info=info)


def solve_full(params: Params, *, tol: float = 1e-4, method: str = "newton", problem: str = "one_end",
               length: float | None = None, spacing: float | None = None, initial=None,
               refine: bool = True, max_length: float = 2e4, **options) -> Solution:
    """Minimise the discretised energy for ``params`` to relative accuracy ``tol``.

    Options: ``method`` "newton" | "cg" | "lbfgs"; ``problem`` "one_end" (load at x = 0, v(L) = 0)
    or "symmetric" (the paper's loads at both ends); ``length`` / ``spacing`` override the scene;
    ``initial`` = (x, u) adds a warm start; ``refine=False`` skips the refinement solves (then
    ``error_estimate`` holds NaN); ``maxiter`` and ``time_limit`` (s, per minimisation) cap the
    minimisers — reaching a cap gives ``converged=False`` and says so in ``message``.

    ``info`` keys: state ('buckled' | 'straight'), onset_load, phi_c_asymptotic,
    onset_minus_phi_c, problem, scene, iterations (per level), gradient_norm, newton_step,
    lambda_min (smallest eigenvalue of H/h on the stability grid), lambda_min_grid_points,
    lambda_min_rayleigh (Rayleigh quotient of that eigenvector on the reported grid: an upper
    bound of its λ_min), stable_certified (True: the Hessian on the reported grid is proven positive
    definite by a banded Cholesky factorisation; False: lambda_min is then that grid's own), starts (name, energy, converged, lambda_min, same_state), ended_elsewhere
    (names of starts that ended in another state), far_end_ratio, domain_doublings, fit_window,
    levels (quantities on the coarse / reported / doubled-domain grids), observed_order (from the
    energies of the three grids h, h/2, h/4 when ``observed_order=True``).

    >>> from mtlib.model import Params
    >>> solve_full(Params(phi=1.5, eps=0.1, eta=1.0)).info["state"]
    'straight'
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise ValueError(f"parameter method={method!r} is unknown; allowed: {list(METHODS)}")
    if problem not in PROBLEMS:
        raise ValueError(f"parameter problem={problem!r} is unknown; allowed: {list(PROBLEMS)}")
    if not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise ValueError(f"parameter tol={tol!r} is out of range; allowed: 0 < tol < 1")
    for name, val in (("length", length), ("spacing", spacing)):
        if val is not None and not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ValueError(f"parameter {name}={val!r} is out of range; allowed: a finite number > 0")
    unknown = set(options) - {"maxiter", "time_limit", "gtol", "observed_order", "warm_only"}
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)}; allowed: maxiter, time_limit, gtol, observed_order, "
                         "warm_only")
    est = asymptotic_estimates(params)
    scene = choose_scene(params, tol, max_length=max_length)
    if length is not None:
        scene["length"] = float(length)
    if spacing is not None:
        scene["spacing"] = float(spacing)
        scene["coarse_spacing"] = 2 * float(spacing)
    L = scene["length"]
    h_fine, h_coarse = scene["spacing"], scene["coarse_spacing"]
    h_start = max(h_coarse, min(START_SPACING, h_coarse * 4))
    if L < 4 * 2 * math.pi:
        raise ValueError(f"domain length {L:.3g} is too short; allowed: at least 4 wavelengths (8π)")
    if L / h_fine > 2e7:
        raise ValueError(f"the grid would have {L / h_fine:.3g} points; allowed: at most 2e7 (raise tol or spacing)")

    # --- onset: the straight rod below it
    onset = _cached_onset(params, L, _intervals(L, h_coarse), problem)
    if params.phi <= onset:
        d_f = Discretisation(params, L, _intervals(L, h_fine), problem)
        return _straight(params, d_f, tol, method, t0, onset, est, scene, problem)

    # --- starts on the cheap grid: the adiabatic profile (the right phase over many wavelengths),
    # a longer-decaying variant, and a warm start if given
    d_s = Discretisation(params, L, _intervals(L, h_start), problem)
    starts = [("ansatz", _adiabatic_start(d_s, params, est, onset)),
              ("ansatz_long", _adiabatic_start(d_s, params, est, onset, stretch=2.0))]
    if initial is not None:
        xi, ui = (np.asarray(a, dtype=float) for a in initial)
        if xi.shape != ui.shape or xi.ndim != 1 or xi.size < 4 or not np.all(np.isfinite(ui)):
            raise ValueError("initial must be (x, u): two finite 1-d arrays of the same length (>= 4 points)")
        # a profile on a uniform grid is taken as that grid's discrete solution: correct its phase
        steps = np.diff(xi)
        uniform = np.all(steps > 0) and np.ptp(steps) <= 1e-9 * steps.mean()
        warp = _phase_warp(params, est, float(steps.mean()), d_s.h) if uniform else None
        warm = ("initial", _resample(xi, ui, d_s, warp))
        starts = [warm] if options.get("warm_only") else [warm] + starts
    elif options.get("warm_only"):
        raise ValueError("option warm_only=True needs initial=(x, u)")
    results = []
    for k, (name, y0) in enumerate(starts):
        # the first start is the one expected to be right; the others only look for a lower state
        # and get a screening budget (a far start on a long rod crawls along the soft decay-length
        # mode for hundreds of damped steps before it gets anywhere)
        opts = options if k == 0 else dict(options, maxiter=min(options.get("maxiter", 100), SCREENING_BUDGET[method]))
        r = _minimise(d_s, y0, method, True, opts)
        results.append((name, r))
    best_name, best = min(results, key=lambda nr: nr[1]["energy"])
    start_info = []
    for name, r in results:
        start_info.append(dict(name=name, energy=r["energy"], converged=r["converged"], lambda_min=r["lambda_min"],
                               same_state=bool(_same_state(d_s, r["y"], best["y"]))))
    elsewhere = [s["name"] for s in start_info if not s["same_state"] and s["converged"]]
    unfinished = [s["name"] for s in start_info[1:] if not s["converged"] and s["name"] != best_name]
    lam_min, lam_grid = best["lambda_min"], d_s.N + 1

    # --- grid sequencing to the coarse and reported grids; grow the domain if the far end is loud
    doublings = 0
    x_prev, u_prev, h_prev = d_s.x, d_s.full_u(best["y"]), d_s.h
    levels_info = {}
    while True:
        d_c = d_s if (abs(h_coarse - h_start) < 1e-12 and d_s.length == L) else Discretisation(
            params, L, _intervals(L, h_coarse), problem)
        warp = _phase_warp(params, est, h_prev, d_c.h)
        r_c = best if d_c is d_s else _minimise(d_c, _extend(x_prev, u_prev, d_c, warp), method, False, options)
        d_f = Discretisation(params, L, _intervals(L, h_fine), problem)
        y0_f = _resample(d_c.x, d_c.full_u(r_c["y"]), d_f, _phase_warp(params, est, d_c.h, d_f.h))
        r_f = _minimise(d_f, y0_f, method, False, options)
        u_f = d_f.full_u(r_f["y"])
        amp = float(np.max(np.abs(u_f)))
        tail = d_f.x >= 0.9 * L
        if problem == "symmetric":
            tail = np.abs(d_f.x - L / 2) <= 0.05 * L
        far = float(np.max(np.abs(u_f[tail]))) / amp if amp > 0 else 0.0
        if far <= tol or 2 * L > max_length or length is not None:  # an explicit length is kept
            break
        doublings += 1
        x_prev, u_prev, h_prev = d_f.x, u_f, d_f.h
        L = 2 * L

    qf = analysis.analyse(d_f.x, u_f)
    window = qf["fit_window"]
    qf["energy"] = r_f["energy"]
    # The start and coarse grids only carry the state to the reported grid, which is minimised to its
    # own small gradient norm: convergence is judged there (and by the stability check below). An
    # intermediate grid that stopped at its iteration cap is still reported in the message.
    converged = bool(r_f["converged"] and (far <= tol or length is not None))
    msgs = [f"reported grid: {r_f['message']}"]
    if not best["converged"]:
        msgs.append(f"start grid (intermediate): {best['message']}")
    if not r_c["converged"]:
        msgs.append(f"coarse grid (intermediate): {r_c['message']}")
    if far > tol:
        why = "the given length is kept" if length is not None else "max_length reached"
        msgs.append(f"far end not quiet: |u| there is {far:.1e} of the amplitude at L={L:.4g} ({why})")
    if elsewhere:
        msgs.append(f"start(s) {elsewhere} ended in another state; kept '{best_name}' (lowest energy)")
    if unfinished:
        msgs.append(f"screening start(s) {unfinished} unfinished within their budget, at higher energy than "
                    f"'{best_name}'")

    # --- stability on the reported grid: Rayleigh quotient of the start-grid soft mode (cheap)
    try:
        vec = best.get("soft_mode")
        if vec is None:
            lam_min, vec = smallest_eigenvalue(d_s, best["y"], return_vector=True)
        vfull = np.concatenate([[0.0], vec[: d_s.n_u], [0.0]])
        w = _resample(d_s.x, vfull, d_f, _phase_warp(params, est, d_s.h, d_f.h))
        if d_f.free_shift:
            w[-1] = vec[-1] if d_s.free_shift else 0.0
        lam_ray = float(np.sum(w * d_f.hessp(r_f["y"], w)) / np.sum(w * w) / d_f.h)
    except Exception as exc:  # pragma: no cover - reported, not hidden
        lam_ray = math.nan
        msgs.append(f"stability check failed: {exc}")
    # --- stability on the reported grid itself: an O(N) certificate (banded Cholesky of H_B ⪯ H);
    # where it cannot prove it, the smallest eigenvalue there (shift-invert, a few banded solves)
    certified = certify_positive_definite(d_f, r_f["y"])
    if not certified:
        lam_f = smallest_eigenvalue(d_f, r_f["y"])
        lam_min, lam_grid = lam_f, d_f.N + 1
    if lam_min is not None and lam_min < -1e-8:
        converged = False
        msgs.append(f"the state found is unstable (smallest Hessian eigenvalue {lam_min:.2e})")

    # --- refinement error estimate
    err = {k: math.nan for k in ERROR_FIELDS}
    levels_info["reported"] = dict(length=L, intervals=d_f.N, **{k: qf[k] for k in ERROR_FIELDS})
    if refine:
        qc = _quantities(d_c, r_c, window)
        d_2L = Discretisation(params, 2 * L, _intervals(2 * L, h_coarse), problem)
        y0 = _extend(d_c.x, d_c.full_u(r_c["y"]), d_2L)
        r_2L = _minimise(d_2L, y0, method, False, options)
        q2L = _quantities(d_2L, r_2L, window)
        for k in ERROR_FIELDS:
            err[k] = abs(qf[k] - qc[k]) / 3 + abs(q2L[k] - qc[k])
        levels_info["coarse"] = dict(length=L, intervals=d_c.N, **{k: qc[k] for k in ERROR_FIELDS})
        levels_info["doubled_domain"] = dict(length=2 * L, intervals=d_2L.N, **{k: q2L[k] for k in ERROR_FIELDS})
        if not r_2L["converged"]:
            msgs.append(f"doubled-domain grid: {r_2L['message']}")
        rel = {k: err[k] / abs(qf[k]) for k in ("amplitude", "decay_length") if qf[k]}
        worst = max(rel.values()) if rel else math.nan
        if worst > tol:
            msgs.append(f"estimated relative error {worst:.1e} exceeds tol={tol:g}")
    observed = None
    if options.get("observed_order"):
        d_q = Discretisation(params, L, _intervals(L, h_fine / 2), problem)
        r_q = _minimise(d_q, _resample(d_f.x, u_f, d_q, _phase_warp(params, est, d_f.h, d_q.h)), method, False,
                        options)
        e1, e2, e3 = r_c["energy"], r_f["energy"], r_q["energy"]
        observed = math.log2(abs(e1 - e2) / abs(e2 - e3)) if e2 != e3 else math.inf

    info = dict(state="buckled", onset_load=onset, phi_c_asymptotic=est["phi_c"],
                onset_minus_phi_c=onset - est["phi_c"], problem=problem, scene=scene,
                iterations={"start": best["iterations"], "coarse": r_c["iterations"], "reported": r_f["iterations"]},
                gradient_norm=r_f["gradient_norm"], newton_step=r_f.get("newton_step"),
                lambda_min=lam_min, lambda_min_grid_points=lam_grid, lambda_min_rayleigh=lam_ray,
                stable_certified=certified,
                starts=start_info, ended_elsewhere=elsewhere, unfinished_starts=unfinished, best_start=best_name, far_end_ratio=far,
                domain_doublings=doublings, fit_window=qf["fit_window"], n_peaks=qf["n_peaks"],
                levels=levels_info, observed_order=observed)
    return Solution(params=params, method=method, x=d_f.x, u=u_f, v=d_f.v(r_f["y"]), energy=qf["energy"],
                    amplitude=qf["amplitude"], envelope_prefactor=qf["envelope_prefactor"],
                    decay_length=qf["decay_length"], wavenumber=qf["wavenumber"], converged=converged,
                    error_estimate=err, grid_points=d_f.N + 1, domain_length=L,
                    wall_time_s=time.perf_counter() - t0, message="; ".join(msgs), info=info)
