"""Physical units: from a microtubule in a cell (SI inputs) to the model's ε, η, φ, and back.

The model measures lengths in ℓ0 = (κ/α⊥)^¼ and forces in f0 = (κα⊥)^½. The transverse
coupling of a rod to an elastic medium of shear modulus G depends on the wavelength λ of the
displacement it imposes, α⊥ = 4πG / ln(λ/a) with a small-scale cut-off a, while the buckling
wavelength itself is λ = 2πℓ0 = 2π(κ/α⊥)^¼. The two are solved together
(:func:`medium_scales`): with s = ln(λ/a) the condition reads s − ¼ ln s = ln(C/a),
C = 2π(κ/4πG)^¼, whose left side increases for s > ¼, so there is one physical root, found by
``scipy.optimize.brentq`` on a bracket that always contains it.

Dimensionless numbers: ε = α∥/α⊥ (α∥ given directly, or as an ``attachment`` fraction of its
upper bound 2πG/ln(λ/a) = α⊥/2, so ε = attachment/2), η = βℓ0²/α⊥, φ = f/f0. The linear
threshold is fc = 2 f0 = 8π²κ/λ².

>>> s = medium_scales(kappa=2e-23, G=1e3, a=10e-9)
>>> round(s.wavelength * 1e6, 2), round(s.ell0 * 1e6, 3), round(s.fc * 1e12)
(1.9, 0.302, 438)
>>> d = s.to_dimensionless(attachment=0.02, beta=s.alpha_perp / s.ell0**2, force=1.25 * s.fc)
>>> round(d["eps"], 6), round(d["eta"], 6), round(d["phi"], 6)
(0.01, 1.0, 2.5)
>>> round(s.length(34.64) * 1e6, 1)       # the asymptotic decay length √(12η/ε) ℓ0, in µm
10.5
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..model.params import MAGNITUDE, PHI_MAX, check_number
from .profile import axial_force  # the one definition of the force along the rod

#: default cut-off a: the order of a microtubule's radius (outer radius ≈ 12.5 nm); the paper's
#: own compressibility estimate uses a radius of 10 nm. λ depends on a only as ln(λ/a)^¼.
DEFAULT_CUTOFF = 10e-9

#: λ/a must be at least e (ln(λ/a) ≥ 1): α⊥ = 4πG/ln(λ/a) is the leading term of an expansion in
#: 1/ln(λ/a), meaningless when the cut-off is comparable to the wavelength.
MIN_LOG_RATIO = 1.0


#: an SI input's magnitude lies within [1/SI_MAGNITUDE, SI_MAGNITUDE] (or is 0 where allowed): every physical value
#: (κ ~ 1e-23 N m², G ~ 1e3 Pa, a ~ 1e-8 m, β ~ 1e16 N/m⁴, f ~ 1e-12 N) is far inside, and products of a few such
#: numbers stay finite, normal doubles (κ = G = 1e-320 would break the root's self-check)
SI_MAGNITUDE = 1e100


def _positive(name: str, value, *, allow_zero: bool = False, unit: str = "", upper: float | None = None) -> float:
    """``value`` as a float, or a ValueError naming the parameter, its value and the allowed range."""
    rng = f"{name} {'>=' if allow_zero else '>'} 0" + (f" and <= {upper:g}" if upper is not None else "")
    rng += f" (a finite number{', in ' + unit if unit else ''})"
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name}={value!r} is not a number; allowed: {rng}") from None
    if not math.isfinite(val) or (val < 0 if allow_zero else val <= 0) or (upper is not None and val > upper):
        raise ValueError(f"parameter {name}={val} is out of range; allowed: {rng}")
    if unit and (val > SI_MAGNITUDE or 0 < val < 1 / SI_MAGNITUDE):  # an SI quantity (a dimensionless one is free)
        raise ValueError(f"parameter {name}={val!r} is out of range; allowed: {'0 or ' if allow_zero else ''}"
                         f"{1 / SI_MAGNITUDE:g} <= {name} <= {SI_MAGNITUDE:g}{' ' + unit if unit else ''} (what a double "
                         "holds in products of a few such numbers)")
    return val


#: the magnitude bounds of the dimensionless numbers, the same as :class:`mtlib.model.Params` holds them to (unbounded,
#: ``mtlib units --eta 1e308`` would overflow β = η α⊥/ℓ0² and print β = null)
_DIMENSIONLESS = {"eps": (1 / MAGNITUDE, MAGNITUDE), "eta": (1 / MAGNITUDE, MAGNITUDE), "phi": (1 / MAGNITUDE, PHI_MAX)}


def _dimensionless(name: str, value, *, source: str = "", zero: bool = True, upper: float | None = None) -> float:
    """A dimensionless ε, η or φ, given or derived (``source``: the SI inputs it came from), within the bounds Params
    holds it to (:func:`mtlib.model.params.check_number`); else a ValueError naming it."""
    rng = f"{name} {'>=' if zero else '>'} 0" + (f" and <= {upper:g}" if upper is not None else "") + " (a finite number)"
    try:
        val = check_number(name, value, low=0.0, low_open=not zero, allowed=rng, magnitude=_DIMENSIONLESS[name],
                           zero=zero)
    except ValueError as exc:
        if not source:
            raise
        raise ValueError(f"{source} gives {exc}") from None
    if upper is not None and val > upper:
        raise ValueError(f"parameter {name}={val} is out of range; allowed: {rng}")
    return val


@dataclass(frozen=True)
class MediumScales:
    """The self-consistent scales of a rod (κ) in a medium (G, cut-off a); SI units throughout.

    ``alpha_perp`` α⊥ [Pa = N/m²], ``ell0`` ℓ0 [m], ``wavelength`` λ = 2πℓ0 [m], ``f0`` [N],
    ``fc`` = 2 f0 [N], ``log_ratio`` ln(λ/a), ``iterations`` of the root finder.
    """

    kappa: float
    G: float
    a: float
    alpha_perp: float
    ell0: float
    wavelength: float
    f0: float
    fc: float
    log_ratio: float
    iterations: int

    @property
    def alpha_par_max(self) -> float:
        """Upper bound of the longitudinal coupling, 2πG/ln(λ/a) = α⊥/2 (a fully attached rod) [Pa]."""
        return 2 * math.pi * self.G / self.log_ratio

    def length(self, dimensionless: float) -> float:
        """A length in units of ℓ0 (e.g. a decay length Λ) → metres; numbers or numpy arrays."""
        return dimensionless * self.ell0

    def force(self, phi: float) -> float:
        """A force in units of f0 (e.g. φ) → newtons; numbers or numpy arrays."""
        return phi * self.f0

    def to_dimensionless(self, *, alpha_par=None, attachment=None, beta=None, force=None) -> dict:
        """ε, η, φ from whichever of α∥ [Pa] (or ``attachment`` ∈ [0, 1]), β [N/m⁴], f [N] are given.

        >>> s = medium_scales(2e-23, 1e3)
        >>> s.to_dimensionless(attachment=1.0)["eps"]
        0.5
        >>> s.to_dimensionless(alpha_par=1e3, attachment=0.5)
        Traceback (most recent call last):
        ...
        ValueError: give either alpha_par or attachment, not both
        """
        out = {}
        if alpha_par is not None and attachment is not None:
            raise ValueError("give either alpha_par or attachment, not both")
        if attachment is not None:
            alpha_par = _positive("attachment", attachment, allow_zero=True, upper=1.0) * self.alpha_par_max
        if alpha_par is not None:
            alpha_par = _positive("alpha_par", alpha_par, allow_zero=True, unit="Pa")
            if alpha_par > self.alpha_par_max * (1 + 1e-12):
                raise ValueError(f"parameter alpha_par={alpha_par:g} Pa is out of range; allowed: 0 <= alpha_par <= "
                                 f"2πG/ln(λ/a) = {self.alpha_par_max:.4g} Pa (full attachment)")
            out["eps"] = _dimensionless("eps", alpha_par / self.alpha_perp, source=f"alpha_par={alpha_par:g} Pa")
        if beta is not None:
            beta = _positive("beta", beta, unit="N/m^4")
            out["eta"] = _dimensionless("eta", beta * self.ell0**2 / self.alpha_perp, source=f"beta={beta:g} N/m^4",
                                        zero=False)
        if force is not None:
            force = _positive("force", force, allow_zero=True, unit="N")
            out["phi"] = _dimensionless("phi", force / self.f0, source=f"force={force:g} N")
        return out

    def to_physical(self, *, eps=None, eta=None, phi=None) -> dict:
        """α∥ [Pa], attachment fraction, β [N/m⁴], f [N] from whichever of ε, η, φ are given.

        >>> s = medium_scales(2e-23, 1e3)
        >>> p = s.to_physical(eps=0.01, eta=1.0, phi=2.5)
        >>> round(p["attachment"], 6), round(p["force"] / s.fc, 6)
        (0.02, 1.25)
        """
        out = {}
        if eps is not None:
            eps = _dimensionless("eps", eps, upper=0.5)
            out.update(alpha_par=eps * self.alpha_perp, attachment=eps * self.alpha_perp / self.alpha_par_max)
        if eta is not None:
            out["beta"] = _dimensionless("eta", eta, zero=False) * self.alpha_perp / self.ell0**2
        if phi is not None:
            out["force"] = _dimensionless("phi", phi) * self.f0
        for key, val in out.items():  # within the bounds every product of a few such numbers is finite: checked
            if not math.isfinite(val):
                raise ValueError(f"{key} = {val} is not finite for eps={eps}, eta={eta}, phi={phi} with these scales; "
                                 "allowed: values whose SI equivalents a double holds")
        return out

    def stretch_modulus(self, youngs_modulus, radius, inner_radius=0.0) -> float:
        """The dimensionless stretch modulus μ/(α⊥ℓ0²) = μ/f0 of a rod of Young's modulus E [Pa] and radii [m]
        (``mtlib.solve(..., stretch_modulus=)``); its compression decays over √(μ̃/ε) ℓ0 = √(μ/α∥).

        >>> s = medium_scales(2e-23, 1e3)
        >>> mu = s.stretch_modulus(1e9, 10e-9)
        >>> round(mu), round(s.length((mu / 0.01) ** 0.5) / compressibility_length(0.01 * s.alpha_perp, 1e9, 10e-9), 12)
        (1435, 1.0)
        """
        return rod_stretch_modulus(youngs_modulus, radius, inner_radius) / self.f0

    def summary(self) -> dict:
        """Plain dict of every field (SI) plus ``alpha_par_max``."""
        return dict(asdict(self), alpha_par_max=self.alpha_par_max)


def medium_scales(kappa, G, a=DEFAULT_CUTOFF, *, xtol: float = 1e-14) -> MediumScales:
    """Solve α⊥ = 4πG/ln(λ/a), λ = 2π(κ/α⊥)^¼ together for a rod of bending rigidity κ [N m²].

    ``G`` is the medium's shear modulus [Pa], ``a`` the small-scale cut-off [m].

    >>> s = medium_scales(2e-23, 1e3, 10e-9)
    >>> round(s.alpha_perp), round(s.log_ratio, 3)
    (2395, 5.247)
    >>> medium_scales(2e-23, 1e3, a=5e-6)
    Traceback (most recent call last):
    ...
    ValueError: parameter a=5e-06 m is out of range: no self-consistent wavelength λ >= e·a exists for kappa=2e-23 N m², G=1000 Pa; allowed: a <= 4.62e-07 m
    """
    from scipy.optimize import brentq

    kappa = _positive("kappa", kappa, unit="N m^2")
    G = _positive("G", G, unit="Pa")
    a = _positive("a", a, unit="m")
    # λ = C · ln(λ/a)^¼; with s = ln(λ/a): s − ¼ ln s = b, b = ln(C/a)
    C = 2 * math.pi * (kappa / (4 * math.pi * G)) ** 0.25
    b = math.log(C / a)
    s_min = MIN_LOG_RATIO  # > ¼, where s − ¼ ln s is increasing: one root above it, if any
    g = lambda s: s - 0.25 * math.log(s) - b  # noqa: E731
    if g(s_min) > 0:
        a_max = C * s_min**0.25 / math.exp(s_min)
        raise ValueError(f"parameter a={a:g} m is out of range: no self-consistent wavelength λ >= e·a exists for "
                         f"kappa={kappa:g} N m², G={G:g} Pa; allowed: a <= {a_max:.3g} m")
    # g(2b + 1) > 0 because ¼ ln(2b + 1) <= b/2 (ln x <= x − 1): the bracket always holds the root
    s, info = brentq(g, s_min, 2 * b + 1, xtol=xtol, rtol=1e-15, full_output=True)
    if not info.converged or abs(g(s)) > 1e-10 * max(1.0, b):
        raise RuntimeError(f"self-consistency of λ did not converge: {info.flag}, residual {g(s):.3g}")
    alpha_perp = 4 * math.pi * G / s
    ell0 = (kappa / alpha_perp) ** 0.25
    wavelength = 2 * math.pi * ell0
    # the root must reproduce its own definition (guards against a wrong algebraic rearrangement)
    assert math.isclose(math.log(wavelength / a), s, rel_tol=1e-9)
    f0 = math.sqrt(kappa * alpha_perp)
    return MediumScales(kappa=kappa, G=G, a=a, alpha_perp=alpha_perp, ell0=ell0, wavelength=wavelength, f0=f0,
                        fc=2 * f0, log_ratio=s, iterations=int(info.iterations))


def _tube(youngs_modulus, radius, inner_radius):
    """Validated (E, r, r_i) of a (possibly hollow) rod."""
    E = _positive("youngs_modulus", youngs_modulus, unit="Pa")
    r = _positive("radius", radius, unit="m")
    ri = _positive("inner_radius", inner_radius, allow_zero=True, unit="m")
    if ri >= r:
        raise ValueError(f"parameter inner_radius={ri:g} m is out of range; allowed: 0 <= inner_radius < radius={r:g} m")
    return E, r, ri


def rod_stretch_modulus(youngs_modulus, radius, inner_radius=0.0) -> float:
    """μ = E·A [N] of a rod of Young's modulus E [Pa], cross-section A = π(r² − r_i²) [m²].

    >>> round(rod_stretch_modulus(1e9, 10e-9) * 1e7, 4)
    3.1416
    """
    E, r, ri = _tube(youngs_modulus, radius, inner_radius)
    return E * math.pi * (r**2 - ri**2)


def rod_bending_rigidity(youngs_modulus, radius, inner_radius=0.0) -> float:
    """κ = E·I [N m²] with I = π(r⁴ − r_i⁴)/4, a consistency check on κ, E and the radii.

    >>> round(rod_bending_rigidity(1e9, 12.5e-9, 7.5e-9) * 1e23, 2)   # a hollow microtubule
    1.67
    """
    E, r, ri = _tube(youngs_modulus, radius, inner_radius)
    return E * math.pi * (r**4 - ri**4) / 4


def compressibility_length(alpha_par, youngs_modulus, radius, inner_radius=0.0) -> float:
    """√(μ/α∥) [m]: over this length the compression of an unbuckled, extensible rod decays.

    >>> round(compressibility_length(1e3, 1e9, 10e-9) * 1e6, 1)   # the paper's "≈ 10 µm"
    17.7
    """
    alpha_par = _positive("alpha_par", alpha_par, unit="Pa")
    return math.sqrt(rod_stretch_modulus(youngs_modulus, radius, inner_radius) / alpha_par)


def eta_from_onset_strain(strain, stiffening=1.0) -> float:
    """η at which the quartic medium's stiffness W'(u)/u = 1 + ηu² has risen by ``stiffening`` at u = ``strain``.

    The local strain of the medium is ≈ ũ (the dimensionless displacement), so a network that
    stiffens by a fraction s at strain γ has η ≈ s/γ².

    >>> round(eta_from_onset_strain(0.1), 9), round(eta_from_onset_strain(0.2, stiffening=0.1), 9)
    (100.0, 2.5)
    """
    gamma = _positive("strain", strain)
    return _positive("stiffening", stiffening) / gamma**2


def physical_problem(kappa, G, a=DEFAULT_CUTOFF, *, alpha_par=None, attachment=None, beta=None, eta=None,
                     force=None, force_ratio=None, youngs_modulus=None, radius=None, inner_radius=0.0) -> dict:
    """Everything about one physical situation: the scales, ε, η, φ and lengths in µm.

    Give the longitudinal coupling as ``alpha_par`` [Pa] or ``attachment`` ∈ [0, 1]; the
    nonlinearity as ``beta`` [N/m⁴] or ``eta`` directly; the load as ``force`` [N] or
    ``force_ratio`` f/fc. With ``youngs_modulus`` and ``radius`` the compressibility length is added.
    The returned dict holds the :class:`MediumScales` (``scales``), the dimensionless ``eps``,
    ``eta``, ``phi`` (those that follow from the inputs), ``asymptotic_decay_length`` Λ = √(12η/ε)
    and its value in µm, and ``compressibility_length_um``.

    >>> p = physical_problem(2e-23, 1e3, attachment=0.02, eta=1.0, force_ratio=1.25,
    ...                      youngs_modulus=1e9, radius=10e-9)
    >>> round(p["phi"], 3), round(p["asymptotic_decay_length"], 2), round(p["asymptotic_decay_length_um"], 1)
    (2.5, 34.64, 10.5)
    >>> round(p["compressibility_length_um"])
    115
    """
    s = medium_scales(kappa, G, a)
    if beta is not None and eta is not None:
        raise ValueError("give either beta or eta, not both")
    if force is not None and force_ratio is not None:
        raise ValueError("give either force or force_ratio, not both")
    if force_ratio is not None:
        ratio = _positive("force_ratio", force_ratio, allow_zero=True)
        _dimensionless("phi", 2 * ratio, source=f"force_ratio={ratio:g}")  # φ = f/f0 = 2 f/fc, checked in its terms
        force = ratio * s.fc
    out = dict(scales=s, **s.to_dimensionless(alpha_par=alpha_par, attachment=attachment, beta=beta, force=force))
    if eta is not None:
        out["eta"] = _dimensionless("eta", eta, zero=False)
    out.update(s.to_physical(eps=out.get("eps"), eta=out.get("eta"), phi=out.get("phi")))
    if out.get("eps") and out.get("eta"):
        lam = math.sqrt(12 * out["eta"] / out["eps"])
        out.update(asymptotic_decay_length=lam, asymptotic_decay_length_um=s.length(lam) * 1e6)
    if youngs_modulus is not None or radius is not None:
        if youngs_modulus is None or radius is None:
            raise ValueError("the compressibility length needs both youngs_modulus and radius")
        if not out.get("alpha_par"):
            raise ValueError("the compressibility length needs alpha_par > 0 (or attachment > 0)")
        out["compressibility_length_um"] = compressibility_length(out["alpha_par"], youngs_modulus, radius,
                                                                  inner_radius) * 1e6
        out["stretch_modulus"] = s.stretch_modulus(youngs_modulus, radius, inner_radius)
    return out


def compressive_force_profile(solution):
    """The compressive force N(x)/f0 = φ − ε∫₀ˣ v dy carried by the rod (x in ℓ0).

    The medium takes up the rod's axial load through the longitudinal coupling ε·v, so N falls
    from φ at the load towards the threshold φc far away, where the rod is straight again.
    Returns (x, N) on the solution's grid (:func:`mtlib.analysis.axial_force`).

    >>> import mtlib
    >>> x, N = compressive_force_profile(mtlib.solve(phi=2.5, eps=0.01, eta=1.0, method="variational"))
    >>> round(float(N[0]), 3), round(float(N[-1]), 2)
    (2.5, 2.0)
    """
    return solution.x, axial_force(solution)
