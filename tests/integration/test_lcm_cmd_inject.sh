#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# Fault injection on the CONTROLLER's side of the LCM link (the commands it sends), and on both
# sides at once from a scenario's [faults] section (docs/faults.md: "configured per scenario, on either
# side of either link"). Lockstep over udpm in a private netns (lcm_lib.sh), p8_11_gains_b, 1 s.
#
# Runs (1000 commands each, P = 0.008 per kind: ~7 events of each LCM kind):
#   clean   no injection: the reference plant.csv and ctl.csv
#   cmd3    controller --inject corrupt,drop,repeat,reorder,delay --inject-delay 3: the late
#           command fails E2E (counter step -3 = wrong_sequence)
#   cmd12   the same with --inject-delay 12: the late command's counter has wrapped to a step of
#           3 and E2E ACCEPTS it (ok_some_lost); only serve's newer-seq rule keeps it out (before
#           that rule, lockstep serve applied 8 of 8 such commands and the runs diverged)
#   both    no injection option: scenarios/p8_11_gains_b.ini + tests/integration/scenarios/
#           faults/lcm_both.faults.ini ([faults] state_inject, cmd_inject, inject_seed 11,
#           inject_delay_msgs 13): both directions at once, from the file
#   cli     the same file with `controller --inject drop:0.01 --inject-seed 5`: the options
#           override the file's cmd_inject and inject_seed (only drops on the commands)
# Checks (tests/integration/lockstep_inject_model.py, an independent model of E2E + lockstep),
# all EXACT (lockstep on loopback is deterministic and loses nothing, so any natural loss or any
# misclassification fails the test):
#   - per direction: the receiver's E2E count of every non-ok class, its rejected count, and the
#     stale count (sim commands_stale / controller stale_states) == the model's for the injected
#     counts the sender reports; every published unit classified exactly once;
#   - controller lockstep_resends == the model's (both directions), sim commands_repeated == the
#     resends caused by lost states; no watchdog, no fault;
#   - every kind injected >= 3 times per injected direction (the test cannot pass inert);
#   - NO stale, corrupt or repeated message was ever applied: plant.csv and ctl.csv are
#     byte-identical to the clean run's (a command applied twice, late or corrupted shifts the
#     plant's trajectory; a stale state reaching the law changes u).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/lcm_cmd_inj.XXXXXX"); [ -n "${KEEP:-}" ] || trap "rm -rf $work" EXIT; echo "work: $work"
py=$top/.venv/bin/python
model=$top/tests/integration/lockstep_inject_model.py
base=scenarios/p8_11_gains_b.ini
both=$work/p8_11_both_faults.ini
cat "$base" tests/integration/scenarios/faults/lcm_both.faults.ini > "$both"
kinds=corrupt:0.008,drop:0.008,repeat:0.008,reorder:0.008,delay:0.008

# run NAME SCENARIO "controller options" "serve options"
run() {
  local d=$work/$1; mkdir -p "$d"
  # shellcheck disable=SC2086
  "$B/controller" --scenario "$2" --link "$URL" --mode lockstep --duration 1 --watchdog-periods 20 \
    --out "$d" --quiet $3 &
  local cp=$!
  sleep 0.05
  # shellcheck disable=SC2086
  "$B/host_sim" serve --scenario "$2" --link "$URL" --mode lockstep --duration 1 --out "$d" --quiet $4 ||
    { kill "$cp" 2>/dev/null; fail "$1: host_sim serve exit $?"; }
  wait "$cp" || fail "$1: controller exit $?"
}
same_as_clean() {
  cmp -s "$work/clean/plant.csv" "$work/$1/plant.csv" || fail "$1: plant.csv differs from the clean run (a stale/corrupt command was applied)"
  cmp -s "$work/clean/ctl.csv" "$work/$1/ctl.csv" || fail "$1: ctl.csv differs from the clean run"
}

run clean "$base" "" ""
run cmd3 "$base" "--inject $kinds --inject-seed 3 --inject-delay 3" ""
run cmd12 "$base" "--inject $kinds --inject-seed 3 --inject-delay 12" ""
run both "$both" "" ""
run cli "$both" "--inject drop:0.01 --inject-seed 5" ""
for r in cmd3 cmd12 both; do
  echo "== $r"
  "$py" "$model" "$work/$r" 3 || fail "$r: counts differ from the model"
  same_as_clean "$r"
done
echo "== cli"
"$py" - "$work/cli" <<'PY' || fail "cli: the options did not override the file"
import json, sys
c = json.load(open(f"{sys.argv[1]}/controller-stats.json")); i = c["inject"]
others = {k: i[k] for k in ("corrupt", "repeat", "reorder", "delay") if i[k]}
print(f"controller inject: drop {i['drop']}, others {others}, delay_msgs {i['delay_msgs']}")
# the file's cmd_inject is replaced as a whole: drops only; inject_delay_msgs still from the file
sys.exit(0 if i["drop"] >= 3 and not others and i["delay_msgs"] == 13 else 1)
PY
"$py" "$model" "$work/cli" 0 || fail "cli: counts differ from the model"
same_as_clean cli
echo "test_lcm_cmd_inject: PASS"
