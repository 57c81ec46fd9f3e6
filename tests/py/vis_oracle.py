"""The visual-servoing tests' own model of Chapter 10, in double precision with numpy, written
from the textbook's formulas and not from firmware/core/vis.c, firmware/app/ctl_vis.c or
host_sim/camera.c:
  - the camera frame is the SCARA's end-effector frame, from the DH product of clik_oracle
    (z_c = z_0 pointing down, x_c at phi); an object point P (object frame at o_b, yaw phi_o)
    seen from the camera: p_c = R_c^T (o_b + R_o P - o_c) with the full 3 x 3 rotations of the
    DH frames (the C code uses the planar closed form);
  - features: the two points' normalized coordinates, or the segment's midpoint, length and
    angle (book eq. 10.28), from the points;
  - interaction matrices by CENTRAL DIFFERENCES of the projection along each of the camera's
    four velocity directions (the C code writes the matrices in closed form), step 1e-6 (double:
    the rounding error is about 1e-16 / 1e-6 = 1e-10 of the entries);
  - the resolved-velocity laws of 10.9 and 10.11 as the manual's discrete-time controller: every
    4 ms a camera velocity v, held, applied to the camera POSE (x_c' = [R_z(phi) v_xyz; w_z],
    integrated exactly over the period for a held v, as the textbook's kinematic camera), where
    the bench commands joint velocities that the SCARA integrates; the two differ by the change
    of J_A over the period, a second-order effect (the tests' bounds say how much).
The scene is written here once more (docs/camera.md "Chapter 10 scenarios"), so that a change of
one side only fails the comparison.
"""
import math

import numpy as np

import clik_oracle as co

# ---- docs/camera.md: the chosen scene of the Chapter 10 scenarios
A = (1.0, 1.0)                                   # SCARA a1, a2, m
P_OBJ = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])  # the object's points, object frame, m
OBJ = np.array([1.0, 1.0, 1.0, -7 * math.pi / 12])  # the object frame in the base frame
X_C0 = np.array([1.0, 1.0, 0.5, math.pi / 4])    # manual: the camera's start pose
X_DO = np.array([-0.1, 0.1, 0.6, -math.pi / 3])  # manual: the desired relative pose
S_D_PRINTED = np.array([-0.1250, 0.0945, 0.1667, -1.0472])  # manual: s_d (10.10, 10.11)
T_LAW, T_EST = 0.004, 0.001                      # manual: controller 4 ms, estimator 1 ms


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_frame_of_q(q):
    """(R_c, o_c) of the camera (the end-effector frame) at the joints q, by the DH product."""
    t = co.scara_frames(q, A)[-1]
    return t[:3, :3], t[:3, 3]


def camera_frame_of_pose(x):
    """(R_c, o_c) of a camera pose [x y z phi] (z_c = z_0 down, the SCARA's frames)."""
    r = rot_z(x[3])
    return r, np.array(x[:3], dtype=float)


def points_c(frame, obj=OBJ):
    """The object's points in the camera frame (rows)."""
    r_c, o_c = frame
    r_o = rot_z(obj[3])
    return np.array([r_c.T @ (obj[:3] + r_o @ p - o_c) for p in P_OBJ])


def image(frame, obj=OBJ):
    """[X1 Y1 X2 Y2] and the depths."""
    pc = points_c(frame, obj)
    return np.array([pc[0, 0] / pc[0, 2], pc[0, 1] / pc[0, 2], pc[1, 0] / pc[1, 2],
                     pc[1, 1] / pc[1, 2]]), pc[:, 2]


def features(kind, xy):
    if kind == "points":
        return np.array(xy, dtype=float)
    x1, y1, x2, y2 = xy
    return np.array([(x1 + x2) / 2, (y1 + y2) / 2, math.hypot(x2 - x1, y2 - y1),
                     math.atan2(y2 - y1, x2 - x1)])


def relative_pose(frame, obj=OBJ):
    """x_c,o = [o_x o_y o_z phi]: the object frame's origin in the camera frame and its yaw."""
    r_c, o_c = frame
    o = r_c.T @ (obj[:3] - o_c)
    r = r_c.T @ rot_z(obj[3])
    return np.array([o[0], o[1], o[2], math.atan2(r[1, 0], r[0, 0])])


