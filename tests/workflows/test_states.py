"""The state space at one parameter point: deflation finds the distinct equilibria, each with its Morse index; the
barrier between the ground state and its mirror goes over an index-1 saddle; an independent solver confirms it.

The independent solver is scipy's ``solve_bvp`` on the Euler–Lagrange equation u'''' + (P u')' + W'(u) = 0,
P = φ − εw, w' = v, v' = −½u'² (the ODE is the same at a saddle as at a minimum: it knows nothing of stability).
"""
import numpy as np
import pytest

from euler_lagrange import euler_lagrange

import mtlib
from mtlib.methods.full.deflation import deflated_newton, l2_distance
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.stability import morse_index
from mtlib.methods.newton import NewtonResult
from mtlib.model import Params
from mtlib.workflows.states import barrier, states

PHI, EPS, ETA = 2.5, 0.1, 1.0


@pytest.fixture(scope="module")
def found():
    return states(PHI, EPS, ETA, tol=1e-5)


def _euler_lagrange(s):
    """(max|u|, E) of solve_bvp started from the Solution s on its own domain (the quartic medium)."""
    return euler_lagrange(s, PHI, EPS, lambda x, u: u + ETA * u**3, lambda x, u: 0.5 * u**2 + 0.25 * ETA * u**4)


@pytest.mark.slow
def test_states_at_fig1_are_the_ground_state_and_a_ladder_of_saddles(found):
    # one stable state; the others are saddles whose Morse index grows with their energy, each with one more
    # crest slid off the load
    index = [s.info["morse_index"] for s in found]
    assert index[:2] == [0, 1] and len(found) >= 3 and all(np.diff(index) > 0)
    assert all(np.diff([s.energy for s in found]) > 0)
    ground, saddle = found[:2]
    assert all(s.converged for s in found)
    # the ground state is mtlib.solve's answer, within both estimates
    plain = mtlib.solve(phi=PHI, eps=EPS, eta=ETA, tol=1e-5)
    assert abs(ground.energy - plain.energy) <= ground.error_estimate["energy"] + plain.error_estimate["energy"]
    # the saddle: a crest shifted off the load (its first crest is small), higher in energy, one direction downhill
    assert saddle.energy > ground.energy + 0.1
    assert saddle.info["eigenvalues"][0] < -0.1 < 0 < saddle.info["eigenvalues"][1]
    assert abs(saddle.u[np.argmin(np.abs(saddle.x - 0.6))]) < 0.1 * saddle.amplitude
    assert found.domain_modes == 0 and found.found_on_start_grid >= len(found)


@pytest.mark.slow
def test_the_saddles_are_equilibria_of_the_continuum_problem(found):
    for saddle in found[1:3]:
        amp, energy = _euler_lagrange(saddle)
        assert abs(saddle.amplitude - amp) <= saddle.error_estimate["amplitude"] + 1e-9
        assert abs(saddle.energy - energy) <= saddle.error_estimate["energy"] + 1e-9
        assert saddle.error_estimate["energy"] <= 1e-5 * abs(saddle.energy)


@pytest.mark.slow
def test_a_root_whose_refinement_left_it_is_set_aside_and_counted():
    """At Fig 1 two small-amplitude roots of the start grid (max|u| 0.01) have no equilibrium near them: Newton on the
    finer grids wandered to states of amplitude 0.16, and which ones depended on round-off. They are counted in
    left_root, not listed; every listed state is its own root refined (changed by far less than half its amplitude)."""
    from mtlib.workflows import states as W

    params = Params(phi=PHI, eps=EPS, eta=ETA)
    d, roots, _, _ = W._search(params, 1e-3, 6)
    refined = [W._refine(params, d, y, 1e-3) for y in roots]
    left = [W._left_root(d, y, s) for y, s in zip(roots, refined)]
    assert sum(left) >= 1
    for y, s, gone in zip(roots, refined, left):
        root_amp = float(np.max(np.abs(d.full_u(y))))
        if gone:  # it ended far from where it started: another amplitude altogether
            assert abs(s.amplitude - root_amp) > 0.5 * max(s.amplitude, root_amp)
        else:
            assert abs(s.amplitude - root_amp) < 0.1 * root_amp
    found = states(PHI, EPS, ETA, tol=1e-3, n_max=6)
    assert found.left_root == sum(left) and len(found) + found.left_root + found.domain_modes <= len(roots)


