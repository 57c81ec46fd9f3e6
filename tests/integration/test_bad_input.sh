#!/usr/bin/env bash
# Bad input to the command-line programs: malformed scenario files (INI syntax error, unknown
# section, unknown key, bad number, out-of-range value, missing file), wrong and unknown options,
# unknown or unavailable transports, bad `--set SECTION.KEY=VALUE` overrides. For host_sim (run, bench, model, serve), the controller and
# the harness, from BUILD_DIR/bin (default build/bin) and, if present, the sanitizer build
# SAN_BUILD_DIR/bin (default build/san/bin). A program missing from one of those directories is
# a skip (one line, exit 77, outcome_lib.sh) after every other program's cases ran and passed.
#
# The contract (README / each program's --help): exit status exactly 2, exactly ONE line on
# stderr that starts with the program's name and names what is wrong (the key, section, option,
# override or URL) and where (the file, and the line for a line-level error), never a crash: no "Sanitizer", "runtime error" or "Segmentation"
# in the output, no signal, no hang (20 s limit per case).
#
# No raw control character either (a carriage return echoed from a file must show as \r).
# --help of each program: exit 0, the usage on stdout, nothing on stderr.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0; failed=(); not_built=()
source tests/integration/outcome_lib.sh   # skip (one line, exit 77)

# ---------------------------------------------------------------- scenario files
good=scenarios/p8_5.ini           # plant [joint] + controller sections, period 0.001
[ -f "$good" ] || { echo "FAIL: $good missing"; exit 1; }
mk() { printf '%b' "$2" > "$tmp/$1.ini"; echo "$tmp/$1.ini"; }
s_syntax=$(mk syntax '[plant]\nkind = joint\nthis line has no equals sign\n')           # line 3
s_unclosed=$(mk unclosed '[plant]\nkind = joint\n[sim\nperiod_s = 0.001\n')             # line 3
s_section=$(mk section '[plant]\nkind = joint\n\n[bogus_section]\nx = 1\n')             # line 5
s_key=$(mk key '[plant]\nkind = joint\n[sim]\nperiod_zz = 0.001\n')                     # line 4
s_number=$(mk number '[plant]\nkind = joint\n[sim]\nperiod_s = 1e-3abc\n')              # line 4
s_range=$(mk range '[plant]\nkind = joint\n[sim]\nsubsteps = -5\n')                     # line 4
s_first=$(mk first '[plant]\nkind = joint\n[sim]\nno equals here\nperiod_zz = 1\n')      # line 4, not 5
s_cr=$(mk cr '[plant]\nkind = jo\rint\n')                                                # line 2
s_missing=$tmp/does_not_exist.ini
s_dir=$tmp/a_folder.ini; mkdir -p "$s_dir"                                               # a directory
s_nul=$tmp/nul.ini; printf '[plant]\nkind = jo\000int\n' > "$s_nul"                     # line 2
long_out=$tmp/$(printf 'd%.0s' $(seq 1 1100))                                           # > 1023 chars
# the controller's own sections (the plant parser skips them, and the controller the others)
s_ckey=$(cat "$good"; printf '\n[controller.joint1]\nbogus_gain = 1\n'); s_ckey_f=$tmp/ckey.ini
printf '%s\n' "$s_ckey" > "$s_ckey_f"; ckey_line=$(grep -n '^bogus_gain' "$s_ckey_f" | cut -d: -f1)
s_cnum_f=$tmp/cnum.ini; sed 's/^kp = 25/kp = 2x5/' "$good" > "$s_cnum_f"; cnum_line=$(grep -n '^kp = 2x5' "$s_cnum_f" | cut -d: -f1)
s_csyn_f=$tmp/csyn.ini; sed 's/^\[controller\]$/[controller/' "$good" > "$s_csyn_f"; csyn_line=$(grep -n '^\[controller$' "$s_csyn_f" | cut -d: -f1)
s_cfirst_f=$tmp/cfirst.ini; sed 's/^kp = 25/kp = 25\nkp 26/' "$good" > "$s_cfirst_f"; printf '[controller.joint1]\nbogus_gain = 1\n' >> "$s_cfirst_f"
cfirst_line=$(grep -n '^kp 26$' "$s_cfirst_f" | cut -d: -f1)
s_crange_f=$tmp/crange.ini; sed 's/^kp = 25/kp = -25/' "$good" > "$s_crange_f"
grep -q '^kp = -25' "$s_crange_f" || { echo "FAIL: $good no longer has 'kp = 25' (update this test)"; exit 1; }
# [faults] (msgs/link/link_faults.h): read by BOTH parsers, so every program reports the same line
fline=$(($(wc -l <"$good") + 2))   # the key's line: after the file and the [faults] header
mkf() { { cat "$good"; printf '[faults]\n%s\n' "$2"; } > "$tmp/$1.ini"; echo "$tmp/$1.ini"; }
[ "$(tail -c 1 "$good" | od -An -c | tr -d ' ')" = '\n' ] || { echo "FAIL: $good must end with a newline"; exit 1; }
f_spec=$(mkf fspec 'state_inject = drop:0.5')
f_cmd=$(mkf fcmd 'cmd_inject = bogus:0.1')
f_delay=$(mkf fdelay 'inject_delay_msgs = 40')
f_cool=$(mkf fcool 'inject_cooldown = 1001')
f_cool0=$(mkf fcool0 "$(printf 'cmd_inject = reorder:0.01\nstate_inject = delay:0.01\ninject_cooldown = 0')")
f_seed=$(mkf fseed 'inject_seed = abc')
f_key=$(mkf fkey 'inject_sed = 1')
f_can_s=$(mkf fcans 'state_inject = truncate:0.01')    # CAN-only kinds on an LCM link
f_can_c=$(mkf fcanc 'cmd_inject = wrong_node:0.01')

