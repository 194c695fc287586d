"""A fixed set of calls whose numbers a refactor must not move (issue 29: one problem object, one solver core).

Every method at Fig 1 (phi=2.5, eps=0.1, eta=1; tol 1e-4 for the full numerics, 1e-3 for the reduced ones), every
scene (finite rods with a hinged, clamped, free and loaded far end, a clamped far end of the semi-infinite rod, a
compressible rod, an inhomogeneous medium), a few media (gallery, a user medium with its own parameter, the geometric
correction), ``states``, ``barrier``, ``branch``, a small sweep and the CLI.

    python benchmarks/golden_calls.py --record        # writes tests/golden/calls.json (before the refactor)
    python benchmarks/golden_calls.py --check         # recomputes and compares (after each change; `make golden`)
    python benchmarks/golden_calls.py --check --against PATH   # compare with another record

A number with an error estimate passes when |new - recorded| <= recorded estimate + new estimate + 1e-12·|value|;
one without (counts, Morse indices, grid sizes, strings, flags) must be equal, and so must the CLI's text output
(wall times replaced by TIME, ``wall_time_s`` dropped from its JSON, floats printed at full precision rounded to 12
digits). Of a result that is "not converged" or "budget exhausted" only that it is unsolved is compared: where its
iteration or its budget stopped depends on the machine and its load (lbfgs at Fig 1 moved 5e-5 in the decay length,
twice its estimate, between two CPUs; on a loaded machine it ran out of its 60 s budget). ``--check`` prints the calls with the largest
|difference| / allowed and exits 1 on any violation.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RECORD = ROOT / "tests" / "golden" / "calls.json"
FIG1 = dict(phi=2.5, eps=0.1, eta=1.0)
FULL_TOL, REDUCED_TOL = 1e-4, 1e-3
SOLUTION_FIELDS = ("energy", "amplitude", "decay_length", "wavenumber", "envelope_prefactor")
#: statuses whose numbers are where an iteration or a budget stopped: only the status is compared
UNSOLVED = ("not converged", "budget exhausted")


def _num(x):
    """A JSON-safe scalar: floats at repr precision, non-finite as a string (compared exactly)."""
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, int) or type(x).__name__.startswith("int"):
        return int(x)
    x = float(x)
    return x if math.isfinite(x) else repr(x)


def _entry(value, error=None):
    """One recorded quantity: its value and, where it has one, its error estimate."""
    value, error = _num(value), _num(error)
    if not isinstance(error, float):
        error = None
    return {"v": value, "e": error}


def solution_values(s, prefix=""):
    """The recorded fields of one Solution (or of a summary dict of one)."""
    d = s if isinstance(s, dict) else s.summary()
    err = d.get("error_estimate") or {}
    out = {prefix + f: _entry(d.get(f), err.get(f)) for f in SOLUTION_FIELDS}
    out[prefix + "solved"] = _entry(d.get("status") not in UNSOLVED)
    for f in ("converged", "status", "grid_points", "domain_length"):
        out[prefix + f] = _entry(d.get(f))
    if d.get("status") in UNSOLVED:  # where an iteration or a budget stopped depends on the machine's speed and load:
        for f in SOLUTION_FIELDS + ("converged", "status", "grid_points", "domain_length"):  # only "solved" is compared
            out[prefix + f]["free"] = True
    return out


def _solve(method, tol, **kw):
    def call():
        import mtlib
        args = {**FIG1, **kw}
        return solution_values(mtlib.solve(method=method, tol=tol, **args))
    return call


def _states():
    import mtlib
    found = mtlib.states(2.5, 0.1, 1.0, tol=1e-3, n_max=4)
    out = {"count": _entry(len(found)), "domain_modes": _entry(found.domain_modes),
           "budget_exhausted": _entry(found.budget_exhausted)}
    for i, s in enumerate(found):
        p = f"state{i}."
        out[p + "energy"] = _entry(s.energy, s.error_estimate["energy"])
        out[p + "amplitude"] = _entry(s.amplitude, s.error_estimate["amplitude"])
        out[p + "morse_index"] = _entry(s.info["morse_index"])
        out[p + "converged"] = _entry(s.converged)
    return out


def _barrier():
    import mtlib
    b = mtlib.barrier(2.5, 0.1, 1.0, tol=1e-3, images=13)
    out = {"height": _entry(b.height, b.height_error), "string_converged": _entry(b.string_converged),
           "budget_exhausted": _entry(b.budget_exhausted)}
    for name in ("ground", "saddle"):
        s = getattr(b, name)
        out[name + ".energy"] = _entry(s.energy, s.error_estimate["energy"])
        out[name + ".amplitude"] = _entry(s.amplitude, s.error_estimate["amplitude"])
    return out


def _branch():
    import mtlib
    br = mtlib.branch("phi", 1.99, 1.9, bounds=(1.9, 2.1), eps=0.1, medium="u**2/2 - a*u**4/4 + u**6/6", a=1.0,
                      length=120.0)
    out = {"n_points": _entry(len(br.points)), "n_folds": _entry(len(br.folds)), "stop": _entry(br.stop),
           "branch_point": _entry(br.branch_point, br.branch_point_error),
           "n_stability_changes": _entry(len(br.stability_changes)), "budget_exhausted": _entry(br.budget_exhausted)}
    for i, f in enumerate(br.folds):
        out[f"fold{i}.value"] = _entry(f["value"], f["error"])
    for i, c in enumerate(br.stability_changes):
        out[f"stability_change{i}.value"] = _entry(c["value"], c["error"])
        out[f"stability_change{i}.morse"] = _entry(f"{c['morse_from']}->{c['morse_to']}")
    return out


def _sweep():
    from mtlib.workflows.sweep import SweepSpec, run
    spec = SweepSpec(grid={"phi": [2.3, 2.5, 2.7]}, fixed={"eps": 0.1, "eta": 1.0, "tol": FULL_TOL},
                     method="newton")
    with tempfile.TemporaryDirectory() as out_dir:
        records = run(spec, out_dir, progress=False)
    out = {"n_records": _entry(len(records))}
    for r in sorted(records, key=lambda r: r["params"]["phi"] if "params" in r else r["result"]["phi"]):
        phi = (r.get("params") or r["result"])["phi"]
        out[f"phi={phi}.record_status"] = _entry(r["status"])
        out.update(solution_values(r["result"], prefix=f"phi={phi}."))
    return out


_TIME = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?\s?m?s\b")
_LONG = re.compile(r"(?<![\w.])[-+]?\d+\.\d{13,}(?:[eE][-+]?\d+)?")
_WALL = re.compile(r"(wall_time_s\W*)[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def _drop_wall(obj):
    """The JSON without its wall times and its schema_version (a key the CLI's JSON gained during issue 29)."""
    if isinstance(obj, dict):
        return {k: _drop_wall(v) for k, v in obj.items() if k not in ("wall_time_s", "schema_version")}
    if isinstance(obj, list):
        return [_drop_wall(v) for v in obj]
    return obj


def _cli(*args):
    def call():
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
        proc = subprocess.run([sys.executable, "-m", "mtlib", *args], capture_output=True, text=True, env=env,
                              cwd=ROOT, timeout=300)
        text = proc.stdout
        if "--json" in args:
            text = json.dumps(_drop_wall(json.loads(text)), ensure_ascii=False, indent=1)
        text = _TIME.sub("TIME", _WALL.sub(r"\1TIME", text))
        # a float printed at full precision differs in its last digits between CPUs (1e-16 relative, measured)
        text = _LONG.sub(lambda m: f"{float(m.group(0)):.12g}", text)
        return {"returncode": _entry(proc.returncode), "stdout": _entry(text)}
    return call


USER = "u**2/2 + a*u**4/4"
PROFILE = {"eta": "1 + 9*exp(-x/5)"}

#: name -> a function returning {quantity: {"v": value, "e": error estimate or None}}
CALLS = {
    # every method at Fig 1
    "newton": _solve("newton", FULL_TOL),
    "cg": _solve("cg", FULL_TOL),
    "lbfgs": _solve("lbfgs", FULL_TOL),
    "variational": _solve("variational", REDUCED_TOL),
    "envelope": _solve("envelope", REDUCED_TOL),
    "asymptotic": _solve("asymptotic", REDUCED_TOL),
    "auto tol=1e-3": _solve("auto", REDUCED_TOL),
    "auto tol=1e-4": _solve("auto", FULL_TOL),
    # every scene (the full numerics)
    "length=40 hinged": _solve("newton", FULL_TOL, length=40.0, far_end="hinged"),
    "length=40 clamped": _solve("newton", FULL_TOL, length=40.0, far_end="clamped"),
    "length=40 free": _solve("newton", FULL_TOL, length=40.0, far_end="free"),
    "length=40 loaded": _solve("newton", FULL_TOL, length=40.0, far_end="loaded"),
    "semi-infinite clamped": _solve("newton", FULL_TOL, far_end="clamped"),
    "stretch_modulus=100": _solve("newton", FULL_TOL, stretch_modulus=100.0),
    "stretch_modulus=100 length=40 clamped": _solve("newton", FULL_TOL, stretch_modulus=100.0, length=40.0,
                                                    far_end="clamped"),
    "profile eta": _solve("newton", FULL_TOL, profile=PROFILE),
    "lbfgs length=40 hinged": _solve("lbfgs", FULL_TOL, length=40.0, far_end="hinged"),
    # media
    "stiffening us=1": _solve("newton", FULL_TOL, medium="stiffening", us=1.0),
    "exponential": _solve("newton", FULL_TOL, medium="exponential"),
    "softening us=2 (refused: subcritical)": _solve("newton", FULL_TOL, medium="softening", us=2.0),
    "user a=0.5": _solve("newton", FULL_TOL, eta=None, medium=USER, a=0.5),
    "geometric": _solve("newton", FULL_TOL, geometric=True),
    "variational user a=0.5": _solve("variational", REDUCED_TOL, eta=None, medium=USER, a=0.5),
    "envelope stiffening us=1": _solve("envelope", REDUCED_TOL, medium="stiffening", us=1.0),
    "asymptotic user a=0.5": _solve("asymptotic", REDUCED_TOL, eta=None, medium=USER, a=0.5),
    "variational geometric": _solve("variational", REDUCED_TOL, geometric=True),
    # workflows
    "states": _states,
    "barrier": _barrier,
    "branch": _branch,
    "sweep phi=2.3,2.5,2.7": _sweep,
    # the CLI (stdout compared exactly)
    "cli solve": _cli("solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1"),
    "cli solve --json": _cli("solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--json"),
    "cli solve variational": _cli("solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "variational",
                                  "--tol", "1e-3"),
    "cli units": _cli("units", "--kappa", "2.2e-23", "--G", "1000", "--eta", "1", "--force-ratio", "1.25"),
    "cli derive": _cli("derive"),
}


def compute(names=None):
    out, times = {}, {}
    for name, call in CALLS.items():
        if names and name not in names:
            continue
        t0 = time.perf_counter()
        try:
            out[name] = call()
        except Exception as exc:  # a call that raises is recorded as such (and must raise the same way again)
            out[name] = {"raised": _entry(f"{type(exc).__name__}: {exc}")}
        times[name] = time.perf_counter() - t0
        print(f"  {name:<40s} {times[name]:6.2f} s", flush=True)
    return out, times


def compare(old: dict, new: dict):
    """Rows (call, quantity, old, new, |diff|, allowed, ratio) and the list of violations."""
    rows, bad = [], []
    for call in old:
        if call not in new:
            bad.append((call, "*", "recorded", "missing", "", "", math.inf))
            continue
        keys = list(old[call]) + [k for k in new[call] if k not in old[call]]
        for key in keys:
            a, b = old[call].get(key), new[call].get(key)
            if a is None or b is None:
                bad.append((call, key, a and a["v"], b and b["v"], "", "", math.inf))
                continue
            va, vb = a["v"], b["v"]
            if a.get("free") and b.get("free"):
                continue
            if isinstance(va, float) and isinstance(vb, float) and (a["e"] is not None or b["e"] is not None):
                diff = abs(vb - va)
                allowed = (a["e"] or 0.0) + (b["e"] or 0.0) + 1e-12 * max(abs(va), abs(vb))
                ratio = diff / allowed if allowed > 0 else (0.0 if diff == 0 else math.inf)
            else:
                same = va == vb and type(va) is type(vb)
                diff, allowed, ratio = (0.0 if same else math.inf), 0.0, (0.0 if same else math.inf)
            row = (call, key, va, vb, diff, allowed, ratio)
            rows.append(row)
            if ratio > 1.0:
                bad.append(row)
    for call in new:
        if call not in old:
            bad.append((call, "*", "missing", "new", "", "", math.inf))
    return rows, bad


def _short(x, n=28):
    s = repr(x) if not isinstance(x, str) else x.replace("\n", "⏎")
    return s if len(s) <= n else s[: n - 1] + "…"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--record", action="store_true", help=f"write {RECORD.relative_to(ROOT)}")
    mode.add_argument("--check", action="store_true", help="recompute and compare with the record")
    ap.add_argument("--against", type=Path, default=RECORD, help="the record to compare with (--check)")
    ap.add_argument("--top", type=int, default=15, help="rows of the table of largest |difference| / allowed")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.record:
        values, _ = compute()
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=ROOT).stdout.strip()
        record = {"commit": commit, "date": datetime.date.today().isoformat(), "calls": values}
        RECORD.parent.mkdir(parents=True, exist_ok=True)
        RECORD.write_text(json.dumps(record, indent=1, ensure_ascii=False) + "\n")
        print(f"recorded {len(values)} calls in {RECORD.relative_to(ROOT)} (commit {commit}) "
              f"in {time.perf_counter() - t0:.1f} s")
        return 0
    record = json.loads(args.against.read_text())
    values, _ = compute()
    rows, bad = compare(record["calls"], values)
    worst = {}
    for row in rows:
        if row[0] not in worst or row[6] > worst[row[0]][6]:
            worst[row[0]] = row
    print(f"\nagainst {args.against} (commit {record['commit']}, {record['date']}): {len(values)} calls, "
          f"{len(rows)} quantities; largest |difference| / allowed of each call:")
    print(f"{'call':<40s} {'quantity':<26s} {'recorded':>28s} {'now':>28s} {'ratio':>9s}")
    for call, key, va, vb, _, _, ratio in sorted(worst.values(), key=lambda r: -r[6])[: args.top]:
        print(f"{call:<40s} {key:<26s} {_short(va):>28s} {_short(vb):>28s} {ratio:9.3g}")
    print(f"({time.perf_counter() - t0:.1f} s)")
    if bad:
        print(f"\nFAILED: {len(bad)} violation(s):")
        for call, key, va, vb, diff, allowed, ratio in bad:
            if isinstance(va, str) and isinstance(vb, str) and "\n" in va + vb:  # a text: its first differing line
                pairs = zip(va.splitlines() + [""], vb.splitlines() + [""])
                n, (la, lb) = next(((i, p) for i, p in enumerate(pairs) if p[0] != p[1]), (-1, (va[-40:], vb[-40:])))
                print(f"  {call} / {key}: line {n + 1}: recorded {la!r}, now {lb!r}")
                continue
            print(f"  {call} / {key}: recorded {_short(va, 60)}, now {_short(vb, 60)} "
                  f"(|diff| {diff}, allowed {allowed})")
        return 1
    print("OK: every number within its error estimates, every text identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
