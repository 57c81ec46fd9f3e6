"""Problem 12.13: the wavefront navigation function on an occupancy grid (book Sect. 12.6.3).

Cells are squares of side cell_m, indexed (i, j) from 1: i the column (x), j the row (y), (1, 1)
at the bottom left. The wave starts at the goal cell with value 0 and spreads over the free cells:
with 1-adjacency to the 4 cells that share a side, with 2-adjacency also to the 4 that share only a
corner; the value grows by the distance between the cells' centres (cell_m or sqrt(2) cell_m), so
the values are the shortest distances to the goal (Dijkstra). The path follows the steepest descent
from the start cell (the manual's "from the goal cell" read as the start: the wave originates at
q_g): to the neighbour with the largest (value drop) / (distance), ties to the first in the order
E, N, W, S, NE, NW, SW, SE; its length is then the start's value.
"""
import heapq
import math

import numpy as np

from robot_bench.errors import ToolError

SIDE = ((1, 0), (0, 1), (-1, 0), (0, -1))
CORNER = ((1, 1), (-1, 1), (-1, -1), (1, -1))


def neighbours(adjacency):
    return SIDE + (CORNER if adjacency == 2 else ())


def navigation(free, goal, adjacency, cell_m=1.0):
    """The navigation function: values (cols, rows) array, inf where no free path to GOAL (i, j,
    1-based). free[i-1, j-1] is True for a free cell."""
    val = np.full(free.shape, np.inf)
    g = (goal[0] - 1, goal[1] - 1)
    val[g] = 0.0
    todo = [(0.0, g)]
    while todo:
        d, (i, j) = heapq.heappop(todo)
        if d > val[i, j]:
            continue
        for di, dj in neighbours(adjacency):
            a, b = i + di, j + dj
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b]:
                nd = d + cell_m * math.hypot(di, dj)
                if nd < val[a, b]:
                    val[a, b] = nd
                    heapq.heappush(todo, (nd, (a, b)))
    return val


def descend(val, free, start, adjacency, cell_m=1.0):
    """The steepest-descent path from START (1-based) to the value-0 cell: [(i, j)] 1-based."""
    i, j = start[0] - 1, start[1] - 1
    path = [(i + 1, j + 1)]
    while val[i, j] > 0.0:
        best, step = 0.0, None
        for di, dj in neighbours(adjacency):
            a, b = i + di, j + dj
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b]:
                slope = (val[i, j] - val[a, b]) / (cell_m * math.hypot(di, dj))
                if slope > best + 1e-12:
                    best, step = slope, (a, b)
        if step is None:
            raise ToolError(f"internal: no descent from cell ({i + 1}, {j + 1})", 1)
        i, j = step
        path.append((i + 1, j + 1))
    return path


def plan(free, start, goal, adjacency, cell_m=1.0):
    """Problem 12.13 on grid FREE: {values, path, length_m}; an unreachable goal is a ToolError."""
    for name, c in (("start", start), ("goal", goal)):
        if not (1 <= c[0] <= free.shape[0] and 1 <= c[1] <= free.shape[1]):
            raise ToolError(f"the {name} cell ({c[0]}, {c[1]}) is outside the "
                            f"{free.shape[0]}x{free.shape[1]} grid")
        if not free[c[0] - 1, c[1] - 1]:
            raise ToolError(f"the {name} cell ({c[0]}, {c[1]}) is an obstacle")
    val = navigation(free, goal, adjacency, cell_m)
    if not np.isfinite(val[start[0] - 1, start[1] - 1]):
        raise ToolError(f"the goal cell ({goal[0]}, {goal[1]}) cannot be reached from the start "
                        f"cell ({start[0]}, {start[1]}) with {adjacency}-adjacency")
    path = descend(val, free, start, adjacency, cell_m)
    length = sum(cell_m * math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(path, path[1:]))
    return {"values": val, "path": path, "length_m": length}
