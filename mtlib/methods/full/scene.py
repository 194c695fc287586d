"""The scene of one solve: domain length and grid from the expected decay length, the starts, and the
transfer of a profile between grids (with the phase correction of the discrete wave).

>>> from mtlib.model import Params
>>> sc = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-4)
>>> round(sc["length"], 1), sc["spacing"]
(125.6, 0.1)
"""
from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.linalg import lapack

from ...model import Params, check_grid, check_tol
from ...symbolic import asymptotic_eta
from ...symbolic.asymptotics import asymptotic_functions
from ..adiabatic import adiabatic_state
from ..local_wave import subcritical
from ..conditions import quartic_leading
from .discretisation import Discretisation
from .stability import onset_load

#: the grid of the starts and of the stability check
START_SPACING = 0.2
#: the estimated relative error of the extrapolated fields is about this times h⁴ (h: the coarse spacing;
#: measured on the Fig 1 case, worst field the decay length); the scene aims at a third of tol
ERROR_CONSTANT = 7e-3
#: the domain of a medium with a quartic first term (an exponential tail over Λ) reaches L = Λ·(REACH_OFFSET +
#: ln(10/tol)/REACH_RATE) + two wavelengths: where cutting the rod changes the fields by less than tol/10 (the decay
#: length, whose fit window ends near 4Λ, the slowest); the doubled-domain estimate of every solve measures what is
#: left, and the solve lengthens the rod when that exceeds tol (benchmarks/RESULTS.md, "Why the constants are what
#: they are")
REACH_OFFSET, REACH_RATE = 2.5, 1.6
#: the far end is quiet when (max|u| there / max|u|)^DOMAIN_POWER <= tol (energy and max|u| change by about its square)
DOMAIN_POWER = 2.0
#: an algebraic tail (a first nonlinear term below the quartic) is cut at this times the distance where the adiabatic
#: amplitude's square has fallen to tol/10 (the doubled-domain estimate then checks what is left; RESULTS.md,
#: "Algebraic tails")
ALGEBRAIC_REACH = 1.5


def asymptotic_estimates(params: Params) -> dict:
    """The asymptotic Λ, ψ and φc for ``params``.

    A medium whose first nonlinear term is quartic (η its effective coefficient, with the geometric
    correction) has the paper's closed forms; ψ is NaN below the asymptotic threshold, Λ infinite for ε = 0.
    Any other (first term c|u|^p, p ≠ 4) is read from its adiabatic state (:mod:`mtlib.methods.adiabatic`):
    ψ the amplitude at the load, Λ the distance over which it falls by e, φc = 2; ``adiabatic`` is then True.

    >>> e = asymptotic_estimates(Params(phi=2.5, eps=0.01, eta=1.0))
    >>> round(e["Lambda"], 3), round(e["phi_c"], 5)
    (34.641, 2.00333)
    >>> e = asymptotic_estimates(Params(phi=2.5, eps=0.1, medium="u**2/2 + u**6/6"))
    >>> e["adiabatic"], round(e["psi"], 4), round(e["Lambda"], 2)
    (True, 0.974, 9.89)
    """
    reason = params.medium_type.supercritical(params)
    if reason and not subcritical(params):
        raise ValueError(reason)
    if reason or not quartic_leading(params):  # a subcritical medium too: its buckled zone ends in a front
        st = adiabatic_state(params)
        return {"Lambda": st.length_to(math.exp(-1)), "psi": float(st.A[0]), "phi_c": 2.0, "eta": math.nan,
                "adiabatic": True}
    f = asymptotic_functions()
    eta = asymptotic_eta(params)
    if params.eps == 0:
        lam, phic = math.inf, 2.0
    else:
        lam = float(f["Lambda"](params.phi, params.eps, eta))
        phic = float(f["phi_c"](params.phi, params.eps, eta))
    psi = math.sqrt(4 * (params.phi - phic) / (3 * eta)) if params.phi > phic else math.nan
    return {"Lambda": lam, "psi": psi, "phi_c": phic, "eta": eta, "adiabatic": False}


