"""The SymPy derivation engine: closed forms against quadrature, asymptotics as exact identities."""
import random

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from mtlib import cache, model, symbolic as S
from mtlib.symbolic import kernels
from mtlib.model import eps, eta, phi, u, u_x, u_xx, us, v, x

RNG = random.Random(20240601)
#: random (ψ, Λ, q) away from special values, moderate Λ so the quadrature is cheap and sharp
POINTS = [(RNG.uniform(0.3, 1.5), RNG.uniform(1.3, 4.0), RNG.uniform(0.6, 1.4)) for _ in range(2)]


def _quad_density(density, point, params):
    """∫_0^∞ density(u, u', u'') dx of the ansatz by mpmath quadrature (split at half periods)."""
    ps, lam, qq = point
    ux = S.ansatz()
    local = sp.sympify(density).subs({u_xx: sp.diff(ux, x, 2), u_x: sp.diff(ux, x), u: ux})
    f = sp.lambdify(x, local.subs({S.psi: ps, S.Lambda: lam, S.q: qq, **params}), "mpmath")
    xmax = 45 * lam  # e^{-2 xmax/Λ} ~ 1e-39: far below the 1e-12 target
    nodes = mp.linspace(0, xmax, int(xmax * qq / mp.pi * 2) + 2)
    return mp.quad(f, nodes)


def _closed(expr, point, params):
    ps, lam, qq = point
    return mp.mpf(sp.N(expr.subs({S.psi: ps, S.Lambda: lam, S.q: qq, **params}), 25))


@pytest.fixture(autouse=True, scope="module")
def _precision():
    with mp.workdps(20):
        yield


LOCAL_TERMS = {
    "bending": model.BENDING, "foundation": model.FOUNDATION, "nonlinearity": model.NONLINEARITY,
    "sextic": u**6 / 6, "mixed": u**2 * u_x**2 * u_xx, "slope4": u_x**4 / 8,
}


@pytest.mark.parametrize("name", sorted(LOCAL_TERMS))
@pytest.mark.parametrize("point", POINTS)
def test_local_closed_forms_match_quadrature(name, point):
    params = {eta: sp.Rational(7, 5)}
    closed = _closed(S.ansatz_integral(LOCAL_TERMS[name]), point, params)
    numeric = _quad_density(LOCAL_TERMS[name], point, params)
    assert abs(closed / numeric - 1) < 1e-12


@pytest.mark.parametrize("geometric", [False, True])
@pytest.mark.parametrize("point", POINTS[:1])
@pytest.mark.slow
def test_nested_shortening_and_coupling_match_quadrature(point, geometric):
    g = S.shortening_expansion(4) if geometric else model.SHORTENING
    profile = S.ansatz_shortening_profile(g)
    ps, lam, qq = point
    pt = {S.psi: ps, S.Lambda: lam, S.q: qq}
    # v(x) = ∫_x^∞ g(u') dy: the closed profile against direct quadrature at a few x
    for x0 in (0.0, 0.37 * lam, 1.9 * lam):
        tail = _quad_density(g, point, {}) if x0 == 0 else None
        if tail is None:
            gx = sp.lambdify(x, g.subs(u_x, sp.diff(S.ansatz(), x)).subs(pt), "mpmath")
            tail = mp.quad(gx, mp.linspace(x0, 45 * lam, 60))
        assert abs(mp.mpf(sp.N(profile.subs(pt).subs(x, x0), 30)) / tail - 1) < 1e-12
    # the nested (ε/2)∫v²: the closed form against quadrature of the (checked) profile squared
    vfun = sp.lambdify(x, (eps * profile**2 / 2).subs(pt).subs(eps, 1), "mpmath")
    numeric = mp.quad(vfun, mp.linspace(0, 45 * lam, int(90 * lam * qq / mp.pi) + 2))
    closed = S.ansatz_integral(model.COUPLING, g).subs(eps, 1)
    assert abs(_closed(closed, point, {}) / numeric - 1) < 1e-12


def test_work_term_is_minus_phi_v0():
    closed = S.energy_terms()["work"]
    assert sp.simplify(closed - model.WORK_COEFFICIENT * S.ansatz_boundary_value(v)) == 0
    assert sp.simplify(closed + phi * S.Lambda * S.psi**2 * S.q**2 / 8) == 0


def test_non_polynomial_and_divergent_densities_raise_clear_errors():
    with pytest.raises(ValueError, match="not a polynomial"):
        S.ansatz_integral(sp.sqrt(1 + u**2))
    with pytest.raises(ValueError, match="no closed form"):
        S.exact_energy("stiffening")
    with pytest.raises(ValueError, match="constant part"):
        S.ansatz_integral(u**2 + 1)
    with pytest.raises(ValueError, match="must be a function of u"):
        S.ansatz_integral(x * u**2)


