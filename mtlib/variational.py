"""The variational method and the asymptotic formulas, with the same result type as the numerics.

``solve_variational`` minimises the exact closed-form energy of the ansatz
u = ψ e^{−x/Λ} sin(qx) (derived by :mod:`mtlib.symbolic`, evaluated through the lambdified
kernels of :mod:`mtlib.kernels`). The energy is E = a2(Λ, q) ψ² + a4(Λ, q) ψ⁴, so ψ is eliminated
exactly (ψ² = −a2/(2a4) where a2 < 0, E = −a2²/(4a4)) and only (Λ, q) are searched for.

``solve_asymptotic`` evaluates the paper's closed formulas Λ = √(12η/ε), ψ = √(4(φ−φc)/(3η)),
φc = 2 + 4/Λ², q = 1, as derived by SymPy (``symbolic.asymptotic_results``).

Both sample their profile on a grid and pass it through :func:`mtlib.analysis.analyse`, so that
``amplitude``, ``decay_length`` … mean exactly what they mean for the full numerics.

>>> r = solve_variational(Params(phi=2.5, eps=0.1, eta=1.0))
>>> r.method, r.info["state"], round(r.info["Lambda"], 4), round(r.info["q"], 4)
('variational', 'buckled', 12.2496, 1.0433)
"""
from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np

from . import analysis
from .model import Params
from .result import Solution

#: default sampling of the ansatz profile (points per wavelength 2π/q)
POINTS_PER_WAVELENGTH = 64


def _require_polynomial_quartic_medium(params: Params, method: str) -> None:
    from . import model

    if params.medium != "quartic":
        import sympy as sp

        w = model.medium_expression(params)
        try:
            poly = sp.Poly(w, model.u)
        except sp.PolynomialError:
            poly = None
        if poly is None or poly.degree() > 4:
            raise ValueError(f"method {method!r} needs a medium polynomial of degree <= 4 in u (the ansatz energy "
                             f"is then a2 ψ² + a4 ψ⁴); medium {params.medium!r} is not: use method='newton'")


def _check_coupling(params: Params, method: str) -> None:
    if params.eps == 0:
        raise ValueError(f"parameter eps=0.0 is out of range for method {method!r}: without longitudinal coupling the "
                         "buckled state does not decay (Λ → ∞); allowed: eps > 0")


@lru_cache(maxsize=4)
def _profile_kernels(geometric: bool):
    """Lambdified u(x) and v(x) of the ansatz, v from the closed form of ``symbolic``."""
    import sympy as sp

    from . import model, symbolic

    shortening = symbolic.shortening_expansion(4) if geometric else model.SHORTENING
    v_expr = symbolic.ansatz_shortening_profile(shortening)
    args = (model.x, symbolic.psi, symbolic.Lambda, symbolic.q)
    return (sp.lambdify(args, symbolic.ansatz(), "numpy", cse=True),
            sp.lambdify(args, v_expr, "numpy", cse=True))


@lru_cache(maxsize=1)
def ansatz_onset() -> float:
    """The load above which the ansatz family buckles: inf over Λ of φc(Λ) (= lim Λ→∞, i.e. 2)."""
    import sympy as sp

    from . import symbolic

    pc, _ = symbolic.threshold_series(2)
    return float(sp.limit(pc, symbolic.Lambda, sp.oo))


def _grid(decay: float, q: float, tol: float, points_per_wavelength: int) -> np.ndarray:
    # the far end where the envelope has fallen to tol/100 of its start: the fit window sees a quiet tail
    length = decay * math.log(100.0 / tol) + 4 * math.pi / q
    n = int(math.ceil(length / (2 * math.pi / q) * points_per_wavelength)) + 1
    return np.linspace(0.0, length, n)


def _sampled_solution(params, method, psi, lam, q, energy, tol, ppw, info, t0, extra_error=None, message=""):
    """Sample the ansatz profile, analyse it at two resolutions, return the Solution."""
    u_fn, v_fn = _profile_kernels(params.geometric)
    x = _grid(lam, q, tol, ppw)
    u, v = u_fn(x, psi, lam, q), v_fn(x, psi, lam, q)
    res = analysis.analyse(x, u)
    # sampling error of the analysis: the same profile analysed on a grid twice as coarse, same window
    xc = x[::2]
    coarse = analysis.analyse(xc, u_fn(xc, psi, lam, q), window=res["fit_window"])
    err = {k: abs(res[k] - coarse[k]) for k in ("amplitude", "envelope_prefactor", "decay_length", "wavenumber")}
    err["energy"] = 1e-12 * abs(energy)
    for k, val in (extra_error or {}).items():
        err[k] = max(err.get(k, 0.0), val)
    info = dict(info, fit_window=res["fit_window"], n_peaks=res["n_peaks"], state="buckled")
    return Solution(params=params, method=method, x=x, u=u, v=v, energy=float(energy),
                    amplitude=res["amplitude"], envelope_prefactor=res["envelope_prefactor"],
                    decay_length=res["decay_length"], wavenumber=res["wavenumber"], converged=True,
                    error_estimate=err, grid_points=x.size, domain_length=float(x[-1]),
                    wall_time_s=time.perf_counter() - t0, message=message, info=info)


