#!/usr/bin/env bash
# Fault injection on the CAN side, and the CAN interface taken down, over REAL SocketCAN:
# the static CAN-only bin/controller and `bin/host_sim serve` (`make static-can`) in the QEMU/TCG
# VM (tools/vm/run.sh, docs/vcan-vm.md), ONE boot, two runs (guest side: tools/vm/can_inject_guest.sh).
# Natively where the host kernel has vcan. docs/faults.md has the table of expected classifications.
#
# 1. inject: lockstep, DURATION s (default 1) of p8_11_gains_b, `host_sim serve --inject
#    corrupt:P,drop:P,repeat:P,reorder:P,truncate:P,unknown_id:P,wrong_node:P --inject-seed SEED`
#    (msgs/link/link_inject.h: per state at most one event, on one random frame of its 4, then 4
#    clean states; none in the last 50 periods), AND `controller --inject` with the same 7 kinds
#    plus delay (CMD_INJECT, --inject-seed CMD_SEED, --inject-delay CMD_DELAY = 3) on the command
#    frames (2 per command). In lockstep a lost state or command is recovered by the controller's
#    100 ms command re-send (the simulator answers a re-sent command it has applied with the
#    same state again), so each event has exactly one classification per frame at its receiver
#    (LCM-style max delta 3, per-id alive counters); states:
#      corrupt/truncate/wrong_node -> wrong_crc + ok_some_lost (the re-sent frame of that id)
#      drop/unknown_id             -> ok_some_lost (unknown_id: the kernel filter drops it)
#      repeat                      -> repeated
#      reorder                     -> ok_some_lost + wrong_sequence (the old frame is only a
#                                     re-synchronisation candidate: the next frame continues the
#                                     reference, msgs/e2e.h)
#    Checks, all EXACT (vcan loses nothing; an unplanned loss or extra frame fails the test):
#      controller e2e per class as above; initial == 4 (one per state frame id); link.rejected ==
#      corrupt+truncate+wrong_node+repeat+reorder; sum of e2e == state frames on the bus (candump)
#      == frames the simulator published - unknown_id; simulator commands_repeated == state events
#      that lose a state (one re-send each); stale_states == future_cmd_states == 0;
#      incomplete <= state-losing events (a partial state is dropped at most once per event);
#      the bus (robot-bench can-decode's classifier on the candump log): wrong_crc == corrupt +
#      wrong_node, bad_length == truncate, unknown_id == unknown_id, repeated == repeat,
#      wrong_sequence == reorder, ok_some_lost == the controller's, no error frames;
#      injector undetectable == 0 (CRC-8 passes ~0.44 % of 3-bit flips and ~1/256 of truncations:
#      the run is deterministic for a fixed seed, and this seed draws none; were one drawn, the
#      exact classes above would not hold, so it is checked rather than assumed);
#      every kind injected >= 3 times, so the test cannot pass with injection inert.
#    Commands (the simulator's per-frame E2E counts, tests/integration/lockstep_inject_model.py
#    per frame id: truncate and wrong_node count as corrupt, unknown_id as drop): every non-ok
#    class exactly, initial == 2, link.rejected; sum == command frames on the bus (candump) ==
#    frames the controller published - unknown_id; controller lockstep_resends == the model's
#    command re-sends + the state re-sends above; simulator commands_stale == 0 and periods ==
#    controller cycles (no late, corrupt or repeated command applied: a late single frame never
#    completes a command, the codec groups a command's frames by seq);
#    the bus classifier adds the command events to its classes (bad_length, unknown_id, ...).
# 2. down: realtime, ended by SIGTERM HOLD_AFTER (1.5) s after the clear (RT_DURATION, default 30 s,
#    is only a cap: a fixed 5 s run once ended before the clear on a loaded host), both watchdogs N = WATCHDOG periods (default 100:
#    TCG wakes 10-70 ms late, N must exceed that), `ip link set vcan0 down` at DOWN_AT (1.0) s,
#    up UP_AFTER (0.5) s later, SIGUSR1 to the controller CLEAR_AFTER (0.5) s after that. Checks:
#      both exit 0 (no crash on ENETDOWN); controller: link.send_errors >= 1 and rx_errors >= 1
#      (ENETDOWN counted, not fatal), send_failure_runs == 1 (one outage), watchdog_events == 1,
#      fault_clears == 1, final fault_bits == 0; ctl.csv: the first watchdog row has u = 0, its
#      latency from the last fresh row before it, in periods of t_s, equals that row's `missed`
#      and lies in [N, N + skipped periods of that cycle] (watchdog_account: missed counts
#      1 + skipped per cycle); after the clear, the last 0.2 s of rows have fault 0, fresh states
#      and non-zero output; simulator: send_errors >= 1, safe_events >= 1, plant.csv holds the
#      last command <= N + 1 + extra_steps periods before zero input (serve's watchdog counts loop
#      iterations; a late wake-up steps the plant extra periods with the same input), and has
#      non-zero input again after that zero run (the clear resumed the loop).
# Figures printed: boot time, injected counts, watchdog latency, send errors, safe periods.
# Environment: BUILD_DIR (default build; a name containing "san", e.g. build/x-san, runs the
# ASan+UBSan builds instead of the static ones and fails on any sanitizer report), DURATION,
# INJECT, SEED, RT_DURATION, WATCHDOG, VCAN_FORCE_VM=1, KEEP=DIR (keep the results), RESULTS=FILE
# (write the figures as JSON, read by robot-bench faults --vm-results). A missing prerequisite is a
# skip (vm_lib.sh: one line, exit 77), which tools/run_tests.sh fails under CI=true.
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
duration=${DURATION:-1}
seed=${SEED:-3}
p=${P:-0.008}
inject=${INJECT:-corrupt:$p,drop:$p,repeat:$p,reorder:$p,truncate:$p,unknown_id:$p,wrong_node:$p}
cmd_inject=${CMD_INJECT-corrupt:$p,drop:$p,repeat:$p,reorder:$p,truncate:$p,unknown_id:$p,wrong_node:$p,delay:$p}
cmd_seed=${CMD_SEED:-5}
rt_duration=${RT_DURATION:-30}  # a cap only: the guest stops both programs 1.5 s after the clear
watchdog=${WATCHDOG:-100}

