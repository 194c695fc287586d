"""SymPy derivations for the ansatz u = ψ e^{−x/Λ} sin(qx): exact energy, asymptotics, corrections, in one namespace.

Everything is computed from the energy densities of :mod:`mtlib.model` (one source of truth), in three modules:

* :mod:`~mtlib.symbolic.integrals` — the ansatz parameters ψ, Λ, q and the closed-form integrals of polynomial
  densities over [0, ∞): :func:`ansatz_integral`, :func:`ansatz_boundary_value`, :func:`ansatz_shortening_profile`.
* :mod:`~mtlib.symbolic.ansatz_terms` — :func:`exact_energy` E(ψ, Λ, q; φ, ε, η) in closed form, term by term
  (:func:`energy_terms`), and :func:`energy_coefficients` a2, a4; the memo of the derivations.
* :mod:`~mtlib.symbolic.asymptotics` — :func:`threshold` φc(Λ, q), :func:`leading_order_energy`,
  :func:`leading_order_minimum`, :func:`asymptotic_results` (Λ, ψ, φc, η_geometric in the model's symbols),
  :func:`first_order_corrections` (one order beyond the paper), :func:`geometric_correction`,
  :func:`stiffening_identity` (and :func:`mtlib.model.effective_eta`).

The main results are cached on disk (see :mod:`mtlib.cache`).

>>> r = asymptotic_results()
>>> r["Lambda"]
2*sqrt(3)*sqrt(eta)/sqrt(epsilon)
"""
from __future__ import annotations

from .asymptotics import (asymptotic_eta, asymptotic_results, first_order_corrections, geometric_correction,
                          leading_order_energy, leading_order_minimum, stiffening_identity, threshold,
                          threshold_series)
from .ansatz_terms import energy_coefficients, energy_terms, exact_energy, shortening_expansion
from .integrals import (Lambda, ansatz, ansatz_boundary_value, ansatz_integral, ansatz_shortening_profile, psi,
                        q)

__all__ = [
    "psi", "Lambda", "q", "ansatz", "ansatz_integral", "ansatz_boundary_value", "energy_terms",
    "exact_energy", "energy_coefficients", "threshold", "threshold_series", "leading_order_energy",
    "leading_order_minimum", "asymptotic_results", "first_order_corrections", "geometric_correction",
    "stiffening_identity", "asymptotic_eta", "shortening_expansion", "ansatz_shortening_profile",
]
