"""What a scene costs, side by side in one run (issue 17: "model only what a scene needs").

1. Each scene against the paper's (a semi-infinite, inextensible rod in a uniform medium) at the same load and tol:
   a compressible rod (the microtubule's stretch modulus 1435, and 1e8), the cortex profile, a clamped rod of
   L = 60. Median of 5 alternated pairs (paper, scene, paper, ...); the ratio, the grid and the error estimates.
2. The compressible rod's far end: the straight tail's spring P(L) = sqrt(mu eps) v(L) (the default) against
   rods held at L (``problem="clamped_end"``, v(L) = 0) of growing length, for the microtubule (eps = 0.01,
   l_c = sqrt(mu/eps) = 379): the energy's change and the time. A held end must be many l_c away to stand for
   the semi-infinite rod; the spring needs only the buckled zone.

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/scenes.py [--write]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import mtlib  # noqa: E402

from common import write_section  # noqa: E402

MU_MT = 1435.4  # a solid rod of radius 10 nm, E = 1 GPa, in a 1 kPa medium (mtlib.units)
TOL = 1e-6
SCENES = [("compressible, mu = 1435", dict(stretch_modulus=MU_MT)),
          ("compressible, mu = 1e8", dict(stretch_modulus=1e8)),
          ("cortex eta(x) = 1 + 9 exp(-x/5)", dict(profile={"eta": "1 + 9*exp(-x/5)"})),
          ("clamped rod, L = 60", dict(length=60.0, far_end="clamped"))]
CASES = [("Fig 1", dict(phi=2.5, eps=0.1, eta=1.0)), ("eps = 0.01", dict(phi=2.5, eps=0.01, eta=1.0))]


def _timed(kw):
    t0 = time.perf_counter()
    s = mtlib.solve(tol=TOL, **kw)
    return time.perf_counter() - t0, s


def scene_costs(repeat: int):
    rows = []
    for case, base in CASES:
        for name, extra in SCENES:
            t_paper, t_scene = [], []
            for _ in range(repeat):
                t, paper = _timed(base)
                t_paper.append(t)
                t, scene = _timed(dict(base, **extra))
                t_scene.append(t)
            tp, ts = statistics.median(t_paper), statistics.median(t_scene)
            rows.append(dict(case=case, scene=name, paper_s=tp, scene_s=ts, ratio=ts / tp, paper_points=paper.grid_points,
                             scene_points=scene.grid_points, est_amp=scene.error_estimate["amplitude"] / scene.amplitude,
                             converged=scene.converged))
            print(f"{case:>10} | {name:<32} | paper {tp:.3f} s, scene {ts:.3f} s, {ts / tp:.2f}x | "
                  f"{paper.grid_points} / {scene.grid_points} points", flush=True)
    return rows


def far_end(repeat: int):
    base = dict(phi=2.5, eps=0.01, eta=1.0, stretch_modulus=MU_MT)
    runs = [("spring (default)", {})] + [(f"held at L = {L:g}", dict(far_end="clamped", length=L))
                                        for L in (451.0, 1000.0, 2000.0, 4000.0)]
    rows, ref = [], None
    for name, extra in runs:
        ts, s = [], None
        for _ in range(repeat):
            t, s = _timed(dict(base, **extra))
            ts.append(t)
        ref = s if ref is None else ref
        rows.append(dict(far_end=name, length=s.domain_length, points=s.grid_points, time_s=statistics.median(ts),
                         energy=s.energy, change=abs(s.energy - ref.energy) / abs(ref.energy),
                         est=s.error_estimate["energy"] / abs(s.energy)))
        print(f"{name:<20} L = {s.domain_length:7.1f}  {s.grid_points:7d} points  {statistics.median(ts):.3f} s  "
              f"E = {s.energy:.9f}  |dE|/|E| = {rows[-1]['change']:.1e}", flush=True)
    return rows


def _tables(costs, ends, wall):
    lines = [f"`benchmarks/scenes.py` (tol {TOL:g}; medians of alternated runs; one BLAS thread; the run took "
             f"{wall:.0f} s). Each scene against the paper's at the same load: what it pays for what it asks.", "",
             "| case | scene | paper (s) | scene (s) | scene / paper | points (paper / scene) | est. max\\|u\\| (rel.) |",
             "|---|---|---|---|---|---|---|"]
    for r in costs:
        lines.append(f"| {r['case']} | {r['scene']} | {r['paper_s']:.3f} | {r['scene_s']:.3f} | {r['ratio']:.2f}x | "
                     f"{r['paper_points']} / {r['scene_points']} | {r['est_amp']:.1e} |")
    lines += ["", "The compressible microtubule (ε = 0.01, μ = 1435, ℓ_c = 379): the straight tail's spring at the far "
              "end against rods held there (v(L) = 0), and how much their energy differs from the spring's.", "",
              "| far end | L | points | time (s) | energy | \\|ΔE\\|/\\|E\\| vs the spring | est. (rel.) |",
              "|---|---|---|---|---|---|---|"]
    for r in ends:
        lines.append(f"| {r['far_end']} | {r['length']:.0f} | {r['points']} | {r['time_s']:.3f} | {r['energy']:.9f} | "
                     f"{r['change']:.1e} | {r['est']:.0e} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    t0 = time.perf_counter()
    costs = scene_costs(args.repeat)
    ends = far_end(max(1, args.repeat // 2))
    text = _tables(costs, ends, time.perf_counter() - t0)
    print(text)
    if args.write:
        write_section("## Scenes: what each costs\n\n" + text)


if __name__ == "__main__":
    main()
