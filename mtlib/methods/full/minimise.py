"""Minimisers of the discretised energy.

- ``newton_minimise``: exact Newton steps through the banded augmented system of
  :class:`.discretisation.Discretisation` (O(N) per step), globalised by a
  Levenberg–Marquardt shift and an Armijo backtracking line search; converged points are
  checked with the smallest Hessian eigenvalue, and a saddle is left along its negative
  curvature direction.
- ``scipy_minimise``: the paper's nonlinear conjugate gradient (``method="cg"``) and L-BFGS,
  through ``scipy.optimize.minimize`` on the same energy and gradient (the baselines).

The stability check and the onset are in :mod:`.stability`.

>>> from mtlib.model import Params
>>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=60.0, intervals=1200)
>>> r = newton_minimise(d, d.initial_guess(0.7, 11.0))
>>> r["converged"], r["lambda_min"] > 0
(True, True)
"""
from __future__ import annotations

import time

import numpy as np
import scipy.optimize as so

from .discretisation import Discretisation
from .stability import smallest_eigenvalue


def gradient_norm(d: Discretisation, grad) -> float:
    """‖∇E‖ as a continuum L² norm of the functional derivative (δE/δu ≈ ∂E/∂u_i / h)."""
    return float(np.linalg.norm(grad) / np.sqrt(d.h))


def newton_minimise(d: Discretisation, y0, *, gtol=1e-9, xtol=1e-10, maxiter=100, check_stability=True,
                    max_escapes=4, time_limit=None):
    """Minimise the discrete energy from ``y0`` with globalised exact Newton steps.

    Returns a dict: y, energy, converged, message, iterations, gradient_norm, newton_step,
    lambda_min, escapes (saddles left along negative curvature), history (energies).

    Stationarity is declared when the continuum gradient norm is <= ``gtol`` or when a full
    Newton step (no shift, unit step length) moved u by <= ``xtol``·max|u|: on fine grids the
    gradient's round-off (~1e-16·|u|/h⁴ in the continuum norm) exceeds any fixed gtol, while the
    Newton step — the distance to the stationary point — stays measurable down to ~1e-16·|u|.

    The step solves (H + μ h I) s = −∇E exactly (banded augmented system). μ = 0 when the step
    is a descent direction whose line search succeeds; otherwise μ is raised (towards steepest
    descent), which is what takes the iteration off the saddle u = 0 and off maxima along the
    ansatz direction. A point with ‖∇E‖ ≤ gtol and λ_min < 0 is a saddle: it is left along
    the eigenvector (both signs tried, lower energy kept) and Newton continues.
    """
    t0 = time.perf_counter()
    y = np.array(y0, dtype=float)
    if not np.all(np.isfinite(y)):
        raise ValueError("the initial guess contains NaN or infinity")
    E, g = d.energy_and_gradient(y)
    mu, escapes, it = 0.0, 0, 0
    history = [E]
    lam_min, vec, soft_mode = None, None, None
    message = ""
    converged = False
    step = np.inf
    while True:
        gn = gradient_norm(d, g)
        small_step = step <= xtol * max(float(np.max(np.abs(y))), 1e-300)
        if gn <= gtol or small_step:
            crit = f"gradient norm {gn:.2e}" + (f", Newton step {step:.1e}" if small_step else f" <= {gtol:.1e}")
            if not check_stability:
                converged, message = True, crit
                break
            lam_min, vec = smallest_eigenvalue(d, y, return_vector=True)
            soft_mode = vec
            # a tolerance on λ_min: the discrete operator's soft modes are O(1/L²)-close to 0
            if lam_min >= -1e-8 or escapes >= max_escapes:
                converged = lam_min >= -1e-8
                message = (f"{crit}; smallest Hessian eigenvalue "
                           f"{lam_min:.3e} ({'stable' if converged else 'a saddle, escapes exhausted'})")
                break
            y, E, g = _escape_saddle(d, y, E, vec, lam_min)
            escapes += 1
            mu, step = 0.0, np.inf
            continue
        if it >= maxiter:
            message = f"iteration cap {maxiter} reached with gradient norm {gn:.2e}, last step {step:.1e}"
            break
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            message = f"time limit {time_limit:.1f} s reached with gradient norm {gn:.2e}, last step {step:.1e}"
            break
        it += 1
        accepted = False
        for _ in range(30):
            try:
                s = -d.factor(y, shift=mu)(g)
            except np.linalg.LinAlgError:
                mu = max(10 * mu, 1.0)
                continue
            slope = float(np.sum(g * s))
            if not np.all(np.isfinite(s)):
                mu = max(10 * mu, 1.0)
                continue
            # Near convergence the energy change is below its round-off (E sums O(N) terms) and
            # the gradient is round-off noise (so g·s may even have either sign): accept the full
            # Newton step on the size of the Newton decrement alone.
            if mu == 0.0 and abs(slope) < 1e-13 * max(1.0, abs(E)):
                y = y + s
                E, g = d.energy_and_gradient(y)
                accepted = True
                step = float(np.max(np.abs(s)))
                break
            if slope >= 0:
                mu = max(10 * mu, 1.0)
                continue
            t = 1.0
            while t > 1e-4:
                yt = y + t * s
                Et = d.energy(yt)
                if np.isfinite(Et) and Et <= E + 1e-4 * t * slope:
                    accepted = True
                    break
                t *= 0.5
            if accepted and t == 1.0 and mu == 0.0:
                # Long rods have one soft collective mode (the envelope's decay length) whose
                # curvature changes by factors of several between iterates: the Newton step then
                # over- or undershoots along it by O(1), and halving alone converges only linearly.
                # One extra energy on the parabola through E(0), E'(0) and E(1) fixes most of it;
                # in the quadratic regime t* ≈ 1 and the full step is kept.
                curv = Et - E - slope
                t_star = -slope / (2 * curv) if curv > 0 else 2.0
                if not 0.8 <= t_star <= 1.25:
                    t_star = min(max(t_star, 0.2), 3.0)
                    y_star = y + t_star * s
                    E_star = d.energy(y_star)
                    if np.isfinite(E_star) and E_star < Et:
                        t, yt, Et = t_star, y_star, E_star
            if accepted:
                y = yt
                E, g = d.energy_and_gradient(y)
                step = float(np.max(np.abs(s))) if (t == 1.0 and mu == 0.0) else np.inf
                mu = 0.0 if (t == 1.0 or mu == 0.0) else max(mu, 1e-3)
                if t == 1.0 and mu:
                    mu = mu / 10 if mu > 1e-6 else 0.0
                break
            mu = max(10 * mu, 1e-2)
        history.append(E)
        if not accepted:
            message = f"line search failed at iteration {it} (gradient norm {gn:.2e})"
            break
    gn = gradient_norm(d, g)
    if lam_min is None and check_stability:
        lam_min = smallest_eigenvalue(d, y)
    return dict(y=y, energy=float(E), converged=bool(converged), message=message, iterations=it,
                gradient_norm=gn, newton_step=step, lambda_min=None if lam_min is None else float(lam_min),
                soft_mode=soft_mode,
                escapes=escapes, history=history, wall_time_s=time.perf_counter() - t0)


