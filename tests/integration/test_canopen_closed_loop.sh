#!/usr/bin/env bash
# sanitizer: long (make test-long runs it again with the ASan + UBSan binaries; the plain pass here
# checks the same runs and bounds)
# The closed loop over CANopen CiA 402 (docs/canopen.md): `controller --link canopen+slcan://...`
# (the master, msgs/canopen/co_master.h) against `host_sim serve --link canopen+slcan://...` (two
# drives, msgs/canopen/co_drive.h), both in lockstep, through tests/integration/slcan_relay.py
# (bytes forwarded unchanged; no VM, no CAN interface), on Problem 8.12 (inverse dynamics, the
# torque-driven arm). The reference is bin/harness on the same scenario, which equals the LCM
# lockstep run bit for bit (test_all_scenarios_lockstep.sh).
# Checks, the clean run:
#   - both programs exit 0, 2500 cycles, fault bits 0, no drive fault event, master running;
#   - the start-up (NMT reset to both drives enabled) within 1 s (the master's enable timeout;
#     measured ~10 ms), the master's counters exact per cycle: SYNCs = cycles + n0, n0 the
#     start-up's SYNCs, 3 (the CiA 402 enable sequence: shutdown, enable operation, the SYNC that
#     sees both enabled; each enable SYNC waits for the drives' TPDOs of the one before, up to
#     100 ms: more SYNCs only if a TPDO took longer, allowed up to 10); no lockstep re-send; RPDOs = 2 x SYNCs, TPDOs in
#     [4 x SYNCs - 4, 4 x SYNCs] (the last command's answer is not awaited), no SDO abort,
#     timeout or bad answer;
#   - bus frames per cycle (both directions, the controller's counts) in [7, 7.5]: 7 per cycle
#     (SYNC, 2 RPDO1, 2 TPDO1, 2 TPDO2) plus the heartbeats (3 nodes at 10 ms of wall time) and
#     the start-up's ~170 frames over 2500 cycles;
#   - the tracking the controller measures (q_d - qm per joint, ctl.csv) within a factor 1.5 of
#     the harness's, RMS and max: the profile's torque steps (0x6071 in thousandths of 0x6076 =
#     200 N m: 0.2 N m) and the ~3 periods the arm hangs without torque while the drives are
#     enabled move it (measured: joint 1 RMS 3.0e-4 vs 2.6e-4 rad, joint 2 9.8e-5 vs 9.3e-5);
#     the plant's own log (plant.csv q vs the harness's q) within 2e-3 rad at every period.
# Real time (robot-bench run --transport canopen+slcan --mode realtime, as make run TRANSPORT=
# canopen+slcan): exit 0, no fault, and the run report's control result pass: Problem 8.12's bound
# (RMS e <= 1e-3 rad per joint, test_conf_model) on the true tracking, paired by the drives'
# sync_periods (a state comes back at the simulator's next 1 ms period; the arm is held until the
# first SYNC, docs/canopen.md); measured 0.36 and 0.10 mrad here. Under load a late wake-up costs
# a period's staleness, which that bound has room for (run_report.BOUNDS).
# The fault case (CLEAR=1: 8 s, the clear once the fault shows in ctl.csv): the relay puts one
# frame of a third node on the bus to the drives after the
# controller's 4000th line (about cycle 1300): an SDO download of 0x2000 = 0x2310 to node 1 (the
# drive's simulated fault). Checked: the drive faults (EMCY 0x2310 seen by the master, drive 1 in
# fault and drive 2 enabled in the master's last TPDOs, no fault reset), the plant's input is
# off (mode 0) from the cycle the fault lands in to the end, the controller latches
# APP_FAULT_DRIVE (0x40) exactly one cycle later (its command zero from there to the clear, no
# other fault bit), the master counts 2 fault events (EMCY, statusword fault) on drive 1 only.
# The clear (SIGUSR1, cycle c): one fault reset (0x80) with command c, shutdown with c + 1,
# enable operation with c + 2: the plant's input is off up to command c + 1 and on again from
# c + 2, EXACT (the enable sequence, as at start-up); at the end fault bits 0, one clear, both
# drives enabled with no latched fault, one fault reset in the drive's counters.
# Conformance over the profile: every torque-driven arm scenario (8.10, 8.12 with and without
# compensation, 8.13, 8.14, the operational-space 8.15 and 8.16, the chapter 4 generators
# p4_1..p4_6; not the contact ones, 9.x: this profile carries no force sensor, docs/canopen.md),
# each once over canopen+slcan:// and once over the bench's own CAN database (slcan://, robot.dbc)
# in lockstep: exit 0, no fault bit, no torque limited at 0x6072, and the run report's figures
# (true tracking: plant.csv against q_d, paired by the drives' sync_periods) within the
# scenario's conformance bound (run_report.BOUNDS; tests/integration/canopen_conf.py, which also
# prints the RMS difference of the joint angles against the robot.dbc run). 0x6076 = 200 N m
# (0.2 N m steps) but for the two whose laws command more than 6553 N m (p8_13 at its 8000 N m
# clamp, p8_15_posture2): rated_nm=400 (0.4 N m steps).
# KEEP=1 keeps the work folder (its path printed).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
need_bins
py=$top/.venv/bin/python
relay=$top/tests/integration/slcan_relay.py
work=$(mktemp -d "${TMPDIR:-/tmp}/canopen_loop.XXXXXX")
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
[ -n "${KEEP:-}" ] && trap - EXIT && echo "work: $work"
sc=scenarios/p8_12.ini

