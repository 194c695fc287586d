"""The scene: what the rod is and where it ends, read by every method.

A :class:`Scene` holds the parts of a problem beyond its parameters: the rod's ``length`` and its ``far_end``, its
``stretch_modulus`` (a compressible rod) and a ``profile`` (medium parameters that vary along the rod). Left out, each
part is the paper's: a semi-infinite, inextensible rod in a uniform medium, pushed at x = 0, so every existing result
is unchanged. Every method declares which scenes it treats (``Method.scenes``); :func:`mtlib.solve` refuses any other
with the reason, naming the methods that do. The keywords ``length=``, ``far_end=``, ``stretch_modulus=``,
``profile=`` of :func:`mtlib.solve` build it (the older ``problem=`` — one_end, clamped_end, free_end, symmetric — still
works, with a DeprecationWarning naming its far_end); ``scene=Scene(...)`` passes one whole.

``far_end``: ``"hinged"`` (u = u'' = 0, held axially), ``"clamped"`` (u = u' = 0, held axially), ``"free"`` (no moment,
no shear and no axial force: the end moves, and the medium alone holds the rod against its load; needs a ``length``)
or ``"loaded"`` (pushed at both ends by the same load: the paper's own numerics, symmetric about L/2). Without a
``length`` the method picks one long enough that the far end is not felt (within tol): a hinged far end is then the
paper's semi-infinite rod itself.

>>> Scene().is_default(), Scene(length=40.0, far_end="clamped").problem, Scene(far_end="hinged").is_default()
(True, 'clamped_end', True)
>>> Scene(stretch_modulus=10.0).parts()
['a compressible rod (stretch_modulus=10)']
>>> Scene(far_end="sliding")
Traceback (most recent call last):
...
ValueError: parameter far_end='sliding' is unknown; allowed: ['hinged', 'clamped', 'free', 'loaded']
>>> Scene(far_end="free")
Traceback (most recent call last):
...
ValueError: far_end='free' needs the rod's length=: a free end's rod is held by the medium alone, along its whole length
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from .params import check_number

__all__ = ["Scene", "FAR_ENDS", "SCENE_KEYWORDS", "profile_values"]

#: far end -> the full numerics' problem
FAR_ENDS = {"hinged": "one_end", "clamped": "clamped_end", "free": "free_end", "loaded": "symmetric"}
_PROBLEM_FAR_END = {v: k for k, v in FAR_ENDS.items()}
#: the keywords of :func:`mtlib.solve` that describe the scene
SCENE_KEYWORDS = ("scene", "length", "far_end", "stretch_modulus", "profile", "problem")
#: the shortest rod the full numerics solve (four wavelengths); shorter ones: only their threshold (notebook 13)
MIN_LENGTH = 8 * math.pi


@dataclass(frozen=True)
class Scene:
    """A rod's length and far end, its compressibility and a medium varying along it (see the module docstring)."""

    length: float | None = None
    far_end: str | None = None
    stretch_modulus: float | None = None
    profile: tuple | None = None

    def __post_init__(self):
        if self.length is not None:
            length = check_number("length", self.length, low=0.0, low_open=True, zero=False,
                                  allowed=f"a rod length >= 8π = {MIN_LENGTH:.4g} (four wavelengths); leave it out for "
                                          "the semi-infinite rod")
            if length < MIN_LENGTH:
                raise ValueError(f"parameter length={length:g} is out of range; allowed: length >= 8π = "
                                 f"{MIN_LENGTH:.4g} (four wavelengths; a shorter rod's threshold is computed in "
                                 "notebook 13)")
            object.__setattr__(self, "length", length)
        if self.far_end is not None:
            if not isinstance(self.far_end, str) or self.far_end not in FAR_ENDS:
                raise ValueError(f"parameter far_end={self.far_end!r} is unknown; allowed: {list(FAR_ENDS)}")
            if self.length is None and self.far_end == "hinged":  # the semi-infinite rod's own truncation
                object.__setattr__(self, "far_end", None)
            if self.length is None and self.far_end == "free":
                raise ValueError("far_end='free' needs the rod's length=: a free end's rod is held by the medium alone, "
                                 "along its whole length")
        if self.stretch_modulus is not None:
            object.__setattr__(self, "stretch_modulus", check_number(
                "stretch_modulus", self.stretch_modulus, low=0.0, low_open=True, zero=False,
                allowed="a stretch modulus mu/(alpha_perp l0^2) > 0 (mtlib.units converts from the rod's radius and "
                        "Young's modulus); leave it out for an inextensible rod"))
        if self.profile is not None:
            prof = self.profile
            if isinstance(prof, tuple) and all(isinstance(p, tuple) and len(p) == 2 for p in prof):
                prof = dict(prof)  # a Scene's own (sorted pairs)
            if not (isinstance(prof, dict) and all(isinstance(k, str) for k in prof)
                    and all(isinstance(v, (str, int, float)) and not isinstance(v, bool) for v in prof.values())):
                raise ValueError(f"option profile={self.profile!r} must be a dict of parameter name -> expression in "
                                 "x (a string), e.g. {'eta': '1 + 9*exp(-x/5)'}")
            object.__setattr__(self, "profile", tuple(sorted(prof.items())) or None)

    @property
    def problem(self) -> str:
        """The full numerics' problem: ``"one_end"``, ``"clamped_end"``, ``"free_end"`` or ``"symmetric"``."""
        return FAR_ENDS.get(self.far_end, "one_end")

    def is_default(self) -> bool:
        """The paper's scene: semi-infinite, inextensible, uniform medium, one load."""
        return self == Scene()

    def parts(self) -> list[str]:
        """What this scene adds to the paper's, in words (empty for the default scene)."""
        out = []
        if self.length is not None:
            out.append(f"a finite rod (length={self.length:g}, far_end={self.far_end or 'hinged'!r})")
        elif self.far_end == "loaded":
            out.append("a rod pushed at both ends (far_end='loaded')")
        elif self.far_end == "clamped":
            out.append("a clamped far end (far_end='clamped')")
        if self.stretch_modulus is not None:
            out.append(f"a compressible rod (stretch_modulus={self.stretch_modulus:g})")
        if self.profile:
            out.append(f"a medium varying along the rod (profile={dict(self.profile)})")
        return out

    def options(self) -> dict:
        """The keywords of the full numerics for this scene (none for the default one)."""
        out = {}
        if self.problem != "one_end":
            out["problem"] = self.problem
        if self.length is not None:
            out["length"] = self.length
        if self.stretch_modulus is not None:
            out["stretch_modulus"] = self.stretch_modulus
        if self.profile:
            out["profile"] = dict(self.profile)
        return out

    @classmethod
    def from_keywords(cls, options: dict) -> tuple["Scene", dict]:
        """(the scene, the remaining options) from :func:`mtlib.solve`'s keywords: ``scene=`` or ``length``,
        ``far_end``, ``stretch_modulus``, ``profile`` and the full numerics' ``problem`` (one_end | clamped_end |
        free_end | symmetric, the same as far_end hinged | clamped | free | loaded)."""
        rest = {k: v for k, v in options.items() if k not in SCENE_KEYWORDS}
        given = {k: options[k] for k in SCENE_KEYWORDS if options.get(k) is not None}
        if "scene" in given:
            if len(given) > 1:
                raise ValueError(f"give either scene= or {sorted(set(given) - {'scene'})}, not both")
            if not isinstance(given["scene"], cls):
                raise ValueError(f"option scene={given['scene']!r} must be a mtlib.Scene")
            return given["scene"], rest
        if "problem" in given:
            problem = given.pop("problem")
            if problem not in _PROBLEM_FAR_END:
                raise ValueError(f"parameter problem={problem!r} is unknown; allowed: {list(_PROBLEM_FAR_END)}")
            warnings.warn(f"problem={problem!r} is deprecated: give far_end={_PROBLEM_FAR_END[problem]!r} (far_end is "
                          f"one of {list(FAR_ENDS)})", DeprecationWarning, stacklevel=_caller_level())
            if "far_end" in given and FAR_ENDS.get(given["far_end"]) != problem:
                raise ValueError(f"problem={problem!r} and far_end={given['far_end']!r} disagree; give one of them")
            if problem != "one_end" or "length" in given:
                given["far_end"] = _PROBLEM_FAR_END[problem]
        if "length" in given and "far_end" not in given:
            given["far_end"] = "hinged"
        return cls(**given), rest


