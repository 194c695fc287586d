"""The full numerics: minimise the discretised energy, with scene sizing, refinement error estimates,
onset detection, several starts, and the paper's conjugate gradient as a baseline.

``solve_full(params, *, tol, method, **options) -> Solution`` is what ``mtlib.solve`` calls for
the methods "newton" (default: exact banded Newton, see :mod:`.discretisation`),
"cg" (the paper's nonlinear conjugate gradient) and "lbfgs".

The pipeline of one solve (``solve_full`` is a short driver over one module-level function per step):

1. **Scene** (``_scene``, from :func:`.scene.choose_scene`): the expected decay length Λ = √(12η/ε)
   (η the medium's effective quartic coefficient, corrected for the geometric nonlinearity) and the
   wavelength 2π fix the domain L = Λ·min(ln(10/tol), 2.5 + ln(10/tol)/1.6) + 2·2π (where the fields' change
   from cutting the rod has fallen below tol/10, measured) and the grid: 2h = min(0.2, (tol/7e-3)^¼) for the
   coarse level, h for the reported one.
2. **Onset** (``onset_load``): if φ does not exceed the load at which the discretised straight
   rod loses stability, the answer is u ≡ 0 (``info['state'] = 'straight'``, converged; ``_straight``).
3. **Start** (``_starts``, ``_screen_starts``) on a cheap grid (h = 0.2): the adiabatic profile, plus
   ``initial=`` (x, u) if given (warm start) and, with ``screen_starts=True``, a longer-decaying variant (2Λ);
   each minimised and checked for stability; the lowest energy wins, and starts that ended in a
   different state are reported.
4. **Grid sequencing** (``_sequence_grids``): the chosen state is interpolated to the coarse and the
   reported grids (Newton needs a few steps on each; on a large grid level 0 is solved first, and the reported grid
   starts from the Richardson prediction of levels 0 and 1). The far end is checked: if (|u| in the last 10 % of
   the rod / max|u|)² exceeds tol, L is doubled (up to ``max_length``).
5. **Stability** on the reported grid (``_stability``): the start grid's soft mode's Rayleigh quotient,
   and an O(N) positive-definiteness certificate (else that grid's own smallest eigenvalue).
6. **Extrapolation and error estimate** (``_extrapolate``, ``_refinement``, ``_resolve``): the fields and v are
   Richardson-extrapolated over the nested grids (h, 2h) — fourth order —; for every quantity Q the estimate is
   the grid part 3·|R_h − R_2h|/15 (the same extrapolation over (2h, 4h)) plus the domain part, twice the
   amplitude of Q_2L − Q_L over two lengths λ/8 apart (``_domain_part``), on the coarsest grid (4h, or the start
   grid where that is coarser), all analysed in the same fit window. The domain part is zero where the length is the
   rod's own (a ``length`` given by the caller, or a free far end): the answer is then that finite rod's, and its
   estimate the grid part alone. While it exceeds tol, the larger part is acted on: the spacings halved, or the rod
   made 1.5× longer.
7. **Report** (``_messages``, ``_info``): the message and the ``info`` dict of the Solution.

>>> from mtlib.model import Params
>>> s = solve_full(Params(phi=2.5, eps=0.1, eta=1.0), tol=1e-3)
>>> s.converged, s.info["state"], round(s.amplitude, 2)
(True, 'buckled', 0.66)
>>> s.error_estimate["amplitude"] < 1e-3 * s.amplitude
True
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ...analysis import profile as analysis
from ...model import Params, check_tol
from ...model.scene import MIN_LENGTH, Scene
from .. import registry
from ..conditions import stiffening
from ..solution import ERROR_FIELDS, Solution, refinement_error, worst_relative
from .deflation import equilibrium_newton
from .discretisation import PROBLEMS, Discretisation
from .minimise import newton_minimise, scipy_minimise
from .scene import (DOMAIN_POWER, START_SPACING, _adiabatic_start, _cached_onset, _extend, _intervals, _phase_warp, _resample,
                    asymptotic_estimates, check_budget, choose_scene, compression_reach, discrete_onset,
                    predicted_seconds)
from .stability import DeadlinePassed, certify_positive_definite, morse_index, onset_load, smallest_eigenvalue

__all__ = ["solve_full", "choose_scene", "asymptotic_estimates", "onset_load", "discrete_onset",
           "Discretisation", "MINIMISERS", "check_time_limit", "DeadlinePassed"]


#: Below this tol every minimisation of a solve stops only on a full Newton step below xtol, never on the gradient norm
#: alone (gtol 1e-9·‖u‖): with a soft mode of curvature λ_min the gradient test leaves an error ~ g/λ_min in the state, up
#: to 1e-5 relative near onset (λ_min = 4e-3 at φ = 2.01, max|u| = 0.033). Measured there, at tol 1e-7: the doubled
#: rod's decay length differed from level 0's by 4e-7 relative at L = 656 (by 1e-13 once both were converged), an
#: apparent domain error that lengthened the rod twice (64 065 points, 0.29 s; strict: 28 473 points, 0.12 s); strict
#: for those two levels alone left the reported max|u| 3e-8 off, twice its estimate. Above it the test costs a
#: Newton step per grid (+20 % at tol 0.1) for an error far below tol
STRICT_TOL = 1e-5
#: Newton's default iteration cap per minimisation. A stiffening medium near its strain limit (φ = 20, max|u| = 0.96 us)
#: needs 149 on its start grid: the barrier at us cuts most steps short, and the first stationary point reached is a
#: saddle, left along its unstable mode. At 100 that start ended unfinished, and whether the later grids then found the
#: minimum or a saddle depended on round-off
NEWTON_MAXITER = 250


def _newton(d, y0, check_stability, options):
    # strict: stationary only when a full Newton step is below xtol (no stop on the gradient norm alone): STRICT_TOL
    return newton_minimise(d, y0, check_stability=check_stability, gtol=0.0 if options.get("strict") else 1e-9,
                           maxiter=options.get("maxiter", NEWTON_MAXITER), time_limit=options.get("time_limit"),
                           omega=options.get("omega"))


def _scipy(name):
    def run(d, y0, check_stability, options):
        return scipy_minimise(d, y0, algorithm=name, check_stability=check_stability,
                              maxiter=options.get("maxiter", 20000), time_limit=options.get("time_limit"),
                              gtol=options.get("gtol", 1e-6))
    return run


#: the methods of the full numerics: name -> (minimiser, iteration budget of the screening starts, i.e. all
#: but the first, summary); each is registered below
MINIMISERS = {
    "newton": (_newton, 25, "the full discretised energy, exact banded Newton (O(N) a step), error from refinement"),
    "cg": (_scipy("CG"), 20000, "the full discretised energy, nonlinear conjugate gradient (the paper's; a baseline)"),
    "lbfgs": (_scipy("L-BFGS-B"), 20000, "the full discretised energy, L-BFGS (a quasi-Newton baseline)"),
}


def _minimise(d, y0, method, check_stability, options):
    return MINIMISERS[method][0](d, y0, check_stability, options)


def _quantities(d, r, window, spread=True):
    """The fields of a minimiser; ``spread``: with max|u|'s amplitude_spread (the nested levels' error estimate needs
    it, the domain part's rods do not)."""
    u = d.full_u(r["y"])
    a = analysis.analyse(d.x, u, window=window, spread=spread)
    a["energy"] = r["energy"]
    return a


