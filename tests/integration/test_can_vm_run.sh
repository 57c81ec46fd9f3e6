#!/usr/bin/env bash
# The whole product over REAL SocketCAN (every scenario over CAN):
# bin/controller and `bin/host_sim serve`, built static and CAN-only (`make static-can`:
# -DLINK_NO_LCM, no glib/LCM), talk over socketcan://vcan0 while `candump -L` logs the bus. Where
# the host kernel has vcan it runs natively; otherwise (this project's usual case) in the QEMU/TCG
# VM booting Debian's PREEMPT_RT kernel (tools/vm/run.sh, docs/vcan-vm.md), all jobs in ONE boot.
# Guest side: tools/vm/can_run_guest.sh. Host side: robot-bench can-vm-check (its header has every
# check and the reason for each bound). docs/can-vm-run.md describes the whole.
#
# Jobs (JOBS, "SCENARIO:MODE ..."), default: the Problem 8.11 pair and 8.5 in lockstep, then 8.11
# (second gain set) in realtime, DURATION s each (default 2).
# Checks, each with its bound (details in robot-bench can-vm-check):
#   - every program exits 0 (controller, host_sim serve, harness_can);
#   - every frame on the bus decodes with msgs/robot.dbc, CRC-8 right, alive counter +1 per frame
#     (zero errors: exact, vcan loses nothing);
#   - frame accounting exact: command frames = 2 x commands host_sim received, state frames = 4 x
#     states it sent; lockstep: frames on the bus = frames the two receivers classified;
#   - lockstep: bit for bit equal to the in-process loop run through the same CAN codec
#     (harness_can, same VM): plant.csv byte-identical, the app's columns of ctl.csv
#     string-identical; rtt known for every cycle but the last; rtt p99 < 100 ms (sanity: the
#     controller's re-send interval);
#   - lockstep vs bin/harness on the host (no codec: u not rounded to 0.001): tracking RMS within
#     1 % per joint (the rounding must not change what a scenario shows; the 8.11 gain sets differ
#     3.8x);
#   - realtime: exits, bus and accounting as above; its latency, overruns and watchdog figures are
#     printed, not asserted (TCG is 10-50x slower than the host: not a real-time target);
#   - the sanitizer pass (job p8_11_gains_b:lockstep:san: controller, host_sim serve and
#     harness_can built with ASan+UBSan, -fno-sanitize-recover): the same checks, and no sanitizer
#     report in any program's output.
# Figures: VM boot time, per job: frames, CRC/counter errors, rtt p50/p99, bus load (exact bit
# stuffing, robot-bench can-busload), tracking RMS, equal-to-harness.
# Environment: BUILD_DIR (default build), JOBS, DURATION, WATCHDOG (realtime watchdog periods,
# default 50), VCAN_FORCE_VM=1 (VM even where the host has vcan), VM_SMP (1), KEEP=DIR (keep the
# results there instead of a temporary directory). A missing prerequisite is a skip (vm_lib.sh:
# one line, exit 77), which tools/run_tests.sh fails under CI=true.
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
jobs=${JOBS:-"p8_11_gains_a:lockstep p8_11_gains_b:lockstep p8_5:lockstep p8_11_gains_b:realtime p8_11_gains_b:lockstep:san"}
duration=${DURATION:-2}
watchdog=${WATCHDOG:-50}

# ---------------------------------------------------------------- build
for f in firmware/port/linux/main.c host_sim/serve.c; do
  [ -f "$f" ] || skip "$f does not exist yet (the controller / simulator processes)"
done
make --no-print-directory BUILD="$build" static-can "$build/bin/harness" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; fail "make static-can $build/bin/harness failed"; }
# The sanitizer pass (jobs "...:san"): the ASan+UBSan builds, dynamic (run.sh copies their shared
# libraries into the VM), in their own build directory.
san_build=${SAN_BUILD_DIR:-$([ "$build" = build ] && echo build/san || echo "$build-san")}
san_files=()
if [[ " $jobs " == *:san\ * ]]; then
  sb=$san_build/bin
  make --no-print-directory BUILD="$san_build" SAN=1 "$sb/controller" "$sb/host_sim" "$sb/harness_can" \
    >"$work/build-san.log" 2>&1 || { tail -20 "$work/build-san.log"; fail "sanitizer build failed"; }
  san_files=(--file "$sb/controller:/work/san/controller" --file "$sb/host_sim:/work/san/host_sim"
             --file "$sb/harness_can:/work/san/harness_can")
fi
sbin=$build/static/bin
for b in controller host_sim harness_can; do
  [ -x "$sbin/$b" ] || fail "$sbin/$b was not built"
  is_static "$sbin/$b" || fail "$sbin/$b is not static (it has a program interpreter)"
