"""Physical units: the self-consistent scales, round trips, the paper's estimates, bad input."""
import doctest
import json
import math
import sys

import pytest

from mtlib import units
from mtlib.interfaces.cli import main

KAPPA, G = 2e-23, 1e3


def test_doctests():
    res = doctest.testmod(units)
    assert res.attempted > 10 and res.failed == 0


@pytest.mark.parametrize("a", [1e-9, 10e-9, 25e-9, 100e-9])
def test_self_consistency_holds(a):
    s = units.medium_scales(KAPPA, G, a)
    # both defining relations, evaluated independently of how they were solved
    assert math.isclose(s.alpha_perp, 4 * math.pi * G / math.log(s.wavelength / a), rel_tol=1e-10)
    assert math.isclose(s.wavelength, 2 * math.pi * (KAPPA / s.alpha_perp) ** 0.25, rel_tol=1e-12)
    assert math.isclose(s.fc, 8 * math.pi**2 * KAPPA / s.wavelength**2, rel_tol=1e-12)
    assert math.isclose(s.alpha_par_max, s.alpha_perp / 2, rel_tol=1e-12)


def test_fixed_point_iteration_agrees():
    # an independent method: iterate λ ← 2π(κ ln(λ/a) / 4πG)^¼ (a contraction near the root)
    a = 10e-9
    lam = 1e-6
    for _ in range(200):
        lam = 2 * math.pi * (KAPPA * math.log(lam / a) / (4 * math.pi * G)) ** 0.25
    assert math.isclose(units.medium_scales(KAPPA, G, a).wavelength, lam, rel_tol=1e-12)


def test_paper_estimates():
    s = units.medium_scales(KAPPA, G, 10e-9)
    assert 1.5e-6 < s.wavelength < 2.5e-6          # "λ ≈ 2 µm"
    assert 0.25e-6 < s.ell0 < 0.35e-6              # "ℓ0 ≈ 0.3 µm"
    p = units.physical_problem(KAPPA, G, attachment=0.02, eta=1.0, force_ratio=1.25)
    assert math.isclose(p["asymptotic_decay_length"], math.sqrt(1200), rel_tol=1e-12)
    assert p["asymptotic_decay_length_um"] > 10     # "≳ 10 µm"


def test_cutoff_dependence_is_weak_and_monotonic():
    lams = [units.medium_scales(KAPPA, G, a).wavelength for a in (1e-9, 3e-9, 10e-9, 30e-9, 100e-9)]
    assert all(x > y for x, y in zip(lams, lams[1:]))       # a larger cut-off: smaller ln, stiffer, shorter λ
    assert lams[0] / lams[-1] < 1.3                          # two decades of a move λ by < 30 %


def test_round_trip_dimensionless_physical():
    s = units.medium_scales(KAPPA, G, 12e-9)
    phys = s.to_physical(eps=0.037, eta=4.2, phi=2.71)
    back = s.to_dimensionless(alpha_par=phys["alpha_par"], beta=phys["beta"], force=phys["force"])
    assert back == pytest.approx({"eps": 0.037, "eta": 4.2, "phi": 2.71}, rel=1e-12)
    assert s.to_dimensionless(attachment=phys["attachment"])["eps"] == pytest.approx(0.037, rel=1e-12)


def test_scaling_with_kappa_and_G():
    # ℓ0 ∝ (κ ln(λ/a)/G)^¼: a stiffer rod buckles on a longer wavelength, whose larger logarithm
    # softens α⊥ and lengthens ℓ0 a little more than the bare (κ/G)^¼
    s1, s2 = units.medium_scales(KAPPA, G), units.medium_scales(16 * KAPPA, G)
    assert s2.ell0 / s1.ell0 == pytest.approx(2 * (s2.log_ratio / s1.log_ratio) ** 0.25, rel=1e-12)
    assert s2.ell0 / s1.ell0 > 2
    s3 = units.medium_scales(KAPPA, 16 * G)
    assert s3.ell0 / s1.ell0 == pytest.approx(0.5 * (s3.log_ratio / s1.log_ratio) ** 0.25, rel=1e-12)


def test_compressibility_length():
    # √(E π r² / α∥): r = 10 nm, E = 1 GPa, α∥ = 1 kPa
    assert units.compressibility_length(1e3, 1e9, 10e-9) == pytest.approx(math.sqrt(math.pi * 1e-7 / 1e3), rel=1e-12)
    # four times the coupling halves it
    assert units.compressibility_length(4e3, 1e9, 10e-9) == pytest.approx(
        units.compressibility_length(1e3, 1e9, 10e-9) / 2, rel=1e-12)


@pytest.mark.parametrize("call, word", [
    (lambda: units.medium_scales(-2e-23, G), "kappa"),
    (lambda: units.medium_scales(KAPPA, float("nan")), "G"),
    (lambda: units.medium_scales(KAPPA, G, a=0), "a="),
    (lambda: units.medium_scales(KAPPA, G, a=3e-6), "a="),          # cut-off above the wavelength
    (lambda: units.medium_scales("x", G), "kappa"),
    (lambda: units.medium_scales(KAPPA, G).to_dimensionless(attachment=1.5), "attachment"),
    (lambda: units.medium_scales(KAPPA, G).to_dimensionless(alpha_par=1e4), "alpha_par"),
    (lambda: units.medium_scales(KAPPA, G).to_dimensionless(force=-1e-12), "force"),
    (lambda: units.medium_scales(KAPPA, G).to_physical(eps=0.7), "eps"),
    (lambda: units.compressibility_length(1e3, 1e9, 10e-9, inner_radius=20e-9), "inner_radius"),
    (lambda: units.compressibility_length(0, 1e9, 10e-9), "alpha_par"),
    (lambda: units.physical_problem(KAPPA, G, beta=1.0, eta=1.0), "beta"),
])
def test_bad_input_is_a_clear_value_error(call, word):
    with pytest.raises(ValueError, match="allowed|either|not both") as exc:
        call()
    assert word in str(exc.value)


def test_cli_units_json(capsys):
    assert main(["units", "--kappa", "2e-23", "--G", "1e3", "--a", "1e-8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    s = units.medium_scales(KAPPA, G, 1e-8)
    assert out["ell0"] == pytest.approx(s.ell0) and out["fc"] == pytest.approx(s.fc)
    assert out["wavelength"] == pytest.approx(s.wavelength) and out["f0"] == pytest.approx(s.f0)


def test_cli_units_dimensionless(capsys):
    assert main(["units", "--kappa", "2e-23", "--G", "1e3", "--attachment", "0.02", "--eta", "1",
                 "--force-ratio", "1.25", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["eps"] == pytest.approx(0.01) and out["phi"] == pytest.approx(2.5)


@pytest.mark.parametrize("argv, word", [
    (["units", "--kappa", "-1", "--G", "1e3"], "kappa"),
    (["units", "--kappa", "2e-23", "--G", "1e3", "--a", "1e-5"], "a="),
    (["units", "--kappa", "2e-23"], "G"),
])
def test_cli_units_bad_input(argv, word, capsys):
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("mtlib: error:") and err.count("\n") == 1 and word in err
