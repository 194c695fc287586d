"""The envelope model's entry in the method registry: what it supports and which scenes it treats."""
from __future__ import annotations

from ...model import Params
from .. import registry
from ..conditions import coupled, first, stiffening
from ..registry import USE_FULL
from .solve import NAME, solve_envelope


def _exponential_or_finite_tail(params: Params) -> str | None:
    """A first nonlinear term c|u|^p with p >= 4: the force has an exponential tail (p = 4) or a finite buckled
    zone (p > 4). For p < 4 it decays algebraically over thousands of wavelengths, beyond this model's grid."""
    lead = params.medium_type.leading_term(params)
    if lead is None:  # a linear medium: nothing bounds the buckling (stiffening() says so)
        return params.medium_type.supercritical(params)
    c, p = lead
    if p >= 4:
        return None
    return (f"method {NAME!r} needs a first nonlinear term c|u|^p with p >= 4; medium {params.medium!r} starts with "
            f"{c:.4g}*|u|**{p:g}, whose force decays algebraically (P - 2 ~ x**(-2/(beta-1)), see mtlib derive "
            f"--medium): {USE_FULL}")


def _scenes(scene) -> str | None:
    """The envelope treats the paper's rod, its own truncation at a ``length`` (A(L) = 0, V(L) = 0: a hinged, held
    far end) and a profile of η (where it varies slowly: :func:`eta_profile_of`); any other scene is refused."""
    if scene.profile and set(dict(scene.profile)) - {"eta"}:
        return (f"method {NAME!r} takes a profile of eta only, not of {sorted(set(dict(scene.profile)) - {'eta'})}: "
                f"{USE_FULL}")
    rest = scene.without("profile")
    if rest.far_end in (None, "hinged") and set(rest.given()) <= {"length", "far_end"}:
        return None
    return registry.paper_scene_only(rest)


registry.register(registry.Method(
    name=NAME, rank=5, family="reduced", run=solve_envelope, interactive=True, auto_tols=(1e-2, 1e-4), scenes=_scenes,
    summary="the reduced envelope model on the slow scale, u = A(x) sin x (15–80 ms)",
    supports=lambda p: first(stiffening(p), _exponential_or_finite_tail(p), coupled(p, NAME))))
