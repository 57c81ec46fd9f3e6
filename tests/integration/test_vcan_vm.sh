#!/usr/bin/env bash
# Real SocketCAN test: tests/vm/can_smoke (raw AF_CAN: filters, error-frame mask,
# SO_TIMESTAMPNS, loopback between two sockets) runs on a vcan interface while `candump -L` logs the
# bus; the log comes back to the host and is checked frame by frame. Where the host kernel has vcan
# (`ip link add dev vcantest type vcan` works) it runs natively; otherwise (this project's usual
# case: the host has no AF_CAN) inside a QEMU/TCG VM booting Debian's PREEMPT_RT kernel, through
# tools/vm/run.sh. The link-layer ping-pong tests/msgs/link_pingpong.c then runs on the same bus
# (500 exchanges over
# socketcan://, static, -DLINK_NO_LCM) and must pass; its frames must all decode with
# msgs/robot.dbc. See docs/vcan-vm.md.
#
# Checks, each with its bound:
#   - can_smoke exits 0 and reports VERDICT=PASS: every frame once, in order, exact content, no
#     noise/error frame through the filters, kernel timestamp within [write, read] (exact, same
#     clock) and non-decreasing;
#   - the candump log equals the re-derived expected sequence line for line (count and content
#     exact; tools/vm/check_candump_log.py), timestamps non-decreasing;
#   - the interface's kernel counters: tx_packets == frames sent (exact), tx/rx_dropped == 0;
#   - kernel one-way latency p50 < 10 ms: a sanity bound, not a performance spec. vcan hands the
#     frame to the receive path inside the sender's write() (measured p50 ~ 20 us under TCG, far less
#     natively); 10 ms is 500x that and more than two scheduler ticks (HZ=250), so it fails only if
#     frames wait for an unrelated event (a timer, a stuck softirq thread) instead of being delivered.
#   - the ASan+UBSan build of can_smoke passes the same checks (500 + 64 frames) with no report;
# Figures printed: VM boot time (qemu start to guest script), guest script time, latency percentiles.
# Environment: BUILD_DIR (default build), PING/BURST (frame counts), VCAN_FORCE_VM=1 (use the VM
# even if the host has vcan). A missing prerequisite is a skip (vm_lib.sh: one line, exit 77),
# which tools/run_tests.sh fails under CI=true.
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
ping=${PING:-2000}
burst=${BURST:-64}

# ---------------------------------------------------------------- build (static: nothing to copy)
WARN="-Wall -Wextra -Werror -pedantic -Wconversion -Wsign-conversion -Wdouble-promotion \
-Wfloat-equal -Wshadow -Wundef -Wcast-align -Wmissing-prototypes -Wstrict-prototypes -Wvla"
bin=$build/vm
mkdir -p "$bin"
# shellcheck disable=SC2086
gcc -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE $WARN -O2 -static \
  -o "$bin/can_smoke" tests/vm/can_smoke.c || fail "cannot build tests/vm/can_smoke.c statically"

# The same program with ASan+UBSan (dynamic: run.sh copies its shared libraries into the VM).
# shellcheck disable=SC2086
gcc -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE $WARN -O1 -g -fsanitize=address,undefined \
  -fno-sanitize-recover=all -fno-omit-frame-pointer -o "$bin/can_smoke_san" tests/vm/can_smoke.c \
  || fail "cannot build tests/vm/can_smoke.c with sanitizers"

files=(--file "$bin/can_smoke:/work/can_smoke" --file "$bin/can_smoke_san:/work/can_smoke_san"
       --file tools/vm/can_smoke_guest.sh:/work/can_smoke_guest.sh)
