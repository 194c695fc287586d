"""What the benchmark scripts share: timing a solve, and writing their own section of RESULTS.md.

Each benchmark script owns one "## ..." section of benchmarks/RESULTS.md and leaves the others as
they are.
"""
from __future__ import annotations

import re
import statistics
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().with_name("RESULTS.md")


def write_section(text: str, path: Path = RESULTS) -> None:
    """Replace the section whose heading is the first line of ``text`` (or append it)."""
    heading = text.splitlines()[0]
    if not heading.startswith("## "):
        raise ValueError(f"a RESULTS.md section must start with its '## ' heading, not {heading!r}")
    old = path.read_text() if path.exists() else "# Benchmark results\n"
    pattern = re.compile(rf"^{re.escape(heading)}\n.*?(?=^## |\Z)", re.S | re.M)
    body = text.rstrip("\n") + "\n\n"
    new = pattern.sub(lambda _: body, old) if pattern.search(old) else old.rstrip("\n") + "\n\n" + body
    path.write_text(new.rstrip("\n") + "\n")


def report(lines, write: bool) -> None:
    """Print a section's lines; with ``write``, also put them into RESULTS.md (:func:`write_section`)."""
    text = "\n".join(lines)
    print(text)
    if write:
        write_section(text)


def timed(method, tol, repeat, **kw):
    """(Solution, median wall time of ``repeat`` calls of mtlib.solve)."""
    import mtlib

    times, r = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = mtlib.solve(method=method, tol=tol, **kw)
        times.append(time.perf_counter() - t0)
    return r, statistics.median(times)
