#!/usr/bin/env bash
# The bare-metal Cortex-M4F image (firmware/port/mps2_an386) runs Problem 10.11 against the
# simulator: scenarios/p10_11.ini (the SCARA with its eye-in-hand camera, vis_ibvs_rv, K = I_4,
# the law every 4 ms, 8 s = 8000 periods) in QEMU (-M mps2-an386, -icount shift=0) in lockstep
# with `host_sim serve`, as `make run-pil` runs it: the state with the camera's image in one CAN
# FD frame (STATE_V4, 64 bytes) as an SLCAN 'b' line, the command in CMD_N4 (msgs/can_fd_codec.h).
# The law closes the loop through the image, so the plant's answer reaches u. Bounds and why:
#   - the commands against bin/controller's on the same wire (lockstep over slcan://tcp with
#     `host_sim serve`: the same frames, the same rounding of u and of the image): the same C on
#     the same inputs while the two plants are equal, so they differ only by newlib's and glibc's
#     sinf/cosf/atan2f (2 ulps apart) through the law, bounded per row by
#     tests/integration/pil_vis_check.py (the derivation there); modes and faults EXACT; the
#     plants EXACT row for row until a command rounds to another 0.001 on the two sides;
#   - the camera pose of the image's plant against bin/harness (in process, no codec) within the
#     bound tests/integration/vis_can_check.py derives from the codec's rounding of u and of the
#     image through the law's contraction, and the scenario's report bounds (end pose error 2e-3,
#     retreat 1e-3 m); report.md says pass;
#   - the wire, EXACT: the image read 7 set-up characters + 8000 state lines of 5 + 2 x 64 + 1 =
#     134 characters and wrote 3 answers + 8000 command lines of 54; every state fresh, nothing
#     rejected, no line malformed.
# Printed: the figures, the cycle_step cost and the stack peak.
# Skips (one line, exit 77: pil_lib.sh) only when qemu-system-arm is missing.
source "$(dirname "$0")/pil_lib.sh"

pil_run_whole p10_11 "$build/bin/controller"
# the Linux controller on the same wire: host_sim serve listens, the controller connects
lin=$work/linux; mkdir -p "$lin"
port=$("$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$build/bin/host_sim" serve --scenario "scenarios/$s.ini" --mode lockstep \
  --link "slcan://tcp:127.0.0.1:$port?listen=1" --out "$lin" --quiet 2>"$lin/sim.err" &
sp=$!
"$build/bin/controller" --scenario "scenarios/$s.ini" --mode lockstep \
  --link "slcan://tcp:127.0.0.1:$port" --out "$lin" --quiet 2>"$lin/ctl.err" ||
  bad "$s: controller over slcan exit $?: $(tail -1 "$lin/ctl.err")"
wait "$sp" || bad "$s: host_sim serve over slcan exit $?: $(tail -1 "$lin/sim.err")"
res=$(PYTHONPATH=tools:tests/py "$py" tests/integration/pil_vis_check.py "$d" "$lin")
case $res in ok*) ok "$s: ${res#ok }";; *) bad "$s: ${res#bad }";; esac
if res=$(PYTHONPATH=tools:tests/py "$py" tests/integration/vis_can_check.py "$d/ref.csv" \
  "$d/plant.csv" --name "$s on the image"); then ok "$res"; else bad "$res"; fi
grep -q '^\*\*Result: pass.\*\*' "$d/report.md" && ok "$s: report.md says pass" ||
  bad "$s: report.md does not say pass"
res=$("$py" - "$d" "$wall" <<'PY'
import json, sys
st = json.load(open(f"{sys.argv[1]}/pil-stats.json"))
s = st["stats"]
wire = {"uart_rx_bytes": 7 + 8000 * 134, "uart_tx_bytes": 3 + 8000 * 54, "cycles": 8000,
        "fresh": 8000, "slcan_fd_frames": 8000, "slcan_frames": 0, "e2e_rejected": 0,
        "wrong_joints": 0, "not_ours": 0, "watchdog_events": 0, "resends": 0, "status": 0,
        "fault_bits": 0,
        **{f"slcan_{c}": 0 for c in ("too_long", "bad_char", "bad_hex", "bad_len", "unknown",
                                     "ext_or_rtr")}}
why = [f"{k} {s.get(k)} != {v}" for k, v in wire.items() if s.get(k) != v]
print(("bad " + "; ".join(why)) if why else
      f"ok wire {wire['uart_rx_bytes']} + {wire['uart_tx_bytes']} bytes, 188 a period; cycle_step "
      f"{st['clocks_mean'] * 40:.0f} instructions, stack peak {s['stack_peak']} B; 8000 periods in "
      f"{int(sys.argv[2]) / 1000:.1f} s wall")
PY
)
case $res in ok*) ok "$s on the image: ${res#ok }";; *) bad "$s on the image: ${res#bad }";; esac
pil_summary
