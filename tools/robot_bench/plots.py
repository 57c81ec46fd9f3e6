"""The project's one plotting tool (library + CLI): the manual's figures from harness, controller
and plant CSV logs, as PNG (numpy + matplotlib, Agg).

usage:
  robot-bench plots LOG.csv [LOG2.csv ...] --out DIR [--figure NAME]
      One figure from logs: bin/harness --log CSVs, `host_sim run` plant CSVs, or a make-run
      folder (out/<run>/, its ctl.csv + plant.csv joined per state). Without --figure the name
      is taken from the file name (p8_14.csv -> figure of scenario p8_14), else the generic
      "joints" figure (+ "torques" when the log has them). An overlay figure (several runs, e.g.
      p8_11_gains) takes one log per run in the table's order; fewer logs draw fewer runs.
  robot-bench plots LOG.csv --out DIR --figure columns -y COL [COL ...] [-x COL]
      Any columns of any CSV, one panel each.
  robot-bench plots --all [--build build] [--out out/plots] [--scenarios scenarios]
      `make plots`: runs every scenarios/*.ini (with a [controller] section through
      BUILD/bin/harness, plant-only files through `BUILD/bin/host_sim run`), logs into OUT/logs/,
      renders every figure of FIGURES into OUT/<figure>.png and writes OUT/index.md
      (figure -> scenarios -> PNG -> manual figure).
  robot-bench plots --list          the figure table

Library: load_csv(path) -> Log; render(name, {scenario: Log}, png) -> per-panel line stats;
join_run(run_dir) -> Log (harness column names); run_figures(run_dir, scenario_name) (make run);
FIGURES (the per-problem table), figure_for(scenario).
Figures name the solutions manual's figure ("Fig. S8.12" ...); every axis has its unit.
Style as in the manual: joint 1 solid, joint 2 dashed, references dotted; overlaid runs by colour.
Exit status: 0 done, 1 a run or figure failed, 2 bad usage (unknown figure, missing column).
"""
import argparse
import math
import os
import subprocess
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from robot_bench.timing.runfiles import read_csv_columns
from robot_bench import options

NAME = "plots"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

DPI = 110


# ---------------------------------------------------------------- logs
class Log(dict):
    """Column name -> float array (one row per period), plus the file it came from."""

    def __init__(self, cols, path="", params=None):
        super().__init__(cols)
        self.path = path
        self.params = dict(params or {})  # e.g. plane_angle_rad, p0_m (make-run task figure)


class MissingColumn(KeyError):
    pass


def load_csv(path):
    """A CSV with one header row of names and numeric rows (harness, controller, plant logs)."""
    names, data = read_csv_columns(path)
    return Log({n: data[:, i] for i, n in enumerate(names)}, path)


def join_run(run_dir):
    """A make-run folder's ctl.csv + plant.csv as one log with the harness's column names: each
    controller row joined with the plant row of the state it used (state_seq = plant period, as
    robot-bench run's tracking error); e = q_d - q_true."""
    ctl = load_csv(os.path.join(run_dir, "ctl.csv"))
    plant = load_csv(os.path.join(run_dir, "plant.csv"))
    period = np.rint(plant["t_s"] / 1e-3).astype(np.int64)
    index = {int(p): i for i, p in enumerate(period)}
    rows = np.array([index.get(int(s), -1) for s in ctl["state_seq"]], dtype=np.int64)
    ok = rows >= 0
    r = rows[ok]
    out = {k: v[ok] for k, v in ctl.items()}
    rename = {"x_m": "pose_x_m", "y_m": "pose_y_m", "theta_rad": "pose_th_rad", "ia1_a": "i_a_a"}
    for k in ("q1_rad", "q2_rad", "dq1_rad_s", "dq2_rad_s", "tau1_nm", "tau2_nm", "ia1_a",
              "tip_x_m", "tip_y_m", "f_x_n", "f_y_n", "x_m", "y_m", "theta_rad", "q3_rad",
              "q4_rad", "dq3_rad_s", "dq4_rad_s", "tip_z_m", "tip_phi_rad", "clearance_m",
              "cam_s1_x", "cam_s1_y", "cam_s2_x", "cam_s2_y"):
        if k in plant:
            out[rename.get(k, k)] = plant[k][r]
    # the CLIK laws' joint velocity is their command (the harness logs it as qd_d)
    for j in (1, 2, 3, 4):
        if f"u{j}" in out and f"x_d1" in out:
            out[f"qd_d{j}_rad_s"] = out[f"u{j}"]
    for j in (1, 2, 3, 4):
        if f"q_d{j}_rad" in out and f"q{j}_rad" in out:
            out[f"e{j}_rad"] = out[f"q_d{j}_rad"] - out[f"q{j}_rad"]
    return Log(out, run_dir)


# ---------------------------------------------------------------- derived signals
# Problems 9.3/9.10: plane frame R_c = rot(pi/4) (manual), rest line through o_r = [1 0].
PLANE_ANGLE_RAD = math.pi / 4.0
PLANE_O_R_M = (1.0, 0.0)
# Problem 8.14 (docs/book-data.md "Ch. 7"): true payload m_L = 10 kg; 9.10: desired force -50 N.
M_LOAD_KG = 10.0
F_D_9_10_N = -50.0
# Manual closed-loop transfer functions W(s) (numerator, denominator, descending powers of s).
W_8_4 = ([72.0, 1.0], list(np.polymul([41.62, 5.161, 1.0], [66.66, 1.0])))
W_8_5 = ([1.0], [0.0025, 0.04, 1.0])  # 8.5 and 8.6 (same W(s), manual)


def tf_step(num, den, t):
    """Unit-step response of N(s)/D(s) at t >= 0 (0 before), by residues of N/(s D) (distinct
    poles, true of the manual's W(s))."""
    d = np.polymul(den, [1.0, 0.0])
    dd = np.polyder(d)
    y = np.zeros_like(t, dtype=complex)
    tt = np.maximum(t, 0.0)
    for p in np.roots(d):
        y = y + np.polyval(num, p) / np.polyval(dd, p) * np.exp(p * tt)
    return np.where(t >= 0.0, y.real, 0.0)


def _step_ref(tf):
    def f(log):
        qd = col(log, "q_d1_rad")
        t = col(log, "t_s")
        moved = np.nonzero(np.abs(qd - qd[0]) > 0.0)[0] if qd.size else []
        if len(moved) == 0:
            return qd.copy()
        k = moved[0]
        return qd[0] + (qd[-1] - qd[0]) * tf_step(tf[0], tf[1], t - t[k])
    return f


