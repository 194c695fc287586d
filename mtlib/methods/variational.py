"""The variational method: the exact closed-form energy of the ansatz, minimised.

``solve_variational`` minimises the exact closed-form energy of the ansatz
u = ψ e^{−x/Λ} sin(qx) (derived by :mod:`mtlib.symbolic`, evaluated through the lambdified
kernels of :mod:`mtlib.symbolic.kernels`). The energy is E = a2(Λ, q) ψ² + a4(Λ, q) ψ⁴, so ψ is eliminated
exactly (ψ² = −a2/(2a4) where a2 < 0, E = −a2²/(4a4)) and only (Λ, q) are searched for.

The profile is sampled on a grid and measured by :func:`mtlib.analysis.analyse` (through
:meth:`Solution.from_profile <mtlib.methods.solution.Solution.from_profile>`), so that ``amplitude``,
``decay_length`` … mean exactly what they mean for the full numerics. :mod:`.asymptotic` shares the
sampling (``sampled_solution``).

>>> r = solve_variational(Params(phi=2.5, eps=0.1, eta=1.0))
>>> r.method, r.info["state"], round(r.info["Lambda"], 4), round(r.info["q"], 4)
('variational', 'buckled', 12.2496, 1.0433)
"""
from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np

from ..analysis import profile as analysis
from ..model import Params, check_grid, check_points_per_wavelength
from . import newton, registry
from .registry import held_to_tol
from .registry import USE_FULL
from .conditions import coupled, first, polynomial, stiffening
from .solution import Solution

NAME = "variational"
#: default sampling of the ansatz profile (points per wavelength 2π/q)
POINTS_PER_WAVELENGTH = 64


@lru_cache(maxsize=4)
def _profile_kernels(geometric: bool):
    """Lambdified u(x) and v(x) of the ansatz, v from the closed form of ``symbolic``."""
    import sympy as sp

    import mtlib.model as model

    import mtlib.symbolic as symbolic

    shortening = symbolic.shortening_expansion(4) if geometric else model.SHORTENING
    v_expr = symbolic.ansatz_shortening_profile(shortening)
    args = (model.x, symbolic.psi, symbolic.Lambda, symbolic.q)
    return (sp.lambdify(args, symbolic.ansatz(), "numpy", cse=True),
            sp.lambdify(args, v_expr, "numpy", cse=True))


@lru_cache(maxsize=1)
def ansatz_onset() -> float:
    """The load above which the ansatz family buckles: inf over Λ of φc(Λ) (= lim Λ→∞, i.e. 2)."""
    import sympy as sp

    import mtlib.symbolic as symbolic

    pc, _ = symbolic.threshold_series(2)
    return float(sp.limit(pc, symbolic.Lambda, sp.oo))


def _grid(decay: float, q: float, tol: float, points_per_wavelength: int) -> np.ndarray:
    # the far end where the envelope has fallen to tol/100 of its start: the fit window sees a quiet tail
    length = decay * math.log(100.0 / tol) + 4 * math.pi / q
    n = check_grid(length / (2 * math.pi / q) * points_per_wavelength + 2, what=f"the sampled profile (length "
                   f"{length:.3g} = Λ ln(100/tol) + 2 wavelengths, Λ = {decay:.3g}, {points_per_wavelength} points "
                   "per wavelength)", fix="raise eps or lower eta (a shorter decay length), raise tol, or lower "
                   "points_per_wavelength")
    return np.linspace(0.0, length, n - 1)


def ansatz_fields(psi: float, lam: float, q: float) -> dict:
    """The fields of ψ e^{−x/Λ} sin(qx), in closed form.

    Its crests sit where tan(qx) = qΛ, a half wavelength π/q apart, at heights ψ e^{−x/Λ} qΛ/√(1 + q²Λ²): an
    exact exponential. So the envelope fit returns Λ and the prefactor ψqΛ/√(1 + q²Λ²) exactly, the crest
    spacing gives q, and max|u| is the first crest. (The sampled profile's analysis agrees to its sampling
    error; these are what it converges to.)

    >>> f = ansatz_fields(0.5, 30.0, 1.0)
    >>> round(f["amplitude"], 6), f["decay_length"], f["wavenumber"]
    (0.474757, 30.0, 1.0)
    """
    x1 = math.atan(q * lam) / q
    crest = q * lam / math.sqrt(1.0 + (q * lam) ** 2)
    return {"amplitude": abs(psi) * math.exp(-x1 / lam) * crest, "envelope_prefactor": abs(psi) * crest,
            "decay_length": lam, "wavenumber": q}


