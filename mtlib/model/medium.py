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

import cmath
import math
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from .energy import FOUNDATION, NONLINEARITY, PARAMETER_SYMBOLS, eta, u, us
from .expression import budgeted, time_budget

__all__ = ["Medium", "MEDIA", "parse", "parse_medium", "medium_parameters", "effective_eta", "resolve_abs_positive", "first_term",
           "remove_abs_near_zero", "StrainLimitError", "LeadingTermError"]


class LeadingTermError(ValueError):
    """W − u²/2 does not start with a power c|u|^p at u = 0 (u⁴ log|u|, say): no first nonlinear term, no laws."""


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
    with time_budget("quartic coefficient (series of W at u = 0 and its simplification)"):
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
        """Names of the parameters W uses: the model's (``eta``, ``us``) first, then its own, sorted."""
        return tuple(self.symbols)

    @property
    def own_parameters(self) -> tuple[str, ...]:
        """The parameters of the medium's own (not ``eta`` or ``us``), sorted by name."""
        return tuple(n for n in self.symbols if n not in PARAMETER_SYMBOLS)

    @property
    def symbols(self) -> dict:
        """Parameter name -> its SymPy symbol, in the order of :attr:`parameters` (computed once: a solve asks 18
        times, each a walk of the expression tree)."""
        if "_symbols_cache" not in self.__dict__:
            object.__setattr__(self, "_symbols_cache", _symbols(self.expression))
        return dict(self._symbols_cache)

    def values(self, params) -> dict:
        """SymPy symbol -> value of the parameters this medium uses."""
        return {s: params.parameter(n) for n, s in self.symbols.items()}

    def _key(self, params) -> tuple:
        return (self, tuple(params.parameter(n) for n in self.parameters))

    def leading_term(self, params) -> tuple[float, float] | None:
        """(c, p) of the first nonlinear term of W at ``params``: W − u²/2 ≈ c|u|^p as u → 0 (p > 2).

        None when W − u²/2 vanishes to order 12 (a linear medium: nothing bounds the buckling).
        """
        return _leading_term(*self._key(params))

    def supercritical(self, params) -> str | None:
        """None when the medium stiffens at small u (c > 0: a small-amplitude buckled branch exists); else why not."""
        lead = self.leading_term(params)
        if lead is None:
            return (f"medium {self.name!r} is linear up to order u**12 at these parameters: nothing bounds the "
                    "buckling; allowed: a medium whose first nonlinear term c*|u|**p has c > 0")
        c, p = lead
        if c > 0:
            return None
        return (f"medium {self.name!r} softens: its first nonlinear term is {c:.4g}*|u|**{p:g} (coefficient <= 0), "
                "so the buckling is subcritical: no small-amplitude buckled branch exists (a medium that stiffens "
                "later has a buckled state at finite amplitude, which the full numerics find; one that never stiffens "
                "has none: its energy falls without bound); allowed: a medium whose first nonlinear term has c > 0, "
                "or one that stiffens at larger strain")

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


def _symbols(expression) -> dict:
    known = {s: n for n, s in PARAMETER_SYMBOLS.items()}
    free = expression.free_symbols - {u}
    ordered = [known[s] for s in PARAMETER_SYMBOLS.values() if s in free]
    own = sorted(str(s) for s in free if s not in known)
    by_name = {str(s): s for s in free}
    return {n: PARAMETER_SYMBOLS[n] if n in PARAMETER_SYMBOLS else by_name[n] for n in ordered + own}


