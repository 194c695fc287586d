"""The reduced envelope model: minimise the multiple-scale envelope energy F[A] on the slow scale.

The profile is u ≈ A(x) sin x with a slowly varying envelope A (``mtlib.symbolic_envelope``):

    F[A] = ∫_0^L [ D(A, A') + C(V) ] dX,   V(X) = ∫_X^L G(A) dX',

with the local density D = (2−φ)A²/4 + A'² + 3ηA⁴/32, the coupling C = (ε/2)V² and the mean
shortening G = A²/4 — all three lambdified from the SymPy expressions of ``envelope_energy()``,
never retyped here. (X is the same coordinate as x: the slow derivative was only marked, ν = 1.)

**Boundary conditions.** At the load the derivation finds no boundary term in F at this order, so
the natural condition of the minimisation is A'(0) = 0. It is the hinge of the full problem:
u = A sin x already has u(0) = 0 whatever A(0) is (the phase is fixed by the ansatz), and
u''(0) = [(A'' − A) sin x + 2A' cos x]_{x=0} = 2A'(0), so the hinge's u''(0) = 0 *is* A'(0) = 0.
Nothing is imposed at X = 0; the minimiser finds A'(0) = 0 itself (to O(h²)). At the far end
A(L) = 0 and V(L) = 0 (the full problem's v(L) = 0), with L many decay lengths away.

**Discretisation** (linear elements, midpoint quadrature: second order on any smooth grid):
nodes 0 = X_0 < … < X_M = L, element values ā_k = (A_k + A_{k+1})/2, slopes d_k = (A_{k+1} − A_k)/h_k;
V_k = V_{k+1} + h_k G(ā_k), V_M = 0 (exact cumulative integral of the midpoint rule); the energy is
Σ h_k [D(ā_k, d_k) + C((V_k + V_{k+1})/2)]. Its gradient needs the second cumulative sum
W_k = Σ_{i<k} h_i C'(V̄_i) (the discrete W = ∫_0^X V of ``envelope_euler_lagrange``): O(M).
Newton steps solve the gradient equations with V and W as extra unknowns, a sparse banded system
of size 3(M+1) whose elimination of V and W gives exactly the (dense) Hessian of the discrete F —
so each step costs O(M), and converges quadratically. The iteration (energy line search, stopping
tests) is the package's one Newton, :mod:`mtlib.methods.newton`, with its ``ENVELOPE_OPTIONS``.

**Grid.** Two lengths set the spacing, neither of them the wavelength: the boundary layer at the
load, ξ = √(D_A'A' / D_AA) at the plateau amplitude (= √(2/(φ−2)); it turns the exponential's
slope into A'(0) = 0), and the decay length Λ = √(12η/ε). The local spacing is ℓ(X)/n with
ℓ(X) = (ξ + X)/(1 + X/Λ) (≈ ξ + X near the load, ≈ Λ far away): the node count
n·[ln(1 + L/ξ) + L/Λ] grows only like log Λ as ε → 0. Refinement n → 2n halves every spacing and
keeps the old nodes.

**Analysis.** u = A(x) sin x is reconstructed on a fine uniform grid (``points_per_wavelength``,
A by a cubic spline with A'(0) = 0) and passed through :func:`mtlib.analysis.analyse`, so every
field means what it means for the other methods; ``v`` is ∫_x^L g(u') of that profile, with the
model's shortening density. The reconstruction costs O(number of wavelengths) but only
vectorised sampling — the solve itself does not see the wavelength.

>>> from mtlib.model import Params
>>> r = solve_envelope(Params(phi=2.5, eps=0.01, eta=1.0))
>>> r.info["state"], r.converged, round(r.decay_length, 1), r.grid_points < 2000
('buckled', True, 34.6, True)
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from functools import lru_cache

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as spla

from ..analysis import profile as analysis
from ..model import Params, check_grid, check_points_per_wavelength, check_tol
from . import newton, registry
from .conditions import coupled, first, quartic_leading, stiffening
from .solution import ERROR_FIELDS as _FIELDS
from .solution import Solution, refinement_error

__all__ = ["solve_envelope", "envelope_grid", "EnvelopeProblem", "envelope_onset"]

#: nodes per local length scale ℓ(X) on the coarse level (the reported level has twice as many)
NODES_PER_SCALE = 4
#: sampling of the reconstructed u = A sin x (points per wavelength 2π)
POINTS_PER_WAVELENGTH = 64
NAME = "envelope"
#: the envelope's refinement estimate keeps the whole coarse–reported difference (3× Richardson's point
#: estimate for its second order): a margin for the stretched grid, whose error constant varies along the rod
REFINEMENT_SAFETY = 3.0
#: the model's own truncation enters every field's error estimate as this times the relative energy gain of a
#: local wavenumber shift, ∫A²(P − 2)²/16 / |F| (≈ (φ − 2)/2, P = φ − εw): against the full numerics (φ = 2.05–4,
#: ε = 0.01 and 0.1; quartic, quartic + sextic, exponential and sextic media; benchmarks/estimate_bounds.py) the
#: largest actual / estimate was 0.98 (energy) with a factor 1 here, and the variational method's, which adds this
#: estimate, 1.00: a factor 3 keeps both a bound with the margin the envelope's estimate had before P's εw was fixed
MODEL_ERROR_SAFETY = 3.0


# --- kernels from the symbolic envelope energy ------------------------------------------------------------
@lru_cache(maxsize=1)
def _kernels():
    """Lambdified D, C, G and their derivatives; the plateau A(0), Λ; the carrier u(x), u'(x) of A."""
    import sympy as sp

    import mtlib.model as model
    from ..symbolic import envelope as se

    F = se.envelope_energy()
    if sp.simplify(F["boundary"]) != 0:
        # the discretisation below has no boundary term; a derivation that finds one needs it added
        raise NotImplementedError(f"the envelope energy has a boundary term {F['boundary']}; not implemented")
    a, d, V = sp.symbols("a d V", real=True)
    Af = se.A(se.X)
    dens = F["density"].subs(sp.Derivative(Af, se.X), d).subs(Af, a)
    if dens.has(sp.Derivative):
        raise NotImplementedError(f"the envelope density {F['density']} has derivatives beyond A'")
    coup = F["coupling"].subs(se.V(se.X), V)
    short = F["shortening_mean"].subs(Af, a)
    pars = (model.phi, model.eps, model.eta)
    lam = lambda e, *args: sp.lambdify(args + pars, e, "numpy")  # noqa: E731
    k = {
        "D": lam(dens, a, d), "D_a": lam(sp.diff(dens, a), a, d), "D_d": lam(sp.diff(dens, d), a, d),
        "D_aa": lam(sp.diff(dens, a, 2), a, d), "D_ad": lam(sp.diff(dens, a, d), a, d),
        "D_dd": lam(sp.diff(dens, d, 2), a, d),
        "C": lam(coup, V), "C_V": lam(sp.diff(coup, V), V), "C_VV": lam(sp.diff(coup, V, 2), V),
        "G": lam(short, a), "G_a": lam(sp.diff(short, a), a), "G_aa": lam(sp.diff(short, a, 2), a),
    }
    # a medium other than the quartic polynomial replaces D's η-term, which must be exactly 3ηA⁴/32
    k["eta_term_is_quartic"] = sp.simplify(sp.diff(dens, model.eta) - 3 * a**4 / 32) == 0
    exp = se.envelope_without_curvature()
    k["plateau"] = lam(exp["amplitude"])
    k["decay"] = lam(exp["decay_length"])
    # the carrier of the reconstruction, u = A(X) sin x with d/dx = ∂x + ∂X (ν = 1, X = x)
    fields, _ = se._local_fields()
    A_sym, A1_sym = sp.symbols("A A_1", real=True)
    to_num = lambda e: e.subs(sp.Symbol("nu", positive=True), 1).subs(sp.Derivative(Af, se.X), A1_sym).subs(Af, A_sym)  # noqa: E731
    k["u"] = sp.lambdify((model.x, A_sym), to_num(fields[model.u]), "numpy")
    k["u_x"] = sp.lambdify((model.x, A_sym, A1_sym), to_num(fields[model.u_x]), "numpy")
    return k


