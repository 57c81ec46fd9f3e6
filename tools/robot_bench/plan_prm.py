"""Problem 12.7: a probabilistic roadmap (PRM) for a planar manipulator (two prismatic base joints,
then N revolute joints) among segments, circles and polygons, on the torus; the path written as
a plan of joint waypoints (docs/planning.md).

  robot-bench plan-prm WORKSPACE [--seed N] [--out PLAN] [--plot PNG | --no-plot] [--build DIR]

WORKSPACE (scenarios/planning/p12_7.ini): [planner] kind = prm, seed, max_nodes (the largest
roadmap), max_neighbours, max_dist_rad (the farthest neighbour, configuration-space distance),
resolution_rad (the collision-check step along an edge), qdot_max_rad_s (the waypoints' timing);
[robot] kind = planar_arm, joints (N), a1_m .. aN_m, link_radius_m, the ranges px_min_m ..
py_max_m (default 0: a fixed base) and q1_min_rad .. qN_max_rad (default [-pi, pi]: a whole
turn, the joint wraps); [start], [goal]: px_m, py_m, q1_rad .. qN_rad; [obstacle.NAME].
Distances are in the configuration space, 1 m of a prismatic joint counting as 1 rad.
The waypoints are continuous (a joint that wraps may end at q_g + 2 pi k); t_s moves the joint
that moves most at qdot_max_rad_s on each straight segment.
Bad input (start or goal in an obstacle or out of range, no path within max_nodes, a plan of more
than 64 waypoints, a malformed file): one line, exit 2, no plan.
"""
import math

import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning import command, plot, prm
from robot_bench.planning import workspace as wsp
from robot_bench.planning.workspace import INT, NUMBER, WORD

NAME = "plan-prm"  # the subcommand (robot_bench/cli.py)
MAX_JOINTS = 6  # revolute joints; with the two prismatic ones, the plan file's 8 coordinates
Q = {f"q{i}_rad": NUMBER for i in range(1, MAX_JOINTS + 1)}
CONFIG = dict({"px_m": NUMBER, "py_m": NUMBER}, **Q)
SCHEMA = {"planner": {"max_nodes": INT, "max_neighbours": INT, "max_dist_rad": NUMBER,
                      "resolution_rad": NUMBER, "qdot_max_rad_s": NUMBER},
          "robot": dict({"kind": WORD, "joints": INT, "link_radius_m": NUMBER},
                        **{f"a{i}_m": NUMBER for i in range(1, MAX_JOINTS + 1)},
                        **{f"p{c}_{e}_m": NUMBER for c in "xy" for e in ("min", "max")},
                        **{f"q{i}_{e}_rad": NUMBER for i in range(1, MAX_JOINTS + 1)
                           for e in ("min", "max")}),
          "start": CONFIG, "goal": CONFIG, "obstacle.*": wsp.OBSTACLE_KEYS}


def _ranges(ws, n):
    lo, hi = [], []
    names = ["px", "py"] + [f"q{i}" for i in range(1, n + 1)]
    for name in names:
        unit = "m" if name[0] == "p" else "rad"
        dflt = (0.0, 0.0) if unit == "m" else (-math.pi, math.pi)
        a = ws.number("robot", f"{name}_min_{unit}", dflt[0])
        b = ws.number("robot", f"{name}_max_{unit}", dflt[1])
        if b < a:
            ws.fail("robot", f"{name}_max_{unit}", f"a number >= {name}_min_{unit} = {a:g}")
        if unit == "rad" and b - a > 2.0 * math.pi + 1e-12:
            ws.fail("robot", f"{name}_max_{unit}", f"a range of at most 2 pi from {a:g}")
        lo.append(a)
        hi.append(b)
    return lo, hi, names


