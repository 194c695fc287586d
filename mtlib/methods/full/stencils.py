"""The finite-difference stencils of the grid, as per-node tables, and their application by slices.

A stencil is {offset: coefficient per row}: (D U)_i = Σ_o coef[o][i] U_{i+o} over the node values U_0..U_N. The node
stencils give u, u_x and u_xx at the nodes (the ends' ghosts folded into the end rows), the midpoint stencil the slopes
between them; :func:`apply_stencil` and :func:`apply_stencil_transposed` apply them and their transposes without sparse
matrices, :func:`stencil_matrix` builds the sparse matrix of one (for inspection).

>>> P = padded_nodes(np.array([1.0, 2.0, 3.0]))  # U_0..U_4 = 0, 1, 2, 3, 0
>>> apply_stencil(midpoint_stencil(4, 1.0), P, 4).tolist()
[1.0, 1.0, 1.0, -3.0]
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sps

__all__ = ["node_stencils", "midpoint_stencil", "stencil_matrix", "padded_nodes", "apply_stencil",
           "apply_stencil_transposed"]


def node_stencils(N: int, h: float, clamped_end: bool = False, free_end: bool = False):
    """The local stencils (u, u_x, u_xx) at the nodes i = 0..N, each as {offset: coefficient per node}.

    (D_a U)_i = Σ_o coef[o][i] U_{i+o} over the node values U (U_0 = 0, and U_N = 0 unless the far end is free); the
    hinged ends' ghosts (odd reflection) are folded into the end rows; a clamped far end (``clamped_end``) has the even
    ghost U_{N+1} = U_{N−1} (u'(L) = 0), so u_xx(L) = 2U_{N−1}/h². A free far end (``free_end``) has the linear ghost
    U_{N+1} = 2U_N − U_{N−1}: no moment, u_xx(L) = 0 (the hinged row), and u'(L) = (U_N − U_{N−1})/h. Its shear
    condition is natural: the half weight of node N in the trapezoid rule makes it second order (docs/physics.md §7c).
    """
    one = np.ones(N + 1)
    inner = one.copy()
    inner[[0, -1]] = 0.0
    du = {0: one}
    dxx = {-1: inner / h**2, 0: -2 * inner / h**2, 1: inner / h**2}
    dx_m, dx_p = -inner / (2 * h), inner / (2 * h)
    dx_p[0] = 1 / h  # u'(0) = u_1/h   (ghost u_{-1} = -u_1)
    dx_m[-1] = -1 / h  # u'(L) = -u_{N-1}/h
    dx = {-1: dx_m, 1: dx_p}
    if clamped_end:
        dx_m[-1] = 0.0  # u'(L) = 0
        dxx[-1] = dxx[-1].copy()
        dxx[-1][-1] = 2 / h**2  # u_xx(L) = 2 u_{N-1}/h²
    if free_end:
        dx[0] = np.zeros(N + 1)
        dx[0][-1] = 1 / h  # u'(L) = (u_N − u_{N−1})/h
    return (du, dx, dxx)


def midpoint_stencil(N: int, h: float):
    """The slope (U_{j+1} − U_j)/h at the midpoints j = 0..N−1, as a stencil over rows j."""
    return {0: -np.ones(N + 1) / h, 1: np.ones(N + 1) / h}


def stencil_matrix(stencil, nrows: int, N: int):
    """The sparse (nrows × (N−1)) matrix of a stencil on the interior unknowns u_1..u_{N−1} (for inspection:
    the numerics apply the stencils directly, :func:`apply_stencil`)."""
    rows, cols, vals = [], [], []
    i = np.arange(nrows)
    for o, coef in stencil.items():
        node = i + o
        keep = (node >= 1) & (node <= N - 1) & (coef[:nrows] != 0)
        rows.append(i[keep])
        cols.append(node[keep] - 1)
        vals.append(coef[:nrows][keep])
    return sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nrows, N - 1))


def padded_nodes(ui) -> np.ndarray:
    """The node values U_0..U_N (U_0 = 0, U_N = 0 unless it is an unknown) of the unknowns u_1.., padded by zeros
    each side: P[i + 1] = U_i, so that a stencil's offsets −1..1 read P by slices."""
    P = np.zeros(ui.size + 4)
    P[2:-2] = ui
    return P


def apply_stencil(stencil, P, nrows: int) -> np.ndarray:
    """(D U)_i = Σ_o coef[o][i] U_{i+o} for the rows i = 0..nrows−1, from ``P`` of :func:`padded_nodes`
    (the offsets in ascending order, the order of a sparse row product)."""
    out = None
    for o in sorted(stencil):
        term = stencil[o][:nrows] * P[1 + o: 1 + o + nrows]
        out = term if out is None else out + term
    return out


def apply_stencil_transposed(stencil, w, last: int) -> np.ndarray:
    """(Dᵀ w)_k on the unknown nodes k = 1..last (N − 1, or N at a free far end), w given on the stencil's rows
    (row j feeds node j + o)."""
    nrows = w.size
    out = np.zeros(last)
    for o in sorted(stencil, reverse=True):
        lo, hi = max(1, o), min(last, nrows - 1 + o)  # the unknown nodes k whose row k − o exists
        if hi >= lo:
            out[lo - 1: hi] += stencil[o][lo - o: hi - o + 1] * w[lo - o: hi - o + 1]
    return out
