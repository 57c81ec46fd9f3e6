"""Problem 11.13 (robot-bench plan-parking, scenarios/planning/p11_13.ini): Cartesian polynomials
for the unicycle, q_i = (0, 0, 0) to q_f = (2, 1, pi/2), k_i = k_f = 1, T = 10.

Derived here by hand, in exact rational arithmetic (fractions.Fraction), not from the planner:
  - the boundary conditions [x'; y'] = k [cos theta; sin theta] at s = 0 and 1 on the manual's
    polynomial x(s) = s^3 x_f - (s-1)^3 x_i + alpha_x s^2 (s-1) + beta_x s (s-1)^2 give
    x'(0) = beta_x - 3 x_i = 1 and x'(1) = 3 x_f + alpha_x = 0, so beta_x = 1, alpha_x = -6; for
    y: beta_y = 0, alpha_y = 1 - 3 = -2: the manual's numbers. The plan's must be these exactly
    (the planner's cos(pi/2) = 6e-17 vanishes in -6 + 6e-17 = -6 in double);
  - omega~(s) = (y'' x' - x'' y') / (x'^2 + y'^2) at s = 1: x' = 0, y' = 1, x'' = -10,
    y'' = -2, so omega~(1) = 10 exactly (the manual's peak); no s of a 10^5-point grid gives more,
    and the plan's peak is 10 to 1e-12 (a few ulps of 10);
  - the bounds (the workspace's v_max = 2 m/s, omega_max = 8 rad/s): with s = t both are
    exceeded (max v~ > 2, 10 > 8, the manual's "both the inputs violate the given bounds"); after
    uniform scaling by T = 10 the peaks are exactly 1/10 of the unscaled ones, within both;
  - the primitives: durations summing to T = 10 (1e-12); each |v_k| and |omega_k| at most the
    scaled peak (an average over an interval cannot exceed its maximum; 1e-12 for rounding);
  - played from q_i (integrated here by RK4 at 1 ms, not the planner's exact arcs), they end
    within 0.15 mm of q_f (2 pi r / 4096 = 0.153 mm: one encoder count of wheel travel on the
    bench base, r = 0.1 m, 4096 counts per turn: the approximation is below what the bench can
    measure) and the heading within 1e-6 rad (the planner makes it exact at every knot; 1e-6 is
    the RK4's own error over 10 s at 1 ms, far above rounding);
  - the approximation is second order: halving the primitives' duration divides the end error by
    4 (between 3.5 and 4.5): the heading and the length are exact per interval, the position
    error per interval O(h^3);
  - bad input: one line on stderr, exit 2, no plan file, no traceback.
"""
import math
import os
from fractions import Fraction as F

import numpy as np

from robot_bench.planning import parking, planfile

import plan_oracle

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WS = os.path.join(TOP, "scenarios", "planning", "p11_13.ini")


