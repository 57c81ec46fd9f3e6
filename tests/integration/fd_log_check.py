"""Checks a `candump -L` log of a CAN FD ping-pong (tests/msgs/link_pingpong.c --joints J over
socketcan:// on a CAN FD vcan) against msgs/robot_fd.dbc and prints its bus load.

    fd_log_check.py LOG --joints J [--json OUT] [--run DIR] [--key FILE]

Every line must be a CAN FD frame (candump's `ID##F DATA`, F with the bit rate switch flag) of the
J-joint CMD or STATE message, and decode with cantools from the generated database alone; its
E2E CRC (Profile 2: CRC-8H2F over bytes 1.. then the id's low byte) must match and its counter
step by 1 mod 16 per id; and its values must be the ones the ping-pong sends for the command's
seq (link_pingpong.c: mode (seq + j) % 4, u (seq % 2001) * 0.5 - 500 + j within half an LSB of
0.001, the state's Gray word (seq ^ seq >> 1) + j, incremental counts (seq % 30000) times +1 / -1
by joint parity mod 2^16, wheel seq % 1000, force seq % 2000, status seq & 0x1F). A state's seq is
its CMD_SEQ (the run has fewer than 65536 exchanges).
--key FILE: the run was authenticated under this key file (#auth=FILE): the frames are the
authenticated CMD_A<J> / STATE_A<J> (J = 2 too), the CRC covers the bytes before the 6-byte tag,
and every tag must be the one tools/robot_bench/can_auth_ref.py computes from the key (freshness:
a command's SEQ; a state's CMD_SEQ extended against the last command's SEQ).
--image: the states are the camera's (STATE_V<J>, or STATE_AV<J> with --key; msgs/robot_fd.dbc);
with --run, every state's image is the one the plant logged for its FRAME number (DIR/plant.csv:
cam_frame, cam_sI_x, cam_sI_y, cam_sI_status): N_POINTS and every status exact, each coordinate
within 2^-16 (half its Q1.15 LSB) + 2^-25 (the wire's float of plant.csv's double, |x| < 1).
--run DIR: the log of a controller run instead (DIR its run folder: ctl.csv, timing.csv); every
command frame's modes and u are then the ones the controller recorded for that command (the row of
timing.csv whose cmd_seq is the frame's SEQ), u within half the frame's LSB of 0.001; the states
are checked by their CRC and counter only (their words are the plant's).

Bus load (what the frames would take on a real bus at 1 Mbit/s arbitration + 5 Mbit/s data, per
exchange = one control period at 1 kHz): robot-bench can-busload's CAN FD analysis of the log
(robot_bench/can_busload.py analyse_fd: every frame rebuilt bit by bit, its dynamic stuff bits
counted exactly, nominal and worst case beside), over the log's commands as the periods, as the
two-joint measurement of test_can_vm_run.sh does with the classic frames; vcan has no bit rate.
Exit 0, or 1 with one line naming the first failure.
"""
import argparse
import json
import re
import sys

import cantools

from robot_bench import can_auth_ref, can_busload
from robot_bench.can_e2e_ref import p02_crc

LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3})##([0-9A-F])([0-9A-F]*)$")
CANFD_BRS = 0x1


def expect_cmd(seq, j):
    return (seq + j) % 4, (seq % 2001) * 0.5 - 500.0 + j


def run_commands(run_dir, joints):
    """{cmd_seq: (modes, us)} of a controller run folder (ctl.csv and timing.csv, row by row)."""
    import csv
    with open(f"{run_dir}/ctl.csv") as f:
        ctl = list(csv.DictReader(f))
    with open(f"{run_dir}/timing.csv") as f:
        tim = list(csv.DictReader(f))
    out = {}
    for c, t in zip(ctl, tim):
        out[int(t["cmd_seq"])] = ([int(c[f"mode{j + 1}"]) for j in range(joints)],
                                  [float(c[f"u{j + 1}"]) for j in range(joints)])
    return out


XY_BOUND = 2.0 ** -16 + 2.0 ** -25  # --image: half the Q1.15 LSB, plus the double's float