def _straight(params, method, t0, onset, message):
    x = np.linspace(0.0, 2 * math.pi, 3)
    zeros = np.zeros_like(x)
    return Solution(params=params, method=method, x=x, u=zeros, v=zeros, energy=0.0, amplitude=0.0,
                    envelope_prefactor=0.0, decay_length=0.0, wavenumber=0.0, converged=True,
                    error_estimate={k: 0.0 for k in ("amplitude", "envelope_prefactor", "decay_length",
                                                     "wavenumber", "energy")},
                    grid_points=x.size, domain_length=float(x[-1]), wall_time_s=time.perf_counter() - t0,
                    message=message, info={"state": "straight", "onset": onset})


def _scan_guess(phi: float, eps: float, eta: float, geometric: bool):
    """(Λ, q) of the lowest reduced energy −a2²/(4a4) on a grid (Λ logarithmic, q linear).

    The first-order formulas are a poor start near threshold (their Λ correction 4ε/(3ηδ) blows up as
    δ = φ − 2 → 0), and the reduced energy is flat in Λ there: a scan finds the right basin, the
    root solve then pins the minimum.
    """
    from .kernels import ansatz_coefficient_kernels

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


def solve_variational(params: Params, *, tol: float = 1e-4, points_per_wavelength: int = POINTS_PER_WAVELENGTH,
                      guess=None) -> Solution:
    """Minimise the exact ansatz energy over (ψ, Λ, q); ``info`` holds ``psi``, ``Lambda``, ``q``.

    Below the ansatz's onset (φ <= 2, see :func:`ansatz_onset`) the answer is the straight rod.
    ``guess`` = (Λ, q) for warm starts along a sweep.
    """
    from .kernels import minimise_ansatz

    t0 = time.perf_counter()
    _require_polynomial_quartic_medium(params, "variational")
    _check_coupling(params, "variational")
    onset = ansatz_onset()
    if params.phi <= onset:
        return _straight(params, "variational", t0, onset,
                         f"phi={params.phi} <= {onset}: the ansatz energy is minimised by the straight rod")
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
                         "move phi further above 2 or use method='newton'") from None
    info = {"psi": best["psi"], "Lambda": best["Lambda"], "q": best["q"], "onset": onset}
    return _sampled_solution(params, "variational", best["psi"], best["Lambda"], best["q"], best["energy"], tol,
                             points_per_wavelength, info, t0)


@lru_cache(maxsize=1)
def _asymptotic_kernels():
    import sympy as sp

    from . import model, symbolic

    res = symbolic.asymptotic_results()
    args = (model.phi, model.eps, model.eta)
    fns = [sp.lambdify(args, res[k], "numpy") for k in ("Lambda", "psi", "phi_c")]
    corr = symbolic.first_order_corrections()
    first = [sp.lambdify(args, corr[k], "numpy") for k in ("Lambda", "psi", "q")]
    return fns, first


def solve_asymptotic(params: Params, *, tol: float = 1e-4, points_per_wavelength: int = POINTS_PER_WAVELENGTH) -> Solution:
    """The closed asymptotic formulas, sampled as a profile ψ e^{−x/Λ} sin x.

    A medium other than the quartic one enters through its effective η (the u⁴ coefficient of its
    small-u expansion). ``error_estimate`` includes the size of the first-order corrections
    (``symbolic.first_order_corrections``): the truncation error of the formulas themselves, not a
    rounding error — it is what separates them from the exact ansatz minimum.
    """
    t0 = time.perf_counter()
    _check_coupling(params, "asymptotic")
    eta = params.eta_effective
    if not eta > 0:
        raise ValueError(f"medium {params.medium!r} has effective eta={eta} <= 0 (it softens): the asymptotic "
                         "formulas need eta > 0; use method='newton'")
    from .symbolic import asymptotic_eta

    eta_asym = asymptotic_eta(params)  # the geometric shortening acts, near threshold, as η → η + φc/2
    (lam_fn, psi_fn, pc_fn), first = _asymptotic_kernels()
    phi_c = float(pc_fn(params.phi, params.eps, eta_asym))
    if params.phi <= phi_c:
        return _straight(params, "asymptotic", t0, phi_c,
                         f"phi={params.phi} <= phi_c={phi_c:.6g}: below the asymptotic threshold the rod is straight")
    lam, psi, q = float(lam_fn(params.phi, params.eps, eta_asym)), float(psi_fn(params.phi, params.eps, eta_asym)), 1.0
    # the leading-order energy at its minimum: E = a2 ψ² + a4 ψ⁴ evaluated with the exact coefficients
    from .kernels import ansatz_coefficient_kernels

    k = ansatz_coefficient_kernels("quartic", params.geometric)
    energy = float(k["a2"](lam, q, params.phi, params.eps, eta) * psi**2 + k["a4"](lam, q, params.phi, params.eps, eta) * psi**4)
    extra = {}
    if not params.geometric:
        lam1, psi1, q1 = (float(f(params.phi, params.eps, eta)) for f in first)
        extra = {"decay_length": abs(lam1 - lam), "wavenumber": abs(q1 - q),
                 "amplitude": abs(psi1 - psi), "envelope_prefactor": abs(psi1 - psi)}
    info = {"psi": psi, "Lambda": lam, "q": q, "phi_c": phi_c, "eta_used": eta_asym}
    return _sampled_solution(params, "asymptotic", psi, lam, q, energy, tol, points_per_wavelength, info, t0,
                             extra_error=extra,
                             message="error_estimate includes the truncation error (first-order corrections)")
