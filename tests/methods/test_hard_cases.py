"""Hard cases of the full numerics: each converges (residual and stability reported) or refuses clearly.

Costs are recorded in benchmarks/RESULTS.md (Full numerics, "Hard cases"); ε = 1e-5 (≈ 17 s) is
too slow for a test and is only measured there.
"""
import math

import numpy as np
import pytest

import mtlib
from mtlib.methods.full.scene import adiabatic_profile
from mtlib.methods.full.solve import solve_full
from mtlib.model import Params


def _sound(s):
    """The things every answer must satisfy: finite fields, a reported residual and stability."""
    assert np.all(np.isfinite(s.u)) and np.all(np.isfinite(s.v)) and math.isfinite(s.energy)
    if s.info["state"] == "buckled":
        assert s.info["gradient_norm"] <= 1e-7
        assert s.info["lambda_min"] > 0 and s.info["lambda_min_rayleigh"] > 0
        assert s.info["far_end_ratio"] <= 1e-3
        assert s.error_estimate["amplitude"] <= 1e-3 * s.amplitude


@pytest.fixture(scope="module")
def onset():
    return solve_full(Params(phi=1.5, eps=0.01, eta=1.0), tol=1e-3).info["onset_load"]


@pytest.fixture(scope="module")
def near_onset(onset):
    return {d: solve_full(Params(phi=onset + d, eps=0.01, eta=1.0), tol=1e-4) for d in (1e-2, 1e-3, 1e-4)}


def test_just_above_onset_converges_and_the_domain_follows(near_onset):
    for d, s in near_onset.items():
        assert s.converged, (d, s.message)
        assert s.info["state"] == "buckled"
        _sound(s)
    lam = [near_onset[d].decay_length for d in (1e-2, 1e-3, 1e-4)]
    L = [near_onset[d].domain_length for d in (1e-2, 1e-3, 1e-4)]
    # the decay length diverges as φ → onset⁺ and the scene follows it: the domain is sized from the
    # distance to the onset (choose_scene) and grown if still loud, so the far end is quiet: the fields change by
    # about the square of its relative amplitude, and the doubled rod's change (the domain error) is below tol
    assert lam[0] < lam[1] < lam[2] and L[0] < L[1] < L[2]
    for s in near_onset.values():
        assert s.info["far_end_ratio"] ** 2 <= 1e-4
        domain = s.info["levels"]["domain_error"]
        assert all(domain[k] <= 1e-4 * abs(getattr(s, k)) for k in ("energy", "amplitude", "decay_length"))


@pytest.mark.parametrize("phi, eps", [(2.01, 0.1), (2.003, 0.01)])
def test_near_onset_at_loose_tol_the_scene_reaches_far_enough_past_the_fit_window(phi, eps):
    """Near the onset the envelope is flat at the load and the fit window ends later in decay lengths (4.5Λ at
    φ = 2.01, ε = 0.1): the scene's rod at tol 0.1 ended 0.5Λ beyond it, the decay length's domain part exceeded tol
    and the solve lengthened the rod by half. The scene now weighs the longer reach law by the onset's share of Λ."""
    s = solve_full(Params(phi=phi, eps=eps, eta=1.0), tol=0.1)
    assert s.converged and s.info["levels"]["refinements"] == 0, s.message
    assert s.error_estimate["decay_length"] <= 0.1 * s.decay_length
    assert s.domain_length - s.info["fit_window"][1] >= 0.8 * s.info["scene"]["expected_decay_length"]


def test_near_onset_the_amplitude_vanishes_faster_than_the_square_root_law(near_onset):
    # (φ − φc)^½ is the asymptotics for φ − 2 ≫ 4/Λ²; between the true onset (≈ 2) and φc = 2 + 4/Λ²
    # the amplitude vanishes faster (measured exponent ≈ 0.8–0.9) while Λ grows
    a = {d: s.amplitude for d, s in near_onset.items()}
    assert math.log10(a[1e-2] / a[1e-3]) > 0.6 and math.log10(a[1e-3] / a[1e-4]) > 0.6


# formerly a silent wrong answer: a scene sized from √(12η/ε) alone was too short near the onset,
# and the answer then depended on the path of domain doublings
def test_near_onset_answer_does_not_depend_on_tol(onset, near_onset):
    loose = solve_full(Params(phi=onset + 1e-4, eps=0.01, eta=1.0), tol=1e-3)
    if loose.converged:
        assert abs(loose.amplitude - near_onset[1e-4].amplitude) <= 1e-2 * near_onset[1e-4].amplitude


