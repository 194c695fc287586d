"""A scene field is its declaration: the command line's flags, the sweep's axes, the words of a refusal, the keywords
and ``info`` follow the declarations of :class:`mtlib.model.scene.Scene` for every field; :class:`mtlib.Problem`
holds the parameters and the scene whole, and every entry point takes it."""
from dataclasses import fields

import numpy as np
import pytest

import mtlib
from mtlib.interfaces.cli import build_parser
from mtlib.methods import registry
from mtlib.methods.full.discretisation import Discretisation
from mtlib.model import Params, Problem, Scene
from mtlib.model.scene import SCENE_AXES, SCENE_FIELDS
from mtlib.workflows.sweep import SweepSpec

#: a value of every field (a test of a new field starts by adding its own here: the test below fails without it)
SAMPLE = {"length": 40.0, "far_end": "clamped", "stretch_modulus": 10.0, "profile": {"eta": "1 + x/100"}}


def test_every_field_has_a_sample():
    assert set(SCENE_FIELDS) == set(SAMPLE)


@pytest.mark.parametrize("command", ["solve", "states", "branch"])
def test_the_command_line_offers_a_flag_for_every_field_it_can_spell(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    flags = {opt for a in sub._actions for opt in a.option_strings}
    for f in fields(Scene):
        assert (("--" + f.name.replace("_", "-")) in flags) == f.metadata["cli"], f.name


def test_the_flags_reach_the_scene():
    parser = build_parser()
    args = parser.parse_args(["solve", "--phi", "2.5", "--eps", "0.1", "--length", "40", "--far-end", "clamped",
                              "--stretch-modulus", "10"])
    from mtlib.interfaces.cli import _scene_keywords

    assert Scene(**_scene_keywords(args)) == Scene(length=40.0, far_end="clamped", stretch_modulus=10.0)


@pytest.mark.parametrize("name", SCENE_FIELDS)
def test_every_field_is_said_in_words_and_refused_by_the_papers_methods(name):
    value = SAMPLE[name]
    scene = Scene(**{name: value, **({"length": 40.0} if name == "far_end" else {})})
    assert scene.parts(), name
    why = registry.paper_scene_only(scene)
    assert why and "use method" in why and "newton" in why
    assert Scene(**scene.keywords()) == scene
    info = scene.info()
    assert (name in info) == (name not in ("length", "far_end"))


@pytest.mark.parametrize("name", SCENE_AXES)
def test_every_numeric_field_is_a_sweep_axis(name):
    spec = SweepSpec(name="t", grid={name: [SAMPLE[name]]}, fixed={"phi": 2.5, "eps": 0.1, "eta": 1.0},
                     method=registry.names()[0])
    assert spec.points() == [{"phi": 2.5, "eps": 0.1, "eta": 1.0, name: SAMPLE[name]}]


def test_a_sweep_refuses_a_field_given_both_as_option_and_axis():
    with pytest.raises(ValueError, match="give each once"):
        SweepSpec(name="t", grid={"length": [40.0]}, fixed={"phi": 2.5, "eps": 0.1}, options={"length": 60.0})


def test_a_discretisation_of_the_scene_is_that_of_its_low_level_spelling():
    p = Params(phi=2.5, eps=0.1, eta=1.0)
    a = Discretisation(p, 30.0, 60, Scene(far_end="clamped", stretch_modulus=5.0))
    b = Discretisation(p, 30.0, 60, "clamped_end", stretch_modulus=5.0)
    y = 0.1 * np.sin(np.arange(a.size))
    assert a.problem == b.problem == "clamped_end" and a.energy(y) == b.energy(y)
    assert a.like(intervals=120).N == 120 and a.like(intervals=120).scene == a.scene


def test_a_problem_is_the_same_answer_as_its_keywords():
    kw = dict(phi=2.5, eps=0.1, eta=1.0, length=40.0, far_end="clamped")
    a = mtlib.solve(Problem(**kw), tol=1e-3)
    b = mtlib.solve(**kw, tol=1e-3)
    assert a.energy == b.energy and np.array_equal(a.u, b.u) and a.info["problem"] == "clamped_end"
    assert Problem(**Problem(**kw).keywords()) == Problem(**kw)
    assert Problem(**kw).replace(phi=3.0, length=60.0) == Problem(**dict(kw, phi=3.0, length=60.0))


def test_a_problem_takes_a_medium_and_its_own_parameters():
    p = Problem(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", a=0.5)
    assert dict(p.params.medium_params) == {"a": 0.5} and p.scene.is_default()
    with pytest.raises(ValueError, match="unknown parameter"):
        Problem(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", b=0.5)
    with pytest.raises(ValueError, match="named like a scene field"):
        Problem(phi=2.5, eps=0.1, medium="u**2/2 + length*u**4/4", length=40.0)


def test_a_problem_refuses_a_parameter_or_scene_beside_it():
    p = Problem(phi=2.5, eps=0.1, eta=1.0)
    with pytest.raises(ValueError, match="not beside it"):
        mtlib.solve(p, eps=0.2)
    with pytest.raises(ValueError, match="not beside it"):
        mtlib.solve(p, length=40.0)
    with pytest.raises(ValueError, match="not beside it"):
        mtlib.states(p, far_end="clamped")
    with pytest.raises(ValueError, match="not beside it"):
        mtlib.branch("phi", 2.5, 2.6, p, eps=0.1)


@pytest.mark.slow
def test_states_barrier_and_branch_take_a_problem():
    p = Problem(phi=2.5, eps=0.1, eta=1.0, length=40.0, far_end="clamped")
    found = mtlib.states(p, n_max=2, tol=1e-3)
    ground = mtlib.solve(p, tol=1e-3)
    assert abs(found[0].energy - ground.energy) <= found[0].error_estimate["energy"] + ground.error_estimate["energy"]
    b = mtlib.branch("phi", 2.5, 2.6, p, max_points=3)
    assert b.length == 40.0 and b.points[0]["lam"] == 2.5
    assert b.points == mtlib.branch("phi", 2.5, 2.6, eps=0.1, eta=1.0, length=40.0, far_end="clamped",
                                    max_points=3).points
