#!/usr/bin/env bash
# Authenticated CAN FD and the second-plant check over real SocketCAN, in the CAN test VM
# (tools/vm/run.sh; natively where the host kernel has vcan). One boot, two parts (the VM is slow
# under TCG: each part short):
#   - authentication, J = 1, 2, 3, 4: `candump -L` logs vcan0 while tests/msgs/link_pingpong.c
#     (static, as test_vcan_fd_vm.sh builds it) runs EXCHANGES exchanges paced at 1 kHz over
#     socketcan://vcan0#auth=KEY --joints J (a key of 32 random bytes made in the guest, mode
#     0600): it must PASS (every command and state checked field by field, none rejected); on the
#     host every logged frame must be the authenticated CMD_A<J> / STATE_A<J> of
#     msgs/robot_fd.dbc (two joints too: no classic frame), with a valid E2E CRC over the bytes
#     before the tag, counter + 1 mod 16 per id, the ping-pong's values, and the tag the key gives
#     (tests/integration/fd_log_check.py --key: the tag rebuilt in Python from its definition); at
#     least EXCHANGES frames of each; and its bus load is measured as test_vcan_fd_vm.sh does
#     (robot_bench/can_busload.py analyse_fd, exact stuffing), printed per J next to the computed
#     worst case, which it must not exceed (can_fd_auth_period_ns: the worst case is an upper
#     bound of every frame's exact bit count);
#   - the second-plant check (classic frames, no auth): `controller` and `host_sim serve` in
#     lockstep on Problem 8.11 (gains B) for 1.5 s over socketcan://vcan0, and 0.5 s in a second
#     `host_sim serve` on the same bus for 0.3 s: the first simulator hears the second's state
#     frames (a raw socket never returns its own, so every state frame it reads is another node's:
#     sim foreign_states >= 1), flags its own states, and the controller latches
#     APP_FAULT_SECOND_PLANT (0x20) once (second_plant events == 1), first among its faults (the
#     first faulted row of ctl.csv has 0x20);
#   - and on vcan1 set to classic CAN (mtu 16), opening 2 joints with #auth= must fail (exit 2) with
#     the one line saying the tag needs CAN FD frames, EXACT.
# Guest side: tools/vm/can_auth_guest.sh. Environment: BUILD_DIR (default build), EXCHANGES
# (default 300), VCAN_FORCE_VM=1.
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
exchanges=${EXCHANGES:-300}
scen=p8_11_gains_b

bin=$build/vm
mkdir -p "$bin"
vm_build_pingpong "$bin/fd_link_pingpong"
make --no-print-directory BUILD="$build" static-can >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; fail "make static-can failed"; }
cp "$build/static/bin/controller" "$build/static/bin/host_sim" "$bin/"

out=$work/out
mkdir -p "$out"
if vm_try_native vcanauth; then
  echo "$name: host kernel has vcan: running natively on $native_if"
  mode=native
  D=$work/d; mkdir -p "$D"
  cp "$bin/fd_link_pingpong" "$bin/controller" "$bin/host_sim" "scenarios/$scen.ini" "$D/"
  set +e
  D=$D OUT=$out IFACE=$native_if EXCHANGES=$exchanges SCEN=$scen sh tools/vm/can_auth_guest.sh | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
else
  mode=vm
  vm_need_vm
  set +e
  tools/vm/run.sh --file "$bin/fd_link_pingpong:/work/fd_link_pingpong" \
    --file "$bin/controller:/work/controller" --file "$bin/host_sim:/work/host_sim" \
    --file "scenarios/$scen.ini:/work/$scen.ini" --script tools/vm/can_auth_guest.sh \
    --out "$out" --timeout 300 --env IFACE=vcan0 --env EXCHANGES="$exchanges" \
    --env SCEN="$scen" 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
fi
[ -s "$out/auth.env" ] || fail "no results came back ($mode, exit $rc)"
# shellcheck disable=SC1090,SC1091
. "$out/auth.env"
for j in 1 2 3 4; do
  v=PINGPONG_RC_J$j
  [ "${!v:-x}" = 0 ] && grep -q 'link_pingpong: PASS' "$out/pingpong_j$j.txt" \
    || fail "authenticated ping-pong with $j joints failed: $(tail -3 "$out/pingpong_j$j.txt" 2>/dev/null)"
