"""Problem 7.7: joint torques of the two-link arm along Example 7.2's trajectories, tip force.

    robot-bench torques [--build DIR] [--scenario F] [--trajectory 1|2|3] [--q-i Q1 Q2 --q-f Q1 Q2]
                        [--t-f S] [--dt S] [--h-e FX FY] [--payload-kg M] [--out FILE]

Model (Solution 7.7): the minimal parameterization of Problem 7.4, tau = Y'(q, qd, qdd) pi' with
the five parameters (S7.2) and the regressor (S7.3), plus the tip force through the Jacobian
transpose as in the book's eq. (7.42):
    tau = Y'(q, qd, qdd) pi' + J^T(q) h_e,
h_e the force the tip exerts on the environment, in the base frame (N; the tip force sensor's
reading, the environment on the tip, is -h_e; docs/conventions.md). Joint-side torques, N m.
The arm data are the scenario's [arm2] (default scenarios/plant/p8_11.ini: the book's Sect. 7.3.2
arm), read through `host_sim values`; viscous friction is not in Problem 7.4's model and is left
out; a tip payload (--payload-kg, default 0: Example 7.2 has none) augments link 2 as in Problem
8.14 (pi'_1 += a1 m_L, pi'_3 += a2 m_L).

Trajectories: the manual does not print Example 7.2's three motions (they are in the book).
Chosen, each a rest-to-rest quintic of Problem 4.1 from q_i to q_f in t_f (default 1 s), from the
arm stretched along +x:
    1  joint 1 alone: q1 0 -> pi/2, q2 = 0 (the stretched arm raised to the vertical)
    2  joint 2 alone: q1 = 0, q2 0 -> pi/2 (link 2 raised, link 1 held horizontal)
    3  both joints:   q1 0 -> pi/2, q2 0 -> pi/2 (the coupling terms largest)
--q-i/--q-f replace the end points. Default tip force h_e = [500 0] N (chosen: J^T h_e is then of
the order of the gravity torques, ~1000 N m, so both show).

Output: CSV on stdout (or --out), one row per dt from 0 to t_f:
    t_s,q1_rad,q2_rad,qd1_rad_s,qd2_rad_s,qdd1_rad_s2,qdd2_rad_s2,
    tau1_nm,tau2_nm,tau_h1_nm,tau_h2_nm      (one line)
with tau_h = J^T h_e the tip force's share of tau. Numbers with 17 significant digits.
"""
import math
import os
import sys

import numpy as np

from robot_bench import options
from robot_bench.errors import die
from robot_bench.scenario import scenario_numbers

NAME = "torques"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

ARM_KEYS = ("a1_m", "a2_m", "l1_m", "l2_m", "m_l1_kg", "m_l2_kg", "i_l1_kgm2", "i_l2_kgm2",
            "k_r1", "k_r2", "m_m2_kg", "i_m1_kgm2", "i_m2_kgm2", "g_m_s2")
# Example 7.2's motions as chosen here: (q_i, q_f), rad
TRAJECTORIES = {1: ((0.0, 0.0), (math.pi / 2, 0.0)),
                2: ((0.0, 0.0), (0.0, math.pi / 2)),
                3: ((0.0, 0.0), (math.pi / 2, math.pi / 2))}
COLUMNS = ("t_s,q1_rad,q2_rad,qd1_rad_s,qd2_rad_s,qdd1_rad_s2,qdd2_rad_s2,tau1_nm,tau2_nm,"
           "tau_h1_nm,tau_h2_nm")


def arm_params(sim_bin, path):
    """{key: value} of the scenario's [arm2] (ARM_KEYS), as host_sim reads them."""
    vals = scenario_numbers(sim_bin, path, [f"arm2.{k}" for k in ARM_KEYS])
    missing = [k for k, v in zip(ARM_KEYS, vals) if v is None]
    if missing:
        die(f"{path}: [arm2] does not set {', '.join(missing)}")
    return dict(zip(ARM_KEYS, vals))


def minimal_params(p, m_load_kg=0.0):
    """pi'_1..pi'_5 of Solution 7.4 (S7.2) from the physical data: with augmented link i of the
    book's eq. (7.83) (link 1 carries motor 2 at the elbow: m1 = m_l1 + m_m2, m1 lC1 =
    m_l1 (l1 - a1); I1 = I_l1 + m_l1 (l1 - a1)^2 about the elbow; link 2: m2 lC2 = m_l2 (l2 - a2),
    I2 = I_l2 + m_l2 (l2 - a2)^2), pi'_1 = a1 m1 + m1 lC1 + a1 m2, pi'_2 = a1 m1 lC1 + I1 +
    k_r1^2 I_m1, pi'_3 = a2 m2 + m2 lC2, pi'_4 = a2 m2 lC2 + I2, pi'_5 = I_m2; the payload at the
    tip adds m_L to m2 at lC2 = 0."""
    a1, a2, l1, l2 = p["a1_m"], p["a2_m"], p["l1_m"], p["l2_m"]
    m1 = p["m_l1_kg"] + p["m_m2_kg"]
    m1lc1 = p["m_l1_kg"] * (l1 - a1)
    i1 = p["i_l1_kgm2"] + p["m_l1_kg"] * (l1 - a1) ** 2
    m2 = p["m_l2_kg"] + m_load_kg
    m2lc2 = p["m_l2_kg"] * (l2 - a2)
    i2 = p["i_l2_kgm2"] + p["m_l2_kg"] * (l2 - a2) ** 2
    return np.array([a1 * m1 + m1lc1 + a1 * m2,
                     a1 * m1lc1 + i1 + p["k_r1"] ** 2 * p["i_m1_kgm2"],
                     a2 * m2 + m2lc2,
                     a2 * m2lc2 + i2,
                     p["i_m2_kgm2"]])


