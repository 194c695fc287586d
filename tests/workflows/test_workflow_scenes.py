"""states, barrier and branch take the rod as mtlib.solve does (``length=``, ``far_end=``), for the paper's medium too:
what they return is that rod's, checked against mtlib.solve on the same rod."""
import math

import numpy as np
import pytest

import mtlib
from mtlib.workflows.states import barrier, states

FIG1 = dict(phi=2.5, eps=0.1, eta=1.0)


@pytest.mark.parametrize("far_end", ["hinged", "clamped"])
def test_states_of_a_finite_rod_are_that_rods(far_end):
    found = states(**FIG1, tol=1e-4, length=40.0, far_end=far_end)
    ground = found[0]
    ref = mtlib.solve(**FIG1, tol=1e-6, length=40.0, far_end=far_end)
    assert ground.info["morse_index"] == 0 and all(s.converged for s in found)
    assert abs(ground.energy - ref.energy) <= ground.error_estimate["energy"] + ref.error_estimate["energy"]
    assert ground.domain_length == pytest.approx(40.0)
    assert [s.info["morse_index"] for s in found] == sorted(s.info["morse_index"] for s in found)


def test_the_far_end_changes_the_states_and_the_semi_infinite_rod_is_the_default():
    clamped = states(**FIG1, tol=1e-4, length=40.0, far_end="clamped")[0]
    hinged = states(**FIG1, tol=1e-4, length=40.0)[0]
    semi_infinite = states(**FIG1, tol=1e-4)[0]
    # the clamped and hinged rods of 40 differ by far more than their estimates; the semi-infinite rod is Fig 1's
    assert abs(clamped.energy - hinged.energy) > 100 * (clamped.error_estimate["energy"] + hinged.error_estimate["energy"])
    assert semi_infinite.energy == pytest.approx(-0.2202958, abs=1e-6)


def test_a_rod_pushed_at_both_ends_lists_each_state_once_not_its_reflection():
    found = states(**FIG1, tol=1e-4, length=60.0, far_end="loaded")
    ref = mtlib.solve(**FIG1, tol=1e-6, length=60.0, far_end="loaded")
    energies = np.array([s.energy for s in found])
    assert abs(energies[0] - ref.energy) <= found[0].error_estimate["energy"] + ref.error_estimate["energy"]
    # a state and its reflection x -> L - x have the same energy: each appears once
    gaps = np.diff(energies)
    assert np.all(gaps > 1e-6 * np.abs(energies[1:])), energies


def test_a_free_far_end_is_searched_with_its_axial_shift():
    found = states(**FIG1, tol=1e-4, length=60.0, far_end="free")
    ref = mtlib.solve(**FIG1, tol=1e-6, length=60.0, far_end="free")
    assert found and found[0].info["morse_index"] == 0
    assert abs(found[0].energy - ref.energy) <= found[0].error_estimate["energy"] + ref.error_estimate["energy"]


@pytest.mark.slow
def test_the_barrier_of_a_clamped_rod_is_that_rods():
    b = barrier(**FIG1, tol=1e-3, images=13, length=40.0, far_end="clamped")
    ref = mtlib.solve(**FIG1, tol=1e-6, length=40.0, far_end="clamped")
    assert b.saddle.info["morse_index"] == 1 and b.height > 0 and math.isfinite(b.height_error)
    assert abs(b.ground.energy - ref.energy) <= b.ground.error_estimate["energy"] + ref.error_estimate["energy"]


def test_branch_follows_the_rod_with_its_far_end():
    clamped = mtlib.solve(**FIG1, tol=1e-6, length=40.0, far_end="clamped")
    hinged = mtlib.solve(**FIG1, tol=1e-6, length=40.0)
    b = mtlib.branch("phi", 2.5, 2.6, eps=0.1, eta=1.0, length=40.0, far_end="clamped", spacing=0.05, max_points=3)
    first = b.points[0]
    assert first["lam"] == 2.5 and first["morse_index"] == 0
    # the grid's energy (h = 0.05) is the clamped rod's, not the hinged one's
    assert abs(first["energy"] - clamped.energy) < 0.25 * abs(clamped.energy - hinged.energy)


@pytest.mark.parametrize("call", [lambda: states(**FIG1, length=5.0), lambda: barrier(**FIG1, far_end="sliding"),
                                  lambda: mtlib.branch("phi", 2.5, 2.6, eps=0.1, eta=1.0, far_end=["clamped"])])
def test_a_bad_rod_is_refused_as_solve_refuses_it(call):
    with pytest.raises(ValueError, match="length|far_end"):
        call()


def test_the_command_line_takes_the_rod_for_states_and_branch(capsys):
    import json

    from mtlib.interfaces import cli

    assert cli.main(["states", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--length", "40", "--far-end", "clamped",
                     "--n-max", "2", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["states"]
    ref = mtlib.solve(**FIG1, tol=1e-6, length=40.0, far_end="clamped")
    assert abs(rows[0]["energy"] - ref.energy) <= rows[0]["energy_err"] + ref.error_estimate["energy"]
    assert cli.main(["branch", "phi", "2.5", "2.6", "--eps", "0.1", "--eta", "1", "--length", "40", "--far-end",
                     "sliding"]) == 2
    assert "far_end='sliding' is unknown" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("scene", [dict(stretch_modulus=10.0), dict(profile={"eta": "1 + 9*exp(-x/5)"})],
                         ids=["compressible", "profile"])
def test_states_and_barrier_treat_a_compressible_rod_and_a_varying_medium(scene):
    """The whole scene reaches every grid of the search and every refinement: the ground state is solve's (within the
    two estimates), and the barrier's saddle has Morse index 1."""
    rod = mtlib.Problem(phi=3.5 if "stretch_modulus" in scene else 2.5, eps=0.1, eta=1.0, **scene)
    found, ground = mtlib.states(rod, n_max=2, tol=1e-3), mtlib.solve(rod, tol=1e-3)
    assert found[0].info["morse_index"] == 0
    assert abs(found[0].energy - ground.energy) <= found[0].error_estimate["energy"] + ground.error_estimate["energy"]
    assert {k: found[0].info[k] for k in scene} == {k: ground.info[k] for k in scene}
    b = mtlib.barrier(rod, tol=1e-3, images=13)
    assert b.saddle.info["morse_index"] == 1 and b.height > 10 * b.height_error
