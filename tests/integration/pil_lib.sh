# Sourced by the tests of the bare-metal image in QEMU (test_pil_*.sh): the repository as the
# working directory, $build, $py, a scratch $work removed on exit, ok/bad counters (the caller
# ends with pil_summary). Skips the caller (outcome_lib.sh: one line, exit 77) only when
# qemu-system-arm is missing; tools/run_tests.sh fails that skip under CI=true unless
# tests/allow-skip.txt lists the test (make doctor requires qemu-system-arm).
set -uo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
source "$top/tests/integration/outcome_lib.sh"   # skip (exit 77), retry
command -v qemu-system-arm >/dev/null ||
  skip "qemu-system-arm not installed (apt-get install qemu-system-arm; tools/setup.sh installs it)"
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0; fail=0
ok() { echo "ok    $*"; pass=$((pass + 1)); }
bad() { echo "FAIL  $*"; fail=$((fail + 1)); }
pil_summary() { echo "$pass passed, $fail failed"; [ "$fail" = 0 ]; }
# pil_run_whole S [MAKE-TARGET...]: builds host_sim, harness, the image of scenarios/S.ini (and the
# targets given), runs the image whole against `host_sim serve` (robot-bench pil) into d=$work/S
# (wall: its wall time in ms) and the in-process harness into $d/ref.csv; on any failure one
# FAIL line and the caller's summary, and the caller exits (status 1).
pil_run_whole() {
  local t0 rc
  s=$1; shift
  make --no-print-directory BUILD="$build" "$build/bin/host_sim" "$build/bin/harness" "$@" \
    "$build/pil/$s.elf" >"$work/build.log" 2>&1 || {
    tail -20 "$work/build.log"; echo "FAIL: building the image failed"; exit 1; }
  d=$work/$s
  t0=$(date +%s%N)
  "$py" -m robot_bench pil --build "$build" --scenario "scenarios/$s.ini" --out "$d" --timeout 900 \
    >"$work/$s.log" 2>&1
  rc=$?
  wall=$(( ($(date +%s%N) - t0) / 1000000 ))
  if [ "$rc" != 0 ] || [ ! -f "$d/ctl.csv" ]; then
    bad "$s: run_pil exit $rc: $(tail -1 "$work/$s.log")"; pil_summary; exit 1
  fi
  "$build/bin/harness" --scenario "scenarios/$s.ini" --log "$d/ref.csv" --quiet >"$work/ref.log" 2>&1 ||
    { bad "$s: harness exit $?: $(tail -1 "$work/ref.log")"; pil_summary; exit 1; }
}
