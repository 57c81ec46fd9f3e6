"""Problem 11.13: a unicycle parking manoeuvre by Cartesian polynomials, scaled in time to meet the
input bounds, written as a plan of (v, omega, duration) primitives (docs/planning.md).

  robot-bench plan-parking WORKSPACE [--out PLAN] [--plot PNG | --no-plot] [--build DIR]

WORKSPACE (scenarios/planning/p11_13.ini): [planner] kind = parking, k_i, k_f (the boundary
speeds of the flat outputs), duration_s (T of the uniform scaling s = t / T), primitive_s (the
duration of each primitive; T must be a whole number of them); [robot] kind = unicycle,
v_max_m_s, w_max_rad_s (the input bounds); [start], [goal]: x_m, y_m, theta_rad.
The plan: the scaled inputs as primitives; [plan.stats] the polynomials' coefficients, the peaks
of the geometric inputs v~(s), omega~(s) and where they are, the smallest T the bounds allow,
and the pose error at the end of the primitives (exact arcs) against q_f.
Bad input (a stop on the path, T too short, a malformed file): one line, exit 2, no plan.
"""
import time

from robot_bench.planning import command, parking, plot
from robot_bench.planning.workspace import NUMBER, WORD

NAME = "plan-parking"  # the subcommand (robot_bench/cli.py)
POSE = {"x_m": NUMBER, "y_m": NUMBER, "theta_rad": NUMBER}
SCHEMA = {"planner": {"k_i": NUMBER, "k_f": NUMBER, "duration_s": NUMBER, "primitive_s": NUMBER},
          "robot": {"kind": WORD, "v_max_m_s": NUMBER, "w_max_rad_s": NUMBER},
          "start": POSE, "goal": POSE}


def pose(ws, sec):
    return tuple(ws.number(sec, k) for k in POSE)


def problem(ws):
    ws.word("robot", "kind", choices=("unicycle",))
    k = {}
    for key in ("k_i", "k_f"):
        k[key] = ws.number("planner", key)
        if k[key] == 0.0:
            ws.fail("planner", key, "a number other than 0")
    if (k["k_i"] > 0) != (k["k_f"] > 0):
        ws.fail("planner", "k_f", "the sign of k_i (both forward or both backward)")
    return {"qi": pose(ws, "start"), "qf": pose(ws, "goal"), "ki": k["k_i"], "kf": k["k_f"],
            "T_s": ws.number("planner", "duration_s", lo=0.0, lo_open=True),
            "primitive_s": ws.number("planner", "primitive_s", lo=0.0, lo_open=True),
            "v_max": ws.number("robot", "v_max_m_s", lo=0.0, lo_open=True),
            "w_max": ws.number("robot", "w_max_rad_s", lo=0.0, lo_open=True)}


def main(argv=None):
    a = command.parser(NAME, __doc__).parse_args(argv)
    ws = command.open_workspace(a, "parking", SCHEMA)
    p = problem(ws)
    t0 = time.perf_counter()
    r = parking.plan(p)
    elapsed = time.perf_counter() - t0
    ax, bx, ay, by = r["coeffs"]
    header = {"planner": "parking", "problem": "11.13", "kind": "primitives",
              "length_m": r["length_m"], "start_x_m": p["qi"][0], "start_y_m": p["qi"][1],
              "start_theta_rad": p["qi"][2], "goal_x_m": p["qf"][0], "goal_y_m": p["qf"][1],
              "goal_theta_rad": p["qf"][2]}
    stats = {"alpha_x": ax, "beta_x": bx, "alpha_y": ay, "beta_y": by, "k_i": p["ki"],
             "k_f": p["kf"], "v_tilde_peak_m": r["v_tilde_max"], "s_v_tilde_peak": r["s_v_max"],
             "w_tilde_peak_rad": r["w_tilde_max"], "s_w_tilde_peak": r["s_w_max"],
             "duration_s": p["T_s"], "duration_min_s": r["T_min_s"], "v_peak_m_s": r["v_max"],
             "w_peak_rad_s": r["w_max"], "end_error_m": r["end_error_m"],
             "end_error_rad": r["end_error_rad"], "samples": parking.DENSE, "time_s": elapsed}
    items = [{"v_m_s": v, "w_rad_s": w, "duration_s": d} for v, w, d in r["primitives"]]
    summary = (f"alpha_x {ax:g}, beta_x {bx:g}, alpha_y {ay:g}, beta_y {by:g}; max |omega~| "
               f"{r['w_tilde_max']:.4f} at s = {r['s_w_max']:.4f}; T = {p['T_s']:g} s (>= "
               f"{r['T_min_s']:.4f}): max |v| {r['v_max']:.4f} m/s, max |omega| "
               f"{r['w_max']:.4f} rad/s; {len(items)} primitives, end error "
               f"{r['end_error_m']:.2e} m")
    return command.finish(a, NAME, header, stats, items, lambda: plot.parking(r, p["qi"], p["qf"]),
                          summary)
