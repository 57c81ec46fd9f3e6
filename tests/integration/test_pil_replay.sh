#!/usr/bin/env bash
# tier: long (87 s: the image against the harness, every command bit for bit; test_pil_closed_loop runs the image closed loop in make test)
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386) in QEMU (-M mps2-an386, -icount
# shift=0) against the in-process harness (x86-64), on identical inputs: robot-bench pil --peer
# replay plays the harness's closed-loop states of the scenario (tools/pil/pil_replay.c) over SLCAN
# and compares every command of the image (the float bits of u, from its record channel) with the
# harness app's. Lockstep.
#
# Bounds and why:
#   Q16.16 joint scenarios p8_4_q, p8_5_q, p8_6_q: every command bit-identical (integer laws and
#     the same IEEE single-precision float ops at the edges; no libm call, no contraction:
#     -ffp-contract=off on the image, -std=c99 implies it on the host).
#   float scenario p8_5 (no libm call on its path): bit-identical too.
#   float scenarios p8_11_gains_b, p9_10 (the arm model's sinf/cosf: newlib on the image, glibc
#     on the host, which may differ by one ulp): |du| <= 2^-19 max|u| over the run, 16 ulps of the
#     largest command. A one-ulp sine difference enters the model's torque terms (hundreds of N m)
#     as a few ulps of u; the replay gives both builds the same inputs, so nothing compounds
#     through the plant, but a law's integrator (9.10's force and velocity loops) carries the
#     difference on. 16 ulps is 8x the largest measured (p9_10: 9 ulps of 805 N m at 1500
#     periods; p8_11: 1 ulp) and fails on any real arithmetic difference (a changed operation
#     order or a lost term is orders of magnitude above an ulp). The measured figures are printed.
#   bad input (p8_6_q with --garbage, robot-bench pil-peer): before every 50th state one malformed
#     line of each class (overlong, bad hex, bad length, unknown command, bytes above 0x7F, an
#     extended and a remote frame), once a burst of 10,000 random bytes (each of its lines either
#     longer than SLCAN_LINE_MAX or carrying a byte above 0x7E, so none forms a command or frame
#     by chance), one state frame with a changed data nibble; between them a real close ("C", the
#     state, "O", the state again). The commands stay bit-identical; every SLCAN counter equals
#     what the peer derived from the bytes it sent by msgs/slcan.h's rules (peer.json "expect":
#     lines, frames, each malformed class, commands, acks, naks), E2E rejects exactly the changed
#     frames, the closed channel drops the 4 frames of each close (plus any command re-sent while
#     it was closed: at most the re-sends), no UART byte is lost, the watchdog never latches.
#     Watchdog N = 50 here (5 s of waits): the lockstep image waits for the state behind the
#     burst, which QEMU's TCP serial delivers in 200-500 ms (2-4 re-sends in the runs here: at the
#     edge of the default N = 3 waits of 100 ms, where it used to trip); on a real 115200-baud line
#     it would take 870 ms. A burst longer than N waits trips the watchdog by design (no state).
#   watchdog (p8_5_q, the peer answers commands 0..198 and then goes silent): the image exits 1
#     after exactly N = 3 unanswered waits of command 199 (watchdog_events 1, resends 2: the Nth
#     wait latches instead of re-sending; 200 cycles recorded), as the Linux controller's lockstep.
# Skips (one line, exit 77: pil_lib.sh) only when qemu-system-arm is missing (a failure under
# CI=true: tools/run_tests.sh).
source "$(dirname "$0")/pil_lib.sh"

periods=${PIL_PERIODS:-1500}
scen=(p8_4_q p8_5_q p8_6_q p8_5 p8_11_gains_b p9_10)
targets=("$build/bin/pil_replay")
for s in "${scen[@]}"; do targets+=("$build/pil/$s.elf"); done
make --no-print-directory BUILD="$build" "${targets[@]}" >"$work/build.log" 2>&1 || {
  tail -20 "$work/build.log"; echo "FAIL: building the images failed"; exit 1; }

# jq-free JSON field: $1 file, $2 python expression on d
field() { "$py" -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"; }

for s in "${scen[@]}"; do
  out=$work/$s
  "$py" -m robot_bench pil --build "$build" --scenario "scenarios/$s.ini" --peer replay \
      --periods "$periods" --out "$out" --timeout 600 >"$work/$s.log" 2>&1
  rc=$?
  [ -f "$out/compare.json" ] || { bad "$s: no comparison (exit $rc): $(tail -1 "$work/$s.log")"; continue; }
  line=$(field "$out/compare.json" "'%d/%d identical, max |du| %.3g, max |u| %.4g' % (d['compare']['identical'], d['compare']['compared'], d['compare']['max_abs_du'], d['compare']['max_abs_u'])")
  ident=$(field "$out/compare.json" "int(d['compare']['identical'] == d['compare']['compared'] == $periods)")
  case $s in
    *_q|p8_5)
      [ "$rc" = 0 ] && [ "$ident" = 1 ] && ok "$s: $line" || bad "$s: exit $rc, $line (bit-identical required)";;
    *)
      within=$(field "$out/compare.json" "int(d['compare']['compared'] == $periods and d['compare']['max_abs_du'] <= 2.0**-19 * d['compare']['max_abs_u'])")
      [ "$rc" = 0 ] && [ "$within" = 1 ] && ok "$s: $line (bound 2^-19 max|u|)" || bad "$s: exit $rc, $line (bound 2^-19 max|u|)";;
  esac