@lru_cache(maxsize=64)
def _medium_kernels(params: Params):
    """The kernels for ``params``'s medium: the derivation's own for a quartic polynomial W (exact); for any
    other W the quartic term 3ηA⁴/32 of D is replaced by the medium's exact averaged nonlinearity N(A) =
    ⟨W(A sin θ)⟩ − A²/4 (:func:`mtlib.symbolic.averaged.averaged_kernel`), and η in D keeps only the geometric
    shortening's share η_geo − η_eff."""
    base = _kernels()
    if params.medium_type.is_polynomial(4):
        return base
    if not base["eta_term_is_quartic"]:
        raise NotImplementedError("the envelope density's η-term is not 3ηA⁴/32: another medium cannot replace it")
    from ..symbolic.averaged import averaged_kernel

    N, dN, d2N = averaged_kernel(params.medium_type.expression, params.medium_type.values(params))
    extra = _geometric_share(params)
    k = dict(base)
    k["D"] = lambda a, d, phi, eps, eta: base["D"](a, d, phi, eps, extra) + N(a)  # noqa: E731
    k["D_a"] = lambda a, d, phi, eps, eta: base["D_a"](a, d, phi, eps, extra) + dN(a)  # noqa: E731
    k["D_aa"] = lambda a, d, phi, eps, eta: base["D_aa"](a, d, phi, eps, extra) + d2N(a)  # noqa: E731
    return k


def _geometric_share(params: Params) -> float:
    """η_geo − η_eff: what the geometric shortening adds to the quartic coefficient (0 without it)."""
    if not params.geometric:
        return 0.0
    import mtlib.symbolic as symbolic

    return symbolic.asymptotic_eta(params) - params.eta_effective


def _call(f, shape, *args):
    """A lambdified kernel, broadcast to ``shape`` (a constant expression lambdifies to a scalar)."""
    return np.broadcast_to(np.asarray(f(*args), dtype=float), shape)


@lru_cache(maxsize=4)
def _shortening_kernel(geometric: bool):
    import sympy as sp

    import mtlib.model as model

    g = model.SHORTENING_GEOMETRIC if geometric else model.SHORTENING
    return sp.lambdify(model.u_x, g, "numpy")


@lru_cache(maxsize=1)
def envelope_onset() -> float:
    """The load above which the envelope energy's straight state A ≡ 0 is unstable.

    The quadratic part of the density, c·A² + k·A'², loses positivity for long waves when c < 0;
    c = (2 − φ)/4 from the derivation, so the onset is where its A² coefficient vanishes (φ = 2).

    >>> envelope_onset()
    2.0
    """
    import sympy as sp

    import mtlib.model as model
    from ..symbolic import envelope as se

    a = sp.Symbol("a", real=True)
    Af = se.A(se.X)
    dens = se.envelope_energy()["density"].subs(sp.Derivative(Af, se.X), 0).subs(Af, a)
    c2 = sp.expand(dens).coeff(a, 2)
    return float(sp.solve(sp.Eq(c2, 0), model.phi)[0])


