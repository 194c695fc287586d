"""The media gallery through every method: the full numerics checked against an independent solver of the
Euler–Lagrange equation, every reduced method within its reported error or refused with the reason.

The independent solver is scipy's ``solve_bvp`` (4th-order collocation, adaptive mesh) on
u'''' + (P u')' + W'(u) = 0, P = φ − εw, w' = v, v' = −½u'² — another equation form, another discretisation —
on the same finite rod [0, L] (hinged ends, v(L) = 0), started from the newton profile.
"""
import math

import numpy as np
import pytest
import sympy as sp
from euler_lagrange import euler_lagrange

import mtlib
from mtlib.model import Params, parse, u

PHI, EPS, LENGTH = 2.5, 0.1, 150.0
GALLERY = {
    "sextic": ("u**2/2 + u**6/6", {}),
    "quartic + sextic": ("u**2/2 + eta*u**4/4 + u**6/6", {"eta": 0.01}),
    "own parameters": ("u**2/2 + a*u**4/4 + b*u**6/6", {"a": 0.5, "b": 0.2}),
    "|u|^3": ("u**2/2 + Abs(u)**3/3", {}),
    "cosh": ("(cosh(sqrt(6*eta)*u) - 1)/(6*eta)", {"eta": 1.0}),
    "Fung": ("(exp(k*u**2) - 1)/(2*k)", {"k": 0.5}),
}
REDUCED = ("envelope", "asymptotic", "variational")


def _force_law(medium, kw):
    """W'(u) and W(u) as NumPy functions (|u| resolved as SymPy's Abs: sign(u)|u|²)."""
    p = Params(phi=PHI, eps=EPS, medium=medium, **{k: v for k, v in kw.items() if k in ("eta", "us")},
               medium_params={k: v for k, v in kw.items() if k not in ("eta", "us")})
    W = parse(medium).expression.subs(p.medium_type.values(p))
    return sp.lambdify(u, sp.diff(W, u), "numpy"), sp.lambdify(u, W, "numpy")


def _euler_lagrange(medium, kw, newton):
    dW, W = _force_law(medium, kw)
    assert newton.x[-1] == LENGTH
    return euler_lagrange(newton, PHI, EPS, lambda x, uu: dW(uu) + 0 * x, lambda x, uu: W(uu) + 0 * x)


@pytest.fixture(scope="module", params=sorted(GALLERY))
def case(request):
    medium, kw = GALLERY[request.param]
    newton = mtlib.solve(phi=PHI, eps=EPS, medium=medium, tol=1e-7, length=LENGTH, **kw)
    return request.param, medium, kw, newton


@pytest.mark.slow
def test_newton_converges_and_agrees_with_an_independent_euler_lagrange_solve(case):
    name, medium, kw, newton = case
    assert newton.converged, newton.message
    amp, energy = _euler_lagrange(medium, kw, newton)
    # the collocation's own error is ~1e-9 (its tol); its crest and quadrature are exact to round-off
    assert abs(newton.amplitude - amp) <= newton.error_estimate["amplitude"] + 1e-9, (name, newton.amplitude, amp)
    assert abs(newton.energy - energy) <= newton.error_estimate["energy"] + 1e-9, (name, newton.energy, energy)
    # |u|³ has a third derivative that jumps at u = 0: the extrapolation's h⁴ needs a smooth density, so three
    # halvings reach 6e-6 there (measured), 1e-7 for the smooth media. That is the grid part of the estimate; the rest
    # is how the answer depends on the given length (|u|³'s algebraic tail is 1.9 % of the amplitude at L = 150)
    grid_part = newton.error_estimate["amplitude"] - newton.info["levels"]["domain_error"]["amplitude"]
    assert grid_part < (1e-5 if name == "|u|^3" else 1e-6) * newton.amplitude


@pytest.mark.slow
def test_the_max_u_estimate_bounds_where_the_crest_at_the_load_is_coarsely_sampled():
    """At loose tol the estimate's coarsest level has h = 0.4, where the crest next to the load is 3.5 samples from
    it and its height between them is known to ~5e-6: the estimate carries that spread (solve._crest_part). Without
    it, this case's max|u| estimate was 12.6x below the actual error (benchmarks/media_bounds.py). The reference's rod
    is the scene's continued by 0.6 of its length, so the scene's domain error is checked too."""
    medium, kw = GALLERY["Fung"]
    s = mtlib.solve(phi=PHI, eps=EPS, medium=medium, tol=1e-5, **kw)
    dW, W = _force_law(medium, kw)
    amp, energy = euler_lagrange(s, PHI, EPS, lambda x, uu: dW(uu) + 0 * x, lambda x, uu: W(uu) + 0 * x, extend=0.6,
                                 tol=1e-10)
    assert abs(s.amplitude - amp) <= s.error_estimate["amplitude"], (s.amplitude, amp, s.error_estimate["amplitude"])
    assert abs(s.energy - energy) <= s.error_estimate["energy"]