def sampled_solution(params, method, psi, lam, q, energy, tol, ppw, info, t0, extra_error=None, message="",
                     parameter_error=None):
    """The Solution of the ansatz ψ e^{−x/Λ} sin(qx): its fields in closed form (:func:`ansatz_fields`), the
    profile sampled for plots and for the force along the rod.

    ``parameter_error`` = (δ ln Λ, δq, δψ/ψ): how far (Λ, q, ψ) may be from the method's exact answer; the
    fields' error estimates are their change under that perturbation (and at least 1e-14 relative).
    """
    u_fn, v_fn = _profile_kernels(params.geometric)
    x = _grid(lam, q, tol, ppw)
    u, v = u_fn(x, psi, lam, q), v_fn(x, psi, lam, q)
    fields = ansatz_fields(psi, lam, q)
    dl, dq, dpsi = parameter_error if parameter_error is not None else (0.0, 0.0, 0.0)
    moved = ansatz_fields(psi * (1 + dpsi), lam * math.exp(dl), q + dq)
    err = {k: max(abs(moved[k] - fields[k]), 1e-14 * abs(fields[k])) for k in fields}
    err["energy"] = 1e-12 * abs(energy)
    for k, val in (extra_error or {}).items():
        err[k] = max(err.get(k, 0.0), val)
    measured = dict(analysis.analyse(x, u), **fields)  # the fit window and crest count of the sample
    return Solution.from_profile(params, method, x, u, v, energy=energy, measured=measured, error_estimate=err,
                                 message=message, info=info, started=t0)


def straight_ansatz(params, method, t0, onset, message):
    """The straight rod, for the ansatz-based methods (a token grid of one wavelength)."""
    return Solution.straight(params, method, np.linspace(0.0, 2 * math.pi, 3), onset_load=onset, message=message,
                             started=t0)


def _scan_guess(phi: float, eps: float, eta: float, geometric: bool):
    """(Λ, q) of the lowest reduced energy −a2²/(4a4) on a grid (Λ logarithmic, q linear).

    The first-order formulas are a poor start near threshold (their Λ correction 4ε/(3ηδ) blows up as
    δ = φ − 2 → 0), and the reduced energy is flat in Λ there: a scan finds the right basin, the
    root solve then pins the minimum.
    """
    from ..symbolic.kernels import ansatz_coefficient_kernels

    k = ansatz_coefficient_kernels("quartic", geometric)
    # q spans the fixed-Λ optimum near threshold (q ≈ 1) up to √(φ/2), where the ψ² term is lowest far above it
    lam, q = np.meshgrid(np.geomspace(1.0, 1e5, 300), np.linspace(0.5, max(2.0, 1.5 * math.sqrt(phi / 2)), 61))
    with np.errstate(over="ignore", invalid="ignore"):
        a2, a4 = k["a2"](lam, q, phi, eps, eta), k["a4"](lam, q, phi, eps, eta)
        reduced = np.where((a2 < 0) & (a4 > 0), -a2**2 / (4 * np.where(a4 > 0, a4, 1.0)), np.inf)
    i = np.unravel_index(int(np.argmin(reduced)), reduced.shape)
    if not np.isfinite(reduced[i]):
        raise ValueError(f"no buckled state of the ansatz at phi={phi}, eps={eps}, eta={eta} for 1 <= Lambda <= 1e5; "
                         "raise phi or eps")
    return float(lam[i]), float(q[i])