# run_pair DIR [relay options]: relay, host_sim serve, controller; both stats files written.
# SCHEME=slcan: the bench's own CAN frames instead of the profile's.
# CLEAR=1: the controller runs 8 s and gets SIGUSR1 (the clear) once ctl.csv shows a fault.
run_pair() {
  local d=$1; shift
  local len=(); [ -n "${CLEAR:-}" ] && len=(--duration 8)
  mkdir -p "$d"
  "$py" "$relay" "$d/ports" "$d/relay.json" "$@" >"$d/relay.out" 2>&1 &
  local rp=$!; pids+=("$rp")
  for _ in $(seq 100); do [ -s "$d/ports" ] && break; sleep 0.05; done
  [ -s "$d/ports" ] || fail "$d: the relay wrote no ports: $(cat "$d/relay.out")"
  local port_plant port_ctl
  read -r port_plant port_ctl <"$d/ports"
  "$B/host_sim" serve --scenario "$sc" --mode lockstep --duration 3600 \
    --link "${SCHEME:-canopen+slcan}://tcp:127.0.0.1:$port_plant" --out "$d/sim" --quiet 2>"$d/sim.err" &
  local sp=$!; pids+=("$sp")
  "$B/controller" --scenario "$sc" --mode lockstep \
    --link "${SCHEME:-canopen+slcan}://tcp:127.0.0.1:$port_ctl${URL_OPTS:-}" \
    --out "$d/ctl" --quiet "${len[@]}" 2>"$d/ctl.err" &
  local cp=$!; pids+=("$cp")
  if [ -n "${CLEAR:-}" ]; then # ctl.csv is streamed every 100 ms: its fault column is the 12th
    for _ in $(seq 400); do
      awk -F, 'NR > 1 && $12 != 0 { f = 1 } END { exit !f }' "$d/ctl/ctl.csv" 2>/dev/null && break
      sleep 0.05
    done
    kill -USR1 "$cp"
  fi
  wait "$cp" || fail "$d: controller exit $?: $(tail -3 "$d/ctl.err")"
  sleep 0.2 # the plant reads the master's last frames (NMT pre-operational)
  kill -INT "$sp"
  wait "$sp" || fail "$d: host_sim serve exit $?: $(tail -3 "$d/sim.err")"
  wait "$rp" || fail "$d: relay exit $?: $(cat "$d/relay.out")"
}

"$B/harness" --scenario "$sc" --log "$work/ref.csv" --quiet || fail "harness exit $?"
t0=$(date +%s%N)
run_pair "$work/clean"
echo "test_canopen_closed_loop: clean run $(wall_s "$t0") s"
"$py" - "$work/clean" "$work/ref.csv" <<'EOF' || fail "clean run: see the line above"
import csv, json, math, sys
d, ref = sys.argv[1], sys.argv[2]
c = json.load(open(f"{d}/ctl/controller-stats.json"))
co = c["canopen"]
bad = []
def need(ok, what):
    if not ok:
        bad.append(what)
need(c["cycles"] == 2500, f"cycles {c['cycles']} != 2500")
need(c["fault_bits"] == 0, f"fault bits 0x{c['fault_bits']:x}")
need(c["drive_faults"]["events"] == 0, f"drive fault events {c['drive_faults']}")
need(co["phase"] == "running", f"master phase {co['phase']}")
need(0 < co["startup_us"] < 1000000, f"start-up {co['startup_us']} us")
syncs = co["syncs"]
n0 = syncs - c["cycles"]
need(3 <= n0 <= 10 and c["lockstep_resends"] == 0,
     f"SYNCs {syncs}, cycles {c['cycles']}, re-sends {c['lockstep_resends']}")
need(co["rpdos"] == 2 * syncs, f"RPDOs {co['rpdos']} != 2 x {syncs}")
need(4 * syncs - 4 <= co["tpdos"] <= 4 * syncs, f"TPDOs {co['tpdos']} for {syncs} SYNCs")
need(co["sdo_aborts"] + co["sdo_timeouts"] + co["sdo_bad_answers"] + co["tpdo_bad_len"] == 0,
     f"SDO/TPDO errors {co}")
