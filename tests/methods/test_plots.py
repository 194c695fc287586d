"""Solution.plot and Solution.plot_force (issue 31, item 5): each returns the Axes it drew on (a new figure's, or the
one given), with the profile, its envelope and fit window, labels in ℓ0, the method and max|u| ± its error in the
title; the straight rod is a zero line with a note; importing the plots costs no Matplotlib."""
import math
import subprocess
import sys
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from mtlib.analysis.plots import value_with_error  # noqa: E402
from mtlib.methods.solution import Solution  # noqa: E402
from mtlib.model import Params  # noqa: E402

P = Params(phi=2.5, eps=0.1, eta=1.0)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def wave():
    """A synthetic buckled state: 0.8 e^{−x/10} sin x on [0, 100] (decay length 10)."""
    x = np.linspace(0, 100, 2001)
    return Solution.from_profile(P, "demo", x, 0.8 * np.exp(-x / 10) * np.sin(x), np.zeros_like(x), energy=-0.2,
                                 error_estimate={"amplitude": 3e-4, "energy": 1e-6})


@pytest.fixture(scope="module")
def straight():
    return Solution.straight(Params(phi=1.5, eps=0.1, eta=1.0), "demo", np.linspace(0, 50, 501), onset_load=2.0001)


def test_the_profile_plot_draws_u_its_envelope_and_the_fit_window(wave):
    ax = wave.plot()
    assert isinstance(ax, Axes)
    lines = ax.get_lines()
    assert len(lines) == 3  # u and ±envelope
    np.testing.assert_array_equal(lines[0].get_ydata(), wave.u)
    env = wave.envelope_prefactor * np.exp(-wave.x / wave.decay_length)
    np.testing.assert_allclose(lines[1].get_ydata(), env)
    np.testing.assert_allclose(lines[2].get_ydata(), -env)
    assert len(ax.patches) == 1  # the fit window
    assert ax.get_xlabel() == r"$x/\ell_0$" and ax.get_ylabel() == r"$u/\ell_0$"
    assert ax.get_xlim() == pytest.approx((0.0, 6 * wave.decay_length))
    title = ax.get_title()
    assert "demo" in title and f"max|u| = {value_with_error(wave.amplitude, 3e-4)}" in title and "±" in title
    assert "envelope" in ax.get_legend().get_texts()[1].get_text()


def test_the_profile_plot_draws_on_a_given_axes_with_the_style_given(wave):
    fig, (a1, a2) = plt.subplots(1, 2)
    out = wave.plot(a2, envelope=False, xmax=30.0, color="C2", lw=2.0, label="mine")
    assert out is a2 and not a1.get_lines()
    (line,) = a2.get_lines()
    assert line.get_color() == "C2" and line.get_linewidth() == 2.0 and line.get_label() == "mine"
    assert not a2.patches and a2.get_xlim() == (0.0, 30.0)


def test_without_a_decay_length_the_window_is_the_buckled_zone(wave):
    x = wave.x
    u = np.where(x < 20, np.sin(x), 0.0)  # a buckled zone of 20, silent beyond
    s = replace(wave, u=u, decay_length=math.nan, envelope_prefactor=math.nan)
    ax = s.plot()
    assert len(ax.get_lines()) == 1  # no envelope without a decay length
    assert 20.0 <= ax.get_xlim()[1] <= 24.0 + 1e-9


def test_a_solution_not_converged_says_so_in_its_title(wave):
    assert "[not converged]" in replace(wave, status="not converged").plot().get_title()


def test_the_straight_rod_is_a_zero_line_with_a_note(straight):
    ax = straight.plot()
    (line,) = ax.get_lines()
    assert not np.any(line.get_ydata())
    assert "straight rod" in ax.get_title()
    (note,) = ax.texts
    assert "u ≡ 0" in note.get_text() and "2.0001" in note.get_text()
    assert ax.get_xlim() == (0.0, 50.0)


def test_the_force_plot_draws_f_and_the_threshold(wave, straight):
    ax = wave.plot_force()
    F, thr = ax.get_lines()
    assert F.get_ydata()[0] == pytest.approx(P.phi)
    assert set(thr.get_ydata()) == {2.0}
    assert ax.get_ylabel() == r"axial force $F/f_0$"
    fig, given = plt.subplots()
    assert straight.plot_force(given) is given
    np.testing.assert_allclose(given.get_lines()[0].get_ydata(), 1.5)  # no coupling to take the load up: v = 0


def test_value_with_error_gives_the_digits_the_error_allows():
    assert value_with_error(0.65817675123, 4.2e-07) == "0.65817675 ± 4.2e-07"
    assert value_with_error(2.0, 0.0) == "2" and value_with_error(1.5, math.nan) == "1.5"


def test_importing_the_plots_imports_no_matplotlib():
    code = "import sys, mtlib.analysis.plots; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr
