"""Problem 12.7: probabilistic roadmap (book Sect. 12.5.1) for a planar manipulator whose first two
joints are prismatic (the base moves in x and y; a fixed base has both ranges [0, 0]) followed by N
revolute joints (book DH convention: joint i's angle is relative to link i-1).

The roadmap starts with q_s and q_g. Each free sample (uniform over the joint ranges) becomes a
node and is joined to its nearest nodes (at most max_neighbours, each within max_dist, in the
torus distance of spaces.Torus) by straight motions in C (wrapping coordinates the short way round)
that are free at every configuration at most `resolution` apart. Sampling stops when q_s and q_g
are in one component (union-find) or the roadmap has max_nodes nodes; the path is the shortest
one in the roadmap (Dijkstra, edge weight = the distance).
"""
import heapq
import time

import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning.spaces import Torus

BATCH = 32  # samples drawn and collision-checked at once


class PlanarArm:
    """Links a (N,) m, the link half-width radius_m, joint ranges lo, hi (N + 2,): [px, py,
    q1 .. qN]. A revolute joint whose range is a whole turn wraps."""

    def __init__(self, a, radius_m, lo, hi, obstacles):
        self.a, self.radius = np.asarray(a, float), radius_m
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        wraps = np.zeros(len(self.lo), bool)
        wraps[2:] = (self.hi[2:] - self.lo[2:]) >= 2.0 * np.pi - 1e-12
        self.space, self.obstacles = Torus(wraps), obstacles

    def points(self, q):
        """The joints' positions, base to tip: (n, N + 1, 2) for configurations q (n, N + 2)."""
        q = np.atleast_2d(q)
        ang = np.cumsum(q[:, 2:], axis=1)
        step = self.a * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        base = q[:, None, :2]
        return np.concatenate([base, base + np.cumsum(step, axis=1)], axis=1)

    def clearance(self, q):
        """The smallest distance of any link of each configuration to the obstacles: (n,)."""
        pts = self.points(q)
        n, m = pts.shape[0], pts.shape[1] - 1
        d = self.obstacles.clearance(pts[:, :-1].reshape(-1, 2), pts[:, 1:].reshape(-1, 2))
        return d.reshape(n, m).min(axis=1)

    def free(self, q):
        return self.clearance(q) > self.radius

    def in_range(self, q):
        q = self.space.canon(q)
        w = self.space.wraps
        return bool(np.all(w | ((q >= self.lo - 1e-12) & (q <= self.hi + 1e-12))))


class _Components:
    """Union-find over the roadmap's nodes."""

    def __init__(self):
        self.up = []

    def add(self):
        self.up.append(len(self.up))

    def find(self, i):
        while self.up[i] != i:
            self.up[i] = self.up[self.up[i]]
            i = self.up[i]
        return i

    def join(self, i, j):
        self.up[self.find(i)] = self.find(j)


def _shortest(adj, src, dst):
    """Dijkstra over adjacency lists adj[i] = [(j, w)]: the node list src -> dst."""
    dist, prev, todo = {src: 0.0}, {}, [(0.0, src)]
    while todo:
        d, i = heapq.heappop(todo)
        if i == dst:
            break
        if d > dist[i]:
            continue
        for j, w in adj[i]:
            if d + w < dist.get(j, np.inf):
                dist[j], prev[j] = d + w, i
                heapq.heappush(todo, (d + w, j))
    path = [dst]
    while path[-1] != src:
        path.append(prev[path[-1]])
    return path[::-1]


class Roadmap:
    """The PRM's state: nodes (max_nodes, dim), adjacency, components, counters."""

    def __init__(self, arm, p):
        self.arm, self.p = arm, p
        self.nodes = np.empty((p["max_nodes"], len(arm.lo)))
        self.n, self.adj, self.cc = 0, [], _Components()
        self.edges = self.checks = 0

    def add(self, q):
        """Adds free configuration q and its edges to the nearest nodes (one batched check)."""
        arm, sp, p = self.arm, self.arm.space, self.p
        i = self.n
        self.nodes[i] = q
        self.n += 1
        self.adj.append([])
        self.cc.add()
        if i == 0:
            return
        d = sp.dist(self.nodes[:i], q)
        near = [j for j in np.argsort(d, kind="stable")[:p["max_neighbours"]]
                if d[j] <= p["max_dist"]]
        if not near:
            return
        motions = [sp.steps(self.nodes[j], q, p["resolution"])[1:-1] for j in near]
        lens = [len(m) for m in motions]
        ok = np.ones(sum(lens), bool)
        if sum(lens):
            ok = arm.free(np.concatenate(motions))
            self.checks += len(ok)
        at = 0
        for j, k in zip(near, lens):
            if np.all(ok[at:at + k]):
                self.adj[i].append((j, float(d[j])))
                self.adj[j].append((i, float(d[j])))
                self.cc.join(i, j)
                self.edges += 1
            at += k

    def connected(self):
        return self.n >= 2 and self.cc.find(0) == self.cc.find(1)


def plan(arm, p, seed, progress=None):
    """Plans from p["start"] to p["goal"] ((N + 2,) arrays): result dict (path, length, stats)."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    rm = Roadmap(arm, p)
    rm.add(arm.space.canon(p["start"]))
    rm.add(arm.space.canon(p["goal"]))
    samples = 0
    while not rm.connected():
        if rm.n >= p["max_nodes"]:
            raise ToolError(f"no path from start to goal in a roadmap of max_nodes = "
                            f"{p['max_nodes']} nodes ({samples} samples, {rm.edges} edges): "
                            f"unreachable, or raise max_nodes / max_dist")
        q = arm.lo + (arm.hi - arm.lo) * rng.random((BATCH, len(arm.lo)))
        samples += BATCH
        ok = arm.free(q)
        rm.checks += BATCH
        for c in q[ok]:
            rm.add(c)
            if rm.connected() or rm.n >= p["max_nodes"]:
                break
        if progress:
            progress(lambda: f"{rm.n} nodes, {rm.edges} edges, {samples} samples")
    idx = _shortest(rm.adj, 0, 1)
    path = [np.asarray(p["start"], float)]
    for a, b in zip(idx[:-1], idx[1:]):
        path.append(path[-1] + arm.space.diff(rm.nodes[a], rm.nodes[b]))
    path = np.array(path)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return {"path": path, "length": length, "nodes": rm.n, "edges": rm.edges,
            "samples": samples, "checks": rm.checks, "time_s": time.perf_counter() - t0,
            "roadmap": rm}
