"""The package's Newton iterations, with one result type (:class:`NewtonResult`):

- :func:`minimise`, the globalised Newton minimisation the full numerics and the envelope model use;
- :func:`find_root`, Newton on a residual F(y) = 0 with the problem's own linear solve: the equilibria of the full
  numerics (F = ∇E, saddles too), optionally deflated, and the pseudo-arclength corrector of the continuation
  (F = (∇E, the arclength condition), a bordered solve). It has no merit function: no line search, no shift.

A problem of :func:`minimise` is anything with

- ``energy(y)`` and ``energy_and_gradient(y)``;
- ``newton_step(y, g, shift)``: the step s solving (H + shift·I) s = −g (the problem scales the shift
  as it likes, e.g. by the grid spacing); it may raise ``numpy.linalg.LinAlgError``;
- ``gradient_norm(y, g)``: the norm the stopping test ``gtol`` applies to;
- ``step_scale(y)``: the size of y the Newton-step test ``xtol`` is relative to;
- optionally ``gradient_scale(y)``: the size the gradient test is relative to, ``gradient_norm ≤ gtol·gradient_scale``
  (without it 1: a problem whose ``gradient_norm`` is relative already, as the envelope's);
- optionally ``energy_scale(y)``: the size of E's terms, the round-off test of a step's slope is relative to
  (``round_off_slope``: |g·s| below it times max(|E|, energy_scale); without it, relative to |E| alone);
- optionally ``lowest_mode(y) -> (λ_min, eigenvector)``: the stability check at a stationary point
  (``NewtonOptions.check_stability``);
- optionally ``amplitude_scale(y)``: the problem's own size of y, the unit of a saddle escape's steps (a saddle such
  as y = 0 has no size of its own; without it 1).

One iteration (:func:`minimise`): a Newton step with shift μ, an Armijo backtracking line search on the
energy, optionally one parabolic refinement of a full step; μ is raised (Levenberg–Marquardt, towards
steepest descent) when the step fails, if ``NewtonOptions.shift`` allows it. A stationary point — the
gradient norm ≤ ``gtol`` or a full unshifted Newton step ≤ ``xtol``·``step_scale``, or the error such a step
leaves, bounded from the contraction of the last two (``NewtonOptions.contraction_stop``) or from a coarser grid's
quadratic-convergence constant (``NewtonOptions.omega``) — is checked for
stability; a saddle is left along its negative-curvature direction.

**Scales.** Every test is relative to the problem's own scales, never to a fixed number, so that a problem and its
rescaled copy y → c·y, E → c²·E (the quartic model's exact scaling u → u/√η, E → E/η at fixed ε/η; its Hessian is
unchanged, O(1) in the linear part and O(ηu²) in the nonlinear one) take the same iterates, scaled: the gradient
(∝ c) against ``gtol``·``gradient_scale`` (∝ c), the step (∝ c) against ``xtol``·``step_scale`` (∝ c), the slope
g·s (∝ c²) against max(|E|, ``energy_scale``) (∝ c²), and a saddle is left by steps relative to
``amplitude_scale`` (∝ c).
The error in y a gradient test leaves is ~ g/λ_min, with λ_min invariant, so a relative g bounds the relative error.

The two users differ in a few settings, kept as options so that each reproduces its own iterates
(:data:`ENVELOPE_OPTIONS` is the envelope model's): the full energy's Newton matrix can be indefinite far
from the minimum (the saddle u = 0, maxima along the ansatz), so it needs the shift and the stability
check; the envelope's reduced energy is convex near its minimum and its plain Newton steps are only damped.

>>> import numpy as np
>>> class Quartic:  # E = Σ y⁴/4 + y²/2, minimum at 0
...     energy = staticmethod(lambda y: float(np.sum(y**4 / 4 + y**2 / 2)))
...     energy_and_gradient = staticmethod(lambda y: (Quartic.energy(y), y**3 + y))
...     newton_step = staticmethod(lambda y, g, shift: -g / (3 * y**2 + 1 + shift))
...     gradient_norm = staticmethod(lambda y, g: float(np.linalg.norm(g)))
...     step_scale = staticmethod(lambda y: 1.0)
>>> r = minimise(Quartic(), np.array([2.0, -1.0]), NewtonOptions(check_stability=False))
>>> r.converged, r.gradient_norm < 1e-9
(True, True)
>>> class Cubic:  # F(y) = y³ − 8, the root 2
...     residual = staticmethod(lambda y: y**3 - 8.0)
...     residual_norm = staticmethod(lambda y, f: float(np.max(np.abs(f))))
...     step = staticmethod(lambda y, f: -f / (3 * y**2))
...     step_scale = staticmethod(lambda y: 1.0)
>>> r = find_root(Cubic(), np.array([3.0]), RootOptions(gtol=1e-12))
>>> r.converged, round(float(r.y[0]), 12), r.message.startswith("residual norm")
(True, 2.0, True)
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["NewtonOptions", "NewtonResult", "ENVELOPE_OPTIONS", "minimise", "armijo", "escape_saddle", "RootOptions",
           "NewtonFailure", "find_root", "polish"]


@dataclass(frozen=True)
class NewtonOptions:
    """Stopping tests, caps and the globalisation of :func:`minimise`."""

    gtol: float = 1e-9
    xtol: float = 1e-10
    maxiter: int = 100
    time_limit: float | None = None
    #: raise a Levenberg–Marquardt shift when a step fails or climbs (False: plain Newton, stop on failure)
    shift: bool = True
    #: one extra energy on the parabola through E(0), E'(0), E(1) after an accepted full step
    parabolic: bool = True
    #: the line search's smallest step length (it halves down to it)
    min_step: float = 1e-4
    #: the Armijo test's allowance for round-off, relative to |E|
    energy_slack: float = 0.0
    #: accept the line search's last (shortest) trial when no step length passes (only without ``shift``)
    accept_failed_search: bool = False
    #: an unshifted step whose |g·s| is below this relative to max(1, |E|) is taken without an energy test
    #: (None: never)
    round_off_slope: float | None = 1e-13
    check_stability: bool = True
    max_escapes: int = 4
    #: λ_min ≥ −stable_tol counts as stable (the discrete soft modes are O(1/L²)-close to 0)
    stable_tol: float = 1e-8
    #: also stop when the error left after the last full step, bounded from the contraction θ = s_k/s_{k−1} of the
    #: last two full Newton steps as θ/(1 − θ)·s_k (θ ≤ ½), is below xtol·step_scale: this saves the step that would
    #: only confirm it (Fig 1 at tol 1e-7: 15 Newton steps instead of 17; 10⁶ points: 32 instead of 35). (A simplified
    #: Newton step with the last factorisation in place of that step was tried and dropped: it contracts only
    #: linearly, so the error it leaves is as large as the bound, 1e-10 of max|u|, where a full step leaves ~1e-13;
    #: the free end's fourth order in u(L) fell to 3.4)
    contraction_stop: bool = True
    #: the quadratic-convergence constant ω of the same problem observed on a coarser grid (``NewtonResult.omega``),
    #: or None: with it, a first full step s on this grid may stop the iteration when OMEGA_SAFETY·ω·s², the error the
    #: step leaves by Newton's quadratic convergence, is below xtol·step_scale. ω is a property of the continuum
    #: problem, the same on every fine enough grid (the mesh independence of Newton's method: Allgower, Böhmer, Potra
    #: & Rheinboldt 1986); the reported grid of a large solve starts from a Richardson prediction good to ~1e-8, and
    #: this saves its confirming step
    omega: float | None = None


#: the envelope model's Newton: plain damped steps, halving down to 1e-8, the last trial taken regardless
ENVELOPE_OPTIONS = NewtonOptions(gtol=1e-11, xtol=1e-13, maxiter=60, shift=False, parabolic=False, min_step=1e-8,
                                 energy_slack=1e-14, accept_failed_search=True, round_off_slope=None,
                                 check_stability=False, contraction_stop=False)


@dataclass
class NewtonResult:
    """What every Newton iteration of the package returns (and the scipy baselines' sibling,
    :class:`mtlib.methods.full.minimise.BaselineResult`): the last iterate ``y``, its ``energy`` (nan for a
    residual without one) and ``gradient`` (the residual of :func:`find_root`), whether the iteration stopped on its
    own test (``converged``), why (``message``), the steps taken (``iterations``), ``gradient_norm`` at ``y``, and
    the fields below. A consumer that shows some of them to the user (``Solution.info``) picks them explicitly."""

    y: np.ndarray
    energy: float
    gradient: np.ndarray
    converged: bool = False
    message: str = ""
    iterations: int = 0
    gradient_norm: float = np.inf
    #: the last full unshifted Newton step's max norm (inf if the last step was damped or shifted; nan from
    #: :func:`find_root`, whose step test is in its ``message``; None from a baseline, which takes no Newton step)
    newton_step: float | None = np.inf
    #: the full Newton step before the last one (inf if there was none): the contraction of :func:`_small_step`
    previous_step: float = np.inf
    #: the largest s_k/s_{k−1}² of two successive full steps in the quadratic range (θ ≤ OMEGA_RANGE, s_k above the
    #: round-off floor of OMEGA_FLOOR·xtol·step_scale): the quadratic-convergence constant observed (nan: none)
    omega: float = np.nan
    lambda_min: float | None = None
    soft_mode: np.ndarray | None = None
    escapes: int = 0
    history: list = field(default_factory=list)
    wall_time_s: float = 0.0


def minimise(problem, y0, options: NewtonOptions = NewtonOptions()) -> NewtonResult:
    """Minimise ``problem``'s energy from ``y0`` (see the module docstring); returns a :class:`NewtonResult`."""
    t0 = time.perf_counter()
    y = np.array(y0, dtype=float)
    E, g = problem.energy_and_gradient(y)
    r = NewtonResult(y=y, energy=E, gradient=g, history=[E])
    mu = 0.0
    gradient_scale = getattr(problem, "gradient_scale", None)
    while True:
        gn = problem.gradient_norm(r.y, r.gradient)
        limit = options.xtol * problem.step_scale(r.y)
        small_step = _small_step(r, limit, options.contraction_stop, options.omega)
        gscale = 1.0 if gradient_scale is None else gradient_scale(r.y)
        if gn <= options.gtol * gscale or small_step:
            crit = f"gradient norm {gn:.2e}" + (f", Newton step {r.newton_step:.1e}" if small_step
                                                else f" <= {options.gtol:.1e}" if gradient_scale is None
                                                else f" <= {options.gtol:.1e}·{gscale:.2e}")
            if _stationary_is_final(problem, r, crit, options):
                break
            mu = 0.0
            continue
        if r.iterations >= options.maxiter:
            r.message = (f"iteration cap {options.maxiter} reached with gradient norm {gn:.2e}, "
                         f"last step {r.newton_step:.1e}")
            break
        if options.time_limit is not None and time.perf_counter() - t0 > options.time_limit:
            r.message = (f"time limit {options.time_limit:.1f} s reached with gradient norm {gn:.2e}, "
                         f"last step {r.newton_step:.1e}")
            break
        r.iterations += 1
        accepted, mu = _iteration(problem, r, mu, options)
        r.history.append(r.energy)
        if not accepted:
            r.message = f"line search failed at iteration {r.iterations} (gradient norm {gn:.2e})"
            break
    r.gradient_norm = problem.gradient_norm(r.y, r.gradient)
    if r.lambda_min is None and options.check_stability:
        r.lambda_min = problem.lowest_mode(r.y)[0]
    r.wall_time_s = time.perf_counter() - t0
    return r


