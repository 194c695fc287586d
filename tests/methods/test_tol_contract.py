"""What ``tol`` guarantees in the full numerics (issue 27, part 5; docs/physics.md §7, ``mtlib.solve``).

Guaranteed: a converged solve's error estimate is ≤ tol·|Q| for every field of ``TOL_FIELDS`` (energy, max|u|, decay
length, wavenumber). Measured, and asserted here at Fig 1 (φ = 2.5, ε = 0.1, η = 1): the estimate is 2-4x the actual
error (actual/estimate 0.25-0.37 at tol 1e-3 … 1e-8, every field), so the delivered error is below tol/2; where the
spacing law (tol/7e-3)^¼ sets the grid (tol ≤ 1e-5 here) the worst field delivers about tol/6, while at loose tol the
spacing floor 2h ≤ 0.2 holds it near 2e-6 whatever tol (tol/50 at 1e-4). The reference is the same solve at tol 1e-10,
measured in the solve's own fit window (its own estimate ≤ 5e-11 relative in every field)."""
from functools import lru_cache

import pytest

import mtlib
from mtlib.methods.full.solve import solve_full
from mtlib.methods.solution import TOL_FIELDS
from mtlib.model import Params

FIG1 = Params(phi=2.5, eps=0.1, eta=1.0)


@lru_cache(maxsize=None)
def _errors(tol):
    s = solve_full(FIG1, tol=tol)
    ref = solve_full(FIG1, tol=1e-10, fit_window=s.info["fit_window"])
    assert ref.converged and all(ref.error_estimate[k] <= 1e-10 * abs(getattr(ref, k)) for k in TOL_FIELDS)
    actual = {k: abs(getattr(s, k) - getattr(ref, k)) / abs(getattr(ref, k)) for k in TOL_FIELDS}
    estimate = {k: s.error_estimate[k] / abs(getattr(s, k)) for k in TOL_FIELDS}
    return s, actual, estimate


@pytest.mark.parametrize("tol", [1e-4, 1e-6])
def test_a_converged_solve_holds_every_fields_estimate_to_tol_and_the_estimate_is_two_to_four_times_the_error(tol):
    s, actual, estimate = _errors(tol)
    assert s.converged, s.message
    assert set(TOL_FIELDS) == {"energy", "amplitude", "decay_length", "wavenumber"}
    for k in TOL_FIELDS:
        assert estimate[k] <= tol, (k, estimate[k])
        assert 0.2 <= actual[k] / estimate[k] <= 0.5, (k, actual[k], estimate[k])


def test_the_delivered_error_is_about_tol_over_six_on_the_spacing_law_and_far_below_on_the_floor():
    s6, actual6, _ = _errors(1e-6)
    s4, actual4, _ = _errors(1e-4)
    h6, h4 = (s.domain_length / (s.grid_points - 1) for s in (s6, s4))
    # 1e-6: the law's h = (tol/7e-3)^¼/2 = 0.054 (a whole number of intervals over L); 1e-4: the floor h = 0.1
    assert abs(h6 - 0.0544) < 0.002 and abs(h4 - 0.1) < 0.005
    worst6, worst4 = max(actual6.values()), max(actual4.values())
    assert 1e-6 / 10 <= worst6 <= 1e-6 / 3, actual6  # measured tol/5.9 (the wavenumber)
    assert worst4 <= 1e-4 / 20, actual4  # measured tol/53: the floor's grid, as at 1e-5


def test_a_zero_answer_with_a_nonzero_estimate_is_not_converged():
    # eta = 0.01, eps = 0.1: the formulas' threshold is 5.33 > phi = 2.5, so they answer "straight", while the continuum
    # buckles from 2 and they estimate max|u| at 3e4: 0 +- 3e4 meets no tol
    s = mtlib.solve(phi=2.5, eps=0.1, medium="u**2/2 + eta*u**4/4 + u**6/6", eta=0.01, method="asymptotic", tol=1e-3)
    assert s.amplitude == 0.0 and s.error_estimate["amplitude"] > 1.0
    assert s.status == "error above tol" and s.solved and "exceeds any relative tol" in s.message
    # the straight rod below the onset is exact (estimates 0): converged
    assert mtlib.solve(phi=1.5, eps=0.1, eta=1.0).converged
