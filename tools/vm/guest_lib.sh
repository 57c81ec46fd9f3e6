# tools/vm/guest_lib.sh - sourced by the guest scripts (tools/vm/can_*_guest.sh), in the VM from
# /vm/guest_lib.sh (tools/vm/run.sh copies it next to the script), natively from tools/vm/.
# Needs IFACE. Defines:
#   dump_start LOG [candump options]  candump -d -L -r 8 MiB on $IFACE into LOG (stderr LOG.err),
#                                     in the background; returns once its socket is registered
#   dump_stop                         for after the programs on the bus have exited: waits until
#                                     candump has drained its socket (LOG unchanged for 0.6 s, at
#                                     most 30 s), then SIGINT and wait
# Why the drain: on the 1-vCPU guest the SCHED_FIFO controller and simulator can starve candump
# (SCHED_OTHER) during a realtime run, so its socket may hold a backlog when they stop. With a
# fixed 0.3 s before SIGINT, one CI run's log came up 766 state frames short of what the simulator
# sent (not reproduced since; the cause, a cut drain or socket drops, is inferred). -d makes
# candump write a "DROPCOUNT:" line if its socket overflows (robot-bench can-decode counts it as
# monitor_dropped), so the two causes are told apart and the checks name the second one.
dump_start() {
  dump_log=$1; shift
  candump "$@" -d -L -r 8388608 "$IFACE" > "$dump_log" 2> "$dump_log.err" &
  dump_pid=$!
  _i=0
  until grep -v 'no entry' /proc/net/can/rcvlist_all 2>/dev/null | grep -qw "$IFACE"; do
    _i=$((_i + 1)); [ "$_i" -le 200 ] || { echo "candump did not start"; exit 1; }; sleep 0.05
  done
}
dump_stop() {
  _n=-1 _same=0 _i=0
  while [ "$_same" -lt 3 ] && [ "$_i" -lt 150 ]; do
    sleep 0.2
    _m=$(wc -c < "$dump_log")
    if [ "$_m" = "$_n" ]; then _same=$((_same + 1)); else _same=0; _n=$_m; fi
    _i=$((_i + 1))
  done
  [ "$_same" -ge 3 ] || echo "candump still writing after 30 s: stopped anyway (its log may be cut)"
  kill -INT "$dump_pid"
  wait "$dump_pid"
}