#: a first step stops on a coarser grid's ω when this times ω·s² is below the limit (NewtonOptions.omega)
OMEGA_SAFETY = 10.0
#: ω is observed only on pairs of full steps contracting at least this much, the later one above OMEGA_FLOOR times the
#: limit: a step at the round-off floor (the Newton step of a gradient that is round-off) says nothing of ω
OMEGA_RANGE, OMEGA_FLOOR = 0.1, 100.0


def _small_step(r: NewtonResult, limit: float, contraction: bool, omega=None) -> bool:
    """Whether the last full Newton step s_k is below ``limit``, or (``contraction``) the error it leaves is: with the
    contraction θ = s_k/s_{k−1} ≤ ½ of the last two full steps, at most θ/(1 − θ)·s_k (a Newton iteration in its
    quadratic range contracts faster still); after the first full step, with ``omega`` (a coarser grid's quadratic
    constant), at most OMEGA_SAFETY·ω·s². Records the ω it observes in ``r.omega``."""
    if r.newton_step <= limit:
        return True
    if not (contraction and np.isfinite(r.newton_step)):
        return False
    if not (np.isfinite(r.previous_step) and r.previous_step > 0):
        return omega is not None and np.isfinite(omega) and OMEGA_SAFETY * omega * r.newton_step**2 <= limit
    theta = r.newton_step / r.previous_step
    if theta <= OMEGA_RANGE and r.newton_step > OMEGA_FLOOR * limit:
        r.omega = float(np.fmax(r.omega, r.newton_step / r.previous_step**2))
    return theta <= 0.5 and theta / (1 - theta) * r.newton_step <= limit


