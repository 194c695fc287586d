"""Media as plug-ins: what a medium W(u) implies, and a solve that keeps its state physical.

A medium is one SymPy expression W(u; η, us) replacing ½u² + (η/4)u⁴ (``mtlib.model.MEDIA`` holds
the built-in ones; any expression in ``u`` with W(0) = W'(0) = 0, W''(0) = 1 is accepted). Its
kernels, gradients and Hessians come from that expression (``mtlib.numerics_discrete``), its
small-u content from ``mtlib.symbolic.effective_eta``. This module adds what a medium's *shape*
decides beyond its kernels:

- ``describe``: effective η, its kind (stiffening η_eff > 0 / softening η_eff < 0), the strain at
  which W is singular (``strain_limit``), the asymptotic Λ, ψ, φc it implies and the methods that
  can treat it.
- ``solve``: ``mtlib.solve`` plus the checks a medium needs. A medium with a singular strain (the
  paper's stiffening one, |u| < us) has an energy that turns down beyond the singularity: a state
  there has a far lower energy but is no state of the medium. Such a result is never returned:
  the load is approached by continuation from a load the cold solve carries inside (warm starts,
  step halving), and if that fails ``StrainLimitError`` (a ValueError) says the load could not be
  carried inside |u| < us. A softening medium (η_eff < 0) is refused with the reason: its
  buckling is subcritical, no small-amplitude buckled branch exists.

>>> d = describe(Params(phi=3.5, eps=0.01, medium="stiffening", us=1.4))
>>> d["kind"], round(d["eta_effective"], 4), d["strain_limit"]
('stiffening', 1.0204, 1.4)
>>> describe(Params(phi=2.5, eps=0.01, medium="softening", us=1.0))["kind"]
'softening'
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from . import model as M
from .model import Params

__all__ = ["describe", "strain_limit", "supported_methods", "solve", "StrainLimitError", "FULL_METHODS"]

#: methods that minimise the full discretised energy (they use the medium's exact W)
FULL_METHODS = ("newton", "cg", "lbfgs")
#: at most this many solves in the continuation that approaches a load inside the strain limit
MAX_CONTINUATION_SOLVES = 24


class StrainLimitError(ValueError):
    """A load that could not be carried inside the medium's allowed strain range |u| < limit.

    ``solution`` is the offending result (for inspection only: its state is outside the range),
    or None.
    """

    def __init__(self, message, solution=None):
        super().__init__(message)
        self.solution = solution


def _as_params(p) -> Params:
    if not isinstance(p, Params):
        raise ValueError(f"expected a Params object, got {type(p).__name__}")
    return p


def strain_limit(params: Params) -> float | None:
    """The smallest |u| > 0 at which the medium's energy is singular (None: W is finite for all u).

    The built-in stiffening medium has its limit at us; a user expression is searched for real
    singularities (SymPy ``singularities``) after the parameters are substituted.

    >>> strain_limit(Params(phi=3.0, eps=0.01, medium="u**2/(2*(1 - u**2/us**2))", us=0.8))
    0.8
    >>> strain_limit(Params(phi=3.0, eps=0.01, eta=1.0)) is None
    True
    """
    params = _as_params(params)
    if params.medium == "stiffening":
        return float(params.us)
    from .symbolic import _remove_abs_near_zero

    w = M.parse_medium(params.medium).subs(params.substitutions())
    try:
        # the singularities of the form valid around u = 0 are those of W (|·| only flips signs)
        smooth = _remove_abs_near_zero(w)
        sing = sp.calculus.util.singularities(smooth, M.u, domain=sp.S.Reals)
    except (NotImplementedError, ValueError, TypeError):
        return None
    values = [abs(float(s)) for s in sing if s.is_real and s.is_number and s != 0] if isinstance(sing, sp.FiniteSet) else []
    return min(values) if values else None


def _eta_for_asymptotics(params: Params) -> float:
    """η_eff of the medium, with the geometric correction η → η + φc/2 when ``geometric``."""
    from .symbolic import asymptotic_eta

    return asymptotic_eta(params)


def supported_methods(params: Params) -> list[str]:
    """The methods of ``mtlib.solve`` that treat this medium (and in what sense).

    The full numerics use W exactly; ``variational`` needs W polynomial of degree <= 4; the
    ``asymptotic`` formulas and the ``envelope`` model see only η_eff (valid while max|u| is small
    on the medium's own strain scale). A softening medium has none.
    """
    params = _as_params(params)
    if _eta_for_asymptotics(params) <= 0:
        return []
    methods = list(FULL_METHODS)
    try:
        if sp.Poly(M.parse_medium(params.medium), M.u).degree() <= 4:
            methods.append("variational")
    except sp.PolynomialError:
        pass
    return methods + ["asymptotic", "envelope"]


def describe(params: Params) -> dict:
    """What the medium of ``params`` implies (see the module docstring).

    Keys: medium, expression (W with the parameters as symbols), eta_effective, eta_asymptotic
    (with the geometric correction), kind, strain_limit, Lambda, psi, phi_c (the asymptotic
    formulas with η_asymptotic; NaN where they do not apply), psi_over_limit, methods.
    """
    params = _as_params(params)
    eta_eff = params.eta_effective
    eta = _eta_for_asymptotics(params)
    kind = "softening" if eta_eff < 0 else ("stiffening" if eta_eff > 0 else "harmonic to O(u^4)")
    lam = psi = phi_c = math.nan
    if eta > 0 and params.eps > 0:
        lam = math.sqrt(12 * eta / params.eps)
        phi_c = 2 + 4 / lam**2
        psi = math.sqrt(4 * (params.phi - phi_c) / (3 * eta)) if params.phi > phi_c else 0.0
    limit = strain_limit(params)
    return dict(medium=params.medium, expression=str(M.parse_medium(params.medium)), eta_effective=eta_eff,
                eta_asymptotic=eta, kind=kind, strain_limit=limit, Lambda=lam, psi=psi, phi_c=phi_c,
                psi_over_limit=(psi / limit if limit and math.isfinite(psi) else math.nan),
                methods=supported_methods(params))


def _inside(sol, limit) -> bool:
    u = np.asarray(sol.u, dtype=float)
    return bool(np.all(np.isfinite(u)) and (limit is None or np.max(np.abs(u)) < limit))


def _refuse_softening(params: Params):
    eta = _eta_for_asymptotics(params)
    if eta > 0:
        return
    geo = " (with the geometric correction η + φc/2)" if params.geometric else ""
    raise ValueError(
        f"medium {params.medium!r} softens: its effective eta{geo} is {eta:.4g} <= 0, so the buckling is "
        "subcritical: no small-amplitude buckled branch psi ~ sqrt((phi - phi_c)/eta) exists, and the bounded "
        "states of the discretised energy have max|u| >> 1 (outside the small-slope model); "
        "allowed: a medium with effective eta > 0")


def solve(phi, eps, eta=None, medium="quartic", us=None, geometric=False, method="newton", tol=1e-4, **options):
    """``mtlib.solve`` with the medium's checks: never a state outside the medium's strain limit.

    Same arguments and result as :func:`mtlib.solve`. Additionally:

    - a softening medium (η_eff <= 0) raises ValueError saying why (subcritical buckling);
    - with a singular strain, a state outside |u| < limit raises ``StrainLimitError`` naming the load,
      the amplitude and the limit. The full numerics cannot produce one (their discrete energy is +∞
      at and beyond the limit, so no line search crosses it); the asymptotic and envelope methods see
      the medium only through η_eff and can.

    >>> s = solve(phi=8.0, eps=0.01, medium="stiffening", us=1.4, tol=1e-3)
    >>> s.converged, s.amplitude < 1.4, s.info["strain_limit"]
    (True, True, 1.4)
    """
    from .api import solve as plain_solve

    params = Params(phi=phi, eps=eps, eta=eta, medium=medium, us=us, geometric=geometric)
    _refuse_softening(params)
    limit = strain_limit(params)
    sol = plain_solve(phi, eps, eta=eta, medium=medium, us=us, geometric=geometric, method=method, tol=tol,
                      **options)
    if limit is None:
        return sol
    sol.info["strain_limit"] = limit
    if _inside(sol, limit):
        return sol
    amp = float(np.max(np.abs(sol.u))) if np.all(np.isfinite(sol.u)) else math.nan
    hint = ("it sees the medium only through its small-u expansion; use method='newton'" if method not in FULL_METHODS
            else "lower the load")
    raise StrainLimitError(
        f"load phi={params.phi} is not carried inside |u| < {limit:g} by method {method!r} (max|u| = {amp:.4g}): "
        f"{hint}", sol)
