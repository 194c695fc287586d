"""``mtlib.solve``: one entry point for every method, one result type (``Solution``)."""
from __future__ import annotations

import importlib

from .model import Params

#: method name -> (module, function); each function is f(params, *, tol, **options) -> Solution.
#: "newton", "cg" and "lbfgs" are the full discretised energy (the paper's numerics: "cg");
#: "variational" minimises the exact ansatz energy; "asymptotic" evaluates the closed formulas;
#: "envelope" solves the reduced amplitude equation; "auto" picks the cheapest that meets tol.
METHODS = {
    "newton": ("mtlib.numerics", "solve_full"),
    "cg": ("mtlib.numerics", "solve_full"),
    "lbfgs": ("mtlib.numerics", "solve_full"),
    "variational": ("mtlib.variational", "solve_variational"),
    "asymptotic": ("mtlib.variational", "solve_asymptotic"),
    "envelope": ("mtlib.envelope", "solve_envelope"),
    "auto": ("mtlib.auto", "solve_auto"),
}


def solve(phi, eps, eta=None, medium="quartic", us=None, geometric=False, method="newton", tol=1e-4, **options):
    """Solve one problem and return a :class:`mtlib.result.Solution`.

    Bad parameters raise ``ValueError`` naming the parameter, its value and the allowed range.
    """
    params = Params(phi=phi, eps=eps, eta=eta, medium=medium, us=us, geometric=geometric)
    if method not in METHODS:
        raise ValueError(f"parameter method={method!r} is unknown; allowed: {sorted(METHODS)}")
    if not (isinstance(tol, (int, float)) and 0 < tol < 1):
        raise ValueError(f"parameter tol={tol!r} is out of range; allowed: 0 < tol < 1")
    module, name = METHODS[method]
    func = getattr(importlib.import_module(module), name)  # imported on first use: keeps `import mtlib` light
    if module == "mtlib.numerics":
        options["method"] = method
    return func(params, tol=tol, **options)