case $(basename "$build") in
  *san*) # the ASan+UBSan builds (dynamic, with LCM: run.sh copies their shared libraries along)
    sbin=$build/bin
    make --no-print-directory BUILD="$build" SAN=1 "$sbin/controller" "$sbin/host_sim" >"$work/build.log" 2>&1 ||
      { tail -20 "$work/build.log"; fail "sanitizer build failed"; } ;;
  *)
    make --no-print-directory BUILD="$build" static-can >"$work/build.log" 2>&1 || {
      tail -20 "$work/build.log"; fail "make static-can failed"; }
    sbin=$build/static/bin
    for b in controller host_sim; do
      is_static "$sbin/$b" || fail "$sbin/$b is not a static binary (it has a program interpreter)"
    done ;;
esac

out=$work/out
mkdir -p "$out"
envs=(DURATION="$duration" INJECT="$inject" SEED="$seed" CMD_INJECT="$cmd_inject" CMD_SEED="$cmd_seed" CMD_DELAY=3
      RT_DURATION="$rt_duration"
      WATCHDOG="$watchdog" DOWN_AT=1.0 UP_AFTER=0.5 CLEAR_AFTER=0.5 HOLD_AFTER=1.5)
if vm_try_native vcaninj; then
  mode=native
  set +e
  env "${envs[@]}" IFACE=$native_if BIN=$sbin SCEN=scenarios/p8_11_gains_b.ini OUT=$out \
    sh tools/vm/can_inject_guest.sh 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
else
  mode=vm
  vm_need_vm
  vmenv=()
  for e in "${envs[@]}"; do vmenv+=(--env "$e"); done
  set +e
  tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" \
    --file scenarios:/work/scenarios --script tools/vm/can_inject_guest.sh --out "$out" \
    --timeout "${VM_TIMEOUT:-300}" --out-size 128M --env IFACE=vcan0 "${vmenv[@]}" 2>&1 | tee "$work/run.log"
  rc=${PIPESTATUS[0]}
  set -e
fi
[ "$rc" -eq 0 ] || fail "guest script exited $rc ($mode); see the output above"
if grep -lE 'AddressSanitizer|runtime error:|LeakSanitizer' "$out"/*/ctl.txt "$out"/*/sim.txt 2>/dev/null; then
  fail "sanitizer report in the programs' output (files above)"
fi
[ -n "${KEEP:-}" ] && mkdir -p "$KEEP" && cp -a "$out/." "$KEEP/"

