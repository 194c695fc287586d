"""The methods layer: every way of solving one problem, each registered once in :mod:`.registry`.

- :mod:`.full`: the full discretised energy ("newton", and the paper's "cg" and "lbfgs" baselines);
- :mod:`.variational`: the exact energy of the ansatz ψ e^{−x/Λ} sin(qx), minimised;
- :mod:`.asymptotic`: the paper's closed formulas;
- :mod:`.envelope`: the reduced envelope model on the slow scale;
- :mod:`.auto`: the cheapest of those predicted (by measured error models) to meet ``tol``;
- :mod:`.newton`: the one globalised Newton iteration the full numerics and the envelope model share;
- :mod:`.solution`: the result type, :class:`~mtlib.methods.solution.Solution`, and its builders.

A new method is a new module here that calls :func:`.registry.register`.
"""
from .describe import describe

__all__ = ["describe"]
