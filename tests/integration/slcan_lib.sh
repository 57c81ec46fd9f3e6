# tests/integration/slcan_lib.sh - sourced after lcm_lib.sh by the scripts that run the controller
# and host_sim in lockstep over slcan://tcp through tests/integration/slcan_relay.py.
# slcan_lockstep DIR SCENARIO [RELAY-OPTION...]: the relay (its ports in DIR/ports, its stats in
# DIR/relay.json), `host_sim serve` and `controller` in lockstep on the scenario file, outputs in
# DIR; fails with one line unless all three exit 0. Needs $py, $relay and the pids array (the
# caller's cleanup kills what is left); sets slcan_wall_s to the controller's wall time.
# slcan_tail (optional): appended to both URLs, e.g. "#auth=KEYFILE"; slcan_args (optional
# array): more options for both programs, e.g. (--duration 1).

# slcan_relay_start DIR NAME [RELAY-OPTION...]: the relay in the background (rp, in pids), its
# two ports read into port_plant and port_ctl; fails with one line naming NAME when it wrote none.
slcan_relay_start() {
  local d=$1 what=$2
  shift 2
  "$py" "$relay" "$d/ports" "$d/relay.json" "$@" >"$d/relay.out" 2>&1 &
  rp=$!; pids+=("$rp")
  for _ in $(seq 100); do [ -s "$d/ports" ] && break; sleep 0.05; done
  [ -s "$d/ports" ] || fail "$what: the relay wrote no ports: $(cat "$d/relay.out")"
  read -r port_plant port_ctl <"$d/ports"
}

# slcan_same_as_harness_can DIR NAME: DIR's plant.csv byte-identical to harness_can's plant log
# DIR/ref_plant.csv and the app's columns of ctl.csv string-identical to its log DIR/ref.csv
# (needs $cmpcols), else one line naming NAME.
slcan_same_as_harness_can() {
  local d=$1 sc=$2
  cmp -s "$d/plant.csv" "$d/ref_plant.csv" ||
    fail "$sc: plant.csv differs from harness_can's plant log: $(cmp "$d/plant.csv" "$d/ref_plant.csv" 2>&1 | head -1)"
  "$py" "$cmpcols" "$d/ref.csv" "$d/ctl.csv" t_s:%.3f q_d1_rad q_d2_rad qm1_rad qm2_rad qd1_rad_s \
    qd2_rad_s u1 u2 mode1 mode2 fault >"$d/cmp" || fail "$sc: ctl.csv differs from harness_can: $(cat "$d/cmp")"
}
slcan_lockstep() {
  local d=$1 s=$2 sc sp t0
  shift 2
  sc=$(basename "$s" .ini)
  slcan_relay_start "$d" "$sc" "$@"
  "$B/host_sim" serve --scenario "$s" --mode lockstep --link "slcan://tcp:127.0.0.1:$port_plant${slcan_tail:-}" \
    ${slcan_args[@]+"${slcan_args[@]}"} --out "$d" --quiet 2>"$d/sim.err" &
  sp=$!; pids+=("$sp")
  t0=$(date +%s%N)
  "$B/controller" --scenario "$s" --mode lockstep --link "slcan://tcp:127.0.0.1:$port_ctl${slcan_tail:-}" \
    ${slcan_args[@]+"${slcan_args[@]}"} --out "$d" --quiet 2>"$d/ctl.err" || fail "$sc: controller exit $?: $(tail -3 "$d/ctl.err")"
  wait "$sp" || fail "$sc: host_sim serve exit $?: $(tail -3 "$d/sim.err")"
  wait "$rp" || fail "$sc: relay exit $?: $(cat "$d/relay.out")"
  slcan_wall_s=$(wall_s "$t0")
}
