"""The options of the full numerics: the minimisers with their defaults (iteration caps, the strict stopping test
below ``STRICT_TOL``; :data:`.solve.MINIMISERS` names them), the options :func:`.solve.solve_full` accepts and their checks, the default time
budget and domain cap, and the domain and grid of a scene with the caller's ``spacing``."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ...model import check_tol
from ...model.scene import MIN_LENGTH, Scene
from .minimise import newton_minimise, scipy_minimise
from .scene import choose_scene, compression_reach


#: Below this tol every minimisation of a solve stops only on a full Newton step below xtol, never on the gradient norm
#: alone (gtol 1e-9·‖u‖): with a soft mode of curvature λ_min the gradient test leaves an error ~ g/λ_min in the state
#: near onset, which the domain estimate reads as a domain error and lengthens the rod for; above it the strict test
#: costs a Newton step per grid for an error far below tol (benchmarks/RESULTS.md, "Why the constants are what they are")
STRICT_TOL = 1e-5
#: Newton's default iteration cap per minimisation: enough for a stiffening medium near its strain limit, whose start
#: grid takes the most steps (the barrier at us cuts most steps short, and the first stationary point reached is a
#: saddle, left along its unstable mode; benchmarks/RESULTS.md, "Why the constants are what they are")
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
            "equilibrium")


def check_options(scene: Scene, tol, spacing, options):
    """Refuse an unknown option, a tol, spacing or time limit out of range, and a scene the full numerics do not treat
    (the scene's fields are validated by the Scene itself)."""
    check_tol(tol)
    if spacing is not None and not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"parameter spacing={spacing!r} is out of range; allowed: a finite number > 0")
    if scene.stretch_modulus is not None and scene.far_end == "loaded":
        raise ValueError("stretch_modulus is treated for far_end='hinged', 'clamped' and 'free'; the rod loaded at "
                         "both ends (far_end='loaded') is not")
    unknown = set(options) - set(_OPTIONS)
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)}; allowed: {', '.join(_OPTIONS)}")
    check_time_limit(options.get("time_limit", DEFAULT_TIME_LIMIT))


def check_time_limit(limit) -> float:
    """A wall-time budget ``time_limit`` (s), checked: a finite number > 0 (the one rule of every entry point)."""
    if isinstance(limit, bool) or not (isinstance(limit, (int, float)) and 0 < limit < math.inf):
        raise ValueError(f"parameter time_limit={limit!r} is out of range; allowed: a number of seconds > 0")
    return float(limit)


def checked_grid(params, tol, scene: Scene, spacing, max_length) -> dict:
    """The domain and grid of :func:`.scene.choose_scene` for ``scene``, with the caller's spacing, checked: a rod of
    its own length keeps it; a compressible rod's is long enough for the onset's Airy mode
    (:func:`.scene.compression_reach`)."""
    grid = choose_scene(params, tol, max_length=max_length)
    if scene.stretch_modulus is not None:
        grid["length"] = min(max(grid["length"], compression_reach(params, scene.stretch_modulus, tol)), max_length)
    if scene.length is not None:
        grid["length"] = float(scene.length)
    if spacing is not None:
        grid["spacing"] = float(spacing)
        grid["coarse_spacing"] = 2 * float(spacing)
    L, h_fine = grid["length"], grid["spacing"]
    if L < MIN_LENGTH:
        raise ValueError(f"domain length {L:.3g} is too short; allowed: at least four wavelengths (8π)")
    if L / h_fine > 2e7:
        raise ValueError(f"the grid would have {L / h_fine:.3g} points; allowed: at most 2e7 (raise tol or spacing)")
    return grid
