"""The Chapter 10 scenarios (scenarios/p10_*.ini) on the bench, run by bin/harness, against the
tests' own model (vis_oracle.py: DH frames, projection, features and interaction matrices by
central differences, the resolved-velocity laws on a kinematic camera), which shares no code with
host_sim or the firmware.

Bounds and why:
  - the files: the manual's numbers exactly; the start pose from the oracle's direct kinematics
    within 1e-12 (double rounding); s_d = s(x_d,o) within 5e-5 of the printed four decimals.
  - 10.4 / 10.5 (the estimator against a held camera): after 30 periods the feature error is in
    [1e-3, 1e-2] of its start, the manual's "about 30 iterations": Euler on e' = -K_s e gives
    (1 - 0.16)^30 = 5.4e-3 to first order; the final estimate equals the oracle's true relative
    pose within 1e-5 (float: ~10 ulps of the pose's O(1) numbers after 200 steps).
  - 10.9 / 10.11 / 10.11's baseline (resolved velocity, kinematic arm): the true camera pose
    follows the oracle's discrete-time law on a kinematic camera within 1e-3 m and 1e-3 rad over
    the whole run. The two differ only in what is held over a law period: the bench holds joint
    velocities, the oracle the camera's own velocity, so their paths part by the change of J_A
    over 4 ms, second order in the period: (T |q'|)^2 a / 2 ~ (0.004 * 1.7)^2 * 1 m / 2 = 2.3e-5
    m per law step, which the loop's unit rate pulls back within ~1 s (250 steps): below 6e-3 m
    summed, measured 1.4e-4. 10.9's estimate starts at x_d,o, so for the estimator's first
    ~1/K_s + T_law the law acts on a wrong pose: the bound there adds K |x~(0)| (1/K_s + T_law)
    per component, twice over (measured: 0.0101 rad of the bound's 0.032).
  - every servo (10.8-10.11 and both baselines): the true relative pose ends within 2e-3 (m, rad)
    of x_d,o and, image-based, the features within 2e-3 of s_d: the 16-bit encoders read 1e-4 rad
    a count (31 um on joint 3), so 2e-3 is 20 counts; a wrong or unconverged law is off by 1e-1.
  - camera retreat (the largest rise of the camera's distance to the object plane above the
    larger of its start and z_d): 10.11 at most 1e-3 m (the oracle's ideal law: none, -3e-5;
    the bound is the path bound above); its point-feature baseline shows one (the oracle's 0.170
    m, the bench within 1e-3 of it); 10.10 at most half of its baseline's (the manual's
    "mitigated"; measured 0.16 m against 0.84 m).
  - multi-rate: every law's command is held exactly (bit for bit) over the three periods after
    each law step (law_ticks = 4) and changes at the law steps; the position-based estimate moves
    every period (the estimator at 1 ms).
  - faults: a point behind the camera or outside the image latches APP_FAULT_IMAGE (0x80) in the
    period whose image shows it, the command is zero from that period on, and the arm stands still
    from the next period (the kinematic plant integrates zero; the dynamic SCARA's holding
    brakes, asked for by the fault, hold joint 3 against gravity): its logged pose does not
    change at all afterwards (from the start, for a point behind: within the log's 9 digits).
"""
import csv
import os
import subprocess

import numpy as np
import pytest

import clik_oracle as co
import vis_oracle as vo
from conftest import BUILD, TOP, skip_or_fail
from scenario_ini import SCEN, load, value

HARNESS = os.path.join(TOP, BUILD, "bin", "harness")
SERVOS = ["p10_8", "p10_9", "p10_10", "p10_10_points", "p10_11", "p10_11_points"]
APP_FAULT_IMAGE = 0x80


def f(section, key):
    return value(section[key])


def run(tmp_path, name, *sets, expect_rc=0):
    if not os.path.exists(HARNESS):
        skip_or_fail(f"{HARNESS} not built (make all)")
    log = str(tmp_path / (name + ".csv"))
    args = [HARNESS, "--scenario", os.path.join(SCEN, name + ".ini"), "--log", log, "--quiet"]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == expect_rc, r.stdout + r.stderr
    with open(log) as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def poses(d):
    return np.c_[d["tip_x_m"], d["tip_y_m"], d["tip_z_m"], d["tip_phi_rad"]]


def rel(x):
    return vo.relative_pose(vo.camera_frame_of_pose(x))


