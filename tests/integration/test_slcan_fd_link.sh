#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# Three and four joints in lockstep over slcan:// in CAN FD lines ('b', msgs/slcan.h; the frames
# of msgs/robot_fd.dbc), with garbage in the byte stream, against the in-process loop. No VM, no
# CAN interface: `host_sim serve --mode lockstep` and `controller --mode lockstep` connect with
# slcan://tcp:127.0.0.1:PORT to tests/integration/slcan_relay.py, which forwards the bytes both ways
# and inserts its six kinds of garbage at line boundaries (an overlong line, bad hex, a length
# that disagrees with the dlc, bytes above 0x7F, an unknown command, 10,000 random bytes), twice
# each. The reference is bin/harness (tools/harness: no codec in between).
# For Problem 3.22 (scenarios/p3_22_inverse.ini: the SCARA, 4 joints) and Problem 3.21
# (p3_21_obstacle.ini: the three-link arm, 3 joints), both kinematic plants under CLIK with kq = 0:
#   - every program exits 0; the link carried exactly one 'b' line each way per period: the bytes
#     the relay forwarded are, each way, the 7 characters of the adapter set-up ("C\rS8\rO\r")
#     + periods x (5 + 2 len + 1), len the STATE frame's to the controller and the CMD frame's to
#     the plant, those of docs/wire.md (4 joints: 48 and 24 bytes, 3 joints: 32 and 20), EXACT;
#   - the controller's outputs (u, mode, q_d, the CLIK's x_d, x_c, e_c, fault of ctl.csv) are
#     string-identical to the harness's in every row, EXACT: with kq = 0 the CLIK's command is
#     its own integrated joint vector's velocity (firmware/app/ctl_clik.c: u = qdot_k +
#     kq (q_k - q measured)), so nothing the plant returns reaches u;
#   - the plant's joints differ from the harness's only by the codec's rounding of u, integrated:
#     the FD frame carries u as int24 of 0.001 (rad/s, m/s for the prismatic joint), so the
#     kinematic plant integrates an input within 0.0005 of the harness's over each period T, and
#     since u does not depend on the plant (above), nothing corrects or amplifies it: after k
#     periods |q_slcan - q_harness| <= k T 0.0005 (1e-3 at 2 s; the reasoning of
#     test_vcan_fd_vm.sh), plus the harness log's %.9g printing (5e-9 |q|), per joint and row;
#   - no frame rejected by E2E; each receiver's rx_errors between the relay's count of its
#     surely malformed garbage lines and the count of all garbage lines it inserted (as
#     test_slcan_link.sh), EXACT at both ends.
# For Problem 10.11 (scenarios/p10_11.ini: the SCARA with its camera, vis_ibvs_rv, 8 s), whose
# states travel in STATE_V4 (64 bytes: the image with the joints) and whose law closes the loop
# through the image, so the plant's answer reaches u:
#   - the same exact line counts (STATE_V4: 134 characters to the controller, CMD_N4 54 to the
#     plant), no frame rejected, rx_errors within the garbage bounds, every program exits 0;
#   - the camera pose of the plant within the bound tests/integration/vis_can_check.py derives
#     from the codec's rounding of u (0.0005) and of the image (2^-16 per coordinate) through the
#     law's contraction, against bin/harness, and the scenario's report bounds (end pose error
#     2e-3, retreat 1e-3 m) on the CAN run;
#   - and once authenticated (#auth=KEYFILE: STATE_AV4 of 64 bytes, 134 characters, CMD_A4 of 32,
#     70 characters), with the same checks and the same bound.
# Printed: the characters per period and what a lockstep period cost in wall time over TCP.
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
source "$(dirname "$0")/slcan_lib.sh"
need_bins
py=$top/.venv/bin/python
relay=$top/tests/integration/slcan_relay.py
cmpcols=$top/tests/integration/csv_cols_equal.py
work=$(mktemp -d "${TMPDIR:-/tmp}/slcan_fd_link.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
at=(); for n in 300 600 900 1200 1500 1800 2100 2400 2700 3000 3300 3600; do at+=(--garbage-at "$n"); done
n=0
# scenario, joints, CMD and STATE length of robot_fd.dbc (docs/wire.md)
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/key"; echo >> "$work/key")
# scenario, joints, CMD and STATE length of robot_fd.dbc (docs/wire.md), clik or vis, plain or auth
for spec in "p3_22_inverse 4 24 48 clik plain" "p3_21_obstacle 3 20 32 clik plain" \
    "p10_11 4 24 64 vis plain" "p10_11 4 32 64 vis auth"; do
  read -r sc nj cmd_len state_len law auth <<<"$spec"
  slcan_tail=''; [ "$auth" = auth ] && slcan_tail="#auth=$work/key"
  s=scenarios/$sc.ini
  d=$work/$sc-$auth; mkdir -p "$d"
  "$B/harness" --scenario "$s" --log "$d/ref.csv" --quiet || fail "$sc: harness exit $?"
  slcan_lockstep "$d" "$s" "${at[@]}" --seed 11
  if [ "$law" = vis ]; then
    PYTHONPATH=$top/tools:$top/tests/py "$py" "$top/tests/integration/vis_can_check.py" \
      "$d/ref.csv" "$d/plant.csv" --name "$sc ($auth)" || fail "$sc ($auth): see above"
  else
    cols="t_s fault"
    for j in $(seq "$nj"); do cols="$cols u$j mode$j q_d${j}_rad x_c$j e_c$j"; done
    for j in 1 2 3 4; do cols="$cols x_d$j"; done
    # shellcheck disable=SC2086
    "$py" "$cmpcols" "$d/ref.csv" "$d/ctl.csv" $cols >"$d/cmp" ||
      fail "$sc: ctl.csv differs from the harness: $(cat "$d/cmp")"
  fi
  rej=$(json "$d/controller-stats.json" 'd["link"]["rejected"] + d["link"]["e2e"]["wrong_crc"]')
  [ "$rej" -eq 0 ] || fail "$sc: $rej frames rejected by E2E"
  rej=$(json "$d/sim-stats.json" 'd["link"]["rejected"]')
  [ "$rej" -eq 0 ] || fail "$sc: host_sim rejected $rej frames"
  "$py" - "$d" "$sc" "$nj" "$cmd_len" "$state_len" "$slcan_wall_s" "$law" <<'EOF' || fail "$sc: see above"
import csv, json, sys
d, sc, nj, cmd_len, state_len, wall = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:6]), float(sys.argv[6])
law = sys.argv[7]
T, HALF_LSB = 1e-3, 0.0005
ref = list(csv.DictReader(open(f"{d}/ref.csv")))
plant = list(csv.DictReader(open(f"{d}/plant.csv")))
ok = len(ref) == len(plant) and len(ref) > 1000
worst, worst_at = 0.0, None
for k, (a, b) in enumerate(zip(ref, plant) if law == "clik" else []):  # vis: vis_can_check.py
    for j in range(1, nj + 1):
        qa, qb = float(a[f"q{j}_rad"]), float(b[f"q{j}_rad"])
        bound = k * T * HALF_LSB + 5e-9 * abs(qb) + 1e-300
        if abs(qa - qb) / bound > worst:
            worst, worst_at = abs(qa - qb) / bound, (k, j, abs(qa - qb), bound)
