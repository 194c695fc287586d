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
        if not isinstance(self.geometric, (bool, int)) or self.geometric not in (True, False, 0, 1):
            raise ValueError(f"parameter geometric={self.geometric!r} must be True or False")
        set_("geometric", bool(self.geometric))

    @property
    def medium_type(self) -> Medium:
        """The :class:`~mtlib.model.medium.Medium` named or written by ``medium``."""
        return parse(self.medium)

    @property
    def eta_effective(self) -> float:
        """The quartic coefficient of the medium's small-u expansion, W ≈ ½u² + (η_eff/4)u⁴."""
        return self.medium_type.eta_effective(self)

    def substitutions(self) -> dict:
        """SymPy symbol -> value for every parameter that is set."""
        return {PARAMETER_SYMBOLS[k]: getattr(self, k) for k in PARAMETER_SYMBOLS if getattr(self, k) is not None}

    def as_dict(self) -> dict:
        return {"phi": self.phi, "eps": self.eps, "eta": self.eta, "medium": self.medium,
                "us": self.us, "geometric": self.geometric}
