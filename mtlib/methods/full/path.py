"""The minimum-energy path between two minima of the discretised energy, by the string method (E, Ren &
Vanden-Eijnden, J. Chem. Phys. 126, 164103, 2007), with a climbing image for the saddle.

``string_method(d, y_a, y_b, images=21)``: a chain of images from y_a to y_b (both minima, kept fixed) evolves by
preconditioned steepest descent, y_k ← y_k − α P⁻¹∇E(y_k), P the Hessian at y_a plus a shift (banded, factored
once; α = 0.5 and the shift 0.5 per unit length: with α = 1, or the shift 0.05, the string of the Fig 1 case cycles
instead of settling), each step capped, and is re-spaced to equal arc length (L² norm of u) after every step. Once the string has settled, the
highest image climbs: its gradient's component along the string is reversed, so it rises to the saddle. The
saddle is then found by Newton on ∇E = 0 from that image (:func:`.deflation.equilibrium_newton`).

The path depends on the metric (here P's), its saddle and the end points do not: the barrier E_saddle − E_a is
the metric-free number.

>>> import numpy as np
>>> from mtlib.model import Params
>>> from mtlib.methods.full.discretisation import Discretisation
>>> from mtlib.methods.full.minimise import newton_minimise
>>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=60.0, intervals=300)
>>> ya = newton_minimise(d, d.initial_guess(0.7, 11.0)).y
>>> turn = [d.initial_guess(0.66, 11.0, phase=-s * np.pi) for s in np.linspace(0, 1, 15)]  # the wave slides by π
>>> p = string_method(d, ya, -ya, initial_path=turn)
>>> p.converged, round(float(p.saddle_energy - p.energies[0]), 3)
(True, 0.119)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from .deflation import equilibrium_newton, l2_distance
from .discretisation import Discretisation

__all__ = ["string_method", "StringPath"]


@dataclass(frozen=True)
class StringPath:
    """The minimum-energy path of :func:`string_method` and its saddle.

    Attributes
    ----------
    path : numpy.ndarray
        The images (images × unknowns), from y_a to y_b.
    energies : numpy.ndarray
        Their energies.
    arclength : numpy.ndarray
        The L² arc length of each image from y_a.
    saddle : numpy.ndarray
        The saddle found by Newton from the highest image.
    saddle_energy : float
        Its energy.
    saddle_index : int
        The image it was found from.
    iterations : int
        The string's iterations.
    converged : bool
        The string settled and Newton found the saddle.
    message : str
        How the string and the saddle's Newton ended.
    """

    path: np.ndarray
    energies: np.ndarray
    arclength: np.ndarray
    saddle: np.ndarray
    saddle_energy: float
    saddle_index: int
    iterations: int
    converged: bool
    message: str


def _respace(d: Discretisation, path: np.ndarray) -> np.ndarray:
    """The images re-spaced to equal L² arc length along the cubic spline through them (end points kept)."""
    steps = np.array([l2_distance(d, path[k + 1], path[k]) for k in range(len(path) - 1)])
    s = np.concatenate([[0.0], np.cumsum(steps)])
    if not np.all(np.diff(s) > 0):
        return path
    spline = CubicSpline(s / s[-1], path, axis=0)
    out = spline(np.linspace(0.0, 1.0, len(path)))
    out[0], out[-1] = path[0], path[-1]
    return out


def _tangent(d, path, k):
    t = path[k + 1] - path[k - 1]
    n = np.sqrt(d.h * np.sum(t * t))
    return t / n if n > 0 else t


def string_method(d: Discretisation, y_a, y_b, *, images=21, step=0.5, shift=0.5, tol=1e-6, maxiter=600,
                  initial_path=None) -> StringPath:
    """The string method from minimum ``y_a`` to minimum ``y_b`` (see the module docstring); ``initial_path``
    (images × unknowns, its ends replaced by y_a and y_b) instead of the straight line between them.

    Returns a :class:`StringPath`: ``path`` (images × unknowns), ``energies``, ``arclength`` (L², from y_a),
    ``saddle`` (y), ``saddle_energy``, ``saddle_index`` (the image it climbed from), ``converged`` (the string settled
    and Newton found the saddle), ``iterations``, ``message``.
    """
    if initial_path is None:
        path = np.linspace(0.0, 1.0, images)[:, None] * (np.asarray(y_b) - np.asarray(y_a))[None, :] + np.asarray(y_a)
    else:
        path = np.array(initial_path, dtype=float)
        images = len(path)
    path[0], path[-1] = y_a, y_b
    solve = d.factor(np.asarray(y_a), shift=shift)
    hess = d.hessian_operator(np.asarray(y_a))

    def ptimes(v):  # P v, P = H(y_a) + shift·h
        return hess(v) + shift * d.h * v

    cap = 0.05 * float(np.max(np.abs(np.asarray(y_a)[: d.n_u])))  # an image moves at most this far a step
    climb, change = None, np.inf
    for it in range(1, maxiter + 1):
        new = path.copy()
        energies = np.array([d.energy(y) for y in path])
        if climb is None and (it > maxiter // 3 or (it > 1 and change <= 1e-3)):
            climb = int(np.argmax(energies[1:-1])) + 1
        for k in range(1, images - 1):
            g = d.gradient(path[k])
            s = solve(g)
            if k == climb:  # climb along the string, descend across it (the tangent's part in P's metric reversed)
                t = _tangent(d, path, k)
                s = s - 2.0 * np.dot(t, g) / np.dot(t, ptimes(t)) * t
            s = step * s
            size = float(np.max(np.abs(s)))
            new[k] = path[k] - (s if size <= cap else s * (cap / size))
        new = _respace(d, new) if climb is None else _respace_around(d, new, climb)
        change = max(l2_distance(d, new[k], path[k]) for k in range(1, images - 1))
        path = new
        if climb is not None and change <= tol:
            break
    energies = np.array([d.energy(y) for y in path])
    k = int(np.argmax(energies[1:-1])) + 1
    saddle = equilibrium_newton(d, path[k])
    steps = np.array([l2_distance(d, path[j + 1], path[j]) for j in range(images - 1)])
    return StringPath(path=path, energies=energies, arclength=np.concatenate([[0.0], np.cumsum(steps)]),
                      saddle=saddle.y, saddle_energy=saddle.energy, saddle_index=k, iterations=it,
                      converged=bool(saddle.converged and change <= 100 * tol),
                      message=f"string: last change {change:.1e} after {it} iterations; saddle: {saddle.message}")


def _respace_around(d, path, climb):
    """Re-space each side of the climbing image separately (it moves freely along the string)."""
    left, right = _respace(d, path[: climb + 1]), _respace(d, path[climb:])
    return np.concatenate([left, right[1:]])