# --- the grid ------------------------------------------------------------------------------------------------
def _stretch(X, xi, lam):
    """s(X) = ∫_0^X dX'/ℓ(X'), ℓ = (ξ + X)/(1 + X/Λ): the grid is uniform in s."""
    return X / lam + (1.0 - xi / lam) * np.log1p(X / xi)


def envelope_grid(length: float, xi: float, lam: float, nodes_per_scale: int, refinements: int = 0) -> np.ndarray:
    """Nodes 0 = X_0 < … < X_M = length, spacing ℓ(X)/n with ℓ = (ξ + X)/(1 + X/Λ), Λ >= ξ.

    Each of the ``refinements`` halves every spacing: it keeps every node and adds the midpoints (in s).

    >>> X = envelope_grid(100.0, 1.0, 10.0, 4)
    >>> float(X[0]), float(X[-1]), X.size
    (0.0, 100.0, 58)
    >>> bool(np.allclose(envelope_grid(100.0, 1.0, 10.0, 4, refinements=1)[::2], X, rtol=1e-13, atol=0))
    True
    """
    lam = max(lam, xi)
    s_end = float(_stretch(length, xi, lam))
    m = max(int(math.ceil(nodes_per_scale * s_end)), 4) * 2**refinements
    t = np.arange(m + 1) * (s_end / m)
    # invert the concave, increasing s(X) by Newton from the left (monotone convergence)
    X = np.zeros_like(t)
    for _ in range(100):
        ds = 1.0 / lam + (1.0 - xi / lam) / (xi + X)
        step = (t - _stretch(X, xi, lam)) / ds
        X = X + step
        if np.max(np.abs(step)) <= 1e-14 * length:
            break
    X[0], X[-1] = 0.0, length
    return X


