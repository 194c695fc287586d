"""One result type for every method (full numerics, variational, asymptotic, ...)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .model import Params

#: the scalar fields every result carries (DESIGN.md §3); ``summary()`` returns these
SCALAR_FIELDS = ("energy", "amplitude", "envelope_prefactor", "decay_length", "wavenumber", "converged",
                 "error_estimate", "method", "grid_points", "domain_length", "wall_time_s")


def _plain(value):
    """JSON-friendly version of a value (numpy scalars -> Python, non-finite -> None)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


@dataclass
class Solution:
    """A solved (or refused) problem.

    ``x``, ``u``, ``v``: the profile on the grid (v(x) = ∫_x^L g(u') dy);
    ``amplitude``: max |u|; ``envelope_prefactor`` A0 and ``decay_length`` Λ: the fit
    |u| peaks ≈ A0 exp(-x/Λ) in the window ``info['fit_window']``; ``wavenumber``: π / mean peak
    spacing; ``error_estimate``: estimated absolute errors of those quantities (from refinement),
    keyed by field name; ``info``: method-specific diagnostics (gradient norm, smallest Hessian
    eigenvalue, iterations, state 'buckled' or 'straight', ...).
    """

    params: Params
    method: str
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    energy: float
    amplitude: float
    envelope_prefactor: float
    decay_length: float
    wavenumber: float
    converged: bool
    error_estimate: dict
    grid_points: int
    domain_length: float
    wall_time_s: float
    message: str = ""
    info: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """The scalar fields and the parameters, as plain JSON-ready values."""
        out = {k: _plain(getattr(self, k)) for k in SCALAR_FIELDS}
        out.update(_plain(self.params.as_dict()))
        out["message"] = self.message
        out["info"] = _plain({k: v for k, v in self.info.items() if not isinstance(v, np.ndarray)})
        return out
