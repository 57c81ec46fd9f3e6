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
