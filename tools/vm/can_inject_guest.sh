# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_can_vm_inject.sh. Two runs on $IFACE, one after the other:
#
# inject/  lockstep, fault injection on BOTH CAN send paths (states and commands):
#   candump -d -L $IFACE > inject/candump.log        (started first, stopped last, drained:
#                                                    guest_lib.sh)
#   controller --mode lockstep --duration $DURATION --watchdog-periods 10
#              [--inject $CMD_INJECT --inject-seed $CMD_SEED --inject-delay $CMD_DELAY]
#                                                    (started first: it sees every state frame;
#                                                    no --inject when CMD_INJECT is empty)
#   host_sim serve --mode lockstep --duration $DURATION --inject $INJECT --inject-seed $SEED
# down/    realtime, the interface taken down and brought back:
#   candump -D -d -L $IFACE > down/candump.log       (-D: survive the interface going down)
#   host_sim serve --mode realtime --duration $RT_DURATION+0.5 --watchdog-periods $WATCHDOG
#   controller --mode realtime --duration $RT_DURATION --watchdog-periods $WATCHDOG
#   at $DOWN_AT s after the controller started: /usr/local/bin/ip link set $IFACE down;
#   $UP_AFTER s later: ip link set $IFACE up; $CLEAR_AFTER s later: kill -USR1 controller
#   (the explicit fault clear); $HOLD_AFTER s later SIGTERM to the controller (a clean stop, files
#   written), 0.5 s after its exit SIGTERM to the simulator. The run ends on these events, not on
#   a fixed length: under TCG on a loaded host each ip(8) or sleep can take a second longer than
#   asked, and a fixed 5 s run once ended before the clear. RT_DURATION is only a cap (if it is
#   reached first the script says so and the host's checks fail). events.env: uptime stamps of
#   start, down, up, clear and stop.
# Each run writes job.env (exit statuses). Exit status: 0 if every program exited 0.
# Environment: IFACE (vcan0), BIN (/work), SCEN (/work/scenarios/p8_11_gains_b.ini), OUT, DURATION,
# INJECT, SEED, CMD_INJECT (''), CMD_SEED (5), CMD_DELAY (3), RT_DURATION, WATCHDOG, DOWN_AT,
# UP_AFTER, CLEAR_AFTER, HOLD_AFTER (1.5).
set -u
BIN=${BIN:-/work}
SCEN=${SCEN:-/work/scenarios/p8_11_gains_b.ini}
IFACE=${IFACE:-vcan0}
IP=/usr/local/bin/ip
[ -x "$IP" ] || IP=ip   # native run: the host's iproute2
uptime_s() { cut -d' ' -f1 /proc/uptime; }
. "$(dirname "$0")/guest_lib.sh"   # dump_start, dump_stop
overall=0

# ---------------------------------------------------------------- inject (lockstep)
d=$OUT/inject
mkdir -p "$d/run"
dump_start "$d/candump.log"
set --
[ -n "${CMD_INJECT:-}" ] && set -- --inject "$CMD_INJECT" --inject-seed "${CMD_SEED:-5}" --inject-delay "${CMD_DELAY:-3}"
"$BIN/controller" --scenario "$SCEN" --link "socketcan://$IFACE" --mode lockstep \
  --duration "$DURATION" --watchdog-periods 10 --out "$d/run" --quiet "$@" > "$d/ctl.txt" 2>&1 &
cpid=$!
sleep 0.3   # the controller's socket is bound before the first state frame is sent
"$BIN/host_sim" serve --scenario "$SCEN" --link "socketcan://$IFACE" --mode lockstep \
  --duration "$DURATION" --inject "$INJECT" --inject-seed "$SEED" --out "$d/run" --quiet > "$d/sim.txt" 2>&1
src=$?
wait "$cpid"
crc=$?
dump_stop
printf 'CTL_RC=%s\nSIM_RC=%s\n' "$crc" "$src" > "$d/job.env"
echo "inject: controller $crc, host_sim $src"
[ "$crc" -eq 0 ] && [ "$src" -eq 0 ] || { overall=1; cat "$d/ctl.txt" "$d/sim.txt"; }

# ---------------------------------------------------------------- down (realtime)
d=$OUT/down
mkdir -p "$d/run"
dump_start "$d/candump.log" -D
"$BIN/host_sim" serve --scenario "$SCEN" --link "socketcan://$IFACE" --mode realtime \
  --duration "$(echo "$RT_DURATION" | awk '{print $1 + 0.5}')" --watchdog-periods "$WATCHDOG" \
  --out "$d/run" --quiet > "$d/sim.txt" 2>&1 &
spid=$!
"$BIN/controller" --scenario "$SCEN" --link "socketcan://$IFACE" --mode realtime \
  --duration "$RT_DURATION" --watchdog-periods "$WATCHDOG" --out "$d/run" --quiet > "$d/ctl.txt" 2>&1 &
cpid=$!
t_start=$(uptime_s)
sleep "$DOWN_AT"
"$IP" link set "$IFACE" down
t_down=$(uptime_s)
sleep "$UP_AFTER"
"$IP" link set "$IFACE" up
t_up=$(uptime_s)
sleep "$CLEAR_AFTER"
kill -0 "$cpid" 2>/dev/null ||
  echo "down: the controller ended before the clear (RT_DURATION $RT_DURATION s cap reached: this VM is too slow for it)"
kill -USR1 "$cpid"
t_clear=$(uptime_s)
sleep "${HOLD_AFTER:-1.5}"
kill -TERM "$cpid" 2>/dev/null
t_stop=$(uptime_s)
wait "$cpid"
crc=$?
sleep 0.5
kill -TERM "$spid" 2>/dev/null
wait "$spid"
src=$?
dump_stop
printf 'T_START=%s\nT_DOWN=%s\nT_UP=%s\nT_CLEAR=%s\nT_STOP=%s\n' "$t_start" "$t_down" "$t_up" "$t_clear" "$t_stop" > "$d/events.env"
printf 'CTL_RC=%s\nSIM_RC=%s\n' "$crc" "$src" > "$d/job.env"
"$IP" -s link show "$IFACE" > "$d/iface.txt" 2>&1
echo "down: controller $crc, host_sim $src; start $t_start down $t_down up $t_up clear $t_clear stop $t_stop"
[ "$crc" -eq 0 ] && [ "$src" -eq 0 ] || { overall=1; cat "$d/ctl.txt" "$d/sim.txt"; }
exit "$overall"
