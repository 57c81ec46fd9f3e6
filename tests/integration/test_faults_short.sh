#!/usr/bin/env bash
# Reduced fault-injection campaign (docs/faults.md): robot-bench faults with 300000 messages per
# channel (>= 10^5 frame corruptions, asserted below: at frame level they cost microseconds), 60
# closed-loop trials, 10 runs under 5 % loss, a 60 s hold for the trip rate. Fails when a row of
# the table is "NO" (a promise that must hold did not; "LIMIT" rows are documented design limits,
# reported, not failures). The real-process rows (kill -9) are left to `make faults`: their
# timing depends on this shared host's scheduling. Uses BUILD_DIR (tools/run_tests.sh) or build/.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
B=${BUILD_DIR:-build}
make --no-print-directory -s BUILD="$B" "$B/faults/frame_campaign" "$B/faults/loop_campaign" >/dev/null
set +e
out=$(.venv/bin/python -m robot_bench faults --build "$B" --messages 300000 --trials 60 --loss-runs 10 \
      --hold-s 60 --no-real); rc=$?
set -e
echo "$out"
n=$(sed -n 's/.* \([0-9][0-9]*\) corruptions injected.*/\1/p' <<<"$out")
# The brief's floor: at least 10^5 injected frame corruptions even in the reduced campaign.
[ -n "$n" ] && [ "$n" -ge 100000 ] || { echo "FAIL: only ${n:-0} corruptions injected (< 100000)"; exit 1; }
[ "$rc" -eq 0 ] || { echo "FAIL: a promise row is NO (exit $rc)"; exit 1; }
echo "PASS: $n corruptions, no NO row"
