"""Problem 12.13 (robot-bench plan-wavefront, scenarios/planning/p12_13.ini): the wavefront
navigation function on the 7x7 grid from (1, 1) to (7, 7).

Bounds and why:
  - the values against this file's own searches: 1-adjacency a breadth-first search (unit steps:
    BFS depth x cell side, exact), 2-adjacency a Bellman-Ford relaxation with steps 1 and sqrt(2)
    (1e-9: sums of at most 49 steps in another order), on the workspace's grid and on 50 random
    7x7 grids (seeded), every free cell, unreachable cells inf on both sides;
  - the 2-adjacency path no longer than the 1-adjacency one (the manual: "shorter"), both equal to
    the start's value (steepest descent on exact distances follows a shortest path), each step
    between neighbours of its adjacency, every cell free;
  - a plan of more cells than the plan file's 64 waypoints is refused with one line, no file;
  - bad input: one line on stderr, exit 2, no plan file, no traceback.
"""
import math
import os
import random
from collections import deque

import numpy as np
import pytest

from robot_bench.planning import planfile, wavefront

import plan_oracle

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WS = os.path.join(TOP, "scenarios", "planning", "p12_13.ini")
ROWS = [".......", ".##..#.", ".##..#.", "...#...", "##.#.##", ".....#.", "..#...."]  # y7 .. y1


def grid_of(rows_top_down):
    """free[i][j] (0-based column i, row j from the bottom)."""
    rows = rows_top_down[::-1]
    return [[rows[j][i] == "." for j in range(len(rows))] for i in range(len(rows[0]))]


def bfs(free, goal):
    ni, nj = len(free), len(free[0])
    d = [[math.inf] * nj for _ in range(ni)]
    d[goal[0]][goal[1]] = 0
    q = deque([goal])
    while q:
        i, j = q.popleft()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < ni and 0 <= b < nj and free[a][b] and d[a][b] == math.inf:
                d[a][b] = d[i][j] + 1
                q.append((a, b))
    return d


def bellman_ford(free, goal):
    ni, nj = len(free), len(free[0])
    d = [[math.inf] * nj for _ in range(ni)]
    d[goal[0]][goal[1]] = 0.0
    changed = True
    while changed:
        changed = False
        for i in range(ni):
            for j in range(nj):
                if not free[i][j]:
                    continue
                for di in (-1, 0, 1):
                    for dj in (-1, 0, 1):
                        a, b = i + di, j + dj
                        if (di or dj) and 0 <= a < ni and 0 <= b < nj and free[a][b]:
                            c = d[a][b] + math.hypot(di, dj)
                            if c < d[i][j] - 1e-12:
                                d[i][j], changed = c, True
    return d


def grids():
    rng = random.Random(1)
    yield grid_of(ROWS)
    for _ in range(50):
        g = [[rng.random() > 0.3 for _ in range(7)] for _ in range(7)]
        g[0][0] = g[6][6] = True
        yield g


@pytest.mark.parametrize("adjacency, oracle", [(1, bfs), (2, bellman_ford)])
def test_values_against_independent_search(adjacency, oracle):
    for g in grids():
        want = np.array(oracle(g, (6, 6)), float)
        got = wavefront.navigation(np.array(g), (7, 7), adjacency)
        assert np.array_equal(np.isinf(got), np.isinf(want))
        fin = np.isfinite(want)
        assert np.max(np.abs(got[fin] - want[fin])) < 1e-9


def run(plan_cli, tmp_path, adjacency):
    out = tmp_path / f"a{adjacency}.plan"
    r = plan_cli("plan-wavefront", WS, "--adjacency", adjacency, "--out", out, "--no-plot")
    assert r.returncode == 0, r.stderr
    return planfile.read(str(out))


def test_paths(plan_cli, tmp_path):
    g = grid_of(ROWS)
    lengths = {}
    for adj, oracle in ((1, bfs), (2, bellman_ford)):
        head, stats, wps = run(plan_cli, tmp_path, adj)
        cells = [(round(w["x_m"] + 0.5), round(w["y_m"] + 0.5)) for w in wps]
        assert cells[0] == (1, 1) and cells[-1] == (7, 7)
        steps = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(cells, cells[1:])]
        assert all(max(abs(di), abs(dj)) == 1 and (adj == 2 or abs(di) + abs(dj) == 1)
                   for di, dj in steps)
        assert all(g[i - 1][j - 1] for i, j in cells)
        length = sum(math.hypot(*s) for s in steps)
        assert abs(length - oracle(g, (6, 6))[0][0]) < 1e-9
        assert abs(float(head["length_m"]) - length) < 1e-9
        lengths[adj] = length
    assert lengths[2] <= lengths[1]
    assert (lengths[1], round(lengths[2], 4)) == (12.0, 9.0711)  # 12 and 6 + 3 sqrt(2) on this grid


def bad(plan_cli, tmp_path, text, expect):
    plan_oracle.refused(plan_cli, tmp_path, "plan-wavefront", text, expect)


HEAD = "[planner]\nkind = wavefront\nadjacency = 1\n[start]\ni = 1\nj = 1\n"


def test_bad_inputs(plan_cli, tmp_path):
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 3\nj = 1\n[grid]\ny1 = .#.\n",
        r"the goal cell \(3, 1\) cannot be reached from the start cell \(1, 1\) with 1-adjacency")
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 2\nj = 1\n[grid]\ny1 = .#.\n",
        r"the goal cell \(2, 1\) is an obstacle")
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 9\nj = 1\n[grid]\ny1 = ...\n",
        r"the goal cell \(9, 1\) is outside the 3x1 grid")
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 2\nj = 1\n[grid]\ny1 = ...\ny2 = ..\n",
        r"\[grid\] y2: expected 3 characters")
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 2\nj = 1\n[grid]\ny1 = ...\ny3 = ...\n",
        r"\[grid\] y3: expected rows numbered without a gap")
    bad(plan_cli, tmp_path, HEAD + "[goal]\ni = 70\nj = 1\n[grid]\ny1 = " + "." * 70 + "\n",
        r"the plan has 70 waypoints, more than the plan file's maximum of 64")
