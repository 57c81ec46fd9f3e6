"""Problem 12.13: the wavefront navigation function on an occupancy grid, 1- or 2-adjacency, and its
steepest-descent path from the start cell, written as a plan of cell-centre waypoints
(docs/planning.md). The figure draws both adjacencies side by side, as Fig. S12.7.

  robot-bench plan-wavefront WORKSPACE [--adjacency 1|2] [--out PLAN] [--plot PNG | --no-plot]
                             [--build DIR]

WORKSPACE (scenarios/planning/p12_13.ini): [planner] kind = wavefront, adjacency (1 or 2),
speed_m_s (the waypoints' timing); [grid] cell_m (the cells' side), y1 .. yN (row j of the
grid, y1 the bottom one: one character per column, '.' free, '#' obstacle, all rows as long);
[start], [goal]: i (column), j (row), from 1.
Bad input (start or goal outside the grid or in an obstacle, a goal the start cannot reach, a
malformed grid): one line, exit 2, no plan.
"""
import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning import command, plot, wavefront
from robot_bench.planning.workspace import INT, NUMBER, WORD

NAME = "plan-wavefront"  # the subcommand (robot_bench/cli.py)
MAX_ROWS = 64
CELL = {"i": INT, "j": INT}
SCHEMA = {"planner": {"adjacency": INT, "speed_m_s": NUMBER},
          "grid": dict({"cell_m": NUMBER}, **{f"y{j}": WORD for j in range(1, MAX_ROWS + 1)}),
          "start": CELL, "goal": CELL}


def grid(ws):
    """free[i - 1, j - 1]: whether cell (i, j) is free."""
    rows = []
    while ws.has("grid", f"y{len(rows) + 1}"):
        rows.append(ws.word("grid", f"y{len(rows) + 1}"))
    if not rows:
        raise ToolError(f"{ws.path}: [grid]: expected rows y1, y2, ..., got none")
    for key in ws.cp["grid"]:
        if key != "cell_m" and int(key[1:]) > len(rows):
            ws.fail("grid", key, f"rows numbered without a gap (y{len(rows) + 1} is missing)")
    for j, row in enumerate(rows, 1):
        if len(row) != len(rows[0]) or set(row) - set(".#"):
            ws.fail("grid", f"y{j}", f"{len(rows[0])} characters, each '.' or '#'")
    return np.array([[c == "." for c in row] for row in rows]).T


def problem(ws, adjacency):
    free = grid(ws)
    cell = ws.number("grid", "cell_m", 1.0, lo=0.0, lo_open=True)
    start = (ws.integer("start", "i"), ws.integer("start", "j"))
    goal = (ws.integer("goal", "i"), ws.integer("goal", "j"))
    adj = adjacency or ws.integer("planner", "adjacency", lo=1, hi=2)
    return free, cell, start, goal, adj


def main(argv=None):
    ap = command.parser(NAME, __doc__)
    ap.add_argument("--adjacency", type=int, choices=(1, 2),
                    help="the plan's adjacency (default: [planner] adjacency)")
    a = ap.parse_args(argv)
    ws = command.open_workspace(a, "wavefront", SCHEMA)
    free, cell, start, goal, adj = problem(ws, a.adjacency)
    speed = ws.number("planner", "speed_m_s", 1.0, lo=0.0, lo_open=True)
    r = wavefront.plan(free, start, goal, adj, cell)
    results = {adj: r}
    try:  # the other adjacency for the figure and the comparison, if it reaches the goal
        results[3 - adj] = wavefront.plan(free, start, goal, 3 - adj, cell)
    except ToolError:
        pass
    items, t = [], 0.0
    for k, (i, j) in enumerate(r["path"]):
        if k:
            pi, pj = r["path"][k - 1]
            t += cell * float(np.hypot(i - pi, j - pj)) / speed
        items.append({"t_s": t, "x_m": (i - 0.5) * cell, "y_m": (j - 0.5) * cell})
    header = {"planner": "wavefront", "problem": "12.13", "kind": "waypoints",
              "coords": "x_m y_m", "length_m": r["length_m"], "adjacency": adj,
              "start_i": start[0], "start_j": start[1], "goal_i": goal[0], "goal_j": goal[1]}
    stats = {"cells": int(free.size), "free_cells": int(free.sum()), "cell_m": cell}
    stats.update({f"length_{k}_adjacency_m": v["length_m"] for k, v in sorted(results.items())})
    summary = f"{adj}-adjacency: {len(items)} cells, length {r['length_m']:.4f} m (" + \
        ", ".join(f"{k}-adjacency {v['length_m']:.4f}" for k, v in sorted(results.items())) + ")"
    return command.finish(a, NAME, header, stats, items,
                          lambda: plot.wavefront(free, results, start, goal), summary)