vm_times "$work/run.log"
"$py" - "$out" "$watchdog" "$mode" "${boot:-n/a}" "${script_s:-n/a}" "${RESULTS:-}" <<'PY'
import csv, json, os, sys
import cantools
from robot_bench.can_decode import check_log, frame_ids
out, N, mode, boot, script_s, results = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6]
bad = []
def need(ok, what):
    if not ok:
        bad.append(what)

# ------------------------------------------------------------ 1. inject (lockstep)
d = f"{out}/inject"
c = json.load(open(f"{d}/run/controller-stats.json")); s = json.load(open(f"{d}/run/sim-stats.json"))
i, e, l = s["inject"], c["link"]["e2e"], c["link"]
K = ("corrupt", "drop", "repeat", "reorder", "truncate", "unknown_id", "wrong_node")
print("inject: injected " + ", ".join(f"{k} {i[k]}" for k in K) +
      f"; corrupt bits 1/2/3: {i['corrupt_bits']}; frames published {i['published']}; undetectable {i['undetectable']}")
print(f"inject: controller E2E {e}, rejected {l['rejected']}, incomplete {l['incomplete']}, "
      f"resends {c['lockstep_resends']}, stale {c['stale_states']}")
need(i["unit"] == "frame" and i["enabled"], "injection not on the CAN frame path")
need(i["undetectable"] == 0, f"{i['undetectable']} CRC-undetectable injections drawn (pick another seed)")
need(i["emit_errors"] == 0, "emit errors")
lossy = i["corrupt"] + i["drop"] + i["reorder"] + i["truncate"] + i["unknown_id"] + i["wrong_node"]
exp = {"wrong_crc": i["corrupt"] + i["truncate"] + i["wrong_node"], "repeated": i["repeat"],
       "wrong_sequence": i["reorder"], "initial": 4,
       "ok_some_lost": lossy}
for k, v in exp.items():
    need(e[k] == v, f"controller e2e {k}: {e[k]} != {v}")
need(l["rejected"] == i["corrupt"] + i["truncate"] + i["wrong_node"] + i["repeat"] + i["reorder"],
     f"controller link.rejected {l['rejected']}")
# a lost state: the controller re-sends the command after 100 ms, serve answers the repeat with the
# same state (serve.c loop_lockstep); a lost command: re-sent too, but new to serve (not a repeat)
need(s["commands_repeated"] == lossy,
     f"simulator commands_repeated {s['commands_repeated']} != {lossy} state-losing events")
need(c["stale_states"] == 0 and c["future_cmd_states"] == 0, "stale/future states")
need(l["incomplete"] <= lossy, f"incomplete {l['incomplete']} > {lossy}")
for k in K:
    need(i[k] >= 3, f"only {i[k]} {k} events")
state_ids = {0x29, 0x49, 0x2A, 0x4A}
cmd_ids = {0x21, 0x41}
lines = open(f"{d}/candump.log").read().splitlines()
ids = frame_ids(lines)
n_state = sum(1 for x in ids if x in state_ids)
n_cmd = sum(1 for x in ids if x in cmd_ids)
# ---- commands (controller --inject): the simulator's per-frame E2E counts against the model
sys.path.insert(0, "tests/integration")
import lockstep_inject_model as model
ci, se, sl = c["inject"], s["link"]["e2e"], s["link"]
cmd_on = ci["enabled"]
cexp, c_resends = {k: 0 for k in ("repeated", "wrong_sequence", "wrong_crc", "ok_some_lost")}, 0
if cmd_on:
    print("inject: commands injected " + ", ".join(f"{k} {ci[k]}" for k in K + ("delay",)) +
          f" (D {ci['delay_msgs']}); frames published {ci['published']}; undetectable {ci['undetectable']}")
    print(f"inject: simulator E2E {se}, rejected {sl['rejected']}, commands_stale {s['commands_stale']}, "
          f"periods {s['periods']}")
    as_model = {"corrupt": ci["corrupt"] + ci["truncate"] + ci["wrong_node"], "drop": ci["drop"] + ci["unknown_id"],
                "repeat": ci["repeat"], "reorder": ci["reorder"], "delay": ci["delay"]}
    mcls, c_resends, _ = model.expected(as_model, ci["delay_msgs"], seq_window=False)  # CAN
    for k in cexp:
        cexp[k] = mcls.get(k, 0)
    for k, v in cexp.items():
        need(se[k] == v, f"simulator e2e {k}: {se[k]} != {v}")
    need(se["initial"] == 2, f"simulator e2e initial {se['initial']} != 2 (one per command frame id)")
    need(sl["rejected"] == cexp["repeated"] + cexp["wrong_sequence"] + cexp["wrong_crc"],
         f"simulator link.rejected {sl['rejected']}")
    need(sum(se.values()) == n_cmd, f"simulator classified {sum(se.values())} != {n_cmd} command frames on the bus")
    need(n_cmd == ci["published"] - ci["unknown_id"], f"bus command frames {n_cmd} != published - unknown_id")
    need(ci["undetectable"] == 0, f"{ci['undetectable']} CRC-undetectable command injections (pick another seed)")
    need(ci["unit"] == "frame" and ci["emit_errors"] == 0, "command injection not on the frame path / emit errors")
    for k in K + ("delay",):
        need(ci[k] >= 3, f"only {ci[k]} {k} command events")
    need(s["commands_stale"] == 0, f"simulator commands_stale {s['commands_stale']} (a late frame completed a command)")
    need(s["periods"] == c["cycles"], f"simulator periods {s['periods']} != controller cycles {c['cycles']}")
