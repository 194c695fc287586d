"""Where the tasks of a sweep run: in this process, in local worker processes, or on a Dask cluster.

:func:`make_executor` gives a ``concurrent.futures`` executor for ``workers`` (1: in-process,
:class:`InlineExecutor`; more: a ``ProcessPoolExecutor`` whose workers end with the driver, see
:func:`_die_with_parent`) or a ``dask.distributed`` client, with how many tasks to keep in flight on
it; :func:`release` shuts down what it started.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys
import threading
import time

from .spec import short


def _die_with_parent(driver_pid: int, start_method: str) -> None:
    """Initializer of the worker processes: end this worker when the driver ends, however it ends.

    The process to outlive is the parent: the driver itself (fork, spawn) or the fork server, which
    exits when the driver does (the kernel closes the pipe it waits on). On Linux the kernel ends the
    worker: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` kills it the moment its parent thread dies — SIGKILL
    included, and even while the worker is inside native code that holds the GIL for minutes (a large
    sparse factorisation), where a watchdog thread could not run; the driver's thread that forks the
    workers is the one inside :func:`run`, which shuts the pool down before it returns. Where prctl is
    missing, a daemon thread polls ``os.getppid()`` every 0.5 s and exits when the parent has gone.
    A driver that died before this ran is caught by the parent's pid having changed already.
    """
    parent = os.getppid()
    if start_method != "forkserver" and parent != driver_pid:
        os._exit(1)  # reparented: the driver is gone
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            if ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died between the check and prctl
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass
    threading.Thread(target=_watch_parent, args=(parent,), name="mtlib-sweep-watchdog", daemon=True).start()


_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _watch_parent(parent_pid: int) -> None:
    """Exit this process as soon as its parent is no longer ``parent_pid`` (the driver died)."""
    while os.getppid() == parent_pid:
        time.sleep(0.5)
    os._exit(1)


class InlineExecutor(cf.Executor):
    """Runs each task at submit time, in this process (workers=1: no pickling, no start-up)."""

    def submit(self, fn, *args, **kwargs):
        """Run ``fn`` now; a future that holds its result or its exception."""
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 — hand it to the caller through the future
            fut.set_exception(exc)
        return fut


#: the most local worker processes a sweep starts (more than the CPUs only adds contention)
MAX_WORKERS = 4 * (os.cpu_count() or 1)


def make_executor(workers, client, scheduler):
    """(executor, owned, width): an executor, what run() must shut down (or None) and how many tasks
    to keep in flight on it."""
    if client is not None or scheduler is not None:
        if client is not None and scheduler is not None:
            raise ValueError("give either client or scheduler, not both")
        owned = None
        if client is None:
            client = owned = _connect(scheduler)
        return client.get_executor(), owned, 2 * max(1, sum(client.nthreads().values()))
    check_workers(workers)
    if workers is None or workers == 1:
        return InlineExecutor(), None, 1
    ctx = multiprocessing.get_context()  # the default start method, named to the workers' initializer
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_die_with_parent,
                                initargs=(os.getpid(), ctx.get_start_method()))
    ex.submit(os.getpid).result()  # forks every worker now, before the progress bar starts a thread
    return ex, ex, 2 * workers


#: how long a sweep waits for its ``scheduler`` to answer before it refuses it
SCHEDULER_TIMEOUT_S = 10


def _connect(scheduler):
    """A ``dask.distributed.Client`` of the scheduler at ``scheduler``; a ValueError with the reason if there is
    none (no answer within :data:`SCHEDULER_TIMEOUT_S`, a bad address, no dask.distributed installed)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise ValueError(f"sweep scheduler={short(scheduler)} needs dask.distributed, which is not "
                         f"installed; install it or give workers= instead") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, ValueError, TypeError) as exc:  # OSError: timed out, refused, unknown host
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"sweep scheduler {short(scheduler)} cannot be reached: {reason}") from None


def check_workers(workers) -> None:
    """A ValueError unless ``workers`` is None or an integer from 1 to :data:`MAX_WORKERS`."""
    if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool)
                                    and 1 <= workers <= MAX_WORKERS):
        raise ValueError(f"parameter workers={short(workers)} is out of range; allowed: an integer from 1 to "
                         f"{MAX_WORKERS} (4 per CPU)")


def window_width(executor) -> int:
    """How many tasks to keep in flight on an executor given to run(): 1 for one that computes at
    submit, else two per worker (none waits while the driver writes)."""
    if isinstance(executor, InlineExecutor):
        return 1
    return 2 * (getattr(executor, "_max_workers", None) or os.cpu_count() or 1)


def release(owned) -> None:
    """Shut down what run() started: a process pool (its queued tasks cancelled) or a dask Client."""
    if owned is None:
        return
    if isinstance(owned, cf.Executor):
        owned.shutdown(wait=True, cancel_futures=True)
    else:
        owned.close()
