"""The run report (report.md of `make run` and `make run-can-vm`), result first.

usage: robot-bench run-report RUN_DIR --scenario F [--mode M] [--transport T] [--duration S]
       [--interrupted]
(robot-bench run calls assemble(); tools/run_can_vm.sh calls `robot-bench run-report` on its run/
folder after the timing report.)

report.md, in this order:
  1. Control result: what the scenario's problem asks (the "manual" column of its row in
     docs/conformance.md, the one sentence of the solutions manual a test reproduces), the
     figures this run measured against the bound of BOUNDS (the conformance bound that applies to
     a closed loop over the link, stated with its source), pass or fail (or "not judged" when no
     bound applies to this run), and for step scenarios (a reference with one jump) the step
     metrics of the controlled joint, timed from the jump: rise time 10-90 %, overshoot, 2 % settling time,
     steady-state error (last 10 % of the run).
  2. Run summary (the lines robot-bench run prints) and the control figures (joints.png or task.png,
     torques.png, the problem's own figure).
  3. The timing report of robot-bench timing-report (report.md as it wrote it, its title kept).
Each figure appears once.
Exit status (CLI): 0 written, 1 the run has no control data, 2 bad usage.
"""
import json
import math
import os
import re
import sys

import numpy as np

from robot_bench import options
from robot_bench import plots as plotlib
from robot_bench.errors import die
from robot_bench.scenario import kind_label, scenario_info
from robot_bench.timing.runfiles import read_run_csv

NAME = "run-report"  # the subcommand (robot_bench/cli.py)
LABEL = "run_report"  # its error lines' prefix
TOP = options.TOP

CONFORMANCE_MD = os.path.join(TOP, "docs", "conformance.md")
LSB_RAD = 2.0 * math.pi / 65536.0  # one count of the 16-bit absolute encoders


