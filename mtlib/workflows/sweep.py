"""Parameter sweeps: a grid of points, any method, resumable on disk, parallel on any executor.

A sweep is a :class:`SweepSpec`: axes (``grid``, their Cartesian product), ``fixed`` parameters
common to every point, a ``method`` and solver ``options``. :func:`run` solves every point that is
not on disk yet and writes one JSON record per point into the output directory, each atomically
(temporary file + ``os.replace``), as soon as it is known. A sweep that is killed therefore keeps
every finished point, and running it again computes only the rest.

Records are keyed by a hash of the point's full parameters (method, options included), not by
position, so a directory can be shared by sweeps that overlap and a changed grid reuses what matches.

**Warm starts.** Along ``warm_axis`` the points form chains (all other axes fixed); each point
starts from its predecessor's solution where the method supports it (the variational solver takes
``guess=(Λ, q)``; about 2× faster per point). A chain runs in order, in chunks of ``chunk_size``
points, so a resumed chain picks up from the last point on disk with exactly the guess the
uninterrupted run would have used: the results are bit-for-bit the same.

**Parallelism.** Chains (or single points, without warm starts) go to an executor with the
``concurrent.futures`` interface: in-process for ``workers=1``, a ``ProcessPoolExecutor`` for
``workers > 1``, or a ``dask.distributed.Client`` (``client=``, or ``scheduler=`` an address).
Lambdified kernels do not pickle, so workers receive plain parameter dicts and call
:func:`mtlib.solve` themselves; their kernels come from the on-disk derivation cache. On a real
cluster every worker needs mtlib installed and, to skip the one-off derivation (~7 s), the cache
(``MTLIB_CACHE_DIR``) on a shared path. Results come back to the driver, which alone writes the
records, so the workers need no shared filesystem for them. On one machine local processes are the
faster choice (they fork with the driver's kernels and cost no scheduler round trip per task; about
2× on 2 CPUs, benchmarks/RESULTS.md); a Dask cluster pays off when one machine is not enough.

>>> import tempfile
>>> spec = SweepSpec(grid={"eta": [1.0, 2.0, 4.0]}, fixed={"phi": 2.5, "eps": 0.01},
...                  method="variational", warm_axis="eta")
>>> with tempfile.TemporaryDirectory() as out:
...     records = run(spec, out, progress=False)
...     again = run(spec, out, progress=False)          # everything is on disk: nothing is solved
>>> [r["status"] for r in records], [r["resumed"] for r in again]
(['ok', 'ok', 'ok'], [True, True, True])
>>> [round(r["result"]["info"]["Lambda"], 2) for r in records]
[31.72, 44.14, 61.91]
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

#: the parameters of mtlib.solve a sweep point may set (everything else is a solver option)
POINT_PARAMETERS = ("phi", "eps", "eta", "medium", "us", "geometric", "tol")

def _warm_start(method: str):
    """function(previous record) -> extra keyword arguments for the next point of a chain, or None (the
    method's own ``warm_start`` from the registry)."""
    from ..methods import registry

    warm = registry.get(method).warm_start
    return None if warm is None else (lambda rec: warm(rec["result"]["info"]))

RECORD_VERSION = 1


def _is_buckled(rec) -> bool:
    return bool(rec) and rec.get("status") == "ok" and rec["result"].get("info", {}).get("state") == "buckled"


@dataclass
class SweepSpec:
    """What to sweep: ``grid`` axis -> values (Cartesian product, first axis slowest), ``fixed``
    parameters for every point, ``method``, solver ``options`` (e.g. ``points_per_wavelength``),
    ``warm_axis`` (an axis of ``grid`` or None) and ``chunk_size`` (points of a chain per task).

    >>> SweepSpec(grid={"eta": [1, 2]}, fixed={"phi": 2.5, "eps": 0.01}).points()
    [{'phi': 2.5, 'eps': 0.01, 'eta': 1.0}, {'phi': 2.5, 'eps': 0.01, 'eta': 2.0}]
    >>> SweepSpec(grid={"eta": [1, 2]}, fixed={"phi": 2.5, "epsilon": 0.01})
    Traceback (most recent call last):
    ...
    ValueError: sweep parameter 'epsilon' is unknown; allowed: ['eps', 'eta', 'geometric', 'medium', 'phi', 'tol', 'us']
    """

    grid: dict
    fixed: dict = field(default_factory=dict)
    method: str | None = None
    options: dict = field(default_factory=dict)
    warm_axis: str | None = None
    chunk_size: int = 4
    name: str = "sweep"

    def __post_init__(self):
        from ..methods import registry

        if self.method is None:  # the cheapest interactive method: a sweep of thousands of points stays quick
            self.method = next(m.name for m in registry.methods() if m.interactive)
        if not isinstance(self.grid, dict) or not self.grid:
            raise ValueError(f"sweep grid={self.grid!r} must be a non-empty mapping axis -> values")
        self.grid = {k: _axis_values(k, v) for k, v in self.grid.items()}
        if not isinstance(self.fixed, dict):
            raise ValueError(f"sweep fixed={self.fixed!r} must be a mapping parameter -> value")
        for key in list(self.grid) + list(self.fixed):
            if key not in POINT_PARAMETERS:
                raise ValueError(f"sweep parameter {key!r} is unknown; allowed: {sorted(POINT_PARAMETERS)}")
        both = set(self.grid) & set(self.fixed)
        if both:
            raise ValueError(f"sweep parameters {sorted(both)} are both on the grid and fixed; give each once")
        if not isinstance(self.method, str) or self.method not in registry.names():
            raise ValueError(f"sweep method={self.method!r} is unknown; allowed: {registry.names()}")
        if not isinstance(self.options, dict):
            raise ValueError(f"sweep options={self.options!r} must be a mapping")
        if self.warm_axis is not None and self.warm_axis not in self.grid:
            raise ValueError(f"sweep warm_axis={self.warm_axis!r} is not an axis of the grid; allowed: "
                             f"{sorted(self.grid)} or null")
        if not (isinstance(self.chunk_size, int) and self.chunk_size >= 1):
            raise ValueError(f"sweep chunk_size={self.chunk_size!r} is out of range; allowed: an integer >= 1")

    def points(self) -> list[dict]:
        """Every point's parameters (fixed ones first), in grid order."""
        axes = list(self.grid)
        return [dict(self.fixed, **dict(zip(axes, combo))) for combo in itertools.product(*self.grid.values())]

    def chains(self) -> list[list[int]]:
        """Indices of the points grouped into warm-start chains, each ordered along ``warm_axis``.

        Without warm starts (or for a method that has none) every point is its own chain.
        """
        pts = self.points()
        if self.warm_axis is None or _warm_start(self.method) is None:
            return [[i] for i in range(len(pts))]
        others = [a for a in self.grid if a != self.warm_axis]
        groups: dict = {}
        for i, p in enumerate(pts):
            groups.setdefault(tuple(p[a] for a in others), []).append(i)
        return list(groups.values())

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "SweepSpec":
        """From the JSON spec format: like the fields, axis values as lists or
        ``{"linspace": [a, b, n]}`` / ``{"geomspace": [a, b, n]}``."""
        if not isinstance(data, dict):
            raise ValueError(f"a sweep spec must be a JSON object, got {type(data).__name__}")
        known = {"grid", "fixed", "method", "options", "warm_axis", "chunk_size", "name", "workers"}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"sweep spec keys {sorted(unknown)} are unknown; allowed: {sorted(known)}")
        if "grid" not in data:
            raise ValueError("sweep spec needs 'grid': {axis: [values] | {'linspace'|'geomspace': [a, b, n]}}")
        return cls(**{k: v for k, v in data.items() if k != "workers"})


