"""``describe(params)``: what a medium implies for one problem, and which methods can treat it.

>>> from mtlib.model import Params
>>> d = describe(Params(phi=3.5, eps=0.01, medium="stiffening", us=1.4))
>>> d["kind"], round(d["eta_effective"], 4), d["strain_limit"]
('stiffening', 1.0204, 1.4)
>>> describe(Params(phi=2.5, eps=0.01, medium="softening", us=1.0))["kind"]
'softening'
"""
from __future__ import annotations

import math

from ..model import Params
from ..symbolic import asymptotic_eta
from ..symbolic.averaged import leading_laws
from . import registry


def describe(params: Params) -> dict:
    """What the medium of ``params`` implies.

    Parameters
    ----------
    params : Params
        The problem.

    Returns
    -------
    dict
        ``medium``, ``expression`` (W with the parameters as symbols), ``eta_effective``, ``eta_asymptotic``
        (with the geometric correction), ``kind`` (stiffening / softening / linear to O(u^12), from the first
        nonlinear term), ``first_term`` (c, p) of W − u²/2 ≈ c|u|^p, ``amplitude_exponent`` 1/(p − 2) and ``tail``
        (exponential / finite zone / algebraic, :func:`mtlib.symbolic.averaged.leading_laws`),
        ``strain_limit``, ``Lambda``, ``psi``, ``phi_c`` (the asymptotic formulas with η_asymptotic; NaN
        where they do not apply), ``psi_over_limit`` and ``methods`` (the registered methods that can treat
        it, cheapest family last).
    """
    if not isinstance(params, Params):
        raise ValueError(f"expected a Params object, got {type(params).__name__}")
    medium = params.medium_type
    eta_eff = params.eta_effective
    eta = asymptotic_eta(params)
    lead = medium.leading_term(params)
    kind = "linear to O(u^12)" if lead is None else ("stiffening" if lead[0] > 0 else "softening")
    lam = psi = phi_c = math.nan
    if eta > 0 and params.eps > 0:
        lam = math.sqrt(12 * eta / params.eps)
        phi_c = 2 + 4 / lam**2
        psi = math.sqrt(4 * (params.phi - phi_c) / (3 * eta)) if params.phi > phi_c else 0.0
    limit = medium.strain_limit(params)
    methods = [m.name for m in registry.methods() if m.family != "meta" and m.supports(params) is None]
    laws = leading_laws(*lead) if lead is not None and lead[0] > 0 else {}
    return dict(medium=params.medium, expression=str(medium.expression), eta_effective=eta_eff,
                eta_asymptotic=eta, kind=kind, first_term=lead, amplitude_exponent=float(laws.get("exponent", math.nan)),
                tail=laws.get("tail"), strain_limit=limit, Lambda=lam, psi=psi, phi_c=phi_c,
                psi_over_limit=(psi / limit if limit and math.isfinite(psi) else math.nan), methods=methods)