done
[ "$rc" -eq 0 ] || fail "guest script exited $rc ($mode)"
for j in 1 2 3 4; do
  PYTHONPATH=$top/tools${PYTHONPATH:+:$PYTHONPATH} "$py" tests/integration/fd_log_check.py \
    "$out/candump_j$j.log" --joints "$j" --key "$out/key" --json "$out/bus_load_j$j.json" \
    || fail "the authenticated $j-joint log does not check out"
done
PYTHONPATH=$top/tools${PYTHONPATH:+:$PYTHONPATH} "$py" - "$out" "$exchanges" <<'PY' || fail "see above"
import json, sys
from robot_bench import can_busload  # noqa: F401 (the analysis fd_log_check ran)
out, exchanges = sys.argv[1], int(sys.argv[2])
ok = True
for j in (1, 2, 3, 4):
    r = json.load(open(f"{out}/bus_load_j{j}.json"))
    enough = r["commands"] >= exchanges and r["states"] >= exchanges
    print(f"auth, {j} joint{'s' if j > 1 else ''}: CMD_A{j} {r['cmd_len']} + STATE_A{j} {r['state_len']} "
          f"bytes, {r['frames']} frames; per period {r['ns_per_period']['exact'] / 1e3:.1f} us exact "
          f"(nominal {r['ns_per_period']['nominal'] / 1e3:.1f}, worst {r['ns_per_period']['worst'] / 1e3:.1f}) "
          f"= {r['load_pct_at_1khz']['exact']:.1f} % of the bus at 1 kHz"
          + ("" if enough else "  <-- fewer frames than exchanges"))
    ok = ok and enough and r["ns_per_period"]["exact"] <= r["ns_per_period"]["worst"]
sys.exit(0 if ok else 1)
PY
want="socketcan: #auth= needs CAN FD frames (the tag does not fit in a classic frame's 8 bytes), and vcan1 is classic CAN (MTU 16, not CANFD_MTU 72)"
[ "${REFUSAL_RC:-x}" = 2 ] || fail "#auth= on a classic vcan exited ${REFUSAL_RC:-?}, want 2"
[ "$(cat "$out/refusal.txt")" = "$want" ] || fail "refusal line: $(cat "$out/refusal.txt")"
echo "$name: classic vcan1 with #auth=: $want"
[ "${SP_CTL_RC:-x}" != x ] || fail "the second-plant run did not finish"
"$py" - "$out" <<'PY' || fail "the second plant over real SocketCAN: see above"
import csv, json, sys
out = sys.argv[1]
c = json.load(open(f"{out}/sp/controller-stats.json"))
s = json.load(open(f"{out}/sp/sim-stats.json"))
first = next((int(r["fault"]) for r in csv.DictReader(open(f"{out}/sp/ctl.csv")) if int(r["fault"])), 0)
sp = c["second_plant"]
ok = sp["events"] == 1 and c["fault_bits"] & 0x20 and first & 0x20 and s["link_security"]["foreign_states"] >= 1
print(f"second plant over socketcan://: the first simulator heard {s['link_security']['foreign_states']} "
      f"foreign states and flagged {s['link_security']['flagged_states']} of its own; the controller "
      f"latched 0x20 {sp['events']} time(s) (first fault 0x{first:02x}, fault bits 0x{c['fault_bits']:02x}; "
      f"foreign {sp['foreign_states']}, conflicting {sp['conflicting']}, flagged {sp['plant_flagged']})")
sys.exit(0 if ok else 1)
PY
vm_times "$work/run.log"
echo "$name: mode=$mode boot_s=${boot:-n/a} guest_script_s=${script_s:-n/a}"
for j in 1 2 3 4; do
  echo "$name: $j joints: $(grep -m1 'rtt' "$out/pingpong_j$j.txt" || true)"
done
echo "$name: PASS"
