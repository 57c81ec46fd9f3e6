#!/usr/bin/env bash
# Builds the libFuzzer targets tests/fuzz/fuzz_*.c with clang and runs each one for a while.
#
#   tools/fuzz.sh [--build-only] [TARGET...]      (make fuzz; TARGET e.g. fuzz_gray, default all)
#
# Environment:
#   FUZZ_SECONDS   seconds per target (-max_total_time), default 60
#   FUZZ_OUT       output directory, default build/fuzz
#   FUZZ_CFLAGS_EXTRA  extra compiler flags for the fuzz targets (e.g. -DFUZZ_SELFTEST_CRASH)
#   FUZZ_EXTRA_SEEDS   a directory whose files are added to every target's working corpus
#   FUZZ_FRESH=1   start from the seed corpus only (drop what earlier runs found)
#
# Layout under FUZZ_OUT:
#   gen/                generated LCM and CAN code (the Makefile's own generator rule)
#   obj/, lib/          the project sources compiled with -fsanitize=fuzzer-no-link,address,undefined
#   bin/<target>        the fuzz binaries
#   corpus-work/<target>/  working corpus: a COPY of tests/fuzz/corpus/<target>/ plus whatever the
#                       runs found (the committed seed corpus is never written)
#   crashes/<target>/   crash-*, leak-*, timeout-*, oom-* inputs (libFuzzer -artifact_prefix)
#   logs/<target>.log   the full libFuzzer output of the last run
#
# For each target one line: seconds run, executions, coverage (cov: and ft: of libFuzzer's last
# status line), corpus size, new crash files. Exit status 0 if every target built and ran without
# a crash, 1 otherwise (2 for bad usage). Reproduce a crash: FUZZ_OUT/bin/<target> <crash file>.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

seconds=${FUZZ_SECONDS:-60}
out=${FUZZ_OUT:-build/fuzz}
build_only=0
targets=()
for a in "$@"; do
  case "$a" in
    --build-only) build_only=1 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    fuzz_*) targets+=("$a") ;;
    *) echo "fuzz.sh: unknown argument '$a' (expected --build-only or a target name fuzz_*)" >&2; exit 2 ;;
  esac