def _axis_values(name, values) -> list:
    """An axis as a list of plain values (numbers as floats)."""
    import numpy as np

    if isinstance(values, dict):
        if len(values) != 1 or next(iter(values)) not in ("linspace", "geomspace"):
            raise ValueError(f"sweep axis {name}={values!r}: give a list or {{'linspace'|'geomspace': [a, b, n]}}")
        kind, args = next(iter(values.items()))
        try:
            a, b, n = args
            values = list(getattr(np, kind)(float(a), float(b), int(n)))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"sweep axis {name}={values!r}: [a, b, n] with numbers a, b and an integer n ({exc})") from None
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ValueError(f"sweep axis {name}={values!r} must be a list of values")
    values = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in values]
    if not values:
        raise ValueError(f"sweep axis {name} has no values")
    return values


def point_key(method: str, params: dict, options: dict) -> str:
    """A stable name for one point: hash of method, parameters and options (order-free).

    >>> point_key("variational", {"phi": 2.5, "eps": 0.01}, {}) == point_key("variational", {"eps": 0.01, "phi": 2.5}, {})
    True
    """
    blob = json.dumps({"method": method, "params": params, "options": options}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


# --- on disk -----------------------------------------------------------------------------------

def write_record(out: Path, record: dict) -> Path:
    """Write ``record`` as out/<key>.json atomically: a reader sees the old file or the new one, never half."""
    out = Path(out)
    path = out / f"{record['key']}.json"
    fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{record['key']}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(record, fh)
            fh.flush()
            os.fsync(fh.fileno())  # the data is on disk before the rename makes it visible
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load_records(out) -> dict:
    """key -> record for every complete record in ``out`` (temporary files and unreadable ones are ignored)."""
    out = Path(out)
    records = {}
    if not out.is_dir():
        return records
    for path in out.glob("*.json"):
        if path.name == "spec.json":
            continue
        try:
            with open(path) as fh:
                rec = json.load(fh)
        except (OSError, json.JSONDecodeError):
            continue  # cannot happen with atomic writes, but a hand-edited file must not stop a sweep
        if isinstance(rec, dict) and rec.get("version") == RECORD_VERSION and "key" in rec:
            records[rec["key"]] = rec
    return records


# --- in a worker -------------------------------------------------------------------------------

def solve_chain(method: str, points: list, options: dict, seed: dict | None = None) -> list[dict]:
    """Solve ``points`` in order (each a dict with ``key`` and ``params``), warm-starting each from
    the previous one's record (the first from ``seed``, a record, when given). Returns the records.

    Runs in the worker: it receives only plain data and imports mtlib there.
    """
    from ..methods import registry

    warm = _warm_start(method)
    prev = seed
    records = []
    for pt in points:
        kwargs = dict(pt["params"], **options)
        if warm is not None and _is_buckled(prev):
            kwargs.update(warm(prev))
        t0 = time.perf_counter()
        rec = {"version": RECORD_VERSION, "key": pt["key"], "index": pt["index"], "method": method,
               "params": pt["params"], "options": options, "warm_start": "guess" in kwargs}
        try:
            sol = registry.solve(method=method, **kwargs)
            rec.update(status="ok", result=sol.summary())
        except Exception as exc:  # a point that cannot be solved is a result too (kept, not retried)
            rec.update(status="error", error=f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")
        rec["wall_time_s"] = time.perf_counter() - t0
        records.append(rec)
        prev = rec
    return records


class _InlineExecutor(cf.Executor):
    """Runs each task at submit time, in this process (workers=1: no pickling, no start-up)."""

    def submit(self, fn, *args, **kwargs):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 — hand it to the caller through the future
            fut.set_exception(exc)
        return fut


def _make_executor(workers, client, scheduler):
    """(executor, owned): an executor and whether run() must shut it down."""
    if client is not None or scheduler is not None:
        if client is not None and scheduler is not None:
            raise ValueError("give either client or scheduler, not both")
        if client is None:
            from dask.distributed import Client

            client = Client(scheduler)
            return client.get_executor(), client
        return client.get_executor(), None
    if workers is None or workers == 1:
        return _InlineExecutor(), None
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"parameter workers={workers!r} is out of range; allowed: an integer >= 1")
    ex = cf.ProcessPoolExecutor(max_workers=workers)
    return ex, ex


# --- the driver --------------------------------------------------------------------------------

def run(spec: SweepSpec, out, *, workers: int | None = 1, executor=None, client=None, scheduler=None,
        progress: bool = True, retry_errors: bool = False) -> list[dict]:
    """Solve every point of ``spec`` not yet in ``out``; return all records in grid order.

    Parameters
    ----------
    spec, out : SweepSpec or dict, path
        What to sweep; the directory of per-point records (atomic JSON files: a sweep resumes).
    workers, executor, client, scheduler
        Local processes (1: in this process); or any ``concurrent.futures.Executor`` (used as given, not
        shut down), a ``dask.distributed.Client`` or a scheduler's address.
    progress, retry_errors : bool
        A tqdm bar on stderr; solve again the points that failed before.

    Returns
    -------
    list of dict
        Every point's record (``status`` "ok" with ``summary()``, or "error"; ``resumed`` when read from disk).
    """
    if not isinstance(spec, SweepSpec):
        spec = SweepSpec.from_dict(spec)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = spec.points()
    keyed = [{"index": i, "params": p, "key": point_key(spec.method, p, spec.options)} for i, p in enumerate(points)]
    _write_spec(out, spec)
    results = _resumed(out, keyed, retry_errors)

    # each chain: its missing points in order, seeded by the record just before the first of them
    tasks = []
    for chain in spec.chains():
        todo = [i for i in chain if i not in results]
        if not todo:
            continue
        pos = chain.index(todo[0])
        seed = results.get(chain[pos - 1]) if pos > 0 else None
        tasks.append({"todo": [keyed[i] for i in todo], "seed": seed})

    owned = None
    if executor is None:  # before the progress bar: worker processes fork before its monitor thread starts
        executor, owned = _make_executor(workers, client, scheduler)
    bar = _progress_bar(len(points), len(results), progress, spec.name)
    inflight = {}

    def submit(task):
        chunk, task["todo"] = task["todo"][:spec.chunk_size], task["todo"][spec.chunk_size:]
        fut = executor.submit(solve_chain, spec.method, chunk, spec.options, task["seed"])
        inflight[fut] = task

    try:
        for task in tasks:
            submit(task)
        while inflight:
            finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                task = inflight.pop(fut)
                for rec in fut.result():
                    write_record(out, rec)
                    results[rec["index"]] = dict(rec, resumed=False)
                    bar.update(1)
                if task["todo"]:  # the chain goes on from the record just written
                    task["seed"] = rec
                    submit(task)
    except BaseException:
        for fut in inflight:
            fut.cancel()
        raise
    finally:
        bar.close()
        if owned is not None:
            if isinstance(owned, cf.Executor):
                owned.shutdown(wait=True, cancel_futures=True)
            else:
                owned.close()
    return [results[i] for i in range(len(points))]


def _resumed(out, keyed, retry_errors) -> dict:
    """index -> record for the points already in ``out`` (marked ``resumed``; failed ones dropped with
    ``retry_errors``)."""
    done = load_records(out)
    if retry_errors:
        done = {k: r for k, r in done.items() if r.get("status") == "ok"}
    return {pt["index"]: dict(done[pt["key"]], resumed=True) for pt in keyed if pt["key"] in done}


def _progress_bar(total, initial, enabled, name):
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is pinned in environment.txt; a bare install still runs, silently
        enabled = False
    if not enabled:
        class _Null:
            def update(self, n=1):
                pass

            def close(self):
                pass
        return _Null()
    return tqdm(total=total, initial=initial, desc=name, unit="pt", file=sys.stderr, dynamic_ncols=True)


def _write_spec(out: Path, spec: SweepSpec) -> None:
    """spec.json beside the records: what was asked for (atomic, like the records)."""
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".spec.", suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(spec.to_dict(), fh, indent=1)
    os.replace(tmp, out / "spec.json")


# --- tables and the command line ---------------------------------------------------------------

#: the result fields a sweep table holds for each point
TABLE_FIELDS = ("amplitude", "envelope_prefactor", "decay_length", "wavenumber", "energy", "converged", "wall_time_s")


def table(records: list[dict], fields=TABLE_FIELDS) -> list[dict]:
    """Flat rows (parameters, status, result fields) for :func:`mtlib.paths.save_table`."""
    rows = []
    for rec in records:
        row = dict(rec["params"], method=rec["method"], status=rec["status"])
        res = rec.get("result") or {}
        for f in fields:
            row[f] = res.get(f, math.nan)
        if rec["status"] != "ok":
            row["error"] = rec.get("error", "")
        rows.append(row)
    return rows


def parse_override(text: str) -> tuple[str, object]:
    """``KEY=JSON`` (a spec key, or ``fixed.NAME`` / ``grid.NAME`` / ``options.NAME``) -> (key, value).

    >>> parse_override("fixed.phi=3.0"), parse_override("method=asymptotic")
    (('fixed.phi', 3.0), ('method', 'asymptotic'))
    """
    if "=" not in text:
        raise ValueError(f"override {text!r} must look like KEY=VALUE, e.g. fixed.phi=3.0 or method=asymptotic")
    key, raw = text.split("=", 1)
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw  # a bare word, e.g. method=asymptotic
    return key.strip(), value


def run_spec(path, *, out=None, workers=None, scheduler=None, progress=True, overrides=()) -> dict:
    """Run the JSON spec file ``path`` (the ``mtlib sweep`` command) and write results.csv beside the records.

    Parameters
    ----------
    path : path
        The spec: ``{"grid": {axis: values}, "fixed": {...}, "method": ..., "options": {...}, ...}``.
    out : path, optional
        The records' directory (default ``results/sweeps/<spec name>``).
    workers, scheduler, progress
        As for :func:`run`.
    overrides : sequence of str
        ``KEY=JSON`` entries replacing entries of the spec (``mtlib sweep --set``).

    Returns
    -------
    dict
        A JSON-ready summary: name, points, computed, resumed, errors (counts), out and table (paths),
        wall_time_s.
    """
    from ..paths import output_dir

    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"sweep spec {str(path)!r} cannot be read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"sweep spec {str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"sweep spec {str(path)!r} must be a JSON object")
    data.setdefault("name", path.stem)
    for text in overrides:
        key, value = parse_override(text)
        section, _, sub = key.partition(".")
        if sub:
            data.setdefault(section, {})
            if not isinstance(data[section], dict):
                raise ValueError(f"override {text!r}: spec entry {section!r} is not a mapping")
            data[section][sub] = value
        else:
            data[key] = value
    spec_workers = data.get("workers", 1)
    spec = SweepSpec.from_dict(data)
    out = Path(out) if out else output_dir("results") / "sweeps" / spec.name
    t0 = time.perf_counter()
    records = run(spec, out, workers=workers or spec_workers, scheduler=scheduler, progress=progress)
    wall = time.perf_counter() - t0
    rows = table(records)
    csv_path = out / "results.csv"
    _write_csv(rows, csv_path)
    return {"name": spec.name, "points": len(records), "computed": sum(not r["resumed"] for r in records),
            "resumed": sum(r["resumed"] for r in records), "errors": sum(r["status"] != "ok" for r in records),
            "out": str(out), "table": str(csv_path), "wall_time_s": wall}


def _write_csv(rows, path):
    import csv

    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
