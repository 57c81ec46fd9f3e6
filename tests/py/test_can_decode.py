"""robot-bench can-decode on logs generated here: known-good frames pass, each kind of corruption is
caught and classified. The frames are built with cantools from msgs/robot.dbc and protected with the
CRC of tools/robot_bench/can_e2e_ref.py, which is pinned by the catalogue check values (CRC-8H2F 0xDF, CRC-8
SAE J1850 0x4B) and, for the frame layout, by tests/msgs/test_e2e.c's definition tests of the C code
(the same bytes in the same order)."""
import os
import subprocess
import sys

import cantools

TOP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
from robot_bench import can_decode

DB = cantools.database.load_file(os.path.join(TOP, "msgs", "robot.dbc"))


def test_crc_check_value():
    assert can_decode.crc8_j1850(b"123456789") == 0x4B  # exact: published check value
    assert can_decode.crc8_h2f(b"123456789") == 0xDF  # exact: published check value (CRC-8/AUTOSAR)


def frame(name, counter, profile=2, **sig):
    msg = DB.get_message_by_name(name)
    values = {s.name: 0 for s in msg.signals}
    values.update(sig)
    values["COUNTER"] = counter
    values["CRC"] = 0
    data = bytearray(msg.encode(values))
    data[0] = (can_decode.p02_crc if profile == 2 else can_decode.p01_crc)(msg.frame_id, bytes(data))
    return msg.frame_id, bytes(data)


def good_log(n=40, profile=2):
    lines = []
    t = 1000.0
    mod = 16 if profile == 2 else 15
    for i in range(n):
        for j in (0, 1):
            fid, d = frame(f"JOINT{j}_CMD", i % mod, profile, MODE=2, FLAGS=0, SEQ=i, U=-12.5 + i,
                           T_SEND_US_PART=i)
            lines.append(f"({t:.6f}) vcan0 {fid:03X}#{d.hex().upper()}")
            fid, d = frame(f"JOINT{j}_ENC", i % mod, profile, CMD_SEQ=i, ENC_GRAY=i ^ (i >> 1),
                           ENC_INCR=-i)
            lines.append(f"({t:.6f}) vcan0 {fid:03X}#{d.hex().upper()}")
        t += 0.001
    return lines


def run(lines, profile=2):
    return can_decode.check_log(lines, DB, out=open(os.devnull, "w"), profile=profile)


def test_good_log_passes():
    ok, counts = run(good_log())
    assert ok  # every frame of a correctly generated log must pass
    assert counts["initial"] == 4 and counts["ok"] == 4 * 39  # 4 ids, 40 frames each: exact


def test_profile_1_log_and_mismatch():
    ok, counts = run(good_log(profile=1), profile=1)
    assert ok and counts["ok"] == 4 * 39  # Profile 1 frames pass the Profile 1 check: exact
    ok, counts = run(good_log(profile=1), profile=2)
    # a Profile 1 log read as Profile 2: a frame's J1850 CRC equals its CRC-8H2F by coincidence
    # with probability 1/256, so about 159.4 of 160 must be wrong_crc; the content is fixed, so
    # the count is deterministic (158 here); >= 152 leaves room without hiding a real mismatch
    assert not ok and counts["wrong_crc"] >= 152


def test_bit_flip_is_wrong_crc():
    lines = good_log()
    head, data = lines[10].split("#")
    b = bytearray.fromhex(data)
    b[5] ^= 0x04
    lines[10] = head + "#" + b.hex().upper()
    ok, counts = run(lines)
    assert not ok and counts["wrong_crc"] == 1  # exactly the one corrupted frame


def test_repeat_drop_and_reorder():
    lines = good_log()
    lines.insert(9, lines[8])          # a repeated frame
    del lines[20]                      # one lost frame: its successor is ok_some_lost
    lines[30], lines[34] = lines[34], lines[30]  # reordered frames of one id
    ok, counts = run(lines)
    assert not ok
    assert counts["repeated"] == 1
    assert counts["ok_some_lost"] >= 1
    assert counts["wrong_sequence"] >= 1


def test_unknown_id_and_length(tmp_path):
    lines = good_log(3) + ["(1.0) vcan0 7FF#00", "(1.0) vcan0 021#0011"]
    p = tmp_path / "bad.log"
    p.write_text("\n".join(lines) + "\n")
    r = subprocess.run([sys.executable, "-m", "robot_bench", "can-decode", str(p)],
                       capture_output=True, text=True)
    assert r.returncode == 1  # the CLI must fail on a bad log
    assert "unknown_id 1" in r.stdout and "bad_length 1" in r.stdout
    p.write_text("\n".join(good_log(3)) + "\n")
    r = subprocess.run([sys.executable, "-m", "robot_bench", "can-decode", str(p)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    p.write_text("\n".join(good_log(3, profile=1)) + "\n")
    r = subprocess.run([sys.executable, "-m", "robot_bench", "can-decode", str(p),
                        "--e2e-profile", "1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout


def test_dropcount_line_fails_the_check_and_is_counted():
    # candump -d writes "DROPCOUNT: ..." when its socket overflowed: the log misses frames, so
    # the check must fail and say how many (exact: the line's own number), and frame_ids must
    # skip the line instead of misreading it as a frame.
    lines = good_log()
    n_frames = len(lines)
    lines.insert(5, "DROPCOUNT: dropped 7 CAN frames on 'vcan0' socket (total drops 7)")
    ok, counts = run(lines)
    assert not ok and counts["monitor_dropped"] == 7
    assert len(can_decode.frame_ids(lines)) == n_frames
    ok, counts = run(good_log())
    assert ok and counts["monitor_dropped"] == 0