done
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: FUZZ_SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac
if [ ${#targets[@]} -eq 0 ]; then
  for f in tests/fuzz/fuzz_*.c; do targets+=("$(basename "$f" .c)"); done
fi
for t in "${targets[@]}"; do
  [ -f "tests/fuzz/$t.c" ] || { echo "fuzz.sh: no such target tests/fuzz/$t.c" >&2; exit 2; }
done
command -v clang >/dev/null || { echo "fuzz.sh: clang not found (tools/setup.sh installs it)" >&2; exit 1; }

# Generated code and the LCM/inih paths: reuse the Makefile (its set-up and generator rules).
make --no-print-directory BUILD="$out" "$out/gen/.stamp" >/dev/null || { echo "fuzz.sh: code generation failed" >&2; exit 1; }
cfg() { sed -n "s/^$1 := //p" build/config.mk; }
LCM_CFLAGS=$(cfg LCM_CFLAGS); LCM_LIBS=$(cfg LCM_LIBS); INIH_CFLAGS=$(cfg INIH_CFLAGS); INIH_LIBS=$(cfg INIH_LIBS)

SAN="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
BASE="-std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -g -O1 -I. -I$out/gen/lcm -I$out/gen/can $LCM_CFLAGS $INIH_CFLAGS"
# Our fuzz targets meet the project's strict set; the code under test is built with -Wall only
# (its own gcc build is the one that enforces -Werror; clang's warnings differ).
STRICT="-Wall -Wextra -Werror -pedantic -Wconversion -Wsign-conversion -Wdouble-promotion -Wfloat-equal \
-Wshadow -Wundef -Wcast-align -Wmissing-prototypes -Wstrict-prototypes -Wvla"

# Compile one source to an instrumented object unless it is up to date (-MMD dependencies).
stale() { # obj dep
  [ -f "$1" ] && [ -f "$2" ] || return 0
  local d
  for d in $(sed -e 's/\\$//' -e 's/^[^:]*://' "$2" | tr ' ' '\n' | grep -v ':$' | sort -u); do
    [ -e "$d" ] || return 0
    [ "$d" -nt "$1" ] && return 0
  done
  return 1
}
srcs=$(ls firmware/core/*.c firmware/app/*.c 2>/dev/null
       make --no-print-directory -s BUILD="$out" print-link-src | tr ' ' '\n'
       ls host_sim/*.c firmware/port/linux/*.c firmware/port/host/*.c 2>/dev/null | grep -v '/main\.c$')
objs=()
skipped=()
for s in $srcs; do
  o="$out/obj/${s#"$out"/}"; o="${o%.c}.o"
  mkdir -p "$(dirname "$o")"
  if stale "$o" "${o%.o}.d"; then
    if ! clang $BASE -Wall $SAN -fsanitize=fuzzer-no-link -MMD -MP -c "$s" -o "$o" 2>"${o%.o}.err"; then
      skipped+=("$s"); rm -f "$o"; continue
    fi
  fi
  objs+=("$o")
done
if [ ${#skipped[@]} -gt 0 ]; then
  echo "fuzz.sh: warning: these sources do not compile with clang and are left out:" >&2
  for s in "${skipped[@]}"; do
    e="$out/obj/${s#"$out"/}"; echo "  $s: $(grep -m1 'error' "${e%.c}.err")" >&2
  done
fi
mkdir -p "$out/lib" "$out/bin"
rm -f "$out/lib/libfuzzdeps.a"
ar rcs "$out/lib/libfuzzdeps.a" "${objs[@]}"

failed=0
built=()
for t in "${targets[@]}"; do
  # The target comes first on the line, so a white-box target that #includes a .c file
  # (docs/conventions.md, "Build layout") takes that file's symbols from itself and the archive's copy is not pulled in.
  if clang $BASE $STRICT $SAN -fsanitize=fuzzer ${FUZZ_CFLAGS_EXTRA:-} "tests/fuzz/$t.c" \
       "$out/lib/libfuzzdeps.a" $LCM_LIBS $INIH_LIBS -lm -o "$out/bin/$t" 2>"$out/bin/$t.err"; then
    built+=("$t")
  else
    echo "fuzz.sh: $t: build FAILED:" >&2; head -20 "$out/bin/$t.err" >&2
    failed=1
  fi
done
[ "$build_only" -eq 1 ] && { echo "fuzz.sh: built ${built[*]:-nothing} in $out/bin"; exit $failed; }

mkdir -p "$out/logs"
printf '%-20s %6s %12s %8s %8s %8s %8s\n' target seconds execs cov ft corpus crashes
for t in "${built[@]}"; do
  work="$out/corpus-work/$t"; crash="$out/crashes/$t"
  [ "${FUZZ_FRESH:-0}" = 1 ] && rm -rf "$work"
  mkdir -p "$work" "$crash"
  [ -d "tests/fuzz/corpus/$t" ] && cp -p tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null
  [ -n "${FUZZ_EXTRA_SEEDS:-}" ] && cp -p "$FUZZ_EXTRA_SEEDS"/* "$work"/ 2>/dev/null
  marker=$(mktemp); log="$out/logs/$t.log"
  t0=$(date +%s)
  # -timeout: an input running longer than 10 s is a hang, reported like a crash.
  # LSan (leak detection) is on by default in libFuzzer with ASan.
  "$out/bin/$t" -max_total_time="$seconds" -timeout=10 -print_final_stats=1 \
      -artifact_prefix="$crash/" "$work" >"$log" 2>&1
  rc=$?
  t1=$(date +%s)
  new=$(find "$crash" -maxdepth 1 -type f -newer "$marker" | wc -l)
  rm -f "$marker"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  [ -n "$execs" ] || execs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | awk '{print $2}')
  ft=$(grep -oE 'ft: [0-9]+' "$log" | tail -1 | awk '{print $2}')
  corp=$(find "$work" -maxdepth 1 -type f | wc -l)
  printf '%-20s %6s %12s %8s %8s %8s %8s\n' "$t" "$((t1 - t0))" "${execs:-?}" "${cov:-?}" "${ft:-?}" "$corp" "$new"
  if [ "$rc" -ne 0 ] || [ "$new" -gt 0 ]; then
    failed=1
    echo "  $t: CRASH (exit $rc), input(s) in $crash/, log $log:" >&2
    grep -m3 -E 'ERROR|invariant violated|runtime error|FUZZ_SELFTEST|deadly signal|leak' "$log" | sed 's/^/    /' >&2
  fi
done
exit $failed
