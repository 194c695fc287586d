"""``make reproduce``: execute every notebook in reading order; they write figures/ and results/."""
from __future__ import annotations

import fnmatch
import time

from .paths import ROOT, output_dir


def reproduce(pattern: str = "*") -> dict:
    """Execute notebooks/<pattern>.ipynb in place order (not saved back); return what was made."""
    import nbformat
    from nbclient import NotebookClient

    notebooks = sorted(p for p in (ROOT / "notebooks").glob("*.ipynb") if fnmatch.fnmatch(p.stem, pattern))
    for path in notebooks:
        t0 = time.perf_counter()
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=600, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()
        print(f"  {path.name}: {time.perf_counter() - t0:.1f} s", flush=True)
    return {"notebooks": [p.name for p in notebooks], "figures": str(output_dir("figures")),
            "results": str(output_dir("results"))}
