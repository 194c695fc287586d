"""Every input answers or refuses in one line (issue 14, items 4–6): magnitudes a double cannot hold, grids beyond
the memory budget, scenes beyond the time budget, options a method does not take; the time budget itself; error
estimates that bound the full numerics' answer or say they are not estimated; and Hypothesis over random inputs
through ``mtlib.solve`` and the CLI (only a ValueError / exit 2, or a valid result)."""
import contextlib
import io
import math
import subprocess
import sys
import time
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import mtlib
import mtlib.model.params as params_module
from mtlib import Params, StrainLimitError
from mtlib.interfaces.cli import INTERNAL_ERROR, main
from mtlib.methods.solution import ERROR_FIELDS, STATUSES

FIG1 = dict(phi=2.5, eps=0.1, eta=1.0)
CHEAP = ("asymptotic", "variational", "envelope")
ALL = CHEAP + ("newton", "auto")


def _cli(argv):
    """(exit status, stderr) of the CLI run in-process."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse's own refusals
            rc = exc.code
    return rc, err.getvalue()


def _refused_in_one_line(rc, err):
    assert rc == 2, (rc, err)
    assert err.count("\n") == 1 and err.startswith("mtlib: error:"), err


# --- the issue's list, each a regression test ------------------------------------------------------------------
ISSUE_CASES = [["--phi", "1e308", "--eps", "0.1", "--eta", "1"], ["--phi", "2.5", "--eps", "0.1", "--eta", "1e308"],
               ["--phi", "2.5", "--eps", "1e-320", "--eta", "1"], ["--phi", "2.5", "--eps", "0.1", "--eta", "1",
                                                                   "--tol", "1e-320"]]


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("args", ISSUE_CASES, ids=["phi1e308", "eta1e308", "eps1e-320", "tol1e-320"])
def test_the_issues_overflowing_inputs_are_refused_in_one_line(args, method):
    rc, err = _cli(["solve", *args, "--method", method])
    _refused_in_one_line(rc, err)
    assert "out of range" in err


@pytest.mark.parametrize("method", ("asymptotic", "envelope", "newton"))
def test_a_subnormal_strain_scale_is_refused(method):
    rc, err = _cli(["solve", "--phi", "2.5", "--eps", "0.1", "--medium", "stiffening", "--us", "1e-320",
                    "--method", method])
    _refused_in_one_line(rc, err)
    assert "us=1e-320" in err


@pytest.mark.slow
def test_the_envelope_at_phi_1e308_neither_grows_nor_crashes():
    # it grew to 8.4 GB and died with SIGSEGV in SuperLU: a subprocess, so that a crash cannot take pytest with it
    out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--phi", "1e308", "--eps", "0.1", "--eta", "1",
                          "--method", "envelope"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "phi=1e+308" in out.stderr, out.stderr


@pytest.mark.parametrize("method", CHEAP)
def test_a_grid_beyond_the_memory_budget_is_refused_with_its_size(method):
    # points_per_wavelength=1e8 tried to allocate 24 GB
    with pytest.raises(ValueError, match=r"would need .* grid points \(.* GB a float array\)|points_per_wavelength"):
        mtlib.solve(**FIG1, method=method, points_per_wavelength=10**8)
    # a decay length whose sampled profile cannot be held (the variational scan stops at Λ = 1e5 before it)
    with pytest.raises(ValueError, match="grid points" if method != "variational" else "Lambda|minimum"):
        mtlib.solve(phi=2.5, eps=1e-12, eta=1.0, method=method)


def test_tol_below_what_a_double_can_verify_is_refused_and_1e_13_is_not():
    with pytest.raises(ValueError, match="1e-13 <= tol < 1"):
        mtlib.solve(**FIG1, method="asymptotic", tol=1e-14)
    s = mtlib.solve(**FIG1, method="asymptotic", tol=1e-13)
    assert s.solved and s.status == "error above tol" and "use method='newton'" in s.message


@pytest.mark.parametrize("name, value", [("phi", 2e6), ("eps", 1e101), ("eps", 1e-101), ("eta", 1e101),
                                         ("eta", 1e-101), ("us", 1e-51), ("us", 1e51)])
def test_params_keep_every_magnitude_within_what_a_double_holds(name, value):
    kw = dict(FIG1, medium="stiffening", eta=None) if name == "us" else dict(FIG1)
    kw[name] = value
    if name == "us":
        kw["us"] = value
    with pytest.raises(ValueError, match=f"parameter {name}=.* is out of range"):
        Params(**kw)


def test_the_edges_of_the_magnitude_range_are_accepted():
    Params(phi=1e6, eps=1e100, eta=1e-100)
    Params(phi=0.0, eps=0.0, eta=1e100)
    Params(phi=2.5, eps=1e-100, medium="stiffening", us=1e-50)
    Params(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", medium_params={"a": 0.0})
    with pytest.raises(ValueError, match="parameter a=.* is out of range"):
        Params(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", medium_params={"a": 1e101})


# --- the time budget and the slow regions -------------------------------------------------------------------------
@pytest.mark.parametrize("kw, fix", [
    (dict(phi=2.5, eps=0.0, eta=1.0), "give eps >= "),
    (dict(phi=2.5, eps=1e-8, eta=1.0), "raise eps to at least "),
    (dict(phi=2.5, eps=0.1, eta=1e6), "lower the effective eta"),
    (dict(phi=2.5, eps=0.1, medium="stiffening", us=1e-3), "us >= "),
])
def test_slow_regions_are_refused_up_front_with_the_numbers(kw, fix):
    # each ran 5–7 minutes (or > 90 s) to end unconverged
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="max_length") as exc:
        mtlib.solve(**kw)
    assert fix in str(exc.value) and "needs a domain of" in str(exc.value)
    assert time.perf_counter() - t0 < 10


def test_a_grid_beyond_the_time_budget_is_refused_with_the_predicted_time():
    with pytest.raises(ValueError, match=r"would take ~.* s \(measured cost law\) > time_limit = 0.5 s"):
        mtlib.solve(phi=2.5, eps=1e-4, eta=1.0, time_limit=0.5)


def test_a_million_points_are_within_the_default_budget():
    """The cost law is the measured one (a solve on 1e6 points of L = 3371 took 8.8 s): such a scene is not refused up
    front (the previous law predicted 937 s for it), while the law stays above every measured time."""
    from mtlib.methods.full.scene import check_budget, choose_scene, predicted_seconds

    params = mtlib.Params(phi=2.5, eps=1e-4, eta=1.0)
    scene = dict(choose_scene(params, 1e-4), spacing=3371.6 / 1e6)
    check_budget(params, 1e-4, scene, time_limit=60.0, capped=True)  # does not raise
    for points, length, seconds in ((3.4e4, 3371, 0.29), (1.06e5, 10634, 1.78), (1.5e5, 15033, 4.07),
                                    (5.04e5, 13787, 9.39), (1e6, 3371, 8.8)):
        assert seconds < predicted_seconds(points, length) < 4 * seconds


def test_a_load_the_full_numerics_grid_cannot_resolve_is_refused():
    with pytest.raises(ValueError, match="allowed: phi <= 50"):
        mtlib.solve(phi=1e6, eps=0.1, eta=1.0)


def test_past_the_time_limit_the_solve_returns_its_best_state_unconverged():
    t0 = time.perf_counter()
    s = mtlib.solve(**FIG1, method="cg", time_limit=0.3)  # the paper's CG needs seconds here
    assert time.perf_counter() - t0 < 10
    assert not s.converged and "time budget time_limit=0.3 s exhausted" in s.message
    assert np.all(np.isfinite(s.u)) and s.amplitude > 0


def test_the_cli_takes_a_time_limit_and_the_reduced_methods_refuse_one():
    rc, err = _cli(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "cg", "--time-limit", "0.3"])
    assert rc == 0, err
    rc, err = _cli(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "asymptotic",
                    "--time-limit", "1"])
    _refused_in_one_line(rc, err)
    assert "unknown option(s) ['time_limit'] for method 'asymptotic'" in err
    for bad in ("-1", "0", "nan", "inf"):
        _refused_in_one_line(*_cli(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--time-limit", bad]))


def test_an_unexpected_exception_is_one_line_with_exit_70():
    with mock.patch("mtlib.methods.registry.solve", side_effect=RuntimeError("boom\nsecond line")):
        rc, err = _cli(["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1"])
    assert rc == INTERNAL_ERROR == 70
    assert err == "mtlib: internal error: RuntimeError: boom (please report)\n"


# --- no estimate lies --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def references():
    cases = [dict(phi=2.5, eps=0.1, eta=1.0), dict(phi=2.5, eps=0.01, eta=1.0), dict(phi=2.05, eps=0.1, eta=1.0),
             dict(phi=4.0, eps=0.1, eta=1.0)]
    return [(kw, mtlib.solve(**kw, tol=1e-6)) for kw in cases]


@pytest.mark.parametrize("method", CHEAP)
def test_every_estimate_bounds_the_full_numerics_or_says_it_is_not_estimated(references, method):
    for kw, ref in references:
        assert ref.converged
        s = mtlib.solve(**kw, method=method)
        for f in ERROR_FIELDS:
            est = s.error_estimate[f]
            if math.isnan(est):
                assert "not estimated" in s.message, (kw, method, f)
                continue
            assert abs(getattr(s, f) - getattr(ref, f)) <= est + ref.error_estimate[f], (kw, method, f)


def test_the_variational_estimate_is_not_the_minimisers_last_correction():
    s = mtlib.solve(**FIG1, method="variational")
    assert s.error_estimate["decay_length"] > 0.05 * s.decay_length  # the ansatz is 14 % off here (measured)
    bare = mtlib.solve(**FIG1, method="variational", model_error=False)
    assert bare.error_estimate["decay_length"] < 1e-10 * bare.decay_length
    assert "the ansatz's own error is not estimated" in bare.message


@pytest.mark.parametrize("method", ("asymptotic", "envelope"))
def test_the_strain_limit_applies_to_every_method(method):
    # the issue: asymptotic and envelope returned max|u| = 0.14 > us = 0.1
    try:
        s = mtlib.solve(phi=5.0, eps=0.1, medium="stiffening", us=0.1, method=method)
    except StrainLimitError as exc:
        assert "is not carried inside |u| < 0.1" in str(exc)
    else:
        assert np.max(np.abs(s.u)) < 0.1


# --- Hypothesis: random inputs only answer or refuse -------------------------------------------------------------
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-320, 1e308, 2.0,
                    2.0000001, 2.5, 0.1, 1e-100, 1e100, 1e6]), st.floats(min_value=1e-4, max_value=10.0))
JUNK = st.one_of(NUMBERS, st.none(), st.text(max_size=5), st.booleans(), st.integers(-10, 10), st.just([1.0]))
TOLS = st.one_of(st.sampled_from([1e-2, 1e-3, 1e-4, 1e-13, 1e-14, 0.0, 1.0, -1e-4]), st.floats(), st.text(max_size=3))
SETTINGS = dict(deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])


def _valid(s):
    assert s.status in STATUSES and np.all(np.isfinite(s.u)) and np.all(np.isfinite(s.x))
    assert math.isfinite(s.energy) and math.isfinite(s.amplitude)


@contextlib.contextmanager
def _small_budget():
    # a cheap run: grids of at most 2e5 points (the budget's logic is the same at any size)
    with mock.patch.object(params_module, "MAX_GRID_POINTS", 2e5):
        yield


@settings(max_examples=250, **SETTINGS)
@given(phi=JUNK, eps=JUNK, eta=JUNK, tol=TOLS, method=st.sampled_from(("asymptotic", "variational")))
# found by a fresh clone's CI: at phi = 6 the first-order decay length's factor 3/2 - phi/4 vanishes (ZeroDivisionError)
@example(phi=6, eps=1.0, eta=3002399751580331.0, tol=0.01, method="asymptotic")
@example(phi=6, eps=0.1, eta=1.0, tol=0.01, method="asymptotic")
def test_random_parameters_through_the_api_answer_or_refuse(phi, eps, eta, tol, method):
    with _small_budget():
        try:
            s = mtlib.solve(phi=phi, eps=eps, eta=eta, method=method, tol=tol)
        except ValueError:
            return
    _valid(s)


@settings(max_examples=40, **SETTINGS)
@given(phi=NUMBERS, eps=NUMBERS, eta=NUMBERS, medium=st.sampled_from(["quartic", "stiffening", "exponential",
       "u**2/2 + a*u**4/4"]), other=NUMBERS, tol=TOLS, method=st.sampled_from(ALL[:3] + ("auto",)))
def test_random_media_and_methods_answer_or_refuse(phi, eps, eta, medium, other, tol, method):
    kw = {"us": other} if medium == "stiffening" else {"a": other} if medium.startswith("u**") else {}
    with _small_budget():
        try:
            s = mtlib.solve(phi=phi, eps=eps, eta=None if kw and medium == "stiffening" else eta, medium=medium,
                            method=method, tol=tol, **kw, **({"time_limit": 1.0} if method == "auto" else {}))
        except ValueError:
            return
    _valid(s)


@settings(max_examples=8, **SETTINGS)
@given(phi=NUMBERS, eps=NUMBERS, eta=NUMBERS)
def test_random_parameters_through_newton_with_a_tight_budget(phi, eps, eta):
    t0 = time.perf_counter()
    try:
        s = mtlib.solve(phi=phi, eps=eps, eta=eta, tol=1e-2, time_limit=0.5)
    except ValueError:
        return
    _valid(s)
    assert time.perf_counter() - t0 < 20


CLI_NUMBER = st.one_of(NUMBERS.map(repr), st.sampled_from(["nan", "inf", "-inf", "1e-320", "abc", "", "0x10", "1_0"]))


@settings(max_examples=120, **SETTINGS)
@given(phi=CLI_NUMBER, eps=CLI_NUMBER, eta=CLI_NUMBER, tol=CLI_NUMBER,
       method=st.sampled_from(("asymptotic", "variational", "nope")))
def test_random_cli_solves_answer_or_refuse_in_one_line(phi, eps, eta, tol, method):
    with _small_budget():
        rc, err = _cli(["solve", "--phi", phi, "--eps", eps, "--eta", eta, "--tol", tol, "--method", method])
    assert rc in (0, 2), err
    if rc == 2:
        assert err.count("\n") == 1 and err.startswith("mtlib: error:"), err


@settings(max_examples=60, **SETTINGS)
@given(kappa=CLI_NUMBER, G=CLI_NUMBER, extra=st.sampled_from([[], ["--eta", "1"], ["--attachment", "0.02"],
       ["--force-ratio", "1.25", "--attachment", "0.5", "--eta", "1"]]), a=st.one_of(st.none(), CLI_NUMBER),
       as_json=st.booleans())
def test_random_units_answer_or_refuse_in_one_line(kappa, G, extra, a, as_json):
    argv = ["units", "--kappa", kappa, "--G", G, *extra] + (["--a", a] if a is not None else [])
    rc, err = _cli(argv + (["--json"] if as_json else []))
    assert rc in (0, 2), err
    if rc == 2:
        assert err.count("\n") == 1 and err.startswith("mtlib: error:"), err


@settings(max_examples=15, **SETTINGS)
@given(medium=st.sampled_from(["u**2/2 + a*u**4/4", "stiffening", "quartic", "exp(u)", "u**2/2 + u**6/6", "u",
                               "u**2/2 + a*Abs(u)**3/3", "__import__('os')", "u**2/2+"]),
       value=st.one_of(st.none(), CLI_NUMBER))
def test_random_derive_answers_or_refuses_in_one_line(medium, value):
    names = {"stiffening": "us", "quartic": "eta"}
    param = [] if value is None else ["--param", f"{names.get(medium, 'a')}={value}"]
    rc, err = _cli(["derive", "--medium", medium, *param])
    assert rc in (0, 2), err
    if rc == 2:
        assert err.count("\n") == 1 and err.startswith("mtlib: error:"), err


MEDIUM_TEXT = st.one_of(st.text(alphabet="u0123456789+-*/()., etasbAxpcoh_", max_size=30),
                        st.builds(lambda c, p: f"u**2/2 + {c}*u**{p}", st.sampled_from(["a", "eta", "us", "1", "-1",
                                  "1e308", "0"]), st.sampled_from(["4/4", "6", "3", "4.5", "1e3", "-2", "(1/2)"])))


@settings(max_examples=60, **SETTINGS)
@given(medium=MEDIUM_TEXT, value=NUMBERS, geometric=st.booleans(), method=st.sampled_from(CHEAP))
@pytest.mark.slow
def test_random_medium_strings_answer_or_refuse(medium, value, geometric, method):
    try:
        own = mtlib.model.parse(medium).own_parameters
    except ValueError:
        return
    kw = {n: value for n in own}
    with _small_budget():
        try:
            s = mtlib.solve(phi=2.5, eps=0.1, eta=value, us=value, medium=medium, geometric=geometric, method=method,
                            **kw)
        except ValueError:
            return
    _valid(s)


@settings(max_examples=10, **SETTINGS)
@given(medium=MEDIUM_TEXT, value=st.floats(min_value=0.05, max_value=5.0), geometric=st.booleans())
def test_random_medium_strings_through_newton_with_a_tight_budget(medium, value, geometric):
    try:
        own = mtlib.model.parse(medium).own_parameters
    except ValueError:
        return
    t0 = time.perf_counter()
    try:
        s = mtlib.solve(phi=2.5, eps=0.1, eta=value, us=value, medium=medium, geometric=geometric, tol=1e-2,
                        time_limit=1.0, **{n: value for n in own})
    except ValueError:
        return
    _valid(s)
    assert time.perf_counter() - t0 < 30


def test_a_vanishing_first_nonlinear_term_is_refused_not_overflowed():
    # found by the fuzz test above: nsimplify turned the coefficient 1.2e-38 into 0 (K = 0, a division by zero);
    # kept as a Float it gives an amplitude of ~1e9 l0, which no scene can hold: refused with the reason
    from mtlib.symbolic.averaged import leading_laws
    assert float(leading_laws(1.1754943508222875e-38, 6.0)["K"]) > 0
    for method in ("newton", "variational", "envelope"):
        with pytest.raises(ValueError, match="too weak to size the scene"):
            mtlib.solve(phi=2.5, eps=0.1, medium="u**2/2+A*u**6", A=1.1754943508222875e-38, method=method)


SCENE_LENGTHS = st.one_of(st.none(), st.sampled_from([30.0, 60.0, 8 * math.pi, 25.0, 1e6]), JUNK)
SCENE_MODULI = st.one_of(st.none(), st.sampled_from([1e-3, 1.0, 1435.4, 1e8, 1e12]), JUNK)
SCENE_PROFILES = st.one_of(st.none(), st.sampled_from([{"eta": "1 + 9*exp(-x/5)"}, {"eta": "x"}, {"eta": "-1"},
                                                       {"eta": "1/(x - 3)"}, {"eps": "x"}, {"zeta": "1"}, "eta",
                                                       {"eta": 2.0}, {}]))


@settings(max_examples=30, **SETTINGS)
@given(length=SCENE_LENGTHS, far_end=st.sampled_from([None, "hinged", "clamped", "loaded", "free", 3]),
       stretch_modulus=SCENE_MODULI, profile=SCENE_PROFILES, phi=st.sampled_from([1.5, 2.5, 4.0]))
def test_random_scenes_answer_or_refuse(length, far_end, stretch_modulus, profile, phi):
    with _small_budget():
        try:
            s = mtlib.solve(phi=phi, eps=0.1, eta=1.0, tol=1e-2, time_limit=5.0, length=length, far_end=far_end,
                            stretch_modulus=stretch_modulus, profile=profile)
        except ValueError as exc:
            assert str(exc) and "\n" not in str(exc).strip()
            return
    _valid(s)


@settings(max_examples=20, **SETTINGS)
@given(length=st.sampled_from([None, 30.0, 60.0]), far_end=st.sampled_from([None, "clamped", "loaded", "free"]),
       stretch_modulus=st.sampled_from([None, 0.1, 10.0, 1435.4, 1e8]),
       profile=st.sampled_from([None, {"eta": "1 + 9*exp(-x/5)"}, {"eta": "2"}]),
       phi=st.sampled_from([1.5, 2.2, 4.0, 8.0]), eps=st.sampled_from([0.1, 0.01]))
def test_random_valid_scenes_are_solved_or_refused_with_the_reason(length, far_end, stretch_modulus, profile, phi, eps):
    try:
        s = mtlib.solve(phi=phi, eps=eps, eta=1.0, tol=1e-3, time_limit=10.0, length=length, far_end=far_end,
                        stretch_modulus=stretch_modulus, profile=profile)
    except ValueError as exc:  # e.g. a compressible rod pushed at both ends
        assert str(exc) and "\n" not in str(exc).strip()
        return
    _valid(s)
    assert s.converged or "time budget" in s.message or "exceeds tol" in s.message, s.message


def test_a_variational_search_that_runs_off_to_infinity_is_refused_not_an_overflow():
    """u²/2 + A u⁶ with A = 1e-12 (Hypothesis found it): the ansatz search ran off to ln ψ ≈ 3e6 and overflowed in
    math.exp; it is a refusal that names the full numerics."""
    with pytest.raises(ValueError, match="found no minimum of the ansatz energy.*use method='newton'"):
        mtlib.solve(phi=2.5, eps=0.1, medium="u**2/2+A*u**6", A=1e-12, method="variational")
