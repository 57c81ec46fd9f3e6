# tests/integration/slcan_lib.sh - sourced after lcm_lib.sh by the scripts that run the controller
# and host_sim in lockstep over slcan://tcp through tests/integration/slcan_relay.py.
# slcan_lockstep DIR SCENARIO [RELAY-OPTION...]: the relay (its ports in DIR/ports, its stats in
# DIR/relay.json), `host_sim serve` and `controller` in lockstep on the scenario file, outputs in
# DIR; fails with one line unless all three exit 0. Needs $py, $relay and the pids array (the
# caller's cleanup kills what is left); sets slcan_wall_s to the controller's wall time.
slcan_lockstep() {
  local d=$1 s=$2 sc rp sp port_plant port_ctl t0
  shift 2
  sc=$(basename "$s" .ini)
  "$py" "$relay" "$d/ports" "$d/relay.json" "$@" >"$d/relay.out" 2>&1 &
  rp=$!; pids+=("$rp")
  for _ in $(seq 100); do [ -s "$d/ports" ] && break; sleep 0.05; done
  [ -s "$d/ports" ] || fail "$sc: the relay wrote no ports: $(cat "$d/relay.out")"
  read -r port_plant port_ctl <"$d/ports"
  "$B/host_sim" serve --scenario "$s" --mode lockstep --link "slcan://tcp:127.0.0.1:$port_plant" \
    --out "$d" --quiet 2>"$d/sim.err" &
  sp=$!; pids+=("$sp")
  t0=$(date +%s%N)
  "$B/controller" --scenario "$s" --mode lockstep --link "slcan://tcp:127.0.0.1:$port_ctl" \
    --out "$d" --quiet 2>"$d/ctl.err" || fail "$sc: controller exit $?: $(tail -3 "$d/ctl.err")"
  wait "$sp" || fail "$sc: host_sim serve exit $?: $(tail -3 "$d/sim.err")"
  wait "$rp" || fail "$sc: relay exit $?: $(cat "$d/relay.out")"
  slcan_wall_s=$(wall_s "$t0")
}
