"""The envelope model's grid: its length scales, the domain length and node count, the memory budget, the nodes."""
from __future__ import annotations

import math

import numpy as np

from ...model import Params, check_grid
from .kernels import call_kernel, symbolic_kernels

__all__ = ["NODES_PER_SCALE", "scales", "extent", "check_budget", "envelope_grid"]

#: nodes per local length scale ℓ(X) on the coarse level (the reported level has twice as many)
NODES_PER_SCALE = 4


def scales(params: Params, eta: float):
    """(a₀, Λ, ξ): the plateau amplitude, the decay length and the load's boundary layer ξ = √(D_A'A' / D_AA)."""
    k = symbolic_kernels()
    pars = (params.phi, params.eps, eta)
    a0 = float(k["plateau"](*pars))
    lam = float(k["decay"](*pars))
    abar = np.array([a0])
    xi = math.sqrt(float(call_kernel(k["D_dd"], (1,), abar, abar * 0, *pars)[0])
                   / float(call_kernel(k["D_aa"], (1,), abar, abar * 0, *pars)[0]))
    return a0, lam, xi


def extent(tol, length, nodes_per_scale, lam, xi):
    """(L, n): the domain length (the envelope falls to ~tol/100) and the coarse level's nodes per scale."""
    far = max(lam, xi)  # near the onset the boundary layer, not Λ, sets the extent
    L = float(length) if length is not None else far * math.log(100.0 / tol) + 4 * xi
    if L < 8 * math.pi:
        raise ValueError(f"domain length {L:.3g} is too short; allowed: at least 4 wavelengths (8π)")
    # second order: the coarse level's relative error in Λ is ≈ 0.04–0.1/n² (measured, φ = 2.2–2.5, ε = 0.01):
    # n = 0.35/√tol keeps the error estimate (≈ ¾ of it) near tol, and the reported level (2n) is 4× better
    n = nodes_per_scale or max(NODES_PER_SCALE, int(math.ceil(0.35 / math.sqrt(tol))))
    return L, n


def check_budget(L, n, xi, lam, ppw):
    """Refuse up front a scene beyond the memory budget: the nodes of the finest level (2n per scale, see
    :func:`envelope_grid`) and the reconstruction of u = A sin x on ``ppw`` points a wavelength over the longest
    domain ``L``."""
    fix = "raise eps or lower eta (a shorter decay length), raise tol, or lower points_per_wavelength"
    lam = max(lam, xi)
    check_grid(2 * n * float(_stretch(L, xi, lam)) + 2, what=f"the envelope grid (L = {L:.3g}, xi = {xi:.3g})", fix=fix)
    check_grid(L / (2 * math.pi) * ppw + 2, what=f"the reconstructed profile (L = {L:.3g}, {ppw} points per "
               "wavelength)", fix=fix)


def _stretch(X, xi, lam):
    """s(X) = ∫_0^X dX'/ℓ(X'), ℓ = (ξ + X)/(1 + X/Λ): the grid is uniform in s."""
    return X / lam + (1.0 - xi / lam) * np.log1p(X / xi)


def envelope_grid(length: float, xi: float, lam: float, nodes_per_scale: int, refinements: int = 0) -> np.ndarray:
    """Nodes 0 = X_0 < … < X_M = length, spacing ℓ(X)/n with ℓ = (ξ + X)/(1 + X/Λ), Λ >= ξ.

    Each of the ``refinements`` halves every spacing: it keeps every node and adds the midpoints (in s).

    >>> X = envelope_grid(100.0, 1.0, 10.0, 4)
    >>> float(X[0]), float(X[-1]), X.size
    (0.0, 100.0, 58)
    >>> bool(np.allclose(envelope_grid(100.0, 1.0, 10.0, 4, refinements=1)[::2], X, rtol=1e-13, atol=0))
    True
    """
    lam = max(lam, xi)
    s_end = float(_stretch(length, xi, lam))
    m = max(int(math.ceil(nodes_per_scale * s_end)), 4) * 2**refinements
    t = np.arange(m + 1) * (s_end / m)
    # invert the concave, increasing s(X) by Newton from the left (monotone convergence)
    X = np.zeros_like(t)
    for _ in range(100):
        ds = 1.0 / lam + (1.0 - xi / lam) / (xi + X)
        step = (t - _stretch(X, xi, lam)) / ds
        X = X + step
        if np.max(np.abs(step)) <= 1e-14 * length:
            break
    X[0], X[-1] = 0.0, length
    return X