# ---------------------------------------------------------------- what the problem asks
def conformance_row(name, path=CONFORMANCE_MD):
    """(problem, manual sentence) of the first row of docs/conformance.md whose scenario column
    names `name`.ini (as a whole word), or None."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.readlines()
    except OSError:
        return None
    want = re.compile(r"(^|[\s/,(])" + re.escape(name) + r"\.ini\b")
    for ln in lines:
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        if len(cells) >= 5 and want.search(cells[1]):
            return cells[0], cells[2]
    return None


# ---------------------------------------------------------------- bounds of a process run
# scenario -> [(figure key, bound, what the bound is and where it comes from)]. Figure keys are
# those of measures(); a run passes when every figure is <= its bound. The bounds are the
# conformance tests' (docs/conformance.md), restated for a closed loop over the link, where the
# state a cycle uses is up to 2 ms old in real time (tracking bounds have room for that; the
# measured process runs are in docs/benchmarks.md).
_RMS_B = "gains B must track clearly better than gains A: conformance bound RMS ratio B/A < 0.5 " \
         "against A's in-process RMS (6.0e-3, 9.2e-3 rad)"
BOUNDS = {
    "p8_11_gains_b": [("rms_e1_rad", 0.5 * 6.0e-3, _RMS_B), ("rms_e2_rad", 0.5 * 9.2e-3, _RMS_B)],
    "p8_11_gains_b_q": [("rms_e1_rad", 0.5 * 6.0e-3, _RMS_B), ("rms_e2_rad", 0.5 * 9.2e-3, _RMS_B)],
    "p8_11_loss5": [("rms_e1_rad", 0.5 * 6.0e-3, _RMS_B), ("rms_e2_rad", 0.5 * 9.2e-3, _RMS_B)],
    "p8_12": [("rms_e1_rad", 1e-3, "excellent tracking: RMS e bound 1e-3 rad (test_conf_model)"),
              ("rms_e2_rad", 1e-3, "excellent tracking: RMS e bound 1e-3 rad (test_conf_model)")],
    "p8_13": [("max_e1_rad", 5e-3, "satisfactory tracking: max |e| bound 5 mrad (test_conf_model)"),
              ("max_e2_rad", 5e-3, "satisfactory tracking: max |e| bound 5 mrad (test_conf_model)")],
    "p8_14": [("rms_e1_rad", 1e-3, "satisfactory tracking: RMS e bound 1e-3 rad (test_conf_model)"),
              ("rms_e2_rad", 1e-3, "satisfactory tracking: RMS e bound 1e-3 rad (test_conf_model)")],
    "p8_10_posture1": [("end_e1_rad", 3 * LSB_RAD, "posture reached: last 0.5 s max |q~| < 3 LSB"),
                       ("end_e2_rad", 3 * LSB_RAD, "posture reached: last 0.5 s max |q~| < 3 LSB")],
    "p8_10_posture2": [("end_e1_rad", 3 * LSB_RAD, "posture reached: last 0.5 s max |q~| < 3 LSB"),
                       ("end_e2_rad", 3 * LSB_RAD, "posture reached: last 0.5 s max |q~| < 3 LSB")],
    "p9_3": [("force_err_n", 1.0, "force along y_c constant at k K_P y_off / (K_P + k) = 50 N: "
              "bound 1 N (test_conf_interaction)")],
    "p9_10": [("force_err_n", 1.0, "force reaches f_d = 50 N: bound 1 N (test_conf_interaction)")],
    "p9_10_est": [("force_err_n", 1.0, "force reaches f_d = 50 N: bound 1 N "
                   "(test_conf_interaction)")],
    "p11_16": [("rho_end_m", 5e-3, "the base reaches the origin: rho bound 5e-3 m (test_conf_base)")],
    "p11_18": [("rho_end_m", 5e-3, "converges: rho bound 5e-3 m (test_conf_base)"),
               ("theta_end_rad", 0.01, "converges: |theta| bound 0.01 rad (test_conf_base)")],
    "p11_18_ts100": [("rho_end_m", 0.02, "T_s = 0.1 s still converges: rho bound 0.02 m "
                      "(test_conf_base)")],
}
_TIP_B = "the tip reaches its reference: last 0.5 s max |p_d - p| within 3 tip LSB " \
         "(3 (a1 + a2) 2 pi / 2^16 = 0.58 mm, test_conf_op_space)"
_P4_B = "joint 1 follows the chapter 4 generator: RMS e bound 1e-3 rad (test_conf_traj)"
# CLIK (3.21, 3.22) in a process run: the block integrates its own posture (kq = 0), so a period
# the real-time loop skips leaves the plant up to T |qdot| (<= 1e-3 rad) from it, uncorrected;
# the end bound allows a few such periods (lockstep and the harness: below 1e-5, test_conf_clik)
_CLIK_END = "the error tends to zero: last 0.5 s max ||x_d - x|| bound 1e-3 (m, rad)"
BOUNDS.update({
    "p3_21_unconstrained": [("end_task_e", 1e-3, _CLIK_END),
                            ("min_dist_m", -0.01, "the arm hits the obstacle: min distance "
                             "< -0.01 m")],
    "p3_21_obstacle": [("end_task_e", 1e-3, _CLIK_END),
                       ("neg_min_dist_m", 0.0, "the arm keeps away: min distance > 0")],
    "p3_22_inverse": [("end_task_e", 1e-3, _CLIK_END)],
    "p3_22_transpose": [("end_task_e", 1e-3, _CLIK_END)],
})
# the visual servos (Chapter 10): the true relative pose at the end, and the camera retreat
# (test_conf_vis: 2e-3 m or rad, 20 counts of the 16-bit encoders; retreat at most 1e-3 m in
# 10.11, at least 0.1 m in its point baseline)
_VIS_END = "the relative pose reaches x_d,o: max |x_c,o - x_d,o| at the end, bound 2e-3 (m, rad)"
_VIS_EST = "the estimate reaches the true pose: max |x^ - x_c,o| at the end, bound 1e-4 (m, rad)"
BOUNDS.update({
    **{n: [("end_pose_e", 2e-3, _VIS_END)] for n in
       ("p10_8", "p10_9", "p10_10", "p10_10_points", "p10_11_points")},
    "p10_11": [("end_pose_e", 2e-3, _VIS_END),
               ("retreat_m", 1e-3, "no camera retreat: the camera's distance to the object never "
                "exceeds the larger of its start and z_d by more than 1e-3 m")],
    "p10_4": [("end_est_e", 1e-4, _VIS_EST)],
    "p10_5": [("end_est_e", 1e-4, _VIS_EST)],
})
BOUNDS.update({
    "p8_15_posture1": [("end_tip_e_m", 3 * 2.0 * LSB_RAD, _TIP_B)],
    "p8_15_posture2": [("end_tip_e_m", 3 * 2.0 * LSB_RAD, _TIP_B)],
    "p8_16": [("end_tip_e_m", 3 * 2.0 * LSB_RAD, _TIP_B)],
    **{f"p4_{n}": [("rms_e1_rad", 1e-3, _P4_B)] for n in (1, 2, 3, 5, 6)},
})
# the steady force of the interaction scenarios, N (magnitude; docs/conformance.md)
FORCE_GOAL_N = {"p9_3": 50.0, "p9_10": 50.0, "p9_10_est": 50.0}


def step_metrics(t, y, target, y0):
    """Step response metrics of y(t) towards target from y0: rise time 10-90 %, overshoot (% of
    the step), 2 % settling time (last time |y - target| > 2 % of the step, from t[0]) and
    steady-state error target - mean(y) over the last 10 % of the samples; times from t[0]. None
    for a zero step."""
    step = target - y0
    if t.size < 2 or abs(step) < 1e-12:
        return None
    frac = (y - y0) / step
    t0 = t[0]

    def first(cond):
        i = np.flatnonzero(cond)
        return float(t[i[0]] - t0) if i.size else None
    t10, t90 = first(frac >= 0.1), first(frac >= 0.9)
    out_band = np.flatnonzero(np.abs(y - target) > 0.02 * abs(step))
    settle = (float(t[out_band[-1] + 1] - t0) if out_band.size and out_band[-1] + 1 < t.size
              else (0.0 if not out_band.size else None))
    tail = y[-max(1, t.size // 10):]
    return {"rise_s": None if t10 is None or t90 is None else t90 - t10,
            "overshoot_pct": max(0.0, float(np.max(frac) - 1.0) * 100.0),
            "settling_s": settle, "steady_error": float(target - np.mean(tail)),
            "step": float(step)}


def measures(tr, info):
    """The run's control figures by key (see BOUNDS), from robot-bench run's tracking()."""
    m = {}
    if tr is None or tr["n"] == 0:
        return m
    t = tr["t"]
    for j, J in enumerate(tr["joints"], 1):
        if J["e"].size:
            m[f"rms_e{j}_rad"] = J["rms_rad"]
            m[f"max_e{j}_rad"] = J["max_rad"]
            m[f"end_e{j}_rad"] = float(np.max(np.abs(J["e"][t >= t[-1] - 0.5])))
    p = tr["plant_used"]
    if info["kind"] == "base":
        m["rho_end_m"] = float(math.hypot(p["x_m"][-1], p["y_m"][-1]))
        th = float(p["theta_rad"][-1])
        m["theta_end_rad"] = abs(th - 2.0 * math.pi * math.floor((th + math.pi) / (2.0 * math.pi)))
    if info["kind"] == "arm2" and info.get("op_tip_end_m") is not None \
            and info["ctl"].startswith("op_"):
        last = p["t_s"] >= p["t_s"][-1] - 0.5
        ex = info["op_tip_end_m"][0] - p["tip_x_m"][last]
        ey = info["op_tip_end_m"][1] - p["tip_y_m"][last]
        m["end_tip_e_m"] = float(np.max(np.hypot(ex, ey)))
    if info["kind"] == "arm2" and info["plane"]:
        a = info["plane_angle_rad"]
        yc = np.array([-math.sin(a), math.cos(a)])
        last = p["t_s"] >= p["t_s"][-1] - 0.5
        f = np.stack([p["f_x_n"][last], p["f_y_n"][last]], axis=1)
        m["force_n"] = float(np.mean(-(f @ yc)))
    if info.get("ctl", "").startswith("vis_"):
        m.update(vis_measures(tr, info))
    elif info["kind"] in CLIK_KINDS:
        e = clik_task_error(tr, info)
        m["end_task_e"] = float(np.max(e[tr["t"] >= tr["t"][-1] - 0.5]))
        m["max_task_e"] = float(np.max(e))
        if np.isfinite(p["clearance_m"]).any():
            m["min_dist_m"] = float(np.min(p["clearance_m"]))
            m["neg_min_dist_m"] = -m["min_dist_m"]
    return m


CLIK_KINDS = ("planar3_kin", "scara_kin")


def relative_pose(x, obj):
    """The object's pose relative to the camera of pose x = [x y z phi] (z down, the end
    effector's frame): [R_z(phi)^T (o - p), phi_o - phi] wrapped (docs/camera.md)."""
    dx, dy = obj[0] - x[0], obj[1] - x[1]
    c, s = np.cos(x[3]), np.sin(x[3])
    dphi = obj[3] - x[3]
    return np.array([c * dx + s * dy, -s * dx + c * dy, obj[2] - x[2],
                     dphi - 2.0 * np.pi * np.floor((dphi + np.pi) / (2.0 * np.pi))])