def choose_scene(params: Params, tol: float, *, max_length=2e4) -> dict:
    """Domain length and grid for ``params`` at relative accuracy ``tol`` (see the module docstring).

    >>> sc = choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-4)
    >>> round(sc["length"], 1), sc["spacing"], round(choose_scene(Params(phi=2.5, eps=0.1, eta=1.0), 1e-8)["spacing"], 4)
    (125.6, 0.1, 0.0173)
    """
    check_tol(tol)
    est = asymptotic_estimates(params)
    wavelength = 2 * math.pi
    coarse = min(START_SPACING, (tol / ERROR_CONSTANT) ** 0.25)
    extra = {}
    if est["adiabatic"]:
        lam, reach, extra = _adiabatic_reach(params, tol, est)
    else:
        lam, reach = _quartic_reach(params, tol, est)
    length = min(reach + 2 * wavelength, max_length)
    return {"length": float(length), "coarse_spacing": coarse, "spacing": coarse / 2,
            "expected_decay_length": lam, "wavelength": wavelength, "max_length": max_length, **extra}


def _quartic_reach(params, tol, est):
    """(Λ, the distance where the profile has fallen to tol/10) from the paper's decay length."""
    lam = est["Lambda"]
    # Near the onset the decay length is set by the distance to it, not by ε/η: the envelope's
    # curvature term A'² against (φ−2)A²/4 gives a length ~2/√(φ−2), which outgrows √(12η/ε) for
    # φ − 2 ≲ ε/(3η). A domain sized from √(12η/ε) alone is then too short, and its own (L-dependent)
    # onset sits close enough to φ to change the answer; 8/(φ−2) keeps a factor √2 in hand.
    onset_share = 0.0
    if params.phi > 2 and math.isfinite(lam):
        onset_length2 = 8.0 / (params.phi - 2.0)
        onset_share = onset_length2 / (lam**2 + onset_length2)
        lam = math.sqrt(lam**2 + onset_length2)
    return lam, (lam * _reach_in_decay_lengths(tol, onset_share) if math.isfinite(lam) else math.inf)


def _reach_in_decay_lengths(tol, onset_share=0.0):
    """L/Λ of an exponential tail for ``tol`` (see REACH_OFFSET); at loose tol the profile's own fall to tol/10,
    ln(10/tol), is the shorter, except near the onset (``onset_share``: the share 8/(φ−2) of Λ², from 0 to 1, weighs
    the two). There the envelope is flat at the load and takes the shape of a sech further out, so the fit window ends
    later in units of Λ: at 4.5Λ at φ = 2.01, ε = 0.1 and at φ = 2.003, ε = 0.01, against 3.9Λ at φ = 2.5, ε = 0.1.
    Without the weighing a rod of ln(10/tol)·Λ ends too near that window at loose tol, and the solve has to lengthen it
    (benchmarks/RESULTS.md, "Why the constants are what they are"; tested in tests/methods/test_hard_cases.py)."""
    law = REACH_OFFSET + math.log(10 / tol) / REACH_RATE
    return onset_share * law + (1.0 - onset_share) * min(math.log(10 / tol), law)


#: the measured cost of the full numerics, N the scene's points and L its length: about COST_PER_POINT ·
#: (1 + (L/COST_LENGTH)²) s per point (a long rod's Newton needs more steps: its soft decay-length mode), fitted to
#: solves of 3.4e4 … 1e6 points; the prediction is COST_SAFETY times that, as a loaded machine takes up to twice as
#: long (benchmarks/RESULTS.md, "Why the constants are what they are")
COST_PER_POINT, COST_LENGTH, COST_SAFETY = 9e-6, 1e4, 2.0


def predicted_seconds(points: float, length: float) -> float:
    """The measured cost law of the full numerics: the predicted wall time (with its safety factor) of a scene of
    ``points`` grid points on a rod of ``length``."""
    return COST_SAFETY * COST_PER_POINT * points * (1 + (length / COST_LENGTH) ** 2)