def _same_state(d, ya, yb, rel=1e-3):
    """Whether two minimisers are the same state up to the mirror symmetry u -> -u."""
    ua, ub = d.full_u(ya), d.full_u(yb)
    scale = max(np.max(np.abs(ua)), np.max(np.abs(ub)), 1e-300)
    return min(np.max(np.abs(ua - ub)), np.max(np.abs(ua + ub))) <= rel * scale


def _straight(params, d, method, t0, onset, est, scene, problem):
    info = dict(phi_c_asymptotic=est["phi_c"], onset_minus_phi_c=onset - est["phi_c"], problem=problem,
                scene=scene, lambda_min=None, message_detail="phi <= onset load of the discretised straight rod")
    if d.compression is not None:  # the straight compressible rod carries its force P(x) = μe along the rod
        # its energy is second order in h: extrapolated over h and 2h, with Richardson's estimate (not exact)
        d_c = Discretisation(params, d.length, max(4, d.N // 2), d.problem, profile=d.profile,
                             stretch_modulus=d.stretch_modulus)
        e_f, e_c = d.energy(np.zeros(d.size)), d_c.energy(np.zeros(d_c.size))
        factor = (d_c.h / d.h) ** ORDER - 1.0
        info.update(stretch_modulus=d.stretch_modulus)
        sol = Solution.straight(params, method, d.x, onset_load=onset, info=info, started=t0, v=d.v(np.zeros(d.size)),
                                energy=e_f + (e_f - e_c) / factor, message=(
                                    f"straight rod: phi={params.phi} <= onset {onset:.6f} of the discretised "
                                    f"compressible rod"))
        sol.error_estimate["energy"] = abs(e_f - e_c) / factor
        return sol
    if d.free_shift and problem == "free_end":  # the whole rod slides by c: v = c, E = −φc/2 (exact on every grid)
        y = d.straight()
        return Solution.straight(params, method, d.x, onset_load=onset, info=info, started=t0, v=d.v(y),
                                 energy=d.energy(y), message=(f"straight rod: phi={params.phi} <= onset {onset:.6f} of "
                                                              "the discretised rod with a free far end"))
    return Solution.straight(params, method, d.x, onset_load=onset, info=info, started=t0,
                             message=(f"straight rod: phi={params.phi} <= onset {onset:.6f} of the discretised "
                                      f"problem (asymptotic phi_c = {est['phi_c']:.6f})"))


#: the default wall-time budget of one solve (s): past it the solve returns converged=False with its best state
DEFAULT_TIME_LIMIT = 60.0
#: the default cap of the domain length (a scene that needs more is refused up front unless max_length is given)
MAX_LENGTH = 2e4


def solve_full(params: Params, *, tol: float = 1e-4, method: str = "newton", problem: str = "one_end",
               length: float | None = None, spacing: float | None = None, initial=None,
               refine: bool = True, max_length: float | None = None, **options) -> Solution:
    """Minimise the discretised energy for ``params`` to relative accuracy ``tol``.

    ``tol`` guarantees: when ``converged``, ``error_estimate[k] <= tol·|Q_k|`` for every field of ``TOL_FIELDS``
    (energy, amplitude, decay_length, wavenumber; the envelope prefactor carries its estimate but is not held to tol).
    Measured (Fig 1, φ = 2.5, ε = 0.1, η = 1, tol 1e-3 … 1e-8, against tol 1e-10 in the same fit window,
    tests/test_tol_contract.py): the estimate is 2.7-4x the actual error (actual/estimate 0.25-0.37), so the
    delivered error is below tol/2; typically the worst field delivers tol/6 where the spacing law sets the grid
    (tol <= 1e-5 there) and far less at loose tol, where the spacing floor 2h <= 0.2 holds it near 2e-6 (tol/50 at
    1e-4, tol/500 at 1e-3). ``refine=False`` gives NaN estimates, and ``converged`` then checks no estimate.

    Options: ``method`` "newton" | "cg" | "lbfgs"; ``problem`` "one_end" (load at x = 0, v(L) = 0)
    or "symmetric" (the paper's loads at both ends) or "clamped_end" (a finite rod clamped at x = L: give its
    ``length``); ``length`` / ``spacing`` override the scene (a given ``length`` is the rod's own: the fields and
    ``error_estimate`` are that finite rod's, with no domain part, however loud its far end);
    ``initial`` = (x, u) adds a warm start; ``refine=False`` skips the refinement solves (then
    ``error_estimate`` holds NaN); ``maxiter`` (per minimisation) and ``time_limit`` (s, the whole solve; default
    ``DEFAULT_TIME_LIMIT`` = 60) cap the minimisers — reaching a cap gives ``converged=False`` with the best state
    so far and says so in ``message``; a scene predicted beyond the budget (:func:`.scene.check_budget`: a decay
    longer than the default ``max_length`` = 2e4 holds, a grid beyond memory or ``time_limit``) is refused up front; ``fit_window`` =
    (x_first, x_last) measures the fields in that window (another solution's ``info['fit_window']``);
    ``profile={"eta": "1 + 9*exp(-x/5)"}`` lets medium parameters vary along the rod (expressions in x, see
    :func:`.discretisation.profile_kernels`; the scalar values in ``params`` size the scene and the start, so give the
    far-field medium there); ``screen_starts=True`` adds a longer-decaying start; ``equilibrium=True`` (with ``initial=``) refines *any*
    equilibrium, a saddle as well as a minimum: every grid is solved by Newton on ∇E = 0 (no energy descent, no
    saddle escape), and ``info`` carries its ``morse_index`` (negative Hessian eigenvalues on the reported grid)
    and lowest ``eigenvalues`` instead of the stability verdict (see :mod:`mtlib.workflows.states`).

    ``info`` keys: state ('buckled' | 'straight'), onset_load, phi_c_asymptotic,
    onset_minus_phi_c, problem, scene, iterations (per level), gradient_norm, newton_step,
    lambda_min (smallest eigenvalue of H/h on the stability grid), lambda_min_grid_points,
    lambda_min_rayleigh (Rayleigh quotient of that eigenvector on the reported grid: an upper
    bound of its λ_min), stable_certified (True: the Hessian on the reported grid is proven positive
    definite by a banded Cholesky factorisation; False: lambda_min is then that grid's own), starts (name, energy, converged, lambda_min, same_state), ended_elsewhere
    (names of starts that ended in another state), far_end_ratio, domain_doublings, fit_window,
    levels (quantities on the coarse / reported grids, and the domain part's three rods), minimisations (every
    minimisation in the order it ran: intervals, length, Newton steps), observed_order (from the
    energies of the three grids h, h/2, h/4 when ``observed_order=True``).

    >>> from mtlib.model import Params
    >>> solve_full(Params(phi=1.5, eps=0.1, eta=1.0)).info["state"]
    'straight'
    """
    t0 = time.perf_counter()
    _check_options(method, problem, tol, length, spacing, options)
    capped, max_length = max_length is None and length is None, MAX_LENGTH if max_length is None else max_length
    budget = options.get("time_limit", DEFAULT_TIME_LIMIT)
    run = _Run(params, problem, method, dict(options, deadline=t0 + budget, strict=tol < STRICT_TOL),
               asymptotic_estimates(params))
    scene = _scene(params, tol, length, spacing, max_length, options.get("stretch_modulus"))
    check_budget(params, tol, scene, time_limit=budget, capped=capped)
    L = scene["length"]
    onset = _cached_onset(params, L, _intervals(L, scene["coarse_spacing"]), problem, options.get("stretch_modulus"))
    if params.phi <= onset:
        return _straight(params, run.grid(L, scene["spacing"]), method, t0, onset, run.est, scene, problem)
    d_s = _start_grid(run, scene)
    starts = _screen_starts(run, d_s, _starts(run, d_s, onset, initial))
    seq, ext, err, levels, err_msgs = _resolve(run, d_s, starts["best"], scene, tol, length, spacing, max_length,
                                               refine)
    qf = ext["fields"]
    msgs = _messages(seq, starts, tol, length) + err_msgs
    stab = (_morse(run, seq.d_f, seq.r_f, msgs) if options.get("equilibrium")
            else _stability(run, d_s, starts["best"], seq.d_f, seq.r_f, msgs))
    converged, exhausted = _verdict(run, seq, err, qf, stab, tol, length, budget, msgs)
    try:
        observed = _observed_order(run, seq) if options.get("observed_order") and not run.out_of_time() else None
    except DeadlinePassed:
        observed = None
    info = dict(_info(run, onset, scene, starts, seq, stab, qf, levels, observed), budget_exhausted=bool(exhausted))
    return Solution.from_profile(params, method, seq.d_f.x, seq.u_f, ext["v"], energy=qf["energy"], measured=qf,
                                 error_estimate=err, converged=converged, message="; ".join(msgs), info=info,
                                 budget_exhausted=bool(exhausted), grid_points=seq.d_f.N + 1, domain_length=seq.L,
                                 started=t0)


def _verdict(run, seq, err, qf, stab, tol, length, budget, msgs) -> tuple[bool, str]:
    """(converged, why the budget ran out or ""), with the messages for both appended to ``msgs``. Converged: the
    reported grid's minimiser stopped on its own test, the far end is quiet (or the length is the rod's own), the time
    budget held, every TOL_FIELDS estimate is <= tol (NaN, refine=False, is not checked) and, outside equilibrium
    mode, the state is stable."""
    exhausted = run.exhausted()
    if exhausted:
        msgs.insert(0, f"time budget time_limit={budget:g} s exhausted ({exhausted}): the best state so far is "
                       "reported, its values depend on the machine's speed (raise time_limit or tol)")
    converged = bool(seq.r_f["converged"] and (_quiet(seq.far, tol) or length is not None) and not exhausted
                     and not worst_relative(err, qf) > tol)
    if stab["lambda_min"] is not None and stab["lambda_min"] < -1e-8 and not run.options.get("equilibrium"):
        converged = False
        msgs.append(f"the state found is unstable (smallest Hessian eigenvalue {stab['lambda_min']:.2e})")
    return converged, exhausted


@dataclass(frozen=True)
class _Run:
    """What every step of one solve shares: the problem, the minimiser and the asymptotic estimates."""

    params: Params
    problem: str
    method: str
    options: dict
    est: dict

    def grid(self, length, spacing) -> Discretisation:
        return self.level(length, _intervals(length, spacing), 0)

    grids: dict = field(default_factory=dict)
    #: every minimisation of the solve in the order it ran: (intervals, length, Newton steps); ``info["minimisations"]``
    log: list = field(default_factory=list)
    #: the time budget's state: "fallback" (a refinement finished within it: a later one that runs out is dropped for
    #: it, :func:`_resolve`) and "notes" (what the budget cut short, for the message)
    budget: dict = field(default_factory=lambda: dict(fallback=False, notes=[]))

    def level(self, length, n0: int, k: int) -> Discretisation:
        """Level k of a nested sequence: n0·2^k intervals, so every node of level k is a node of level k+1. One object
        per grid in a solve: its band-assembly plans are built once (a 10⁶-point grid's took 0.16 s a solve when
        level 0 was built three times)."""
        key = (float(length), n0 * 2**k)
        if key not in self.grids:
            self.grids[key] = Discretisation(self.params, length, n0 * 2**k, self.problem,
                                             profile=self.options.get("profile"),
                                             stretch_modulus=self.options.get("stretch_modulus"))
        return self.grids[key]

    def minimise(self, d, y0, check_stability=False, options=None):
        options = self.options if options is None else options
        if self.budget["fallback"] and self.out_of_time():  # a finished refinement stands: drop this one (_resolve)
            raise DeadlinePassed("the time budget ran out before a minimisation")
        if options.get("equilibrium"):  # any equilibrium, a saddle as well as a minimum: Newton on ∇E = 0
            return equilibrium_newton(d, y0, maxiter=options.get("maxiter", 40))
        # the budget is the whole solve's: each minimisation gets what is left of it
        left = max(options["deadline"] - time.perf_counter(), 0.0)
        r = _minimise(d, y0, self.method, check_stability, dict(options, time_limit=left))
        d.forget_states()  # the grid is kept for the solve (level), its states need not be
        self.log.append((d.N, d.length, int(r["iterations"])))
        return r

    def out_of_time(self) -> bool:
        return time.perf_counter() >= self.options["deadline"]

    def left(self) -> float:
        """The seconds left of the time budget."""
        return self.options["deadline"] - time.perf_counter()

    def exhausted(self) -> str:
        """Why the time budget was exhausted ("" if it was not): it ran out, or a step that would not fit was skipped."""
        notes = list(self.budget["notes"])
        if self.out_of_time() and not notes:
            notes.append("it ran out")
        return "; ".join(notes)

    def warp(self, h_from, h_to):
        return _phase_warp(self.params, self.est, h_from, h_to)


_OPTIONS = ("maxiter", "time_limit", "gtol", "observed_order", "warm_only", "fit_window", "screen_starts",
            "equilibrium", "profile", "stretch_modulus")


def _check_options(method, problem, tol, length, spacing, options):
    if method not in MINIMISERS:
        raise ValueError(f"parameter method={method!r} is unknown; allowed: {list(MINIMISERS)}")
    if problem not in PROBLEMS:
        raise ValueError(f"parameter problem={problem!r} is unknown; allowed: {list(PROBLEMS)}")
    check_tol(tol)
    for name, val in (("length", length), ("spacing", spacing)):
        if val is not None and not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ValueError(f"parameter {name}={val!r} is out of range; allowed: a finite number > 0")
    # the profile and the stretch modulus are validated as the Scene validates them (one rule)
    Scene(stretch_modulus=options.get("stretch_modulus"), profile=options.get("profile"))
    if options.get("stretch_modulus") is not None:
        if problem == "symmetric":
            raise ValueError("stretch_modulus is treated for problem='one_end' and 'clamped_end'; the symmetric rod "
                             "(loads at both ends) is not")
    unknown = set(options) - set(_OPTIONS)
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)}; allowed: {', '.join(_OPTIONS)}")
    check_time_limit(options.get("time_limit", DEFAULT_TIME_LIMIT))


