"""The warm-started loop: a sequence of points solved in order with one method, each started from its predecessor.

:func:`solve_warm` is the one loop of many solves with warm starts: :func:`mtlib.workflows.compare.sweep` (several
methods over the points of a figure) and the chains of a resumable sweep (:func:`mtlib.workflows.sweep.solve_chain`)
run it. A point starts

- from the ``predictor``, when one is given and it predicts a start: a hook that sees the Solutions so far and the
  point (:func:`load_predictor`: a load sweep of the full numerics); a point so started that does not end converged
  and buckled is solved again cold;
- else from its predecessor's state (the first point: the ``seed``), when that state is buckled, through the method's
  registered warm start (:attr:`mtlib.methods.registry.Method.warm_start`: the variational method's (Λ, q));
- else cold.

>>> from mtlib.methods import registry
>>> warm = next(m.name for m in registry.methods() if m.warm_start is not None)
>>> steps = list(solve_warm(warm, [dict(phi=2.3), dict(phi=2.5)], eps=0.01, eta=1.0))
>>> [(s.solution.params.phi, s.start, s.warm) for s in steps]
[(2.3, 'cold', False), (2.5, 'warm start', True)]
"""
from __future__ import annotations

import math
from typing import Callable, Iterator, NamedTuple

import numpy as np

from ..methods import registry
from ..methods.solution import Solution

__all__ = ["solve_warm", "load_predictor", "Step", "COLD", "WARM"]

#: the start of a point solved from the method's own starts
COLD = "cold"
#: the start of a point started through the method's registered warm start
WARM = "warm start"

#: ``predictor(solved, point) -> (options, name) | None``: the Solutions so far (in order), the next point
Predictor = Callable[[list, dict], "tuple[dict, str] | None"]


class Step(NamedTuple):
    """One point of :func:`solve_warm`.

    Attributes
    ----------
    solution : Solution or None
        The point's Solution; None if the solve raised one of the loop's ``errors``.
    start : str
        How it was started: :data:`COLD`, :data:`WARM`, the predictor's name, or "cold (warm start failed: …)"
        when the predicted start did not end converged and buckled.
    warm : bool
        True if ``solution`` was started from a warm start (registered or predicted).
    error : Exception or None
        The exception the point raised (one of ``errors``), else None.
    """

    solution: Solution | None
    start: str
    warm: bool
    error: Exception | None = None


def solve_warm(method: str, points, *, seed: dict | None = None, warm_start: bool = True,
               predictor: Predictor | None = None, errors: tuple = (), **common) -> Iterator[Step]:
    """Solve ``points`` in order with ``method``, each started from its predecessor.

    Parameters
    ----------
    method : str
        A registered method (:func:`mtlib.methods.registry.names`).
    points : iterable of dict
        The keywords of :func:`mtlib.solve` of each point, merged into ``common`` (a point's own win).
    seed : dict, optional
        The ``info`` of a solved state the first point starts from (say, a stored record's), as if it were its
        predecessor's.
    warm_start : bool
        Use the method's registered ``warm_start`` (a method without one starts every point cold).
    predictor : callable, optional
        ``predictor(solved, point) -> (options, name) | None``: the start of ``point`` from the Solutions so far
        (extra keywords of :func:`mtlib.solve`, and the start's name), or None (the registered warm start, or cold).
        A predicted point that does not end converged and buckled is solved again cold.
    errors : tuple of exception types
        Exceptions a point may raise without ending the loop: the point's Step carries the exception, and the next
        point starts cold (default: none, a point that raises ends the loop).
    **common
        Keywords of :func:`mtlib.solve` for every point (``tol``, the method's options, ...).

    Yields
    ------
    Step
        One a point, in the order of ``points``: its Solution, how it was started, and the exception it raised.

    Raises
    ------
    ValueError
        An unknown method, or what :func:`mtlib.solve` raises for a point (unless it is one of ``errors``).
    """
    warm = registry.get(method).warm_start if warm_start else None
    previous, solved = seed, []
    for point in points:
        kwargs = dict(common, **point)
        options, start, predicted = _start(warm, previous, predictor, solved, point)
        started_warm = bool(options)
        try:
            sol = registry.solve(method=method, **dict(kwargs, **options))
            why = _not_continued(sol) if predicted else ""
            if why:
                start, started_warm = f"{COLD} (warm start failed: {why})", False
                sol = registry.solve(method=method, **kwargs)
        except errors as exc:
            previous = None
            yield Step(None, start, started_warm, exc)
            continue
        previous = sol.info
        if predictor is not None:  # what it predicts from
            solved.append(sol)
        yield Step(sol, start, started_warm)


