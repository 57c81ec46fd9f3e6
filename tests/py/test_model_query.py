"""`host_sim model arm2` against an independent numpy model, and the CLI's error contract.

The numpy model is built from the body Jacobians of book eq. (7.32), not from the b_ij formulas:
B = sum_bodies m J_P^T J_P + I J_O^T J_O over link 1, link 2, the motor-2 mass at the elbow and
the two rotors (angular velocities k_r1 qd1 and qd1 + k_r2 qd2), g = -sum m J_P^T g0 with
g0 = [0, -g], and C(q, qd) qd = Bdot qd - 1/2 d/dq (qd^T B qd) by central differences.
Payload, friction and motor electrics are excluded, as the command's contract says.
"""
import os
import pathlib
import subprocess

import numpy as np

TOP = pathlib.Path(__file__).resolve().parents[2]
BIN = TOP / os.environ.get("BUILD_DIR", "build") / "bin" / "host_sim"
SCEN = TOP / "scenarios" / "plant" / "p8_11.ini"

# p8_11.ini's [arm2] values (book data of docs/book-data.md "Ch. 7")
A1 = A2 = 1.0
L1 = L2 = 0.5
ML1 = ML2 = 50.0
IL1 = IL2 = 10.0
KR1 = KR2 = 100.0
MM2 = 5.0
IM1 = IM2 = 0.01
G = 9.81


def bodies(q):
    """(mass, J_P 2x2, inertia, J_O 1x2) of every body at q."""
    q1, q2 = q
    s1, c1 = np.sin(q1), np.cos(q1)
    s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
    jl1 = np.array([[-L1 * s1, 0.0], [L1 * c1, 0.0]])
    jl2 = np.array([[-A1 * s1 - L2 * s12, -L2 * s12], [A1 * c1 + L2 * c12, L2 * c12]])
    jm2 = np.array([[-A1 * s1, 0.0], [A1 * c1, 0.0]])
    zero = np.zeros((2, 2))
    return [
        (ML1, jl1, IL1, np.array([1.0, 0.0])),
        (ML2, jl2, IL2, np.array([1.0, 1.0])),
        (0.0, zero, IM1, np.array([KR1, 0.0])),  # rotor 1 on the base (its mass does not move)
        (MM2, jm2, IM2, np.array([1.0, KR2])),   # rotor 2 at the elbow, carried by link 1
    ]


def inertia(q):
    b = np.zeros((2, 2))
    for m, jp, i, jo in bodies(q):
        b += m * jp.T @ jp + i * np.outer(jo, jo)
    return b


def gravity(q):
    g0 = np.array([0.0, -G])
    return -sum(m * jp.T @ g0 for m, jp, _, _ in bodies(q))


def coriolis_qd(q, qd, h=1e-6):
    bdot = (inertia(q + h * qd) - inertia(q - h * qd)) / (2 * h)
    dke = np.array([(qd @ inertia(q + h * e) @ qd - qd @ inertia(q - h * e) @ qd) / (2 * h)
                    for e in np.eye(2)])
    return bdot @ qd - 0.5 * dke


def test_model_arm2_matches_numpy():
    rng = np.random.default_rng(7)
    rows = np.column_stack([rng.uniform(-3.2, 3.2, (200, 2)), rng.uniform(-3, 3, (200, 2)),
                            rng.uniform(-2000, 2000, (200, 2))])
    inp = "\n".join(" ".join(repr(float(v)) for v in r) for r in rows) + "\n"
    out = subprocess.run([str(BIN), "model", "arm2", "--scenario", str(SCEN)], input=inp,
                         capture_output=True, text=True, check=True).stdout
    got = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert got.shape == (200, 7)
    for r, g in zip(rows, got):
        q, qd, tau = r[0:2], r[2:4], r[4:6]
        b = inertia(q)
        gv = gravity(q)
        ddq = np.linalg.solve(b, tau - coriolis_qd(q, qd) - gv)
        # B and g: closed-form on both sides, only double rounding: 1e-12 relative to b11 / the
        # gravity scale (sum of the first moments times g ~ 1e3 N m)
        assert np.allclose(g[2:5], [b[0, 0], b[0, 1], b[1, 1]], rtol=0, atol=1e-12 * b[0, 0])
        assert np.allclose(g[5:7], gv, rtol=0, atol=1e-12 * 1e3)
        # ddq: the numpy C qd comes from central differences with h = 1e-6 (error ~ 1e-10 of
        # |B| |qd|^2 ~ 1e3, plus rounding 1e-16 |B| / h ~ 3e-8); divided by B (lambda_min > 20)
        # this is below 1e-8 rad/s^2, bound 1e-6 rad/s^2 (a wrong Coriolis sign gives ~ 1).
        assert np.allclose(g[0:2], ddq, rtol=0, atol=1e-6)


