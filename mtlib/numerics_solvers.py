"""Minimisers of the discretised energy, the stability check and the onset of buckling.

- ``newton_minimise``: exact Newton steps through the banded augmented system of
  :class:`mtlib.numerics_discrete.Discretisation` (O(N) per step), globalised by a
  Levenberg–Marquardt shift and an Armijo backtracking line search; converged points are
  checked with the smallest Hessian eigenvalue, and a saddle is left along its negative
  curvature direction.
- ``scipy_minimise``: the paper's nonlinear conjugate gradient (``method="cg"``) and L-BFGS,
  through ``scipy.optimize.minimize`` on the same energy and gradient (the baselines).
- ``smallest_eigenvalue``: λ_min of the Hessian per unit length (H/h, grid-independent),
  by ARPACK shift-invert with the banded factorisation, shifted below a rigorous lower bound
  so that the eigenvalue nearest the shift is the smallest one.
- ``onset_load``: the load at which the straight rod u ≡ 0 of the discretised problem loses
  stability (a generalised eigenvalue problem: at u = 0 the Hessian is A − φ K).

>>> from mtlib.model import Params
>>> from mtlib.numerics_discrete import Discretisation
>>> d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), length=60.0, intervals=1200)
>>> r = newton_minimise(d, d.initial_guess(0.7, 11.0))
>>> r["converged"], r["lambda_min"] > 0
(True, True)
"""
from __future__ import annotations

import time

import numpy as np
import scipy.optimize as so
import scipy.sparse.linalg as spla

from .numerics_discrete import Discretisation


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


def lower_bound_eigenvalue(d: Discretisation, y) -> float:
    """A rigorous lower bound of λ_min(H/h) for the quartic-type local densities.

    With the bending term (u'')², the compression P_j = −λ_j/h ≤ P_max and |g''| ≤ 1 the
    quadratic form per unit length is ≥ min W''(u) − P_max²/4 (discrete sine modes diagonalise
    both difference operators with hinged ends), the coupling part being ≥ 0.
    """
    ui, _ = d.split(y)
    fields = d._fields(ui)
    wpp = 1.0
    for (a, b), val in zip(d.k.local_hess_pairs, d.k.local_hess(*fields)):
        if (a, b) == (0, 0):
            wpp = float(np.min(val))
    _, _, g1, g2, _, lam, _, _ = d._axial_force(y)
    p_max = float(np.max(np.maximum(-lam * g2, 0.0))) / d.h
    return wpp - p_max**2 / 4