need(c["lockstep_resends"] == lossy + c_resends,
     f"controller resends {c['lockstep_resends']} != {lossy} (states) + {c_resends} (commands, model)")
need(sum(e.values()) == n_state, f"controller classified {sum(e.values())} != {n_state} state frames on the bus")
need(n_state == i["published"] - i["unknown_id"], f"bus state frames {n_state} != published - unknown_id")
db = cantools.database.load_file("msgs/robot.dbc")
with open(os.devnull, "w") as dn:
    _, bus = check_log(lines, db, 3, out=dn)
print(f"inject: bus (candump, can_decode) {dict(bus)}")
cz = ci if cmd_on else {k: 0 for k in K + ("delay",)}
# the bus sees both directions: a truncated frame is bad_length there (wrong_crc at the receiver),
# so the command side's wrong_crc on the bus is the model's minus the truncations
bexp = {"wrong_crc": i["corrupt"] + i["wrong_node"] + cexp["wrong_crc"] - cz["truncate"],
        "bad_length": i["truncate"] + cz["truncate"], "unknown_id": i["unknown_id"] + cz["unknown_id"],
        "repeated": i["repeat"] + cexp["repeated"], "wrong_sequence": i["reorder"] + cexp["wrong_sequence"],
        "ok_some_lost": e["ok_some_lost"] + cexp["ok_some_lost"],
        "error_frame": 0, "undecodable": 0, "unparsable": 0}
for k, v in bexp.items():
    need(bus.get(k, 0) == v, f"bus {k}: {bus.get(k, 0)} != {v}")

# ------------------------------------------------------------ 2. down (realtime)
d = f"{out}/down"
c = json.load(open(f"{d}/run/controller-stats.json")); s = json.load(open(f"{d}/run/sim-stats.json"))
l = c["link"]
rows = list(csv.DictReader(open(f"{d}/run/ctl.csv")))
timing = list(csv.DictReader(open(f"{d}/run/timing.csv")))
wd = [k for k, r in enumerate(rows) if int(r["fault"]) & 4]
lat = None
if not wd:
    bad.append("the controller never went to FAULT (watchdog)")
else:
    w = wd[0]
    fresh = [k for k in range(w) if rows[k]["fresh"] == "1"]
    last = fresh[-1]
    lat = round((float(rows[w]["t_s"]) - float(rows[last]["t_s"])) * 1000)
    sk = int(timing[w]["skipped"])
    print(f"down: last fresh state at t {rows[last]['t_s']} s (cycle {last}), FAULT with u = 0 at t "
          f"{rows[w]['t_s']} s: {lat} periods (N = {N}, missed {rows[w]['missed']}, skipped {sk})")
    need(float(rows[w]["u1"]) == 0.0 and float(rows[w]["u2"]) == 0.0, "output not zero at the FAULT row")
    need(lat == int(rows[w]["missed"]), "latency != missed")
    need(N <= lat <= N + sk, f"watchdog latency {lat} not in [{N}, {N + sk}]")
    # the controller's t = 0 is its first cycle, some 0.1-0.3 s after the guest's start stamp (start-up,
    # ASan); a start-up trip (the cmd_seq bug fixed in link_socketcan.c) came at 0.1 s
    need(float(rows[w]["t_s"]) > 0.5, f"FAULT at {rows[w]['t_s']} s, before the interface went down (~1.0 s)")