def _stationary_is_final(problem, r: NewtonResult, crit: str, options: NewtonOptions) -> bool:
    """At a stationary point: done (converged or not), or False after stepping off a saddle."""
    if not options.check_stability:
        r.converged, r.message = True, crit
        return True
    lam, vec = problem.lowest_mode(r.y)
    r.lambda_min, r.soft_mode = lam, vec
    if lam >= -options.stable_tol or r.escapes >= options.max_escapes:
        r.converged = lam >= -options.stable_tol
        r.message = (f"{crit}; smallest Hessian eigenvalue "
                     f"{lam:.3e} ({'stable' if r.converged else 'a saddle, escapes exhausted'})")
        return True
    r.y, r.energy, r.gradient = escape_saddle(problem, r.y, r.energy, vec)
    r.escapes += 1
    r.newton_step = r.previous_step = np.inf
    return False


def escape_saddle(problem, y, E, vec):
    """Step off a saddle along its unstable eigenvector: the lower of ± a quadratic-model step, of max norm 0.3, 0.1,
    0.03 or 0.01 times the problem's ``amplitude_scale`` (1 without one)."""
    scale = getattr(problem, "amplitude_scale", None)
    vec = vec / np.max(np.abs(vec))
    if scale is not None:
        vec = vec * scale(y)
    best = (E, y)
    for alpha in (0.3, 0.1, 0.03, 0.01):
        for sign in (1.0, -1.0):
            yt = y + sign * alpha * vec
            Et = problem.energy(yt)
            if Et < best[0]:
                best = (Et, yt)
        if best[0] < E:
            break
    E, y = best
    return y, E, problem.energy_and_gradient(y)[1]


