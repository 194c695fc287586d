"""The envelope model's error estimate: the refinement levels' discretisation error and the model's own truncation."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..newton import NewtonResult
from ..solution import ERROR_FIELDS as _FIELDS
from ..solution import refinement_error
from .levels import EnvelopeLevel, level, quantities

__all__ = ["REFINEMENT_SAFETY", "MODEL_ERROR_SAFETY", "refinement", "wavenumber_shift_gain", "pick_fields",
           "Refinement"]

#: the envelope's refinement estimate keeps the whole coarse–reported difference (3× Richardson's point
#: estimate for its second order): a margin for the stretched grid, whose error constant varies along the rod
REFINEMENT_SAFETY = 3.0
#: the model's own truncation enters every field's error estimate as this times the relative energy gain of a
#: local wavenumber shift, ∫A²(P − 2)²/16 / |F| (≈ (φ − 2)/2, P = φ − εw): with a factor 1 the largest actual /
#: estimate against the full numerics is about 1, for the envelope and for the variational method, which adds this
#: estimate; a factor 3 keeps both a bound (benchmarks/estimate_bounds.py; benchmarks/RESULTS.md, "Why the constants
#: are what they are")
MODEL_ERROR_SAFETY = 3.0


@dataclass(frozen=True)
class Refinement:
    """The refinement part of the envelope's error estimate (:func:`refinement`).

    Attributes
    ----------
    error : dict
        The discretisation error of each field.
    levels : dict
        The fields of the coarse level and the doubled domain (``info["levels"]``).
    doubled : NewtonResult
        Newton's result on the doubled domain.
    """

    error: dict
    levels: dict
    doubled: NewtonResult


def refinement(params, eta, L, xi, lam, n, coarse: EnvelopeLevel, res, ppw, eta_profile=None) -> Refinement:
    """The error estimate from the coarse level and the doubled domain (n, 2L), analysed in the reported level's fit
    window (``res``: the reported level's fields)."""
    prob_c, A_c = coarse.problem, coarse.A
    win = res["fit_window"]
    res_c = quantities(coarse, ppw, params.geometric, window=win).fields
    doubled = level(params, eta, 2 * L, xi, lam, n, (prob_c.X, A_c), eta_profile=eta_profile)
    res_L = quantities(doubled, ppw, params.geometric, window=win).fields
    levels = {"coarse": dict(nodes=prob_c.M + 1, length=L, **pick_fields(res_c)),
              "doubled_domain": dict(nodes=doubled.problem.M + 1, length=2 * L, **pick_fields(res_L))}
    err = {k: refinement_error(res[k], res_c[k], order=2, safety=REFINEMENT_SAFETY) + abs(res_L[k] - res_c[k])
           for k in _FIELDS}
    return Refinement(error=err, levels=levels, doubled=doubled.result)


def wavenumber_shift_gain(params, prob, A):
    """The model's own leading truncation, ∫A²(P − 2)²/16 with the local load P = φ − εw(X).

    A real envelope keeps q = 1, while the local load P would shift the wavenumber to √(P/2) and lower the quadratic
    density by A²(P − 2)²/16 — a relative O(φ − 2) effect. ``prob.fields`` returns εw already (W = ∫C'(V), C = εV²/2).
    """
    _, eps_w = prob.fields(A)
    return float(np.sum(prob.nodal_weights() * A**2 * (params.phi - eps_w - 2.0) ** 2) / 16)


def pick_fields(res):
    """The error fields of ``res``."""
    return {k: res[k] for k in _FIELDS}
