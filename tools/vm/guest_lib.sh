# tools/vm/guest_lib.sh - sourced by the guest scripts (tools/vm/can_*_guest.sh), in the VM from
# /vm/guest_lib.sh (tools/vm/run.sh copies it next to the script), natively from tools/vm/.
# Needs IFACE. Defines:
#   dump_start LOG [candump options]  candump -d -L -r 8 MiB on $IFACE into LOG (stderr LOG.err),
#                                     in the background; returns once its socket is registered
#   dump_stop                         for after the programs on the bus have exited: waits until
#                                     candump has drained its socket (LOG unchanged for 0.6 s, at
#                                     most 30 s), then SIGINT and wait
# Why the drain: on the 1-vCPU guest the SCHED_FIFO controller and simulator starve candump
# (SCHED_OTHER) for most of a realtime run, so its socket holds a backlog when they stop; a fixed
# 0.3 s before SIGINT once cut 766 frames off the log. -d makes candump write a "DROPCOUNT:" line
# if its socket ever overflows (tools/can_decode.py counts it as monitor_dropped: the log is then
# incomplete, and the checks say so instead of miscounting).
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