def resolve_abs_positive(w: sp.Expr, t: sp.Symbol) -> sp.Expr:
    """Replace each |f(t)| by ±f(t) with the sign f has for small t > 0, and each Piecewise by its branch
    there (numbers substituted already)."""
    def branch(*pairs):
        for expr, cond in pairs:
            c = sp.sympify(cond).subs(t, sp.Rational(1, 10**9))
            if c == sp.true:
                return expr
            if c != sp.false:
                raise ValueError("cannot decide which Piecewise branch holds for small u > 0")
        raise ValueError("no Piecewise branch holds for small u > 0")

    w = w.replace(sp.Piecewise, lambda *args: branch(*args))
    def repl(arg):
        a0 = arg.subs(t, 0)
        near = a0 if (a0.is_number and a0 != 0) else arg.subs(t, sp.Rational(1, 10**6))
        if not near.is_number:
            raise ValueError(f"cannot resolve |{arg}| for small u > 0: its sign depends on a parameter")
        val = complex(sp.N(near))
        if not val.real or abs(val.imag) > 1e-12 * abs(val):
            raise ValueError(f"cannot resolve |{arg}| for small u > 0")
        return arg if val.real > 0 else -arg

    return w.replace(sp.Abs, repl)


def first_term(W: sp.Expr, name: str = "W") -> tuple[sp.Expr, sp.Expr] | None:
    """(c, p) of the first nonlinear term of W: W − u²/2 ≈ c|u|^p as u → 0+ (SymPy numbers, or expressions in
    W's parameters when they are left symbolic); None when W − u²/2 vanishes to order 12. A ValueError when
    SymPy cannot expand W at 0.

    >>> first_term(u**2/2 + eta*u**4/4 + u**6/6), first_term(u**2/2 + sp.Abs(u)**3/3)
    ((eta/4, 4), (1/3, 3))
    """
    t = sp.Symbol("t", positive=True)
    with time_budget("leading term (series of W at u = 0 to order 12)"):
        try:
            w = resolve_abs_positive(W.subs(u, t), t) - t**2 / 2
            series = sp.expand(sp.series(w, t, 0, 13).removeO())
        except Exception as exc:  # noqa: BLE001  (SymPy cannot expand it: say so, never guess)
            raise ValueError(f"medium {name!r}: SymPy cannot expand W(u) near u = 0 ({type(exc).__name__}); write it "
                             "with functions that have a series at 0 (powers, |u|**p, exp, cosh, log, ...)") from None
        terms = [term.as_coeff_exponent(t) for term in sp.Add.make_args(series) if term != 0]
        terms = [(c, p) for c, p in terms if c != 0]
    odd = [c * t**p for c, p in terms if c.has(t) or p.has(t)]
    if odd:
        raise LeadingTermError(f"medium {name!r}: its expansion at u = 0 has the term {str(odd[0].subs(t, u))[:60]}, "
                               "not a power c*|u|**p (a logarithm of u, say): mtlib's laws need W - u**2/2 to start "
                               "with c*|u|**p; allowed: powers of u or |u| and functions analytic at u = 0 (exp, "
                               "cosh, log(1 + u**2), ...)")
    return min(terms, key=lambda cp: cp[1]) if terms else None


@budgeted("leading term (series of W at u = 0 to order 12)")
@lru_cache(maxsize=1024)
def _leading_term(medium: Medium, values: tuple) -> tuple[float, float] | None:
    # exact rationals: a float parameter leaves rounding residue in the cancelled u² term
    subs = {s: sp.Rational(v) for s, v in zip(medium.symbols.values(), values)}
    lead = first_term(medium.expression.subs(subs), medium.name)
    if lead is None:
        return None
    c, p = float(lead[0]), float(lead[1])
    if c > 0 and 2 < p < 2 + 1 / MAX_AMPLITUDE_EXPONENT:
        power = 1 / (p - 2)
        raise ValueError(f"medium {medium.name!r}: its first nonlinear term {c:.4g}*|u|**{p:g} is too close to "
                         f"quadratic: the amplitude at the load grows as ((phi**2 - 4)/(4K))**(1/(p - 2)), a power "
                         f"{power:.4g}, which a double holds only for (phi**2 - 4)/(4K) within "
                         f"[{10 ** (-300 / power):.3g}, {10 ** (300 / power):.3g}]; allowed: a first nonlinear power "
                         f"p >= {2 + 1 / MAX_AMPLITUDE_EXPONENT:g} (mtlib derive gives its laws in closed form)")
    return c, p


