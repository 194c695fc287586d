"""The discrete envelope energy on a grid, its derivatives, its smallest eigenvalue and its Newton solve."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as spla

from ...model import Params
from .. import newton
from .kernels import call_kernel, medium_kernels

__all__ = ["EnvelopeProblem"]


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
        self.k = medium_kernels(params)

    # elements: midpoint value and slope
    def _elements(self, A):
        return 0.5 * (A[:-1] + A[1:]), np.diff(A) / self.h

    def fields(self, A):
        """(V, W) at the nodes: V_k = ∫_{X_k}^L G, W_k = ∫_0^{X_k} C'(V) (midpoint rule)."""
        k, h = self.k, self.h
        abar, _ = self._elements(A)
        hg = h * call_kernel(k["G"], abar.shape, abar, *self.pars)
        V = np.zeros(self.M + 1)
        V[:-1] = np.cumsum(hg[::-1])[::-1]
        Vbar = 0.5 * (V[:-1] + V[1:])
        W = np.zeros(self.M + 1)
        W[1:] = np.cumsum(h * call_kernel(k["C_V"], Vbar.shape, Vbar, *self.pars))
        return V, W

    def energy(self, A) -> float:
        k, h = self.k, self.h
        abar, d = self._elements(A)
        V, _ = self.fields(A)
        Vbar = 0.5 * (V[:-1] + V[1:])
        return float(np.sum(h * (call_kernel(k["D"], h.shape, abar, d, *self.pars)
                                 + call_kernel(k["C"], h.shape, Vbar, *self.pars))))

    def gradient(self, A, W=None):
        """∂F_h/∂A_j for j = 0..M (the last entry belongs to the fixed A_M = 0 and is not used)."""
        k, h = self.k, self.h
        abar, d = self._elements(A)
        if W is None:
            _, W = self.fields(A)
        Wbar = 0.5 * (W[:-1] + W[1:])
        P = h * (call_kernel(k["D_a"], h.shape, abar, d, *self.pars)
                 + call_kernel(k["G_a"], h.shape, abar, *self.pars) * Wbar)
        Q = call_kernel(k["D_d"], h.shape, abar, d, *self.pars)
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
        Daa = call_kernel(k["D_aa"], sh, abar, d, *self.pars) + call_kernel(k["G_aa"], sh, abar, *self.pars) * Wbar
        Dad = call_kernel(k["D_ad"], sh, abar, d, *self.pars)
        Ddd = call_kernel(k["D_dd"], sh, abar, d, *self.pars)
        Ga = call_kernel(k["G_a"], sh, abar, *self.pars)
        Cvv = call_kernel(k["C_VV"], sh, Vbar, *self.pars)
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
        Daa = (call_kernel(k["D_aa"], sh, abar, d, *self.pars)
               + call_kernel(k["G_aa"], sh, abar, *self.pars) * Wbar)[col]
        Dad = call_kernel(k["D_ad"], sh, abar, d, *self.pars)[col]
        Ddd = call_kernel(k["D_dd"], sh, abar, d, *self.pars)[col]
        Ga = call_kernel(k["G_a"], sh, abar, *self.pars)[col]
        Cvv = call_kernel(k["C_VV"], sh, Vbar, *self.pars)[col]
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

        Returns the :class:`.newton.NewtonResult` (``y`` the envelope A). ``gtol`` applies to the gradient scaled by
        the nodal weights and by max|A| of the start (a continuum norm, relative).
        """
        A = np.array(A, dtype=float)
        A[-1] = 0.0
        opts = replace(newton.ENVELOPE_OPTIONS, gtol=gtol, maxiter=maxiter)
        return newton.minimise(_NewtonProblem(self, max(float(np.max(np.abs(A))), 1e-300)), A, opts)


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
