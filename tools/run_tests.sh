#!/usr/bin/env bash
# Runs every test of the project and ends with one summary line "tests: N passed, N failed".
#   tools/run_tests.sh [--unit] BUILD_DIR [BUILD_DIR...]
# For each build dir: every CMocka binary under BUILD_DIR/tests/. Then, with the first build dir's
# binaries: pytest on tests/py, every tests/integration/test_*.sh and tools/bench_check.py (make
# bench-check, one case); the scripts marked
# "# sanitizer: yes" run once more with the second build dir's binaries.
# --unit (make test-unit, the fast tier): the CMocka binaries and pytest only, without the pytest
# files that boot the CAN test VM (tests/py/test_*vm*.py) and without the integration scripts.
# Cases are counted from CMocka's and pytest's own summaries; an integration script is one case.
# A binary that dies without a CMocka summary counts as one failed case.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
unit=0
if [ "${1:-}" = --unit ]; then unit=1; shift; fi
[ $# -ge 1 ] || { echo "run_tests.sh: usage: $0 [--unit] BUILD_DIR [BUILD_DIR...]" >&2; exit 2; }
export BUILD_DIR=$1
log=$(mktemp -d)
pass=0; fail=0; failed_names=()

count_cmocka() { # file -> sets p f
  p=$(grep -oE '\[  PASSED  \] [0-9]+' "$1" | awk '{s+=$4} END{print s+0}')
  f=$(grep -oE '\[  FAILED  \] [0-9]+' "$1" | awk '{s+=$4} END{print s+0}')
}

for b in "$@"; do
  # one CMocka binary per source tests/<area>/test_*.c (a stale binary whose source is gone is not
  # run; a missing one is a failure)
  for src in $(ls tests/*/test_*.c 2>/dev/null | sort); do
    name=${src#tests/}; name=${name%.c}; t=$b/tests/$name
    out="$log/$(echo "$b-$name" | tr / _).log"
    echo "=== $b: $name"
    if [ ! -x "$t" ]; then
      echo "missing: $t (not built)" | tee "$out"; fail=$((fail + 1)); failed_names+=("$b:$name (not built)")
      continue
    fi
    timeout 900 "$t" >"$out" 2>&1; rc=$?
    cat "$out"
    count_cmocka "$out"
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
    pass=$((pass + p)); fail=$((fail + f))
    [ "$rc" -ne 0 ] && failed_names+=("$b:$name (exit $rc)")
  done
done

if compgen -G "tests/py/test_*.py" >/dev/null; then
  echo "=== pytest tests/py"
  out="$log/pytest.log"
  skip_vm=(); [ "$unit" -eq 1 ] && skip_vm=(--ignore-glob='*vm*.py')
  (cd tests/py && "$top/.venv/bin/python" -m pytest -q -p no:cacheprovider "${skip_vm[@]}" .) >"$out" 2>&1; rc=$?
  cat "$out"
  p=$(grep -oE '[0-9]+ passed' "$out" | tail -1 | awk '{print $1+0}'); p=${p:-0}
  f=$(grep -oE '[0-9]+ (failed|error|errors)' "$out" | awk '{s+=$1} END{print s+0}')
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  pass=$((pass + p)); fail=$((fail + f))
  [ "$rc" -ne 0 ] && failed_names+=("pytest (exit $rc)")
fi

run_integration() { # script build_dir label
  local s=$1 b=$2 label=$3 out rc
  echo "=== integration$label: $s"
  out="$log/$(basename "$s")$(echo "$label" | tr / _).log" # the label holds a path: no '/' in a name
  BUILD_DIR=$b timeout 1800 bash "$s" >"$out" 2>&1; rc=$?
  cat "$out"
  if [ "$rc" -eq 0 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); failed_names+=("$s$label (exit $rc)"); fi
}
if [ "$unit" -eq 0 ]; then   # --unit: no integration scripts
  for s in $(ls tests/integration/test_*.sh 2>/dev/null | sort); do
    run_integration "$s" "$1" ""
  done
  # The regression guard (make bench-check): instruction counts against tools/bench-baseline.json,
  # with the first (non-sanitized) build's binaries; one case.
  echo "=== bench-check"
  out="$log/bench-check.log"
  timeout 600 "$top/.venv/bin/python" tools/bench_check.py --build "$1" >"$out" 2>&1; rc=$?
  cat "$out"
  if [ "$rc" -eq 0 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); failed_names+=("bench-check (exit $rc)"); fi
  # Scripts marked "# sanitizer: yes" in their header run again with the binaries of the second
  # build dir (make test passes build/san: ASan + UBSan), so the process-level tests run sanitized.
  if [ $# -ge 2 ]; then
    for s in $(grep -l '^# sanitizer: yes' tests/integration/test_*.sh 2>/dev/null | sort); do
      run_integration "$s" "$2" " [$2]"
    done
  fi
fi

rm -rf "$log"
echo
if [ ${#failed_names[@]} -gt 0 ]; then
  echo "failing:"; printf '  %s\n' "${failed_names[@]}"
fi
echo "tests: $pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$pass" -gt 0 ]