def _search_energies(phi, eps, eta, tol, n_max):
    from mtlib.workflows import states as S

    d, roots, _, undecided = S._search(Params(phi=phi, eps=eps, eta=eta), tol, n_max)
    return np.array([d.energy(y) for y in roots]), undecided


@pytest.mark.parametrize("tol, n_max", [(1e-3, 4), (1e-4, 6)])
@pytest.mark.slow
def test_the_roots_searched_do_not_depend_on_round_off(tol, n_max):
    """The search's roots are the same under relative perturbations of 1e-14 of φ, ε and η (what another CPU or BLAS
    kernel does to the iterates). Before the robustness check (states._robust_root) 1 of 12 such perturbations at
    tol 1e-4 swapped the last root kept (E = −0.00018 for −0.0276), and a 1e-16 regrouping of the band assembly
    swapped E = −0.0393 for −0.0276."""
    base, _ = _search_energies(PHI, EPS, ETA, tol, n_max)
    assert len(base) == n_max
    rng = np.random.default_rng(7)
    for f in 1.0 + 1e-14 * rng.standard_normal((2, 3)):
        other, _ = _search_energies(PHI * f[0], EPS * f[1], ETA * f[2], tol, n_max)
        assert other.shape == base.shape and np.allclose(other, base, rtol=1e-8, atol=1e-10), (f, other, base)