def vis_measures(tr, info):
    """The visual servos' figures from the plant's truth: end_pose_e (the true relative pose's
    largest error against x_d,o in the last row), retreat_m (the largest rise of the camera's
    distance to the object plane above the larger of its start and z_d, 0 if none), and for the
    estimator alone end_est_e (the controller's estimate, ctl.csv x_c1..4, against the truth)."""
    p = tr["plant_used"]
    x = np.array([p["tip_x_m"], p["tip_y_m"], p["tip_z_m"], p["tip_phi_rad"]])
    rel = relative_pose(x[:, -1], info["obj_pose"])
    e = rel - np.array(info["x_do"])
    e[3] = e[3] - 2.0 * np.pi * np.floor((e[3] + np.pi) / (2.0 * np.pi))
    depth = info["obj_pose"][2] - x[2]
    m = {"end_pose_e": float(np.max(np.abs(e))),
         "retreat_m": max(0.0, float(np.max(depth) - max(depth[0], info["x_do"][2])))}
    if info["ctl"] == "vis_estimate":
        c = tr["ctl"][tr["ok"]]
        est = np.array([c[f"x_c{i}"][-1] for i in range(1, 5)])
        d = est - relative_pose(x[:, -1], info["obj_pose"])
        d[3] = d[3] - 2.0 * np.pi * np.floor((d[3] + np.pi) / (2.0 * np.pi))
        m["end_est_e"] = float(np.max(np.abs(d)))
    return m


