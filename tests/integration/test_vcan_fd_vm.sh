#!/usr/bin/env bash
# The N-joint wire over real SocketCAN in CAN FD (msgs/robot_fd.dbc, msgs/can_fd_codec.h), in the
# CAN test VM (tools/vm/run.sh; natively where the host kernel has vcan), and the bus load per joint
# count measured there as test_vcan_vm.sh / test_can_vm_run.sh measure the two-joint one.
#
# In the guest, on vcan0 (a vcan interface takes CAN FD frames: MTU CANFD_MTU = 72):
#   - for J = 1, 3, 4 and 2: `candump -L` logs the bus while tests/msgs/link_pingpong.c (static,
#     -DLINK_NO_LCM, built from `make print-link-src LINK_NO_LCM=1`) runs EXCHANGES exchanges
#     paced at 1 kHz over socketcan://vcan0 --joints J: it must PASS (every command and state
#     checked field by field, every state E2E ok, nothing rejected);
#   - on vcan1 set to classic CAN (mtu 16), opening 4 joints must fail (exit 2) with the one line
#     naming the classic bus load (msgs/link/link_frames.c);
#   - a four-joint run: bin/controller and `bin/host_sim serve` (static, CAN-only: make
#     static-can) run Problem 3.22 (scenarios/p3_22_inverse.ini, the SCARA, 4 joints) in lockstep
#     for RUN_S s over socketcan://vcan0 in CAN FD while candump logs the bus;
#   - the camera run: the same two programs run Problem 10.11 (scenarios/p10_11.ini: the SCARA
#     with its eye-in-hand camera, vis_ibvs_rv) whole (8 s) in lockstep, candump logging the bus:
#     its states carry the image in STATE_V4.
# On the host:
#   - the J = 1, 3, 4 logs: every frame a CAN FD frame of the J-joint CMD or STATE message that
#     decodes with cantools from msgs/robot_fd.dbc, with a valid E2E CRC, counter +1 mod 16 per id,
#     and the values the ping-pong sent (tests/integration/fd_log_check.py); at least EXCHANGES
#     frames of each message (warm-up and the stop command come on top);
#   - the J = 2 log: only the classic 8-byte frames of msgs/robot.dbc (2 joints never use FD);
#   - the refusal line: exact;
#   - the four-joint run: both programs exit 0; every frame on the bus a CMD_N4 or STATE_N4 that
#     decodes with cantools from msgs/robot_fd.dbc, CRC and counter right, every command's modes and
#     u those the controller recorded for it (within the frame's 0.0005, half its LSB); and the
#     plant's joints at the end equal the in-process run's (bin/harness on the host, no codec)
#     within the codec's rounding integrated: the kinematic plant integrates u rounded to 0.001
#     (|error| <= 0.0005 per period), so after N periods |q_vm - q| <= N T 0.0005 (1e-3 rad at 2 s);
#   - the camera run: both programs exit 0; every frame a CMD_N4 or STATE_V4 that decodes with
#     cantools, CRC and counter right, every command's u the controller's record within 0.0005,
#     every state's image the one the plant logged for its frame number (statuses exact, each
#     coordinate within 2^-16, half the Q1.15 LSB, + 2^-25: fd_log_check.py --image); the camera
#     pose of the VM run's plant against bin/harness within the bound
#     tests/integration/vis_can_check.py derives from the codec's rounding of u and of the image
#     through the law's contraction (the law closes the loop through the image, so the plant's
#     answer reaches u), and the scenario's report bounds (end pose error 2e-3, retreat 1e-3 m).
# Figures printed per J: the frames per period and their bus load at 1 Mbit/s + 5 Mbit/s
# (nominal, worst-case stuffing), and the ping-pong's rtt (TCG VM: a figure, not judged).
# Environment: BUILD_DIR (default build), EXCHANGES (default 300), RUN_S (default 2),
# VCAN_FORCE_VM=1.
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
exchanges=${EXCHANGES:-300}
run_s=${RUN_S:-2}
run_scen=p3_22_inverse
vis_scen=p10_11

