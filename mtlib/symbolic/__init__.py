"""The derivations layer: what SymPy derives from the model's energy.

- :mod:`~mtlib.symbolic.ansatz_energy`: the exact energy of the variational ansatz ψ e^{−x/Λ} sin(qx), the
  paper's asymptotics and one order beyond, the geometric correction, the stiffening identity;
- :mod:`~mtlib.symbolic.envelope`: the multiple-scale envelope energy and its Euler–Lagrange equation;
- :mod:`~mtlib.symbolic.kernels`: lambdified kernels of the ansatz energy for the variational method.

The names of :mod:`~mtlib.symbolic.ansatz_energy` are available here directly (``symbolic.asymptotic_results()``).
"""
from ..model import effective_eta
from . import envelope
from .ansatz_energy import *  # noqa: F401,F403
from .ansatz_energy import __all__ as _ansatz_all

__all__ = list(_ansatz_all) + ["effective_eta", "envelope"]