def _start(warm, previous, predictor, solved, point) -> tuple[dict, str, bool]:
    """(the extra keywords, the start's name, whether predicted) of the next point: the predictor's, else the
    registered warm start's from a buckled predecessor, else none (cold)."""
    if predictor is not None:
        predicted = predictor(solved, point)
        if predicted is not None:
            options, name = predicted
            return dict(options), name, True
    if warm is not None and previous is not None and previous.get("state") == "buckled":
        try:
            options = dict(warm(previous))
        except (KeyError, IndexError, TypeError, ValueError):  # an info without the fields (a seed read from disk)
            options = {}  # a cold start: slower, never wrong
        if options:
            return options, WARM, False
    return {}, COLD, False


def _not_continued(sol) -> str:
    """Why a predicted point is not on the buckled branch it was predicted from ("" if it is)."""
    if not sol.converged:
        return f"{sol.status}: {sol.message[:100]}"
    state = sol.info.get("state")
    return "" if state == "buckled" else f"ended {state}"


def load_predictor(solved: list, point: dict):
    """The start of a load sweep's next point from the buckled points so far (the full numerics, loads increasing).

    The previous converged buckled profile rescaled by the square-root law u ∝ (φ − φ_onset)^½ next to the onset
    (the first step, or while the point before is within a quarter of the last step's distance from the onset), else
    the secant through the previous two, u₁ + (u₁ − u₀)(φ − φ₁)/(φ₁ − φ₀), phase-corrected onto the previous
    grid. Only that start is minimised (``warm_only``): the branch is followed, not searched for again. φ_onset is
    the latest Solution's ``info['onset_load']``.

    Parameters
    ----------
    solved : list of Solution
        The Solutions so far, in load order.
    point : dict
        The next point's keywords; its load is ``point['phi']``.

    Returns
    -------
    tuple of (dict, str) or None
        ``({"initial": (x, u), "warm_only": True}, "secant" | "rescaled previous")``, or None before the first
        converged buckled point (a cold start).
    """
    history = [s for s in solved if s.converged and s.info.get("state") == "buckled"]
    if not history:
        return None
    onset, phi = solved[-1].info["onset_load"], float(point["phi"])
    s1 = history[-1]
    phi1 = s1.params.phi
    if len(history) >= 2 and history[-2].params.phi - onset > 0.25 * (phi1 - onset):
        s0 = history[-2]
        u0 = _on_grid(s0.x, s0.u, s1.x)
        if np.sum(u0 * s1.u) < 0:  # the other sign of the same state (u -> -u)
            u0 = -u0
        u = s1.u + (s1.u - u0) * (phi - phi1) / (phi1 - s0.params.phi)
        return dict(initial=(s1.x, u), warm_only=True), "secant"
    scale = math.sqrt(max(phi - onset, 0.0) / max(phi1 - onset, 1e-300))
    return dict(initial=(s1.x, s1.u * min(scale, 3.0)), warm_only=True), "rescaled previous"


def _on_grid(x_from, u_from, x_to):
    """u_from sampled at x_to (zero beyond its end), for combining two solutions of one scene."""
    from ..methods.full.scene import natural_spline

    if x_from.shape == x_to.shape and np.array_equal(x_from, x_to):
        return u_from
    spline = natural_spline(x_from, u_from)
    return np.where(x_to <= x_from[-1], spline(np.minimum(x_to, x_from[-1])), 0.0)