def _rot(cx, cy, inverse):
    def f(log):
        c, s = math.cos(PLANE_ANGLE_RAD), math.sin(PLANE_ANGLE_RAD)
        a, b = col(log, cx), col(log, cy)
        if inverse:  # base -> plane frame: R_c^T v
            return np.stack([c * a + s * b, -s * a + c * b])
        return np.stack([c * a - s * b, s * a + c * b])  # plane -> base frame: R_c v
    return f


def _plane_line(log):
    x = col(log, "tip_x_m")
    return PLANE_O_R_M[1] + math.tan(PLANE_ANGLE_RAD) * (x - PLANE_O_R_M[0])


DERIVED = {
    "e_x_m": lambda L: _rot("e_xc_m", "e_yc_m", False)(L)[0],
    "e_y_m": lambda L: _rot("e_xc_m", "e_yc_m", False)(L)[1],
    "f_xc_n": lambda L: _rot("f_x_n", "f_y_n", True)(L)[0],
    "f_yc_n": lambda L: _rot("f_x_n", "f_y_n", True)(L)[1],
    "plane_y_m": _plane_line,
    "w84_rad": _step_ref(W_8_4),
    "w85_rad": _step_ref(W_8_5),
    "e1_mrad": lambda L: 1e3 * col(L, "e1_rad"),
    "e2_mrad": lambda L: 1e3 * col(L, "e2_rad"),
    "e3_mrad": lambda L: 1e3 * col(L, "e3_rad"),
    "e4_mrad": lambda L: 1e3 * col(L, "e4_rad"),
    # armature current: harness log i_a_a, plant log ia1_a
    "i_arm_a": lambda L: col(L, "i_a_a") if "i_a_a" in L else col(L, "ia1_a"),
    "tip_xc_m": lambda L_: _tip_c(L_, 0),
    "tip_yc_mm": lambda L_: 1e3 * _tip_c(L_, 1),
    "f_n_plane_n": lambda L_: _f_on_plane(L_),
    "m_load_true_kg": lambda L: np.full_like(col(L, "t_s"), M_LOAD_KG),
    "f_d_9_10_n": lambda L: np.full_like(col(L, "t_s"), F_D_9_10_N),
    # the tip error of the operational-space laws (8.15, 8.16): p_d - p, mm
    "e_tip_x_mm": lambda L: 1e3 * (col(L, "tip_d_x_m") - col(L, "tip_x_m")),
    "e_tip_y_mm": lambda L: 1e3 * (col(L, "tip_d_y_m") - col(L, "tip_y_m")),
    # CLIK (3.21, 3.22): the norm of the true end-effector position error (the block's x_d minus
    # the plant's tip: x, y and, for the SCARA, p_z) and the true orientation error phi_d - phi
    "e_pos_norm_m": lambda L: np.sqrt((col(L, "x_d1") - col(L, "tip_x_m")) ** 2 +
                                      (col(L, "x_d2") - col(L, "tip_y_m")) ** 2 +
                                      (col(L, "x_d3") - col(L, "tip_z_m")) ** 2),
    "e_phi_rad": lambda L: col(L, "x_d4") - col(L, "tip_phi_rad"),
}


def col(log, name):
    if name in log:
        return log[name]
    if name in DERIVED:
        return DERIVED[name](log)
    e = MissingColumn(f"{getattr(log, 'path', '')}: no column '{name}' "
                      f"(columns: {', '.join(sorted(log))})")
    e.column = name
    raise e


# ---------------------------------------------------------------- the figure table
def L(y, label, ls="-", x=None, color=None, marker=None, every=None, run=None):
    """One line: column y (or a DERIVED name) against x (default the panel's); label may hold
    {run} (the run's label); run=scenario draws it for that run only."""
    return dict(y=y, label=label, ls=ls, x=x, color=color, marker=marker, every=every, run=run)


def P(ylabel, lines, title=None, x="t_s", xlabel="t (s)", xlim=None, equal=False):
    return dict(ylabel=ylabel, lines=lines, title=title, x=x, xlabel=xlabel, xlim=xlim,
                equal=equal)


def F(title, manual, runs, panels, shape, note=""):
    return dict(title=title, manual=manual, runs=runs, panels=panels, shape=shape, note=note)


def _joints_q(j1="q", ref=True):
    ls = [L("q_d1_rad", "q_d1", ":"), L("q_d2_rad", "q_d2", ":")] if ref else []
    return ls + [L("q1_rad", "q1", "-"), L("q2_rad", "q2", "--")]


def _step_fig(problem, scen, law, wname, tf_text):
    return F(f"Problem {problem}: {law}, 0.1 rad step of the reference",
             f"no figure in the manual (W(s) = {tf_text}, manual)",
             [(scen, scen)],
             [P("theta (rad)", [L("q_d1_rad", "reference q_d", ":", color="k"),
                                L("q1_rad", "joint (simulated)", "-", color="C0"),
                                L(wname, "manual W(s) step response", "--", color="C3")],
                title="joint position"),
              P("e = q_d - theta (rad)", [L("e1_rad", "e", "-", color="C0")],
                title="position error"),
              P("u (V)", [L("u1", "drive input u", "-", color="C3")], title="drive input")],
             (3, 1))


def _traj_fig(problem, scen, what, manual):
    """The generator's position, velocity and acceleration on the controller (joint 1's
    reference) and the joint following it (Figs. S4.1-S4.5)."""
    return F(f"Problem {problem}: {what}, joint 1's reference on the bench", manual,
             [(scen, scen)],
             [P("q (rad)", [L("q_d1_rad", "reference q_d", "--", color="k"),
                            L("q1_rad", "joint 1", "-", color="C0")], title="position"),
              P("qd (rad/s)", [L("qd_d1_rad_s", "reference", "-", color="C0")],
                title="velocity"),
              P("qdd (rad/s^2)", [L("qdd_d1_rad_s2", "reference", "-", color="C3")],
                title="acceleration")],
             (3, 1))


def _tip_xy():
    """The tip's x and y against their set-point (Figs. S8.20, S8.21: dashed desired, solid
    actual)."""
    return [P("tip x (m)", [L("tip_d_x_m", "desired", "--", color="k"),
                            L("tip_x_m", "actual", "-", color="C0")], title="tip x"),
            P("tip y (m)", [L("tip_d_y_m", "desired", "--", color="k"),
                            L("tip_y_m", "actual", "-", color="C3")], title="tip y")]


