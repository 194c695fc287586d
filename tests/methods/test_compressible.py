"""A compressible rod (solve(..., stretch_modulus=mu)): its exact limits, an independent check, and bad input.

The limits: below onset the force decays as phi exp(-x/sqrt(mu/eps)) with the energy -phi^2/(2 sqrt(mu eps))
(SymPy, mtlib.symbolic.compression); the onset approaches Airy's 2 + 2^(4/3)|a1'| l_c^(-2/3); as mu -> infinity the
inextensible rod returns, its energy shifted by the compression of the force F_inf that reaches the tail,
-F_inf^2/(2 sqrt(mu eps)) (so the energy converges as mu^(-1/2), not as 1/mu)."""
import math

import numpy as np
import pytest

import mtlib
from mtlib import analysis
from mtlib.methods.full.discretisation import Discretisation
from mtlib.model import Params
from mtlib.model import energy as energy_symbols
from mtlib.symbolic.compression import compression_results

from euler_lagrange import euler_lagrange

EPS = 0.1


@pytest.mark.parametrize("problem", ["one_end", "clamped_end"])
def test_gradient_hessian_and_newton_system_are_exact(problem):
    d = Discretisation(Params(phi=2.5, eps=EPS, eta=1.0), 30.0, 60, problem, stretch_modulus=5.0)
    rng = np.random.default_rng(1)
    y = 0.3 * rng.standard_normal(d.size) * np.exp(-d.x[1:-1] / 10)
    E, g = d.energy_and_gradient(y)
    step = 1e-6
    eye = np.eye(d.size)
    fd = np.array([(d.energy(y + step * eye[i]) - d.energy(y - step * eye[i])) / (2 * step) for i in range(d.size)])
    assert np.max(np.abs(fd - g)) <= 1e-8 * np.max(np.abs(g))
    H = d.hessian_dense(y)
    Hfd = np.column_stack([(d.gradient(y + step * eye[i]) - d.gradient(y - step * eye[i])) / (2 * step)
                           for i in range(d.size)])
    assert np.max(np.abs(H - Hfd)) <= 1e-8 * np.max(np.abs(H))
    for shift in (0.0, 0.3):  # the joint (u, v) band solves the eliminated Hessian's system exactly
        s = d.factor(y, shift=shift)(g)
        assert np.max(np.abs((H + shift * d.h * np.eye(d.size)) @ s - g)) <= 1e-12 * np.max(np.abs(g))
    # the kinematics v_j - v_{j+1} = h (g_j + e_j) with Hooke's e = P/mu
    ax, af = d.state(y).axial, d.axial_force(y)
    assert np.max(np.abs(-np.diff(ax.v) - d.h * (ax.g + d.compression.strain(af.lam)))) < 1e-13


def test_below_onset_the_force_decays_over_the_compression_length():
    mu, phi = 10.0, 1.5
    exact = compression_results()
    ell = float(exact["decay_length"].subs({energy_symbols.mu: mu, energy_symbols.eps: EPS}))
    s = mtlib.solve(phi=phi, eps=EPS, eta=1.0, stretch_modulus=mu, tol=1e-6)
    assert s.info["state"] == "straight" and ell == pytest.approx(math.sqrt(mu / EPS), rel=1e-15)
    F = analysis.axial_force(s)
    assert np.max(np.abs(F - phi * np.exp(-s.x / ell))) <= 1e-4 * phi
    e_exact = -phi**2 / (2 * math.sqrt(mu * EPS))
    assert s.energy == pytest.approx(e_exact, rel=1e-4)


def test_onset_approaches_the_airy_law():
    coefficient = float(compression_results()["onset_coefficient"])
    dev = []
    for mu in (1e4, 1e8):
        on = mtlib.solve(phi=1.0, eps=EPS, eta=1.0, stretch_modulus=mu, tol=1e-6).info["onset_load"]
        dev.append(abs((on - 2) / (coefficient * (mu / EPS) ** (-1 / 3)) - 1))
    assert dev[0] < 1e-2 and dev[1] < 1e-3 and dev[1] < dev[0]


