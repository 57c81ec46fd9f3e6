"""Obstacles (segments, circles, polygons) and the clearance of segments from them, vectorized over
many queries with numpy.

A robot body is a set of segments with a radius: a planar arm's links (radius the links'
half-width, 0 for lines) or a unicycle's disc (a segment of zero length, radius the disc's). It
collides with an obstacle when its distance to it is at most the radius: touching is a collision.
Distances: point-segment by projection clipped to the segment; segment-segment 0 when they cross,
else the smallest of the four endpoint-segment distances; segment-polygon 0 when an endpoint is
inside (even-odd rule), else the distance to the nearest edge; segment-circle the distance to the
centre less the radius.
"""
import numpy as np


def point_seg_dist(x, a, b):
    """Distance from points x to segments a-b (arrays (..., 2), broadcast); a zero-length segment
    is its point."""
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.sum((x - a) * ab, axis=-1) / np.where(den > 0.0, den, 1.0)
    t = np.clip(np.where(den > 0.0, t, 0.0), 0.0, 1.0)
    return np.linalg.norm(x - (a + t[..., None] * ab), axis=-1)


def _orient(a, b, c):
    """Twice the signed area of triangle a, b, c (> 0 counter-clockwise)."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - \
        (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def seg_seg_dist(p, q, a, b):
    """Distance between segments p-q and a-b (arrays (..., 2), broadcast)."""
    cross = (_orient(a, b, p) * _orient(a, b, q) < 0.0) & (_orient(p, q, a) * _orient(p, q, b) < 0.0)
    d = np.minimum(np.minimum(point_seg_dist(p, a, b), point_seg_dist(q, a, b)),
                   np.minimum(point_seg_dist(a, p, q), point_seg_dist(b, p, q)))
    return np.where(cross, 0.0, d)


def inside_polygon(x, poly):
    """Points x (n, 2) strictly inside polygon poly (k, 2), even-odd rule: (n,) bool."""
    a = poly[None, :, :]
    b = np.roll(poly, -1, axis=0)[None, :, :]
    px, py = x[:, None, 0], x[:, None, 1]
    straddle = (a[..., 1] > py) != (b[..., 1] > py)
    den = np.where(straddle, b[..., 1] - a[..., 1], 1.0)
    xcross = a[..., 0] + (py - a[..., 1]) * (b[..., 0] - a[..., 0]) / den
    return (np.count_nonzero(straddle & (px < xcross), axis=1) % 2) == 1


def polygon_problem(poly):
    """Why vertices (k, 2) are not a simple polygon, or None: fewer than 3 vertices, zero area,
    or two edges that are not neighbours touching."""
    k = len(poly)
    if k < 3:
        return f"expected at least 3 vertices, got {k}"
    nxt = np.roll(poly, -1, axis=0)
    if abs(0.5 * float(np.sum(poly[:, 0] * nxt[:, 1] - nxt[:, 0] * poly[:, 1]))) <= 1e-12:
        return "expected a polygon of nonzero area"
    for i in range(k):
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue
            if float(seg_seg_dist(poly[i], nxt[i], poly[j], nxt[j])) <= 0.0:
                return f"expected a simple polygon, edges {i + 1} and {j + 1} meet"
    return None


class Obstacles:
    """The workspace's obstacles: a list of (name, kind, data), kind "circle" (data [x, y, r]),
    "segment" ([x1, y1, x2, y2]) or "polygon" (vertices (k, 2))."""

    def __init__(self, items):
        self.items = list(items)
        circ = [(i, d) for i, (_, k, d) in enumerate(self.items) if k == "circle"]
        edges = []
        for i, (_, kind, d) in enumerate(self.items):
            if kind == "segment":
                edges.append((i, np.asarray(d, float)))
            elif kind == "polygon":
                v = np.asarray(d, float)
                edges += [(i, np.r_[v[j], v[(j + 1) % len(v)]]) for j in range(len(v))]
        self.circles = np.array([d for _, d in circ], float).reshape(-1, 3)
        self.circle_owner = np.array([i for i, _ in circ], int)
        self.edges = np.array([e for _, e in edges], float).reshape(-1, 4)
        self.edge_owner = np.array([i for i, _ in edges], int)
        self.polygons = [(i, np.asarray(d, float)) for i, (_, k, d) in enumerate(self.items)
                         if k == "polygon"]

    def _per_owner(self, p, q):
        """(n, number of obstacles) distances of segments p-q (n, 2) to each obstacle."""
        n = len(p)
        out = np.full((n, len(self.items)), np.inf)
        if len(self.circles):
            c = self.circles[None, :, :2]
            d = point_seg_dist(c, p[:, None, :], q[:, None, :]) - self.circles[None, :, 2]
            np.minimum.at(out.T, self.circle_owner, np.maximum(d, 0.0).T)
        if len(self.edges):
            d = seg_seg_dist(p[:, None, :], q[:, None, :], self.edges[None, :, :2],
                             self.edges[None, :, 2:])
            np.minimum.at(out.T, self.edge_owner, d.T)
        for i, poly in self.polygons:
            inside = inside_polygon(p, poly) | inside_polygon(q, poly)
            out[inside, i] = 0.0
        return out

    def clearance(self, p, q):
        """Distance of each segment p[i]-q[i] ((n, 2) arrays) to the nearest obstacle: (n,)
        (inf without obstacles)."""
        p = np.asarray(p, float).reshape(-1, 2)
        q = np.asarray(q, float).reshape(-1, 2)
        out = np.full(len(p), np.inf)
        if len(self.circles):
            d = point_seg_dist(self.circles[None, :, :2], p[:, None, :], q[:, None, :])
            out = np.minimum(out, np.maximum(d - self.circles[None, :, 2], 0.0).min(axis=1))
        if len(self.edges):
            d = seg_seg_dist(p[:, None, :], q[:, None, :], self.edges[None, :, :2],
                             self.edges[None, :, 2:])
            out = np.minimum(out, d.min(axis=1))
        for _, poly in self.polygons:
            out[inside_polygon(p, poly) | inside_polygon(q, poly)] = 0.0
        return out

    def nearest_name(self, p, q):
        """The name of the obstacle nearest to the segments p-q (arrays (n, 2)) taken together."""
        d = self._per_owner(np.asarray(p, float).reshape(-1, 2),
                            np.asarray(q, float).reshape(-1, 2)).min(axis=0)
        return self.items[int(np.argmin(d))][0]
