"""A finite rod with a free far end (``far_end="free"``: no moment, no shear and no axial force at x = L; u(L) and
v(L) are unknowns, and the medium alone holds the rod against its load).

Checked: the discrete energy's gradient, Hessian and Newton system against finite differences; the threshold against
the linear theory of u'''' + (P u')' + u = 0 with the straight rod's force P = φ(1 − x/L), computed independently by
integrating that ODE and its far-end determinant (mtlib.analysis.threshold); Airy's law for long rods; the straight rod sliding as a
whole (E = −φ²/(2εL) exactly); the natural boundary conditions' order (second, and fourth after extrapolation); an
independent solve_bvp of the Euler–Lagrange equation; and a compressible free rod that returns to the semi-infinite
one once it is long past its compression length."""
import math

import numpy as np
import pytest

import mtlib
from mtlib import analysis
from mtlib.analysis.threshold import linear_threshold
from mtlib.methods.full.discretisation import Discretisation
from mtlib.methods.full.minimise import newton_minimise
from mtlib.methods.full.scene import resample
from mtlib.methods.full.stability import onset_load
from mtlib.model import Params

from euler_lagrange import euler_lagrange

KW = dict(phi=2.5, eps=0.1, eta=1.0)
AIRY = 2 ** (4 / 3) * 1.0187929716474710  # 2^(4/3) |a'_1| (mtlib.symbolic.compression.onset_airy)


@pytest.mark.parametrize("mu", [None, 5.0])
def test_gradient_hessian_and_newton_system_are_exact(mu):
    d = Discretisation(Params(**KW), 30.0, 50, "free_end", stretch_modulus=mu)
    assert d.n_u == 50 and d.free_shift == (mu is None)  # u_N is an unknown; so is v(L) = c when inextensible
    rng = np.random.default_rng(2)
    y = 0.3 * rng.standard_normal(d.size)
    E, g = d.energy_and_gradient(y)
    step, eye = 1e-6, np.eye(d.size)
    fd = np.array([(d.energy(y + step * e) - d.energy(y - step * e)) / (2 * step) for e in eye])
    assert np.max(np.abs(fd - g)) <= 1e-8 * np.max(np.abs(g))
    H = d.hessian_dense(y)
    Hfd = np.column_stack([(d.gradient(y + step * e) - d.gradient(y - step * e)) / (2 * step) for e in eye])
    assert np.max(np.abs(H - Hfd)) <= 1e-8 * np.max(np.abs(H))
    for shift in (0.0, 0.3):
        s = d.factor(y, shift=shift)(g)
        assert np.max(np.abs((H + shift * d.h * np.eye(d.size)) @ s - g)) <= 1e-12 * np.max(np.abs(g))


def _onset(L, h, eps=0.1):
    return onset_load(Discretisation(Params(phi=0.0, eps=eps, eta=1.0), L, int(round(L / h)), "free_end"))


@pytest.mark.parametrize("L", [3.0, 6.0, 12.0])
def test_the_threshold_is_the_linear_theorys(L):
    c1, c2 = _onset(L, 0.02), _onset(L, 0.01)
    exact = linear_threshold(L, "free", near=c2)  # the ODE integrated, independent of the grid
    assert abs(c2 - exact) < 1e-4 and 3.0 < (c1 - exact) / (c2 - exact) < 5.0  # second order, to the exact value
    assert exact > 2.2  # a short free rod holds more than the semi-infinite rod's 2


def test_a_long_rods_threshold_follows_airys_law_whatever_the_coupling():
    """P = φ(1 − x/L) falls as the compressible rod's φe^{−x/ℓ} does near the load, so φ_c − 2 → 2^{4/3}|a'₁| L^{−2/3};
    the coupling ε sets how fast the rod slides, not P(x), so the threshold does not depend on it."""
    ratio = {}
    for L in (100.0, 1000.0):
        c1, c2 = _onset(L, 0.1), _onset(L, 0.05)
        ratio[L] = (c2 + (c2 - c1) / 3 - 2) / (AIRY * L ** (-2 / 3))
        assert abs(_onset(L, 0.05, eps=0.01) - c2) < 1e-10
    assert 1.0 < ratio[1000.0] < 1.01 < ratio[100.0] < 1.04  # the correction falls as L^(-2/3): 3.7 % -> 0.78 %


