#!/usr/bin/env bash
# Runs every test of the project and ends with the summary line, alone on the last line:
#   tests: N passed, N failed, N skipped
# (CI parses "N passed, N failed", optionally followed by ", N skipped"). Just before it:
# "failing:" (one line per failure), "skipped: N" (one line per skipped case: id [build]: reason)
# and, on the lines right above the summary, "retried: N" (one line per extra attempt a test
# needed: id [build]: why the attempt before failed). Both counts are printed even when 0.
#   tools/run_tests.sh [--unit | --long] BUILD_DIR [BUILD_DIR...]
# For each build dir: every CMocka binary under BUILD_DIR/tests/. Then, with the first build dir's
# binaries: pytest on tests/py, every tests/integration/test_*.sh and robot-bench bench-check (make
# bench-check, one case); the scripts marked
# "# sanitizer: yes" run once more with the second build dir's binaries.
# --unit (make test-unit, the fast tier): the CMocka binaries and pytest only, without the pytest
# files that boot the CAN test VM (tests/py/test_*vm*.py) and without the integration scripts
# (the summary says what the tier left out).
# Tiers of the integration scripts: a script whose header has the line "# tier: long" (long, and
# rarely broken: the fuzzers, the endurance run) is left out of the default run (make test, the
# summary names it) and run by --long (make test-long: those scripts only, with their sanitizer
# pass; .ci/run calls it after make test, so CI runs every script). A script whose header has
# "# sanitizer: long" instead of "# sanitizer: yes" runs in its tier with the first build dir and
# its sanitized pass in the long tier (a long pass whose plain pass already guards make test).
# Counting (each case once: passed, failed or skipped):
#   - CMocka: its own summaries ("[  PASSED  ] N", "[  FAILED  ] N", "[  SKIPPED ] N test(s)",
#     the skipped cases by name); a binary that dies without a summary is one failed case;
#   - pytest (-rs, so the log shows each skip's reason; a JUnit report gives the test ids): its
#     summary line's passed, failed + errors and skipped;
#   - an integration script is one case: exit 0 passed, exit 77 skipped (the reason: its line
#     "<name>: SKIP: <reason>", tests/integration/outcome_lib.sh), anything else failed; a script
#     that prints its own SKIP line and exits 0 failed (it broke the convention);
#   - bench-check is one case; a row it could not measure (verdict "SKIP: ...") makes it a skip;
#   - retries: every line "<name>: RETRY: <reason>" in a script's output (outcome_lib.sh retry);
#     a script that passed after retries counts as passed (outside CI).
# CI=true (CI, .ci/run): a skip or a retry that the allow-list does not name FAILS: that case counts
# as failed instead of skipped or passed, and is listed under "failing:". Allow-lists, committed,
# kept short: tests/allow-skip.txt and tests/allow-retry.txt, one entry a line "<test id>  <reason>"
# (the id exactly, or a shell pattern; '#' starts a comment line; an entry without a reason fails
# the run). Outside CI, skips and retries are reported and do not fail.
# Test ids (the same in every build dir; the lists name the build in brackets):
#   tests/<area>/test_<name>::<case> (CMocka), tests/py/<file>.py::<test> (pytest; a file skipped
#   as a whole at collection: tests/py/<file>.py), tests/integration/test_<name>.sh, bench-check.
# RUN_TESTS_ROOT=DIR: the tree whose tests/ (its allow-lists, and its bench-check when
# it has one) are run, default this repository; the Python is always this repository's .venv
# (tests/py/test_run_tests.py runs a synthetic tree this way).
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
root=$(cd "${RUN_TESTS_ROOT:-$top}" && pwd) || { echo "run_tests.sh: no such tree: $RUN_TESTS_ROOT" >&2; exit 2; }
cd "$root"
py=$top/.venv/bin/python
unit=0; long=0
if [ "${1:-}" = --unit ]; then unit=1; shift
elif [ "${1:-}" = --long ]; then long=1; shift; fi
[ $# -ge 1 ] || { echo "run_tests.sh: usage: $0 [--unit | --long] BUILD_DIR [BUILD_DIR...]" >&2; exit 2; }
# the integration scripts of this run's tier (sorted); long_scripts: those of the long tier
long_scripts=$(grep -l '^# tier: long' tests/integration/test_*.sh 2>/dev/null | sort)
tier_scripts() { # [--sanitizer]: the scripts this tier runs (--sanitizer: their sanitized passes)
  local s
  for s in $(ls tests/integration/test_*.sh 2>/dev/null | sort); do
    if [ "${1:-}" = --sanitizer ]; then
      # "# sanitizer: long": the sanitized pass runs in the long tier, the plain one in the script's
      if grep -q '^# sanitizer: long' "$s"; then [ "$long" -eq 1 ] && echo "$s"; continue; fi
      grep -q '^# sanitizer: yes' "$s" || continue
    fi
    if grep -q '^# tier: long' "$s"; then [ "$long" -eq 1 ] && echo "$s"
    else [ "$long" -eq 0 ] && echo "$s"; fi
  done
}
# the sanitized passes the long tier runs for scripts of the default one
long_san=$(grep -l '^# sanitizer: long' tests/integration/test_*.sh 2>/dev/null | sort)
export BUILD_DIR=$1
ci=0; [ "${CI:-}" = true ] && ci=1
log=$(mktemp -d)
pass=0; fail=0; nskip=0; failed_names=(); skipped_list=(); retried_list=(); durations=()

# ---------------------------------------------------------------- allow-lists (CI=true)
allow_skip=(); allow_retry=(); declare -A allow_used=()
load_allow() { # FILE ARRAY: the ids (or patterns) of FILE into ARRAY
  local -n into=$2
  local line n=0 id why
  into=()
  [ -f "$1" ] || return 0
  while IFS= read -r line || [ -n "$line" ]; do
    n=$((n + 1))
    [[ $line =~ ^[[:space:]]*(#|$) ]] && continue
    read -r id why <<<"$line"
    if [ -z "$why" ]; then
      fail=$((fail + 1)); failed_names+=("$1:$n: '$id' has no reason (an entry is '<test id>  <reason>')")
      continue
    fi
    into+=("$id")
  done <"$1"
}
allowed() { # ARRAY ID: status 0 when an entry of ARRAY is ID or a shell pattern that matches it
  local -n list=$1
  local p
  for p in "${list[@]}"; do
    # shellcheck disable=SC2053  # the entry is a pattern on purpose
    if [ "$p" = "$2" ] || [[ $2 == $p ]]; then allow_used["$1 $p"]=1; return 0; fi
  done
  return 1
}
load_allow tests/allow-skip.txt allow_skip
load_allow tests/allow-retry.txt allow_retry

note_skip() { # ID WHERE REASON: one skipped case (a failed one under CI=true unless allow-listed)
  local entry="$1${2:+ [$2]}: $3"
  if [ "$ci" -eq 1 ] && ! allowed allow_skip "$1"; then
    fail=$((fail + 1)); failed_names+=("$entry (skipped under CI=true; not in tests/allow-skip.txt)")
    return
  fi
  nskip=$((nskip + 1)); skipped_list+=("$entry$([ "$ci" -eq 1 ] && echo ' (allow-listed)')")
}
note_retries() { # ID WHERE LOG: lists the RETRY lines of LOG; sets nr (their number)
  local line
  nr=0
  while IFS= read -r line; do
    nr=$((nr + 1)); retried_list+=("$1${2:+ [$2]}: ${line#*: RETRY: }")
  done < <(grep -E '^[A-Za-z0-9_.+/-]+: RETRY: ' "$3")
}
retries_fail() { # ID WHERE: status 0 when the nr retries just noted fail the case (CI=true, not listed)
  [ "$nr" -gt 0 ] && [ "$ci" -eq 1 ] && ! allowed allow_retry "$1" || return 1
  fail=$((fail + 1))
  failed_names+=("$1${2:+ [$2]} (passed after $nr $([ "$nr" -eq 1 ] && echo retry || echo retries) under CI=true; not in tests/allow-retry.txt)")
}

# ---------------------------------------------------------------- CMocka
count_cmocka() { # file -> sets p f s, and cases (the skipped cases' names, one a line)
  p=$(grep -oE '\[  PASSED  \] [0-9]+' "$1" | awk '{s+=$4} END{print s+0}')
  f=$(grep -oE '\[  FAILED  \] [0-9]+' "$1" | awk '{s+=$4} END{print s+0}')
  s=$(grep -oE '\[  SKIPPED \] [0-9]+ test' "$1" | awk '{s+=$4} END{print s+0}')
  cases=$(awk '/^\[  SKIPPED \] [0-9]+ test\(s\), listed below:/ {n = $4; next}
               n > 0 && /^\[  SKIPPED \] / {sub(/^\[  SKIPPED \] /, ""); print; n--}' "$1")
}

for b in "$@"; do
  [ "$long" -eq 1 ] && break   # the long tier: integration scripts only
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
    k=0
    while IFS= read -r c; do
      [ -n "$c" ] || continue
      note_skip "tests/$name::$c" "$b" "CMocka skip()"; k=$((k + 1))
    done <<<"$cases"
    for ((; k < s; k++)); do note_skip "tests/$name" "$b" "CMocka skip() (case not named in the output)"; done
  done
done

# ---------------------------------------------------------------- pytest
vm_py=()
if [ "$long" -eq 0 ] && compgen -G "tests/py/test_*.py" >/dev/null; then
  echo "=== pytest tests/py"
  out="$log/pytest.log"; xml="$log/pytest.xml"
  skip_vm=()
  if [ "$unit" -eq 1 ]; then skip_vm=(--ignore-glob='*vm*.py'); vm_py=($(ls tests/py/test_*vm*.py 2>/dev/null)); fi
  (cd tests/py && "$py" -m pytest -q -rs -p no:cacheprovider --junitxml="$xml" "${skip_vm[@]}" .) >"$out" 2>&1; rc=$?
  cat "$out"
  # pytest's own summary, its last line: "3 passed, 1 skipped in 0.1s" (-q), "no tests ran", ...
  sum=$(grep -E '^(=+ )?[0-9]+ (passed|failed|skipped|errors?|deselected|xfailed|xpassed|warnings?)\b' "$out" | tail -1)
  p=$(grep -oE '[0-9]+ passed' <<<"$sum" | awk '{s+=$1} END{print s+0}')
  f=$(grep -oE '[0-9]+ (failed|errors?)\b' <<<"$sum" | awk '{s+=$1} END{print s+0}')
  s=$(grep -oE '[0-9]+ skipped' <<<"$sum" | awk '{s+=$1} END{print s+0}')
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  pass=$((pass + p)); fail=$((fail + f))
  [ "$rc" -ne 0 ] && failed_names+=("pytest (exit $rc)")
  # the skipped tests' ids and reasons, from the JUnit report (xfail is not a skip)
  k=0
  while IFS=$'\t' read -r id why; do
    [ -n "$id" ] || continue
    note_skip "$id" "" "$why"; k=$((k + 1))
  done < <([ -f "$xml" ] && "$py" - "$xml" <<'PY'
import ast, os, sys, xml.etree.ElementTree as ET
for tc in ET.parse(sys.argv[1]).iter("testcase"):
    sk = tc.find("skipped")
    if sk is None or sk.get("type") == "pytest.xfail":
        continue
    cls, name, why = tc.get("classname", ""), tc.get("name", ""), sk.get("message", "")
    if not cls:  # skipped at collection: the file as a whole; text = (path, line, "Skipped: why")
        tid = f"tests/py/{name}.py"
        try:
            why = str(ast.literal_eval(sk.text or "")[2]).removeprefix("Skipped: ")
        except (ValueError, SyntaxError, IndexError, TypeError):
            why = (sk.text or why).strip()
    else:        # classname: module[.Class]
        mod, *inner = cls.split(".")
        tid = "::".join([f"tests/py/{mod}.py", *inner, name])
    print(f"{tid}\t{' '.join(why.split()) or 'pytest skip (no reason given)'}")
PY
)
  for ((; k < s; k++)); do note_skip "tests/py" "" "pytest skip (not in the JUnit report; see SKIPPED above)"; done
fi

# ---------------------------------------------------------------- integration scripts
run_integration() { # script build_dir label ('' or the build dir of the sanitizer pass)
  local s=$1 b=$2 label=$3 out rc name why
  name=$(basename "$s" .sh)
  echo "=== integration${label:+ [$label]}: $s"
  out="$log/$name$(echo "$label" | tr / _).log" # the label holds a path: no '/' in a name
  local t0=$SECONDS
  BUILD_DIR=$b timeout 1800 bash "$s" >"$out" 2>&1; rc=$?
  cat "$out"
  durations+=("$((SECONDS - t0)) $s${label:+ [$label]}")
  echo "=== $((SECONDS - t0)) s: $s${label:+ [$label]}"
  note_retries "$s" "$label" "$out"
  case $rc in
    0)
      if grep -qE "^$name(\\.sh)?: SKIP: " "$out"; then
        fail=$((fail + 1))
        failed_names+=("$s${label:+ [$label]} (printed '$name: SKIP:' and exited 0; a skip exits 77: tests/integration/outcome_lib.sh)")
      elif ! retries_fail "$s" "$label"; then
        pass=$((pass + 1))
      fi ;;
    77)
      why=$(sed -nE "s/^$name(\\.sh)?: SKIP: //p" "$out" | tail -1)
      [ -n "$why" ] || why=$(sed -nE 's/^[A-Za-z0-9_.+/-]+: SKIP: //p' "$out" | tail -1)
      note_skip "$s" "$label" "${why:-exit 77 without a '$name: SKIP: <reason>' line}" ;;
    *)
      fail=$((fail + 1)); failed_names+=("$s${label:+ [$label]} (exit $rc)") ;;
  esac
}
if [ "$unit" -eq 0 ]; then   # --unit: no integration scripts
  for s in $(tier_scripts); do
    run_integration "$s" "$1" ""
  done
fi
if [ "$unit" -eq 0 ] && [ "$long" -eq 0 ]; then  # not in the long tier: these two cases
  # The regression guard (make bench-check): instruction counts against tools/bench-baseline.json,
  # with the first (non-sanitized) build's binaries; one case.
  if [ -f tools/robot_bench/bench_check.py ]; then
    echo "=== bench-check"
    out="$log/bench-check.log"
    timeout 600 "$py" -m robot_bench bench-check --build "$1" >"$out" 2>&1; rc=$?
    cat "$out"
    # a row it could not measure here: "ROW  -  -  -  -  SKIP: why" (robot-bench bench-check compare)
    rows=$(sed -nE 's/^([^ ]+) +- +- +- +- +SKIP: (.*)$/\1 (\2)/p' "$out" | paste -sd ';' | sed 's/;/; /g')
    if [ "$rc" -ne 0 ]; then fail=$((fail + 1)); failed_names+=("bench-check (exit $rc)")
    elif [ -n "$rows" ]; then note_skip bench-check "" "rows not measured: $rows"
    else pass=$((pass + 1)); fi
  fi
  # A sample of the mutation campaign (make mutants-sample, docs/mutants.md): 8 mutants of
  # tests/mutants/mutants.toml, each built in a private copy and run against the CMocka binaries;
  # one case, failed if a sampled mutant survives or an entry is stale.
  if [ -f tools/robot_bench/mutants.py ]; then
    echo "=== mutants-sample"
    out="$log/mutants-sample.log"
    timeout 900 "$py" -m robot_bench mutants --sample 8 --pytest never >"$out" 2>&1; rc=$?
    cat "$out"
    if [ "$rc" -ne 0 ]; then fail=$((fail + 1)); failed_names+=("mutants-sample (exit $rc)")
    else pass=$((pass + 1)); fi
  fi
fi
if [ "$unit" -eq 0 ]; then
  # Scripts marked "# sanitizer: yes" in their header run again with the binaries of the second
  # build dir (make test passes build/san: ASan + UBSan), so the process-level tests run sanitized.
  if [ $# -ge 2 ]; then
    for s in $(tier_scripts --sanitizer); do
      run_integration "$s" "$2" "$2"
    done
  fi
fi

rm -rf "$log"
echo
if [ "$unit" -eq 1 ]; then
  n_int=$(ls tests/integration/test_*.sh 2>/dev/null | wc -l)
  bc=; [ -f tools/robot_bench/bench_check.py ] && bc=", bench-check"
  echo "not in the --unit tier (make test runs them): $n_int integration scripts$bc${vm_py[*]:+, ${vm_py[*]}}"
elif [ "$long" -eq 0 ] && [ -n "$long_scripts$long_san" ]; then
  echo "not in this tier (make test-long runs them, and CI after make test): $(echo $long_scripts)${long_san:+; the sanitized passes of $(echo $long_san)}"
fi
if [ "$ci" -eq 1 ]; then   # an allow-list entry that nothing needed: say so (keep the lists short)
  for a in allow_skip allow_retry; do
    declare -n entries=$a
    for p in "${entries[@]}"; do
      [ -n "${allow_used["$a $p"]:-}" ] || echo "note: tests/${a/_/-}.txt lists $p, which this run did not need"
    done
    unset -n entries
  done
fi
if [ ${#durations[@]} -gt 0 ]; then  # where the time goes (make test should stay under about 20 minutes)
  echo "slowest integration scripts (s):"
  printf '%s\n' "${durations[@]}" | sort -rn | head -8 | sed 's/^/  /'
  echo "integration total: $(printf '%s\n' "${durations[@]}" | awk '{s+=$1} END{print s+0}') s"
fi
if [ ${#failed_names[@]} -gt 0 ]; then
  echo "failing:"; printf '  %s\n' "${failed_names[@]}"
fi
echo "skipped: $nskip"
[ ${#skipped_list[@]} -gt 0 ] && printf '  %s\n' "${skipped_list[@]}"
echo "retried: ${#retried_list[@]}"
[ ${#retried_list[@]} -gt 0 ] && printf '  %s\n' "${retried_list[@]}"
echo "tests: $pass passed, $fail failed, $nskip skipped"
[ "$fail" -eq 0 ] && [ "$pass" -gt 0 ]