def check_budget(params: Params, tol: float, scene: dict, *, time_limit: float, capped: bool) -> None:
    """Refuse up front a scene the solve cannot finish: its decay needs a longer domain than ``max_length``
    (``capped``: the cap is the default one, not the caller's choice — then the far end would stay loud and the
    solve would run for minutes to end unconverged), more grid points than the memory budget, or a predicted
    time (:func:`predicted_seconds`) beyond ``time_limit``. The refusal says which parameter to change and to what.
    """
    lam, L_max, h = scene["expected_decay_length"], scene["max_length"], scene["spacing"]
    q = math.sqrt(params.phi / 2)  # the wave's wavenumber at the load (its local compression P = φ, q² = P/2)
    if q * START_SPACING > 1:
        raise ValueError(f"load phi={params.phi:g} is out of range for the full numerics: its wave (wavenumber "
                         f"sqrt(phi/2) = {q:.3g}) is not resolved by the start grid (spacing {START_SPACING}: q h = "
                         f"{q * START_SPACING:.3g} > 1); allowed: phi <= {2 / START_SPACING**2:g}")
    reach = _reach_in_decay_lengths(tol)
    need = choose_scene(params, tol, max_length=math.inf)["length"] if capped else 0.0
    if need > L_max:
        raise ValueError(f"the decay length Lambda = {lam:.4g} needs a domain of {need:.4g} (where the profile has "
                         f"fallen to tol/10) > max_length = {L_max:g}: the far end would stay loud and the solve run for "
                         f"minutes unconverged; {_shorter_decay(params, (L_max - 2 * scene['wavelength']) / reach)}, "
                         "or raise tol, or pass max_length= (and time_limit=) to run it anyway")
    points = scene["length"] / h
    check_grid(points, what=f"the full numerics' grid (L = {scene['length']:.4g}, h = {h:.3g})",
               fix="raise tol (a coarser grid) or eps (a shorter domain)")
    t = predicted_seconds(points, scene["length"])
    if t > time_limit:
        n_max = points * time_limit / t
        raise ValueError(f"the full numerics' grid of {points:.3g} points (L = {scene['length']:.4g}, h = {h:.3g}) "
                         f"would take ~{t:.3g} s (measured cost law) > time_limit = {time_limit:g} s (at most "
                         f"~{n_max:.3g} points): raise tol or eps, lower eta, or raise time_limit")


def _shorter_decay(params: Params, lam_max: float) -> str:
    """What makes the decay length at most ``lam_max``: Λ = √(12 η_eff/ε) (η_eff the medium's u⁴ coefficient)."""
    eta = asymptotic_eta(params) if quartic_leading(params) else math.nan
    if not (math.isfinite(eta) and eta > 0):
        return f"raise eps (a decay length of at most {lam_max:.4g})"
    if params.eps == 0:
        return (f"eps = 0 has no decay (Lambda infinite): give eps >= {12 * eta / lam_max**2:.3g} (Lambda <= "
                f"{lam_max:.4g})")
    out = f"raise eps to at least {12 * eta / lam_max**2:.3g} or lower the effective eta ({eta:.4g}) to at most " \
          f"{params.eps * lam_max**2 / 12:.3g}"
    if params.us is not None and "us" in params.medium_type.parameters:
        out += f" (the stiffening medium's eta_eff = 2/us**2: us >= {math.sqrt(24 / (params.eps * lam_max**2)):.3g})"
    return out


def _adiabatic_reach(params, tol, est):
    """(Λ, reach, extra scene fields) of a medium without a quartic first term: the domain reaches where the
    adiabatic amplitude has fallen to tol/10 of the load's (a finite buckled zone: its end and an exponential tail
    over its e-folding length Λ; a front: its end and the straight tail's decay; an algebraic tail: where the
    amplitude's square has, :data:`ALGEBRAIC_REACH`)."""
    st = adiabatic_state(params)
    reach = st.length_to(tol / 10)
    if st.tail == "front":  # beyond the front the straight rod under P_f < 2 decays as e^{-x√(2 - P_f)/2}
        reach = st.zone_end + 2 / math.sqrt(max(2 - st.far, 1e-6)) * math.log(10 / tol)
    elif st.tail == "finite zone":  # beyond the zone the rod is nearly straight and u decays exponentially,
        reach = st.zone_end + est["Lambda"] * math.log(10 / tol)  # measured: over about the zone's e-length
    elif st.tail == "algebraic":  # the fields change by about the square of the cut tail's amplitude (DOMAIN_POWER)
        reach = ALGEBRAIC_REACH * st.length_to((tol / 10) ** (1 / DOMAIN_POWER))
    return est["Lambda"], reach, {"tail": st.tail}


