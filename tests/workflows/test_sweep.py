"""Sweeps: grid and chains, atomic records, kill-and-resume, warm starts, process pool and Dask."""
import json
import subprocess
import sys
import textwrap
import time

import pytest

from mtlib.workflows import sweep
from mtlib.interfaces.cli import main
from mtlib.workflows.sweep import SweepSpec

GRID = {"eps": [0.003, 0.01, 0.03, 0.1], "eta": [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 100.0, 150.0, 200.0, 300.0]}
# the sweep's mechanics are under test, not the ansatz's error bound (which costs an envelope solve a point)
FAST = {"model_error": False}
SPEC = dict(grid=GRID, fixed={"phi": 2.5}, method="variational", warm_axis="eta", chunk_size=3, options=FAST)
SMALL = dict(grid={"eps": [0.01, 0.05], "eta": [0.5, 1.0, 2.0]}, fixed={"phi": 2.5}, method="variational",
             warm_axis="eta", options=FAST)


def _comparable(records):
    """Everything a record says about the physics (timings and the resumed flag left out)."""
    out = []
    for r in records:
        res = {k: v for k, v in (r.get("result") or {}).items() if k != "wall_time_s"}
        out.append((r["key"], r["params"], r["status"], res, r.get("error")))
    return out


def _record_files(out):
    return sorted(p for p in out.glob("*.json") if p.name != "spec.json")


def test_points_and_chains():
    spec = SweepSpec(**SPEC)
    pts = spec.points()
    assert len(pts) == 4 * 12 and pts[0] == {"phi": 2.5, "eps": 0.003, "eta": 0.5} and pts[1]["eta"] == 1.0
    chains = spec.chains()
    assert len(chains) == 4 and all(len(c) == 12 for c in chains)
    for c in chains:  # one ε per chain, η increasing along it
        assert len({pts[i]["eps"] for i in c}) == 1
        assert [pts[i]["eta"] for i in c] == GRID["eta"]
    # no warm axis, or a method without warm starts: every point is its own task
    assert len(SweepSpec(**dict(SPEC, warm_axis=None)).chains()) == 48
    assert len(SweepSpec(**dict(SPEC, method="asymptotic")).chains()) == 48


def test_axis_ranges_from_json_spec():
    spec = SweepSpec.from_dict({"grid": {"eta": {"geomspace": [1, 100, 3]}}, "fixed": {"phi": 2.5, "eps": 0.01}})
    assert spec.grid["eta"] == pytest.approx([1.0, 10.0, 100.0])


@pytest.mark.parametrize("bad, word", [
    (dict(SMALL, fixed={"phi": 2.5, "epsilon": 0.1}), "epsilon"),
    (dict(SMALL, warm_axis="phi"), "warm_axis"),
    (dict(SMALL, method="magic"), "method"),
    (dict(SMALL, chunk_size=0), "chunk_size"),
    (dict(SMALL, grid={"eps": []}), "eps"),
    (dict(SMALL, grid={"eps": {"logspace": [0, 1, 3]}}), "eps"),
    (dict(SMALL, fixed={"phi": 2.5, "eps": 0.1}), "eps"),
])
def test_bad_spec_is_a_clear_value_error(bad, word):
    with pytest.raises(ValueError) as exc:
        SweepSpec(**bad)
    assert word in str(exc.value)


def test_records_are_complete_atomic_and_resumed(tmp_path):
    spec = SweepSpec(**SMALL)
    first = sweep.run(spec, tmp_path, progress=False)
    files = _record_files(tmp_path)
    assert len(files) == 6 and not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
    assert all(r["status"] == "ok" and not r["resumed"] for r in first)
    on_disk = sweep.load_records(tmp_path)
    assert {r["key"] for r in first} == set(on_disk)
    # warm starts: every point but the first of its chain started from its predecessor
    assert [r["warm_start"] for r in first] == [False, True, True, False, True, True]
    again = sweep.run(spec, tmp_path, progress=False)
    assert all(r["resumed"] for r in again) and _comparable(again) == _comparable(first)


def test_warm_start_finds_the_same_minimum(tmp_path):
    warm = sweep.run(SweepSpec(**SMALL), tmp_path / "warm", progress=False)
    cold = sweep.run(SweepSpec(**dict(SMALL, warm_axis=None)), tmp_path / "cold", progress=False)
    assert not any(r["warm_start"] for r in cold)
    for w, c in zip(warm, cold):
        assert w["params"] == c["params"]
        for f in ("decay_length", "amplitude", "energy"):
            assert w["result"][f] == pytest.approx(c["result"][f], rel=1e-9)