# check PROG CASE WANT_SUBSTRINGS(| separated) -- argv...
check() {
  local prog=$1 name=$2 want=$3; shift 4
  local out="$tmp/out" err="$tmp/err" rc lines msg bad=""
  timeout 20 "$@" >"$out" 2>"$err" </dev/null; rc=$?
  lines=$(wc -l <"$err")
  msg=$(head -c 300 "$err" | tr '\n' '~')
  [ "$rc" -eq 2 ] || bad+="exit $rc (want 2); "
  [ "$rc" -eq 124 ] && bad+="hung (killed after 20 s); "
  [ "$(head -c "${#prog}" "$err")" = "$prog" ] || bad+="does not start with '$prog'; "
  [ "$lines" -eq 1 ] && [ -s "$err" ] && [ "$(tail -c 1 "$err" | od -An -c | tr -d ' ')" = '\n' ] ||
    bad+="$lines lines on stderr (want exactly 1); "
  if grep -qE 'Sanitizer|runtime error:|Segmentation fault|core dumped' "$out" "$err"; then bad+="crash report; "; fi
  if LC_ALL=C grep -q '[[:cntrl:]]' <(tr -d '\n' <"$err"); then bad+="raw control character on stderr; "; fi
  local IFS='|' w
  for w in $want; do
    [ -z "$w" ] && continue
    grep -qF -- "$w" "$err" || bad+="message lacks '$w'; "
  done
  unset IFS
  local tag="$prog [${bindir}]: $name"
  if [ -z "$bad" ]; then
    echo "ok    $tag: $(head -c 160 "$err" | tr -d '\n')"; pass=$((pass + 1))
  else
    echo "FAIL  $tag: $bad stderr: $msg"; fail=$((fail + 1)); failed+=("$tag")
  fi
}

# check_help PROG CASE -- argv...: exit 0, "usage:" on stdout, stderr empty
check_help() {
  local prog=$1 name=$2; shift 3
  local out="$tmp/out" err="$tmp/err" rc bad=""
  timeout 20 "$@" >"$out" 2>"$err" </dev/null; rc=$?
  [ "$rc" -eq 0 ] || bad+="exit $rc (want 0); "
  grep -q '^usage:' "$out" || bad+="no 'usage:' line on stdout; "
  [ -s "$err" ] && bad+="stderr not empty; "
  local tag="$prog [${bindir}]: $name"
  if [ -z "$bad" ]; then
    echo "ok    $tag: $(wc -l <"$out") lines of usage on stdout"; pass=$((pass + 1))
  else
    echo "FAIL  $tag: $bad stderr: $(head -c 300 "$err" | tr '\n' '~')"; fail=$((fail + 1)); failed+=("$tag")
  fi
}

# check_version PROG NAME -- argv...: exit 0, ONE line "NAME (robot-bench) VERSION" on stdout,
# VERSION non-empty (the build's git description or VERSION file), nothing on stderr
check_version() {
  local prog=$1 name=$2; shift 3
  local out="$tmp/out" err="$tmp/err" rc bad=""
  timeout 20 "$@" >"$out" 2>"$err" </dev/null; rc=$?
  [ "$rc" -eq 0 ] || bad+="exit $rc (want 0); "
  [ "$(wc -l <"$out")" -eq 1 ] && grep -qE "^$name \(robot-bench\) [^ ]+$" "$out" ||
    bad+="stdout is not one line '$name (robot-bench) VERSION'; "
  [ -s "$err" ] && bad+="stderr not empty; "
  local tag="$prog [${bindir}]: --version"
  if [ -z "$bad" ]; then
    echo "ok    $tag: $(cat "$out")"; pass=$((pass + 1))
  else
    echo "FAIL  $tag: $bad stdout: $(head -c 200 "$out" | tr '\n' '~')"; fail=$((fail + 1)); failed+=("$tag")
  fi
}

# plant-side scenario errors, for every program that reads the plant sections
plant_cases() { # prog label argv-prefix...
  local prog=$1 l=$2; shift 2
  check "$prog" "${l}syntax error" "syntax.ini:3:" -- "$@" "$s_syntax"
  check "$prog" "${l}unclosed section" "unclosed.ini:3:" -- "$@" "$s_unclosed"
  check "$prog" "${l}unknown section" "section.ini:5:|bogus_section" -- "$@" "$s_section"
  check "$prog" "${l}unknown key" "key.ini:4:|period_zz" -- "$@" "$s_key"
  check "$prog" "${l}bad number" "number.ini:4:|period_s" -- "$@" "$s_number"
  check "$prog" "${l}out of range" "range.ini:4:|substeps" -- "$@" "$s_range"
  check "$prog" "${l}missing file" "does_not_exist.ini" -- "$@" "$s_missing"
  check "$prog" "${l}first error wins" "first.ini:4:|no equals here" -- "$@" "$s_first"
  check "$prog" "${l}carriage return in a value" 'cr.ini:2:|jo\rint' -- "$@" "$s_cr"
  check "$prog" "${l}a directory as the scenario" "a_folder.ini|Is a directory" -- "$@" "$s_dir"
  check "$prog" "${l}NUL byte in a line" "nul.ini:2:|NUL byte" -- "$@" "$s_nul"
}
# [faults] errors, for every program that reads a scenario (both parsers read the section)
faults_cases() { # prog label argv-prefix...
  local prog=$1 l=$2; shift 2
  check "$prog" "${l}[faults] bad state_inject" "fspec.ini:$fline:|[faults] state_inject|drop:0.5" -- "$@" "$f_spec"
  check "$prog" "${l}[faults] unknown kind" "fcmd.ini:$fline:|[faults] cmd_inject|bogus" -- "$@" "$f_cmd"
  check "$prog" "${l}[faults] delay out of range" "fdelay.ini:$fline:|inject_delay_msgs|2..30" -- "$@" "$f_delay"
  check "$prog" "${l}[faults] cooldown out of range" "fcool.ini:$fline:|inject_cooldown|0..1000|1001" -- "$@" "$f_cool"
  check "$prog" "${l}[faults] bad seed" "fseed.ini:$fline:|inject_seed|abc" -- "$@" "$f_seed"
  check "$prog" "${l}[faults] unknown key" "fkey.ini:$fline:|[faults] inject_sed" -- "$@" "$f_key"
}
# controller-side scenario errors, for every program that reads the controller sections
ctl_cases() { # prog label argv-prefix...
  local prog=$1 l=$2; shift 2
  check "$prog" "${l}unclosed controller section" "csyn.ini:$csyn_line:" -- "$@" "$s_csyn_f"
  check "$prog" "${l}unknown controller key" "ckey.ini:$ckey_line:|bogus_gain" -- "$@" "$s_ckey_f"
  check "$prog" "${l}bad controller number" "cnum.ini:$cnum_line:|kp" -- "$@" "$s_cnum_f"
  check "$prog" "${l}out-of-range gain" "crange.ini|gain" -- "$@" "$s_crange_f"
  check "$prog" "${l}first controller error wins" "cfirst.ini:$cfirst_line:|kp 26" -- "$@" "$s_cfirst_f"
}

# --set overrides: checked by the readers' own tables, one line behind "PROG: --set TEXT: "
many_sets=(); for i in $(seq 1 33); do many_sets+=(--set "sim.seed=$i"); done
set_plant_cases() { # prog label argv...
  local prog=$1 l=$2; shift 2
  check "$prog" "${l}--set bad number" ": --set sim.period_s=1e-3abc: expected|text after the number" -- "$@" --set sim.period_s=1e-3abc
  check "$prog" "${l}--set out of range" "--set sim.substeps=0: expected an integer|'0'" -- "$@" --set sim.substeps=0
  check "$prog" "${l}--set unknown section" "--set bogus_section.x=1|[bogus_section]" -- "$@" --set bogus_section.x=1
  check "$prog" "${l}--set unknown key" "--set sim.period_zz=1|period_zz" -- "$@" --set sim.period_zz=1
  check "$prog" "${l}--set without =" "--set sim.seed: expected SECTION.KEY=VALUE" -- "$@" --set sim.seed
  check "$prog" "${l}--set without a section" "--set seed=1: expected SECTION.KEY=VALUE" -- "$@" --set seed=1
  check "$prog" "${l}--set carriage return" '--set sim.seed=1\r2' -- "$@" --set "$(printf 'sim.seed=1\r2')"
  check "$prog" "${l}33 overrides" "--set sim.seed=33|at most 32" -- "$@" "${many_sets[@]}"
  check "$prog" "${l}--set [faults] bad seed" "--set faults.inject_seed=abc|inject_seed" -- "$@" --set faults.inject_seed=abc
}
set_ctl_cases() { # prog label argv...
  local prog=$1 l=$2; shift 2
  check "$prog" "${l}--set bad controller number" "$prog: --set controller.joint1.kp=abc: expected a number|got 'abc' (not a number)" -- "$@" --set controller.joint1.kp=abc
  check "$prog" "${l}--set unknown controller key" "--set controller.joint1.kpp=1|'kpp'" -- "$@" --set controller.joint1.kpp=1
  check "$prog" "${l}--set unknown controller section" "--set controller.joint5.kp=1|controller.joint1 .. controller.joint4" -- "$@" --set controller.joint5.kp=1
  check "$prog" "${l}--set a joint the controller does not drive" "[controller.joint3]: the controller drives 2 joints" -- "$@" --set controller.joint3.kp=1
  check "$prog" "${l}--set bad controller kind" "--set controller.kind=no_such_law|no_such_law" -- "$@" --set controller.kind=no_such_law
  check "$prog" "${l}--set rejected gain" "p8_5.ini: [controller]|gain" -- "$@" --set controller.joint1.kp=-25
  check "$prog" "${l}--set later error wins over none" "--set controller.joint1.kv=x" -- "$@" --set controller.joint1.kp=6.25 --set controller.joint1.kv=x
}

sets=("${BUILD_DIR:-build}/bin")
san=${SAN_BUILD_DIR:-build/san}/bin
[ -d "$san" ] && [ "$san" != "${sets[0]}" ] && sets+=("$san")
ran=0
for bindir in "${sets[@]}"; do
  hs=$bindir/host_sim ctl=$bindir/controller hn=$bindir/harness
  if [ -x "$hs" ]; then
    ran=1
    for sub in "run" "bench" "model arm2"; do
      # shellcheck disable=SC2086
      plant_cases host_sim "$sub: " "$hs" $sub --scenario
    done
    plant_cases host_sim "serve: " "$hs" serve --out "$tmp/serve-out" --link lcm://memq:// --scenario
    faults_cases host_sim "serve: " "$hs" serve --out "$tmp/serve-out" --link lcm://memq:// --scenario
    faults_cases host_sim "run: " "$hs" run --scenario
    check host_sim "serve: [faults] CAN-only kind on LCM" "fcans.ini|[faults] state_inject|socketcan" -- "$hs" serve --out "$tmp/so" --link lcm://memq:// --scenario "$f_can_s"
    check host_sim "serve: bad --inject-delay" "--inject-delay|31" -- "$hs" serve --scenario "$good" --inject-delay 31
    check host_sim "serve: bad --inject-cooldown" "--inject-cooldown|0..1000|-2" -- "$hs" serve --scenario "$good" --inject-cooldown -2
    check host_sim "serve: cooldown 0 with delay" "fcool0.ini|[faults] state_inject|cooldown >= 1" -- "$hs" serve --out "$tmp/so" --link lcm://memq:// --scenario "$f_cool0"
    check host_sim "serve: unknown socketcan option" "socketcan|e2e=3|e2e=1 or ?e2e=2" -- "$hs" serve --scenario "$good" --out "$tmp/so" --link "socketcan://vcan0?e2e=3"
    check host_sim "serve: --inject delay P too big" "--inject|delay:0.3" -- "$hs" serve --scenario "$good" --inject delay:0.3
    for sub in "run" "bench"; do
      # shellcheck disable=SC2086
      set_plant_cases host_sim "$sub: " "$hs" $sub --scenario "$good"
    done
    # values reads only the keys asked for (the file's other keys are not checked either)
    check host_sim "values: --set bad number" "host_sim values: --set sim.period_s=x: expected a number|'x'" -- "$hs" values --scenario "$good" --set sim.period_s=x sim.period_s
    check host_sim "values: --set without =" "host_sim values: --set sim.seed: expected SECTION.KEY=VALUE" -- "$hs" values --scenario "$good" --set sim.seed sim.seed
    set_plant_cases host_sim "serve: " "$hs" serve --out "$tmp/serve-out" --link lcm://memq:// --scenario "$good"
    check host_sim "unknown command" "frobnicate" -- "$hs" frobnicate
    check host_sim "no command" "command" -- "$hs"
    check host_sim "model: unknown model" "arm3" -- "$hs" model arm3 --scenario "$good"
    check host_sim "run: option without its value" "--scenario|value" -- "$hs" run --scenario
    check host_sim "run: unknown short option" "'-x'" -- "$hs" run -x --scenario "$good"
    check_help host_sim "--help" -- "$hs" --help
    check_help host_sim "run --help" -- "$hs" run --help
    check_help host_sim "serve --help" -- "$hs" serve --help
    check_version host_sim host_sim -- "$hs" --version
    check_version "host_sim serve" host_sim -- "$hs" serve --version
    check_version "host_sim run" host_sim -- "$hs" run --version
    check host_sim "run: unknown option" "--bogus" -- "$hs" run --bogus --scenario "$good"
    check host_sim "run: bad --duration" "--duration|abc" -- "$hs" run --scenario "$good" --duration abc
    check host_sim "run: no --scenario" "--scenario" -- "$hs" run
    check host_sim "run: extra argument" "stray" -- "$hs" run --scenario "$good" stray
    check host_sim "serve: unknown option" "--bogus" -- "$hs" serve --bogus --scenario "$good"
    check host_sim "serve: bad --mode" "--mode|sideways" -- "$hs" serve --scenario "$good" --mode sideways
    check host_sim "serve: --watchdog-periods 0" "--watchdog-periods|0" -- "$hs" serve --scenario "$good" --watchdog-periods 0
    check host_sim "serve: --duration below one period" "--duration|0.0004|less than one" -- "$hs" serve --scenario "$good" --duration 0.0004
    check host_sim "serve: an --out path too long" "host_sim serve: cannot create|File name too long" -- "$hs" serve --scenario "$good" --link lcm://memq:// --out "$long_out"
    check host_sim "serve: --priority 100" "--priority|100" -- "$hs" serve --scenario "$good" --priority 100
    check host_sim "serve: unknown transport" "bogus://x" -- "$hs" serve --scenario "$good" --out "$tmp/so" --link bogus://x
    check host_sim "serve: missing CAN interface" "socketcan" -- "$hs" serve --scenario "$good" --out "$tmp/so" --link socketcan://nosuchcan0
    check host_sim "serve: unknown LCM provider" "nosuchprov" -- "$hs" serve --scenario "$good" --out "$tmp/so" --link lcm://nosuchprov://x
    check host_sim "serve: LCM URL without ://" "memq" -- "$hs" serve --scenario "$good" --out "$tmp/so" --link lcm://memq
  else
    echo "skip  $hs: not built"; not_built+=("$hs")
  fi
  if [ -x "$ctl" ]; then
    ran=1
    ctl_cases controller "" "$ctl" --out "$tmp/ctl-out" --link lcm://memq:// --scenario
    faults_cases controller "" "$ctl" --out "$tmp/ctl-out" --link lcm://memq:// --scenario
    check controller "[faults] CAN-only kind on LCM" "fcanc.ini|[faults] cmd_inject|socketcan" -- "$ctl" --out "$tmp/co" --link lcm://memq:// --scenario "$f_can_c"
    check controller "bad --inject" "--inject|bogus:0.1" -- "$ctl" --scenario "$good" --inject bogus:0.1
    check controller "--inject P too big" "--inject|drop:0.5" -- "$ctl" --scenario "$good" --inject drop:0.5
    check controller "--inject CAN-only kind on LCM" "--inject|socketcan" -- "$ctl" --scenario "$good" --out "$tmp/co" --link lcm://memq:// --inject truncate:0.01
    check controller "bad --inject-seed" "--inject-seed|-3" -- "$ctl" --scenario "$good" --inject-seed -3
    check controller "--inject-delay 1" "--inject-delay|1" -- "$ctl" --scenario "$good" --inject-delay 1
    check controller "--inject-delay 31" "--inject-delay|31" -- "$ctl" --scenario "$good" --inject-delay 31
    check controller "--inject-cooldown 1.5" "--inject-cooldown|0..1000|1.5" -- "$ctl" --scenario "$good" --inject-cooldown 1.5
    check controller "cooldown 0 with reorder" "fcool0.ini|[faults] cmd_inject|cooldown >= 1" -- "$ctl" --out "$tmp/co" --link lcm://memq:// --scenario "$f_cool0"
    check controller "--inject reorder, --inject-cooldown 0" "controller: --inject|cooldown >= 1" -- "$ctl" --out "$tmp/co" --link lcm://memq:// --scenario "$good" --inject reorder:0.01 --inject-cooldown 0
    check controller "unknown socketcan option" "socketcan|e2e=3|e2e=1 or ?e2e=2" -- "$ctl" --scenario "$good" --out "$tmp/co" --link "socketcan://vcan0?e2e=3"
    check controller "socketcan option without interface" "bad interface name" -- "$ctl" --scenario "$good" --out "$tmp/co" --link "socketcan://?e2e=1"
    check controller "missing file" "does_not_exist.ini" -- "$ctl" --out "$tmp/co" --scenario "$s_missing"
    set_ctl_cases controller "" "$ctl" --out "$tmp/ctl-out" --link lcm://memq:// --scenario "$good"
    check controller "33 overrides" "--set sim.seed=33|at most 32" -- "$ctl" --scenario "$good" "${many_sets[@]}"
    check controller "unknown option" "--bogus" -- "$ctl" --bogus --scenario "$good"
    check controller "bad --mode" "--mode|sideways" -- "$ctl" --scenario "$good" --mode sideways
    check controller "bad --duration" "--duration|-1" -- "$ctl" --scenario "$good" --duration -1
    check controller "--priority 100" "--priority|100" -- "$ctl" --scenario "$good" --priority 100
    check controller "--watchdog-periods 0" "--watchdog-periods|0" -- "$ctl" --scenario "$good" --watchdog-periods 0
    check controller "--duration below one period" "--duration|0.0004|less than one" -- "$ctl" --scenario "$good" --duration 0.0004
    check controller "an --out path too long" "controller: cannot create|File name too long" -- "$ctl" --scenario "$good" --link lcm://memq:// --out "$long_out"
    check controller "an --out that is a file" "controller: cannot create|Not a directory" -- "$ctl" --scenario "$good" --link lcm://memq:// --out "$good"
    check controller "a directory as the scenario" "a_folder.ini" -- "$ctl" --out "$tmp/co" --link lcm://memq:// --scenario "$s_dir"
    check controller "NUL byte in a line" "nul.ini:2:|NUL byte" -- "$ctl" --out "$tmp/co" --link lcm://memq:// --scenario "$s_nul"
    check controller "--startup-timeout 0" "--startup-timeout|0" -- "$ctl" --scenario "$good" --startup-timeout 0
    check controller "no --scenario" "--scenario" -- "$ctl"
    check controller "extra argument" "stray" -- "$ctl" --scenario "$good" stray
    check controller "unknown transport" "bogus://x" -- "$ctl" --scenario "$good" --out "$tmp/co" --link bogus://x
    check controller "missing CAN interface" "socketcan" -- "$ctl" --scenario "$good" --out "$tmp/co" --link socketcan://nosuchcan0
    check controller "unknown LCM provider" "nosuchprov" -- "$ctl" --scenario "$good" --out "$tmp/co" --link lcm://nosuchprov://x
    check controller "option without its value" "--link|value" -- "$ctl" --scenario "$good" --link
    check_help controller "--help" -- "$ctl" --help
    check_version controller controller -- "$ctl" --version
  else
    echo "skip  $ctl: not built"; not_built+=("$ctl")
  fi
  if [ -x "$hn" ]; then
    ran=1
    plant_cases harness "" "$hn" --quiet --scenario
    ctl_cases harness "" "$hn" --quiet --scenario
    faults_cases harness "" "$hn" --quiet --scenario
    set_plant_cases harness "" "$hn" --quiet --scenario "$good"
    set_ctl_cases harness "" "$hn" --quiet --scenario "$good"
    check harness "unknown option" "--bogus" -- "$hn" --bogus --scenario "$good"
    check harness "bad --duration" "--duration|abc" -- "$hn" --scenario "$good" --duration abc
    check harness "no --scenario" "--scenario" -- "$hn"
    check harness "extra argument" "stray" -- "$hn" --scenario "$good" stray
    check_help harness "--help" -- "$hn" --help
    check_version harness harness -- "$hn" --version
  else
    echo "skip  $hn: not built"; not_built+=("$hn")
  fi
done
[ "$ran" -eq 1 ] || { echo "FAIL: no program found in ${sets[*]} (build them first)"; exit 1; }

echo
echo "bad input: $pass ok, $fail failed"
if [ "$fail" -gt 0 ]; then
  printf '  failed: %s\n' "${failed[@]}"
  exit 1
fi
[ ${#not_built[@]} -eq 0 ] || skip "not built, their cases not run: ${not_built[*]} ($pass cases of the others passed)"
exit 0
