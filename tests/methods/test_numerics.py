"""Tests of the full numerics: derivatives, order of accuracy, problems (a) and (b), onset,
several minima, error estimates, honest failure and bad input."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import mtlib
from mtlib.model import Params
from mtlib.methods.full.scene import asymptotic_estimates, choose_scene
from mtlib.methods.full.solve import MINIMISERS, solve_full
from mtlib.methods.full.discretisation import Discretisation, build_kernels
from mtlib.methods.full.minimise import newton_minimise, scipy_minimise
from mtlib.methods.full.stability import onset_load, smallest_eigenvalue

CASES = [
    Params(phi=2.5, eps=0.1, eta=1.0),
    Params(phi=3.5, eps=0.01, us=1.4, medium="stiffening", geometric=True),
    Params(phi=2.5, eps=0.1, medium="u**2/2 + eta*u**4/4 + u**6/6", eta=1.0),
]


def _random_state(d, seed=0):
    rng = np.random.default_rng(seed)
    y = d.initial_guess(0.3, 8.0) + 0.01 * rng.standard_normal(d.size)
    if d.free_shift:
        y[-1] = 0.05
    return y


@pytest.mark.parametrize("problem", ["one_end", "symmetric"])
@pytest.mark.parametrize("params", CASES, ids=["quartic", "stiffening-geometric", "sextic"])
def test_gradient_and_hessian_match_finite_differences(params, problem):
    d = Discretisation(params, 20.0, 50, problem)
    y = _random_state(d)
    e, g = d.energy_and_gradient(y)
    assert e == pytest.approx(d.energy(y), abs=1e-13)
    step = 1e-6
    eye = np.eye(d.size)
    fd_g = np.array([(d.energy(y + step * ei) - d.energy(y - step * ei)) / (2 * step) for ei in eye])
    assert np.max(np.abs(fd_g - g)) <= 1e-8 * np.max(np.abs(g))
    H = d.hessian_dense(y)
    fd_H = np.column_stack([(d.gradient(y + step * ei) - d.gradient(y - step * ei)) / (2 * step) for ei in eye])
    assert np.max(np.abs(fd_H - H)) <= 1e-7 * np.max(np.abs(H))
    assert np.max(np.abs(H - H.T)) <= 1e-12 * np.max(np.abs(H))


@pytest.mark.parametrize("problem", ["one_end", "symmetric"])
@pytest.mark.parametrize("params", CASES + [Params(phi=2.5, eps=0.0, eta=1.0)],
                         ids=["quartic", "stiffening-geometric", "sextic", "uncoupled"])
def test_banded_newton_system_is_the_exact_dense_hessian(params, problem):
    d = Discretisation(params, 20.0, 50, problem)
    y = _random_state(d, seed=1)
    H = d.hessian_dense(y)
    b = np.random.default_rng(2).standard_normal(d.size)
    for shift in (0.0, 0.7):
        s = d.factor(y, shift=shift)(b)
        assert np.max(np.abs(H @ s + shift * d.h * s - b)) <= 1e-9 * np.max(np.abs(b))


def test_kernels_come_from_the_model_expressions():
    # changing the model's medium changes the kernel: no retyped densities
    k4 = build_kernels(Params(phi=2.5, eps=0.1, eta=1.0))
    k6 = build_kernels(Params(phi=2.5, eps=0.1, eta=1.0, medium="u**2/2 + eta*u**4/4 + u**6/6"))
    one, zero = np.array([2.0]), np.array([0.0])
    assert k6.local(one, zero, zero)[0][0] - k4.local(one, zero, zero)[0][0] == pytest.approx(2.0**6 / 6)
    assert k4.coupling(np.array([2.0]))[0][0] == pytest.approx(0.1 / 2 * 4)


def test_observed_order_is_two():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    L = 80.0
    energies, amps = [], []
    y_prev = x_prev = u_prev = None
    for n in (800, 1600, 3200):
        d = Discretisation(p, L, n)
        if y_prev is None:
            y0 = d.initial_guess(0.66, 11.0)
        else:
            y0 = np.interp(d.x, x_prev, u_prev)[1:-1]
        r = newton_minimise(d, y0, check_stability=False)
        assert r.converged
        energies.append(r.energy)
        x_prev, u_prev = d.x, d.full_u(r.y)
        amps.append(mtlib.analysis.amplitude(x_prev, u_prev))
        y_prev = r.y
    for q in (energies, amps):
        order = math.log2(abs(q[0] - q[1]) / abs(q[1] - q[2]))
        assert 1.9 < order < 2.1, order


def test_one_end_equals_symmetric_near_the_load():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    a = solve_full(p, tol=1e-4, length=120.0, refine=False)
    b = solve_full(p, tol=1e-4, length=240.0, far_end="loaded", refine=False)
    assert a.converged and b.converged
    near = a.x <= 40.0
    ub = np.interp(a.x[near], b.x, b.u)
    assert np.max(np.abs(np.abs(ub) - np.abs(a.u[near]))) <= 1e-6 * a.amplitude
    assert b.u[0] == 0.0 and b.u[-1] == 0.0
    # the symmetric rod carries the mirror image at x = L
    assert np.max(np.abs(b.u - b.u[::-1])) <= 1e-8 * b.amplitude


def test_newton_leaves_the_saddle_and_reports_a_stable_minimum():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    d = Discretisation(p, 60.0, 300)
    # a start very close to the saddle u = 0: Newton alone would converge to it
    r = newton_minimise(d, d.initial_guess(1e-6, 11.0))
    assert r.converged and r.lambda_min > 0
    assert np.max(np.abs(d.full_u(r.y))) > 0.5
    assert r.energy < d.energy(np.zeros(d.size)) - 0.1
    # u = 0 itself is a saddle with negative curvature above the onset
    assert smallest_eigenvalue(d, np.zeros(d.size)) < 0


def test_onset_is_where_the_straight_rod_loses_stability():
    p = Params(phi=2.5, eps=0.01, eta=1.0)
    d = Discretisation(p, 200.0, 2000)
    onset = onset_load(d)
    zero = np.zeros(d.size)
    below = Discretisation(Params(phi=onset - 1e-4, eps=0.01, eta=1.0), 200.0, 2000)
    above = Discretisation(Params(phi=onset + 1e-4, eps=0.01, eta=1.0), 200.0, 2000)
    assert smallest_eigenvalue(below, zero) > 0 > smallest_eigenvalue(above, zero)
    # linear theory: φ → 2 on a long rod; the asymptotic φc = 2 + 4/Λ² lies above it
    est = asymptotic_estimates(p)
    assert abs(onset - 2.0) < 1e-3
    assert onset < est["phi_c"]


def test_below_onset_is_the_straight_rod_not_a_failure():
    s = solve_full(Params(phi=1.9, eps=0.1, eta=1.0), tol=1e-3)
    assert s.converged and s.info["state"] == "straight"
    assert s.amplitude == 0.0 and np.all(s.u == 0.0) and s.energy == 0.0
    assert s.info["onset_load"] > 1.9


def test_lowest_of_several_minima_is_returned():
    # the symmetric rod has (at least) two stable states: mirror-symmetric and antisymmetric
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    L = 60.0
    x = np.linspace(0, L, 601)
    prof = 0.66 * np.exp(-x / 11) * np.sin(x)
    s = solve_full(p, tol=1e-3, far_end="loaded", length=L, initial=(x, prof - prof[::-1]), refine=False,
                   screen_starts=True)
    starts = {st["name"]: st for st in s.info["starts"]}
    assert set(starts) == {"initial", "ansatz", "ansatz_long"}
    assert all(st["converged"] and st["lambda_min"] > 0 for st in starts.values())
    assert starts["initial"]["energy"] > starts["ansatz"]["energy"]  # a distinct, higher minimum
    assert s.info["ended_elsewhere"] == ["initial"] and "ended in another state" in s.message
    assert s.info["best_start"] == min(starts, key=lambda k: starts[k]["energy"])
    # the returned profile is the mirror-symmetric one
    assert np.max(np.abs(s.u - s.u[::-1])) <= 1e-6 * s.amplitude


def test_one_start_by_default_and_the_screening_start_on_request():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    plain = solve_full(p, tol=1e-3, refine=False)
    screened = solve_full(p, tol=1e-3, refine=False, screen_starts=True)
    assert [st["name"] for st in plain.info["starts"]] == ["ansatz"]
    assert [st["name"] for st in screened.info["starts"]] == ["ansatz", "ansatz_long"]
    assert abs(plain.energy - screened.energy) <= 1e-12 * abs(plain.energy)


def test_error_estimate_bounds_the_error_against_a_fine_reference():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    s = solve_full(p, tol=1e-3)
    # the reference: 8x finer, twice as long, its fields extrapolated like s's and measured in s's fit window
    ref = solve_full(p, tol=1e-3, spacing=s.info["scene"]["spacing"] / 8, length=2 * s.domain_length, refine=False,
                     fit_window=s.info["fit_window"])
    for k in ("amplitude", "energy", "decay_length", "wavenumber", "envelope_prefactor"):
        err = abs(getattr(s, k) - getattr(ref, k))
        assert err <= 2 * s.error_estimate[k] + 1e-12, (k, err, s.error_estimate[k])
    assert s.error_estimate["amplitude"] <= 1e-3 * s.amplitude
    assert s.error_estimate["decay_length"] <= 1e-3 * s.decay_length


def test_scene_grows_with_decay_length_and_accuracy():
    coarse = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-3)
    long_ = choose_scene(Params(phi=2.5, eps=0.01, eta=1.0), 1e-3)
    fine = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-9)
    assert long_["length"] > 2.5 * coarse["length"]
    # fourth order: the spacing falls like tol^(1/4) below the start grid's 0.2
    mid = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-5)
    assert fine["spacing"] == pytest.approx(mid["spacing"] * 1e-1, rel=1e-12) and fine["length"] > coarse["length"]


def test_iteration_cap_is_reported_honestly():
    s = solve_full(Params(phi=2.5, eps=0.1, eta=1.0), tol=1e-3, maxiter=1)
    assert not s.converged
    assert "iteration cap 1 reached" in s.message
    d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), 60.0, 600)
    r = scipy_minimise(d, d.initial_guess(0.6, 11.0), algorithm="CG", maxiter=20, check_stability=False)
    assert not r.converged and "gradient norm" in r.message


@pytest.mark.parametrize("kwargs, word", [
    (dict(phi=-1.0, eps=0.1, eta=1.0), "phi"),
    (dict(phi=float("nan"), eps=0.1, eta=1.0), "phi"),
    (dict(phi=2.5, eps=0.1, eta=1.0, tol=0.0), "tol"),
    (dict(phi=2.5, eps=0.1, eta=1.0, method="simplex"), "method"),
    (dict(phi=2.5, eps=0.1, eta=1.0, length=-3.0), "length"),
    (dict(phi=2.5, eps=0.1, eta=1.0, problem="both"), "problem"),
    (dict(phi=2.5, eps=0.1, eta=1.0, length=10.0), "four wavelengths"),
    (dict(phi=2.5, eps=0.1, eta=1.0, bogus=1), "unknown option"),
])
def test_bad_input_is_rejected_clearly(kwargs, word):
    with pytest.raises(ValueError, match=word):
        mtlib.solve(**kwargs)


@pytest.mark.slow
def test_solve_and_cli_json_carry_the_design_fields():
    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, tol=1e-3)
    for k in ("x", "u", "v", "energy", "amplitude", "envelope_prefactor", "decay_length", "wavenumber",
              "converged", "error_estimate", "method", "grid_points", "domain_length", "wall_time_s"):
        assert hasattr(s, k)
    assert s.x.size == s.u.size == s.v.size == s.grid_points
    assert s.v[0] == pytest.approx(np.max(s.v))  # v(x) = ∫_x^L g decreases from the load
    out = subprocess.run([sys.executable, "-m", "mtlib", "solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1",
                          "--tol", "1e-3", "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["converged"] is True and data["method"] == "newton"
    assert data["amplitude"] == pytest.approx(s.amplitude, rel=1e-9)
    assert set(data["error_estimate"]) >= {"amplitude", "decay_length", "energy", "wavenumber", "envelope_prefactor"}


@pytest.mark.slow
def test_cg_and_lbfgs_reach_the_same_minimum_on_a_small_grid():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    d = Discretisation(p, 60.0, 300)
    y0 = d.initial_guess(0.66, 11.0)
    rn = newton_minimise(d, y0)
    for method in ("cg", "lbfgs"):
        r = scipy_minimise(d, y0, algorithm={"cg": "CG", "lbfgs": "L-BFGS-B"}[method], gtol=1e-6, maxiter=50000, check_stability=False)
        assert r.energy == pytest.approx(rn.energy, abs=1e-8)


def test_stability_is_certified_on_the_reported_grid_and_the_certificate_can_fail():
    from mtlib.methods.full.stability import certify_positive_definite

    s = mtlib.solve(phi=2.5, eps=0.01, eta=1.0)
    assert s.info["stable_certified"] and s.info["lambda_min"] > 0
    # the straight rod above the onset is a saddle: the certificate must not hold there
    d = Discretisation(Params(phi=2.5, eps=0.01, eta=1.0), 100.0, 1000)
    assert not certify_positive_definite(d, np.zeros(d.size))
    below = Discretisation(Params(phi=1.5, eps=0.01, eta=1.0), 100.0, 1000)
    assert certify_positive_definite(below, np.zeros(below.size))


def test_extrapolated_fields_are_fourth_order():
    # the same domain, three reported spacings: the extrapolated energy and amplitude converge like h⁴
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    sols = [solve_full(p, tol=1e-6, length=120.0, spacing=h, refine=False) for h in (0.1, 0.05, 0.025)]
    for k in ("energy", "amplitude", "decay_length"):
        q = [getattr(s, k) for s in sols]
        order = np.log2(abs(q[0] - q[1]) / abs(q[1] - q[2]))
        assert order >= 3.7, (k, order)


@pytest.mark.parametrize("phi, eps", [(2.5, 0.1), (2.5, 0.01), (2.05, 0.1)])
def test_error_estimate_bounds_the_actual_error(phi, eps):
    s = mtlib.solve(phi=phi, eps=eps, eta=1.0, tol=1e-6)
    ref = mtlib.solve(phi=phi, eps=eps, eta=1.0, tol=1e-9)
    for k in ("energy", "amplitude", "decay_length", "wavenumber"):
        actual = abs(getattr(s, k) - getattr(ref, k))
        assert actual <= s.error_estimate[k] + ref.error_estimate[k], (k, actual, s.error_estimate[k])
        assert s.error_estimate[k] <= 1e-6 * abs(getattr(s, k)) or k in ("wavenumber",), (k, s.error_estimate[k])


def test_natural_spline_is_scipys_on_uniform_and_other_grids():
    from scipy.interpolate import CubicSpline

    from mtlib.methods.full.scene import natural_spline

    rng = np.random.default_rng(3)
    for x in (np.linspace(0.0, 30.0, 301), np.sort(rng.uniform(0.0, 30.0, 200))):
        u = np.sin(x) * np.exp(-x / 9)
        xs = np.linspace(-0.5, 30.5, 977)  # beyond both ends too: the end polynomials continued
        ref = CubicSpline(x, u, bc_type="natural")(xs)
        assert np.max(np.abs(natural_spline(x, u)(xs) - ref)) <= 1e-12


def test_newton_stops_on_the_contraction_bound_with_the_same_minimum():
    """The contraction stop (θ/(1 − θ)·s_k below xtol·max|u|) saves the step that would only confirm convergence, and
    leaves the state where that step would have taken it, within xtol."""
    from dataclasses import replace as dc_replace

    from mtlib.methods import newton
    from mtlib.methods.full.minimise import NewtonProblem

    d = Discretisation(Params(phi=2.5, eps=0.1, eta=1.0), 120.0, 1200)
    y0 = d.initial_guess(0.7, 11.0)
    base = newton.NewtonOptions(gtol=0.0, check_stability=False)
    with_bound = newton.minimise(NewtonProblem(d), y0, base)
    without = newton.minimise(NewtonProblem(d), y0, dc_replace(base, contraction_stop=False))
    assert with_bound.converged and without.converged
    assert with_bound.iterations == without.iterations - 1
    scale = np.max(np.abs(without.y))
    assert np.max(np.abs(with_bound.y - without.y)) <= 1e-10 * scale


def test_a_coarser_grids_quadratic_constant_ends_a_first_step_that_leaves_an_error_below_xtol():
    """NewtonOptions.omega: the quadratic-convergence constant ω observed on a coarser grid lets a first full step s
    stop the iteration when 10·ω·s² is below xtol·max|u|; the state is where the confirming step would have taken it."""
    from dataclasses import replace as dc_replace

    from mtlib.methods import newton
    from mtlib.methods.full.minimise import NewtonProblem
    from mtlib.methods.full.scene import resample

    params = Params(phi=2.5, eps=0.1, eta=1.0)
    coarse, fine = Discretisation(params, 120.0, 1200), Discretisation(params, 120.0, 2400)
    base = newton.NewtonOptions(gtol=0.0, check_stability=False)
    rc = newton.minimise(NewtonProblem(coarse), coarse.initial_guess(0.7, 11.0), base)
    assert np.isfinite(rc.omega) and 0 < rc.omega < 1e4
    plain = newton.minimise(NewtonProblem(fine), resample(coarse.x, coarse.full_u(rc.y), fine), base)
    # a start within ~1e-7 of the minimum, smooth as a Richardson prediction's error: one step leaves ~ω·1e-14
    xi = fine.x[1:-1]
    y0 = plain.y + 1e-7 * np.sin(xi / 3) * np.exp(-xi / 30)
    without = newton.minimise(NewtonProblem(fine), y0, base)
    with_omega = newton.minimise(NewtonProblem(fine), y0, dc_replace(base, omega=rc.omega))
    assert with_omega.converged and with_omega.iterations == 1 < without.iterations
    assert np.max(np.abs(with_omega.y - without.y)) <= 1e-10 * np.max(np.abs(without.y))
    # and a start too far for one step to be enough is not stopped early
    far = newton.minimise(NewtonProblem(fine), plain.y + 1e-3 * np.sin(xi / 3) * np.exp(-xi / 30),
                          dc_replace(base, omega=rc.omega))
    assert far.iterations >= 2


def test_two_grids_predict_a_finer_grids_minimum_better_than_the_finer_one_carried_over():
    """sequencing._predicted: the Richardson prediction U_b + (U_b − U_a)(h_b² − h²)/(h_a² − h_b²) of two solved grids
    (each carried with its phase warp) is far nearer the minimum on a grid 4x finer than the finer state carried
    alone."""
    from mtlib.methods.full import sequencing as S
    from mtlib.methods.full.minimise import newton_minimise

    params = Params(phi=2.5, eps=0.1, eta=1.0)
    run = S.Run(params, "one_end", MINIMISERS["newton"], {}, asymptotic_estimates(params))
    prev = []
    for n in (300, 600):  # h = 0.4, 0.2
        d = Discretisation(params, 120.0, n)
        r = newton_minimise(d, d.initial_guess(0.7, 11.0) if not prev else S._predicted(run, prev, d),
                            check_stability=False)
        prev.append((d.x, d.full_u(r.y), d.h, r))
    target = Discretisation(params, 120.0, 2400)
    exact = newton_minimise(target, S._predicted(run, prev, target), check_stability=False).y
    carried, predicted = S._predicted(run, prev[-1:], target), S._predicted(run, prev, target)
    err_c, err_p = (float(np.max(np.abs(y - exact))) for y in (carried, predicted))
    assert err_p <= 0.1 * err_c, (err_p, err_c)


def test_a_fine_given_spacing_bridges_the_start_grid_to_level_0(monkeypatch):
    """sequencing._bridge: at a spacing far below the start grid's (Fig 1 at h = 0.002: level 0 at 0.008, the start at
    0.2) a grid of four times level 0's spacing is solved in between, and level 0 then takes few Newton steps from the
    prediction of the two."""
    from mtlib.methods.full import sequencing as S

    s = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, spacing=0.002)
    monkeypatch.setattr(S, "BRIDGE_RATIO", math.inf)
    unbridged = mtlib.solve(phi=2.5, eps=0.1, eta=1.0, spacing=0.002)
    bridged, steps = ([(n, k) for n, _, k in r.info["minimisations"]] for r in (s, unbridged))
    n0 = s.info["levels"]["coarse"]["intervals"] // 2
    grids = [n for n, _ in bridged]
    assert grids[:3] == [grids[0], round(n0 / 4), n0], grids  # the start, the bridge, level 0
    assert [n for n, _ in steps][:2] == [grids[0], n0]  # unbridged: level 0 right after the start
    assert bridged[2][1] < steps[1][1], (bridged, steps)  # level 0 from the prediction of the start and the bridge
    assert s.converged and max(s.error_estimate[k] / abs(getattr(s, k)) for k in ("energy", "amplitude")) <= 1e-4
