"""The explorer redraws on every change: each slider move replaces the Output widget's figure (kernel side) and
the Solution it shows; a bad combination is explained in the message line, not raised."""
import pytest
import matplotlib

matplotlib.use("Agg")

from mtlib.interfaces.explorer import explorer  # noqa: E402


def _parts(box):
    sliders = {c.description: c for row in box.children if hasattr(row, "children") for c in row.children
               if hasattr(c, "description")}
    return sliders, box.children[-2], box.children[-1]


def test_each_change_redraws_with_the_new_parameters():
    box = explorer(phi=2.5, eps=0.01, eta=1.0, method="variational")
    sliders, message, out = _parts(box)
    first = out.outputs
    assert len(first) == 1 and out.state["sol"].params.phi == 2.5
    sliders["φ"].value = 3.2
    assert out.state["sol"].params.phi == 3.2 and len(out.outputs) == 1 and out.outputs is not first
    assert "variational" in message.value


@pytest.mark.slow
def test_a_medium_of_its_own_gets_a_slider_per_parameter_and_bad_values_are_explained():
    box = explorer(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4 + b*u**6/6", method="envelope", a=0.5, b=0.2)
    sliders, message, out = _parts(box)
    assert {"a", "b"} <= set(sliders)
    sliders["b"].value = 0.4
    assert dict(out.state["sol"].params.medium_params)["b"] == 0.4
    sliders["a"].value = -1.2   # the first nonlinear term softens: refused with the reason, the last figure stays
    assert "cannot solve" in message.value and "softens" in message.value and len(out.outputs) == 1


def test_the_scene_controls_follow_the_scene_declarations_and_reach_the_solve():
    """One control per scene field the command line spells (from mtlib.model.Scene's declarations); a finite clamped
    rod set there is the one solved (the full numerics), and a method that treats only the paper's rod says why."""
    from dataclasses import fields

    from mtlib.model import Scene

    box = explorer(phi=2.5, eps=0.1, eta=1.0, method="newton")
    sliders, message, out = _parts(box)
    assert {f.name for f in fields(Scene) if f.metadata["cli"]} <= set(sliders)
    sliders["length"].value = "40"
    sliders["far_end"].value = "clamped"
    assert out.state["sol"].info["problem"] == "clamped_end" and out.state["sol"].domain_length == 40.0
    sliders["length"].value = "forty"
    assert "cannot solve" in message.value and "length" in message.value
