#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# Lockstep over slcan:// equals the in-process loop with the CAN codec bit for bit, with garbage
# in the byte stream. No VM, no CAN interface: `host_sim serve --mode lockstep` and `controller
# --mode lockstep` both connect with slcan://tcp:127.0.0.1:PORT to tests/integration/
# slcan_relay.py, which forwards the bytes both ways and, in each direction, inserts at line
# boundaries an overlong line, a frame with bad hex, a frame whose length disagrees with its
# dlc, a line with bytes above 0x7F, an unknown command and 10,000 pseudo-random bytes (twice
# each). The reference is bin/harness_can (tools/vm/harness_can.c): harness_step with every state
# and command through the same codec, so u is rounded to the DBC's 0.001 as over the link.
# Checks, for each scenario (float and Q16.16 servo, Q16.16 joint law):
#   - every program exits 0;
#   - plant.csv is byte-identical to harness_can's plant log (%.17g of the true plant state: any
#     difference in any input of any period shows), EXACT;
#   - the app's columns of ctl.csv (q_d, qm, qd, u, mode, fault; t_s as the same %.3f label) are
#     string-identical to harness_can's log in every row, EXACT (lockstep is deterministic and the
#     garbage cuts no frame, so it must change nothing);
#   - no frame rejected by E2E (the garbage is no frame of ours), EXACT;
#   - each receiver's rx_errors (the malformed lines it dropped, link.h) lies between the
#     relay's count of garbage lines that are malformed whatever else they are and the count of
#     all garbage lines it inserted (a short printable line of the random bytes can be a valid
#     adapter command or answer, which is not an error); the bound is exact at both ends.
# And once: host_sim serve stops after 300 periods (it closes its end) while the controller wants
# 1000: the link then times out as a silent bus, so the controller's lockstep watchdog trips on
# the command of cycle 300 (watchdog_cycle 300, one watchdog event, exit 1), as over LCM and CAN,
# and not a link error.
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
source "$(dirname "$0")/slcan_lib.sh"
need_bins
san=; case $(basename "$build") in *san*) san=SAN=1 ;; esac
make --no-print-directory BUILD="$build" $san "$B/harness_can" >/dev/null || fail "cannot build $B/harness_can"
py=$top/.venv/bin/python
relay=$top/tests/integration/slcan_relay.py
cmpcols=$top/tests/integration/csv_cols_equal.py
work=$(mktemp -d "${TMPDIR:-/tmp}/slcan_link.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
# garbage after these line counts of each direction (commands: 2 lines a period, states: 4)
at=(); for n in 300 600 900 1200 1500 1800 2100 2400 2700 3000 3300 3600; do at+=(--garbage-at "$n"); done
n=0
for sc in p8_11_gains_b p8_11_gains_b_q p8_6_q; do
  s=scenarios/$sc.ini
  [ -f "$s" ] || continue
  d=$work/$sc; mkdir -p "$d"
  "$B/harness_can" --scenario "$s" --log "$d/ref.csv" --plant-log "$d/ref_plant.csv" --quiet ||
    fail "$sc: harness_can exit $?"
  slcan_lockstep "$d" "$s" "${at[@]}" --seed 7
  slcan_same_as_harness_can "$d" "$sc"
  rows=$(($(wc -l <"$d/ref.csv") - 1))
  [ "$rows" -gt 1000 ] || fail "$sc: only $rows rows"
  rej=$(json "$d/controller-stats.json" 'd["link"]["rejected"] + d["link"]["e2e"]["wrong_crc"]')
  [ "$rej" -eq 0 ] || fail "$sc: $rej frames rejected by E2E"
  rej=$(json "$d/sim-stats.json" 'd["link"]["rejected"]')
  [ "$rej" -eq 0 ] || fail "$sc: host_sim rejected $rej frames"
  "$py" - "$d" "$sc" <<'EOF' || fail "$sc: malformed lines miscounted"
import json, sys
d, sc = sys.argv[1], sys.argv[2]
relay = json.load(open(f"{d}/relay.json"))
got = {"to_controller": json.load(open(f"{d}/controller-stats.json"))["link"]["rx_errors"],
       "to_plant": json.load(open(f"{d}/sim-stats.json"))["link"]["rx_errors"]}
ok = True
for k, r in relay.items():
    inside = r["malformed_min"] <= got[k] <= r["garbage_lines"]
    print(f"{sc}: {k}: {r['blocks']} garbage blocks, {r['garbage_lines']} garbage lines "
          f"({r['malformed_min']} surely malformed), receiver counted rx_errors {got[k]}"
          f"{'' if inside else '  <-- OUTSIDE the bound'}")
    ok = ok and inside and r["blocks"] == 12
sys.exit(0 if ok else 1)
EOF
  echo "$sc: $rows periods identical to harness_can (controller outputs + plant) over slcan://tcp" \
       "with garbage, lockstep resends $(json "$d/controller-stats.json" 'd["lockstep_resends"]')," \
       "wall $slcan_wall_s s"
  n=$((n + 1))
done
[ "$n" -gt 0 ] || fail "no scenario found"

d=$work/hangup; mkdir -p "$d"; s=scenarios/p8_11_gains_b.ini
slcan_relay_start "$d" hang-up
"$B/host_sim" serve --scenario "$s" --mode lockstep --duration 0.3 \
  --link "slcan://tcp:127.0.0.1:$port_plant" --out "$d" --quiet 2>"$d/sim.err" &
sp=$!; pids+=("$sp")
rc=0
"$B/controller" --scenario "$s" --mode lockstep --duration 1 --link "slcan://tcp:127.0.0.1:$port_ctl" \
  --out "$d" --quiet 2>"$d/ctl.err" || rc=$?
wait "$sp" || fail "hang-up: host_sim serve exit $?"
wait "$rp" || fail "hang-up: relay exit $?"
[ "$rc" -eq 1 ] || fail "hang-up: controller exit $rc, want 1 (watchdog): $(cat "$d/ctl.err")"
grep -q "(watchdog)" "$d/ctl.err" || fail "hang-up: no watchdog line: $(cat "$d/ctl.err")"
wd=$(json "$d/controller-stats.json" '(d["watchdog_events"], d["watchdog_cycle"])')
[ "$wd" = "(1, 300)" ] || fail "hang-up: watchdog_events, watchdog_cycle = $wd, want (1, 300)"
echo "hang-up: host_sim gone after 300 periods: controller watchdog at cycle 300, exit 1"
echo "test_slcan_link: PASS ($n scenarios)"