#: the largest exponent 1/(p − 2) of the amplitude law A₀ ∝ ((φ² − 4)/(4K))^(1/(p − 2)) a solve accepts: beyond it A₀
#: leaves a double's range for bases outside [1e-3, 1e3] (|u|**2.001: the power 1000, A₀ ~ 1e-553 at φ = 2.5)
MAX_AMPLITUDE_EXPONENT = 100


@lru_cache(maxsize=1024)
def _eta_effective(medium: Medium, values: tuple) -> float:
    lead = _leading_term(medium, values)
    if lead is None or lead[1] > 4:
        return 0.0
    return 4 * lead[0] if lead[1] == 4 else math.nan  # p < 4: no quartic expansion


@lru_cache(maxsize=1024)
def _strain_limit(medium: Medium, values: tuple) -> float | None:
    subs = dict(zip(medium.symbols.values(), values))
    if medium.limit is not None:
        return float(medium.limit.subs(subs))
    return _singular_strain(medium.expression.subs(subs))


@budgeted("strain limit (the real singularities of W)")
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


#: names a medium's own parameter may not take: the problem's other inputs and the model's local symbols
RESERVED_NAMES = frozenset({"phi", "eps", "epsilon", "geometric", "medium", "method", "tol", "x", "v", "u_x", "u_xx",
                            "t", "pi", "E", "I", "oo", "nan", "zoo"})


def _sympify(text: str) -> sp.Expr:
    """The SymPy expression of ``text`` with ``u``, ``eta``, ``us`` as the model's symbols and every other
    name a real symbol (a parameter of the medium's own), through the whitelisting parser of
    :mod:`.expression` (no Python is evaluated); its numbers, literal (1e101) or evaluated (cosh(300)), are held to
    the parameters' bounds [1e-100, 1e100] (:data:`COEFFICIENT_MAGNITUDE`): a coefficient is a parameter written
    in."""
    from .expression import parse_expression  # never sympify: that is eval

    return parse_expression(text, magnitude=COEFFICIENT_MAGNITUDE)


#: a medium's numbers lie in [1/COEFFICIENT_MAGNITUDE, COEFFICIENT_MAGNITUDE] (or are 0): the parameters' bounds,
#: :data:`mtlib.model.params.MAGNITUDE` (not imported: params imports this module; the tests hold them equal)
COEFFICIENT_MAGNITUDE = 1e100


def parse(text: str) -> Medium:
    """The medium named or written by ``text``: a built-in name or a SymPy expression in ``u``.

    Every name other than ``u`` is a parameter: ``eta`` and ``us`` are the model's (``eta > 0``, ``us > 0``);
    any other (``a``, ``k2``, ...) is the medium's own, a real number given by name when solving. W must be
    even (W(−u) = W(u): the rod has no preferred side), vanish with its slope at u = 0 and have W''(0) = 1.

    >>> parse("u**2/2 + a*u**4/4 + b*u**6/6").parameters
    ('a', 'b')
    """
    if not isinstance(text, str):  # before the cache: a list would fail hashing with a TypeError
        raise ValueError(f"parameter medium={str(text)[:80]} must be a string, not {type(text).__name__}; allowed: a "
                         f"name in {sorted(MEDIA)} or an expression in u such as 'u**2/2 + eta*u**4/4'")
    return _parse(text)