def test_unsolvable_points_are_recorded_not_retried(tmp_path):
    spec = SweepSpec(grid={"eps": [0.0, 0.01]}, fixed={"phi": 2.5, "eta": 1.0}, method="variational")
    recs = sweep.run(spec, tmp_path, progress=False)
    assert recs[0]["status"] == "error" and "eps" in recs[0]["error"] and recs[1]["status"] == "ok"
    assert sweep.run(spec, tmp_path, progress=False)[0]["resumed"]
    assert not sweep.run(spec, tmp_path, progress=False, retry_errors=True)[0]["resumed"]


def test_progress_bar_goes_to_stderr(tmp_path, capfd):
    sweep.run(SweepSpec(**SMALL), tmp_path, progress=True)
    cap = capfd.readouterr()
    assert cap.out == "" and "6/6" in cap.err


_SLOW_SWEEP = textwrap.dedent("""
    import json, sys, time
    import mtlib.methods.registry as api
    solve = api.solve
    def slow_solve(*args, **kwargs):   # slow enough that the parent can kill the sweep mid-way
        time.sleep(0.04)
        return solve(*args, **kwargs)
    api.solve = slow_solve
    from mtlib.workflows.sweep import SweepSpec, run
    run(SweepSpec(**json.loads(sys.argv[1])), sys.argv[2], progress=False)
""")


@pytest.mark.slow
def test_killed_sweep_resumes_and_matches_an_uninterrupted_run(tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_SWEEP, json.dumps(SPEC), str(out)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if out.is_dir() and len(_record_files(out)) >= 8:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        proc.kill()  # SIGKILL: no clean-up code runs in the sweep
    finally:
        proc.wait(timeout=30)
    n_before = len(sweep.load_records(out))
    assert 8 <= n_before < 48

    resumed = sweep.run(SweepSpec(**SPEC), out, progress=False)
    assert sum(r["resumed"] for r in resumed) == n_before
    assert len(_record_files(out)) == 48
    reference = sweep.run(SweepSpec(**SPEC), tmp_path / "uninterrupted", progress=False)
    # bit for bit: resumed chains restart from the record on disk with the guess the full run used
    assert _comparable(resumed) == _comparable(reference)


def test_process_pool_matches_serial(tmp_path):
    serial = sweep.run(SweepSpec(**SMALL), tmp_path / "serial", progress=False)
    pooled = sweep.run(SweepSpec(**SMALL), tmp_path / "pool", workers=2, progress=False)
    assert _comparable(pooled) == _comparable(serial)


@pytest.mark.slow
def test_dask_local_cluster_matches_serial(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    serial = sweep.run(SweepSpec(**SMALL), tmp_path / "serial", progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        on_dask = sweep.run(SweepSpec(**SMALL), tmp_path / "dask", client=client, progress=False)
        workers_used = set(client.run(lambda: __import__("os").getpid()).values())
    assert _comparable(on_dask) == _comparable(serial) and len(workers_used) == 2


def test_cli_sweep_json(tmp_path, capsys):
    spec_file = tmp_path / "small.json"
    spec_file.write_text(json.dumps(SMALL))
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "o"), "--no-progress", "--json",
                 "--set", "fixed.phi=3.0"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["points"] == 6 and summary["computed"] == 6 and summary["errors"] == 0
    recs = sweep.load_records(tmp_path / "o")
    assert {r["params"]["phi"] for r in recs.values()} == {3.0}
    assert (tmp_path / "o" / "results.csv").read_text().count("\n") == 7


@pytest.mark.parametrize("content, word", [
    ("{not json", "JSON"),
    ('{"grid": {"eps": [0.1]}, "fixed": {"phi": 2.5, "eta": 1}, "colour": 3}', "colour"),
    ('{"fixed": {"phi": 2.5}}', "grid"),
])
def test_cli_sweep_bad_spec(tmp_path, content, word, capsys):
    spec_file = tmp_path / "bad.json"
    spec_file.write_text(content)
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(["sweep", str(spec_file), "--out", str(tmp_path / "o"), "--no-progress"]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("mtlib: error:") and err.count("\n") == 1 and word in err
