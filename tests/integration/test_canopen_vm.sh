#!/usr/bin/env bash
# The CANopen profile over REAL SocketCAN: `controller --link canopen+socketcan://vcan0` (the
# master, msgs/canopen/co_master.h) and `host_sim serve --link canopen+socketcan://vcan0` (two CiA
# 402 drives), static and CAN-only (`make static-can`), lockstep, Problem 8.12, while candump -L
# logs the bus. Where the host kernel has vcan it runs natively; otherwise (this project's usual
# case) in the QEMU/TCG VM (tools/vm/run.sh, docs/vcan-vm.md). Guest side: tools/vm/canopen_guest.sh.
# The reference is the same pair over canopen+slcan:// on the host (lockstep is deterministic and
# the frames are the same whatever carries them).
# Checks, each with its bound:
#   - both programs exit 0; the controller 2500 cycles, no fault bit, no drive fault event;
#   - the app's columns of ctl.csv (q_d, qm, qd, u, mode, fault) string-identical to the host's
#     canopen+slcan:// run in every row, and plant.csv's quantized measurements (Gray words,
#     incremental counts) identical in every row, EXACT (the same inputs, the same program);
#   - the bus, from candump: per SYNC one RPDO1 (4 bytes) per node and, answering it, TPDO1 and
#     TPDO2 (8 bytes) per node: SYNC and RPDO frames of the log equal the master's counters, TPDO
#     frames are 4 x SYNCs (EXACT: vcan loses nothing, candump drained; the master itself took
#     all but at most the last SYNC's 4, whose answer the lockstep run does not await), and the
#     cyclic frames' nominal bits per SYNC (47 + 8 x data bytes each) are 649, EXACT (the master's
#     layout, docs/canopen.md); the heartbeats (0x701, 0x702, 0x77F) are counted and printed;
#   - every frame of the candump log decodes with msgs/canopen/robot_drive_master.dbc (cantools:
#     robot-bench canopen-dbc --decode; its id in the DBC, its length the message's).
# Figures: VM boot time, the start-up time, frames and bits per cycle.
# Environment: BUILD_DIR (default build), VCAN_FORCE_VM=1 (the VM even where the host has vcan),
# VM_TIMEOUT (default 600 s). A missing prerequisite is a skip (vm_lib.sh: one line, exit 77).
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
sc=p8_12
make --no-print-directory BUILD="$build" static-can "$build/bin/host_sim" "$build/bin/controller" \
  >"$work/build.log" 2>&1 || { tail -20 "$work/build.log"; fail "make static-can failed"; }
sbin=$build/static/bin
for b in controller host_sim; do
  is_static "$sbin/$b" || fail "$sbin/$b is not static (it has a program interpreter)"
done

# the reference on the host: the same pair over canopen+slcan://
ref=$work/ref
canopen_host_pair "$sc" "$ref/sim" "$ref/ctl"

out=$work/out
mkdir -p "$out"
if vm_try_native vcanco; then
  echo "$name: host kernel has vcan: running natively on $native_if"
  JOBS=$sc IFACE=$native_if BIN=$sbin SCEN_DIR=scenarios OUT=$out sh tools/vm/canopen_guest.sh \
    >"$work/run.log" 2>&1 || { cat "$work/run.log"; fail "the guest script failed"; }
else
  vm_need_vm
  set +e
  tools/vm/run.sh --file "$sbin/controller" --file "$sbin/host_sim" \
    --file "scenarios/$sc.ini:/work/scenarios/$sc.ini" --script tools/vm/canopen_guest.sh \
    --out "$out" --timeout "${VM_TIMEOUT:-600}" --out-size 128M --env "JOBS=$sc" \
    --env IFACE=vcan0 >"$work/run.log" 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 0 ] || { tail -30 "$work/run.log"; fail "guest script exited $rc"; }
  vm_times "$work/run.log"
  echo "$name: VM boot ${boot:-?} s, guest script ${script_s:-?} s"