def test_the_roots_searched_are_the_same_with_another_blas_kernel():
    """The default search of states(2.5, 0.1, 1.0) in a fresh process with OpenBLAS's Sandybridge kernel (no FMA: other
    roundings in every banded solve) gives the roots it gives here."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json, sys; sys.path[:0] = ['tests', 'tests/workflows']; from test_states import _search_energies; "
            "e, _ = _search_energies(2.5, 0.1, 1.0, 1e-4, 6); print(json.dumps(list(e)))")
    env = dict(os.environ, OPENBLAS_CORETYPE="Sandybridge", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300,
                         cwd=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    assert out.returncode == 0, out.stderr[-2000:]
    other = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    base, _ = _search_energies(PHI, EPS, ETA, 1e-4, 6)
    assert other.shape == base.shape and np.allclose(other, base, rtol=1e-8, atol=1e-10), (other, base)


def test_the_roots_searched_do_not_depend_on_the_band_assembly_rounding(monkeypatch):
    """The same roots when the band assembly groups its products otherwise (w·(ca·cb) for (w·ca)·cb: a change of
    1e-16 in the Newton matrix)."""
    from mtlib.methods.full import banded

    base, _ = _search_energies(PHI, EPS, ETA, 1e-6, 6)

    def regrouped(B, plan, w):
        for row, cols, sl, ca, cb in plan:
            B[row, cols] += w[sl] * (ca * cb)
    monkeypatch.setattr(banded, "add_stencil_pair", regrouped)
    other, _ = _search_energies(PHI, EPS, ETA, 1e-6, 6)
    assert len(base) == 6 and np.allclose(other, base, rtol=1e-8, atol=1e-10), (other, base)


def test_a_start_whose_root_changes_under_a_small_perturbation_is_not_taken():
    """_robust_root: a start whose root moves under a relative perturbation of 1e-9 is counted as undecided and adds
    nothing; a start well inside a basin gives its root."""
    from mtlib.workflows import states as S

    d = Discretisation(Params(phi=PHI, eps=EPS, eta=ETA), length=60.0, intervals=300)
    calls = []

    def fickle(y):  # a stand-in Newton whose root flips with the start's last digits
        calls.append(y)
        sign = 1.0 if len(calls) == 1 else -1.0
        return NewtonResult(y=d.initial_guess(0.5, 11.0, phase=0.3 * (sign > 0)), energy=np.nan, gradient=None,
                            converged=True)
    undecided = []
    assert S._robust_root(d, d.initial_guess(0.5, 11.0), [np.zeros(d.size)], fickle, undecided) is None
    assert len(undecided) == 1
    steady = lambda y: deflated_newton(d, y, [np.zeros(d.size)])  # noqa: E731
    y = S._robust_root(d, d.initial_guess(0.7, 11.0), [np.zeros(d.size)], steady, undecided)
    assert y is not None and len(undecided) == 1 and abs(d.energy(y) + 0.22) < 5e-3


def test_the_index_is_flagged_when_an_eigenvalue_is_near_zero():
    from mtlib.methods.solution import Solution  # noqa: F401  (the type states' entries have)
    from mtlib.workflows import states as S

    class Fake:
        def __init__(self, vals):
            self.info = dict(eigenvalues=vals)
    assert S._with_index_margin(Fake([-0.3, 0.02])).info["index_certain"]
    near = S._with_index_margin(Fake([-0.3, 1e-4, 0.02])).info
    assert not near["index_certain"] and near["index_margin"] == pytest.approx(1e-4)
    every = S._with_index_margin(Fake([-0.5, -0.4])).info  # all computed eigenvalues negative: a lower bound only
    assert not every["index_certain"] and np.isnan(every["index_margin"])


def test_deflation_does_not_return_a_state_it_knows():
    d = Discretisation(Params(phi=PHI, eps=EPS, eta=ETA), length=60.0, intervals=300)
    ground = deflated_newton(d, d.initial_guess(0.7, 11.0), [])
    assert ground.converged
    for y0 in (ground.y + 1e-3 * d.initial_guess(1.0, 5.0), -ground.y, d.initial_guess(0.7, 11.0)):
        r = deflated_newton(d, y0, [ground.y], maxiter=30)
        assert not r.converged or min(l2_distance(d, r.y, s * ground.y) for s in (1, -1)) > 0.1


def test_the_morse_index_of_the_straight_rod_counts_its_unstable_modes():
    for phi, expected in ((1.9, 0), (2.5, None)):
        d = Discretisation(Params(phi=phi, eps=EPS, eta=ETA), length=60.0, intervals=300)
        index, vals = morse_index(d, np.zeros(d.size))
        if expected is not None:
            assert index == expected and vals[0] > 0
        else:  # above the onset a band of sine modes is unstable: several, each a negative eigenvalue
            assert index >= 2 and np.all(vals[:index] < 0)


@pytest.mark.slow
def test_barrier_between_the_ground_state_and_its_mirror(found):
    b = barrier(PHI, EPS, ETA, tol=1e-5, images=15)
    assert b.string_converged, b.message
    assert b.saddle.info["morse_index"] == 1
    # the same saddle as deflation's, the same height within the estimates
    assert abs(b.saddle.energy - found[1].energy) <= b.saddle.error_estimate["energy"] + found[1].error_estimate[
        "energy"]
    assert abs(b.height - (found[1].energy - found[0].energy)) <= 2 * b.height_error + 1e-12
    # the path: both ends at the ground state's energy, its top the saddle's (the start grid's own, h = 0.2)
    assert abs(b.path_energy[0]) == 0.0 and abs(b.path_energy[-1]) < 1e-9
    assert abs(b.path_energy.max() - b.height) < 1e-2 * b.height
    assert np.all(np.diff(b.path_arclength) > 0)


@pytest.mark.parametrize("bad, match", [(dict(n_max=0), "n_max"), (dict(n_max=2.5), "n_max"),
                                        (dict(tol=0.0), "tol"), (dict(b=1.0), "unknown keyword")])
def test_states_refuses_bad_input(bad, match):
    with pytest.raises(ValueError, match=match):
        states(PHI, EPS, ETA, **bad)


def test_barrier_refuses_a_rod_that_does_not_buckle_and_bad_images():
    with pytest.raises(ValueError, match="does not buckle"):
        barrier(1.5, EPS, ETA, tol=1e-3)
    with pytest.raises(ValueError, match="images"):
        barrier(PHI, EPS, ETA, images=3)
