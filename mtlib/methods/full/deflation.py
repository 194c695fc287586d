"""Equilibria that are not minima, and deflation: every distinct equilibrium of the discretised energy.

- ``equilibrium_newton``: Newton on ∇E(y) = 0 itself (no energy descent), so it converges to saddles as well as
  to minima: what refines an unstable state from one grid to the next.
- ``deflated_newton``: Newton on the deflated residual M(y)∇E(y) (Farrell, Birkisson & Funke, SIAM J. Sci.
  Comput. 37, A2026, 2015), M(y) = Π_i (‖y − y_i‖^−p + σ) over the states found so far — each with its mirror
  −y_i, the same state since W is even. M grows without bound at every known state, so the iteration cannot
  return one of them, while the roots of M∇E elsewhere are the roots of ∇E. The deflated Newton step is the
  ordinary one rescaled, δ̃ = δ / (1 − ∇ln M · δ) (one banded solve a step, as for plain Newton).

The norm is the continuum L² norm of u, ‖e‖² = h Σ e_i², so the deflation acts alike on every grid; in M it is
measured in units of the medium's amplitude scale 1/√η_eff (:func:`amplitude_scale`), so that it acts alike at every
magnitude (1 at the quartic model's η = 1: Fig 1's deflation is what it was): the quartic model's exact scaling
u → u/√η, E → E/η (at fixed ε/η) maps the iterates of one η onto those of another. The stopping tests are relative too: the gradient norm against gtol·‖u‖ (:func:`.minimise.state_norm`), a
step against xtol·max|u|.

>>> from mtlib.model import Params
>>> from mtlib.methods.full.discretisation import Discretisation
>>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=60.0, intervals=300)
>>> import numpy as np
>>> ground = deflated_newton(d, d.initial_guess(0.7, 11.0), [])
>>> ground["converged"], round(ground["energy"], 3)
(True, -0.22)
>>> # with the straight rod and the ground state deflated, a start with a crest shifted off the load finds a third
>>> other = deflated_newton(d, d.initial_guess(0.5, 11.0, phase=-np.pi / 2), [np.zeros(d.size), ground["y"]])
>>> other["converged"], round(other["energy"], 3), l2_distance(d, other["y"], ground["y"]) > 0.1
(True, -0.101, True)
"""
from __future__ import annotations

import math

import numpy as np

from .discretisation import Discretisation
from .minimise import amplitude_scale, gradient_norm, state_norm

__all__ = ["equilibrium_newton", "deflated_newton", "l2_distance", "DEFLATION_POWER", "DEFLATION_SHIFT"]

#: the deflation operator's power p and shift σ (Farrell et al.'s defaults: p = 2, σ = 1)
DEFLATION_POWER, DEFLATION_SHIFT = 2.0, 1.0


def l2_distance(d: Discretisation, a, b) -> float:
    """‖u_a − u_b‖ in the continuum L² norm (the u unknowns only)."""
    n = d.n_u
    return float(math.sqrt(d.h * np.sum((np.asarray(a)[:n] - np.asarray(b)[:n]) ** 2)))


def _grad_log_deflation(d: Discretisation, y, known, power, shift):
    """∇ ln M(y), or None at a known state (M infinite there)."""
    n = d.n_u
    a2 = amplitude_scale(d) ** 2
    out = np.zeros_like(y)
    for yk in known:
        for sign in (1.0, -1.0):
            e = y[:n] - sign * np.asarray(yk)[:n]
            r2 = d.h * float(np.sum(e * e)) / a2  # the distance in units of the amplitude scale
            if r2 == 0.0:
                return None
            m = r2 ** (-power / 2)
            # ∇ ln(r^-p + σ) = −p r^(−p−2) (h/a²) e / (r^-p + σ)
            out[:n] += (-power * m / r2 * (d.h / a2)) * e / (m + shift)
    return out


def _result(d, y, converged, iterations, message):
    E, g = d.energy_and_gradient(y)
    return dict(y=y, energy=float(E), converged=bool(converged), iterations=iterations, message=message,
                gradient_norm=gradient_norm(d, g), newton_step=math.nan, lambda_min=None, soft_mode=None)


