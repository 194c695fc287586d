"""Sweeps lose nothing and stay inside their root (issue 14, item 3 and the sweep part of item 4).

A killed single-worker sweep keeps every finished point and resumes with the rest; a killed driver
takes its worker processes with it; transient failures are solved again on resume, refusals kept;
bad names, output paths and specs are refused up front in one line (exit 2 from the CLI).

The slow points come from a toy method registered through the registry: ``slowtoy`` solves
instantly below φ = 3 and sleeps ``SLOW_S`` seconds at and above it (in the subprocesses only).
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import psutil
import pytest

from mtlib.methods import registry
from mtlib.workflows import sweep
from mtlib.workflows.sweep import SweepSpec

REPO = Path(__file__).resolve().parents[2]

#: registers ``slowtoy``; executed in the subprocesses (with SLOW_S > 0) and in this process (SLOW_S = 0)
_TOY = textwrap.dedent("""
    import os, time
    import numpy as np
    from mtlib.methods import registry
    from mtlib.methods.solution import Solution

    SLOW_S = {slow}
    BEHAVIOUR = {{"fail": None}}   # None, an exception class raised at phi >= 3, or "die" (the process ends)

    def _run(params, *, tol=1e-4, **options):
        if BEHAVIOUR["fail"] == "die" and params.phi >= 3:
            os._exit(9)   # a worker killed (say, by the OOM killer)
        if BEHAVIOUR["fail"] is not None and params.phi >= 3:
            raise BEHAVIOUR["fail"]("slowtoy failed on purpose")
        if params.phi >= 3:
            time.sleep(SLOW_S)
        return Solution.straight(params, "slowtoy", np.linspace(0, 1, 5), onset_load=99.0, message="a toy")

    registry.register(registry.Method(
        name="slowtoy", run=_run, summary="a toy method: slow at phi >= 3",
        supports=lambda p: "slowtoy refuses phi > 10" if p.phi > 10 else None,
        warm_start=lambda info: {{}}))   # a warm start (a no-op) makes the warm axis form chains