@pytest.mark.parametrize("name", ["p10_4", "p10_5"] + SERVOS)
def test_files_carry_the_manual_and_the_scene(name):
    c = load(name)
    v = c["controller.vis"]
    cam = c["camera"]
    assert [f(cam, k) for k in ("obj_x_m", "obj_y_m", "obj_z_m", "obj_phi_rad")] == \
        pytest.approx(list(vo.OBJ), abs=1e-15)
    assert (f(cam, "p2_x_m"), f(v, "p2_x_m")) == (0.1, 0.1)
    assert [f(v, f"x_do_{i}") for i in (1, 2, 3, 4)] == pytest.approx(list(vo.X_DO), abs=1e-15)
    a = (f(c["arm2"] if "arm2" in c else c["scara"], "a1_m"),
         f(c["arm2"] if "arm2" in c else c["scara"], "a2_m"))
    assert a == vo.A and (f(v, "a1_m"), f(v, "a2_m")) == vo.A
    q0 = np.array([f(c["initial"], f"q{j}_rad") for j in (1, 2, 3, 4)])
    x0 = co.scara_x(q0, vo.A)
    if name in ("p10_4", "p10_5"):   # the camera held where the object is seen at x_d,o
        assert rel(x0) == pytest.approx(list(vo.X_DO), abs=1e-12)
        assert [f(v, f"ks{i}") for i in (1, 2, 3, 4)] == [160.0] * 4
        assert [f(v, f"x_est0_{i}") for i in (1, 2, 3, 4)] == [0.0, 0.0, 0.5, 0.0]
        return
    assert x0 == pytest.approx(list(vo.X_C0), abs=1e-12)
    assert int(c["controller"]["law_ticks"]) == 4
    kind = c["controller"]["kind"].strip()
    gains = {"vis_pbvs_pd": ("kp", [500, 500, 10, 10], "kd", [500, 500, 10, 10]),
             "vis_ibvs_pd": ("kp", [300, 300, 150, 50], "kd", [330, 330, 165, 40])}
    if kind in gains and name != "p10_10_points":
        kp, kpv, kd, kdv = gains[kind]
        assert [f(v, f"{kp}{i}") for i in (1, 2, 3, 4)] == kpv
        assert [f(v, f"{kd}{i}") for i in (1, 2, 3, 4)] == kdv
    if kind.endswith("_rv"):
        assert [f(v, f"k{i}") for i in (1, 2, 3, 4)] == [1.0] * 4
    if kind.startswith("vis_pbvs"):
        assert [f(v, f"ks{i}") for i in (1, 2, 3, 4)] == [160.0] * 4
        assert [f(v, f"x_est0_{i}") for i in (1, 2, 3, 4)] == pytest.approx(list(vo.X_DO))


def test_desired_features_are_the_printed_ones():
    s_d = vo.features("segment", vo.image_of_relative(vo.X_DO))
    assert s_d == pytest.approx(list(vo.S_D_PRINTED), abs=5e-5)


@pytest.mark.parametrize("name", ["p10_4", "p10_5"])
def test_estimator_on_the_bench(tmp_path, name):
    d = run(tmp_path, name)
    e = np.c_[d["e_c1"], d["e_c2"], d["e_c3"], d["e_c4"]]   # the estimator's feature error
    ratio = np.linalg.norm(e[30]) / np.linalg.norm(e[0])
    assert 1e-3 <= ratio <= 1e-2, ratio
    truth = rel(poses(d)[-1])
    est = np.array([d[f"x_c{i}"][-1] for i in (1, 2, 3, 4)])
    assert np.abs(est - truth).max() <= 1e-5, (est, truth)
    assert np.abs(poses(d) - poses(d)[0]).max() == 0.0   # the arm held still


@pytest.mark.parametrize("name", SERVOS)
def test_servo_reaches_the_goal(tmp_path, name):
    d = run(tmp_path, name)
    c = load(name)
    x_end = rel(poses(d)[-1])
    err = x_end - vo.X_DO
    err[3] = vo.wrap(err[3])
    assert np.abs(err).max() <= 2e-3, (name, err)
    if "ibvs" in c["controller"]["kind"]:
        kind = c["controller.vis"]["features"].split(";")[0].strip()
        s_d = vo.features(kind, vo.image_of_relative(vo.X_DO))
        s = np.array([d[f"x_c{i}"][-1] for i in (1, 2, 3, 4)])
        assert np.abs(s - s_d).max() <= 2e-3, (s, s_d)
    assert d["fault"].max() == 0


@pytest.mark.parametrize("name,kind", [("p10_9", None), ("p10_11", "segment"),
                                       ("p10_11_points", "points")])
def test_resolved_velocity_follows_the_oracle(tmp_path, name, kind):
    d = run(tmp_path, name)
    t_end = len(d["t_s"]) * vo.T_EST
    ref = vo.pbvs_rv(t_end) if kind is None else vo.ibvs_rv(kind, t_end)
    x = poses(d)
    n = min(len(ref), len(x))
    diff = np.abs(ref[:n, 1:] - x[:n])
    bound = np.full(4, 1e-3)
    if kind is None:   # the estimate's start transient: K |x~(0)| (1/K_s + T_law), twice
        e0 = np.abs(vo.X_DO - rel(vo.X_C0))
        e0[3] = abs(vo.wrap(vo.X_DO[3] - rel(vo.X_C0)[3]))
        bound += 2 * 1.0 * e0 * (1 / 160 + vo.T_LAW)
    assert (diff.max(axis=0) <= bound).all(), (diff.max(axis=0), bound)
    r_b = vo.retreat(vo.depth_of_pose(x.T))
    r_o = vo.retreat(vo.depth_of_pose(ref[:, 1:].T))
    assert abs(r_b - r_o) <= 1e-3, (r_b, r_o)


