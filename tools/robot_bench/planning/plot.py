"""The planners' figures, after the manual's: S11.1 (the parking path, stroboscopic, and the
geometric inputs), S12.3 (the arm, stroboscopic, and the roadmap in C), S12.4 (the unicycle,
stroboscopic, with the tree projected on the plane, and the tree in C), S12.7 (the navigation
function and the path, 1- and 2-adjacency). numpy + matplotlib (Agg)."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after the backend
import numpy as np  # noqa: E402

from robot_bench.planning import spaces  # noqa: E402

PATH_GRAY = "0.55"


def save(draw, path):
    """Calls draw() for a new figure and writes it to PATH (PNG)."""
    fig = draw()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def obstacles(ax, obs):
    for _, kind, d in obs.items:
        if kind == "circle":
            ax.add_patch(plt.Circle((d[0], d[1]), d[2], color="0.25"))
        elif kind == "segment":
            ax.plot([d[0], d[2]], [d[1], d[3]], color="0.25", lw=2.5)
        else:
            ax.add_patch(plt.Polygon(np.asarray(d), closed=True, color="0.25"))


def unicycle(ax, pose, size, color="k"):
    """A triangle pointing along the heading."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    pts = np.array([[size, 0.0], [-0.6 * size, 0.5 * size], [-0.6 * size, -0.5 * size]])
    xy = pts @ np.array([[c, s], [-s, c]]) + [x, y]
    ax.add_patch(plt.Polygon(xy, closed=True, fill=False, color=color, lw=0.8))


def parking(r, qi, qf):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    s = r["s"][::500]
    a1.plot(r["x"](s), r["y"](s), color=PATH_GRAY, lw=2)
    for u in np.linspace(0.0, 1.0, 11):
        th = np.arctan2(r["y"].deriv()(u), r["x"].deriv()(u))
        unicycle(a1, (r["x"](u), r["y"](u), th), 0.08)
    a1.plot(r["poses"][:, 0], r["poses"][:, 1], "k:", lw=0.8, label="primitives played")
    a1.set_aspect("equal")
    a1.set(xlabel="x [m]", ylabel="y [m]", title="q_i = (%.3g, %.3g, %.3g), q_f = (%.3g, %.3g, "
           "%.3g)" % (tuple(qi) + tuple(qf)))
    a1.legend(loc="best", fontsize=8)
    a2.plot(r["s"], r["v_tilde"], label="v~(s) [m]")
    a2.plot(r["s"], r["w_tilde"], label="omega~(s) [rad]")
    a2.set(xlabel="s", title=f"geometric inputs (max |omega~| = {r['w_tilde_max']:.3f})")
    a2.grid(True)
    a2.legend()
    fig.tight_layout()
    return fig


def _torus_edge(ax, a, b, space, **kw):
    """An edge of the 2-D roadmap, split where it wraps."""
    pts = np.array([a + u * space.diff(a, b) for u in np.linspace(0.0, 1.0, 12)])
    w = spaces.wrap(pts)
    jumps = np.where(np.any(np.abs(np.diff(w, axis=0)) > np.pi, axis=1))[0]
    for seg in np.split(w, jumps + 1):
        ax.plot(seg[:, 0], seg[:, 1], **kw)


