"""Numbers quoted in docs/findings.md and docs/physics.md that no notebook asserts, each recomputed cheaply and compared
with the rounding the text uses (and the quoted text itself checked, so that text and number move together)."""
import math
import pathlib

import numpy as np

import mtlib
from mtlib.methods.full.scene import cached_onset
from mtlib.model import Params

ROOT = pathlib.Path(__file__).resolve().parents[1]
FINDINGS, PHYSICS = ((ROOT / f).read_text() for f in ("docs/findings.md", "docs/physics.md"))

SEXTIC = "u**2/2 + u**6/6"
QUARTIC_SEXTIC = "u**2/2 + eta*u**4/4 + u**6/6"


def test_the_sextic_amplitude_exponent_at_eps_1e_4_is_0_253():
    """docs/physics.md §5b: the exponent 1/4 of u⁶ is 0.263 at ε = 1e-3 (notebook 10) and 0.253 at 1e-4 (measured
    0.2534), the fit of log max|u| against log(φ² − 4) over φ = 2.1, 2.2, 2.4 as in tests/model/test_media_gallery.py (tol 1e-2: the
    slope is the same to 1e-6 at tol 1e-4)."""
    assert "0.253 at $10^{-4}$" in PHYSICS
    loads = np.array([2.1, 2.2, 2.4])
    amps = [mtlib.solve(phi=float(p), eps=1e-4, medium=SEXTIC, tol=1e-2).amplitude for p in loads]
    slope = np.polyfit(np.log(loads**2 - 4), np.log(amps), 1)[0]
    assert round(slope, 3) == 0.253, slope


def test_the_envelope_model_with_only_eta_eff_misses_quartic_plus_sextic_by_91_percent():
    """docs/findings.md, notebook 10's item: at φ = 2.5, ε = 0.1, quartic + sextic at η = 0.01, the envelope model with the
    exact averaged nonlinearity is within 1–2 % of the full numerics' max|u| (measured 1.03 %), and the same model
    seeing only η_eff (the quartic medium at η = 0.01) misses it by 91 % (measured 91.4 %)."""
    assert "(91 % in max|u| with only η_eff" in FINDINGS
    kw = dict(phi=2.5, eps=0.1, eta=0.01)
    full = mtlib.solve(**kw, medium=QUARTIC_SEXTIC)
    exact = mtlib.solve(**kw, medium=QUARTIC_SEXTIC, method="envelope")
    eta_eff = mtlib.solve(**kw, method="envelope")
    assert 0.01 <= abs(exact.amplitude / full.amplitude - 1) <= 0.02
    assert round(100 * abs(eta_eff.amplitude / full.amplitude - 1)) == 91, eta_eff.amplitude / full.amplitude


def test_a_compressible_solves_grid_onset_lies_2_6e_5_below_the_converged_onset():
    """docs/physics.md §7d: at ℓc = 1000 (μ = 1e5, ε = 0.1) a solve's own grid onset (tol 1e-6) lies 2.6e-5 below the
    onset of the linear eigenproblem extrapolated from h = 0.1, 0.05, 0.025 (measured 2.58e-5), as in
    tests/methods/test_compressible.py."""
    assert "lies $2.6\\cdot10^{-5}$ lower" in PHYSICS
    mu, eps = 1e5, 0.1
    on = [cached_onset(Params(phi=1.0, eps=eps, eta=1.0), 150.0, int(150 / h), "one_end", mu)
          for h in (0.1, 0.05, 0.025)]
    rich = [b + (b - a) / 3 for a, b in zip(on, on[1:])]
    assert abs(rich[1] - rich[0]) < 1e-8, rich
    solve = mtlib.solve(phi=1.0, eps=eps, eta=1.0, stretch_modulus=mu, tol=1e-6)
    lower = rich[1] - solve.info["onset_load"]
    assert math.isclose(round(lower, 6), 2.6e-5), lower


def test_the_subcritical_numbers_of_physics_7e():
    """docs/physics.md §7e: the strut's Maxwell load at a = 1, the one-harmonic value, the rod's Maxwell load at
    eps = 0.01 and the ground state's amplitude at phi = 2.5, eps = 0.1, a = 0.5."""
    medium = "u**2/2 - a*u**4/4 + u**6/6"
    for text in ("1.8234360562", "1.8234583", "1.89942 $\\pm 2\\cdot10^{-7}$", "max|u| 0.98900"):
        assert text in PHYSICS, text
    strut = mtlib.maxwell_load(eps=0.0, medium=medium, a=1.0)
    assert round(strut.value, 10) == 1.8234360562 and round(strut.one_harmonic, 7) == 1.8234583
    rod = mtlib.maxwell_load(eps=0.01, medium=medium, a=1.0, tol=1e-6)
    assert round(rod.value, 5) == 1.89942 and rod.error < 2.5e-7
    assert round(mtlib.solve(phi=2.5, eps=0.1, medium=medium, a=0.5, tol=1e-6).amplitude, 5) == 0.98900


def test_the_algebraic_tail_numbers_of_physics_7e():
    """docs/physics.md §7e: the rod the old rule needed at tol 1e-6 (where the adiabatic amplitude falls to tol/10) and
    the rod of the solve at tol 1e-7."""
    from mtlib.methods.adiabatic import adiabatic_state

    assert "5.5·10⁴ at tol $10^{-6}$" in PHYSICS and "rod of 2.6·10³" in PHYSICS
    medium = "u**2/2 + Abs(u)**3/3"
    assert round(adiabatic_state(Params(phi=2.5, eps=0.1, medium=medium)).length_to(1e-7), -3) == 55000
    s = mtlib.solve(phi=2.5, eps=0.1, medium=medium, tol=1e-7)
    assert s.converged and round(s.domain_length, -2) == 2600
