"""`robot-bench torques` (Problem 7.7: the minimal parameterization of Problem 7.4 plus J^T h_e)
against two independent models, and its command line.

1. A Newton-Euler recursion written here (book Sect. 7.5 in the plane, not the Lagrangian
   regressor the tool uses): link 2 with the payload as a point mass at its tip and the tip force
   as its boundary condition, then link 1 carrying motor 2 (its mass at the elbow, its rotor
   spinning at qd1 + k_r2 qd2), then the gears: tau_i = k_ri I_mi (rotor i's angular
   acceleration) + the torque its gear passes to the link. The tip force enters as a force at
   the tip, not through a Jacobian, so J^T h_e is checked too.
2. `host_sim model arm2` (the plant's model in C, from the body Jacobians; no payload, no friction):
   fed the tool's q, qd and tau with h_e = 0 and no payload, it must give back the trajectory's qdd.
3. At rest (t = 0, the arm stretched along +x) by hand: g = [(m_l1 l1 + m_m2 a1 + m_l2 a1 + m_l2 l2)
   g, m_l2 l2 g] = [105 * 9.81, 25 * 9.81] N m and J(0) = [[0, 0], [2, 1]], so tau = [1030.05 +
   2 h_y, 245.25 + h_y].
Bounds: everything is double; the torques reach ~5e3 N m, so rounding is ~1e-12 N m: 1e-8 N m
(1) and (3). (2): host_sim solves B qdd = tau - C qd - g with lambda_min(B) > 20 kg m^2, so a
rounding of 1e-12 N m moves qdd by < 1e-13: bound 1e-9 rad/s^2 (a wrong Coriolis sign or a
missing rotor term changes qdd by > 1e-2).
"""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from robot_bench import torques

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
SIM = os.path.join(TOP, BUILD, "bin", "host_sim")
SCEN = os.path.join(TOP, "scenarios", "plant", "p8_11.ini")
# p8_11.ini's [arm2] (book data of Sect. 7.3.2), written out so that the check does not share the
# tool's reader; the tool reads the same file
ARM = dict(a1=1.0, a2=1.0, l1=0.5, l2=0.5, ml1=50.0, ml2=50.0, il1=10.0, il2=10.0, kr1=100.0,
           kr2=100.0, mm2=5.0, im1=0.01, im2=0.01, g=9.81)


def cross(r, f):
    return r[0] * f[1] - r[1] * f[0]


def perp(r):
    return np.array([-r[1], r[0]])


def newton_euler(q, qd, qdd, h_e, m_load):
    """Joint torques by a planar Newton-Euler recursion (see the module docstring)."""
    p = ARM
    g0 = np.array([0.0, -p["g"]])
    u1 = np.array([math.cos(q[0]), math.sin(q[0])])
    u2 = np.array([math.cos(q[0] + q[1]), math.sin(q[0] + q[1])])
    w1, al1 = qd[0], qdd[0]
    w2, al2 = qd[0] + qd[1], qdd[0] + qdd[1]
    # forward: accelerations of the points, a = a_joint + alpha x r - w^2 r
    r_e, r_c1 = p["a1"] * u1, p["l1"] * u1
    a_e = al1 * perp(r_e) - w1 ** 2 * r_e
    a_c1 = al1 * perp(r_c1) - w1 ** 2 * r_c1
    r_2c, r_2t = p["l2"] * u2, p["a2"] * u2
    a_c2 = a_e + al2 * perp(r_2c) - w2 ** 2 * r_2c
    a_t = a_e + al2 * perp(r_2t) - w2 ** 2 * r_2t
    h = np.asarray(h_e, dtype=float)
    # link 2 + payload: force from link 1 at the elbow, torque of its gear about the elbow
    f2 = p["ml2"] * (a_c2 - g0) + m_load * (a_t - g0) + h
    tg2 = (p["il2"] * al2 + cross(r_2c, p["ml2"] * (a_c2 - g0)) +
           cross(r_2t, m_load * (a_t - g0)) + cross(r_2t, h))
    al_r2 = qdd[0] + p["kr2"] * qdd[1]  # rotor 2, carried by link 1
    tau2 = tg2 + p["kr2"] * p["im2"] * al_r2
    # link 1 + motor 2 (mass at the elbow, rotor inertia): moments about the base joint; link 2
    # acts on it with -f2 at the elbow and -tg2 through the gear
    tg1 = (p["il1"] * al1 + cross(r_c1, p["ml1"] * (a_c1 - g0)) +
           cross(r_e, p["mm2"] * (a_e - g0)) + p["im2"] * al_r2 + tg2 + cross(r_e, f2))
    tau1 = tg1 + p["kr1"] * p["im1"] * (p["kr1"] * qdd[0])
    return np.array([tau1, tau2])


