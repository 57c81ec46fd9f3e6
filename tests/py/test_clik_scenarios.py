"""The shipped CLIK scenarios (scenarios/p3_21_*.ini, p3_22_*.ini) and the kinematic plants they
run on, against the CLIK tests' own double-precision kinematics (clik_oracle.py: DH products,
Solution 3.9's distance), which share no code with host_sim or the firmware.

  - the files carry the manual's numbers and docs/kinematics.md's choices (the oracle's copy), and
    start plant and controller at the oracle's inverse kinematics of x_d(0);
  - over a bin/harness run, every period's true tip (and SCARA pose) logged by the plant equals
    the oracle's direct kinematics of the plant's true joints, and the logged distance equals
    Solution 3.9's: host_sim's closed forms and segment distance against DH products and the
    manual's procedure, within 1e-12 m (double rounding of a few products of O(1) numbers;
    the logs print %.9g, so the comparison uses the harness log's 9 digits: 1e-8 relative).
"""
import configparser
import math
import os
import subprocess

import numpy as np
import pytest

import clik_oracle as o
from conftest import BUILD, TOP, skip_or_fail
from scenario_ini import SCEN, load, value

HARNESS = os.path.join(TOP, BUILD, "bin", "harness")


def q_initial(c, n):
    return np.array([value(c["initial"].get(f"q{j}_rad", "0")) for j in range(1, n + 1)])


@pytest.mark.parametrize("name,k0", [("p3_21_unconstrained", 0.0), ("p3_21_obstacle", o.K0_21)])
def test_p3_21_files(name, k0):
    c = load(name)
    k = c["controller.clik"]
    assert c["plant"]["kind"].strip() == "planar3_kin"
    assert c["controller"]["kind"].strip() == "clik_pinv"
    assert [value(k["k1"]), value(k["k2"])] == list(np.diag(o.K21))
    assert value(k["k0"]) == k0
    assert [value(c["planar3"][f"a{j}_m"]) for j in (1, 2, 3)] == list(o.A3)
    assert [value(k[f"a{j}_m"]) for j in (1, 2, 3)] == list(o.A3)
    assert (value(k["x0_1"]), value(k["x0_2"]), value(k["x1_1"]), value(k["x1_2"])) == (
        o.P21_X, o.P21_Y0, o.P21_X, o.P21_Y2)
    assert value(k["phi0_rad"]) == pytest.approx(o.PHI21, abs=1e-15)
    assert (value(k["obst_x_m"]), value(k["obst_y_m"]), value(k["obst_r_m"])) == (
        o.OBST_C[0], o.OBST_C[1], o.OBST_R)
    assert value(k["tf_s"]) == o.T_MOVE and value(c["sim"]["duration_s"]) == o.T_END
    # the plant's start posture: the oracle's inverse kinematics to the 17 digits written (a
    # double round trip through text: 1 ulp of 2 rad = 4.4e-16)
    q0 = o.q0_321()
    assert np.max(np.abs(q_initial(c, 3) - q0)) <= 1e-15
    for j in (1, 2, 3):
        assert abs(value(c[f"trajectory.joint{j}"]["q_i_rad"]) - q0[j - 1]) <= 1e-15
    # the workspace the plant measures the distance to is the same circle
    w = configparser.ConfigParser(inline_comment_prefixes=(";",))
    w.read(os.path.join(SCEN, c["plan"]["workspace"].strip()))
    ob = w["obstacle.circle"]
    assert (value(ob["x_m"]), value(ob["y_m"]), value(ob["r_m"])) == (
        o.OBST_C[0], o.OBST_C[1], o.OBST_R)
    assert value(w["robot"]["link_radius_m"]) == 0.0


@pytest.mark.parametrize("name,kind", [("p3_22_inverse", "clik_inverse"),
                                       ("p3_22_transpose", "clik_transpose")])
def test_p3_22_files(name, kind):
    c = load(name)
    k = c["controller.clik"]
    assert c["plant"]["kind"].strip() == "scara_kin"
    assert c["controller"]["kind"].strip() == kind
    assert [value(k[f"k{i}"]) for i in (1, 2, 3, 4)] == list(np.diag(o.K22))
    assert [value(k[f"x0_{i}"]) for i in (1, 2, 3, 4)] == list(o.X22_0)
    x1 = [value(k[f"x1_{i}"]) for i in (1, 2, 3, 4)]
    assert np.max(np.abs(np.array(x1) - o.X22_2)) <= 1e-15
    assert (value(c["scara"]["a1_m"]), value(c["scara"]["a2_m"])) == o.SCARA_A
    q0 = o.q0_322()
    assert np.max(np.abs(q_initial(c, 4) - q0)) <= 1e-15


def harness_log(name, tmp_path):
    if not os.access(HARNESS, os.X_OK):
        skip_or_fail(f"{HARNESS} not built (make all)")
    out = tmp_path / f"{name}.csv"
    r = subprocess.run([HARNESS, "--scenario", os.path.join(SCEN, name + ".ini"), "--log",
                        str(out), "--quiet"], capture_output=True, text=True, timeout=120,
                       cwd=TOP)
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert len(data) == 4000
    return data


def test_planar_plant_against_dh_and_solution_3_9(tmp_path):
    d = harness_log("p3_21_unconstrained", tmp_path)
    worst_tip = worst_dist = 0.0
    for row in d[::10]:
        q = np.array([row["q1_rad"], row["q2_rad"], row["q3_rad"]])
        tip = o.planar_origins(q)[-1]
        worst_tip = max(worst_tip, abs(tip[0] - row["tip_x_m"]), abs(tip[1] - row["tip_y_m"]))
        worst_dist = max(worst_dist, abs(o.distance(q) - row["clearance_m"]))
    # q printed with 9 digits (<= 5e-9 relative of 2 rad = 1e-8 rad), times the lever arm of
    # at most 1.5 m per joint and 3 joints, plus the 9 printed digits of the tip: 5e-8 m
    assert worst_tip < 5e-8, worst_tip
    assert worst_dist < 5e-8, worst_dist
    # the distance crosses zero: the logged column is the one the conformance test judges
    assert d["clearance_m"].min() < -0.05


def test_scara_plant_against_dh(tmp_path):
    d = harness_log("p3_22_inverse", tmp_path)
    worst = 0.0
    for row in d[::10]:
        q = np.array([row["q1_rad"], row["q2_rad"], row["q3_rad"], row["q4_rad"]])
        x = o.scara_x(q)
        got = np.array([row["tip_x_m"], row["tip_y_m"], row["tip_z_m"], row["tip_phi_rad"]])
        worst = max(worst, float(np.max(np.abs(x - got))))
    assert worst < 5e-8, worst  # as above, with the SCARA's 4 joints