""")

#: a chain of four points along φ: two instant ones, then two slow ones (chunk_size 4: one task in a pool)
TOY_SPEC = {"grid": {"phi": [2.1, 2.2, 3.1, 3.2]}, "fixed": {"eps": 0.1, "eta": 1.0}, "method": "slowtoy",
            "warm_axis": "phi", "chunk_size": 4}


def _driver_script(workers: int) -> str:
    return _TOY.format(slow=120) + textwrap.dedent(f"""
        import json, sys
        from mtlib.workflows.sweep import SweepSpec, run
        run(SweepSpec(**json.loads(sys.argv[1])), sys.argv[2], workers={workers}, progress=False)
    """)


def _env():
    return dict(os.environ, PYTHONPATH=str(REPO), OPENBLAS_NUM_THREADS="1")


def _record_files(out: Path):
    return sorted(p for p in out.glob("*.json") if p.name != "spec.json") if out.is_dir() else []


def _wait_for(predicate, proc, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        assert proc.poll() is None, f"the sweep ended early with code {proc.returncode}"
        time.sleep(0.02)
    raise AssertionError("timed out waiting for the sweep")


@pytest.fixture
def toy():
    """``slowtoy`` registered in this process, instant everywhere; yields its BEHAVIOUR switch."""
    scope: dict = {}
    exec(_TOY.format(slow=0), scope)
    yield scope["BEHAVIOUR"]
    registry.unregister("slowtoy")


# ------------------------------------------------------------------ a killed sweep keeps its work
@pytest.mark.slow
def test_killed_single_worker_sweep_keeps_its_finished_points_and_resumes_the_rest(tmp_path, toy):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", _driver_script(1), json.dumps(TOY_SPEC), str(out)],
                            env=_env(), cwd=REPO)
    try:
        _wait_for(lambda: len(_record_files(out)) >= 2, proc)
        time.sleep(0.2)  # the third point sleeps: nothing more can appear
        proc.kill()      # SIGKILL: no clean-up runs
    finally:
        proc.wait(timeout=30)
    files = _record_files(out)
    assert len(files) == 2  # before: 0 (the inline executor computed the whole chain before any write)
    on_disk = [json.loads(p.read_text()) for p in files]  # complete, valid JSON
    assert sorted(r["params"]["phi"] for r in on_disk) == [2.1, 2.2] and all(r["status"] == "ok" for r in on_disk)
    assert not list(out.glob(".*.tmp"))

    resumed = sweep.run(SweepSpec(**TOY_SPEC), out, progress=False)
    assert [r["resumed"] for r in resumed] == [True, True, False, False]
    assert all(r["status"] == "ok" for r in resumed) and len(_record_files(out)) == 4


@pytest.mark.slow
def test_killed_driver_takes_its_worker_processes_with_it(tmp_path):
    out = tmp_path / "out"
    spec = dict(TOY_SPEC, grid={"phi": [2.1, 3.1, 3.2, 3.3]}, warm_axis=None)  # 4 tasks, 3 slow
    proc = subprocess.Popen([sys.executable, "-c", _driver_script(2), json.dumps(spec), str(out)],
                            env=_env(), cwd=REPO)
    workers = []
    try:
        driver = psutil.Process(proc.pid)
        _wait_for(lambda: len(driver.children(recursive=True)) >= 2 and len(_record_files(out)) >= 1, proc)
        workers = driver.children(recursive=True)
        time.sleep(0.2)  # both workers are inside slow points now
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.05)
        assert not [w.pid for w in workers if _alive(w)], "orphan workers still computing"
    finally:
        for w in workers:  # only the processes this test started
            if _alive(w):
                w.kill()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert [json.loads(p.read_text())["params"]["phi"] for p in _record_files(out)] == [2.1]


def _alive(proc: psutil.Process) -> bool:
    try:
        return proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


# ------------------------------------------------------------------ resume: transient errors retried
@pytest.mark.parametrize("exc", [PermissionError, MemoryError, TimeoutError, OSError])
def test_transient_errors_are_recorded_as_such_and_solved_again_on_resume(tmp_path, toy, exc):
    toy["fail"] = exc
    first = sweep.run(SweepSpec(**TOY_SPEC), tmp_path, progress=False)
    assert [r["status"] for r in first] == ["ok", "ok", "error", "error"]
    assert [r.get("error_kind") for r in first] == [None, None, "transient", "transient"]
    assert first[2]["error"].startswith(exc.__name__)
    toy["fail"] = None  # the environment recovered
    again = sweep.run(SweepSpec(**TOY_SPEC), tmp_path, progress=False)
    assert [r["resumed"] for r in again] == [True, True, False, False]
    assert all(r["status"] == "ok" for r in again)


def test_refusals_are_kept_on_resume_and_solved_again_with_retry_errors(tmp_path, toy):
    spec = SweepSpec(**dict(TOY_SPEC, grid={"phi": [2.1, 11.0]}))  # slowtoy refuses phi > 10
    first = sweep.run(spec, tmp_path, progress=False)
    assert first[1]["status"] == "error" and first[1]["error_kind"] == "refused"
    assert first[1]["error"] == "ValueError: slowtoy refuses phi > 10"
    assert [r["resumed"] for r in sweep.run(spec, tmp_path, progress=False)] == [True, True]
    retried = sweep.run(spec, tmp_path, progress=False, retry_errors=True)
    assert [r["resumed"] for r in retried] == [True, False] and retried[1]["error_kind"] == "refused"


def test_records_without_error_kind_are_read_and_classified(tmp_path, toy):
    """Records written before error_kind existed: the exception's name decides."""
    spec = SweepSpec(**dict(TOY_SPEC, grid={"phi": [2.1, 2.2, 2.3]}))
    keyed = [sweep.point_key(spec.method, p, spec.options) for p in spec.points()]
    errors = ["MemoryError: ", "ValueError: parameter eps=-1 is out of range", "_ArrayMemoryError: 8 GiB"]
    for i, (key, err) in enumerate(zip(keyed, errors)):
        sweep.write_record(tmp_path, {"version": sweep.RECORD_VERSION, "key": key, "index": i, "method": spec.method,
                                      "params": spec.points()[i], "options": {}, "status": "error", "error": err})
    recs = sweep.run(spec, tmp_path, progress=False)
    assert [r["resumed"] for r in recs] == [False, True, False]
    assert recs[1]["error_kind"] == "refused" and recs[0]["status"] == recs[2]["status"] == "ok"