def adiabatic_profile(x, phi, eps, eta, spacing=0.0, *, onset=2.0, stretch=1.0, amplitude_cap=None) -> dict:
    """The buckled state in the local (adiabatic) approximation, sampled at ``x``: a start that has
    the right phase over hundreds of wavelengths.

    A wave A sin θ(x) under the local compression P(x) = φ − ε∫₀ˣ v has the energy per unit length
    ¼A²(Q² + 1 − P Q) + (3/32)ηA⁴ (Q = q² in the continuum), so Q = P/2 and A² = (4/3η)(P²/4 − 1);
    the mean shortening ⟨½u'²⟩ = ¼qA² then closes P'' = εP(P²/4 − 1)/(6η), whose solution decaying
    to P = 2 is exact in closed form: (P−2)/(P+2) = r₀ e^{−x/ℓ}, r₀ = (φ−2)/(φ+2), ℓ = √(3η/ε)
    (so A ∝ e^{−x/Λ}, Λ = 2ℓ = √(12η/ε), the paper's decay length, with A(0)² = 16r₀/(3η(1−r₀)²)).

    Why this and not ψe^{−x/Λ} sin x: the local wavenumber runs from √(φ/2) at the load to 1 in the
    tail, and on a grid of spacing h the discrete wave has (4/h²)sin²(qh/2) = Q instead of q² = Q:
    a fixed q = 1 is out of phase by O(Λ) radians when Λ ≫ 1, which Newton can only unwind one
    damped step at a time (the cause of the non-convergence at ε/η = 1e-4). ``spacing`` > 0 gives the
    grid's own wavenumber; ``stretch`` multiplies ℓ (a longer-decaying start); ``onset`` is used just
    above a discrete onset below 2 (r₀ from φ − onset then); ``amplitude_cap`` bounds A (a stiffening
    medium's singular strain).

    >>> a = adiabatic_profile(np.array([0.0, 10.0]), 2.5, 0.01, 1.0)
    >>> round(float(a["A"][0]), 4), round(float(a["q"][0]), 4), round(a["decay_length"], 2)
    (0.866, 1.118, 34.64)
    """
    x = np.asarray(x, dtype=float)
    r, ell = _closed_form_r(x, phi, eps, eta, onset, stretch)
    P = 2 * (1 + r) / (1 - r)
    A = np.sqrt(16 * r / (3 * eta)) / (1 - r)
    if amplitude_cap is not None:
        A = np.minimum(A, amplitude_cap)
    return _wave(x, P, A, spacing) | {"decay_length": 2 * ell}


def _closed_form_r(x, phi, eps, eta, onset=2.0, stretch=1.0):
    """(r = (P − 2)/(P + 2) at x, ℓ) of :func:`adiabatic_profile`'s closed form: r = r₀ e^{−x/ℓ}."""
    excess = max(phi - 2.0, phi - onset, 1e-8)
    ell = stretch * math.sqrt(3 * eta / eps) if eps > 0 else math.inf
    return excess / (4.0 + excess) * np.exp(-x / ell), ell


def adiabatic_start(d: Discretisation, params: Params, est: dict, onset: float, stretch=1.0):
    """The adiabatic profile on d's grid as an optimisation vector (mirrored for the symmetric problem)."""
    limit = params.medium_type.strain_limit(params)
    cap = 0.8 * limit if limit is not None else None
    prof = adiabatic_start_profile(params, est, d.x, d.h, d.length, onset=onset, stretch=stretch, amplitude_cap=cap)["u"]
    if d.problem == "symmetric":
        prof = prof + prof[::-1]
    return d.unknowns(prof, d.straight()[-1] if d.free_shift else 0.0)


def adiabatic_start_profile(params, est, x, spacing, length, *, onset=2.0, stretch=1.0, amplitude_cap=None) -> dict:
    """The adiabatic profile at ``x``: the quartic closed form, or the medium's tabulated adiabatic state."""
    if not est["adiabatic"]:
        return adiabatic_profile(x, params.phi, _eps_for_scene(params, est, length), est["eta"], spacing,
                                 onset=onset, stretch=stretch, amplitude_cap=amplitude_cap)
    scene_params = params if params.eps > 0 else replace(params, eps=_eps_for_scene(params, est, length))
    st = adiabatic_state(scene_params, onset=min(onset, 2.0), stretch=stretch)
    A = st.amplitude(x)
    if amplitude_cap is not None:
        A = np.minimum(A, amplitude_cap)
    return _wave(x, st.compression(x), A, spacing)


