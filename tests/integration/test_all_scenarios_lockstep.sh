#!/usr/bin/env bash
# sanitizer: long (make test-long runs it again with the ASan + UBSan binaries: 45-66 s, and the
# plain pass here checks the same outputs bit for bit in make test)
# Every runnable scenario, lockstep over LCM == the in-process harness, bit for bit.
#
# For EVERY scenarios/*.ini (top level: each one has a [controller] section; plant data sets live
# in scenarios/plant/): bin/harness --log writes the reference, then `host_sim serve --mode
# lockstep` and `controller --mode lockstep` run the same scenario for the same length over
# lcm://udpm inside a private network namespace (lcm_lib.sh: only lo exists, so no traffic can
# leave loopback). Length: the scenario's [sim] duration_s, capped at LOCKSTEP_CAP_S seconds of
# simulated time (default 3, for CI time; LOCKSTEP_CAP_S=0 runs every scenario in full).
# Checks, all EXACT (text field by field, no tolerance: lockstep is deterministic, the same code
# maps plant sensors to the wire state on both sides (host_sim/plant_wire.h), same order of
# operations, so there is no rounding difference that a tolerance would have to absorb):
#   - controller: t_s, q_d, qm, qd, u, mode, fault of the harness log == ctl.csv;
#   - plant: the harness's true q, tau, tip, tip force, base posture, armature current, the
#     clearance to the obstacles of [plan] workspace (inf without one) and t_s; for an arm of more
#     joints (3.21, 3.22) also joints 3 and 4 (controller and plant columns) and the pose's p_z, phi
#     (printed %.9g / %.6g) == plant.csv (printed %.17g, which round-trips the double) re-printed
#     with the same format; same row count (one row per period);
#   - the E2E counters show no rejected message and no bad tag (clean loopback).
# The reference run (bin/harness) must exit 0: a latched fault or a non-finite output (exit 1) fails
# the test, since equal-to-a-broken-run would prove nothing.
# A scenario whose [sim] period_s is not 1 ms (the 20 kHz current loop, p5_3_fw) is harness-only:
# the test checks that `make run`'s own check (robot-bench run) refuses it, and lists it.
# Authenticated (issue 27): the sanitizer pass (a build dir whose name holds "san", which
# tools/run_tests.sh gives the scripts marked below) runs every scenario with #auth=KEY on both
# ends (SipHash-2-4 tags, docs/security.md), so every scenario runs authenticated and equal to the
# harness, and the tag code runs under ASan + UBSan; AUTH=1 / AUTH=0 forces either; the first
# pass stays plain, the default transport of `make run`.
# Prints one table row per scenario: scenario, plant kind, cycles, equal, wall time (lockstep run).
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
cap=${LOCKSTEP_CAP_S:-3}
auth=${AUTH:-}; [ -n "$auth" ] || case $(basename "$build") in *san*) auth=1 ;; *) auth=0 ;; esac
py=$top/.venv/bin/python
cmpcols=$top/tests/integration/csv_cols_equal.py
work=$(mktemp -d "${TMPDIR:-/tmp}/all_lockstep.XXXXXX"); trap 'rm -rf "$work"' EXIT
url=$URL
if [ "$auth" = 1 ]; then
  (umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/auth.key"; echo >> "$work/auth.key")
  url="$URL#auth=$work/auth.key"
  echo "authenticated: every run with #auth= (SipHash-2-4 tags)"
fi

# ini_info FILE -> "has_controller period_s duration_s kind_label" ([plant] kind, drive, plane)
ini_info() {
  "$py" - "$1" <<'EOF'
import configparser, sys
c = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
c.read(sys.argv[1])
g = lambda s, k, d: c.get(s, k, fallback=d).strip()
kind = g("plant", "kind", "arm2")
if kind == "arm2":
    kind += "/" + g("plant", "drive", "torque")
    if g("plant", "plane", "false").lower() in ("true", "1"):
        kind += "+plane"
print(int(c.has_section("controller")), g("sim", "period_s", "0.001"), g("sim", "duration_s", "1"), kind)
EOF
}

printf '%-24s %-20s %7s %-6s %7s\n' scenario "plant kind" cycles equal wall_s
bad=0 n=0 nh=0
# + the motor kind at 1 kHz (a test fixture: no shipped motor scenario with a controller runs at
# 1 kHz, see tests/integration/scenarios/motor_current_1khz.ini)
for s in scenarios/*.ini tests/integration/scenarios/*.ini; do
  name=$(basename "$s" .ini)
  read -r has_ctl period dur kind < <(ini_info "$s")
  if [ "$has_ctl" != 1 ]; then
    printf '%-24s %-20s %7s %-6s %7s  no [controller]: move plant data sets to scenarios/plant/\n' \
      "$name" "$kind" - NO -; bad=$((bad + 1)); continue
  fi
  if ! "$py" -c "import sys; sys.exit(abs(float(sys.argv[1]) - 1e-3) > 1e-12)" "$period"; then
    # harness-only: make run must refuse it with one line (exit 2), before starting anything
    if out=$("$py" -m robot_bench run --build "$build" --scenario "$s" --mode lockstep --netns host \
             --out "$work/refused" 2>&1); then rc=0; else rc=$?; fi
    if [ "$rc" -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ]; then
      printf '%-24s %-20s %7s %-6s %7s  harness-only (period_s %s); make run refuses it\n' \
        "$name" "$kind" - - - "$period"
      nh=$((nh + 1))
    else
      printf '%-24s %-20s %7s %-6s %7s  make run did not refuse it in one line (exit %s): %s\n' \
        "$name" "$kind" - NO - "$rc" "$out"; bad=$((bad + 1))
    fi
    continue
  fi
  len=$("$py" -c "import sys; d, c = float(sys.argv[1]), float(sys.argv[2]); print(d if c <= 0 else min(d, c))" \
        "$dur" "$cap")
  d=$work/$name; mkdir -p "$d"
  # the reference must exit 0: 1 is a latched fault or a non-finite output, which a bit-for-bit
  # equality would then only reproduce
  "$B/harness" --scenario "$s" --duration "$len" --log "$d/harness.csv" --quiet ||
    fail "$s: the reference run bin/harness exited $? (1: a latched fault or a non-finite output)"
  t0=$(date +%s%N)
  "$B/host_sim" serve --scenario "$s" --mode lockstep --duration "$len" --link "$url" --out "$d" --quiet &
  sp=$!
  "$B/controller" --scenario "$s" --mode lockstep --duration "$len" --link "$url" --out "$d" --quiet ||
    { kill "$sp" 2>/dev/null; fail "$s: controller exit $?"; }
  wait "$sp" || fail "$s: host_sim serve exit $?"
  wall=$(wall_s "$t0")
  why=
  "$py" "$cmpcols" "$d/harness.csv" "$d/ctl.csv" t_s q_d1_rad q_d2_rad qm1_rad qm2_rad qd1_rad_s \
    qd2_rad_s u1 u2 mode1 mode2 fault >"$d/cmp1" || why="controller: $(cat "$d/cmp1")"
  "$py" "$cmpcols" "$d/harness.csv" "$d/plant.csv" t_s:%.6g q1_rad:%.9g q2_rad:%.9g tau1_nm:%.9g \
    tau2_nm:%.9g tip_x_m:%.9g tip_y_m:%.9g f_x_n:%.9g f_y_n:%.9g pose_x_m=x_m:%.9g \
    pose_y_m=y_m:%.9g pose_th_rad=theta_rad:%.9g i_a_a=ia1_a:%.9g clearance_m:%.9g >"$d/cmp2" ||
    why="${why:+$why; }plant: $(cat "$d/cmp2")"
  # joints 3 and 4 of an arm of more joints (planar3_kin, scara_kin): their columns too
  for j in 3 4; do
    head -1 "$d/harness.csv" | tr ',' '\n' | grep -qx "q_d${j}_rad" || continue
    "$py" "$cmpcols" "$d/harness.csv" "$d/ctl.csv" q_d${j}_rad qm${j}_rad qd${j}_rad_s u$j mode$j \
      >"$d/cmp3" || why="${why:+$why; }controller joint $j: $(cat "$d/cmp3")"
    "$py" "$cmpcols" "$d/harness.csv" "$d/plant.csv" q${j}_rad:%.9g >"$d/cmp4" ||
      why="${why:+$why; }plant joint $j: $(cat "$d/cmp4")"
  done
  if head -1 "$d/harness.csv" | tr ',' '\n' | grep -qx tip_phi_rad; then
    "$py" "$cmpcols" "$d/harness.csv" "$d/plant.csv" tip_z_m:%.9g tip_phi_rad:%.9g >"$d/cmp5" ||
      why="${why:+$why; }plant pose: $(cat "$d/cmp5")"
    "$py" "$cmpcols" "$d/harness.csv" "$d/ctl.csv" x_d1 x_d2 x_d3 x_d4 x_c1 x_c2 x_c3 x_c4 e_c1 \
      e_c2 e_c3 e_c4 dist_c_m clik_status >"$d/cmp6" ||
      why="${why:+$why; }controller task: $(cat "$d/cmp6")"
  fi
  rows=$(($(wc -l <"$d/harness.csv") - 1))
  # one row per 1 ms period of the requested length (llround in all three programs)
  want=$("$py" -c "import sys; print(round(float(sys.argv[1]) / 1e-3))" "$len")
  [ "$rows" -eq "$want" ] || why="${why:+$why; }$rows rows, expected $want"
  rej=$(json "$d/controller-stats.json" 'd["link"]["rejected"]')
  [ "$rej" -eq 0 ] || why="${why:+$why; }$rej messages rejected by E2E on a clean loopback"
  mac=$(json "$d/controller-stats.json" 'd["link"]["bad_mac"]')
  [ "$mac" -eq 0 ] || why="${why:+$why; }$mac messages with a bad tag on a clean loopback"
  eq=yes; [ -z "$why" ] || { eq=NO; bad=$((bad + 1)); }
  printf '%-24s %-20s %7d %-6s %7.2f%s\n' "$name" "$kind" "$rows" "$eq" "$wall" \
    "${why:+  $why}"
  n=$((n + 1))
done
[ "$n" -gt 0 ] || fail "no runnable scenario found"
[ "$bad" -eq 0 ] || fail "$bad scenario(s) differ or are not runnable (table above)"
echo "test_all_scenarios_lockstep: PASS ($n scenarios bit for bit over LCM, $nh harness-only," \
     "$([ "$cap" = 0 ] && echo "full length" || echo "cap ${cap} s"))"
