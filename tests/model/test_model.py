"""Parameters: validation of every bad input, immutability, media."""
import math

import pytest
import sympy as sp

from mtlib.model import MEDIA, Params, model_terms, parse_medium, shortening_density, u


def test_valid_parameters_are_floats_and_frozen():
    p = Params(phi=2, eps=0.1, eta=1)
    assert (p.phi, p.eps, p.eta) == (2.0, 0.1, 1.0) and isinstance(p.phi, float)
    with pytest.raises(Exception):
        p.phi = 3.0  # immutable


@pytest.mark.parametrize("kwargs, name", [
    (dict(phi=float("nan"), eps=0.1, eta=1), "phi"),
    (dict(phi=math.inf, eps=0.1, eta=1), "phi"),
    (dict(phi=-0.5, eps=0.1, eta=1), "phi"),
    (dict(phi=2.5, eps=-1e-3, eta=1), "eps"),
    (dict(phi=2.5, eps=float("nan"), eta=1), "eps"),
    (dict(phi=2.5, eps=math.inf, eta=1), "eps"),
    (dict(phi=2.5, eps=0.1, eta=0.0), "eta"),
    (dict(phi=2.5, eps=0.1, eta=-1.0), "eta"),
    (dict(phi=2.5, eps=0.1, eta=float("nan")), "eta"),
    (dict(phi=2.5, eps=0.1), "eta"),  # required by the quartic medium
    (dict(phi=2.5, eps=0.1, medium="stiffening"), "us"),
    (dict(phi=2.5, eps=0.1, medium="stiffening", us=0.0), "us"),
    (dict(phi=2.5, eps=0.1, medium="stiffening", us=-1.4), "us"),
    (dict(phi="two", eps=0.1, eta=1), "phi"),
])
def test_bad_input_names_parameter_value_and_range(kwargs, name):
    with pytest.raises(ValueError) as err:
        Params(**kwargs)
    msg = str(err.value)
    assert f"parameter {name}" in msg and "allowed" in msg


@pytest.mark.parametrize("medium", ["plastic", "u**2", "u**2/2 + k*u**4", "u + u**2/2", "1 + u**2/2", "u**2/2 +"])
def test_unknown_or_badly_normalised_medium_is_rejected(medium):
    with pytest.raises(ValueError, match="medium"):
        Params(phi=2.5, eps=0.1, eta=1, medium=medium)


def test_user_medium_and_its_effective_eta():
    p = Params(phi=2.5, eps=0.1, eta=2.0, medium="u**2/2 + eta*u**4/4 + u**6/6")
    assert p.eta_effective == pytest.approx(2.0)
    assert "medium" in model_terms(p)


def test_stiffening_small_u_is_quartic_with_eta_2_over_us2():
    p = Params(phi=3.5, eps=0.01, medium="stiffening", us=1.4)
    assert p.eta_effective == pytest.approx(2 / 1.4**2, rel=1e-12)
    # inside |u| < us the paper's |…| form is ½u²/(1 − u²/us²), which diverges at |u| = us
    w = sp.lambdify(u, MEDIA["stiffening"].expression.subs(sp.Symbol("u_s", positive=True), 1.4))
    for val in (-1.3, -0.5, 0.1, 0.9, 1.39):
        assert w(val) == pytest.approx(0.5 * val**2 / (1 - val**2 / 1.4**2), rel=1e-12)


def test_terms_come_from_the_model():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    assert set(model_terms(p)) == {"bending", "foundation", "nonlinearity", "coupling"}
    assert shortening_density(Params(phi=1, eps=0.1, eta=1, geometric=True)) != shortening_density(p)
    assert parse_medium("quartic") == MEDIA["quartic"].expression


def test_perturbed_inputs_move_every_parameter_by_about_1e_14_and_only_once():
    """MTLIB_PERTURB_INPUTS=1 (make test-portable's notebook pass): each nonzero parameter moves by at most 2^-46
    relative, and rebuilding a Params (dataclasses.replace, from_dict) does not move it again."""
    import ast
    import os
    import subprocess
    import sys

    code = ("import dataclasses; from mtlib.model import Params; "
            "p = Params(phi=2.5, eps=0.1, eta=1.0, medium='u**2/2 + a*u**4/4', medium_params={'a': 0.5}); "
            "q = dataclasses.replace(Params.from_dict(p.as_dict()), phi=p.phi); "
            "print(repr((p.phi, p.eps, p.medium_params[0][1], q == p, Params(phi=0.0, eps=0.0, eta=1.0).phi)))")
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, MTLIB_PERTURB_INPUTS="1"),
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    phi, eps, a, same, zero = ast.literal_eval(out.stdout.strip())
    assert phi != 2.5 and eps != 0.1 and a != 0.5 and same and zero == 0.0
    assert max(abs(phi / 2.5 - 1), abs(eps / 0.1 - 1), abs(a / 0.5 - 1)) <= 2.0**-46