@held_to_tol
def solve_variational(params: Params, *, tol: float = 1e-4, points_per_wavelength: int = POINTS_PER_WAVELENGTH,
                      guess=None, model_error: bool = True) -> Solution:
    """Minimise the exact ansatz energy over (ψ, Λ, q); ``info`` holds ``psi``, ``Lambda``, ``q``.

    Below the ansatz's onset (φ <= 2, see :func:`ansatz_onset`) the answer is the straight rod.
    ``guess`` = (Λ, q) for warm starts along a sweep. ``error_estimate`` is the minimiser's error plus, with
    ``model_error`` (default), the ansatz's own error bounded through the envelope model, a different reduction
    with a measured bound: |variational − exact| <= |variational − envelope| + the envelope's estimate
    (``_with_model_error``; it costs one envelope solve). ``model_error=False`` skips it and the message says so.
    """
    sol = _solve(params, tol, points_per_wavelength, guess)
    if sol.info.get("state") != "buckled":
        return sol
    if model_error:
        return _with_model_error(sol, params, tol)
    sol.message = ((sol.message + "; ") if sol.message else "") + (
        "error_estimate is the minimiser's error only: the ansatz's own error is not estimated (model_error=False)")
    return sol


def _with_model_error(sol: Solution, params: Params, tol: float) -> Solution:
    from .envelope import solve_envelope

    try:
        env = solve_envelope(params, tol=max(tol, 1e-4))
    except ValueError as exc:
        sol.message = (sol.message + "; " if sol.message else "") + f"the ansatz's own error is not estimated ({exc})"
        return sol
    for f in sol.error_estimate:
        sol.error_estimate[f] += abs(getattr(sol, f) - getattr(env, f)) + env.error_estimate[f]
    sol.info["model_error_via"] = env.method
    sol.message = ((sol.message + "; ") if sol.message else "") + (
        "error_estimate includes the ansatz's own error, bounded through the envelope model")
    return sol


def _solve(params: Params, tol, points_per_wavelength, guess) -> Solution:
    from ..symbolic.kernels import minimise_ansatz

    t0 = time.perf_counter()
    check_points_per_wavelength(points_per_wavelength)
    onset = ansatz_onset()
    if params.phi <= onset:
        return straight_ansatz(params, NAME, t0, onset,
                         f"phi={params.phi} <= {onset}: the ansatz energy is minimised by the straight rod")
    if not params.medium_type.is_polynomial(4):
        return _solve_polynomial(params, tol, points_per_wavelength, t0, onset)
    eta = params.eta_effective
    extra = ()  # media with degree <= 4 reduce to the quartic form with eta_effective
    best = None

    def quiet():  # root steps may probe huge Λ (overflow warnings); the result is checked afterwards
        return np.errstate(over="ignore", invalid="ignore", divide="ignore")

    if guess is not None:  # a warm start (e.g. the previous point of a sweep); the scan is the fallback
        try:
            with quiet():
                best = minimise_ansatz(params.phi, params.eps, eta, guess=guess, geometric=params.geometric, extra=extra)
        except ValueError:
            best = None
    try:
        if best is None:
            with quiet():
                best = minimise_ansatz(params.phi, params.eps, eta, guess=_scan_guess(params.phi, params.eps, eta, params.geometric),
                                       geometric=params.geometric, extra=extra)
    except ValueError as exc:
        raise ValueError(f"variational method failed at phi={params.phi}, eps={params.eps}, eta={eta}: {exc}; "
                         f"move phi further above 2 or {USE_FULL}") from None
    info = {"psi": best.psi, "Lambda": best.Lambda, "q": best.q, "onset_load": onset}
    return sampled_solution(params, NAME, best.psi, best.Lambda, best.q, best.energy, tol,
                            points_per_wavelength, info, t0, parameter_error=_parameter_error(params, eta, best))


@lru_cache(maxsize=None)
def _ansatz_kernel():
    """:func:`mtlib.symbolic.kernels.ansatz_energy_kernel` under a time budget (a user's medium of high degree drives
    the SymPy integration: u**2/2 + u**4/4 + u**64/64 took 57 s unbounded); a refusal is remembered."""
    from ..model.expression import budgeted
    from ..symbolic.kernels import ansatz_energy_kernel

    return budgeted("ansatz energy (the closed-form integral of each term of W over the ansatz, and its gradient)")(
        ansatz_energy_kernel)