def plant_images(run_dir):
    """{frame: [(status, x, y) per point]} of the run's plant.csv."""
    import csv
    with open(f"{run_dir}/plant.csv") as f:
        rows = list(csv.DictReader(f))
    n = sum(1 for k in rows[0] if re.fullmatch(r"cam_s\d+_x", k))
    return {int(r["cam_frame"]): [(int(r[f"cam_s{i}_status"]), float(r[f"cam_s{i}_x"]),
                                   float(r[f"cam_s{i}_y"])) for i in range(1, n + 1)] for r in rows}


def check_image(sig, images):
    """The image of a camera state frame against the plant's log (--image --run)."""
    want = images.get(sig["FRAME"])
    if want is None:
        raise SystemExit(f"image frame {sig['FRAME']} is not in the run's plant.csv")
    if sig["N_POINTS"] != len(want):
        raise SystemExit(f"image frame {sig['FRAME']}: {sig['N_POINTS']} points, {len(want)} logged")
    for i, (st, x, y) in enumerate(want):
        got = (sig[f"PT_STATUS_{i}"], sig[f"X_{i}"], sig[f"Y_{i}"])
        if got[0] != st or abs(got[1] - x) > XY_BOUND or abs(got[2] - y) > XY_BOUND:
            raise SystemExit(f"image frame {sig['FRAME']} point {i}: {got} on the bus, {(st, x, y)} logged")


def extend16(low, ref):
    """The 32-bit value nearest ref whose low 16 bits are low (can_codec_extend_u16)."""
    d = (low - ref) & 0xFFFF
    return (ref + d if d <= 0x8000 else ref - (0x10000 - d)) & 0xFFFFFFFF


