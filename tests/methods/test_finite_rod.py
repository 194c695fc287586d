"""A finite rod with a clamped far end (``far_end="clamped"``): its threshold against the linear theory of
u'''' + φu'' + u = 0 computed independently (the fundamental matrix of the ODE and the end conditions' determinant, mtlib.analysis.threshold),
the hinged rod's against min_n (q_n² + 1/q_n²), q_n = nπ/L; the crossover to the semi-infinite threshold 2; and
the buckled solve, second order and equal to the hinged rod's once the far end is quiet."""
import numpy as np
import pytest
from euler_lagrange import euler_lagrange

import mtlib
from mtlib.analysis.threshold import linear_threshold
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.stability import onset_load
from mtlib.model import Params


def clamped_threshold(L):
    return linear_threshold(L, "clamped")


def hinged_threshold(L):
    return linear_threshold(L, "hinged")


def _onset(L, h, problem):
    return onset_load(Discretisation(Params(phi=0.0, eps=0.1, eta=1.0), L, int(round(L / h)), problem))


@pytest.mark.parametrize("L", [3.0, 5.0, 10.0])
def test_the_short_rods_threshold_is_the_linear_theorys(L):
    c1, c2 = _onset(L, 0.02, "clamped_end"), _onset(L, 0.01, "clamped_end")
    exact = clamped_threshold(L)
    assert abs(c2 - exact) < 1e-4 and 3.0 < (c1 - exact) / (c2 - exact) < 5.0  # second order, to the exact value
    assert abs(_onset(L, 0.01, "one_end") - hinged_threshold(L)) < 1e-4


def test_the_threshold_falls_to_the_semi_infinite_two_and_clamping_raises_it():
    Ls = [3.0, 5.0, 10.0, 20.0, 40.0]
    clamped = [clamped_threshold(L) for L in Ls]
    assert all(np.diff(clamped) < 0) and clamped[-1] - 2 < 1e-2 and clamped[0] > 2.9
    assert all(clamped_threshold(L) >= hinged_threshold(L) for L in Ls)


def test_a_long_rod_does_not_feel_how_its_far_end_is_held():
    a = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-6)
    b = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-6, far_end="clamped")
    assert abs(a.energy - b.energy) <= a.error_estimate["energy"] + b.error_estimate["energy"]


def test_a_rod_of_a_few_decay_lengths_does_and_stays_second_order():
    s = {p: mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-6, far_end=p, length=40.0, observed_order=True)
         for p in ("hinged", "clamped")}
    assert all(x.converged for x in s.values())
    assert abs(s["clamped"].info["observed_order"] - 2.0) < 0.1
    # the far end is felt: the two rods differ by far more than their errors (a given length is the rod's own: the
    # estimate is the grid part alone)
    diff = abs(s["clamped"].energy - s["hinged"].energy)
    assert all(x.info["levels"]["domain_error"]["energy"] == 0.0 for x in s.values())
    assert diff > 10 * sum(x.error_estimate["energy"] for x in s.values())


def _medium(x, u):
    return u + u**3


def _energy_density(x, u):
    return 0.5 * u**2 + 0.25 * u**4


@pytest.fixture(scope="module", params=["hinged", "clamped"])
def given_length(request):
    """(far end, {tol: the solve of the rod of length 40}, (max|u|, E) of solve_bvp on the same finite rod)."""
    far_end = request.param
    sols = {tol: mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=tol, length=40.0, far_end=far_end) for tol in (1e-4, 1e-7)}
    # the rod's Euler-Lagrange system, independent of the discretisation (tol 1e-10: its E moved by 5e-14 to 1e-11)
    ref = euler_lagrange(sols[1e-7], 2.5, 0.1, _medium, _energy_density, far_end=far_end, tol=1e-10)
    return far_end, sols, ref


@pytest.mark.parametrize("tol", [1e-4, 1e-7])
def test_a_rod_of_given_length_reports_the_error_of_that_rod(given_length, tol):
    """Issue 27: the estimate of a given length's rod was its change on a doubled rod, 600 to 3e5 times its actual error
    (hinged, tol 1e-7: 2.2e-4 against 3.2e-9). That length is the rod's own: the estimate is the grid part, measured
    2.9-4.2x the actual error (max|u| and E, both far ends, both tols)."""
    far_end, sols, (amp, energy) = given_length
    s = sols[tol]
    assert s.converged and s.info["problem"] == ("one_end" if far_end == "hinged" else "clamped_end"), s.message
    assert all(v == 0.0 for v in s.info["levels"]["domain_error"].values())
    assert "far end not quiet" not in s.message and "the far end is felt" in s.message  # |u(0.9L..L)| ~ 2-5 %
    for name, value, ref in (("amplitude", s.amplitude, amp), ("energy", s.energy, energy)):
        actual, est = abs(value - ref), s.error_estimate[name]
        assert actual <= est <= 10 * actual, (far_end, tol, name, actual, est)
        assert est <= tol * abs(value)