def _err_pair(runs_note):
    return [P("q~_1 (rad)", [L("e1_rad", "joint 1, {run}", "-")], title="joint 1 position error"),
            P("q~_2 (rad)", [L("e2_rad", "joint 2, {run}", "--")], title="joint 2 position error")]


def _base_fig(problem, scen, manual, law):
    est = L("odo_y_m", "odometric estimate (dots)", "none", x="odo_x_m", color="C1", marker=".",
            every=100)
    return F(f"Problem {problem}: {law}", manual, [(scen, scen)],
             [P("y (m)", [L("pose_y_m", "true path", "-", x="pose_x_m", color="C0"), est],
                title="Cartesian motion", x="pose_x_m", xlabel="x (m)", equal=True),
              P("v (m/s)", [L("v_m_s", "v", "-", color="C0")], title="driving velocity v"),
              P("omega (rad/s)", [L("w_rad_s", "omega", "-", color="C3")],
                title="steering velocity omega")],
             (3, 1))


def _clik_fig(problem, scen, case, manual, joints, last):
    """Figs. S3.4, S3.5, S3.7, S3.9: joint positions and velocities (the CLIK's qdot, the
    command), the norm of the true position error, and the obstacle distance (3.21) or the
    orientation error (3.22)."""
    styles = ["-", "--", "-.", ":"]
    q = [L(f"q{j}_rad", f"q{j}", styles[j - 1]) for j in range(1, joints + 1)]
    qd = [L(f"qd_d{j}_rad_s", f"qdot{j}", styles[j - 1]) for j in range(1, joints + 1)]
    return F(f"Problem {problem}: CLIK, {case}", manual, [(scen, scen)],
             [P("q (rad; d3 m)", q, title="joint positions (plant)"),
              P("qdot (rad/s; m/s)", qd, title="joint velocities (the CLIK's command)"),
              P("||e_p|| (m)", [L("e_pos_norm_m", "||x_d - x|| (true tip)", "-", color="C0")],
                title="norm of the end-effector position error"),
              last],
             (2, 2))


def _vis_fig(problem, scen, what, manual, feats):
    """Figs. S10.8-S10.18: the camera's pose over time (the plant's truth: the camera is the end
    effector's frame), the law's features (image-based) or the estimate (position-based) over
    time, and the two points' paths on the image plane (what the camera sent)."""
    pose = [P("camera position (m)", [L("tip_x_m", "x", "-", color="C0"),
                                      L("tip_y_m", "y", "--", color="C1"),
                                      L("tip_z_m", "z (down)", "-.", color="C2")],
              title="camera frame position"),
            P("camera orientation (rad)", [L("tip_phi_rad", "phi", "-", color="C3")],
              title="camera frame orientation")]
    fl = [L(f"x_c{i}", n, s) for i, (n, s) in enumerate(zip(feats, ["-", "--", "-.", ":"]), 1)]
    img = P("Y (normalized)", [L("cam_s1_y", "P1", "-", x="cam_s1_x", color="C0"),
                               L("cam_s2_y", "P2", "--", x="cam_s2_x", color="C3")],
            title="feature points on the image plane", x="cam_s1_x", xlabel="X (normalized)",
            equal=True)
    return F(f"Problem {problem}: {what}", manual, [(scen, scen)],
             pose + [P("features (normalized; rad)" if feats[0] != "o_x" else
                       "estimate (m; rad)", fl, title="features" if feats[0] != "o_x"
                       else "the estimate x^_c,o"), img], (2, 2))


SEG = ["x_m", "y_m", "length", "alpha"]
PTS = ["X1", "Y1", "X2", "Y2"]
EST = ["o_x", "o_y", "o_z", "phi"]


def _clearance():
    """The true clearance to the workspace's obstacles ([plan] workspace, host_sim/obstacles.h)."""
    return P("clearance (m)", [L("clearance_m", "true clearance to the obstacles", "-",
                                 color="C2")], title="clearance (plant truth)")