def _certified_shift(d: Discretisation, y, gap=1e-3):
    """A shift σ = −gap, certified to lie below λ_min(H/h), or None.

    H = H_B + Jᵀ(h²SᵀMS)J with M > 0, so H ⪰ H_B, and a successful banded Cholesky factorisation
    of H_B − σhI (O(N)) proves λ_min(H/h) > σ. At a buckled minimum H_B is itself positive
    definite (its λ_min is within a few per cent of H's), so the certificate usually holds; it
    matters on long rods, where the soft modes crowd near λ_min ≈ 1/Λ² and shift-invert about
    the rigorous but distant ``lower_bound_eigenvalue`` converges slowly (≈ 3000 solves at
    ε = 1e-4 against ≈ 60 about −1e-3).
    """
    from scipy.linalg import cholesky_banded

    if d.free_shift:  # the axial translation's own row is not in H_B
        return None
    H = d._local_hessian(y).tocsr() / d.h
    n = H.shape[0]
    ab = np.zeros((3, n))
    for k in range(3):
        ab[2 - k, k:] = H.diagonal(k)
    ab[2] += gap
    try:
        cholesky_banded(ab, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return -gap


def certify_positive_definite(d: Discretisation, y) -> bool:
    """True if the Hessian at y is proven positive definite (a strict local minimum): O(N).

    H ⪰ H_B (the coupling's rank structure only adds a positive semi-definite part, see
    ``_certified_shift``), so a successful banded Cholesky factorisation of H_B proves H ≻ 0. False
    means "not proven" (H_B may be indefinite while H is not): then compute ``smallest_eigenvalue``.
    """
    return _certified_shift(d, y, gap=0.0) is not None


def smallest_eigenvalue(d: Discretisation, y, *, return_vector=False, tol=1e-6):
    """λ_min of H/h at y (per unit length, so comparable between grids); optionally its eigenvector.

    Shift-invert Lanczos (ARPACK) around σ below ``lower_bound_eigenvalue``: the eigenvalue
    nearest σ is then the smallest. Each application of the inverse is one banded solve.
    """
    sigma = _certified_shift(d, y)
    if sigma is None:
        sigma = lower_bound_eigenvalue(d, y) - 0.1
    solve = d.factor(y, shift=-sigma)
    n = d.size
    op = spla.LinearOperator((n, n), matvec=lambda s: d.hessp(y, s) / d.h, dtype=float)
    opinv = spla.LinearOperator((n, n), matvec=lambda b: solve(b * d.h), dtype=float)
    rng = np.random.default_rng(12345)
    v0 = rng.standard_normal(n)
    try:
        vals, vecs = spla.eigsh(op, k=1, sigma=sigma, OPinv=opinv, which="LM", v0=v0, tol=tol,
                                ncv=min(n, 24), maxiter=2000)
    except spla.ArpackNoConvergence as exc:  # pragma: no cover - reported, not hidden
        if len(exc.eigenvalues) == 0:
            raise
        vals, vecs = exc.eigenvalues, exc.eigenvectors
    lam = float(vals[0])
    return (lam, vecs[:, 0]) if return_vector else lam


def onset_load(d: Discretisation) -> float:
    """The load φ at which u ≡ 0 of this discretisation loses stability.

    At u = 0 the Hessian is H(φ) = A − φ K with A, K symmetric positive definite (the coupling
    and any φ-independent axial term vanish there because g'(0) = 0); the straight rod is
    unstable for φ above the smallest generalised eigenvalue of A s = φ K s.
    """
    from dataclasses import replace

    from .numerics_discrete import Discretisation as D

    zero = np.zeros(d.size)
    d0 = D(replace(d.params, phi=0.0), d.length, d.N, d.problem)
    d1 = D(replace(d.params, phi=1.0), d.length, d.N, d.problem)
    A = d0._local_hessian(zero)
    K = (A - d1._local_hessian(zero)).tocsc()
    # Every generalised eigenvalue is >= 2 sqrt(W''(0)) / g''(0) (sine modes: μ + W''(0)/μ over
    # g''(0)); shifting just below that bound makes the nearest eigenvalue the smallest one, and
    # well separated from the rest after the shift-invert transformation.
    one = np.ones(1)
    w0 = float(d.k.local_hess(0 * one, 0 * one, 0 * one)[0][0]) if (0, 0) in d.k.local_hess_pairs else 0.0
    g0 = float(d.k.shortening(0 * one)[2][0])
    sigma = (2 * np.sqrt(max(w0, 0.0)) / g0) * (1 - 1e-9) if g0 > 0 else 0.0
    vals = spla.eigsh(A.tocsc(), k=1, M=K, sigma=sigma, which="LM", return_eigenvectors=False, tol=1e-12)
    return float(vals[0])


def scipy_minimise(d: Discretisation, y0, *, method="cg", gtol=1e-9, maxiter=20000, time_limit=None,
                   check_stability=True):
    """The baselines: scipy's nonlinear conjugate gradient (the paper's method) or L-BFGS.

    Same energy and exact gradient as Newton. ``converged`` is True only if the continuum
    gradient norm reached ``gtol`` (scipy's own success flag is reported in ``message``).
    """
    t0 = time.perf_counter()
    names = {"cg": "CG", "lbfgs": "L-BFGS-B"}
    if method not in names:
        raise ValueError(f"parameter method={method!r} is unknown for scipy_minimise; allowed: {sorted(names)}")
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
    if method == "cg":
        opts["gtol"] = gtol * scale / np.sqrt(d.size)
    else:
        opts.update(gtol=gtol * scale / np.sqrt(d.size), ftol=1e-15, maxcor=20, maxfun=10 * maxiter)
    y_last = np.array(y0, dtype=float)
    try:
        res = so.minimize(fun, y_last, jac=True, method=names[method], options=opts)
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
    message = (f"{names[method]}: {msg}; gradient norm {gn:.2e} "
               f"{'<=' if converged else '>'} {tol_here:.2e} after {len(history)} evaluations")
    return dict(y=y, energy=float(E), converged=bool(converged), message=message, iterations=nit,
                gradient_norm=gn, newton_step=None, lambda_min=lam_min, escapes=0, history=history,
                wall_time_s=time.perf_counter() - t0)