def check_time_limit(limit) -> float:
    """A wall-time budget ``time_limit`` (s), checked: a finite number > 0 (the one rule of every entry point)."""
    if isinstance(limit, bool) or not (isinstance(limit, (int, float)) and 0 < limit < math.inf):
        raise ValueError(f"parameter time_limit={limit!r} is out of range; allowed: a number of seconds > 0")
    return float(limit)


def _scene(params, tol, length, spacing, max_length, stretch_modulus=None) -> dict:
    """The scene of :func:`.scene.choose_scene`, with the caller's length / spacing, checked; a compressible rod's is
    long enough for the onset's Airy mode (:func:`.scene.compression_reach`)."""
    scene = choose_scene(params, tol, max_length=max_length)
    if stretch_modulus is not None:
        scene["length"] = min(max(scene["length"], compression_reach(params, stretch_modulus, tol)), max_length)
    if length is not None:
        scene["length"] = float(length)
    if spacing is not None:
        scene["spacing"] = float(spacing)
        scene["coarse_spacing"] = 2 * float(spacing)
    L, h_fine = scene["length"], scene["spacing"]
    if L < MIN_LENGTH:
        raise ValueError(f"domain length {L:.3g} is too short; allowed: at least four wavelengths (8π)")
    if L / h_fine > 2e7:
        raise ValueError(f"the grid would have {L / h_fine:.3g} points; allowed: at most 2e7 (raise tol or spacing)")
    return scene


