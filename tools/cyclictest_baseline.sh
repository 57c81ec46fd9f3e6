#!/usr/bin/env bash
# Takes a cyclictest baseline (Debian rt-tests) at the controller's interval, priority and length,
# so robot-bench timing-report can overlay it on the controller's own wake-up latency histogram.
#
#   tools/cyclictest_baseline.sh OUT_DIR [-i INTERVAL_US] [-p PRIO] [-l LOOPS] [-H HIST_US] [-a CPU]
#
#   -i  wake-up interval in microseconds (default 1000 = the 1 kHz loop)
#   -p  SCHED_FIFO priority 1..99 (default 80); 0 = no -p (SCHED_OTHER). If the kernel refuses the
#       priority (no CAP_SYS_NICE / RLIMIT_RTPRIO), the run is repeated without -p and the meta file
#       says so ("priority_granted": false).
#   -l  number of wake-ups (default 10000 = 10 s at 1 kHz)
#   -H  histogram range in microseconds: 1 us bins 0..HIST_US-1, later wake-ups are counted in the
#       overflow line only (default 10000; same default as the report)
#   -a  pin the measuring thread to CPU N (cyclictest -a N; default: any CPU), e.g. the controller's
#       --cpu N, so that both wake up on the same CPU
#
# Writes into OUT_DIR (see docs/timing-format.md):
#   cyclictest-hist.txt    cyclictest's --histfile (the `-h` histogram layout, 1 us bins)
#   cyclictest.json        cyclictest's --json summary (min/avg/max, kernel, histogram)
#   cyclictest-stdout.txt  cyclictest's stdout and stderr
#   cyclictest-meta.json   how it was run: cmdline, interval, loops, priority asked/granted, mlockall
# Exit status: 0 on success, 2 on bad usage, 1 if cyclictest failed (its output is printed).
set -euo pipefail

usage() { sed -n '4,13p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
out=$1; shift
interval_us=1000; prio=80; loops=10000; hist_us=10000; cpu=
while getopts "i:p:l:H:a:" opt; do
  case $opt in
    i) interval_us=$OPTARG ;;
    p) prio=$OPTARG ;;
    l) loops=$OPTARG ;;
    H) hist_us=$OPTARG ;;
    a) cpu=$OPTARG ;;
    *) usage ;;
  esac
done
for v in "$interval_us" "$prio" "$loops" "$hist_us" ${cpu:+"$cpu"}; do
  [[ $v =~ ^[0-9]+$ ]] || { echo "cyclictest_baseline: '$v' is not a non-negative integer" >&2; exit 2; }
done
[ "$interval_us" -ge 1 ] && [ "$loops" -ge 1 ] && [ "$hist_us" -ge 1 ] && [ "$prio" -le 99 ] ||
  { echo "cyclictest_baseline: need interval, loops, hist >= 1 and prio 0..99" >&2; exit 2; }
command -v cyclictest >/dev/null ||
  { echo "cyclictest_baseline: cyclictest not found (Debian package rt-tests)" >&2; exit 1; }

mkdir -p "$out"
hist=$out/cyclictest-hist.txt; json=$out/cyclictest.json; log=$out/cyclictest-stdout.txt
start_utc=$(date -u +%Y-%m-%dT%H:%M:%SZ)

# -m mlockall, -q summary only, -i interval, -l loops, -h histogram of 1 us bins up to hist_us.
# Default mode is clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC, the same as the controller.
aff=(); [ -n "$cpu" ] && aff=(-a "$cpu")
run() { cyclictest -m -q "${aff[@]}" "$@" -i "$interval_us" -l "$loops" -h "$hist_us" --histfile="$hist" \
          --json="$json" >"$log" 2>&1; }
granted=false
args=()
if [ "$prio" -gt 0 ]; then
  if run -p "$prio"; then granted=true; args=(-p "$prio")
  else
    echo "cyclictest_baseline: priority $prio refused, repeating without -p (SCHED_OTHER)" >&2
  fi
fi
if [ "$granted" = false ]; then
  run || { cat "$log" >&2; echo "cyclictest_baseline: cyclictest failed" >&2; exit 1; }
fi

cmdline="cyclictest -m -q ${aff[*]:-} ${args[*]:-} -i $interval_us -l $loops -h $hist_us --histfile=$hist --json=$json"
cat > "$out/cyclictest-meta.json" <<EOF
{
  "cmdline": "$(echo "$cmdline" | tr -s ' ')",
  "interval_us": $interval_us,
  "loops": $loops,
  "hist_us": $hist_us,
  "priority_requested": $prio,
  "priority_granted": $granted,
  "cpu": ${cpu:-null},
  "mlockall_requested": true,
  "start_utc": "$start_utc",
  "kernel": "$(uname -r)"
}
EOF
echo "$hist"
