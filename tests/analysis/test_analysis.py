"""Tests of mtlib.analysis: the one profile analysis every method uses."""
import math

import numpy as np
import pytest

from mtlib import analysis


def test_exact_exponential_sine_is_recovered():
    x = np.linspace(0, 300, 30001)
    lam, q, psi = 25.0, 1.1, 0.4
    u = psi * np.exp(-x / lam) * np.sin(q * x)
    r = analysis.analyse(x, u)
    assert r["decay_length"] == pytest.approx(lam, rel=1e-5)
    assert r["wavenumber"] == pytest.approx(q, rel=1e-4)
    # crests sit where tan(qx) = qΛ: height ψ e^{-x/Λ} qΛ/√(1+(qΛ)²)
    assert r["envelope_prefactor"] == pytest.approx(psi * q * lam / math.hypot(1, q * lam), rel=1e-5)
    assert r["n_peaks"] >= 3
    lo, hi = r["fit_window"]
    # the documented window: crests between e^-4 and e^-1 of the amplitude
    assert np.exp(-4) * r["amplitude"] <= psi * np.exp(-hi / lam) * 1.01
    assert psi * np.exp(-lo / lam) <= np.exp(-1) * r["amplitude"] * 1.05


def test_amplitude_is_sub_grid_accurate():
    x = np.linspace(0.3, 3.3, 31)  # h = 0.1: the nearest sample misses the maximum
    u = 2.0 * np.sin(x)
    assert np.max(np.abs(u)) < 2.0 * (1 - 4e-4)
    assert analysis.amplitude(x, u) == pytest.approx(2.0, rel=1e-5)


def test_the_amplitude_spread_measures_the_crests_interpolation_error():
    """On coarse samples of an analytic profile, the crest next to the load (1.3 from it, as on a loaded rod) is off by
    about its ``amplitude_spread`` (the full numerics add it to max|u|'s estimate), and the spread falls like the
    interpolant's error, ~h⁷."""
    from scipy.optimize import minimize_scalar

    ratios, spreads = [], {}
    for h in (0.1, 0.2, 0.3, 0.4):
        for shift in np.linspace(0.0, 1.0, 7)[:-1]:
            def f(t):
                t = t + shift * h  # the crest at every place between two samples
                return np.exp(-t / 10) * np.sin(1.23 * t) * (1 + 0.3 * np.sin(0.5 * t))

            x = np.arange(0.0, 60.0, h)
            r = analysis.analyse(x, f(x))
            top = -minimize_scalar(lambda t: -f(t), bounds=(0.0, 2.0), method="bounded",
                                   options=dict(xatol=1e-14)).fun
            ratios.append(abs(r["amplitude"] - top) / r["amplitude_spread"])
            spreads[h] = max(spreads.get(h, 0.0), r["amplitude_spread"])
    assert 0.3 < min(ratios) and max(ratios) < 1.2  # measured 0.42 … 1.08
    assert spreads[0.1] < 1e-9 < 1e-6 < spreads[0.4]  # measured 3.7e-10 and 1.0e-5


def test_window_leaves_out_the_boundary_layer_at_the_load():
    x = np.linspace(0, 400, 40001)
    lam = 30.0
    # a slow-decaying core near the load (as for the stiffening medium), exponential beyond
    envelope = np.exp(-x / lam) * (1 + 0.5 * np.exp(-x / 3.0))
    u = envelope * np.sin(x)
    fit = analysis.decay_length(x, u)
    xp, ap = analysis.peaks(x, u)
    naive = -1 / np.polyfit(xp[:4], np.log(ap[:4]), 1)[0]  # crests at the load only
    assert fit == pytest.approx(lam, rel=5e-3)
    assert abs(naive - lam) > 10 * abs(fit - lam)


def test_same_window_on_a_refined_grid_uses_the_same_crests():
    lam = 20.0
    xa = np.linspace(0, 200, 2001)
    xb = np.linspace(0, 200, 4001)
    ra = analysis.analyse(xa, np.exp(-xa / lam) * np.sin(xa))
    rb = analysis.analyse(xb, np.exp(-xb / lam) * np.sin(xb), window=ra["fit_window"])
    assert rb["n_peaks"] == ra["n_peaks"]
    assert rb["decay_length"] == pytest.approx(ra["decay_length"], rel=1e-6)


