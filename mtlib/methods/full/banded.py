"""Band matrices of the Newton systems, in LAPACK's band storage: column order, as dgbtrf takes it without a copy.

>>> ab = band_storage(3, 5)
>>> ab[1] = 2.0
>>> ab.flags.f_contiguous, float(ab[1, 4])
(True, 2.0)

On 10⁶ points (a band of 13 rows of 2·10⁶ entries, 200 MB) three ways of building it were timed inside the whole
solve, in fresh processes (benchmarks/band_workspace.py, last at commit 846b974; both tables in RESULTS.md): rows
written straight into this storage, rows written in C order and copied into it, and both arrays kept as a workspace
of the thread that every matrix reused. When a solve put 12 matrices on its large grids the workspace took 2.9 s against
4.6 s, since fresh pages between two matrices cost the kernel page faults. Once the large grids were bridged and
predicted (6 matrices) it no longer paid: 2.95 s against 2.80 s for the other two on a warm solve, 3.04 against
2.65-2.70 s on a first one. The simplest way was kept.
"""
from __future__ import annotations

import numpy as np

__all__ = ["band_storage"]


def band_storage(rows: int, ntot: int) -> np.ndarray:
    """A zeroed (rows × ntot) band in LAPACK's column order, to assemble a Newton matrix in."""
    return np.zeros((rows, ntot), order="F")
