"""method="auto": picks from measured error models, meets tol on held-out points, says why, refuses bad input."""
from __future__ import annotations

import math

import pytest

import mtlib
from mtlib.methods import auto
from mtlib.model import Params

#: a held-out point: not on the models' grid in δ = φ − 2 (0.15) nor in ε/η (0.006), and ε, η not 1
HELD_OUT = dict(phi=2.15, eps=0.012, eta=2.0)


@pytest.fixture(scope="module")
def reference():
    return mtlib.solve(method="newton", tol=1e-6, **HELD_OUT)


def worst_rel_error(sol, ref, fields=auto.FIELDS):
    return max(abs(getattr(sol, f) - getattr(ref, f)) / abs(getattr(ref, f)) for f in fields)


def test_models_file_is_measured_and_covers_the_paper_range():
    m = auto.load_models()
    assert m["generated_by"].startswith("benchmarks/speed_vs_error.py")
    assert set(m["candidates"]) == set(auto.candidates())
    assert m["axes"]["eps_over_eta"][0] <= 1e-4 and m["axes"]["eps_over_eta"][-1] >= 0.1
    assert m["axes"]["delta"][0] <= 0.05 and m["axes"]["delta"][-1] >= 2.0
    for name, c in m["candidates"].items():
        # the safety factor covers every held-out under-prediction, with the documented margin
        assert c["safety"] >= 1.25 * max(1.0, c["held_out_worst_ratio"]) * 0.999, name


def test_stored_errors_are_reproduced_by_a_fresh_measurement():
    """One grid point re-measured now: the file is a measurement of this code, not a guess (nor stale)."""
    m = auto.load_models()
    i_r, i_d = m["axes"]["eps_over_eta"].index(0.1), m["axes"]["delta"].index(0.5)
    ref = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method="newton", tol=1e-6)
    for name in ("asymptotic", "variational", "envelope@1e-2"):
        method, tol = auto.candidates()[name]
        s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, method=method, tol=tol)
        for f in auto.FIELDS:
            stored = m["candidates"][name]["rel_error"][f][i_r][i_d]
            fresh = abs(getattr(s, f) - getattr(ref, f)) / abs(getattr(ref, f))
            assert fresh == pytest.approx(stored, rel=0.05, abs=1e-7), (name, f)


def test_loose_tol_picks_a_closed_form_model_and_meets_it(reference):
    r = mtlib.solve(method="auto", tol=0.2, **HELD_OUT)
    a = r.info["auto"]
    assert a["picked"] in ("asymptotic", "variational") and not a["fallback"] and r.converged
    assert "exceeds tol" not in r.message  # the candidate's verdict at its own run tol is not auto's
    assert r.method == a["picked"]  # the result names the method whose numbers these are
    assert worst_rel_error(r, reference) <= 0.2
    # the error estimate carries the model error, not just the sampling error
    assert r.error_estimate["decay_length"] >= a["predicted"][a["picked"]]["errors"]["decay_length"] * r.decay_length * 0.999


def test_a_candidate_whose_own_estimate_exceeds_tol_is_rejected(reference):
    # the asymptotic formulas are predicted (measured model) to meet 0.1 here, but their own truncation estimate is
    # 0.17: auto runs the next candidate, so that what it calls converged carries estimates within tol
    r = mtlib.solve(method="auto", tol=0.1, **HELD_OUT)
    a = r.info["auto"]
    assert a["tried"][0]["candidate"] == "asymptotic" and "exceeds tol" in a["tried"][0]["rejected"]
    assert r.converged and worst_rel_error(r, reference) <= 0.1
    assert all(r.error_estimate[f] <= 0.1 * abs(getattr(r, f)) for f in a["fields"])


def test_tight_tol_picks_newton_and_meets_it(reference):
    r = mtlib.solve(method="auto", tol=1e-4, **HELD_OUT)
    a = r.info["auto"]
    assert a["picked"].startswith("newton") and r.method == "newton"
    assert worst_rel_error(r, reference) <= 1e-4
    # the closed-form and reduced models are predicted (and known) to miss 1e-4 here
    assert not a["predicted"]["asymptotic"]["meets"] and not a["predicted"]["envelope@1e-2"]["meets"]