def test_the_converged_onset_lies_0_31_percent_above_the_airy_law_at_l_c_1000():
    """docs/physics.md §7d quotes the relative correction to Airy's shift, (φc − 2)/(c ℓc^(−2/3)) − 1, as 0.31 % at
    ℓc = 1000 and 0.67 % at ℓc = 316: the onset of the linear eigenproblem Richardson-extrapolated over h = 0.1, 0.05,
    0.025 (converged to < 1e-8; a solve's own grid onset at tol 1e-6 lies 2.6e-5 lower, which read as 0.21 %), with the
    ratio of the two corrections that of ℓc^(−2/3)."""
    from mtlib.methods.full.scene import cached_onset
    from mtlib.model import Params

    coefficient = float(compression_results()["onset_coefficient"])
    corrections = []
    for mu in (1e4, 1e5):
        ell = math.sqrt(mu / EPS)
        on = [cached_onset(Params(phi=1.0, eps=EPS, eta=1.0), 150.0, int(150 / h), "one_end", mu)
              for h in (0.1, 0.05, 0.025)]
        rich = [b + (b - a) / 3 for a, b in zip(on, on[1:])]
        assert abs(rich[1] - rich[0]) < 1e-8, rich
        corrections.append((rich[1] - 2) / (coefficient * ell ** (-2 / 3)) - 1)
    assert round(100 * corrections[1], 2) == 0.31 and round(100 * corrections[0], 2) == 0.67, corrections
    assert corrections[0] / corrections[1] == pytest.approx(10 ** (1 / 3), rel=0.02)


def test_the_inextensible_rod_returns_as_mu_grows():
    inc = mtlib.solve(phi=2.5, eps=EPS, eta=1.0, tol=1e-8)
    f_inf = analysis.axial_force(inc)[-1]
    dev = []
    for mu in (1e6, 1e8):
        s = mtlib.solve(phi=2.5, eps=EPS, eta=1.0, tol=1e-8, stretch_modulus=mu)
        tail = -f_inf**2 / (2 * math.sqrt(mu * EPS))
        dev.append(abs((s.energy - inc.energy) / tail - 1))
        if mu == 1e8:  # the energy without the tail's compression is the inextensible one, within 1e-5
            assert abs(s.energy - tail - inc.energy) <= 1e-5 * abs(inc.energy)
        assert abs(s.amplitude - inc.amplitude) <= 0.2 / math.sqrt(mu)
    assert dev[1] < 2e-3 and dev[1] < 0.2 * dev[0]  # the correction to the tail law falls as mu^(-1/2)


def test_an_independent_solve_bvp_agrees_within_the_estimate():
    mu = 100.0
    s = mtlib.solve(phi=2.5, eps=EPS, eta=1.0, tol=1e-7, stretch_modulus=mu)
    amp, energy = euler_lagrange(s, 2.5, EPS, lambda x, u: u + u**3, lambda x, u: u**2 / 2 + u**4 / 4,
                                 stretch_modulus=mu)
    assert abs(s.amplitude - amp) <= s.error_estimate["amplitude"] + 1e-9
    assert abs(s.energy - energy) <= s.error_estimate["energy"] + 1e-9


def test_axial_force_of_every_method():
    for method in ("newton", "variational", "envelope", "asymptotic"):
        s = mtlib.solve(phi=2.5, eps=EPS, eta=1.0, method=method, tol=1e-3)
        F = analysis.axial_force(s)
        assert F[0] == pytest.approx(2.5) and 1.9 < F[-1] < 2.1 and np.all(np.diff(F) <= 1e-12)
    with pytest.raises(ValueError, match="Solution"):
        analysis.axial_force(np.ones(5))


@pytest.mark.parametrize("bad", [-1.0, 0.0, math.nan, math.inf, "a", True])
def test_bad_stretch_modulus_is_refused(bad):
    with pytest.raises(ValueError, match="stretch_modulus"):
        mtlib.solve(phi=2.5, eps=EPS, eta=1.0, stretch_modulus=bad)


@pytest.mark.parametrize("kw", [dict(method="variational"), dict(method="envelope"), dict(far_end="loaded")])
def test_unsupported_scenes_are_refused_with_the_reason(kw):
    with pytest.raises(ValueError, match="stretch_modulus"):
        mtlib.solve(phi=2.5, eps=EPS, eta=1.0, stretch_modulus=10.0, **kw)


def test_the_straight_compressible_rod_converges_at_second_order_to_the_exact_energy():
    # a stiff rod's axial problem is ill-conditioned (T = Laplacian + h^2 eps/mu): eliminating T directly lost the
    # digits of h^2 eps/mu and the energy wandered by 2e-8 at h = 0.025; the sweep from the far end keeps them
    mu, eps, phi = 1435.4, 0.01, 1.8
    exact = -phi**2 / (2 * math.sqrt(mu * eps))
    errs = []
    for n in (2255, 4510, 9020, 18040):
        d = Discretisation(Params(phi=phi, eps=eps, eta=1.0), 451.0, n, "one_end", stretch_modulus=mu)
        errs.append(d.energy(np.zeros(d.size)) - exact)
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    assert all(3.9 < r < 4.1 for r in ratios), ratios
