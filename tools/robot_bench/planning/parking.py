"""Problem 11.13: a parking manoeuvre for the unicycle by Cartesian polynomials (book Sect. 11.5.3).

Path (the manual's form, s in [0, 1]):
    x(s) = s^3 x_f - (s-1)^3 x_i + alpha_x s^2 (s-1) + beta_x s (s-1)^2, the same for y,
with alpha_x = k_f cos theta_f - 3 x_f, beta_x = k_i cos theta_i + 3 x_i, alpha_y = k_f sin theta_f
- 3 y_f, beta_y = k_i sin theta_i + 3 y_i: the boundary conditions [x'; y'] = k [cos theta; sin theta]
at both ends (x'(0) = beta_x - 3 x_i, x'(1) = 3 x_f + alpha_x).
Geometric inputs from flatness (book (11.45)-(11.47)): v~(s) = sign(k) sqrt(x'^2 + y'^2),
theta(s) = atan2(y', x') (+ pi when backward), omega~(s) = (y'' x' - x'' y') / (x'^2 + y'^2).
Uniform time scaling s = t / T (book (11.54), (11.55)): v(t) = v~(s) / T, omega(t) = omega~(s) / T.
The bench plays the scaled inputs as primitives of duration h = T / N: over [t_k, t_k + h], w_k =
(theta(s_k+1) - theta(s_k)) / h (the heading exact at every knot) and v_k = (arc length of the
piece) / h (the length exact), both integrals by 8-point Gauss-Legendre quadrature.
"""
import math

import numpy as np
from numpy.polynomial import Polynomial as P

from robot_bench.errors import ToolError
from robot_bench.planning import spaces

DENSE = 200001  # samples of s in [0, 1] for the peaks (step 5e-6)


def coefficients(qi, qf, ki, kf):
    """(alpha_x, beta_x, alpha_y, beta_y) of the manual's polynomials."""
    return (kf * math.cos(qf[2]) - 3.0 * qf[0], ki * math.cos(qi[2]) + 3.0 * qi[0],
            kf * math.sin(qf[2]) - 3.0 * qf[1], ki * math.sin(qi[2]) + 3.0 * qi[1])


def polynomials(qi, qf, ki, kf):
    """x(s), y(s) as numpy Polynomials."""
    ax, bx, ay, by = coefficients(qi, qf, ki, kf)
    s, s1 = P([0.0, 1.0]), P([-1.0, 1.0])
    x = s ** 3 * qf[0] - s1 ** 3 * qi[0] + ax * s ** 2 * s1 + bx * s * s1 ** 2
    y = s ** 3 * qf[1] - s1 ** 3 * qi[1] + ay * s ** 2 * s1 + by * s * s1 ** 2
    return x, y


def geometric_inputs(x, y, s, sign=1.0):
    """v~(s), omega~(s) at the samples s (book (11.46), (11.47))."""
    dx, dy, ddx, ddy = x.deriv()(s), y.deriv()(s), x.deriv(2)(s), y.deriv(2)(s)
    sq = dx * dx + dy * dy
    return sign * np.sqrt(sq), (ddy * dx - ddx * dy) / sq


def _gauss(f, a, b, n=8):
    """The integral of f over [a, b] by n-point Gauss-Legendre quadrature."""
    u, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * float(np.sum(w * f(0.5 * (b - a) * u + 0.5 * (a + b))))


def primitives(x, y, T, n, sign):
    """The scaled inputs as n primitives of duration T / n: [(v_k, w_k, h)]."""
    h, out = T / n, []
    for k in range(n):
        a, b = k / n, (k + 1) / n
        length = _gauss(lambda s: geometric_inputs(x, y, s, sign)[0], a, b)
        turn = _gauss(lambda s: geometric_inputs(x, y, s, sign)[1], a, b)
        out.append((length / h, turn / h, h))
    return out


def integrate(q0, prims):
    """The pose after playing primitives [(v, w, duration)] from q0, exact arcs: (len + 1, 3)."""
    poses = [np.asarray(q0, float)]
    for v, w, d in prims:
        poses.append(spaces.arc(poses[-1], v, w, [d])[0])
    return np.array(poses)


def plan(p):
    """Problem P (dict: qi, qf, ki, kf, T_s, primitive_s, v_max, w_max) -> result dict."""
    qi, qf, ki, kf = p["qi"], p["qf"], p["ki"], p["kf"]
    sign = 1.0 if ki > 0 else -1.0
    x, y = polynomials(qi, qf, ki, kf)
    s = np.linspace(0.0, 1.0, DENSE)
    vt, wt = geometric_inputs(x, y, s, sign)
    if float(np.min(np.abs(vt))) <= 1e-9:
        raise ToolError(f"the path stops (x' = y' = 0) at s = {s[np.argmin(np.abs(vt))]:.6f}: "
                        f"no geometric inputs there; choose other k_i, k_f")
    iv, iw = int(np.argmax(np.abs(vt))), int(np.argmax(np.abs(wt)))
    vmax_t, wmax_t = float(abs(vt[iv])), float(abs(wt[iw]))
    T = p["T_s"]
    T_min = max(vmax_t / p["v_max"], wmax_t / p["w_max"])
    if T < T_min * (1.0 - 1e-12):
        raise ToolError(f"T = {T:g} s is too short for the bounds: max |v~| = {vmax_t:.4f}, "
                        f"max |omega~| = {wmax_t:.4f}, the smallest T that meets v_max = "
                        f"{p['v_max']:g} m/s and w_max = {p['w_max']:g} rad/s is {T_min:.4f} s")
    n = int(round(T / p["primitive_s"]))
    if n < 1 or abs(n * p["primitive_s"] - T) > 1e-9 * T:
        raise ToolError(f"T = {T:g} s is not a whole number of primitive_s = "
                        f"{p['primitive_s']:g} s")
    prims = primitives(x, y, T, n, sign)
    poses = integrate(qi, prims)
    err = poses[-1] - np.asarray(qf, float)
    length = _gauss(lambda u: np.abs(geometric_inputs(x, y, u, sign)[0]), 0.0, 1.0, 64)
    return {"coeffs": coefficients(qi, qf, ki, kf), "x": x, "y": y, "s": s, "v_tilde": vt,
            "w_tilde": wt, "v_tilde_max": vmax_t, "s_v_max": float(s[iv]),
            "w_tilde_max": wmax_t, "s_w_max": float(s[iw]), "T_min_s": T_min,
            "v_max": vmax_t / T, "w_max": wmax_t / T, "primitives": prims, "poses": poses,
            "end_error_m": float(math.hypot(err[0], err[1])),
            "end_error_rad": float(abs(spaces.wrap(err[2]))), "length_m": length}