def _newton_step(d, y, g):
    try:
        s = -d.factor(y)(g)
    except np.linalg.LinAlgError:
        return None
    return s if np.all(np.isfinite(s)) else None


def equilibrium_newton(d: Discretisation, y0, *, gtol=1e-9, xtol=1e-10, maxiter=40, max_step=None) -> dict:
    """Newton on ∇E = 0 from ``y0`` (converges to a saddle as well as to a minimum); steps capped in max norm at
    ``max_step`` (default: half of max|y0|). Converged when the gradient norm is ≤ ``gtol``·‖u‖ or a full step moved
    u by ≤ ``xtol``·max|u| (both relative: the same iterates at every magnitude, scaled); a dict like the
    minimisers'."""
    y = np.array(y0, dtype=float)
    scale = max(float(np.max(np.abs(y[: d.n_u]))), 1e-300)
    cap = 0.5 * scale if max_step is None else max_step
    for it in range(1, maxiter + 1):
        g = d.gradient(y)
        gn, gscale = gradient_norm(d, g), state_norm(d, y)
        if gn <= gtol * gscale:
            return _result(d, y, True, it - 1, f"gradient norm {gn:.2e} <= {gtol:.1e}·‖u‖ ({gscale:.2e})")
        s = _newton_step(d, y, g)
        if s is None:
            return _result(d, y, False, it, "singular Newton matrix")
        size = float(np.max(np.abs(s)))
        y = y + (s if size <= cap else s * (cap / size))
        if size <= xtol * scale:
            return _result(d, y, True, it, f"Newton step {size:.1e} <= xtol·max|u|")
    return _result(d, y, False, maxiter, f"iteration cap {maxiter} reached")


def deflated_newton(d: Discretisation, y0, known, *, power=DEFLATION_POWER, shift=DEFLATION_SHIFT, gtol=1e-9,
                    maxiter=80, max_step=None) -> dict:
    """Newton on M(y)∇E(y) from ``y0``, M deflating every state in ``known`` (and its mirror): a root of ∇E that
    is none of them, or ``converged=False`` (the gradient test relative, ≤ ``gtol``·‖u‖). Steps are capped in max norm at ``max_step`` (default: half of
    max|y0|), not line-searched: measured at Fig 1 on the scenes of tol 1e-3 … 1e-8, full capped steps reach the
    saddle from every one of them, a backtracking on ‖M∇E‖ from two of five (it stalls next to the ground state).
    """
    y = np.array(y0, dtype=float)
    scale = max(float(np.max(np.abs(y[: d.n_u]))), 1e-300)
    cap = 0.5 * scale if max_step is None else max_step
    for it in range(1, maxiter + 1):
        g = d.gradient(y)
        gn, gscale = gradient_norm(d, g), state_norm(d, y)
        if gn <= gtol * gscale:
            if _nearest_known(d, y, known) <= KNOWN_DISTANCE * max(math.sqrt(d.h * np.sum(y * y)), 1e-300):
                return _result(d, y, False, it - 1, "a known state (the deflation did not keep the iteration off it)")
            return _result(d, y, True, it - 1, f"gradient norm {gn:.2e} <= {gtol:.1e}·‖u‖ ({gscale:.2e})")
        s, lnm = _newton_step(d, y, g), _grad_log_deflation(d, y, known, power, shift)
        if s is None or lnm is None:
            return _result(d, y, False, it, "singular Newton matrix" if s is None else "at a known state")
        a = float(np.dot(lnm, s))
        if not (abs(1.0 - a) > 1e-12):
            return _result(d, y, False, it, "the deflated step is singular")
        s = s / (1.0 - a)
        size = float(np.max(np.abs(s)))
        y = y + (s if size <= cap else s * (cap / size))
    return _result(d, y, False, maxiter, f"iteration cap {maxiter} reached")


#: a root this close to a known state (relative, L²) is that state, not a new one
KNOWN_DISTANCE = 1e-6


def _nearest_known(d, y, known) -> float:
    return min((l2_distance(d, y, s * np.asarray(k)) for k in known for s in (1.0, -1.0)), default=math.inf)
