"""How the medium enters the envelope model: the η of its scales, and a profile of η along the rod."""
from __future__ import annotations

import math

import numpy as np

from ...model import Params
from ..registry import USE_FULL
from .kernels import geometric_share

__all__ = ["effective_eta", "MIN_PROFILE_SCALE", "eta_profile_of"]


def effective_eta(params: Params):
    """η of the envelope's scales (plateau amplitude, decay length) and a note on how the medium enters.

    A quartic polynomial W is its own expansion: η = η_eff (with the geometric shortening, η_geo = η_eff + φc/2,
    its leading effect near threshold). Any other W enters exactly through its averaged nonlinearity N(A)
    (``medium_kernels``); η is then the local one, 8N'(a₀)/(3a₀³) at the plateau amplitude a₀ (N'(a₀)/a₀ =
    (φ − 2)/2): the quartic with the same restoring force there, used only to size the grid and the start.
    """
    notes = []
    if params.medium_type.is_polynomial(4):
        eta = params.eta_effective
    else:
        eta = _local_eta(params)
        notes.append(f"medium {params.medium!r} enters through its exact averaged nonlinearity <W(A sin θ)> − A²/4 "
                     f"(local eta {eta:.6g} at the plateau sizes the grid)")
    if params.geometric:
        import sympy as sp

        import mtlib.symbolic as symbolic

        expr = symbolic.asymptotic_results()["eta_geometric"]
        eta_geo = symbolic.asymptotic_eta(params)
        notes.append(f"geometric shortening enters as eta -> {sp.sstr(expr)} = {eta_geo:.6g} (its leading "
                     "effect near threshold)")
        eta = eta_geo if params.medium_type.is_polynomial(4) else eta + geometric_share(params)
    if not (math.isfinite(eta) and eta > 0):
        raise ValueError(f"method 'envelope' needs an effective eta > 0 (a stiffening medium); medium "
                         f"{params.medium!r} has eta_effective={eta}: {USE_FULL}")
    return eta, "; ".join(notes)


def _local_eta(params: Params) -> float:
    from ...symbolic.averaged import averaged_kernel
    from ..adiabatic import amplitude_at

    excess = max(params.phi - 2.0, 1e-12)
    a0 = float(amplitude_at(params, np.array([4 * excess]), 4 * excess)[0])
    _, dN, _ = averaged_kernel(params.medium_type.expression, params.medium_type.values(params))
    return 8 * float(dN(a0)) / (3 * a0**3)


#: the fastest a profile of η may vary for the envelope model: its local scale |η/η'| at least this (in ℓ0), the
#: fastest checked against the full numerics, where the envelope's estimate still bounds its error (the model's own
#: truncation at the load's η, not the profile's speed). Faster is not measured: refused (benchmarks/RESULTS.md, "Why
#: the constants are what they are")
MIN_PROFILE_SCALE = 2.0


def eta_profile_of(params: Params, profile, length: float, lam: float):
    """η(X) of a ``profile`` for the envelope model, or None; refused with the reason where the reduction fails: a
    parameter other than the quartic medium's η, or a profile that varies faster than ``MIN_PROFILE_SCALE`` (the
    envelope averages W over one wavelength with η held fixed across it; measured to hold down to that scale)."""
    if not profile:
        return None
    from ...model.scene import profile_values

    if not (params.medium_type.is_polynomial(4) and "eta" in map(str, params.medium_type.parameters)) \
            or params.geometric:
        raise ValueError("method 'envelope' takes a profile of the quartic medium's eta only (here the medium is "
                         f"{params.medium!r}{', geometric' if params.geometric else ''}): {USE_FULL}")
    x = np.linspace(0.0, length, max(2001, int(length / 0.05)))
    eta = profile_values(params, profile, x, {"eta"})["eta"]
    slope = np.abs(np.gradient(eta, x))
    scale = float(np.min(eta / np.maximum(slope, 1e-300)))
    if scale < MIN_PROFILE_SCALE:
        raise ValueError(f"profile eta={profile['eta']!r} varies over |eta/eta'| = {scale:.3g} somewhere on the rod, "
                         f"faster than the envelope model is measured to hold (|eta/eta'| >= {MIN_PROFILE_SCALE:g}): "
                         f"{USE_FULL}")
    text = profile["eta"]
    return lambda X: profile_values(params, {"eta": text}, X, {"eta"})["eta"]
