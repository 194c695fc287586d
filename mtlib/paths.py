"""Where notebooks and scripts put what they make (figures/, results/) and the derivation cache."""
from __future__ import annotations

import os
from pathlib import Path

#: the repository (mtlib is installed editable from it)
ROOT = Path(__file__).resolve().parents[1]


def output_dir(kind: str) -> Path:
    """``figures`` or ``results`` under $MTLIB_OUTPUT_DIR (default: the repository), created."""
    base = Path(os.environ.get("MTLIB_OUTPUT_DIR", ROOT))
    path = base / kind
    path.mkdir(parents=True, exist_ok=True)
    return path


def cache_dir() -> Path:
    """The on-disk cache of derivations: $MTLIB_CACHE_DIR or .mtlib-cache in the repository."""
    path = Path(os.environ.get("MTLIB_CACHE_DIR", ROOT / ".mtlib-cache"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_figure(fig, name: str) -> list[Path]:
    """Save a matplotlib figure as figures/<name>.png and .pdf; return the paths."""
    paths = [output_dir("figures") / f"{name}.{ext}" for ext in ("png", "pdf")]
    for p in paths:
        fig.savefig(p, dpi=150, bbox_inches="tight", metadata={"CreationDate": None} if p.suffix == ".pdf" else None)
    return paths


def save_table(rows: list[dict], name: str) -> Path:
    """Write a list of flat dicts as results/<name>.csv (the columns: the first row's keys); return the path."""
    from .io import write_csv

    path = output_dir("results") / f"{name}.csv"
    write_csv(rows, path, fieldnames=list(rows[0]) if rows else [])
    return path
