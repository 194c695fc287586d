"""The parameters of one problem, validated once: :class:`Params`, and the checks every entry point shares.

>>> Params(phi=2.5, eps=0.1, eta=1.0).medium_type.name
'quartic'
>>> check_tol(0.0)
Traceback (most recent call last):
...
ValueError: parameter tol=0.0 is out of range; allowed: 1e-13 <= tol < 1 (a relative accuracy a double can verify)

**Magnitudes.** A double holds 2.2e-308 … 1.8e308, and the package's formulas take up to third powers of the
parameters in one product (ψ⁴ ∝ (φ/η)², Λ² = 12η/ε, E ∝ φ²Λ/η, η_eff = 2/us²): every parameter's magnitude is
therefore kept within [1e-100, 1e100] (zero allowed where it means something: φ, ε and a medium's own
parameters), so that such products stay finite, normal numbers. Without them (Fig 1 values otherwise) the
asymptotic formulas overflow at η >= 1e160, ε <= 1e-200 and φ >= 1e100, the variational root solve fails at
ε = 1e308, and the envelope model's factorisation is singular at ε = 1e308 (at φ = 1e308 it died with SIGSEGV). The load has a tighter bound, φ <= 1e6: the buckled wave's wavenumber √(φ/2) is then 700 per ℓ0,
far beyond what any of the package's grids resolves (the envelope's Newton stops converging between φ = 1e6 and
1e10). The strain scale ``us`` is within [1e-50, 1e50] (so that η_eff = 2/us² is within the η range). What a
scene can hold — its grid against the memory and time budgets — is each method's check (:func:`check_grid`).
"""
from __future__ import annotations

import math
import numbers
import os
import struct
from dataclasses import dataclass
from dataclasses import fields as dataclass_fields

from .energy import PARAMETER_SYMBOLS
from .medium import Medium, parse

__all__ = ["Params", "PARAMETER_FIELDS", "NUMERIC_PARAMETERS", "check_number", "check_tol", "check_grid", "check_points_per_wavelength", "MAGNITUDE", "PHI_MAX", "US_RANGE", "TOL_MIN",
           "MAX_GRID_POINTS"]

#: every parameter's magnitude lies in [1/MAGNITUDE, MAGNITUDE] (or is 0 where allowed): see the module docstring
MAGNITUDE = 1e100
#: the largest load (the wavenumber √(φ/2) of the buckled wave stays within what a grid can resolve)
PHI_MAX = 1e6
#: the strain scale's range: η_eff = 2/us² stays within [1/MAGNITUDE, MAGNITUDE]
US_RANGE = (1e-50, 1e50)
#: the smallest tolerance: below ~1e-13 the package's error estimates (differences of grid levels, sums of
#: 1e4–1e6 terms each rounded to 2.2e-16) are round-off themselves, so a tighter tol could never be verified
TOL_MIN = 1e-13
#: the memory budget of one grid or sampled profile: 2e7 points (160 MB a float array; a solve holds ~10 such
#: arrays and the banded factors, ~2 GB)
MAX_GRID_POINTS = 2e7


#: ``MTLIB_PERTURB_INPUTS=1`` in the environment (read at import): every nonzero parameter of a :class:`Params` has the
#: lowest 6 bits of its mantissa set to a fixed pattern, a relative change of at most 2⁻⁴⁶ ≈ 1.4e-14, the same however
#: often a Params is rebuilt (the map is idempotent). ``make test-portable`` runs the notebooks so: a printed number or
#: an assert that changes under it depends on round-off.
PERTURB_INPUTS = os.environ.get("MTLIB_PERTURB_INPUTS", "") not in ("", "0")
_PERTURB_BITS, _PERTURB_PATTERN = 0x3F, 0x2D


def perturbed(value: float) -> float:
    """``value`` with the lowest 6 bits of its mantissa set to 101101 (0 and subnormals unchanged): see
    ``PERTURB_INPUTS``.

    >>> perturbed(2.5) != 2.5, abs(perturbed(2.5) / 2.5 - 1) < 1.5e-14, perturbed(perturbed(0.1)) == perturbed(0.1)
    (True, True, True)
    """
    if value == 0.0 or not math.isfinite(value) or abs(value) < 2.3e-308:
        return value
    (bits,) = struct.unpack("<q", struct.pack("<d", value))
    return struct.unpack("<d", struct.pack("<q", (bits & ~_PERTURB_BITS) | _PERTURB_PATTERN))[0]


