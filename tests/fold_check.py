"""The independent check of the folds: the finite hinged rod of the Euler–Lagrange equation (tests/euler_lagrange.py),
u'''' + (P u')' + W'(u) = 0, P = φ − εw, w' = v, v' = −½u'² (u = u'' = 0 at both ends, w(0) = 0, v(L) = 0), continued
by scipy's solve_bvp in the end shortening v(0) with the load φ as the unknown parameter. The end shortening is a
regular coordinate through a fold (its derivative along the branch, −∂_φ∇E · w, is the fold's nondegeneracy
condition), so each solve is well posed there, and the fold is the extremum of φ(v(0)): Brent's method on it,
warm-starting every solve from the nearest one already made. Nothing of mtlib's discretisation enters but the start
profile, which only picks the branch."""
import math

import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import make_interp_spline
from scipy.optimize import minimize_scalar


def bvp_fold(x, u, v, phi, eps, dW, kind, *, tol=1e-9, step=1e-3, xtol=1e-7):
    """(φ at the fold, v(0) there, the number of solves) of the branch through the start (nodes ``x``, deflection
    ``u``, shortening ``v``, load ``phi``) of the hinged rod of length x[-1] in the medium of force ``dW(u)``;
    ``kind`` "min" (φ has a minimum at the fold) or "max". The search brackets the extremum from v(0) and
    v(0) + ``step`` (walking downhill in ±φ), then Brent to ``xtol`` in v(0): φ's error from that is ~φ''·xtol²,
    below solve_bvp's own at ``tol``."""
    L = float(x[-1])
    sign = 1.0 if kind == "min" else -1.0

    def fun(s, y, p):
        uu, u1, u2, u3, w, vv = y
        P = p[0] - eps * w
        return np.vstack([u1, u2, u3, -P * u2 + eps * vv * u1 - dW(uu), vv, -0.5 * u1**2])

    spline = make_interp_spline(x, u, k=5)
    w = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(x))])
    solved = [(float(v[0]), x, np.vstack([spline(x, k) for k in range(4)] + [w, v]), float(phi))]

    def load(v0):
        _, xs, ys, p = min(solved, key=lambda s: abs(s[0] - v0))
        sol = solve_bvp(fun, lambda ya, yb, p: np.array([ya[0], ya[2], ya[4], ya[5] - v0, yb[0], yb[2], yb[5]]),
                        xs, ys, p=[p], tol=tol, max_nodes=10**6)
        if sol.status != 0:
            raise RuntimeError(f"solve_bvp at v(0) = {v0}: {sol.message}")
        if not (abs(sol.x[-1] - L) < 1e-12 and math.isfinite(sol.p[0])):
            raise RuntimeError(f"solve_bvp at v(0) = {v0} gave no finite load")
        if len(solved) == 1 and solved[0][0] == v0 and solved[0][1] is x:
            solved.clear()  # the start profile, solved: warm-start from the solution from now on
        solved.append((v0, sol.x, sol.y, float(sol.p[0])))
        return sign * float(sol.p[0])

    v0 = float(v[0])
    r = minimize_scalar(load, bracket=(v0, v0 + step), method="brent", tol=xtol / max(abs(v0), 1.0))
    if not r.success:
        raise RuntimeError(f"no fold found from v(0) = {v0}: {r.message}")
    return sign * float(r.fun), float(r.x), r.nfev
