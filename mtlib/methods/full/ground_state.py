"""The ground state of a subcritical medium: the straight rod and the buckled state compared, each with its error.

A medium that softens before it stiffens (:mod:`mtlib.methods.local_wave`) has, between the local wave's fold and the
linear threshold, two stable states: the straight rod and a buckled one at finite amplitude. The solve finds both
where both exist (the buckled one from the upper-branch adiabatic start, below the onset too) and returns the one of
lower energy; ``info["stable_states"]`` lists each stable state found (state, energy and its error, max|u|, Morse index
0), and where their energies are equal within the sum of their errors (at the Maxwell load) ``info["maxwell"]`` is
True and the message says so: round-off does not choose silently.
"""
from __future__ import annotations

from ...model import Params
from ..local_wave import local_wave, subcritical
from ..solution import Solution

__all__ = ["ground_state", "may_buckle_below_onset", "state_row"]

#: a buckled solve whose max|u| ends below this fraction of the local wave's fold amplitude fell to the straight rod
COLLAPSED = 0.1


def may_buckle_below_onset(params: Params) -> bool:
    """Below the straight rod's onset a buckled state may exist: a subcritical medium above its local wave's fold."""
    return subcritical(params) and params.phi > local_wave(params).fold


def state_row(s: Solution) -> dict:
    """One stable state of ``info["stable_states"]``: its state, energy with its error, max|u| with its error."""
    return dict(state=s.info.get("state"), energy=s.energy, energy_error=s.error_estimate.get("energy"),
                amplitude=s.amplitude, amplitude_error=s.error_estimate.get("amplitude"), morse_index=0,
                converged=s.converged)


def _is_buckled(s: Solution, params: Params) -> bool:
    stable = s.info.get("lambda_min") is None or s.info.get("lambda_min") > 0 or s.info.get("stable_certified")
    return bool(stable and s.amplitude > COLLAPSED * local_wave(params).fold_amplitude)


def ground_state(straight: Solution | None, buckled: Solution, params: Params) -> Solution:
    """The state of lower energy among the straight rod (None: unstable, above its onset) and the buckled solve, with
    the stable states found in ``info["stable_states"]`` and the Maxwell flag (``info["maxwell"]``)."""
    found = [s for s in (straight, buckled if _is_buckled(buckled, params) else None) if s is not None]
    if not found:  # above the onset, the buckled solve fell to the (unstable) straight rod: report it as it is
        return buckled
    rows = [state_row(s) for s in found]
    ground = min(found, key=lambda s: s.energy)
    tie = len(found) == 2 and abs(found[0].energy - found[1].energy) <= sum(
        abs(s.error_estimate.get("energy") or 0.0) for s in found)
    ground.info["stable_states"] = rows
    ground.info["maxwell"] = bool(tie)
    note = None
    if tie:
        note = (f"the straight rod (E = {found[0].energy:.6g}) and the buckled state (E = {found[1].energy:.6g}) have "
                "equal energies within their errors: this is the Maxwell load, both are stable (info['stable_states'])")
    elif len(found) == 2:
        other = found[1] if ground is found[0] else found[0]
        note = (f"the {other.info.get('state')} state (E = {other.energy:.6g}) is stable too, with the higher energy "
                "(info['stable_states'])")
    if note:
        ground.message = f"{ground.message}; {note}" if ground.message else note
    return ground
