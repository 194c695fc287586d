"""The reduced envelope model (method="envelope"): its discretisation, its exact limit, its accuracy
against the full numerics, and its cost."""
import math

import numpy as np
import pytest
import sympy as sp

import mtlib
from mtlib import model, symbolic
from mtlib.symbolic import envelope as se
from mtlib.methods.envelope import EnvelopeProblem, envelope_grid, envelope_onset, solve_envelope
from mtlib.model import Params
from mtlib.methods.solution import SCALAR_FIELDS


@pytest.fixture(scope="module")
def exponential():
    """The exact solution without A'' (decay length, A(0)) and F of an exponential, as numeric functions."""
    ex = se.envelope_without_curvature()
    args = (model.phi, model.eps, model.eta)
    return (sp.lambdify(args, ex["decay_length"]), sp.lambdify(args, ex["amplitude"]),
            sp.lambdify((symbolic.psi, symbolic.Lambda) + args, se.envelope_energy_of_exponential()))


# --- the discretisation --------------------------------------------------------------------------------------
def test_gradient_and_hessian_are_the_derivatives_of_the_discrete_energy():
    p = Params(phi=2.3, eps=0.05, eta=2.0)
    X = envelope_grid(120.0, 2.0, 15.0, 6)
    prob = EnvelopeProblem(p, X)
    rng = np.random.default_rng(3)
    A = prob.initial_guess() * (1 + 0.1 * rng.standard_normal(X.size))
    A[-1] = 0.0
    dA = rng.standard_normal(X.size)
    dA[-1] = 0.0
    t = 1e-6
    fd = (prob.energy(A + t * dA) - prob.energy(A - t * dA)) / (2 * t)
    assert prob.gradient(A) @ dA == pytest.approx(fd, rel=1e-7)
    fd_h = (prob.gradient(A + t * dA) - prob.gradient(A - t * dA)) / (2 * t)
    hv = prob.hessp(A, dA)
    assert np.max(np.abs(hv[:-1] - fd_h[:-1])) < 1e-6 * np.max(np.abs(hv))
    # the augmented banded system eliminates V and W exactly: its A-part solves H δ = −g
    import scipy.sparse.linalg as spla

    V, W = prob.fields(A)
    rhs = np.zeros(3 * X.size)
    rhs[0::3] = -prob.gradient(A)
    rhs[3 * (X.size - 1)] = 0.0
    step = spla.spsolve(prob.augmented_jacobian(A, V, W), rhs)[0::3]
    assert abs(step[-1]) == 0.0
    g = prob.gradient(A)
    assert np.max(np.abs(prob.hessp(A, step)[:-1] + g[:-1])) < 1e-9 * np.max(np.abs(g))


def test_refined_grids_nest_and_grow_only_logarithmically_with_the_decay_length():
    X = envelope_grid(500.0, 2.0, 35.0, 8)
    assert np.allclose(envelope_grid(500.0, 2.0, 35.0, 8, refinements=1)[::2], X, rtol=1e-13, atol=0)
    assert X[0] == 0.0 and X[-1] == 500.0 and np.all(np.diff(X) > 0)
    sizes = [envelope_grid(14 * lam, 2.0, lam, 8).size for lam in (10.0, 100.0, 1000.0)]
    # Λ ×10 (and L ×10): at most n·ln 10 nodes more (the log-stretched stretch), not ten times as many
    assert np.all(np.diff(sizes) <= 8 * math.log(10) + 6)
    assert sizes[2] < 1.5 * sizes[0]


def test_grid_convergence_is_second_order():
    p = Params(phi=2.5, eps=0.01, eta=1.0)
    energies, slopes = [], []
    for n in (4, 8, 16, 32):
        r = solve_envelope(p, nodes_per_scale=n, length=400.0, refine=False)
        energies.append(r.energy)
        slopes.append(abs(r.info["slope_at_load"]))
    d = np.abs(np.diff(energies))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all((orders > 1.8) & (orders < 2.2)), orders
    # the natural boundary condition A'(0) = 0 (the hinge u''(0) = 0) is found, not imposed: → 0 with h
    assert slopes[-1] < slopes[0] / 4 and slopes[-1] < 1e-3 * r.amplitude


def test_error_estimate_bounds_the_discretisation_error():
    p = Params(phi=2.2, eps=0.01, eta=1.0)
    r = mtlib.solve(phi=2.2, eps=0.01, eta=1.0, method="envelope", tol=1e-3)
    fine = solve_envelope(p, nodes_per_scale=8 * r.info["nodes_per_scale"], length=2 * r.domain_length,
                          refine=False)
    for k in ("energy", "amplitude", "decay_length"):
        actual = abs(getattr(r, k) - getattr(fine, k))
        assert actual <= r.info["discretisation_error"][k], (k, actual, r.info["discretisation_error"][k])
        assert r.info["discretisation_error"][k] < 1e-3 * abs(getattr(r, k))
        # the reported estimate adds the model's own truncation, ~(φ − 2)/2 relative
        assert r.error_estimate[k] > 0.05 * abs(getattr(r, k))