def run_tool(*args):
    r = subprocess.run([sys.executable, "-m", "robot_bench", "torques", "--build", BUILD,
                        "--scenario", SCEN] + list(args), cwd=TOP, capture_output=True, text=True)
    return r


def rows_of(text):
    lines = text.splitlines()
    assert lines[0] == torques.COLUMNS
    return np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


@pytest.fixture(scope="module")
def built():
    if not os.access(SIM, os.X_OK):
        pytest.skip(f"{SIM} not built")


@pytest.mark.parametrize("traj", [1, 2, 3])
def test_against_newton_euler(built, traj):
    h_e, m_load = (500.0, -300.0), 10.0
    r = run_tool("--trajectory", str(traj), "--dt", "0.01", "--h-e", *map(str, h_e),
                 "--payload-kg", str(m_load))
    assert r.returncode == 0, r.stderr
    rows = rows_of(r.stdout)
    assert rows.shape == (101, 11)
    q_i, q_f = torques.TRAJECTORIES[traj]
    assert np.allclose(rows[0, 1:3], q_i, atol=0) and np.allclose(rows[-1, 1:3], q_f, atol=1e-15)
    for row in rows:
        q, qd, qdd, tau = row[1:3], row[3:5], row[5:7], row[7:9]
        assert np.allclose(tau, newton_euler(q, qd, qdd, h_e, m_load), rtol=0, atol=1e-8), row
    # the tip force's share is J^T h_e: against the rows' totals without the force
    r0 = run_tool("--trajectory", str(traj), "--dt", "0.01", "--h-e", "0", "0",
                  "--payload-kg", str(m_load))
    assert np.allclose(rows[:, 7:9] - rows[:, 9:11], rows_of(r0.stdout)[:, 7:9], rtol=0, atol=1e-8)


def test_against_host_sim_model(built):
    for traj in (1, 2, 3):
        r = run_tool("--trajectory", str(traj), "--dt", "0.02", "--h-e", "0", "0")
        assert r.returncode == 0, r.stderr
        rows = rows_of(r.stdout)
        inp = "\n".join(" ".join(repr(float(v)) for v in np.r_[row[1:5], row[7:9]])
                        for row in rows) + "\n"
        out = subprocess.run([SIM, "model", "arm2", "--scenario", SCEN], input=inp,
                             capture_output=True, text=True, check=True).stdout
        got = np.array([[float(v) for v in ln.split()] for ln in out.splitlines()])
        assert np.allclose(got[:, 0:2], rows[:, 5:7], rtol=0, atol=1e-9), traj


def test_at_rest_by_hand(built):
    r = run_tool("--trajectory", "2", "--dt", "0.5", "--h-e", "500", "-300")
    row = rows_of(r.stdout)[0]
    assert np.allclose(row[1:7], 0.0, atol=0)
    assert np.allclose(row[7:9], [105 * 9.81 + 2 * -300.0, 25 * 9.81 - 300.0], rtol=0, atol=1e-8)
    assert np.allclose(row[9:11], [2 * -300.0, -300.0], rtol=0, atol=1e-12)


def test_command_line_errors(built):
    for args in (["--trajectory", "4"], ["--dt", "0"], ["--t-f", "nan"], ["--payload-kg", "-1"]):
        r = run_tool(*args)
        assert r.returncode == 2, args
        assert r.stdout == "" and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
    r = run_tool("--build", "/nonexistent")
    assert r.returncode == 2 and "not built" in r.stderr
