#!/usr/bin/env bash
# Three LCM fragment headers that each announce a 2^28-byte message cost neither a reception
# stall nor resident memory in a real-time controller/simulator pair.
# liblcm's udpm receiver allocates the full size a first fragment announces (any size up to
# LCM_MAX_MESSAGE_SIZE = 2^28) and writes only the fragments that arrive. Both processes lock
# their memory (msgs/host/rt.c); with plain mlockall(MCL_FUTURE) the kernel faulted in every such
# allocation at once: on this 2-core VM three headers stopped the state stream for 1.17 s and
# added 520 MB resident in each process (20 headers: 2.7 s, to the end of the run). rt_setup now
# locks later mappings only as they are touched (MCL_FUTURE | MCL_ONFAULT).
# `host_sim serve` and `controller --mode realtime` (p8_11_gains_b, 4 s) run in a private network
# namespace; 1.5 s in, a Python sender (stdlib socket, multicast TTL 0 on lo only) sends three
# LC03 headers (magic 0x4c433033, distinct msg_seqno, msg_size 2^28, fragment_offset 0,
# fragment_no 0, fragments_in_msg 4130, channel FRAG_TEST, 1000 payload bytes) to the LCM group.
# Bounds, each checked in both processes where it applies:
#   - VmRSS growth (max over 1.5 s of 20 ms samples after the send, minus the value before) <=
#     64 MB per process. Why: one announced message faulted in is 256 MB, so the defect exceeds
#     the bound 4x over with a single header; healthy growth measured 4 kB (a page per header
#     touched), and 64 MB leaves room for anything the processes may legitimately page in.
#   - the longest run of controller cycles without a fresh state <= 250 (250 ms). Why: healthy
#     runs here show 3-7 cycles, and this shared VM has 10-70 ms scheduling hiccups (see
#     test_lcm_realtime.sh); the defect held 1,170 cycles. The RSS bound is the sharper test
#     (it does not depend on how fast this machine zeroes pages); this one checks that reception
#     goes on.
#   - both processes exit 0, mlockall granted (else the test cannot see the defect: a skip, one
#     line, exit 77).
# Up to 2 attempts for the stall bound alone (a loaded host can delay loopback delivery, see
# test_lcm_realtime.sh); the RSS bound must hold in every attempt. The second attempt comes after
# one line "test_lcm_fragments: RETRY: <why>" (counted by tools/run_tests.sh; under CI=true a retry
# fails the run unless tests/allow-retry.txt lists the test).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/lcm_frag.XXXXXX"); trap 'rm -rf "$work"' EXIT
s=scenarios/p8_11_gains_b.ini
py=$top/.venv/bin/python
cat > "$work/send.py" <<'PY'
import socket, struct
size = 1 << 28
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
for k in range(3):
    hdr = struct.pack(">IIIIHH", 0x4C433033, 0x70000000 + k, size, 0, 0, (size + 64999) // 65000)
    s.sendto(hdr + b"FRAG_TEST\0" + bytes(1000), ("239.255.76.67", 7667))
PY
rss() { awk '/^VmRSS/{print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
attempt() { # attempt DIR: prints the figures; returns 0 pass, 1 stall bound only, 2 other failure
  local d=$1 sp cp b_c b_s m_c=0 m_s=0 a i rc=0
  mkdir -p "$d"
  "$B/host_sim" serve --scenario "$s" --link "$URL" --out "$d" --duration 5 --quiet 2>"$d/sim.err" &
  sp=$!
  "$B/controller" --scenario "$s" --link "$URL" --out "$d" --duration 4 --watchdog-periods 10000 \
    --quiet 2>"$d/ctl.err" &
  cp=$!
  sleep 1.5
  b_c=$(rss $cp); b_s=$(rss $sp)
  "$py" "$work/send.py"
  for i in $(seq 75); do
    sleep 0.02
    a=$(rss $cp); [ "$a" -gt "$m_c" ] && m_c=$a
    a=$(rss $sp); [ "$a" -gt "$m_s" ] && m_s=$a
  done
  wait $cp || { echo "controller exit $?: $(tail -1 "$d/ctl.err")"; kill $sp 2>/dev/null; return 2; }
  wait $sp || { echo "host_sim serve exit $?: $(tail -1 "$d/sim.err")"; return 2; }
  for f in controller-stats.json sim-stats.json; do
    [ "$(json "$d/$f" 'd["mlockall"]')" = True ] ||
      skip "mlockall not granted ($f): the defect needs locked memory to show"
  done
  "$py" - "$d" "$b_c" "$m_c" "$b_s" "$m_s" <<'PY' | tee "$d/figures.txt" || rc=$?
import csv, sys
d, b_c, m_c, b_s, m_s = sys.argv[1], *map(int, sys.argv[2:])
rows = list(csv.DictReader(open(d + "/timing.csv")))
run = longest = 0
for r in rows:
    run = run + 1 if r["fresh"] == "0" else 0
    longest = max(longest, run)
g_c, g_s = (m_c - b_c) / 1024, (m_s - b_s) / 1024
print(f"RSS growth controller {g_c:.1f} MB, simulator {g_s:.1f} MB (bound 64); longest run without "
      f"a fresh state {longest} cycles of {len(rows)} (bound 250)")
sys.exit(2 if g_c > 64 or g_s > 64 or b_c <= 0 or b_s <= 0 else (1 if longest > 250 or len(rows) < 3000 else 0))
PY
  return $rc
}
for k in 1 2; do
  # the second attempt prints one RETRY line first (outcome_lib.sh): why the first one failed
  if [ "$k" -gt 1 ]; then
    retry "attempt 1 of 2 failed the stall bound (> 250 cycles without a fresh state, or < 3000" \
          "cycles): $(tail -1 "$work/a1/figures.txt")"
  fi
  r=0; attempt "$work/a$k" || r=$?
  [ $r -eq 0 ] && { echo "test_lcm_fragments: PASS"; exit 0; }
  [ $r -eq 2 ] && fail "attempt $k: RSS bound or a process failed"
done
fail "the state stream stalled beyond the bound in both attempts"
