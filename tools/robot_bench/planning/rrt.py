"""Problem 12.8: rapidly-exploring random tree (book Sect. 12.5.2) for a unicycle with motion
primitives: constant (v, omega) over Delta, each an exact arc (spaces.arc).

Each iteration draws q_rand: q_g with probability goal_bias, else uniform over the workspace's
bounds x [-pi, pi). q_near is the tree's node nearest to q_rand in the R^2 x SO(2) distance
(spaces.se2_dist); of the primitives not yet applied at q_near, the one whose arc is free (the
disc of radius_m clear of every obstacle and inside the bounds at points at most resolution_m
apart along the arc) and ends nearest to q_rand gives q_new. The search stops when q_new is within
goal_tol of q_g (the unicycle does not reach q_g exactly, as the manual notes), or fails when the
tree holds max_nodes nodes or max_iterations have passed.
"""
import math
import time

import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning import spaces


class Unicycle:
    """A disc of radius_m in the bounds [x_min, x_max, y_min, y_max] among the obstacles."""

    def __init__(self, radius_m, bounds, obstacles):
        self.radius, self.bounds, self.obstacles = radius_m, np.asarray(bounds, float), obstacles

    def free_points(self, xy):
        """Whether the disc centred at each point (n, 2) is free: (n,) bool."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        r, b = self.radius, self.bounds
        inside = (xy[:, 0] - r >= b[0]) & (xy[:, 0] + r <= b[1]) & \
                 (xy[:, 1] - r >= b[2]) & (xy[:, 1] + r <= b[3])
        return inside & (self.obstacles.clearance(xy, xy) > r)

    def arc_points(self, pose, v, w, duration, resolution_m):
        """The arc's poses at most resolution_m apart along it, its end included: (m, 3)."""
        m = max(1, int(math.ceil(abs(v) * duration / resolution_m)))
        return spaces.arc(pose, v, w, np.linspace(0.0, duration, m + 1)[1:])


def _extend(uc, p, tree, near, q_rand, used):
    """The best free primitive from node NEAR toward Q_RAND: (index, end pose, checks) or None."""
    cands = [k for k in range(len(p["primitives"])) if (near, k) not in used]
    if not cands:
        return None
    arcs = [uc.arc_points(tree[near], v, w, p["delta_s"], p["resolution_m"])
            for v, w in (p["primitives"][k] for k in cands)]
    ok = uc.free_points(np.concatenate(arcs)[:, :2])
    ends, free, at = [], [], 0
    for a in arcs:
        free.append(bool(np.all(ok[at:at + len(a)])))
        ends.append(a[-1])
        at += len(a)
    d = spaces.se2_dist(np.array(ends), q_rand, p["w_m_rad"])
    order = [i for i in np.argsort(d, kind="stable") if free[i]]
    for j, k in enumerate(cands):
        if not free[j]:
            used.add((near, k))  # an arc that collides never becomes free
    if not order:
        return None
    i = int(order[0])
    return cands[i], ends[i], len(ok)


def plan(uc, p, seed, progress=None):
    """Plans from p["start"] toward p["goal"] ([x, y, theta]): result dict."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    goal = np.asarray(p["goal"], float)
    nmax = p["max_nodes"]
    tree, parent, prim = np.empty((nmax, 3)), np.full(nmax, -1), np.full(nmax, -1)
    tree[0], n, used, checks = np.asarray(p["start"], float), 1, set(), 0
    b = uc.bounds
    lo, hi = np.array([b[0], b[2], -math.pi]), np.array([b[1], b[3], math.pi])
    best = float(spaces.se2_dist(tree[0], goal, p["w_m_rad"]))
    for it in range(1, p["max_iterations"] + 1):
        q_rand = goal if rng.random() < p["goal_bias"] else lo + (hi - lo) * rng.random(3)
        near = int(np.argmin(spaces.se2_dist(tree[:n], q_rand, p["w_m_rad"])))
        got = _extend(uc, p, tree, near, q_rand, used)
        if progress:
            progress(lambda: f"{n} nodes, {it} iterations, {best:.3f} from the goal")
        if got is None:
            continue
        k, end, c = got
        checks += c
        used.add((near, k))
        end = np.array([end[0], end[1], float(spaces.wrap(end[2]))])
        tree[n], parent[n], prim[n] = end, near, k
        n += 1
        dg = float(spaces.se2_dist(end, goal, p["w_m_rad"]))
        best = min(best, dg)
        if dg <= p["goal_tol"]:
            return _result(p, tree, parent, prim, n, it, checks, time.perf_counter() - t0, dg)
        if n >= nmax:
            break
    raise ToolError(f"goal not reached: {n} nodes after {it} iterations (max_nodes = {nmax}, "
                    f"max_iterations = {p['max_iterations']}), nearest {best:.3f} from the goal "
                    f"(goal_tol = {p['goal_tol']:g}): unreachable, or raise the budgets")


def _result(p, tree, parent, prim, n, iterations, checks, elapsed, goal_dist):
    chain = [n - 1]
    while parent[chain[-1]] >= 0:
        chain.append(int(parent[chain[-1]]))
    chain = chain[::-1]
    prims = [(*p["primitives"][prim[i]], p["delta_s"]) for i in chain[1:]]
    return {"primitives": prims, "nodes_path": tree[chain], "tree": tree[:n],
            "parent": parent[:n], "prim": prim[:n], "nodes": n, "iterations": iterations,
            "checks": checks, "time_s": elapsed, "goal_dist": goal_dist,
            "length": float(sum(abs(v) * d for v, _, d in prims)), "end": tree[n - 1]}
