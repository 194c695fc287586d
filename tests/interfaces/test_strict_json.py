"""``--json`` prints strict JSON (RFC 8259): no NaN, no Infinity; a non-finite number is null."""
import json
import subprocess
import sys

import pytest


def _strict(text):
    def refuse(name):
        raise AssertionError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


def _mtlib(*argv):
    out = subprocess.run([sys.executable, "-m", "mtlib", *argv], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.mark.slow
def test_units_json_is_strict_and_an_eta_whose_beta_would_overflow_is_refused():
    data = _strict(_mtlib("units", "--kappa", "2.2e-23", "--G", "1", "--eta", "1e100", "--json"))
    assert data["eta"] == 1e100 and data["beta"] > 0  # the largest eta Params allows: beta finite
    # eta = 1e308 (beta = eta α⊥/ℓ0² would overflow a double) is outside Params' bounds: refused, not a null
    out = subprocess.run([sys.executable, "-m", "mtlib", "units", "--kappa", "2.2e-23", "--G", "1", "--eta", "1e308",
                          "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "eta" in out.stderr and out.stdout == ""


@pytest.mark.slow
def test_a_straight_rod_solve_json_is_strict_with_undefined_lengths_as_null():
    data = _strict(_mtlib("solve", "--phi", "1.5", "--eps", "0.1", "--eta", "1", "--method", "asymptotic", "--json"))
    assert data["info"]["state"] == "straight" and data["amplitude"] == 0.0
    assert data["decay_length"] is None and data["wavenumber"] is None  # NaN for a straight rod


@pytest.mark.parametrize("value, expected", [
    (float("nan"), None), (float("inf"), None), (-float("inf"), None), (1.5, 1.5),
    ({"a": [float("nan"), (1.0, float("inf"))]}, {"a": [None, [1.0, None]]}),
])
def test_non_finite_numbers_become_null(value, expected):
    from mtlib.io import dumps_strict as _dumps

    assert _strict(_dumps(value)) == expected


def test_every_json_object_starts_with_its_schema_version(capsys):
    from mtlib.interfaces import cli

    for argv in (["solve", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--method", "asymptotic", "--json"],
                 ["units", "--kappa", "2.2e-23", "--G", "1000", "--json"],
                 ["states", "--phi", "2.5", "--eps", "0.1", "--eta", "1", "--n-max", "1", "--tol", "1e-2", "--json"],
                 ["branch", "phi", "2.5", "2.6", "--eps", "0.1", "--eta", "1", "--length", "40", "--json"]):
        assert cli.main(argv) == 0
        out = capsys.readouterr().out
        data = json.loads(out)
        assert list(data)[0] == "schema_version" and data["schema_version"] == cli.JSON_SCHEMA == 1, argv
