#!/usr/bin/env bash
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386) in QEMU (-M mps2-an386, -icount
# shift=0) in closed loop with the simulator, as `make run-pil` runs it: robot-bench pil boots the
# image and runs `host_sim serve --mode lockstep --link slcan://tcp:127.0.0.1:PORT` against it.
# The reference is bin/harness_can (tools/vm/harness_can.c): the in-process x86-64 loop with every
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
#     label) string-identical to harness_can's log in every row, and plant.csv byte-identical to
#     harness_can's plant log (%.17g of the true plant state), EXACT. The plant is the same x86-64
#     program on both sides, so equal commands give equal states by induction: one differing bit
#     anywhere shows.
#   float scenario p8_11_gains_b (the arm model's sinf/cosf: newlib on the image, glibc on
#     the host, one ulp apart for some arguments): the image's u may differ by a few ulps
#     (test_pil_replay.sh: at most 9 ulps of 805 N m on identical inputs). Most such differences
#     vanish in the wire's rounding to 0.001 N m; one that crosses a rounding boundary sends the
#     plant a torque 0.001 N m apart for a period, and the plant's true state then drifts by far
#     less than one encoder count. Checked: (1) every quantized measurement the controller reads
#     (plant.csv's Gray words, incremental and wheel counts, force readings) is identical in every
#     period, EXACT, so both controllers saw the same inputs; (2) then, as in the replay,
#     max |du| <= 2^-19 max|u| over the run (16 ulps of the largest command; 8x the replay's
#     largest measured; a lost term or a changed operation order is orders of magnitude above).
#     The periods whose wire command differed (a rounding crossing) are counted and printed. If
#     a crossing ever moves a count, (1) fails and says so: the drift is then no longer below
#     one count and the comparison must be restated, not loosened silently.
#   Restated for p9_10 (2026-12-24): a crossing in its first second moved the stiff contact's
#     force reading by a count (force_y_raw at period 486, after the CAN codec's u decoding was
#     made exact): from then on the two controllers read different inputs, so the closed loop no
#     longer compares arithmetic. p9_10 is compared on identical inputs by
#     tests/integration/test_pil_replay.sh (16 ulps, make test-long); here p8_11_gains_b keeps
#     the float case with newlib's sinf/cosf, whose drift stays below a count.
# Skips (one line, exit 77: pil_lib.sh) only when qemu-system-arm is missing (a failure under
# CI=true: tools/run_tests.sh).
source "$(dirname "$0")/pil_lib.sh"

dur=${PIL_CL_DURATION:-1.0}
exact=(p8_4_q p8_5_q p8_6_q p8_5)
bounded=(p8_11_gains_b)
targets=("$build/bin/host_sim" "$build/bin/harness_can")
for s in "${exact[@]}" "${bounded[@]}"; do targets+=("$build/pil/$s.elf"); done
make --no-print-directory BUILD="$build" "${targets[@]}" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; echo "FAIL: building the images failed"; exit 1; }

for s in "${exact[@]}" "${bounded[@]}"; do
  d=$work/$s
  "$py" -m robot_bench pil --build "$build" --scenario "scenarios/$s.ini" --duration "$dur" \
      --out "$d" --timeout 900 >"$work/$s.log" 2>&1
  rc=$?
  "$build/bin/harness_can" --scenario "scenarios/$s.ini" --duration "$dur" --log "$d/ref.csv" \
      --plant-log "$d/ref_plant.csv" --quiet \
      >"$work/$s.ref.log" 2>&1 || { bad "$s: harness_can exit $?: $(tail -1 "$work/$s.ref.log")"; continue; }
  [ "$rc" = 0 ] && [ -f "$d/ctl.csv" ] || { bad "$s: run_pil exit $rc: $(tail -1 "$work/$s.log")"; continue; }
  rows=$(($(wc -l <"$d/ref.csv") - 1))
  case " ${exact[*]} " in
    *" $s "*)
      if ! "$py" tests/integration/csv_cols_equal.py "$d/ref.csv" "$d/ctl.csv" t_s:%.3f q_d1_rad q_d2_rad \
          qm1_rad qm2_rad qd1_rad_s qd2_rad_s u1 u2 mode1 mode2 fault >"$d/cmp" 2>&1; then
        bad "$s: $(head -1 "$d/cmp")"
      elif ! cmp -s "$d/plant.csv" "$d/ref_plant.csv"; then
        bad "$s: plant.csv differs from harness_can's plant log: $(cmp "$d/plant.csv" "$d/ref_plant.csv" 2>&1 | head -1)"
      else
        ok "$s: $(cat "$d/cmp"), plant.csv byte-identical (image vs harness_can, $rows periods)"
      fi;;
    *)
      res=$("$py" - "$d" <<'PY'
import csv, sys
d = sys.argv[1]
rd = lambda f: list(csv.DictReader(open(f"{d}/{f}")))
ref, img, pref, pimg = rd("ref.csv"), rd("ctl.csv"), rd("ref_plant.csv"), rd("plant.csv")
if not len(ref) == len(img) == len(pref) == len(pimg):
    print(f"bad rows: ctl {len(img)}/{len(ref)}, plant {len(pimg)}/{len(pref)}"); sys.exit()
meas = [c for c in pref[0] if c.endswith(("_gray", "_counts", "_raw"))]
moved = next((k for k, (a, b) in enumerate(zip(pref, pimg)) if any(a[c] != b[c] for c in meas)), None)
if moved is not None:
    print(f"bad a measurement differs at plant row {moved} "
          f"({[c for c in meas if pref[moved][c] != pimg[moved][c]]}): a rounding crossing moved a count")
    sys.exit()
du = max(abs(float(a[c]) - float(b[c])) for a, b in zip(ref, img) for c in ("u1", "u2"))
umax = max(abs(float(a[c])) for a in ref for c in ("u1", "u2"))
same = sum(all(a[c] == b[c] for c in ("u1", "u2")) for a, b in zip(ref, img))
cross = sum(any(a[c] != b[c] for c in ("u1", "u2")) for a, b in zip(pref, pimg))
bound = 2.0 ** -19 * umax
print(("ok" if du <= bound else "bad") +
      f" max |du| {du:.3g} (bound 2^-19 max|u| = {bound:.3g}, max |u| {umax:.4g}), {same}/{len(ref)}"
      f" periods with identical u, {cross} wire commands 0.001 N m apart, measurements identical")
PY
)
      case $res in ok*) ok "$s: ${res#ok }";; *) bad "$s: ${res#bad }";; esac;;
  esac
done

pil_summary
