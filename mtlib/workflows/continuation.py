"""Continuation in the load φ (deprecated): a load sweep of the full numerics, warm-started point to point.

``branch(phis, eps, eta=None, ...) -> Branch`` is a call of the warm-started loop
(:func:`mtlib.workflows.warm.solve_warm`) with the full numerics and the load predictor
(:func:`mtlib.workflows.warm.load_predictor`): each load is solved with extrapolation and error estimates, in
increasing φ, the first buckled load cold, each further one from the previous profile rescaled by the square-root
law next to the onset, then from the secant through the previous two. It emits a ``DeprecationWarning``: for a load
sweep with error estimates at each load call :func:`mtlib.workflows.warm.solve_warm` (or
:func:`mtlib.workflows.compare.sweep`) with the full numerics; for a branch in any parameter, through folds,
:func:`mtlib.branch`.

- **Threshold.** Loads at or below the onset of the discretised straight rod (``info['onset_load']``, where the
  smallest eigenvalue of its Hessian A − φK crosses zero) are the straight state.
- **Stability.** Every point carries λ_min, the smallest Hessian eigenvalue per unit length of its
  state (``info['lambda_min']``, > 0: stable).

Each Solution's ``info['continuation']`` says which predictor it started from and its index.

>>> import warnings
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     b = branch([1.9, 2.3, 2.5], eps=0.1, eta=1.0, tol=1e-3)
>>> caught[0].category.__name__, "mtlib.branch" in str(caught[0].message)
('DeprecationWarning', True)
>>> [s.info["state"] for s in b], all(s.converged for s in b)
(['straight', 'buckled', 'buckled'], True)
>>> 1.9 < b.onset_load < 2.3, all(s.info["lambda_min"] > 0 for s in b[1:])
(True, True)
"""
from __future__ import annotations

import math
import time
import warnings

from ..methods import registry
from .warm import load_predictor, solve_warm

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


def branch(phis, eps, eta=None, medium="quartic", us=None, geometric=False, tol=1e-4, **options) -> Branch:
    """Follow the buckled state through the loads ``phis`` (sorted upward) with warm starts (deprecated).

    Parameters
    ----------
    phis : sequence of float
        The loads; solved in increasing order.
    eps, eta, medium, us, geometric, tol
        As in :func:`mtlib.solve`, for every load.
    **options
        Options of the full numerics (``refine``, ``maxiter``, ``method`` among the full numerics, ...) and the
        medium's own parameters by name, as in :func:`mtlib.solve` (``medium="u**2/2 + a*u**4/4", a=0.5``).

    Returns
    -------
    Branch
        One Solution a load, in increasing φ. A point whose predicted start does not end converged and buckled is
        solved again cold (``info['continuation']['predictor']`` then reads "cold (warm start failed: …)").

    Raises
    ------
    ValueError
        No loads, the options ``initial`` or ``warm_only`` (the continuation sets the starts itself), or what
        :func:`mtlib.solve` refuses.

    Warns
    -----
    DeprecationWarning
        Always: use :func:`mtlib.workflows.warm.solve_warm` with the full numerics and ``predictor=load_predictor``
        (or :func:`mtlib.workflows.compare.sweep`) for a load sweep, :func:`mtlib.branch` for a branch through folds.
    """
    full = next(m.name for m in registry.methods() if m.family == "full")
    warnings.warn(f"mtlib.workflows.continuation.branch is deprecated: for a load sweep with error estimates at each "
                  f"load use mtlib.workflows.warm.solve_warm({full!r}, points, predictor=load_predictor) or "
                  f"mtlib.workflows.compare.sweep(points, [{full!r}]); for the branch through folds, mtlib.branch",
                  DeprecationWarning, stacklevel=2)
    t0 = time.perf_counter()
    loads = sorted(float(p) for p in phis)
    if not loads:
        raise ValueError("parameter phis is empty; allowed: a sequence of loads")
    if "initial" in options or "warm_only" in options:
        raise ValueError("branch sets the warm starts itself; options initial/warm_only are not allowed")
    method = options.pop("method", full)
    points = [dict(phi=phi, eps=eps, eta=eta, medium=medium, us=us, geometric=geometric) for phi in loads]
    out = Branch()
    for k, step in enumerate(solve_warm(method, points, warm_start=False, predictor=load_predictor, tol=tol,
                                        **options)):
        step.solution.info["continuation"] = dict(index=k, predictor=step.start)
        out.append(step.solution)
    out.onset_load = out[-1].info["onset_load"]
    out.wall_time_s = time.perf_counter() - t0
    return out
