"""A compressible rod in the full numerics (``stretch_modulus=`` μ; docs/physics.md §7d).

The rod's axial displacement is its shortening plus its elastic compression e_j at the midpoints,
v_i = v_N + h Σ_{j ≥ i} (g(d_j) + e_j), and the energy gains the stretch term h Σ_j μe_j²/2 (``model.energy.STRETCH``).
For a given u the axial unknowns (e and, on a semi-infinite rod, v_N) enter quadratically: they are eliminated
exactly, so the optimisation vector stays u and every part of the pipeline (starts, grids, extrapolation,
stability, analysis) is unchanged. Their stationarity is Hooke's law μe_j = P_j = −λ_j/h, and with
F_v = εv²/2 it is one symmetric tridiagonal system T v = b, fixed per grid:

    (1 + a_0) v_0 − v_1                     = h g_0 + φh/μ
    −v_{j−1} + (2 + a_j) v_j − v_{j+1}      = h (g_j − g_{j−1})          j = 1..N−1
    −v_{N−1} + (1 + a_N + h k/μ) v_N        = −h g_{N−1}                  (semi-infinite: the tail's spring)

with a_i = h² ω_i F_v''/μ (solved by a sweep from the far end, ``Compression.solve``, that never forms 2 + a_i). The far end of a semi-infinite rod is straight, and a straight compressible tail pushes
back like a spring, P(L) = k v(L), k = √(με) (:func:`mtlib.symbolic.compression.compression_results`); a finite rod
clamped at L is anchored there (v_N = 0, the last row dropped); a free far end carries no force, P(L) = 0 (k = 0).

By the envelope theorem the gradient in u is the incompressible formula with the compressible λ_j. The Hessian is
the Schur complement of the joint (u, v) Hessian on u; Newton's step solves the joint system, which is banded
(u_k at 2k − 1, v_k at 2k, v_N at 2N − 1: half-bandwidth 4), with zero right-hand side for v (``newton_band``).
Hessian-vector products use that the eliminated axial energy is quadratic in g: its Hessian times w is λ at g = w
with no load (``coupling_product``).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

from .banded import band_storage

__all__ = ["Compression", "MIN_DECAY_LENGTH", "coupling_curvature"]

#: the shortest compression decay length sqrt(mu/eps) treated (in l0): at 1 the onset is 4.75 (eps = 0.1), at 0.14 it was
#: 16.6 on a grid of 0.2, and at 0.1 the onset's Lanczos failed: such a rod's force is gone within a cell
MIN_DECAY_LENGTH = 1.0


def coupling_curvature(k, n: int):
    """F_v'' at the n nodes if the kernels' coupling ``k.coupling`` is quadratic in v (the same at v = 0.3 and 1.7, and
    positive: eps v²/2, or eps(x) v²/2), else None. The exact eliminations (a compressible rod's axial unknowns, a free
    end's straight state) need it."""
    m = [np.asarray(k.coupling(np.full(n, v))[2], dtype=float) * np.ones(n) for v in (0.3, 1.7)]
    if not np.allclose(m[0], m[1], rtol=1e-12, atol=0.0) or np.any(m[0] <= 0):
        return None
    return m[0]


class Compression:
    """The eliminated axial problem of a compressible rod on one grid (``d`` a :class:`.Discretisation`)."""

    def __init__(self, d, stretch_modulus: float):
        k = d.k
        if not k.has_coupling:
            raise ValueError("stretch_modulus needs the longitudinal coupling (eps > 0): without it nothing takes up "
                             "the force along the rod")
        if d.problem not in ("one_end", "clamped_end", "free_end"):
            raise ValueError("stretch_modulus is treated for problem='one_end', 'clamped_end' and 'free_end', not "
                             f"{d.problem!r}")
        curvature = coupling_curvature(k, d.N + 1)
        if curvature is None:
            raise ValueError("stretch_modulus needs a coupling quadratic in v (eps*v**2/2): the axial unknowns are "
                             "eliminated exactly")
        self.mu = float(stretch_modulus)
        self.h, self.N = d.h, d.N
        #: F_v'' at the nodes (eps, or eps(x) of a profile)
        self.m_hat = curvature
        ell = math.sqrt(self.mu / float(np.max(self.m_hat)))
        if ell < MIN_DECAY_LENGTH:
            raise ValueError(f"parameter stretch_modulus={self.mu:g} is out of range: the force would decay over "
                             f"sqrt(mu/eps) = {ell:.3g} l0, a fraction of the wavelength 2π, which neither the rod "
                             f"model (small slopes) nor the grid resolves; allowed: stretch_modulus >= "
                             f"{MIN_DECAY_LENGTH**2 * float(np.max(self.m_hat)):g} (= eps: a decay length >= 1 l0)")
        #: whether v_N is an unknown: the far end moves (semi-infinite: the tail's spring; free: no force there)
        self.spring = d.problem in ("one_end", "free_end")
        #: the far end's stiffness: sqrt(mu eps) of the straight tail (semi-infinite rod), 0 (free), None (anchored)
        self.stiffness = (math.sqrt(self.mu * self.m_hat[-1]) if d.problem == "one_end" else 0.0) if self.spring else None
        a = d.h**2 * d.omega * self.m_hat / self.mu
        n = d.N + 1 if self.spring else d.N
        diag = np.full(n, 2.0) + a[:n]
        diag[0] = 1.0 + a[0]
        if self.spring:
            diag[-1] = 1.0 + a[-1] + d.h * self.stiffness / self.mu
        self.n = n
        #: T in upper band form [superdiagonal; diagonal], for the Newton band (there its rounding only slows Newton)
        self._band = np.vstack([np.r_[0.0, -np.ones(n - 1)], diag])
        self._m = d.h * d.omega * self.m_hat  # h ω_i F_v'': what node i's medium takes up per unit v
        self._alpha, self._c = self._sweep()

    def _sweep(self):
        """The far end's response, swept to the load: v_j = α_j P_{j−1} + β_j, with α, and the factors c_j of β, from
        the grid alone. Every term is positive, so nothing cancels (T's own elimination forms 2 + a_j with a_j ~
        h²ε/μ, and loses the digits of a: at μ = 1435, h = 0.025 the straight rod's energy was 2e-8 off, erratically)."""
        N, h, mu, m = self.N, self.h, self.mu, self._m
        alpha, c = np.empty(N + 1), np.empty(N)
        alpha[N] = 1.0 / (self.stiffness + m[N]) if self.spring else 0.0  # P_N = k v_N, or v_N = 0 (held)
        for j in range(N - 1, -1, -1):  # once per grid
            gamma = alpha[j + 1] + h / mu
            c[j] = 1.0 / (1.0 + gamma * m[j])
            alpha[j] = gamma * c[j]
        return alpha, c

    def solve(self, g, work) -> np.ndarray:
        """v at the N + 1 nodes for the midpoint shortenings g and the work coefficient c_w = −φ.

        The kinematics v_j = v_{j+1} + h g_j + h P_j/μ and the balance P_j = P_{j−1} − m_j v_j (P_{−1} = φ) as two
        first-order recursions: β_j = c_j (β_{j+1} + h g_j) from the far end (β_N = 0), then P from the load; each is one
        bidiagonal solve."""
        N, h = self.N, self.h
        alpha, c, m = self._alpha, self._c, self._m
        ab = np.empty((2, N))
        ab[0, 0], ab[0, 1:], ab[1] = 0.0, -c[:-1], 1.0  # β_j − c_j β_{j+1} = c_j h g_j
        beta = np.zeros(N + 1)
        beta[:N] = solve_banded((0, 1), ab, c * h * np.asarray(g, dtype=float), check_finite=False)
        s = 1.0 - m * alpha  # P_j = s_j P_{j−1} − m_j β_j, P_{−1} = φ = −c_w
        rhs = -m * beta
        rhs[0] += s[0] * (-work)
        lo = np.empty((2, N + 1))
        lo[0], lo[1, :-1], lo[1, -1] = 1.0, -s[1:], 0.0
        P = solve_banded((1, 0), lo, rhs, check_finite=False)
        return alpha * np.r_[-work, P[:-1]] + beta  # a held far end: α_N = β_N = 0, so v_N = 0

    def strain(self, lam) -> np.ndarray:
        """e_j = P_j/μ = −λ_j/(μh) at the midpoints."""
        return -lam / (self.mu * self.h)

    def energy(self, v, lam) -> float:
        """The stretch energy h Σ μe²/2 plus the tail's spring k v_N²/2 (what the eliminated unknowns add)."""
        e = self.strain(lam)
        tail = 0.5 * self.stiffness * v[-1] ** 2 if self.spring else 0.0
        return float(0.5 * self.mu * self.h * np.sum(e * e) + tail)

    def coupling_product(self, d, dg) -> np.ndarray:
        """The eliminated axial Hessian (in the shortenings g) times dg: λ of the linear problem at g = dg, c_w = 0."""
        v = self.solve(dg, 0.0)
        q = d.h * d.omega * self.m_hat * v
        return d.h * np.cumsum(q)[:-1]

    def newton_band(self, d, B, af, shift):
        """LAPACK band storage (ab, kl, ku, perm, n_total) of the joint (u, v) Newton matrix (see the module docstring):
        H_B + D1ᵀ diag(μh g'²) D1 on u, (μ/h) T on v and −μ g'_j (D1_j)ᵀ(δ_j − δ_{j+1}) between them."""
        N, h, mu, n = d.N, d.h, self.mu, d.n_u
        kl = ku = 4
        free = n == N  # a free far end: u_N at 2N − 1, v_N at 2N
        ntot = 2 * N + 1 if free else (2 * N if self.spring else 2 * N - 1)
        ab = band_storage(2 * kl + ku + 1, ntot)
        top = kl + ku
        for o in range(-2, 3):  # H_B: entry (c + o, c) of the nodes -> ab[top + 2o, 2c − 1]
            ab[top + 2 * o, 1: 2 * n: 2] = B[2 + o, 1: n + 1]
        if shift:
            ab[top, 1: 2 * n: 2] += shift * h
        pu = np.full(N + 1, -1)
        pu[1: n + 1] = 2 * np.arange(1, n + 1) - 1  # u_k; the held end nodes are not unknowns
        pv = 2 * np.arange(N + 1)
        if not free:
            pv[N] = 2 * N - 1 if self.spring else -1
        rows, cols, vals = [], [], []

        def add(p, q, val):
            keep = (p >= 0) & (q >= 0)
            rows.append(p[keep]); cols.append(q[keep]); vals.append(val[keep])

        j = np.arange(N)
        w = mu * af.g1**2 / h  # D1ᵀ diag(μh g'²) D1: (u_j, u_j), (u_{j+1}, u_{j+1}) +w, (u_j, u_{j+1}) −w
        add(pu[j], pu[j], w); add(pu[j + 1], pu[j + 1], w); add(pu[j], pu[j + 1], -w); add(pu[j + 1], pu[j], -w)
        c = mu * af.g1 / h  # the (u, v) block and its transpose
        for pa, pb, sgn in ((pu[j], pv[j], 1.0), (pu[j], pv[j + 1], -1.0), (pu[j + 1], pv[j], -1.0),
                            (pu[j + 1], pv[j + 1], 1.0)):
            add(pa, pb, sgn * c); add(pb, pa, sgn * c)
        T = (mu / h) * self._band  # the (v, v) block: (μ/h) T
        k = np.arange(self.n)
        add(pv[k], pv[k], T[1])
        add(pv[k[1:]], pv[k[:-1]], T[0, 1:]); add(pv[k[:-1]], pv[k[1:]], T[0, 1:])
        p, q, val = (np.concatenate(a) for a in (rows, cols, vals))
        np.add.at(ab, (top + p - q, q), val)
        return ab, kl, ku, pu[1: n + 1], ntot
