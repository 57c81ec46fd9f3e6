"""The bare-metal image's Problem 10.11 against the Linux controller on the same wire: its
commands within the libraries' ulps through the law, while the two plants are the same.

    pil_vis_check.py PIL_DIR LINUX_DIR

PIL_DIR is the image's run (ctl.csv, plant.csv), LINUX_DIR bin/controller's run of the same
scenario in lockstep over slcan://tcp with `host_sim serve` (the same CAN FD frames, the same
codec: u rounded to 0.001, the image to 2^-16). Both controllers run the same C on the same
inputs while the two plants' logs are equal row for row; their floats differ only where the
libraries do: newlib's sinf, cosf, atan2f on the image and glibc's on the host, each within 1 ulp
of the exact value, so 2 ulps apart. The bound per row, for the law q'_r = J_L^-1 K e_s
(docs/camera.md; K = I_4) and its output u = q'_r held for 4 periods:
  - J_L = L_s(s, z_d) J_c, J_c = diag(R_z(phi)^T, 1, 1) J_A(q): each entry a sum of terms with at
    most two trigonometric factors (R_z(phi) and J_A's sines and cosines), so it differs by at
    most 4 ulps of the sum of its terms' magnitudes, doubled (8 ulps) for the roundings of the
    operations after them: |dJ_L| <= 8 2^-24 |L_s| |R| |J_A| (elementwise);
  - K e_s = s_d - s: the angle feature through atan2f (2 ulps of |alpha|), s_d from x_d,o through
    sinf, cosf, atan2f (4 ulps of each): |db|_2 <= 2^-23 (2 pi + 4 |s_d|_2);
  - |du|_2 <= |J_L^-1|_2 (|dJ_L|_F |u|_2 + |db|_2) / (1 - |J_L^-1|_2 |dJ_L|_F), plus 1e-8 |u|
    for ctl.csv's %.9g printing (both sides).
J_A (tests/py/clik_oracle.py) at the image's sensed joints, L_s (tests/py/vis_oracle.py, central
differences) at the plant's camera pose. Modes and fault bits EXACT. The plants equal row for
row (EXACT) until a command of the two sides rounds to another 0.001 (the wire's grid): that row
ends the comparison, and it must be such a row (two u within the bound on opposite sides of a
rounding boundary), else it is a failure.
Exit 0, or 1 with one line.
"""
import csv
import math
import sys

import numpy as np

import clik_oracle as co
import vis_oracle as vo

ULP = 2.0 ** -24
N = 4


def rows(path):
    return list(csv.DictReader(open(path)))


def r3(u):  # the codec's 0.001 grid, half away from zero (msgs/can_codec.h)
    return math.copysign(math.floor(abs(u) / 1e-3 + 0.5), u)


def bound(c, p, s_d):
    q = np.array([float(c[f"qm{j}_rad"]) for j in range(1, N + 1)])
    x = np.array([float(p[k]) for k in ("tip_x_m", "tip_y_m", "tip_z_m", "tip_phi_rad")])
    u = np.array([float(c[f"u{j}"]) for j in range(1, N + 1)])
    ls = vo.interaction("segment", x, depth=vo.X_DO[2])
    r = np.eye(4)
    r[:2, :2] = vo.rot_z(x[3])[:2, :2].T
    ja = co.scara_jacobian(q, vo.A)
    jl = ls @ r @ ja
    dj = 8 * ULP * (np.abs(ls) @ np.abs(r) @ np.abs(ja))
    xy, _ = vo.image(vo.camera_frame_of_pose(x))
    alpha = vo.features("segment", xy)[3]
    db = 2 * 2 * ULP * (2 * abs(alpha) + 4 * np.linalg.norm(s_d))
    inv = np.linalg.norm(np.linalg.inv(jl), 2)
    djf = np.linalg.norm(dj)
    return inv * (djf * np.linalg.norm(u) + db) / (1 - inv * djf) + 1e-8 * np.linalg.norm(u)


def main():
    pil_dir, lin_dir = sys.argv[1], sys.argv[2]
    ci, cl = rows(f"{pil_dir}/ctl.csv"), rows(f"{lin_dir}/ctl.csv")
    pi, pl = rows(f"{pil_dir}/plant.csv"), rows(f"{lin_dir}/plant.csv")
    if not len(ci) == len(cl) == len(pi) == len(pl) > 1000:
        print(f"bad rows: {len(ci)}, {len(cl)}, {len(pi)}, {len(pl)}")
        return 1
    s_d = vo.features("segment", vo.image_of_relative(vo.X_DO))
    diverge = next((k for k, (a, b) in enumerate(zip(pi, pl)) if a != b), len(pi))
    worst, at, nd = 0.0, 0, 0
    for k in range(diverge):
        a, b = ci[k], cl[k]
        for col in ["fault"] + [f"mode{j}" for j in range(1, N + 1)]:
            if a[col] != b[col]:
                print(f"bad {col} differs at row {k}: {a[col]} vs {b[col]}")
                return 1
        du = math.sqrt(sum((float(a[f"u{j}"]) - float(b[f"u{j}"])) ** 2 for j in range(1, N + 1)))
        nd += du > 0
        if du > 0:
            share = du / bound(a, pi[k], s_d)
            worst, at = (share, k) if share > worst else (worst, at)
    if worst > 1.0:
        print(f"bad |du| at row {at} is {worst:.2f} of its bound")
        return 1
    note = "the plants equal in every row"
    if diverge < len(pi):
        k = diverge - 1  # the command of that row reached the plant of the next one
        flips = [j for j in range(1, N + 1) if r3(float(ci[k][f"u{j}"])) != r3(float(cl[k][f"u{j}"]))]
        if not flips:
            print(f"bad the plants differ from row {diverge} without a command rounding apart")
            return 1
        note = f"the plants equal up to row {diverge}, where joint {flips[0]}'s u rounds apart"
    print(f"ok commands: {nd} of {diverge} rows differ, at most {worst:.3f} of the ulp bound "
          f"(row {at}); modes and faults exact; {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