def _escape_saddle(d, y, E, vec, lam_min):
    """Step off a saddle along its unstable eigenvector: the lower of ± a quadratic-model step."""
    vec = vec / np.max(np.abs(vec))
    best = (E, y)
    for alpha in (0.3, 0.1, 0.03, 0.01):
        for sign in (1.0, -1.0):
            yt = y + sign * alpha * vec
            Et = d.energy(yt)
            if Et < best[0]:
                best = (Et, yt)
        if best[0] < E:
            break
    E, y = best
    return y, E, d.energy_and_gradient(y)[1]


#: the scipy algorithms of the baselines
SCIPY_ALGORITHMS = ("CG", "L-BFGS-B")


def scipy_minimise(d: Discretisation, y0, *, algorithm="CG", gtol=1e-9, maxiter=20000, time_limit=None,
                   check_stability=True):
    """The baselines: scipy's nonlinear conjugate gradient (``algorithm="CG"``, the paper's method) or
    L-BFGS (``"L-BFGS-B"``).

    Same energy and exact gradient as Newton. ``converged`` is True only if the continuum
    gradient norm reached ``gtol`` (scipy's own success flag is reported in ``message``).
    """
    t0 = time.perf_counter()
    if algorithm not in SCIPY_ALGORITHMS:
        raise ValueError(f"parameter algorithm={algorithm!r} is unknown; allowed: {list(SCIPY_ALGORITHMS)}")
    scale = np.sqrt(d.h)
    history = []
    best = {"E": np.inf, "y": np.array(y0, dtype=float)}

    class _Stop(Exception):
        pass

    def fun(y):
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            raise _Stop
        e, g = d.energy_and_gradient(y)
        history.append(e)
        if e < best["E"]:  # the point to report if the time limit interrupts the minimiser
            best["E"], best["y"] = e, y.copy()
        return e, g

    opts = {"maxiter": maxiter}
    # scipy's gtol is on the raw gradient's max norm: convert from the continuum L² norm
    if algorithm == "CG":
        opts["gtol"] = gtol * scale / np.sqrt(d.size)
    else:
        opts.update(gtol=gtol * scale / np.sqrt(d.size), ftol=1e-15, maxcor=20, maxfun=10 * maxiter)
    y_last = np.array(y0, dtype=float)
    try:
        res = so.minimize(fun, y_last, jac=True, method=algorithm, options=opts)
        y, msg, nit = res.x, str(res.message), int(res.nit)
    except _Stop:
        y, msg, nit = None, f"time limit {time_limit:.1f} s reached", -1
    if y is None:
        y = best["y"]
    E, g = d.energy_and_gradient(y)
    gn = gradient_norm(d, g)
    tol_here = gtol
    converged = gn <= tol_here
    lam_min = smallest_eigenvalue(d, y) if check_stability else None
    message = (f"{algorithm}: {msg}; gradient norm {gn:.2e} "
               f"{'<=' if converged else '>'} {tol_here:.2e} after {len(history)} evaluations")
    return dict(y=y, energy=float(E), converged=bool(converged), message=message, iterations=nit,
                gradient_norm=gn, newton_step=None, lambda_min=lam_min, escapes=0, history=history,
                wall_time_s=time.perf_counter() - t0)

