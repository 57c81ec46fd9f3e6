# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_canopen_vm.sh, test_canopen_conformance.sh and tools/run_can_vm.sh
# (make run-can-vm TRANSPORT=canopen+socketcan): the controller as CANopen master and `host_sim
# serve` as two CiA 402 drives over canopen+socketcan://$IFACE (docs/canopen.md). For each job
# "SCENARIO[:RATED_NM]" of $JOBS (SCENARIO names $SCEN_DIR/SCENARIO.ini; RATED_NM the master's
# 0x6076, default 200 N m), one after the other, in $MODE (lockstep, the default, or realtime):
#   candump -d -L $IFACE > $OUT/SCENARIO/candump.log   (started first, drained and stopped last)
#   host_sim serve --link canopen+socketcan://$IFACE ... --out $OUT/SCENARIO/run
#   controller     --link canopen+socketcan://$IFACE?hb_timeout_ms=1000... --out $OUT/SCENARIO/run
# and $OUT/SCENARIO/job.env with the exit statuses. Heartbeats are watched with 1 s both ways
# (hb_timeout_ms): on the 1-vCPU TCG guest a process may wait longer than 50 ms for the CPU. The
# simulator gets --duration 3600 and SIGINT once the controller has finished (the start-up's
# SYNCs step it too); realtime: both get --watchdog-periods $WATCHDOG (default 50, as make run).
# Environment: JOBS, MODE, DURATION (s; empty: the scenario's), WATCHDOG, IFACE (vcan0), BIN (the
# static binaries, default /work), SCEN_DIR (default /work/scenarios), OUT.
# Exit status: 0 if every program exited 0.
set -u
BIN=${BIN:-/work}
SCEN_DIR=${SCEN_DIR:-/work/scenarios}
IFACE=${IFACE:-vcan0}
MODE=${MODE:-lockstep}
WATCHDOG=${WATCHDOG:-50}
DURATION=${DURATION:-}
. "$(dirname "$0")/guest_lib.sh"   # dump_start, dump_stop
overall=0
for job in $JOBS; do
  sc=${job%%:*}
  rated=''
  [ "$sc" != "$job" ] && rated="&rated_nm=${job#*:}"
  d=$OUT/$sc
  mkdir -p "$d/run"
  dump_start "$d/candump.log"
  wd='' dur=''
  [ "$MODE" = realtime ] && wd="--watchdog-periods $WATCHDOG"
  [ -n "$DURATION" ] && dur="--duration $DURATION"
  # shellcheck disable=SC2086
  "$BIN/host_sim" serve --scenario "$SCEN_DIR/$sc.ini" --mode "$MODE" --duration 3600 --quiet \
    --link "canopen+socketcan://$IFACE" --out "$d/run" $wd 2> "$d/sim.err" &
  sp=$!
  # shellcheck disable=SC2086
  "$BIN/controller" --scenario "$SCEN_DIR/$sc.ini" --mode "$MODE" --quiet --startup-timeout 20 \
    --link "canopen+socketcan://$IFACE?hb_timeout_ms=1000$rated" --out "$d/run" $wd $dur \
    2> "$d/ctl.err"
  crc=$?
  sleep 0.3
  kill -INT "$sp"
  wait "$sp"
  src=$?
  dump_stop
  echo "ctl_rc=$crc sim_rc=$src" > "$d/job.env"
  echo "job $sc: $(cat "$d/job.env")"
  [ "$crc" -eq 0 ] && [ "$src" -eq 0 ] || { overall=1; tail -3 "$d/ctl.err" "$d/sim.err"; }
done
exit "$overall"
