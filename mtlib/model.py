"""The model: the dimensionless energy as SymPy data, and its validated parameters.

The energy of a rod on x >= 0, pushed at x = 0 with the load phi, is

    E[u] = -phi v(0) + ∫_0^∞ [ ½u''² + W(u) + (ε/2) v² ] dx,   v(x) = ∫_x^∞ g(u'(y)) dy

with the medium W(u) = ½u² + (η/4)u⁴ for the paper's quartic model and the rod's
shortening density g(u') = ½u'² (or √(1+u'²) − 1 with the geometric nonlinearity).

Every term is written here once, as a SymPy expression of the local symbols
``u``, ``u_x``, ``u_xx``, ``v`` and the parameters; derivations (``mtlib.symbolic``) and
numeric kernels (``mtlib.numerics``) are built from these expressions and from nothing else.

>>> p = Params(phi=2.5, eps=0.1, eta=1.0)
>>> p.medium
'quartic'
>>> sorted(str(k) for k in model_terms(p))
['bending', 'coupling', 'foundation', 'nonlinearity']
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

# --- symbols ---------------------------------------------------------------------------------
x = sp.Symbol("x", real=True)
u, u_x, u_xx, v = sp.symbols("u u_x u_xx v", real=True)
phi = sp.Symbol("phi", nonnegative=True)
eps = sp.Symbol("epsilon", nonnegative=True)
eta = sp.Symbol("eta", positive=True)
us = sp.Symbol("u_s", positive=True)

#: parameter name (as used in Python and on the command line) -> SymPy symbol
PARAMETER_SYMBOLS = {"phi": phi, "eps": eps, "eta": eta, "us": us}

# --- the energy terms --------------------------------------------------------------------------
BENDING = u_xx**2 / 2
FOUNDATION = u**2 / 2
NONLINEARITY = eta * u**4 / 4
COUPLING = eps * v**2 / 2
#: local density of the rod's shortening, v(x) = ∫_x^∞ SHORTENING dy (small slopes)
SHORTENING = u_x**2 / 2
#: the exact shortening density of an inextensible rod (geometric nonlinearity)
SHORTENING_GEOMETRIC = sp.sqrt(1 + u_x**2) - 1
#: the work of the load: WORK_COEFFICIENT * v(0) is added to the energy
WORK_COEFFICIENT = -phi

#: built-in media W(u): name -> (expression, parameters it needs)
MEDIA = {
    "quartic": (FOUNDATION + NONLINEARITY, ("eta",)),
    "stiffening": (us**2 / 4 * (1 / sp.Abs(u / us + 1) + 1 / sp.Abs(u / us - 1) - 2), ("us",)),
    # Fung-type exponential stiffening (soft tissue, biopolymer gels): the restoring force
    # sinh(√(6η)u)/√(6η) grows exponentially; scaled so that its small-u form is the quartic one with η
    "exponential": ((sp.cosh(sp.sqrt(6 * eta) * u) - 1) / (6 * eta), ("eta",)),
    # a yielding medium: the restoring force u/(1 + u²/us²) peaks at |u| = us and then falls
    # (bonds that rupture); its u⁴ coefficient is negative, η_eff = −1/us²
    "softening": (us**2 / 2 * sp.log(1 + u**2 / us**2), ("us",)),
}


def _check_number(name: str, value, *, low=None, low_open=False, allowed: str) -> float:
    """Return ``value`` as a float, or raise a ValueError that says what to change."""
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name}={value!r} is not a number; allowed: {allowed}") from None
    if not math.isfinite(val):
        raise ValueError(f"parameter {name}={val} is not finite; allowed: {allowed}")
    if low is not None and (val <= low if low_open else val < low):
        raise ValueError(f"parameter {name}={val} is out of range; allowed: {allowed}")
    return val


@lru_cache(maxsize=64)
def parse_medium(text: str) -> sp.Expr:
    """A medium W(u) given as text: a built-in name or a SymPy expression in ``u``.

    The expression may use the parameter names ``eta`` and ``us``. It must vanish with its
    slope at u = 0 and have W''(0) = 1 (the units fix the linear transverse stiffness to 1).

    >>> parse_medium("u**2/2 + eta*u**4/4 + u**6/6")
    eta*u**4/4 + u**6/6 + u**2/2
    """
    if text in MEDIA:
        return MEDIA[text][0]
    try:
        expr = sp.sympify(text, locals={"u": u, "eta": eta, "us": us, "u_s": us})
    except (sp.SympifyError, SyntaxError, TypeError) as exc:
        raise ValueError(
            f"unknown medium {text!r}: give one of {sorted(MEDIA)} or a SymPy expression in u "
            f"(parameters eta, us), e.g. 'u**2/2 + eta*u**4/4' ({exc})"
        ) from None
    if not isinstance(expr, sp.Expr) or u not in expr.free_symbols:
        raise ValueError(f"unknown medium {text!r}: a medium must be an expression in u, e.g. 'u**2/2 + eta*u**4/4'")
    extra = expr.free_symbols - {u, eta, us}
    if extra:
        raise ValueError(f"medium {text!r} uses unknown symbols {sorted(map(str, extra))}; allowed: u, eta, us")
    w0, w1, w2 = (sp.simplify(sp.diff(expr, u, k).subs(u, 0)) for k in range(3))
    if w0 != 0 or w1 != 0 or w2 != 1:
        raise ValueError(
            f"medium {text!r} must satisfy W(0)=0, W'(0)=0, W''(0)=1 (got {w0}, {w1}, {w2}); "
            "rescale it so that its small-u form is u**2/2"
        )
    return expr


def medium_parameters(medium: str) -> tuple[str, ...]:
    """Names of the parameters a medium uses."""
    if medium in MEDIA:
        return MEDIA[medium][1]
    expr = parse_medium(medium)
    return tuple(n for n in ("eta", "us") if PARAMETER_SYMBOLS[n] in expr.free_symbols)


@dataclass(frozen=True)
class Params:
    """Validated, immutable dimensionless parameters of one problem.

    phi: the load f/f0 (>= 0); eps: longitudinal coupling α∥/α⊥ (>= 0); eta: the quartic
    nonlinearity βℓ0²/α⊥ (> 0, for media that use it); us: the strain-stiffening scale (> 0,
    for the stiffening medium); medium: a name in MEDIA or a SymPy expression in u;
    geometric: use the exact shortening √(1+u'²) − 1.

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
    extra: tuple = field(default=(), repr=False, compare=False)

    def __post_init__(self):
        set_ = lambda k, val: object.__setattr__(self, k, val)  # noqa: E731  (frozen dataclass)
        set_("phi", _check_number("phi", self.phi, low=0.0, allowed="phi >= 0 (a finite number)"))
        set_("eps", _check_number("eps", self.eps, low=0.0, allowed="eps >= 0 (a finite number)"))
        if not isinstance(self.medium, str):
            raise ValueError(f"parameter medium={self.medium!r} must be a string: a name {sorted(MEDIA)} or an expression in u")
        needs = medium_parameters(self.medium)
        for name, allowed in (("eta", "eta > 0 (a finite number)"), ("us", "us > 0 (a finite number)")):
            val = getattr(self, name)
            if val is None:
                if name in needs:
                    raise ValueError(f"parameter {name} is required by medium {self.medium!r}; allowed: {allowed}")
                continue
            set_(name, _check_number(name, val, low=0.0, low_open=True, allowed=allowed))
        if not isinstance(self.geometric, (bool, int)) or self.geometric not in (True, False, 0, 1):
            raise ValueError(f"parameter geometric={self.geometric!r} must be True or False")
        set_("geometric", bool(self.geometric))

    @property
    def eta_effective(self) -> float:
        """The quartic coefficient of the medium's small-u expansion, W ≈ ½u² + (η_eff/4)u⁴."""
        w = parse_medium(self.medium)
        coeff = sp.diff(w, u, 4).subs(u, 0) / 6  # W''''(0)/4! * 4
        return float(coeff.subs(self.substitutions()))

    def substitutions(self) -> dict:
        """SymPy symbol -> value for every parameter that is set."""
        return {PARAMETER_SYMBOLS[k]: getattr(self, k) for k in PARAMETER_SYMBOLS if getattr(self, k) is not None}

    def as_dict(self) -> dict:
        return {"phi": self.phi, "eps": self.eps, "eta": self.eta, "medium": self.medium,
                "us": self.us, "geometric": self.geometric}


def medium_expression(params_or_medium) -> sp.Expr:
    """W(u) of a Params object or of a medium name/expression."""
    medium = params_or_medium.medium if isinstance(params_or_medium, Params) else params_or_medium
    return parse_medium(medium)


def model_terms(params: Params) -> dict[str, sp.Expr]:
    """The local energy densities of the model, name -> expression in u, u_x, u_xx, v.

    The quartic medium is split into its foundation and nonlinearity terms (as in the paper);
    any other medium is one term ``medium``. The work term is ``WORK_COEFFICIENT * v(0)``.
    """
    terms = {"bending": BENDING}
    if params.medium == "quartic":
        terms.update(foundation=FOUNDATION, nonlinearity=NONLINEARITY)
    else:
        terms["medium"] = medium_expression(params)
    terms["coupling"] = COUPLING
    return terms


def shortening_density(params: Params) -> sp.Expr:
    """g(u') with v(x) = ∫_x^∞ g(u'(y)) dy."""
    return SHORTENING_GEOMETRIC if params.geometric else SHORTENING