# --- the discrete energy -------------------------------------------------------------------------------------
class EnvelopeProblem:
    """The discrete envelope energy on the nodes ``X`` (A_M = 0 at the far end) and its derivatives.

    >>> from mtlib.model import Params
    >>> p = EnvelopeProblem(Params(phi=2.5, eps=0.01, eta=1.0), np.linspace(0.0, 400.0, 801))
    >>> A = p.initial_guess()
    >>> bool(p.energy(A) < 0)
    True
    """

    def __init__(self, params: Params, X: np.ndarray, eta: float | None = None, eta_profile=None):
        self.params = params
        self.X = np.asarray(X, dtype=float)
        self.h = np.diff(self.X)
        self.M = self.X.size - 1
        #: the scalar parameters (the start's plateau and decay length: the far-field medium)
        self.scalar_pars = (params.phi, params.eps, params.eta_effective if eta is None else eta)
        #: the parameters of the element kernels: η at the element midpoints for a medium varying along the rod
        self.pars = self.scalar_pars if eta_profile is None else (
            params.phi, params.eps, eta_profile(0.5 * (self.X[:-1] + self.X[1:])))
        self.k = _medium_kernels(params)

    # elements: midpoint value and slope
    def _elements(self, A):
        return 0.5 * (A[:-1] + A[1:]), np.diff(A) / self.h

    def fields(self, A):
        """(V, W) at the nodes: V_k = ∫_{X_k}^L G, W_k = ∫_0^{X_k} C'(V) (midpoint rule)."""
        k, h = self.k, self.h
        abar, _ = self._elements(A)
        hg = h * _call(k["G"], abar.shape, abar, *self.pars)
        V = np.zeros(self.M + 1)
        V[:-1] = np.cumsum(hg[::-1])[::-1]
        Vbar = 0.5 * (V[:-1] + V[1:])
        W = np.zeros(self.M + 1)
        W[1:] = np.cumsum(h * _call(k["C_V"], Vbar.shape, Vbar, *self.pars))
        return V, W

    def energy(self, A) -> float:
        k, h = self.k, self.h
        abar, d = self._elements(A)
        V, _ = self.fields(A)
        Vbar = 0.5 * (V[:-1] + V[1:])
        return float(np.sum(h * (_call(k["D"], h.shape, abar, d, *self.pars)
                                 + _call(k["C"], h.shape, Vbar, *self.pars))))

    def gradient(self, A, W=None):
        """∂F_h/∂A_j for j = 0..M (the last entry belongs to the fixed A_M = 0 and is not used)."""
        k, h = self.k, self.h
        abar, d = self._elements(A)
        if W is None:
            _, W = self.fields(A)
        Wbar = 0.5 * (W[:-1] + W[1:])
        P = h * (_call(k["D_a"], h.shape, abar, d, *self.pars) + _call(k["G_a"], h.shape, abar, *self.pars) * Wbar)
        Q = _call(k["D_d"], h.shape, abar, d, *self.pars)
        g = np.zeros(self.M + 1)
        g[:-1] += 0.5 * P - Q
        g[1:] += 0.5 * P + Q
        return g

    def augmented_jacobian(self, A, V, W):
        """The Jacobian of (gradient, V-recursion, W-recursion) in the unknowns (A_j, V_j, W_j), interleaved.

        Rows 3j: ∂F/∂A_j (j < M) or A_M = 0; rows 3j+1: V_j − V_{j+1} − h_j G(ā_j) (or V_M = 0);
        rows 3j+2: W_j − W_{j−1} − h_{j−1} C'(V̄_{j−1}) (or W_0 = 0). Eliminating V and W leaves the
        Hessian of the discrete energy.
        """
        k, h, M = self.k, self.h, self.M
        abar, d = self._elements(A)
        Vbar = 0.5 * (V[:-1] + V[1:])
        Wbar = 0.5 * (W[:-1] + W[1:])
        sh = h.shape
        Daa = _call(k["D_aa"], sh, abar, d, *self.pars) + _call(k["G_aa"], sh, abar, *self.pars) * Wbar
        Dad = _call(k["D_ad"], sh, abar, d, *self.pars)
        Ddd = _call(k["D_dd"], sh, abar, d, *self.pars)
        Ga = _call(k["G_a"], sh, abar, *self.pars)
        Cvv = _call(k["C_VV"], sh, Vbar, *self.pars)
        e = np.arange(M)  # element index: nodes e (left), e+1 (right)
        rows, cols, vals = [], [], []

        def add(r, c, v):
            rows.append(r)
            cols.append(c)
            vals.append(np.broadcast_to(v, r.shape))

        # element stiffness of Σ h D(ā, d) in (A_e, A_{e+1}): ∂ā = ½, ∂d = ∓1/h
        for (ri, si), (cj, sj) in (((0, -1), (0, -1)), ((0, -1), (1, 1)), ((1, 1), (0, -1)), ((1, 1), (1, 1))):
            val = h * (0.25 * Daa + 0.5 * Dad * (si + sj) / h + Ddd * si * sj / h**2)
            add(3 * (e + ri), 3 * (e + cj), val)
            # the nonlocal part through W: h G'(ā) W̄ with W̄ = (W_e + W_{e+1})/2
            add(3 * (e + ri), 3 * (e + cj) + 2, 0.25 * h * Ga)
        # V recursion rows 3e+1
        add(3 * e + 1, 3 * e + 1, 1.0)
        add(3 * e + 1, 3 * (e + 1) + 1, -1.0)
        add(3 * e + 1, 3 * e, -0.5 * h * Ga)
        add(3 * e + 1, 3 * (e + 1), -0.5 * h * Ga)
        # W recursion rows 3(e+1)+2
        add(3 * (e + 1) + 2, 3 * (e + 1) + 2, 1.0)
        add(3 * (e + 1) + 2, 3 * e + 2, -1.0)
        add(3 * (e + 1) + 2, 3 * e + 1, -0.5 * h * Cvv)
        add(3 * (e + 1) + 2, 3 * (e + 1) + 1, -0.5 * h * Cvv)
        # boundary rows: A_M = 0, V_M = 0, W_0 = 0; the fixed A_M's gradient row is dropped
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        v = np.concatenate(vals)
        keep = r != 3 * M
        r, c, v = r[keep], c[keep], v[keep]
        extra = np.array([3 * M, 3 * M + 1, 2])
        r = np.concatenate([r, extra])
        c = np.concatenate([c, extra])
        v = np.concatenate([v, np.ones(3)])
        n = 3 * (M + 1)
        return sparse.csc_matrix((v, (r, c)), shape=(n, n))

    def hessp(self, A, dA, W=None):
        """The Hessian of F_h times dA (nodes × k allowed), by the same two cumulative sums: O(M·k)."""
        k, h = self.k, self.h
        abar, d = self._elements(A)
        if W is None:
            _, W = self.fields(A)
        V, _ = self.fields(A)
        Vbar, Wbar = 0.5 * (V[:-1] + V[1:]), 0.5 * (W[:-1] + W[1:])
        dA = np.asarray(dA, dtype=float)
        col = (slice(None),) + (None,) * (dA.ndim - 1)  # broadcast element arrays over the columns of dA
        sh = h.shape
        Daa = (_call(k["D_aa"], sh, abar, d, *self.pars) + _call(k["G_aa"], sh, abar, *self.pars) * Wbar)[col]
        Dad = _call(k["D_ad"], sh, abar, d, *self.pars)[col]
        Ddd = _call(k["D_dd"], sh, abar, d, *self.pars)[col]
        Ga = _call(k["G_a"], sh, abar, *self.pars)[col]
        Cvv = _call(k["C_VV"], sh, Vbar, *self.pars)[col]
        hh = h[col]
        dab, dd = 0.5 * (dA[:-1] + dA[1:]), np.diff(dA, axis=0) / hh
        dV = np.zeros_like(dA)
        dV[:-1] = np.cumsum((hh * Ga * dab)[::-1], axis=0)[::-1]
        dW = np.zeros_like(dA)
        dW[1:] = np.cumsum(hh * Cvv * 0.5 * (dV[:-1] + dV[1:]), axis=0)
        dP = hh * (Daa * dab + Dad * dd + Ga * 0.5 * (dW[:-1] + dW[1:]))
        dQ = Dad * dab + Ddd * dd
        out = np.zeros_like(dA)
        out[:-1] += 0.5 * dP - dQ
        out[1:] += 0.5 * dP + dQ
        return out

    def nodal_weights(self):
        """The lumped mass: ∫ f dX ≈ Σ w_j f_j."""
        w = np.zeros(self.M + 1)
        w[:-1] += 0.5 * self.h
        w[1:] += 0.5 * self.h
        return w

    def smallest_eigenvalue(self, A, tol=1e-6):
        """The eigenvalue of H v = λ w v (H: Hessian of F_h in A_0..A_{M−1}, w: lumped mass) nearest 0.

        Shift-invert Lanczos at σ = 0, H⁻¹ applied through the augmented banded system (O(M) per
        step). At a minimum it is the softest mode and positive; negative means a saddle.
        """
        M = self.M
        V, W = self.fields(A)
        lu = spla.splu(self.augmented_jacobian(A, V, W))
        idx = 3 * np.arange(M)

        def hinv(b):
            rhs = np.zeros(3 * (M + 1))
            rhs[idx] = np.ravel(b)
            return lu.solve(rhs)[idx]

        def hmul(b):
            full = np.zeros(M + 1)
            full[:-1] = np.ravel(b)
            return self.hessp(A, full, W)[:-1]

        w = self.nodal_weights()[:-1]
        op = spla.LinearOperator((M, M), matvec=hmul, dtype=float)
        opinv = spla.LinearOperator((M, M), matvec=hinv, dtype=float)
        mass = sparse.diags(w)
        v0 = np.sqrt(w) * np.abs(A[:-1]) + 1e-3 * np.sqrt(w)  # the amplitude mode is a good start
        vals = spla.eigsh(op, k=1, M=mass, sigma=0.0, OPinv=opinv, which="LM", v0=v0, tol=tol,
                          return_eigenvectors=False)
        return float(vals[0])

    def initial_guess(self):
        """The exact exponential solution without A'' (the plateau amplitude and Λ of the derivation)."""
        a0 = float(self.k["plateau"](*self.scalar_pars))
        lam = float(self.k["decay"](*self.scalar_pars))
        A = a0 * np.exp(-self.X / lam)
        A[-1] = 0.0
        return A

    def newton(self, A, *, gtol=1e-11, maxiter=60):
        """Newton on ∂F_h/∂A = 0 with V, W eliminated exactly (augmented banded system), damped by an energy
        line search: the package's one Newton (:mod:`.newton`) with :data:`.newton.ENVELOPE_OPTIONS`.

        Returns (A, info). ``gtol`` applies to the gradient scaled by the nodal weights and by max|A| of the
        start (a continuum norm, relative).
        """
        A = np.array(A, dtype=float)
        A[-1] = 0.0
        opts = replace(newton.ENVELOPE_OPTIONS, gtol=gtol, maxiter=maxiter)
        r = newton.minimise(_NewtonProblem(self, max(float(np.max(np.abs(A))), 1e-300)), A, opts)
        return r.y, {"iterations": r.iterations, "gradient_norm": r.gradient_norm, "converged": r.converged}


