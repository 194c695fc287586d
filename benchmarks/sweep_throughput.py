"""Sweep throughput: serial vs 2 local processes vs a 2-worker Dask LocalCluster.

Two workloads: the variational solver (cheap points, a few ms: the executor's overhead shows) and the
full Newton numerics (expensive points, ~1 s: the parallel speed-up shows). Each executor is started
and warmed first (every worker solves one point, so its kernels are built from the derivation
cache), then the sweep is timed into a fresh directory; best of ``--repeats`` runs. Start-up is
reported separately. Prints a Markdown table; ``--write`` puts it into benchmarks/RESULTS.md under
"Sweep throughput" (that section only).

    .venv/bin/python benchmarks/sweep_throughput.py [--repeats 5] [--write]
"""
from __future__ import annotations

import os

# one BLAS thread per process, as the Makefile sets: a serial run then uses one core and two workers
# do not oversubscribe the machine's cores (set before numpy is imported)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import concurrent.futures as cf  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from mtlib.workflows import sweep  # noqa: E402
from mtlib.workflows.sweep import SweepSpec  # noqa: E402
from common import write_section  # noqa: E402

WORKLOADS = {
    # 8 chains of 12 warm-started points: enough independent chains to keep 2 workers busy
    "variational": dict(grid={"eps": [0.002, 0.003, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1],
                              "eta": [0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0]},
                        fixed={"phi": 2.5}, method="variational", warm_axis="eta", chunk_size=4),
    "newton": dict(grid={"eps": [0.01, 0.02, 0.05, 0.1], "eta": [1.0, 2.0, 4.0, 8.0]}, fixed={"phi": 2.5},
                   method="newton"),
}


def _warm(spec: SweepSpec, run_kwargs: dict, n_workers: int) -> None:
    """Every worker solves one point (kernels built, imports done) before the clock starts."""
    first = dict(spec.points()[0])
    phi0 = first.pop("phi")
    # a few points a worker: a scheduler may hand two tasks to one worker while the other is still busy
    warm_spec = SweepSpec(grid={"phi": [phi0 + 0.01 * k for k in range(3 * n_workers)]}, fixed=first,
                          method=spec.method, options=spec.options)
    with tempfile.TemporaryDirectory() as d:
        sweep.run(warm_spec, d, progress=False, **run_kwargs)


def _time_sweep(spec: SweepSpec, run_kwargs: dict, repeats: int) -> tuple[float, int]:
    walls = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            recs = sweep.run(spec, d, progress=False, **run_kwargs)
            walls.append(time.perf_counter() - t0)
            assert all(r["status"] == "ok" for r in recs), [r.get("error") for r in recs if r["status"] != "ok"]
    # the fastest run: on a shared machine, the one least disturbed by other work (as timeit does)
    return min(walls), len(recs)


def measure(name: str, repeats: int) -> list[dict]:
    spec = SweepSpec(**WORKLOADS[name])
    rows = []
    # serial: in this process
    t0 = time.perf_counter()
    _warm(spec, {"workers": 1}, 1)
    startup = time.perf_counter() - t0
    wall, n = _time_sweep(spec, {"workers": 1}, repeats)
    rows.append(dict(workload=name, executor="serial (in-process)", points=n, startup_s=startup, wall_s=wall))
    # 2 local processes
    t0 = time.perf_counter()
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        _warm(spec, {"executor": ex}, 2)
        startup = time.perf_counter() - t0
        wall, n = _time_sweep(spec, {"executor": ex}, repeats)
    rows.append(dict(workload=name, executor="2 processes", points=n, startup_s=startup, wall_s=wall))
    # 2-worker Dask LocalCluster (one thread each, separate processes)
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        _warm(spec, {"client": client}, 2)
        startup = time.perf_counter() - t0
        wall, n = _time_sweep(spec, {"client": client}, repeats)
    rows.append(dict(workload=name, executor="Dask LocalCluster, 2 workers", points=n, startup_s=startup, wall_s=wall))
    base = rows[0]["wall_s"]
    for r in rows:
        r["points_per_s"] = r["points"] / r["wall_s"]
        r["speedup"] = base / r["wall_s"]
    return rows


def markdown(rows: list[dict], repeats: int, load: tuple) -> str:
    lines = [
        "## Sweep throughput",
        "",
        "`benchmarks/sweep_throughput.py`: `mtlib.workflows.sweep.run` on one grid, records written to a fresh directory;",
        "each executor started and warmed first (start-up column: start + every worker solving one point),",
        f"then the sweep timed, best of {repeats} runs. Variational: 8 warm-started chains × 12 points",
        "(chunks of 4); Newton: 16 independent points (full discretised energy). "
        f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} CPUs, one BLAS thread a process;",
        f"1-minute load average before/after the run {load[0]:.1f}/{load[1]:.1f} (other work on the machine",
        "skews the ratios; with 2 CPUs, anything above ~0 takes a worker's core).",
        "",
        "| workload | executor | points | start-up (s) | sweep (s) | points/s | speed-up vs serial |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['workload']} | {r['executor']} | {r['points']} | {r['startup_s']:.2f} | {r['wall_s']:.2f} | "
                     f"{r['points_per_s']:.1f} | {r['speedup']:.2f} |")
    lines += [
        "",
        "How to read it: the ceiling on 2 CPUs is 2×. Processes fork from the driver, which has its kernels",
        "already, so they start in well under a second; Dask workers are fresh processes that import mtlib",
        "and load the kernels from the derivation cache (seconds), and each task costs a scheduler round trip",
        "(~ms), which is what the cheap variational points pay. Dask is for more machines, not for one.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--workloads", default="variational,newton")
    ap.add_argument("--write", action="store_true", help="update benchmarks/RESULTS.md")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    rows = [r for name in args.workloads.split(",") for r in measure(name, args.repeats)]
    text = markdown(rows, args.repeats, (load, os.getloadavg()[0]))
    print(text)
    if args.write:
        write_section(text)


if __name__ == "__main__":  # the guard matters: Dask and process pools re-import this file in workers
    main()
