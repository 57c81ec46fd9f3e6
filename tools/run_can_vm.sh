#!/usr/bin/env bash
# `make run-can-vm`: `make run TRANSPORT=socketcan://vcan0` for a host WITHOUT vcan (this
# project's machines: no AF_CAN in the kernel). Runs one scenario with bin/controller and
# `bin/host_sim serve` over real SocketCAN inside the CAN test VM (tools/vm/run.sh: Debian's
# PREEMPT_RT kernel under QEMU/TCG, vcan0 up), with candump logging the bus, and brings the run
# folder back into out/. Where the host has vcan it runs natively instead (the same guest script).
#
#   tools/run_can_vm.sh [--build DIR] [--scenario F] [--mode realtime|lockstep] [--duration S]
#                       [--watchdog-periods N] [--out DIR] [--smp N]
#                       [--transport socketcan|canopen+socketcan[?rated_nm=R]]
#
# Defaults: scenarios/p8_11_gains_b.ini, realtime (as `make run`), the scenario's duration,
# watchdog 50 periods in realtime (as `make run`; TCG wakes 10-70 ms late), out/<scenario>-can-vm-<UTC>.
# The folder: candump.log (the bus, candump -L), run/ (ctl.csv, timing.csv, timing-meta.json,
# controller-stats.json, controller.log, plant.csv, sim-stats.json, bus_load.json, and report.md
# as make run writes it (robot-bench run-report: the control result, joints.png or task.png,
# torques.png, the problem's figure) followed by the timing report of robot-bench timing-report with
# the CAN bus load of bus_load.json and of candump.log, summary.json, PNGs; a written report
# without those two sections is exit status 1),
# ctl.txt/sim.txt (the programs'
# stderr), job.env (exit statuses), console.log (the VM's console) and, in lockstep, ref.csv +
# ref_plant.csv (harness_can: the in-process loop through the CAN codec, which the run must equal
# bit for bit). Then prints the checks of robot-bench can-vm-check (bus decode, CRC, counters, frame
# accounting, lockstep equality; their failures make the exit status 1) and where the folder is.
# Realtime under TCG is an emulated CPU: its latencies say the path works, not what an RT target does.
# --transport canopen+socketcan (make run-can-vm TRANSPORT=canopen+socketcan): the controller as
# CANopen master of host_sim's two CiA 402 drives over canopen+socketcan://vcan0 (docs/canopen.md;
# guest side tools/vm/canopen_guest.sh, rated_nm= passed to the master): the folder has
# candump.log, run/ (both programs' files, report.md as make run writes it: its control result
# and the CANopen counters, then the timing report), ctl.err/sim.err, job.env; the checks are
# the candump log decoded whole with msgs/canopen/robot_drive_master.dbc (robot-bench canopen-dbc
# --decode) and the report's control result (the bench frames' can-vm-check does not apply).
# Exit status: 0 ok, 1 a program or a check failed, 2 bad usage or missing prerequisite.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
build=build scenario=scenarios/p8_11_gains_b.ini mode=realtime duration='' watchdog=50 out='' smp=1
transport=socketcan
usage() { sed -n '8,10p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=${2:?}; shift 2 ;;
    --scenario) scenario=${2:?}; shift 2 ;;
    --mode) mode=${2:?}; shift 2 ;;
    --duration) duration=${2:?}; shift 2 ;;
    --watchdog-periods) watchdog=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --smp) smp=${2:?}; shift 2 ;;
    --transport) transport=${2:?}; shift 2 ;;
    -h|--help) usage ;;
    *) echo "run-can-vm: unknown argument $1" >&2; usage ;;
  esac
