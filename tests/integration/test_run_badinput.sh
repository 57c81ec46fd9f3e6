#!/usr/bin/env bash
# `make run`'s bad-input paths: an unknown transport, a missing CAN interface, a missing
# scenario, a malformed scenario and a bad --set override each give ONE line on stderr and exit status 2 from
# robot-bench run (the `run` target's script); through `make run` the status is 2 as well and the
# line is there (make adds its own "Error 2" line after it). No process is started for any of
# them, so no traffic at all; still inside a private network namespace for uniformity.
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/run_bad.XXXXXX"); trap 'rm -rf "$work"' EXIT
py=$top/.venv/bin/python
printf '[plant]\nkind = arm2\n[controller]\nkind = no_such_law\n' >"$work/bad.ini"
check() { # name expected-substring args...
  local name=$1 want=$2; shift 2
  set +e; "$py" -m robot_bench run --build "$build" "$@" >"$work/out" 2>"$work/err"; rc=$?; set -e
  [ "$rc" -eq 2 ] || fail "$name: exit $rc, expected 2 ($(cat "$work/err"))"
  [ "$(wc -l <"$work/err")" -eq 1 ] || fail "$name: expected one line, got: $(cat "$work/err")"
  [ ! -s "$work/out" ] || fail "$name: unexpected stdout: $(cat "$work/out")"
  grep -q -- "$want" "$work/err" || fail "$name: message lacks '$want': $(cat "$work/err")"
  echo "$name: exit 2: $(cat "$work/err")"
}
check "unknown transport" "unknown TRANSPORT 'carrier-pigeon'" --transport carrier-pigeon
check "missing CAN interface" "no CAN interface 'vcan9'" --transport socketcan://vcan9
check "missing scenario" "no such scenario" --scenario "$work/none.ini"
check "bad scenario" "bad scenario" --scenario "$work/bad.ini"
check "bad mode" "unknown MODE" --mode sometimes
check "bad --set value" "bad scenario: harness: --set controller.joint1.kp=abc: expected a number" --set controller.joint1.kp=abc
check "--set unknown section" "bad scenario: harness: --set bogus.x=1: expected a section" --set bogus.x=1
set +e; make --no-print-directory BUILD="$build" run TRANSPORT=bogus >"$work/mout" 2>&1; rc=$?; set -e
[ "$rc" -eq 2 ] || fail "make run TRANSPORT=bogus: exit $rc"
grep -q "make run: unknown TRANSPORT 'bogus'" "$work/mout" || fail "make run: message missing: $(cat "$work/mout")"
echo "make run TRANSPORT=bogus: exit 2"
echo "test_run_badinput: PASS"