def check_number(name: str, value, *, low=None, low_open=False, allowed: str, magnitude=(1 / MAGNITUDE, MAGNITUDE),
                 zero=True) -> float:
    """Return ``value`` as a float, or raise a ValueError that says what to change.

    ``magnitude`` = (smallest, largest) |value| a double and the scene hold (``zero``: 0 itself is allowed)."""
    if isinstance(value, bool):
        raise ValueError(f"parameter {name}={value!r} is not a number; allowed: {allowed}")
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name}={value!r} is not a number; allowed: {allowed}") from None
    if not math.isfinite(val):
        raise ValueError(f"parameter {name}={val} is not finite; allowed: {allowed}")
    if low is not None and (val <= low if low_open else val < low):
        raise ValueError(f"parameter {name}={val} is out of range; allowed: {allowed}")
    small, large = magnitude
    if abs(val) > large or (abs(val) < small and not (zero and val == 0)):
        zero_text = "0 or " if zero else ""
        raise ValueError(f"parameter {name}={val!r} is out of range; allowed: {zero_text}{small:g} <= |{name}| <= "
                         f"{large:g} (what a double and the scene hold: see mtlib.model.params)")
    return val


def check_tol(tol) -> float:
    """The target relative accuracy ``tol``, checked: TOL_MIN = 1e-13 <= tol < 1 (the one check every method
    shares; below 1e-13 no error estimate of the package can tell the error from round-off)."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (TOL_MIN <= tol < 1):
        raise ValueError(f"parameter tol={tol!r} is out of range; allowed: {TOL_MIN:g} <= tol < 1 "
                         "(a relative accuracy a double can verify)")
    return float(tol)


def check_grid(points, *, what: str, fix: str, budget: float | None = None) -> int:
    """``points`` as an int if a grid of that many points fits the memory budget, else a ValueError with the size it
    would need and what to change (``fix``).

    >>> check_grid(1e9, what="the sampled profile", fix="raise eps")
    Traceback (most recent call last):
    ...
    ValueError: the sampled profile would need 1e+09 grid points (8 GB a float array); allowed: at most 2e+07 (the memory budget): raise eps
    """
    n = float(points)
    budget = MAX_GRID_POINTS if budget is None else budget  # read at call time: a test may lower it
    if not (math.isfinite(n) and n <= budget):
        size = f"{n * 8 / 1e9:.3g} GB a float array" if math.isfinite(n) else "an unbounded array"
        raise ValueError(f"{what} would need {n:.3g} grid points ({size}); allowed: at most {budget:.3g} "
                         f"(the memory budget): {fix}")
    return int(n)


def check_points_per_wavelength(value) -> int:
    """The sampling of a profile, checked: an integer >= 8 (the crests are located to O(h⁷) from 8 on) and at most
    1e5 (a wavelength sampled finer than 6e-5 resolves nothing more and costs memory)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 8 <= value <= 100_000:
        raise ValueError(f"parameter points_per_wavelength={value!r} is out of range; allowed: an integer, "
                         "8 <= points_per_wavelength <= 100000")
    return int(value)