def test_a_pool_records_errors_with_their_kind(tmp_path, toy):
    toy["fail"] = PermissionError  # forked workers inherit the switch
    recs = sweep.run(SweepSpec(**dict(TOY_SPEC, warm_axis=None)), tmp_path, workers=2, progress=False)
    assert [r.get("error_kind") for r in recs] == [None, None, "transient", "transient"]


def test_a_worker_that_dies_stops_the_sweep_with_a_resumable_error(tmp_path, toy):
    toy["fail"] = "die"  # only in the forked workers: this process never solves a point
    spec = SweepSpec(**dict(TOY_SPEC, grid={"phi": [2.1, 2.2, 3.1]}, warm_axis=None))
    with pytest.raises(sweep.SweepAborted, match="points on disk.*run the sweep again to resume"):
        sweep.run(spec, tmp_path, workers=2, progress=False)
    toy["fail"] = None
    resumed = sweep.run(spec, tmp_path, progress=False)
    assert resumed[2]["resumed"] is False and all(r["status"] == "ok" for r in resumed)


# ------------------------------------------------------------------ bad specs refused up front
SMALL = {"grid": {"eta": [1.0, 2.0]}, "fixed": {"phi": 2.5, "eps": 0.01}}


@pytest.mark.parametrize("change, words", [
    ({"name": "../../.."}, ["name", "letters"]),
    ({"name": "/etc"}, ["name"]),
    ({"name": "a/b"}, ["name"]),
    ({"name": ""}, ["name"]),
    ({"name": "a\x00b"}, ["name"]),
    ({"name": ".hidden"}, ["name"]),
    ({"name": "x" * 101}, ["name"]),
    ({"name": 3}, ["name"]),
    ({"method": ["a", "b"]}, ["method", "allowed"]),
    ({"fixed": [2.5]}, ["fixed", "mapping"]),
    ({"fixed": list(range(100000))}, ["fixed", "..."]),
    ({"method": "m" * 10 ** 6}, ["method", "..."]),
    ({"options": {"phi": 3}}, ["options", "fixed"]),
    ({"warm_axis": ["eta"]}, ["warm_axis"]),
    ({"chunk_size": True}, ["chunk_size"]),
    ({"grid": {"eta": {"linspace": [2, 3, 1e9]}}}, ["100000", "points"]),
    ({"grid": {"eta": {"linspace": [2, 3, 2.5]}}}, ["whole number"]),
    ({"grid": {"eta": {"linspace": [2, 3, float("inf")]}}}, ["finite"]),
    ({"grid": {"eta": {"geomspace": [-1, 3, 5]}}}, ["one sign"]),
    ({"grid": {"eta": {"linspace": [-1e308, 1e308, 5]}}}, ["overflow"]),
    ({"grid": {"eta": [10 ** 400]}}, ["too large"]),
    ({"grid": {"eta": {"linspace": [1, 2, 1000]}, "eps": {"linspace": [0.01, 0.1, 1000]}}},
     ["1000000 points", "100000"]),
])
def test_bad_spec_is_refused_saying_what_to_change(change, words):
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as exc:
            SweepSpec(**dict(SMALL, **change))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(exc.value)
    assert all(w in message for w in words) and "\n" not in message and len(message) < 400, message
    assert peak < 50e6  # refused before anything of the grid's size is allocated


def test_a_valid_name_and_a_spec_file_stem_become_the_output_directory(tmp_path, monkeypatch, toy):
    monkeypatch.setenv("MTLIB_OUTPUT_DIR", str(tmp_path))
    spec_file = tmp_path / "my scan (v2).json"
    spec_file.write_text(json.dumps(dict(TOY_SPEC, grid={"phi": [2.1]})))
    summary = sweep.run_spec(spec_file, progress=False)
    assert summary["name"] == "my_scan__v2_"
    assert Path(summary["out"]) == tmp_path / "results" / "sweeps" / "my_scan__v2_"


