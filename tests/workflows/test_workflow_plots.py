"""States.plot and ArcBranch.plot (issue 31, item 5): each returns the Axes it drew on; every state's profile offset in
energy order, labelled with its energy and Morse index, stable ones told from saddles; a branch's stable segments solid
and unstable ones dashed, its folds marked and labelled with value ± error, its branch point and the straight rod.
(Named apart from tests/methods/test_plots.py: the test directories are no packages, so two files of one name clash.)"""
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

import mtlib  # noqa: E402
from mtlib.methods.solution import Solution  # noqa: E402
from mtlib.model import Params  # noqa: E402
from mtlib.workflows.arclength import ArcBranch  # noqa: E402
from mtlib.workflows.states import States  # noqa: E402

SUB = "u**2/2 - a*u**4/4 + u**6/6"
FOLD_AMPLITUDE = (2 / 3) ** 0.5  # of the synthetic branch phi = 2 - 1.2 a² + 0.9 a⁴: its fold at phi = 1.6


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _state(amp, decay, energy, index, certain=True):
    x = np.linspace(0, 80, 1601)
    return Solution.from_profile(Params(phi=2.5, eps=0.1, eta=1.0), "demo", x, amp * np.exp(-x / decay) * np.sin(x),
                                 np.zeros_like(x), energy=energy, error_estimate={"energy": 1e-6},
                                 info=dict(morse_index=index, index_certain=certain))


@pytest.fixture(scope="module")
def found():
    out = States()
    out += [_state(0.7, 10, -0.22, 0), _state(0.5, 14, -0.10, 1), _state(0.4, 16, -0.07, 2, certain=False)]
    return out


def _synthetic_branch(parameter="phi", branch_point=2.0):
    a = np.linspace(1.1, 0.05, 40)
    lam = 2.0 - 1.2 * a**2 + 0.9 * a**4
    points = [dict(lam=float(v), energy=float(-a_ ** 2 / 2), amplitude=float(a_),
                   morse_index=0 if a_ > FOLD_AMPLITUDE else 1) for v, a_ in zip(lam, a)]
    fold = dict(value=1.6, error=1.4e-5, amplitude=FOLD_AMPLITUDE, on_grids=[1.6, 1.6, 1.6])
    return ArcBranch(parameter=parameter, points=points, folds=[fold], stability_changes=[], branch_point=branch_point,
                     stop="reached the straight rod", length=100.0, spacing=0.1, branch_point_error=1e-4)


def _styled(ax, color, ls):
    return [ln for ln in ax.get_lines() if ln.get_color() == color and ln.get_linestyle() == ls
            and ln.get_marker() in ("None", None, "")]


# ------------------------------------------------------------------ States.plot
def test_every_state_is_drawn_offset_in_energy_order_with_its_energy_and_index(found):
    ax = found.plot(offset=2.0)
    assert isinstance(ax, Axes)
    profiles = [ln for ln in ax.get_lines() if ln.get_label().startswith("state")]
    assert len(profiles) == 3
    for k, (ln, s) in enumerate(zip(profiles, found)):
        np.testing.assert_allclose(ln.get_ydata(), s.u + 2.0 * k)
    assert [ln.get_color() for ln in profiles] == ["C0", "C3", "C3"]  # stable told from the saddles
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 3
    assert texts[0].startswith("E = -0.220000") and "Morse index 0 (stable)" in texts[0]
    assert "Morse index 1 (saddle)" in texts[1] and "Morse index 2? (saddle)" in texts[2]  # ? : the index uncertain
    assert ax.get_xlabel() == r"$x/\ell_0$" and "3 states" in ax.get_title()


def test_the_states_plot_draws_on_a_given_axes_and_says_when_none_was_found(found):
    fig, ax = plt.subplots()
    assert found.plot(ax, xmax=40.0) is ax and ax.get_xlim() == (0.0, 40.0)
    empty = States().plot()
    assert not empty.get_lines() and "no buckled state" in empty.texts[0].get_text()


# ------------------------------------------------------------------ ArcBranch.plot
def test_a_branch_through_a_fold_has_stable_and_unstable_segments_and_a_labelled_fold():
    b = _synthetic_branch()
    ax = b.plot()
    assert isinstance(ax, Axes)
    stable, unstable = _styled(ax, "C0", "-"), _styled(ax, "C3", "--")
    buckled_stable = [ln for ln in stable if ln.get_label() != "straight, stable"]
    assert len(buckled_stable) == 1 and min(buckled_stable[0].get_ydata()) > FOLD_AMPLITUDE - 0.05
    assert any(ln.get_label() == "buckled, unstable" for ln in unstable)
    assert {"straight, stable", "straight, unstable"} <= {ln.get_label() for ln in ax.get_lines()}
    texts = [t.get_text() for t in ax.texts]
    (fold,) = [t for t in texts if t.startswith("fold")]
    assert float(re.search(r"= ([0-9.]+) ±", fold).group(1)) == pytest.approx(1.6, abs=1.4e-5) and "1.4e-05" in fold
    assert any(t.startswith("branch point") and "2.00000 ± 0.0001" in t for t in texts)
    markers = {ln.get_marker() for ln in ax.get_lines()}
    assert {"o", "s"} <= markers  # the fold and the branch point
    assert ax.get_xlabel() == r"load $\varphi$" and ax.get_ylabel() == r"max$|u|/\ell_0$"


def test_a_branch_in_energy_draws_on_a_given_axes_with_the_fold_on_the_branch():
    b = _synthetic_branch(parameter="eps", branch_point=None)
    fig, ax = plt.subplots()
    assert b.plot(ax, y="energy") is ax
    assert ax.get_ylabel() == r"energy $E$" and ax.get_xlabel() == r"$\varepsilon$"
    (fold,) = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert fold.get_ydata()[0] == pytest.approx(-FOLD_AMPLITUDE**2 / 2, rel=1e-3)
    assert not any("straight" in ln.get_label() for ln in ax.get_lines())
    with pytest.raises(ValueError, match="y='wavenumber' is unknown"):
        b.plot(y="wavenumber")


@pytest.mark.slow
def test_a_computed_subcritical_branch_is_drawn_with_both_folds_and_its_branch_point():
    b = mtlib.branch("phi", 2.2, 1.8, eps=0.01, medium=SUB, a=1.0, bounds=(1.8, 2.3), spacing=0.2)
    assert len(b.folds) == 2 and b.branch_point is not None
    ax = b.plot()
    assert _styled(ax, "C0", "-") and _styled(ax, "C3", "--")
    labels = [t.get_text() for t in ax.texts if t.get_text().startswith("fold")]
    values = sorted(float(re.search(r"= ([0-9.]+) ±", t).group(1)) for t in labels)
    for v, f in zip(values, sorted(b.folds, key=lambda f: f["value"])):
        assert abs(v - f["value"]) <= f["error"]
