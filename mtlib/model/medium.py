"""The medium W(u): one type, :class:`Medium`, for the built-in media and a user's expression.

A medium replaces the paper's ½u² + (η/4)u⁴. It is one SymPy expression in ``u`` and the parameters
it uses (``eta``, ``us``), with W(0) = W'(0) = 0 and W''(0) = 1 (the units fix the linear transverse
stiffness to 1). What every method needs to know of it lives here, computed from that expression:

- ``terms``: its named energy terms (the quartic one keeps the paper's split into foundation and
  nonlinearity);
- ``eta_effective(params)``: the u⁴ coefficient of its small-u expansion, W ≈ ½u² + (η_eff/4)u⁴;
- ``strain_limit(params)``: the smallest |u| > 0 at which W is singular (None: W is finite for all u);
- ``is_polynomial(degree)``: whether W is a polynomial in u of at most that degree.

No module tests a medium by its name: they ask the medium.

>>> MEDIA["stiffening"].parameters
('us',)
>>> m = parse("u**2/2 + eta*u**4/4 + u**6/6")
>>> m.parameters, m.is_polynomial(4), m.is_polynomial(6)
(('eta',), False, True)
>>> effective_eta(MEDIA["stiffening"].expression)
2/u_s**2
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from .energy import FOUNDATION, NONLINEARITY, PARAMETER_SYMBOLS, eta, u, us

__all__ = ["Medium", "MEDIA", "parse", "parse_medium", "medium_parameters", "effective_eta",
           "remove_abs_near_zero", "StrainLimitError"]


class StrainLimitError(ValueError):
    """A load that could not be carried inside the medium's allowed strain range |u| < limit.

    ``solution`` is the offending result (for inspection only: its state is outside the range), or None.
    """

    def __init__(self, message, solution=None):
        super().__init__(message)
        self.solution = solution


def remove_abs_near_zero(expr: sp.Expr) -> sp.Expr:
    """Replace each |f(u)| by ±f(u) with the sign f has at u = 0 (valid on the interval around 0)."""
    def repl(arg):
        s = sp.sign(arg.subs(u, 0))
        if s == 0 or not s.is_number:
            raise ValueError(f"cannot remove |{arg}| near u = 0: its sign there is {s}")
        return s * arg

    return expr.replace(sp.Abs, repl)


def effective_eta(W) -> sp.Expr:
    """η of the quartic model W ≈ ½u² + (η/4)u⁴ that matches a medium W(u) at small u.

    ``W`` is a SymPy expression in ``u`` (or a medium name/text); absolute values are resolved on the
    interval around u = 0. W must have W(0) = W'(0) = 0, W''(0) = 1.

    >>> effective_eta("u**2/2 + 3*u**4 + u**6")
    12
    """
    if isinstance(W, str):
        W = parse_medium(W)
    from .expression import to_expression  # never sympify (a tuple of) text: that is eval

    W = to_expression(W)
    if u not in W.free_symbols:
        raise ValueError(f"medium {W} must be an expression in u")
    ser = sp.series(remove_abs_near_zero(W), u, 0, 5).removeO()
    c0, c1, c2, c3 = (sp.simplify(ser.coeff(u, k)) for k in range(4))
    if c0 != 0 or c1 != 0 or c2 != sp.Rational(1, 2):
        raise ValueError(f"medium {W} must start as u**2/2 (W(0)=W'(0)=0, W''(0)=1); got {ser}")
    if c3 != 0:
        raise ValueError(f"medium {W} has a cubic term {c3}*u**3: it is not symmetric, no quartic η")
    return sp.simplify(4 * ser.coeff(u, 4))


@dataclass(frozen=True)
class Medium:
    """A medium W(u).

    Parameters
    ----------
    name : str
        A built-in name, or the expression's text for a user's medium.
    expression : sympy.Expr
        W(u) with its parameters as symbols.
    terms : dict, optional
        Its named energy terms (default: one term ``medium``); they must sum to ``expression``.
    limit : sympy.Expr, optional
        The strain limit in closed form, where it is known (the stiffening medium: ``us``); otherwise it
        is searched for among the real singularities of W.
    """

    name: str
    expression: sp.Expr
    terms: dict = field(default=None, compare=False)
    limit: sp.Expr | None = field(default=None, compare=False)

    def __post_init__(self):
        if self.terms is None:
            object.__setattr__(self, "terms", {"medium": self.expression})

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of the parameters W uses, in the order of ``PARAMETER_SYMBOLS``."""
        free = self.expression.free_symbols
        return tuple(n for n, s in PARAMETER_SYMBOLS.items() if s in free)

    def values(self, params) -> dict:
        """SymPy symbol -> value of the parameters this medium uses."""
        return {PARAMETER_SYMBOLS[n]: getattr(params, n) for n in self.parameters}

    def _key(self, params) -> tuple:
        return (self, tuple(getattr(params, n) for n in self.parameters))

    def eta_effective(self, params) -> float:
        """The quartic coefficient of the small-u expansion, W ≈ ½u² + (η_eff/4)u⁴, at ``params``."""
        return _eta_effective(*self._key(params))

    def strain_limit(self, params) -> float | None:
        """The smallest |u| > 0 at which W is singular at ``params`` (None: W is finite for all u)."""
        return _strain_limit(*self._key(params))

    def is_polynomial(self, degree: int) -> bool:
        """Whether W is a polynomial in u of degree <= ``degree``."""
        try:
            return sp.Poly(self.expression, u).degree() <= degree
        except sp.PolynomialError:
            return False


