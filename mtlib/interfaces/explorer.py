"""An interactive explorer: sliders for φ, ε, η and the medium that re-solve and redraw.

``draw(...)`` solves one problem and draws the profile, the force along the rod and the decay
length against ε/η on given axes; ``explorer(...)`` wraps it in ipywidgets sliders. The
variational and envelope methods answer in milliseconds, fast enough to feel live; the full
numerics ("newton") takes a fraction of a second to a few seconds.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> fig, sol = draw(phi=2.5, eps=0.01, eta=1.0, method="variational")
>>> sol.method, round(sol.decay_length, 2)
('variational', 31.72)
"""
from __future__ import annotations

import numpy as np

from ..analysis import profile as analysis
from ..methods import registry
from ..model import parse

#: media offered by the explorer
MEDIA = ("quartic", "stiffening")


def offered_methods() -> list[str]:
    """The methods in the menu: the interactive ones (milliseconds) first, then the full numerics."""
    ms = registry.methods()
    return [m.name for m in ms if m.interactive] + [m.name for m in ms if m.family == "full"][:1]


def draw(phi=2.5, eps=0.01, eta=1.0, medium="quartic", us=1.4, method=None, fig=None, scene=None, **own):
    """Solve and draw three panels: u(x) with its envelope, the force F(x), Λ against ε/η.

    ``own``: the values of the medium's own parameters (``medium="u**2/2 + a*u**6/6", a=1.0``); ``scene``: a
    :class:`mtlib.model.Scene` (a finite rod, its far end, ...; the method treats it or says why not).
    Returns (figure, Solution). Bad parameters raise ValueError as everywhere in mtlib.
    """
    import matplotlib.pyplot as plt

    method = method or offered_methods()[0]
    m = parse(medium)
    given = {k: val for k, val in (("eta", eta), ("us", us)) if k in m.parameters}
    given.update({k: val for k, val in own.items() if k in m.own_parameters})
    if scene is not None and not scene.is_default():
        given["scene"] = scene
    sol = registry.solve(phi=phi, eps=eps, medium=medium, method=method, **given)
    if fig is None:
        fig = plt.figure(figsize=(10, 6.5))
    fig.clear()
    ax_u, ax_f, ax_l = fig.add_subplot(2, 2, (1, 2)), fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)
    title = f"{method}: φ={phi:g}, ε={eps:g}, " + (f"η={eta:g}" if medium == "quartic" else
                                                 f"{medium}, " + ", ".join(f"{k}={v:g}" for k, v in given.items()))
    if sol.info.get("state") == "straight":
        ax_u.set_title(title + " — straight rod (below onset)")
        for ax in (ax_u, ax_f, ax_l):
            ax.axhline(0, color="k", lw=0.8)
        return fig, sol
    xmax = min(sol.domain_length, 6 * sol.decay_length)
    ax_u.plot(sol.x, sol.u, lw=0.9)
    env = sol.envelope_prefactor * np.exp(-sol.x / sol.decay_length)
    ax_u.plot(sol.x, env, "k", lw=0.7)
    ax_u.plot(sol.x, -env, "k", lw=0.7)
    ax_u.set_xlim(0, xmax)
    ax_u.set_xlabel(r"$x/\ell_0$")
    ax_u.set_ylabel("$u$")
    ax_u.set_title(f"{title}  —  max|u| = {sol.amplitude:.3g}, Λ = {sol.decay_length:.3g}", fontsize=10)
    force = analysis.axial_force(sol.x, sol.v, phi, eps)
    ax_f.plot(sol.x, force, color="C3")
    ax_f.axhline(2, color="k", lw=0.6, ls=":")
    ax_f.set_xlim(0, xmax)
    ax_f.set_xlabel(r"$x/\ell_0$")
    ax_f.set_ylabel(r"force $F/f_0$")
    eta_eff = sol.params.eta_effective
    r = np.geomspace(1e-4, 0.3, 50)
    ax_l.loglog(r, np.sqrt(12 / r), "k--", lw=0.8, label=r"$\sqrt{12\eta/\varepsilon}$")
    if eta_eff > 0:  # a medium without a quartic first term has no ε/η_eff
        ax_l.loglog([eps / eta_eff], [sol.decay_length], "o", color="C0", label="this solution")
    ax_l.set_xlabel(r"$\varepsilon/\eta_{\rm eff}$")
    ax_l.set_ylabel(r"decay length $\Lambda$")
    ax_l.legend(fontsize=8)
    fig.tight_layout()
    return fig, sol