done
lock_jobs=()
for j in $jobs; do
  sc=${j%%:*} mode=${j#*:}
  [ -f "scenarios/$sc.ini" ] || fail "no scenario scenarios/$sc.ini (job $j)"
  case $mode in
    lockstep) lock_jobs+=("$sc") ;; realtime|lockstep:san|realtime:san) ;;
    *) fail "job $j: mode must be lockstep or realtime (optionally :san)" ;;
  esac
done

# ---------------------------------------------------------------- run (native or VM)
out=$work/out
mkdir -p "$out"
t0=$EPOCHREALTIME
if vm_try_native vcanrun; then
  mode=native
  echo "test_can_vm_run: host kernel has vcan: running natively on $native_if"
  set +e
  JOBS=$jobs DURATION=$duration WATCHDOG=$watchdog IFACE=$native_if BIN=$sbin SCEN_DIR=scenarios \
    BIN_SAN=$san_build/bin OUT=$out sh tools/vm/can_run_guest.sh 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
else
  mode=vm
  vm_need_vm
  set +e
  tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" --file "$sbin/harness_can" \
    "${san_files[@]}" --file scenarios:/work/scenarios --script tools/vm/can_run_guest.sh --out "$out" \
    --timeout "${VM_TIMEOUT:-600}" --smp "${VM_SMP:-1}" --out-size 256M \
    --env "JOBS=$jobs" --env "DURATION=$duration" --env "WATCHDOG=$watchdog" --env IFACE=vcan0 \
    2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
fi
wall=$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN{printf "%.1f", b - a}')
[ "$rc" -eq 0 ] || fail "guest script exited $rc ($mode); see the output above"

# ---------------------------------------------------------------- references on the host
# bin/harness (no codec) for the quantization bound, harness_can on the host for host == VM.
args=()
for sc in "${lock_jobs[@]}"; do
  "$build/bin/harness" --scenario "scenarios/$sc.ini" --duration "$duration" \
    --log "$work/harness-$sc.csv" --quiet || fail "bin/harness --scenario scenarios/$sc.ini failed"
  "$sbin/harness_can" --scenario "scenarios/$sc.ini" --duration "$duration" \
    --plant-log "$work/host-ref-$sc.csv" --quiet || fail "harness_can on the host failed ($sc)"
  args+=(--harness-log "$sc-lockstep=$work/harness-$sc.csv" --host-ref-plant "$sc-lockstep=$work/host-ref-$sc.csv")
done
dirs=()
for j in $jobs; do dirs+=("$out/${j//:/-}"); done
set +e
"$py" -m robot_bench can-vm-check "${dirs[@]}" "${args[@]}" --json "$work/check.json"
crc=$?
set -e

# ---------------------------------------------------------------- figures
vm_times "$work/run.log"
echo "test_can_vm_run: mode=$mode boot_s=${boot:-n/a} guest_script_s=${script_s:-n/a} total_s=$wall" \
     "duration_s=$duration per job"
"$py" - "$work/check.json" <<'EOF'
import json, sys
for r in json.load(open(sys.argv[1])):
    if "frames" not in r:
        continue
    b = r["bus_load"]
    rtt = r.get("rtt_us", {})
    extra = ""
    if r["mode"] == "realtime":
        extra = (f"; cycles {r['cycles']}, overruns {r['overruns']}, skipped {r['skipped']}, "
                 f"watchdog {r['watchdog_events']}, rtt known {r['rtt_known']}")
    else:
        vh = "n/a"
        if "vm_equals_host_float" in r:
            vh = "yes" if r["vm_equals_host_float"] else "no: " + ", ".join(
                f"{c} max {d:.2g}" for c, d in r.get("vm_vs_host_max_abs_diff", {}).items())
        extra = f"; resends {r['lockstep_resends']}, VM harness_can == host: {vh}"
    print(f"test_can_vm_run: {r['job']}: {r['frames']} frames ({b.get('frames_per_period', 0):.3f}"
          f" per cycle, {r['crc_errors']} CRC errors, {r['counter_errors']} counter errors), rtt us"
          f" p50 {rtt.get('p50', float('nan')):.0f} p99 {rtt.get('p99', float('nan')):.0f}"
          f" max {rtt.get('max', float('nan')):.0f}; bus load at 1 kHz / 1 Mbit/s"
          f" {b.get('load_pct_at_rate', {}).get('exact', float('nan')):.1f} % (exact stuffing;"
          f" {b.get('stuff_bits', 0)} stuff bits), over the VM's own time"
          f" {b.get('load_pct_over_span', float('nan')):.1f} %{extra}")
EOF
if [ -n "${KEEP:-}" ]; then
  mkdir -p "$KEEP" && cp -a "$out/." "$work/check.json" "$KEEP/" && echo "test_can_vm_run: results kept in $KEEP"
fi
[ "$crc" -eq 0 ] || fail "checks failed (see FAIL lines above)"
echo "test_can_vm_run: PASS"