done
die() { echo "run-can-vm: $1" >&2; exit "${2:-2}"; }
[ -f "$scenario" ] || die "no such scenario: $scenario"
case $mode in lockstep|realtime) ;; *) die "--mode: expected realtime or lockstep, got '$mode'" ;; esac
name=$(basename "$scenario" .ini)
[[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || die "scenario file name must be [A-Za-z0-9_.-]+.ini: $scenario"
out=${out:-out/$name-can-vm-$(date -u +%Y%m%dT%H%M%SZ)}
py=python3; [ -x .venv/bin/python ] && py=.venv/bin/python
rated=''
case $transport in
  socketcan|socketcan://vcan0) transport=socketcan ;;
  canopen+socketcan|canopen+socketcan://vcan0) transport=canopen ;;
  canopen+socketcan\?rated_nm=*|canopen+socketcan://vcan0\?rated_nm=*)
    rated=${transport#*rated_nm=}
    [[ $rated =~ ^[0-9]+$ ]] || die "--transport $transport: rated_nm wants whole N m"
    transport=canopen ;;
  *) die "--transport: socketcan or canopen+socketcan[?rated_nm=R] (the VM's vcan0), got '$transport'" ;;
esac

make --no-print-directory BUILD="$build" static-can >/dev/null || die "make static-can failed" 1
sbin=$build/static/bin
work=$(mktemp -d "${TMPDIR:-/tmp}/run_can_vm.XXXXXX")
native_if=''
cleanup() {
  [ -n "$native_if" ] && ip link del dev "$native_if" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work/scen" "$work/out"
cp "$scenario" "$work/scen/$name.ini"

# make run-can-vm TRANSPORT=canopen+socketcan: the master and the drives in the VM (or natively)
run_canopen() {
  local job=$name${rated:+:$rated} rc rrc=0
  set +e
  if ip link add dev vcanrun type vcan 2>/dev/null; then
    native_if=vcanrun
    ip link set vcanrun up
    echo "run-can-vm: this host has vcan: running natively on $native_if"
    JOBS=$job MODE=$mode DURATION=$duration WATCHDOG=$watchdog IFACE=$native_if BIN=$sbin \
      SCEN_DIR=$work/scen OUT=$work/out sh tools/vm/canopen_guest.sh
    rc=$?
  else
    command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 missing (tools/setup.sh installs it)"
    echo "run-can-vm: no CAN on this host: running $scenario ($mode) over canopen+socketcan://vcan0 in the VM"
    tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" \
      --file "$work/scen:/work/scenarios" --script tools/vm/canopen_guest.sh --out "$work/out" \
      --timeout 900 --smp "$smp" --out-size 256M --env "JOBS=$job" --env "MODE=$mode" \
      --env "DURATION=$duration" --env "WATCHDOG=$watchdog" --env IFACE=vcan0
    rc=$?
  fi
  [ -d "$work/out/$name" ] || die "no results came back (exit status $rc)" 1
  mkdir -p "$out"
  cp -a "$work/out/$name/." "$out/"
  [ -f "$work/out/console.log" ] && cp "$work/out/console.log" "$out/"
  "$py" -m robot_bench canopen-dbc --decode "$out/candump.log" \
    --dbc msgs/canopen/robot_drive_master.dbc | sed 's/^/run-can-vm: /' || rrc=1
  "$py" -m robot_bench timing-report "$out/run" --no-cyclictest >/dev/null 2>"$work/report.err" ||
    echo "run-can-vm: timing report not written: $(tail -1 "$work/report.err")"
  "$py" -m robot_bench run-report "$out/run" --scenario "$scenario" --mode "$mode" --build "$build" \
    --transport canopen+socketcan://vcan0 ${duration:+--duration "$duration"} || rrc=1
  set -e
  echo "run-can-vm: results in $out (controller files and plant.csv in $out/run)"
  [ "$rc" -eq 0 ] && [ "$rrc" -eq 0 ]
}
if [ "$transport" = canopen ]; then
  run_canopen
  exit $?
fi
job="$name:$mode"
set +e
if ip link add dev vcanrun type vcan 2>/dev/null; then
  native_if=vcanrun
  ip link set vcanrun up
  echo "run-can-vm: this host has vcan: running natively on $native_if"
  JOBS=$job DURATION=$duration WATCHDOG=$watchdog IFACE=$native_if BIN=$sbin SCEN_DIR=$work/scen \
    OUT=$work/out sh tools/vm/can_run_guest.sh
  rc=$?
else
  command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 missing (tools/setup.sh installs it)"
  echo "run-can-vm: no CAN on this host: running $scenario ($mode) over socketcan://vcan0 in the VM"
  tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" --file "$sbin/harness_can" \
    --file "$work/scen:/work/scenarios" --script tools/vm/can_run_guest.sh --out "$work/out" \
    --timeout 900 --smp "$smp" --out-size 256M --env "JOBS=$job" --env "DURATION=$duration" \
    --env "WATCHDOG=$watchdog" --env IFACE=vcan0
  rc=$?
fi
set -e
src=$work/out/$name-$mode
[ -d "$src" ] || die "no results came back (exit status $rc)" 1
mkdir -p "$out"
cp -a "$src/." "$out/"
[ -f "$work/out/console.log" ] && cp "$work/out/console.log" "$out/"
set +e
"$py" -m robot_bench can-vm-check "$out"
crc=$?
rrc=0
if "$py" -m robot_bench timing-report "$out/run" --no-cyclictest --candump "$out/candump.log" >/dev/null 2>"$work/report.err"; then
  # the report's bus sections come from run/bus_load.json (robot-bench can-vm-check) and candump.log
  for sec in '## CAN bus load (bus_load.json)' '## CAN frames (candump -L log)'; do
    grep -qxF "$sec" "$out/run/report.md" || { echo "run-can-vm: report.md lacks '$sec'"; rrc=1; }
  done
  echo "run-can-vm: timing report $out/run/report.md (with the CAN bus load of bus_load.json and candump.log)"
  # the same report as make run: the control result and the control figures first
  "$py" -m robot_bench run-report "$out/run" --scenario "$scenario" --mode "$mode" --build "$build" \
    --transport socketcan://vcan0 ${duration:+--duration "$duration"} || rrc=1
else
  echo "run-can-vm: timing report not written: $(tail -1 "$work/report.err")"
fi
set -e
echo "run-can-vm: results in $out (controller files and plant.csv in $out/run)"
[ "$rc" -eq 0 ] && [ "$crc" -eq 0 ] && [ "$rrc" -eq 0 ] || exit 1