def _config(ws, sec, arm, n):
    q = np.array([ws.number(sec, "px_m", 0.0), ws.number(sec, "py_m", 0.0)] +
                 [ws.number(sec, f"q{i}_rad") for i in range(1, n + 1)])
    for key in ws.cp[sec]:
        if key.startswith("q") and int(key[1:-4]) > n:
            ws.fail(sec, key, f"a joint of the robot's {n}")
    if not arm.in_range(q):
        raise ToolError(f"{ws.path}: [{sec}] {np.round(q, 6).tolist()} is outside the joint "
                        f"ranges of [robot]")
    c = float(arm.clearance(q)[0])
    if c <= arm.radius:
        raise ToolError(f"{ws.path}: [{sec}]: the configuration {np.round(q, 6).tolist()} "
                        f"collides with obstacle '{_nearest(arm, q)}' (clearance {c:.4g} m <= "
                        f"link_radius_m {arm.radius:g})")
    return q


def _nearest(arm, q):
    pts = arm.points(q)[0]
    return arm.obstacles.nearest_name(pts[:-1], pts[1:])


def problem(ws):
    ws.word("robot", "kind", choices=("planar_arm",))
    n = ws.integer("robot", "joints", lo=1, hi=MAX_JOINTS)
    for i in range(n + 1, MAX_JOINTS + 1):
        if ws.has("robot", f"a{i}_m"):
            ws.fail("robot", f"a{i}_m", f"a link of the robot's {n} joints")
    a = [ws.number("robot", f"a{i}_m", lo=0.0, lo_open=True) for i in range(1, n + 1)]
    lo, hi, names = _ranges(ws, n)
    arm = prm.PlanarArm(a, ws.number("robot", "link_radius_m", 0.0, lo=0.0), lo, hi,
                        wsp.obstacles(ws))
    pl = "planner"
    p = {"max_nodes": ws.integer(pl, "max_nodes", lo=2, hi=1000000),
         "max_neighbours": ws.integer(pl, "max_neighbours", lo=1, hi=10000),
         "max_dist": ws.number(pl, "max_dist_rad", lo=0.0, lo_open=True),
         "resolution": ws.number(pl, "resolution_rad", lo=0.0, lo_open=True),
         "qdot_max": ws.number(pl, "qdot_max_rad_s", lo=0.0, lo_open=True),
         "start": _config(ws, "start", arm, n), "goal": _config(ws, "goal", arm, n)}
    return arm, p, names


def waypoints(arm, path, names, qdot_max):
    """The plan's waypoints: the coordinates that can move, t_s at qdot_max."""
    keep = [i for i in range(len(names)) if i >= 2 or arm.hi[i] > arm.lo[i]]
    t, out = 0.0, []
    for k, q in enumerate(path):
        if k:
            t += float(np.max(np.abs(q - path[k - 1]))) / qdot_max
        out.append(dict({"t_s": t}, **{_key(names[i]): q[i] for i in keep}))
    return out, " ".join(_key(names[i]) for i in keep)


def _key(name):
    return f"{name}_m" if name[0] == "p" else f"{name}_rad"


def main(argv=None):
    a = command.parser(NAME, __doc__).parse_args(argv)
    ws = command.open_workspace(a, "prm", SCHEMA)
    arm, p, names = problem(ws)
    seed = command.seed(a, ws)
    r = prm.plan(arm, p, seed, command.Progress(NAME, a.quiet))
    items, coords = waypoints(arm, r["path"], names, p["qdot_max"])
    header = {"planner": "prm", "problem": "12.7", "kind": "waypoints", "coords": coords,
              "length_rad": r["length"], "space": "torus"}
    stats = {"seed": seed, "resolution_rad": p["resolution"], "nodes": r["nodes"],
             "edges": r["edges"], "samples": r["samples"], "collision_checks": r["checks"],
             "max_nodes": p["max_nodes"], "max_neighbours": p["max_neighbours"],
             "max_dist_rad": p["max_dist"], "time_s": r["time_s"]}
    summary = (f"{len(items)} waypoints, length {r['length']:.4f} rad, roadmap {r['nodes']} "
               f"nodes / {r['edges']} edges, {r['time_s']:.3f} s")
    return command.finish(a, NAME, header, stats, items, lambda: plot.prm(arm, r), summary)