def test_user_polynomial_medium_flows_through():
    E6 = S.exact_energy("u**2/2 + eta*u**4/4 + u**6/6")
    E4 = S.exact_energy()
    assert sp.simplify(E6 - E4 - S.ansatz_integral(u**6 / 6)) == 0
    with pytest.raises(ValueError, match="not of the form"):
        S.energy_coefficients("u**2/2 + eta*u**4/4 + u**6/6")


def test_coefficients_reassemble_energy():
    a2, a4 = S.energy_coefficients()
    assert sp.simplify(a2 * S.psi**2 + a4 * S.psi**4 - S.exact_energy()) == 0


def test_threshold_at_fixed_lambda():
    pc = S.threshold()
    a2, _ = S.energy_coefficients()
    assert sp.simplify(a2.subs(phi, pc)) == 0  # φc is where the ψ² coefficient changes sign
    series, qstar = S.threshold_series(2)
    assert sp.simplify(series - (2 + 4 / S.Lambda**2)) == 0
    assert sp.simplify(qstar - (1 - 1 / (2 * S.Lambda**2))) == 0


def test_leading_order_minimum_is_the_papers():
    r = S.leading_order_minimum()
    assert r["q"] == 1
    assert sp.simplify(r["Lambda"] - sp.sqrt(12 * eta / eps)) == 0
    assert sp.simplify(r["psi"] - sp.sqrt(4 * (phi - 2) / (3 * eta))) == 0
    E = S.leading_order_energy()
    # only the orders Λ and εΛ³ survive
    assert sp.simplify(E - (S.Lambda * E.coeff(S.Lambda, 1) + S.Lambda**3 * E.coeff(S.Lambda, 3))) == 0


def test_asymptotic_results_are_the_papers_formulas():
    r = S.asymptotic_results()
    assert set(r) == {"Lambda", "psi", "phi_c", "eta_geometric"}
    Lam = r["Lambda"]
    assert sp.simplify(Lam - sp.sqrt(12 * eta / eps)) == 0
    assert sp.simplify(r["phi_c"] - (2 + 4 / Lam**2)) == 0
    assert sp.simplify(r["psi"] ** 2 - 4 * (phi - r["phi_c"]) / (3 * eta)) == 0
    assert sp.simplify(r["eta_geometric"] - (eta + r["phi_c"] / 2)) == 0
    # every value is an expression in the model's own symbols (a solver lambdifies them)
    assert set().union(*(e.free_symbols for e in r.values())) <= {phi, eps, eta}


def test_first_order_corrections_converge_at_second_order():
    fo, paper = S.first_order_corrections(), S.asymptotic_results()
    assert sp.simplify(fo["q"] - (1 + (phi - 2) / 8)) == 0
    errors = {"paper": [], "first": []}
    for t in (0.04, 0.02):  # δ = t, ε/η = 0.3 t²: both corrections shrink ∝ t
        p = {phi: 2 + t, eps: 0.3 * t**2, eta: 1.0}
        ref = kernels.minimise_ansatz(2 + t, 0.3 * t**2, 1.0)
        for kind, res in (("paper", paper), ("first", fo)):
            errors[kind].append(max(abs(float(res[k].subs(p)) / getattr(ref, k) - 1) for k in ("Lambda", "psi")))
    rate = {k: e[0] / e[1] for k, e in errors.items()}
    assert 1.7 < rate["paper"] < 2.3  # error ∝ t
    assert 3.4 < rate["first"] < 4.6  # error ∝ t²
    assert errors["first"][1] < 0.05 * errors["paper"][1]


def test_geometric_correction_shifts_eta():
    geo = S.geometric_correction()
    assert sp.simplify(geo["eta_effective"] - (eta + phi / 2)) == 0
    lead_geo = S.leading_order_energy(geometric=True).subs(S.q, 1)
    lead = S.leading_order_energy().subs(S.q, 1).subs(eta, eta + phi / 2)
    assert sp.simplify(lead_geo - lead) == 0
    # the ψ⁶ cross term of the ε integral is smaller than its ψ⁴ term by a factor ~ψ² (dropped)
    ratio = sp.limit(geo["coupling_sextic"] / S.energy_terms()["coupling"] / S.psi**2, S.Lambda, sp.oo)
    assert ratio.subs(S.q, 1) == sp.Rational(-1, 8)  # by hand: v2 ≈ ψ²Λe^{-2x/Λ}/8, v4 ≈ -3ψ⁴Λe^{-4x/Λ}/256


