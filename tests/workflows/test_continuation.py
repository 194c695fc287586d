"""Continuation in the load (deprecated: a call of the warm-started loop): the branch, its threshold and stability,
agreement with cold solves, and the replacement giving the same Solutions."""
import numpy as np
import pytest

from mtlib.methods import registry
from mtlib.workflows.continuation import branch
from mtlib.workflows.warm import load_predictor, solve_warm
from mtlib.model import Params
from mtlib.methods.full.solve import solve_full
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.stability import smallest_eigenvalue


@pytest.fixture(scope="module")
def sweep():
    # unsorted on purpose: the branch is followed upward in load
    with pytest.warns(DeprecationWarning, match="mtlib.branch"):
        return branch([2.6, 1.8, 2.2, 2.4, 3.0], eps=0.1, eta=1.0, tol=1e-3)


def test_branch_is_sorted_straight_below_onset_buckled_above(sweep):
    phis = [s.params.phi for s in sweep]
    assert phis == sorted(phis)
    assert all(s.converged for s in sweep)
    for s in sweep:
        assert s.info["state"] == ("straight" if s.params.phi <= sweep.onset_load else "buckled")
    # the amplitude grows along the branch
    amps = [s.amplitude for s in sweep if s.info["state"] == "buckled"]
    assert np.all(np.diff(amps) > 0)


def test_warm_points_use_a_predictor_and_only_the_warm_start(sweep):
    buckled = [s for s in sweep if s.info["state"] == "buckled"]
    assert buckled[0].info["continuation"]["predictor"] == "cold"
    assert buckled[1].info["continuation"]["predictor"] == "rescaled previous"
    assert all(s.info["continuation"]["predictor"] == "secant" for s in buckled[2:])
    assert all([st["name"] for st in s.info["starts"]] == ["initial"] for s in buckled[1:])


def test_branch_points_equal_cold_solves(sweep):
    for s in sweep[-2:]:
        cold = solve_full(s.params, tol=1e-3)
        assert cold.grid_points == s.grid_points
        assert abs(cold.energy - s.energy) <= 1e-9 * abs(cold.energy)
        assert np.max(np.abs(np.abs(cold.u) - np.abs(s.u))) <= 1e-6 * cold.amplitude


def test_threshold_is_where_the_straight_rods_lambda_min_crosses_zero(sweep):
    s = sweep[0]
    sc = s.info["scene"]
    n = int(np.ceil(sc["length"] / sc["coarse_spacing"]))
    zero = np.zeros(n - 1)
    lam = [smallest_eigenvalue(Discretisation(Params(phi=p, eps=0.1, eta=1.0), sc["length"], n), zero)
           for p in (sweep.onset_load - 1e-3, sweep.onset_load + 1e-3)]
    assert lam[0] > 0 > lam[1]
    assert 1.9 < sweep.onset_load < 2.0 + 4 / 12  # at or below the asymptotic φc = 2 + 4/Λ²


def test_stability_is_reported_along_the_branch(sweep):
    rows = sweep.table()
    assert [r["phi"] for r in rows] == [s.params.phi for s in sweep]
    for r in rows:
        if r["state"] == "buckled":
            assert r["lambda_min"] > 0


def test_bad_options_are_refused():
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="empty"):
        branch([], eps=0.1, eta=1.0)
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="warm starts itself"):
        branch([2.5], eps=0.1, eta=1.0, initial=(np.arange(5.0), np.zeros(5)))


def test_the_replacement_gives_the_same_solutions(sweep):
    full = next(m.name for m in registry.methods() if m.family == "full")
    points = [dict(phi=p, eps=0.1, eta=1.0) for p in sorted([2.6, 1.8, 2.2, 2.4, 3.0])]
    steps = list(solve_warm(full, points, warm_start=False, predictor=load_predictor, tol=1e-3))
    assert [st.start for st in steps] == [s.info["continuation"]["predictor"] for s in sweep]
    for st, s in zip(steps, sweep):
        assert st.solution.energy == s.energy and np.array_equal(st.solution.u, s.u)
    assert steps[-1].solution.info["onset_load"] == sweep.onset_load
