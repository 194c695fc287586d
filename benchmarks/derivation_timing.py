"""Wall time of the whole SymPy derivation, cold (empty cache) and warm (cache on disk).

Each run is a fresh interpreter, so the warm time includes reading the cache entries (JSON, srepr decoded)
but no in-memory memo.
Writes the "Derivation timing" section of benchmarks/RESULTS.md (replacing only that section).

    .venv/bin/python benchmarks/derivation_timing.py [--repeat 3]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from common import write_section

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"
SECTION = "## Derivation timing"

_CHILD = r"""
import json, time
t0 = time.perf_counter()
from mtlib import symbolic as S
from mtlib.symbolic import envelope as SE
t_import = time.perf_counter() - t0
t1 = time.perf_counter()
S.exact_energy(); S.exact_energy(geometric=True); S.energy_coefficients()
S.threshold_series(4); S.leading_order_minimum(); S.asymptotic_results()
S.first_order_corrections(); S.geometric_correction(); S.stiffening_identity()
SE.envelope_energy(); SE.envelope_euler_lagrange(); SE.envelope_without_curvature()
SE.envelope_energy_of_exponential()
t_derive = time.perf_counter() - t1
print(json.dumps({"import": t_import, "derive": t_derive}))
"""


def _run(cache_dir: str) -> dict:
    env = dict(os.environ, MTLIB_CACHE_DIR=cache_dir)
    env.pop("MTLIB_NO_CACHE", None)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(repeat: int) -> dict:
    cold, warm = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as d:
            cold.append(_run(d))
            warm.append(_run(d))
    med = lambda rs, k: statistics.median(r[k] for r in rs)  # noqa: E731
    return {"cold": {k: med(cold, k) for k in ("import", "derive")},
            "warm": {k: med(warm, k) for k in ("import", "derive")}, "repeat": repeat}


def record(res: dict) -> str:
    c, w = res["cold"], res["warm"]
    text = (
        f"{SECTION}\n\n"
        "Whole derivation (`benchmarks/derivation_timing.py`): exact ansatz energy (quartic and geometric), a2/a4,\n"
        "threshold series, leading-order minimum, `asymptotic_results()`, first-order corrections, geometric and\n"
        "stiffening results, envelope energy/equation/solution. Fresh interpreter per run; median of "
        f"{res['repeat']} runs;\n{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"{os.cpu_count()} CPUs.\n\n"
        "| cache | import mtlib.symbolic (s) | derivation (s) | total (s) | target |\n"
        "|---|---|---|---|---|\n"
        f"| cold (empty) | {c['import']:.2f} | {c['derive']:.2f} | {c['import'] + c['derive']:.2f} | < 10 s |\n"
        f"| warm (on disk) | {w['import']:.2f} | {w['derive']:.3f} | {w['import'] + w['derive']:.2f} | < 0.5 s |\n"
    )
    write_section(text)
    return text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if args.repeat < 1:
        raise SystemExit("--repeat must be >= 1")
    print(record(measure(args.repeat)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
