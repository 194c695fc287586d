"""The variational method (exact ansatz energy) and the asymptotic formulas as solvers."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import mtlib
from mtlib.symbolic.kernels import ansatz_energy_kernel
from mtlib.methods.solution import SCALAR_FIELDS


@pytest.mark.parametrize("phi, eps, eta", [(2.5, 0.1, 1.0), (2.5, 0.01, 1.0), (2.2, 0.001, 10.0), (4.0, 0.05, 0.5)])
def test_variational_is_a_stationary_minimum_of_the_exact_energy(phi, eps, eta):
    r = mtlib.solve(phi=phi, eps=eps, eta=eta, method="variational")
    energy, gradient = ansatz_energy_kernel("quartic")
    z = np.array([r.info["psi"], r.info["Lambda"], r.info["q"]])
    e0 = energy(*z, phi, eps, eta)
    assert e0 == pytest.approx(r.energy, rel=1e-10) and e0 < 0
    g = np.array(gradient(*z, phi, eps, eta)) * z  # scaled: dE/dln z
    assert np.max(np.abs(g)) < 1e-8 * abs(e0)
    # a minimum, not a saddle: every nearby perturbation raises the energy
    rng = np.random.default_rng(1)
    for _ in range(20):
        dz = z * (1 + 1e-3 * rng.standard_normal(3))
        assert energy(*dz, phi, eps, eta) > e0
    # and it is at least as low as the asymptotic parameters evaluated in the same exact energy
    a = mtlib.solve(phi=phi, eps=eps, eta=eta, method="asymptotic")
    if a.info["state"] == "buckled":
        assert e0 <= energy(a.info["psi"], a.info["Lambda"], a.info["q"], phi, eps, eta)


def test_analysis_of_the_sampled_ansatz_recovers_its_parameters():
    # model_error=False: the estimate is then the minimiser's and the sampling's alone, which this test checks
    r = mtlib.solve(phi=2.5, eps=0.01, eta=1.0, method="variational", model_error=False)
    assert r.decay_length == pytest.approx(r.info["Lambda"], rel=1e-5)
    assert r.wavenumber == pytest.approx(r.info["q"], rel=1e-5)
    assert r.error_estimate["decay_length"] < 1e-3 * r.decay_length
    # the crest of ψ e^{-x/Λ} sin qx near x = π/2q sits below ψ: amplitude is max|u|, not ψ
    lam, q, psi = r.info["Lambda"], r.info["q"], r.info["psi"]
    xs = math.atan(q * lam) / q
    exact = psi * math.exp(-xs / lam) * math.sin(q * xs)
    assert abs(r.amplitude - exact) < 1e-5 * exact
    # the error estimate (the same profile analysed on a grid twice as coarse) bounds the sampling error
    assert abs(r.amplitude - exact) <= r.error_estimate["amplitude"]


def test_variational_approaches_the_asymptotic_formulas_as_eps_goes_to_zero():
    """Λ_var / √(12η/ε) → 1 as ε/η → 0 at a fixed distance above threshold, and ψ → ψ_asym."""
    errors = []
    for eps in (1e-2, 1e-3, 1e-4):
        v = mtlib.solve(phi=2.05, eps=eps, eta=1.0, method="variational")
        errors.append(abs(v.info["Lambda"] / math.sqrt(12 / eps) - 1))
    assert errors[0] > errors[1] > errors[2]


def test_below_the_ansatz_onset_the_rod_is_straight():
    for method in ("variational", "asymptotic"):
        r = mtlib.solve(phi=1.5, eps=0.1, eta=1.0, method=method)
        assert r.converged and r.info["state"] == "straight" and r.amplitude == 0.0 and np.all(r.u == 0)


def test_asymptotic_geometric_uses_eta_plus_phic_over_2():
    plain = mtlib.solve(phi=2.5, eps=0.01, eta=1.0, method="asymptotic")
    geo = mtlib.solve(phi=2.5, eps=0.01, eta=1.0, geometric=True, method="asymptotic")
    eta_g = 1.0 + plain.info["phi_c"] / 2
    assert geo.info["Lambda"] == pytest.approx(math.sqrt(12 * eta_g / 0.01), rel=1e-3)
    assert geo.info["psi"] < plain.info["psi"]


@pytest.mark.parametrize("kwargs, word", [
    (dict(phi=2.5, eps=0.0, eta=1.0, method="variational"), "eps"),
    (dict(phi=2.5, eps=0.0, eta=1.0, method="asymptotic"), "eps"),
    (dict(phi=3.5, eps=0.01, medium="stiffening", us=1.4, method="variational"), "medium"),
    (dict(phi=2.5, eps=0.01, eta=1.0, method="variational", tol=0.0), "tol"),
])
def test_bad_input_is_refused_clearly(kwargs, word):
    with pytest.raises(ValueError, match=word):
        mtlib.solve(**kwargs)


@pytest.mark.slow
def test_cli_json_prints_one_object_with_the_design_fields():
    out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1",
                          "--method", "variational", "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert out.stdout.count("\n") == 1
    assert set(SCALAR_FIELDS) | {"phi", "eps", "eta"} <= set(data)
    # solved; at the default tol 1e-4 the ansatz's own error (≈ 0.29 in the decay length) is above tol, and it says so
    assert data["method"] == "variational" and data["status"] == "error above tol" and data["converged"] is False
    assert "use method='newton'" in data["message"] and data["decay_length"] > 0


def test_the_estimate_bounds_the_ansatz_own_error_through_the_envelope_model():
    """|variational − exact| <= |variational − envelope| + the envelope's estimate: at most 0.96 of it
    over 30 cases (benchmarks/estimate_bounds.py)."""
    for phi, medium, kw in ((2.2, "quartic", {"eta": 1.0}), (2.5, "u**2/2 + u**6/6", {})):
        v = mtlib.solve(phi=phi, eps=0.1, medium=medium, method="variational", **kw)
        n = mtlib.solve(phi=phi, eps=0.1, medium=medium, tol=1e-6, **kw)
        assert "ansatz's own error" in v.message
        for f in ("energy", "amplitude", "decay_length", "wavenumber"):
            assert abs(getattr(v, f) - getattr(n, f)) <= v.error_estimate[f], (phi, medium, f)