def image_of_relative(x):
    """The points' image seen at the relative pose x (the object plane parallel to the image)."""
    pc = [np.array(x[:3]) + rot_z(x[3]) @ p for p in P_OBJ]
    return np.array([pc[0][0] / pc[0][2], pc[0][1] / pc[0][2], pc[1][0] / pc[1][2],
                     pc[1][1] / pc[1][2]])


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def move(x, v, t):
    """The camera pose x after t s at its own velocity v = [v_x v_y v_z w_z] (held): exact."""
    x = np.array(x, dtype=float)
    w = v[3]
    if abs(w) < 1e-12:
        d = rot_z(x[3]) @ np.array(v[:3]) * t
    else:  # R(phi + w s) v integrated over s: the planar part turns with the camera
        c0, s0 = math.cos(x[3]), math.sin(x[3])
        c1, s1 = math.cos(x[3] + w * t), math.sin(x[3] + w * t)
        ix = np.array([(s1 - s0) / w, -(c1 - c0) / w])   # int cos, int sin
        d = np.array([ix[0] * v[0] - ix[1] * v[1], ix[1] * v[0] + ix[0] * v[1], v[2] * t])
    return np.r_[x[:3] + d, x[3] + w * t]


def interaction(kind, x, depth=None, obj=OBJ, h=1e-6):
    """ds/dv (4 x 4) at the camera pose x by central differences; depth: pretend both points lie
    at this depth (the approximation L_s(s, z_d)): the point features of a point at (X, Y) seen
    at depth z move as a point at X z, Y z, z does."""
    def feat_at(xc):
        if depth is None:
            xy, _ = image(camera_frame_of_pose(xc), obj)
        else:
            xy0, _ = image(camera_frame_of_pose(x), obj)
            # the points placed at the pretended depth on their rays, then moved with the camera
            frame = camera_frame_of_pose(x)
            r_c, o_c = frame
            pts_b = [o_c + r_c @ np.array([xy0[2 * i] * depth, xy0[2 * i + 1] * depth, depth])
                     for i in range(2)]
            r2, o2 = camera_frame_of_pose(xc)
            pc = [r2.T @ (p - o2) for p in pts_b]
            xy = np.array([pc[0][0] / pc[0][2], pc[0][1] / pc[0][2], pc[1][0] / pc[1][2],
                           pc[1][1] / pc[1][2]])
        return features(kind, xy)
    lm = np.zeros((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        d = feat_at(move(x, e, 1.0)) - feat_at(move(x, -e, 1.0))
        if kind == "segment":
            d[3] = wrap(d[3])
        lm[:, j] = d / (2 * h)
    return lm


def ibvs_rv(kind, t_end, k=1.0, x0=X_C0, z_d=X_DO[2]):
    """Problem 10.11 (kind segment) or its baseline (points): every T_LAW the law
    v = L_s(s, z_d)^-1 K e_s, e_s = s_d - s, held; the camera pose every T_EST. Rows [t, x_c]."""
    s_d = features(kind, image_of_relative(X_DO))
    x = np.array(x0, dtype=float)
    rows, v = [], np.zeros(4)
    n = int(round(t_end / T_EST))
    for i in range(n):
        if i % int(round(T_LAW / T_EST)) == 0:
            xy, _ = image(camera_frame_of_pose(x))
            e = s_d - features(kind, xy)
            if kind == "segment":
                e[3] = wrap(e[3])
            v = np.linalg.solve(interaction(kind, x, depth=z_d), k * e)
        rows.append(np.r_[i * T_EST, x])
        x = move(x, v, T_EST)
    return np.array(rows)


def pbvs_rv(t_end, k=1.0, x0=X_C0):
    """Problem 10.9 with an exact estimate (the estimator converges in ~30 ms, 10.5): every T_LAW
    the camera velocity whose relative-pose rate is K x~ (x~ = x_do - x_c,o), held."""
    x = np.array(x0, dtype=float)
    rows, v = [], np.zeros(4)
    n = int(round(t_end / T_EST))
    for i in range(n):
        if i % int(round(T_LAW / T_EST)) == 0:
            xco = relative_pose(camera_frame_of_pose(x))
            e = X_DO - xco
            e[3] = wrap(e[3])
            g = np.zeros((4, 4))  # d x_c,o / d v by central differences of relative_pose
            for j in range(4):
                d = np.zeros(4)
                d[j] = 1e-6
                dx = (relative_pose(camera_frame_of_pose(move(x, d, 1.0))) -
                      relative_pose(camera_frame_of_pose(move(x, -d, 1.0))))
                dx[3] = wrap(dx[3])
                g[:, j] = dx / 2e-6
            v = np.linalg.solve(g, k * e)  # x~' = -x_c,o' = -G v = -K x~
        rows.append(np.r_[i * T_EST, x])
        x = move(x, v, T_EST)
    return np.array(rows)


def depth_of_pose(x, obj=OBJ):
    """The camera's distance to the object's plane (parallel to the image plane)."""
    return obj[2] - x[2]


def retreat(depths, z_d=X_DO[2]):
    """The largest rise of the camera's distance to the object plane above the larger of its
    start and its goal (a rise the task itself needs is not a retreat); 0 when it never rises
    above them."""
    return max(0.0, float(np.max(depths) - max(depths[0], z_d)))
