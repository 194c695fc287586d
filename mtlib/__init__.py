"""mtlib: buckling and force propagation along a stiff rod (a microtubule) in a nonlinear elastic medium.

The package is layered; each layer imports only from the layers before it:

    model → symbolic → analysis → methods → workflows → interfaces

``solve`` runs any registered method (``methods.names()``) and returns a ``Solution``.

>>> import mtlib
>>> mtlib.Params(phi=2.5, eps=0.1, eta=1.0).eps
0.1
"""
from .analysis import units
from .methods import describe, registry
from .methods.registry import solve
from .methods.solution import Solution
from .model import MEDIA, Medium, Params, StrainLimitError
from .workflows.arclength import branch
from .workflows.states import barrier, states

__all__ = ["solve", "states", "barrier", "branch", "describe", "Params", "Solution", "Medium", "MEDIA", "StrainLimitError", "registry", "units"]
__version__ = "0.1.0"