fpc = (co["frames_sent"] + co["frames_received"]) / c["cycles"]
need(7.0 <= fpc <= 7.5, f"frames per cycle {fpc:.3f}")
def track(path):
    rows = list(csv.DictReader(open(path)))
    out = []
    for j in (1, 2):
        e = [float(r[f"q_d{j}_rad"]) - float(r[f"qm{j}_rad"]) for r in rows]
        out.append((math.sqrt(sum(v * v for v in e) / len(e)), max(abs(v) for v in e)))
    return out
got, want = track(f"{d}/ctl/ctl.csv"), track(ref)
for j in range(2):
    need(got[j][0] <= 1.5 * want[j][0] and got[j][1] <= 1.5 * want[j][1],
         f"joint {j + 1}: RMS {got[j][0]:.3g} max {got[j][1]:.3g} vs the harness's "
         f"{want[j][0]:.3g} {want[j][1]:.3g} (factor 1.5)")
plant = list(csv.DictReader(open(f"{d}/sim/plant.csv")))
href = list(csv.DictReader(open(ref)))
dev = max(abs(float(p[f"q{j}_rad"]) - float(h[f"q{j}_rad"]))
          for p, h in zip(plant[n0:], href) for j in (1, 2))  # row n0 + k: the state of cycle k
need(dev <= 2e-3, f"plant q off the harness's by {dev:.3g} rad")
print(f"test_canopen_closed_loop: start-up {co['startup_us'] / 1000:.1f} ms in {n0} SYNCs, "
      f"{fpc:.3f} frames per "
      f"cycle, joint RMS {got[0][0]:.3g} {got[1][0]:.3g} rad (harness {want[0][0]:.3g} "
      f"{want[1][0]:.3g}), plant within {dev:.2g} rad of the harness's")
if bad:
    print("clean run: " + "; ".join(bad))
    sys.exit(1)
EOF

# the fault case: 0x2000 = 0x2310 to node 1 by SDO (t601 8 2B 00 20 00 10 23 00 00: SLCAN t6018 + the 8 bytes)
t0=$(date +%s%N)
CLEAR=1 run_pair "$work/fault" --line-to-plant 4000 t60182B00200010230000
echo "test_canopen_closed_loop: fault run $(wall_s "$t0") s"
"$py" - "$work/fault" <<'EOF' || fail "fault run: see the line above"
import csv, json, sys
d = sys.argv[1]
c = json.load(open(f"{d}/ctl/controller-stats.json"))
s = json.load(open(f"{d}/sim/sim-stats.json"))
co, drv = c["canopen"], s["canopen"]["drives"]
bad = []
def need(ok, what):
    if not ok:
        bad.append(what)
need(c["fault_bits"] == 0 and c["fault_clears"] == 1,
     f"at the end fault bits 0x{c['fault_bits']:x}, clears {c['fault_clears']} (want 0, 1)")
need(co["fault_resets"] == 1 and co["clears"] == 1 and drv[0]["fault_resets"] == 1,
     f"fault resets {co['fault_resets']} / {drv[0]['fault_resets']}, clears {co['clears']}")
need(c["drive_faults"] == {"events": 2, "latches": 1}, f"drive faults {c['drive_faults']}")
need(3 <= co["syncs"] - c["cycles"] <= 10, f"start-up SYNCs {co['syncs'] - c['cycles']}")
need(co["drives"][0]["faults"] == 0 and co["drives"][1]["faults"] == 0,
     f"master faults {[x['faults'] for x in co['drives']]} after the clear")
need(co["drives"][0]["last_emcy"] == 0x2310, f"last EMCY 0x{co['drives'][0]['last_emcy']:04x}")
# the drives as the master saw them at its last TPDOs (after the controller left, the drives
# lose its heartbeat and fault too: sim-stats.json's end states are not the run's)
need(all(x["state"] == "operation enabled" for x in co["drives"]),
     f"drive states {[x['state'] for x in co['drives']]}")