@dataclass(frozen=True)
class Params:
    """Validated, immutable dimensionless parameters of one problem.

    Parameters
    ----------
    phi : float
        The load f/f0 (>= 0).
    eps : float
        The longitudinal coupling α∥/α⊥ (>= 0).
    eta : float, optional
        The quartic nonlinearity βℓ0²/α⊥ (> 0), required by media that use it.
    medium : str
        A name in ``mtlib.model.MEDIA`` or a SymPy expression in u (:func:`mtlib.model.medium.parse`).
    us : float, optional
        The strain scale (> 0), required by media that use it (the stiffening one).
    geometric : bool
        Use the exact shortening √(1+u'²) − 1.
    medium_params : mapping, optional
        The values of the medium's own parameters (every name of its expression other than u, eta, us),
        e.g. ``{"a": 0.5}`` for ``medium="u**2/2 + a*u**4/4"``; stored as sorted (name, value) pairs.

    >>> Params(phi=2.5, eps=-0.1, eta=1.0)
    Traceback (most recent call last):
    ...
    ValueError: parameter eps=-0.1 is out of range; allowed: eps >= 0 (a finite number)
    """

    phi: float
    eps: float
    eta: float | None = None
    medium: str = "quartic"
    us: float | None = None
    geometric: bool = False
    medium_params: tuple = ()

    def __post_init__(self):
        set_ = lambda k, val: object.__setattr__(self, k, val)  # noqa: E731  (frozen dataclass)
        set_("phi", check_number("phi", self.phi, low=0.0, allowed="phi >= 0 (a finite number)",
                                 magnitude=(1 / MAGNITUDE, PHI_MAX)))
        set_("eps", check_number("eps", self.eps, low=0.0, allowed="eps >= 0 (a finite number)"))
        needs = parse(self.medium).parameters
        for name, allowed in (("eta", "eta > 0 (a finite number)"), ("us", "us > 0 (a finite number)")):
            val = getattr(self, name)
            if val is None:
                if name in needs:
                    raise ValueError(f"parameter {name} is required by medium {self.medium!r}; allowed: {allowed}")
                continue
            set_(name, check_number(name, val, low=0.0, low_open=True, allowed=allowed, zero=False,
                                    magnitude=US_RANGE if name == "us" else (1 / MAGNITUDE, MAGNITUDE)))
        set_("medium_params", _own_values(self.medium, self.medium_params))
        if not isinstance(self.geometric, (bool, int)) or self.geometric not in (True, False, 0, 1):
            raise ValueError(f"parameter geometric={self.geometric!r} must be True or False")
        set_("geometric", bool(self.geometric))
        if PERTURB_INPUTS:
            for name in ("phi", "eps", "eta", "us"):
                if getattr(self, name) is not None:
                    set_(name, perturbed(getattr(self, name)))
            set_("medium_params", tuple((n, perturbed(v)) for n, v in self.medium_params))

    @property
    def medium_type(self) -> Medium:
        """The :class:`~mtlib.model.medium.Medium` named or written by ``medium``."""
        return parse(self.medium)

    def parameter(self, name: str) -> float:
        """The value of a parameter by name: a field (``eta``, ``us``, ...) or one of the medium's own."""
        if name in PARAMETER_SYMBOLS:
            return getattr(self, name)
        own = dict(self.medium_params)
        if name not in own:
            raise ValueError(f"parameter {name!r} is not set; medium {self.medium!r} has {list(own)} of its own")
        return own[name]

    @property
    def eta_effective(self) -> float:
        """The quartic coefficient of the medium's small-u expansion, W ≈ ½u² + (η_eff/4)u⁴."""
        return self.medium_type.eta_effective(self)

    def substitutions(self) -> dict:
        """SymPy symbol -> value for every parameter that is set (the medium's own included)."""
        subs = {PARAMETER_SYMBOLS[k]: getattr(self, k) for k in PARAMETER_SYMBOLS if getattr(self, k) is not None}
        return subs | self.medium_type.values(self)

    def as_dict(self) -> dict:
        """The fields, with the medium's own parameters by name (``Params.from_dict`` reads it back)."""
        return {"phi": self.phi, "eps": self.eps, "eta": self.eta, "medium": self.medium,
                "us": self.us, "geometric": self.geometric, **dict(self.medium_params)}

    @classmethod
    def from_dict(cls, data: dict) -> "Params":
        """Params from :meth:`as_dict` output (or any mapping of field names and medium parameters).

        >>> p = Params(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", medium_params={"a": 0.5})
        >>> Params.from_dict(p.as_dict()) == p
        True
        """
        fields = {k: v for k, v in data.items() if k in PARAMETER_FIELDS}
        own = {k: v for k, v in data.items() if k not in PARAMETER_FIELDS}
        return cls(**fields, medium_params=own)


#: the fields of :class:`Params` that a caller gives by name (its own parameters go in ``medium_params``)
PARAMETER_FIELDS = tuple(f.name for f in dataclass_fields(Params) if f.name != "medium_params")
#: of those, the numbers (what a continuation or a sweep axis can vary)
NUMERIC_PARAMETERS = tuple(n for n in PARAMETER_FIELDS if n not in ("medium", "geometric"))


def _own_values(medium: str, given) -> tuple:
    """The medium's own parameter values, checked: each one given, finite, and none unknown."""
    own = parse(medium).own_parameters
    try:
        given = dict(given or {})
    except (TypeError, ValueError):
        raise ValueError(f"parameter medium_params={given!r} must be a mapping name -> number") from None
    unknown = sorted(set(given) - set(own))
    if unknown:
        raise ValueError(f"parameter(s) {unknown} are not used by medium {medium!r}; its own parameters: {list(own)}")
    missing = [n for n in own if n not in given]
    if missing:
        raise ValueError(f"medium {medium!r} needs its parameter(s) {missing}: give each a value "
                         f"(e.g. {missing[0]}=0.5; allowed: a finite real number)")
    return tuple((n, check_number(n, given[n], allowed="a finite real number")) for n in own)
