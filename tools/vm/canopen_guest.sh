# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_canopen_vm.sh: the controller as CANopen master and `host_sim serve` as
# two CiA 402 drives over canopen+socketcan://$IFACE (docs/canopen.md), lockstep, on
# $SCEN_DIR/$SCENARIO.ini, while candump -L logs the bus:
#   candump -d -L $IFACE > $OUT/candump.log   (started first, drained and stopped last)
#   host_sim serve --link canopen+socketcan://$IFACE --mode lockstep ... --out $OUT/sim
#   controller     --link canopen+socketcan://$IFACE --mode lockstep ... --out $OUT/ctl
# and $OUT/job.env with the exit statuses. Heartbeats are watched with 1 s both ways
# (hb_timeout_ms): on the 1-vCPU TCG guest a process may wait longer than 50 ms for the CPU. The simulator gets --duration 3600 and SIGINT once the
# controller has finished (the start-up's SYNCs step it too).
# Environment: SCENARIO, IFACE (vcan0), BIN (the static binaries, default /work), SCEN_DIR
# (default /work/scenarios), OUT. Exit status: 0 if both programs exited 0.
set -u
BIN=${BIN:-/work}
SCEN_DIR=${SCEN_DIR:-/work/scenarios}
IFACE=${IFACE:-vcan0}
. "$(dirname "$0")/guest_lib.sh"   # dump_start, dump_stop
sc=$SCEN_DIR/$SCENARIO.ini
mkdir -p "$OUT"
dump_start "$OUT/candump.log"
"$BIN/host_sim" serve --scenario "$sc" --mode lockstep --duration 3600 --quiet \
  --link "canopen+socketcan://$IFACE" --out "$OUT/sim" 2> "$OUT/sim.err" &
sp=$!
"$BIN/controller" --scenario "$sc" --mode lockstep --quiet --startup-timeout 20 \
  --link "canopen+socketcan://$IFACE?hb_timeout_ms=1000" --out "$OUT/ctl" 2> "$OUT/ctl.err"
crc=$?
sleep 0.3
kill -INT "$sp"
wait "$sp"
src=$?
dump_stop
echo "ctl_rc=$crc sim_rc=$src" > "$OUT/job.env"
cat "$OUT/job.env"
[ "$crc" -eq 0 ] && [ "$src" -eq 0 ]