need(drv[0]["faults"] >= 1, f"drive 1 faults {drv[0]['faults']}")
plant = list(csv.DictReader(open(f"{d}/sim/plant.csv")))
ctl = list(csv.DictReader(open(f"{d}/ctl/ctl.csv")))
# plant.csv: row n0 + k holds the state command k is computed from (the controller's qm matches
# it to one encoder LSB), row n0 + 1 + k the input u of command k (rows 0..n0: u = 0, t = 0 and
# the n0 start-up SYNCs, n0 as in the clean run's check); the first row with joint 1 off
n0 = co["syncs"] - c["cycles"]
off = [i for i, r in enumerate(plant) if i > n0 and float(r["u1"]) == 0.0]
need(off != [], "the plant's input never went off")
if off:
    k = off[0] - n0 - 1  # the command (cycle) whose SYNC the fault landed before
    need(800 < k < 2000, f"fault at cycle {k}, not near the 4000th line")
    lat = [i for i, r in enumerate(ctl) if int(r["fault"]) != 0]
    need(lat != [] and lat[0] == k + 1, f"controller latched at {lat[:1]}, want {k + 1}")
    clr = next((i for i in range(lat[0], len(ctl)) if int(ctl[i]["fault"]) == 0), None) if lat else None
    need(clr is not None, "no clear applied")
    if lat and clr is not None:
        need(all(float(r["u1"]) == 0 and float(r["u2"]) == 0 for r in ctl[lat[0]:clr]),
             "a non-zero command between the latch and the clear")
        u = [float(r["u1"]) for r in plant]
        back = n0 + 1 + clr + 2  # the plant's row of command clr + 2
        need(all(v == 0 for v in u[off[0]:back]) and back < len(u) and u[back] != 0,
             f"joint 1's input: off from row {off[0]}, want on again from row {back} exactly")
    print(f"test_canopen_closed_loop: the drive faulted at cycle {k}, the plant off from it, the "
          f"controller latched at cycle {lat[0] if lat else None}, cleared at {clr}, the plant's "
          f"input on again 2 cycles later")
if bad:
    print("fault run: " + "; ".join(bad))
    sys.exit(1)
EOF
# real time, as make run does it (robot-bench run --transport canopen+slcan --mode realtime):
# the report's control result over the profile, its tracking figure pairing ctl.csv's rows (the
# SYNC's number) with the plant periods the drives answered them at (sim-stats.json canopen
# sync_periods)
t0=$(date +%s%N)
"$py" -m robot_bench run --build "$build" --scenario scenarios/p8_12.ini --transport canopen+slcan \
  --mode realtime --baseline 0 --out "$work/rt" >"$work/rt.out" 2>&1 ||
  fail "real time: robot-bench run exit $?: $(tail -3 "$work/rt.out")"
echo "test_canopen_closed_loop: real time $(wall_s "$t0") s: $(grep -E '^joint [12]:' "$work/rt.out" | tr '\n' ' ')"
"$py" - "$work/rt" <<'EOF' || fail "real time: see the line above"
import json, sys
c = json.load(open(f"{sys.argv[1]}/controller-stats.json"))
runs = json.load(open(f"{sys.argv[1]}/sim-stats.json"))["canopen"]["sync_periods"]
print(f"test_canopen_closed_loop: real time: SYNC -> plant period runs {runs[:4]}"
      f"{' ...' if len(runs) > 4 else ''} ({len(runs)} runs)")
bad = [] if c["fault_bits"] == 0 and c["drive_faults"]["events"] == 0 else [
    f"fault bits 0x{c['fault_bits']:x}, drive faults {c['drive_faults']}"]
if bad:
    sys.exit("real time: " + "; ".join(bad))
EOF
grep -q '^control result: pass' "$work/rt.out" ||
  fail "real time over canopen+slcan: $(grep -E '^control result|^joint' "$work/rt.out" | tr '\n' ' ')"

# conformance over the profile, every torque-driven arm scenario: name[:rated_nm]
t0=$(date +%s%N)
for spec in p8_10_posture1 p8_10_posture2 p8_12 p8_12_nocomp p8_13:400 p8_14 p8_15_posture1 \
    p8_15_posture2:400 p8_16 p8_16_nocomp p4_1 p4_2 p4_3 p4_5 p4_6; do
  IFS=: read -r name rated <<<"$spec"
  opts=; [ -n "$rated" ] && opts="?rated_nm=$rated"
  sc=scenarios/$name.ini
  URL_OPTS=$opts run_pair "$work/$name"
  SCHEME=slcan run_pair "$work/$name.dbc"
  "$py" - "$work/$name" <<'EOF' || fail "$name: see the line above"
import json, sys
with open(f"{sys.argv[1]}/ctl/controller-stats.json") as f:
    c = json.load(f)
if c["fault_bits"] != 0 or c["link"]["saturated"] != 0:
    sys.exit(f"fault bits 0x{c['fault_bits']:x}, limited torques {c['link']['saturated']}")
EOF
  "$py" tests/integration/canopen_conf.py "$name" "$work/$name/ctl" "$work/$name/sim" \
    "$work/$name.dbc/ctl" "$work/$name.dbc/sim" | sed 's/^/test_canopen_closed_loop: /' ||
    fail "$name: see the line above"
done
echo "test_canopen_closed_loop: the scenarios over CiA 402 and robot.dbc $(wall_s "$t0") s"
echo "test_canopen_closed_loop: PASS"