def _start_spacing(scene):
    """The start grid's spacing: START_SPACING, or the coarse level's where that is coarser. (It was capped at four
    times the coarse spacing; on fine grids that made the start grid, its iterations from the adiabatic start and its
    Lanczos dear: 10⁶ points at ε = 1e-4 took 15 Newton steps on 125 000 intervals, 1.5 s, against 14 on 16 858 now,
    0.2 s; level 0, then solved first from it, takes 8 steps instead of 3.)"""
    return max(scene["coarse_spacing"], START_SPACING)


def _start_grid(run: _Run, scene) -> Discretisation:
    """The grid of the starts: at the start spacing, or, where one of the nested levels (level 0 or 1) is within a
    factor 2 finer than that, the level itself, so that its minimisation is not repeated (starting on level 0 at
    twice the start spacing was measured slower: the start takes as many Newton steps there and level 1 more)."""
    L, h_coarse, h_start = scene["length"], scene["coarse_spacing"], _start_spacing(scene)
    n0 = _level0_intervals(L, h_coarse)
    for k in (0, 1):
        if L / (n0 * 2**k) <= h_start * (1 + 1e-9) and L / (n0 * 2**k) >= 0.5 * h_start:
            return run.level(L, n0, k)
    return run.grid(L, h_start)


def _level0_intervals(L, h_coarse) -> int:
    """n0, the intervals of level 0 (spacing about 2·h_coarse) of the nested sequence n0·2^k on a rod of length L."""
    return max(4, math.ceil(L / (2 * h_coarse)))


#: the screening start (``screen_starts=True``): a longer-decaying adiabatic profile that looks for a lower state.
#: Off by default: over 60 cases (the quartic, stiffening, sextic and quartic + sextic media; ε = 0.1, 0.01, 1e-3;
#: φ = 2.02 … 4; tol 1e-3) it ended in the ansatz's state 47 times and unfinished at a higher energy 13 times,
#: never lower, while costing a third of a small solve
SCREEN_STRETCH = 2.0


def _starts(run: _Run, d_s, onset, initial):
    """The starts on the cheap grid: the adiabatic profile (the right phase over many wavelengths), with
    ``screen_starts`` a longer-decaying variant, and a warm start if given (first, or alone with ``warm_only``)."""
    params, est = run.params, run.est
    starts = [("ansatz", _adiabatic_start(d_s, params, est, onset))]
    if run.options.get("screen_starts"):
        starts.append(("ansatz_long", _adiabatic_start(d_s, params, est, onset, stretch=SCREEN_STRETCH)))
    if initial is None:
        if run.options.get("warm_only"):
            raise ValueError("option warm_only=True needs initial=(x, u)")
        return starts
    xi, ui = (np.asarray(a, dtype=float) for a in initial)
    if xi.shape != ui.shape or xi.ndim != 1 or xi.size < 4 or not np.all(np.isfinite(ui)):
        raise ValueError("initial must be (x, u): two finite 1-d arrays of the same length (>= 4 points)")
    # a profile on a uniform grid is taken as that grid's discrete solution: correct its phase
    steps = np.diff(xi)
    uniform = np.all(steps > 0) and np.ptp(steps) <= 1e-9 * steps.mean()
    warp = run.warp(float(steps.mean()), d_s.h) if uniform else None
    warm = ("initial", _resample(xi, ui, d_s, warp))
    return [warm] if run.options.get("warm_only") else [warm] + starts


def _screen_starts(run: _Run, d_s, starts) -> dict:
    """Minimise every start (with the stability check); the lowest energy wins."""
    results = []
    for k, (name, y0) in enumerate(starts):
        # the first start is the one expected to be right; the others only look for a lower state
        # and get a screening budget (a far start on a long rod crawls along the soft decay-length
        # mode for hundreds of damped steps before it gets anywhere)
        opts = run.options if k == 0 else dict(
            run.options, maxiter=min(run.options.get("maxiter", NEWTON_MAXITER), MINIMISERS[run.method][1]))
        results.append((name, run.minimise(d_s, y0, True, opts)))
    best_name, best = min(results, key=lambda nr: nr[1]["energy"])
    start_info = [dict(name=name, energy=r["energy"], converged=r["converged"], lambda_min=r["lambda_min"],
                       same_state=bool(_same_state(d_s, r["y"], best["y"]))) for name, r in results]
    elsewhere = [s["name"] for s in start_info if not s["same_state"] and s["converged"]]
    unfinished = [s["name"] for s in start_info[1:] if not s["converged"] and s["name"] != best_name]
    return dict(best=best, best_name=best_name, info=start_info, elsewhere=elsewhere, unfinished=unfinished)


@dataclass
class _Sequence:
    """The coarse and reported grids and their minimisers, after the far-end check. The grids are levels 1
    and 2 of a nested sequence of n0·2^k intervals (level 0, twice as coarse again, serves the error
    estimate of the extrapolation)."""

    L: float
    n0: int
    d_c: Discretisation
    r_c: dict
    d_f: Discretisation
    r_f: dict
    u_f: np.ndarray
    far: float
    doublings: int
    #: level 0's minimiser, when the start grid was level 0 or a large grid solved it first (:func:`_fine_start`); else
    #: None, and :func:`_refinement` solves it
    r_0: dict | None = None
    #: (the start grid, its minimiser) when it is a grid of this length coarser than level 0 (the domain part's grid)
    start: tuple | None = None


