"""A medium's own parameters: every name other than u, through the API, the command line, derive and sweeps."""
import json
import subprocess
import sys

import pytest

import mtlib
from mtlib.model import Params
from mtlib.workflows.sweep import SweepSpec, run

OWN = "u**2/2 + a*u**4/4"


def test_a_parameter_of_its_own_is_the_quartic_eta_when_it_plays_that_role():
    own = mtlib.solve(phi=2.5, eps=0.1, medium=OWN, a=0.7, tol=1e-6)
    ref = mtlib.solve(phi=2.5, eps=0.1, eta=0.7, tol=1e-6)
    assert own.amplitude == pytest.approx(ref.amplitude, rel=1e-10)
    assert own.summary()["a"] == 0.7 and Params.from_dict(own.params.as_dict()) == own.params


@pytest.mark.parametrize("kw, match", [({}, "needs its parameter"), ({"a": float("nan")}, "not finite"),
                                       ({"a": "x"}, "not a number"), ({"a": 1.0, "b": 2.0}, "not used by medium")])
def test_own_parameters_are_validated_like_every_parameter(kw, match):
    with pytest.raises(ValueError, match=match):
        Params(phi=2.5, eps=0.1, medium=OWN, medium_params=kw)


def test_reserved_names_and_odd_media_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="may not be named"):
        Params(phi=2.5, eps=0.1, medium="u**2/2 + tol*u**4", medium_params={"tol": 1.0})
    with pytest.raises(ValueError, match="not even"):
        Params(phi=2.5, eps=0.1, medium="u**2/2 + u**3")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "mtlib", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_the_command_line_takes_param_and_derive_prints_the_laws(capsys):
    from mtlib.interfaces.cli import main

    assert main(["solve", "--phi", "2.5", "--eps", "0.1", "--medium", OWN, "--param", "a=0.7", "--tol", "1e-3",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["a"] == 0.7
    assert main(["derive", "--medium", "u**2/2 + u**6/6", "--json"]) == 0
    laws = json.loads(capsys.readouterr().out)
    assert laws["exponent"] == "1/4" and laws["tail"] == "finite zone"
    # as a user meets it: a separate process, one line and exit 2 for a missing parameter
    r = _cli("solve", "--phi", "2.5", "--eps", "0.1", "--medium", OWN)
    assert r.returncode == 2 and "needs its parameter(s) ['a']" in r.stderr and "Traceback" not in r.stderr


def test_a_parameter_of_the_medium_is_a_sweep_axis(tmp_path):
    spec = SweepSpec(grid={"a": [0.5, 1.0]}, fixed={"phi": 2.5, "eps": 0.1, "medium": OWN}, method="newton",
                     name="own")
    records = run(spec, tmp_path)
    assert [r["status"] for r in records] == ["ok", "ok"]
    assert records[1]["result"]["amplitude"] == pytest.approx(mtlib.solve(phi=2.5, eps=0.1, eta=1.0).amplitude,
                                                              rel=1e-10)
    with pytest.raises(ValueError, match="unknown"):
        SweepSpec(grid={"c": [1.0]}, fixed={"phi": 2.5, "eps": 0.1, "medium": OWN})


def test_continuation_takes_the_medium_parameters_by_name():
    from mtlib.workflows.warm import load_predictor, solve_warm

    steps = list(solve_warm("newton", [dict(phi=2.3), dict(phi=2.5)], predictor=load_predictor, eps=0.1, medium=OWN,
                            a=0.7))
    direct = mtlib.solve(phi=2.5, eps=0.1, medium=OWN, a=0.7)
    assert steps[-1].start == "rescaled previous" and steps[-1].warm
    assert steps[-1].solution.amplitude == pytest.approx(direct.amplitude, abs=2 * direct.error_estimate["amplitude"])
