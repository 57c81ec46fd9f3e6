# Sourced by the tests of the bare-metal image in QEMU (test_pil_*.sh): the repository as the
# working directory, $build, $py, a scratch $work removed on exit, ok/bad counters (the caller
# ends with pil_summary). Skips the caller (one line, exit 0) only when qemu-system-arm is missing
# and CI is not set; with CI set that is a failure.
set -uo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
if ! command -v qemu-system-arm >/dev/null; then
  [ -z "${CI:-}" ] && { echo "$(basename "$0"): SKIP: qemu-system-arm not installed"; exit 0; }
  echo "FAIL: qemu-system-arm not installed (CI)"; exit 1
fi
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0; fail=0
ok() { echo "ok    $*"; pass=$((pass + 1)); }
bad() { echo "FAIL  $*"; fail=$((fail + 1)); }
pil_summary() { echo "$pass passed, $fail failed"; [ "$fail" = 0 ]; }