def clik_task_error(tr, info):
    """||x_d - x_true|| per controller row: the CLIK law's desired task (ctl.csv x_d1..) at the
    instant of the state it used against the plant's true tip at that state: x, y (the planar
    arm's task), and the SCARA's p_z and phi too."""
    c, p = tr["ctl"][tr["ok"]], tr["plant"][tr["rows"]]
    true = [p["tip_x_m"], p["tip_y_m"], p["tip_z_m"], p["tip_phi_rad"]]
    r = 4 if info["kind"] in ("scara_kin", "scara") else 2
    e2 = sum((c[f"x_d{i}"] - true[i - 1]) ** 2 for i in range(1, r + 1))
    return np.sqrt(e2)


def step_start(qd):
    """Index of the one jump of a step reference (constant, one change, constant), else None.
    A reference constant and non-zero from the first sample on steps at index 0."""
    if qd.size < 2:
        return None
    jumps = np.flatnonzero(np.diff(qd) != 0.0)
    if jumps.size == 1:
        return int(jumps[0]) + 1
    if jumps.size == 0 and float(qd[0]) != 0.0:
        return 0
    return None


def _fmt(key, v):
    if key.endswith("_e"):   # metres and radians together
        return f"{v:.3g} (m, rad)"
    if key.endswith("_rad"):
        return f"{v * 1e3:.3f} mrad"
    if key.endswith("_m"):
        return f"{v * 1e3:.3f} mm"
    return f"{v:.3f} N"


def control_section(name, tr, info):
    """(markdown lines of the Control result section, verdict: "pass", "FAIL" or "not judged")."""
    L = ["## Control result", ""]
    row = conformance_row(name)
    if row:
        L.append(f"**Problem {row[0]} asks:** {row[1]} (solutions manual; docs/conformance.md).")
    else:
        L.append(f"Scenario {name} has no row in docs/conformance.md: no statement of the manual "
                 "to check.")
    L.append("")
    m = measures(tr, info)
    if not m:
        return L + ["No control data: the controller recorded no cycle with a matching state.",
                    ""], "not judged"
    if name in FORCE_GOAL_N and "force_n" in m:
        m["force_err_n"] = abs(abs(m["force_n"]) - FORCE_GOAL_N[name])
    bounds = BOUNDS.get(name, [])
    verdict = "not judged"
    if bounds:
        L += ["| figure | this run | bound | |", "|---|---|---|---|"]
        ok_all = True
        for key, bound, why in bounds:
            v = m.get(key)
            ok = v is not None and v <= bound
            ok_all &= ok
            L.append(f"| {key} | {'n/a' if v is None else _fmt(key, v)} | <= {_fmt(key, bound)} "
                     f"| {'pass' if ok else 'FAIL'} |")
        why = "; ".join(dict.fromkeys(w for _, _, w in bounds))
        verdict = "pass" if ok_all else "FAIL"
        L += ["", f"Bound: {why}.", "", f"**Result: {verdict}.**", ""]
    else:
        L += ["**Result: not judged**: no conformance bound applies to a process run of this "
              "scenario (its test runs in process: docs/conformance.md).", ""]
    if "force_n" in m:
        L += [f"Force of the tip on the plane along y_c, mean of the last 0.5 s: "
              f"{m['force_n']:.2f} N.", ""]
    joints = [1] if info["kind"] in ("joint", "motor") else (info["joints"] or [1, 2])
    steps = []
    for j in joints:
        J = tr["joints"][j - 1]
        k = step_start(J["q_d"])
        if k is not None:
            q0 = float(J["q"][k - 1]) if k > 0 else float(tr["plant"][f"q{j}_rad"][0])
            sm = step_metrics(tr["t"][k:], J["q"][k:], float(J["q_d"][-1]), q0)
            if sm:
                steps.append((j, sm))
    if steps:
        L += ["Step response (true joint angle; 10-90 % rise, overshoot of the step, 2 % "
              "settling, steady-state error = reference - mean of the last 10 % of the run):", "",
              "| joint | step | rise time | overshoot | settling time | steady-state error |",
              "|---|---|---|---|---|---|"]
        s = lambda v: "n/a" if v is None else f"{v * 1e3:.1f} ms"  # noqa: E731
        for j, sm in steps:
            L.append(f"| {j} | {sm['step']:.4g} rad | {s(sm['rise_s'])} | "
                     f"{sm['overshoot_pct']:.1f} % | {s(sm['settling_s'])} | "
                     f"{sm['steady_error'] * 1e3:.3f} mrad |")
        L.append("")
    return L, verdict


# ---------------------------------------------------------------- report.md
def recorded_s(run):
    """Seconds of control cycles in ctl.csv (whole rows), None without the file."""
    path = os.path.join(run, "ctl.csv")
    if not os.path.isfile(path):
        return None
    with open(path, "rb") as f:
        return max(0, f.read().count(b"\n") - 1) / 1000.0