def test_intermediate_tol_is_met_on_the_held_out_point(reference):
    r = mtlib.solve(method="auto", tol=3e-3, **HELD_OUT)
    assert worst_rel_error(r, reference) <= 3e-3


def test_reports_its_reasoning_and_the_pick_is_the_cheapest_predicted_to_meet_tol():
    r = mtlib.solve(method="auto", tol=1e-2, phi=2.6, eps=0.005, eta=2.0)
    a = r.info["auto"]
    assert set(a["predicted"]) == set(auto.candidates())
    assert a["picked"] in a["reason"] and "1e-2" in a["reason"].replace("0.01", "1e-2")
    p = a["predicted"][a["picked"]]
    assert p["meets"] and p["worst"] <= 1e-2
    for name, q in a["predicted"].items():
        if q["time_s"] < p["time_s"]:
            assert not q["meets"], f"{name} is predicted cheaper and within tol but was not picked"
    assert a["tried"][-1] == {"candidate": a["picked"], "accepted": True}
    assert r.message.startswith("auto:")


def test_fields_option_narrows_what_tol_bounds():
    """Asking for the energy only admits models whose decay length is poor (the variational ansatz)."""
    kw = dict(phi=2.5, eps=0.01, eta=1.0)
    every = auto.predict_all(Params(**kw), tol=0.03)
    energy = auto.predict_all(Params(**kw), tol=0.03, fields=("energy",))
    assert sum(p["meets"] for p in energy.values()) >= sum(p["meets"] for p in every.values())
    assert all(p["worst"] == p["errors"]["energy"] for p in energy.values())


def test_scaling_symmetry_same_pick_at_the_same_eps_over_eta():
    a = mtlib.solve(method="auto", tol=0.3, phi=2.4, eps=0.004, eta=1.0)
    b = mtlib.solve(method="auto", tol=0.3, phi=2.4, eps=0.04, eta=10.0)
    assert a.info["auto"]["picked"] == b.info["auto"]["picked"]
    assert b.amplitude * math.sqrt(10.0) == pytest.approx(a.amplitude, rel=1e-3)


@pytest.mark.parametrize("kw, why", [
    (dict(phi=2.5, eps=0.1, eta=1.0, geometric=True), "geometric"),
    (dict(phi=2.5, eps=0.1, medium="stiffening", us=1.4), "medium"),
    (dict(phi=4.5, eps=0.1, eta=1.0), "outside the measured range"),
    (dict(phi=2.5, eps=0.1, eta=1.0, far_end="loaded"), "option"),
])
def test_uncovered_problems_fall_back_to_newton_and_say_so(kw, why):
    r = mtlib.solve(method="auto", tol=1e-2, **kw)
    a = r.info["auto"]
    assert a["fallback"] and a["picked"] == "newton" and r.method == "newton"
    assert why in a["reason"]


def test_tol_beyond_every_model_falls_back_to_newton_at_that_tol():
    r = mtlib.solve(method="auto", tol=1e-7, phi=2.5, eps=0.1, eta=1.0)
    a = r.info["auto"]
    assert a["fallback"] and "no measured candidate" in a["reason"]
    assert r.info["scene"]["spacing"] == pytest.approx(mtlib.methods.full.scene.choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-7)["spacing"])


@pytest.mark.parametrize("tol", [0, -1e-3, 1.0, 2.0, float("nan"), "0.01", None, True])
def test_bad_tol_is_refused(tol):
    with pytest.raises(ValueError, match="tol"):
        auto.solve_auto(Params(phi=2.5, eps=0.01, eta=1.0), tol=tol)
    with pytest.raises(ValueError, match="tol"):
        mtlib.solve(phi=2.5, eps=0.01, eta=1.0, method="auto", tol=tol)


def test_bad_fields_are_refused():
    with pytest.raises(ValueError, match="fields"):
        auto.solve_auto(Params(phi=2.5, eps=0.01, eta=1.0), tol=1e-2, fields=("wavenumber",))
