"""The exact energy of the ansatz u = ψ e^{−x/Λ} sin(qx) in closed form, from the densities of :mod:`mtlib.model`.

:func:`energy_terms` integrates each energy term of the model with :func:`~mtlib.symbolic.integrals.ansatz_integral`
(the work through v(0)); :func:`exact_energy` is their sum E(ψ, Λ, q; φ, ε, η) and :func:`energy_coefficients`
its coefficients a2, a4 of E = a2 ψ² + a4 ψ⁴. :func:`cached` and :func:`memory_cached` memoise a derivation in
this process (``_MEMORY``) over the disk cache of :mod:`mtlib.cache`; :func:`cached` keys it by the model's
densities of a medium.
"""
from __future__ import annotations

import sympy as sp

import mtlib.model as model
from ..cache import disk_cached
from ..model import u, u_x, v
from .integrals import ansatz_boundary_value, ansatz_integral, psi

__all__ = ["shortening_expansion", "energy_terms", "exact_energy", "energy_coefficients", "cached",
           "memory_cached"]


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

    return dict(cached("energy_terms", (medium, geometric), compute))


def cached(name, args, compute):
    """``compute()`` of derivation ``name`` for ``args`` = (medium, geometric), through :func:`memory_cached`:
    keyed by the model's densities of that medium (its energy terms, shortening and work coefficient)."""
    medium, geometric = args
    terms, shortening = _model_densities(medium, geometric)
    inputs = (sp.Tuple(*[sp.Tuple(sp.Symbol(k), e) for k, e in sorted(terms.items())]),
              shortening, model.WORK_COEFFICIENT, sp.Symbol(str(geometric)))
    return memory_cached(name, inputs, compute)


_MEMORY: dict = {}


def memory_cached(name, inputs, compute):
    """``compute()``, memoised in this process (``_MEMORY``) over :func:`mtlib.cache.disk_cached`."""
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

    >>> from mtlib.symbolic.integrals import q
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

    return cached("energy_coefficients", (medium, geometric), compute)
