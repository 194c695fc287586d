"""Media as plug-ins: kernels from each medium's expression, the stiffening medium's strain limit,
softening media refused, and a user-defined medium through every method."""
import json
import math

import numpy as np
import pytest
import sympy as sp

import mtlib
from mtlib import symbolic
from mtlib import model as M
from mtlib.model import Params
from mtlib.methods.full.discretisation import Discretisation, build_kernels
from mtlib.methods.full.minimise import newton_minimise

USER = "u**2/2 + eta*u**4/4 + u**6/6"

#: every built-in medium, a user expression, and the geometric shortening: (params, amplitude of the test profile)
KERNEL_CASES = {
    "quartic": (Params(phi=2.5, eps=0.1, eta=1.0), 0.8),
    "stiffening": (Params(phi=2.5, eps=0.1, medium="stiffening", us=1.4), 1.2),  # max|u| = 1.2 < us: steep W
    "exponential": (Params(phi=2.5, eps=0.1, medium="exponential", eta=1.0), 0.8),
    "softening": (Params(phi=2.5, eps=0.1, medium="softening", us=1.0), 0.8),
    "user": (Params(phi=2.5, eps=0.1, eta=1.0, medium=USER), 0.8),
    "geometric": (Params(phi=2.5, eps=0.1, eta=1.0, geometric=True), 0.8),
}


@pytest.mark.parametrize("name", sorted(KERNEL_CASES))
def test_gradient_and_hessian_match_finite_differences(name):
    params, amp = KERNEL_CASES[name]
    d = Discretisation(params, length=30.0, intervals=300)
    y = d.initial_guess(amplitude=amp, decay_length=10.0)
    assert np.max(np.abs(d.full_u(y))) <= amp
    rng = np.random.default_rng(7)
    E, g = d.energy_and_gradient(y)
    for _ in range(3):
        s = rng.standard_normal(y.size) * 1e-2
        # central differences: truncation O(t²), round-off ~1e-16 E / t; t = 1e-4 keeps both < 1e-7 relative
        t = 1e-4
        fd = (d.energy(y + t * s) - d.energy(y - t * s)) / (2 * t)
        assert fd == pytest.approx(float(g @ s), rel=1e-6, abs=1e-10)
        fd_h = (d.gradient(y + t * s) - d.gradient(y - t * s)) / (2 * t)
        hs = d.hessp(y, s)
        assert np.max(np.abs(fd_h - hs)) <= 1e-6 * np.max(np.abs(hs))


@pytest.mark.parametrize("name", ["stiffening", "exponential", "softening", "user"])
def test_kernel_density_is_the_medium_expression(name):
    params, amp = KERNEL_CASES[name]
    k = build_kernels(params)
    uu = np.linspace(-amp, amp, 7)
    W = sp.lambdify(M.u, M.parse_medium(params.medium).subs(params.substitutions()), "numpy")
    # the local density at u' = u'' = 0 is the medium alone (the bending term vanishes)
    assert np.allclose(k.local(uu, 0 * uu, 0 * uu)[0], W(uu), rtol=1e-13, atol=1e-15)
    if name == "stiffening":  # and it is the rational form ½u²/(1 − u²/us²) inside the strain limit
        assert np.allclose(W(uu), 0.5 * uu**2 / (1 - uu**2 / 1.4**2), rtol=1e-12)


def test_effective_eta_of_the_builtin_and_user_media():
    assert Params(phi=3, eps=0.01, medium="stiffening", us=1.4).eta_effective == pytest.approx(2 / 1.4**2, rel=1e-14)
    assert Params(phi=3, eps=0.01, medium="exponential", eta=2.5).eta_effective == pytest.approx(2.5, rel=1e-14)
    assert Params(phi=3, eps=0.01, medium="softening", us=2.0).eta_effective == pytest.approx(-0.25, rel=1e-14)
    assert sp.simplify(symbolic.effective_eta(USER) - M.eta) == 0


def _strain_limit(p):
    return p.medium_type.strain_limit(p)


def test_strain_limit():
    assert _strain_limit(Params(phi=3, eps=0.01, medium="stiffening", us=1.4)) == 1.4
    rational = Params(phi=3, eps=0.01, medium="u**2/(2*(1 - u**2/us**2))", us=0.8)
    assert _strain_limit(rational) == pytest.approx(0.8)
    for p in (Params(phi=3, eps=0.01, eta=1.0), Params(phi=3, eps=0.01, medium="exponential", eta=1.0),
              Params(phi=3, eps=0.01, medium="softening", us=1.0)):
        assert _strain_limit(p) is None


