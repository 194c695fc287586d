"""``make reproduce``: execute every notebook in reading order; they write figures/ and results/.

With ``save=True`` (``mtlib reproduce --save``, ``make notebooks``) the executed notebooks are written
back with their new outputs — what nbval then compares against — without the per-cell execution
timestamps, so that a re-run changes only outputs that really changed. Kernels run over IPC sockets, not TCP.
"""
from __future__ import annotations

import contextlib
import fnmatch
import os
import re
import tempfile
import time

from ..paths import ROOT, output_dir


@contextlib.contextmanager
def _ipc_kernel():
    """A kernel manager talking to its kernel over local IPC sockets (files in a private temporary directory),
    not TCP: nothing listens on a network port, and the kernel has no reason to warn about unencrypted TCP."""
    from jupyter_client.manager import KernelManager

    with tempfile.TemporaryDirectory(prefix="mtlib-kernel-") as tmp:
        km = KernelManager(kernel_name="python3", transport="ipc", ip=os.path.join(tmp, "kernel"))
        try:
            yield km
        finally:
            if km.has_kernel:
                km.shutdown_kernel(now=True)


def reproduce(pattern: str = "*", save: bool = False) -> dict:
    """Execute notebooks/<pattern>.ipynb in name order; return what was made (and the run times)."""
    import nbformat
    from nbclient import NotebookClient

    notebooks = sorted(p for p in (ROOT / "notebooks").glob("*.ipynb") if fnmatch.fnmatch(p.stem, pattern))
    if not notebooks:
        raise ValueError(f"no notebook matches {pattern!r} in {ROOT / 'notebooks'}")
    times = {}
    for path in notebooks:
        t0 = time.perf_counter()
        nb = nbformat.read(path, as_version=4)
        from nbclient.exceptions import CellExecutionError

        with _ipc_kernel() as km:
            # coalesce_streams: one stream output per name and cell, however the kernel's messages were timed
            try:
                NotebookClient(nb, timeout=600, kernel_name="python3", km=km, coalesce_streams=True,
                               resources={"metadata": {"path": str(path.parent)}}).execute()
            except CellExecutionError as exc:  # the notebook's own failure (an assert, an error): say which, and what
                lines = [line for line in re.sub(r"\x1b\[[0-9;]*m", "", str(exc)).splitlines() if line.strip()]
                raise ValueError(f"notebook {path.name} failed in a cell: {lines[-1] if lines else 'no message'} "
                                 "(run it in JupyterLab, `make lab`, to see the cell)") from None
        times[path.name] = time.perf_counter() - t0
        if save:
            for cell in nb.cells:
                cell.metadata.pop("execution", None)
            nbformat.write(nb, path)
        print(f"  {path.name}: {times[path.name]:.1f} s", flush=True)
    return {"notebooks": [p.name for p in notebooks], "times": times, "figures": str(output_dir("figures")),
            "results": str(output_dir("results"))}