def test_reduced_methods_land_within_their_error_or_refuse_with_the_reason(case):
    name, medium, kw, newton = case
    reference = None
    answered = 0
    for method in REDUCED:
        try:
            s = mtlib.solve(phi=PHI, eps=EPS, medium=medium, method=method, tol=1e-3, **kw)
        except ValueError as exc:
            assert "use method='newton'" in str(exc) or "allowed" in str(exc), (name, method, str(exc))
            continue
        answered += 1
        if reference is None:
            # the semi-infinite rod; tol 1e-4 is far below the reduced methods' estimates (>= 1e-3 relative) and
            # its own estimate is added below
            reference = mtlib.solve(phi=PHI, eps=EPS, medium=medium, tol=1e-4, **kw)
        for f in ("energy", "amplitude", "decay_length"):
            if math.isnan(s.error_estimate[f]):  # a field the method says it cannot bound (a straight-rod answer
                assert s.info.get("state") == "straight"  # has no decay length): NaN, never a small number
                continue
            actual = abs(getattr(s, f) - getattr(reference, f))
            assert actual <= s.error_estimate[f] + reference.error_estimate[f], (name, method, f, actual,
                                                                                   s.error_estimate[f])
    assert answered >= (1 if name != "|u|^3" else 0)


def test_the_amplitude_exponent_of_the_sextic_is_a_quarter():
    """A₀ = ((φ² − 4)/(4K))^{1/(p−2)} for a first term c|u|^p (K = 2cp⟨|sin θ|^p⟩): exponent 1/4 for u⁶/6 (the
    quartic's is 1/2), the law of the local wave — it holds where the buckled zone is long against the load's
    boundary layer, φ − 2 ≫ ε^{2/3} (measured at ε = 0.1 near onset: slope 0.97, the curvature-dominated regime)."""
    loads = np.array([2.1, 2.2, 2.4])
    amps = np.array([mtlib.solve(phi=float(p), eps=1e-3, medium="u**2/2 + u**6/6", tol=1e-4).amplitude
                     for p in loads])
    laws = mtlib.symbolic.averaged.leading_laws(sp.Rational(1, 6), 6)
    assert laws["exponent"] == sp.Rational(1, 4)
    law = sp.lambdify(mtlib.model.phi, laws["amplitude"])(loads)
    slope = np.polyfit(np.log(loads**2 - 4), np.log(amps), 1)[0]
    assert slope == pytest.approx(0.25, abs=0.02)           # measured 0.263 (0.253 at ε = 1e-4)
    assert np.all(np.abs(amps / law - 1) < 0.04)            # measured 1.8–3.6 % below the law


@pytest.mark.parametrize("name", ["sextic", "|u|^3", "cosh", "Fung"])
def test_the_averaged_nonlinearity_matches_a_direct_average_of_the_medium(name):
    """N(A) = <W(A sin θ)> − A²/4 (closed form, or the quadrature kernel) against a 20000-point average over a period."""
    from mtlib.symbolic.averaged import averaged_kernel

    medium, kw = GALLERY[name]
    p = Params(phi=PHI, eps=EPS, medium=medium, **{k: v for k, v in kw.items() if k in ("eta", "us")},
               medium_params={k: v for k, v in kw.items() if k not in ("eta", "us")})
    N, dN, _ = averaged_kernel(p.medium_type.expression, p.medium_type.values(p))
    _, W = _force_law(medium, kw)
    theta = np.linspace(0.0, 2 * math.pi, 20001)[:-1]
    for a in (0.1, 0.7, 1.3):
        direct = np.mean(W(a * np.sin(theta))) - a**2 / 4
        # abs: Fung's closed form exp(kA²/2)I0(kA²/2)/(2k) − 1/(2k) − A²/4 subtracts terms of order one, so its
        # absolute accuracy is a few ulps of 1 (1.5e-16 at A = 0.1, relative 3e-11: 1e-16 failed on round-off)
        assert float(N(a)) == pytest.approx(direct, rel=1e-12, abs=1e-15)
        slope = (np.mean(W((a + 1e-5) * np.sin(theta))) - np.mean(W((a - 1e-5) * np.sin(theta)))) / 2e-5 - a / 2
        assert float(dN(a)) == pytest.approx(slope, rel=1e-7)