print(f"down: controller send_errors {l['send_errors']}, rx_errors {l['rx_errors']}, send_failure_runs "
      f"{c['send_failure_runs']}, watchdog_events {c['watchdog_events']}, clears {c['fault_clears']}, "
      f"fault_bits {c['fault_bits']}; cycles {c['cycles']}")
need(l["send_errors"] >= 1 and l["rx_errors"] >= 1, "ENETDOWN not counted (send_errors/rx_errors)")
need(c["send_failure_runs"] == 1, "send failures not one run")
need(c["watchdog_events"] == 1 and c["fault_clears"] == 1 and c["fault_bits"] == 0, "watchdog/clear")
tail = rows[-200:]
need(all(int(r["fault"]) == 0 for r in tail), "fault not cleared at the end")
need(sum(r["fresh"] == "1" for r in tail) >= len(tail) // 2, "no fresh states after the clear")
need(any(float(r["u1"]) != 0.0 for r in tail), "output still zero after the clear")
pl = list(csv.DictReader(open(f"{d}/run/plant.csv")))
u = [(float(r["u1"]), float(r["u2"])) for r in pl]
t_fault = float(rows[wd[0]]["t_s"]) if wd else 1.0
# the zero-input run that the outage causes: the first zero row after 0.5 s (start-up zero rows end
# with the first command, ~0.1-0.3 s)
z = next((k for k in range(len(u)) if float(pl[k]["t_s"]) > 0.5 and u[k] == (0.0, 0.0)), None)
held = None
if z is None:
    bad.append("the plant input never went to zero (simulator did not safe the plant)")
else:
    start = z - 1
    while start > 0 and u[start - 1] == u[z - 1]:
        start -= 1
    held = z - start
    print(f"down: plant: last command held {held} periods (rows {start}..{z - 1}), zero from t {pl[z]['t_s']} s; "
          f"sim send_errors {s['send_errors']}, rx_errors {s['link']['rx_errors']}, safe_events "
          f"{s['safe_events']}, safe_periods {s['safe_periods']}, extra_steps {s['extra_steps']}")
    need(held <= N + 1 + s["extra_steps"], f"plant held the last command {held} > N + 1 + extra_steps periods")
need(s["send_errors"] >= 1 and s["safe_events"] >= 1, "simulator: send errors / safe event")
# after the clear the controller's commands move the plant again (serve runs 0.5 s longer than the
# controller and safes the plant at the end, so look after the outage's zero run, not at the end)
need(z is not None and any(v != (0.0, 0.0) for v in u[z:]), "plant input never non-zero after the outage (no resume)")
ev = dict(x.split("=") for x in open(f"{d}/events.env").read().split())
print(f"down: guest events (uptime s): start {ev['T_START']}, down {ev['T_DOWN']}, up {ev['T_UP']}, clear {ev['T_CLEAR']}, stop {ev['T_STOP']}")
if results:
    json.dump({"mode": mode, "boot_s": boot, "guest_script_s": script_s,
               "inject": {k: i[k] for k in K + ("published", "undetectable")},
               "controller_e2e": e, "bus": dict(bus), "exact": not bad,
               "cmd_inject": ({k: ci[k] for k in K + ("delay", "delay_msgs", "published", "undetectable")} |
                              {"sim_e2e": se, "sim_rejected": sl["rejected"], "commands_stale": s["commands_stale"],
                               "resends": c["lockstep_resends"]}) if cmd_on else None,
               "down": {"watchdog_n": N, "latency_periods": lat, "controller_send_errors": l["send_errors"],
                        "controller_rx_errors": l["rx_errors"], "sim_send_errors": s["send_errors"],
                        "plant_held_periods": held, "sim_safe_periods": s["safe_periods"],
                        "resumed": not any("clear" in b or "resume" in b for b in bad)},
               "failures": bad}, open(results, "w"), indent=1)
if bad:
    print("FAIL: " + "; ".join(bad)); sys.exit(1)
PY
echo "test_can_vm_inject: mode=$mode boot_s=${boot:-n/a} guest_script_s=${script_s:-n/a}"
echo "test_can_vm_inject: PASS"