def write(run, scenario, mode, transport, duration, tr, info, summary_lines, figs,
          interrupted=False, problems=()):
    """Rewrites run/report.md: control result, run summary and figures, then the timing report
    that robot-bench timing-report wrote there (if any); a run with problems (robot-bench run
    run_problems: a process killed, a file missing or cut, recording stopped) is marked
    INCOMPLETE at the top with each of them. Returns the verdict."""
    name = os.path.splitext(os.path.basename(scenario))[0]
    path = os.path.join(run, "report.md")
    timing = ""
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            timing = f.read()
        if timing.startswith("# Run report"):  # written by us before: keep its timing part only
            i = timing.find("\n# Timing report")
            timing = timing[i + 1:] if i >= 0 else ""
    sec, verdict = control_section(name, tr, info)
    rec = recorded_s(run)
    L = [f"# Run report: {os.path.basename(os.path.abspath(run))}", ""]
    if problems:
        L += ["**INCOMPLETE RUN:** what follows is what was recorded; " + "; ".join(problems) + ".",
              ""]
    L += [f"**{ln}**" for ln in summary_lines if ln.startswith(SECURITY)]  # a second sender leads
    if any(ln.startswith(SECURITY) for ln in summary_lines):
        L += [""]
    L += [f"Scenario `{scenario}`, mode {mode}, transport `{transport}`, duration asked "
          f"{duration} s, recorded {'n/a' if rec is None else f'{rec:g}'} s"
          f"{' (interrupted)' if interrupted else ''}.", ""]
    if info.get("overrides"):
        L += ["Overrides (`--set`, over the file's values): " +
              ", ".join(f"`{s}`" for s in info["overrides"]) + ".", ""]
    L += sec
    L += ["## Run summary", ""] + [f"- {ln}" for ln in summary_lines] + [""]
    if "joints.png" in figs:
        L += ["Tracking error e = q_d - q_true of the state the controller used (in real time "
              "it includes the state's age).", ""]
    L += [f"![{x[:-4]}]({x})\n" for x in figs]
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(L) + "\n" + timing)
    return verdict


def assemble(run, scenario, mode, transport, duration, info, interrupted=False, problems=()):
    """The one place a run's report is put together (make run, make run-can-vm, this subcommand):
    tracking and latency from the run's CSVs, the figures, the summary lines and report.md (in
    front of the timing report already there). Returns (verdict, summary lines, figure names, the
    tracking result)."""
    name = os.path.splitext(os.path.basename(scenario))[0]
    tr = tracking(run)
    lat = latency(run)
    figs = figures(run, tr, info, name) if tr is not None and tr["n"] > 0 else []
    cstats = load_json(os.path.join(run, "controller-stats.json"))
    sstats = load_json(os.path.join(run, "sim-stats.json"))
    lines = summary_text(run, tr, lat, cstats, sstats, info) if lat is not None else []
    verdict = write(run, scenario, mode, transport, duration, tr, info, lines, figs,
                    interrupted, problems)
    return verdict, lines, figs, tr


def main(argv=None):
    ap = options.parser(NAME, description="run report: control result first, then timing")
    ap.add_argument("run")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--mode", default="realtime")
    ap.add_argument("--transport", default="")
    ap.add_argument("--duration", default="")
    ap.add_argument("--interrupted", action="store_true")
    options.add_build(ap, help="where bin/host_sim is (reads the scenario)")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.run):
        die(f"{a.run}: no such run folder")
    if not os.path.isfile(a.scenario):
        die(f"{a.scenario}: no such scenario file")
    sim_bin = os.path.join(a.build, "bin", "host_sim")
    if not os.access(sim_bin, os.X_OK):
        die(f"{sim_bin} is missing (build it: make {sim_bin})")
    info = scenario_info(a.scenario, sim_bin)
    try:
        verdict, _, _, tr = assemble(a.run, a.scenario, a.mode, a.transport,
                                     a.duration or f"{info['duration_s']:g}", info, a.interrupted)
    except (OSError, ValueError, KeyError) as e:
        die(f"{a.run}: cannot read the run's CSVs ({e})", 1)
    print(f"run_report: {a.run}/report.md: control result {verdict}")
    return 0 if tr is not None else 1