FIGURES = {
    # -------------------------------------------------------------- Ch. 5
    "p5_2": F("Problem 5.2: servomotor, unit step of v'_c (open loop, k_i = 0)",
              "Fig. S5.2", [("p5_2", "p5_2")],
              [P("i_a (A)", [L("i_arm_a", "armature current", "-")], title="current"),
               P("omega_m (rad/s)", [L("dq1_rad_s", "rotor speed", "-")], title="velocity")],
              (2, 1), "plant-only scenario: host_sim run with its [input]"),
    "p5_3": F("Problem 5.3: servomotor with current loop (plant's analog PI), step of v'_c",
              "Fig. S5.4", [("p5_3", "p5_3")],
              [P("i_a (A)", [L("i_arm_a", "armature current", "-")], title="current"),
               P("omega_m (rad/s)", [L("dq1_rad_s", "rotor speed", "-")], title="velocity")],
              (2, 1), "plant-only scenario: host_sim run; the 1 ms log cannot show the 2 ms "
              "current transient (p5_3_fw does)"),
    "p5_3_fw": F("Problem 5.3: firmware current PI at 20 kHz, step of v'_c",
                 "Fig. S5.4", [("p5_3_fw", "p5_3_fw")],
                 [P("i_a (A)", [L("i_arm_a", "armature current", "-"),
                                L("v_ref_v", "v'_c (V)", ":", color="k")],
                    title="current, first 10 ms", xlim=(0.0, 0.01)),
                  P("omega_m (rad/s)", [L("dq1_rad_s", "rotor speed", "-")],
                    title="velocity")],
                 (2, 1)),
    # -------------------------------------------------------------- Ch. 3, CLIK
    "p3_21_unconstrained": _clik_fig(
        "3.21", "p3_21_unconstrained", "three-link arm, Jacobian pseudo-inverse, unconstrained "
        "(k_0 = 0)", "Fig. S3.4", 3,
        P("distance (m)", [L("clearance_m", "distance from the obstacle (true)", "-",
                             color="C2")], title="distance from the obstacle")),
    "p3_21_obstacle": _clik_fig(
        "3.21", "p3_21_obstacle", "three-link arm, Jacobian pseudo-inverse, constrained "
        "(k_0 = 35)", "Fig. S3.5", 3,
        P("distance (m)", [L("clearance_m", "distance from the obstacle (true)", "-",
                             color="C2")], title="distance from the obstacle")),
    "p3_22_inverse": _clik_fig(
        "3.22", "p3_22_inverse", "SCARA, analytical Jacobian inverse", "Fig. S3.7", 4,
        P("phi_d - phi (rad)", [L("e_phi_rad", "orientation error (true)", "-", color="C3")],
          title="end-effector orientation error")),
    "p3_22_transpose": _clik_fig(
        "3.22", "p3_22_transpose", "SCARA, analytical Jacobian transpose", "Fig. S3.9", 4,
        P("phi_d - phi (rad)", [L("e_phi_rad", "orientation error (true)", "-", color="C3")],
          title="end-effector orientation error")),
    # -------------------------------------------------------------- Ch. 7, the SCARA
    "p7_3_scara": F("Problem 7.3: the SCARA's dynamics, 100 N m on joint 1, joint 3 held against "
                    "gravity, joint 4 free", "no figure in the manual (the model of Solution 7.3)",
                    [("p7_3_scara", "p7_3_scara")],
                    [P("q (rad; d3 m)", [L("q1_rad", "theta1", "-"), L("q2_rad", "theta2", "--"),
                                         L("q3_rad", "d3", "-."), L("q4_rad", "theta4", ":")],
                       title="joint positions"),
                     P("phi (rad)", [L("tip_phi_rad", "phi = theta1 + theta2 + theta4", "-",
                                       color="C3")],
                       title="the last link's absolute angle (no torque on joint 4: constant)")],
                    (2, 1), "plant-only scenario: host_sim run with its [input]"),
    # -------------------------------------------------------------- Ch. 10, the camera
    "p10_4": F("Problem 10.4: pose estimation from two points (K_s = 160 I_4), the camera held",
               "no figure in the manual", [("p10_4", "p10_4")],
               [P("estimate (m; rad)", [L(f"x_c{i}", n, s) for i, (n, s) in
                                        enumerate(zip(EST, ["-", "--", "-.", ":"]), 1)],
                  title="the estimate x^_c,o", xlim=(0.0, 0.1)),
                P("feature error (normalized)", [L(f"e_c{i}", n, s) for i, (n, s) in
                                                 enumerate(zip(PTS, ["-", "--", "-.", ":"]), 1)],
                  title="e_s = s - s^", xlim=(0.0, 0.1))],
               (2, 1)),
    "p10_5": F("Problem 10.5: pose estimation from the segment (K_s = 160 I_4), the camera held",
               "no figure in the manual", [("p10_5", "p10_5")],
               [P("estimate (m; rad)", [L(f"x_c{i}", n, s) for i, (n, s) in
                                        enumerate(zip(EST, ["-", "--", "-.", ":"]), 1)],
                  title="the estimate x^_c,o", xlim=(0.0, 0.1)),
                P("feature error (normalized; rad)",
                  [L(f"e_c{i}", n, s) for i, (n, s) in
                   enumerate(zip(SEG, ["-", "--", "-.", ":"]), 1)],
                  title="e_s = s - s^", xlim=(0.0, 0.1))],
               (2, 1)),
    "p10_8": _vis_fig("10.8", "p10_8", "position-based visual servoing, PD with gravity "
                      "compensation", "Figs. S10.8, S10.9", EST),
    "p10_9": _vis_fig("10.9", "p10_9", "resolved-velocity position-based visual servoing",
                      "Figs. S10.11, S10.12", EST),
    "p10_10": _vis_fig("10.10", "p10_10", "image-based visual servoing, PD with gravity "
                       "compensation, segment", "Figs. S10.14, S10.15", SEG),
    "p10_10_points": _vis_fig("10.10 (baseline)", "p10_10_points", "the same law on two "
                              "points: the camera retreat", "no figure in the manual", PTS),
    "p10_11": _vis_fig("10.11", "p10_11", "resolved-velocity image-based visual servoing, "
                       "segment", "Figs. S10.17, S10.18", SEG),
    "p10_11_points": _vis_fig("10.11 (baseline)", "p10_11_points", "the same law on two "
                              "points: the camera retreat", "no figure in the manual", PTS),
    # -------------------------------------------------------------- Ch. 4, on the arm
    "p4_1": _traj_fig("4.1", "p4_1", "quintic q_i = 1, q_f = 4, t_f = 2", "Fig. S4.1"),
    "p4_2": _traj_fig("4.2", "p4_2", "raised-cosine timing law, k = 1.5", "Fig. S4.2"),
    "p4_3": _traj_fig("4.3", "p4_3", "two quintics through q = 0, 2, 3 at t = 0, 2, 4",
                      "Fig. S4.3"),
    "p4_5": _traj_fig("4.5", "p4_5", "cubic spline with virtual points at t = 1, 3", "Fig. S4.4"),
    "p4_6": _traj_fig("4.6", "p4_6", "linear segments with parabolic blends (0.2 s)",
                      "Fig. S4.5"),
    # -------------------------------------------------------------- Ch. 8, single joint
    "p8_4": _step_fig("8.4", "p8_4", "position PI (K_P = 0.0013, T_P = 72 s)", "w84_rad",
                      "(1+72s)/((1+5.161s+41.62s^2)(1+66.66s))"),
    "p8_5": _step_fig("8.5", "p8_5", "position P + velocity PI (K_P = 25, K_V = 8)", "w85_rad",
                      "1/(1+0.04s+0.0025s^2)"),
    "p8_5_q": _step_fig("8.5", "p8_5_q", "position P + velocity PI, Q16.16 twin", "w85_rad",
                        "1/(1+0.04s+0.0025s^2)"),
    "p8_4_q": _step_fig("8.4", "p8_4_q", "position PI, Q16.16 twin", "w84_rad",
                        "(1+72s)/((1+5.161s+41.62s^2)(1+66.66s))"),
    "p8_6_q": _step_fig("8.6", "p8_6_q", "position, velocity, acceleration feedback, Q16.16 "
                        "twin", "w85_rad", "1/(1+0.04s+0.0025s^2)"),
    "p8_6": _step_fig("8.6", "p8_6", "position, velocity, acceleration feedback "
                      "(K_P = 25, K_V = 32, K_A = 0.5)", "w85_rad", "1/(1+0.04s+0.0025s^2)"),
    "p8_7": F("Problem 8.7: decentralized feedforward on the three schemes, trapezoidal reference",
              "no figure in the manual (reference Theta'_r of Figs. S8.5-S8.7)",
              [("p8_7_pos_pi", "position PI"), ("p8_7_pos_vel", "position + velocity"),
               ("p8_7_pos_vel_acc", "position + velocity + acceleration")],
              [P("theta (rad)", [L("q_d1_rad", "reference q_d", ":", color="k",
                                   run="p8_7_pos_vel"),
                                 L("q1_rad", "{run}", "-")], title="joint position"),
               P("e = q_d - theta (rad)", [L("e1_rad", "{run}", "-")], title="position error"),
               P("u (V)", [L("u1", "{run}", "-")], title="drive input")],
              (3, 1)),
    # -------------------------------------------------------------- Ch. 8, two-link arm
    "p8_10_posture1": F("Problem 8.10: PD control with gravity compensation, first posture",
                        "Fig. S8.9", [("p8_10_posture1", "posture 1")],
                        [P("q (rad)", _joints_q(), title="joint positions (desired dotted)")],
                        (1, 1)),
    "p8_10_posture2": F("Problem 8.10: PD control with gravity compensation, second posture",
                        "Fig. S8.10", [("p8_10_posture2", "posture 2")],
                        [P("q (rad)", _joints_q(), title="joint positions (desired dotted)")],
                        (1, 1)),
    "p8_11": F("Problem 8.11 plant data set: voltage-driven arm, no controller ([input] held)",
               "no figure (plant part of Fig. S8.12's runs)", [("p8_11", "p8_11")],
               [P("q (rad)", [L("q1_rad", "q1", "-"), L("q2_rad", "q2", "--")],
                  title="joint positions"),
                P("tau (N m)", [L("tau1_nm", "tau1", "-"), L("tau2_nm", "tau2", "--")],
                  title="joint torques")],
               (2, 1), "plant-only scenario: host_sim run"),
    "p8_11_gains": F("Problem 8.11: computed-torque feedforward + P/velocity-PI servos, "
                     "gains A (K_P = 5, K_V = 10) vs B (K_P = 6.25, K_V = 32)",
                     "Fig. S8.12 (left: gains A, right: gains B; overlaid here)",
                     [("p8_11_gains_a", "gains A"), ("p8_11_gains_b", "gains B")],
                     [P("tau_1 (N m)", [L("tau1_nm", "joint 1, {run}", "-")],
                        title="joint 1 torque"),
                      P("tau_2 (N m)", [L("tau2_nm", "joint 2, {run}", "--")],
                        title="joint 2 torque"),
                      P("q~_1 (rad)", [L("e1_rad", "joint 1, {run}", "-")],
                        title="joint 1 position error"),
                      P("q~_2 (rad)", [L("e2_rad", "joint 2, {run}", "--")],
                        title="joint 2 position error")],
                     (2, 2)),
    "p8_11_gains_b_q": F("Problem 8.11, gains B: float law vs its Q16.16 twin",
                         "Fig. S8.12 right",
                         [("p8_11_gains_b", "float"), ("p8_11_gains_b_q", "Q16.16")],
                         _err_pair(""), (2, 1)),
    # p8_11_loss5 is p8_11_gains_b on a lossy link ([faults]): the harness has no link, so its
    # figure is the lossless loop; the loss figures are docs/faults.md "Promise 3" (make faults)
    "p8_11_loss5": F("Problem 8.11, gains B, scenario of the 5 % frame-loss runs (in process: "
                     "no link, so no loss; see docs/faults.md)", "Fig. S8.12 right",
                     [("p8_11_gains_b", "gains B"), ("p8_11_loss5", "p8_11_loss5, no link")],
                     _err_pair(""), (2, 1)),
    "p8_12": F("Problem 8.12: inverse dynamics control (K_P = 100, K_D = 16), load mass "
               "non-compensated vs compensated",
               "Fig. S8.14 (left: non-compensated, right: compensated; overlaid here)",
               [("p8_12_nocomp", "non-compensated"), ("p8_12", "compensated")],
               _err_pair(""), (2, 1)),
    "p8_13": F("Problem 8.13: robust control (rho = 70, epsilon = 0.001)", "Fig. S8.16",
               [("p8_13", "p8_13")],
               [P("u (N m)", [L("u1", "joint 1", "-"), L("u2", "joint 2", "--")],
                  title="joint torques"),
                P("q~ (rad)", [L("e1_rad", "joint 1", "-"), L("e2_rad", "joint 2", "--")],
                  title="joint position errors")],
               (2, 1)),
    "p8_14": F("Problem 8.14: adaptive control on the load mass (k_pi = 0.005, initial "
               "estimate 0)", "Fig. S8.18", [("p8_14", "p8_14")],
               [P("q~ (rad)", [L("e1_rad", "joint 1", "-"), L("e2_rad", "joint 2", "--")],
                  title="joint position errors"),
                P("m_L (kg)", [L("m_load_hat_kg", "estimate m^_L", "-", color="C0"),
                               L("m_load_true_kg", "true m_L = 10 kg", ":", color="k")],
                  title="load mass estimate")],
               (2, 1)),
    "p8_15_posture1": F("Problem 8.15: operational-space PD control with gravity compensation, "
                        "first posture (tip to [1.414 0])", "Fig. S8.20",
                        [("p8_15_posture1", "posture 1")], _tip_xy(), (2, 1)),
    "p8_15_posture2": F("Problem 8.15: operational-space PD control with gravity compensation, "
                        "second posture (tip to [1 1], torque clamp binding at the start)",
                        "Fig. S8.21", [("p8_15_posture2", "posture 2")], _tip_xy(), (2, 1)),
    "p8_16": F("Problem 8.16: operational-space inverse dynamics control (K_P = 100, K_D = 16), "
               "load mass non-compensated vs compensated",
               "Figs. S8.22, S8.23 (tip path; tip errors, overlaid here)",
               [("p8_16_nocomp", "non-compensated"), ("p8_16", "compensated")],
               [P("tip x (m)", [L("tip_d_x_m", "desired", ":", color="k", run="p8_16"),
                                L("tip_x_m", "{run}", "-")], title="tip x"),
                P("tip y (m)", [L("tip_d_y_m", "desired", ":", color="k", run="p8_16"),
                                L("tip_y_m", "{run}", "-")], title="tip y"),
                P("p_d - p (mm)", [L("e_tip_x_mm", "x, {run}", "-"),
                                   L("e_tip_y_mm", "y, {run}", "--")], title="tip error")],
               (3, 1)),
    # -------------------------------------------------------------- Ch. 9
    "p9_3": F("Problem 9.3: impedance control against the compliant plane (k = 5000 N/m)",
              "Fig. S9.2 (top: base frame, bottom: rotated base frame)", [("p9_3", "p9_3")],
              [P("tip error (m)", [L("e_x_m", "x", "-"), L("e_y_m", "y", "--")],
                 title="tip position error o_d - o_e, base frame"),
               P("f (N)", [L("f_x_n", "x", "-"), L("f_y_n", "y", "--")],
                 title="contact force on the tip, base frame"),
               P("tip error (m)", [L("e_xc_m", "x_c", "-"), L("e_yc_m", "y_c", "--")],
                 title="tip position error, plane frame"),
               P("f (N)", [L("f_xc_n", "x_c", "-"), L("f_yc_n", "y_c", "--")],
                 title="contact force on the tip, plane frame")],
              (2, 2)),
    "p9_10": F("Problem 9.10: hybrid force/motion control, true stiffness (5000 N/m) vs "
               "estimate 4000 N/m", "Figs. S9.5, S9.6",
               [("p9_10", "k known"), ("p9_10_est", "k^ = 4000 N/m")],
               [P("e_nu (m/s)", [L("e_nu_true_m_s", "{run}", "-")],
                  title="true tip velocity error along x_c (Fig. S9.5)"),
                P("lambda (N)", [L("lambda_n", "{run}", "-"),
                                 L("f_d_9_10_n", "desired -50 N", ":", color="k",
                                   run="p9_10")],
                  title="contact force along y_c (Fig. S9.5)"),
                P("y (m)", [L("tip_y_m", "tip path, {run}", "-", x="tip_x_m"),
                            L("plane_y_m", "undeformed plane", "--", x="tip_x_m", color="k",
                              run="p9_10")],
                  title="tip path in the base frame (Fig. S9.6)", x="tip_x_m",
                  xlabel="x (m)", equal=True)],
               (3, 1)),
    # -------------------------------------------------------------- Ch. 11
    "p11_16": _base_fig("11.16", "p11_16", "Fig. S11.3", "Cartesian regulator (backs up when the "
                        "pointing error is obtuse), exact odometry T_s = 0.01 s"),
    "p11_18": _base_fig("11.18", "p11_18", "Fig. S11.5", "posture regulator, Runge-Kutta odometry, "
                        "T_s = 0.01 s"),
    "p11_18_ts100": _base_fig("11.18", "p11_18_ts100", "Fig. S11.6", "posture regulator, Runge-Kutta "
                              "odometry, T_s = 0.1 s"),
    # -------------------------------------------------------------- plans played (Ch. 11, 12)
    "p11_13_play": _base_fig("11.13", "p11_13_play", "Fig. S11.1", "the parking plan's "
                             "primitives played open loop (base_play)"),
    "p12_7_play": F("Problem 12.7: the PRM path played through lspb on the torque arm",
                    "Fig. S12.3 (the planned path: robot-bench plan-prm --plot)",
                    [("p12_7_play", "p12_7_play")],
                    [P("q (rad)", _joints_q(), title="joint reference and joints"),
                     _clearance()],
                    (2, 1)),
    "p12_8_play": F("Problem 12.8: the RRT's primitives played open loop (base_play)",
                    "Fig. S12.4 (the planned path: robot-bench plan-rrt --plot)",
                    [("p12_8_play", "p12_8_play")],
                    _base_fig("12.8", "p12_8_play", "", "")["panels"][:1] + [_clearance()],
                    (2, 1)),
}

