#!/usr/bin/env bash
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386) in QEMU (-M mps2-an386, -icount
# shift=0) in closed loop with the simulator, as `make run-pil` runs it: tools/run_pil.py boots the
# image and runs `host_sim serve --mode lockstep --link slcan://tcp:127.0.0.1:PORT` against it.
# The reference is bin/harness_can (tests/vm/harness_can.c): the in-process x86-64 loop with every
# state and command through the same CAN codec, so u is rounded to the DBC's 0.001 N m on the way
# to the plant on both sides, as tests/integration/test_slcan_link.sh compares the Linux
# controller over slcan:// with it.
# Runs are DURATION s (default 1.0 s = 1000 periods: QEMU's TCP serial carries a lockstep period
# in about 10-20 ms of wall time, so 1 s of plant time is 10-20 s of test; PIL_CL_DURATION=S
# changes it).
#
# Bounds and why:
#   Q16.16 joint scenarios p8_4_q, p8_5_q, p8_6_q and the float p8_5 (no libm call on its path):
#     the app's columns of the image's ctl.csv (q_d, qm, qd, u, mode, fault; t_s as the same %.3f
#     label) string-identical to harness_can's log in every row, EXACT. The plant is the same
#     x86-64 program on both sides, so equal commands give equal states by induction: a single
#     differing bit anywhere shows.
#   float scenarios p8_11_gains_b, p9_10 (the arm model's sinf/cosf: newlib on the image, glibc on
#     the host, one ulp apart for some arguments): the per-period u of the replay test differs by
#     at most 9 ulps (test_pil_replay.sh). In closed loop such a difference reaches the plant only
#     when it moves u across a 0.001 N m rounding boundary of the wire, and then as one 0.001 N m
#     step that the stable loop answers with a bounded transient. Bound: max |du| <= 2^-12 max|u|
#     + 0.01 N m over the run (10 of the wire's 0.001 N m steps plus 256x the replay's per-period
#     bound 2^-20 max|u|... rounded up; the measured figure is printed and is far below). A lost
#     term or a changed operation order gives differences of the order of u itself and fails.
# Skips (one line) only when qemu-system-arm is missing and CI is not set; fails otherwise.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
if ! command -v qemu-system-arm >/dev/null; then
  [ -z "${CI:-}" ] && { echo "$(basename "$0"): SKIP: qemu-system-arm not installed"; exit 0; }
  echo "FAIL: qemu-system-arm not installed (CI)"; exit 1
fi
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0; fail=0
ok() { echo "ok    $*"; pass=$((pass + 1)); }
bad() { echo "FAIL  $*"; fail=$((fail + 1)); }

dur=${PIL_CL_DURATION:-1.0}
exact=(p8_4_q p8_5_q p8_6_q p8_5)
bounded=(p8_11_gains_b p9_10)
targets=("$build/bin/host_sim" "$build/bin/harness_can")
for s in "${exact[@]}" "${bounded[@]}"; do targets+=("$build/pil/$s.elf"); done
make --no-print-directory BUILD="$build" "${targets[@]}" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; echo "FAIL: building the images failed"; exit 1; }

for s in "${exact[@]}" "${bounded[@]}"; do
  d=$work/$s
  "$py" tools/run_pil.py --build "$build" --scenario "scenarios/$s.ini" --duration "$dur" \
      --out "$d" --timeout 900 >"$work/$s.log" 2>&1
  rc=$?
  "$build/bin/harness_can" --scenario "scenarios/$s.ini" --duration "$dur" --log "$d/ref.csv" --quiet \
      >"$work/$s.ref.log" 2>&1 || { bad "$s: harness_can exit $?: $(tail -1 "$work/$s.ref.log")"; continue; }
  [ "$rc" = 0 ] && [ -f "$d/ctl.csv" ] || { bad "$s: run_pil exit $rc: $(tail -1 "$work/$s.log")"; continue; }
  rows=$(($(wc -l <"$d/ref.csv") - 1))
  case " ${exact[*]} " in
    *" $s "*)
      if "$py" tests/integration/csv_cols_equal.py "$d/ref.csv" "$d/ctl.csv" t_s:%.3f q_d1_rad q_d2_rad \
          qm1_rad qm2_rad qd1_rad_s qd2_rad_s u1 u2 mode1 mode2 fault >"$d/cmp" 2>&1; then
        ok "$s: $(cat "$d/cmp") (image vs harness_can, $rows periods, bit-identical required)"
      else
        bad "$s: $(head -1 "$d/cmp")"
      fi;;
    *)
      res=$("$py" - "$d/ref.csv" "$d/ctl.csv" <<'PY'
import csv, sys
ref = list(csv.DictReader(open(sys.argv[1]))); img = list(csv.DictReader(open(sys.argv[2])))
if len(ref) != len(img):
    print(f"bad {len(img)} rows, reference {len(ref)}"); sys.exit()
du = max(abs(float(a[c]) - float(b[c])) for a, b in zip(ref, img) for c in ("u1", "u2"))
umax = max(abs(float(a[c])) for a in ref for c in ("u1", "u2"))
same = sum(all(a[c] == b[c] for c in ("u1", "u2")) for a, b in zip(ref, img))
bound = 2.0 ** -12 * umax + 0.01
print(("ok" if du <= bound else "bad") +
      f" max |du| {du:.3g} (bound {bound:.3g} = 2^-12 max|u| + 0.01, max |u| {umax:.4g}), "
      f"{same}/{len(ref)} periods with identical u")
PY
)
      case $res in ok*) ok "$s: ${res#ok }";; *) bad "$s: ${res#bad }";; esac;;
  esac
done

echo "$pass passed, $fail failed"
[ "$fail" = 0 ]
