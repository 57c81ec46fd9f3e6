#!/usr/bin/env bash
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386, semihosting arg profile=canopen) in
# QEMU (-M mps2-an386, -icount shift=0) as the CANopen master of `host_sim serve --link
# canopen+slcan://tcp:...` (two CiA 402 drives), lockstep, Problem 8.12 (inverse dynamics), for
# CANOPEN_PIL_PERIODS periods (default 2500, the whole scenario: about 7 s here, QEMU's TCP serial
# carrying a lockstep period of 7 frames in about 2.5 ms of wall time). The reference is the Linux controller over canopen+slcan:// against the
# same simulator (tests/integration/test_canopen_closed_loop.sh runs it whole): the same master
# code (msgs/canopen/co_master.c), the same law, compiled for x86-64.
# Checks, and why:
#   - the image's end line: status 0, every cycle run, the master running with no start-up
#     failure, no drive fault event, fault bits 0; the start-up's SYNCs n0 = SYNCs - cycles in
#     [3, 10] for both controllers (3: the CiA 402 enable sequence; more only when a drive's TPDOs
#     took over 100 ms), printed with the start-up time (the image's on its SysTick clock,
#     virtual time under -icount); the image watches heartbeats with 2 s (its clock is not the
#     host's);
#   - every quantized measurement the controllers read (plant.csv's Gray words and incremental
#     counts from row n0 on, the state of cycle 0) identical between the two runs in every
#     period, EXACT: both controllers saw the same inputs (the plant is the same x86-64 program);
#   - then the commands: the law's float sinf/cosf are newlib's on the image and glibc's on the
#     host (one ulp apart for some arguments), so max |du| <= 2^-19 max |u| over the run (as
#     test_pil_closed_loop.sh bounds it); the periods whose drive input (0.2 N m steps of 0x6071)
#     differed are counted and printed. If a rounding crossing ever moves a count, the first
#     check fails and says so.
# Skips (one line, exit 77) only when qemu-system-arm is missing (pil_lib.sh).
source "$(dirname "$0")/pil_lib.sh"
source "$top/tests/integration/lcm_lib.sh" # wall_s, json
n=${CANOPEN_PIL_PERIODS:-2500}
sc=scenarios/p8_12.ini
make --no-print-directory BUILD="$build" "$build/bin/host_sim" "$build/bin/controller" \
  "$build/pil/p8_12.elf" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; echo "FAIL: building failed"; exit 1; }
free_port() { "$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# the image: QEMU listens (the guest starts when host_sim connects), records to records.txt
d=$work/pil; mkdir -p "$d"
port=$(free_port)
t0=$(date +%s%N)
timeout 900 qemu-system-arm -M mps2-an386 -nographic -monitor none -kernel "$build/pil/p8_12.elf" \
  -serial "tcp:127.0.0.1:$port,server=on,wait=on,nodelay=on" -serial "file:$d/records.txt" \
  -semihosting-config "enable=on,target=native,arg=mode=lockstep,arg=periods=$n,arg=profile=canopen" \
  -icount shift=0 >"$d/qemu.log" 2>&1 &
qp=$!
"$build/bin/host_sim" serve --scenario "$sc" --mode lockstep --duration 3600 --quiet \
  --link "canopen+slcan://tcp:127.0.0.1:$port?wait_s=20" --out "$d/sim" 2>"$d/sim.err" &
sp=$!
wait "$qp"; qrc=$?
kill -INT "$sp" 2>/dev/null; wait "$sp"; src=$?
echo "test_canopen_pil: image run $(wall_s "$t0") s (QEMU exit $qrc, host_sim exit $src)"
"$py" -m robot_bench pil-records "$d/records.txt" --out "$d" >"$d/rec.log" 2>&1 ||
  bad "pil-records: $(tail -1 "$d/rec.log")"

# the reference: the Linux controller, the same length
r=$work/linux; mkdir -p "$r"
port=$(free_port)
"$build/bin/host_sim" serve --scenario "$sc" --mode lockstep --duration 3600 --quiet \
  --link "canopen+slcan://tcp:127.0.0.1:$port?listen=1&wait_s=20" --out "$r/sim" 2>"$r/sim.err" &
sp=$!
"$build/bin/controller" --scenario "$sc" --mode lockstep --duration "$(awk "BEGIN { print $n / 1000 }")" \
  --quiet --link "canopen+slcan://tcp:127.0.0.1:$port?wait_s=20" --out "$r/ctl" 2>"$r/ctl.err" ||
  bad "the Linux controller exit $?: $(tail -1 "$r/ctl.err")"
sleep 0.2; kill -INT "$sp" 2>/dev/null; wait "$sp"

res=$("$py" - "$d" "$r" "$n" <<'PY'
import csv, json, sys
d, r, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
def rd(path):
    with open(path) as f:
        return list(csv.DictReader(f))
with open(f"{d}/pil-stats.json") as f:
    st = json.load(f)["stats"]
with open(f"{r}/ctl/controller-stats.json") as f:
    lx = json.load(f)
bad = []
if not (st.get("status") == 0 and st.get("cycles") == n and st.get("co_phase") == 4 and
        st.get("co_fail") == 0 and st.get("co_fault_events") == 0 and st.get("fault_bits") == 0):
    bad.append(f"image end line: {st}")
n0i, n0l = st.get("co_syncs", 0) - n, lx["canopen"]["syncs"] - lx["cycles"]
if not (3 <= n0i <= 10 and 3 <= n0l <= 10 and lx["cycles"] == n and lx["fault_bits"] == 0):
    bad.append(f"start-up SYNCs: image {n0i}, Linux {n0l}; Linux cycles {lx['cycles']}")
pi, pl = rd(f"{d}/sim/plant.csv")[n0i:n0i + n], rd(f"{r}/sim/plant.csv")[n0l:n0l + n]
ci, cl = rd(f"{d}/ctl.csv"), rd(f"{r}/ctl/ctl.csv")
if not (len(pi) == len(pl) == len(ci) == len(cl) == n):
    bad.append(f"rows: plant {len(pi)}/{len(pl)}, ctl {len(ci)}/{len(cl)}, want {n}")
meas = ["enc1_gray", "enc2_gray", "incr1_counts", "incr2_counts"]
moved = next((k for k, (a, b) in enumerate(zip(pi, pl)) if any(a[c] != b[c] for c in meas)), None)
if moved is not None:
    bad.append(f"a measurement differs at cycle {moved}: a rounding crossing moved a count")
du = max(abs(float(a[c]) - float(b[c])) for a, b in zip(ci, cl) for c in ("u1", "u2"))
umax = max(abs(float(a[c])) for a in cl for c in ("u1", "u2"))
cross = sum(any(a[c] != b[c] for c in ("u1", "u2")) for a, b in zip(pi[1:], pl[1:]))
if du > 2.0 ** -19 * umax:
    bad.append(f"max |du| {du:.3g} over 2^-19 max|u| = {2.0 ** -19 * umax:.3g}")
print(("bad " + "; ".join(bad)) if bad else
      f"ok image start-up {st['co_startup_us'] / 1000:.0f} ms in {n0i} SYNCs (Linux {n0l}), "
      f"{n} cycles, measurements identical, max |du| {du:.3g} (max |u| {umax:.4g}), "
      f"{cross} drive inputs a 0x6071 step apart")
PY
)
case $res in ok*) ok "canopen PIL: ${res#ok }";; *) bad "canopen PIL: ${res#bad }";; esac
pil_summary