def _sequence_grids(run: _Run, d_s, best, scene, tol, length, max_length) -> _Sequence:
    """Carry the start-grid state to the coarse and the reported grids; double L while the far end is loud
    (an explicit ``length`` is kept)."""
    L, h_coarse = scene["length"], scene["coarse_spacing"]
    doublings = 0
    prev = [(d_s.x, d_s.full_u(best["y"]), d_s.h, best)]  # the states solved so far (x, u, h, minimiser), newest last
    while True:
        n0 = _level0_intervals(L, h_coarse)
        d_c = d_s if (d_s.N == 2 * n0 and d_s.length == L) else run.level(L, n0, 1)
        r_0 = best if (d_s.N == n0 and d_s.length == L and d_s.profile == d_c.profile) else None
        if d_c is not d_s and r_0 is None and d_c.N >= EXTRAPOLATED_START_MIN and not d_c.free_shift:
            # a large grid: level 0 first, from the start (the cheaper grid takes the start's error), level 1 from it
            d_0 = run.level(L, n0, 0)
            prev = _bridge(run, L, n0, prev)
            r_0 = run.minimise(d_0, _predicted(run, prev, d_0))
            prev.append((d_0.x, d_0.full_u(r_0["y"]), d_0.h, r_0))
        r_c = best if d_c is d_s else run.minimise(d_c, _predicted(run, prev, d_c))
        d_f = run.level(L, n0, 2)
        r_0, y_f = _fine_start(run, d_c, r_c, d_f, r_0)
        r_f = run.minimise(d_f, y_f, options=_with_omega(run, [r_c, r_0] + [p[3] for p in prev], d_c))
        u_f = d_f.full_u(r_f["y"])
        far = _far_end_ratio(d_f, u_f, run.problem)
        if _quiet(far, tol) or 2 * L > max_length or length is not None or run.out_of_time():
            start = (d_s, best) if (d_s.length == L and d_s.h > 1.5 * L / n0 and not d_s.free_shift) else None
            return _Sequence(L, n0, d_c, r_c, d_f, r_f, u_f, far, doublings, r_0, start)
        doublings += 1
        prev = [(d_f.x, u_f, d_f.h, r_f)]
        L = 2 * L


#: level 0 is bridged from the start grid (:func:`_bridge`) when it is more than this many times finer
BRIDGE_RATIO = 6.0


def _bridge(run: _Run, L, n0, prev):
    """``prev`` with the states of the grids that bridge the newest one to level 0 (n0 intervals): where level 0 is
    more than BRIDGE_RATIO times finer, the grids of 4^j times its spacing (j = 1, 2, …) that are at least twice as fine
    as the newest, coarsest first, each started from the ones before it (:func:`_predicted`).

    10⁶ points (ε = 1e-4, L = 3372 at a given spacing): level 0 (249 988 intervals, h = 0.013) took 8 Newton steps
    (0.9 s) from the start grid at h = 0.2. Bridged by 62 497 intervals (7 steps, 0.15 s), it takes 3 (0.33 s) from
    their prediction, and level 1 takes 2 steps instead of 3 from that of the bridge and level 0."""
    h_prev, h0 = prev[-1][2], L / n0
    if h_prev / h0 <= BRIDGE_RATIO:
        return prev
    spacings = [h0 * 4**j for j in range(1, 8) if h0 * 4**j <= h_prev / 2]
    for h in reversed(spacings):
        d = run.level(L, max(4, round(L / h)), 0)
        r = run.minimise(d, _predicted(run, prev, d))
        prev = prev + [(d.x, d.full_u(r["y"]), d.h, r)]
    return prev


def _predicted(run: _Run, prev, d):
    """The start on grid ``d`` from the states before it (x, u, h, minimiser; the newest last), each carried to d with
    its phase warp: the newest, or where the two newest are of d's length, their Richardson prediction
    U_b + (U_b − U_a)(h_b² − h²)/(h_a² − h_b²) of the second-order expansion in h (U_c + (U_c − U_0)/4 from the
    nested levels 0 and 1 to level 2)."""
    xb, ub, hb = prev[-1][:3]
    yb = _extend(xb, ub, d, run.warp(hb, d.h))
    if len(prev) < 2 or prev[-2][0][-1] != d.length or xb[-1] != d.length:
        return yb
    xa, ua, ha = prev[-2][:3]
    ya = _extend(xa, ua, d, run.warp(ha, d.h))
    return yb + (yb - ya) * ((hb**2 - d.h**2) / (ha**2 - hb**2))


#: from this many intervals of the coarse level on, the reported grid starts from the extrapolation of levels 0 and 1
EXTRAPOLATED_START_MIN = 16000


