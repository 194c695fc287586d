"""The driver of a sweep: every point not on disk yet solved on an executor, each task's records written as it returns.

:func:`run` reads what ``out`` holds already, groups the missing points into tasks (the next points
of one chain), keeps a bounded window of them in flight on the executor and writes each finished
task's records (atomically) before it submits more, so a killed sweep keeps every finished task's
points and resumes with the rest. A task that fails in its executor stops the sweep with
:class:`SweepAborted`.
"""
from __future__ import annotations

import collections
import concurrent.futures as cf
import sys
from pathlib import Path

from .chain import solve_chain
from .executors import InlineExecutor, check_workers, make_executor, release, window_width
from .spec import SweepSpec
from .store import error_kind, load_records, output_directory, point_key, write_record, write_spec


def run(spec: SweepSpec, out, *, workers: int | None = 1, executor=None, client=None, scheduler=None,
        progress: bool = True, retry_errors: bool = False) -> list[dict]:
    """Solve every point of ``spec`` not yet in ``out``; return all records in grid order.

    The driver keeps a bounded window of tasks (each: the next points of one chain) in flight, writes
    each task's records as soon as it completes and only then submits more; in-process a task is one
    point, so every finished point is on disk before the next one starts.

    Parameters
    ----------
    spec, out : SweepSpec or dict, path
        What to sweep; the directory of per-point records (atomic JSON files: a sweep resumes).
        ``out`` is created if need be; an existing file there is refused.
    workers, executor, client, scheduler
        Local processes (1: in this process; they die with this process); or any
        ``concurrent.futures.Executor`` (used as given, not shut down), a ``dask.distributed.Client``
        or a scheduler's address.
    progress, retry_errors : bool
        A tqdm bar on stderr; solve again every point that failed before (without it only the
        transient failures are solved again, the refusals are kept).

    Returns
    -------
    list of dict
        Every point's record (``status`` "ok" with ``summary()``, or "error" with ``error`` and
        ``error_kind``; ``resumed`` when read from disk).
    """
    if not isinstance(spec, SweepSpec):
        spec = SweepSpec.from_dict(spec)
    spec._check_option_names()  # before anything is written: every point would be refused the same way
    if executor is None and client is None and scheduler is None:
        check_workers(workers)  # before anything is written
    out = output_directory(out)
    keyed = [{"index": i, "params": p, "key": point_key(spec.method, p, spec.options)}
             for i, p in enumerate(spec.points())]
    write_spec(out, spec)
    results = _resumed(out, keyed, retry_errors)
    pending = _pending_tasks(spec, keyed, results)

    owned = None
    if executor is None:  # before the progress bar: worker processes fork before its monitor thread starts
        executor, owned, width = make_executor(workers, client, scheduler)
    else:
        width = window_width(executor)
    per_task = 1 if isinstance(executor, InlineExecutor) else spec.chunk_size
    bar = _progress_bar(len(keyed), len(results), progress, spec.name)
    inflight: dict = {}
    try:
        while pending or inflight:
            _submit_window(executor, spec, pending, inflight, width, per_task)
            finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                _write_task(out, _task_records(fut, results, len(keyed)), inflight.pop(fut), pending, results, bar)
    except BaseException:
        for fut in inflight:
            fut.cancel()
        raise
    finally:
        bar.close()
        release(owned)
    return [results[i] for i in range(len(keyed))]


def _pending_tasks(spec: SweepSpec, keyed: list, results: dict) -> collections.deque:
    """One task per chain with points to solve: its missing points in order (``todo``), seeded by the
    record just before the first of them (``seed``, None at the start of the chain)."""
    tasks = collections.deque()
    for chain in spec.chains():
        todo = [i for i in chain if i not in results]
        if not todo:
            continue
        pos = chain.index(todo[0])
        seed = results.get(chain[pos - 1]) if pos > 0 else None
        tasks.append({"todo": [keyed[i] for i in todo], "seed": seed})
    return tasks


def _submit_window(executor, spec: SweepSpec, pending, inflight: dict, width: int, per_task: int) -> None:
    """Submit from the front of ``pending`` until ``width`` tasks are in flight: each the next
    ``per_task`` points of one chain (an executor that computes at submit returns a finished future)."""
    while pending and len(inflight) < width:
        task = pending.popleft()
        chunk, task["todo"] = task["todo"][:per_task], task["todo"][per_task:]
        inflight[executor.submit(solve_chain, spec.method, chunk, spec.options, task["seed"])] = task


class SweepAborted(RuntimeError):
    """A task failed in its executor (a worker process killed, a lost cluster): the sweep stops; the
    finished points are on disk and running it again resumes."""


def _task_records(fut, results: dict, total: int) -> list:
    """A finished task's records; a :class:`SweepAborted` if the task itself failed (solve_chain records
    a point's own failure, so this is the executor's: a worker killed, a cluster lost)."""
    exc = fut.exception()
    if exc is None:
        return fut.result()
    if not isinstance(exc, Exception):  # KeyboardInterrupt, SystemExit: as they are
        raise exc
    first = str(exc).splitlines()[0] if str(exc) else ""
    raise SweepAborted(f"sweep stopped with {len(results)} of {total} points on disk: a task failed in its "
                       f"executor ({type(exc).__name__}: {first}); run the sweep again to resume") from exc


def _write_task(out: Path, records: list, task: dict, pending, results: dict, bar) -> None:
    """Write a finished task's records (each atomically) and put the rest of its chain first in line,
    seeded by the record just written."""
    for rec in records:
        write_record(out, rec)
        results[rec["index"]] = dict(rec, resumed=False)
        bar.update(1)
    if task["todo"]:
        task["seed"] = records[-1]
        pending.appendleft(task)


def _resumed(out, keyed, retry_errors) -> dict:
    """index -> record (marked ``resumed``) for the points in ``out`` that are not solved again: the
    solved ones and the refusals; a transient error is solved again, and with ``retry_errors`` every
    error."""
    done = {}
    for key, rec in load_records(out).items():
        kind = error_kind(rec)
        if kind is None or (kind == "refused" and not retry_errors):
            done[key] = rec if kind is None else dict(rec, error_kind=kind)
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
