"""One problem, whole: the parameters (load, coupling, medium and its own parameters) and the scene (the rod's length,
far end, compressibility, a medium varying along it), immutable, passed whole to every method and workflow.

>>> p = Problem(phi=2.5, eps=0.1, eta=1.0, length=40.0, far_end="clamped")
>>> p.params.phi, p.scene.far_end, p.replace(phi=3.0).params.phi, p.replace(length=60.0).scene.length
(2.5, 'clamped', 3.0, 60.0)
>>> Problem(phi=2.5, eps=0.1, medium="u**2/2 + a*u**4/4", a=0.5).keywords()
{'phi': 2.5, 'eps': 0.1, 'medium': 'u**2/2 + a*u**4/4', 'a': 0.5}
>>> Problem(phi=2.5, eps=0.1, eta=1.0, lenght=40.0)
Traceback (most recent call last):
...
ValueError: unknown parameter(s) ['lenght'] for medium 'quartic'; allowed: its own parameters (none), or a scene field (length, far_end, stretch_modulus, profile)
"""
from __future__ import annotations

from dataclasses import dataclass
from dataclasses import replace as _replace

from .params import PARAMETER_FIELDS, Params
from .scene import SCENE_FIELDS, Scene

__all__ = ["Problem"]

#: the keyword defaults of a problem's parameters, as :func:`mtlib.solve` spells them
_DEFAULTS = dict(eta=None, medium="quartic", us=None, geometric=False)


@dataclass(frozen=True, init=False)
class Problem:
    """The parameters and the scene of one problem.

    Parameters
    ----------
    params : Params, optional
        The parameters, validated; or give them by keyword: ``phi``, ``eps``, ``eta``, ``medium``, ``us``,
        ``geometric`` and the medium's own parameters by name, as :func:`mtlib.solve` takes them.
    scene : Scene, optional
        The scene; or give its fields by keyword: ``length``, ``far_end``, ``stretch_modulus``, ``profile``. Left out:
        the paper's semi-infinite, inextensible rod in a uniform medium.

    Raises
    ------
    ValueError
        A bad parameter or scene field (naming it and what is allowed), a keyword that is neither, or a medium whose own
        parameter is named like a scene field.
    """

    params: Params
    scene: Scene

    def __init__(self, params: Params | None = None, scene: Scene | None = None, **keywords):
        fields_given = {k: keywords.pop(k) for k in SCENE_FIELDS if k in keywords}
        if scene is not None and fields_given:
            raise ValueError(f"give either scene= or {sorted(fields_given)}, not both")
        if scene is not None and not isinstance(scene, Scene):
            raise ValueError(f"option scene={scene!r} must be a mtlib.Scene")
        if params is None:
            params = _params_of(keywords)
        elif keywords:
            raise ValueError(f"give either params= or {sorted(keywords)}, not both")
        elif not isinstance(params, Params):
            raise ValueError(f"option params={params!r} must be a mtlib.Params")
        if scene is None:
            scene, _ = Scene.from_keywords(fields_given)
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "scene", scene)

    def replace(self, **changes) -> "Problem":
        """This problem with some parameters (``phi``, a medium's own ``a``, ...) or scene fields changed."""
        scene_changes = {k: changes.pop(k) for k in SCENE_FIELDS if k in changes}
        keywords = dict(self.parameter_keywords(), **changes)
        scene = _replace(self.scene, **scene_changes) if scene_changes else self.scene
        return Problem(_params_of(keywords), scene)

    def parameter_keywords(self) -> dict:
        """The parameters as :func:`mtlib.solve`'s keywords (the medium's own by name; defaults left out)."""
        p = self.params
        out = {k: getattr(p, k) for k in PARAMETER_FIELDS if k in ("phi", "eps") or getattr(p, k) != _DEFAULTS[k]}
        return dict(out, **dict(p.medium_params))

    def keywords(self) -> dict:
        """Every keyword that builds this problem again: ``Problem(**p.keywords()) == p`` (JSON-ready)."""
        return dict(self.parameter_keywords(), **self.scene.keywords())


def _params_of(keywords: dict) -> Params:
    """Params from :func:`mtlib.solve`'s keywords: the named parameters, and the medium's own by name."""
    from .medium import parse

    given = dict(_DEFAULTS, **{k: v for k, v in keywords.items() if k in PARAMETER_FIELDS})
    if "phi" not in given or "eps" not in given:
        raise ValueError(f"a problem needs phi and eps; given: {sorted(keywords) or 'none'}")
    own = {k: v for k, v in keywords.items() if k not in PARAMETER_FIELDS}
    medium = parse(given["medium"])
    clash = sorted(set(medium.own_parameters) & set(SCENE_FIELDS))
    if clash:
        raise ValueError(f"medium {given['medium']!r} has parameter(s) {clash} named like a scene field: rename it in "
                         "the medium's expression (e.g. 'a', 'b', 'c2')")
    unknown = sorted(set(own) - set(medium.own_parameters))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown} for medium {given['medium']!r}; allowed: its own parameters "
                         f"({', '.join(medium.own_parameters) or 'none'}), or a scene field ({', '.join(SCENE_FIELDS)})")
    return Params(**given, medium_params=own)