def _caller_level() -> int:
    """The stack level of the first frame outside mtlib (where a deprecated keyword was written)."""
    import sys

    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").split(".")[0] == "mtlib":
        frame, level = frame.f_back, level + 1
    return level


def profile_values(params, profile: dict, x, allowed) -> dict:
    """name -> the profile's values at the points ``x`` (an array), each expression parsed by the whitelisting parser.

    Refused with the reason: a name not in ``allowed`` (the medium's parameters a method lets vary), an expression in
    anything but x, values that are not finite on the rod, or values at which the medium would not be a valid medium
    (checked at the profile's smallest and largest values)."""
    from dataclasses import replace

    import numpy as np
    import sympy as sp

    from . import energy as M
    from .expression import parse_expression

    out = {}
    for name, text in dict(profile).items():
        if name not in allowed:
            raise ValueError(f"profile of {name!r}: only the medium's parameters can vary along the rod; allowed: "
                             f"{sorted(allowed) or 'none (this medium has no parameter)'}")
        expr = parse_expression(str(text), symbols={"x": M.x, "pi": sp.pi, "E": sp.E})
        if expr.free_symbols - {M.x}:
            raise ValueError(f"profile {name}={text!r} must be an expression in x alone; it has "
                             f"{sorted(map(str, expr.free_symbols - {M.x}))}")
        with np.errstate(all="ignore"):  # a value that is not finite is refused just below
            vals = np.broadcast_to(np.asarray(sp.lambdify(M.x, expr, "numpy")(x), dtype=float), np.shape(x)).copy()
        if not np.all(np.isfinite(vals)):
            raise ValueError(f"profile {name}={text!r} is not finite on the rod [0, {float(np.max(x)):.4g}]")
        for v in (float(vals.min()), float(vals.max())):  # the medium must be valid at every value it takes
            field = {"eta": v} if name == "eta" else {}
            own = dict(params.medium_params, **({} if name == "eta" else {name: v}))
            reason = params.medium_type.supercritical(replace(params, medium_params=tuple(sorted(own.items())), **field))
            if reason:
                raise ValueError(f"profile {name}={text!r} takes the value {v:.4g} on the rod, where {reason}")
        out[name] = vals
    return out
