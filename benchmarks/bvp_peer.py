"""The peer a user without mtlib would write: the Euler–Lagrange equation as a 6-dimensional BVP for
scipy's ``solve_bvp``.

Energy (dimensionless, hinged ends, load φ at x = 0):

    E[u] = −φ v(0) + ∫_0^L [ ½u''² + ½u² + (η/4)u⁴ + (ε/2)v² ] dx,   v(x) = ∫_x^L ½u'² dy.

Varying u (δv(x) = ∫_x^L u'δu' dy, and ∫_0^L v(x) ∫_x^L g dy dx = ∫_0^L w g dy with w(x) = ∫_0^x v):

    u'''' + (P u')' + u + ηu³ = 0,   P = φ − εw,   w' = v,   v' = −½u'²,

i.e. (P u')' = P u'' − ε v u'.  With y = (u, u', u'', u''', w, v): six first-order equations,
boundary conditions u(0) = u''(0) = w(0) = 0 and u(L) = u''(L) = v(L) = 0.

The start, and why it matters
-----------------------------
The natural ansatz is u = ψ e^{−x/Λ} sin x with Λ = √(12η/ε) and w, v computed from it. In the far
field u → 0 and P → P∞ = φ − ε w(L); the linearised tail u'''' + P∞ u'' + u = 0 decays (like
e^{−x/ℓ}) only for P∞ < 2, and then P∞ ≈ 2 − 4/ℓ² (the converged Fig-1 solution has P(L) = 1.9652,
ℓ = 10.72: 2 − 4/ℓ² = 1.9652). For the ansatz, ε w(L) ≈ εψ²Λ²/16 = 3ηψ²/4, so the *asymptotic*
amplitude ψ² = 4(φ − 2 − 4/Λ²)/(3η) makes P∞ = 2 + 4/Λ² — exactly the asymptotic threshold φc, on
the non-decaying side of 2. Newton, linearised about a start whose tail is an undamped wave, does
not converge on the initial mesh (solve_bvp's boundary residual stays at 1e-1 … 1e-4, the sign of
unconverged damped Newton steps, as the BCs are linear), and solve_bvp's answer to a failed Newton
solve is to add nodes: 4 600 nodes at tol 1e-4, 1.1e5 and status 1 (max_nodes) at 1e-6. With
u''' additionally taken by np.gradient (inconsistent with the other components) it was 3.8e5 nodes.

So the start here is the same ansatz with u''' analytic and with the amplitude chosen so that the
start's own far-field load is the decaying one: ψ² such that φ − ε w(L) = 2 − 4/ℓ² (w computed from
the start itself), which to leading order is ψ² = 4(φ − 2 + 4/Λ²)/(3η) — the asymptotic formula with
the sign of the 4/Λ² flipped. Then solve_bvp needs hundreds (tol 1e-4) to thousands (1e-8) of nodes.

Domain: L = 12ℓ with ℓ = Λ = √(12η/ε), except near the onset, where the envelope's own length
√(8/(φ − 2)) is the longer one (φ = 2.01, ε = 0.1: the converged decay length is 31, not 11), so
ℓ = max(√(12η/ε), √(8/(φ − 2))); for φ − 2 ≥ 8/Λ² this is exactly 12Λ.

Measurements (``energy``, ``amplitude``): the energy by Gauss–Legendre quadrature of the dense output
(7 points an interval: the dense output is a cubic per interval, the integrand a polynomial of degree
≤ 12, so the quadrature is exact up to rounding), with v(0) from the solution; max|u| from the dense
output by brentq on its u' component around the largest |u| at the nodes.

    from bvp_peer import solve
    sol, m = solve(2.5, 0.1, 1.0, tol=1e-6)      # m: energy, amplitude, nodes, status, length
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

GAUSS_POINTS = 7


def euler_lagrange(phi, eps, eta):
    """(fun, fun_jac, bc, bc_jac) of the 6-dimensional BVP, in solve_bvp's conventions."""

    def fun(x, y):
        u, u1, u2, u3, w, v = y
        P = phi - eps * w
        u4 = -P * u2 + eps * v * u1 - u - eta * u**3
        return np.vstack([u1, u2, u3, u4, v, -0.5 * u1**2])

    def fun_jac(x, y):
        u, u1, u2, u3, w, v = y
        J = np.zeros((6, 6, x.size))
        J[0, 1] = J[1, 2] = J[2, 3] = J[4, 5] = 1.0
        J[3, 0] = -1.0 - 3.0 * eta * u**2
        J[3, 1] = eps * v
        J[3, 2] = -(phi - eps * w)
        J[3, 4] = eps * u2
        J[3, 5] = eps * u1
        J[5, 1] = -u1
        return J

    def bc(ya, yb):
        return np.array([ya[0], ya[2], ya[4], yb[0], yb[2], yb[5]])

    A = np.zeros((6, 6))
    B = np.zeros((6, 6))
    A[0, 0] = A[1, 2] = A[2, 4] = 1.0
    B[3, 0] = B[4, 2] = B[5, 5] = 1.0

    def bc_jac(ya, yb):
        return A, B

    return fun, fun_jac, bc, bc_jac