# The link-layer ping-pong (command/state exchanges through msgs/link over socketcan://), if
# present: tests/msgs/link_pingpong.c (usage: URL N), the same program the LCM test uses.
pingpong='' pp_src='' pp_url=1
[ -f tests/msgs/link_pingpong.c ] && pp_src=tests/msgs/link_pingpong.c
if [ -n "$pp_src" ] && compgen -G 'msgs/link/*.c' >/dev/null; then
  make --no-print-directory BUILD="$build" "$build/gen/.stamp" >/dev/null || fail "code generation failed"
  # shellcheck disable=SC2046
  gcc -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -DLINK_NO_LCM -O2 -static -I. \
    -I"$build/gen/can" -o "$bin/can_link_pingpong" "$pp_src" \
    $(make --no-print-directory -s BUILD="$build" print-link-src LINK_NO_LCM=1) -lsodium -lm \
    || fail "cannot build $pp_src statically"
  pingpong=$bin/can_link_pingpong
  files+=(--file "$pingpong:/work/can_link_pingpong")
fi

# ---------------------------------------------------------------- the guest side
# One script for both modes: IFACE, OUT and the binaries' paths come from the environment.
cat > "$work/guest.sh" <<'EOF'
set -u
D=${D:-/work}
CAN_SMOKE=$D/can_smoke sh "$D/can_smoke_guest.sh"
rc=$?
if [ "$rc" -eq 0 ]; then
  # Sanitizer pass (no candump): any ASan/UBSan report aborts it with a non-zero status.
  "$D/can_smoke_san" -i "$IFACE" -n 500 -b 64 > "$OUT/can_smoke_san.txt" 2>&1
  rc=$?
  echo "sanitizer build: $(cat "$OUT/can_smoke_san.txt")"
  echo "SAN_RC=$rc" > "$OUT/san.env"
fi
if [ "$rc" -eq 0 ] && [ -x "$D/can_link_pingpong" ]; then
  candump -L -r 1048576 "$IFACE" > "$OUT/candump_pingpong.log" &
  cpid=$!
  i=0   # wait for candump's receiver, as in can_smoke_guest.sh
  until grep -v 'no entry' /proc/net/can/rcvlist_all 2>/dev/null | grep -qw "$IFACE"; do
    i=$((i + 1)); [ "$i" -le 200 ] || { echo "candump did not start"; exit 1; }; sleep 0.05
  done
  if [ "${PP_URL:-0}" = 1 ]; then pp_arg="socketcan://$IFACE"; else pp_arg=$IFACE; fi
  "$D/can_link_pingpong" "$pp_arg" 500 > "$OUT/pingpong.txt" 2>&1
  rc=$?
  cat "$OUT/pingpong.txt"
  sleep 0.5
  kill -INT "$cpid"
  wait "$cpid"
  echo "PINGPONG_RC=$rc" > "$OUT/pingpong.env"
fi
exit "$rc"
EOF

out=$work/out
mkdir -p "$out"
t0=$EPOCHREALTIME
if vm_try_native vcantest; then
  echo "test_vcan_vm: host kernel has vcan: running natively on $native_if"
  mode=native
  D=$work/d; mkdir -p "$D"
  cp "$bin/can_smoke" "$bin/can_smoke_san" tools/vm/can_smoke_guest.sh "$D/"
  [ -n "$pingpong" ] && cp "$pingpong" "$D/"
  set +e
  D=$D OUT=$out IFACE=$native_if PING=$ping BURST=$burst PP_URL=$pp_url sh "$work/guest.sh" | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
  iface=$native_if
else
  mode=vm
  vm_need_vm
  set +e
  tools/vm/run.sh "${files[@]}" --script "$work/guest.sh" --out "$out" --timeout 180 \
    --env IFACE=vcan0 --env PING="$ping" --env BURST="$burst" --env PP_URL="$pp_url" 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
  iface=vcan0
fi
wall=$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN{printf "%.1f", b - a}')
[ "$rc" -eq 0 ] || fail "guest script exited $rc ($mode)"