def test_straight_rod_and_bad_input():
    x = np.linspace(0, 10, 101)
    r = analysis.analyse(x, np.zeros_like(x))
    assert r["amplitude"] == 0.0 and r["envelope_prefactor"] == 0.0 and r["amplitude_spread"] == 0.0
    assert math.isnan(r["decay_length"]) and math.isnan(r["wavenumber"])
    with pytest.raises(ValueError, match="same length"):
        analysis.analyse(x, np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        analysis.analyse(x, np.full_like(x, np.nan))
    with pytest.raises(ValueError, match="increasing"):
        analysis.analyse(x[::-1], np.sin(x))


def test_too_few_crests_give_nan_not_a_guess():
    x = np.linspace(0, 6, 601)
    r = analysis.analyse(x, np.exp(-x) * np.sin(x))
    assert math.isnan(r["decay_length"]) and r["amplitude"] > 0


def test_crest_heights_are_accurate_to_high_order_in_the_spacing():
    # the sextic through seven samples: O(h⁷) crest heights, so a second-order profile's crests keep
    # its smooth h² expansion (the parabola through three samples carries an O(h³) error of its own)
    errs = []
    for h in (0.4, 0.2, 0.1):
        x = np.arange(0.0, 40.0, h)
        u = 0.7 * np.exp(-x / 9.0) * np.sin(1.1 * x + 0.3)
        xp, ap = analysis.peaks(x, u)
        xe = (np.arctan(1.1 * 9.0) + np.pi * np.arange(1, 8) - 0.3) / 1.1  # where tan(1.1x + 0.3) = 9.9
        exact = 0.7 * np.exp(-xe / 9.0) * np.abs(np.sin(1.1 * xe + 0.3))
        near = [np.argmin(np.abs(xp - t)) for t in xe]
        errs.append(np.max(np.abs(ap[near] - exact)))
    assert errs[-1] < 1e-6
    assert errs[0] / errs[1] > 16 and errs[1] / errs[2] > 16  # at least fourth order


def test_amplitude_is_the_highest_crest_not_the_crest_at_the_largest_sample():
    # a nearly flat envelope sampled at h = 0.4: the first crest falls between nodes, a later one on a node, so
    # the largest sample sits on the wrong crest (the old rule reported 0.99892 here: 9e-4 low)
    x = np.arange(0, 60.0001, 0.4)
    u = (1 - 1e-4 * x) * np.sin(1.018 * x)
    assert x[np.argmax(np.abs(u))] > 2 * np.pi  # the trap is set: the largest sample is beyond the first crest
    xd = np.linspace(0, 60, 600001)
    exact = np.max(np.abs((1 - 1e-4 * xd) * np.sin(1.018 * xd)))
    for a in (analysis.amplitude(x, u), analysis.analyse(x, u)["amplitude"]):
        assert abs(a - exact) <= 1e-6 * exact


@pytest.mark.parametrize("tilt", [0.0, 1e-14, -1e-14])
def test_a_profile_loaded_at_both_ends_is_fitted_from_the_first_load_on_every_machine(tilt):
    # u(x) = ψ (e^{-x/Λ} + e^{-(L-x)/Λ}) sin(qx) with sin(qL) = 0: two highest crests equal to round-off. argmax alone
    # picked either (on a rod loaded at both ends, L = 40, the decay length was inf on one CPU and NaN on another)
    lam, q, n = 25.0, 1.0, 60
    length = n * math.pi / q
    x = np.linspace(0, length, 60001)
    u = 0.4 * (np.exp(-x / lam) + np.exp(-(length - x) / lam)) * np.sin(q * x)
    r = analysis.analyse(x, u * (1 + tilt * x / length))
    lo, hi = r["fit_window"]
    assert hi <= length / 2 + math.pi and r["n_peaks"] >= 3  # the crests falling from x = 0 to the middle
    # the second load's tail makes the fitted decay longer than Λ, never an increase (inf) or a fit of the other end
    assert lam < r["decay_length"] < 2 * lam


def test_a_rod_loaded_at_both_ends_gives_the_same_fields_under_round_off():
    import mtlib

    sols = [mtlib.solve(phi=2.5 * (1 + d), eps=0.1, eta=1.0, tol=1e-4, length=40.0, far_end="loaded")
            for d in (0.0, 1e-14, -1e-14)]
    for s in sols[1:]:
        for k in ("decay_length", "wavenumber", "envelope_prefactor"):
            a, b = getattr(s, k), getattr(sols[0], k)
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9), k
        assert s.info["fit_window"] == pytest.approx(sols[0].info["fit_window"], nan_ok=True)