def _wave(x, P, A, spacing) -> dict:
    """u = A sin θ with the local wavenumber of the compression P (the grid's own for ``spacing`` > 0)."""
    q = _grid_wavenumber(P, spacing)
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(x))]) if x.size > 1 else 0 * x
    return {"u": A * np.sin(theta), "A": A, "q": q, "theta": theta, "P": P}


def _grid_wavenumber(P, spacing):
    """The local wavenumber of the compression P: q² = Q = P/2, or on a grid of that ``spacing`` (4/h²)sin²(qh/2) = Q."""
    if spacing > 0:
        return (2 / spacing) * np.arcsin(np.minimum(0.5 * spacing * np.sqrt(P / 2), 1.0))
    return np.sqrt(P / 2)


def _compression(params, est, x, length):
    """The adiabatic compression P(x) alone (of :func:`profile`, without its amplitude and phase)."""
    if not est["adiabatic"]:
        r, _ = _closed_form_r(x, params.phi, _eps_for_scene(params, est, length), est["eta"])
        return 2 * (1 + r) / (1 - r)
    scene_params = params if params.eps > 0 else replace(params, eps=_eps_for_scene(params, est, length))
    return adiabatic_state(scene_params).compression(x)


def _eps_for_scene(params, est, length):
    # without coupling (ε = 0) nothing sets a decay length: use one that fits the domain
    if params.eps > 0:
        return params.eps
    return 12 * (est["eta"] if not est["adiabatic"] else 1.0) / (length / 4) ** 2


def phase_warp(params, est, h_from, h_to):
    """A map X(x) with u_to(x) ≈ u_from(X(x)): the same phase on two grids whose discrete waves differ.

    Each grid's wave obeys (4/h²)sin²(qh/2) = Q(x) (see ``adiabatic_profile``), so a profile copied
    point by point between grids h and h/2 slips by O(h²)·L radians — many wavelengths on a long rod.
    Q(x) from the adiabatic profile is enough: the ratio q_to/q_from depends on Q only weakly.
    Returns None when the spacings agree (nothing to correct).
    """
    if abs(h_from - h_to) <= 1e-12 * h_to:
        return None

    def warp(x):
        P = _compression(params, est, x, max(float(x[-1]), 1.0))
        ratio = _grid_wavenumber(P, h_to) / _grid_wavenumber(P, h_from)
        return x[0] + np.concatenate([[0.0], np.cumsum(0.5 * (ratio[1:] + ratio[:-1]) * np.diff(x))])

    return warp


def compression_reach(params: Params, stretch_modulus: float, tol: float) -> float:
    """The length a compressible rod's onset mode needs. Near onset its envelope is Airy's, Ai((x − x_t)/w) with
    w = (2ℓ_c)^{1/3}, ℓ_c = √(μ/ε), turning at x_t = |a'₁| w (:mod:`mtlib.symbolic.compression`): the rod reaches to
    where (2/3) z^{3/2} = ln(10/tol), the mode fallen to tol/10; 0 well above onset (``AIRY_NEAR``). The default
    scene's rod is too short for the onset's Airy law, this reach is not (benchmarks/RESULTS.md, "Why the constants
    are what they are")."""
    if params.eps <= 0:
        return math.inf
    ell = math.sqrt(stretch_modulus / params.eps)
    w = (2 * ell) ** (1 / 3)
    if params.phi > 2 + AIRY_NEAR * 2 ** (4 / 3) * AIRY_TURNING * ell ** (-2 / 3):  # well above onset: the buckled
        return 0.0                                                                     # zone's reach (the default)
    z = (1.5 * math.log(10 / tol)) ** (2 / 3)
    return AIRY_TURNING * w + z * w


#: |a'₁|, the first zero of Ai' (mtlib.symbolic.compression.onset_airy)
AIRY_TURNING = 1.0187929716474710
#: the Airy reach is taken up to this many times the onset's excess 2^{4/3}|a'₁| ℓ_c^{-2/3} above 2 (at and below onset,
#: the straight rod's threshold and the weakly buckled states; above it the buckled zone, which the default scene and
#: the domain estimate size, reaches less far: at Fig 1's φ = 2.5 and μ = 1e8 the Airy reach makes the solve 2.4x dearer)
AIRY_NEAR = 4.0


