#!/usr/bin/env bash
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386) runs Problem 3.22 against the
# simulator: scenarios/p3_22_inverse.ini (the SCARA, 4 joints, CLIK with the Jacobian inverse) in
# QEMU (-M mps2-an386, -icount shift=0) in lockstep with `host_sim serve`, as `make run-pil`
# runs it, the 4 joints in one CAN FD frame each way as SLCAN 'b' lines (msgs/slcan.h,
# msgs/can_fd_codec.h). The reference is bin/harness (the in-process x86-64 loop, no codec),
# whose controller outputs the Linux controller's over slcan:// equal bit for bit
# (test_slcan_fd_link.sh). The whole run, 4 s = 4000 periods (the motion takes 2 s; the end
# bound is judged over the last 0.5 s at rest).
#
# Bounds and why. With kq = 0 the CLIK's command is its own integrated posture's velocity
# (firmware/app/ctl_clik.c), so nothing the plant returns reaches u: the image and the harness run
# the same C on the same inputs (time), and differ only where the libraries do, newlib's sinf/cosf
# on the image, glibc's on the host (each within 1 ulp of the exact value, so 2 ulps apart). So:
#   - modes, fault bits, the CLIK's status: EXACT, every row;
#   - the task columns x_d, x_c, e_c (m, rad, all below 2 in magnitude): within 16 ulps of 1
#     (16 x 2^-23 = 1.9e-6): a few ulps per direct kinematics, held there by the CLIK's error
#     recursion e' = (1 - K T) e (K T = 0.5 and 0.1: a difference decays, it does not grow);
#   - u (rad/s, m/s): u = J_A^-1 (xdot_d + K e): within ||J_A^-1|| K_max 1.9e-6 = 4.1 x 500 x
#     1.9e-6 = 3.9e-3, with sigma_r(J_A) >= 0.244 along the path (docs/kinematics.md);
#   - q_d (the block's posture q_k, rad or m): within ||J_A^-1|| 1.9e-6 = 7.8e-6;
#   - the plant's joints: the plant integrates the command the wire rounded to 0.001, so the
#     image's plant is the harness's plus d(k) = T sum_{i<k} (round(u_i) - u_i) (the rounding as it
#     happened, from the image's own u column, round half away from zero to 0.001 as the codec)
#     plus the two blocks' posture difference (the row's |q_d image - q_d harness|) plus each
#     block's drift from its plant, 2e-6 rad per joint (tests/loop/test_conf_clik.c): per row and
#     joint |q_pil - q_harness| <= |d(k)| + |dq_d| + 4e-6;
#   - conformance (the manual's "errors vanish with the inverse"): the end error ||x_d - x_true||
#     over the last 0.5 s, as make run's report computes it (robot-bench run-report), within the
#     in-process end bound 1e-5 (test_conf_clik.c's float floor) plus what the wire's rounding
#     moved the plant, ||J_A|| ||d(end)|| with ||J_A|| <= 2.55 (its Frobenius norm: the x-y block
#     of a1 = a2 = 0.5 m, 1.58, and the rows of p_z and phi, ones); and make run-pil's own bound,
#     1e-3 (robot-bench run-report), with report.md saying pass;
#   - the wire: one line each way per period, EXACT: the image read 7 set-up characters ("C\rS8\r
#     O\r") + 4000 state lines of 5 + 2 x 48 + 1 = 102 characters, and wrote 3 answers ('\r')
#     + 4000 command lines of 5 + 2 x 24 + 1 = 54; every state fresh, nothing rejected, no line
#     malformed.
# Printed: the largest differences, the end error, the cycle_step cost and the stack peak.
# Skips (one line, exit 77: pil_lib.sh) only when qemu-system-arm is missing.
source "$(dirname "$0")/pil_lib.sh"

