"""SymPy derivations for the ansatz u = ψ e^{−x/Λ} sin(qx): exact energy, asymptotics, corrections.

Everything here is computed from the energy densities of :mod:`mtlib.model` (one source of truth):
a density is a polynomial in ``u, u_x, u_xx, v``; the ansatz is a sum of two exponentials
e^{(−1/Λ ± iq)x}, so every product of ansatz factors is again a finite sum of exponentials e^{−s x},
and ∫_0^∞ e^{−s x} dx = 1/s. The nested v(x) = ∫_x^∞ g(u') dy is such a sum too (each exponential
divided by its own rate), so the coupling term (ε/2)∫v² is exact in closed form — no quadrature and
no ``integrate()`` on trig products. :func:`ansatz_integral` does this for any polynomial density.

The main results (cached on disk, see :mod:`mtlib.cache`):

* :func:`exact_energy` — E(ψ, Λ, q; φ, ε, η) in closed form; :func:`energy_coefficients` — a2, a4.
* :func:`leading_order_energy`, :func:`leading_order_minimum` — the paper's asymptotics.
* :func:`threshold` — φc(Λ, q), the load where the ψ² coefficient of E changes sign.
* :func:`asymptotic_results` — Λ, ψ, φc, η_geometric as expressions in the model's symbols.
* :func:`first_order_corrections` — one order beyond the paper.
* :func:`geometric_correction`, :func:`stiffening_identity` (and :func:`mtlib.model.effective_eta`).

>>> r = asymptotic_results()
>>> r["Lambda"]
2*sqrt(3)*sqrt(eta)/sqrt(epsilon)
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

import mtlib.model as model
from ..cache import disk_cached
from ..model import eps, eta, phi, u, u_x, u_xx, v, x
from ..model.expression import MODEL_SYMBOLS, to_expression

# --- the ansatz parameters ---------------------------------------------------------------------
psi = sp.Symbol("psi", real=True)
Lambda = sp.Symbol("Lambda", positive=True)
q = sp.Symbol("q", positive=True)
#: 1/Λ, the natural variable of the closed forms (rates are integer combinations of a and iq)
_a = sp.Symbol("a", positive=True)
#: the names the text of a density may use: the model's symbols and the ansatz parameters
_SYMBOLS = dict(MODEL_SYMBOLS, psi=psi, Lambda=Lambda, q=q)


def _expr(value) -> sp.Expr:
    """A density, shortening or boundary expression as SymPy: text is parsed safely, never sympified."""
    return to_expression(value, symbols=_SYMBOLS)


__all__ = [
    "psi", "Lambda", "q", "ansatz", "ansatz_integral", "ansatz_boundary_value", "energy_terms",
    "exact_energy", "energy_coefficients", "threshold", "threshold_series", "leading_order_energy",
    "leading_order_minimum", "asymptotic_results", "first_order_corrections", "geometric_correction",
    "stiffening_identity", "asymptotic_eta", "shortening_expansion", "ansatz_shortening_profile",
]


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
        total += psi**n * _a**d * expr.subs(q, q / _a)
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
    return sp.factor(sp.cancel(expr.subs(_a, 1 / Lambda)))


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


# --- the energy of the ansatz ----------------------------------------------------------------------

def shortening_expansion(order: int = 4) -> sp.Expr:
    """The geometric shortening √(1+u'²) − 1 (model.SHORTENING_GEOMETRIC) expanded to ``order`` in u'.

    >>> shortening_expansion(4)
    -u_x**4/8 + u_x**2/2
    """
    if not isinstance(order, int) or order < 2 or order % 2:
        raise ValueError(f"order={order!r} must be an even integer >= 2")
    return sp.series(model.SHORTENING_GEOMETRIC, u_x, 0, order + 1).removeO()


def _model_densities(medium: str, geometric: bool):
    """(densities name -> expression, shortening) from the model, as a Params-free description."""
    if not isinstance(medium, str):
        raise ValueError(f"medium={medium!r} must be a string: a name in {sorted(model.MEDIA)} or an expression in u")
    m = model.parse(medium)
    terms = {"bending": model.BENDING, **m.terms, "coupling": model.COUPLING}
    if not m.expression.is_polynomial(u):
        raise ValueError(
            f"medium {medium!r} is not a polynomial in u, so the ansatz energy has no closed form; "
            "use effective_eta() for its quartic approximation or a numerical integration of it"
        )
    shortening = shortening_expansion(4) if geometric else model.SHORTENING
    return terms, shortening


def _truncate_psi(expr, degree):
    poly = sp.Poly(sp.expand(expr), psi)
    return sum((c * psi**m[0] for m, c in poly.terms() if m[0] <= degree), sp.S.Zero)


def energy_terms(medium: str = "quartic", geometric: bool = False) -> dict[str, sp.Expr]:
    """The closed-form ansatz integral of each energy term, name -> expression in ψ, Λ, q and parameters.

    Keys are the model's term names plus ``work`` (= WORK_COEFFICIENT · v(0)). With ``geometric``
    the shortening is expanded to fourth order in u' and every term is truncated at ψ⁴: the ψ⁶
    part of (ε/2)∫v² is of the same order as the u'⁶ term of the expansion that is dropped, so
    keeping it would be inconsistent.

    >>> energy_terms()["work"]
    -Lambda*phi*psi**2*q**2/8
    """
    def compute():
        terms, shortening = _model_densities(medium, geometric)
        out = {name: ansatz_integral(expr, shortening) for name, expr in terms.items()}
        out["work"] = sp.factor(model.WORK_COEFFICIENT * ansatz_boundary_value(v, shortening))
        if geometric:
            out = {k: sp.factor(_truncate_psi(e, 4)) for k, e in out.items()}
        return out

    return dict(_cached("energy_terms", (medium, geometric), compute))


def _cached(name, args, compute):
    medium, geometric = args
    terms, shortening = _model_densities(medium, geometric)
    inputs = (sp.Tuple(*[sp.Tuple(sp.Symbol(k), e) for k, e in sorted(terms.items())]),
              shortening, model.WORK_COEFFICIENT, sp.Symbol(str(geometric)))
    return _memory_cached(name, inputs, compute)


_MEMORY: dict = {}


def _memory_cached(name, inputs, compute):
    key = (name, sp.srepr(inputs))
    if key not in _MEMORY:
        _MEMORY[key] = disk_cached(name, inputs, compute)
    return _MEMORY[key]


def exact_energy(medium: str = "quartic", geometric: bool = False) -> sp.Expr:
    """E(ψ, Λ, q; φ, ε, η) = Σ of :func:`energy_terms`: the exact energy of the ansatz, in closed form.

    >>> E = exact_energy()
    >>> sorted(map(str, E.free_symbols))
    ['Lambda', 'epsilon', 'eta', 'phi', 'psi', 'q']
    """
    return sp.Add(*energy_terms(medium, geometric).values())


def energy_coefficients(medium: str = "quartic", geometric: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """(a2, a4) with E = a2 ψ² + a4 ψ⁴; functions of Λ, q and the parameters.

    ψ enters only as ψ² and ψ⁴ for the quartic model, so ψ can be eliminated analytically:
    for a2 < 0 the minimum is at ψ² = −a2/(2a4) with E = −a2²/(4a4).

    >>> a2, a4 = energy_coefficients()
    >>> sp.factor(a2.subs(q, 1))
    -(Lambda**4*phi - 2*Lambda**4 + Lambda**2*phi - 6*Lambda**2 - 5)/(8*Lambda*(Lambda**2 + 1))
    """
    def compute():
        E = sp.expand(exact_energy(medium, geometric), psi)
        poly = sp.Poly(sp.expand(E), psi)
        degrees = {m[0] for m, _ in poly.terms()}
        if not degrees <= {2, 4}:
            raise ValueError(
                f"the ansatz energy of medium {medium!r} has powers of ψ {sorted(degrees)}, not only ψ² and ψ⁴: "
                "it is not of the form a2 ψ² + a4 ψ⁴"
            )
        return tuple(sp.factor(sp.cancel(poly.coeff_monomial(psi**n))) for n in (2, 4))

    return _cached("energy_coefficients", (medium, geometric), compute)


# --- thresholds and asymptotics --------------------------------------------------------------------

def threshold() -> sp.Expr:
    """φc(Λ, q): the load at which the ψ² coefficient a2 of the exact ansatz energy changes sign.

    a2 = (1/2)[∫u''² + ∫u²] − (φ/2)∫u'² per ψ² is linear in φ, so the family of shapes
    e^{−x/Λ} sin(qx) (fixed Λ, q) is unstable to growth of ψ exactly when φ > φc(Λ, q) =
    (∫u''² + ∫u²)/∫u'². Minimising over q gives the threshold of the ansatz at fixed Λ.

    >>> sp.simplify(threshold().subs(q, 1))
    (2*Lambda**4 + ...
    """
    def compute():
        a2, _ = energy_coefficients()
        a2 = a2.subs(eps, 0)  # a2 does not contain ε; subs guards the claim below
        slope = sp.diff(a2, phi)
        return sp.factor(sp.cancel(-a2.subs(phi, 0) / slope))

    return _memory_cached("threshold", (model.BENDING, model.FOUNDATION, model.SHORTENING), compute)


def threshold_series(order: int = 4) -> tuple[sp.Expr, sp.Expr]:
    """(φc(Λ), q*(Λ)) minimised over q, as series in 1/Λ up to and including Λ^(−order).

    >>> threshold_series(2)[0]
    2 + 4/Lambda**2
    """
    def compute():
        pc = threshold().subs(Lambda, 1 / _a)
        # q² = 1 + Σ c_k a^k; solve ∂φc/∂q = 0 order by order in a
        cs = sp.symbols(f"c1:{order + 1}")
        qq = sp.sqrt(1 + sum(c * _a**k for k, c in enumerate(cs, 1)))
        dpc = sp.diff(pc, q).subs(q, qq)
        ser = sp.series(dpc, _a, 0, order + 1).removeO()
        sol = {}
        for k in range(1, order + 1):
            eq = sp.expand(ser.coeff(_a, k)).subs(sol)
            free = [c for c in cs if c not in sol and eq.has(c)]
            if free:
                sol[free[0]] = sp.solve(eq, free[0])[0]
        qstar = sp.series(qq.subs(sol).subs({c: 0 for c in cs}), _a, 0, order + 1).removeO()
        pstar = sp.series(pc.subs(q, qq.subs(sol).subs({c: 0 for c in cs})), _a, 0, order + 1).removeO()
        return pstar.subs(_a, 1 / Lambda), qstar.subs(_a, 1 / Lambda)

    if not isinstance(order, int) or order < 2:
        raise ValueError(f"order={order!r} must be an integer >= 2")
    return _memory_cached("threshold_series", (sp.Integer(order), model.BENDING, model.FOUNDATION), compute)


#: bookkeeping for "Λ ≫ 1 with εΛ² = O(1)": Λ → Λ/τ, ε → ετ², then E = E_lead/τ + O(τ)
_tau = sp.Symbol("tau", positive=True)


def leading_order_energy(medium: str = "quartic", geometric: bool = False) -> sp.Expr:
    """The exact ansatz energy to leading order in 1/Λ with εΛ² fixed: the terms ∝ Λ and ∝ εΛ³.

    >>> sp.expand(leading_order_energy())
    Lambda**3*epsilon*psi**4*q**4/512 + 3*Lambda*eta*psi**4/128 - Lambda*phi*psi**2*q**2/8 + Lambda*psi**2*q**4/8 + Lambda*psi**2/8
    """
    def compute():
        out = sp.S.Zero
        for term in energy_terms(medium, geometric).values():
            scaled = sp.cancel(term.subs({Lambda: Lambda / _tau, eps: eps * _tau**2}) * _tau)
            out += scaled.subs(_tau, 0)
        return sp.expand(out)

    return _cached("leading_order_energy", (medium, geometric), compute)


def leading_order_minimum(medium: str = "quartic", geometric: bool = False) -> dict[str, sp.Expr]:
    """Minimise the leading-order energy near threshold: q, then Λ and ψ (positive branch).

    The ψ² part, Λψ²(q⁴ + 1 − φq²)/8, is minimised at q² = φ/2, i.e. q = 1 at the threshold φ = 2;
    the q-dependence of the ψ⁴ part shifts q only at O(φ − 2) (see :func:`first_order_corrections`).
    At q = 1, ∂E/∂ψ = ∂E/∂Λ = 0 give Λ and ψ.

    >>> r = leading_order_minimum()
    >>> r["Lambda"], r["psi"]
    (2*sqrt(3)*sqrt(eta)/sqrt(epsilon), 2*sqrt(3*phi - 6)/(3*sqrt(eta)))
    """
    def compute():
        E = leading_order_energy(medium, geometric)
        quad = E.coeff(psi, 2)
        q2 = sp.Symbol("q2", positive=True)
        q_lin = sp.sqrt(sp.solve(sp.diff(quad.subs(q, sp.sqrt(q2)), q2), q2)[0])  # sqrt(phi/2)
        q_c = q_lin.subs(phi, 2)
        E1 = E.subs(q, q_c)
        P = sp.Symbol("P", positive=True)  # ψ²
        E1 = E1.subs(psi, sp.sqrt(P))
        sols = sp.solve([sp.diff(E1, P), sp.diff(E1, Lambda)], [P, Lambda], dict=True)
        # ε is only nonnegative in the model, so SymPy cannot drop Λ < 0 by itself: test a sample point
        sols = [s for s in sols if s[P] != 0 and s[Lambda].subs({eps: 1, eta: 1, phi: 3}) > 0]
        if len(sols) != 1:
            raise ArithmeticError(f"expected one buckled minimum of the leading-order energy, got {sols}")
        s = sols[0]
        return {"q_linear": q_lin, "q": q_c, "Lambda": sp.simplify(s[Lambda]),
                "psi": sp.simplify(sp.sqrt(s[P]))}

    return _cached("leading_order_minimum", (medium, geometric), compute)


def asymptotic_results() -> dict[str, sp.Expr]:
    """The paper's asymptotic formulas, derived: keys ``Lambda``, ``psi``, ``phi_c``, ``eta_geometric``.

    Expressions in the model's symbols φ, ε, η:

    * ``Lambda`` = √(12η/ε) — minimum of the leading-order ansatz energy (terms ∝ Λ and εΛ³);
    * ``phi_c`` = 2 + 4Λ⁻² = 2 + ε/(3η) — the threshold φc(Λ) of the exact ansatz energy at fixed Λ
      (where a2, minimised over q, changes sign), to O(Λ⁻²), evaluated at that Λ;
    * ``psi`` = √(4(φ − φc)/(3η)) — the positive branch (−ψ is the same shape mirrored), with φc above;
    * ``eta_geometric`` = η + φc/2 — the effective quartic coefficient once the geometric shortening
      √(1+u'²) − 1 is kept to O(u'⁴); it replaces η in Λ and ψ near threshold.

    >>> r = asymptotic_results()
    >>> r["phi_c"], r["eta_geometric"]
    (epsilon/(3*eta) + 2, epsilon/(6*eta) + eta + 1)
    """
    def compute():
        lead = leading_order_minimum()
        Lam = lead["Lambda"]
        pc_series, _ = threshold_series(2)
        phi_c = sp.expand(pc_series.subs(Lambda, Lam))
        psi_lead = lead["psi"]
        # ψ_lead ∝ √(φ − 2): the threshold 2 is the leading φc; replacing it by φc(Λ) is the paper's form
        psi_c = psi_lead.subs(phi, phi - phi_c + 2)
        geo = geometric_correction()
        eta_geo = geo["eta_effective"].subs(phi, phi_c)
        return {"Lambda": Lam, "psi": psi_c, "phi_c": phi_c, "eta_geometric": sp.expand(eta_geo)}

    return dict(_memory_cached("asymptotic_results", (model.BENDING, model.FOUNDATION, model.NONLINEARITY,
                                                     model.COUPLING, model.SHORTENING,
                                                     model.SHORTENING_GEOMETRIC, model.WORK_COEFFICIENT),
                               compute))


def first_order_corrections() -> dict[str, sp.Expr]:
    """One order beyond the paper: the minimum of the exact ansatz energy to first order.

    Near threshold, δ = φ − 2 ≪ 1, and with Λ⁻² ~ ε/η ≪ δ (so that 4Λ⁻² is a correction to δ), the
    bookkeeping δ = t d, ε = t² e, Λ = ℓ/t, ψ² = t p, q = 1 + tσ makes every leading term of E of
    order t. Expanding E/t = E0(p, ℓ) + t E1(p, ℓ, σ) + O(t²) and solving ∇E = 0 order by order
    (σ from ∂E1/∂σ = 0, since E0 does not depend on it) gives corrections of relative order δ and
    ε/(ηδ). Returns ``q``, ``Lambda``, ``psi`` (first-order expressions in φ, ε, η) and
    ``Lambda_relative``, ``psi_relative`` (the bracket in X = X_paper·(1 + bracket), with X_paper
    the leading-order result at φc = 2).

    >>> sp.expand(first_order_corrections()["q"])
    phi/8 + 3/4
    """
    def compute():
        a2, a4 = energy_coefficients()
        t, ell, p, sig, d, e = sp.symbols("t ell p sigma d e", positive=True)
        sub = {Lambda: ell / t, q: 1 + t * sig, phi: 2 + t * d, eps: t**2 * e}
        E = sp.cancel((a2.subs(sub) * t * p + a4.subs(sub) * t**2 * p**2) / t)
        ser = sp.series(E, t, 0, 2).removeO()
        E0, E1 = sp.expand(ser.coeff(t, 0)), sp.expand(ser.coeff(t, 1))
        if E0.has(sig):
            raise ArithmeticError("the leading order unexpectedly depends on q")
        sols = [s for s in sp.solve([sp.diff(E0, p), sp.diff(E0, ell)], [p, ell], dict=True) if s[p] != 0]
        if len(sols) != 1:
            raise ArithmeticError(f"expected one buckled leading-order minimum, got {sols}")
        s0 = sols[0]
        sigma0 = sp.solve(sp.diff(E1, sig).subs(s0), sig)[0]
        H = sp.hessian(E0, (p, ell)).subs(s0)
        g1 = sp.Matrix([sp.diff(E1, p), sp.diff(E1, ell)]).subs(s0).subs(sig, sigma0)
        p1, ell1 = (sp.simplify(c) for c in -H.LUsolve(g1))
        back = {d: phi - 2, e: eps}  # t = 1: the bookkeeping symbols are the physical ones
        lam_rel = sp.expand(sp.simplify(ell1 / s0[ell]).subs(back))
        psi_rel = sp.expand(sp.simplify(p1 / (2 * s0[p])).subs(back))  # √(P0(1 + p1/P0)) to first order
        lam0 = s0[ell].subs(back)
        psi0 = sp.sqrt(s0[p]).subs(back)
        return {"q": sp.expand((1 + sigma0).subs(back)), "Lambda": lam0 * (1 + lam_rel),
                "psi": psi0 * (1 + psi_rel), "Lambda_relative": lam_rel, "psi_relative": psi_rel,
                "energy_orders": (E0.subs(back), E1.subs(back))}

    return _memory_cached("first_order_corrections", (model.BENDING, model.FOUNDATION, model.NONLINEARITY,
                                                     model.COUPLING, model.SHORTENING, model.WORK_COEFFICIENT),
                          compute)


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
        rate = -(k1 + k2) * _a + (k1 - k2) * sp.I * q
        coeff = c.as_expr().subs(q, q / _a) * _a**d * psi**(k1 + k2)
        total += coeff * sp.exp(rate * x)
    # a + bI with a, b real after expand_complex; b cancels identically (checked in the tests by
    # quadrature), but SymPy does not always see it, so keep the I-free part explicitly
    real = sp.expand(sp.expand_complex(sp.expand(total))).coeff(sp.I, 0)
    return real.subs(_a, 1 / Lambda)


def geometric_correction() -> dict[str, sp.Expr]:
    """How the geometric shortening √(1+u'²) − 1 (to O(u'⁴)) changes the leading-order energy.

    Returns ``eta_effective`` (η + φ/2: the quartic model with this η has the same leading-order
    energy), ``work_quartic`` and ``coupling_sextic`` (the leading ψ⁴ part of the work term and the
    leading ψ⁶ part of the ε term, the latter being of relative size ψ² ~ (φ − 2)/η and dropped).

    >>> geometric_correction()["eta_effective"]
    eta + phi/2
    """
    def compute():
        E_geo = leading_order_energy(geometric=True)
        E_lin = leading_order_energy()
        # find η' with E_lin(η') == E_geo at q = 1 (the leading q): the extra ψ⁴Λ term maps onto η
        eta_p = sp.Symbol("eta_p")
        sol = sp.solve(sp.expand((E_lin.subs(eta, eta_p) - E_geo).subs(q, 1)), eta_p)
        if len(sol) != 1:
            raise ArithmeticError(f"the geometric term does not map onto a shift of η: {sol}")
        # the pieces, for the record: −φ·(−1/8)∫u'⁴ from the work, and the ψ⁶ cross term of (ε/2)∫v²
        g4 = shortening_expansion(4) - model.SHORTENING
        work_quartic = sp.factor(model.WORK_COEFFICIENT * ansatz_boundary_value(v, g4))
        v2 = _tail(_Ansatz(model.SHORTENING).g, "g")
        v4 = _tail(_Ansatz(g4).g, "g")
        cross = _total(_mul(v2, v4), "v2 v4")
        coupling_sextic = sp.factor(eps * _in_lambda(_to_real_expr(cross)))  # (ε/2)·2·∫v2 v4
        return {"eta_effective": sp.expand(sol[0]), "work_quartic": work_quartic,
                "coupling_sextic": coupling_sextic}

    return _memory_cached("geometric_correction", (model.SHORTENING_GEOMETRIC, model.WORK_COEFFICIENT,
                                                   model.COUPLING, model.NONLINEARITY), compute)


def stiffening_identity() -> dict[str, sp.Expr]:
    """The paper's strain-stiffening medium, rewritten for |u| < u_s and expanded at small u.

    Returns ``rational`` (½u²/(1 − u²/u_s²)), ``difference`` (model form − rational, simplified:
    0), ``series`` (to O(u⁶)) and ``eta`` (2/u_s²).

    >>> stiffening_identity()["eta"]
    2/u_s**2
    """
    W = model.MEDIA["stiffening"].expression

    def compute():
        rational = u**2 / 2 / (1 - u**2 / model.us**2)
        smooth = model.remove_abs_near_zero(W)
        return {"rational": rational, "difference": sp.simplify(smooth - rational),
                "series": sp.series(smooth, u, 0, 7).removeO(), "eta": model.effective_eta(W)}

    return dict(_memory_cached("stiffening_identity", (W,), compute))


@lru_cache(maxsize=1)
def _eta_geometric_function():
    return sp.lambdify((phi, eps, eta), asymptotic_results()["eta_geometric"], modules="math")


def asymptotic_eta(params) -> float:
    """The η the asymptotic formulas take for ``params`` (a :class:`mtlib.model.Params`).

    The medium enters through its effective η (the u⁴ coefficient of W at u = 0); with
    ``geometric=True`` that η becomes ``eta_geometric`` = η + φc/2 (:func:`asymptotic_results`).

    >>> from mtlib.model import Params
    >>> round(asymptotic_eta(Params(phi=2.5, eps=0.01, eta=1.0, geometric=True)), 6)  # 1 + 1 + ε/(6η)
    2.001667
    """
    value = params.eta_effective
    if not params.geometric:
        return value
    if value == 0:  # φc = 2 + ε/(3η): the correction is undefined without a u⁴ term of the medium's own
        raise ValueError(f"medium {params.medium!r} has no u**4 term (eta_effective = 0): with geometric=True the "
                         "asymptotic eta + phi_c/2 (phi_c = 2 + eps/(3 eta)) is undefined; allowed: a medium with a "
                         "u**4 term, or geometric=False")
    return float(_eta_geometric_function()(params.phi, params.eps, value))