def _fine_start(run: _Run, d_c, r_c, d_f, r_0):
    """(level 0's minimiser or None, the start of the reported grid d_f): the coarse state carried over, or on a large
    grid its Richardson prediction U_c + (U_c − U_0)/4 from levels 1 and 0 (each carried to d_f with its phase warp).

    A long rod's grids differ by O(h²) in the force that reaches its far field, where the wavenumber is most sensitive
    to it: at ε = 1e-5 the coarse state, copied to h/2, slipped by 0.09 rad and fell 1 % short in amplitude over 10⁴,
    and Newton took 14 steps on the largest grid to unwind it. Level 0 is needed anyway (the error estimate); solved
    first, it makes the prediction."""
    u_c = d_c.full_u(r_c["y"])
    if d_c.N < EXTRAPOLATED_START_MIN or d_f.free_shift:
        return r_0, _resample(d_c.x, u_c, d_f, run.warp(d_c.h, d_f.h))
    d_0 = run.level(d_c.length, d_c.N // 2, 0)
    if r_0 is None:
        r_0 = run.minimise(d_0, _resample(d_c.x, u_c, d_0, run.warp(d_c.h, d_0.h)))
    return r_0, _predicted(run, [(d_0.x, d_0.full_u(r_0["y"]), d_0.h, r_0), (d_c.x, u_c, d_c.h, r_c)], d_f)


def _with_omega(run: _Run, solved, d_c):
    """The reported grid's options: on a large grid, whose start is the Richardson prediction of levels 0 and 1, the
    largest quadratic-convergence constant the coarser grids of this solve (``solved``: their minimisers) observed, so
    that a first step small enough to leave an error below xtol ends the iteration (mesh independence of Newton's
    method; :class:`mtlib.methods.newton.NewtonOptions`). None elsewhere (the run's own)."""
    if d_c.N < EXTRAPOLATED_START_MIN or d_c.free_shift or solved[1] is None:
        return None
    omegas = [r.get("omega", math.nan) for r in solved if r is not None]
    omegas = [w for w in omegas if w is not None and math.isfinite(w)]
    return dict(run.options, omega=max(omegas)) if omegas else None


def _quiet(far, tol) -> bool:
    """Whether the far end is quiet enough for ``tol``: the fields' domain error is about far^DOMAIN_POWER."""
    return far**DOMAIN_POWER <= tol


def _far_end_ratio(d, u, problem):
    """max |u| over the far end (the last 10 %, or the middle 10 % of the symmetric rod) / max |u|."""
    amp = float(np.max(np.abs(u)))
    tail = d.x >= 0.9 * d.length
    if problem == "symmetric":
        tail = np.abs(d.x - d.length / 2) <= 0.05 * d.length
    return float(np.max(np.abs(u[tail]))) / amp if amp > 0 else 0.0


def _messages(seq: _Sequence, starts, tol, length):
    # The start and coarse grids only carry the state to the reported grid, which is minimised to its
    # own small gradient norm: convergence is judged there (and by the stability check). An
    # intermediate grid that stopped at its iteration cap is still reported in the message.
    best, best_name = starts["best"], starts["best_name"]
    msgs = [f"reported grid: {seq.r_f['message']}"]
    if not best["converged"]:
        msgs.append(f"start grid (intermediate): {best['message']}")
    if not seq.r_c["converged"]:
        msgs.append(f"coarse grid (intermediate): {seq.r_c['message']}")
    if not _quiet(seq.far, tol) and seq.d_f.problem != "free_end":  # a free end moves: that is no domain error
        if length is not None:  # the rod's own length: the far end is part of the problem, no error of the answer
            msgs.append(f"the far end is felt: |u| there is {seq.far:.1e} of the amplitude at the given length "
                        f"L={seq.L:.4g} (the fields are this finite rod's, not the semi-infinite rod's)")
        else:
            msgs.append(f"far end not quiet: |u| there is {seq.far:.1e} of the amplitude at L={seq.L:.4g} "
                        "(max_length reached)")
    if starts["elsewhere"]:
        msgs.append(f"start(s) {starts['elsewhere']} ended in another state; kept '{best_name}' (lowest energy)")
    if starts["unfinished"]:
        msgs.append(f"screening start(s) {starts['unfinished']} unfinished within their budget, at higher energy "
                    f"than '{best_name}'")
    return msgs


def _morse(run: _Run, d_f, r_f, msgs) -> dict:
    """The stability fields of an equilibrium found by ``equilibrium=True``: its Morse index on the reported grid
    (the number of negative eigenvalues of H/h; 0: stable) and the lowest eigenvalues (None and [] when the time budget
    ran out first)."""
    try:
        index, vals = morse_index(d_f, r_f["y"], deadline=run.options["deadline"])
    except DeadlinePassed:
        msgs.append("Morse index not computed: the time budget ran out")
        return dict(lambda_min=math.nan, lambda_min_grid_points=d_f.N + 1, lambda_min_rayleigh=math.nan,
                    stable_certified=False, morse_index=None, eigenvalues=[])
    return dict(lambda_min=float(vals[0]), lambda_min_grid_points=d_f.N + 1, lambda_min_rayleigh=math.nan,
                stable_certified=index == 0 and vals.size == 1, morse_index=index, eigenvalues=[float(v) for v in vals])


def _stability(run: _Run, d_s, best, d_f, r_f, msgs) -> dict:
    """λ_min of the state: the start grid's, its soft mode's Rayleigh quotient on the reported grid (cheap),
    and an O(N) certificate on the reported grid itself (banded Cholesky of H_B ⪯ H); where that cannot
    prove it, the reported grid's own smallest eigenvalue (shift-invert, a few banded solves)."""
    lam_min, lam_grid = best["lambda_min"], d_s.N + 1
    deadline = run.options["deadline"]
    try:
        vec = best.get("soft_mode")
        if vec is None:
            lam_min, vec = smallest_eigenvalue(d_s, best["y"], return_vector=True, deadline=deadline)
        w = _resample(d_s.x, d_s.full_u(vec), d_f, run.warp(d_s.h, d_f.h))
        if d_f.free_shift:
            w[-1] = vec[-1] if d_s.free_shift else 0.0
        lam_ray = float(np.sum(w * d_f.hessp(r_f["y"], w)) / np.sum(w * w) / d_f.h)
    except Exception as exc:  # pragma: no cover - reported, not hidden (DeadlinePassed too)
        lam_ray = math.nan
        msgs.append(f"stability check failed: {exc}")
    certified = certify_positive_definite(d_f, r_f["y"])
    if not certified:
        try:
            lam_min, lam_grid = smallest_eigenvalue(d_f, r_f["y"], deadline=deadline), d_f.N + 1
        except DeadlinePassed:  # the start grid's λ_min stands; not certified on the reported grid
            msgs.append("the reported grid's smallest eigenvalue not computed: the time budget ran out")
    return dict(lambda_min=lam_min, lambda_min_grid_points=lam_grid, lambda_min_rayleigh=lam_ray,
                stable_certified=certified)


#: the order of the discretised energy, and of its Richardson extrapolation over two nested grids
ORDER, EXTRAPOLATED_ORDER = 2, 4
#: the error estimate of the extrapolated fields: this times Richardson's point estimate |R_h − R_2h|/15. Checked
#: against solve_bvp references by benchmarks/bvp_comparison.py (RESULTS.md): at or above the actual error in 22 of
#: 24 checks (E and max|u|, three cases, tol 1e-4 .. 1e-10); the two others are near onset (max|u| at 1e-8, E at
#: 1e-10, by 2-3x), within the reference's own uncertainty there (1.9e-9 in E, 6.8e-9 in max|u|)
EXTRAPOLATION_SAFETY = 3.0


def _extrapolate(d_fine, r_fine, d_coarse, r_coarse, window=None) -> dict:
    """Richardson extrapolation over two nested grids (h, 2h): Q_R = Q_h + (Q_h − Q_2h)/3.

    The discretisation's error expands in even powers of h, at every node and in every field measured in one
    fit window (the crests are located to O(h⁷), see :func:`mtlib.analysis.peaks`), so Q_R is fourth order.
    ``fields``: energy, amplitude, envelope prefactor, decay length, wavenumber so extrapolated, with the fit
    window and crest count of the fine grid; ``v``: the axial displacement extrapolated at the fine nodes (the
    coarse one carried there by a cubic spline), so the force along the rod is fourth order too.

    The transverse profile u is not extrapolated: the discrete wave's phase slips by O(h²)·x, which far from
    the load is no longer small, and there the h² expansion of u at a node fails (the crest heights in the fit
    window, and v, which does not oscillate in sign, are unaffected). The reported u is the finest grid's."""
    from scipy.interpolate import CubicSpline

    factor = (d_coarse.h / d_fine.h) ** ORDER - 1.0
    qf = _quantities(d_fine, r_fine, window)
    qc = _quantities(d_coarse, r_coarse, qf["fit_window"])
    v_f = d_fine.v(r_fine["y"])
    v_c = CubicSpline(d_coarse.x, d_coarse.v(r_coarse["y"]))(d_fine.x)
    return {"fields": _richardson(qf, qc, factor), "coarse": qc, "v": v_f + (v_f - v_c) / factor}


def _richardson(fine: dict, coarse: dict, factor: float) -> dict:
    """The fields of ``fine`` with Q + (Q − Q_coarse)/factor for each error field (window and crest count kept)."""
    return dict(fine, **{k: fine[k] + (fine[k] - coarse[k]) / factor for k in ERROR_FIELDS})


#: at most this many refinements (a halving of the scene's spacings or a longer rod) when the error estimate exceeds tol
MAX_REFINEMENTS = 3


def _resolve(run: _Run, d_s, best, scene, tol, length, spacing, max_length, refine):
    """Grid sequencing, extrapolation and its error estimate; while the estimate exceeds ``tol``, act on its larger
    part: the grid's (halve the spacings, if they are the scene's own) or the domain's (lengthen the rod by half,
    if the length is the scene's own; a given length is the rod's, whose domain part is zero, :func:`_refinement`),
    and go on from the finest solution so far."""
    grid, state = d_s, best
    done = None  # the last pass that finished within the time budget
    for refinements in range(MAX_REFINEMENTS + 1):
        try:
            seq = _sequence_grids(run, grid, state, scene, tol, length, max_length)
            # fit_window=(x_first, x_last): measure in another solution's window (a reference for it)
            ext = _extrapolate(seq.d_f, seq.r_f, seq.d_c, seq.r_c, run.options.get("fit_window"))
            msgs: list = []
            err, levels, parts = _refinement(run, seq, ext, tol, refine, msgs, own_length=length is not None)
        except DeadlinePassed:  # only with a finished pass to fall back on (_Run.minimise)
            run.budget["notes"].append(f"refinement {refinements} cut short, the previous one reported")
            break
        if done is not None and run.out_of_time():  # this pass ran out: the finished one before it is the best state
            run.budget["notes"].append(f"refinement {refinements} cut short, the previous one reported")
            break
        levels["refinements"] = refinements
        done = seq, ext, err, levels, msgs
        run.budget["fallback"] = True
        grid_part, domain_part = (worst_relative(p, ext["fields"]) for p in parts)
        if not (refine and worst_relative(err, ext["fields"]) > tol) or run.out_of_time():
            break
        if domain_part > grid_part:  # a finer grid cannot cut a domain error: lengthen the rod if it is the scene's
            if length is not None or 1.5 * seq.L > max_length:
                break
            scene = dict(scene, length=1.5 * seq.L)
        elif spacing is None:
            scene = dict(scene, coarse_spacing=scene["coarse_spacing"] / 2, spacing=scene["spacing"] / 2)
        else:
            break
        # refuse up front a refinement the budget cannot hold (the cost law of check_budget, for its reported grid)
        points = scene["length"] / scene["spacing"]
        need = predicted_seconds(points, scene["length"])
        if need > run.left():
            run.budget["notes"].append(f"refinement {refinements + 1} to {points:.3g} points would take ~{need:.3g} s "
                                       f"(the cost law), more than the {max(run.left(), 0.0):.3g} s left")
            break
        grid, state = seq.d_f, seq.r_f
    return done


def _refinement(run: _Run, seq: _Sequence, ext, tol, refine, msgs, own_length=False):
    """(error_estimate, levels, (grid part, domain part)): the grid part is the extrapolation repeated one level
    down (grids 2h and 4h) against the reported one, |R_h − R_2h|/15 times a safety factor; the domain part is the
    change when the rod is made long, on the coarsest grid, at two lengths (:func:`_domain_part`). Each level is
    analysed in the fit window of the level it is compared with (NaN without ``refine``).

    The domain part estimates the error of cutting the semi-infinite rod at the scene's length. It is zero where the
    length is the rod's own: a free far end (twice as long is another rod), and a ``length`` given by the caller
    (``own_length``: the answer is that finite rod's, and how it would change on a longer one is no error of it;
    at φ = 2.5, ε = 0.1, η = 1, L = 40 that change was 600 to 3·10⁵ times the actual error). The estimate is then the grid
    part alone, and ``levels`` holds no domain rods."""
    qf, qc = ext["fields"], ext["coarse"]
    nan = {k: math.nan for k in ERROR_FIELDS}
    levels = {"reported": dict(length=seq.L, intervals=seq.d_f.N, **{k: qf[k] for k in ERROR_FIELDS})}
    if not refine:
        return dict(nan), levels, (nan, nan)
    if run.out_of_time():  # no time for the levels the estimate needs: none is given (NaN), and the budget says why
        msgs.append("error estimate not computed: the time budget ran out")
        return dict(nan), levels, (nan, nan)
    d_c, r_c = seq.d_c, seq.r_c
    d_0 = run.level(seq.L, seq.n0, 0)
    r_0 = seq.r_0 or run.minimise(d_0, _resample(d_c.x, d_c.full_u(r_c["y"]), d_0, run.warp(d_c.h, d_0.h)))
    # level 0 in the crests the coarse level used (qc's window), as the extrapolation of each pair does
    q0 = _quantities(d_0, r_0, qc["fit_window"])
    qlow = _richardson(qc, q0, (d_0.h / d_c.h) ** ORDER - 1.0)
    grid = {k: refinement_error(qf[k], qlow[k], order=EXTRAPOLATED_ORDER, safety=EXTRAPOLATION_SAFETY)
            for k in ERROR_FIELDS}
    grid["amplitude"] += _crest_part(qf, qc, q0)
    levels["coarse"] = dict(length=seq.L, intervals=d_c.N, **{k: qc[k] for k in ERROR_FIELDS})
    levels["extrapolated_below"] = dict(length=seq.L, intervals=d_c.N, **{k: qlow[k] for k in ERROR_FIELDS})
    checked = [("coarsest grid", r_0)]
    if run.problem == "free_end" or own_length:  # the length is the rod's own: a longer rod is another rod, not a
        # check of this one (a free far end carries the load's reaction along the whole rod; a given length is the
        # problem's)
        domain = {k: 0.0 for k in ERROR_FIELDS}
    else:
        domain, rods = _domain_part(run, seq, d_0, r_0, q0, qc["fit_window"], qf["wavenumber"])
        for name, length, d, r, q in rods:  # the coarsest grid's rod of this length, and its longer two
            levels[name] = dict(length=length, intervals=d.N, **{k: q[k] for k in ERROR_FIELDS})
            if name != "domain_base":
                checked.append((name.replace("_", "-") + " grid", r))
    err = {k: grid[k] + domain[k] for k in ERROR_FIELDS}
    levels["domain_error"] = domain
    for name, r in checked:
        if not r["converged"]:
            msgs.append(f"{name}: {r['message']}")
    worst = worst_relative(err, qf)
    if worst > tol:
        msgs.append(f"estimated relative error {worst:.1e} exceeds tol={tol:g}")
    return err, levels, (grid, domain)


def _crest_part(q2, q1, q0) -> float:
    """What max|u|'s estimate adds for the crest's place between nodes: each level's ``amplitude_spread`` δ (the spread
    of the highest crest over interpolants of three degrees, :func:`mtlib.analysis.profile._amplitude_spread`) carried
    through the extrapolations, R_h = (4Q_h − Q_2h)/3 and R_2h = (4Q_2h − Q_4h)/3: the reported value is off by up to
    δR_h, and the grid part's difference R_h − R_2h by up to δR_h + δR_2h.

    The crest next to the load sits 3.5 samples from it on the coarsest level (h = 0.4), where the spread reached
    6.0e-6 relative against 2.2e-8 at h = 0.2. Without this part max|u|'s estimate was up to 12.6x below its actual
    error (the Fung medium at φ = 2.5, ε = 0.1, tol 1e-5, against solve_bvp; benchmarks/media_bounds.py)."""
    d2, d1, d0 = (q.get("amplitude_spread", 0.0) for q in (q2, q1, q0))
    own, below = (4 * d2 + d1) / 3, (4 * d1 + d0) / 3
    # δ is itself a near-exact point estimate (0.42-1.08 of the sextic's actual crest error on an analytic profile at
    # h = 0.1-0.4, tests/test_analysis.py): the same safety factor as the grid part's
    return EXTRAPOLATION_SAFETY * ((own + below) / (2**EXTRAPOLATED_ORDER - 1) + own)


def _domain_part(run: _Run, seq: _Sequence, d_0, r_0, q0, window, wavenumber):
    """(the domain part of the error estimate, the rods it solved): the amplitude of each field's change when the rod
    is made long, at two lengths an eighth of a wavelength apart, sqrt(d(L)² + d(L + λ/8)²), d(L) = Q_2L − Q_L.

    The far end reflects a little of the wave, and the crests of the fit window feel it with the phase 2qL: the decay
    length's domain error oscillates with L with a period of half a wavelength (measured at φ = 3.7, ε = 0.02, η = 50,
    L = 1193: from −1.1e-4 to +1.4e-4 relative over λ/4). One length measures that amplitude at one phase, and the
    phase differs between grids: the coarsest grid's d(L) was 2.4x below the reported grid's actual error there, 5x
    at φ = 3, ε = 0.003, η = 3 (benchmarks/domain_estimate.py). With the second length 90° further on, the root of
    the sum of squares is the amplitude.
    Measured on the coarsest grid (level 0, or the start grid where that is coarser, then both rods minimised to a
    full Newton step: a soft mode leaves the gradient test's state error in the difference)."""
    d_dom, r_dom, q_dom, opts = d_0, r_0, q0, None
    if seq.start is not None:
        opts = dict(run.options, strict=True)
        d_dom = seq.start[0]
        r_dom = run.minimise(d_dom, seq.start[1]["y"], options=opts)
        q_dom = _quantities(d_dom, r_dom, window, spread=False)
    u_dom, h = d_dom.full_u(r_dom["y"]), d_dom.h
    q = wavenumber if (math.isfinite(wavenumber) and wavenumber > 0) else 1.0
    shift = max(1, round(math.pi / (4 * q) / h))  # λ/8 in whole intervals of this spacing
    rods = []
    for name, intervals in (("doubled_domain", 2 * d_dom.N), ("eighth_wavelength_longer", d_dom.N + shift)):
        d = run.level(intervals * h, intervals, 0)  # the same spacing, another length
        r = run.minimise(d, _extend(d_dom.x, u_dom, d), options=opts)
        rods.append((name, d.length, d, r, _quantities(d, r, window, spread=False)))
    q2L, qL8 = rods[0][4], rods[1][4]
    domain = {k: DOMAIN_SAFETY * math.hypot(q2L[k] - q_dom[k], q2L[k] - qL8[k]) for k in ERROR_FIELDS}
    return domain, [("domain_base", d_dom.length, d_dom, r_dom, q_dom)] + rods


#: the domain part is this times the amplitude measured on the coarsest grid: against the change of the reported
#: grid's own fields when its rod was made three times longer, that amplitude was up to 1.65x low (11 cases, φ = 2.05 …
#: 4, ε/η = 4e-4 … 0.1, tol 1e-4 … 1e-2, where the change exceeds 1e-8; the reflected wave's amplitude depends a little
#: on the grid), and the single-length change it replaces up to 85x (benchmarks/domain_estimate.py, RESULTS.md)
DOMAIN_SAFETY = 2.0


def _observed_order(run: _Run, seq: _Sequence):
    """The order observed in the energies of the grids h, h/2 and h/4."""
    d_f = seq.d_f
    d_q = run.level(seq.L, seq.n0, 3)
    r_q = run.minimise(d_q, _resample(d_f.x, seq.u_f, d_q, run.warp(d_f.h, d_q.h)))
    e1, e2, e3 = seq.r_c["energy"], seq.r_f["energy"], r_q["energy"]
    return math.log2(abs(e1 - e2) / abs(e2 - e3)) if e2 != e3 else math.inf


def _info(run: _Run, onset, scene, starts, seq: _Sequence, stab, qf, levels, observed) -> dict:
    best = starts["best"]
    return dict(state="buckled", onset_load=onset, phi_c_asymptotic=run.est["phi_c"],
                onset_minus_phi_c=onset - run.est["phi_c"], problem=run.problem, scene=scene,
                iterations={"start": best["iterations"], "coarse": seq.r_c["iterations"],
                            "reported": seq.r_f["iterations"]}, minimisations=list(run.log),
                gradient_norm=seq.r_f["gradient_norm"], newton_step=seq.r_f.get("newton_step"), **stab,
                starts=starts["info"], ended_elsewhere=starts["elsewhere"], unfinished_starts=starts["unfinished"],
                best_start=starts["best_name"], far_end_ratio=seq.far, domain_doublings=seq.doublings,
                fit_window=qf["fit_window"], n_peaks=qf["n_peaks"], levels=levels, observed_order=observed,
                **_scene_info(run))


def _scene_info(run: _Run) -> dict:
    """The scene's own fields in ``info``: the profile of a varying medium, a compressible rod's stretch modulus and
    its compression decay length."""
    out, options = {}, run.options
    if options.get("profile"):
        out["profile"] = dict(options["profile"])
    if options.get("stretch_modulus") is not None:
        out["stretch_modulus"] = float(options["stretch_modulus"])
        out["compression_decay_length"] = math.sqrt(out["stretch_modulus"] / run.params.eps)
    return out


for _rank, (_name, (_, _, _summary)) in enumerate(MINIMISERS.items()):
    registry.register(registry.Method(
        name=_name, rank=_rank, family="full", summary=_summary, supports=stiffening, exact_medium=True,
        run=lambda params, *, tol=1e-4, _name=_name, **options: solve_full(params, tol=tol, method=_name, **options),
        style=dict(marker="o", markersize=4.5, linestyle="none", label="numerics") if _rank == 0 else None,
        interactive=False, auto_tols=(1e-2, 1e-3, 1e-4) if _rank == 0 else (), scenes=registry.every_scene))
