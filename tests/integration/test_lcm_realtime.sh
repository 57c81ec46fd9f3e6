#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# A real-time run over LCM tracks the 8.11 trajectory.
# `host_sim serve` (own 1 kHz clock) and `controller --mode realtime` run p8_11_gains_b for 3 s
# (the whole trapezoid) in a private network namespace; the harness runs the same scenario in
# process. Tracking error e = q_d(cycle) - q_true(state used), per joint (robot-bench run's
# definition; equal to the harness's e in lockstep).
# Bounds (generous on purpose, this 2-core VM is noisy: wake-up latencies of 10-70 ms happen):
#   - RMS e <= 3 x harness RMS + 3 mrad and max |e| <= 3 x harness max + 10 mrad. Why: in real
#     time the state used is 0..2 ms old (two unsynchronised 1 ms clocks), which at the cruise
#     speed of 3pi/4 = 2.36 rad/s reads up to ~4.7 mrad behind, plus one period of extra loop
#     delay for the servo; a 10-70 ms hiccup holds the last command that long and moves q by a
#     few mrad more. A broken loop (wrong sign, stale state, lost trajectory sync) gives errors of
#     tens to hundreds of mrad (an uncontrolled arm falls ~0.1 rad in 0.1 s), far above.
#   - no watchdog fault: run with --watchdog-periods 200 (200 ms; above the platform's hiccups,
#     so a fault here means the state stream really stopped). The 3-period default is exercised
#     in test_lcm_watchdog.sh.
#   - >= 95 % of the cycles got the answer to their command (rtt known): losses on loopback are
#     not expected; 5 % leaves room for the cycles around a hiccup whose answers were superseded.
# Figures printed: wake-up p50/p99/max, rtt p50/p99, overruns, skipped periods.
# Up to 3 attempts: on this shared host a burst of other work can delay loopback delivery (the
# kernel then hands packets to ksoftirqd, an ordinary thread) for long enough that one run fails
# its bounds with no fault in the product (seen once under a parallel build: 247 of 2996 cycles
# unanswered while both processes woke on time). Every attempt's figures are printed, each attempt
# after the first after one line "test_lcm_realtime: RETRY: <why the last failed>" (counted by
# tools/run_tests.sh; under CI=true a retry fails the run unless tests/allow-retry.txt lists the
# test); the test fails only when all three attempts fail, which a broken loop does every time.
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/lcm_rt.XXXXXX"); trap 'rm -rf "$work"' EXIT
s=scenarios/p8_11_gains_b.ini
[ -f "$s" ] || fail "$s missing"
# The reference: exit 0 only (1 = a latched fault or a non-finite output, which would make the
# bounds below relative to a broken run; 2 = a scenario error).
"$B/harness" --scenario "$s" --duration 3 --log "$work/harness.csv" --quiet ||
  fail "the reference run bin/harness --scenario $s exited $? (1: a latched fault or a non-finite output)"
cat > "$work/check.py" <<'PY'
import csv, math, sys, json
w = sys.argv[1]
def rows(p):
    with open(p) as f:
        return list(csv.DictReader(f))
h = rows(f"{w}/harness.csv"); c = rows(f"{w}/ctl.csv"); p = rows(f"{w}/plant.csv"); t = rows(f"{w}/timing.csv")
plant = {round(float(r["t_s"]) / 1e-3): r for r in p}
st = json.load(open(f"{w}/controller-stats.json"))
bad = []
for j in (1, 2):
    eh = [float(r[f"e{j}_rad"]) for r in h]
    rms_h = math.sqrt(sum(e * e for e in eh) / len(eh)); max_h = max(abs(e) for e in eh)
    er = [float(r[f"q_d{j}_rad"]) - float(plant[int(r["state_seq"])][f"q{j}_rad"])
          for r in c if int(r["state_seq"]) in plant]
    rms = math.sqrt(sum(e * e for e in er) / len(er)); mx = max(abs(e) for e in er)
    b_rms = 3 * rms_h + 3e-3; b_max = 3 * max_h + 10e-3
    print(f"joint {j}: realtime RMS {rms*1e3:.3f} mrad (harness {rms_h*1e3:.3f}, bound {b_rms*1e3:.3f}), "
          f"max {mx*1e3:.3f} mrad (harness {max_h*1e3:.3f}, bound {b_max*1e3:.3f}), {len(er)} cycles")
    if not rms <= b_rms: bad.append(f"joint {j} RMS")
    if not mx <= b_max: bad.append(f"joint {j} max")
    if len(er) < 0.95 * len(c): bad.append(f"joint {j}: only {len(er)} of {len(c)} cycles matched a plant row")
def pct(x, q):
    x = sorted(x); return x[max(1, math.ceil(q * len(x) / 100)) - 1]
wl = [int(r["wake_latency_ns"]) for r in t]; rtt = [int(r["rtt_ns"]) for r in t if int(r["rtt_ns"]) >= 0]
print(f"wake-up p50 {pct(wl,50)/1e3:.1f} us p99 {pct(wl,99)/1e3:.1f} us max {max(wl)/1e3:.1f} us; "
      f"rtt p50 {pct(rtt,50)/1e3:.1f} us p99 {pct(rtt,99)/1e3:.1f} us; overruns {st['overruns']}, "
      f"skipped {st['skipped_periods']}")
if st["watchdog_events"] != 0: bad.append(f"watchdog events {st['watchdog_events']}")
if len(rtt) < 0.95 * len(t): bad.append(f"only {len(rtt)} of {len(t)} cycles answered")
if st["cycles"] + st["skipped_periods"] != 3000: bad.append(f"cycles {st['cycles']} + skipped {st['skipped_periods']} != 3000 periods")
if bad:
    print("FAIL: " + "; ".join(bad)); sys.exit(1)
PY
attempt() {
  "$B/controller" --scenario "$s" --link "$URL" --duration 3 --watchdog-periods 200 --out "$work" --quiet &
  cp=$!
  sleep 0.05
  "$B/host_sim" serve --scenario "$s" --link "$URL" --out "$work" --quiet &
  sp=$!
  wait $cp || { kill $sp; fail "controller exit $?"; }
  kill -TERM $sp; wait $sp || fail "host_sim serve exit $?"
  "$top/.venv/bin/python" "$work/check.py" "$work" | tee "$work/check.out"
}
why() { # the check's FAIL line of the last attempt
  local w; w=$(sed -n 's/^FAIL: //p' "$work/check.out" | tail -1)
  echo "${w:-the check exited non-zero without a FAIL line (see its output above)}"
}
for n in 1 2 3; do
  # each attempt after the first prints one RETRY line (outcome_lib.sh) saying why the last failed
  if [ "$n" -gt 1 ]; then retry "attempt $((n - 1)) of 3 failed: $(why)"; fi
  if attempt; then echo "test_lcm_realtime: PASS (attempt $n)"; exit 0; fi
done
fail "3 attempts failed (the last: $(why))"
