"""The local wave of a medium that softens before it stiffens: one harmonic A sin(qx) under a uniform compression P.

With the averaged nonlinearity N(A) = ⟨W(A sin θ)⟩ − A²/4 (:func:`mtlib.symbolic.averaged.averaged_kernel`) the wave's
energy per unit length, at its best wavenumber q² = P/2, is

    e(A, P) = N(A) − (P² − 4) A²/16,

so a wave of amplitude A is in equilibrium where Y(A) = 8N'(A)/A equals P² − 4. A medium that stiffens from the start
has Y increasing from 0: one wave above P = 2 (supercritical). One whose first nonlinear term is negative (c|u|^p,
c < 0) and that stiffens later has Y falling below 0 first, to its minimum at the fold amplitude, and rising without
bound after it: below the linear threshold P = 2 a large wave (the upper branch, Y' > 0, stable) coexists with the
straight rod down to the **fold** load P_f = √(4 + min Y), and it has the lower energy above the **Maxwell** load
P_M = √(4 + 16 min N(A)/A²) (where min_A e(A, P_M) = 0: the wave and the straight rod have equal energy per length).

This is the one-harmonic (averaged) picture: exact as the subcriticality vanishes, where the wave's amplitude does.

>>> w = local_wave(Params(phi=2.5, eps=0.1, medium="u**2/2 - a*u**4/4 + u**6/6", medium_params={"a": 1.0}))
>>> round(w.fold, 6), round(w.maxwell, 6), round(w.maxwell_amplitude, 6)
(1.760682, 1.823458, 0.948683)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar

from ..model import Params
from ..symbolic.averaged import averaged_kernel

__all__ = ["LocalWave", "local_wave", "subcritical", "upper_amplitude"]

#: the table of Y(A) on the upper branch: points, and how far past the load's P² − 4 it reaches
_POINTS = 1500


@dataclass(frozen=True)
class LocalWave:
    """The one-harmonic local wave of a subcritical medium (see the module docstring).

    Attributes
    ----------
    fold, fold_amplitude : float
        The smallest compression P at which a buckled wave exists, and its amplitude there.
    maxwell, maxwell_amplitude : float
        The compression at which the wave and the straight rod have equal energy per length, and the wave's amplitude.
    """

    fold: float
    fold_amplitude: float
    maxwell: float
    maxwell_amplitude: float


def subcritical(params: Params) -> bool:
    """True when the medium's first nonlinear term softens (c < 0) but the medium stiffens later (W grows without bound
    or meets a strain limit): buckling is subcritical, and a finite-amplitude buckled state exists."""
    lead = params.medium_type.leading_term(params)
    return lead is not None and lead[0] < 0 and _bounded(params)


def _bounded(params: Params) -> bool:
    """The averaged nonlinearity grows past the quadratic at large amplitude: Y(A) = 8N'(A)/A -> +inf (or a strain
    limit caps u)."""
    if params.medium_type.strain_limit(params) is not None:
        return True
    _, dN, _ = _kernel(params)
    with np.errstate(all="ignore"):
        Y = 8 * np.asarray(dN(np.array([1e2, 1e3])), dtype=float) / np.array([1e2, 1e3])
    return bool(np.all(np.isfinite(Y)) and Y[1] > Y[0] > 0)


def _kernel(params: Params):
    m = params.medium_type
    return averaged_kernel(m.expression, m.values(params))


def _scan(params: Params):
    """(A, Y(A), N(A)) on a logarithmic grid from small amplitude to where Y exceeds 1e4 (or the strain limit)."""
    N, dN, _ = _kernel(params)
    limit = params.medium_type.strain_limit(params)
    hi = 0.999 * limit if limit is not None else 1.0
    while limit is None and 8 * float(dN(hi)) / hi < 1e4:
        hi *= 2
        if hi > 1e6:
            raise ValueError(f"medium {params.medium!r} does not bound a wave: 8 N'(A)/A stays below 1e4 up to A = 1e6")
    amps = np.geomspace(1e-4 * hi, hi, _POINTS)
    with np.errstate(all="ignore"):
        return amps, 8 * np.asarray(dN(amps), dtype=float) / amps, np.asarray(N(amps), dtype=float)


@lru_cache(maxsize=64)
def local_wave(params: Params) -> LocalWave:
    """The fold and the Maxwell load of the local wave (:class:`LocalWave`) of a subcritical medium, each minimised
    from a bracket on a dense amplitude grid (Brent, to |ΔA| <= 1e-12)."""
    if not subcritical(params):
        raise ValueError(f"medium {params.medium!r} is not subcritical at these parameters (its first nonlinear term "
                         "does not soften, or it never stiffens): no fold and no Maxwell load of the local wave")
    N, dN, _ = _kernel(params)
    amps, Y, Nv = _scan(params)

    def minimum(f, values):
        k = int(np.nanargmin(values))
        lo, hi = amps[max(k - 1, 0)], amps[min(k + 1, amps.size - 1)]
        r = minimize_scalar(lambda a: float(f(a)), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        return float(r.x), float(r.fun)

    a_f, y_f = minimum(lambda a: 8 * dN(a) / a, Y)
    a_m, n_m = minimum(lambda a: N(a) / a**2, Nv / amps**2)
    return LocalWave(fold=math.sqrt(4 + y_f), fold_amplitude=a_f, maxwell=math.sqrt(4 + 16 * n_m),
                     maxwell_amplitude=a_m)


@lru_cache(maxsize=64)
def _upper_table(params: Params):
    """(Y, A) on the upper branch (A >= the fold amplitude, Y increasing), reaching Y = 1e4."""
    wave = local_wave(params)
    _, dN, _ = _kernel(params)
    limit = params.medium_type.strain_limit(params)
    hi = 0.999 * limit if limit is not None else 2 * wave.fold_amplitude
    while limit is None and 8 * float(dN(hi)) / hi < 1e4:
        hi *= 2
    amps = wave.fold_amplitude + (hi - wave.fold_amplitude) * np.linspace(0.0, 1.0, _POINTS) ** 2
    with np.errstate(all="ignore"):
        Y = 8 * np.asarray(dN(amps), dtype=float) / amps
    Y[0] = wave.fold**2 - 4
    Y = np.maximum.accumulate(np.where(np.isfinite(Y), Y, np.inf))
    keep = np.concatenate([[True], np.diff(Y) > 0])
    return Y[keep], amps[keep]


def upper_amplitude(params: Params, P) -> np.ndarray:
    """The amplitude of the stable (upper-branch) local wave under the compression ``P`` (NaN below the fold)."""
    Y, A = _upper_table(params)
    y = np.asarray(P, dtype=float) ** 2 - 4
    a = np.interp(y, Y, A)
    _, dN, d2N = _kernel(params)
    fold = local_wave(params).fold_amplitude
    with np.errstate(all="ignore"):
        for _ in range(3):  # Newton on Y(a) = y from the table's interpolant (Y' > 0 on the upper branch)
            slope = 8 * (d2N(a) * a - dN(a)) / a**2
            step = (8 * dN(a) / a - y) / slope
            a = np.where(np.isfinite(step) & (slope > 0), np.maximum(a - step, fold), a)
    return np.where(y < Y[0], np.nan, a)
