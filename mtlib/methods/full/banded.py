"""Band matrices of the Newton systems: assembled row by row, handed to LAPACK in its column order, and on large grids
kept in one workspace of the thread.

>>> ab = band_storage(3, 5)
>>> ab[1] = 2.0
>>> f = lapack_order(ab)
>>> f.flags.f_contiguous, float(f[1, 4])
(True, 2.0)
"""
from __future__ import annotations

import threading

import numpy as np

__all__ = ["WORKSPACE_MIN", "band_storage", "lapack_order", "workspace_generation", "release_workspace"]


#: from this many columns on, the Newton matrix's band storage is a workspace of the thread (:func:`band_storage`,
#: :func:`lapack_order`), reused by every step of every grid. On 10⁶ points (a 200 MB band) the 12 Newton matrices of a
#: warm solve took 0.67 s to assemble in it against 1.96 s in fresh arrays, and the solve 2.9 s against 4.6 s (medians
#: of 3, benchmarks/band_workspace.py): between two matrices the solve frees and allocates many other large arrays,
#: and fresh pages then cost the kernel page faults. A first solve pays for touching the workspace (4.2 s against
#: 3.9). One workspace per grid doubled the peak memory. It is kept until :func:`release_workspace` (416 MB after a
#: solve on 10⁶ points)
WORKSPACE_MIN = 200_000
_WORKSPACE = threading.local()


def _workspace_array(name: str, shape, order: str) -> np.ndarray:
    """The thread's workspace array ``name`` as an array of ``shape``: a view of one buffer, grown to the largest size
    asked for (a smaller grid reuses it)."""
    size = shape[0] * shape[1]
    buf = getattr(_WORKSPACE, name, None)
    if buf is None or buf.size < size:
        buf = np.empty(size)
        setattr(_WORKSPACE, name, buf)
    return buf[:size].reshape(shape, order=order)


def band_storage(rows: int, ntot: int) -> np.ndarray:
    """A zeroed (rows × ntot) C-order array to assemble a band matrix in, row by row: contiguous writes (in LAPACK's
    column order each row's write touches a new cache line per entry: at 10⁶ points 0.18 s against 0.05 for one
    matrix alone; inside a solve with fresh arrays both ways took the same, benchmarks/band_workspace.py). On a large
    grid it is the thread's workspace (``WORKSPACE_MIN``)."""
    if ntot < WORKSPACE_MIN:
        return np.zeros((rows, ntot))
    buf = _workspace_array("assembly", (rows, ntot), "C")
    buf.fill(0.0)
    return buf


def lapack_order(ab) -> np.ndarray:
    """``ab`` in LAPACK's (column) order, as dgbtrf takes it without a copy of its own (2x slower); on a large grid in
    the thread's workspace, where its LU factors then live (``Discretisation.factor``)."""
    if ab.shape[1] < WORKSPACE_MIN:
        return np.asfortranarray(ab)
    out = _workspace_array("lapack", ab.shape, "F")
    out[...] = ab
    _WORKSPACE.generation = getattr(_WORKSPACE, "generation", 0) + 1
    return out


def workspace_generation() -> int:
    """The count of Newton matrices put into the thread's LAPACK workspace (a solve of an older one raises)."""
    return getattr(_WORKSPACE, "generation", 0)


def release_workspace() -> None:
    """Free the thread's workspace (the next large grid allocates it again)."""
    for name in ("assembly", "lapack"):
        if hasattr(_WORKSPACE, name):
            delattr(_WORKSPACE, name)
