"""Numeric kernels of the variational ansatz: ``lambdify(..., cse=True)`` of the exact ansatz energy.

``ansatz_energy_kernel`` / ``ansatz_coefficient_kernels`` lambdify the exact ansatz energy E(ψ, Λ, q) of
:mod:`mtlib.symbolic.ansatz_energy`, its gradient, and the coefficients of E = a2 ψ² + a4 ψ⁴, for the variational
solver; ``minimise_ansatz`` is the reference minimum that checks the asymptotic formulas.

Nothing heavy happens at import time: SymPy work starts only when a kernel is asked for.

>>> energy, gradient = ansatz_energy_kernel("quartic")
>>> energy.args
('psi', 'Lambda', 'q', 'phi', 'eps', 'eta')
>>> round(float(energy(0.5, 30.0, 1.0, 2.2, 0.01, 1.0)), 6)
-0.106726
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

from ..cache import check_lambdify_names

if TYPE_CHECKING:
    import numpy as np


def _arguments(medium: str):
    import mtlib.model as model
    from . import ansatz_energy as symbolic

    symbols = model.parse(medium).symbols  # the model's parameters and the medium's own
    names = ("phi", "eps") + tuple(n for n in symbols if n not in ("phi", "eps"))
    return names, [model.PARAMETER_SYMBOLS.get(n) or symbols[n] for n in names], symbolic


def _lambdify(args, expr, names):
    import sympy as sp

    check_lambdify_names(args, expr)  # lambdify prints names verbatim as code: plain identifiers only
    fn = sp.lambdify(args, expr, modules="numpy", cse=True)
    fn.args = tuple(names)
    return fn


@lru_cache(maxsize=16)
def ansatz_energy_kernel(medium: str = "quartic", geometric: bool = False):
    """(energy_fn, gradient_fn) of the exact ansatz energy E(ψ, Λ, q; φ, ε, ...).

    Both take the positional arguments ``(psi, Lambda, q, phi, eps, *medium_parameters)``
    (listed in ``energy_fn.args``; ``eta`` for the quartic medium). ``gradient_fn`` returns the
    list ``[∂E/∂ψ, ∂E/∂Λ, ∂E/∂q]``. They broadcast over NumPy arrays.

    With ``geometric=True`` the energy is that of the shortening √(1+u'²) − 1 expanded to fourth
    order in u', truncated at ψ⁴ (see :func:`mtlib.symbolic.exact_energy`).

    >>> e, g = ansatz_energy_kernel()
    >>> [round(float(c), 8) for c in g(0.5, 30.0, 1.0, 2.2, 0.01, 1.0)]
    [-0.12047589, -0.00162208, -0.23029479]
    """
    import sympy as sp

    names, params, symbolic = _arguments(medium)
    E = symbolic.exact_energy(medium, geometric)
    z = (symbolic.psi, symbolic.Lambda, symbolic.q)
    args = list(z) + params
    grad = [sp.diff(E, s) for s in z]
    full = ("psi", "Lambda", "q") + names
    return _lambdify(args, E, full), _lambdify(args, grad, full)


@lru_cache(maxsize=16)
def ansatz_coefficient_kernels(medium: str = "quartic", geometric: bool = False):
    """Kernels of E = a2 ψ² + a4 ψ⁴ for eliminating ψ analytically (ψ² = −a2/(2 a4) when a2 < 0).

    Returns a dict of callables of ``(Lambda, q, phi, eps, *medium_parameters)``:
    ``a2``, ``a4`` and their gradients ``grad_a2``, ``grad_a4`` (lists ``[∂/∂Λ, ∂/∂q]``).
    Media with terms beyond u⁴ raise ValueError (E is then not of this form).

    >>> k = ansatz_coefficient_kernels()
    >>> k["a2"].args
    ('Lambda', 'q', 'phi', 'eps', 'eta')
    >>> round(float(k["a2"](30.0, 1.0, 2.0, 0.01, 1.0)), 8)  # (q²Λ/8)(φc(Λ,q) − φ) > 0 at φ = 2
    0.01667129
    """
    import sympy as sp

    names, params, symbolic = _arguments(medium)
    a2, a4 = symbolic.energy_coefficients(medium, geometric)
    z = (symbolic.Lambda, symbolic.q)
    args = list(z) + params
    full = ("Lambda", "q") + names
    out = {"a2": _lambdify(args, a2, full), "a4": _lambdify(args, a4, full)}
    out["grad_a2"] = _lambdify(args, [sp.diff(a2, s) for s in z], full)
    out["grad_a4"] = _lambdify(args, [sp.diff(a4, s) for s in z], full)
    return out


@dataclass(frozen=True)
class AnsatzMinimum:
    """The minimum of the exact ansatz energy (:func:`minimise_ansatz`).

    Attributes
    ----------
    psi, Lambda, q : float
        The amplitude, decay length and wavenumber of the ansatz ψ e^{−x/Λ} sin(qx).
    energy : float
        The energy there, −a2²/(4a4).
    correction : numpy.ndarray
        |δ| of one more Newton step in (ln Λ, q): what the minimum's position is still uncertain by.
    """

    psi: float
    Lambda: float
    q: float
    energy: float
    correction: np.ndarray


def minimise_ansatz(phi: float, eps: float, eta: float, *, guess=None, medium: str = "quartic",
                    geometric: bool = False, extra=()) -> AnsatzMinimum:
    """Reference minimum (ψ, Λ, q) of the exact ansatz energy, for checking asymptotic formulas.

    ψ is eliminated exactly (ψ² = −a2/(2a4)), and ∇_{ln Λ, q}(a2²/a4) = 0 is solved as a root
    problem with the exact gradient kernels, which pins the minimum to ~1e-12 relative (a
    minimiser on the flat energy would stop at ~√(machine ε)). ``guess`` = (Λ, q) defaults to the
    first-order asymptotic result. Returns an :class:`AnsatzMinimum` (``psi``, ``Lambda``, ``q``, ``energy``,
    ``correction``).
    The variational solver (mtlib.methods.variational) is the production path; this is a check tool.

    The root solve is scipy's ``hybr`` (MINPACK), not the package's Newton (:mod:`mtlib.methods.newton`): a dense
    2-unknown root problem is what MINPACK is the well-kept library for, and mtlib.symbolic may not import mtlib.methods.

    >>> r = minimise_ansatz(2.2, 0.001, 1.0)
    >>> round(r.q, 6), round(r.Lambda, 3), round(r.psi, 6)
    (1.024727, 105.035, 0.523785)
    """
    import numpy as np
    from scipy.optimize import root

    for name, val in (("phi", phi), ("eps", eps), ("eta", eta)):
        if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
            raise ValueError(f"parameter {name}={val!r} must be a positive finite number")
    k = ansatz_coefficient_kernels(medium, geometric)
    pars = (phi, eps, eta) + tuple(extra)
    if guess is None:
        import mtlib.model as model
        from . import ansatz_energy as symbolic

        fo = symbolic.first_order_corrections()
        subs = {model.phi: phi, model.eps: eps, model.eta: eta}
        guess = (float(fo["Lambda"].subs(subs)), float(fo["q"].subs(subs)))
        if not guess[0] > 0:
            guess = (float(symbolic.asymptotic_results()["Lambda"].subs(subs)), 1.0)

    def grad(z):
        lam, qq = np.exp(z[0]), z[1]
        a2, a4 = k["a2"](lam, qq, *pars), k["a4"](lam, qq, *pars)
        g2, g4 = np.array(k["grad_a2"](lam, qq, *pars)), np.array(k["grad_a4"](lam, qq, *pars))
        g = (2 * a4 * g2 - a2 * g4) / a4**2  # ∇(a2²/a4)/a2: its zeros are the stationary points
        return np.array([g[0] * lam, g[1]])

    sol = root(grad, [np.log(guess[0]), guess[1]], method="hybr", options={"xtol": 1e-13})
    lam, qq = float(np.exp(sol.x[0])), float(sol.x[1])
    a2, a4 = float(k["a2"](lam, qq, *pars)), float(k["a4"](lam, qq, *pars))
    # hybr reports "no further improvement" once it sits on the root to rounding: judge by the residual
    scale = abs(a2) / max(a4, 1e-300)
    if not np.all(np.abs(grad(sol.x)) <= 1e-9 * max(scale, 1e-300)) or a2 >= 0 or a4 <= 0:
        raise ValueError(f"no buckled minimum of the ansatz energy found at phi={phi}, eps={eps}, eta={eta}: "
                         f"{sol.message}")
    return AnsatzMinimum(psi=float(np.sqrt(-a2 / (2 * a4))), Lambda=lam, q=qq, energy=-a2**2 / (4 * a4),
                         correction=_newton_correction(grad, sol.x))


def _newton_correction(grad, z):
    """|δ| of one more Newton step J⁻¹ g at the root found (J by central differences): the distance to the
    exact root, per coordinate (ln Λ, q) — what the minimum's position is still uncertain by."""
    import numpy as np

    h = 1e-6
    J = np.column_stack([(grad(z + h * e) - grad(z - h * e)) / (2 * h) for e in np.eye(2)])
    try:
        return np.abs(np.linalg.solve(J, grad(z)))
    except np.linalg.LinAlgError:
        return np.full(2, np.inf)