def regressor(p, q, qd, qdd):
    """Y'(q, qd, qdd), 2 x 5, of Solution 7.4 (S7.3)."""
    a1, a2, kr2, g = p["a1_m"], p["a2_m"], p["k_r2"], p["g_m_s2"]
    c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
    d1, d2 = qdd
    return np.array([
        [a1 * d1 + g * c1, d1,
         (2 * a1 * c2 + a2) * d1 + (a1 * c2 + a2) * d2 - 2 * a1 * s2 * qd[0] * qd[1]
         - a1 * s2 * qd[1] ** 2 + g * c12,
         d1 + d2, d1 + kr2 * d2],
        [0.0, 0.0, a2 * d2 + (a1 * c2 + a2) * d1 + a1 * s2 * qd[0] ** 2 + g * c12,
         d2 + d1, kr2 ** 2 * d2 + kr2 * d1]])


def jacobian(p, q):
    """J(q) of the tip position [a1 c1 + a2 c12, a1 s1 + a2 s12], m/rad."""
    a1, a2 = p["a1_m"], p["a2_m"]
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12]])


def quintic(q_i, q_f, t_f, t):
    """Problem 4.1's rest-to-rest quintic (a3 = 10 h / T^3, a4 = -15 h / T^4, a5 = 6 h / T^5):
    q, qd, qdd at t."""
    h, x = q_f - q_i, min(max(t / t_f, 0.0), 1.0)
    return (q_i + h * (10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5),
            h * (30 * x ** 2 - 60 * x ** 3 + 30 * x ** 4) / t_f,
            h * (60 * x - 180 * x ** 2 + 120 * x ** 3) / t_f ** 2)


def torque_rows(p, q_i, q_f, t_f, dt, h_e, m_load_kg=0.0):
    """[(t, q, qd, qdd, tau, tau_h)] every dt from 0 to t_f."""
    pi = minimal_params(p, m_load_kg)
    rows = []
    for k in range(int(round(t_f / dt)) + 1):
        t = min(k * dt, t_f)
        s = [quintic(q_i[j], q_f[j], t_f, t) for j in range(2)]
        q, qd, qdd = (np.array([s[0][i], s[1][i]]) for i in range(3))
        tau_h = jacobian(p, q).T @ np.asarray(h_e, dtype=float)
        rows.append((t, q, qd, qdd, regressor(p, q, qd, qdd) @ pi + tau_h, tau_h))
    return rows


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.split("\n")[0])
    options.add_build(ap)
    ap.add_argument("--scenario", default=os.path.join(TOP, "scenarios", "plant", "p8_11.ini"),
                    help="the arm's data: its [arm2] (default scenarios/plant/p8_11.ini)")
    ap.add_argument("--trajectory", type=int, choices=sorted(TRAJECTORIES), default=1,
                    help="Example 7.2's motion as chosen here (module help; default 1)")
    ap.add_argument("--q-i", type=float, nargs=2, metavar=("Q1", "Q2"), help="start, rad")
    ap.add_argument("--q-f", type=float, nargs=2, metavar=("Q1", "Q2"), help="end, rad")
    ap.add_argument("--t-f", type=float, default=1.0, help="duration, s (default 1)")
    ap.add_argument("--dt", type=float, default=0.001, help="row spacing, s (default 0.001)")
    ap.add_argument("--h-e", type=float, nargs=2, default=(500.0, 0.0), metavar=("FX", "FY"),
                    help="force of the tip on the environment, base frame, N (default 500 0)")
    ap.add_argument("--payload-kg", type=float, default=0.0, help="tip payload, kg (default 0)")
    ap.add_argument("--out", help="CSV file (default stdout)")
    a = ap.parse_args(argv)
    numbers = [a.t_f, a.dt, a.payload_kg, *a.h_e, *(a.q_i or ()), *(a.q_f or ())]
    if not all(math.isfinite(v) for v in numbers) or not 0 < a.dt <= a.t_f or a.t_f > 1e3 \
            or a.payload_kg < 0:
        die("--t-f, --dt, --h-e, --payload-kg, --q-i, --q-f: finite, 0 < dt <= t_f <= 1000, "
            "payload >= 0")
    sim_bin = os.path.join(a.build, "bin", "host_sim")
    if not os.access(sim_bin, os.X_OK):
        die(f"{sim_bin} is not built (make {sim_bin})")
    q_i, q_f = TRAJECTORIES[a.trajectory]
    rows = torque_rows(arm_params(sim_bin, a.scenario), a.q_i or q_i, a.q_f or q_f, a.t_f, a.dt,
                       a.h_e, a.payload_kg)
    out = open(a.out, "w") if a.out else sys.stdout
    try:
        print(COLUMNS, file=out)
        for t, q, qd, qdd, tau, tau_h in rows:
            vals = (t, *q, *qd, *qdd, *tau, *tau_h)
            print(",".join(f"{float(v):.17g}" for v in vals), file=out)
    finally:
        if a.out:
            out.close()
    return 0
