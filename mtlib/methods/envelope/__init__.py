"""The reduced envelope model: minimise the multiple-scale envelope energy F[A] on the slow scale.

The profile is u ≈ A(x) sin x with a slowly varying envelope A (``mtlib.symbolic_envelope``):

    F[A] = ∫_0^L [ D(A, A') + C(V) ] dX,   V(X) = ∫_X^L G(A) dX',

with the local density D = (2−φ)A²/4 + A'² + 3ηA⁴/32, the coupling C = (ε/2)V² and the mean
shortening G = A²/4 — all three lambdified from the SymPy expressions of ``envelope_energy()``,
never retyped here. (X is the same coordinate as x: the slow derivative was only marked, ν = 1.)

**Boundary conditions.** At the load the derivation finds no boundary term in F at this order, so
the natural condition of the minimisation is A'(0) = 0. It is the hinge of the full problem:
u = A sin x already has u(0) = 0 whatever A(0) is (the phase is fixed by the ansatz), and
u''(0) = [(A'' − A) sin x + 2A' cos x]_{x=0} = 2A'(0), so the hinge's u''(0) = 0 *is* A'(0) = 0.
Nothing is imposed at X = 0; the minimiser finds A'(0) = 0 itself (to O(h²)). At the far end
A(L) = 0 and V(L) = 0 (the full problem's v(L) = 0), with L many decay lengths away.

**Discretisation** (linear elements, midpoint quadrature: second order on any smooth grid):
nodes 0 = X_0 < … < X_M = L, element values ā_k = (A_k + A_{k+1})/2, slopes d_k = (A_{k+1} − A_k)/h_k;
V_k = V_{k+1} + h_k G(ā_k), V_M = 0 (exact cumulative integral of the midpoint rule); the energy is
Σ h_k [D(ā_k, d_k) + C((V_k + V_{k+1})/2)]. Its gradient needs the second cumulative sum
W_k = Σ_{i<k} h_i C'(V̄_i) (the discrete W = ∫_0^X V of ``envelope_euler_lagrange``): O(M).
Newton steps solve the gradient equations with V and W as extra unknowns, a sparse banded system
of size 3(M+1) whose elimination of V and W gives exactly the (dense) Hessian of the discrete F —
so each step costs O(M), and converges quadratically. The iteration (energy line search, stopping
tests) is the package's one Newton, :mod:`mtlib.methods.newton`, with its ``ENVELOPE_OPTIONS``.

**Grid.** Two lengths set the spacing, neither of them the wavelength: the boundary layer at the
load, ξ = √(D_A'A' / D_AA) at the plateau amplitude (= √(2/(φ−2)); it turns the exponential's
slope into A'(0) = 0), and the decay length Λ = √(12η/ε). The local spacing is ℓ(X)/n with
ℓ(X) = (ξ + X)/(1 + X/Λ) (≈ ξ + X near the load, ≈ Λ far away): the node count
n·[ln(1 + L/ξ) + L/Λ] grows only like log Λ as ε → 0. Refinement n → 2n halves every spacing and
keeps the old nodes.

**Analysis.** u = A(x) sin x is reconstructed on a fine uniform grid (``points_per_wavelength``,
A by a cubic spline with A'(0) = 0) and passed through :func:`mtlib.analysis.analyse`, so every
field means what it means for the other methods; ``v`` is ∫_x^L g(u') of that profile, with the
model's shortening density. The reconstruction costs O(number of wavelengths) but only
vectorised sampling — the solve itself does not see the wavelength.

The package, one module per job:

- :mod:`.kernels`: D, C, G and their derivatives lambdified from the SymPy envelope energy; the onset;
- :mod:`.medium`: the η of the scales for any medium, and a profile of η along the rod;
- :mod:`.grid`: the length scales ξ and Λ, the domain length, the memory budget and the stretched nodes;
- :mod:`.discrete_energy`: the discrete energy, its gradient, Hessian, augmented banded system and Newton;
- :mod:`.levels`: one level solved, reconstructed as u = A(x) sin x and analysed;
- :mod:`.error_estimate`: the refinement levels' error and the model's own truncation;
- :mod:`.solve`: :func:`solve_envelope`, its message and its Solution;
- :mod:`.registration`: the method's entry in :mod:`mtlib.methods.registry`.

>>> from mtlib.model import Params
>>> r = solve_envelope(Params(phi=2.5, eps=0.01, eta=1.0))
>>> r.info["state"], r.status, round(r.decay_length, 1), r.grid_points < 2000
('buckled', 'error above tol', 34.6, True)
"""
from . import registration  # noqa: F401  (registers the method)
from .discrete_energy import EnvelopeProblem
# the package's constants, re-exported (``X as X``: explicitly, outside ``__all__``)
from .error_estimate import MODEL_ERROR_SAFETY as MODEL_ERROR_SAFETY
from .error_estimate import REFINEMENT_SAFETY as REFINEMENT_SAFETY
from .grid import NODES_PER_SCALE as NODES_PER_SCALE
from .grid import envelope_grid
from .kernels import envelope_onset
from .medium import MIN_PROFILE_SCALE as MIN_PROFILE_SCALE
from .solve import NAME as NAME
from .solve import POINTS_PER_WAVELENGTH as POINTS_PER_WAVELENGTH
from .solve import solve_envelope

__all__ = ["solve_envelope", "envelope_grid", "EnvelopeProblem", "envelope_onset"]