def test_camera_retreat(tmp_path):
    r = {n: vo.retreat(vo.depth_of_pose(poses(run(tmp_path, n)).T))
         for n in ("p10_10", "p10_10_points", "p10_11", "p10_11_points")}
    assert r["p10_11"] <= 1e-3, r           # 10.11: "absence of camera retreat"
    assert r["p10_11_points"] >= 0.1, r     # its baseline retreats (the oracle: 0.170 m)
    assert r["p10_10"] <= 0.5 * r["p10_10_points"], r   # 10.10: "mitigated"
    print("retreat (m):", {k: round(v, 4) for k, v in r.items()})


@pytest.mark.parametrize("name", ["p10_10", "p10_11", "p10_9"])
def test_law_every_4_ms_estimator_every_1_ms(tmp_path, name):
    d = run(tmp_path, name, "sim.duration_s=1")
    u = np.c_[d["u1"], d["u2"], d["u3"], d["u4"]]
    k = np.arange(len(u))
    held = np.nonzero((k % 4 != 0) & (k > 0))[0]
    assert (u[held] == u[held - 1]).all(), "a command changed between law steps"
    steps = np.nonzero((k % 4 == 0) & (k > 0))[0]
    changed = (u[steps] != u[steps - 1]).any(axis=1)
    assert changed.mean() >= 0.9, changed.mean()   # the law acts at its steps
    if name == "p10_9":   # the estimate moves every period in the first 0.1 s (its transient)
        x = np.c_[d["x_c1"], d["x_c2"], d["x_c3"], d["x_c4"]][:100]
        moved = (x[1:] != x[:-1]).any(axis=1)
        assert moved.all(), np.nonzero(~moved)


def first_outside(d, f_px, w, h):
    """The first period whose true image has a point outside w x h pixels (principal point at
    the centre), by the oracle's projection of the plant's true pose."""
    for i, x in enumerate(poses(d)):
        xy, _ = vo.image(vo.camera_frame_of_pose(x))
        u = w / 2 + f_px * xy[0::2]
        v = h / 2 + f_px * xy[1::2]
        if (u < 0).any() or (u >= w).any() or (v < 0).any() or (v >= h).any():
            return i
    return None


@pytest.mark.parametrize("name", ["p10_11_points", "p10_10"])
def test_point_leaving_the_image_stops_the_arm(tmp_path, name):
    # the clean run's path, then a camera whose image the path leaves: 500 px focal length, an
    # image whose height holds the start but not the path (the points' |Y| grow from 0.10 to
    # about 0.15 in the first 3 s of both runs: the height is set half way)
    clean = run(tmp_path, name, "sim.duration_s=3")
    f_px, w = 500.0, 2000
    ys = []
    for x in poses(clean):
        xy, _ = vo.image(vo.camera_frame_of_pose(x))
        ys.append(np.abs(xy[1::2]).max())
    h = int(2 * f_px * (ys[0] + 0.5 * (max(ys) - ys[0])))   # half way to the largest |Y|
    sets = ["sim.duration_s=3", f"camera.f_px={f_px}", f"camera.width_px={w}",
            f"camera.height_px={h}", f"camera.u0_px={w / 2}", f"camera.v0_px={h / 2}"]
    d = run(tmp_path, name, *sets, expect_rc=1)
    k = first_outside(clean, f_px, w, h)
    assert k is not None and k > 10, k
    fault = d["fault"].astype(int)
    first = int(np.argmax(fault != 0))
    assert fault[first] & APP_FAULT_IMAGE and first == k, (first, k, fault[first])
    assert (np.c_[d["u1"], d["u2"], d["u3"], d["u4"]][first:] == 0).all()
    x = poses(d)
    assert np.abs(x[first + 1:] - x[first + 1]).max() <= 1e-12


def test_point_behind_the_camera_stops_at_once(tmp_path):
    # the object 0.2 m above the camera's start: both points behind it from the first image
    d = run(tmp_path, "p10_11", "sim.duration_s=0.1", "camera.obj_z_m=0.3", expect_rc=1)
    assert (d["fault"].astype(int) & APP_FAULT_IMAGE).all()
    assert (np.c_[d["u1"], d["u2"], d["u3"], d["u4"]] == 0).all()
    assert np.abs(poses(d) - vo.X_C0).max() <= 1e-8   # the log's 9 digits
