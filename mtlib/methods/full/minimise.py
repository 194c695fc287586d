"""Minimisers of the discretised energy.

- ``newton_minimise``: exact Newton steps through the banded augmented system of
  :class:`.discretisation.Discretisation` (O(N) per step), by the package's one globalised Newton
  (:mod:`mtlib.methods.newton`: a Levenberg–Marquardt shift and an Armijo backtracking line search);
  converged points are checked with the smallest Hessian eigenvalue, and a saddle is left along its
  negative curvature direction. ``NewtonProblem`` is the discretisation as that iteration's problem.
- ``scipy_minimise``: the paper's nonlinear conjugate gradient (``method="cg"``) and L-BFGS,
  through ``scipy.optimize.minimize`` on the same energy and gradient (the baselines).

The stability check and the onset are in :mod:`.stability`.

>>> from mtlib.model import Params
>>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=60.0, intervals=1200)
>>> r = newton_minimise(d, d.initial_guess(0.7, 11.0))
>>> r.converged, r.lambda_min > 0
(True, True)
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize as so

from .. import newton
from ..newton import NewtonOptions, NewtonResult
from .discretisation import Discretisation
from .stability import smallest_eigenvalue


def gradient_norm(d: Discretisation, grad) -> float:
    """‖∇E‖ as a continuum L² norm of the functional derivative (δE/δu ≈ ∂E/∂u_i / h)."""
    return float(np.linalg.norm(grad) / np.sqrt(d.h))


def state_norm(d: Discretisation, y) -> float:
    """‖u‖ in the continuum L² norm (the u unknowns only): the scale the gradient tests are relative to.

    A gradient test ‖δE/δu‖ ≤ gtol·‖u‖ leaves an error ‖δu‖ ≲ gtol·‖u‖/λ_min, relative to the state whatever its
    magnitude; and it is invariant under the quartic model's exact scaling u → u/√η, E → E/η (at fixed ε/η), which
    scales the gradient and ‖u‖ alike and leaves the Hessian, hence λ_min, unchanged. (An absolute gtol 1e-9 passed
    at once at η = 1e20, where ‖u‖ ~ 1e-10: the start was reported as the minimum, 13 % off.) Fig 1's ‖u‖ is 1.31,
    so its tests moved by that factor only.

    >>> from mtlib.model import Params
    >>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=10.0, intervals=100)
    >>> y = d.initial_guess(0.7, 11.0)
    >>> abs(state_norm(d, y / 1e10) * 1e10 / state_norm(d, y) - 1) < 1e-15
    True
    """
    u = np.asarray(y)[: d.n_u]
    return float(np.sqrt(d.h * np.dot(u, u)))


def amplitude_scale(d: Discretisation) -> float:
    """The medium's own amplitude scale, where its nonlinearity is as large as its linear part: 1/√|η_eff| (W ≈ ½u² +
    (η_eff/4)u⁴), else its strain limit, else 1. It is the unit of the lengths that no state supplies: the saddle
    escape's steps (the straight rod u = 0 has no size of its own) and the deflation's distances
    (:mod:`.deflation`). It is 1 at the quartic model's η = 1 (Fig 1: those steps and distances are what they were),
    1e-10 at η = 1e20, us/√2 for the strain-stiffening medium.

    >>> from mtlib.model import Params
    >>> amplitude_scale(Discretisation(Params(phi=2.5, eps=1e19, eta=1e20), length=10.0, intervals=10))
    1e-10
    """
    params = d.params
    eta = float(params.eta_effective)
    if math.isfinite(eta) and eta != 0.0:
        return 1.0 / math.sqrt(abs(eta))
    limit = params.medium_type.strain_limit(params)
    return float(limit) if limit else 1.0


class NewtonProblem:
    """The discretised energy as a problem of :func:`mtlib.methods.newton.minimise`.

    The shift is μ h I (per unit length, like the stability check's λ_min); the stability check is the
    smallest eigenvalue of :func:`.stability.smallest_eigenvalue`.
    """

    def __init__(self, d: Discretisation):
        self.d = d
        self.energy = d.energy
        self.energy_and_gradient = d.energy_and_gradient
        self._amplitude = None

    def newton_step(self, y, g, shift):
        return -self.d.factor(y, shift=shift)(g)

    def gradient_norm(self, y, g):
        return gradient_norm(self.d, g)

    def gradient_scale(self, y):
        return state_norm(self.d, y)

    def energy_scale(self, y):
        # the energy's terms are O(‖u‖²) (the foundation's ½u², the bending's, the work's, ...): E itself may be
        # far smaller (it cancels near the onset and at the saddle's start), its round-off is not
        return state_norm(self.d, y) ** 2

    def step_scale(self, y):
        return max(float(np.max(np.abs(y))), 1e-300)

    def amplitude_scale(self, y):
        if self._amplitude is None:
            self._amplitude = amplitude_scale(self.d)
        return self._amplitude

    def lowest_mode(self, y):
        return smallest_eigenvalue(self.d, y, return_vector=True)


def newton_minimise(d: Discretisation, y0, *, gtol=1e-9, xtol=1e-10, maxiter=100, check_stability=True,
                    max_escapes=4, time_limit=None, omega=None) -> NewtonResult:
    """Minimise the discrete energy from ``y0`` with globalised exact Newton steps (:mod:`mtlib.methods.newton`).

    Parameters
    ----------
    d : Discretisation
        The grid.
    y0 : numpy.ndarray
        The start (finite).
    gtol, xtol, maxiter, time_limit
        The stopping tests and caps of :class:`NewtonOptions`.
    check_stability : bool
        Check a stationary point's smallest Hessian eigenvalue, and leave a saddle (at most ``max_escapes`` times).
    omega : float, optional
        A coarser grid's quadratic-convergence constant (:class:`NewtonOptions`).

    Returns
    -------
    NewtonResult
        With ``energy`` a float, ``lambda_min`` a float or None, ``escapes`` (saddles left along negative
        curvature), ``history`` (energies) and ``omega`` (the quadratic-convergence constant observed).

    Notes
    -----
    Stationarity is declared when the continuum gradient norm is <= ``gtol``·‖u‖ (:func:`state_norm`: relative,
    so that a solve at any magnitude stops alike) or when a full
    Newton step (no shift, unit step length) moved u by <= ``xtol``·max|u|: on fine grids the
    gradient's round-off (~1e-16·|u|/h⁴ in the continuum norm) exceeds any fixed gtol, while the
    Newton step — the distance to the stationary point — stays measurable down to ~1e-16·|u|.

    The step solves (H + μ h I) s = −∇E exactly (banded augmented system). μ = 0 when the step
    is a descent direction whose line search succeeds; otherwise μ is raised (towards steepest
    descent), which is what takes the iteration off the saddle u = 0 and off maxima along the
    ansatz direction. A point with ‖∇E‖ ≤ gtol and λ_min < 0 is a saddle: it is left along
    the eigenvector (both signs tried, lower energy kept) and Newton continues.
    """
    y = np.array(y0, dtype=float)
    if not np.all(np.isfinite(y)):
        raise ValueError("the initial guess contains NaN or infinity")
    opts = NewtonOptions(gtol=gtol, xtol=xtol, maxiter=maxiter, time_limit=time_limit,
                         check_stability=check_stability, max_escapes=max_escapes, omega=omega)
    r = newton.minimise(NewtonProblem(d), y, opts)
    r.energy, r.converged = float(r.energy), bool(r.converged)
    r.lambda_min = None if r.lambda_min is None else float(r.lambda_min)
    return r


#: the scipy algorithms of the baselines
SCIPY_ALGORITHMS = ("CG", "L-BFGS-B")


@dataclass
class BaselineResult(NewtonResult):
    """A scipy baseline's result (:func:`scipy_minimise`): the fields of :class:`NewtonResult`, which every consumer
    of a minimiser reads, under a name that does not claim Newton steps (``newton_step`` is None, ``iterations``
    scipy's, −1 when the time limit interrupted it)."""


def scipy_minimise(d: Discretisation, y0, *, algorithm="CG", gtol=1e-9, maxiter=20000, time_limit=None,
                   check_stability=True) -> BaselineResult:
    """The baselines: scipy's nonlinear conjugate gradient (``algorithm="CG"``, the paper's method) or
    L-BFGS (``"L-BFGS-B"``).

    Parameters
    ----------
    d : Discretisation
        The grid.
    y0 : numpy.ndarray
        The start.
    algorithm : str
        One of :data:`SCIPY_ALGORITHMS`.
    gtol : float
        The continuum gradient norm's tolerance, in units of :func:`amplitude_scale`.
    maxiter : int
        scipy's iteration cap.
    time_limit : float, optional
        Seconds; past them the lowest-energy point evaluated is returned, not converged.
    check_stability : bool
        Compute ``lambda_min`` (else None).

    Returns
    -------
    BaselineResult

    Notes
    -----
    Same energy and exact gradient as Newton. ``converged`` is True only if the continuum
    gradient norm reached ``gtol``·a (scipy's own success flag is reported in ``message``), a the medium's
    :func:`amplitude_scale`: scipy runs on the problem made dimensionless by it, z = y/a and E/a², so that its
    tests (the gradient's, and L-BFGS-B's ftol, which is relative to max(|E|, 1)) and its line searches are the
    same at every magnitude; a = 1 at the quartic model's η = 1, where nothing changed.
    """
    t0 = time.perf_counter()
    if algorithm not in SCIPY_ALGORITHMS:
        raise ValueError(f"parameter algorithm={algorithm!r} is unknown; allowed: {list(SCIPY_ALGORITHMS)}")
    scale = np.sqrt(d.h)
    a = amplitude_scale(d)
    a2 = a * a
    history = []
    best = {"E": np.inf, "y": np.array(y0, dtype=float)}

    class _Stop(Exception):
        pass

    def fun(z):  # the dimensionless problem: E(a z)/a², its gradient a ∇E(a z)/a² = ∇E/a
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            raise _Stop
        y = a * z
        e, g = d.energy_and_gradient(y)
        history.append(e)
        if e < best["E"]:  # the point to report if the time limit interrupts the minimiser
            best["E"], best["y"] = e, y.copy()
        return e / a2, g / a

    opts = {"maxiter": maxiter}
    # scipy's gtol is on the raw gradient's max norm: convert from the continuum L² norm
    if algorithm == "CG":
        opts["gtol"] = gtol * scale / np.sqrt(d.size)
    else:
        opts.update(gtol=gtol * scale / np.sqrt(d.size), ftol=1e-15, maxcor=20, maxfun=10 * maxiter)
    z0 = np.array(y0, dtype=float) / a
    try:
        res = so.minimize(fun, z0, jac=True, method=algorithm, options=opts)
        y, msg, nit = a * res.x, str(res.message), int(res.nit)
    except _Stop:
        y, msg, nit = None, f"time limit {time_limit:.1f} s reached", -1
    if y is None:
        y = best["y"]
    E, g = d.energy_and_gradient(y)
    gn = gradient_norm(d, g)
    tol_here = gtol * a
    converged = gn <= tol_here
    lam_min = smallest_eigenvalue(d, y) if check_stability else None
    message = (f"{algorithm}: {msg}; gradient norm {gn:.2e} "
               f"{'<=' if converged else '>'} {tol_here:.2e} after {len(history)} evaluations")
    return BaselineResult(y=y, energy=float(E), gradient=g, converged=bool(converged), message=message,
                          iterations=nit, gradient_norm=gn, newton_step=None, lambda_min=lam_min, history=history,
                          wall_time_s=time.perf_counter() - t0)