def pmul(a, b):
    out = [F(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def padd(*ps):
    out = [F(0)] * max(len(p) for p in ps)
    for p in ps:
        for i, x in enumerate(p):
            out[i] += x
    return out


def pscale(c, p):
    return [c * x for x in p]


def pder(p):
    return [i * x for i, x in enumerate(p)][1:]


def pval(p, s):
    return sum(x * s ** i for i, x in enumerate(p))


S, S1 = [F(0), F(1)], [F(-1), F(1)]  # s, s - 1


def manual_poly(qi, qf, alpha, beta):
    """The manual's x(s) (power basis, Fractions)."""
    return padd(pscale(qf, pmul(S, pmul(S, S))), pscale(-qi, pmul(S1, pmul(S1, S1))),
                pscale(alpha, pmul(pmul(S, S), S1)), pscale(beta, pmul(S, pmul(S1, S1))))


X = manual_poly(F(0), F(2), F(-6), F(1))
Y = manual_poly(F(0), F(1), F(-2), F(0))


def omega(s):
    dx, dy = pval(pder(X), s), pval(pder(Y), s)
    ddx, ddy = pval(pder(pder(X)), s), pval(pder(pder(Y)), s)
    return (ddy * dx - ddx * dy) / (dx * dx + dy * dy)


def test_coefficients_meet_the_boundary_conditions():
    # position at the ends, and [x', y'] = k [cos, sin] of theta_i = 0, theta_f = pi/2, k = 1
    assert (pval(X, 0), pval(Y, 0), pval(X, 1), pval(Y, 1)) == (0, 0, 2, 1)
    assert (pval(pder(X), 0), pval(pder(Y), 0)) == (1, 0)
    assert (pval(pder(X), 1), pval(pder(Y), 1)) == (0, 1)
    assert omega(F(1)) == 10


def play_rk4(prims, q, dt=1e-3):
    x, y, th = q
    for v, w, d in prims:
        n = round(d / dt)
        for _ in range(n):
            k1 = (v * math.cos(th), v * math.sin(th))
            k2 = (v * math.cos(th + 0.5 * dt * w), v * math.sin(th + 0.5 * dt * w))
            k4 = (v * math.cos(th + dt * w), v * math.sin(th + dt * w))
            x += dt / 6 * (k1[0] + 4 * k2[0] + k4[0])  # k2 = k3: theta is independent of x, y
            y += dt / 6 * (k1[1] + 4 * k2[1] + k4[1])
            th += dt * w
    return x, y, th


def test_plan(plan_cli, tmp_path):
    out = tmp_path / "p.plan"
    r = plan_cli("plan-parking", WS, "--out", out, "--plot", tmp_path / "p.png")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.png").stat().st_size > 10000
    head, st, prims = planfile.read(str(out))
    assert [float(st[k]) for k in ("alpha_x", "beta_x", "alpha_y", "beta_y")] == [-6, 1, -2, 0]
    assert abs(float(st["w_tilde_peak_rad"]) - 10.0) < 1e-12
    assert abs(float(st["s_w_tilde_peak"]) - 1.0) < 1e-12
    xs, ys = (np.polynomial.Polynomial([float(c) for c in P]) for P in (X, Y))
    g = np.linspace(0.0, 1.0, 100001)
    w = (ys.deriv(2)(g) * xs.deriv()(g) - xs.deriv(2)(g) * ys.deriv()(g)) / \
        (xs.deriv()(g) ** 2 + ys.deriv()(g) ** 2)
    assert np.max(np.abs(w)) <= 10.0 + 1e-12 and int(np.argmax(np.abs(w))) == len(g) - 1
    speed = lambda s: math.hypot(float(pval(pder(X), s)), float(pval(pder(Y), s)))  # noqa: E731
    v_peak = max(speed(i / 10000) for i in range(10001))
    assert abs(float(st["v_tilde_peak_m"]) - v_peak) < 1e-6  # the grid's step 1e-4: O(1e-8)
    assert v_peak > 2.0 and 10.0 > 8.0  # s = t breaks both bounds
    T = 10.0
    assert float(st["v_peak_m_s"]) == float(st["v_tilde_peak_m"]) / T <= 2.0
    assert float(st["w_peak_rad_s"]) == float(st["w_tilde_peak_rad"]) / T <= 8.0
    p = [(q["v_m_s"], q["w_rad_s"], q["duration_s"]) for q in prims]
    assert len(p) == 100 <= planfile.MAX_PRIMITIVES
    assert abs(sum(d for _, _, d in p) - T) < 1e-12
    assert max(abs(v) for v, _, _ in p) <= v_peak / T + 1e-12
    assert max(abs(w) for _, w, _ in p) <= 1.0 + 1e-12
    x, y, th = play_rk4(p, (0.0, 0.0, 0.0))
    assert math.hypot(x - 2.0, y - 1.0) <= 2 * math.pi * 0.1 / 4096
    assert abs(th - math.pi / 2) <= 1e-6
    assert abs(float(st["end_error_m"]) - math.hypot(x - 2.0, y - 1.0)) < 1e-6


def test_second_order():
    base = dict(qi=(0.0, 0.0, 0.0), qf=(2.0, 1.0, math.pi / 2), ki=1.0, kf=1.0, T_s=10.0,
                v_max=2.0, w_max=8.0)
    e = [parking.plan(dict(base, primitive_s=h))["end_error_m"] for h in (0.2, 0.1, 0.05)]
    assert 3.5 < e[0] / e[1] < 4.5 and 3.5 < e[1] / e[2] < 4.5, e


def bad(plan_cli, tmp_path, edit, expect):
    plan_oracle.refused(plan_cli, tmp_path, "plan-parking", edit, expect, base=WS)


def test_too_short(plan_cli, tmp_path):
    # T = 1 s: the unscaled inputs (max v~ 3.03 > 2, max omega~ 10 > 8)
    bad(plan_cli, tmp_path, lambda s: s.replace("duration_s = 10", "duration_s = 1"),
        r"T = 1 s is too short .* smallest T .* is 1\.51\d* s")


def test_bad_inputs(plan_cli, tmp_path):
    bad(plan_cli, tmp_path, lambda s: s.replace("k_i = 1", "k_i = 0"), r"k_i: expected a number other than 0")
    bad(plan_cli, tmp_path, lambda s: s.replace("k_f = 1", "k_f = -1"), r"k_f: expected the sign of k_i")
    bad(plan_cli, tmp_path, lambda s: s.replace("primitive_s = 0.1", "primitive_s = 0.3"),
        r"not a whole number of primitive_s")
    bad(plan_cli, tmp_path, lambda s: s.replace("primitive_s = 0.1", "primitive_s = 0.05"),
        r"the plan has 200 primitives, more than the plan file's maximum of 128")
    bad(plan_cli, tmp_path, lambda s: s.replace("kind = unicycle", "kind = arm"), r"kind: expected unicycle")


def test_geometric_inputs_match_the_fractions():
    x, y = parking.polynomials((0.0, 0.0, 0.0), (2.0, 1.0, math.pi / 2), 1.0, 1.0)
    s = np.linspace(0.0, 1.0, 101)
    _, w = parking.geometric_inputs(x, y, s)
    want = [float(omega(F(i, 100))) for i in range(101)]
    assert np.max(np.abs(w - want)) < 1e-12