def explorer(phi=2.5, eps=0.01, eta=1.0, medium="quartic", us=1.4, method=None, **own):
    """ipywidgets sliders around :func:`draw` (log sliders for ε and η, one slider per parameter of the
    medium's own, starting at ``own``'s values); returns the widget."""
    import ipywidgets as w
    import matplotlib.pyplot as plt

    out = w.Output()
    state = {"sol": None}
    controls = dict(
        phi=w.FloatSlider(value=phi, min=1.5, max=5.0, step=0.01, description="φ", continuous_update=False),
        eps=w.FloatLogSlider(value=eps, base=10, min=-4, max=-0.5, step=0.05, description="ε", continuous_update=False),
        eta=w.FloatLogSlider(value=eta, base=10, min=-0.5, max=2.5, step=0.05, description="η", continuous_update=False),
        medium=w.Dropdown(options=tuple(dict.fromkeys(MEDIA + (medium,))), value=medium, description="medium"),
        us=w.FloatSlider(value=us, min=0.8, max=3.0, step=0.05, description="us", continuous_update=False),
        method=w.Dropdown(options=offered_methods(), value=method or offered_methods()[0], description="method"),
    )
    for name in parse(medium).own_parameters:
        val = float(own.get(name, 1.0))
        span = 2 * abs(val) + 1.0
        controls[name] = w.FloatSlider(value=val, min=val - span, max=val + span, step=span / 200, description=name,
                                       continuous_update=False)
    message = w.HTML()
    scene_controls = scene_widgets(w)

    def redraw(_=None):
        # a new figure each time, handed to the Output widget as data from the kernel side: no reliance on the
        # inline backend's show() (which closes a reused figure) or on the frontend capturing a `with out:` block
        try:
            fig, sol = draw(**{k: c.value for k, c in controls.items()},
                            scene=scene_of({k: c.value for k, c in scene_controls.items()}))
        except ValueError as exc:  # bad combinations are explained, not raised into the UI
            message.value = f"<b>cannot solve:</b> {exc}"
            return
        state["sol"] = sol
        message.value = f"{sol.method}: {sol.wall_time_s * 1e3:.0f} ms; {sol.message[:120]}"
        out.outputs = ()
        out.append_display_data(fig)
        plt.close(fig)

    for c in list(controls.values()) + list(scene_controls.values()):
        c.observe(redraw, names="value")
    redraw()
    out.state = state  # the last Solution drawn (for tests and for the curious)
    rows = [w.HBox([controls["phi"], controls["eps"], controls["eta"]]),
            w.HBox([controls["medium"], controls["us"], controls["method"]])]
    own_sliders = [c for k, c in controls.items() if k in parse(medium).own_parameters]
    return w.VBox(rows + ([w.HBox(own_sliders)] if own_sliders else []) + [w.HBox(list(scene_controls.values())),
                                                                         message, out])


#: a scene control's entry for a field left out (the paper's rod)
PAPER = "(paper's)"


def scene_widgets(w) -> dict:
    """One control per scene field the command line can spell, generated from :class:`mtlib.model.Scene`'s declarations:
    a menu of its values for a field with choices, else a text box (empty: the paper's)."""
    from dataclasses import fields

    from ..model import Scene

    out = {}
    for f in fields(Scene):
        meta = f.metadata
        if not meta["cli"]:
            continue
        if meta["choices"]:
            out[f.name] = w.Dropdown(options=(PAPER,) + tuple(meta["choices"]), value=PAPER, description=f.name)
        else:
            out[f.name] = w.Text(value="", placeholder=PAPER, description=f.name, continuous_update=False)
    return out


def scene_of(values: dict):
    """The :class:`mtlib.model.Scene` of the scene controls' values (an empty entry is the paper's; a number is parsed
    as the field's kind); a bad entry is the Scene's ValueError, saying what is allowed."""
    from dataclasses import fields

    from ..model import Scene

    kinds = {f.name: f.metadata["kind"] for f in fields(Scene)}
    given = {}
    for name, value in values.items():
        if value in ("", PAPER, None):
            continue
        try:
            given[name] = kinds[name](value)
        except ValueError:
            raise ValueError(f"scene field {name}={value!r} is not a {kinds[name].__name__}") from None
    return Scene.from_keywords(given)[0]

