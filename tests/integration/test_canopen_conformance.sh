#!/usr/bin/env bash
# tier: long
# Conformance over CANopen CiA 402 on the two other targets: every torque-driven arm scenario
# (8.10 both postures, 8.12 with and without compensation, 8.13, 8.14, the operational-space 8.15
# both postures and 8.16 with and without compensation, the chapter 4 generators p4_1..p4_6),
# closed loop in lockstep with the controller as CANopen master and host_sim serve as two CiA 402
# drives, (1) on the emulated Cortex-M4F: the bare-metal image in QEMU (`make run-pil
# TRANSPORT=canopen+slcan`, robot-bench pil --transport canopen+slcan[?rated_nm=R]) against
# host_sim serve --link canopen+slcan://, and (2) over real SocketCAN in the CAN test VM (one boot
# for all fifteen; natively where the host kernel has vcan): the static controller and host_sim
# over canopen+socketcan://vcan0 (tools/vm/canopen_guest.sh).
# Checks, per scenario and target: every program exits 0, no fault bit (the image's end line:
# status 0, the master running, no drive fault event), and the run report's figures within the
# scenario's conformance bound (tests/integration/canopen_conf.py: run_report.BOUNDS, the
# conformance tests' bounds for a closed loop over a link; the two scenarios without one,
# p8_12_nocomp and p8_16_nocomp, against the Linux controller's run over canopen+slcan:// on the
# host x 1.5 + 1e-4 rad). 0x6076 = 200 N m (0x6071 steps of 0.2 N m), 400 N m for p8_13 and
# p8_15_posture2 (their laws reach 8000 N m). The long tier: the whole set is about 52,000
# lockstep cycles on each target (QEMU about 2.5 ms of wall time per period, TCG about 2 ms);
# tests/integration/test_canopen_closed_loop.sh runs the same set over SLCAN in `make test`, and
# test_canopen_pil.sh / test_canopen_vm.sh run 8.12 on each target there.
# Figures printed: each scenario's figures, bounds and tracking RMS; per target its wall time.
# Environment: BUILD_DIR (default build), VCAN_FORCE_VM=1, VM_TIMEOUT (default 900 s). A missing
# qemu-system-arm or qemu-system-x86_64 / VM kernel is a skip (one line, exit 77).
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
command -v qemu-system-arm >/dev/null ||
  skip "qemu-system-arm not installed (apt-get install qemu-system-arm; tools/setup.sh installs it)"
specs="p8_10_posture1 p8_10_posture2 p8_12 p8_12_nocomp p8_13:400 p8_14 p8_15_posture1
       p8_15_posture2:400 p8_16 p8_16_nocomp p4_1 p4_2 p4_3 p4_5 p4_6"
names=$(for s in $specs; do echo "${s%%:*}"; done)
make --no-print-directory -j2 BUILD="$build" "$build/bin/host_sim" "$build/bin/controller" static-can \
  $(for n in $names; do echo "$build/pil/$n.elf"; done) >"$work/build.log" 2>&1 ||
  { tail -20 "$work/build.log"; fail "building failed"; }
nbad=0
judge() { # judge TARGET NAME CTL_DIR SIM_DIR: the bound (or the host's run for the two without)
  local ref=()
  case $2 in *_nocomp) ref=("$work/host/$2/run" "$work/host/$2/run" "the Linux controller's") ;; esac
  "$py" tests/integration/canopen_conf.py "$2" "$3" "$4" "${ref[@]}" | sed "s/^/$name: $1: /" ||
    { echo "$name: FAIL: $1: $2"; nbad=$((nbad + 1)); }
}

# the host's reference for the two scenarios without a process-run bound
for n in p8_12_nocomp p8_16_nocomp; do
  canopen_host_pair "$n" "$work/host/$n/run" "$work/host/$n/run"
done

# (1) the emulated Cortex-M4F
t0=$(date +%s)
for s in $specs; do
  n=${s%%:*}; t=canopen+slcan; [ "$s" != "$n" ] && t="canopen+slcan?rated_nm=${s#*:}"
  d=$work/pil/$n
  if ! "$py" -m robot_bench pil --build "$build" --scenario "scenarios/$n.ini" --transport "$t" \
      --out "$d" >"$work/pil-$n.log" 2>&1; then
    echo "$name: FAIL: M4F: $n: $(tail -1 "$work/pil-$n.log")"; nbad=$((nbad + 1)); continue
  fi
  "$py" - "$d/pil-stats.json" <<'PY' || { echo "$name: FAIL: M4F: $n: see the line above"; nbad=$((nbad + 1)); continue; }
import json, sys
st = json.load(open(sys.argv[1]))["stats"]
if not (st.get("status") == 0 and st.get("co_phase") == 4 and st.get("co_fail") == 0
        and st.get("co_fault_events") == 0 and st.get("fault_bits") == 0):
    sys.exit(f"the image's end line: {st}")
PY
  judge M4F "$n" "$d" "$d"
done
echo "$name: the emulated Cortex-M4F: $(( $(date +%s) - t0 )) s"

# (2) real SocketCAN in the VM (one boot), or natively
t0=$(date +%s)
jobs=$(echo $specs)
out=$work/vm
mkdir -p "$out"
sbin=$build/static/bin
if vm_try_native vcancf; then
  echo "$name: host kernel has vcan: running natively on $native_if"
  JOBS=$jobs IFACE=$native_if BIN=$sbin SCEN_DIR=scenarios OUT=$out sh tools/vm/canopen_guest.sh \
    >"$work/run.log" 2>&1 || { tail -20 "$work/run.log"; fail "the guest script failed"; }
else
  vm_need_vm
  files=()
  for n in $names; do files+=(--file "scenarios/$n.ini:/work/scenarios/$n.ini"); done
  set +e
  tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" "${files[@]}" \
    --script tools/vm/canopen_guest.sh --out "$out" --timeout "${VM_TIMEOUT:-900}" \
    --out-size 512M --env "JOBS=$jobs" --env IFACE=vcan0 >"$work/run.log" 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 0 ] || { grep -v '^  | ' "$work/run.log" | tail -5; grep 'job ' "$work/run.log"; fail "guest script exited $rc"; }
  vm_times "$work/run.log"
  echo "$name: VM boot ${boot:-?} s, guest script ${script_s:-?} s"
fi
for n in $names; do
  judge VM "$n" "$out/$n/run" "$out/$n/run"
done
echo "$name: the VM: $(( $(date +%s) - t0 )) s"
[ "$nbad" -eq 0 ] || fail "$nbad scenario runs outside their bounds (above)"
echo "$name: PASS"
