"""Issue 28 (4): the stopping tests are relative to the problem's own scales, so a solve at any magnitude the
parameter bounds allow is right within its estimate, or refused naming the limit.

The quartic model's exact scaling: u → u/√η and E(φ, ε, η) = E(φ, ε/η, 1)/η at fixed ε/η. At Fig 1's ε/η = 0.1 the
scaled amplitude max|u|·√η and energy E·η are the η = 1 values at every η. Before the relative tests, Newton's
absolute gradient test (1e-9) passed at the start from η ≈ 1e16 on (at η = 1e20 the reported state was the start,
13 % off in max|u|, 9 % in E, "converged" with an estimate of 5.5e-17), and at η = 1e10 … 1e15 it ended the coarse
grid's Newton early, leaving the energy error above its estimate.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

import mtlib
from mtlib.methods.full.deflation import deflated_newton, equilibrium_newton
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.minimise import newton_minimise
from mtlib.model import Params

PHI, RATIO, TOL = 2.5, 0.1, 1e-4
ETAS = (1e-90, 1e-40, 1e-10, 1.0, 1e10, 1e20, 1e50, 1e90)
#: Fig 1's continuum values (the full numerics at tol 1e-9: estimates 3.3e-11 and 2.1e-11)
AMPLITUDE, ENERGY, REFERENCE_ERROR = 0.6581768562014, -0.2202958328897, 1e-10


def _scaled(sol, eta):
    """(max|u|·√η, E·η, their error estimates scaled alike)."""
    r = math.sqrt(eta)
    err = sol.error_estimate
    return sol.amplitude * r, sol.energy * eta, err["amplitude"] * r, err["energy"] * eta


@pytest.fixture(scope="module")
def unit():
    return _scaled(mtlib.solve(phi=PHI, eps=RATIO, eta=1.0, tol=TOL, method="newton"), 1.0)


@pytest.mark.parametrize("eta", ETAS)
def test_full_numerics_scale_exactly(eta, unit):
    sol = mtlib.solve(phi=PHI, eps=RATIO * eta, eta=eta, tol=TOL, method="newton")
    assert sol.converged
    assert all(n > 0 for n in sol.info["iterations"].values()), sol.info["iterations"]
    amp, energy, e_amp, e_energy = _scaled(sol, eta)
    # the estimates bound the actual error (against Fig 1's converged values)
    assert abs(amp - AMPLITUDE) <= e_amp + REFERENCE_ERROR
    assert abs(energy - ENERGY) <= e_energy + REFERENCE_ERROR
    # the same as the η = 1 solution within the estimates, and the estimates scale too (not inflated, not collapsed)
    amp1, energy1, e_amp1, e_energy1 = unit
    assert abs(amp - amp1) <= e_amp + e_amp1 and abs(energy - energy1) <= e_energy + e_energy1
    assert 0.5 * e_amp1 <= e_amp <= 2 * e_amp1 and 0.5 * e_energy1 <= e_energy <= 2 * e_energy1
    assert TOL * abs(energy) >= e_energy


@pytest.mark.parametrize("eta, name", [(1e-100, "eps=1e-101"), (1e101, "eta=1e+101")])
def test_beyond_the_bounds_is_refused(eta, name):
    with pytest.raises(ValueError, match=re.escape(name) + r" is out of range; allowed: .*1e-100 <= \|e.*<= 1e\+100"):
        mtlib.solve(phi=PHI, eps=RATIO * eta, eta=eta, tol=TOL, method="newton")


@pytest.mark.parametrize("eta", (1e-90, 1e20, 1e90))
def test_newton_iterates_scale(eta):
    """Newton from the scaled start takes the scaled iterates: the same steps, the same stop (it stopped at once at
    η = 1e20 on the absolute gradient test), and the escape from the saddle u = 0 (its steps were absolute: 0.1, 1e9
    times the state at η = 1e20)."""
    c = 1 / math.sqrt(eta)
    d1 = Discretisation(Params(phi=PHI, eps=RATIO, eta=1.0), length=60.0, intervals=600)
    d = Discretisation(Params(phi=PHI, eps=RATIO * eta, eta=eta), length=60.0, intervals=600)
    for start in (d1.initial_guess(0.7, 11.0), np.zeros(d1.size)):
        r1, r = newton_minimise(d1, start), newton_minimise(d, c * start)
        assert r.converged and r.iterations == r1.iterations > 0 and r.escapes == r1.escapes
        assert np.max(np.abs(r.y / c - r1.y)) <= 1e-10 * np.max(np.abs(r1.y))
        assert abs(r.energy * eta / r1.energy - 1) <= 1e-12


@pytest.mark.parametrize("eta", (1e-90, 1e20, 1e90))
def test_deflation_scales(eta):
    """Deflated and plain Newton on ∇E = 0 find the scaled ground state and saddle (at η = 1e20 the deflated search
    ran into its iteration cap; at η = 1e-90 neither stopped on the gradient)."""
    c = 1 / math.sqrt(eta)
    out = []
    for e, scale in ((1.0, 1.0), (eta, c)):
        d = Discretisation(Params(phi=PHI, eps=RATIO * e, eta=e), length=60.0, intervals=300)
        ground = deflated_newton(d, scale * d.initial_guess(0.7, 11.0), [])
        other = deflated_newton(d, scale * d.initial_guess(0.5, 11.0, phase=-np.pi / 2), [np.zeros(d.size),
                                                                                         ground.y])
        saddle = equilibrium_newton(d, scale * d.initial_guess(0.5, 11.0, phase=-np.pi / 2))
        out.append([(r.converged, r.iterations, r.energy * e) for r in (ground, other, saddle)])
    for (conv1, it1, e1), (conv, it, en) in zip(*out):
        assert conv1 and conv and it == it1 and abs(en / e1 - 1) <= 1e-12


@pytest.mark.parametrize("eta", ETAS)
def test_variational_values_scale(eta):
    """The variational method's minimiser is scale-aware already: its values are η = 1's to round-off."""
    sol = mtlib.solve(phi=PHI, eps=RATIO * eta, eta=eta, tol=TOL, method="variational")
    ref = mtlib.solve(phi=PHI, eps=RATIO, eta=1.0, tol=TOL, method="variational")
    amp, energy, _, _ = _scaled(sol, eta)
    assert sol.solved and sol.status == ref.status  # the ansatz's own error is above TOL at every scale alike
    assert abs(amp / ref.amplitude - 1) <= 1e-10 and abs(energy / ref.energy - 1) <= 1e-10


@pytest.mark.parametrize("method", ("variational", "envelope"))
def test_ansatz_estimates_scale(method):
    """The envelope model's own error (envelope._wavenumber_shift_gain) once multiplied εw by ε again, so its estimate
    grew as η at fixed ε/η (6.8e16 scaled at η = 1e10; the variational method adds the envelope's)."""
    est = [_scaled(mtlib.solve(phi=PHI, eps=RATIO * eta, eta=eta, tol=TOL, method=method), eta)[2:]
           for eta in (1.0, 1e10)]
    assert est[1][0] <= 2 * est[0][0] and est[1][1] <= 2 * est[0][1]
