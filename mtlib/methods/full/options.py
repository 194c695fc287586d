"""The options of the full numerics: the minimisers with their defaults (iteration caps, the strict stopping test
below ``STRICT_TOL``; :data:`.solve.MINIMISERS` names them), the options :func:`.solve.solve_full` accepts and their checks, the default time
budget and domain cap, and the scene as the caller's ``length`` / ``spacing`` set it."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ...model import check_tol
from ...model.scene import MIN_LENGTH, Scene
from .discretisation import PROBLEMS
from .minimise import newton_minimise, scipy_minimise
from .scene import choose_scene, compression_reach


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


@dataclass(frozen=True)
class Minimiser:
    """One minimiser of the discrete energy: ``run(d, y0, check_stability, options)``, the iteration cap of the
    screening starts (all but the first), and the summary its method is registered with."""

    run: Callable
    screen_maxiter: int
    summary: str


def newton_minimiser(d, y0, check_stability, options):
    """The exact banded Newton minimiser with the solve's options."""
    # strict: stationary only when a full Newton step is below xtol (no stop on the gradient norm alone): STRICT_TOL
    return newton_minimise(d, y0, check_stability=check_stability, gtol=0.0 if options.get("strict") else 1e-9,
                           maxiter=options.get("maxiter", NEWTON_MAXITER), time_limit=options.get("time_limit"),
                           omega=options.get("omega"))


def scipy_minimiser(name):
    """SciPy's minimiser ``name`` ("CG", "L-BFGS-B") with the solve's options."""
    def run(d, y0, check_stability, options):
        return scipy_minimise(d, y0, algorithm=name, check_stability=check_stability,
                              maxiter=options.get("maxiter", 20000), time_limit=options.get("time_limit"),
                              gtol=options.get("gtol", 1e-6))
    return run


#: the default wall-time budget of one solve (s): past it the solve returns converged=False with its best state
DEFAULT_TIME_LIMIT = 60.0
#: the default cap of the domain length (a scene that needs more is refused up front unless max_length is given)
MAX_LENGTH = 2e4


_OPTIONS = ("maxiter", "time_limit", "gtol", "observed_order", "warm_only", "fit_window", "screen_starts",
            "equilibrium", "profile", "stretch_modulus")


def check_options(problem, tol, length, spacing, options):
    """Refuse an unknown problem or option, and a tol, length, spacing, medium profile, stretch modulus or time limit
    out of range."""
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


def checked_scene(params, tol, length, spacing, max_length, stretch_modulus=None) -> dict:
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