def test_below_onset_the_rod_slides_as_a_whole():
    phi, eps, L = 2.05, 0.1, 100.0
    s = mtlib.solve(phi=phi, eps=eps, eta=1.0, length=L, far_end="free")
    assert s.info["state"] == "straight" and s.converged and s.info["problem"] == "free_end"
    assert abs(s.energy + phi**2 / (2 * eps * L)) < 1e-12  # the medium's drag εLc²/2 − φc at c = φ/(εL)
    assert np.max(np.abs(s.v - phi / (eps * L))) < 1e-12
    assert np.max(np.abs(analysis.axial_force(s) - phi * (1 - s.x / L))) < 1e-9  # the force falls linearly to 0


@pytest.mark.parametrize("mu", [None, 20.0])
def test_the_free_end_is_second_order_and_extrapolates_at_fourth(mu):
    """The natural conditions at the free end (a half-weighted last node, u_xx(L) = 0) keep the h² expansion the
    extrapolation relies on: the energy and u(L) converge at order 2 on the grids, and at 4 once extrapolated."""
    p, L = Params(phi=3.0, eps=0.3, eta=1.0), 26.0
    s = mtlib.solve(phi=3.0, eps=0.3, eta=1.0, tol=1e-3, length=L, far_end="free", stretch_modulus=mu)
    x0, u0, E, uL = s.x, s.u, [], []
    for N in (200, 400, 800, 1600):
        d = Discretisation(p, L, N, "free_end", stretch_modulus=mu)
        r = newton_minimise(d, resample(x0, u0, d))
        x0, u0 = d.x, d.full_u(r.y)
        E.append(r.energy)
        uL.append(u0[-1])
    for q in (np.array(E), np.array(uL)):
        dq = np.diff(q)
        dR = np.diff(q[1:] + dq / 3)
        assert np.all(np.abs(np.log2(np.abs(dq[:-1] / dq[1:])) - 2) < 0.05)
        assert abs(math.log2(abs(dR[0] / dR[1])) - 4) < 0.1
    assert abs(uL[-1]) > (1e-5 if mu is None else 1e-7)  # the end does move


@pytest.mark.parametrize("mu", [None, 100.0])
def test_an_independent_solve_bvp_agrees_within_the_estimate(mu):
    s = mtlib.solve(**KW, tol=1e-7, length=40.0, far_end="free", stretch_modulus=mu)
    amp, E = euler_lagrange(s, 2.5, 0.1, lambda x, u: u + u**3, lambda x, u: 0.5 * u**2 + 0.25 * u**4,
                            stretch_modulus=mu, far_end="free")
    assert abs(amp - s.amplitude) <= s.error_estimate["amplitude"]
    assert abs(E - s.energy) <= s.error_estimate["energy"]
    assert abs(analysis.axial_force(s)[-1]) < 1e-6  # no force at the free end


def test_a_compressible_free_rod_long_past_its_compression_length_is_the_semi_infinite_one():
    """ℓ_c = √(μ/ε) = 31.6: the difference falls as e^{−2L/ℓ_c} (the energy is quadratic in the force reaching L)."""
    semi = mtlib.solve(**KW, tol=1e-7, stretch_modulus=100.0)
    near, far = (mtlib.solve(**KW, tol=1e-7, stretch_modulus=100.0, length=L, far_end="free") for L in (100.0, 300.0))
    assert abs(near.energy - semi.energy) > 1e-3  # at 3 ℓ_c the free end is felt
    assert abs(far.energy - semi.energy) <= far.error_estimate["energy"] + semi.error_estimate["energy"]
    assert "doubled_domain" not in far.info["levels"]  # a free rod's length is its own: no domain part


@pytest.mark.parametrize("kw, match", [
    (dict(far_end="free"), "needs the rod's length"),
    (dict(far_end="free", length=60.0, eps=0.0), "needs the longitudinal coupling"),
    (dict(far_end="free", length=60.0, method="variational"), "use method newton"),
    (dict(far_end="free", length=60.0, method="envelope"), "far_end='free'"),
])
def test_what_a_free_end_needs_is_said(kw, match):
    with pytest.raises(ValueError, match=match):
        mtlib.solve(**dict(KW, **kw))


@pytest.mark.parametrize("args, match", [
    ((-1.0, "free"), "length"), ((math.nan, "clamped"), "length"), ((400.0, "free"), "Airy"),
    ((10.0, "sliding"), "far_end"),
])
def test_the_linear_theory_refuses_what_it_cannot_compute(args, match):
    with pytest.raises(ValueError, match=match):
        linear_threshold(*args)