def prm(arm, r):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 5))
    obstacles(a1, arm.obstacles)
    dense = np.concatenate([arm.space.steps(p, q, 0.15) for p, q in zip(r["path"][:-1],
                                                                         r["path"][1:])])
    for i, pts in enumerate(arm.points(dense)):
        a1.plot(pts[:, 0], pts[:, 1], "-o", ms=2, lw=1,
                color="k" if i in (0, len(dense) - 1) else "0.6")
    reach = float(np.sum(arm.a)) * 1.1
    a1.set(xlim=(-reach, reach), ylim=(-reach, reach), xlabel="x [m]", ylabel="y [m]",
           title="stroboscopic motion")
    a1.set_aspect("equal")
    rm = r["roadmap"]
    ij = [2, 3] if arm.lo.size >= 4 else [0, 1]
    nodes = rm.nodes[:rm.n][:, ij]
    if arm.lo.size == 4 and np.all(arm.hi[:2] == arm.lo[:2]):  # a fixed-base 2R: C-obstacles
        g = np.linspace(-np.pi, np.pi, 181)
        a, b = np.meshgrid(g, g, indexing="ij")
        q = np.stack([np.full(a.size, arm.lo[0]), np.full(a.size, arm.lo[1]), a.ravel(),
                      b.ravel()], axis=1)
        a2.imshow(~arm.free(q).reshape(a.shape).T, origin="lower", cmap="Greys", vmin=0,
                  vmax=2.5, extent=(-np.pi, np.pi, -np.pi, np.pi))
    sub = spaces.Torus(arm.space.wraps[ij])
    for i, nb in enumerate(rm.adj):
        for j, _ in nb:
            if j > i:
                _torus_edge(a2, nodes[i], nodes[j], sub, color="0.8", lw=0.5)
    a2.plot(nodes[:, 0], nodes[:, 1], ".", color="0.4", ms=2)
    path = r["path"][:, ij]
    for p, q in zip(path[:-1], path[1:]):
        _torus_edge(a2, p, q, sub, color=PATH_GRAY, lw=3)
    a2.plot(*spaces.wrap(path[0]), "ko", ms=5)
    a2.plot(*spaces.wrap(path[-1]), "k*", ms=9)
    a2.set(xlim=(-np.pi, np.pi), ylim=(-np.pi, np.pi), xlabel="q1 [rad]", ylabel="q2 [rad]",
           title=f"roadmap: {rm.n} nodes, {rm.edges} edges")
    a2.set_aspect("equal")
    fig.tight_layout()
    return fig


def rrt(uc, r, goal):
    fig = plt.figure(figsize=(11, 5))
    a1 = fig.add_subplot(1, 2, 1)
    a2 = fig.add_subplot(1, 2, 2, projection="3d")
    obstacles(a1, uc.obstacles)
    tree, parent = r["tree"], r["parent"]
    for i in range(1, len(tree)):
        p = tree[parent[i]]
        a1.plot([p[0], tree[i][0]], [p[1], tree[i][1]], color="0.8", lw=0.5)
        a2.plot([p[0], tree[i][0]], [p[1], tree[i][1]], [p[2], tree[i][2]], color="0.8", lw=0.4)
    pose = r["nodes_path"][0]
    for v, w, d in r["primitives"]:
        arc = spaces.arc(pose, v, w, np.linspace(0.0, d, 10))
        a1.plot(arc[:, 0], arc[:, 1], color=PATH_GRAY, lw=2.5)
        unicycle(a1, pose, 0.25)
        pose = arc[-1]
    unicycle(a1, pose, 0.25)
    unicycle(a1, goal, 0.25, color="0.5")
    b = uc.bounds
    a1.set(xlim=(b[0], b[1]), ylim=(b[2], b[3]), xlabel="x [m]", ylabel="y [m]",
           title=f"RRT: {len(tree)} nodes, end {r['goal_dist']:.3f} from q_g")
    a1.set_aspect("equal")
    path = r["nodes_path"]
    a2.plot(path[:, 0], path[:, 1], spaces.wrap(path[:, 2]), color=PATH_GRAY, lw=2.5)
    a2.set(xlabel="x [m]", ylabel="y [m]", zlabel="theta [rad]", zlim=(-np.pi, np.pi))
    fig.tight_layout()
    return fig


def wavefront(free, results, start, goal):
    """RESULTS: {adjacency: wavefront.plan result}."""
    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 5), squeeze=False)
    for ax, (adj, r) in zip(axes[0], sorted(results.items())):
        ni, nj = free.shape
        ax.imshow(~free.T, origin="lower", cmap="Greys", extent=(0.5, ni + 0.5, 0.5, nj + 0.5),
                  vmin=0, vmax=1.6)
        for i in range(ni):
            for j in range(nj):
                if free[i, j] and np.isfinite(r["values"][i, j]):
                    ax.text(i + 1, j + 1, f"{r['values'][i, j]:.2f}", ha="center", va="center",
                            fontsize=7)
        p = np.array(r["path"])
        ax.plot(p[:, 0], p[:, 1], color=PATH_GRAY, lw=3, alpha=0.8)
        ax.set(xticks=range(1, ni + 1), yticks=range(1, nj + 1),
               title=f"{adj}-adjacency: path length {r['length_m']:.3f}")
        ax.plot(*start, "ks", ms=4)
        ax.plot(*goal, "k*", ms=8)
    fig.tight_layout()
    return fig