def check(path, joints, run_dir=None, key=None, image=False):
    sent = run_commands(run_dir, joints) if run_dir else None
    images = plant_images(run_dir) if image and run_dir else None
    db = cantools.database.load_file("msgs/robot_fd.dbc")
    kind = "A" if key else "N"
    cmd = db.get_message_by_name(f"CMD_{kind}{joints}")
    # STATE_N<n> / STATE_A<n> (auth), and with the camera STATE_V<n> / STATE_AV<n>
    state = db.get_message_by_name(
        f"STATE_{('AV' if key else 'V') if image else kind}{joints}")
    sip = can_auth_ref.can_sip_key(can_auth_ref.read_key_file(key)) if key else None
    tag = can_auth_ref.TAG_BYTES if key else 0
    last, last_seq = {}, 0
    counts = {cmd.frame_id: 0, state.frame_id: 0}
    lines = open(path).read().splitlines()
    for ln in lines:
        m = LINE.match(ln.strip())
        if not m:
            raise SystemExit(f"not a CAN FD candump -L line: {ln.strip()!r}")
        fid, flags, data = int(m.group(3), 16), int(m.group(4), 16), bytes.fromhex(m.group(5))
        if fid not in counts:
            raise SystemExit(f"frame id 0x{fid:03X} is not the {joints}-joint CMD or STATE")
        if not flags & CANFD_BRS:
            raise SystemExit(f"0x{fid:03X}: no bit rate switch flag")
        sig = db.decode_message(fid, data, decode_choices=False)  # raises on a bad length
        crc = p02_crc(fid, data[:len(data) - tag])
        if data[0] != crc:
            raise SystemExit(f"0x{fid:03X}: E2E CRC 0x{data[0]:02X}, want 0x{crc:02X}")
        if sip is not None:
            fv = sig["SEQ"] if fid == cmd.frame_id else extend16(sig["CMD_SEQ"], last_seq)
            if data[-tag:] != can_auth_ref.can_tag(sip, fid, data, fv):
                raise SystemExit(f"0x{fid:03X}: the tag is not the key's for freshness value {fv}")
            last_seq = sig["SEQ"] if fid == cmd.frame_id else last_seq
        if fid in last and sig["COUNTER"] != (last[fid] + 1) % 16:
            raise SystemExit(f"0x{fid:03X}: counter {sig['COUNTER']} after {last[fid]}")
        last[fid] = sig["COUNTER"]
        if fid == cmd.frame_id and sent is not None:
            seq = sig["SEQ"]
            if seq not in sent:
                raise SystemExit(f"command {seq} is not in the run's timing.csv")
            modes, us = sent[seq]
            for j in range(joints):
                if sig[f"MODE_{j}"] != modes[j] or abs(sig[f"U_{j}"] - us[j]) > 0.0005 + 1e-9 * abs(us[j]):
                    raise SystemExit(f"command {seq} joint {j}: {sig[f'MODE_{j}']}, {sig[f'U_{j}']} "
                                     f"on the bus, {modes[j]}, {us[j]} recorded")
        elif sent is not None:
            if images is not None:
                check_image(sig, images)  # the plant's words: CRC and counter checked above
        elif fid == cmd.frame_id:
            seq = sig["SEQ"]
            for j in range(joints):
                mode, u = expect_cmd(seq, j)
                if sig[f"MODE_{j}"] != mode or abs(sig[f"U_{j}"] - u) > 0.0005:
                    raise SystemExit(f"command {seq} joint {j}: {sig[f'MODE_{j}']}, {sig[f'U_{j}']}")
        else:
            seq = sig["CMD_SEQ"]
            want = {"STATUS": seq & 0x1F, "WHEEL0": seq % 1000, "FORCE_Y": seq % 2000}
            for j in range(joints):
                want[f"ENC_GRAY_{j}"] = ((seq ^ (seq >> 1)) + j) & 0xFFFF
                v = ((seq % 30000) * (1 if j % 2 == 0 else -1)) & 0xFFFF
                want[f"ENC_INCR_{j}"] = v - 65536 if v >= 32768 else v
            bad = {k: (sig[k], v) for k, v in want.items() if sig[k] != v}
            if bad:
                raise SystemExit(f"state {seq}: {bad}")
        counts[fid] += 1
    periods = counts[cmd.frame_id]
    if periods == 0 or counts[state.frame_id] == 0:
        raise SystemExit("no frames of the message pair on the bus")
    bl = can_busload.analyse_fd(lines, periods=periods)
    if bl["out_of_bounds"]:
        raise SystemExit(f"{bl['out_of_bounds']} frames outside nominal <= exact <= worst")
    return {"joints": joints, "frames": sum(counts.values()), "commands": periods,
            "states": counts[state.frame_id], "cmd_len": cmd.length, "state_len": state.length,
            "ns_per_period": bl["ns_per_period"], "load_pct_at_1khz": bl["load_pct_at_rate"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--joints", type=int, required=True)
    ap.add_argument("--json")
    ap.add_argument("--run", help="a controller run's folder: check its commands, not the "
                    "ping-pong's")
    ap.add_argument("--key", help="the key file of an authenticated run: CMD_A/STATE_A, tags checked")
    ap.add_argument("--image", action="store_true", help="the camera's states (STATE_V, STATE_AV)")
    a = ap.parse_args()
    res = check(a.log, a.joints, a.run, a.key, a.image)
    k = "A" if a.key else "N"
    ks = (("AV" if a.key else "V") if a.image else k)  # the state frame's name, as in check()
    print(f"fd_log_check: {a.joints} joints: {res['frames']} frames ({res['commands']} CMD_{k}{a.joints} of "
          f"{res['cmd_len']} bytes, {res['states']} STATE_{ks}{a.joints} of {res['state_len']} bytes), every one "
          f"decoded with msgs/robot_fd.dbc, CRC, counter{', tag' if a.key else ''} and values as sent; per period "
          f"{res['ns_per_period']['exact'] / 1e3:.1f} us exact stuffing (nominal "
          f"{res['ns_per_period']['nominal'] / 1e3:.1f}, worst {res['ns_per_period']['worst'] / 1e3:.1f}) = "
          f"{res['load_pct_at_1khz']['exact']:.1f} % (nominal {res['load_pct_at_1khz']['nominal']:.1f} %, "
          f"worst {res['load_pct_at_1khz']['worst']:.1f} %) of a 1 + 5 Mbit/s CAN FD bus at 1 kHz")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