#: runs each case of argv lists in its own forked process (mtlib imported once, in the parent),
#: as ``python -m mtlib`` would, and prints [[exit code, stderr], ...]
_CLI_CASES = textwrap.dedent("""
    import json, os, runpy, sys, tempfile
    import mtlib.interfaces.cli  # noqa: F401 — imported once, before the forks
    from mtlib.methods import registry
    registry.names()  # the methods' modules too
    results = []
    for argv in json.loads(sys.argv[1]):
        err = tempfile.TemporaryFile()
        pid = os.fork()
        if pid == 0:
            os.dup2(err.fileno(), 2)
            sys.argv = ["mtlib"] + argv
            code = 1
            try:
                runpy.run_module("mtlib", run_name="__main__", alter_sys=True)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:
                import traceback
                traceback.print_exc()
            finally:
                sys.stderr.flush()
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        err.seek(0)
        results.append([os.waitstatus_to_exitcode(status), err.read().decode()])
    print(json.dumps(results))
""")


@pytest.mark.slow
def test_cli_refuses_bad_sweeps_with_exit_2_and_one_line(tmp_path):
    good = dict(SMALL, method=registry.names()[0])
    cases = {"name": dict(good, name="../../.."), "abs": dict(good, name="/etc"), "nul": dict(good, name="a\x00b"),
             "empty": dict(good, name=""), "num": dict(good, name=7), "method": dict(good, method=["a"]),
             "fixed": dict(good, fixed=3), "huge": dict(good, grid={"eta": {"linspace": [2, 3, 1e9]}}),
             "deep": None, "big_int": None}
    argvs = []
    for label, spec in cases.items():
        path = tmp_path / f"{label}.json"
        path.write_text(json.dumps(spec) if spec is not None else
                        "[" * 100000 if label == "deep" else '{"grid": {"eta": [1%s]}}' % ("0" * 5000))
        argvs.append(["sweep", str(path), "--no-progress", "--out", str(tmp_path / "o" / label)])
    an_existing_file = tmp_path / "a_file"
    an_existing_file.write_text("not a directory")
    good_file = tmp_path / "good.json"
    good_file.write_text(json.dumps(good))
    argvs += [["sweep", str(good_file), "--no-progress", "--out", str(an_existing_file)],
              ["sweep", str(good_file), "--no-progress", "--out", str(an_existing_file / "sub")],
              ["sweep", str(good_file), "--no-progress", "--set", "name=../../x"],
              ["sweep", str(good_file), "--no-progress", "--workers", "100000"],
              ["sweep", str(tmp_path / "missing.json"), "--no-progress"]]
    env = dict(_env(), MTLIB_OUTPUT_DIR=str(tmp_path / "root"))
    run = subprocess.run([sys.executable, "-c", _CLI_CASES, json.dumps(argvs)], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    for argv, (code, err) in zip(argvs, json.loads(run.stdout)):
        assert code == 2 and err.startswith("mtlib: error:") and err.count("\n") == 1 \
            and "Traceback" not in err, (argv, code, err)
    assert an_existing_file.read_text() == "not a directory"
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert all(p.suffix == ".json" and p.parent == tmp_path or p == an_existing_file for p in written), written


@pytest.mark.slow
def test_python_dash_m_mtlib_sweep_refuses_a_name_outside_its_root(tmp_path):
    spec_file = tmp_path / "escape.json"
    spec_file.write_text(json.dumps(dict(SMALL, name="../../..")))
    run = subprocess.run([sys.executable, "-m", "mtlib", "sweep", str(spec_file), "--no-progress"],
                         capture_output=True, text=True, env=dict(_env(), MTLIB_OUTPUT_DIR=str(tmp_path / "root")),
                         cwd=tmp_path, timeout=60)
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "name='../../..'" in run.stderr
    assert not (tmp_path / "spec.json").exists() and not list(tmp_path.parent.glob("*.csv"))


# ------------------------------------------------------------------ the output folder may hold anything (issue 28, item 6)
def _deep():
    return "[" * 100_000


def _key_of_first_point():
    """The key of the first point of the foreign-file tests' sweep: a record without fields under it is read."""
    return sweep.point_key("slowtoy", {"phi": 2.1, "eps": 0.1, "eta": 1.0}, {})


#: name -> how to make it in the output directory (before: the sweep crashed, hung or read gigabytes)
FOREIGN = {
    "bad_utf8": lambda p: p.write_bytes(b'{"version": 1, "key": "\xff\xfe"}'),     # before: UnicodeDecodeError
    "deep": lambda p: p.write_text(_deep()),                                      # before: RecursionError (exit 70)
    "key_list": lambda p: p.write_text('{"version": 1, "key": [1, 2]}'),          # before: TypeError (unhashable)
    "no_fields": lambda p: p.write_text(json.dumps({"version": 1, "key": _key_of_first_point()})),  # KeyError
    "fifo": lambda p: os.mkfifo(p),                                               # before: hung forever
    "dev_zero": lambda p: p.symlink_to("/dev/zero"),                              # before: read 2.7 GB
    "huge": lambda p: os.truncate(p, 64 * 2**20) if p.touch() is None else None,  # sparse 64 MB: never read
    "a_dir": lambda p: p.mkdir(),
    "list": lambda p: p.write_text("[1, 2]"),
}


def _in_thread(fn, timeout):
    """fn() in a daemon thread: (finished, its result or exception); a hang is a failure, not a stuck suite."""
    import threading

    box = {}

    def target():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 — handed to the test
            box["value"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(timeout)
    return not thread.is_alive(), box.get("value")


@pytest.mark.parametrize("kind", list(FOREIGN))
def test_a_foreign_file_in_the_output_folder_is_skipped_with_one_warning(tmp_path, toy, kind):
    import warnings

    spec = SweepSpec(**dict(TOY_SPEC, grid={"phi": [2.1, 2.2]}))
    out = tmp_path / "out"
    out.mkdir()
    sweep.run(spec, out, progress=False)  # two real records beside the foreign file: they are resumed
    foreign = out / f"{kind}.json"
    FOREIGN[kind](foreign)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            finished, value = _in_thread(lambda: sweep.run(spec, out, progress=False), timeout=20)
    finally:
        if kind == "fifo":  # release a reader blocked on the FIFO (the old code), if any
            try:
                os.close(os.open(foreign, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass
    assert finished, "the sweep hung on a foreign file"
    assert not isinstance(value, BaseException), repr(value)
    assert [r["status"] for r in value] == ["ok", "ok"] and all(r["resumed"] for r in value)
    mine = [str(w.message) for w in caught if foreign.name in str(w.message)]
    assert len(mine) == 1 and "\n" not in mine[0] and "skipped" in mine[0], [str(w.message) for w in caught]
    assert foreign.exists() or foreign.is_symlink()  # left alone


def test_unknown_option_names_are_refused_before_any_point_runs(tmp_path):
    out = tmp_path / "out"
    for method in ("variational", "newton"):  # keywords from the signature; mtlib's **options method
        with pytest.raises(ValueError, match=r"sweep options \['bogus'\] are unknown for method") as exc:
            sweep.run(dict(SMALL, method=method, options={"bogus": 1}), out, progress=False)
        assert "\n" not in str(exc.value)
    assert not out.exists()  # nothing written, not even the directory
    SweepSpec(**dict(SMALL, method="newton", options={"time_limit": 5.0}))._check_option_names()  # known names pass
    SweepSpec(**dict(SMALL, fixed={"phi": 2.5, "eps": 0.01, "medium": "u**2/2 + a*u**4/4"}, method="variational",
                     options={"a": 0.5, "points_per_wavelength": 32}))._check_option_names()


@pytest.mark.slow
def test_cli_an_unreachable_scheduler_is_exit_2_with_the_reason(tmp_path, monkeypatch, capsys):
    from mtlib.interfaces import cli

    monkeypatch.setattr(sweep.executors, "SCHEDULER_TIMEOUT_S", 2)  # read where it is used
    spec_file = tmp_path / "s.json"
    spec_file.write_text(json.dumps(dict(SMALL, method="asymptotic")))
    t0 = time.monotonic()
    code = cli.main(["sweep", str(spec_file), "--no-progress", "--scheduler", "tcp://127.0.0.1:9",
                     "--out", str(tmp_path / "out")])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("mtlib: error:") and err.count("\n") == 1, (code, err)
    assert "cannot be reached" in err and "127.0.0.1:9" in err
    assert elapsed < 12  # before: exit 1 after 31 s
    assert not _record_files(tmp_path / "out")