class _NewtonProblem:
    """The discrete envelope energy in A_0..A_M (A_M = 0 fixed) as a problem of :func:`.newton.minimise`."""

    def __init__(self, prob: EnvelopeProblem, scale: float):
        self.prob, self.scale = prob, scale
        self.weights = prob.nodal_weights()
        self.energy = prob.energy

    def energy_and_gradient(self, A):
        _, W = self.prob.fields(A)
        g = self.prob.gradient(A, W)
        g[-1] = 0.0  # the fixed A_M
        return self.prob.energy(A), g

    def newton_step(self, A, g, shift):
        # the envelope's Newton is unshifted (ENVELOPE_OPTIONS.shift is False)
        V, W = self.prob.fields(A)
        rhs = np.zeros(3 * (self.prob.M + 1))
        rhs[0::3] = -g
        dA = spla.spsolve(self.prob.augmented_jacobian(A, V, W), rhs)[0::3]
        dA[-1] = 0.0
        return dA

    def gradient_norm(self, A, g):
        return float(np.sqrt(np.sum(g[:-1] ** 2 / self.weights[:-1]))) / self.scale

    def step_scale(self, A):
        return self.scale


# --- one level: solve, reconstruct, analyse ------------------------------------------------------------------
def _scales(params: Params, eta: float):
    k = _kernels()
    pars = (params.phi, params.eps, eta)
    a0 = float(k["plateau"](*pars))
    lam = float(k["decay"](*pars))
    abar = np.array([a0])
    xi = math.sqrt(float(_call(k["D_dd"], (1,), abar, abar * 0, *pars)[0])
                   / float(_call(k["D_aa"], (1,), abar, abar * 0, *pars)[0]))
    return a0, lam, xi


def _level(params, eta, length, xi, lam, n, guess=None, refinements=0, eta_profile=None):
    X = envelope_grid(length, xi, lam, n, refinements)
    prob = EnvelopeProblem(params, X, eta, eta_profile)
    A0 = prob.initial_guess() if guess is None else np.interp(X, guess[0], guess[1], right=0.0)
    A, info = prob.newton(A0)
    return prob, A, info


def _reconstruct(prob: EnvelopeProblem, A, ppw: int, geometric: bool):
    """(x, u, v) of u = A(x) sin x on a uniform grid, A by a clamped cubic spline (A'(0) = 0)."""
    from scipy.interpolate import CubicSpline

    k = prob.k
    L = prob.X[-1]
    spline = CubicSpline(prob.X, A, bc_type=((1, 0.0), "not-a-knot"))
    n = int(math.ceil(L / (2 * math.pi) * ppw)) + 1
    x = np.linspace(0.0, L, n)
    Ax, A1x = spline(x), spline(x, 1)
    u = k["u"](x, Ax)
    ux = k["u_x"](x, Ax, A1x)
    g = _shortening_kernel(geometric)(ux)
    # v(x) = ∫_x^L g: trapezoid, accumulated from the far end
    seg = 0.5 * (g[1:] + g[:-1]) * np.diff(x)
    v = np.zeros_like(x)
    v[:-1] = np.cumsum(seg[::-1])[::-1]
    return x, u, v


def _quantities(prob, A, ppw, geometric, window=None):
    x, u, v = _reconstruct(prob, A, ppw, geometric)
    res = analysis.analyse(x, u, window=window)
    res["energy"] = prob.energy(A)
    return res, (x, u, v)


def _straight(params, t0, onset, message, info=None):
    return Solution.straight(params, NAME, np.linspace(0.0, 2 * math.pi, 3), onset_load=onset, message=message,
                             info=info, started=t0)


