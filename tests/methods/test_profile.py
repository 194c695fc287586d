"""A medium that varies along the rod (``profile={"eta": "expression in x"}``, full numerics): a constant profile is
the uniform medium to the last digit; a stiff layer at the load (a cortex) agrees with an independent solve_bvp of
its Euler–Lagrange equation within the error estimate; bad profiles and reduced methods are refused with the reason.
"""
import numpy as np
import pytest

from euler_lagrange import euler_lagrange

import mtlib

PHI, EPS = 2.5, 0.1
CORTEX = "1 + 9*exp(-x/5)"


def _eta(x):
    return 1 + 9 * np.exp(-x / 5)


def test_a_constant_profile_is_the_uniform_medium_exactly():
    a = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, tol=1e-4)
    b = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, tol=1e-4, profile={"eta": "1"})
    assert b.energy == a.energy and np.array_equal(a.u, b.u) and b.info["profile"] == {"eta": "1"}


@pytest.fixture(scope="module")
def cortex():
    return mtlib.solve(phi=PHI, eps=EPS, eta=1.0, tol=1e-7, profile={"eta": CORTEX})


def test_a_cortex_agrees_with_an_independent_euler_lagrange_solve(cortex):
    s = cortex
    assert s.converged, s.message

    amp, energy = euler_lagrange(s, PHI, EPS, lambda x, u: u + _eta(x) * u**3,
                                 lambda x, u: 0.5 * u**2 + 0.25 * _eta(x) * u**4)
    assert abs(amp - s.amplitude) <= s.error_estimate["amplitude"] + 1e-9
    assert abs(energy - s.energy) <= s.error_estimate["energy"] + 1e-9
    assert s.error_estimate["amplitude"] < 1e-6 * s.amplitude


def test_a_stiff_layer_at_the_load_holds_the_rod_down(cortex):
    uniform = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, tol=1e-4)
    stiff = mtlib.solve(phi=PHI, eps=EPS, eta=10.0, tol=1e-4)
    # between the uniform media it interpolates: near the load it is held down like the η = 10 medium
    assert stiff.amplitude < cortex.amplitude < uniform.amplitude


@pytest.mark.parametrize("profile, match", [
    ({"eta": "u"}, "in x alone"),
    ({"phi": "1"}, "only the medium's parameters"),
    ({"eta": "-1 + 0*x"}, "eta"),
    ({"eta": "1/x"}, "not finite"),
    ({"eta": "__import__('os')"}, "is unknown"),
    ("eta=1", "must be a dict"),
])
def test_bad_profiles_are_refused_with_the_reason(profile, match):
    with pytest.raises(ValueError, match=match):
        mtlib.solve(phi=PHI, eps=EPS, eta=1.0, profile=profile)


def test_the_reduced_methods_refuse_a_profile_and_say_which_do_not():
    for method in ("variational", "asymptotic"):  # the envelope model takes a profile of eta (below)
        with pytest.raises(ValueError, match="uniform medium; this scene has a medium varying along the rod.*use "
                                             "method newton, cg, lbfgs, envelope"):
            mtlib.solve(phi=PHI, eps=EPS, eta=1.0, method=method, profile={"eta": CORTEX})


@pytest.mark.parametrize("ell", [5.0, 40.0])
def test_the_envelope_model_takes_a_profile_of_eta_and_its_estimate_bounds_the_full_numerics(ell):
    prof = {"eta": f"1 + 9*exp(-x/{ell})"}
    e = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, method="envelope", tol=1e-4, profile=prof)
    n = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, tol=1e-6, profile=prof)
    assert e.solved and e.info["state"] == "buckled"
    for field in ("amplitude", "energy"):
        assert abs(getattr(e, field) - getattr(n, field)) <= e.error_estimate[field]
    uniform = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, method="envelope", tol=1e-4)
    same = mtlib.solve(phi=PHI, eps=EPS, eta=1.0, method="envelope", tol=1e-4, profile={"eta": "1"})
    assert same.energy == uniform.energy and same.amplitude == uniform.amplitude


@pytest.mark.parametrize("kw, match", [
    (dict(profile={"eta": "1 + 9*exp(-x/1)"}), "faster than the envelope model"),
    (dict(profile={"us": "1"}), "eta only"),
    (dict(profile={"eta": "2"}, geometric=True), "quartic medium's eta only"),
    (dict(profile={"eta": "2"}, length=60.0, far_end="clamped"), "clamped"),
])
def test_the_envelope_model_refuses_what_its_reduction_does_not_hold(kw, match):
    with pytest.raises(ValueError, match=match):
        mtlib.solve(phi=PHI, eps=EPS, eta=1.0, method="envelope", **kw)