@lru_cache(maxsize=64)
def _parse(text: str) -> Medium:
    if text in MEDIA:
        return MEDIA[text]
    example = "e.g. 'u**2/2 + eta*u**4/4' or 'u**2/2 + a*u**6/6'"
    try:
        expr = _sympify(text)
    except (sp.SympifyError, SyntaxError, TypeError, ValueError, AttributeError) as exc:
        # the parser's reason first (what to change), without its own repetition of the text
        shown = repr(text) if len(text) <= 60 else repr(text[:57] + "...")
        reason = str(exc).removeprefix(f"expression {shown}").removeprefix(":").strip()
        raise ValueError(f"medium {shown}: {reason} (a medium is one of {sorted(MEDIA)} or an expression in u, "
                         f"{example})") from None
    if u not in expr.free_symbols:
        raise ValueError(f"unknown medium {text!r}: a medium must be an expression in u, {example}")
    bad = sorted(str(s) for s in expr.free_symbols - {u, eta, us} if str(s) in RESERVED_NAMES)
    if bad or expr.has(sp.I) or expr.has(sp.zoo, sp.oo, sp.nan):
        raise ValueError(f"medium {text!r} uses {bad or 'complex or infinite numbers'}: a medium is real and its "
                         f"parameters may not be named {sorted(RESERVED_NAMES)}")
    with time_budget("normalisation check (series of W at u = 0 and its evenness)"):
        _check_normalised(text, expr)
    return Medium(text, expr)


def _check_normalised(text: str, expr: sp.Expr) -> None:
    """W(0) = W'(0) = 0, W''(0) = 1 and W even, at trial values of its parameters; else a ValueError that says
    what to change."""
    trial = {s: sp.Rational(7 + 3 * k, 10) for k, s in enumerate(sorted(expr.free_symbols - {u}, key=str))}
    t = sp.Symbol("t", positive=True)
    try:
        w = resolve_abs_positive(expr.subs(trial).subs(u, t), t)
        ser = sp.expand(sp.series(w, t, 0, 3).removeO())
    except Exception as exc:  # noqa: BLE001  (no series at 0: refuse with the reason)
        raise ValueError(f"medium {text!r}: SymPy cannot expand W(u) near u = 0 ({type(exc).__name__}); write it "
                         "with functions that have a series at 0 (powers, Abs(u)**p, exp, cosh, log, ...)") from None
    got = [ser.coeff(t, k) for k in range(3)]
    # a power of u below 2 other than u**0 and u**1 (u**-2, |u|**1.5): W or W'' is singular at 0 (coeff() misses it)
    low = [term for term in sp.Add.make_args(ser) if term.as_coeff_exponent(t)[1] < 2
           and term.as_coeff_exponent(t)[1] not in (0, 1)]
    if low or got != [0, 0, sp.Rational(1, 2)]:
        raise ValueError(f"medium {text!r} must satisfy W(0)=0, W'(0)=0, W''(0)=1 (its series at trial parameter "
                         f"values {ser} + ...); rescale it so that its small-u form is u**2/2")
    w = sp.lambdify(u, expr.subs(trial), modules="mpmath")
    for x0 in (0.0123, 0.0456, 0.0789):
        try:
            a, b = complex(w(x0)), complex(w(-x0))
            if not (cmath.isfinite(a) and cmath.isfinite(b)):
                raise ArithmeticError(f"W({x0}) = {a}, W(-{x0}) = {b}")
            uneven = abs(a - b) > 1e-12 * max(abs(a), 1e-300)
        except (ArithmeticError, TypeError, ValueError) as exc:  # beyond a double, say
            raise ValueError(f"medium {text!r} cannot be evaluated at u = ±{x0} at trial parameter values "
                             f"({type(exc).__name__}: {str(exc)[:60]}); allowed: a W finite near u = 0") from None
        if uneven:
            raise ValueError(f"medium {text!r} is not even (W({x0}) != W(-{x0}) at trial parameter values): the "
                             "rod has no preferred side; allowed: a W with W(-u) = W(u), e.g. powers of u**2 or Abs(u)")


def parse_medium(text: str) -> sp.Expr:
    """W(u) of a medium name or expression (see :func:`parse`).

    >>> parse_medium("u**2/2 + eta*u**4/4 + u**6/6")
    eta*u**4/4 + u**6/6 + u**2/2
    """
    return parse(text).expression


def medium_parameters(medium: str) -> tuple[str, ...]:
    """Names of the parameters a medium uses."""
    return parse(medium).parameters