# ---------------------------------------------------------------- the run's figures
def nearest_rank(sorted_vals, p):
    """docs/timing-format.md: x(ceil(p N / 100)), exact (no interpolation)."""
    n = len(sorted_vals)
    if n == 0:
        return None
    k = -(-p * n // 100)  # ceil for integer p
    return sorted_vals[max(1, int(k)) - 1]


def read_csv(path):
    return read_run_csv(path)


def state_periods(seq, sstats):
    """The plant period of each state the controller took, from its state_seq: the period itself
    on the bench's own links; over CANopen the SYNC's number, which the simulator's drives record
    against the period whose state their TPDOs carried (sim-stats.json "canopen"
    "sync_periods": runs [sync0, period0, n]). In lockstep the two are equal; in real time a
    SYNC is answered at the simulator's next period, so the numbers part. A SYNC no run covers
    is -1 (no row)."""
    runs = ((sstats or {}).get("canopen") or {}).get("sync_periods")
    if runs is None:
        return seq
    out = np.full(len(seq), -1, dtype=np.int64)
    for s0, p0, n in runs:
        inside = (seq >= s0) & (seq < s0 + n)
        out[inside] = seq[inside] - s0 + p0
    return out


def tracking(run):
    """Per joint RMS and max |e| (rad), and the arrays for the plots."""
    ctl = read_csv(os.path.join(run, "ctl.csv"))
    plant = read_csv(os.path.join(run, "plant.csv"))
    if ctl is None or plant is None or ctl.size == 0 or plant.size == 0:
        return None
    ctl = np.atleast_1d(ctl)
    plant = np.atleast_1d(plant)
    period = np.rint(plant["t_s"] / 1e-3).astype(np.int64)
    index = {int(p): i for i, p in enumerate(period)}
    seq = state_periods(ctl["state_seq"].astype(np.int64),
                        load_json(os.path.join(run, "sim-stats.json")))
    rows = np.array([index.get(int(s), -1) for s in seq])
    ok = rows >= 0
    out = {"t": ctl["t_s"][ok], "n": int(ok.sum()), "joints": []}
    for j in (j for j in (1, 2, 3, 4) if f"q_d{j}_rad" in ctl.dtype.names):
        qd = ctl[f"q_d{j}_rad"][ok]
        q = plant[f"q{j}_rad"][rows[ok]]
        e = qd - q
        out["joints"].append({"rms_rad": float(np.sqrt(np.mean(e * e))) if e.size else None,
                              "max_rad": float(np.max(np.abs(e))) if e.size else None,
                              "q_d": qd, "q": q, "e": e})
    out["plant"] = plant
    out["ok"], out["rows"] = ok, rows[ok]
    # the rows up to the last state the controller acted on: after the controller stops, the
    # simulator runs on safed (zero input) until it gets SIGTERM
    out["plant_used"] = plant[:int(rows[ok].max()) + 1] if ok.any() else plant
    out["ctl"] = ctl
    return out


def latency(run):
    d = read_csv(os.path.join(run, "timing.csv"))
    res = {}
    if d is None:
        return None
    for k in ("wake_latency_ns", "compute_ns", "rtt_ns", "up_ns", "sim_ns", "down_ns",
              "state_age_ns"):
        x = sorted(int(v) for v in d[k] if v >= 0)
        res[k] = {"p50": nearest_rank(x, 50), "p99": nearest_rank(x, 99),
                  "max": x[-1] if x else None, "n": len(x)}
    res["overruns"] = int(d["overrun"].sum())
    res["skipped"] = int(d["skipped"].sum())
    return res


def figures(run, tr, info, name):
    """The run's figures, drawn by robot-bench plots (the project's one plotting tool): joints.png
    (references and true angles, errors; joint-space laws) or task.png (base posture, or tip and
    contact force in the plane frame), torques.png, and the problem's own figure when its table
    has one for the scenario (e.g. p8_14.png). Returns the PNG file names."""
    try:
        return plotlib.run_figures(run, name, info)
    except Exception as e:  # noqa: BLE001 - a figure must not cost the run's report
        print(f"make run: robot-bench plots could not draw this run ({e})", file=sys.stderr)
        return []


def us(v):
    return "n/a" if v is None else f"{v / 1e3:.1f} us"


def wrap_pi(x):
    return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))