def _iteration(problem, r: NewtonResult, mu: float, options: NewtonOptions):
    """One globalised step from r.y, updating r in place; returns (accepted, the next shift μ)."""
    y, E, g = r.y, r.energy, r.gradient
    for _ in range(30 if options.shift else 1):
        s = _shifted_step(problem, y, g, mu)
        if s is None:
            mu = max(10 * mu, 1.0)
            continue
        slope = float(np.sum(g * s))
        # Near convergence the energy change is below its round-off (E sums O(N) terms) and the gradient
        # is round-off noise (so g·s may even have either sign): take the full Newton step on the size
        # of the Newton decrement alone.
        noise = options.round_off_slope
        if noise is not None and mu == 0.0 and abs(slope) < noise * _energy_scale(problem, y, E):
            _accept(problem, r, y + s, float(np.max(np.abs(s))))
            return True, mu
        if slope >= 0 and options.shift:
            mu = max(10 * mu, 1.0)
            continue
        ok, t, yt, Et = armijo(problem, y, E, s, slope, options.min_step, options.energy_slack)
        if ok and t == 1.0 and mu == 0.0 and options.parabolic:
            t, yt, Et = _parabolic_step(problem, y, E, s, slope, yt, Et)
        if ok or (options.accept_failed_search and not options.shift):
            _accept(problem, r, yt, float(np.max(np.abs(s))) if (t == 1.0 and mu == 0.0) else np.inf)
            return True, (0.0 if (t == 1.0 or mu == 0.0) else max(mu, 1e-3))
        mu = max(10 * mu, 1e-2)
    return False, mu


def _energy_scale(problem, y, E) -> float:
    """max(|E|, the problem's ``energy_scale(y)``): what the round-off of a slope g·s is relative to."""
    scale = getattr(problem, "energy_scale", None)
    return max(abs(E), 0.0 if scale is None else scale(y))