# Generic figures (any log with the columns): make run's joints.png / torques.png.
GENERIC = {}  # filled below: joints, torques, task_base, task_plane

def figure_spec(name):
    if name in FIGURES:
        return FIGURES[name]
    if name in GENERIC:
        return GENERIC[name]
    raise KeyError(f"unknown figure '{name}' (robot-bench plots --list)")


def figure_for(scenario):
    """The figure that shows a scenario: the one named like it, else the first that runs it."""
    if scenario in FIGURES:
        return scenario
    for n, f in FIGURES.items():
        if any(s == scenario for s, _ in f["runs"]):
            return n
    return None


def columns_figure(ys, x="t_s"):
    return F("columns", "", [("log", "")],
             [P(y, [L(y, y, "-")], title=y, x=x, xlabel=x) for y in ys], (len(ys), 1))


# ---------------------------------------------------------------- rendering
def _line_stats(ax):
    """[(finite points, peak-to-peak of y)] of every line drawn on an axes (read back from its
    artists, not from the spec)."""
    out = []
    for ln in ax.get_lines():
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        ok = np.isfinite(x) & np.isfinite(y)
        out.append((int(np.count_nonzero(ok)), float(np.ptp(y[ok])) if ok.any() else 0.0))
    return out


def figure_title(spec, runs):
    """The figure's title; an overlay drawn with fewer runs than it compares says which it drew
    (make run has one run: p8_11_gains from a gains B run shows gains B alone)."""
    title = spec["title"] + (f"  [{spec['manual']}]" if spec["manual"] else "")
    if len(runs) < len(spec["runs"]):
        title += (f" -- drawn here: {', '.join(lab for _, lab in runs)} only "
                  "(make plots draws every run)")
    return title


