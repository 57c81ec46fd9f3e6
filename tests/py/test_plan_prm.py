"""Problem 12.7 (robot-bench plan-prm, scenarios/planning/p12_7.ini): the PRM's plan for the 2R arm
from q_s = [-pi/4 3pi/4] to q_g = [5pi/8 -pi/2], checked from outside the planner.

Bounds and why:
  - the torus distance (the manual's d_3 of Problem 12.2, used by the planner): hand cases exact
    to 1e-12 (a few ulps of pi-sized sums): d_3(q_s, q_g) = pi sqrt(85) / 8 (Delta_1 = 7pi/8,
    Delta_2 = 3pi/4 through the wrap, not 5pi/4), two angles across +-pi at 0.2 apart;
  - collision-free: every configuration along every edge at 0.005 rad (a quarter of the plan's
    0.02 rad resolution) has both links clear of every obstacle, by the exact segment tests of
    plan_oracle.py (no tolerance: touching is a collision). Seeds 1-5, so not one lucky path;
  - the path starts at q_s exactly and ends at q_g modulo 2 pi (1e-12: the sum of at most 64
    shortest differences, each exact to an ulp of pi); each edge no longer than max_dist_rad;
  - length_rad is the sum of d_3 over the waypoints (relative 1e-12: the same sum in another
    order of operations);
  - the plan file's numbers are the C readers' (host_sim values reads each back to the same
    double: %.17g round-trips exactly);
  - the same seed gives the same plan, byte for byte but the time_s line;
  - bad input: one line on stderr, exit 2, no plan file, no traceback.
"""
import math
import os
import re
import subprocess

import pytest

from robot_bench.planning import planfile, spaces

import plan_oracle

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
WS = os.path.join(TOP, "scenarios", "planning", "p12_7.ini")
QS = (-math.pi / 4, 3 * math.pi / 4)
QG = (5 * math.pi / 8, -math.pi / 2)


def d3(a, b):
    return math.hypot(*(plan_oracle.angle_diff(x, y) for x, y in zip(a, b)))


def test_torus_distance_hand_cases():
    t = spaces.Torus([True, True])
    assert abs(float(t.dist(QS, QG)) - math.pi * math.sqrt(85) / 8) < 1e-12
    assert abs(float(t.dist((math.pi - 0.1, 0.0), (-math.pi + 0.1, 0.0))) - 0.2) < 1e-12
    # 3 < pi stays, 4 > pi goes the other way round (2 pi - 4)
    assert abs(float(t.dist((0.0, 0.0), (3.0, 4.0))) - math.hypot(3.0, 2 * math.pi - 4.0)) < 1e-12
    # a prismatic coordinate does not wrap
    assert abs(float(spaces.Torus([False, True]).dist((-3.0, 0.0), (3.0, 0.0))) - 6.0) < 1e-12
    # the straight motion crosses the wrap the short way: q2 from 3pi/4 up through pi
    d = spaces.Torus([True, True]).diff(QS, QG)
    assert abs(d[0] - 7 * math.pi / 8) < 1e-12 and abs(d[1] - 3 * math.pi / 4) < 1e-12


def plan(plan_cli, tmp_path, seed, name="s"):
    out = tmp_path / f"{name}{seed}.plan"
    r = plan_cli("plan-prm", WS, "--seed", seed, "--out", out, "--no-plot", "--quiet")
    assert r.returncode == 0, r.stderr
    return planfile.read(str(out)), out


def arm_links(q):
    e = (math.cos(q[0]), math.sin(q[0]))
    t = (e[0] + math.cos(q[0] + q[1]), e[1] + math.sin(q[0] + q[1]))
    return [((0.0, 0.0), e), (e, t)]


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_path_collision_free_finer(plan_cli, tmp_path, seed):
    (head, stats, wps), _ = plan(plan_cli, tmp_path, seed)
    assert head["coords"] == "q1_rad q2_rad" and head["space"] == "torus"
    assert float(stats["resolution_rad"]) == 0.02
    obstacles = plan_oracle.read_obstacles(WS)
    assert len(obstacles) == 5
    qs = [(w["q1_rad"], w["q2_rad"]) for w in wps]
    assert qs[0] == QS
    for k in (0, 1):
        turns = (qs[-1][k] - QG[k]) / (2 * math.pi)
        assert abs(turns - round(turns)) * 2 * math.pi < 1e-12
    for a, b in zip(qs, qs[1:]):
        assert all(abs(y - x) <= math.pi for x, y in zip(a, b))  # the short way round
        assert d3(a, b) <= 1.5 + 1e-12
        n = math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / 0.005)
        for i in range(n + 1):
            q = tuple(x + (y - x) * i / n for x, y in zip(a, b))
            for p, e in arm_links(q):
                hit = plan_oracle.segment_collides(p, e, obstacles)
                assert hit is None, f"seed {seed}: q = {q} hits {hit}"
    length = sum(d3(a, b) for a, b in zip(qs, qs[1:]))
    assert abs(float(head["length_rad"]) - length) <= 1e-12 * length
    assert 2 <= len(wps) <= planfile.MAX_WAYPOINTS
    assert int(stats["nodes"]) >= 2 and int(stats["edges"]) >= len(wps) - 1
    assert [w["t_s"] for w in wps] == sorted(w["t_s"] for w in wps)