def _shifted_step(problem, y, g, mu):
    """The Newton step with shift μ, or None if the system is singular or the step not finite."""
    try:
        s = problem.newton_step(y, g, mu)
    except np.linalg.LinAlgError:
        return None
    return s if np.all(np.isfinite(s)) else None


def _accept(problem, r: NewtonResult, y, newton_step):
    r.y = y
    r.energy, r.gradient = problem.energy_and_gradient(y)
    r.previous_step, r.newton_step = r.newton_step, newton_step


def armijo(problem, y, E, s, slope, min_step=1e-4, slack=0.0):
    """Backtracking (halving) from the full step until E(y + t s) ≤ E + 10⁻⁴ t min(slope, 0) + slack·|E|.

    Returns (passed, t, y + t s, E(y + t s)); when no t > ``min_step`` passes, the last trial.
    """
    t = 1.0
    descent = min(slope, 0.0)
    while True:
        yt = y + t * s
        Et = problem.energy(yt)
        if np.isfinite(Et) and Et <= E + 1e-4 * t * descent + slack * abs(E):
            return True, t, yt, Et
        if t * 0.5 <= min_step:
            return False, t, yt, Et
        t *= 0.5


def _parabolic_step(problem, y, E, s, slope, y1, E1):
    """(t, y + t s, E) after a passed full step, with t from the parabola through E(0), E'(0) and E(1).

    Long rods have one soft collective mode (the envelope's decay length) whose curvature changes by
    factors of several between iterates: the Newton step then over- or undershoots along it by O(1), and
    halving alone converges only linearly. One extra energy fixes most of it; in the quadratic regime
    t* ≈ 1 and the full step is kept.
    """
    curv = E1 - E - slope
    t_star = -slope / (2 * curv) if curv > 0 else 2.0
    if not 0.8 <= t_star <= 1.25:
        t_star = min(max(t_star, 0.2), 3.0)
        y_star = y + t_star * s
        E_star = problem.energy(y_star)
        if np.isfinite(E_star) and E_star < E1:
            return t_star, y_star, E_star
    return 1.0, y1, E1




@dataclass(frozen=True)
class RootOptions:
    """Stopping tests and caps of :func:`find_root`."""

    #: converged when ``residual_norm`` ≤ gtol·``residual_scale``
    gtol: float = 1e-9
    #: converged when a step's ``step_norm`` is ≤ xtol·``step_scale`` at the new iterate (None: no step test)
    xtol: float | None = 1e-10
    maxiter: int = 40
    #: every step is cut to this max norm (None: uncapped)
    max_step: float | None = None


class NewtonFailure(Exception):
    """Raised by a problem of :func:`find_root` from ``residual`` or ``step`` when it cannot go on (the message says
    why: the iteration left the parameter's range, a bordered system is singular, ...)."""


#: the names in :func:`find_root`'s messages without the problem's own ``labels``
ROOT_LABELS = ("residual norm", "scale", "scale")


