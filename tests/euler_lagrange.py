"""The independent check of the tests: scipy's solve_bvp on the Euler–Lagrange equation of a solution's problem,
u'''' + (P u')' + W'(u) = 0, P = φ − εw, w' = v, v' = −½u'² (hinged ends, v(L) = 0), started from the solution on
its own domain. The equation knows nothing of stability, so it checks saddles as well as minima."""
import math

import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import make_interp_spline
from scipy.optimize import brentq

#: Gauss–Legendre nodes and weights of the energy's quadrature on each interval of solve_bvp's mesh
_GAUSS = np.polynomial.legendre.leggauss(7)


def euler_lagrange(s, phi, eps, dW, W, stretch_modulus=None, far_end="hinged", extend=0.0, tol=1e-9):
    """(max|u|, E) of solve_bvp (``tol``) from the Solution ``s``; ``dW(x, u)``, ``W(x, u)`` the medium's force and
    energy density (x for a medium that varies along the rod). max|u| is the highest crest of the dense output, located
    as the root of its u' (on samples alone it was off by (qΔx)²/8: 2e-7 of the amplitude with 4e5 samples of a rod of
    1000); the energy is Gauss–Legendre quadrature (7 points) on each interval of the mesh (it was the trapezoid rule on
    4e5 points, good to ~1e-9). ``extend`` > 0 continues a hinged rod by ``extend``·L beyond its end (u = v = 0 there
    at the start): the answer then includes the domain error of ``s``'s own length.

    A compressible rod (``stretch_modulus`` mu): v' = −(½u'² + P/mu), the stretch energy P²/(2mu), and at x = L the
    straight tail's spring P(L) = √(mu eps) v(L) with its energy ½√(mu eps) v(L)².

    ``far_end="free"``: no moment, no shear and no axial force at x = L: u''(L) = 0, u'''(L) + P u'(L) = 0, P(L) = 0,
    and u(L), v(L) free.

    ``far_end="clamped"``: u(L) = 0, u'(L) = 0 and v(L) = 0 (the full numerics' ``problem="clamped_end"``: the even
    ghost U_{N+1} = U_{N−1}, held axially)."""
    if far_end == "clamped" and stretch_modulus is not None:
        raise ValueError("far_end='clamped' is checked for an inextensible rod only")
    mu = math.inf if stretch_modulus is None else stretch_modulus
    k = math.sqrt(mu * eps) if stretch_modulus is not None and far_end == "hinged" else None

    def fun(x, y):
        uu, u1, u2, u3, w, v = y
        P = phi - eps * w
        return np.vstack([u1, u2, u3, -P * u2 + eps * v * u1 - dW(x, uu), v, -0.5 * u1**2 - P / mu])

    def bc(ya, yb):
        P_L = phi - eps * yb[4]
        if far_end == "free":
            return np.array([ya[0], ya[2], ya[4], yb[2], yb[3] + P_L * yb[1], P_L])
        if far_end == "clamped":
            return np.array([ya[0], ya[2], ya[4], yb[0], yb[1], yb[5]])
        far = yb[5] if k is None else P_L - k * yb[5]
        return np.array([ya[0], ya[2], ya[4], yb[0], yb[2], far])

    x, uu, vv = s.x, s.u, s.v
    if extend > 0:
        if far_end != "hinged" or stretch_modulus is not None:
            raise ValueError("extend continues a hinged, inextensible rod only")
        h = x[1] - x[0]
        more = int(round(extend * x[-1] / h))
        x = np.concatenate([x, x[-1] + h * np.arange(1, more + 1)])
        uu, vv = (np.concatenate([a, np.zeros(more)]) for a in (uu, vv))
    spline = make_interp_spline(x, uu, k=5)
    w = np.concatenate([[0.0], np.cumsum(0.5 * (vv[1:] + vv[:-1]) * np.diff(x))])
    sol = solve_bvp(fun, bc, x, np.vstack([spline(x, k) for k in range(4)] + [w, vv]), tol=tol, max_nodes=10**6)
    assert sol.status == 0, sol.message
    xf = np.linspace(0.0, x[-1], 400001)
    j = int(np.argmax(np.abs(sol.sol(xf)[0])))
    lo, hi = xf[max(j - 1, 0)], xf[min(j + 1, xf.size - 1)]
    crest = brentq(lambda t: sol.sol(t)[1], lo, hi, xtol=1e-14) if sol.sol(lo)[1] * sol.sol(hi)[1] < 0 else xf[j]
    a, b = sol.x[:-1, None], sol.x[1:, None]
    xq = (0.5 * (a + b) + 0.5 * (b - a) * _GAUSS[0]).ravel()
    yq = sol.sol(xq)
    P = phi - eps * yq[4]
    dens = 0.5 * yq[2] ** 2 + W(xq, yq[0]) + 0.5 * eps * yq[5] ** 2 + P**2 / (2 * mu)
    energy = float(np.sum((0.5 * (b - a) * _GAUSS[1]).ravel() * dens))
    tail = 0.0 if k is None else 0.5 * k * sol.sol(x[-1])[5] ** 2
    return float(abs(sol.sol(crest)[0])), -phi * sol.sol(0.0)[5] + energy + tail


def strut_maxwell(dW, W, phi, q, coefficients, tol=1e-10):
    """(φ_M, solve_bvp's status, its nodes): the infinite strut's Maxwell load by solve_bvp, independently of mtlib's
    Fourier series: a half period [0, T/2] of u'''' + φu'' + W'(u) = 0 with u = u'' = 0 at both ends, the optimal
    period's condition H = 0 (the first integral ½u''² − u'u''' − ½φu'² − W, minus the energy per length at the best
    wavelength) and zero energy over the half period; the unknowns T/2 and φ, started at the load ``phi`` from the odd
    sine series Σ b_k sin kθ (``coefficients``, k = 1, 3, ...) at wavenumber ``q``. ``dW(u)``, ``W(u)``: the medium."""
    def f(s, y, p):
        half, load = p
        u, u1, u2, u3, _ = y
        return half * np.vstack([u1, u2, u3, -load * u2 - dW(u), 0.5 * u2**2 + W(u) - 0.5 * load * u1**2])

    def bc(y0, y1, p):
        return np.array([y0[0], y0[2], y1[0], y1[2], y0[3] + 0.5 * p[1] * y0[1], y0[4], y1[4]])

    s = np.linspace(0, 1, 201)
    b = np.asarray(coefficients, dtype=float)
    ks = 2 * np.arange(b.size) + 1
    th = np.pi * s[:, None] * ks
    y = np.vstack([np.sin(th) @ b, q * (np.cos(th) @ (ks * b)), -q**2 * (np.sin(th) @ (ks**2 * b)),
                   -q**3 * (np.cos(th) @ (ks**3 * b)), 0 * s])
    sol = solve_bvp(f, bc, s, y, p=[np.pi / q, phi], tol=tol, max_nodes=100000)
    return float(sol.p[1]), sol.status, sol.x.size
