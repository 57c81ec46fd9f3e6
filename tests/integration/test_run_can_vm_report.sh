#!/usr/bin/env bash
# `make run-can-vm` (tools/run_can_vm.sh): the run folder's timing report has the CAN bus-load
# sections, built from the folder's own candump.log and run/bus_load.json. One short real-time run
# (Problem 8.11, 0.5 s) over socketcan://vcan0 in the CAN test VM (natively where the host has vcan).
#
# Checks, each exact (same files, integer counts):
#   - tools/run_can_vm.sh exits 0 (its own checks passed and the report has both sections);
#   - run/report.md has "## CAN bus load (bus_load.json)" and "## CAN frames (candump -L log)";
#   - the frame count the report states equals the lines of candump.log (counted here with wc), and
#     bus_load.json's "frames" (robot-bench can-busload's count) is the same number;
#   - summary.json's extras.candump.frames is that number too, and its bitrate is flagged as
#     assumed (a vcan has no bitrate; the report must say the load is what a real bus would carry);
#   - every CAN id of the log has its "period of id" row in the report (ids counted here with awk).
# Environment: BUILD_DIR (default build). Skips (one line, exit 77) only with neither qemu nor vcan
# (a failure under CI=true: tools/run_tests.sh).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
fail() { echo "test_run_can_vm_report: FAIL: $*"; exit 1; }
source tests/integration/outcome_lib.sh   # skip (one line, exit 77), retry
command -v qemu-system-x86_64 >/dev/null || [ -e /sys/module/vcan ] || skip "no qemu-system-x86_64 and no vcan"
py=.venv/bin/python
work=$(mktemp -d "${TMPDIR:-/tmp}/test_run_can_vm_report.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=$work/run
bash tools/run_can_vm.sh --build "$build" --duration 0.5 --out "$out" > "$work/log.txt" 2>&1 ||
  { tail -20 "$work/log.txt"; fail "tools/run_can_vm.sh exit status $?"; }
rep=$out/run/report.md
[ -f "$rep" ] || fail "no $rep ($(grep 'timing report' "$work/log.txt"))"
for sec in '## CAN bus load (bus_load.json)' '## CAN frames (candump -L log)'; do
  grep -qxF "$sec" "$rep" || fail "report.md lacks '$sec'"
done
lines=$(grep -c . "$out/candump.log")
[ "$lines" -gt 0 ] || fail "empty candump.log"
stated=$(sed -nE 's/^([0-9]+) frames on .* over [0-9.]+ s .*/\1/p' "$rep")
[ "$stated" = "$lines" ] || fail "report states '$stated' frames, candump.log has $lines lines"
bl=$("$py" -c "import json,sys; print(json.load(open(sys.argv[1]))['frames'])" "$out/run/bus_load.json")
[ "$bl" = "$lines" ] || fail "bus_load.json frames $bl != candump.log lines $lines"
sm=$("$py" -c "import json,sys; c=json.load(open(sys.argv[1]))['extras']['candump']; print(c['frames'], c.get('bitrate_assumed'))" "$out/run/summary.json")
[ "$sm" = "$lines True" ] || fail "summary.json extras.candump: '$sm', want '$lines True'"
grep -q 'assumed: the run states no bitrate' "$rep" || fail "report does not say the bitrate is assumed"
for id in $(awk '{split($3, a, "#"); print a[1]}' "$out/candump.log" | sort -u); do
  hex=$(printf '0x%X' "0x$id")
  grep -qF "| period of id $hex |" "$rep" || fail "no period row for CAN id $hex"
done
echo "test_run_can_vm_report: PASS ($lines frames, $(awk '{split($3, a, "#"); print a[1]}' "$out/candump.log" | sort -u | wc -l) ids, both bus sections)"
