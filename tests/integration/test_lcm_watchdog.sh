#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# Killing the simulator puts the controller into FAULT within the watchdog time.
# Real time over LCM, default --watchdog-periods 3: the simulator is killed with SIGKILL (no
# goodbye) 1.5 s into a 3 s run. From the controller's ctl.csv/timing.csv:
#   L = the last cycle that used a fresh valid state, Z = the first cycle after L with the fault
#   bit APP_FAULT_WATCHDOG (0x4) set and both outputs exactly 0 (the app writes 0.0f).
# Checks:
#   - Z exists and the fault stays latched (every cycle after Z has fault != 0 and u = 0): no
#     explicit clear was sent;
#   - periods from L to Z (t_sched difference / 1 ms) == 3 exactly when no period was skipped
#     in between (the watchdog counts periods, not wake-ups), and in [3, 3 + skipped] otherwise:
#     by construction the fault is raised in the cycle whose missed count reaches N;
#   - Z - L <= 3 executed cycles.
# The machine is noisy: a platform hiccup longer than 3 ms can trip the watchdog BEFORE the kill
# (the watchdog doing its job, but not the event we measure; the simulator's first periods are
# the usual place, more so in the ASan build). So the test sends SIGUSR1 (the explicit clear) at
# 0.7 s, kills at 1.5 s, and requires no fault in the 500 cycles before the last valid state;
# otherwise the run is repeated, up to 3 times, each repeat after one line "test_lcm_watchdog:
# RETRY: <why>" (counted by tools/run_tests.sh; under CI=true a retry fails the run unless
# tests/allow-retry.txt lists the test); a fault there in all 3 runs fails the test.
# Figures printed: the reaction in periods and in ms of wall time (wake-up of Z minus wake-up of L).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/lcm_wd.XXXXXX"); trap 'rm -rf "$work"' EXIT
s=scenarios/p8_11_gains_b.ini
why=
for attempt in 1 2 3; do
  # each run after the first prints one RETRY line (outcome_lib.sh) saying why the last was void
  if [ "$attempt" -gt 1 ]; then retry "run $((attempt - 1)) of 3: $why"; fi
  d=$work/$attempt; mkdir -p "$d"
  "$B/controller" --scenario "$s" --link "$URL" --duration 3 --out "$d" --quiet &
  cp=$!
  sleep 0.05
  "$B/host_sim" serve --scenario "$s" --link "$URL" --out "$d" --quiet &
  sp=$!
  sleep 0.7
  kill -USR1 $cp  # explicit clear of a start-up fault (a slow first period of the simulator)
  sleep 0.8
  kill -KILL $sp; wait $sp 2>/dev/null || true
  wait $cp || fail "controller exit $?"
  set +e
  "$top/.venv/bin/python" - "$d" <<'PY' | tee "$d/check.out"
import csv, sys
d = sys.argv[1]
c = list(csv.DictReader(open(f"{d}/ctl.csv"))); t = list(csv.DictReader(open(f"{d}/timing.csv")))
fresh = [i for i, r in enumerate(c) if r["fresh"] == "1"]
L = fresh[-1]
early = [i for i in range(max(0, L - 500), L + 1) if int(c[i]["fault"]) != 0]
if early:
    print(f"fault at cycle {early[0]}, within 0.5 s before the kill (platform hiccup)"); sys.exit(3)
Z = next((i for i in range(L + 1, len(c)) if int(c[i]["fault"]) & 4 and float(c[i]["u1"]) == 0.0
          and float(c[i]["u2"]) == 0.0), None)
if Z is None:
    print("FAIL: no zero-output watchdog fault after the simulator died"); sys.exit(1)
bad = [i for i in range(Z, len(c)) if int(c[i]["fault"]) == 0 or float(c[i]["u1"]) != 0.0 or float(c[i]["u2"]) != 0.0]
if bad:
    print(f"FAIL: fault not latched (cycle {bad[0]})"); sys.exit(1)
periods = (int(t[Z]["t_sched_ns"]) - int(t[L]["t_sched_ns"])) // 1000000
skipped = sum(int(t[i]["skipped"]) for i in range(L + 1, Z + 1))
wall_ms = (int(t[Z]["t_sched_ns"]) + int(t[Z]["wake_latency_ns"]) - int(t[L]["t_sched_ns"]) - int(t[L]["wake_latency_ns"])) / 1e6
print(f"last valid state used at cycle {L}, zero output at cycle {Z}: {Z - L} cycles, {periods} periods "
      f"(skipped {skipped}), {wall_ms:.2f} ms wall; latched for the remaining {len(c) - Z} cycles")
ok = (periods == 3) if skipped == 0 else (3 <= periods <= 3 + skipped)
if not ok or Z - L > 3:
    print("FAIL: reaction outside the watchdog time of 3 periods"); sys.exit(1)
PY
  rc=$?
  set -e
  why=$(tail -1 "$d/check.out")   # rc 3: "fault at cycle N, within 0.5 s before the kill ..."
  [ $rc -eq 3 ] && continue
  [ $rc -eq 0 ] || fail "see above"
  echo "test_lcm_watchdog: PASS"; exit 0
done
fail "the watchdog tripped before the kill in 3 runs (platform hiccups > 3 ms every run)"
