#!/usr/bin/env bash
# sanitizer: long (make test-long runs it again with the ASan + UBSan binaries; the plain pass here
# already checks every scenario bit for bit)
# Authenticated CAN (#auth=KEYFILE, docs/wire.md "Authentication (CAN FD)") in lockstep over
# slcan:// equals the in-process loop with the CAN codec bit for bit, with garbage in the byte
# stream; a wrong key is refused and counted, never latched. No VM: `host_sim serve --mode
# lockstep` and `controller --mode lockstep` connect with slcan://tcp:127.0.0.1:PORT#auth=KEY to
# tests/integration/slcan_relay.py (its garbage as in test_slcan_link.sh). The reference is
# bin/harness_can (tools/vm/harness_can.c, every message through the classic codec): the
# authenticated FD frames CMD_A2 / STATE_A2 carry every field with the classic frames' widths and
# scaling (u int24 of 0.001, 16-bit Gray words, counts, stamps and cmd_seq mod 2^16, status 8
# bits), so the run must be the same bits, not merely close.
# For the scenarios test_slcan_link.sh runs (p8_11_gains_b, p8_11_gains_b_q, p8_6_q), checks:
#   - every program exits 0; plant.csv byte-identical to harness_can's plant log, and the app's
#     columns of ctl.csv string-identical to its log in every row, EXACT;
#   - every message travelled as one authenticated CAN FD line ('b', 2 joints): the bytes the relay
#     forwarded are, each way, the 7 characters of the adapter set-up + periods x (5 + 2 len + 1),
#     len 32 (STATE_A2) to the controller and 24 (CMD_A2) to the plant, EXACT (no classic frame);
#   - no frame refused by its MAC (bad_mac 0) or by E2E (rejected 0) at either end, EXACT; each
#     receiver's rx_errors within the relay's bounds of its garbage (as test_slcan_link.sh).
# Then every arm scenario (a [plant] of kind arm2) without a [faults] section (a scenario that
# injects losses, p8_11_loss5, is not meant to equal a lossless loop), the first ARM_S seconds
# (default 1: CI time), the same way without garbage: plant.csv byte-identical to harness_can's,
# the controller's columns string-identical, bad_mac 0 at both ends, EXACT.
# And once, the plant under another key (wrong_key; p8_11_gains_b): the simulator's start-up
# states (it publishes until a controller answers) are each refused by the controller's MAC and
# counted (1 <= ctl bad_mac <= the states the simulator sent: those sent before the controller
# connected are nobody's), none is taken (ctl received 0), no command is ever sent, and the
# controller stops after its --startup-timeout (1 s) with exit 1 and its one line naming the
# refusals ("N refused for a wrong MAC"); no security fault is latched for them (fault bits 0: a
# frame with a wrong tag is refused, not an alarm).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
source "$(dirname "$0")/slcan_lib.sh"
need_bins
san=; case $(basename "$build") in *san*) san=SAN=1 ;; esac
make --no-print-directory BUILD="$build" $san "$B/harness_can" >/dev/null || fail "cannot build $B/harness_can"
py=$top/.venv/bin/python
relay=$top/tests/integration/slcan_relay.py
cmpcols=$top/tests/integration/csv_cols_equal.py
work=$(mktemp -d "${TMPDIR:-/tmp}/slcan_auth.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; [ -n "${KEEP:-}" ] || rm -rf "$work"; }
trap cleanup EXIT
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/key"; echo >> "$work/key"
 od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/other.key"; echo >> "$work/other.key")
slcan_tail="#auth=$work/key"
# garbage after these line counts of each direction (one line a period each way)
at=(); for n in 150 300 450 600 750 900 1050 1200 1350 1500 1650 1800; do at+=(--garbage-at "$n"); done
n=0
for sc in p8_11_gains_b p8_11_gains_b_q p8_6_q; do
  s=scenarios/$sc.ini
  [ -f "$s" ] || continue
  d=$work/$sc; mkdir -p "$d"
  "$B/harness_can" --scenario "$s" --log "$d/ref.csv" --plant-log "$d/ref_plant.csv" --quiet ||
    fail "$sc: harness_can exit $?"
  slcan_lockstep "$d" "$s" "${at[@]}" --seed 5
  slcan_same_as_harness_can "$d" "$sc"
  "$py" - "$d" "$sc" <<'PY' || fail "$sc: see above"
import json, sys
d, sc = sys.argv[1], sys.argv[2]
c, s = json.load(open(f"{d}/controller-stats.json")), json.load(open(f"{d}/sim-stats.json"))
periods = sum(1 for _ in open(f"{d}/ref.csv")) - 1
relay = json.load(open(f"{d}/relay.json"))
chars = {"to_controller": 5 + 2 * 32 + 1, "to_plant": 5 + 2 * 24 + 1}  # STATE_A2, CMD_A2 lines
rx = {"to_controller": c["link"]["rx_errors"], "to_plant": s["link"]["rx_errors"]}
bad = {"ctl bad_mac": c["link"]["bad_mac"], "sim bad_mac": s["link_security"]["bad_mac"],
       "ctl rejected": c["link"]["rejected"], "sim rejected": s["link"]["rejected"]}
ok = periods > 1000 and not any(bad.values())
print(f"{sc}: {periods} periods, " + ", ".join(f"{k} {v}" for k, v in bad.items()))
for k, r in relay.items():
    want = 7 + periods * chars[k]
    inside = r["malformed_min"] <= rx[k] <= r["garbage_lines"] and r["blocks"] == 12
    print(f"{sc}: {k}: {r['bytes_forwarded']} bytes forwarded (want {want}: one authenticated FD "
          f"line of {chars[k]} characters a period){'' if r['bytes_forwarded'] == want else '  <-- WRONG'}; "
          f"rx_errors {rx[k]} in [{r['malformed_min']}, {r['garbage_lines']}]{'' if inside else '  <-- OUTSIDE'}")
    ok = ok and inside and r["bytes_forwarded"] == want
sys.exit(0 if ok else 1)
PY
  echo "$sc: identical to harness_can (controller outputs + plant) over authenticated slcan://tcp" \
       "with garbage, wall $slcan_wall_s s"
  n=$((n + 1))
done
[ "$n" -gt 0 ] || fail "no scenario found"

arm_s=${ARM_S:-1}
slcan_args=(--duration "$arm_s")
m=0
for s in $(grep -l '^kind *= *arm2' scenarios/*.ini); do
  grep -q '^\[faults\]' "$s" && continue
  sc=$(basename "$s" .ini)
  d=$work/arm_$sc; mkdir -p "$d"
  "$B/harness_can" --scenario "$s" --duration "$arm_s" --log "$d/ref.csv" --plant-log "$d/ref_plant.csv" \
    --quiet || fail "$sc: harness_can exit $?"
  slcan_lockstep "$d" "$s"
  slcan_same_as_harness_can "$d" "$sc"
  bad=$(json "$d/controller-stats.json" 'd["link"]["bad_mac"] + d["link"]["rejected"]')
  bad=$((bad + $(json "$d/sim-stats.json" 'd["link_security"]["bad_mac"] + d["link"]["rejected"]')))
  [ "$bad" -eq 0 ] || fail "$sc: $bad frames refused (MAC or E2E)"
  m=$((m + 1))
done
[ "$m" -gt 10 ] || fail "only $m arm scenarios found"
unset slcan_args
echo "every arm scenario ($m, ${arm_s} s each): identical to harness_can over authenticated slcan://tcp"

d=$work/wrong_key; mkdir -p "$d"; s=scenarios/p8_11_gains_b.ini
slcan_relay_start "$d" wrong_key
"$B/host_sim" serve --scenario "$s" --mode lockstep --duration 0.3 \
  --link "slcan://tcp:127.0.0.1:$port_plant#auth=$work/other.key" --out "$d" --quiet 2>"$d/sim.err" &
sp=$!; pids+=("$sp")
rc=0
"$B/controller" --scenario "$s" --mode lockstep --duration 0.3 --startup-timeout 1 \
  --link "slcan://tcp:127.0.0.1:$port_ctl#auth=$work/key" --out "$d" --quiet 2>"$d/ctl.err" || rc=$?
kill -INT "$sp" 2>/dev/null || true
wait "$sp" 2>/dev/null || true
wait "$rp" 2>/dev/null || true
[ "$rc" -eq 1 ] || fail "wrong_key: controller exit $rc, want 1: $(tail -2 "$d/ctl.err")"
grep -q "refused for a wrong MAC" "$d/ctl.err" || fail "wrong_key: no refusal line: $(cat "$d/ctl.err")"
"$py" - "$d" <<'PY' || fail "wrong_key: see above"
import json, sys
d = sys.argv[1]
c, s = json.load(open(f"{d}/controller-stats.json")), json.load(open(f"{d}/sim-stats.json"))
bad, sent = c["link"]["bad_mac"], s["link"]["sent"]
ok = 1 <= bad <= sent and c["link"]["received"] == 0 and c["link"]["sent"] == 0 and c["fault_bits"] == 0
print(f"wrong_key: the simulator sent {sent} states, the controller refused {bad} by their MAC, took "
      f"{c['link']['received']}, sent {c['link']['sent']} commands; fault bits 0x{c['fault_bits']:02x}")
sys.exit(0 if ok else 1)
PY
echo "test_slcan_auth_link: PASS ($n scenarios with garbage, $m arm scenarios, wrong key refused)"
