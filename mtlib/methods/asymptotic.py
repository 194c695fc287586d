"""The asymptotic method: the paper's closed formulas, sampled as a profile like every other method.

``solve_asymptotic`` evaluates Λ = √(12η/ε), ψ = √(4(φ−φc)/(3η)), φc = 2 + 4/Λ², q = 1, as derived by
SymPy (:func:`mtlib.symbolic.asymptotic_results`); the profile ψ e^{−x/Λ} sin x is sampled and measured
as the variational one is (:func:`.variational.sampled_solution`).

>>> from mtlib.model import Params
>>> r = solve_asymptotic(Params(phi=2.5, eps=0.01, eta=1.0))
>>> round(r.info["Lambda"], 3), r.info["q"]
(34.641, 1.0)
"""
from __future__ import annotations

import time

from ..model import Params, check_points_per_wavelength
from . import registry
from .registry import held_to_tol
from .registry import USE_FULL
from .conditions import coupled, first, quartic_first_term, stiffening
from .variational import POINTS_PER_WAVELENGTH, sampled_solution, straight_ansatz

NAME = "asymptotic"
#: the first-order corrections estimate the formulas' truncation only in size: against the full numerics the actual
#: error is up to several times them, and the estimate is this factor times them (benchmarks/RESULTS.md, "Why the
#: constants are what they are")
TRUNCATION_SAFETY = 10.0


def _asymptotic_kernels():
    from ..symbolic.asymptotics import asymptotic_functions

    f = asymptotic_functions("numpy")
    return [f[k] for k in ("Lambda", "psi", "phi_c")], [f[f"first_{k}"] for k in ("Lambda", "psi", "q")]


@held_to_tol
def solve_asymptotic(params: Params, *, tol: float = 1e-4, points_per_wavelength: int = POINTS_PER_WAVELENGTH):
    """The closed asymptotic formulas, sampled as a profile ψ e^{−x/Λ} sin x.

    A medium other than the quartic one enters through its effective η (the u⁴ coefficient of its
    small-u expansion). ``error_estimate`` includes the size of the first-order corrections
    (``symbolic.first_order_corrections``, the energy at the corrected parameters): the truncation error of the
    formulas themselves — what separates them from the exact ansatz minimum —, and for a medium other than the
    quartic polynomial the relative size of its beyond-quartic terms at the amplitude ψ. Between φ = 2 and the
    asymptotic threshold φc the formulas' straight rod is returned with the amplitude and energy they give with the
    threshold at 2 as its error (``_below_threshold``); below 2 the rod is straight, exactly.
    """
    from ..symbolic import asymptotic_eta
    from ..symbolic.kernels import ansatz_coefficient_kernels

    t0 = time.perf_counter()
    check_points_per_wavelength(points_per_wavelength)
    eta = params.eta_effective

    eta_asym = asymptotic_eta(params)  # the geometric shortening acts, near threshold, as η → η + φc/2
    (lam_fn, psi_fn, pc_fn), first = _asymptotic_kernels()
    phi_c = float(pc_fn(params.phi, params.eps, eta_asym))
    if params.phi <= 2.0:
        return straight_ansatz(params, NAME, t0, 2.0,
                               f"phi={params.phi} <= 2: the straight rod is stable (its linearised operator "
                               "d4 + phi d2 + 1 does not depend on the coupling)")
    if params.phi <= phi_c:
        return _below_threshold(params, t0, phi_c, eta_asym)
    lam, psi, q = float(lam_fn(params.phi, params.eps, eta_asym)), float(psi_fn(params.phi, params.eps, eta_asym)), 1.0
    # the leading-order energy at its minimum: E = a2 ψ² + a4 ψ⁴ evaluated with the exact coefficients
    k = ansatz_coefficient_kernels("quartic", params.geometric)
    energy = float(k["a2"](lam, q, params.phi, params.eps, eta) * psi**2 + k["a4"](lam, q, params.phi, params.eps, eta) * psi**4)
    extra = {}
    if not params.geometric:
        lam1, psi1, q1 = (float(f(params.phi, params.eps, eta)) for f in first)
        if lam1 > 0:
            e1 = float(k["a2"](lam1, q1, params.phi, params.eps, eta) * psi1**2
                       + k["a4"](lam1, q1, params.phi, params.eps, eta) * psi1**4)
        else:  # the first-order Λ carries the factor 3/2 − φ/4: at φ >= 6 it is not positive, the expansion has left
            lam1, e1 = 0.0, energy + abs(energy)  # its range, and the truncation is estimated as the whole value
        extra = {k: TRUNCATION_SAFETY * v for k, v in (
            ("decay_length", abs(lam1 - lam)), ("wavenumber", abs(q1 - q)), ("energy", abs(e1 - energy)),
            ("amplitude", abs(psi1 - psi)), ("envelope_prefactor", abs(psi1 - psi)))}
    beyond = _beyond_quartic(params, psi, eta)
    if beyond:
        fields = {"decay_length": lam, "wavenumber": q, "energy": energy, "amplitude": psi, "envelope_prefactor": psi}
        extra = {f: extra.get(f, 0.0) + beyond * abs(v) for f, v in fields.items()}
    info = {"psi": psi, "Lambda": lam, "q": q, "phi_c": phi_c, "eta_used": eta_asym}
    return sampled_solution(params, NAME, psi, lam, q, energy, tol, points_per_wavelength, info, t0,
                             extra_error=extra,
                             message="error_estimate includes the truncation error (first-order corrections)")


