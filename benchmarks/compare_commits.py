"""Time mtlib.solve on two commits of this repository, alternated, and check they give the same numbers.

Run:  .venv/bin/python benchmarks/compare_commits.py OLD [NEW] [--write]
(NEW defaults to the working tree.) Each commit is checked out into a temporary git worktree; every case
runs in a fresh subprocess per commit (one warm-up solve, then the best of 3), the commits alternating
in order from one repetition to the next so that machine noise hits both. Prints the medians over the
repetitions, new/old, and whether energy and max|u| agree bit for bit. A refactoring should show ratios
near 1 and identical numbers.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from common import write_section

ROOT = Path(__file__).resolve().parents[1]
CASES = [("newton", 2.5, 0.1, 1e-3), ("newton", 2.5, 0.01, 1e-4), ("newton", 2.01, 0.1, 1e-3),
         ("envelope", 2.5, 0.01, 1e-4), ("variational", 2.5, 0.01, 1e-4)]
CHILD = r'''
import sys, time, json, mtlib
m, phi, eps, tol = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
mtlib.solve(phi=phi, eps=eps, eta=1.0, method=m, tol=tol)
ts = []
for _ in range(3):
    t = time.perf_counter(); s = mtlib.solve(phi=phi, eps=eps, eta=1.0, method=m, tol=tol); ts.append(time.perf_counter() - t)
print(json.dumps([min(ts), s.energy, s.amplitude]))
'''


def _run(tree: str, case) -> tuple:
    env = dict(os.environ, PYTHONPATH=tree, OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", CHILD, *map(str, case)], capture_output=True, text=True, env=env,
                         cwd=tree, check=True)
    return tuple(json.loads(out.stdout.strip().splitlines()[-1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default=None)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="write the table into benchmarks/RESULTS.md")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        for label, commit in (("old", args.old), ("new", args.new)):
            if commit is None:
                trees[label] = str(ROOT)
                continue
            trees[label] = f"{tmp}/{label}"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", trees[label], commit], check=True)
        try:
            res = {k: {c: [] for c in CASES} for k in trees}
            for rep in range(args.repeat):
                order = list(trees) if rep % 2 == 0 else list(reversed(list(trees)))
                for case in CASES:
                    for label in order:
                        res[label][case].append(_run(trees[label], case))
        finally:
            for label, commit in (("old", args.old), ("new", args.new)):
                if commit is not None:
                    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", trees[label]], check=False)
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True).stdout.strip()
    lines = [f"## Two commits side by side ({args.old} → {args.new or head + ' + working tree'})", "",
             f"`benchmarks/compare_commits.py`: best of 3 solves per process, median over {args.repeat} alternated "
             "repetitions, one BLAS thread.", "",
             "| method | φ | ε | tol | old (ms) | new (ms) | new/old | same energy and max\\|u\\| |",
             "|---|---|---|---|---|---|---|---|"]
    for case in CASES:
        to = statistics.median(r[0] for r in res["old"][case])
        tn = statistics.median(r[0] for r in res["new"][case])
        same = res["old"][case][0][1:] == res["new"][case][0][1:]
        lines.append(f"| {case[0]} | {case[1]} | {case[2]} | {case[3]:g} | {to * 1e3:.1f} | {tn * 1e3:.1f} | "
                     f"{tn / to:.2f} | {'yes' if same else 'no'} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.write:
        write_section(text)


if __name__ == "__main__":
    main()
