"""Continuation in the load φ: follow the buckled branch upward with warm starts.

``branch(phis, eps, eta=None, ...) -> Branch`` (a list of :class:`mtlib.methods.solution.Solution`, one per
load, in increasing φ) solves the full numerics (:func:`mtlib.methods.full.solve.solve_full`) along a load
sweep:

- **Threshold.** The straight rod u ≡ 0 has the Hessian H(φ) = A − φK (the coupling and the medium's
  nonlinearity vanish there), so its smallest eigenvalue crosses zero exactly at the smallest
  generalised eigenvalue φ_onset of A s = φ K s (:func:`mtlib.methods.full.stability.onset_load`), computed
  once per scene (it does not depend on φ). Loads at or below it are the straight state.
- **Warm starts.** The first buckled load is a cold solve (several starts). Each further load starts
  from a prediction: the previous solution (first step) or the secant through the previous two
  (u₁ + (u₁ − u₀)(φ − φ₁)/(φ₁ − φ₀)), phase-corrected onto the start grid, and only that start
  is minimised (``warm_only``): the branch is followed, not searched for again.
- **Stability.** Every point carries λ_min, the smallest Hessian eigenvalue per unit length of its
  state (``info['lambda_min']``, > 0: stable) — the branch's stability, as BifurcationKit reports it.
- The secant is not used next to the onset, where u ∝ (φ − φ_onset)^½ is not linear in φ: there the
  previous profile is rescaled by that square-root law instead.

Each Solution's ``info['continuation']`` says which predictor it started from and its index.

>>> b = branch([1.9, 2.3, 2.5], eps=0.1, eta=1.0, tol=1e-3)
>>> [s.info["state"] for s in b], all(s.converged for s in b)
(['straight', 'buckled', 'buckled'], True)
>>> 1.9 < b.onset_load < 2.3, all(s.info["lambda_min"] > 0 for s in b[1:])
(True, True)
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..methods import registry
from ..methods.full.scene import natural_spline
from ..methods.full.solve import solve_full
from ..methods.solution import Solution
from ..model import Params

__all__ = ["branch", "Branch"]


class Branch(list):
    """A list of Solutions along a load sweep, with the threshold of the discretised problem.

    Attributes: ``onset_load`` (φ where λ_min of the straight rod crosses zero on the scene's coarse
    grid), ``wall_time_s`` (the whole sweep).
    """

    onset_load: float = math.nan
    wall_time_s: float = 0.0

    def table(self) -> list[dict]:
        """One row a load: φ, state, amplitude, decay length, energy, λ_min, converged, wall time."""
        return [dict(phi=s.params.phi, state=s.info.get("state"), amplitude=s.amplitude,
                     decay_length=s.decay_length, energy=s.energy, lambda_min=s.info.get("lambda_min"),
                     converged=s.converged, wall_time_s=s.wall_time_s) for s in self]


def _on_grid(x_from, u_from, x_to):
    """u_from sampled at x_to (zero beyond its end), for combining two solutions of one scene."""
    if x_from.shape == x_to.shape and np.array_equal(x_from, x_to):
        return u_from
    spline = natural_spline(x_from, u_from)
    return np.where(x_to <= x_from[-1], spline(np.minimum(x_to, x_from[-1])), 0.0)


def _predict(history, phi, onset):
    """The warm start (x, u) for load ``phi`` from the buckled points so far, and its name."""
    phi1, s1 = history[-1]
    if len(history) >= 2 and history[-2][0] - onset > 0.25 * (phi1 - onset):
        phi0, s0 = history[-2]
        u0 = _on_grid(s0.x, s0.u, s1.x)
        if np.sum(u0 * s1.u) < 0:  # the other sign of the same state (u -> -u)
            u0 = -u0
        return (s1.x, s1.u + (s1.u - u0) * (phi - phi1) / (phi1 - phi0)), "secant"
    # near the onset, amplitude ∝ (φ − φ_onset)^½
    scale = math.sqrt(max(phi - onset, 0.0) / max(phi1 - onset, 1e-300))
    return (s1.x, s1.u * min(scale, 3.0)), "rescaled previous"


def branch(phis, eps, eta=None, medium="quartic", us=None, geometric=False, tol=1e-4, **options) -> Branch:
    """Follow the buckled state through the loads ``phis`` (sorted upward) with warm starts.

    ``options`` go to :func:`mtlib.methods.full.solve.solve_full` (``problem``, ``refine``, ``maxiter``, ...), except
    the medium's own parameters, given by name as in :func:`mtlib.solve` (``medium="u**2/2 + a*u**4/4", a=0.5``).
    A point whose warm start does not converge is re-solved cold (all starts), so the branch never
    silently carries a failed point; ``info['continuation']['predictor']`` then reads
    "cold (warm start failed: …)".
    """
    t0 = time.perf_counter()
    loads = sorted(float(p) for p in phis)
    if not loads:
        raise ValueError("parameter phis is empty; allowed: a sequence of loads")
    if "initial" in options or "warm_only" in options:
        raise ValueError("branch sets the warm starts itself; options initial/warm_only are not allowed")
    own, options = registry.split_medium_parameters(medium, options)
    out = Branch()
    history: list[tuple[float, Solution]] = []
    onset = math.nan
    for k, phi in enumerate(loads):
        params = Params(phi=phi, eps=eps, eta=eta, medium=medium, us=us, geometric=geometric, medium_params=own)
        predictor = "cold"
        if history:
            initial, predictor = _predict(history, phi, onset)
            s = solve_full(params, tol=tol, initial=initial, warm_only=True, **options)
            if not (s.converged and s.info.get("state") == "buckled"):
                why = f"{s.status}: {s.message[:100]}" if not s.converged else f"ended {s.info.get('state')}"
                predictor = f"cold (warm start failed: {why})"
                s = solve_full(params, tol=tol, **options)
        else:
            s = solve_full(params, tol=tol, **options)
        onset = s.info["onset_load"]
        s.info["continuation"] = dict(index=k, predictor=predictor)
        if s.info.get("state") == "buckled" and s.converged:
            history.append((phi, s))
        out.append(s)
    out.onset_load = onset
    out.wall_time_s = time.perf_counter() - t0
    return out
