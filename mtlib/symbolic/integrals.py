"""Closed-form integrals over [0, ∞) for the ansatz u = ψ e^{−x/Λ} sin(qx): sums of exponentials.

A density is a polynomial in ``u, u_x, u_xx, v``; the ansatz is a sum of two exponentials e^{(−1/Λ ± iq)x},
so every product of ansatz factors is again a finite sum of exponentials e^{−s x}, and ∫_0^∞ e^{−s x} dx =
1/s. The nested v(x) = ∫_x^∞ g(u') dy is such a sum too (each exponential divided by its own rate), so the
coupling term (ε/2)∫v² is exact in closed form — no quadrature and no ``integrate()`` on trig products.
:func:`ansatz_integral` does this for any polynomial density, :func:`ansatz_boundary_value` evaluates such a
polynomial at x = 0, :func:`ansatz_shortening_profile` gives v(x) itself and :func:`shortening_cross_integral`
∫v₁v₂ for two shortenings. The ansatz parameters ψ, Λ, q (and a = 1/Λ) are defined here.
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

import mtlib.model as model
from ..model import u, u_x, u_xx, v, x
from ..model.expression import MODEL_SYMBOLS, to_expression

__all__ = ["psi", "Lambda", "q", "a", "ansatz", "ansatz_integral", "ansatz_boundary_value",
           "ansatz_shortening_profile", "shortening_cross_integral"]

# --- the ansatz parameters ---------------------------------------------------------------------
psi = sp.Symbol("psi", real=True)
Lambda = sp.Symbol("Lambda", positive=True)
q = sp.Symbol("q", positive=True)
#: 1/Λ, the natural variable of the closed forms (rates are integer combinations of a and iq)
a = sp.Symbol("a", positive=True)
#: the names the text of a density may use: the model's symbols and the ansatz parameters
_SYMBOLS = dict(MODEL_SYMBOLS, psi=psi, Lambda=Lambda, q=q)


def _expr(value) -> sp.Expr:
    """A density, shortening or boundary expression as SymPy: text is parsed safely, never sympified."""
    return to_expression(value, symbols=_SYMBOLS)


def ansatz() -> sp.Expr:
    """The variational ansatz u(x) = ψ e^{−x/Λ} sin(qx).

    >>> ansatz()
    psi*exp(-x/Lambda)*sin(q*x)
    """
    return psi * sp.exp(-x / Lambda) * sp.sin(q * x)


# --- sums of exponentials ------------------------------------------------------------------------
# A function of x is a dict {(k1, k2, d): c} meaning Σ ψ^(k1+k2) a^d c(q/a) e^{r x}, with the rate
# r = −(k1+k2)a + i(k1−k2)q: k1 factors of e^{(−a+iq)x} and k2 of e^{(−a−iq)x}, each carrying one ψ.
# Every derivative multiplies by a rate (degree +1 in (a, q)) and every integral divides by one
# (degree −1), so each piece is homogeneous: we set ψ = a = 1 and keep (k1 + k2, d) in the key.
# The coefficients are then rational functions of q alone over the Gaussian rationals, whose
# univariate arithmetic (and gcds) is far faster than multivariate cancellation or expand().

@lru_cache(maxsize=1)
def _field():
    from sympy.polys.fields import field

    K, Q = field([q], sp.QQ_I)
    return K, Q, K.domain.convert(sp.I)


def _rate(key):
    K, Q, i = _field()
    k1, k2, _ = key
    return -(k1 + k2) + (k1 - k2) * i * Q


def _one():
    return {(0, 0, 0): _field()[0].one}


def _mul(f, g):
    out = {}
    for (a1, b1, d1), c1 in f.items():
        for (a2, b2, d2), c2 in g.items():
            k = (a1 + a2, b1 + b2, d1 + d2)
            out[k] = out.get(k, 0) + c1 * c2
    return {k: c for k, c in out.items() if c != 0}


def _add(f, g, scale=1):
    out = dict(f)
    for k, c in g.items():
        out[k] = out.get(k, 0) + scale * c
    return {k: c for k, c in out.items() if c != 0}


def _deriv(f):
    return {(k1, k2, d + 1): c * _rate((k1, k2, d)) for (k1, k2, d), c in f.items()}


def _tail(f, what):
    """∫_x^∞ f(y) dy: each exponential divided by minus its rate (all rates have Re < 0)."""
    if any(k1 + k2 == 0 for k1, k2, _ in f):
        raise ValueError(f"{what} has a constant part, so its integral over [x, ∞) diverges")
    return {(k1, k2, d - 1): -c / _rate((k1, k2, d)) for (k1, k2, d), c in f.items()}


def _grouped(f, shift=0, divide=False):
    out = {}
    for (k1, k2, d), c in f.items():
        key = (k1 + k2, d + shift)
        out[key] = out.get(key, 0) + (-c / _rate((k1, k2, d)) if divide else c)
    return out


def _total(f, what):
    """∫_0^∞ f(x) dx as {(ψ-degree, a-degree): coefficient}."""
    if any(k1 + k2 == 0 for k1, k2, _ in f):
        raise ValueError(f"{what} does not decay at large x (it has a constant part), so ∫_0^∞ diverges")
    return _grouped(f, shift=-1, divide=True)


def _to_real_expr(groups) -> sp.Expr:
    """Σ ψ^n a^d C(q/a) as a SymPy expression in ψ, a, q (imaginary parts cancel exactly)."""
    total = sp.S.Zero
    for (n, d), el in groups.items():
        if el == 0:
            continue
        num, den = el.numer, el.denom
        # make the denominator real: multiply by its complex conjugate (q is real)
        conj = den.ring.from_dict({m: type(c)(c.x, -c.y) for m, c in den.terms()})
        num, den = num * conj, den * conj
        if any(c.y != 0 for _, c in den.terms()) or any(c.y != 0 for _, c in num.terms()):
            # would mean a bug in the bookkeeping: the integral of a real density is real
            raise ArithmeticError(f"ansatz integral is not real: {el}")
        expr = sp.cancel(num.as_expr() / den.as_expr())
        total += psi**n * a**d * expr.subs(q, q / a)
    return total


class _Ansatz:
    """u, u', u'' and v of the ansatz as exponential sums, with cached powers."""

    def __init__(self, shortening: sp.Expr):
        K, Q, i = _field()
        half_i = K(1) / (2 * i)
        self.u = {(1, 0, 0): half_i, (0, 1, 0): -half_i}
        self.u_x = _deriv(self.u)
        self.u_xx = _deriv(self.u_x)
        g = _poly_in(shortening, (u_x,), "shortening density")
        self.g = self._evaluate(g, {u_x: self.u_x})
        self.v = _tail(self.g, "the shortening density")
        self._pow = {}

    def power(self, name, n):
        if n == 0:
            return _one()
        key = (name, n)
        if key not in self._pow:
            self._pow[key] = _mul(self.power(name, n - 1), getattr(self, name))
        return self._pow[key]

    def _evaluate(self, poly, values):
        out = {}
        for monom, coeff in poly.terms():
            term = {(0, 0, 0): _field()[0](sp.Rational(coeff))}
            for gen, n in zip(poly.gens, monom):
                for _ in range(n):
                    term = _mul(term, values[gen])
            out = _add(out, term)
        return out


