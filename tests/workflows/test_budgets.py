"""Time and memory budgets (issue 28): every entry point honours ``time_limit`` within 10 %, returns what it found
with the budget's flag and says so; every grid is held to the 2e7-point limit where it is built; a medium's own
parameter may not shadow an option.

A budget-exhausted result depends on the machine's speed: these tests assert its flags and its wall time, never its
numbers. Wall times are held to ``limit * 1.1 + SLACK`` (SLACK: the work after the deadline that is no solve, e.g.
building the result, on a loaded machine)."""
import time

import numpy as np
import pytest

import mtlib
from mtlib.methods import registry
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.scene import asymptotic_estimates
from mtlib.methods.full.stability import DeadlinePassed, morse_index, smallest_eigenvalue
from mtlib.model import Params
from mtlib.workflows.arclength import TIME_LIMIT_STOP, branch
from mtlib.workflows.states import barrier, states

# the methods imported and the asymptotic laws derived (SymPy, seconds when its disk cache is cold) before any clock
# starts: one-off work of the process, no part of a budget
registry.names()
asymptotic_estimates(Params(phi=2.5, eps=0.1, eta=1.0))

SLACK = 0.5
S_CURVE = dict(eps=0.1, medium="u**2/2 - a*u**4/4 + u**6/6", a=1.0, length=120.0)


def _within(t0, limit):
    wall = time.perf_counter() - t0
    assert wall <= limit * 1.1 + SLACK, f"{wall:.2f} s against time_limit={limit} s"


@pytest.mark.parametrize("name", ["time_limit", "length", "profile", "far_end"])
def test_a_medium_parameter_may_not_shadow_an_option(name):
    # measured before: time_limit=1.0 was taken for the medium's coefficient and the solve ran on the default budget
    medium = f"u**2/2 + {name}*u**4/4"
    with pytest.raises(ValueError, match=f"{name}.*may not shadow an option"):
        mtlib.solve(phi=2.5, eps=0.1, medium=medium, **{name: 1.0})
    with pytest.raises(ValueError, match="may not shadow"):
        states(2.5, 0.1, medium=medium, **{name: 1.0})
    with pytest.raises(ValueError, match="may not shadow"):
        branch("phi", 2.5, 2.6, eps=0.1, medium=medium, **{name: 1.0})


def test_a_workflow_keyword_may_not_be_a_medium_parameter_either():
    with pytest.raises(ValueError, match="n_max.*may not shadow"):
        states(2.5, 0.1, medium="u**2/2 + n_max*u**4/4", n_max=3)


@pytest.mark.slow
def test_a_solve_past_its_budget_says_so_and_is_never_converged():
    t0 = time.perf_counter()
    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="cg", tol=1e-6, time_limit=1.0)
    _within(t0, 1.0)
    assert not s.converged and s.status == "budget exhausted" and s.info["budget_exhausted"] and "time budget" in s.message


def test_a_solve_the_budget_cannot_hold_is_refused_up_front():
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="time_limit"):
        mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-13, time_limit=2.0)
    assert time.perf_counter() - t0 < 1.0


def test_a_solve_within_its_budget_is_not_flagged():
    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-3)
    assert s.converged and s.info["budget_exhausted"] is False


@pytest.mark.slow
def test_states_honour_their_time_limit():
    # measured before: states(2.5, 1e-3, 1.0) ran > 480 s (its Morse eigen-solves) and took no time_limit
    t0 = time.perf_counter()
    found = states(2.5, 1e-3, 1.0, time_limit=2.0)
    _within(t0, 2.0)
    assert found.budget_exhausted and "time budget" in found.message
    assert all(not s.converged for s in found if s.info.get("budget_exhausted"))


def test_states_keep_what_they_refined_within_the_budget():
    t0 = time.perf_counter()
    # tol 1e-8: 14.6 s unlimited on the fastest machine seen (AMD EPYC, where tol 1e-3 took 0.54 s and met a 1 s budget)
    found = states(2.5, 0.1, 1.0, tol=1e-8, time_limit=1.0)
    _within(t0, 1.0)
    assert found.budget_exhausted and found.found_on_start_grid >= len(found)


@pytest.mark.slow
def test_barrier_honours_its_time_limit():
    t0 = time.perf_counter()
    # eps 0.01 and 101 images: 14.9 s unlimited on the fastest machine seen (eps 0.1 and 13 images took 0.97 s there)
    b = barrier(2.5, 0.01, 1.0, tol=1e-3, images=101, time_limit=1.0)
    _within(t0, 1.0)
    assert b.budget_exhausted and "time budget" in b.message


@pytest.mark.slow
def test_branch_honours_its_time_limit():
    t0 = time.perf_counter()
    # a rod of 400: 5.8 s unlimited on the fastest machine seen (length 120 took 0.8 s there and met a 1 s budget)
    b = branch("phi", 1.99, 1.9, spacing=0.05, time_limit=1.0, **dict(S_CURVE, length=400.0))
    _within(t0, 1.0)
    assert b.stop == TIME_LIMIT_STOP and b.budget_exhausted and any("time budget" in m for m in b.messages)


def test_a_branch_without_a_time_limit_is_not_flagged():
    b = branch("phi", 1.99, 1.9, spacing=0.2, max_points=6, **S_CURVE)
    assert b.stop != TIME_LIMIT_STOP and not b.budget_exhausted


@pytest.mark.parametrize("limit", [0, -1.0, float("nan"), float("inf"), True, "2"])
def test_time_limit_is_validated_like_solves(limit):
    for run in (lambda: states(2.5, 0.1, 1.0, time_limit=limit),
                lambda: barrier(2.5, 0.1, 1.0, time_limit=limit),
                lambda: branch("phi", 1.99, 1.9, time_limit=limit, **S_CURVE)):
        with pytest.raises(ValueError, match="time_limit"):
            run()


def test_a_branch_grid_beyond_the_memory_budget_is_refused_before_it_is_built():
    # measured before: spacing=1e-9 tried to allocate 936 GiB
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="grid points"):
        branch("eps", 0.1, 0.2, phi=2.5, eta=1.0, spacing=1e-9)
    assert time.perf_counter() - t0 < 5.0


def test_eigen_solves_stop_at_their_deadline():
    d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), 60.0, 600)
    y = np.zeros(d.size)
    passed = time.perf_counter()
    with pytest.raises(DeadlinePassed):
        smallest_eigenvalue(d, y, deadline=passed)
    with pytest.raises(DeadlinePassed):
        morse_index(d, y, deadline=passed)
    assert morse_index(d, y)[0] >= 1  # without a deadline as before (the straight rod above onset is unstable)


def test_sweep_points_honour_the_time_limit_in_their_options(tmp_path):
    from mtlib.workflows import sweep

    spec = {"grid": {"phi": [2.5, 2.6]}, "fixed": {"eps": 1e-3, "eta": 1.0, "tol": 1e-8}, "method": "newton",
            "options": {"time_limit": 0.5}}
    t0 = time.perf_counter()
    records = sweep.run(spec, tmp_path / "out", progress=False)
    _within(t0, 2 * 0.5)  # two points in this process, each within its own budget
    for r in records:  # refused up front by the cost law, or solved within the budget and flagged if it ran out
        if r["status"] == "error":
            assert "time_limit" in r["error"], r["error"]
        else:
            res = r["result"]
            assert res["wall_time_s"] <= 0.5 * 1.1 and res["status"] in ("converged", "budget exhausted"), res