bin=$build/vm
mkdir -p "$bin"
vm_build_pingpong "$bin/fd_link_pingpong"
make --no-print-directory BUILD="$build" static-can "$build/bin/harness" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; fail "make static-can $build/bin/harness failed"; }
cp "$build/static/bin/controller" "$build/static/bin/host_sim" "$bin/"

cat > "$work/guest.sh" <<'GUEST'
set -u
D=${D:-/work}
rc=0
# candump -L of $IFACE into $1, in the background (cpid), once it listens
dump_start() {
  candump -L -r 1048576 "$IFACE" > "$1" &
  cpid=$!
  i=0
  until grep -v 'no entry' /proc/net/can/rcvlist_all 2>/dev/null | grep -qw "$IFACE"; do
    i=$((i + 1)); [ "$i" -le 200 ] || { echo "candump did not start"; exit 1; }; sleep 0.05
  done
}
echo "MTU_VCAN0=$(cat /sys/class/net/$IFACE/mtu)" > "$OUT/fd.env"
for j in 1 3 4 2; do
  dump_start "$OUT/candump_j$j.log"
  "$D/fd_link_pingpong" "socketcan://$IFACE" "$EXCHANGES" --joints "$j" --period-us 1000 \
    > "$OUT/pingpong_j$j.txt" 2>&1
  r=$?
  cat "$OUT/pingpong_j$j.txt"
  sleep 0.5
  kill -INT "$cpid"
  wait "$cpid"
  echo "PINGPONG_RC_J$j=$r" >> "$OUT/fd.env"
  [ "$r" -eq 0 ] || rc=1
done
# the four-joint run (Problem 3.22) in lockstep, the bus logged
dump_start "$OUT/candump_run.log"
mkdir -p "$OUT/run"
"$D/host_sim" serve --scenario "$D/$RUN_SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --duration "$RUN_S" --out "$OUT/run" --quiet > "$OUT/run_sim.txt" 2>&1 &
spid=$!
"$D/controller" --scenario "$D/$RUN_SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --duration "$RUN_S" --out "$OUT/run" --quiet > "$OUT/run_ctl.txt" 2>&1
echo "RUN_CTL_RC=$?" >> "$OUT/fd.env"
wait "$spid"
echo "RUN_SIM_RC=$?" >> "$OUT/fd.env"
sleep 0.3
kill -INT "$cpid"
wait "$cpid"
# the camera run (Problem 10.11, whole) in lockstep, the bus logged
dump_start "$OUT/candump_vis.log"
mkdir -p "$OUT/vis"
"$D/host_sim" serve --scenario "$D/$VIS_SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --out "$OUT/vis" --quiet > "$OUT/vis_sim.txt" 2>&1 &
spid=$!
"$D/controller" --scenario "$D/$VIS_SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --out "$OUT/vis" --quiet > "$OUT/vis_ctl.txt" 2>&1
echo "VIS_CTL_RC=$?" >> "$OUT/fd.env"
wait "$spid"
echo "VIS_SIM_RC=$?" >> "$OUT/fd.env"
sleep 0.3
kill -INT "$cpid"
wait "$cpid"
ip link add dev vcan1 type vcan && ip link set vcan1 mtu 16 && ip link set up vcan1
"$D/fd_link_pingpong" --open socketcan://vcan1 4 > "$OUT/refusal.txt" 2>&1
echo "REFUSAL_RC=$?" >> "$OUT/fd.env"
ip link del dev vcan1
exit "$rc"
GUEST