# --- the exact limit: A'' negligible (φ − 2 ≫ ε/η) --------------------------------------------------------------
def test_envelope_approaches_the_exact_exponential_where_curvature_is_negligible(exponential):
    decay, plateau, f_exp = exponential
    phi, eta = 2.5, 1.0
    deviations, energy_gaps = [], []
    for eps in (1e-2, 1e-3, 1e-4):
        r = mtlib.solve(phi=phi, eps=eps, eta=eta, method="envelope")
        X, A, xi = r.info["X"], r.info["A"], r.info["xi"]
        lam, a0 = decay(phi, eps, eta), plateau(phi, eps, eta)
        # past the load's boundary layer (~ξ) and before the far end, A is the exponential
        sel = (X > 10 * xi) & (X < 4 * lam)
        slope = np.polyfit(X[sel], np.log(A[sel]), 1)[0]
        assert -1 / slope == pytest.approx(lam, rel=2e-4)
        deviations.append(np.max(np.abs(A[sel] / (a0 * np.exp(-X[sel] / lam)) - 1)))
        # the exponential is admissible, so the minimum lies below its energy (closed form from SymPy)
        f = f_exp(a0, lam, phi, eps, eta)
        assert r.energy <= f
        energy_gaps.append((f - r.energy) / abs(f))
        # the reported decay_length (analysis of u = A sin x) is the exponential's too
        assert r.decay_length == pytest.approx(lam, rel=5e-3)
        assert r.wavenumber == pytest.approx(1.0, abs=1e-4)  # the model's carrier is sin x
    assert deviations[0] < 1e-2 and deviations[2] < deviations[0] / 4
    assert energy_gaps[0] < 3e-3 and energy_gaps[1] < energy_gaps[0] / 10 and energy_gaps[2] < energy_gaps[1] / 10


# --- against the full numerics ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def near_threshold():
    out = {}
    for phi in (2.05, 2.2):
        kw = dict(phi=phi, eps=0.01, eta=1.0)
        out[phi] = {m: mtlib.solve(method=m, **kw) for m in ("envelope", "newton", "variational")}
    return out


def _rel(a, b, k):
    return abs(getattr(a, k) - getattr(b, k)) / abs(getattr(b, k))


def test_envelope_agrees_with_the_full_numerics_to_first_order_in_phi_minus_2(near_threshold):
    """Measured (ε = 0.01, η = 1; see benchmarks/RESULTS.md): relative errors ≈ 0.13–0.15 (φ−2) in the
    energy, ≈ 0.03–0.07 (φ−2) in the amplitude, < 1% in the decay length. The model keeps q = 1 and so
    misses the wavenumber shift near the load, a relative O(φ−2) effect — the bounds say so."""
    errs = {}
    for phi, res in near_threshold.items():
        env, full = res["envelope"], res["newton"]
        assert full.converged and env.solved
        t = phi - 2
        errs[phi] = {k: _rel(env, full, k) for k in ("energy", "amplitude", "decay_length", "envelope_prefactor")}
        assert errs[phi]["energy"] < 0.2 * t
        assert errs[phi]["amplitude"] < 0.1 * t
        assert errs[phi]["envelope_prefactor"] < 0.1 * t
        assert errs[phi]["decay_length"] < 0.01
        # the envelope's energy lies above the true minimum (it is a constrained family), and its
        # model-error indicator (the energy a local wavenumber shift would gain) bounds the gap
        assert env.energy > full.energy
        assert full.energy - env.energy <= env.info["model_error"]["energy"]
    # first order: the energy error falls at least in proportion to φ − 2
    assert errs[2.05]["energy"] < errs[2.2]["energy"] * (0.05 / 0.2) * 1.5


def test_envelope_captures_the_envelope_better_than_the_ansatz_near_threshold(near_threshold):
    res = near_threshold[2.05]
    env, var, full = res["envelope"], res["variational"], res["newton"]
    for k in ("decay_length", "envelope_prefactor", "amplitude"):
        assert _rel(env, full, k) < _rel(var, full, k) / 5, k