def plant_lines(tr, info):
    """The control result in the terms of the plant kind (true plant state of plant.csv)."""
    lines = []
    if tr is None:
        return ["no control result: the controller recorded no cycle with a matching state"]
    p = tr["plant_used"]
    if info["kind"] == "base":
        # 11.16 / 11.18 regulate to the origin (11.18 also theta = 0); true posture, not odometry
        rho = np.hypot(p["x_m"], p["y_m"])
        lines.append(f"base: distance to the origin {rho[0]:.4f} m at start -> {rho[-1]:.4f} m "
                     f"at t = {p['t_s'][-1]:.3f} s (true posture); final heading "
                     f"{wrap_pi(float(p['theta_rad'][-1])):+.4f} rad"
                     + {"base_posture": " (11.18 drives it to 0)",
                        "base_play": " (open loop: the plan's primitives, not a regulation)"}.get(
                            info["ctl"], " (11.16 regulates position only)"))
        return lines
    if info["kind"] == "arm2" and info["plane"]:
        a = info["plane_angle_rad"]
        xc = np.array([math.cos(a), math.sin(a)])
        yc = np.array([-math.sin(a), math.cos(a)])
        tip = np.stack([p["tip_x_m"] - info["p0_m"][0], p["tip_y_m"] - info["p0_m"][1]], axis=1)
        f = np.stack([p["f_x_n"], p["f_y_n"]], axis=1)
        t = p["t_s"]
        last = t >= t[-1] - 0.5  # the last 0.5 s
        along, normal = float(tip[-1] @ xc), float(tip[-1] @ yc)
        f_on_plane = float(np.mean(-(f[last] @ yc)))  # force of the tip on the plane, along y_c
        want = (f"desired f_d {info['f_d_n']:g} N" if info["ctl"] == "hybrid" else
                f"impedance offset y_off {info['y_off_m'] * 1e3:g} mm")
        lines.append(f"tip in the plane frame at t = {t[-1]:.3f} s: along x_c {along:.5f} m (path "
                     f"end {info['path_len_m']:g} m), along y_c {normal * 1e3:.3f} mm; force of "
                     f"the tip on the plane along y_c {f_on_plane:.2f} N (mean, last 0.5 s; "
                     f"{want})")
        return lines
    if info["ctl"].startswith("op_") and info.get("op_tip_end_m") is not None:
        p = tr["plant_used"]
        last = p["t_s"] >= p["t_s"][-1] - 0.5
        e = np.hypot(info["op_tip_end_m"][0] - p["tip_x_m"][last],
                     info["op_tip_end_m"][1] - p["tip_y_m"][last])
        lines.append(f"tip at t = {p['t_s'][-1]:.3f} s: [{p['tip_x_m'][-1]:.5f} "
                     f"{p['tip_y_m'][-1]:.5f}] m, its reference ends at "
                     f"[{info['op_tip_end_m'][0]:g} {info['op_tip_end_m'][1]:g}] m: max |p_d - p| "
                     f"{float(np.max(e)) * 1e3:.3f} mm over the last 0.5 s (the law tracks the "
                     f"tip; the joint reference is not used)")
        return lines
    if info.get("ctl", "").startswith("vis_"):
        m = vis_measures(tr, info)
        lines.append(f"camera (the end effector) at t = {p['t_s'][-1]:.3f} s: [{p['tip_x_m'][-1]:.5f} "
                     f"{p['tip_y_m'][-1]:.5f} {p['tip_z_m'][-1]:.5f} {p['tip_phi_rad'][-1]:.5f}]; "
                     f"max |x_c,o - x_d,o| {m['end_pose_e']:.3g} (m, rad); camera retreat "
                     f"{m['retreat_m']:.4f} m" + (f"; estimate error {m['end_est_e']:.3g}"
                                                 if "end_est_e" in m else ""))
    elif info["kind"] in CLIK_KINDS:
        e = clik_task_error(tr, info)
        t = tr["t"]
        lines.append(f"task error ||x_d - x|| (true tip{', p_z, phi' if info['kind'] == 'scara_kin' else ''}): "
                     f"max {float(np.max(e)):.3g} during the run, {float(np.max(e[t >= t[-1] - 0.5])):.3g} "
                     f"over the last 0.5 s")
        if np.isfinite(p["clearance_m"]).any():
            lines.append(f"distance from the obstacle (true links): min {float(np.min(p['clearance_m'])):.4f} m")
    joints = info["joints"] or [1, 2]
    if info["kind"] in ("joint", "motor"):
        joints = [1]  # one actuator
    for j in joints:
        J = tr["joints"][j - 1]
        lines.append(f"joint {j}: tracking RMS {J['rms_rad'] * 1e3:.3f} mrad, "
                     f"max |e| {J['max_rad'] * 1e3:.3f} mrad ({tr['n']} cycles)")
    return lines


# The controller's latched fault bits (firmware/app/app.h APP_FAULT_*), named in the summary.
FAULT_NAMES = {0x01: "encoder", 0x02: "non-finite output", 0x04: "watchdog",
               0x08: "encoder cross-check", 0x10: "second master", 0x20: "second plant",
               0x40: "drive fault", 0x80: "image: a camera point behind the camera or outside "
               "the image, or no new image"}


def fault_names(bits):
    """' (name, name)' for the set bits of a fault word, '' for none; an unknown bit by its hex."""
    names = [FAULT_NAMES.get(1 << k, f"0x{1 << k:x}") for k in range(32) if bits >> k & 1]
    return f" ({', '.join(names)})" if names else ""


SECURITY = "SECURITY: "


def security_lines(cstats, sstats):
    """The second-sender alarms of a run (issue 27), first in the summary and in report.md: a
    second plant (states no plant, or a second one, sent) and a second master (commands this
    controller did not send), each when its fault latched."""
    sp, sm = cstats.get("second_plant", {}), cstats.get("second_master", {})
    lines = []
    if sp.get("events"):
        lines.append(f"{SECURITY}SECOND PLANT: states this controller's plant did not send reached "
                     f"it; fault 0x20 latched {sp.get('events')} time(s), command zeroed "
                     f"(conflicting states {sp.get('conflicting')}, interleaved stream "
                     f"{sp.get('interleaved')}, states the plant flagged {sp.get('plant_flagged')}, "
                     f"foreign states the simulator heard "
                     f"{sstats.get('link_security', {}).get('foreign_states')})")
    if sm.get("events"):
        lines.append(f"{SECURITY}SECOND MASTER: commands this controller did not send were on its "
                     f"bus; fault 0x10 latched {sm.get('events')} time(s) (foreign commands "
                     f"{sm.get('foreign_cmds')})")
    return lines