def _poly_in(expr, gens, what):
    expr = _expr(expr)
    if not expr.is_polynomial(*gens):
        raise ValueError(
            f"{what} {expr} is not a polynomial in {', '.join(map(str, gens))}: its ansatz integral has no "
            "closed form here (expand it, e.g. with effective_eta, or integrate it numerically)"
        )
    return sp.Poly(sp.expand(expr), *gens)


_LOCAL = (u, u_x, u_xx, v)


@lru_cache(maxsize=8)
def _ansatz_for(shortening: sp.Expr) -> _Ansatz:
    return _Ansatz(shortening)


def _monomial_integral(ans: _Ansatz, monom) -> sp.Expr:
    term = _one()
    for name, n in zip(("u", "u_x", "u_xx", "v"), monom):
        term = _mul(term, ans.power(name, n))
    return _to_real_expr(_total(term, f"the monomial {monom} of (u, u_x, u_xx, v)"))


def _in_lambda(expr: sp.Expr) -> sp.Expr:
    return sp.factor(sp.cancel(expr.subs(a, 1 / Lambda)))


def ansatz_integral(density, shortening=model.SHORTENING) -> sp.Expr:
    """∫_0^∞ density(u, u_x, u_xx, v) dx in closed form for the ansatz, v = ∫_x^∞ shortening(u_x).

    ``density`` must be a polynomial in ``u, u_x, u_xx, v`` (coefficients may contain the
    parameters); ``shortening`` a polynomial in ``u_x``. Non-polynomial densities (the stiffening
    medium) raise ValueError: they have no closed form and are integrated numerically elsewhere.

    >>> ansatz_integral(model.FOUNDATION)
    Lambda**3*psi**2*q**2/(8*(Lambda**2*q**2 + 1))
    >>> ansatz_integral(model.COUPLING).subs({Lambda: 1, q: 1, psi: 1})
    7*epsilon/5120
    """
    density = _expr(density)
    extra = density.free_symbols & {x, psi, Lambda, q}
    if extra:
        raise ValueError(f"density {density} must be a function of u, u_x, u_xx, v and parameters, not of {extra}")
    poly = _poly_in(density, _LOCAL, "density")
    ans = _ansatz_for(_expr(shortening))
    total = sp.S.Zero
    for monom, coeff in poly.terms():
        if sum(monom) == 0:
            raise ValueError(f"density {density} has a constant part: its integral over [0, ∞) diverges")
        total += coeff * _monomial_integral(ans, monom)
    return _in_lambda(total) if total != 0 else total