def test_stiffening_medium():
    r = S.stiffening_identity()
    assert r["difference"] == 0
    assert sp.simplify(r["eta"] - 2 / us**2) == 0
    assert sp.simplify(r["series"] - (u**2 / 2 + u**4 / (2 * us**2) + u**6 / (2 * us**4))) == 0
    assert S.effective_eta("u**2/2 + eta*u**4/4 + u**6/6") == eta


def test_effective_eta_rejects_bad_media():
    with pytest.raises(ValueError, match="start as"):
        S.effective_eta(u**2 + u**4)
    with pytest.raises(ValueError, match="cubic"):
        S.effective_eta(u**2 / 2 + u**3)
    with pytest.raises(ValueError, match="expression in u"):
        S.effective_eta(sp.Integer(3))


@pytest.mark.parametrize("geometric", [False, True])
def test_kernels_match_the_expressions(geometric):
    energy, gradient = kernels.ansatz_energy_kernel("quartic", geometric)
    assert energy.args == ("psi", "Lambda", "q", "phi", "eps", "eta")
    z = (0.7, 9.0, 1.1, 2.3, 0.05, 1.3)
    E = S.exact_energy("quartic", geometric)
    subs = dict(zip((S.psi, S.Lambda, S.q, phi, eps, eta), z))
    assert abs(energy(*z) / float(E.subs(subs)) - 1) < 1e-12
    g = np.array(gradient(*z))
    for i in range(3):  # central differences: truncation ~h², rounding ~1e-16/h
        h = 1e-5 * max(1.0, abs(z[i]))
        zp, zm = list(z), list(z)
        zp[i] += h
        zm[i] -= h
        assert abs((energy(*zp) - energy(*zm)) / (2 * h) - g[i]) < 1e-7 * max(1.0, abs(g[i]))
    k = kernels.ansatz_coefficient_kernels("quartic", geometric)
    a2, a4 = k["a2"](*z[1:]), k["a4"](*z[1:])
    assert abs(a2 * z[0] ** 2 + a4 * z[0] ** 4 - energy(*z)) < 1e-13 * abs(energy(*z)) + 1e-15


def test_disk_cache_reuses_and_keys_by_input(tmp_path, monkeypatch):
    monkeypatch.setenv("MTLIB_CACHE_DIR", str(tmp_path))
    calls = []
    compute = lambda: calls.append(1) or sp.Symbol("r")  # noqa: E731
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r")
    assert cache.disk_cached("t", (u**2,), compute) == sp.Symbol("r")
    assert len(calls) == 1
    cache.disk_cached("t", (u**3,), compute)
    assert len(calls) == 2 and len(list(tmp_path.glob("*.json"))) == 2
    next(tmp_path.glob("*.json")).write_bytes(b"corrupt")
    cache.disk_cached("t", (u**2,), compute)
    cache.disk_cached("t", (u**3,), compute)
    assert len(calls) == 3  # the corrupt file is recomputed, the other is reused


def test_envelope_energy_and_its_exponential_solution():
    from mtlib.symbolic import envelope as SE

    F = SE.envelope_energy()
    A, X = SE.A(SE.X), SE.X
    expected = (2 - phi) * A**2 / 4 + sp.Derivative(A, X) ** 2 + 3 * eta * A**4 / 32
    assert sp.simplify(F["density"] - expected) == 0 and F["boundary"] == 0
    r = SE.envelope_without_curvature()
    assert r["residual"] == 0  # A² = A(0)² e^{-2X/Λ} solves the integral equation for all X
    assert sp.simplify(r["decay_length"] - sp.sqrt(12 * eta / eps)) == 0
    assert sp.simplify(r["amplitude"] ** 2 - 4 * (phi - 2) / (3 * eta)) == 0


def test_envelope_energy_matches_exact_ansatz_energy_to_second_order():
    from mtlib.symbolic import envelope as SE

    F = sp.lambdify((S.psi, S.Lambda, phi, eps, eta), SE.envelope_energy_of_exponential())
    energy, _ = kernels.ansatz_energy_kernel()
    errs = []
    for t in (0.02, 0.01):  # the scaling of the asymptotics: δ = t, ε = 0.3 t², Λ ~ 1/t, ψ² ~ t
        args = (np.sqrt(4 * t / 3), np.sqrt(12 / (0.3 * t**2)), 2 + t, 0.3 * t**2, 1.0)
        exact = energy(args[0], args[1], 1.0, *args[2:])
        errs.append(abs(F(*args) / exact - 1))
    assert errs[1] < 1e-3 and 3.4 < errs[0] / errs[1] < 4.6  # F keeps O(t) and O(t²): error ∝ t²