def canopen_lines(cstats, sstats):
    """Over canopen+ links (docs/canopen.md): a drive fault that latched the controller (fault
    0x40) first, then the master's counters (controller-stats.json "canopen") and the simulated
    drives' (sim-stats.json "canopen"). Nothing on the other links."""
    co, lines = cstats.get("canopen"), []
    if not co:
        return lines
    df = cstats.get("drive_faults", {})
    if df.get("latches"):
        lines.append(f"DRIVE FAULT: the CANopen drives reported {df.get('events')} fault event(s); "
                     f"fault 0x40 latched {df.get('latches')} time(s), command zeroed")
    drives = ", ".join(f"node {d['node']} {d['state']} (faults 0x{d['faults']:x}, last EMCY "
                       f"0x{d['last_emcy']:04x})" for d in co.get("drives", []))
    lines.append(f"CANopen master: {co.get('phase')} ({co.get('failure')}), start-up "
                 f"{co.get('startup_us', 0) / 1000:.1f} ms; SYNC {co.get('syncs')}, RPDO "
                 f"{co.get('rpdos')}, TPDO {co.get('tpdos')} (wrong length "
                 f"{co.get('tpdo_bad_len')}), SDO {co.get('sdo_requests')} (aborts "
                 f"{co.get('sdo_aborts')}, timeouts {co.get('sdo_timeouts')}), heartbeats "
                 f"{co.get('heartbeats')} (lost {co.get('hb_timeouts')}), EMCY {co.get('emcy')}, "
                 f"fault events {co.get('fault_events')}, resets {co.get('fault_resets')}; {drives}")
    for d in (sstats.get("canopen") or {}).get("drives", []):
        lines.append(f"CANopen drive node {d['node']} (simulator): {d['nmt']}, {d['state']}, "
                     f"error 0x{d['error_code']:04x}; SYNC {d['syncs']}, RPDO {d['rpdos']}, TPDO "
                     f"{d['tpdos_sent']}, EMCY {d['emcy_sent']}, faults {d['faults']}, "
                     f"heartbeat timeouts {d['hb_timeouts']}, RPDO timeouts {d['rpdo_timeouts']}")
    return lines


def summary_text(run, tr, lat, cstats, sstats, info):
    lines = security_lines(cstats, sstats or {})
    lines += canopen_lines(cstats, sstats or {})
    lines += [f"plant {kind_label(info)}, controller {info['ctl']}"] + plant_lines(tr, info)
    w, r = lat["wake_latency_ns"], lat["rtt_ns"]
    lines.append(f"wake-up latency p50 {us(w['p50'])}, p99 {us(w['p99'])}, max {us(w['max'])}")
    lines.append(f"round trip p50 {us(r['p50'])}, p99 {us(r['p99'])} ({r['n']} answered); "
                 f"up p50 {us(lat['up_ns']['p50'])}, sim {us(lat['sim_ns']['p50'])}, "
                 f"down {us(lat['down_ns']['p50'])}")
    lines.append(f"overruns {lat['overruns']}, skipped periods {lat['skipped']}, "
                 f"cycles {cstats.get('cycles')}")
    e2e = cstats.get("link", {}).get("e2e", {})
    sp = cstats.get("second_plant", {})
    bits = int(cstats.get("fault_bits", 0) or 0)
    lines.append(f"faults: second plant latched {sp.get('events')} (foreign states "
                 f"{sp.get('foreign_states')}, flagged by the plant {sp.get('plant_flagged')}), "
                 f"second master latched {cstats.get('second_master', {}).get('events')}, "
                 f"watchdog events {cstats.get('watchdog_events')}, fault bits "
                 f"0x{bits:x}{fault_names(bits)}, app fault periods "
                 f"{cstats.get('app', {}).get('fault_periods')}; E2E rejected "
                 f"{cstats.get('link', {}).get('rejected')} ({', '.join(f'{k} {v}' for k, v in e2e.items())})")
    if sstats:
        lines.append(f"simulator: {sstats.get('periods')} periods, safe events "
                     f"{sstats.get('safe_events')}, late wake-ups {sstats.get('late_wakeups')}")
        if sstats.get("clearance_min_m") is not None:  # [plan] workspace: host_sim/obstacles.h
            lines.append(f"clearance: min {sstats['clearance_min_m']:.4f} m to the obstacles of "
                         f"[plan] workspace over the run (plant truth)")
        pe, sm, ps = sstats.get("plant_err", {}), cstats.get("second_master", {}), cstats.get("plant_status", {})
        lines.append(f"drive: saturated at its rating {pe.get('saturated')} periods, current-limited "
                     f"{pe.get('current_limited')}, commands rejected {pe.get('cmd_rejected')}; "
                     f"second master: foreign commands {sm.get('foreign_cmds')}, latched "
                     f"{sm.get('events')}; plant reported command stale {ps.get('cmd_stale')} states "
                     f"({ps.get('safe_events')} events); stale seq {cstats.get('link', {}).get('stale_seq')} "
                     f"(controller), {sstats.get('link_security', {}).get('stale_seq')} (simulator); "
                     f"wrong MAC {cstats.get('link', {}).get('bad_mac')}, "
                     f"{sstats.get('link_security', {}).get('bad_mac')}; untrusted stamps "
                     f"{cstats.get('untrusted_stamps')}")
    lines.append(f"SCHED_FIFO {'granted' if cstats.get('sched_fifo') else 'NOT granted'}, "
                 f"mlockall {'granted' if cstats.get('mlockall') else 'NOT granted'}")
    return lines


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}
