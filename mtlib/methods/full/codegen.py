"""Code generation of the discretisation's numeric kernels: the model's densities and their derivatives, lambdified
from ``mtlib.model`` into NumPy functions (integer powers printed as squarings and products, constants broadcast to
the arguments' shape) once per model structure, and bound to one parameter set (:func:`build_kernels`) or to
parameters varying along the rod (:func:`profile_kernels`).

>>> x = sp.Symbol("x")
>>> f = lambdify_arrays((x,), [x**4, sp.Integer(1)])
>>> [o.tolist() for o in f(np.array([1.0, 2.0]))]
[[1.0, 16.0], [1.0, 1.0]]
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence

import mtlib.model as M
from ...model import Params

__all__ = ["lambdify_arrays", "Kernels", "build_kernels", "profile_kernels"]

_LOCAL_SYMBOLS = (M.u, M.u_x, M.u_xx)


class _PowerPrinter(NumPyPrinter):
    """NumPy code with small integer powers as squarings and products: u**4 -> (u**2)**2, u**3 -> u**2*u,
    u**-3 -> 1/(u**2*u). NumPy's ``**`` with another exponent than 2 calls pow, which on arrays of either sign is
    10-30x slower than the products (benchmarks/RESULTS.md, "Why the constants are what they are"); the squaring has
    its own fast path. Other powers print as NumPyPrinter prints them."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 2 < abs(int(exp)) <= 16 or exp.is_Integer and int(exp) in (-1, -2):
            b = self.parenthesize(base, precedence(expr), strict=False)
            chain = _square_multiply(b, abs(int(exp)))
            return f"(1/({chain}))" if exp < 0 else f"({chain})"
        return super()._print_Pow(expr, rational=rational)


def _square_multiply(b: str, n: int) -> str:
    """b**n as squarings and products of the code ``b`` (n >= 1)."""
    if n == 1:
        return b
    if n % 2:
        return f"{_square_multiply(b, n - 1)}*{b}"
    return f"({_square_multiply(b, n // 2)})**2" if n > 2 else f"{b}**2"


def lambdify_arrays(args, exprs):
    """A numpy function returning one float array per expression, all of the arguments' shape.

    SymPy returns plain numbers for constant expressions (e.g. ∂²(½u_xx²)/∂u_xx² = 1), so the
    outputs are broadcast to the arguments' shape here. Integer powers are printed as products
    (:class:`_PowerPrinter`).
    """
    printer = _PowerPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
                             "user_functions": {}})
    f = sp.lambdify(args, exprs, modules="numpy", cse=True, printer=printer)
    constants: dict = {}  # (value, shape) -> a read-only array of that value (np.broadcast_to costs 4 µs a call)

    def constant(o, shape):
        key = (float(o), shape)
        arr = constants.get(key)
        if arr is None:
            if len(constants) > 64:
                constants.clear()
            arr = constants[key] = np.full(shape, key[0])
            arr.flags.writeable = False
        return arr

    def call(*values):
        shape = np.shape(values[0])
        out = f(*values)
        return [o if (type(o) is np.ndarray and o.shape == shape and o.dtype == np.float64)
                else (constant(o, shape) if np.ndim(o) == 0 else np.broadcast_to(np.asarray(o, dtype=float), shape))
                for o in out]

    return call


def _drop_delta(expr: sp.Expr) -> sp.Expr:
    # Derivatives of |·| produce DiracDelta at the medium's singular strain |u| = us, where the
    # energy is infinite anyway; away from it they vanish.
    return expr.replace(sp.DiracDelta, lambda *args: sp.Integer(0))


@dataclass(frozen=True)
class Kernels:
    """Numeric kernels of one parameter set, all lambdified from ``mtlib.model``.

    ``local(u, ux, uxx)`` -> [F]; ``local_grad`` -> [F_u, F_ux, F_uxx]; ``local_hess`` -> the
    3x3 second derivatives as a list of (a, b, values) for the non-zero pairs; ``coupling(v)``
    -> [F_v, F_v', F_v'']; ``shortening(d)`` -> [g, g', g'']; ``work`` the coefficient c_w of v(0).
    ``uses`` says which of (u, u_x, u_xx) the local density depends on.
    """

    local: object
    local_grad: object
    local_hess_pairs: tuple
    local_hess: object
    coupling: object
    shortening: object
    work: float
    uses: tuple
    has_coupling: bool
    #: |u| at which the medium's energy is singular (None: none); the discrete energy is +∞ there
    strain_limit: float | None = None


@dataclass(frozen=True)
class _Compiled:
    """The lambdified densities of one model structure (medium, shortening), the parameters as arguments."""

    local: object
    local_grad: object
    local_hess_pairs: tuple
    local_hess: object
    coupling: object
    shortening: object
    uses: tuple
    #: the v-dependent density with the parameters as symbols (whether it vanishes depends on their values)
    v_expr: sp.Expr
    #: the parameters ``v_expr`` depends on
    v_parameters: frozenset
    #: the work coefficient c_w of v(0), of the parameters
    work: object
    #: the parameter symbols every kernel takes after its fields, in this order
    parameters: tuple


def _parameter_symbols(exprs) -> tuple:
    """The parameters of the expressions (every symbol but the fields u, u_x, u_xx, v), the model's named ones
    first, then any of the medium's own by name."""
    free = set().union(*(sp.sympify(e).free_symbols for e in exprs)) - set(_LOCAL_SYMBOLS) - {M.v}
    named = [s for s in M.PARAMETER_SYMBOLS.values() if s in free]
    return tuple(named + sorted(free - set(named), key=str))