def _effective_eta(params: Params):
    """η of the envelope's scales (plateau amplitude, decay length) and a note on how the medium enters.

    A quartic polynomial W is its own expansion: η = η_eff (with the geometric shortening, η_geo = η_eff + φc/2,
    its leading effect near threshold). Any other W enters exactly through its averaged nonlinearity N(A)
    (``_medium_kernels``); η is then the local one, 8N'(a₀)/(3a₀³) at the plateau amplitude a₀ (N'(a₀)/a₀ =
    (φ − 2)/2): the quartic with the same restoring force there, used only to size the grid and the start.
    """
    notes = []
    if params.medium_type.is_polynomial(4):
        eta = params.eta_effective
    else:
        eta = _local_eta(params)
        notes.append(f"medium {params.medium!r} enters through its exact averaged nonlinearity <W(A sin θ)> − A²/4 "
                     f"(local eta {eta:.6g} at the plateau sizes the grid)")
    if params.geometric:
        import sympy as sp

        import mtlib.symbolic as symbolic

        expr = symbolic.asymptotic_results()["eta_geometric"]
        eta_geo = symbolic.asymptotic_eta(params)
        notes.append(f"geometric shortening enters as eta -> {sp.sstr(expr)} = {eta_geo:.6g} (its leading "
                     "effect near threshold)")
        eta = eta_geo if params.medium_type.is_polynomial(4) else eta + _geometric_share(params)
    if not (math.isfinite(eta) and eta > 0):
        raise ValueError(f"method 'envelope' needs an effective eta > 0 (a stiffening medium); medium "
                         f"{params.medium!r} has eta_effective={eta}: use method='newton'")
    return eta, "; ".join(notes)


def _local_eta(params: Params) -> float:
    from ..symbolic.averaged import averaged_kernel
    from .adiabatic import amplitude_at

    excess = max(params.phi - 2.0, 1e-12)
    a0 = float(amplitude_at(params, np.array([4 * excess]), 4 * excess)[0])
    _, dN, _ = averaged_kernel(params.medium_type.expression, params.medium_type.values(params))
    return 8 * float(dN(a0)) / (3 * a0**3)


def solve_envelope(params: Params, *, tol: float = 1e-4, nodes_per_scale: int | None = None,
                   length: float | None = None, points_per_wavelength: int = POINTS_PER_WAVELENGTH,
                   refine: bool = True, guess=None, profile=None, **options) -> Solution:
    """Minimise the envelope energy F[A] on the slow scale and report u = A(x) sin x.

    ``tol`` sets the domain length (the envelope falls to ~tol/100 of its start at the far end) and the
    resolution (the coarse level's nodes per local scale, n ≈ 0.35/√tol, at least ``NODES_PER_SCALE``).
    Three solves: the coarse level (n), the reported level (2n: every spacing halved) and the doubled
    domain (n, 2L); ``error_estimate`` is, for each field, the discretisation error |reported − coarse| +
    |doubled − coarse| *plus* the model's own truncation, ``MODEL_ERROR_SAFETY`` × the relative
    wavenumber-shift gain × |field| (≈ (φ − 2)/2 relative: the envelope is an expansion about the threshold,
    and its estimate says so).
    ``grid_points`` is the node count of the reported solve (the cost), not the size of the sampled
    profile ``x`` (``info['sample_points']``).

    Options: ``nodes_per_scale`` and ``length`` override the choices from ``tol``; ``refine=False`` skips
    the two refinement solves (``error_estimate`` then holds NaN); ``guess`` = (X, A) warm-starts Newton;
    ``profile={"eta": "1 + 9*exp(-x/40)"}`` lets the quartic medium's η vary along the rod where the slow-scale
    reduction is measured to hold (η evaluated at the elements, :func:`_eta_profile`; the scalar ``eta`` is the far
    field's).

    ``info``: state, onset, eta_used, xi (load boundary layer), Lambda_exponential, A0_exponential,
    nodes_per_scale, levels (per-level numbers), iterations, gradient_norm, lambda_min (the eigenvalue of
    the reduced Hessian over the lumped mass nearest 0: > 0 at a minimum), A (the envelope at the
    nodes X), X, slope_at_load (A'(0) from the nodes: → 0), fit_window, n_peaks, sample_points,
    model_error (``energy``: ∫A²(φ − εW − 2)²/16, the energy a local wavenumber shift would gain — the
    model's leading truncation, which this model does not have; measured 3–5× the actual energy error),
    discretisation_error (the refinement part of ``error_estimate``, per field).

    >>> from mtlib.model import Params
    >>> solve_envelope(Params(phi=1.9, eps=0.01, eta=1.0)).info["state"]
    'straight'
    """
    t0 = time.perf_counter()
    _check_options(params, tol, nodes_per_scale, length, points_per_wavelength, options)
    eta, note = _effective_eta(params)
    onset = envelope_onset()
    if params.phi <= onset:
        return _straight(params, t0, onset, f"phi={params.phi} <= {onset}: the envelope energy is minimised by the "
                         "straight rod (A ≡ 0)" + (f"; {note}" if note else ""), {"eta_used": eta})
    a0, lam, xi = _scales(params, eta)
    if length is None and not quartic_leading(params):
        # a finite buckled zone and then an exponential tail (measured): the medium's adiabatic state sets the extent
        from .adiabatic import adiabatic_state

        st = adiabatic_state(params)
        lam = st.length_to(math.exp(-1))
        length = max(st.zone_end + lam * math.log(100 / tol), 8 * math.pi)
    L, n = _extent(tol, length, nodes_per_scale, lam, xi)
    _check_budget(L * (2 if refine else 1), n, xi, lam, points_per_wavelength)
    eta_profile = _eta_profile(params, profile, 2 * L if refine else L, lam)
    prob_c, A_c, it_c = _level(params, eta, L, xi, lam, n, guess, eta_profile=eta_profile)
    prob, A, it = _level(params, eta, L, xi, lam, n, (prob_c.X, A_c), refinements=1, eta_profile=eta_profile)
    res, (x, u, v) = _quantities(prob, A, points_per_wavelength, params.geometric)
    levels = {"reported": dict(nodes=prob.M + 1, length=L, **_pick(res))}
    err = {k: math.nan for k in _FIELDS}
    converged = it["converged"] and it_c["converged"]
    if refine:
        err, more, it_L = _refinement(params, eta, L, xi, lam, n, (prob_c, A_c), res, points_per_wavelength,
                                      eta_profile)
        levels.update(more)
        converged = converged and it_L["converged"]
    model_error = _wavenumber_shift_gain(params, prob, A)
    discretisation = dict(err)
    err = {k: err[k] + MODEL_ERROR_SAFETY * model_error / abs(res["energy"]) * abs(res[k]) for k in _FIELDS}
    lam_min = prob.smallest_eigenvalue(A)
    stable = lam_min > 0
    info = {"state": "buckled" if res["amplitude"] > 0 else "straight", "onset_load": onset, "eta_used": eta,
            "xi": xi, "Lambda_exponential": lam, "A0_exponential": a0, "nodes_per_scale": 2 * n, "levels": levels,
            "iterations": it["iterations"], "gradient_norm": it["gradient_norm"], "lambda_min": lam_min,
            "X": prob.X, "A": A, "slope_at_load": float((A[1] - A[0]) / prob.h[0]), "fit_window": res["fit_window"],
            "n_peaks": res["n_peaks"], "sample_points": int(x.size),
            "model_error": {"energy": model_error}, "discretisation_error": discretisation}
    return Solution.from_profile(params, NAME, x, u, v, energy=res["energy"], measured=res, error_estimate=err,
                                 converged=bool(converged and stable), message=_message(it, prob, L, lam_min, note),
                                 info=info,
                                 grid_points=prob.M + 1, domain_length=L, started=t0)


