"""The planner tests' own geometry, written apart from robot_bench.planning.geometry so that a plan
is re-checked by other formulas (pure Python floats, no numpy):
  - segment against circle: the roots of |p + t (q - p) - c|^2 = r^2 in [0, 1], or an end inside;
  - segment against segment: Cramer's rule for p + t (q - p) = a + u (b - a), t, u in [0, 1]
    (parallel: collinear overlap of the projections);
  - point in polygon: the winding number (the planners use the even-odd rule);
  - point to segment: the perpendicular foot when it falls inside, else the nearer end.
The obstacles are read from the workspace file with configparser and float(): the shipped
workspaces write them as plain decimals. refused(): the one check of a bad input, shared by the
planner tests.
"""
import configparser
import math
import re


def refused(plan_cli, tmp_path, name, text, expect, base=None):
    """Runs plan subcommand NAME on a workspace of TEXT (with BASE, a workspace file: its text
    with TEXT appended, or edited by TEXT when it is a function) and checks the refusal: exit 2,
    one line on stderr matching EXPECT, no traceback, no plan file."""
    if base is not None:
        src = open(base).read()
        text = text(src) if callable(text) else src + text
    ws = tmp_path / "ws.ini"
    ws.write_text(text)
    out = tmp_path / "x.plan"
    r = plan_cli(name, ws, "--out", out, "--no-plot", "--quiet")
    assert r.returncode == 2, r.stdout + r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert re.search(expect, r.stderr), r.stderr
    assert not out.exists()


def read_obstacles(path):
    """[(name, kind, values)] of the file's [obstacle.NAME] sections; polygons as [(x, y)]."""
    cp = configparser.ConfigParser(inline_comment_prefixes=(";",), interpolation=None)
    cp.read(path)
    out = []
    for sec in cp.sections():
        if not sec.startswith("obstacle."):
            continue
        s = cp[sec]
        if s["kind"] == "circle":
            out.append((sec, "circle", (float(s["x_m"]), float(s["y_m"]), float(s["r_m"]))))
        elif s["kind"] == "segment":
            out.append((sec, "segment", tuple(float(s[k]) for k in ("x1_m", "y1_m", "x2_m",
                                                                     "y2_m"))))
        else:
            n = sum(1 for k in s if k.startswith("x"))
            out.append((sec, "polygon", [(float(s[f"x{i}_m"]), float(s[f"y{i}_m"]))
                                         for i in range(1, n + 1)]))
    return out


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def seg_hits_circle(p, q, c, r):
    dx, dy = q[0] - p[0], q[1] - p[1]
    fx, fy = p[0] - c[0], p[1] - c[1]
    if fx * fx + fy * fy <= r * r or (q[0] - c[0]) ** 2 + (q[1] - c[1]) ** 2 <= r * r:
        return True
    a, b, cc = dx * dx + dy * dy, 2.0 * (fx * dx + fy * dy), fx * fx + fy * fy - r * r
    disc = b * b - 4.0 * a * cc
    if a == 0.0 or disc < 0.0:
        return False
    root = math.sqrt(disc)
    return any(0.0 <= t <= 1.0 for t in ((-b - root) / (2 * a), (-b + root) / (2 * a)))


def seg_hits_seg(p, q, a, b):
    r = (q[0] - p[0], q[1] - p[1])
    s = (b[0] - a[0], b[1] - a[1])
    den = _cross(*r, *s)
    ap = (a[0] - p[0], a[1] - p[1])
    if den == 0.0:
        if _cross(*ap, *r) != 0.0:
            return False  # parallel, apart
        rr = r[0] * r[0] + r[1] * r[1]
        if rr == 0.0:
            return point_seg_dist(p, a, b) == 0.0
        t0 = (ap[0] * r[0] + ap[1] * r[1]) / rr
        t1 = t0 + (s[0] * r[0] + s[1] * r[1]) / rr
        return max(t0, t1) >= 0.0 and min(t0, t1) <= 1.0
    t = _cross(*ap, *s) / den
    u = _cross(*ap, *r) / den
    return 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0


def winding(x, poly):
    """The winding number of polygon POLY around point x (0: outside)."""
    w = 0
    for (ax, ay), (bx, by) in zip(poly, poly[1:] + poly[:1]):
        side = _cross(bx - ax, by - ay, x[0] - ax, x[1] - ay)
        if ay <= x[1] < by and side > 0:
            w += 1
        elif by <= x[1] < ay and side < 0:
            w -= 1
    return w


def point_seg_dist(x, a, b):
    ex, ey = b[0] - a[0], b[1] - a[1]
    L2 = ex * ex + ey * ey
    dot = (x[0] - a[0]) * ex + (x[1] - a[1]) * ey
    if L2 > 0.0 and 0.0 <= dot <= L2:
        return abs(_cross(ex, ey, x[0] - a[0], x[1] - a[1])) / math.sqrt(L2)
    return min(math.dist(x, a), math.dist(x, b))


def segment_collides(p, q, obstacles):
    """The name of an obstacle that segment p-q touches, or None."""
    for name, kind, d in obstacles:
        if kind == "circle" and seg_hits_circle(p, q, d[:2], d[2]):
            return name
        if kind == "segment" and seg_hits_seg(p, q, d[:2], d[2:]):
            return name
        if kind == "polygon" and (winding(p, d) or winding(q, d) or any(
                seg_hits_seg(p, q, a, b) for a, b in zip(d, d[1:] + d[:1]))):
            return name
    return None


def disc_collides(x, radius, obstacles):
    """The name of an obstacle within RADIUS of point x, or None."""
    for name, kind, d in obstacles:
        if kind == "circle" and math.dist(x, d[:2]) <= d[2] + radius:
            return name
        if kind == "segment" and point_seg_dist(x, d[:2], d[2:]) <= radius:
            return name
        if kind == "polygon" and (winding(x, d) or any(
                point_seg_dist(x, a, b) <= radius for a, b in zip(d, d[1:] + d[:1]))):
            return name
    return None


def angle_diff(a, b):
    """|a - b| on the circle, in [0, pi]."""
    d = math.fmod(abs(a - b), 2.0 * math.pi)
    return min(d, 2.0 * math.pi - d)
