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
from mtlib.model import Params
from mtlib.workflows.states import barrier, states

PHI, EPS, ETA = 2.5, 0.1, 1.0


@pytest.fixture(scope="module")
def found():
    return states(PHI, EPS, ETA, tol=1e-5)


def _euler_lagrange(s):
    """(max|u|, E) of solve_bvp started from the Solution s on its own domain (the quartic medium)."""
    return euler_lagrange(s, PHI, EPS, lambda x, u: u + ETA * u**3, lambda x, u: 0.5 * u**2 + 0.25 * ETA * u**4)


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


def test_the_saddles_are_equilibria_of_the_continuum_problem(found):
    for saddle in found[1:3]:
        amp, energy = _euler_lagrange(saddle)
        assert abs(saddle.amplitude - amp) <= saddle.error_estimate["amplitude"] + 1e-9
        assert abs(saddle.energy - energy) <= saddle.error_estimate["energy"] + 1e-9
        assert saddle.error_estimate["energy"] <= 1e-5 * abs(saddle.energy)


def test_a_root_whose_refinement_left_it_is_set_aside_and_counted():
    """At Fig 1 two small-amplitude roots of the start grid (max|u| 0.01) have no equilibrium near them: Newton on the
    finer grids wandered to states of amplitude 0.16, and which ones depended on round-off. They are counted in
    left_root, not listed; every listed state is its own root refined (changed by far less than half its amplitude)."""
    from mtlib.workflows import states as W

    params = W._params(PHI, EPS, ETA, "quartic", None, False, {})
    d, roots, _ = W._search(params, 1e-3, 6)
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


def test_the_random_starts_roots_are_ranked_so_that_round_off_does_not_change_which_are_kept(monkeypatch):
    """states._ranked_roots: roots reached from more random starts first, then by energy. With the roots taken in the
    order of the starts, a change of 1e-16 in the band assembly (w·(ca·cb) for (w·ca)·cb) swapped the last state kept at
    Fig 1 (E = −0.0393, Morse index 4, for −0.0276, index 6). Both roundings keep the same roots now."""
    from mtlib.methods.full import discretisation as D
    from mtlib.workflows import states as S

    params = Params(phi=PHI, eps=EPS, eta=ETA)
    energies = []
    for regroup in (False, True):
        if regroup:
            def regrouped(B, plan, w):
                for row, cols, sl, ca, cb in plan:
                    B[row, cols] += w[sl] * (ca * cb)
            monkeypatch.setattr(D, "_add_stencil_pair", regrouped)
        d, roots, _ = S._search(params, 1e-6, 6)
        energies.append([d.energy(y) for y in roots])
    assert len(energies[0]) == len(energies[1]) == 6
    assert np.allclose(energies[0], energies[1], rtol=1e-9, atol=1e-12), energies


def test_deflation_does_not_return_a_state_it_knows():
    d = Discretisation(Params(phi=PHI, eps=EPS, eta=ETA), length=60.0, intervals=300)
    ground = deflated_newton(d, d.initial_guess(0.7, 11.0), [])
    assert ground["converged"]
    for y0 in (ground["y"] + 1e-3 * d.initial_guess(1.0, 5.0), -ground["y"], d.initial_guess(0.7, 11.0)):
        r = deflated_newton(d, y0, [ground["y"]], maxiter=30)
        assert not r["converged"] or min(l2_distance(d, r["y"], s * ground["y"]) for s in (1, -1)) > 0.1


def test_the_morse_index_of_the_straight_rod_counts_its_unstable_modes():
    for phi, expected in ((1.9, 0), (2.5, None)):
        d = Discretisation(Params(phi=phi, eps=EPS, eta=ETA), length=60.0, intervals=300)
        index, vals = morse_index(d, np.zeros(d.size))
        if expected is not None:
            assert index == expected and vals[0] > 0
        else:  # above the onset a band of sine modes is unstable: several, each a negative eigenvalue
            assert index >= 2 and np.all(vals[:index] < 0)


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
