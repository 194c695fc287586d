"""The verdict of one buckled solve: its stability on the reported grid (or an equilibrium's Morse index), whether it
converged, and the messages that say why not."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..solution import worst_relative
from .scene import resample
from .sequencing import Run, Sequence, Starts, quiet
from .stability import DeadlinePassed, certify_positive_definite, morse_index, smallest_eigenvalue


@dataclass(frozen=True)
class Stability:
    """The stability of a minimiser on the reported grid (:func:`stability`).

    Attributes
    ----------
    lambda_min : float
        The smallest eigenvalue of H/h (the start grid's, or the reported grid's where that is not certified).
    lambda_min_grid_points : int
        The points of the grid ``lambda_min`` is of.
    lambda_min_rayleigh : float
        The start grid's soft mode's Rayleigh quotient on the reported grid (NaN for an equilibrium).
    stable_certified : bool
        Whether the reported grid's Hessian is proven positive definite.
    """

    lambda_min: float | None
    lambda_min_grid_points: int
    lambda_min_rayleigh: float
    stable_certified: bool

    def as_info(self) -> dict:
        """The entries of ``info`` (every field, in order)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Morse(Stability):
    """The stability of an equilibrium (:func:`morse`): the fields of :class:`Stability`, then its Morse index.

    Attributes
    ----------
    morse_index : int or None
        The number of negative eigenvalues of H/h on the reported grid (None: not computed in the time budget).
    eigenvalues : list of float
        The lowest eigenvalues.
    """

    morse_index: int | None
    eigenvalues: list


def verdict(run, seq, err, qf, stab, tol, length, budget, msgs) -> tuple[bool, str]:
    """(converged, why the budget ran out or ""), with the messages for both appended to ``msgs``. Converged: the
    reported grid's minimiser stopped on its own test, the far end is quiet (or the length is the rod's own), the time
    budget held, every TOL_FIELDS estimate is <= tol (NaN, refine=False, is not checked) and, outside equilibrium
    mode, the state is stable."""
    exhausted = run.exhausted()
    if exhausted:
        msgs.insert(0, f"time budget time_limit={budget:g} s exhausted ({exhausted}): the best state so far is "
                       "reported, its values depend on the machine's speed (raise time_limit or tol)")
    converged = bool(seq.r_f.converged and (quiet(seq.far, tol) or length is not None) and not exhausted
                     and not worst_relative(err, qf) > tol)
    if stab.lambda_min is not None and stab.lambda_min < -1e-8 and not run.options.get("equilibrium"):
        converged = False
        msgs.append(f"the state found is unstable (smallest Hessian eigenvalue {stab.lambda_min:.2e})")
    return converged, exhausted


def messages(seq: Sequence, starts: Starts, tol, length):
    """The messages of a buckled state: the reported grid's minimiser, and where they stopped short, the start and
    coarse grids; a far end that is felt; starts that ended in another state or unfinished."""
    # The start and coarse grids only carry the state to the reported grid, which is minimised to its
    # own small gradient norm: convergence is judged there (and by the stability check). An
    # intermediate grid that stopped at its iteration cap is still reported in the message.
    best, best_name = starts.best, starts.best_name
    msgs = [f"reported grid: {seq.r_f.message}"]
    if not best.converged:
        msgs.append(f"start grid (intermediate): {best.message}")
    if not seq.r_c.converged:
        msgs.append(f"coarse grid (intermediate): {seq.r_c.message}")
    if not quiet(seq.far, tol) and seq.d_f.problem != "free_end":  # a free end moves: that is no domain error
        if length is not None:  # the rod's own length: the far end is part of the problem, no error of the answer
            msgs.append(f"the far end is felt: |u| there is {seq.far:.1e} of the amplitude at the given length "
                        f"L={seq.L:.4g} (the fields are this finite rod's, not the semi-infinite rod's)")
        else:
            msgs.append(f"far end not quiet: |u| there is {seq.far:.1e} of the amplitude at L={seq.L:.4g} "
                        "(max_length reached)")
    if starts.elsewhere:
        msgs.append(f"start(s) {starts.elsewhere} ended in another state; kept '{best_name}' (lowest energy)")
    if starts.unfinished:
        msgs.append(f"screening start(s) {starts.unfinished} unfinished within their budget, at higher energy "
                    f"than '{best_name}'")
    return msgs


def morse(run: Run, d_f, r_f, msgs) -> Morse:
    """The stability fields of an equilibrium found by ``equilibrium=True``: its Morse index on the reported grid
    (the number of negative eigenvalues of H/h; 0: stable) and the lowest eigenvalues (None and [] when the time budget
    ran out first)."""
    try:
        index, vals = morse_index(d_f, r_f.y, deadline=run.options["deadline"])
    except DeadlinePassed:
        msgs.append("Morse index not computed: the time budget ran out")
        return Morse(lambda_min=math.nan, lambda_min_grid_points=d_f.N + 1, lambda_min_rayleigh=math.nan,
                     stable_certified=False, morse_index=None, eigenvalues=[])
    return Morse(lambda_min=float(vals[0]), lambda_min_grid_points=d_f.N + 1, lambda_min_rayleigh=math.nan,
                 stable_certified=index == 0 and vals.size == 1, morse_index=index,
                 eigenvalues=[float(v) for v in vals])


def stability(run: Run, d_s, best, d_f, r_f, msgs) -> Stability:
    """λ_min of the state: the start grid's, its soft mode's Rayleigh quotient on the reported grid (cheap),
    and an O(N) certificate on the reported grid itself (banded Cholesky of H_B ⪯ H); where that cannot
    prove it, the reported grid's own smallest eigenvalue (shift-invert, a few banded solves)."""
    lam_min, lam_grid = best.lambda_min, d_s.N + 1
    deadline = run.options["deadline"]
    try:
        vec = best.soft_mode
        if vec is None:
            lam_min, vec = smallest_eigenvalue(d_s, best.y, return_vector=True, deadline=deadline)
        w = resample(d_s.x, d_s.full_u(vec), d_f, run.warp(d_s.h, d_f.h))
        if d_f.free_shift:
            w[-1] = vec[-1] if d_s.free_shift else 0.0
        lam_ray = float(np.sum(w * d_f.hessp(r_f.y, w)) / np.sum(w * w) / d_f.h)
    except Exception as exc:  # pragma: no cover - reported, not hidden (DeadlinePassed too)
        lam_ray = math.nan
        msgs.append(f"stability check failed: {exc}")
    certified = certify_positive_definite(d_f, r_f.y)
    if not certified:
        try:
            lam_min, lam_grid = smallest_eigenvalue(d_f, r_f.y, deadline=deadline), d_f.N + 1
        except DeadlinePassed:  # the start grid's λ_min stands; not certified on the reported grid
            msgs.append("the reported grid's smallest eigenvalue not computed: the time budget ran out")
    return Stability(lambda_min=lam_min, lambda_min_grid_points=lam_grid, lambda_min_rayleigh=lam_ray,
                     stable_certified=certified)