# --- cost ------------------------------------------------------------------------------------------------------
def test_grid_points_do_not_grow_with_the_number_of_wavelengths():
    runs = [mtlib.solve(phi=2.5, eps=eps, eta=1.0, method="envelope", tol=1e-3) for eps in (1e-2, 1e-3, 1e-4, 1e-5)]
    wavelengths = [r.domain_length / (2 * math.pi) for r in runs]
    points = [r.grid_points for r in runs]
    assert wavelengths[-1] > 25 * wavelengths[0]  # the domain holds ~√1000 times more wavelengths ...
    increments = np.diff(points)  # ... the grid gains a constant number of nodes per decade of ε: O(log)
    assert np.all(increments >= 0) and np.max(increments) <= 1.3 * np.min(increments) + 4
    assert points[-1] < 1.3 * points[0]
    assert all(r.solved and r.info["lambda_min"] > 0 for r in runs)


# --- states, fields and refusals ---------------------------------------------------------------------------------
def test_fields_are_filled_and_mean_what_the_analysis_means():
    r = mtlib.solve(phi=2.5, eps=0.01, eta=1.0, method="envelope")
    assert r.method == "envelope" and r.info["state"] == "buckled" and r.solved
    for k in SCALAR_FIELDS:
        assert getattr(r, k) is not None
    assert set(r.error_estimate) == {"energy", "amplitude", "envelope_prefactor", "decay_length", "wavenumber"}
    assert all(np.isfinite(list(r.error_estimate.values())))
    res = mtlib.analysis.analyse(r.x, r.u)
    for k in ("amplitude", "envelope_prefactor", "decay_length", "wavenumber"):
        assert getattr(r, k) == res[k]
    assert r.u[0] == 0.0 and r.v[-1] == 0.0 and np.all(np.diff(r.v) <= 1e-15)
    # v(0) ≈ V(0) = ∫ A²/4: the oscillating part of v is small
    V0 = EnvelopeProblem(r.params, r.info["X"]).fields(r.info["A"])[0][0]
    assert r.v[0] == pytest.approx(V0, rel=1e-2)
    assert r.grid_points == r.info["X"].size < r.info["sample_points"]
    assert r.info["lambda_min"] > 0
    import json

    json.dumps(r.summary())


def test_below_onset_the_rod_is_straight():
    assert envelope_onset() == 2.0
    for phi in (1.5, 2.0):
        r = mtlib.solve(phi=phi, eps=0.01, eta=1.0, method="envelope")
        assert r.info["state"] == "straight" and r.amplitude == 0.0 and r.energy == 0.0 and r.converged
    r = mtlib.solve(phi=2.001, eps=0.01, eta=1.0, method="envelope")
    assert r.info["state"] == "buckled" and 0 < r.amplitude < 0.05 and r.energy < 0


@pytest.mark.parametrize("kwargs, words", [
    (dict(phi=2.5, eps=0.0, eta=1.0), "eps"),
    (dict(phi=2.5, eps=0.01, medium="u**2/2 - u**4/4"), "eta"),
    (dict(phi=2.5, eps=0.01, eta=1.0, nodes_per_scale=1), "nodes_per_scale"),
    (dict(phi=2.5, eps=0.01, eta=1.0, length=-3.0), "length"),
    (dict(phi=2.5, eps=0.01, eta=1.0, bogus=1), "bogus"),
])
def test_bad_input_is_refused_clearly(kwargs, words):
    with pytest.raises(ValueError, match=words):
        mtlib.solve(method="envelope", **kwargs)


def test_other_media_enter_exactly_and_the_geometric_shortening_through_an_effective_eta():
    # the stiffening medium at us = 10 (amplitude ~ us/2): its exact averaged nonlinearity, not its u⁴ truncation
    s = mtlib.solve(phi=2.5, eps=0.01, medium="stiffening", us=10.0, method="envelope")
    q = mtlib.solve(phi=2.5, eps=0.01, eta=2 / 10.0**2, method="envelope")
    n = mtlib.solve(phi=2.5, eps=0.01, medium="stiffening", us=10.0, tol=1e-6)
    assert "exact averaged nonlinearity" in s.message
    # stiffer than its quartic truncation: a smaller amplitude, nearer the full numerics (what remains is the
    # envelope's own truncation, ~(φ − 2)/2 relative, the same as for the quartic medium)
    assert s.amplitude < q.amplitude and abs(s.amplitude - n.amplitude) < abs(q.amplitude - n.amplitude)
    for k in ("energy", "amplitude", "decay_length"):
        assert abs(getattr(s, k) - getattr(n, k)) <= s.error_estimate[k], k
    g = mtlib.solve(phi=2.5, eps=0.01, eta=1.0, geometric=True, method="envelope")
    assert "geometric" in g.message and g.info["eta_used"] == pytest.approx(1.0 + 1.0 + 0.01 / 6)