def test_bad_scenario_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.ini"
    bad.write_text("[arm2]\na1_m = 1\nk_r1 = zero\n")
    p = subprocess.run([str(BIN), "run", "--scenario", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr == f"host_sim run: {bad}:3: [arm2] k_r1: expected a number > 0, got 'zero' (not a number)\n"
    assert p.stdout == ""


def test_run_writes_csv_header_and_rows(tmp_path):
    log = tmp_path / "out.csv"
    subprocess.run([str(BIN), "run", "--scenario", str(TOP / "scenarios" / "p8_12.ini"),
                    "--log", str(log), "--duration", "0.01"], check=True)
    lines = log.read_text().splitlines()
    assert lines[0].startswith("t_s,q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,tau1_nm,tau2_nm")
    assert len(lines) == 1 + 11  # the initial row plus 10 periods of 1 ms
    t_last = float(lines[-1].split(",")[0])
    assert abs(t_last - 0.01) < 1e-12  # 10 periods of exactly 1e-3 s accumulated in double


# ---- Problem 7.3: the SCARA (host_sim model scara), scenarios/plant/p7_3_scara.ini
SCARA_SCEN = TOP / "scenarios" / "plant" / "p7_3_scara.ini"
ML3, IL4 = 5.0, 0.05  # p7_3_scara.ini's [scara] (chosen: the file says why)


def scara_bodies(q):
    """(mass, J_P 3x4, inertia about the vertical, J_O row 1x4) of every body of the SCARA at q:
    the two links and motors of the planar arm (the bodies above, in a horizontal plane: the
    same Jacobians, a zero z row), and the last link, a point mass on the axis of joint 4 (the
    tip (x, y) and d3 along z_0) turning with theta1 + theta2 + theta4."""
    q1, q2 = q[0], q[1]
    out = []
    for m, jp2, i, jo2 in bodies(q[:2]):
        jp = np.zeros((3, 4))
        jp[:2, :2] = jp2
        jo = np.zeros(4)
        jo[:2] = jo2
        out.append((m, jp, i, jo))
    s1, c1 = np.sin(q1), np.cos(q1)
    s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
    jp3 = np.array([[-A1 * s1 - A2 * s12, -A2 * s12, 0.0, 0.0],
                    [A1 * c1 + A2 * c12, A2 * c12, 0.0, 0.0],
                    [0.0, 0.0, 1.0, 0.0]])
    out.append((ML3, jp3, IL4, np.array([1.0, 1.0, 0.0, 1.0])))
    return out


def scara_inertia(q):
    return sum(m * jp.T @ jp + i * np.outer(jo, jo) for m, jp, i, jo in scara_bodies(q))


def scara_gravity(q):
    g0 = np.array([0.0, 0.0, G])  # z_0 points down (the DH frames' axes): gravity along +z_0
    return -sum(m * jp.T @ g0 for m, jp, _, _ in scara_bodies(q))


def scara_coriolis_qd(q, qd, h=1e-6):
    bdot = (scara_inertia(q + h * qd) - scara_inertia(q - h * qd)) / (2 * h)
    dke = np.array([(qd @ scara_inertia(q + h * e) @ qd - qd @ scara_inertia(q - h * e) @ qd) /
                    (2 * h) for e in np.eye(4)])
    return bdot @ qd - 0.5 * dke


def test_model_scara_matches_numpy():
    rng = np.random.default_rng(11)
    n = 200
    rows = np.column_stack([rng.uniform(-3.2, 3.2, (n, 2)), rng.uniform(0.0, 0.5, (n, 1)),
                            rng.uniform(-3.2, 3.2, (n, 1)), rng.uniform(-3, 3, (n, 4)),
                            rng.uniform(-2000, 2000, (n, 2)), rng.uniform(-200, 200, (n, 1)),
                            rng.uniform(-5, 5, (n, 1))])
    inp = "\n".join(" ".join(repr(float(v)) for v in r) for r in rows) + "\n"
    out = subprocess.run([str(BIN), "model", "scara", "--scenario", str(SCARA_SCEN)], input=inp,
                         capture_output=True, text=True, check=True).stdout
    got = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert got.shape == (n, 12)
    for r, g in zip(rows, got):
        q, qd, tau = r[0:4], r[4:8], r[8:12]
        b = scara_inertia(q)
        gv = scara_gravity(q)
        # B: the manual's b_ij (Solution 7.3) against the body sum, double rounding only
        want_b = [b[0, 0], b[0, 1], b[0, 3], b[1, 1], b[1, 3], b[2, 2], b[3, 3]]
        assert np.allclose(g[4:11], want_b, rtol=0, atol=1e-12 * b[0, 0])
        # the zero pattern the manual states (b13 = b23 = b34 = 0) holds in the body model too
        assert abs(b[0, 2]) + abs(b[1, 2]) + abs(b[2, 3]) == 0.0
        # gravity on joint 3 only: -m_l3 g with z_0 down (the manual prints +m_l3 g: z_0 up)
        assert abs(g[11] - gv[2]) <= 1e-12 * ML3 * G and np.allclose(gv[[0, 1, 3]], 0.0)
        ddq = np.linalg.solve(b, tau - scara_coriolis_qd(q, qd) - gv)
        # as the arm's: central differences of B (error ~ 1e-10 |B| |qd|^2) and rounding
        # 1e-16 |B| / h, divided by B; the smallest eigenvalue is I_l4 (1 / (1/I_l4 + ...)) >=
        # 0.04 kg m^2 here, so the bound is 1e-6 / 0.04 * 20 ~ 5e-4 rad/s^2 where the arm's was
        # 1e-6 (a wrong Coriolis sign or a missing I_l4 coupling gives > 1)
        assert np.allclose(g[0:4], ddq, rtol=0, atol=5e-4), (r, g[0:4], ddq)
