# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_can_vm_run.sh and tools/run_can_vm.sh: the whole product over real
# SocketCAN. For each job "SCENARIO:MODE" of $JOBS (SCENARIO names $SCEN_DIR/SCENARIO.ini, MODE is
# lockstep or realtime; "SCENARIO:MODE:san" runs the sanitizer builds from $BIN_SAN into
# SCENARIO-MODE-san/), one after the other on $IFACE:
#   candump -d -L $IFACE > $OUT/SCENARIO-MODE/candump.log   (started first, stopped last, after it
#                                                        drained its socket: guest_lib.sh)
#   host_sim serve --link socketcan://$IFACE --mode MODE ... --out $OUT/SCENARIO-MODE/run
#   controller    --link socketcan://$IFACE --mode MODE --duration $DURATION --out (same folder)
#   lockstep only: harness_can (the in-process loop through the CAN codec) -> ref.csv, ref_plant.csv
# and job.env with the exit statuses and the wall time. Realtime: serve gets $DURATION + 2 s and
# is stopped with SIGINT once the controller has finished; both get --watchdog-periods $WATCHDOG
# (default 50, as `make run`: under TCG the 1 kHz wake-ups are 10-70 ms late, which trips the
# product's default of 3 periods at once and latches the output at zero).
# Environment: JOBS, DURATION (s; empty = the scenario's), WATCHDOG (periods), IFACE (vcan0), BIN
# (directory of the static binaries, default /work), BIN_SAN (default /work/san), SCEN_DIR
# (default /work/scenarios), OUT.
# Exit status: 0 if every program exited 0.
set -u
BIN=${BIN:-/work}
BIN_SAN=${BIN_SAN:-/work/san}
SCEN_DIR=${SCEN_DIR:-/work/scenarios}
IFACE=${IFACE:-vcan0}
DURATION=${DURATION-2}   # empty: the scenario's [sim] duration_s (realtime serve: until stopped)
WATCHDOG=${WATCHDOG:-50}
uptime_s() { cut -d' ' -f1 /proc/uptime 2>/dev/null || date +%s; }
. "$(dirname "$0")/guest_lib.sh"   # dump_start, dump_stop
overall=0
for job in $JOBS; do
  sc=${job%%:*}
  mode=${job#*:}
  B=$BIN
  d=$OUT/$sc-$mode
  case $mode in
    *:san) mode=${mode%:san}; B=$BIN_SAN; d=$OUT/$sc-$mode-san ;;
  esac
  mkdir -p "$d/run"
  dump_start "$d/candump.log"
  t0=$(uptime_s)
  dur='' dur_sim=''
  if [ -n "$DURATION" ]; then
    dur="--duration $DURATION"
    dur_sim="--duration $(echo "$DURATION" | awk '{print $1 + 2}')"
  fi
  if [ "$mode" = lockstep ]; then
    # shellcheck disable=SC2086
    "$B/host_sim" serve --scenario "$SCEN_DIR/$sc.ini" --link "socketcan://$IFACE" \
      --mode lockstep $dur --out "$d/run" --quiet > "$d/sim.txt" 2>&1 &
  else
    # shellcheck disable=SC2086
    "$B/host_sim" serve --scenario "$SCEN_DIR/$sc.ini" --link "socketcan://$IFACE" \
      --mode realtime $dur_sim --out "$d/run" \
      --watchdog-periods "$WATCHDOG" --quiet > "$d/sim.txt" 2>&1 &
  fi
  spid=$!
  wd=''
  [ "$mode" = realtime ] && wd="--watchdog-periods $WATCHDOG"
  # shellcheck disable=SC2086
  "$B/controller" --scenario "$SCEN_DIR/$sc.ini" --link "socketcan://$IFACE" --mode "$mode" \
    $dur --out "$d/run" --quiet $wd > "$d/ctl.txt" 2>&1
  crc=$?
  t1=$(uptime_s)
  if [ "$mode" = realtime ] || [ "$crc" -ne 0 ]; then
    sleep 0.2   # realtime: host_sim reads the controller's last commands before it stops
    kill -INT "$spid" 2>/dev/null
  fi
  wait "$spid"
  src=$?
  dump_stop
  refrc=0
  if [ "$mode" = lockstep ]; then
    # shellcheck disable=SC2086
    "$B/harness_can" --scenario "$SCEN_DIR/$sc.ini" $dur --log "$d/ref.csv" \
      --plant-log "$d/ref_plant.csv" > "$d/ref.txt" 2>&1
    refrc=$?
  fi
  secs=$(echo "$t1 $t0" | awk '{printf "%.2f", $1 - $2}')
  printf 'CTL_RC=%s\nSIM_RC=%s\nREF_RC=%s\nWALL_S=%s\n' "$crc" "$src" "$refrc" "$secs" > "$d/job.env"
  echo "job $sc $mode: controller $crc, host_sim $src, reference $refrc, $secs s"
  [ "$crc" -eq 0 ] && [ "$src" -eq 0 ] && [ "$refrc" -eq 0 ] || { overall=1; cat "$d/ctl.txt" "$d/sim.txt"; }
done
exit "$overall"