def _message(it, prob, L, lam_min, note):
    msg = (f"envelope model: Newton |grad| {it['gradient_norm']:.1e} after {it['iterations']} steps on "
           f"{prob.M + 1} nodes (L = {L:.4g}); error_estimate is the discretisation error plus the model's "
           "truncation (MODEL_ERROR_SAFETY x the wavenumber-shift gain)")
    if not lam_min > 0:
        msg += f"; NOT a minimum (lambda_min = {lam_min:.3g})"
    return msg + (f"; {note}" if note else "")


def _check_options(params, tol, nodes_per_scale, length, points_per_wavelength, options):
    if options:
        raise ValueError(f"unknown option(s) {sorted(options)} for method 'envelope'; allowed: nodes_per_scale, "
                         "length, points_per_wavelength, refine, guess")
    check_tol(tol)
    reason = coupled(params, NAME)
    if reason:
        raise ValueError(reason)
    if nodes_per_scale is not None and not (isinstance(nodes_per_scale, int) and nodes_per_scale >= 2):
        raise ValueError(f"parameter nodes_per_scale={nodes_per_scale!r} is out of range; allowed: an integer >= 2")
    if length is not None and not (isinstance(length, (int, float)) and math.isfinite(length) and length > 0):
        raise ValueError(f"parameter length={length!r} is out of range; allowed: a finite number > 0")
    check_points_per_wavelength(points_per_wavelength)


def _extent(tol, length, nodes_per_scale, lam, xi):
    """(L, n): the domain length (the envelope falls to ~tol/100) and the coarse level's nodes per scale."""
    far = max(lam, xi)  # near the onset the boundary layer, not Λ, sets the extent
    L = float(length) if length is not None else far * math.log(100.0 / tol) + 4 * xi
    if L < 8 * math.pi:
        raise ValueError(f"domain length {L:.3g} is too short; allowed: at least 4 wavelengths (8π)")
    # second order: the coarse level's relative error in Λ is ≈ 0.04–0.1/n² (measured, φ = 2.2–2.5, ε = 0.01):
    # n = 0.35/√tol keeps the error estimate (≈ ¾ of it) near tol, and the reported level (2n) is 4× better
    n = nodes_per_scale or max(NODES_PER_SCALE, int(math.ceil(0.35 / math.sqrt(tol))))
    return L, n


def _check_budget(L, n, xi, lam, ppw):
    """Refuse up front a scene beyond the memory budget: the nodes of the finest level (2n per scale, see
    :func:`envelope_grid`) and the reconstruction of u = A sin x on ``ppw`` points a wavelength over the longest
    domain ``L``."""
    fix = "raise eps or lower eta (a shorter decay length), raise tol, or lower points_per_wavelength"
    lam = max(lam, xi)
    check_grid(2 * n * float(_stretch(L, xi, lam)) + 2, what=f"the envelope grid (L = {L:.3g}, xi = {xi:.3g})", fix=fix)
    check_grid(L / (2 * math.pi) * ppw + 2, what=f"the reconstructed profile (L = {L:.3g}, {ppw} points per "
               "wavelength)", fix=fix)


