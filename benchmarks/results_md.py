"""Write one "## ..." section of benchmarks/RESULTS.md, leaving every other section as it is.

Each benchmark script owns one section; ``text`` starts with its heading line.
"""
from __future__ import annotations

import re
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
