"""Problem 12.8 (robot-bench plan-rrt, scenarios/planning/p12_8.ini): the RRT's plan for the
unicycle from q_s = [-3 0 0] toward q_g = [3 -3.5 0], checked from outside the planner.

Bounds and why:
  - the R^2 x SO(2) distance (the manual's adaptation of Problem 12.2's d_3): hand cases exact to
    1e-12 (a 3-4-5 triangle; two headings across +-pi at 0.2; the heading weight);
  - every primitive of the plan is one of the workspace's (v, omega) over Delta = 0.5 s, exactly
    (the plan writes the doubles it read, %.17g);
  - collision-free: the disc (radius 0.3 m) along every arc, integrated here in the closed form
    x + v/omega (sin(theta + omega t) - sin theta) (the planner uses the sinc form), every 1 cm
    (a fifth of the plan's 5 cm), is farther than its radius from every obstacle and inside the
    bounds, by plan_oracle.py's point tests (no tolerance). Seeds 1-5;
  - the end: the pose reached by playing the primitives from q_s is within goal_tol = 0.3 of q_g
    (the stop rule of the manual), and it is the plan's end_* pose to 1e-9 m (the two arc forms
    agree to rounding over at most 128 arcs);
  - length_m = the sum of |v| Delta (exact: multiples of 0.5);
  - bad input: one line on stderr, exit 2, no plan file, no traceback.
"""
import math
import os
import re

import pytest

from robot_bench.planning import planfile, spaces

import plan_oracle

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WS = os.path.join(TOP, "scenarios", "planning", "p12_8.ini")
PRIMS = {(1.0, 1.0), (1.0, 0.0), (1.0, -1.0)}
RADIUS, TOL, BOUNDS = 0.3, 0.3, (-5.0, 5.0, -5.5, 2.0)
QS, QG = (-3.0, 0.0, 0.0), (3.0, -3.5, 0.0)


def se2(a, b):
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + plan_oracle.angle_diff(a[2], b[2]) ** 2)


def test_se2_distance_hand_cases():
    assert abs(float(spaces.se2_dist((0, 0, 0), (3, 4, 0))) - 5.0) < 1e-12
    assert abs(float(spaces.se2_dist((0, 0, math.pi - 0.1), (0, 0, -math.pi + 0.1))) - 0.2) < 1e-12
    assert abs(float(spaces.se2_dist((0, 0, 0), (0, 0, 1.0), 2.0)) - 2.0) < 1e-12
    assert abs(float(spaces.se2_dist(QS, QG)) - math.hypot(6.0, 3.5)) < 1e-12


def arc(pose, v, w, t):
    x, y, th = pose
    if w == 0.0:
        return x + v * t * math.cos(th), y + v * t * math.sin(th), th
    return (x + v / w * (math.sin(th + w * t) - math.sin(th)),
            y - v / w * (math.cos(th + w * t) - math.cos(th)), th + w * t)


def free(x, y, obstacles):
    b = BOUNDS
    inside = b[0] <= x - RADIUS and x + RADIUS <= b[1] and b[2] <= y - RADIUS and y + RADIUS <= b[3]
    return inside and plan_oracle.disc_collides((x, y), RADIUS, obstacles) is None


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_plan_free_and_ends_within_threshold(plan_cli, tmp_path, seed):
    out = tmp_path / "p.plan"
    r = plan_cli("plan-rrt", WS, "--seed", seed, "--out", out, "--no-plot", "--quiet")
    assert r.returncode == 0, r.stderr
    head, stats, prims = planfile.read(str(out))
    assert head["kind"] == "primitives" and head["space"] == "R2xSO2"
    obstacles = plan_oracle.read_obstacles(WS)
    assert len(obstacles) == 3
    pose = QS
    for p in prims:
        assert (p["v_m_s"], p["w_rad_s"]) in PRIMS and p["duration_s"] == 0.5
        for i in range(1, 51):  # every 1 cm of the 0.5 m arc
            x, y, _ = arc(pose, p["v_m_s"], p["w_rad_s"], 0.5 * i / 50)
            assert free(x, y, obstacles), f"seed {seed}: ({x:.3f}, {y:.3f}) not free"
        pose = arc(pose, p["v_m_s"], p["w_rad_s"], 0.5)
    assert se2(pose, QG) <= TOL
    end = (float(head["end_x_m"]), float(head["end_y_m"]), float(head["end_theta_rad"]))
    assert math.hypot(pose[0] - end[0], pose[1] - end[1]) < 1e-9
    assert plan_oracle.angle_diff(pose[2], end[2]) < 1e-9
    assert abs(float(head["goal_dist"]) - se2(end, QG)) < 1e-9
    assert float(head["length_m"]) == 0.5 * len(prims)
    assert 1 <= len(prims) <= planfile.MAX_PRIMITIVES
    assert int(stats["nodes"]) > len(prims)


def bad(plan_cli, tmp_path, text, expect):
    plan_oracle.refused(plan_cli, tmp_path, "plan-rrt", text, expect, base=WS)


def test_start_in_obstacle(plan_cli, tmp_path):
    bad(plan_cli, tmp_path, "\n[obstacle.pole]\nkind = circle\nx_m = -2.8\ny_m = 0.1\nr_m = 0.1\n",
        r"\[start\].*the disc is in obstacle 'pole'")


def test_goal_unreachable(plan_cli, tmp_path):
    # q_g boxed in by four segments 1 m from it: free, but no arc reaches it
    box = "".join(f"\n[obstacle.fence{i}]\nkind = segment\nx1_m = {a}\ny1_m = {b}\nx2_m = {c}\n"
                  f"y2_m = {d}\n" for i, (a, b, c, d) in enumerate(
                      [(2, -4.5, 4, -4.5), (4, -4.5, 4, -2.5), (4, -2.5, 2, -2.5), (2, -2.5, 2, -4.5)]))
    bad(plan_cli, tmp_path, lambda s: s.replace("max_nodes = 5000", "max_nodes = 400") + box,
        r"goal not reached: 400 nodes")


@pytest.mark.parametrize("text, expect", [
    (lambda s: re.sub(r"\[primitive\.\w+\]\nv_m_s = 1\nw_rad_s = -?[01]\n", "", s),
     r"expected at least one \[primitive.NAME\] section"),
    ("\n[primitive.still]\nv_m_s = 0\nw_rad_s = 0\n", r"\[primitive.still\] w_rad_s: expected a motion"),
    ("\n[workspace]\nx_max_m = -6\n", r"\[workspace\] x_max_m: expected a number > -5"),
    ("\n[planner]\ngoal_bias = 1.5\n", r"goal_bias: expected a number in \[0.0, 1.0\]"),
    ("\n[goal]\nx_m = 9\n", r"\[goal\].*outside the \[workspace\] bounds"),
    ("\n[obstacle.rock]\nkind = circle\nx_m = 4\ny_m = 1\nr_m = 0.5\n",
     r"ws.ini:\d+: \[obstacle.rock\]: expected a name not used before"),
])
def test_malformed(plan_cli, tmp_path, text, expect):
    bad(plan_cli, tmp_path, text, expect)


def test_help(plan_cli):
    r = plan_cli("plan-rrt", "--help")
    assert r.returncode == 0 and "Problem 12.8" in r.stdout
