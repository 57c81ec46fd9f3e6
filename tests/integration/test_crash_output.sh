#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# What survives a crash and a full disk (msgs/host/recorder.h: rows streamed every 100 ms).
#   1. kill -9 of the controller in the middle of a real-time run over LCM: ctl.csv and timing.csv
#      end on a whole row (or one partial last line, which the readers drop) and hold every cycle
#      but at most the last 300 (bound: the writer's 100 ms period + the 100-cycle grace for late
#      answers = 200 cycles; 100 more for the wake-up latency of this shared host), counted
#      against the commands the simulator received (it outlives the controller).
#   2. kill -9 of the simulator: plant.csv ends on a whole row and holds every period but at
#      most the last 200 (the writer's period, 100, doubled for the host), counted against the
#      states the controller received.
#   3. a 200 kB disk (tmpfs in a private mount namespace): the recording stops with one line
#      naming the file, the control runs to the end (every cycle executed), files hold whole
#      rows only, and the exit status is 1; the other program on a roomy disk is unaffected.
#   4. an unbounded-looking run (--duration 86400) allocates nothing in proportion to it: the
#      controller's resident memory stays under 64 MB (the ring of 16384 records is ~3 MB; it
#      used to allocate 86.4 M records, 11.7 GB, up front).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/crash_out.XXXXXX")
cleanup() { umount "$work/small" 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
s=scenarios/p8_11_gains_b.ini
py=$top/.venv/bin/python
whole_rows() { # FILE -> prints rows (a trailing partial line not counted); fails on a short row
  "$py" - "$1" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
lines = data.split(b"\n")
partial = lines.pop()          # "" when the file ends with '\n'
head = lines[0].count(b",")
bad = [i for i, l in enumerate(lines) if l.count(b",") != head]
if bad:
    sys.exit(f"{sys.argv[1]}: row {bad[0]} has {lines[bad[0]].count(b',') + 1} columns, the header {head + 1}")
print(len(lines) - 1, "partial" if partial else "whole")
PY
}

# 1. controller killed
d=$work/kill_ctl; mkdir -p "$d"
"$B/host_sim" serve --scenario "$s" --link "$URL" --out "$d" --quiet --watchdog-periods 200 &
sp=$!
"$B/controller" --scenario "$s" --link "$URL" --duration 60 --watchdog-periods 200 --out "$d" --quiet &
cp=$!
sleep 2.5
kill -9 $cp; wait $cp 2>/dev/null || true
sleep 0.3
kill -TERM $sp; wait $sp || fail "host_sim serve exit $?"
cmds=$(json "$d/sim-stats.json" 'd["commands_received"]')
read -r nc tc < <(whole_rows "$d/ctl.csv") || fail "ctl.csv: not whole rows"
read -r nt tt < <(whole_rows "$d/timing.csv") || fail "timing.csv: not whole rows"
echo "controller killed: simulator received $cmds commands; ctl.csv $nc rows ($tc), timing.csv $nt rows ($tt)"
[ "$cmds" -gt 1000 ] || fail "the run did not get going ($cmds commands)"
[ $((cmds - nc)) -le 300 ] && [ "$nc" -le "$cmds" ] || fail "ctl.csv lost $((cmds - nc)) rows (bound 300)"
[ $((cmds - nt)) -le 300 ] || fail "timing.csv lost $((cmds - nt)) rows (bound 300)"

# 2. simulator killed
d=$work/kill_sim; mkdir -p "$d"
"$B/host_sim" serve --scenario "$s" --link "$URL" --out "$d" --quiet &
sp=$!
"$B/controller" --scenario "$s" --link "$URL" --duration 4 --watchdog-periods 10000 --out "$d" --quiet &
cp=$!
sleep 2.5
kill -9 $sp; wait $sp 2>/dev/null || true
wait $cp || fail "controller exit $? after the simulator was killed"
states=$(json "$d/controller-stats.json" 'd["states_received"]')
read -r np tp < <(whole_rows "$d/plant.csv") || fail "plant.csv: not whole rows"
echo "simulator killed: controller received $states states; plant.csv $np rows ($tp)"
[ "$states" -gt 1000 ] || fail "the run did not get going ($states states)"
[ $((states - np)) -le 200 ] || fail "plant.csv lost $((states - np)) rows (bound 200)"

# 3. full disk: the controller's folder on a 200 kB tmpfs (about 1.5 s of its two files)
unshare -m true 2>/dev/null ||
  skip "no mount namespace (needs root): parts 3 (full disk) and 4 (--duration 86400) not run, 1 and 2 passed"
d=$work/full; mkdir -p "$d/sim"
"$B/host_sim" serve --scenario "$s" --link "$URL" --mode lockstep --duration 4 --out "$d/sim" --quiet &
sp=$!
set +e
unshare -m bash -c 'mkdir -p "$1" && mount -t tmpfs -o size=200k tmpfs "$1" && shift && exec "$@"' _ \
  "$d/small" "$B/controller" --scenario "$s" --link "$URL" --mode lockstep --duration 4 \
  --out "$d/small/run" --quiet 2>"$d/err.txt"
rc=$?
set -e
wait $sp || fail "host_sim serve exit $? (the controller's disk was full, not its own)"
echo "full disk: controller exit $rc, stderr: $(cat "$d/err.txt")"
[ "$rc" -eq 1 ] || fail "exit $rc, expected 1"
[ "$(wc -l <"$d/err.txt")" -eq 1 ] || fail "expected one line on stderr"
grep -q "controller: cannot write .*ctl.csv\|controller: cannot write .*timing.csv" "$d/err.txt" ||
  fail "the line does not name the file"
grep -q "No space left on device; recording stopped after" "$d/err.txt" || fail "the line does not say why"
rows=$(json "$d/sim/sim-stats.json" 'd["commands_received"]')
[ "$rows" -eq 4000 ] || fail "the control did not run to the end: $rows of 4000 commands"

# 3b. the simulator's folder on the small disk (it used to write past its row buffer there)
d=$work/full_sim; mkdir -p "$d/ctl"
set +e
unshare -m bash -c 'mkdir -p "$1" && mount -t tmpfs -o size=200k tmpfs "$1" && shift && exec "$@"' _ \
  "$d/small" "$B/host_sim" serve --scenario "$s" --link "$URL" --mode lockstep --duration 4 \
  --out "$d/small/run" --quiet 2>"$d/err.txt" &
sp=$!
"$B/controller" --scenario "$s" --link "$URL" --mode lockstep --duration 4 --out "$d/ctl" --quiet
crc=$?
wait $sp; rc=$?
set -e
echo "full disk (simulator): host_sim serve exit $rc, stderr: $(cat "$d/err.txt")"
[ "$crc" -eq 0 ] || fail "controller exit $crc (its disk was not full)"
[ "$rc" -eq 1 ] || fail "host_sim serve exit $rc, expected 1"
[ "$(wc -l <"$d/err.txt")" -eq 1 ] || fail "expected one line on stderr"
grep -q "^host_sim serve: cannot write .*plant.csv: No space left on device; recording stopped" "$d/err.txt" ||
  fail "the line does not name the file and the reason"
[ "$(json "$d/ctl/controller-stats.json" 'd["cycles"]')" -eq 4000 ] || fail "the run did not go to the end"

# 4. memory does not grow with --duration
d=$work/long; mkdir -p "$d"
"$B/host_sim" serve --scenario "$s" --link "$URL" --out "$d" --quiet &
sp=$!
"$B/controller" --scenario "$s" --link "$URL" --duration 86400 --watchdog-periods 200 --out "$d" --quiet &
cp=$!
sleep 2
rss=$(awk '/VmRSS/ {print $2}' /proc/$cp/status)
kill -TERM $cp; wait $cp || fail "controller exit $? after SIGTERM"
kill -TERM $sp; wait $sp || true
echo "--duration 86400: controller RSS $rss kB after 2 s"
[ "$rss" -lt 65536 ] || fail "RSS $rss kB (bound 64 MB)"
echo "test_crash_output: PASS"
