"""The buckled state in the local (adiabatic) approximation, for any medium: a wave A sin θ whose amplitude
follows the local compression P(x), tabulated from the averaged medium M(A) of :mod:`mtlib.symbolic.averaged`.

Locally the wave's energy per unit length is ¼A²(Q² + 1 − PQ) + M(A) − A²/4 (Q = q²), so Q = P/2 and the
amplitude solves G(A) = 8M'(A)/A = P²; its shortening (P/8)A² closes the force balance
P'' = ε (P/8) A(P)², P(0) = φ, P → 2 far away. With ½P'² = εF(P), F(P) = ∫₂^P (p/8)A(p)² dp, the
distance from the load is x(P) = ∫_P^φ dp/√(2εF(p)), tabulated here on a logarithmic grid in P − 2
(below the table the first nonlinear term c|u|^p alone: A^{p−2} ≈ (P − 2)/K, see ``leading_laws``).

For the quartic medium this is the closed form of :func:`mtlib.methods.full.scene.adiabatic_profile`
((P−2)/(P+2) = r₀e^{−x/ℓ}); a test checks the table against it. Its tail follows the first nonlinear term:
exponential for p = 4, a buckled zone of finite length for p > 4, algebraic for p < 4.

>>> from mtlib.model import Params
>>> st = adiabatic_state(Params(phi=2.5, eps=0.01, eta=1.0))
>>> round(float(st.amplitude(0.0)), 4), st.tail
(0.866, 'exponential')
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model import Params
from ..symbolic.averaged import averaged_kernel, leading_laws
from .local_wave import local_wave, subcritical, upper_amplitude

__all__ = ["Adiabatic", "adiabatic_state", "front_state", "local_amplitude", "amplitude_at"]

#: the table's smallest P − 2, relative to the load's φ − 2 (the leading-order law continues below it)
_DEPTH = 1e-40
_POINTS = 1200


@dataclass(frozen=True)
class Adiabatic:
    """The tabulated adiabatic state: ``x`` (increasing from 0), the compression ``P`` and amplitude ``A`` there."""

    x: np.ndarray
    P: np.ndarray
    A: np.ndarray
    tail: str
    zone_end: float  # where the force reaches P = 2 (finite zone) or the front's compression (front), else inf
    #: the compression beyond the zone: 2, or the front's (a subcritical medium: the straight rod carries it on)
    far: float = 2.0

    def compression(self, x) -> np.ndarray:
        """P at ``x`` (``far`` beyond the table)."""
        return np.interp(x, self.x, self.P, right=self.far)

    def amplitude(self, x) -> np.ndarray:
        """A at ``x`` (0 beyond the table)."""
        return np.interp(x, self.x, self.A, right=0.0)

    def length_to(self, ratio: float) -> float:
        """The distance from the load at which A has fallen to ``ratio`` times A(0)."""
        target = ratio * self.A[0]
        if self.A[-1] > target:
            return float(self.x[-1])
        k = int(np.argmax(self.A <= target))
        return float(np.interp(target, self.A[k - 1:k + 1][::-1], self.x[k - 1:k + 1][::-1]))


def _lead(params: Params):
    lead = params.medium_type.leading_term(params)
    if lead is None or lead[0] <= 0:
        raise ValueError(params.medium_type.supercritical(params) or "no stiffening first nonlinear term")
    return lead


#: the largest leading-order amplitude (in l0) a scene is sized for: beyond it the sums of the energy lose their digits
AMPLITUDE_MAX = 1e3


@lru_cache(maxsize=64)
def _amplitude_table(params: Params, top: float):
    """(log Y, log A) with Y = G(A) − 4 on a grid reaching Y = ``top`` (= P(0)² − 4)."""
    m = params.medium_type
    _, dN, _ = averaged_kernel(m.expression, m.values(params))
    c, p = _lead(params)
    K = float(leading_laws(c, p)["K"])
    limit = m.strain_limit(params)
    if limit is None and not (K > 0 and (top / (4 * K)) ** (1 / (p - 2)) <= AMPLITUDE_MAX):
        raise ValueError(f"the medium's first nonlinear term {c:.3g}|u|^{p:g} is too weak to size the scene: its "
                         f"leading-order amplitude at the load, ((phi^2 - 4)/(4K))^(1/(p - 2)) with K = {K:.3g}, exceeds "
                         f"{AMPLITUDE_MAX:g}; allowed: a larger coefficient (or a quartic term eta*u**4/4)")
    hi = 0.999 * limit if limit is not None else ((top / (4 * K)) ** (1 / (p - 2)))
    grow = 0
    while limit is None and 8 * float(dN(hi)) / hi < top * 1.01:
        hi *= 2
        grow += 1
        if grow > 60:
            raise ValueError(f"medium {m.name!r} does not bound a wave at P = {math.sqrt(top + 4):.4g}: "
                             "8 M'(A)/A never reaches P**2")
    amps = np.geomspace(hi * 1e-12, hi, _POINTS)
    law = 4 * K * amps ** (p - 2)
    with np.errstate(all="ignore"):
        exact = 8 * np.asarray(dN(amps), dtype=float) / amps
    # W'(u) − u loses digits to cancellation at small u (a closed form does not): the first term's law there
    Y = np.where((law < 1e-7) | ~(exact > 0), law, exact)
    Y = np.maximum.accumulate(np.where(np.isfinite(Y), Y, np.inf))
    keep = np.concatenate([[True], np.diff(Y) > 0])
    return np.log(Y[keep]), np.log(amps[keep]), K, p


def local_amplitude(params: Params, P) -> np.ndarray:
    """A(P): the amplitude of the local wave under the compression P (0 where P <= 2)."""
    P = np.asarray(P, dtype=float)
    return amplitude_at(params, P**2 - 4, float(np.max(P) ** 2 - 4))


def amplitude_at(params: Params, Y, top: float) -> np.ndarray:
    """A where G(A) − 4 = Y (= P² − 4, given directly so that P − 2 below 1e-16 keeps its digits)."""
    logY, logA, K, p = _amplitude_table(params, max(top, 1e-300))
    Y = np.maximum(np.asarray(Y, dtype=float), 0.0)
    with np.errstate(divide="ignore"):
        ly = np.log(Y)
    inside = np.exp(np.interp(ly, logY, logA))
    below = (np.maximum(Y, 0) / (4 * K)) ** (1 / (p - 2))
    return np.where(Y <= 0, 0.0, np.where(ly < logY[0], below, inside))


@lru_cache(maxsize=64)
def adiabatic_state(params: Params, onset: float = 2.0, stretch: float = 1.0) -> Adiabatic:
    """The adiabatic state for ``params`` (from P(0) = 2 + max(φ − 2, φ − onset); ``stretch`` scales x); of a
    subcritical medium, the upper-branch wave down to a front (:func:`front_state`)."""
    if subcritical(params):
        return front_state(params, stretch=stretch)
    excess = max(params.phi - 2.0, params.phi - onset, 1e-8)
    eps = params.eps if params.eps > 0 else 1e-12
    y = np.geomspace(excess, excess * _DEPTH, _POINTS)[::-1]        # P − 2, increasing
    P = 2 + y
    A = amplitude_at(params, y * (4 + y), excess * (4 + excess))
    f = P / 8 * A**2
    c, p = _lead(params)
    beta = 2 / (p - 2)
    F0 = y[0] * f[0] / (beta + 1)                                    # ∫₀^{y₀} f with f ∝ y^β
    F = F0 + np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(y))])
    g = 1 / np.sqrt(2 * eps * F)                                     # dx/dy
    s = np.log(y)
    dx = 0.5 * (g[1:] * y[1:] + g[:-1] * y[:-1]) * np.diff(s)
    x = np.concatenate([np.cumsum(dx[::-1])[::-1], [0.0]])           # x(y): 0 at the load
    zone = math.inf
    if beta < 1:                                                     # the rest of the way to P = 2
        zone = float(x[0] + 2 / (1 - beta) * y[0] * g[0])
    order = np.argsort(x)
    x, P, A = x[order] * stretch, P[order], A[order]
    if math.isfinite(zone):
        x, P, A = np.append(x, zone * stretch), np.append(P, 2.0), np.append(A, 0.0)
        zone *= stretch
    tail = "exponential" if beta == 1 else ("finite zone" if beta < 1 else "algebraic")
    return Adiabatic(x=x, P=P, A=A, tail=tail, zone_end=zone)


def front_state(params: Params, stretch: float = 1.0, front: float | None = None) -> Adiabatic:
    """The adiabatic state of a subcritical medium (:mod:`.local_wave`): the stable local wave A(P) of the upper
    branch from P(0) = φ down to a front at P = ``front`` (default: the local Maxwell load if φ exceeds it, else midway
    between the fold and φ), beyond which the rod is straight and carries P = ``front`` on (its shortening is zero).
    With ½P'² = εF(P), F(P) = ∫_front^P (p/8)A(p)² dp, the zone ends at x(front) = ∫_front^φ dp/√(2εF(p)), finite
    (F grows linearly from the front): tabulated in s = √(P − front), where the integrand is regular."""
    wave = local_wave(params)
    phi = params.phi
    if phi <= wave.fold:
        raise ValueError(f"load phi={phi} is below the local wave's fold {wave.fold:.6g} of medium {params.medium!r}: "
                         "no buckled state to start from; allowed: phi above the fold")
    if front is None:
        front = wave.maxwell if phi > wave.maxwell else 0.5 * (wave.fold + phi)
    eps = params.eps if params.eps > 0 else 1e-12
    s = np.linspace(0.0, math.sqrt(phi - front), _POINTS)
    P = front + s**2
    A = upper_amplitude(params, P)
    f = P / 8 * A**2
    F = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] * s[1:] + f[:-1] * s[:-1]) * 2 * np.diff(s))])
    with np.errstate(divide="ignore"):
        g = np.where(s > 0, 2 * s / np.sqrt(2 * eps * np.maximum(F, 1e-300)), 2 / np.sqrt(2 * eps * f[0]))
    g[0] = 2 / math.sqrt(2 * eps * f[0])
    x = np.concatenate([np.cumsum((0.5 * (g[1:] + g[:-1]) * np.diff(s))[::-1])[::-1], [0.0]])  # x(s): 0 at the load
    zone = float(x[0]) * stretch
    x, P, A = x[::-1] * stretch, P[::-1], A[::-1]
    return Adiabatic(x=np.append(x, zone * (1 + 1e-12)), P=np.append(P, front), A=np.append(A, 0.0), tail="front",
                     zone_end=zone, far=float(front))
