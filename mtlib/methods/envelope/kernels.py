"""The envelope model's kernels, lambdified from the SymPy envelope energy of :mod:`mtlib.symbolic.envelope`.

The local density D(A, A'), the coupling C(V), the mean shortening G(A) and their derivatives, the plateau amplitude
and decay length of the exact exponential solution, the carrier u = A sin x of the reconstruction, the medium's
replacement of D's quartic term, and the load at which the straight state A ≡ 0 loses stability.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ...model import Params

__all__ = ["symbolic_kernels", "medium_kernels", "geometric_share", "call_kernel", "shortening_kernel",
           "envelope_onset"]


@lru_cache(maxsize=1)
def symbolic_kernels():
    """Lambdified D, C, G and their derivatives; the plateau A(0), Λ; the carrier u(x), u'(x) of A."""
    import sympy as sp

    import mtlib.model as model
    from ...symbolic import envelope as se

    F = se.envelope_energy()
    if sp.simplify(F["boundary"]) != 0:
        # the discretisation below has no boundary term; a derivation that finds one needs it added
        raise NotImplementedError(f"the envelope energy has a boundary term {F['boundary']}; not implemented")
    a, d, V = sp.symbols("a d V", real=True)
    Af = se.A(se.X)
    dens = F["density"].subs(sp.Derivative(Af, se.X), d).subs(Af, a)
    if dens.has(sp.Derivative):
        raise NotImplementedError(f"the envelope density {F['density']} has derivatives beyond A'")
    coup = F["coupling"].subs(se.V(se.X), V)
    short = F["shortening_mean"].subs(Af, a)
    pars = (model.phi, model.eps, model.eta)
    lam = lambda e, *args: sp.lambdify(args + pars, e, "numpy")  # noqa: E731
    k = {
        "D": lam(dens, a, d), "D_a": lam(sp.diff(dens, a), a, d), "D_d": lam(sp.diff(dens, d), a, d),
        "D_aa": lam(sp.diff(dens, a, 2), a, d), "D_ad": lam(sp.diff(dens, a, d), a, d),
        "D_dd": lam(sp.diff(dens, d, 2), a, d),
        "C": lam(coup, V), "C_V": lam(sp.diff(coup, V), V), "C_VV": lam(sp.diff(coup, V, 2), V),
        "G": lam(short, a), "G_a": lam(sp.diff(short, a), a), "G_aa": lam(sp.diff(short, a, 2), a),
    }
    # a medium other than the quartic polynomial replaces D's η-term, which must be exactly 3ηA⁴/32
    k["eta_term_is_quartic"] = sp.simplify(sp.diff(dens, model.eta) - 3 * a**4 / 32) == 0
    exp = se.envelope_without_curvature()
    k["plateau"] = lam(exp["amplitude"])
    k["decay"] = lam(exp["decay_length"])
    # the carrier of the reconstruction, u = A(X) sin x with d/dx = ∂x + ∂X (ν = 1, X = x)
    fields, _ = se.local_fields()
    A_sym, A1_sym = sp.symbols("A A_1", real=True)
    to_num = lambda e: (e.subs(sp.Symbol("nu", positive=True), 1)  # noqa: E731
                        .subs(sp.Derivative(Af, se.X), A1_sym).subs(Af, A_sym))
    k["u"] = sp.lambdify((model.x, A_sym), to_num(fields[model.u]), "numpy")
    k["u_x"] = sp.lambdify((model.x, A_sym, A1_sym), to_num(fields[model.u_x]), "numpy")
    return k


@lru_cache(maxsize=64)
def medium_kernels(params: Params):
    """The kernels for ``params``'s medium: the derivation's own for a quartic polynomial W (exact); for any
    other W the quartic term 3ηA⁴/32 of D is replaced by the medium's exact averaged nonlinearity N(A) =
    ⟨W(A sin θ)⟩ − A²/4 (:func:`mtlib.symbolic.averaged.averaged_kernel`), and η in D keeps only the geometric
    shortening's share η_geo − η_eff."""
    base = symbolic_kernels()
    if params.medium_type.is_polynomial(4):
        return base
    if not base["eta_term_is_quartic"]:
        raise NotImplementedError("the envelope density's η-term is not 3ηA⁴/32: another medium cannot replace it")
    from ...symbolic.averaged import averaged_kernel

    N, dN, d2N = averaged_kernel(params.medium_type.expression, params.medium_type.values(params))
    extra = geometric_share(params)
    k = dict(base)
    k["D"] = lambda a, d, phi, eps, eta: base["D"](a, d, phi, eps, extra) + N(a)  # noqa: E731
    k["D_a"] = lambda a, d, phi, eps, eta: base["D_a"](a, d, phi, eps, extra) + dN(a)  # noqa: E731
    k["D_aa"] = lambda a, d, phi, eps, eta: base["D_aa"](a, d, phi, eps, extra) + d2N(a)  # noqa: E731
    return k


def geometric_share(params: Params) -> float:
    """η_geo − η_eff: what the geometric shortening adds to the quartic coefficient (0 without it)."""
    if not params.geometric:
        return 0.0
    import mtlib.symbolic as symbolic

    return symbolic.asymptotic_eta(params) - params.eta_effective


def call_kernel(f, shape, *args):
    """A lambdified kernel, broadcast to ``shape`` (a constant expression lambdifies to a scalar)."""
    return np.broadcast_to(np.asarray(f(*args), dtype=float), shape)


@lru_cache(maxsize=4)
def shortening_kernel(geometric: bool):
    """The model's shortening density g(u') (the geometric one with ``geometric``), lambdified."""
    import sympy as sp

    import mtlib.model as model

    g = model.SHORTENING_GEOMETRIC if geometric else model.SHORTENING
    return sp.lambdify(model.u_x, g, "numpy")


@lru_cache(maxsize=1)
def envelope_onset() -> float:
    """The load above which the envelope energy's straight state A ≡ 0 is unstable.

    The quadratic part of the density, c·A² + k·A'², loses positivity for long waves when c < 0;
    c = (2 − φ)/4 from the derivation, so the onset is where its A² coefficient vanishes (φ = 2).

    >>> envelope_onset()
    2.0
    """
    import sympy as sp

    import mtlib.model as model
    from ...symbolic import envelope as se

    a = sp.Symbol("a", real=True)
    Af = se.A(se.X)
    dens = se.envelope_energy()["density"].subs(sp.Derivative(Af, se.X), 0).subs(Af, a)
    c2 = sp.expand(dens).coeff(a, 2)
    return float(sp.solve(sp.Eq(c2, 0), model.phi)[0])