def render(spec, logs, png):
    """Draws spec (a FIGURES/GENERIC entry or its name) from logs {scenario: Log} (a Log alone
    for one-run figures) into png. Runs without a log are left out; at least one is needed.
    Returns [(panel title, [(finite points, peak-to-peak y) per line])], read back from the axes. Raises MissingColumn
    when a log lacks a column the figure needs, KeyError for an unknown figure."""
    if isinstance(spec, str):
        spec = figure_spec(spec)
    if isinstance(logs, Log):
        logs = {spec["runs"][0][0]: logs}
    runs = [(s, lab) for s, lab in spec["runs"] if s in logs]
    if not runs and len(logs) == 1 and len(spec["runs"]) >= 1:
        runs = [(next(iter(logs)), spec["runs"][0][1])]  # a log under another name
        logs = {runs[0][0]: next(iter(logs.values()))}
    if not runs:
        raise ValueError("render: no log for any run of the figure")
    overlay = len(runs) > 1
    rows, cols = spec["shape"]
    fig, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 2.6 * rows + 0.9), squeeze=False,
                             layout="constrained")
    stats = []
    try:
        for pi, panel in enumerate(spec["panels"]):
            ax = axes[pi // cols][pi % cols]
            for ri, (scen, lab) in enumerate(runs):
                d = logs[scen]
                for li, ln in enumerate(panel["lines"]):
                    if ln["run"] is not None:  # drawn once: for its run, else the first
                        target = ln["run"] if ln["run"] in logs else runs[0][0]
                        if scen != target:
                            continue
                    x = col(d, ln["x"] or panel["x"])
                    y = col(d, ln["y"])
                    color = ln["color"] or (f"C{ri}" if overlay else f"C{li}")
                    kw = dict(color=color, linewidth=1.0, label=ln["label"].format(run=lab))
                    if ln["marker"]:
                        kw.update(marker=ln["marker"], markersize=3.0,
                                  markevery=ln["every"] or 1)
                    if isinstance(ln["ls"], str):
                        ax.plot(x, y, ln["ls"], **kw)
                    else:  # a dash pattern (offset, (on, off)) is a linestyle, not a format
                        ax.plot(x, y, linestyle=ln["ls"], **kw)
            if panel["xlim"]:
                ax.set_xlim(*panel["xlim"])
            if panel["equal"]:
                ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(panel["xlabel"])
            ax.set_ylabel(panel["ylabel"])
            if panel["title"]:
                ax.set_title(panel["title"], fontsize="medium")
            ax.grid(True, alpha=0.35)
            ax.legend(loc="best", fontsize="x-small")
            stats.append((panel["title"] or panel["ylabel"], _line_stats(ax)))
        for k in range(len(spec["panels"]), rows * cols):
            axes[k // cols][k % cols].set_visible(False)
        title = figure_title(spec, runs)
        fig.suptitle(textwrap.fill(title, 84 * cols), fontsize="medium")
        os.makedirs(os.path.dirname(os.path.abspath(png)), exist_ok=True)
        fig.savefig(png, dpi=DPI)
    finally:
        plt.close(fig)
    return stats


def joints_figure(joints=(1, 2)):
    """GENERIC["joints"] restricted to some joints (a single-joint plant logs zeros for 2)."""
    st = {1: "-", 2: "--", 3: "-.", 4: (0, (1, 1))}
    return F("joint positions: reference (dotted) and true; tracking error", "", [("log", "")],
             [P("q (rad)", [L(f"q_d{j}_rad", f"q_d{j}", ":", color=f"C{j - 1}") for j in joints]
                + [L(f"q{j}_rad", f"q{j}", st[j], color=f"C{j - 1}") for j in joints],
                title="joint positions"),
              P("e = q_d - q (mrad)", [L(f"e{j}_mrad", f"e{j}", st[j]) for j in joints],
                title="tracking error")],
             (2, 1))


def torques_figure(u_unit="V, or N m for torque drives"):
    return F("joint torques and controller outputs", "", [("log", "")],
             [P("tau (N m)", [L("tau1_nm", "tau1", "-"), L("tau2_nm", "tau2", "--")],
                title="joint torques (plant)"),
              P(f"u ({u_unit})", [L("u1", "u1", "-"), L("u2", "u2", "--")],
                title="controller output")],
             (2, 1))


TASK_BASE = F("base posture (true); destination: the origin", "", [("log", "")],
              [P("position (m)", [L("pose_x_m", "x", "-"), L("pose_y_m", "y", "--")],
                 title="position"),
               P("theta (rad)", [L("pose_th_rad", "theta", "-")], title="heading")],
              (2, 1))
TASK_PLANE = F("tip in the plane frame (true) and contact force", "", [("log", "")],
               [P("tip along x_c (m)", [L("tip_xc_m", "tip along x_c from p0", "-")],
                  title="tip along the plane"),
                P("tip along y_c (mm)", [L("tip_yc_mm", "tip along y_c from p0", "-")],
                  title="tip across the plane"),
                P("force (N)", [L("f_n_plane_n", "force of the tip on the plane along y_c",
                                  "-")], title="contact force")],
               (3, 1))


GENERIC.update(joints=joints_figure(), torques=torques_figure(), task_base=TASK_BASE,
               task_plane=TASK_PLANE)


def _tip_c(L_, k):
    a = L_.params.get("plane_angle_rad", PLANE_ANGLE_RAD)
    p0 = L_.params.get("p0_m", PLANE_O_R_M)
    dx, dy = col(L_, "tip_x_m") - p0[0], col(L_, "tip_y_m") - p0[1]
    return dx * math.cos(a) + dy * math.sin(a) if k == 0 else -dx * math.sin(a) + dy * math.cos(a)


def _f_on_plane(L_):
    a = L_.params.get("plane_angle_rad", PLANE_ANGLE_RAD)
    return col(L_, "f_x_n") * math.sin(a) - col(L_, "f_y_n") * math.cos(a)


def run_figures(run_dir, scenario, info=None):
    """make run (robot-bench run): in run_dir, joints.png (joint-space laws) or task.png (base
    posture; tip and contact force in the plane frame), torques.png and, when the table has a
    figure for the scenario and the run logged its columns, the problem's figure <figure>.png.
    info: robot-bench run's scenario_info (kind, drive, plane, plane_angle_rad, p0_m, joints).
    Returns the PNG file names written."""
    info = info or {}
    d = join_run(run_dir)
    d.params.update({k: info[k] for k in ("plane_angle_rad", "p0_m") if k in info})
    kind = info.get("kind", "arm2")
    if kind == "base":
        first = ("task", TASK_BASE)
    elif kind == "arm2" and info.get("plane"):
        first = ("task", TASK_PLANE)
    else:
        joints = [1] if kind in ("joint", "motor") else (info.get("joints") or [1, 2])
        first = ("joints", joints_figure(joints))
    if kind in ("planar3_kin", "scara_kin"):  # kinematic: no torques, the command is qdot
        render(first[1], d, os.path.join(run_dir, first[0] + ".png"))
        written = [first[0] + ".png"]
        name = figure_for(scenario)
        if name is not None:
            render(figure_spec(name), {scenario: d}, os.path.join(run_dir, name + ".png"))
            written.append(name + ".png")
        return written
    u_unit = {"base": "rad/s, wheel speed", "joint": "V", "motor": "V"}.get(
        kind, "V" if info.get("drive", "voltage") == "voltage" else "N m")
    written = []
    for g, spec in (first, ("torques", torques_figure(u_unit))):
        render(spec, d, os.path.join(run_dir, g + ".png"))
        written.append(g + ".png")
    name = figure_for(scenario)
    if name is not None:
        try:
            render(name, {scenario: d}, os.path.join(run_dir, name + ".png"))
            written.append(name + ".png")
        except MissingColumn as e:  # a harness-only signal (monitor values)
            print(f"make run: no {name}.png: it needs column '{e.column}', which only the "
                  f"in-process harness logs (robot-bench plots --all draws it)", file=sys.stderr)
    return written


# ---------------------------------------------------------------- make plots
def has_controller(ini):
    with open(ini) as f:
        return any(ln.strip().lower().startswith("[controller") for ln in f)


def run_scenario(build, ini, csv, duration=None):
    """One scenario into csv: through the harness if it has a controller, else host_sim run."""
    if has_controller(ini):
        cmd = [os.path.join(build, "bin", "harness"), "--scenario", ini, "--log", csv, "--quiet"]
    else:
        cmd = [os.path.join(build, "bin", "host_sim"), "run", "--scenario", ini, "--log", csv]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    # harness exit 1 = a fault latched during the run: the log is still written and plotted
    if r.returncode not in (0, 1) or not os.path.exists(csv):
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
    return r.returncode


def scenario_files(scen_dir):
    """{name: path} of scen_dir/*.ini and the plant data sets scen_dir/plant/*.ini."""
    out = {}
    for d in (scen_dir, os.path.join(scen_dir, "plant")):
        if os.path.isdir(d):
            for f in sorted(os.listdir(d)):
                if f.endswith(".ini"):
                    out.setdefault(os.path.splitext(f)[0], os.path.join(d, f))
    return out


def plot_all(build, out, scen_dir, duration=None):
    """Every scenario in scen_dir run and every FIGURES entry rendered; index.md. Returns the
    number of failures."""
    logs_dir = os.path.join(out, "logs")
    os.makedirs(logs_dir, exist_ok=True)
    inis = scenario_files(scen_dir)
    names = sorted(inis)
    logs, fails, lines = {}, 0, []
    for n in names:
        csv = os.path.join(logs_dir, n + ".csv")
        try:
            run_scenario(build, inis[n], csv, duration)
            logs[n] = load_csv(csv)
        except (RuntimeError, ValueError, OSError) as e:
            print(f"plots: {n}: {e}", file=sys.stderr)
            fails += 1
    shown = set()
    for fname, spec in FIGURES.items():
        runs = [s for s, _ in spec["runs"]]
        have = {s: logs[s] for s in runs if s in logs}
        if not have:
            lines.append(f"| {fname} | {', '.join(runs)} | (no scenario file) | "
                         f"{spec['manual']} |")
            continue
        png = fname + ".png"
        try:
            render(spec, have, os.path.join(out, png))
            shown.update(have)
            lines.append(f"| {fname} | {', '.join(runs)} | [{png}]({png}) | {spec['manual']} |")
        except (MissingColumn, ValueError) as e:
            print(f"plots: {fname}: {e}", file=sys.stderr)
            fails += 1
            lines.append(f"| {fname} | {', '.join(runs)} | FAILED | {spec['manual']} |")
    missing = [n for n in names if n not in shown and n in logs]
    with open(os.path.join(out, "index.md"), "w") as f:
        f.write("# Figures of the scenarios (robot-bench plots --all)\n\n")
        f.write(f"Every `{scen_dir}/*.ini` and `{scen_dir}/plant/*.ini` run for its `[sim] duration_s`"
                f"{f' (capped at {duration} s)' if duration else ''}: with a controller through "
                "`bin/harness`, plant-only files through `host_sim run`; logs in `logs/`. "
                "Manual figures: the solutions manual's. Joint 1 solid, joint 2 dashed, "
                "references dotted; overlaid runs by colour.\n\n")
        f.write("| figure | scenarios | PNG | manual figure |\n|---|---|---|---|\n")
        f.write("\n".join(lines) + "\n")
        for n in missing:
            f.write(f"\nScenario `{n}` has no figure in robot-bench plots FIGURES.\n")
    for n in missing:
        print(f"plots: scenario {n} has no figure in FIGURES", file=sys.stderr)
    print(f"plots: {len(lines)} figures from {len(logs)} runs in {out} (index.md)")
    return fails + len(missing)


# ---------------------------------------------------------------- CLI
def _log_of(path):
    if os.path.isdir(path):
        return join_run(path)
    return load_csv(path)


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.splitlines()[3:24]))
    ap.add_argument("logs", nargs="*", help="CSV logs or make-run folders")
    ap.add_argument("--out", default=None, help="output folder (default: next to the log; "
                    "--all: out/plots)")
    ap.add_argument("--figure", default=None, help="figure name (--list)")
    ap.add_argument("-x", default="t_s", help="--figure columns: x column")
    ap.add_argument("-y", nargs="+", default=None, help="--figure columns: y columns")
    ap.add_argument("--all", action="store_true", help="run every scenario, every figure")
    options.add_build(ap)
    ap.add_argument("--scenarios", default="scenarios")
    ap.add_argument("--duration", type=float, default=None, help="--all: cap each run, s")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    if a.list:
        for n, f in list(FIGURES.items()) + list(GENERIC.items()):
            print(f"{n:18s} {', '.join(s for s, _ in f['runs']):44s} {f['manual']}")
        return 0
    if a.all:
        return 1 if plot_all(a.build, a.out or "out/plots", a.scenarios, a.duration) else 0
    if not a.logs:
        ap.print_usage(sys.stderr)
        return 2
    try:
        logs = [_log_of(p) for p in a.logs]
    except (OSError, ValueError) as e:
        print(f"plots: {e}", file=sys.stderr)
        return 2
    stem = os.path.splitext(os.path.basename(os.path.normpath(a.logs[0])))[0]
    out = a.out or os.path.dirname(os.path.abspath(a.logs[0]))
    if a.figure == "columns" or a.y:
        names = [("columns", columns_figure(a.y or ["q1_rad", "q2_rad"], a.x))]
    elif a.figure:
        try:
            names = [(a.figure, figure_spec(a.figure))]
        except KeyError as e:
            print(f"plots: {e.args[0]}", file=sys.stderr)
            return 2
    elif figure_for(stem):
        names = [(figure_for(stem), FIGURES[figure_for(stem)])]
    else:
        names = [("joints", GENERIC["joints"])]
        if "tau1_nm" in logs[0]:
            names.append(("torques", GENERIC["torques"]))
    rc = 0
    for name, spec in names:
        runs = [s for s, _ in spec["runs"]]
        if len(logs) > len(runs):
            print(f"plots: figure {name} takes at most {len(runs)} logs", file=sys.stderr)
            return 2
        png = os.path.join(out, (stem if name == "columns" else name) + ".png")
        try:
            render(spec, dict(zip(runs, logs)), png)
            print(png)
        except MissingColumn as e:
            print(f"plots: {name}: {e.args[0]}", file=sys.stderr)
            rc = 2
    return rc

