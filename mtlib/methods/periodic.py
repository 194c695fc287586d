"""The infinite strut (ε = 0): the periodic buckled wave of least energy per length, over all wavelengths, and the
Maxwell load where that energy is zero (the buckled and the straight strut equally good).

Without the longitudinal coupling the load is the same everywhere and the rod's energy per unit length is

    e[u] = ⟨F(u, u', u'')⟩ − φ ⟨g(u')⟩,

F the model's local density (½u''² + W(u)) and g the shortening (½u'², or the exact √(1+u'²) − 1), the means over one
period. The wave is written in its phase θ = qx as a sine series of odd harmonics, u = Σ b_k sin kθ (k = 1, 3, 5, ...:
the wave's half-period antisymmetry u(θ + π) = −u(θ)), sampled on a uniform θ grid of 8× the highest harmonic, where
the mean of a trigonometric polynomial is exact; e is minimised over the b_k and the wavenumber q together, with its
exact gradient (L-BFGS-B), the kernels being the full numerics' own (:func:`mtlib.methods.full.codegen.build_kernels`).
The series converges spectrally: the Maxwell load from ``modes`` and ``2·modes`` harmonics differ by far less than
their difference from the one-harmonic picture (:mod:`.local_wave`).

>>> from mtlib.model import Params
>>> w = periodic_wave(Params(phi=1.9, eps=0.0, medium="u**2/2 - a*u**4/4 + u**6/6", medium_params={"a": 1.0}))
>>> round(w.energy, 6), round(w.wavenumber, 4), round(w.amplitude, 4)
(-0.017506, 0.9746, 1.0251)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from ..model import Params
from . import newton
from .full.codegen import build_kernels
from .local_wave import local_wave, upper_amplitude

__all__ = ["PeriodicWave", "periodic_wave", "strut_maxwell_load", "MODES"]

#: the odd harmonics of the default series (1, 3, ..., 2·MODES − 1)
MODES = 6


@dataclass(frozen=True)
class PeriodicWave:
    """The periodic wave of least energy per length of the infinite strut at one load.

    Attributes
    ----------
    energy : float
        Its energy per unit length (the straight strut's is 0).
    wavenumber : float
        Its wavenumber q (wavelength 2π/q).
    amplitude : float
        max|u|.
    coefficients : numpy.ndarray
        b_k of sin kθ, k = 1, 3, 5, ...
    shortening : float
        ⟨g(u')⟩, the mean shortening per length: −de/dφ at the minimum (the envelope theorem).
    """

    energy: float
    wavenumber: float
    amplitude: float
    coefficients: np.ndarray
    shortening: float = math.nan


def periodic_wave(params: Params, modes: int = MODES, start: PeriodicWave | None = None) -> PeriodicWave:
    """The least-energy periodic wave of the infinite strut at ``params.phi`` (``params.eps`` must be 0), minimised from
    ``start`` or from the one-harmonic wave of the upper branch (:func:`.local_wave.upper_amplitude`)."""
    if params.eps != 0:
        raise ValueError(f"the periodic strut has no longitudinal coupling; allowed: eps=0 (got eps={params.eps})")
    k = build_kernels(params)
    ks = 2 * np.arange(modes) + 1.0
    theta = 2 * np.pi * np.arange(8 * int(ks[-1]) + 8) / (8 * int(ks[-1]) + 8)
    S, C = np.sin(np.outer(theta, ks)), np.cos(np.outer(theta, ks))
    n = theta.size

    def fun(z):
        b, q = z[:-1], z[-1]
        u, ut, utt = S @ b, C @ (ks * b), -(S @ (ks**2 * b))
        ux, uxx = q * ut, q * q * utt
        F = k.local(u, ux, uxx)[0]
        Fu, Fux, Fuxx = k.local_grad(u, ux, uxx)
        g, g1, _ = k.shortening(ux)
        e = (F.sum() + k.work * g.sum()) / n
        grad_b = (Fu @ S + (q * (Fux + k.work * g1)) @ (C * ks) - (q * q * Fuxx) @ (S * ks**2)) / n
        grad_q = ((Fux + k.work * g1) @ ut + (2 * q * Fuxx) @ utt) / n
        return e, np.append(grad_b, grad_q)

    if start is not None:
        z0 = np.append(np.resize(start.coefficients, modes) * (np.arange(modes) < start.coefficients.size),
                       start.wavenumber)
    else:
        a0 = float(np.nan_to_num(upper_amplitude(params, max(params.phi, local_wave(params).fold * (1 + 1e-9))),
                                 nan=1.0))
        z0 = np.append(np.eye(modes)[0] * a0, math.sqrt(params.phi / 2))
    r = minimize(fun, z0, jac=True, method="L-BFGS-B", options=dict(maxiter=5000, ftol=1e-16, gtol=1e-11))
    try:  # the stationary point to round-off (L-BFGS stops at its gradient tolerance)
        z = newton.polish(lambda z: fun(z)[1], r.x, energy=lambda z: fun(z)[0])[0]
    except np.linalg.LinAlgError:
        z = r.x
    b, q = z[:-1], float(z[-1])
    shortening = float(k.shortening(q * (C @ (ks * b)))[0].mean())
    return PeriodicWave(energy=float(fun(z)[0]), wavenumber=abs(q), amplitude=float(np.max(np.abs(S @ b))),
                        coefficients=b, shortening=shortening)


def strut_maxwell_load(params: Params, modes: int = MODES) -> tuple[float, float]:
    """(φ_M, its error): the load at which the infinite strut's least energy per length of a periodic wave is zero.

    Newton's method in φ from the one-harmonic Maxwell load (:func:`.local_wave.local_wave`), on e(φ) with its exact
    slope de/dφ = −⟨g(u')⟩, each wave warm-started from the last, to |Δφ| <= 5e-14·φ; with ``modes`` and ``2·modes``
    odd harmonics. The error is their difference plus the root's tolerance, 1e-13 (the series converges spectrally, so
    this bounds the finer series' error)."""
    wave = local_wave(params)
    lo, hi = wave.fold, 2.0

    def root(m):
        phi, w = min(max(wave.maxwell, lo * (1 + 1e-6)), hi * (1 - 1e-9)), None
        for _ in range(40):
            w = periodic_wave(replace(params, phi=phi), m, start=w)
            if not (w.amplitude > 0.1 * wave.fold_amplitude and w.shortening > 0):
                raise ValueError(f"the periodic wave of medium {params.medium!r} collapsed at phi={phi:.6g} while "
                                 "looking for the Maxwell load")
            step = w.energy / w.shortening
            phi = min(max(phi + step, lo * (1 + 1e-9)), hi * (1 - 1e-12))
            if abs(step) <= 5e-14 * phi:  # the round-off floor of e/⟨g⟩ is ~1e-15: stop well above it
                return phi
        raise ValueError(f"the Maxwell load of medium {params.medium!r} did not converge in 40 Newton steps")

    coarse, fine = root(modes), root(2 * modes)
    return fine, abs(fine - coarse) + 1e-13
