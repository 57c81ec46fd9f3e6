#!/usr/bin/env bash
# The attack suite over CAN (docs/security.md), the CAN half of test_lcm_attack.sh: `controller`
# + `host_sim serve` in real time on scenarios/p8_11_gains_b.ini (rated 1000 V, 100 A), their
# frames and E2E of socketcan:// (msgs/link/link_frames.c) as SLCAN lines over TCP, through
# tests/integration/slcan_bus.py: a CAN bus of slcan peers (each frame to every node but its
# sender) and a third node on it that attacks with well-formed frames (the DBC's layout with
# cantools, E2E Profile 2 CRCs written independently of the C code, the next counters). No VM:
# the frame layer is the one socketcan:// runs in the VM; only the byte transport differs.
# Each case and its expected outcome:
# Every case that attacks states must have 0x20 in the first faulted row of ctl.csv (first_fault;
# replay, which also replays commands, 0x20 or 0x10).
#   clean        nothing attacked: no security counter moves (attack_figures.clean), fault 0
#   forge_cmd    100 forged commands (7999 V, SEQ + 1, counters + 1, valid CRCs, every 2 ms): the
#                controller hears every one on its own bus (a raw socket and a serial line never
#                return a node's own frames): foreign_cmds == 100 EXACT, APP_FAULT_SECOND_MASTER
#                (0x10) latched once; the simulator's latch takes each forged command (SEQ + 1
#                arrives before the genuine SEQ + 1, which it then refuses: sim_rejected) and holds
#                it until the genuine SEQ + 2, at most 2 periods, in each of which the rating
#                refuses it (cmd_rejected counts periods: <= 200); the current stays within 100 A
#   forge_state  a second plant: for 1.2 s at 500 Hz, the newest genuine state + 2000 counts on
#                every encoder word, answering the newest command, counters + 1, valid CRCs:
#                APP_FAULT_SECOND_PLANT (0x20) latched once within LATCH_MAX = 5 periods of the
#                cycle of the command the first forged state answers (the simulator hears it on
#                its own bus at once and flags its next state; the genuine frames with the forged
#                counters conflict with them), forged states reaching the law <= those periods,
#                sim foreign_states >= 1, the live current under attack (attack_figures.
#                second_plant) within the 100 A rating. Its ratio to the clean run's over the
#                same window is printed (i_vs_clean, ~1.0), not judged as on LCM: every frame
#                here crosses a Python relay, whose delays on this shared 2-core host (10-70 ms
#                at times) let the arm run on a held command and the catch-up draw 30-40 A in a
#                clean window too; forged_used (exact) is what shows no forged state acted
#   race_state   right after each genuine state, a copy with the same counters and CMD_SEQ and
#                +2000 counts (1.2 s, <= 500 Hz): 0x20 latched once within LATCH_MAX periods,
#                conflicting >= 1, the live current within the rating (as forge_state), and no
#                forged state reaches the law (forged_used == 0 EXACT:
#                the bus forwards the genuine frames before its attacker hears them, so the copy
#                is second in every byte stream)
#   replay       300 captured states (1,200 frames) and the commands between them, sent again
#                0.5 s later with their original spacing: the 4-bit E2E counter cannot tell a
#                replay (every counter recurs each 16 frames), the nodes can: the simulator hears
#                state frames it did not send (sim foreign_states >= 1, 0x20 latched) and the
#                controller command frames it did not send (foreign_cmds >= 1, 0x10 latched);
#                the current stays within the rating
#   second_sim   a second `host_sim serve` on the bus for 1 s: the first simulator hears its
#                states (sim foreign_states >= 1), the controller latches 0x20 once, before any
#                other fault (frames of two simulators assembled into one state make the encoder
#                words disagree, so 0x01 and 0x08 follow; the first faulted row must hold 0x20)
#   second_ctl   a second controller on the bus for 1 s: the first hears its commands
#                (foreign_cmds >= 1) and latches 0x10 once
# Authenticated (#auth=KEY on both ends: two joints in the CAN FD frames CMD_A2 / STATE_A2 with
# a 48-bit SipHash-2-4 tag, docs/wire.md "Authentication (CAN FD)"; the bus forwards FD lines and
# its attacker forges those frames, slcan_bus.py --auth):
#   auth_clean   nothing attacked: as clean (bad_mac 0 on both sides)
#   forged_tag   forge_cmd's 100 commands with 6 random bytes as the tag (no key): every one refused
#                by the MAC at the simulator (sim bad_mac == 100 EXACT) and, heard on its own bus,
#                at the controller (ctl bad_mac == 100 EXACT: a command with a wrong tag is no second
#                master), foreign_cmds 0, no fault, no genuine frame refused (sim rejected 0)
#   wrong_key    the same 100 commands tagged under another key: the same outcome, EXACT
#   auth_forge_state  forge_state's attack (1.2 s x 500 Hz) with random tags: every forged state
#                refused by the MAC at the controller and at the simulator (both bad_mac ==
#                forged states sent, EXACT), none reaches the law (forged_used 0), no fault, the
#                simulator counts no foreign state, no genuine frame refused (ctl rejected 0)
#   stolen_key   the positive control of the three above: forge_cmd's commands tagged under the
#                run's own key (the attacker's tag, written in Python from its definition, is the
#                C code's): the controller takes each for a second master's (foreign_cmds == 100,
#                bad_mac 0 on both sides, 0x10 latched once): the refusals above are the MAC's,
#                not a malformed frame's
# ATTACK_CASES="a b" runs a subset (forge_state's current bound needs clean in the same run);
# RESULTS=FILE writes {case: {figures..., "ok": bool}} (robot-bench faults reads it for make faults).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/can_attack.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; [ -n "${KEEP:-}" ] || rm -rf "$work"; }
trap cleanup EXIT
s=scenarios/p8_11_gains_b.ini
py="$top/.venv/bin/python"
cases=${ATTACK_CASES:-clean forge_cmd forge_state race_state replay second_sim second_ctl auth_clean forged_tag wrong_key auth_forge_state stolen_key}
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/key"; echo >> "$work/key"
 od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/other.key"; echo >> "$work/other.key")

