"""The scene every method reads (mtlib.Scene): its keywords, their checks, and the refusal of the methods that
treat only the paper's rod."""
import math

import pytest

import mtlib
from mtlib.methods import registry
from mtlib.model.scene import Scene

KW = dict(phi=2.5, eps=0.1, eta=1.0, tol=1e-3)


def test_keywords_problem_and_scene_describe_the_same_rod():
    a = mtlib.solve(**KW, length=60.0, far_end="clamped")
    with pytest.warns(DeprecationWarning, match="give far_end='clamped'"):  # the old spelling, for one release
        b = mtlib.solve(**KW, problem="clamped_end", length=60.0)
    c = mtlib.solve(**KW, scene=Scene(length=60.0, far_end="clamped"))
    assert a.info["problem"] == "clamped_end" and a.energy == b.energy == c.energy
    d = mtlib.solve(**KW)  # the default scene: the paper's semi-infinite rod, every result unchanged
    with pytest.warns(DeprecationWarning, match="give far_end='hinged'"):
        assert mtlib.solve(**KW, scene=Scene()).energy == d.energy == mtlib.solve(**KW, problem="one_end").energy


def test_the_deprecation_names_the_line_that_wrote_problem():
    with pytest.warns(DeprecationWarning) as record:
        mtlib.solve(**KW, problem="symmetric", length=60.0)
    assert record[0].filename == __file__


@pytest.mark.parametrize("kw, match", [
    (dict(far_end="sliding", length=60.0), "far_end=.sliding. is unknown"),
    (dict(far_end="free"), "needs the rod.s length"),
    (dict(length=10.0), r"length >= 8π"),
    (dict(length=-1.0), "length"),
    (dict(length=math.nan), "length"),
    (dict(problem="nope"), "problem='nope' is unknown"),
    (dict(problem="symmetric", far_end="clamped", length=60.0), "disagree"),
    (dict(problem="clamped_end", far_end="free", length=60.0), "disagree"),
    (dict(scene=Scene(), length=60.0), "not both"),
    (dict(scene="a rod"), "must be a mtlib.Scene"),
    (dict(stretch_modulus=0.0), "stretch_modulus"),
    (dict(profile="eta=2"), "must be a dict"),
])
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # problem=, the old spelling of far_end=
def test_bad_scenes_are_refused_with_what_to_change(kw, match):
    with pytest.raises(ValueError, match=match):
        mtlib.solve(**KW, **kw)


@pytest.mark.parametrize("method", ["variational", "asymptotic", "envelope"])
@pytest.mark.parametrize("kw, part, treat", [
    (dict(length=60.0, far_end="clamped"), "a finite rod", "newton, cg, lbfgs, auto"),
    (dict(stretch_modulus=10.0), "a compressible rod", "newton, cg, lbfgs, auto"),
    (dict(far_end="loaded"), "pushed at both ends", "newton, cg, lbfgs, auto")])
def test_methods_of_the_paper_s_rod_refuse_other_scenes_naming_those_that_treat_them(method, kw, part, treat):
    with pytest.raises(ValueError, match=f"{part}.*use method {treat}"):
        mtlib.solve(**KW, method=method, **kw)


def test_a_hinged_length_is_the_envelope_s_own_truncation_and_the_others_refuse_it():
    for method in ("variational", "asymptotic"):
        with pytest.raises(ValueError, match="a finite rod.*use method newton, cg, lbfgs, envelope, auto"):
            mtlib.solve(**KW, method=method, length=200.0)
    assert mtlib.solve(**KW, method="envelope", length=200.0).domain_length == 200.0


def test_every_registered_method_declares_its_scenes():
    finite = Scene(length=60.0)
    treat = [m.name for m in registry.methods() if m.scenes(finite) is None]
    assert treat == ["newton", "cg", "lbfgs", "envelope", "auto"]
    clamped = Scene(length=60.0, far_end="clamped")
    assert [m.name for m in registry.methods() if m.scenes(clamped) is None] == ["newton", "cg", "lbfgs", "auto"]
    assert all(m.scenes(Scene()) is None for m in registry.methods())