ok = ok and worst <= 1.0
if worst_at is not None:
    k, j, dq, bound = worst_at
    print(f"{sc}: plant joints vs harness: largest share of the bound {worst:.3f} (row {k}, joint {j}: "
          f"|dq| {dq:.3g} <= {bound:.3g}); max |dq| at the end "
          + ", ".join(f"{abs(float(ref[-1][f'q{i}_rad']) - float(plant[-1][f'q{i}_rad'])):.2g}" for i in range(1, nj + 1))
          + ("" if worst <= 1.0 else "  <-- OUTSIDE the bound"))
periods = len(ref)
relay = json.load(open(f"{d}/relay.json"))
chars = {"to_controller": 5 + 2 * state_len + 1, "to_plant": 5 + 2 * cmd_len + 1}
want = {k: 7 + periods * c for k, c in chars.items()}
stats = {"to_controller": json.load(open(f"{d}/controller-stats.json"))["link"]["rx_errors"],
         "to_plant": json.load(open(f"{d}/sim-stats.json"))["link"]["rx_errors"]}
for k, r in relay.items():
    inside = r["malformed_min"] <= stats[k] <= r["garbage_lines"] and r["blocks"] == 12
    exact = r["bytes_forwarded"] == want[k]
    print(f"{sc}: {k}: {r['bytes_forwarded']} bytes forwarded (want {want[k]}: one line of "
          f"{chars[k]} characters a period){'' if exact else '  <-- WRONG'}; {r['garbage_lines']} "
          f"garbage lines ({r['malformed_min']} surely malformed), rx_errors {stats[k]}"
          f"{'' if inside else '  <-- OUTSIDE the bound'}")
    ok = ok and inside and exact
print(f"{sc}: {nj} joints, {sum(chars.values())} characters a period over slcan://tcp, "
      f"{periods} lockstep periods in {wall:.2f} s wall = {1e6 * wall / periods:.0f} us a period")
sys.exit(0 if ok else 1)
EOF
  n=$((n + 1))
done
echo "test_slcan_fd_link: PASS ($n scenarios)"