def test_same_seed_same_plan_and_c_grammar(plan_cli, tmp_path):
    _, a = plan(plan_cli, tmp_path, 3, "a")
    _, b = plan(plan_cli, tmp_path, 3, "b")
    strip = lambda p: re.sub(r"(?m)^time_s = .*$", "", p.read_text())  # noqa: E731
    assert strip(a) == strip(b)
    head, _, wps = planfile.read(str(a))
    keys = ["plan.length_rad"] + [f"waypoint.{i}.{k}" for i in range(len(wps))
                                  for k in ("t_s", "q1_rad", "q2_rad")]
    r = subprocess.run([os.path.join(TOP, BUILD, "bin", "host_sim"), "values", "--scenario",
                        str(a)] + keys, capture_output=True, text=True, check=True)
    got = [float(x) for x in r.stdout.split()]
    want = [float(head["length_rad"])] + [w[k] for w in wps for k in ("t_s", "q1_rad", "q2_rad")]
    assert got == want


def bad(plan_cli, tmp_path, text, expect):
    plan_oracle.refused(plan_cli, tmp_path, "plan-prm", text, expect, base=WS)


def test_start_in_obstacle(plan_cli, tmp_path):
    # a circle on link 2 of q_s (elbow (0.707, -0.707), tip (0.707, 0.293))
    bad(plan_cli, tmp_path, "\n[obstacle.on_start]\nkind = circle\nx_m = 0.7\ny_m = 0\nr_m = 0.05\n",
        r"\[start\].*collides with obstacle 'on_start'")


def test_goal_unreachable(plan_cli, tmp_path):
    # a second post near the base at angle -3pi/4 closes q1 around -3pi/4 for every q2: with the
    # post at pi/4 the torus splits into two q1 bands, q_s in one and q_g in the other
    bad(plan_cli, tmp_path, lambda s: s.replace("max_nodes = 2000", "max_nodes = 300") +
        "\n[obstacle.post2]\nkind = circle\nx_m = -0.45\ny_m = -0.45\nr_m = 0.15\n",
        r"no path from start to goal .*max_nodes = 300")


@pytest.mark.parametrize("text, expect", [
    ("\n[obstacle.flat]\nkind = polygon\nx1_m = 0\ny1_m = 2\nx2_m = 1\ny2_m = 2\n",
     r"\[obstacle.flat\]: expected at least 3 vertices, got 2"),
    ("\n[obstacle.bow]\nkind = polygon\nx1_m = 3\ny1_m = 3\nx2_m = 6\ny2_m = 4\nx3_m = 6\n"
     "y3_m = 3\nx4_m = 3\ny4_m = 5\n", r"expected a simple polygon, edges 1 and 3 meet"),
    ("\n[obstacle.c]\nkind = circle\nx_m = 3\ny_m = 3\nr_m = 2 * pi\n",
     r"ws.ini:\d+: \[obstacle.c\] r_m: expected a number.*text after the number"),
    ("\n[obstacle.c]\nkind = blob\n", r"\[obstacle.c\] kind: expected circle or segment or polygon"),
    ("\n[goal]\nq3_rad = 1\n", r"\[goal\] q3_rad: expected a joint of the robot's 2"),
    ("\n[robot]\nlink_width_m = 1\n", r"\[robot\] link_width_m: expected a key of \[robot\]"),
    ("\n[planner]\nmax_nodes = 1e3\n", r"max_nodes: expected a decimal integer"),
    ("\n[sim]\nperiod_s = 1\n", r"\[sim\]: expected one of the sections"),
    ("\n[broken\n", r"ws.ini:\d+: expected '\]'"),
])
def test_malformed(plan_cli, tmp_path, text, expect):
    bad(plan_cli, tmp_path, text, expect)


def test_missing_goal(plan_cli, tmp_path):
    bad(plan_cli, tmp_path, lambda s: s.replace("[goal]\nq1_rad = 5*pi/8\nq2_rad = -pi/2\n", ""),
        r"\[goal\] q1_rad: expected a number, got nothing")


def test_help(plan_cli):
    r = plan_cli("plan-prm", "--help")
    assert r.returncode == 0 and "Problem 12.7" in r.stdout and "--seed" in r.stdout