# ------------------------------------------------------------------ strain stiffening near us
US = 1.4


@pytest.mark.parametrize("phi", [3.5, 8.0, 12.0])
def test_stiffening_states_stay_inside_the_strain_limit(phi):
    s = mtlib.solve(phi=phi, eps=0.01, medium="stiffening", us=US, tol=1e-3)
    assert s.converged, s.message
    assert np.all(np.isfinite(s.u)) and np.all(np.isfinite(s.v))
    assert np.max(np.abs(s.u)) < US
    assert s.info["lambda_min"] > 0  # a stable state, not a saddle between the two sides


def test_stiffening_amplitude_approaches_us_from_below():
    amps = [mtlib.solve(phi=phi, eps=0.01, medium="stiffening", us=US, tol=1e-3).amplitude for phi in (3.5, 6.0, 10.0)]
    assert amps[0] < amps[1] < amps[2] < US
    # stiffening saturates: the gap to us shrinks faster than the load's growth would give a quartic medium
    assert (US - amps[2]) < 0.5 * (US - amps[0])


# formerly a solver gap (a Newton step across |u| = us looked like a descent): the discrete energy is
# now +∞ at and beyond the strain limit
@pytest.mark.parametrize("phi", [8.0, 20.0])
def test_plain_solve_keeps_stiffening_inside(phi):
    s = mtlib.solve(phi=phi, eps=0.01, medium="stiffening", us=US, tol=1e-3)
    assert s.converged and np.max(np.abs(s.u)) < US and np.all(np.isfinite(s.u))


def test_stiffening_at_a_high_load_stays_inside():
    # φ = 20 pushes max|u| to 0.97 us: the energy's barrier at us keeps every iterate inside
    s = mtlib.solve(phi=20.0, eps=0.01, medium="stiffening", us=US, tol=1e-3)
    assert s.converged and np.all(np.isfinite(s.u)) and 0.95 * US < np.max(np.abs(s.u)) < US


def test_asymptotic_amplitude_beyond_the_strain_limit_is_refused():
    # ψ = √(4(φ−φc)/(3η_eff)) = 2.8 > us at φ = 8: the small-u expansion has no business there
    with pytest.raises(mtlib.StrainLimitError, match="not carried inside"):
        mtlib.solve(phi=8.0, eps=0.01, medium="stiffening", us=US, method="asymptotic")
    ok = mtlib.solve(phi=2.5, eps=0.01, medium="stiffening", us=US, method="asymptotic")
    assert ok.amplitude < US


# ------------------------------------------------------------------ softening
def test_softening_medium_is_refused_with_the_reason():
    p = Params(phi=2.5, eps=0.01, medium="softening", us=1.0)
    assert mtlib.describe(p)["kind"] == "softening" and mtlib.describe(p)["methods"] == []
    with pytest.raises(ValueError, match="softens.*subcritical"):
        mtlib.solve(phi=2.5, eps=0.01, medium="softening", us=1.0)
    with pytest.raises(ValueError):  # the plain solver refuses too (its scene needs eta_eff > 0)
        mtlib.solve(phi=2.5, eps=0.01, medium="softening", us=1.0)


def test_softening_has_only_large_amplitude_states_even_below_onset():
    # what the refusal protects against: below the linear onset (φ = 1.9 < 2) the discretised energy
    # of the softening medium has a stable buckled state of amplitude ≫ us, with slopes ≫ 1
    d = Discretisation(Params(phi=1.9, eps=0.01, medium="softening", us=1.0), length=100.0, intervals=1000)
    r = newton_minimise(d, d.initial_guess(0.5, 30.0), maxiter=200)
    u = d.full_u(r.y)
    assert r.converged and r.energy < 0 and np.max(np.abs(u)) > 10
    assert np.max(np.abs(np.diff(u) / d.h)) > 1  # the small-slope model does not hold there


def test_geometric_correction_can_rescue_a_weakly_softening_medium():
    # η_eff = −1/us² = −0.25; with the geometric shortening η_eff + φc/2 ≈ 0.75 > 0
    p = Params(phi=2.5, eps=0.01, medium="softening", us=2.0, geometric=True)
    assert mtlib.describe(p)["eta_asymptotic"] > 0
    assert "newton" in mtlib.describe(p)["methods"]


