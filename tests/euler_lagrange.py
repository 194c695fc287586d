"""The independent check of the tests: scipy's solve_bvp on the Euler–Lagrange equation of a solution's problem,
u'''' + (P u')' + W'(u) = 0, P = φ − εw, w' = v, v' = −½u'² (hinged ends, v(L) = 0), started from the solution on
its own domain. The equation knows nothing of stability, so it checks saddles as well as minima."""
import math

import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import make_interp_spline


def euler_lagrange(s, phi, eps, dW, W, stretch_modulus=None, far_end="hinged"):
    """(max|u|, E) of solve_bvp (tol 1e-9) from the Solution ``s``; ``dW(x, u)``, ``W(x, u)`` the medium's force and
    energy density (x for a medium that varies along the rod). The energy by the trapezoid rule on 4e5 points.

    A compressible rod (``stretch_modulus`` mu): v' = −(½u'² + P/mu), the stretch energy P²/(2mu), and at x = L the
    straight tail's spring P(L) = √(mu eps) v(L) with its energy ½√(mu eps) v(L)².

    ``far_end="free"``: no moment, no shear and no axial force at x = L: u''(L) = 0, u'''(L) + P u'(L) = 0, P(L) = 0,
    and u(L), v(L) free."""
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
        far = yb[5] if k is None else P_L - k * yb[5]
        return np.array([ya[0], ya[2], ya[4], yb[0], yb[2], far])

    spline = make_interp_spline(s.x, s.u, k=5)
    w = np.concatenate([[0.0], np.cumsum(0.5 * (s.v[1:] + s.v[:-1]) * np.diff(s.x))])
    sol = solve_bvp(fun, bc, s.x, np.vstack([spline(s.x, k) for k in range(4)] + [w, s.v]), tol=1e-9,
                    max_nodes=500000)
    assert sol.status == 0, sol.message
    xf = np.linspace(0.0, s.x[-1], 400001)
    yf = sol.sol(xf)
    P = phi - eps * yf[4]
    dens = 0.5 * yf[2] ** 2 + W(xf, yf[0]) + 0.5 * eps * yf[5] ** 2 + P**2 / (2 * mu)
    tail = 0.0 if k is None else 0.5 * k * yf[5][-1] ** 2
    return float(np.max(np.abs(yf[0]))), -phi * yf[5][0] + float(np.trapezoid(dens, xf)) + tail
