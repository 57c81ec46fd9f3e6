#!/usr/bin/env bash
# make soak DURATION=S: the endurance run (docs/faults.md "Endurance").
#   tools/soak.sh [--build B] [--duration S] [--watchdog-periods N] [--out DIR]
# The real-time loop, controller + host_sim serve over LCM (udpm on loopback), inside a private
# network namespace (unshare -n: lo up + multicast, route 224.0.0.0/4 dev lo; no traffic can leave
# loopback), for S seconds (default 60) on scenarios/p8_11_gains_b.ini (a 2.5 s trajectory, then
# holding the end point). Every second the RSS of both processes is read from /proc/PID/status.
# Report: deadline misses (overruns, skipped periods), faults (watchdog events, fault bits), E2E
# rejections, RSS per process (flat = growth after the 5 s warm-up <= RSS_BOUND_KB), and per 10 s
# window the wake-up latency and command->state RTT percentiles (p50/p99/max) from timing.csv.
# Watchdog default 50 periods: the figure make run uses on this VM, whose wake-ups of 10-70 ms
# trip 3 (docs/faults.md). Exit 0 when the run completed with flat memory, else 1.
# Without bin/controller or bin/host_sim it says so and exits 1 (no silent fallback).
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
B=build; D=60; N=50; OUT=""
while [ $# -gt 0 ]; do
  case $1 in
    --build) B=$2; shift 2;;
    --duration) D=$2; shift 2;;
    --watchdog-periods) N=$2; shift 2;;
    --out) OUT=$2; shift 2;;
    *) echo "usage: $0 [--build B] [--duration S] [--watchdog-periods N] [--out DIR]" >&2; exit 2;;
  esac
done
RSS_BOUND_KB=${RSS_BOUND_KB:-512}
SC=scenarios/p8_11_gains_b.ini
make --no-print-directory -s BUILD="$B" "$B/bin/controller" "$B/bin/host_sim" >/dev/null || {
  echo "soak: cannot build $B/bin/controller and $B/bin/host_sim" >&2; exit 1; }
OUT=${OUT:-out/soak-$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$OUT"
echo "soak: ${D} s real time, $SC, controller + host_sim serve over lcm (private netns), watchdog $N -> $OUT"
unshare -n bash -c '
  set -u
  ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo || exit 1
  B=$1; D=$2; N=$3; OUT=$4; SC=$5
  "$B/bin/controller" --scenario "$SC" --mode realtime --duration "$D" --watchdog-periods "$N" \
      --out "$OUT" --quiet 2>"$OUT/controller.stderr" & C=$!
  sleep 0.05
  "$B/bin/host_sim" serve --scenario "$SC" --mode realtime --watchdog-periods "$N" \
      --out "$OUT" --quiet 2>"$OUT/sim.stderr" & S=$!
  echo "t_s,ctl_rss_kb,sim_rss_kb" >"$OUT/rss.csv"
  t=0
  while kill -0 "$C" 2>/dev/null; do
    c=$(awk "/^VmRSS/ {print \$2}" /proc/$C/status 2>/dev/null || echo)
    s=$(awk "/^VmRSS/ {print \$2}" /proc/$S/status 2>/dev/null || echo)
    [ -n "$c" ] && echo "$t,$c,${s:-}" >>"$OUT/rss.csv"
    sleep 1; t=$((t + 1))
  done
  wait "$C"; echo $? >"$OUT/controller.rc"
  kill -TERM "$S" 2>/dev/null; wait "$S"; echo $? >"$OUT/sim.rc"
' soak "$B" "$D" "$N" "$OUT" "$SC"
exec "$top/.venv/bin/python" - "$OUT" "$RSS_BOUND_KB" "$D" <<'EOF'
import csv, json, sys
out, bound = sys.argv[1], int(sys.argv[2])
def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, max(0, int(round(p / 100.0 * len(v) + 0.5)) - 1))] if v else float("nan")
try:
    st = json.load(open(f"{out}/controller-stats.json"))
    rc = open(f"{out}/controller.rc").read().strip()
except (OSError, ValueError) as e:
    print(f"soak: FAIL: the controller left no stats ({e.__class__.__name__}: {e}); see {out}/controller.stderr")
    sys.exit(1)
print(f"controller exit {rc}; cycles {st['cycles']}, overruns {st['overruns']}, skipped periods "
      f"{st['skipped_periods']}, watchdog events {st['watchdog_events']}, fault bits {st['fault_bits']}")
print(f"periods accounted for: {st['cycles']} cycles + {st['skipped_periods']} skipped = "
      f"{st['cycles'] + st['skipped_periods']} of {round(float(sys.argv[3]) * 1000)}; records dropped "
      f"{st.get('dropped_records', 0)}")
lk = st["link"]
print(f"link: received {lk['received']}, rejected {lk['rejected']}, e2e {lk['e2e']}")
try:
    ss = json.load(open(f"{out}/sim-stats.json"))
    print(f"simulator: periods {ss['periods']}, commands {ss['commands_received']}, safe events "
          f"{ss['safe_events']}, late wake-ups {ss['late_wakeups']}, plant errors {ss['plant_err']}")
except (OSError, ValueError, KeyError) as e:
    print(f"simulator: no stats ({e})")
rows = list(csv.DictReader(open(f"{out}/rss.csv")))
ok = True
for col, name in (("ctl_rss_kb", "controller"), ("sim_rss_kb", "simulator")):
    v = [(int(r["t_s"]), int(r[col])) for r in rows if r[col]]
    after = [kb for t, kb in v if t >= 5]
    if len(after) < 2:
        print(f"RSS {name}: too few samples after warm-up ({len(v)} samples)")
        continue
    growth = max(after) - after[0]
    flat = growth <= bound
    ok &= flat
    print(f"RSS {name}: {len(v)} samples, at 5 s {after[0]} kB, max {max(after)} kB, last {after[-1]} kB, "
          f"growth after warm-up {growth} kB (bound {bound} kB): {'flat' if flat else 'GROWING'}")
tm = list(csv.DictReader(open(f"{out}/timing.csv")))  # whole rows: the run ended cleanly
print("window      cycles  wake p50/p99/max us      rtt p50/p99/max us    overruns")
w = {}
for r in tm:
    w.setdefault(int(r["t_sched_ns"]) // 10_000_000_000, []).append(r)
for k in sorted(w):
    rs = w[k]
    wl = [int(r["wake_latency_ns"]) / 1e3 for r in rs]
    rt = [int(r["rtt_ns"]) / 1e3 for r in rs if int(r["rtt_ns"]) >= 0]
    ov = sum(int(r["overrun"]) for r in rs)
    print(f"{k*10:4d}-{k*10+10:<4d}s {len(rs):7d}  {pct(wl,50):7.0f} {pct(wl,99):7.0f} {max(wl):8.0f}"
          f"   {pct(rt,50):7.0f} {pct(rt,99):7.0f} {max(rt) if rt else float('nan'):8.0f}  {ov:6d}")
ok &= st["cycles"] + st["skipped_periods"] == round(float(sys.argv[3]) * 1000)
print(f"soak: {'PASS' if ok and rc == '0' else 'FAIL'} (memory flat, every period accounted for and "
      f"the run completed; misses and latency are reported, not judged: shared 2-core host)")
sys.exit(0 if ok and rc == "0" else 1)
EOF