@lru_cache(maxsize=16)
def _compile(terms: tuple, shortening: sp.Expr) -> _Compiled:
    """Lambdify the model's densities (``terms``: (name, expression) pairs) and their derivatives once per model
    structure, the parameters as arguments: a new parameter set of the same medium costs no SymPy work."""
    total = sum((t for _, t in terms), sp.Integer(0))
    local_expr = sum((t for _, t in terms if M.v not in t.free_symbols), sp.Integer(0))
    v_expr = sum((t for _, t in terms if M.v in t.free_symbols), sp.Integer(0))
    if sp.simplify(total - local_expr - v_expr) != 0 or (v_expr.free_symbols & set(_LOCAL_SYMBOLS)):
        raise NotImplementedError("the discretisation needs every energy term to depend either on (u, u_x, u_xx) "
                                  "or on v alone; a term mixing v with u is not supported")
    local_d1 = [_drop_delta(sp.diff(local_expr, s)) for s in _LOCAL_SYMBOLS]
    pairs, local_d2 = [], []
    for a in range(3):
        for b in range(a, 3):
            e = _drop_delta(sp.diff(local_expr, _LOCAL_SYMBOLS[a], _LOCAL_SYMBOLS[b]))
            if e != 0:
                pairs.append((a, b))
                local_d2.append(e)
    g = shortening
    params = _parameter_symbols([local_expr, v_expr, g, M.WORK_COEFFICIENT])
    largs = _LOCAL_SYMBOLS + params
    return _Compiled(
        local=lambdify_arrays(largs, [local_expr]),
        local_grad=lambdify_arrays(largs, local_d1),
        local_hess_pairs=tuple(pairs),
        local_hess=lambdify_arrays(largs, local_d2 or [sp.Integer(0)]),
        coupling=lambdify_arrays((M.v,) + params, [v_expr, sp.diff(v_expr, M.v), sp.diff(v_expr, M.v, 2)]),
        shortening=lambdify_arrays((M.u_x,) + params, [g, sp.diff(g, M.u_x), sp.diff(g, M.u_x, 2)]),
        uses=tuple(bool(sp.diff(local_expr, s) != 0) for s in _LOCAL_SYMBOLS),
        v_expr=v_expr,
        v_parameters=frozenset(v_expr.free_symbols & set(params)),
        work=sp.lambdify(params, M.WORK_COEFFICIENT, modules="math"),
        parameters=params,
    )


def _bind(f, values):
    return lambda *fields: f(*fields, *values)


@lru_cache(maxsize=32)
def build_kernels(params: Params) -> Kernels:
    """The model's densities (and their derivatives) for ``params``: lambdified once per model structure
    (``_compile``) and bound to the parameter values.

    >>> k = build_kernels(Params(phi=2.5, eps=0.1, eta=1.0))
    >>> float(k.local(np.array(1.0), np.array(0.0), np.array(2.0))[0])  # ½·2² + ½·1² + ¼·1⁴
    2.75
    >>> k.work
    -2.5
    """
    subs = params.substitutions()
    c = _compile(tuple(M.model_terms(params).items()), M.shortening_density(params))
    values = tuple(float(subs.get(s, math.nan)) for s in c.parameters)
    return Kernels(
        local=_bind(c.local, values),
        local_grad=_bind(c.local_grad, values),
        local_hess_pairs=c.local_hess_pairs,
        local_hess=_bind(c.local_hess, values),
        coupling=_bind(c.coupling, values),
        shortening=_bind(c.shortening, values),
        work=float(c.work(*values)),
        uses=c.uses,
        has_coupling=bool(c.v_expr.xreplace({s: sp.Float(subs[s]) for s in c.v_parameters if s in subs}) != 0),
        strain_limit=_strain_limit(params),
    )


def profile_kernels(params: Params, profile: dict, x: np.ndarray) -> Kernels:
    """The kernels of ``params`` with some of the medium's parameters varying along the rod: ``profile`` maps a
    parameter's name (``eta`` or one of the medium's own) to an expression in x, evaluated at the nodes ``x`` and
    bound as node arrays (the local densities are evaluated at the nodes, so they broadcast). A constant profile
    binds the same numbers as the scalar, so it reproduces the uniform medium to the last digit.

    Refused with the reason: a name that is not one of the medium's parameters (φ, ε, us: the load, the coupling
    and the strain scale stay uniform), an expression in anything but x, values that are not finite or for which
    the medium would not be a valid medium (checked at the profile's smallest and largest values).
    """
    from ...model.scene import profile_values

    base = build_kernels(params)
    subs = params.substitutions()
    c = _compile(tuple(M.model_terms(params).items()), M.shortening_density(params))
    allowed = {str(s) for s in c.parameters} & ({"eta"} | set(params.medium_type.own_parameters))
    arrays = profile_values(params, profile, x, allowed)
    if any(str(s) in arrays for s in c.v_parameters):
        raise ValueError("a profile may not change the coupling term (it is evaluated between the nodes)")
    values = tuple(arrays.get(str(s), float(subs.get(s, math.nan))) for s in c.parameters)
    return Kernels(local=_bind(c.local, values), local_grad=_bind(c.local_grad, values),
                   local_hess_pairs=c.local_hess_pairs, local_hess=_bind(c.local_hess, values),
                   coupling=base.coupling, shortening=base.shortening, work=base.work, uses=c.uses,
                   has_coupling=base.has_coupling, strain_limit=base.strain_limit)


def _strain_limit(params: Params):
    return params.medium_type.strain_limit(params)
