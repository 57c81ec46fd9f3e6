#!/usr/bin/env bash
# tier: long
# Every libFuzzer target of tests/fuzz for a short time (FUZZ_SECONDS, default 15): how CI "runs
# each fuzzer for a short time". Fails if any target fails to build or crashes (an ASan/UBSan/LSan
# report, a violated invariant, a hang over 10 s).
#
# First it checks that it CAN fail: fuzz_gray built with -DFUZZ_SELFTEST_CRASH aborts on an input
# starting with "CRSH"; run once through tools/fuzz.sh with that input as a seed, fuzz.sh must exit
# non-zero, say CRASH, and save that input under crashes/fuzz_gray/ (in build/fuzz-selftest, so the
# real build/fuzz is not touched), and the saved input must reproduce the crash.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
fail() { echo "FAIL: $*"; exit 1; }

# ---- 1. the check can fail
self=build/fuzz-selftest
seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
printf 'CRSH-selftest' > "$seeds/crash-me"
rm -rf "$self/crashes/fuzz_gray"
out=$(FUZZ_OUT=$self FUZZ_SECONDS=5 FUZZ_FRESH=1 FUZZ_EXTRA_SEEDS=$seeds \
      FUZZ_CFLAGS_EXTRA=-DFUZZ_SELFTEST_CRASH bash tools/fuzz.sh fuzz_gray 2>&1); rc=$?
echo "$out"
[ "$rc" -ne 0 ] || fail "fuzz.sh exited 0 on a target that crashes"
grep -q CRASH <<<"$out" || fail "fuzz.sh did not report the crash"
saved=$(find "$self/crashes/fuzz_gray" -maxdepth 1 -type f -name 'crash-*' | head -1)
[ -n "$saved" ] || fail "no crash input saved in $self/crashes/fuzz_gray/"
[ "$(head -c 4 "$saved")" = CRSH ] || fail "the saved input is not the crashing one: $saved"
"$self/bin/fuzz_gray" "$saved" >/dev/null 2>&1 && fail "the saved input does not reproduce the crash"
echo "selftest: a crashing target fails the run and its input is saved ($saved)"

# ---- 2. the real targets, a short run each
FUZZ_SECONDS=${FUZZ_SECONDS:-15} bash tools/fuzz.sh || fail "a fuzz target crashed or did not build (see above)"
echo "PASS: every fuzz target ran ${FUZZ_SECONDS:-15} s without a crash"