out=$work/out
mkdir -p "$out"
if vm_try_native vcanfd; then
  echo "$name: host kernel has vcan: running natively on $native_if"
  mode=native
  D=$work/d; mkdir -p "$D"
  cp "$bin/fd_link_pingpong" "$bin/controller" "$bin/host_sim" "scenarios/$run_scen.ini" \
    "scenarios/$vis_scen.ini" "$D/"
  set +e
  D=$D OUT=$out IFACE=$native_if EXCHANGES=$exchanges RUN_S=$run_s RUN_SCEN=$run_scen VIS_SCEN=$vis_scen \
    sh "$work/guest.sh" | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
else
  mode=vm
  vm_need_vm
  set +e
  tools/vm/run.sh --file "$bin/fd_link_pingpong:/work/fd_link_pingpong" \
    --file "$bin/controller:/work/controller" --file "$bin/host_sim:/work/host_sim" \
    --file "scenarios/$run_scen.ini:/work/$run_scen.ini" \
    --file "scenarios/$vis_scen.ini:/work/$vis_scen.ini" --script "$work/guest.sh" \
    --out "$out" --timeout 400 --env IFACE=vcan0 --env EXCHANGES="$exchanges" \
    --env RUN_S="$run_s" --env RUN_SCEN="$run_scen" --env VIS_SCEN="$vis_scen" 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
fi
[ -s "$out/fd.env" ] || fail "no results came back ($mode, exit $rc)"
# shellcheck disable=SC1090,SC1091
. "$out/fd.env"
[ "$MTU_VCAN0" -eq 72 ] || fail "the vcan interface has MTU $MTU_VCAN0, not CANFD_MTU 72"
for j in 1 3 4 2; do
  v=PINGPONG_RC_J$j
  [ "${!v:-x}" = 0 ] && grep -q 'link_pingpong: PASS' "$out/pingpong_j$j.txt" \
    || fail "ping-pong with $j joints failed: $(tail -3 "$out/pingpong_j$j.txt" 2>/dev/null)"
done
[ "$rc" -eq 0 ] || fail "guest script exited $rc ($mode)"

iface1=vcan1
want="socketcan: 4 joints need 10 classic frames = 1110 bits per period (1350 worst case) on classic CAN at 1 Mbit/s = 111.0 % (135.0 %) of the bus at 1 kHz, and $iface1 is classic CAN (MTU 16, not CANFD_MTU 72); use socketcan:// on a CAN FD interface, or lcm://"
[ "$REFUSAL_RC" -eq 2 ] || fail "opening 4 joints on a classic vcan exited $REFUSAL_RC, want 2"
[ "$(cat "$out/refusal.txt")" = "$want" ] || fail "refusal line: $(cat "$out/refusal.txt")"
echo "$name: classic vcan1, 4 joints refused: $want"

for j in 1 3 4; do
  PYTHONPATH=$top/tools${PYTHONPATH:+:$PYTHONPATH} "$py" tests/integration/fd_log_check.py \
    "$out/candump_j$j.log" --joints "$j" --json "$out/bus_load_j$j.json" \
    || fail "the $j-joint log does not check out"
  "$py" - "$out/bus_load_j$j.json" "$exchanges" <<'PY' || fail "fewer frames than exchanges ($j joints)"
import json, sys
r = json.load(open(sys.argv[1]))
sys.exit(0 if r["commands"] >= int(sys.argv[2]) and r["states"] >= int(sys.argv[2]) else 1)
PY
done
"$py" - "$out/candump_j2.log" <<'PY' || fail "the 2-joint log is not the classic frames of msgs/robot.dbc"
import re, sys
import cantools
db = cantools.database.load_file("msgs/robot.dbc")
n = 0
for ln in open(sys.argv[1]):
    m = re.match(r"^\(\d+\.\d+\) \S+ ([0-9A-F]{3})#([0-9A-F]{16})$", ln.strip())
    if not m:
        sys.exit("not a classic 8-byte frame: %r" % ln)
    db.decode_message(int(m.group(1), 16), bytes.fromhex(m.group(2)))
    n += 1
print("2 joints: %d classic frames, every one a msgs/robot.dbc message" % n)
sys.exit(0 if n > 0 else 1)
PY

