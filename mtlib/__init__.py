"""mtlib: buckling and force propagation along a stiff rod (a microtubule) in a nonlinear elastic medium.

>>> import mtlib
>>> mtlib.Params(phi=2.5, eps=0.1, eta=1.0).eps
0.1
"""
from .api import METHODS, solve
from .model import Params
from .result import Solution

__all__ = ["solve", "Params", "Solution", "METHODS"]
__version__ = "0.1.0"
