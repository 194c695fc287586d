"""Band assembly: H_B, the banded part of the Hessian, in node-band storage from the stencil tables, and the band
matrices of the Newton systems in LAPACK's band storage: column order, as dgbtrf takes it without a copy.

The functions take a :class:`.discretisation.Discretisation` ``d`` (its grid, kernels and unknowns) and one
state's :class:`.discretisation.AxialForce` ``af``.

>>> ab = band_storage(3, 5)
>>> ab[1] = 2.0
>>> ab.flags.f_contiguous, float(ab[1, 4])
(True, 2.0)

The rows are written straight into this storage, the simplest of three ways timed on 10⁶ points (a band of 13 rows
of 2·10⁶ entries, 200 MB) and, with the large grids bridged, as fast as the others (rows written in C order and
copied, or a workspace of the thread that every matrix reuses; benchmarks/RESULTS.md, "The Newton band of a large
grid").
"""
from __future__ import annotations

import numpy as np

__all__ = ["band_storage", "pair_plan", "add_stencil_pair", "assemble_local_band", "newton_band"]


def band_storage(rows: int, ntot: int) -> np.ndarray:
    """A zeroed (rows × ntot) band in LAPACK's column order, to assemble a Newton matrix in."""
    return np.zeros((rows, ntot), order="F")


def pair_plan(sa, sb, nrows: int, last: int) -> tuple:
    """The terms of Σ_i w_i (D_a)_{i, i+oa} (D_b)_{i, i+ob} in node-band storage (B[2 + r − c, c] is entry (r, c)),
    unknown nodes 1..last only: (band row, its columns, the rows' slice, ca and cb on it: views) per pair of offsets.
    (The products ca·cb are not stored: on a grid of 10⁶ points, assembled once, storing them costs 0.14 s of fresh
    memory.)"""
    plan = []
    for oa, ca in sa.items():
        for ob, cb in sb.items():
            i0 = max(0, 1 - oa, 1 - ob)
            i1 = min(nrows - 1, last - oa, last - ob)
            if i1 >= i0:
                sl = slice(i0, i1 + 1)
                plan.append((2 + oa - ob, slice(i0 + ob, i1 + ob + 1), sl, ca[sl], cb[sl]))
    return tuple(plan)


def add_stencil_pair(B, plan, w):
    """B += the pair of stencils of ``plan`` (:func:`pair_plan`) weighted by w."""
    for row, cols, sl, ca, cb in plan:
        B[row, cols] += w[sl] * ca * cb


def assemble_local_band(d, fields, af, plan) -> np.ndarray:
    """H_B in node-band storage (``B[2 + r − c, c]`` is the entry of the nodes (r, c)): the local terms at the state's
    ``fields`` [u, u_x, u_xx] and the axial-force term D1ᵀ diag(λ g'') D1, O(N) and no sparse matrix products;
    ``plan(a, b)`` is the grid's :func:`pair_plan` of the stencils a and b (0, 1, 2: u, u_x, u_xx; "d": the slopes)."""
    hw = d.h * d.omega
    N = d.N
    B = np.zeros((5, N + 1))
    for (a, b), val in zip(d.k.local_hess_pairs, d.k.local_hess(*fields)):
        add_stencil_pair(B, plan(a, b), hw * val)
        if a != b:
            add_stencil_pair(B, plan(b, a), hw * val)
    add_stencil_pair(B, plan("d", "d"), af.lam * af.g2)
    return B


def newton_band(d, B, af, shift):
    """LAPACK band storage of the augmented Newton matrix: H_B (node-band ``B``) plus the shift and, with
    coupling, the blocks J, Jᵀ and −(h²SᵀMS)⁻¹.

    With coupling the unknowns are interleaved z_0, u_1, z_1, u_2, … (node k at 2k−1, z_j at 2j; then c and
    z_N for the free shift, c at 2N − 1, or at a free far end u_N at 2N − 1, z_N at 2N and c at 2N + 1):
    half-bandwidth 4. Without it, the u block alone (node k at k−1): 2. Returns (ab, kl, ku, perm, n_total)."""
    N, n = d.N, d.n_u
    coupled = d.k.has_coupling
    s = 2 if coupled else 1  # node k at position s·k − 1
    kl = ku = 2 * s
    # the last position: z_{N−1} (2N − 2), u_N (2N − 1) at a free end, z_N and c with the free shift
    ntot = (max(2 * N - 2, 2 * n - 1, *((2 * N, _shift_position(d)) if d.free_shift else ())) + 1) if coupled else n
    ab = band_storage(2 * kl + ku + 1, ntot)
    top = kl + ku
    for o in range(-2, 3):  # entry (c + o, c) of nodes -> ab[top + s·o, s·c − 1]
        ab[top + s * o, s - 1: s * n: s] = B[2 + o, 1: n + 1]
    if shift:
        ab[top, s - 1: s * n: s] += shift * d.h
    if coupled:
        _add_coupling_terms(ab, top, d, af, shift)
    perm = s * np.arange(1, n + 1) - 1
    if d.free_shift:
        perm = np.r_[perm, _shift_position(d)]
    return ab, kl, ku, perm, ntot


def _shift_position(d) -> int:
    """The position of the axial translation c in the interleaved band: after z_N (2N), or before it (2N − 1, where a
    free far end has u_N)."""
    return 2 * d.N + 1 if d.n_u == d.N else 2 * d.N - 1


def _add_coupling_terms(ab, top, d, af, shift):
    """The blocks J, Jᵀ and −(h²SᵀMS)⁻¹ (tridiagonal) of the nonlocal coupling, and the free shift's rows, into
    the interleaved band (entry (p, q) at ab[top + p − q, q])."""
    N, h = d.N, d.h
    nz = N + 1 if d.free_shift else N
    mm = af.m[:nz]
    if np.any(~(mm > 0)):
        raise NotImplementedError("the exact banded Newton system needs F_v'' > 0 at every node "
                                  "(the coupling must be convex in v); use method='lbfgs'")
    # J: z_j <- g'(d_j)(u_{j+1} - u_j)/h (u_j at 2j - 1, z_j at 2j), and its transpose
    n = d.n_u
    minus = -af.g1[1:N] / h  # u_j in row z_j, j = 1..N-1
    plus = af.g1[:n] / h  # u_{j+1} in row z_j, j = 0..n-1
    ab[top + 1, 1: 2 * N - 2: 2] += minus  # (z_j, u_j)
    ab[top - 1, 2: 2 * N - 1: 2] += minus  # (u_j, z_j)
    ab[top - 1, 1: 2 * n: 2] += plus  # (z_j, u_{j+1})
    ab[top + 1, 0: 2 * n - 1: 2] += plus  # (u_{j+1}, z_j)
    # -R = -(S^{-1} M^{-1} S^{-T})/h²: tridiagonal in the z_j (at 2j)
    inv = 1.0 / mm / h**2
    diag = inv.copy()
    diag[:-1] += inv[1:]
    ab[top, 0: 2 * nz - 1: 2] -= diag
    ab[top - 2, 2: 2 * nz - 1: 2] += inv[1:]
    ab[top + 2, 0: 2 * nz - 3: 2] += inv[1:]
    if d.free_shift:  # z_N at 2N, c next to it
        c = _shift_position(d)
        ab[top + c - 2 * N, 2 * N] += 1.0 / h  # (c, z_N)
        ab[top + 2 * N - c, c] += 1.0 / h  # (z_N, c)
        if shift:
            ab[top, c] += shift * h
