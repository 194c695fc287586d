"""The envelope model's solve: three levels, the error estimate, the message and the Solution."""
from __future__ import annotations

import math
import time

import numpy as np

from ...model import Params, check_points_per_wavelength, check_tol
from ..conditions import coupled, quartic_leading
from ..registry import held_to_tol
from ..solution import ERROR_FIELDS as _FIELDS
from ..solution import Solution
from .error_estimate import MODEL_ERROR_SAFETY, pick_fields, refinement, wavenumber_shift_gain
from .grid import check_budget, extent, scales
from .kernels import envelope_onset
from .levels import level, quantities
from .medium import effective_eta, eta_profile_of

__all__ = ["NAME", "POINTS_PER_WAVELENGTH", "solve_envelope"]

#: sampling of the reconstructed u = A sin x (points per wavelength 2π)
POINTS_PER_WAVELENGTH = 64
NAME = "envelope"


@held_to_tol
def solve_envelope(params: Params, *, tol: float = 1e-4, nodes_per_scale: int | None = None,
                   length: float | None = None, points_per_wavelength: int = POINTS_PER_WAVELENGTH,
                   refine: bool = True, guess=None, profile=None, scene=None, **options) -> Solution:
    """Minimise the envelope energy F[A] on the slow scale and report u = A(x) sin x.

    ``tol`` sets the domain length (the envelope falls to ~tol/100 of its start at the far end) and the
    resolution (the coarse level's nodes per local scale, n ≈ 0.35/√tol, at least ``NODES_PER_SCALE``).
    Three solves: the coarse level (n), the reported level (2n: every spacing halved) and the doubled
    domain (n, 2L); ``error_estimate`` is, for each field, the discretisation error |reported − coarse| +
    |doubled − coarse| *plus* the model's own truncation, ``MODEL_ERROR_SAFETY`` × the relative
    wavenumber-shift gain × |field| (≈ (φ − 2)/2 relative: the envelope is an expansion about the threshold,
    and its estimate says so).
    ``grid_points`` is the node count of the reported solve (the cost), not the size of the sampled
    profile ``x`` (``info['sample_points']``).

    Options: ``nodes_per_scale`` and ``length`` override the choices from ``tol``; ``refine=False`` skips
    the two refinement solves (``error_estimate`` then holds NaN); ``guess`` = (X, A) warm-starts Newton;
    ``profile={"eta": "1 + 9*exp(-x/40)"}`` lets the quartic medium's η vary along the rod where the slow-scale
    reduction is measured to hold (η evaluated at the elements, :func:`eta_profile_of`; the scalar ``eta`` is the far
    field's). ``scene``: a :class:`mtlib.model.scene.Scene` of those two (its ``length`` and ``profile``; the registry
    passes the scene whole, and the method's ``scenes`` refuses every other field).

    ``info``: state, onset, eta_used, xi (load boundary layer), Lambda_exponential, A0_exponential,
    nodes_per_scale, levels (per-level numbers), iterations, gradient_norm, lambda_min (the eigenvalue of
    the reduced Hessian over the lumped mass nearest 0: > 0 at a minimum), A (the envelope at the
    nodes X), X, slope_at_load (A'(0) from the nodes: → 0), fit_window, n_peaks, sample_points,
    model_error (``energy``: ∫A²(φ − εW − 2)²/16, the energy a local wavenumber shift would gain — the
    model's leading truncation, which this model does not have; measured 3–5× the actual energy error),
    discretisation_error (the refinement part of ``error_estimate``, per field).

    >>> from mtlib.model import Params
    >>> solve_envelope(Params(phi=1.9, eps=0.01, eta=1.0)).info["state"]
    'straight'
    """
    t0 = time.perf_counter()
    if scene is not None:
        if length is not None or profile is not None:
            raise ValueError("give length and profile in the scene, not beside it")
        length, profile = scene.length, scene.profile and dict(scene.profile)
    _check_options(params, tol, nodes_per_scale, length, points_per_wavelength, options)
    eta, note = effective_eta(params)
    onset = envelope_onset()
    if params.phi <= onset:
        return _straight(params, t0, onset, f"phi={params.phi} <= {onset}: the envelope energy is minimised by the "
                         "straight rod (A ≡ 0)" + (f"; {note}" if note else ""), {"eta_used": eta})
    a0, lam, xi = scales(params, eta)
    if length is None and not quartic_leading(params):
        # a finite buckled zone and then an exponential tail (measured): the medium's adiabatic state sets the extent
        from ..adiabatic import adiabatic_state

        st = adiabatic_state(params)
        lam = st.length_to(math.exp(-1))
        length = max(st.zone_end + lam * math.log(100 / tol), 8 * math.pi)
    L, n = extent(tol, length, nodes_per_scale, lam, xi)
    check_budget(L * (2 if refine else 1), n, xi, lam, points_per_wavelength)
    eta_profile = eta_profile_of(params, profile, 2 * L if refine else L, lam)
    coarse = level(params, eta, L, xi, lam, n, guess, eta_profile=eta_profile)
    reported = level(params, eta, L, xi, lam, n, (coarse.problem.X, coarse.A), refinements=1,
                     eta_profile=eta_profile)
    prob, A, it = reported.problem, reported.A, reported.result
    sampled = quantities(reported, points_per_wavelength, params.geometric)
    res, x, u, v = sampled.fields, sampled.x, sampled.u, sampled.v
    levels = {"reported": dict(nodes=prob.M + 1, length=L, **pick_fields(res))}
    err = {k: math.nan for k in _FIELDS}
    converged = it.converged and coarse.result.converged
    if refine:
        ref = refinement(params, eta, L, xi, lam, n, coarse, res, points_per_wavelength, eta_profile)
        err = ref.error
        levels.update(ref.levels)
        converged = converged and ref.doubled.converged
    model_error = wavenumber_shift_gain(params, prob, A)
    discretisation = dict(err)
    err = {k: err[k] + MODEL_ERROR_SAFETY * model_error / abs(res["energy"]) * abs(res[k]) for k in _FIELDS}
    lam_min = prob.smallest_eigenvalue(A)
    stable = lam_min > 0
    info = {"state": "buckled" if res["amplitude"] > 0 else "straight", "onset_load": onset, "eta_used": eta,
            "xi": xi, "Lambda_exponential": lam, "A0_exponential": a0, "nodes_per_scale": 2 * n, "levels": levels,
            "iterations": it.iterations, "gradient_norm": it.gradient_norm, "lambda_min": lam_min,
            "X": prob.X, "A": A, "slope_at_load": float((A[1] - A[0]) / prob.h[0]), "fit_window": res["fit_window"],
            "n_peaks": res["n_peaks"], "sample_points": int(x.size),
            "model_error": {"energy": model_error}, "discretisation_error": discretisation}
    return Solution.from_profile(params, NAME, x, u, v, energy=res["energy"], measured=res, error_estimate=err,
                                 converged=bool(converged and stable), message=_message(it, prob, L, lam_min, note),
                                 info=info,
                                 grid_points=prob.M + 1, domain_length=L, started=t0)


