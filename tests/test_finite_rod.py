"""A finite rod with a clamped far end (``problem="clamped_end"``): its threshold against the linear theory of
u'''' + φu'' + u = 0 computed independently (the fundamental matrix of the ODE and the end conditions' determinant, mtlib.analysis.threshold),
the hinged rod's against min_n (q_n² + 1/q_n²), q_n = nπ/L; the crossover to the semi-infinite threshold 2; and
the buckled solve, second order and equal to the hinged rod's once the far end is quiet."""
import numpy as np
import pytest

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
    b = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-6, problem="clamped_end")
    assert abs(a.energy - b.energy) <= a.error_estimate["energy"] + b.error_estimate["energy"]


def test_a_rod_of_a_few_decay_lengths_does_and_stays_second_order():
    s = {p: mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-6, problem=p, length=40.0, observed_order=True)
         for p in ("one_end", "clamped_end")}
    assert all(x.converged for x in s.values())
    assert abs(s["clamped_end"].info["observed_order"] - 2.0) < 0.1
    # the far end is felt: the two rods differ by far more than their grid errors (the estimate's other part, the
    # change on a doubled rod, measures here how the answer depends on L: the rod's length is given)
    diff = abs(s["clamped_end"].energy - s["one_end"].energy)
    grid = [x.error_estimate["energy"] - x.info["levels"]["domain_error"]["energy"] for x in s.values()]
    assert diff > 10 * sum(grid)