def find_root(problem, y0, options: RootOptions = RootOptions(), deflation=None) -> NewtonResult:
    """Newton on F(y) = 0 from ``y0``: full steps s, J s = −F, each cut to ``options.max_step`` in max norm.

    Parameters
    ----------
    problem
        Anything with ``residual(y)`` (F), ``residual_norm(y, F)``, ``step(y, F)`` (the user-supplied linear solve:
        s with J s = −F; it may raise ``numpy.linalg.LinAlgError``) and, with ``options.xtol``, ``step_scale(y)``.
        Optionally ``residual_scale(y)`` (the gradient test's size, 1 without it), ``step_norm(y, s)`` (the step
        test's norm, max|s| without it), ``energy_and_gradient(y)`` (F = ∇E: the result's energy and gradient at the
        last iterate) and ``labels`` (the names of the residual norm, its scale and the step scale in the messages).
        ``residual`` and ``step`` may raise :class:`NewtonFailure`: the iteration ends, not converged.
    y0 : numpy.ndarray
        The start.
    options : RootOptions
        The stopping tests and the step cap.
    deflation : optional
        None, or the deflation operator M(y) of the states to keep off (Farrell, Birkisson & Funke, SIAM J. Sci.
        Comput. 37, A2026, 2015): an object with ``grad_log(y)`` (∇ ln M, or None at a deflated state) and
        ``is_known(y)`` (a root that is a deflated state). The iteration is then Newton on M(y)F(y), whose step is
        the plain one rescaled, s / (1 − ∇ln M · s), and a root that is a known state is not converged.

    Returns
    -------
    NewtonResult
        ``iterations`` counts the steps taken; ``message`` says why the iteration ended.
    """
    t0 = time.perf_counter()
    y = np.array(y0, dtype=float)
    name, residual_label, step_label = getattr(problem, "labels", ROOT_LABELS)
    residual_scale = getattr(problem, "residual_scale", None)
    step_norm = getattr(problem, "step_norm", None)
    F, at_y = None, np.nan  # the last residual, and its norm if it is y's
    converged, iterations, message = False, options.maxiter, f"iteration cap {options.maxiter} reached"
    for it in range(1, options.maxiter + 1):
        try:
            F = problem.residual(y)
            rn = problem.residual_norm(y, F)
            scale = 1.0 if residual_scale is None else residual_scale(y)
            if rn <= options.gtol * scale:
                iterations, at_y = it - 1, rn
                converged = deflation is None or not deflation.is_known(y)
                message = (f"{name} {rn:.2e} <= {options.gtol:.1e}·{residual_label} ({scale:.2e})" if converged
                           else "a known state (the deflation did not keep the iteration off it)")
                break
            s = _root_step(problem, y, F, deflation)
        except NewtonFailure as exc:
            iterations, message = it, str(exc)
            break
        size = float(np.max(np.abs(s)))
        cap = options.max_step
        y = y + (s if cap is None or size <= cap else s * (cap / size))
        if not np.all(np.isfinite(y)):
            iterations, message = it, "the iterate is not finite"
            break
        if options.xtol is not None:
            norm = size if step_norm is None else step_norm(y, s)
            if norm <= options.xtol * problem.step_scale(y):
                converged, iterations, message = True, it, f"Newton step {norm:.1e} <= xtol·{step_label}"
                break
    energy = np.nan
    if hasattr(problem, "energy_and_gradient"):
        energy, F = problem.energy_and_gradient(y)
        energy, at_y = float(energy), problem.residual_norm(y, F)
    return NewtonResult(y=y, energy=energy, gradient=F, converged=bool(converged), message=message,
                        iterations=iterations, gradient_norm=at_y, newton_step=np.nan,
                        wall_time_s=time.perf_counter() - t0)


def _root_step(problem, y, F, deflation):
    """The Newton step of :func:`find_root` at y, deflated; raises :class:`NewtonFailure` where there is none."""
    try:
        s = problem.step(y, F)
    except np.linalg.LinAlgError:
        s = None
    if s is None or not np.all(np.isfinite(s)):
        raise NewtonFailure("singular Newton matrix")
    if deflation is None:
        return s
    lnm = deflation.grad_log(y)
    if lnm is None:
        raise NewtonFailure("at a known state")
    a = float(np.dot(lnm, s))
    if not (abs(1.0 - a) > 1e-12):
        raise NewtonFailure("the deflated step is singular")
    return s / (1.0 - a)


def polish(grad, z, *, steps=3, h=1e-6, energy=None):
    """A few Newton steps on a small problem's exact gradient ``grad(z)`` with its central-difference Hessian (step
    ``h``), from the point an optimiser stopped at (its gradient tolerance) to a stationary point to round-off. With
    ``energy``, a step that is not finite or raises the energy is not taken and the polish stops. Returns (z, the
    last Hessian, symmetrised, the last step); the last step is the remaining error of z. A singular Hessian raises
    ``numpy.linalg.LinAlgError``."""
    H = step = None
    for _ in range(steps):
        H = np.array([(grad(z + h * e) - grad(z - h * e)) / (2 * h) for e in np.eye(z.size)])
        H = 0.5 * (H + H.T)
        step = np.linalg.solve(H, -grad(z))
        if energy is not None and not (np.all(np.isfinite(step))
                                       and energy(z + step) <= energy(z) + 1e-15 * max(abs(energy(z)), 1.0)):
            break
        z = z + step
    return z, H, step

