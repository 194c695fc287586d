"""Grid sequencing of one solve: what every step shares (:class:`Run`: the nested levels, the minimisations, the
time budget), the start grid and the starts screened on it, and the coarse and reported grids the chosen state is
carried to (:func:`sequence_grids`, with the far-end check that doubles the rod while its far end is loud)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ...model import Params
from ...model.scene import Scene
from ..newton import NewtonResult
from .deflation import equilibrium_newton
from .discretisation import Discretisation
from .options import NEWTON_MAXITER, Minimiser
from .scene import DOMAIN_POWER, START_SPACING, adiabatic_start, extend, intervals, phase_warp, resample
from .stability import DeadlinePassed


@dataclass(frozen=True)
class Run:
    """What every step of one solve shares: the parameters and the scene, the minimiser and the asymptotic estimates."""

    params: Params
    scene: Scene
    minimiser: Minimiser
    options: dict
    est: dict

    @property
    def problem(self) -> str:
        """The full numerics' name of the scene's far end (one of ``PROBLEMS``)."""
        return self.scene.problem

    def grid(self, length, spacing) -> Discretisation:
        return self.level(length, intervals(length, spacing), 0)

    grids: dict = field(default_factory=dict)
    #: every minimisation of the solve in the order it ran: (intervals, length, Newton steps); ``info["minimisations"]``
    log: list = field(default_factory=list)
    #: the time budget's state: "fallback" (a refinement finished within it: a later one that runs out is dropped for
    #: it, :func:`.estimate.resolve`) and "notes" (what the budget cut short, for the message)
    budget: dict = field(default_factory=lambda: dict(fallback=False, notes=[]))

    def level(self, length, n0: int, k: int) -> Discretisation:
        """Level k of a nested sequence: n0·2^k intervals, so every node of level k is a node of level k+1. One object
        per grid in a solve: its band-assembly plans are built once (on a 10⁶-point grid they are dear;
        benchmarks/RESULTS.md, "Why the constants are what they are")."""
        key = (float(length), n0 * 2**k)
        if key not in self.grids:
            self.grids[key] = Discretisation(self.params, length, n0 * 2**k, self.scene)
        return self.grids[key]

    def minimise(self, d, y0, check_stability=False, options=None):
        options = self.options if options is None else options
        if self.budget["fallback"] and self.out_of_time():  # a finished refinement stands: drop this one (resolve)
            raise DeadlinePassed("the time budget ran out before a minimisation")
        if options.get("equilibrium"):  # any equilibrium, a saddle as well as a minimum: Newton on ∇E = 0
            return equilibrium_newton(d, y0, maxiter=options.get("maxiter", 40))
        # the budget is the whole solve's: each minimisation gets what is left of it
        left = max(options["deadline"] - time.perf_counter(), 0.0)
        r = self.minimiser.run(d, y0, check_stability, dict(options, time_limit=left))
        d.forget_states()  # the grid is kept for the solve (level), its states need not be
        self.log.append((d.N, d.length, int(r.iterations)))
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
        return phase_warp(self.params, self.est, h_from, h_to)


def _start_spacing(scene):
    """The start grid's spacing: START_SPACING, or the coarse level's where that is coarser (not tied to a fine coarse
    spacing: that would make the start grid, its iterations from the adiabatic start and its Lanczos dear;
    benchmarks/RESULTS.md, "Why the constants are what they are")."""
    return max(scene["coarse_spacing"], START_SPACING)


def start_grid(run: Run, scene) -> Discretisation:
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


def _same_state(d, ya, yb, rel=1e-3):
    """Whether two minimisers are the same state up to the mirror symmetry u -> -u."""
    ua, ub = d.full_u(ya), d.full_u(yb)
    scale = max(np.max(np.abs(ua)), np.max(np.abs(ub)), 1e-300)
    return min(np.max(np.abs(ua - ub)), np.max(np.abs(ua + ub))) <= rel * scale


#: the screening start (``screen_starts=True``): a longer-decaying adiabatic profile that looks for a lower state.
#: Off by default: over 60 cases (the quartic, stiffening, sextic and quartic + sextic media; ε = 0.1, 0.01, 1e-3;
#: φ = 2.02 … 4; tol 1e-3) it ended in the ansatz's state 47 times and unfinished at a higher energy 13 times,
#: never lower, while costing a third of a small solve
SCREEN_STRETCH = 2.0


def make_starts(run: Run, d_s, onset, initial):
    """The starts on the cheap grid: the adiabatic profile (the right phase over many wavelengths), with
    ``screen_starts`` a longer-decaying variant, and a warm start if given (first, or alone with ``warm_only``)."""
    params, est = run.params, run.est
    starts = [("ansatz", adiabatic_start(d_s, params, est, onset))]
    if run.options.get("screen_starts"):
        starts.append(("ansatz_long", adiabatic_start(d_s, params, est, onset, stretch=SCREEN_STRETCH)))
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
    warm = ("initial", resample(xi, ui, d_s, warp))
    return [warm] if run.options.get("warm_only") else [warm] + starts


@dataclass(frozen=True)
class ScreenedStart:
    """One start minimised on the start grid.

    Attributes
    ----------
    name : str
        "ansatz", "ansatz_long" or "initial".
    energy, lambda_min : float
        Its minimiser's energy and smallest Hessian eigenvalue.
    converged : bool
        Whether its minimisation converged.
    same_state : bool
        Whether it ended in the best start's state (up to u -> -u).
    """

    name: str
    energy: float
    converged: bool
    lambda_min: float | None
    same_state: bool

    def as_dict(self) -> dict:
        """The entry of ``info["starts"]``."""
        return dict(name=self.name, energy=self.energy, converged=self.converged, lambda_min=self.lambda_min,
                    same_state=self.same_state)


@dataclass(frozen=True)
class Starts:
    """The starts screened on the start grid (:func:`screen_starts`).

    Attributes
    ----------
    best : NewtonResult
        The minimiser of lowest energy.
    best_name : str
        Its start's name.
    screened : tuple of ScreenedStart
        Every start, in the order they ran.
    elsewhere : list of str
        The converged starts that ended in another state.
    unfinished : list of str
        The screening starts that did not converge (the best excepted).
    """

    best: NewtonResult
    best_name: str
    screened: tuple[ScreenedStart, ...]
    elsewhere: list
    unfinished: list

    def as_info(self) -> list[dict]:
        """``info["starts"]``: one dict per start (name, energy, converged, lambda_min, same_state)."""
        return [s.as_dict() for s in self.screened]


def screen_starts(run: Run, d_s, starts) -> Starts:
    """Minimise every start (with the stability check); the lowest energy wins."""
    results = []
    for k, (name, y0) in enumerate(starts):
        # the first start is the one expected to be right; the others only look for a lower state
        # and get a screening budget (a far start on a long rod crawls along the soft decay-length
        # mode for hundreds of damped steps before it gets anywhere)
        opts = run.options if k == 0 else dict(
            run.options, maxiter=min(run.options.get("maxiter", NEWTON_MAXITER), run.minimiser.screen_maxiter))
        results.append((name, run.minimise(d_s, y0, True, opts)))
    best_name, best = min(results, key=lambda nr: nr[1].energy)
    screened = tuple(ScreenedStart(name=name, energy=r.energy, converged=r.converged, lambda_min=r.lambda_min,
                                   same_state=bool(_same_state(d_s, r.y, best.y))) for name, r in results)
    elsewhere = [s.name for s in screened if not s.same_state and s.converged]
    unfinished = [s.name for s in screened[1:] if not s.converged and s.name != best_name]
    return Starts(best=best, best_name=best_name, screened=screened, elsewhere=elsewhere, unfinished=unfinished)


@dataclass
class Sequence:
    """The coarse and reported grids and their minimisers, after the far-end check. The grids are levels 1
    and 2 of a nested sequence of n0·2^k intervals (level 0, twice as coarse again, serves the error
    estimate of the extrapolation)."""

    L: float
    n0: int
    d_c: Discretisation
    r_c: NewtonResult
    d_f: Discretisation
    r_f: NewtonResult
    u_f: np.ndarray
    far: float
    doublings: int
    #: level 0's minimiser, when the start grid was level 0 or a large grid solved it first (:func:`_fine_start`); else
    #: None, and the error estimate (:mod:`.estimate`) solves it
    r_0: NewtonResult | None = None
    #: the start grid and its minimiser when it is a grid of this length coarser than level 0 (the domain part's
    #: grid); else None
    d_start: Discretisation | None = None
    r_start: NewtonResult | None = None


def sequence_grids(run: Run, d_s, best, scene, tol, length, max_length) -> Sequence:
    """Carry the start-grid state to the coarse and the reported grids; double L while the far end is loud
    (an explicit ``length`` is kept)."""
    L, h_coarse = scene["length"], scene["coarse_spacing"]
    doublings = 0
    prev = [(d_s.x, d_s.full_u(best.y), d_s.h, best)]  # the states solved so far (x, u, h, minimiser), newest last
    while True:
        n0 = _level0_intervals(L, h_coarse)
        d_c = d_s if (d_s.N == 2 * n0 and d_s.length == L) else run.level(L, n0, 1)
        r_0 = best if (d_s.N == n0 and d_s.length == L and d_s.profile == d_c.profile) else None
        if d_c is not d_s and r_0 is None and d_c.N >= EXTRAPOLATED_START_MIN and not d_c.free_shift:
            # a large grid: level 0 first, from the start (the cheaper grid takes the start's error), level 1 from it
            d_0 = run.level(L, n0, 0)
            prev = _bridge(run, L, n0, prev)
            r_0 = run.minimise(d_0, _predicted(run, prev, d_0))
            prev.append((d_0.x, d_0.full_u(r_0.y), d_0.h, r_0))
        r_c = best if d_c is d_s else run.minimise(d_c, _predicted(run, prev, d_c))
        d_f = run.level(L, n0, 2)
        r_0, y_f = _fine_start(run, d_c, r_c, d_f, r_0)
        r_f = run.minimise(d_f, y_f, options=_with_omega(run, [r_c, r_0] + [p[3] for p in prev], d_c))
        u_f = d_f.full_u(r_f.y)
        far = _far_end_ratio(d_f, u_f, run.problem)
        if quiet(far, tol) or 2 * L > max_length or length is not None or run.out_of_time():
            coarser = d_s.length == L and d_s.h > 1.5 * L / n0 and not d_s.free_shift
            return Sequence(L, n0, d_c, r_c, d_f, r_f, u_f, far, doublings, r_0, d_start=d_s if coarser else None,
                            r_start=best if coarser else None)
        doublings += 1
        prev = [(d_f.x, u_f, d_f.h, r_f)]
        L = 2 * L


#: level 0 is bridged from the start grid (:func:`_bridge`) when it is more than this many times finer
BRIDGE_RATIO = 6.0


def _bridge(run: Run, L, n0, prev):
    """``prev`` with the states of the grids that bridge the newest one to level 0 (n0 intervals): where level 0 is
    more than BRIDGE_RATIO times finer, the grids of 4^j times its spacing (j = 1, 2, …) that are at least twice as fine
    as the newest, coarsest first, each started from the ones before it (:func:`_predicted`).

    On a large grid the bridge costs less than the Newton steps it saves on level 0 and level 1 (benchmarks/RESULTS.md,
    "Why the constants are what they are")."""
    h_prev, h0 = prev[-1][2], L / n0
    if h_prev / h0 <= BRIDGE_RATIO:
        return prev
    spacings = [h0 * 4**j for j in range(1, 8) if h0 * 4**j <= h_prev / 2]
    for h in reversed(spacings):
        d = run.level(L, max(4, round(L / h)), 0)
        r = run.minimise(d, _predicted(run, prev, d))
        prev = prev + [(d.x, d.full_u(r.y), d.h, r)]
    return prev


def _predicted(run: Run, prev, d):
    """The start on grid ``d`` from the states before it (x, u, h, minimiser; the newest last), each carried to d with
    its phase warp: the newest, or where the two newest are of d's length, their Richardson prediction
    U_b + (U_b − U_a)(h_b² − h²)/(h_a² − h_b²) of the second-order expansion in h (U_c + (U_c − U_0)/4 from the
    nested levels 0 and 1 to level 2)."""
    xb, ub, hb = prev[-1][:3]
    yb = extend(xb, ub, d, run.warp(hb, d.h))
    if len(prev) < 2 or prev[-2][0][-1] != d.length or xb[-1] != d.length:
        return yb
    xa, ua, ha = prev[-2][:3]
    ya = extend(xa, ua, d, run.warp(ha, d.h))
    return yb + (yb - ya) * ((hb**2 - d.h**2) / (ha**2 - hb**2))


#: from this many intervals of the coarse level on, the reported grid starts from the extrapolation of levels 0 and 1
EXTRAPOLATED_START_MIN = 16000


def _fine_start(run: Run, d_c, r_c, d_f, r_0):
    """(level 0's minimiser or None, the start of the reported grid d_f): the coarse state carried over, or on a large
    grid its Richardson prediction U_c + (U_c − U_0)/4 from levels 1 and 0 (each carried to d_f with its phase warp).

    A long rod's grids differ by O(h²) in the force that reaches its far field, where the wavenumber is most sensitive
    to it: at ε = 1e-5 the coarse state, copied to h/2, slipped by 0.09 rad and fell 1 % short in amplitude over 10⁴,
    and Newton took 14 steps on the largest grid to unwind it. Level 0 is needed anyway (the error estimate); solved
    first, it makes the prediction."""
    u_c = d_c.full_u(r_c.y)
    if d_c.N < EXTRAPOLATED_START_MIN or d_f.free_shift:
        return r_0, resample(d_c.x, u_c, d_f, run.warp(d_c.h, d_f.h))
    d_0 = run.level(d_c.length, d_c.N // 2, 0)
    if r_0 is None:
        r_0 = run.minimise(d_0, resample(d_c.x, u_c, d_0, run.warp(d_c.h, d_0.h)))
    return r_0, _predicted(run, [(d_0.x, d_0.full_u(r_0.y), d_0.h, r_0), (d_c.x, u_c, d_c.h, r_c)], d_f)


def _with_omega(run: Run, solved, d_c):
    """The reported grid's options: on a large grid, whose start is the Richardson prediction of levels 0 and 1, the
    largest quadratic-convergence constant the coarser grids of this solve (``solved``: their minimisers) observed, so
    that a first step small enough to leave an error below xtol ends the iteration (mesh independence of Newton's
    method; :class:`mtlib.methods.newton.NewtonOptions`). None elsewhere (the run's own)."""
    if d_c.N < EXTRAPOLATED_START_MIN or d_c.free_shift or solved[1] is None:
        return None
    omegas = [r.omega for r in solved if r is not None]
    omegas = [w for w in omegas if w is not None and math.isfinite(w)]
    return dict(run.options, omega=max(omegas)) if omegas else None


def quiet(far, tol) -> bool:
    """Whether the far end is quiet enough for ``tol``: the fields' domain error is about far^DOMAIN_POWER."""
    return far**DOMAIN_POWER <= tol


def _far_end_ratio(d, u, problem):
    """max |u| over the far end (the last 10 %, or the middle 10 % of the symmetric rod) / max |u|."""
    amp = float(np.max(np.abs(u)))
    tail = d.x >= 0.9 * d.length
    if problem == "symmetric":
        tail = np.abs(d.x - d.length / 2) <= 0.05 * d.length
    return float(np.max(np.abs(u[tail]))) / amp if amp > 0 else 0.0