# ---------------------------------------------------------------- checks on the host
for f in can_smoke.env candump.log iface.env; do [ -s "$out/$f" ] || fail "no $f came back"; done
# shellcheck disable=SC1090,SC1091
. "$out/can_smoke.env"
# shellcheck disable=SC1090,SC1091
. "$out/iface.env"
[ "$VERDICT" = PASS ] || fail "can_smoke verdict $VERDICT"
[ "$BAD" -eq 0 ] && [ "$ERR_FRAMES" -eq 0 ] || fail "can_smoke: $BAD bad, $ERR_FRAMES error frames"
grep -q '^SAN_RC=0$' "$out/san.env" 2>/dev/null && grep -q '^can_smoke: PASS' "$out/can_smoke_san.txt" \
  || fail "sanitizer build of can_smoke failed: $(cat "$out/can_smoke_san.txt" 2>/dev/null)"
"$py" tools/vm/check_candump_log.py "$out/candump.log" --ping "$ping" --burst "$burst" --iface "$iface" \
  || fail "candump log differs from what can_smoke sent"
# Exact: every frame written (test + noise) passes through the interface once.
[ "$TX_PACKETS" -eq "$EXPECTED_FRAMES" ] || fail "tx_packets $TX_PACKETS, expected $EXPECTED_FRAMES"
[ "$TX_DROPPED" -eq 0 ] && [ "$RX_DROPPED" -eq 0 ] || fail "drops: tx $TX_DROPPED rx $RX_DROPPED"
# Sanity bound of the header: 10 ms = 10000 us.
awk -v p="$KERNEL_P50_US" 'BEGIN{exit !(p < 10000)}' || fail "kernel latency p50 $KERNEL_P50_US us >= 10 ms"

if [ -n "$pingpong" ]; then
  [ -f "$out/pingpong.env" ] || fail "ping-pong did not run"
  grep -q '^PINGPONG_RC=0$' "$out/pingpong.env" || fail "ping-pong ($pp_src) failed"
  grep -q 'PASS' "$out/pingpong.txt" || fail "ping-pong ($pp_src) did not report PASS"
  if [ -f msgs/robot.dbc ] && [ -s "$out/candump_pingpong.log" ]; then
    "$py" - "$out/candump_pingpong.log" <<'EOF' || fail "ping-pong frames do not decode with msgs/robot.dbc"
import re, sys
import cantools
db = cantools.database.load_file("msgs/robot.dbc")
n = 0
for ln in open(sys.argv[1]):
    m = re.match(r"^\(\d+\.\d+\) \S+ ([0-9A-F]+)#([0-9A-F]*)$", ln.strip())
    if not m:
        sys.exit("not a candump -L line: %r" % ln)
    fid = int(m.group(1), 16)
    db.decode_message(fid, bytes.fromhex(m.group(2)))  # raises on an unknown id or bad length
    n += 1
if n == 0:
    sys.exit("no ping-pong frames on the bus")
print("ping-pong: %d frames, every one a msgs/robot.dbc message that decodes" % n)
EOF
  fi
fi

# ---------------------------------------------------------------- figures
vm_times "$work/run.log"
echo "test_vcan_vm: mode=$mode kernel=$KERNEL PREEMPT_RT=$PREEMPT_RT boot_s=${boot:-n/a}" \
     "guest_script_s=${script_s:-n/a} total_s=$wall"
echo "test_vcan_vm: frames: ping $PING + burst $BURST + noise $NOISE = $TX_PACKETS on the bus, 0 dropped"
echo "test_vcan_vm: one-way latency write->kernel rx timestamp us: p50 $KERNEL_P50_US p90 $KERNEL_P90_US" \
     "p99 $KERNEL_P99_US max $KERNEL_MAX_US; write->user space: p50 $APP_P50_US p90 $APP_P90_US" \
     "p99 $APP_P99_US max $APP_MAX_US"
[ -n "$pingpong" ] && echo "test_vcan_vm: link ping-pong ($pp_src):" \
  "$(grep -m1 'rtt' "$out/pingpong.txt" || true)"
echo "test_vcan_vm: PASS"