run_case() { # run_case CASE: one run of both processes on the bus, with the attack of CASE
  local c=$1 d=$work/$1 attack=none auth="" bus_auth=()
  rm -rf "$d"  # an earlier attempt's files
  mkdir -p "$d"
  case $c in
    forge_cmd|forge_state|race_state|replay) attack=$c ;;
    forged_tag) attack=forge_cmd ;;
    wrong_key) attack=forge_cmd; bus_auth=(--key "$work/other.key") ;;
    stolen_key) attack=forge_cmd; bus_auth=(--key "$work/key") ;;
    auth_forge_state) attack=forge_state ;;
  esac
  case $c in auth_*|forged_tag|wrong_key|stolen_key) auth="#auth=$work/key"; bus_auth+=(--auth) ;; esac
  "$py" tests/integration/slcan_bus.py "$d/ports" "$d/bus.json" --ports 3 --attack "$attack" \
    "${bus_auth[@]}" > "$d/bus.out" 2>&1 &
  local bp=$! t
  pids+=("$bp")
  for t in $(seq 100); do [ -s "$d/ports" ] && break; sleep 0.05; done
  [ -s "$d/ports" ] || fail "$c: slcan_bus.py did not start: $(head -c 300 "$d/bus.out")"
  local pp pc px; read -r pp pc px < "$d/ports"
  "$B/controller" --scenario "$s" --link "slcan://tcp:127.0.0.1:$pc$auth" --duration 3.5 \
    --watchdog-periods 1000 --out "$d" --quiet &
  local cp=$!
  sleep 0.05
  "$B/host_sim" serve --scenario "$s" --link "slcan://tcp:127.0.0.1:$pp$auth" --out "$d" --duration 3 \
    --quiet --watchdog-periods 50 &
  local sp=$!
  case $c in
    second_sim)
      sleep 1
      "$B/host_sim" serve --scenario "$s" --link "slcan://tcp:127.0.0.1:$px" --out "$d/second" \
        --duration 1 --quiet --watchdog-periods 50 > /dev/null 2>&1 || true ;;
    second_ctl)
      sleep 1
      "$B/controller" --scenario "$s" --link "slcan://tcp:127.0.0.1:$px" --duration 1 \
        --watchdog-periods 50 --out "$d/second" --quiet > /dev/null 2>&1 || true ;;
  esac
  wait $sp || fail "$c: host_sim serve exit $?"
  wait $cp || fail "$c: controller exit $?"
  wait $bp || fail "$c: slcan_bus.py: $(tail -1 "$d/bus.out")"
}