def test_a_domain_beyond_the_cap_is_refused_clearly(onset):
    s = solve_full(Params(phi=onset + 1e-4, eps=0.01, eta=1.0), tol=1e-3, max_length=1000.0, refine=False)
    assert not s.converged
    assert "far end not quiet" in s.message and "max_length reached" in s.message
    assert np.all(np.isfinite(s.u))


def test_just_below_onset_is_the_straight_rod(onset):
    below = solve_full(Params(phi=onset - 1e-4, eps=0.01, eta=1.0), tol=1e-3)
    assert below.converged and below.info["state"] == "straight" and below.amplitude == 0.0
    # between the discrete onset and the asymptotic φc the rod is buckled (the asymptotic ψ is NaN there)
    between = solve_full(Params(phi=onset + 1e-3, eps=0.01, eta=1.0), tol=1e-3)
    assert onset + 1e-3 < between.info["phi_c_asymptotic"]
    assert between.info["state"] == "buckled" and between.amplitude > 0


@pytest.fixture(scope="module")
def weak():
    return mtlib.solve(phi=2.5, eps=1e-4, eta=1.0, tol=1e-4)


def test_weak_coupling_converges(weak):
    assert weak.converged, weak.message
    _sound(weak)
    # the decay length is long (the asymptotic √(12η/ε) = 346) and the domain several of them
    assert 300 < weak.decay_length < 400 and weak.domain_length > 8 * weak.decay_length
    assert weak.wall_time_s < 20


def test_weak_coupling_obeys_the_exact_scaling_symmetry(weak):
    # u → u/√η maps (ε, η) to (ε/η, 1) and E to E/η exactly, on the same scene: η = 100, ε = 0.01
    strong = mtlib.solve(phi=2.5, eps=0.01, eta=100.0, tol=1e-4)
    assert strong.converged and strong.grid_points == weak.grid_points
    assert abs(strong.amplitude * 10 - weak.amplitude) <= 1e-6 * weak.amplitude
    assert abs(strong.energy * 100 - weak.energy) <= 1e-6 * abs(weak.energy)
    assert abs(strong.decay_length - weak.decay_length) <= 1e-6 * weak.decay_length


@pytest.mark.parametrize("eta", [100.0, 1000.0])
def test_strong_nonlinearity(eta):
    s = mtlib.solve(phi=2.5, eps=0.1, eta=eta, tol=1e-4)
    assert s.converged, s.message
    _sound(s)
    # the amplitude ∝ η^−½ at fixed ε/η; here ε/η changes, so compare ψ√η with the variational state
    var = mtlib.solve(phi=2.5, eps=0.1, eta=eta, method="variational")
    assert abs(s.envelope_prefactor - var.info["psi"]) < 0.1 * var.info["psi"]


def test_far_above_threshold():
    s = mtlib.solve(phi=10.0, eps=0.01, eta=1.0, tol=1e-4)
    assert s.converged, s.message
    _sound(s)
    # the local wavenumber at the load is √(φ/2), far from the threshold's q = 1
    x = s.x[s.x < 5]
    u = s.u[s.x < 5]
    crossings = x[:-1][np.sign(u[:-1]) != np.sign(u[1:])]
    q_load = math.pi / np.mean(np.diff(crossings))
    assert abs(q_load - math.sqrt(10 / 2)) < 0.15 * math.sqrt(5)
    # the amplitude stays below the adiabatic (boundary-layer free) bound A(0)
    a0 = adiabatic_profile(np.array([0.0]), 10.0, 0.01, 1.0)["A"][0]
    assert 0.7 * a0 < s.amplitude < a0


def test_strain_stiffening_and_geometric_at_large_amplitude():
    stiff = mtlib.solve(phi=3.5, eps=0.01, medium="stiffening", us=1.4, tol=1e-4)
    assert stiff.converged and stiff.amplitude < 1.4
    _sound(stiff)
    geo = mtlib.solve(phi=4.0, eps=0.01, eta=1.0, geometric=True, tol=1e-4)
    assert geo.converged and geo.amplitude > 1.0
    _sound(geo)