# ------------------------------------------------------------------ exponential stiffening
def test_exponential_medium_matches_quartic_near_threshold_and_is_stiffer_above():
    near = [mtlib.solve(phi=2.1, eps=0.1, medium=m, eta=1.0, tol=1e-3) for m in ("exponential", "quartic")]
    far = [mtlib.solve(phi=3.0, eps=0.1, medium=m, eta=1.0, tol=1e-3) for m in ("exponential", "quartic")]
    rel_near = abs(near[0].amplitude / near[1].amplitude - 1)
    rel_far = abs(far[0].amplitude / far[1].amplitude - 1)
    assert far[0].amplitude < far[1].amplitude   # the u⁶ and higher terms of cosh stiffen further
    assert rel_near < 0.2 * rel_far               # the difference is higher order in the amplitude


# ------------------------------------------------------------------ a user-defined medium through every method
#: a short rod and a fixed grid keep the slow baselines (cg, lbfgs) to seconds; every method sees the same grid
SHORT = dict(length=60.0, spacing=0.1)


@pytest.fixture(scope="module")
def user_newton():
    return mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, tol=1e-3)


def test_user_medium_newton(user_newton):
    quartic = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-3)
    assert user_newton.converged, user_newton.message
    assert user_newton.amplitude < quartic.amplitude  # the extra u⁶/6 stiffens
    assert user_newton.summary()["medium"] == USER


@pytest.mark.parametrize("method", ["cg", "lbfgs"])
@pytest.mark.slow
def test_user_medium_baseline_minimisers_agree_with_newton(method):
    n = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, tol=1e-3, refine=False, **SHORT)
    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, method=method, tol=1e-3, refine=False,
                    initial=(n.x, n.u), warm_only=True, gtol=1e-4, **SHORT)
    assert s.info["state"] == "buckled" and np.all(np.isfinite(s.u))
    # the same discrete energy minimised to a continuum gradient norm of 1e-4 (λ_min ~ 0.1): the state
    # agrees to ~1e-4 relative, the energy (stationary, so quadratic in the error) to ~1e-6
    assert s.amplitude == pytest.approx(n.amplitude, rel=1e-4)
    assert s.energy == pytest.approx(n.energy, rel=1e-6)


def test_user_medium_variational(user_newton):
    # any polynomial: the ansatz energy is a closed-form polynomial in ψ, minimised over (ψ, Λ, q)
    v = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, method="variational")
    for f in ("energy", "amplitude", "decay_length"):
        assert abs(getattr(v, f) - getattr(user_newton, f)) <= v.error_estimate[f] + user_newton.error_estimate[f]
    with pytest.raises(ValueError, match="polynomial medium"):
        mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium="exponential", method="variational")
    # a degree-4 user expression is the quartic model, written out: identical variational result
    a = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium="u**2/2 + eta*u**4/4", method="variational")
    b = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="variational")
    assert a.amplitude == pytest.approx(b.amplitude, rel=1e-10)


def test_user_medium_asymptotic_and_envelope_see_eta_effective(user_newton):
    a = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, method="asymptotic")
    q = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="asymptotic")
    assert a.info["eta_used"] == 1.0 and a.amplitude == pytest.approx(q.amplitude, rel=1e-12)
    d = mtlib.describe(Params(phi=2.5, eps=0.1, eta=1.0, medium=USER))
    assert d["Lambda"] == pytest.approx(math.sqrt(12 / 0.1), rel=1e-12)
    assert d["methods"] == ["newton", "cg", "lbfgs", "variational", "asymptotic", "envelope"]
    e = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, medium=USER, method="envelope", tol=1e-3)
    assert e.solved and "exact averaged nonlinearity" in e.message
    assert e.decay_length == pytest.approx(user_newton.decay_length, rel=0.05)


def test_user_medium_from_the_command_line(user_newton, capsys):
    from mtlib.interfaces.cli import main

    assert main(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--medium", USER, "--tol", "1e-3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["medium"] == USER and out["converged"]
    assert out["amplitude"] == pytest.approx(user_newton.amplitude, rel=1e-12)


def test_bad_user_medium_is_a_one_line_error(capsys):
    from mtlib.interfaces.cli import main

    assert main(["solve", "--phi", "2.5", "--eps", "0.1", "--medium", "u**2 + u**4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "W''(0)=1" in err
