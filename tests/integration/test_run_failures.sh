#!/usr/bin/env bash
# make run (robot-bench run) when a process dies or the input is junk: never a traceback; one line
# saying what happened; a report.md marked INCOMPLETE with what was recorded; exit status 1 for
# an incomplete run, 2 for bad input. And two runs started in the same second get two folders.
#   1. kill -9 of the controller mid-run       -> exit 1, "killed by signal 9", report INCOMPLETE
#   2. kill -9 of the simulator mid-run        -> exit 1, "simulator was killed by signal 9"
#   3. SIGTERM to the controller alone         -> exit 1, "recorded X s of the 4 s asked"
#      (the report used to say "duration 4 s" with no marker)
#   4. binary junk as the scenario             -> exit 2, one line
#   5. two lockstep runs in the same second    -> two run folders
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
B=${BUILD_DIR:-build}
py=$top/.venv/bin/python
work=$(mktemp -d "${TMPDIR:-/tmp}/run_fail.XXXXXX"); trap 'rm -rf "$work"' EXIT
fail() { echo "test_run_failures: FAIL: $*"; exit 1; }
source tests/integration/outcome_lib.sh   # skip (one line, exit 77)
[ "$(id -u)" -eq 0 ] || skip "make run's private network namespace needs root"
s=scenarios/p8_11_gains_b.ini
run_bg() { # DIR -> starts make run's robot-bench run in the background (pid in $rp)
  "$py" -m robot_bench run --build "$B" --scenario "$s" --duration 4 --baseline 0 --out "$1" \
    >"$1.out" 2>"$1.err" &
  rp=$!
}
no_traceback() { ! grep -q "Traceback\|Error:" "$1.out" "$1.err"; }
find_pid() { # ERE -> the first pid whose command line matches (bash + /proc: no procps needed)
  local f cmd
  for f in /proc/[0-9]*/cmdline; do
    cmd=$(tr '\0' ' ' <"$f" 2>/dev/null) || continue
    if [[ $cmd =~ $1 ]]; then f=${f#/proc/}; echo "${f%/cmdline}"; return 0; fi
  done
  return 1
}
wait_running() { # PATTERN -> pid of the process once the run is under way
  local p
  for _ in $(seq 1 100); do
    p=$(find_pid "$1")
    [ -n "$p" ] && [ -s "$2/ctl.csv" ] && { sleep 1.5; echo "$p"; return 0; }
    sleep 0.1
  done
  return 1
}
check_incomplete() { # DIR RC WANT
  local d=$1 rc=$2 want=$3
  [ "$rc" -eq 1 ] || fail "$d: exit $rc, want 1 (stderr: $(tail -2 "$d.err"))"
  no_traceback "$d" || fail "$d: a traceback: $(grep -A3 Traceback "$d.err" | head -5)"
  grep -q "^make run: INCOMPLETE run: .*$want" "$d.err" || fail "$d: no line naming '$want': $(tail -2 "$d.err")"
  head -3 "$d/report.md" | grep -q "INCOMPLETE RUN:.*$want" || fail "$d: report.md not marked: $(head -3 "$d/report.md")"
  echo "ok: $(grep '^make run: INCOMPLETE' "$d.err")"
}

d=$work/kill_ctl; run_bg "$d"
p=$(wait_running "bin/controller .*--out $d( |$)" "$d") || fail "the run did not start"
kill -9 "$p"; wait $rp; check_incomplete "$d" $? "the controller was killed by signal 9"

d=$work/kill_sim; run_bg "$d"
p=$(wait_running "bin/host_sim serve .*--out $d( |$)" "$d") || fail "the run did not start"
kill -9 "$p"; wait $rp; check_incomplete "$d" $? "the simulator was killed by signal 9"

d=$work/term_ctl; run_bg "$d"
p=$(wait_running "bin/controller .*--out $d( |$)" "$d") || fail "the run did not start"
kill -TERM "$p"; wait $rp; check_incomplete "$d" $? "recorded [0-9.]* s of the 4 s asked"

head -c 400 /dev/urandom > "$work/junk.ini"
out=$("$py" -m robot_bench run --build "$B" --scenario "$work/junk.ini" --baseline 0 2>&1); rc=$?
[ "$rc" -eq 2 ] || fail "junk scenario: exit $rc, want 2"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "junk scenario: more than one line: $out"
echo "ok: junk scenario: $out"

tag=same$$_$RANDOM; cp scenarios/p8_4.ini "$work/$tag.ini"   # run folders: out/$tag-<time>
for k in 1 2; do
  "$py" -m robot_bench run --build "$B" --scenario "$work/$tag.ini" --mode lockstep --duration 0.2 \
    --baseline 0 >"$work/same$k.log" 2>&1 &
done
wait
n=$(ls -d out/"$tag"-* 2>/dev/null | wc -l)
got=$(ls -d out/"$tag"-* 2>/dev/null | tr '\n' ' ')
rm -rf out/"$tag"-*
[ "$n" -eq 2 ] || fail "two runs in the same second: $n folder(s): $got"
echo "ok: two runs, two folders: $got"
echo "test_run_failures: PASS"