fi

"$py" - "$out/$sc/run" "$out/$sc/candump.log" "$ref" <<'PY' || fail "see the line above"
import csv, json, sys
run, log, ref = sys.argv[1], sys.argv[2], sys.argv[3]
def rd(path):
    with open(path) as f:
        return list(csv.DictReader(f))
with open(f"{run}/controller-stats.json") as f:
    c = json.load(f)
co, bad = c["canopen"], []
if not (c["cycles"] == 2500 and c["fault_bits"] == 0 and c["drive_faults"]["events"] == 0):
    bad.append(f"cycles {c['cycles']}, fault bits 0x{c['fault_bits']:x}, {c['drive_faults']}")
cols = ["q_d1_rad", "q_d2_rad", "qm1_rad", "qm2_rad", "qd1_rad_s", "qd2_rad_s", "u1", "u2",
        "mode1", "mode2", "fault"]
a, b = rd(f"{run}/ctl.csv"), rd(f"{ref}/ctl/ctl.csv")
diff = next((k for k, (x, y) in enumerate(zip(a, b)) if any(x[k2] != y[k2] for k2 in cols)), None)
if len(a) != len(b) or diff is not None:
    bad.append(f"ctl.csv differs from the slcan run: rows {len(a)}/{len(b)}, first at row {diff}")
meas = ["enc1_gray", "enc2_gray", "incr1_counts", "incr2_counts"]
pa, pb = rd(f"{run}/plant.csv"), rd(f"{ref}/sim/plant.csv")
n = min(len(pa), len(pb))
moved = next((k for k in range(n) if any(pa[k][m] != pb[k][m] for m in meas)), None)
if moved is not None or n < 2500:
    bad.append(f"plant.csv measurements differ at row {moved} ({n} rows)")
count, bits, hb = {}, {}, 0
with open(log) as f:
    for line in f:
        w = line.split()
        if len(w) < 3 or "#" not in w[2]:
            continue
        cid, data = w[2].split("#")
        cid, nb = int(cid, 16), len(data) // 2
        kind = {0x080: "sync", 0x201: "rpdo", 0x202: "rpdo", 0x181: "tpdo", 0x182: "tpdo",
                0x281: "tpdo", 0x282: "tpdo"}.get(cid)
        if cid in (0x701, 0x702, 0x77F):
            hb += 1
        if kind:
            count[kind] = count.get(kind, 0) + 1
            bits[kind] = bits.get(kind, 0) + 47 + 8 * nb
syncs = co["syncs"]
for k, want in (("sync", syncs), ("rpdo", co["rpdos"]), ("tpdo", 4 * syncs)):
    if count.get(k) != want:
        bad.append(f"candump {k} frames {count.get(k)} != {want}")
if not 4 * syncs - 4 <= co["tpdos"] <= 4 * syncs:  # the last answer is not awaited
    bad.append(f"the master took {co['tpdos']} TPDOs of {4 * syncs}")
per = sum(bits.values()) / max(syncs, 1)
if abs(per - 649) > 1e-9:
    bad.append(f"nominal bits per cycle {per} != 649")
print(f"test_canopen_vm: start-up {co['startup_us'] / 1000:.1f} ms, {c['cycles']} cycles identical "
      f"to the slcan run, {count.get('sync')} SYNC, {count.get('rpdo')} RPDO, {count.get('tpdo')} "
      f"TPDO on the bus, {per:.0f} nominal bits per cycle, {hb} heartbeats"
      + ("; " + "; ".join(bad) if bad else ""))
sys.exit(1 if bad else 0)
PY
# the whole log decodes with the DBC generated for the master's layout (cantools)
"$py" -m robot_bench canopen-dbc --decode "$out/$sc/candump.log" --dbc msgs/canopen/robot_drive_master.dbc |
  sed "s/^/$name: /" || fail "the candump log does not decode with robot_drive_master.dbc"
echo "$name: PASS"