pil_run_whole p3_22_inverse
res=$(PYTHONPATH=tools "$py" - "$d" "$build" "$wall" <<'PY'
import csv, json, math, sys
import numpy as np
from robot_bench import run_report
from robot_bench.scenario import scenario_info
d, build, wall_ms = sys.argv[1], sys.argv[2], int(sys.argv[3])
T, N, ULP16 = 1e-3, 4, 16 * 2.0 ** -23
rd = lambda f: list(csv.DictReader(open(f"{d}/{f}")))  # noqa: E731
ref, img, plant = rd("ref.csv"), rd("ctl.csv"), rd("plant.csv")
st = json.load(open(f"{d}/pil-stats.json"))
s = st["stats"]
why = []
if not len(ref) == len(img) == len(plant) == 4000:
    print(f"bad rows: image {len(img)}, harness {len(ref)}, plant {len(plant)} (want 4000)"); sys.exit()
exact = ["fault", "clik_status"] + [f"mode{j}" for j in range(1, N + 1)]
for c in exact:
    k = next((k for k, (a, b) in enumerate(zip(ref, img)) if a[c] != b[c]), None)
    if k is not None:
        why.append(f"{c} differs at row {k}: {ref[k][c]} vs {img[k][c]}")
def maxdiff(cols):
    return max(abs(float(a[c]) - float(b[c])) for a, b in zip(ref, img) for c in cols)
task = [f"{x}{i}" for x in ("x_d", "x_c", "e_c") for i in range(1, 5)]
bounds = [("task", task, ULP16), ("u", [f"u{j}" for j in range(1, N + 1)], 4.1 * 500 * ULP16),
          ("q_d", [f"q_d{j}_rad" for j in range(1, N + 1)], 4.1 * ULP16)]
got = {}
for name, cols, b in bounds:
    got[name] = maxdiff(cols)
    if not got[name] <= b:
        why.append(f"max |d {name}| {got[name]:.3g} > {b:.3g}")
def r3(u):  # the codec's 0.001 grid, half away from zero (msgs/can_codec.h)
    return math.copysign(math.floor(abs(u) / 1e-3 + 0.5) * 1e-3, u)
drift = [0.0] * N
worst = 0.0
for k, (a, b, p) in enumerate(zip(ref, img, plant)):
    for j in range(N):
        dq_d = abs(float(a[f"q_d{j + 1}_rad"]) - float(b[f"q_d{j + 1}_rad"]))
        bound = abs(drift[j]) + dq_d + 4e-6
        dq = abs(float(a[f"q{j + 1}_rad"]) - float(p[f"q{j + 1}_rad"]))
        worst = max(worst, dq / bound)
    for j in range(N):
        u = float(b[f"u{j + 1}"])
        drift[j] += T * (r3(u) - u)
if worst > 1.0:
    why.append(f"plant joints: {worst:.2f} of the bound |d(k)| + |dq_d| + 4e-6")
info = scenario_info("scenarios/p3_22_inverse.ini", f"{build}/bin/host_sim")
m = run_report.measures(run_report.tracking(d), info)
end = m.get("end_task_e", math.inf)
d_end = float(np.linalg.norm(drift))
end_bound = 1e-5 + 2.55 * d_end
if not (end <= end_bound and end <= 1e-3):
    why.append(f"end error {end:.3g} > min(1e-5 + 2.55 ||d|| = {end_bound:.3g}, 1e-3)")
if "**Result: pass.**" not in open(f"{d}/report.md").read():
    why.append("report.md does not say pass")
wire = {"uart_rx_bytes": 7 + 4000 * 102, "uart_tx_bytes": 3 + 4000 * 54, "cycles": 4000,
        "fresh": 4000, "slcan_fd_frames": 4000, "slcan_frames": 0, "e2e_rejected": 0,
        "wrong_joints": 0, "not_ours": 0, "watchdog_events": 0, "resends": 0, "status": 0,
        **{f"slcan_{c}": 0 for c in ("too_long", "bad_char", "bad_hex", "bad_len", "unknown",
                                     "ext_or_rtr")}}
why += [f"{k} {s.get(k)} != {v}" for k, v in wire.items() if s.get(k) != v]
print(("bad " + "; ".join(why)) if why else
      f"ok max |d task| {got['task']:.2g} (<= {ULP16:.2g}), |du| {got['u']:.2g} (<= "
      f"{4.1 * 500 * ULP16:.2g}), |dq_d| {got['q_d']:.2g}; plant joints at most {worst:.2f} of "
      f"their bound; end error {end:.3g} (<= {end_bound:.3g}, codec drift ||d|| {d_end:.2g}; "
      f"make run-pil bound 1e-3: pass); wire {wire['uart_rx_bytes']} + {wire['uart_tx_bytes']} "
      f"bytes, 156 a period; cycle_step {st['clocks_mean'] * 40:.0f} instructions, stack peak "
      f"{s['stack_peak']} B; 4000 periods in {wall_ms / 1000:.1f} s wall")
PY
)
case $res in ok*) ok "$s on the image: ${res#ok }";; *) bad "$s on the image: ${res#bad }";; esac
pil_summary
