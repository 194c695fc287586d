"""One level of the envelope model: its grid solved by Newton, u = A(x) sin x reconstructed and analysed."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...analysis import profile as analysis
from ..newton import NewtonResult
from .discrete_energy import EnvelopeProblem
from .grid import envelope_grid
from .kernels import shortening_kernel

__all__ = ["level", "quantities", "EnvelopeLevel", "Reconstruction"]


@dataclass(frozen=True)
class EnvelopeLevel:
    """One level of the envelope model solved (:func:`level`).

    Attributes
    ----------
    problem : EnvelopeProblem
        The level's discrete energy on its grid.
    A : numpy.ndarray
        The envelope at the nodes ``problem.X``.
    result : NewtonResult
        Newton's result on it.
    """

    problem: EnvelopeProblem
    A: np.ndarray
    result: NewtonResult


@dataclass(frozen=True)
class Reconstruction:
    """An envelope reconstructed as u = A(x) sin x and analysed (:func:`quantities`).

    Attributes
    ----------
    fields : dict
        The analysed fields (:func:`mtlib.analysis.analyse`) with the discrete ``energy``.
    x, u, v : numpy.ndarray
        The uniform sampling grid, the profile and the axial displacement on it.
    """

    fields: dict
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray


def level(params, eta, length, xi, lam, n, guess=None, refinements=0, eta_profile=None) -> EnvelopeLevel:
    """One level: the grid of ``n`` nodes per scale refined ``refinements`` times, Newton from ``guess`` = (X, A)
    carried to it, or from the exponential start."""
    X = envelope_grid(length, xi, lam, n, refinements)
    prob = EnvelopeProblem(params, X, eta, eta_profile)
    A0 = prob.initial_guess() if guess is None else np.interp(X, guess[0], guess[1], right=0.0)
    r = prob.newton(A0)
    return EnvelopeLevel(problem=prob, A=r.y, result=r)


def _reconstruct(prob: EnvelopeProblem, A, ppw: int, geometric: bool):
    """(x, u, v) of u = A(x) sin x on a uniform grid, A by a clamped cubic spline (A'(0) = 0)."""
    from scipy.interpolate import CubicSpline

    k = prob.k
    L = prob.X[-1]
    spline = CubicSpline(prob.X, A, bc_type=((1, 0.0), "not-a-knot"))
    n = int(math.ceil(L / (2 * math.pi) * ppw)) + 1
    x = np.linspace(0.0, L, n)
    Ax, A1x = spline(x), spline(x, 1)
    u = k["u"](x, Ax)
    ux = k["u_x"](x, Ax, A1x)
    g = shortening_kernel(geometric)(ux)
    # v(x) = ∫_x^L g: trapezoid, accumulated from the far end
    seg = 0.5 * (g[1:] + g[:-1]) * np.diff(x)
    v = np.zeros_like(x)
    v[:-1] = np.cumsum(seg[::-1])[::-1]
    return x, u, v


def quantities(lev: EnvelopeLevel, ppw, geometric, window=None) -> Reconstruction:
    """The level's envelope reconstructed and analysed, with the discrete energy."""
    prob, A = lev.problem, lev.A
    x, u, v = _reconstruct(prob, A, ppw, geometric)
    res = analysis.analyse(x, u, window=window)
    res["energy"] = prob.energy(A)
    return Reconstruction(fields=res, x=x, u=u, v=v)
