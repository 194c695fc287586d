"""The asymptotics of the ansatz energy: threshold, the paper's formulas, one order beyond, geometric correction.

* :func:`threshold` — φc(Λ, q), the load where the ψ² coefficient of E changes sign; :func:`threshold_series`
  its minimum over q as a series in 1/Λ.
* :func:`leading_order_energy`, :func:`leading_order_minimum` — the paper's asymptotics.
* :func:`asymptotic_results` — Λ, ψ, φc, η_geometric as expressions in the model's symbols; :func:`asymptotic_eta`
  the η they take for given parameters.
* :func:`first_order_corrections` — one order beyond the paper.
* :func:`geometric_correction`, :func:`stiffening_identity` (and :func:`mtlib.model.effective_eta`).

Each result is derived from :mod:`~mtlib.symbolic.ansatz_terms` and cached on disk (see :mod:`mtlib.cache`).
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

import mtlib.model as model
from ..model import eps, eta, phi, u, v
from .ansatz_terms import cached, energy_coefficients, energy_terms, memory_cached, shortening_expansion
from .integrals import Lambda, a, ansatz_boundary_value, psi, q, shortening_cross_integral

__all__ = ["threshold", "threshold_series", "leading_order_energy", "leading_order_minimum", "asymptotic_results",
           "first_order_corrections", "geometric_correction", "stiffening_identity", "asymptotic_eta",
           "asymptotic_functions"]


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

    return memory_cached("threshold", (model.BENDING, model.FOUNDATION, model.SHORTENING), compute)


def threshold_series(order: int = 4) -> tuple[sp.Expr, sp.Expr]:
    """(φc(Λ), q*(Λ)) minimised over q, as series in 1/Λ up to and including Λ^(−order).

    >>> threshold_series(2)[0]
    2 + 4/Lambda**2
    """
    def compute():
        pc = threshold().subs(Lambda, 1 / a)
        # q² = 1 + Σ c_k a^k; solve ∂φc/∂q = 0 order by order in a
        cs = sp.symbols(f"c1:{order + 1}")
        qq = sp.sqrt(1 + sum(c * a**k for k, c in enumerate(cs, 1)))
        dpc = sp.diff(pc, q).subs(q, qq)
        ser = sp.series(dpc, a, 0, order + 1).removeO()
        sol = {}
        for k in range(1, order + 1):
            eq = sp.expand(ser.coeff(a, k)).subs(sol)
            free = [c for c in cs if c not in sol and eq.has(c)]
            if free:
                sol[free[0]] = sp.solve(eq, free[0])[0]
        qstar = sp.series(qq.subs(sol).subs({c: 0 for c in cs}), a, 0, order + 1).removeO()
        pstar = sp.series(pc.subs(q, qq.subs(sol).subs({c: 0 for c in cs})), a, 0, order + 1).removeO()
        return pstar.subs(a, 1 / Lambda), qstar.subs(a, 1 / Lambda)

    if not isinstance(order, int) or order < 2:
        raise ValueError(f"order={order!r} must be an integer >= 2")
    return memory_cached("threshold_series", (sp.Integer(order), model.BENDING, model.FOUNDATION), compute)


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

    return cached("leading_order_energy", (medium, geometric), compute)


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

    return cached("leading_order_minimum", (medium, geometric), compute)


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

    return dict(memory_cached("asymptotic_results", (model.BENDING, model.FOUNDATION, model.NONLINEARITY,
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

    return memory_cached("first_order_corrections", (model.BENDING, model.FOUNDATION, model.NONLINEARITY,
                                                    model.COUPLING, model.SHORTENING, model.WORK_COEFFICIENT),
                         compute)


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
        coupling_sextic = sp.factor(eps * shortening_cross_integral(model.SHORTENING, g4))  # (ε/2)·2·∫v2 v4
        return {"eta_effective": sp.expand(sol[0]), "work_quartic": work_quartic,
                "coupling_sextic": coupling_sextic}

    return memory_cached("geometric_correction", (model.SHORTENING_GEOMETRIC, model.WORK_COEFFICIENT,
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

    return dict(memory_cached("stiffening_identity", (W,), compute))


@lru_cache(maxsize=4)
def asymptotic_functions(modules: str = "math") -> dict:
    """The asymptotic results as functions of (φ, ε, η), lambdified once with ``modules`` ("math" for scalars,
    "numpy" for arrays): ``Lambda``, ``psi``, ``phi_c``, ``eta_geometric`` and the first-order corrections
    ``first_Lambda``, ``first_psi``, ``first_q``.

    >>> round(asymptotic_functions()["Lambda"](2.5, 0.1, 1.0), 6)
    10.954451
    """
    from ..cache import check_lambdify_names

    res, corr = asymptotic_results(), first_order_corrections()
    exprs = {**{k: res[k] for k in ("Lambda", "psi", "phi_c", "eta_geometric")},
             **{f"first_{k}": corr[k] for k in ("Lambda", "psi", "q")}}
    args = (phi, eps, eta)
    check_lambdify_names(args, list(exprs.values()))
    return {k: sp.lambdify(args, e, modules=modules) for k, e in exprs.items()}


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
    return float(asymptotic_functions()["eta_geometric"](params.phi, params.eps, value))