def intervals(length, spacing):
    return max(8, int(math.ceil(length / spacing)))


@lru_cache(maxsize=256)
def _onset_of(params_at_zero_load: Params, length: float, intervals: int, scene, stretch_modulus=None) -> float:
    return onset_load(Discretisation(params_at_zero_load, length, intervals, scene, stretch_modulus=stretch_modulus))


def cached_onset(params: Params, length, intervals, scene="one_end", stretch_modulus=None) -> float:
    """``onset_load`` of a grid of the ``scene`` (a Scene, or a problem name with ``stretch_modulus``), cached: it does
    not depend on φ (H(φ) = A − φK at u = 0), so a load sweep or a continuation on one scene computes it once."""
    return _onset_of(replace(params, phi=0.0), float(length), int(intervals), scene, stretch_modulus)


def discrete_onset(params: Params, length: float, spacing: float, problem="one_end") -> float:
    """The onset load of the straight rod on the grid (length, spacing): see ``onset_load``."""
    return onset_load(Discretisation(params, length, intervals(length, spacing), problem))


def natural_spline(x, u):
    """The natural cubic spline through (x, u), as a function of the points to evaluate it at: scipy's
    ``CubicSpline(x, u, bc_type="natural")``, and on a uniform grid (every grid of the full numerics) the same
    spline from one tridiagonal solve (LAPACK dptsv) and a vectorised evaluation, 5x faster on 333 nodes (32 against
    150 µs; the same values to 5e-16): moving a profile between grids is a part of every solve."""
    x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
    steps = np.diff(x)
    H = float(steps.mean()) if steps.size else 0.0
    if u.size < 4 or not (np.ptp(steps) <= 1e-9 * H and H > 0):
        return CubicSpline(x, u, bc_type="natural")
    M = np.zeros(u.size)  # the second derivatives at the nodes; zero at both ends (natural)
    rhs = (6.0 / H**2) * (u[2:] - 2.0 * u[1:-1] + u[:-2])
    *_, M[1:-1], info = lapack.dptsv(np.full(u.size - 2, 4.0), np.ones(u.size - 3), rhs)
    if info != 0:  # pragma: no cover - the matrix is diagonally dominant
        return CubicSpline(x, u, bc_type="natural")
    x0, last = float(x[0]), u.size - 2

    def evaluate(xs):
        s = (np.asarray(xs, dtype=float) - x0) / H
        j = np.clip(np.floor(s).astype(np.intp), 0, last)
        t = s - j
        w = 1.0 - t
        return w * u[j] + t * u[j + 1] + (H * H / 6.0) * ((w * w - 1.0) * w * M[j] + (t * t - 1.0) * t * M[j + 1])

    return evaluate


def resample(x_from, u_from, d: Discretisation, warp=None, *, from_both_ends=True):
    """Interpolate a profile onto d's grid (zero beyond its end: the far field is quiet).

    ``warp`` (from ``phase_warp``) maps d's nodes to the points of the source profile that carry
    the same phase; for the symmetric problem it is applied from each end towards the middle.
    """
    spline = natural_spline(x_from, u_from)
    xs = d.x
    if warp is not None:
        if d.problem == "symmetric" and from_both_ends:
            half = d.x <= d.length / 2
            xs = np.empty_like(d.x)
            xs[half] = warp(d.x[half])
            xs[~half] = x_from[-1] - warp((d.length - d.x[~half])[::-1])[::-1]
        else:
            xs = warp(d.x)
    inside = (xs >= x_from[0]) & (xs <= x_from[-1])
    u = np.where(inside, spline(np.clip(xs, x_from[0], x_from[-1])), 0.0)
    return d.unknowns(u)


def extend(x_from, u_from, d: Discretisation, warp=None):
    """Start for a longer domain: the one-end profile continued by zero; for the symmetric problem
    the half at x = 0 placed at both ends with the original parity (mirror-symmetric or not)."""
    if d.problem != "symmetric":
        return resample(x_from, u_from, d, warp)
    length = x_from[-1]
    half = x_from <= length / 2
    parity = 1.0 if np.sum(u_from * u_from[::-1]) >= 0 else -1.0
    left = d.full_u(resample(x_from[half], u_from[half], d, warp, from_both_ends=False))
    return d.unknowns(left + parity * left[::-1])