def _solve_polynomial(params: Params, tol, ppw, t0, onset) -> Solution:
    """A polynomial medium of any degree: E(ψ, Λ, q) = Σ a_2k ψ^2k in closed form (``symbolic.exact_energy``
    integrates every term), minimised over (ln ψ, ln Λ, q) by Newton on the exact gradient kernel with a
    finite-difference Hessian of it, from the medium's adiabatic state (its amplitude at the load and
    e-folding length) and q = 1; the last Newton correction
    is the parameter error (the minimiser's, not the ansatz's own)."""
    from .adiabatic import adiabatic_state

    from ..model.expression import BudgetError

    try:
        energy, gradient = _ansatz_kernel()(params.medium, params.geometric)
    except BudgetError as exc:
        raise BudgetError(f"{exc}; or {USE_FULL}, which needs no closed form") from None
    pars = tuple(params.parameter(n) for n in energy.args[3:])
    st = adiabatic_state(params)  # the local wave's amplitude at the load and its e-folding length
    z = [math.log(float(st.A[0])), math.log(st.length_to(math.exp(-1))), 1.0]

    def grad(z):  # in (ln ψ, ln Λ, q)
        psi, lam, q = math.exp(z[0]), math.exp(z[1]), z[2]
        g = np.array(gradient(psi, lam, q, *pars), dtype=float)
        return g * np.array([psi, lam, 1.0])

    from scipy.optimize import minimize

    f = lambda z: float(energy(math.exp(z[0]), math.exp(z[1]), z[2], *pars))  # noqa: E731
    H = np.full((3, 3), np.nan)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            r = minimize(f, z, jac=grad, method="BFGS", options={"gtol": 1e-13, "maxiter": 500})
            z, H, step = newton.polish(grad, r.x)  # Newton with a central-difference Hessian of the exact gradient
    except (OverflowError, np.linalg.LinAlgError):  # the search ran off to ψ or Λ beyond a double: no minimum found
        z = np.full(3, np.nan)
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(H)) and np.all(np.linalg.eigvalsh(H) > 0)):
        raise ValueError(f"variational method found no minimum of the ansatz energy for medium {params.medium!r}; "
                         f"{USE_FULL}")
    psi, lam, q = math.exp(z[0]), math.exp(z[1]), float(z[2])
    info = {"psi": psi, "Lambda": lam, "q": q, "onset_load": onset}
    return sampled_solution(params, NAME, psi, lam, q, f(z), tol, ppw, info, t0,
                            parameter_error=(abs(step[1]), abs(step[2]), abs(step[0])))


def _parameter_error(params, eta, best):
    """(δ ln Λ, δq, δψ/ψ) of the minimum found: the root solve's last Newton correction, and what it moves ψ
    (ψ² = −a2/(2a4) at the corrected (Λ, q)) by."""
    from ..symbolic.kernels import ansatz_coefficient_kernels

    dl, dq = (float(c) for c in best.correction)
    k = ansatz_coefficient_kernels("quartic", params.geometric)
    lam, q = best.Lambda * math.exp(dl), best.q + dq
    a2, a4 = (float(k[n](lam, q, params.phi, params.eps, eta)) for n in ("a2", "a4"))
    psi = math.sqrt(-a2 / (2 * a4)) if a2 < 0 < a4 else math.inf
    return dl, dq, abs(psi / best.psi - 1.0)


registry.register(registry.Method(
    name=NAME, rank=3, family="reduced", run=solve_variational, interactive=True, auto_tols=(1e-4,),
    warm_start=lambda info: {"guess": (info["Lambda"], info["q"])},
    summary="the exact energy of the ansatz ψ e^{−x/Λ} sin(qx), minimised over ψ, Λ, q (~3 ms)",
    supports=lambda p: first(stiffening(p), polynomial(p, NAME), coupled(p, NAME)),
    style=dict(marker="o", markersize=9, linestyle="none", markerfacecolor="none", label="variational")))