done

# bad input
out=$work/garbage
"$py" -m robot_bench pil --build "$build" --scenario scenarios/p8_6_q.ini --peer replay --periods "$periods" \
    --garbage --watchdog-periods 50 --out "$out" --timeout 600 >"$work/garbage.log" 2>&1
rc=$?
if [ -f "$out/compare.json" ] && [ -f "$out/peer.json" ]; then
  res=$("$py" - "$out/compare.json" "$out/peer.json" "$periods" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); st = d["stats"]; exp = json.load(open(sys.argv[2]))["expect"]
why = [f"{k} {st.get(k)} != {v}" for k, v in exp.items() if k != "closed_drops" and st.get(k) != v]
if not exp["closed_drops"] <= st["closed_drops"] <= exp["closed_drops"] + st["resends"]:
    why.append(f"closed_drops {st['closed_drops']} not in {exp['closed_drops']}+[0, resends]")
for k in ("watchdog_events", "uart_rx_dropped", "uart_rx_overrun"):
    if st[k] != 0:
        why.append(f"{k} {st[k]}")
if d["compare"]["identical"] != int(sys.argv[3]):
    why.append(f"{d['compare']['identical']}/{sys.argv[3]} commands identical")
print(("ok " if not why else "bad ") + " ".join(f"{k}={st.get(k)}" for k in exp) +
      (" resends=%d" % st["resends"]) + ("" if not why else " -- " + "; ".join(why)))
PY
)
  case $res in
    ok*) [ "$rc" = 0 ] && ok "bad input counted as derived from the bytes sent, commands identical: ${res#ok }" \
           || bad "bad input: exit $rc, ${res#ok }";;
    *) bad "bad input: exit $rc, ${res#bad }";;
  esac
else
  bad "bad input: no comparison (exit $rc): $(tail -1 "$work/garbage.log")"
fi

# watchdog
out=$work/wd
"$py" -m robot_bench pil --build "$build" --scenario scenarios/p8_5_q.ini --peer replay --periods "$periods" \
    --stop-after 200 --out "$out" --timeout 600 >"$work/wd.log" 2>&1
rc=$?
if [ -f "$out/pil-stats.json" ]; then
  w=$(field "$out/pil-stats.json" "'%d %d %d' % (d['stats']['watchdog_events'], d['stats']['resends'], d['cycles_recorded'])")
  [ "$rc" = 1 ] && [ "$w" = "1 2 200" ] && ok "watchdog: exit 1 after 3 unanswered waits (events, resends, cycles: $w)" \
    || bad "watchdog: exit $rc, events/resends/cycles $w (expected 1 2 200)"
else
  bad "watchdog: no records (exit $rc)"
fi

pil_summary