# Evaluated for every solve (the methods' supports and the strain-limit check): cached by the parameter values.
@lru_cache(maxsize=1024)
def _eta_effective(medium: Medium, values: tuple) -> float:
    subs = dict(zip((PARAMETER_SYMBOLS[n] for n in medium.parameters), values))
    return float(_fourth_coefficient(medium.expression).subs(subs))


@lru_cache(maxsize=1024)
def _strain_limit(medium: Medium, values: tuple) -> float | None:
    subs = dict(zip((PARAMETER_SYMBOLS[n] for n in medium.parameters), values))
    if medium.limit is not None:
        return float(medium.limit.subs(subs))
    return _singular_strain(medium.expression.subs(subs))


@lru_cache(maxsize=64)
def _fourth_coefficient(W: sp.Expr) -> sp.Expr:
    return sp.diff(W, u, 4).subs(u, 0) / 6  # W(0)/4! times 4


@lru_cache(maxsize=256)
def _singular_strain(w: sp.Expr) -> float | None:
    try:
        # the singularities of the form valid around u = 0 are those of W (|·| only flips signs)
        sing = sp.calculus.util.singularities(remove_abs_near_zero(w), u, domain=sp.S.Reals)
    except (NotImplementedError, ValueError, TypeError):
        return None
    if not isinstance(sing, sp.FiniteSet):
        return None
    values = [abs(float(s)) for s in sing if s.is_real and s.is_number and s != 0]
    return min(values) if values else None


#: the built-in media, by name
MEDIA = {m.name: m for m in (
    Medium("quartic", FOUNDATION + NONLINEARITY, terms={"foundation": FOUNDATION, "nonlinearity": NONLINEARITY}),
    # the paper's strain stiffening, singular at |u| = us
    Medium("stiffening", us**2 / 4 * (1 / sp.Abs(u / us + 1) + 1 / sp.Abs(u / us - 1) - 2), limit=us),
    # Fung-type exponential stiffening (soft tissue, biopolymer gels): the restoring force
    # sinh(√(6η)u)/√(6η) grows exponentially; scaled so that its small-u form is the quartic one with η
    Medium("exponential", (sp.cosh(sp.sqrt(6 * eta) * u) - 1) / (6 * eta)),
    # a yielding medium: the restoring force u/(1 + u²/us²) peaks at |u| = us and then falls
    # (bonds that rupture); its u⁴ coefficient is negative, η_eff = −1/us²
    Medium("softening", us**2 / 2 * sp.log(1 + u**2 / us**2)),
)}


@lru_cache(maxsize=64)
def parse(text: str) -> Medium:
    """The medium named or written by ``text``: a built-in name or a SymPy expression in ``u``.

    The expression may use the parameter names ``eta`` and ``us``. It must vanish with its slope at
    u = 0 and have W''(0) = 1.
    """
    if not isinstance(text, str):
        raise ValueError(f"parameter medium={text!r} must be a string: a name {sorted(MEDIA)} or an expression in u")
    if text in MEDIA:
        return MEDIA[text]
    from .expression import parse_expression  # never sympify: that is eval

    try:
        expr = parse_expression(text)
    except ValueError as exc:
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
    return Medium(text, expr)


def parse_medium(text: str) -> sp.Expr:
    """W(u) of a medium name or expression (see :func:`parse`).

    >>> parse_medium("u**2/2 + eta*u**4/4 + u**6/6")
    eta*u**4/4 + u**6/6 + u**2/2
    """
    return parse(text).expression


def medium_parameters(medium: str) -> tuple[str, ...]:
    """Names of the parameters a medium uses."""
    return parse(medium).parameters
