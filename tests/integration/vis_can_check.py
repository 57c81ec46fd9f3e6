"""Problem 10.11 over a CAN link (STATE_V4 / CMD_N4 of msgs/robot_fd.dbc) against the in-process
loop (bin/harness, no codec): the camera's pose in the plant of the CAN run stays within a bound
derived from the codec's two quantizations, and the scenario's own report bounds hold.

    vis_can_check.py REF.csv PLANT.csv [--name NAME]

REF.csv is the harness log (tip_x_m, tip_y_m, tip_z_m, tip_phi_rad: the camera pose, the SCARA's
end effector), PLANT.csv the CAN run's plant log (the same columns). The bound, in the 2-norm of
the pose x = [x y z phi] (m and rad mixed, as the manual's x_c):

  The resolved-velocity law moves the camera at v = L_s(s, z_d)^-1 K e_s (K = I_4, docs/camera.md),
  so to first order a deviation dx between two runs obeys dx' = -G M G^T dx + w, where
  M = L_s(s, z_d)^-1 L_s(s, z) (the law's interaction matrix at the desired depth against the true
  one), G = diag(R_z(phi), 1) (orthogonal) and w the perturbation the codec adds. Then
  |dx(t)| <= (1 - e^-lam t) / lam * |w|, lam the smallest contraction rate of -M along the run
  (its matrix measure, -max lambda_max((M + M^T) / 2)), times (1 + lam 5 ms) for the law's
  4 ms hold and the state's 1 ms age. w has two parts:
  - u: each joint velocity is rounded to 0.001, |du| <= 0.0005 per joint, |du|_2 <= 1e-3; the
    camera moves by J_c du, and for the SCARA of a1 = a2 = 1 m |J_c|_2 <= |J_c|_F <= 3
    (the planar rows' squares sum to |p_xy|^2 + a2^2 <= 4 + 1, the z row 1, the phi row 3);
  - the image: each normalized coordinate within 2^-16 (Q1.15, half an LSB), so the midpoint
    within 2^-16, the length within 2 sqrt 2 2^-16 and the angle within 2 sqrt 2 2^-16 / l; the
    camera's velocity then within |L_s(s, z_d)^-1|_2 K |ds|_2.
  M, L_s and l are computed along REF's poses every 20 ms by the tests' own model of Chapter 10
  (tests/py/vis_oracle.py: the interaction matrices by central differences, not the C code's).
  Plus 1e-8 for the %.9g printing of the two logs.
Also (run_report.py BOUNDS p10_11): the end pose error (the last 0.5 s) within 2e-3 and no camera
retreat above 1e-3 m, checked on PLANT.csv through the oracle's relative pose.
Exit 0, or 1 with one line naming the first failure.
"""
import argparse
import csv
import math
import sys

import numpy as np

import vis_oracle as vo

U_HALF_LSB = 0.0005     # CMD_N4's U: int24 of 0.001
XY_HALF_LSB = 2.0 ** -16  # STATE_V4's X, Y: int16 of 2^-15
JC_NORM = 3.0           # |J_c|_2 of the SCARA with a1 = a2 = 1 m (above)
DELAY_S = 0.005         # the 4 ms hold and the 1 ms old state
PRINT = 1e-8
END_BOUND, RETREAT_BOUND = 2e-3, 1e-3  # tools/robot_bench/run_report.py BOUNDS p10_11


def poses(path):
    rows = list(csv.DictReader(open(path)))
    return (np.array([float(r["t_s"]) for r in rows]),
            np.array([[float(r[k]) for k in ("tip_x_m", "tip_y_m", "tip_z_m", "tip_phi_rad")]
                      for r in rows]))


def rates(x_ref, step=20):
    """lam (the smallest contraction rate of -M) and the largest |w| along the reference."""
    lam, w = math.inf, 0.0
    for x in x_ref[::step]:
        ls_d = vo.interaction("segment", x, depth=vo.X_DO[2])
        m = np.linalg.solve(ls_d, vo.interaction("segment", x))
        lam = min(lam, -max(np.linalg.eigvalsh(-(m + m.T) / 2)))
        xy, _ = vo.image(vo.camera_frame_of_pose(x))
        length = math.hypot(xy[2] - xy[0], xy[3] - xy[1])
        ds = math.sqrt(2 * XY_HALF_LSB ** 2 + (2 * math.sqrt(2) * XY_HALF_LSB) ** 2
                       + (2 * math.sqrt(2) * XY_HALF_LSB / length) ** 2)
        w_img = np.linalg.norm(np.linalg.inv(ls_d), 2) * ds
        w = max(w, JC_NORM * 2 * U_HALF_LSB + w_img)
    return lam, w


def end_and_retreat(t, x):
    """The end pose error (largest over the last 0.5 s) and the retreat, from the plant's poses."""
    rel = np.array([vo.relative_pose(vo.camera_frame_of_pose(p)) for p in x])
    err = rel - vo.X_DO
    err[:, 3] = [vo.wrap(a) for a in err[:, 3]]
    end = max(np.linalg.norm(e) for e, tt in zip(err, t) if tt >= t[-1] - 0.5)
    depths = [vo.depth_of_pose(p) for p in x]
    return end, vo.retreat(depths)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("ref")
    ap.add_argument("plant")
    ap.add_argument("--name", default="p10_11")
    a = ap.parse_args()
    t, x_ref = poses(a.ref)
    t2, x = poses(a.plant)
    if len(t) != len(t2) or len(t) < 1000:
        print(f"{a.name}: {len(t2)} plant rows against {len(t)} of the harness")
        return 1
    lam, w = rates(x_ref)
    if lam <= 0:
        print(f"{a.name}: the law does not contract along the run (rate {lam:.3g}): no bound")
        return 1
    d = np.linalg.norm(x - x_ref, axis=1)
    bound = (1 - np.exp(-lam * t)) / lam * w * (1 + lam * DELAY_S) + PRINT
    k = int(np.argmax(d / bound))
    end, retreat = end_and_retreat(t2, x)
    ok = d[k] <= bound[k] and end <= END_BOUND and retreat <= RETREAT_BOUND
    print(f"{a.name}: camera pose vs harness: max |dx| {d.max():.3g} (largest share of the bound "
          f"{d[k] / bound[k]:.3f} at t = {t[k]:.3f} s: {d[k]:.3g} <= {bound[k]:.3g}; rate "
          f"{lam:.3f} 1/s, |w| <= {w:.3g}); end pose error {end:.3g} (<= {END_BOUND}), retreat "
          f"{retreat:.3g} m (<= {RETREAT_BOUND})" + ("" if ok else "  <-- OUTSIDE"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
