"""Parameter sweeps: a grid of points, any method, resumable on disk, parallel on any executor.

A sweep is a :class:`SweepSpec`: axes (``grid``, their Cartesian product), ``fixed`` parameters
common to every point, a ``method`` and solver ``options``. :func:`run` solves every point that is
not on disk yet and writes one JSON record per point into the output directory, each atomically
(temporary file + ``os.replace``), as soon as its task comes back: the driver keeps only a bounded
window of tasks in flight and writes each task's records before it submits more. A sweep that is
killed therefore keeps every finished task's points — in-process (``workers=1``) every task is one
point, so every finished point — and running it again computes only the rest. Worker processes die
with the driver (they are never left computing for nobody).

A point that fails is a result too, with an ``error_kind``: "refused" (the same point would fail
the same way: a bad parameter, a method that cannot treat it — kept on resume) or "transient" (the
environment failed: OSError, MemoryError, TimeoutError — solved again on resume).

Records are keyed by a hash of the point's full parameters (method, options included), not by
position, so a directory can be shared by sweeps that overlap and a changed grid reuses what matches.

**Warm starts.** Along ``warm_axis`` the points form chains (all other axes fixed); each point
starts from its predecessor's solution where the method supports it (the variational solver takes
``guess=(Λ, q)``; about 2× faster per point). A chain runs in order, in chunks of ``chunk_size``
points (in-process: one point per task), so a resumed chain picks up from the last point on disk
with exactly the guess the uninterrupted run would have used: the results are bit-for-bit the same.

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

The package: ``spec`` (:class:`SweepSpec`), ``store`` (the records on disk), ``chain`` (a chain
solved in a worker), ``executors`` (in-process, local processes, Dask), ``driver`` (:func:`run`),
``tables`` (records as rows) and ``command`` (``mtlib sweep``: :func:`run_spec`); this module
re-exports their public names.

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
from .chain import solve_chain
from .command import MAX_SPEC_BYTES, parse_override, run_spec
from .driver import SweepAborted, run
from .executors import MAX_WORKERS, SCHEDULER_TIMEOUT_S
from .spec import MAX_POINTS, NAME_PATTERN, POINT_PARAMETERS, SweepSpec
from .store import MAX_RECORD_BYTES, RECORD_VERSION, TRANSIENT_ERRORS, error_kind, load_records, point_key, write_record
from .tables import TABLE_FIELDS, table

__all__ = ["MAX_POINTS", "MAX_RECORD_BYTES", "MAX_SPEC_BYTES", "MAX_WORKERS", "NAME_PATTERN", "POINT_PARAMETERS",
           "RECORD_VERSION", "SCHEDULER_TIMEOUT_S", "TABLE_FIELDS", "TRANSIENT_ERRORS", "SweepAborted", "SweepSpec",
           "error_kind", "load_records", "parse_override", "point_key", "run", "run_spec", "solve_chain", "table",
           "write_record"]