def _refinement(params, eta, L, xi, lam, n, coarse, res, ppw, eta_profile=None):
    """(error_estimate, levels, Newton info of the doubled domain): the coarse level and the doubled domain
    (n, 2L), analysed in the reported level's fit window."""
    prob_c, A_c = coarse
    win = res["fit_window"]
    res_c, _ = _quantities(prob_c, A_c, ppw, params.geometric, window=win)
    prob_L, A_L, it_L = _level(params, eta, 2 * L, xi, lam, n, (prob_c.X, A_c), eta_profile=eta_profile)
    res_L, _ = _quantities(prob_L, A_L, ppw, params.geometric, window=win)
    levels = {"coarse": dict(nodes=prob_c.M + 1, length=L, **_pick(res_c)),
              "doubled_domain": dict(nodes=prob_L.M + 1, length=2 * L, **_pick(res_L))}
    err = {k: refinement_error(res[k], res_c[k], order=2, safety=REFINEMENT_SAFETY) + abs(res_L[k] - res_c[k])
           for k in _FIELDS}
    return err, levels, it_L


def _wavenumber_shift_gain(params, prob, A):
    """The model's own leading truncation, ∫A²(P − 2)²/16 with the local load P = φ − εw(X).

    A real envelope keeps q = 1, while the local load P would shift the wavenumber to √(P/2) and lower the quadratic
    density by A²(P − 2)²/16 — a relative O(φ − 2) effect. ``prob.fields`` returns εw already (W = ∫C'(V), C = εV²/2):
    multiplying it by ε again made the estimate grow with η at fixed ε/η (tests/test_extreme_magnitudes.py).
    """
    _, eps_w = prob.fields(A)
    return float(np.sum(prob.nodal_weights() * A**2 * (params.phi - eps_w - 2.0) ** 2) / 16)


#: the fastest a profile of η may vary for the envelope model: its local scale |η/η'| at least this (in ℓ0). Measured
#: against the full numerics with η = 1 + 9 exp(−x/ℓ), ℓ = 2, 5, 10, 20, 40, 80 (|η/η'| ≥ 1.11ℓ), φ = 2.2, 2.5, 3: the
#: envelope's estimate is 2.6–50× its actual error in max|u| and E; its error is the model's own truncation at the
#: load's η (1.3e-2 … 8e-2 in max|u|, as for a uniform η = 10), not the profile's speed. Faster is not measured: refused
MIN_PROFILE_SCALE = 2.0


def _eta_profile(params: Params, profile, length: float, lam: float):
    """η(X) of a ``profile`` for the envelope model, or None; refused with the reason where the reduction fails: a
    parameter other than the quartic medium's η, or a profile that varies faster than ``MIN_PROFILE_SCALE`` (the
    envelope averages W over one wavelength with η held fixed across it; measured to hold down to that scale)."""
    if not profile:
        return None
    from ..model.scene import profile_values

    if not (params.medium_type.is_polynomial(4) and "eta" in map(str, params.medium_type.parameters)) \
            or params.geometric:
        raise ValueError("method 'envelope' takes a profile of the quartic medium's eta only (here the medium is "
                         f"{params.medium!r}{', geometric' if params.geometric else ''}): use method='newton'")
    x = np.linspace(0.0, length, max(2001, int(length / 0.05)))
    eta = profile_values(params, profile, x, {"eta"})["eta"]
    slope = np.abs(np.gradient(eta, x))
    scale = float(np.min(eta / np.maximum(slope, 1e-300)))
    if scale < MIN_PROFILE_SCALE:
        raise ValueError(f"profile eta={profile['eta']!r} varies over |eta/eta'| = {scale:.3g} somewhere on the rod, "
                         f"faster than the envelope model is measured to hold (|eta/eta'| >= {MIN_PROFILE_SCALE:g}): "
                         "use method='newton'")
    text = profile["eta"]
    return lambda X: profile_values(params, {"eta": text}, X, {"eta"})["eta"]


def _pick(res):
    return {k: res[k] for k in _FIELDS}


def _exponential_or_finite_tail(params: Params) -> str | None:
    """A first nonlinear term c|u|^p with p >= 4: the force has an exponential tail (p = 4) or a finite buckled
    zone (p > 4). For p < 4 it decays algebraically over thousands of wavelengths, beyond this model's grid."""
    lead = params.medium_type.leading_term(params)
    if lead is None:  # a linear medium: nothing bounds the buckling (stiffening() says so)
        return params.medium_type.supercritical(params)
    c, p = lead
    if p >= 4:
        return None
    return (f"method {NAME!r} needs a first nonlinear term c|u|^p with p >= 4; medium {params.medium!r} starts with "
            f"{c:.4g}*|u|**{p:g}, whose force decays algebraically (P - 2 ~ x**(-2/(beta-1)), see mtlib derive "
            "--medium): use method='newton'")


def _scenes(scene) -> str | None:
    """The envelope treats the paper's rod, its own truncation at a ``length`` (A(L) = 0, V(L) = 0: a hinged, held
    far end) and a profile of η (where it varies slowly: :func:`_eta_profile`); any other scene is refused."""
    from ..model.scene import Scene

    if scene.profile and set(dict(scene.profile)) - {"eta"}:
        return (f"method 'envelope' takes a profile of eta only, not of {sorted(set(dict(scene.profile)) - {'eta'})}: "
                "use method newton")
    rest = Scene(length=scene.length, far_end=scene.far_end, stretch_modulus=scene.stretch_modulus)
    if scene.far_end in (None, "hinged") and scene.stretch_modulus is None:
        return None
    return registry.paper_scene_only(rest)


registry.register(registry.Method(
    name=NAME, rank=5, family="reduced", run=solve_envelope, interactive=True, auto_tols=(1e-2, 1e-4), scenes=_scenes,
    summary="the reduced envelope model on the slow scale, u = A(x) sin x (15–80 ms)",
    supports=lambda p: first(stiffening(p), _exponential_or_finite_tail(p), coupled(p, NAME))))