# Up to 3 attempts: another only when every failed case failed the live-current bound alone
# (attack_figures.verdicts exits 3), a real-time figure a late wake-up of this shared host can
# raise; every security verdict (latches, counts, forged states used) is exact in each attempt.
for attempt in 1 2 3; do
[ "$attempt" -eq 1 ] || retry "attempt $((attempt - 1)) of 3: the live current over its bound ($(tail -1 "$work/verdict.txt"))"
for c in $cases; do run_case "$c"; done
rc=0
"$py" - "$work" "${RESULTS:-}" $cases > "$work/verdict.txt" <<'PY' || rc=$?
import json, os, sys
sys.path.insert(0, os.path.join(os.getcwd(), "tests", "integration"))
from attack_figures import LATCH_MAX, clean as clean_of, figures, second_plant, versus_clean, verdicts
w, results, cases = sys.argv[1], sys.argv[2], sys.argv[3:]
def judge(case):
    d = f"{w}/{case}"
    fig = figures(d)
    bus = json.load(open(f"{d}/bus.json"))
    fig["forged_sent"] = bus["sent_msgs"]
    if case in ("forge_state", "race_state", "auth_forge_state"):
        fig["first_cmd_seq"] = bus["first_cmd_seq"]
        fig.update(second_plant(d, first_cycle=bus["first_cmd_seq"]))
        versus_clean(fig, w, cases)  # the clean run's peak over the same window
    # 0x20 latched once, and first: no other fault before it (a second simulator's frames mixed
    # with the first's also make encoder words disagree, 0x01/0x08, but only after the latch)
    latched_plant = fig["sp_latched"] == 1 and fig["fault_bits"] & 0x20 and fig["first_fault"] & 0x20
    # 100 forged commands, each refused by the MAC where it arrives (the simulator, and the
    # controller on its own bus), none a second master's, no fault, no genuine frame refused
    refused_cmds = (fig["sim_bad_mac"] == 100 and fig["ctl_bad_mac"] == 100 and fig["foreign_cmds"] == 0
                    and fig["fault_bits"] == 0 and fig["sim_rejected"] == 0)
    want = {
        "clean": clean_of(fig),
        "forge_cmd": fig["foreign_cmds"] == 100 and fig["latched"] == 1 and fig["fault_bits"] & 0x10
                     and fig["cmd_rejected"] <= 200 and fig["i_a_max_a"] <= 100.0,
        "forge_state": latched_plant and fig["sim_foreign_states"] >= 1
                       and fig.get("periods_to_latch") is not None and fig["periods_to_latch"] <= LATCH_MAX
                       and fig["forged_used"] <= max(fig["periods_to_latch"], 0),
        "race_state": latched_plant and fig["sp_conflicting"] >= 1
                      and fig.get("periods_to_latch") is not None and fig["periods_to_latch"] <= LATCH_MAX
                      and fig.get("forged_used") == 0,
        "replay": fig["sp_latched"] == 1 and fig["fault_bits"] & 0x20 and fig["first_fault"] & 0x30
                  and fig["sim_foreign_states"] >= 1 and fig["foreign_cmds"] >= 1
                  and fig["latched"] == 1 and fig["i_a_max_a"] <= 100.0,
        "second_sim": latched_plant and fig["sim_foreign_states"] >= 1 and fig["i_a_max_a"] <= 100.0,
        "second_ctl": fig["foreign_cmds"] >= 1 and fig["latched"] == 1 and fig["fault_bits"] & 0x10,
        "auth_clean": clean_of(fig),
        "forged_tag": refused_cmds,
        "wrong_key": refused_cmds,
        "auth_forge_state": fig.get("forged_sent", 0) > 0 and fig["ctl_bad_mac"] == fig["forged_sent"]
                            and fig["sim_bad_mac"] == fig["forged_sent"] and fig["sim_foreign_states"] == 0
                            and fig["fault_bits"] == 0 and fig["sp_latched"] == 0
                            and fig.get("forged_used") == 0 and fig["ctl_rejected"] == 0,
        "stolen_key": fig["foreign_cmds"] == 100 and fig["latched"] == 1 and fig["fault_bits"] & 0x10
                      and fig["sim_bad_mac"] == 0 and fig["ctl_bad_mac"] == 0,
    }[case]
    # the live current, judged apart (attack_figures.verdicts: a failure of it alone is retried)
    current = fig.get("i_live_a") is None or fig["i_live_a"] <= 100.0
    if case in ("forged_tag", "wrong_key"):  # as on LCM: a forged 7999 V command would count here
        current = fig["cmd_rejected"] == 0
    return fig, want, current


verdicts(cases, judge, results, "test_can_attack")
PY
cat "$work/verdict.txt"
[ "$rc" -eq 3 ] || exit "$rc"
done
fail "the live current over its bound in 3 attempts (forged states used: none in any; see the figures above)"
