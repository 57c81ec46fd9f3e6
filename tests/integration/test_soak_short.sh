#!/usr/bin/env bash
# tier: long
# Short endurance run (docs/faults.md "Endurance"): tools/soak.sh for 60 s, controller + host_sim
# serve over LCM in a private network namespace. Passes when the run completes (controller exit 0)
# and both processes' RSS stays flat after the 5 s warm-up (growth <= 512 kB: every buffer is
# allocated and touched before the loop, so growth would mean an allocation on the 1 kHz path;
# 512 kB leaves room for a few pages of libc/glib bookkeeping). Misses and latency percentiles
# are printed per 10 s window, not judged (shared 2-core host). Needs root for unshare (else a
# skip: one line, exit 77).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
B=${BUILD_DIR:-build}
source tests/integration/outcome_lib.sh   # skip (one line, exit 77)
[ "$(id -u)" -eq 0 ] || skip "needs root for unshare -n (tools/soak.sh's private network namespace)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bash tools/soak.sh --build "$B" --duration 60 --out "$tmp/soak"