# the four-joint run: exits, the bus against the database and the controller's record, the plant
# against the in-process run
[ "${RUN_CTL_RC:-x}" = 0 ] || fail "the 4-joint run's controller exited ${RUN_CTL_RC:-?}: $(tail -2 "$out/run_ctl.txt")"
[ "${RUN_SIM_RC:-x}" = 0 ] || fail "the 4-joint run's host_sim exited ${RUN_SIM_RC:-?}: $(tail -2 "$out/run_sim.txt")"
PYTHONPATH=$top/tools${PYTHONPATH:+:$PYTHONPATH} "$py" tests/integration/fd_log_check.py \
  "$out/candump_run.log" --joints 4 --run "$out/run" --json "$out/bus_load_run.json" \
  || fail "the 4-joint run's bus log does not check out"
"$build/bin/harness" --scenario "scenarios/$run_scen.ini" --duration "$run_s" --log "$work/ref.csv" \
  --quiet || fail "bin/harness on $run_scen exited $?"
"$py" - "$out/run/plant.csv" "$work/ref.csv" "$run_s" <<'PY' || fail "the 4-joint run's plant is not the in-process one's"
import csv, sys
vm = list(csv.DictReader(open(sys.argv[1])))
ref = list(csv.DictReader(open(sys.argv[2])))
n = round(float(sys.argv[3]) / 1e-3)
bound = n * 1e-3 * 0.0005  # the codec's rounding of u, integrated (the script's header)
row_vm = next(r for r in vm if round(float(r["t_s"]) / 1e-3) == n - 1)
row_ref = ref[n - 1]
worst = max(abs(float(row_vm[f"q{j}_rad"]) - float(row_ref[f"q{j}_rad"])) for j in (1, 2, 3, 4))
print(f"4-joint run over CAN FD: the plant's joints at {n - 1} periods within {worst:.3g} of the "
      f"in-process run's (bound {bound:.3g})")
sys.exit(0 if worst <= bound else 1)
PY
echo "$name: 4 joints, $run_scen over CAN FD in lockstep: $("$py" -c "import json; r = json.load(open('$out/bus_load_run.json')); print(r['frames'], 'frames,', r['commands'], 'commands; bus load at 1 kHz', r['load_pct_at_1khz'])")"

# the camera run: exits, the bus (the image too) against the database and the records, the
# camera pose against the in-process run
[ "${VIS_CTL_RC:-x}" = 0 ] || fail "the camera run's controller exited ${VIS_CTL_RC:-?}: $(tail -2 "$out/vis_ctl.txt")"
[ "${VIS_SIM_RC:-x}" = 0 ] || fail "the camera run's host_sim exited ${VIS_SIM_RC:-?}: $(tail -2 "$out/vis_sim.txt")"
PYTHONPATH=$top/tools${PYTHONPATH:+:$PYTHONPATH} "$py" tests/integration/fd_log_check.py \
  "$out/candump_vis.log" --joints 4 --image --run "$out/vis" --json "$out/bus_load_vis.json" \
  || fail "the camera run's bus log does not check out"
"$build/bin/harness" --scenario "scenarios/$vis_scen.ini" --log "$work/ref_vis.csv" --quiet ||
  fail "bin/harness on $vis_scen exited $?"
PYTHONPATH=$top/tools:$top/tests/py "$py" tests/integration/vis_can_check.py "$work/ref_vis.csv" \
  "$out/vis/plant.csv" --name "$vis_scen over socketcan" || fail "the camera run's plant: see above"

vm_times "$work/run.log"
echo "$name: mode=$mode boot_s=${boot:-n/a} guest_script_s=${script_s:-n/a}"
for j in 1 3 4 2; do
  echo "$name: $j joints: $(grep -m1 'rtt' "$out/pingpong_j$j.txt" || true)"
done
echo "$name: PASS"
