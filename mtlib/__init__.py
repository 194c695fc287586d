"""mtlib: buckling and force propagation along a stiff rod (a microtubule) in a nonlinear elastic medium.

The package is layered; each layer imports only from the layers before it:

    model → symbolic → analysis → methods → workflows → interfaces

``solve`` runs any registered method (``methods.names()``) and returns a ``Solution``.

>>> import mtlib
>>> mtlib.Params(phi=2.5, eps=0.1, eta=1.0).eps
0.1

``import mtlib`` itself imports nothing heavy: each name below is imported on first use (PEP 562), so a
command such as ``mtlib --help`` or ``mtlib units`` does not pay for SymPy.

>>> import subprocess, sys
>>> code = "import sys, mtlib; print(sorted(m for m in ('sympy', 'scipy', 'matplotlib', 'dask') if m in sys.modules))"
>>> subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
'[]\\n'
"""
from __future__ import annotations

import importlib

#: name -> (module, attribute) of the package's face, imported when first asked for
_LAZY = {
    "solve": ("mtlib.methods.registry", "solve"),
    "describe": ("mtlib.methods", "describe"),
    "registry": ("mtlib.methods", "registry"),
    "Solution": ("mtlib.methods.solution", "Solution"),
    "Params": ("mtlib.model", "Params"),
    "Scene": ("mtlib.model", "Scene"),
    "Problem": ("mtlib.model", "Problem"),
    "Medium": ("mtlib.model", "Medium"),
    "MEDIA": ("mtlib.model", "MEDIA"),
    "StrainLimitError": ("mtlib.model", "StrainLimitError"),
    "units": ("mtlib.analysis", "units"),
    "states": ("mtlib.workflows.states", "states"),
    "barrier": ("mtlib.workflows.states", "barrier"),
    "branch": ("mtlib.workflows.arclength", "branch"),
    "maxwell_load": ("mtlib.workflows.maxwell", "maxwell_load"),
}

__all__ = ["solve", "states", "barrier", "branch", "maxwell_load", "describe", "Params", "Scene", "Problem", "Solution", "Medium", "MEDIA", "StrainLimitError", "registry", "units"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'mtlib' has no attribute {name!r}")
    module, attr = _LAZY[name]
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # once: later look-ups are plain attributes
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