def ansatz_boundary_value(expr, shortening=model.SHORTENING) -> sp.Expr:
    """The value at x = 0 of a polynomial in (u, u_x, u_xx, v) for the ansatz (e.g. v(0) for the work).

    >>> ansatz_boundary_value(v)
    Lambda*psi**2*q**2/8
    """
    poly = _poly_in(expr, _LOCAL, "boundary expression")
    ans = _ansatz_for(_expr(shortening))
    total = sp.S.Zero
    for monom, coeff in poly.terms():
        term = _one()
        for name, n in zip(("u", "u_x", "u_xx", "v"), monom):
            term = _mul(term, ans.power(name, n))
        total += coeff * _to_real_expr(_grouped(term))
    return _in_lambda(total)


def ansatz_shortening_profile(shortening=model.SHORTENING) -> sp.Expr:
    """v(x) = ∫_x^∞ shortening(u'(y)) dy for the ansatz, in closed form (real, in x, ψ, Λ, q).

    >>> sp.simplify(ansatz_shortening_profile().subs(x, 0) - ansatz_boundary_value(v))
    0
    >>> sp.factor(sp.simplify(ansatz_shortening_profile()))
    psi**2*(Lambda**2*q**2 - Lambda*q*sin(2*q*x) - cos(2*q*x) + 1)*exp(-2*x/Lambda)/(8*Lambda)
    """
    ans = _Ansatz(_expr(shortening))
    total = sp.S.Zero
    for (k1, k2, d), c in ans.v.items():
        rate = -(k1 + k2) * a + (k1 - k2) * sp.I * q
        coeff = c.as_expr().subs(q, q / a) * a**d * psi**(k1 + k2)
        total += coeff * sp.exp(rate * x)
    # a + bI with a, b real after expand_complex; b cancels identically (checked in the tests by
    # quadrature), but SymPy does not always see it, so keep the I-free part explicitly
    real = sp.expand(sp.expand_complex(sp.expand(total))).coeff(sp.I, 0)
    return real.subs(a, 1 / Lambda)


def shortening_cross_integral(first, second) -> sp.Expr:
    """∫_0^∞ v₁ v₂ dx in closed form for the ansatz, v_i = ∫_x^∞ shortening_i(u') dy (in ψ, Λ, q).

    >>> sp.simplify(shortening_cross_integral(model.SHORTENING, model.SHORTENING)
    ...             - 2 * ansatz_integral(model.COUPLING) / model.eps)
    0
    """
    v1 = _tail(_Ansatz(first).g, "g")
    v2 = _tail(_Ansatz(second).g, "g")
    cross = _total(_mul(v1, v2), "v1 v2")
    return _in_lambda(_to_real_expr(cross))
