"""Problem 12.8: a rapidly-exploring random tree (RRT) for a unicycle with motion primitives
(constant v, omega over Delta) among segments, circles and polygons, on R^2 x SO(2); the path
written as a plan of primitives (docs/planning.md).

  robot-bench plan-rrt WORKSPACE [--seed N] [--out PLAN] [--plot PNG | --no-plot] [--build DIR]

WORKSPACE (scenarios/planning/p12_8.ini): [planner] kind = rrt, seed, max_nodes (the largest
tree), max_iterations, delta_s (Delta), goal_bias (the probability of q_rand = q_g), goal_tol
(the distance to q_g that ends the search), theta_weight_m (metres per radian in the distance),
resolution_m (the collision-check step along an arc); [robot] kind = unicycle, radius_m (the
disc); [workspace] x_min_m .. y_max_m (the disc stays inside; q_rand is drawn there);
[primitive.NAME]: v_m_s, w_rad_s (one per primitive, at most 16); [start], [goal]: x_m, y_m,
theta_rad; [obstacle.NAME].
Bad input (start in an obstacle or out of bounds, goal not reached within the budgets, a plan of
more than 128 primitives, a malformed file): one line, exit 2, no plan.
"""
import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning import command, plot, rrt
from robot_bench.planning import workspace as wsp
from robot_bench.planning.workspace import INT, NUMBER, WORD

NAME = "plan-rrt"  # the subcommand (robot_bench/cli.py)
MAX_PRIMITIVE_KINDS = 16
POSE = {"x_m": NUMBER, "y_m": NUMBER, "theta_rad": NUMBER}
SCHEMA = {"planner": {"max_nodes": INT, "max_iterations": INT, "delta_s": NUMBER,
                      "goal_bias": NUMBER, "goal_tol": NUMBER, "theta_weight_m": NUMBER,
                      "resolution_m": NUMBER},
          "robot": {"kind": WORD, "radius_m": NUMBER}, "workspace": wsp.BOUNDS_KEYS,
          "primitive.*": {"v_m_s": NUMBER, "w_rad_s": NUMBER},
          "start": POSE, "goal": POSE, "obstacle.*": wsp.OBSTACLE_KEYS}


def _pose(ws, sec, uc, must_be_free=True):
    q = np.array([ws.number(sec, k) for k in POSE])
    if must_be_free and not uc.free_points(q[:2])[0]:
        b = uc.bounds
        where = "outside the [workspace] bounds" if not (b[0] <= q[0] <= b[1] and
                                                         b[2] <= q[1] <= b[3]) else None
        c = float(uc.obstacles.clearance(q[:2], q[:2])[0])
        if where is None and c > uc.radius:
            where = "too near the [workspace] bounds for the disc"
        if where is None:
            where = (f"in obstacle '{uc.obstacles.nearest_name(q[:2], q[:2])}' (clearance "
                     f"{c:.4g} m <= radius_m {uc.radius:g})")
        raise ToolError(f"{ws.path}: [{sec}] {np.round(q, 6).tolist()}: the disc is {where}")
    return q


def _primitives(ws):
    names = ws.sections("primitive")
    if not names:
        raise ToolError(f"{ws.path}: expected at least one [primitive.NAME] section, got none")
    if len(names) > MAX_PRIMITIVE_KINDS:
        raise ToolError(f"{ws.path}: expected at most {MAX_PRIMITIVE_KINDS} primitives, got "
                        f"{len(names)}")
    prims = [(ws.number(s, "v_m_s"), ws.number(s, "w_rad_s")) for s in names]
    for s, (v, w) in zip(names, prims):
        if v == 0.0 and w == 0.0:
            ws.fail(s, "w_rad_s", "a motion (v and omega not both 0)")
    return prims


def problem(ws):
    ws.word("robot", "kind", choices=("unicycle",))
    uc = rrt.Unicycle(ws.number("robot", "radius_m", lo=0.0), wsp.bounds(ws), wsp.obstacles(ws))
    pl = "planner"
    p = {"max_nodes": ws.integer(pl, "max_nodes", lo=2, hi=10000000),
         "max_iterations": ws.integer(pl, "max_iterations", lo=1, hi=100000000),
         "delta_s": ws.number(pl, "delta_s", lo=0.0, lo_open=True),
         "goal_bias": ws.number(pl, "goal_bias", lo=0.0, hi=1.0),
         "goal_tol": ws.number(pl, "goal_tol", lo=0.0, lo_open=True),
         "w_m_rad": ws.number(pl, "theta_weight_m", 1.0, lo=0.0),
         "resolution_m": ws.number(pl, "resolution_m", lo=0.0, lo_open=True),
         "primitives": _primitives(ws), "start": _pose(ws, "start", uc, True),
         "goal": _pose(ws, "goal", uc, True)}
    return uc, p


def main(argv=None):
    a = command.parser(NAME, __doc__).parse_args(argv)
    ws = command.open_workspace(a, "rrt", SCHEMA)
    uc, p = problem(ws)
    seed = command.seed(a, ws)
    r = rrt.plan(uc, p, seed, command.Progress(NAME, a.quiet))
    e = r["end"]
    header = {"planner": "rrt", "problem": "12.8", "kind": "primitives", "length_m": r["length"],
              "space": "R2xSO2", "start_x_m": p["start"][0], "start_y_m": p["start"][1],
              "start_theta_rad": p["start"][2], "end_x_m": e[0], "end_y_m": e[1],
              "end_theta_rad": e[2], "goal_x_m": p["goal"][0], "goal_y_m": p["goal"][1],
              "goal_theta_rad": p["goal"][2], "goal_dist": r["goal_dist"]}
    stats = {"seed": seed, "resolution_m": p["resolution_m"], "nodes": r["nodes"],
             "iterations": r["iterations"], "collision_checks": r["checks"],
             "max_nodes": p["max_nodes"], "goal_tol": p["goal_tol"], "goal_bias": p["goal_bias"],
             "theta_weight_m": p["w_m_rad"], "time_s": r["time_s"]}
    items = [{"v_m_s": v, "w_rad_s": w, "duration_s": d} for v, w, d in r["primitives"]]
    summary = (f"{len(items)} primitives, length {r['length']:.3f} m, end {r['goal_dist']:.4f} "
               f"from q_g (goal_tol {p['goal_tol']:g}), tree {r['nodes']} nodes, "
               f"{r['time_s']:.3f} s")
    return command.finish(a, NAME, header, stats, items, lambda: plot.rrt(uc, r, p["goal"]),
                          summary)
