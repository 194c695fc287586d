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

import builtins
import collections
import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import re
import reprlib
import signal
import stat
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

#: the parameters of mtlib.solve a sweep point may set (everything else is a solver option)
POINT_PARAMETERS = ("phi", "eps", "eta", "medium", "us", "geometric", "tol")
#: the most points a sweep (and any one axis) may have: 1e5 records are ~1 GB of JSON at most, and a
#: `{"linspace": [a, b, 1e9]}` is refused before it allocates 7.5 GB
MAX_POINTS = 100_000
#: a sweep's name: also the directory of its records under results/sweeps/, so no separators, no "..",
#: no leading dot
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
#: the failures of the environment, not of the point: solved again when the sweep resumes
TRANSIENT_ERRORS = (OSError, MemoryError)  # OSError covers PermissionError, TimeoutError, ConnectionError

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 80


def _short(value) -> str:
    """``repr(value)`` abbreviated (long strings, lists and nesting cut with "..."): an error message stays one short line."""
    return _REPR.repr(value)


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
    """What to sweep: ``grid`` axis -> values (Cartesian product, first axis slowest; at most
    :data:`MAX_POINTS` points), ``fixed`` parameters for every point, ``method``, solver ``options``
    (e.g. ``points_per_wavelength``), ``warm_axis`` (an axis of ``grid`` or None), ``chunk_size``
    (points of a chain per task sent to a pool or a cluster; in-process each task is one point) and
    ``name`` (:data:`NAME_PATTERN`: the directory of the records under results/sweeps/).
    Anything else is refused with a ValueError saying what to change.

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
        if not isinstance(self.name, str) or not NAME_PATTERN.fullmatch(self.name):
            raise ValueError(f"sweep name={_short(self.name)} is not allowed; allowed: 1 to 100 letters, digits, "
                             f"'.', '_' or '-', starting with a letter or digit (it names the output directory)")
        if not isinstance(self.grid, dict) or not self.grid:
            raise ValueError(f"sweep grid={_short(self.grid)} must be a non-empty mapping axis -> values")
        if not isinstance(self.fixed, dict):
            raise ValueError(f"sweep fixed={_short(self.fixed)} must be a mapping parameter -> value")
        allowed = POINT_PARAMETERS + self._own_parameters()
        for key in list(self.grid) + list(self.fixed):
            if key not in allowed:
                raise ValueError(f"sweep parameter {_short(key)} is unknown; allowed: {sorted(allowed)}")
        self.grid = {k: _axis_values(k, v) for k, v in self.grid.items()}
        _check_grid_size(self.grid)
        both = set(self.grid) & set(self.fixed)
        if both:
            raise ValueError(f"sweep parameters {sorted(both)} are both on the grid and fixed; give each once")
        if not isinstance(self.method, str) or self.method not in registry.names():
            raise ValueError(f"sweep method={_short(self.method)} is unknown; allowed: {registry.names()}")
        self._check_run_fields()

    def _own_parameters(self) -> tuple:
        """The own parameters of the spec's media (a medium's parameter can be fixed or a sweep axis)."""
        from ..model import parse

        media = self.grid.get("medium", [self.fixed.get("medium", "quartic")])
        if not isinstance(media, (list, tuple)):
            return ()
        names = []
        for m in media:
            try:
                names += [n for n in parse(m).own_parameters if n not in names]
            except ValueError:  # a bad medium is refused point by point, with the parser's reason
                continue
        return tuple(names)

    def _check_run_fields(self):
        """``options``, ``warm_axis`` and ``chunk_size``: a ValueError saying what to change."""
        if not isinstance(self.options, dict):
            raise ValueError(f"sweep options={_short(self.options)} must be a mapping")
        clash = sorted(k for k in self.options if k in POINT_PARAMETERS or k == "method")
        if clash:
            raise ValueError(f"sweep options {clash} are not solver options; give point parameters in "
                             f"'fixed' or 'grid' and the method as 'method'")
        if self.warm_axis is not None and (not isinstance(self.warm_axis, str) or self.warm_axis not in self.grid):
            raise ValueError(f"sweep warm_axis={_short(self.warm_axis)} is not an axis of the grid; allowed: "
                             f"{sorted(self.grid)} or null")
        if not (isinstance(self.chunk_size, int) and not isinstance(self.chunk_size, bool) and self.chunk_size >= 1):
            raise ValueError(f"sweep chunk_size={_short(self.chunk_size)} is out of range; allowed: an integer >= 1")

    def _check_option_names(self):
        """Refuse an ``options`` name the method does not take, once, before any point is solved (each point
        would be refused the same way; called by :func:`run`): for a method whose ``run`` lists its keywords, those, the scene's and
        the media's own parameters; for one of mtlib's that takes ``**options``, every option any method of
        mtlib takes (:func:`mtlib.methods.registry.option_names`; the method refines it point by point); a
        method registered from outside with ``**options`` checks its own."""
        import inspect

        from ..methods import registry
        from ..model.scene import SCENE_KEYWORDS

        bad = sorted(_short(k) for k in self.options if not isinstance(k, str))
        if bad:
            raise ValueError(f"sweep options {bad} must be named by strings")
        m = registry.get(self.method)
        try:
            params = inspect.signature(m.run).parameters.values()
        except (TypeError, ValueError):  # pragma: no cover - a builtin: it checks its own
            return
        allowed = set(SCENE_KEYWORDS) | set(self._own_parameters())
        allowed |= {p.name for p in params if p.kind is p.KEYWORD_ONLY and not p.name.startswith("_")} - {"tol"}
        if any(p.kind is p.VAR_KEYWORD for p in params):
            if not (getattr(m.run, "__module__", None) or "").startswith("mtlib."):
                return
            allowed |= set(registry.option_names()) - set(POINT_PARAMETERS) - {"method"}
        unknown = sorted(k for k in self.options if k not in allowed)
        if unknown:
            raise ValueError(f"sweep options {_short(unknown)} are unknown for method {self.method!r}; "
                             f"allowed: {sorted(allowed)}")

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
    """An axis as a list of plain values (numbers as floats), at most :data:`MAX_POINTS` of them."""
    if isinstance(values, dict):
        values = _range_axis(name, values)
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ValueError(f"sweep axis {name}={_short(values)} must be a list of values")
    values = list(itertools.islice(values, MAX_POINTS + 1))
    if len(values) > MAX_POINTS:
        raise ValueError(f"sweep axis {name} has more than {MAX_POINTS} values; allowed: at most {MAX_POINTS} "
                         f"points in a sweep (split it into several sweeps)")
    try:
        values = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in values]
    except OverflowError:
        raise ValueError(f"sweep axis {name} has an integer too large for a double") from None
    if not values:
        raise ValueError(f"sweep axis {name} has no values")
    return values


def _range_axis(name, spec: dict) -> list:
    """``{"linspace"|"geomspace": [a, b, n]}`` as a list: finite numbers a, b and a whole n in [1, MAX_POINTS]."""
    import numpy as np

    if len(spec) != 1 or next(iter(spec)) not in ("linspace", "geomspace"):
        raise ValueError(f"sweep axis {name}={_short(spec)}: give a list or {{'linspace'|'geomspace': [a, b, n]}}")
    kind, args = next(iter(spec.items()))
    usage = f"sweep axis {name}={_short(spec)}: give [a, b, n] with finite numbers a, b and a whole number n"
    if not isinstance(args, (list, tuple)) or len(args) != 3 \
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in args):
        raise ValueError(usage)
    try:
        a, b, n = (float(x) for x in args)
    except OverflowError:
        raise ValueError(usage) from None
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(n) and n == int(n)):
        raise ValueError(usage)
    if not 1 <= n <= MAX_POINTS:
        raise ValueError(f"sweep axis {name}={_short(spec)} asks for {n:g} points; allowed: 1 to {MAX_POINTS} "
                         f"(a sweep holds at most {MAX_POINTS} points: lower n or split the sweep)")
    if kind == "geomspace" and not a * b > 0:
        raise ValueError(f"sweep axis {name}={_short(spec)}: a geomspace needs a and b non-zero and of one sign")
    with np.errstate(all="ignore"):
        values = getattr(np, kind)(a, b, int(n))
    if not np.all(np.isfinite(values)):
        raise ValueError(f"sweep axis {name}={_short(spec)}: the values overflow a double; give a smaller range")
    return [float(v) for v in values]


def _check_grid_size(grid: dict) -> None:
    """Refuse a grid of more than :data:`MAX_POINTS` points (the Cartesian product of its axes)."""
    total = math.prod(len(v) for v in grid.values())
    if total > MAX_POINTS:
        sizes = " x ".join(f"{k} {len(v)}" for k, v in grid.items())
        raise ValueError(f"sweep grid has {total} points ({sizes}); allowed: at most {MAX_POINTS} "
                         f"(use fewer values or split the sweep)")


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


#: the largest record file read back: a record is 1-4 kB (measured: variational 1.2 kB, newton 3.8 kB), so
#: anything larger in the output directory is no record of a sweep and is skipped unread
MAX_RECORD_BYTES = 4 * 2**20


def load_records(out) -> dict:
    """key -> record for every complete record in ``out``.

    The directory may hold anything: temporary files are not looked at, and a ``*.json`` that is no
    record is skipped with a one-line :class:`RuntimeWarning` naming it and why — one that is not a
    regular file (a FIFO, a device, a directory, a symlink to anything but a regular file: never
    opened), one larger than :data:`MAX_RECORD_BYTES` (never read), one that is not UTF-8, not JSON
    (nested too deeply included) or not shaped like a record (:func:`_record_problem`).
    """
    out = Path(out)
    records = {}
    if not out.is_dir():
        return records
    for path in sorted(out.glob("*.json")):
        if path.name == "spec.json":
            continue
        rec, why = _read_record(path)
        if why is not None:
            warnings.warn(f"sweep: skipped {str(path)!r}: {why}", RuntimeWarning, stacklevel=2)
            continue
        records[rec["key"]] = rec
    return records


def _read_record(path: Path) -> tuple[dict | None, str | None]:
    """(the record in ``path``, None) or (None, why it is not one). Opens only a regular file (a symlink is
    followed only to one), reads at most :data:`MAX_RECORD_BYTES` + 1 bytes, never blocks."""
    try:
        st = os.stat(path)  # no open: a FIFO or a device is looked at, never opened
        if not stat.S_ISREG(st.st_mode):
            return None, "not a regular file"
        if st.st_size > MAX_RECORD_BYTES:
            return None, f"larger than {MAX_RECORD_BYTES // 2**20} MB (a record is a few kB)"
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as fh:
            now = os.fstat(fh.fileno())  # the file opened is the one looked at (not swapped in between)
            if not stat.S_ISREG(now.st_mode) or (now.st_dev, now.st_ino) != (st.st_dev, st.st_ino):
                return None, "replaced while being read"
            raw = fh.read(MAX_RECORD_BYTES + 1)
    except OSError as exc:
        return None, f"cannot be read: {exc.strerror or exc}"
    if len(raw) > MAX_RECORD_BYTES:
        return None, f"larger than {MAX_RECORD_BYTES // 2**20} MB (a record is a few kB)"
    try:
        rec = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return None, "not UTF-8 text"
    except RecursionError:
        return None, "nested too deeply to be a record"
    except ValueError as exc:  # JSONDecodeError, an integer of more than 4300 digits
        return None, f"not valid JSON ({str(exc).splitlines()[0][:80]})"
    problem = _record_problem(rec)
    return (None, problem) if problem else (rec, None)


def _record_problem(rec) -> str | None:
    """Why ``rec`` (parsed JSON) is not a sweep record of this version, or None: the fields and types the
    sweep reads back (resuming, warm starts, tables) are checked here, so a foreign file cannot stop it.

    >>> _record_problem({"version": 1, "key": [1, 2]})
    "field 'key' is not a string"
    """
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not a record (an object)"
    if rec.get("version") != RECORD_VERSION:
        return f"not a record of version {RECORD_VERSION} (version={_short(rec.get('version'))})"
    for name, kind, label in (("key", str, "a string"), ("method", str, "a string"), ("params", dict, "an object")):
        if name not in rec:
            return f"no field {name!r}"
        if not isinstance(rec[name], kind):
            return f"field {name!r} is not {label}"
    if not isinstance(rec.get("index"), int) or isinstance(rec.get("index"), bool):
        return "field 'index' is missing or not an integer"
    if rec.get("status") not in ("ok", "error"):
        return f"field 'status' is {_short(rec.get('status'))}, not 'ok' or 'error'"
    if not isinstance(rec.get("options", {}), dict):
        return "field 'options' is not an object"
    result = rec.get("result")
    if rec["status"] == "ok" and not isinstance(result, dict):
        return "a solved record without a 'result' object"
    if result is not None and not isinstance(result, dict):
        return "field 'result' is not an object"
    if isinstance(result, dict) and not isinstance(result.get("info", {}), dict):
        return "field 'result.info' is not an object"
    return None


# --- in a worker -------------------------------------------------------------------------------

def solve_chain(method: str, points: list, options: dict, seed: dict | None = None) -> list[dict]:
    """Solve ``points`` in order (each a dict with ``key`` and ``params``), warm-starting each from
    the previous one's record (the first from ``seed``, a record, when given). Returns the records.

    Runs in the worker: it receives only plain data and imports mtlib there. A point that raises is
    recorded with ``status`` "error", the exception's first line and its ``error_kind``.
    """
    from ..methods import registry

    warm = _warm_start(method)
    prev = seed
    records = []
    for pt in points:
        kwargs = dict(pt["params"], **options)
        if warm is not None and _is_buckled(prev):
            try:
                kwargs.update(warm(prev))
            except (KeyError, IndexError, TypeError, ValueError):  # a seed read from disk without the fields
                pass  # a cold start: slower, never wrong
        t0 = time.perf_counter()
        rec = {"version": RECORD_VERSION, "key": pt["key"], "index": pt["index"], "method": method,
               "params": pt["params"], "options": options, "warm_start": "guess" in kwargs}
        try:
            sol = registry.solve(method=method, **kwargs)
            rec.update(status="ok", result=sol.summary())
        except Exception as exc:  # a point that cannot be solved is a result too
            rec.update(status="error", error=f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
                       error_kind="transient" if isinstance(exc, TRANSIENT_ERRORS) else "refused")
        rec["wall_time_s"] = time.perf_counter() - t0
        records.append(rec)
        prev = rec
    return records


def error_kind(rec: dict) -> str | None:
    """None for a solved record; for a failed one "transient" (the environment failed: solved again on
    resume) or "refused" (the point fails the same way each time: kept). Records written before the
    field existed are classified by the exception class their ``error`` starts with.

    >>> error_kind({"status": "error", "error": "PermissionError: [Errno 13] ..."}), error_kind({"status": "ok"})
    ('transient', None)
    """
    if rec.get("status") == "ok":
        return None
    if rec.get("error_kind") in ("transient", "refused"):
        return rec["error_kind"]
    name = str(rec.get("error", "")).partition(":")[0].strip()
    cls = getattr(builtins, name, None)
    transient = (isinstance(cls, type) and issubclass(cls, TRANSIENT_ERRORS)) or name.endswith("MemoryError")
    return "transient" if transient else "refused"  # numpy's _ArrayMemoryError is no builtin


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


class _InlineExecutor(cf.Executor):
    """Runs each task at submit time, in this process (workers=1: no pickling, no start-up)."""

    def submit(self, fn, *args, **kwargs):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 — hand it to the caller through the future
            fut.set_exception(exc)
        return fut


#: the most local worker processes a sweep starts (more than the CPUs only adds contention)
MAX_WORKERS = 4 * (os.cpu_count() or 1)


def _make_executor(workers, client, scheduler):
    """(executor, owned, width): an executor, what run() must shut down (or None) and how many tasks
    to keep in flight on it."""
    if client is not None or scheduler is not None:
        if client is not None and scheduler is not None:
            raise ValueError("give either client or scheduler, not both")
        owned = None
        if client is None:
            client = owned = _connect(scheduler)
        return client.get_executor(), owned, 2 * max(1, sum(client.nthreads().values()))
    _check_workers(workers)
    if workers is None or workers == 1:
        return _InlineExecutor(), None, 1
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
        raise ValueError(f"sweep scheduler={_short(scheduler)} needs dask.distributed, which is not "
                         f"installed; install it or give workers= instead") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, ValueError, TypeError) as exc:  # OSError: timed out, refused, unknown host
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"sweep scheduler {_short(scheduler)} cannot be reached: {reason}") from None


def _check_workers(workers) -> None:
    """A ValueError unless ``workers`` is None or an integer from 1 to :data:`MAX_WORKERS`."""
    if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool)
                                    and 1 <= workers <= MAX_WORKERS):
        raise ValueError(f"parameter workers={_short(workers)} is out of range; allowed: an integer from 1 to "
                         f"{MAX_WORKERS} (4 per CPU)")


def _width(executor) -> int:
    """How many tasks to keep in flight on an executor given to run(): 1 for one that computes at
    submit, else two per worker (none waits while the driver writes)."""
    if isinstance(executor, _InlineExecutor):
        return 1
    return 2 * (getattr(executor, "_max_workers", None) or os.cpu_count() or 1)


def _release(owned) -> None:
    """Shut down what run() started: a process pool (its queued tasks cancelled) or a dask Client."""
    if owned is None:
        return
    if isinstance(owned, cf.Executor):
        owned.shutdown(wait=True, cancel_futures=True)
    else:
        owned.close()


# --- the driver --------------------------------------------------------------------------------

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
        _check_workers(workers)  # before anything is written
    out = _output_directory(out)
    keyed = [{"index": i, "params": p, "key": point_key(spec.method, p, spec.options)}
             for i, p in enumerate(spec.points())]
    _write_spec(out, spec)
    results = _resumed(out, keyed, retry_errors)
    pending = _pending_tasks(spec, keyed, results)

    owned = None
    if executor is None:  # before the progress bar: worker processes fork before its monitor thread starts
        executor, owned, width = _make_executor(workers, client, scheduler)
    else:
        width = _width(executor)
    per_task = 1 if isinstance(executor, _InlineExecutor) else spec.chunk_size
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
        _release(owned)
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


def _output_directory(out) -> Path:
    """``out`` as a writable directory, created if need be; a ValueError saying why it cannot be."""
    out = Path(out)
    try:
        is_file = out.exists() and not out.is_dir()
        if not is_file:
            out.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ValueError(f"sweep output directory {str(out)!r} cannot be created: {reason}") from None
    if is_file:
        raise ValueError(f"sweep output {str(out)!r} is an existing file; give a directory for the records")
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"sweep output directory {str(out)!r} is not writable")
    return out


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


def _write_spec(out: Path, spec: SweepSpec) -> None:
    """spec.json beside the records: what was asked for (atomic, like the records)."""
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".spec.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(spec.to_dict(), fh, indent=1, default=str)
        os.replace(tmp, out / "spec.json")
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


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
            row["error_kind"] = error_kind(rec)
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


def run_spec(path, *, out=None, workers=None, scheduler=None, progress=True, overrides=(),
             retry_errors=False) -> dict:
    """Run the JSON spec file ``path`` (the ``mtlib sweep`` command) and write results.csv beside the records.

    Parameters
    ----------
    path : path
        The spec: ``{"grid": {axis: values}, "fixed": {...}, "method": ..., "options": {...}, ...}``;
        without a ``name``, the file's stem (characters outside :data:`NAME_PATTERN` as "_").
    out : path, optional
        The records' directory (default ``results/sweeps/<spec name>``).
    workers, scheduler, progress, retry_errors
        As for :func:`run`.
    overrides : sequence of str
        ``KEY=JSON`` entries replacing entries of the spec (``mtlib sweep --set``).

    Returns
    -------
    dict
        A JSON-ready summary: name, points, computed, resumed, errors and transient_errors (counts),
        out and table (paths), wall_time_s.
    """
    path = Path(path)
    data = _read_spec_file(path)
    data.setdefault("name", _name_from(path.stem))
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
    out = Path(out) if out else _default_out(spec.name)
    t0 = time.perf_counter()
    records = run(spec, out, workers=workers or spec_workers, scheduler=scheduler, progress=progress,
                  retry_errors=retry_errors)
    wall = time.perf_counter() - t0
    rows = table(records)
    csv_path = out / "results.csv"
    _write_csv(rows, csv_path)
    return {"name": spec.name, "points": len(records), "computed": sum(not r["resumed"] for r in records),
            "resumed": sum(r["resumed"] for r in records), "errors": sum(r["status"] != "ok" for r in records),
            "transient_errors": sum(error_kind(r) == "transient" for r in records),
            "out": str(out), "table": str(csv_path), "wall_time_s": wall}


#: the largest spec file read (a spec of MAX_POINTS values is ~2 MB)
MAX_SPEC_BYTES = 16 * 2**20


def _read_spec_file(path: Path) -> dict:
    """The JSON object in ``path``; a one-line ValueError if it cannot be read, is too large or is not one."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"sweep spec {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:  # a NUL in the path
        raise ValueError(f"sweep spec {str(path)!r} cannot be read: {exc}") from None
    if len(raw) > MAX_SPEC_BYTES:
        raise ValueError(f"sweep spec {str(path)!r} is larger than {MAX_SPEC_BYTES // 2**20} MB; a sweep of "
                         f"at most {MAX_POINTS} points needs far less (use linspace/geomspace axes)")
    try:
        data = json.loads(raw)
    except RecursionError:
        raise ValueError(f"sweep spec {str(path)!r} is nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, bad UTF-8, an integer of more than 4300 digits
        raise ValueError(f"sweep spec {str(path)!r} is not valid JSON: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ValueError(f"sweep spec {str(path)!r} must be a JSON object")
    return data


def _name_from(stem: str) -> str:
    """A valid sweep name made from a file's stem: other characters as "_", at most 100, "sweep" if none.

    >>> _name_from("my sweep (v2)"), _name_from("..."), _name_from("eta-scan.v1")
    ('my_sweep__v2_', 'sweep', 'eta-scan.v1')
    """
    name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip("._-")[:100]
    return name if NAME_PATTERN.fullmatch(name) else "sweep"


def _default_out(name: str) -> Path:
    """results/sweeps/<name>; a ValueError if that would lie outside results/sweeps/ (``name`` is
    checked against :data:`NAME_PATTERN` already: this is the second lock)."""
    from ..paths import output_dir

    root = os.path.abspath(output_dir("results") / "sweeps")
    out = os.path.abspath(os.path.join(root, name))
    if os.path.dirname(out) != root:
        raise ValueError(f"sweep name={name!r} would write outside {root}; give a plain name")
    return Path(out)


def _write_csv(rows, path):
    import csv

    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