def _message(it, prob, L, lam_min, note):
    msg = (f"envelope model: Newton |grad| {it.gradient_norm:.1e} after {it.iterations} steps on "
           f"{prob.M + 1} nodes (L = {L:.4g}); error_estimate is the discretisation error plus the model's "
           "truncation (MODEL_ERROR_SAFETY x the wavenumber-shift gain)")
    if not lam_min > 0:
        msg += f"; NOT a minimum (lambda_min = {lam_min:.3g})"
    return msg + (f"; {note}" if note else "")


def _check_options(params, tol, nodes_per_scale, length, points_per_wavelength, options):
    if options:
        raise ValueError(f"unknown option(s) {sorted(options)} for method 'envelope'; allowed: nodes_per_scale, "
                         "length, points_per_wavelength, refine, guess")
    check_tol(tol)
    reason = coupled(params, NAME)
    if reason:
        raise ValueError(reason)
    if nodes_per_scale is not None and not (isinstance(nodes_per_scale, int) and nodes_per_scale >= 2):
        raise ValueError(f"parameter nodes_per_scale={nodes_per_scale!r} is out of range; allowed: an integer >= 2")
    if length is not None and not (isinstance(length, (int, float)) and math.isfinite(length) and length > 0):
        raise ValueError(f"parameter length={length!r} is out of range; allowed: a finite number > 0")
    check_points_per_wavelength(points_per_wavelength)


def _straight(params, t0, onset, message, info=None):
    return Solution.straight(params, NAME, np.linspace(0.0, 2 * math.pi, 3), onset_load=onset, message=message,
                             info=info, started=t0)
