"""The independent check of the tests: scipy's solve_bvp on the Euler–Lagrange equation of a solution's problem,
u'''' + (P u')' + W'(u) = 0, P = φ − εw, w' = v, v' = −½u'² (hinged ends, v(L) = 0), started from the solution on
its own domain. The equation knows nothing of stability, so it checks saddles as well as minima."""
import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import make_interp_spline


def euler_lagrange(s, phi, eps, dW, W):
    """(max|u|, E) of solve_bvp (tol 1e-9) from the Solution ``s``; ``dW(x, u)``, ``W(x, u)`` the medium's force and
    energy density (x for a medium that varies along the rod). The energy by the trapezoid rule on 4e5 points."""
    def fun(x, y):
        uu, u1, u2, u3, w, v = y
        return np.vstack([u1, u2, u3, -(phi - eps * w) * u2 + eps * v * u1 - dW(x, uu), v, -0.5 * u1**2])

    def bc(ya, yb):
        return np.array([ya[0], ya[2], ya[4], yb[0], yb[2], yb[5]])

    spline = make_interp_spline(s.x, s.u, k=5)
    w = np.concatenate([[0.0], np.cumsum(0.5 * (s.v[1:] + s.v[:-1]) * np.diff(s.x))])
    sol = solve_bvp(fun, bc, s.x, np.vstack([spline(s.x, k) for k in range(4)] + [w, s.v]), tol=1e-9,
                    max_nodes=500000)
    assert sol.status == 0, sol.message
    xf = np.linspace(0.0, s.x[-1], 400001)
    yf = sol.sol(xf)
    dens = 0.5 * yf[2] ** 2 + W(xf, yf[0]) + 0.5 * eps * yf[5] ** 2
    return float(np.max(np.abs(yf[0]))), -phi * yf[5][0] + float(np.trapezoid(dens, xf))