def decay_length(phi, eps, eta):
    """ℓ = max(√(12η/ε), √(8/(φ−2))): the paper's Λ, or the envelope's own length near the onset."""
    lam = math.sqrt(12 * eta / eps)
    return max(lam, math.sqrt(8 / (phi - 2))) if phi > 2 else lam


def _cumtrapz_from_right(g, x):
    c = np.cumsum(((g[1:] + g[:-1]) / 2 * np.diff(x))[::-1])[::-1]
    return np.concatenate([c, [0.0]])


def _cumtrapz(g, x):
    return np.concatenate([[0.0], np.cumsum((g[1:] + g[:-1]) / 2 * np.diff(x))])


def start(x, phi, eps, eta, ell=None):
    """The ansatz ψ e^{−x/ℓ} sin x with analytic derivatives and w, v from it; ψ chosen so that the
    start's far-field load φ − ε w(L) is 2 − 4/ℓ² (a decaying tail; see the module docstring)."""
    ell = ell or decay_length(phi, eps, eta)
    a = 1.0 / ell
    e, s, c = np.exp(-a * x), np.sin(x), np.cos(x)
    shape = np.vstack([e * s, e * (c - a * s), e * ((a * a - 1) * s - 2 * a * c),
                       e * ((3 * a * a - 1) * c + (3 * a - a**3) * s)])
    v1 = _cumtrapz_from_right(0.5 * shape[1] ** 2, x)     # v and w for ψ = 1; both scale like ψ²
    w1 = _cumtrapz(v1, x)
    psi2 = (phi - 2 + 4 * a * a) / (eps * w1[-1])
    if psi2 <= 0:
        raise ValueError(f"phi = {phi} is below the onset of this start (phi - 2 + 4/ell^2 <= 0)")
    return np.vstack([math.sqrt(psi2) * shape, psi2 * w1, psi2 * v1])


def solve(phi, eps, eta, tol, length=None, nodes_per_wavelength=8, max_nodes=10**6):
    """(solve_bvp's result, measure(...)) on [0, length] (default 12ℓ, see decay_length)."""
    L = length or 12 * decay_length(phi, eps, eta)
    x = np.linspace(0, L, int(L / (2 * math.pi) * nodes_per_wavelength) + 1)
    fun, fun_jac, bc, bc_jac = euler_lagrange(phi, eps, eta)
    sol = solve_bvp(fun, bc, x, start(x, phi, eps, eta), fun_jac=fun_jac, bc_jac=bc_jac, tol=tol,
                    max_nodes=max_nodes)
    m = measure(sol, phi, eps, eta)
    m["length"] = float(L)
    return sol, m


def energy(sol, phi, eps, eta, points=GAUSS_POINTS):
    """E of the dense output: −φ v(0) + Gauss–Legendre (``points`` an interval) of the density."""
    g, wg = np.polynomial.legendre.leggauss(points)
    a, b = sol.x[:-1, None], sol.x[1:, None]
    xq = ((b - a) / 2 * g + (a + b) / 2).ravel()
    wq = ((b - a) / 2 * wg).ravel()
    u, _, u2, _, _, v = sol.sol(xq)
    dens = 0.5 * u2**2 + 0.5 * u**2 + 0.25 * eta * u**4 + 0.5 * eps * v**2
    return float(-phi * sol.y[5, 0] + math.fsum(wq * dens))


def amplitude(sol):
    """max|u| of the dense output: brentq on its u' component next to the node with the largest |u|."""
    x = sol.x
    k = int(np.argmax(np.abs(sol.y[0])))
    du = lambda t: float(sol.sol(t)[1])  # noqa: E731
    cands = [abs(sol.y[0, k])]
    for lo, hi in ((x[max(k - 1, 0)], x[k]), (x[k], x[min(k + 1, x.size - 1)])):
        if hi > lo and np.sign(du(lo)) != np.sign(du(hi)):
            cands.append(abs(float(sol.sol(brentq(du, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps))[0])))
    return max(cands)


def measure(sol, phi, eps, eta):
    return {"energy": energy(sol, phi, eps, eta), "amplitude": amplitude(sol), "nodes": int(sol.x.size),
            "status": int(sol.status)}


if __name__ == "__main__":
    import time

    REF = {"energy": -0.2202958328967, "amplitude": 0.65817685620}  # mtlib, Richardson, L = 150
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        t0 = time.perf_counter()
        sol, m = solve(2.5, 0.1, 1.0, tol)
        dt = time.perf_counter() - t0
        q = abs(energy(sol, 2.5, 0.1, 1.0, points=12) - m["energy"]) / abs(m["energy"])
        print(f"tol {tol:.0e}: {m['nodes']:6d} nodes, status {m['status']}, {dt:.3f} s, "
              f"rel err E {abs(m['energy'] / REF['energy'] - 1):.1e}, max|u| {abs(m['amplitude'] / REF['amplitude'] - 1):.1e}"
              f" (quadrature 7 vs 12 points: {q:.1e})")
