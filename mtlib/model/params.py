"""The parameters of one problem, validated once: :class:`Params`, and the checks every entry point shares.

>>> Params(phi=2.5, eps=0.1, eta=1.0).medium_type.name
'quartic'
>>> check_tol(0.0)
Traceback (most recent call last):
...
ValueError: parameter tol=0.0 is out of range; allowed: 0 < tol < 1
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .energy import PARAMETER_SYMBOLS
from .medium import Medium, parse

__all__ = ["Params", "check_number", "check_tol"]


def check_number(name: str, value, *, low=None, low_open=False, allowed: str) -> float:
    """Return ``value`` as a float, or raise a ValueError that says what to change."""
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
    return val


def check_tol(tol) -> float:
    """The target relative accuracy ``tol``, checked: 0 < tol < 1 (the one check every method shares)."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise ValueError(f"parameter tol={tol!r} is out of range; allowed: 0 < tol < 1")
    return float(tol)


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
        set_("phi", check_number("phi", self.phi, low=0.0, allowed="phi >= 0 (a finite number)"))
        set_("eps", check_number("eps", self.eps, low=0.0, allowed="eps >= 0 (a finite number)"))
        needs = parse(self.medium).parameters
        for name, allowed in (("eta", "eta > 0 (a finite number)"), ("us", "us > 0 (a finite number)")):
            val = getattr(self, name)
            if val is None:
                if name in needs:
                    raise ValueError(f"parameter {name} is required by medium {self.medium!r}; allowed: {allowed}")
                continue
            set_(name, check_number(name, val, low=0.0, low_open=True, allowed=allowed))
        set_("medium_params", _own_values(self.medium, self.medium_params))
        if not isinstance(self.geometric, (bool, int)) or self.geometric not in (True, False, 0, 1):
            raise ValueError(f"parameter geometric={self.geometric!r} must be True or False")
        set_("geometric", bool(self.geometric))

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
        fields = {k: v for k, v in data.items() if k in _FIELDS}
        own = {k: v for k, v in data.items() if k not in _FIELDS}
        return cls(**fields, medium_params=own)


_FIELDS = ("phi", "eps", "eta", "medium", "us", "geometric")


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