def _below_threshold(params: Params, t0: float, phi_c: float, eta: float):
    """2 < φ <= φc: the formulas predict a straight rod, but the continuum buckles from φ = 2 (its linearised
    operator does not see the coupling). The answer is the formulas' straight rod with an honest estimate: the
    amplitude and energy the formulas give when their threshold is moved to 2 (ψ = √(4(φ − 2)/(3η)); measured
    at φ = 2.01, ε = 0.1, η = 1: estimate 0.115 against the true max|u| 0.033)."""
    (lam_fn, psi_fn, _), _ = _asymptotic_kernels()
    shifted = params.phi + (phi_c - 2.0)  # the same distance above the formulas' threshold as φ is above 2
    from ..symbolic.kernels import ansatz_coefficient_kernels

    psi = float(psi_fn(shifted, params.eps, eta))
    lam = float(lam_fn(shifted, params.eps, eta))
    k = ansatz_coefficient_kernels("quartic", params.geometric)
    energy = float(k["a2"](lam, 1.0, shifted, params.eps, eta) * psi**2 + k["a4"](lam, 1.0, shifted, params.eps, eta) * psi**4)
    sol = straight_ansatz(params, NAME, t0, phi_c,
                          f"phi={params.phi} <= phi_c={phi_c:.6g}: the formulas predict a straight rod, but the "
                          "continuum buckles from phi = 2; error_estimate is the amplitude and energy they give "
                          f"with the threshold at 2 ({USE_FULL} for the state)")
    beyond = 1.0 + _beyond_quartic(params, psi, params.eta_effective)  # a medium other than its u⁴ truncation
    sol.error_estimate.update(amplitude=psi * beyond, envelope_prefactor=psi * beyond, energy=abs(energy) * beyond)
    return sol


def _beyond_quartic(params: Params, psi: float, eta: float) -> float:
    """How much a medium other than the quartic polynomial differs from its u⁴ truncation at the amplitude ψ:
    |N(ψ) − 3ηψ⁴/32| / (3ηψ⁴/32), N the exact averaged nonlinearity (0 for the quartic polynomial)."""
    if params.medium_type.is_polynomial(4):
        return 0.0
    from ..symbolic.averaged import averaged_kernel

    N, _, _ = averaged_kernel(params.medium_type.expression, params.medium_type.values(params))
    quartic = 3 * eta * psi**4 / 32
    return abs(float(N(psi)) - quartic) / quartic


registry.register(registry.Method(
    name=NAME, rank=4, family="reduced", run=solve_asymptotic, interactive=True, auto_tols=(1e-4,),
    summary="the paper's closed formulas Λ = √(12η/ε), ψ = √(4(φ−φc)/(3η)), φc = 2 + 4/Λ² (~1 ms)",
    supports=lambda p: first(stiffening(p), quartic_first_term(p, NAME), coupled(p, NAME)), style=dict(linestyle="--", label="asymptotic")))
