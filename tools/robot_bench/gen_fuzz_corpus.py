"""Writes the seed corpus of the libFuzzer targets, tests/fuzz/corpus/<target>/ (committed).

    robot-bench gen-fuzz-corpus [--gen-py build/gen/py] [--out tests/fuzz/corpus]

Deterministic: the same files every run. Independent of the C code under test: CAN frames are
packed by cantools from msgs/robot.dbc, LCM messages by the lcm-gen Python types (make generates
them into BUILD/gen/py), CRCs by zlib.crc32 and the bitwise CRC-8s of tools/robot_bench/can_e2e_ref.py (CAN: Profile 2, CRC-8H2F). The
input layouts are those documented at the top of each tests/fuzz/fuzz_<name>.c.
"""
import os
import shutil
import struct
import zlib

from robot_bench.can_e2e_ref import COUNTER_MOD, DEFAULT_PROFILE, p02_crc
from robot_bench import options
import random
import cantools

NAME = "gen-fuzz-corpus"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP



def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


# ------------------------------------------------------------------ fuzz_can_rx
def can_corpus(out):

    db = cantools.database.load_file(os.path.join(TOP, "msgs", "robot.dbc"))
    ids = [33, 65, 41, 73, 42, 74]  # the id selector order of fuzz_can_rx.c
    counters = {i: 0 for i in ids}

    def frame(name, sig, dt_us=100, corrupt=False, dlc=8, repeat_counter=False):
        msg = db.get_message_by_name(name)
        if not repeat_counter:
            c = counters[msg.frame_id]
            counters[msg.frame_id] = (c + 1) % COUNTER_MOD[DEFAULT_PROFILE]
        else:
            c = (counters[msg.frame_id] - 1) % COUNTER_MOD[DEFAULT_PROFILE]
        vals = dict(sig, CRC=0, COUNTER=c)
        data = bytearray(msg.encode(vals, scaling=True, strict=False))
        data[0] = p02_crc(msg.frame_id, bytes(data))
        if corrupt:
            data[3] ^= 0x10
        sel = 0x8000 | ids.index(msg.frame_id)
        return struct.pack("<HB8sH", sel, dlc, bytes(data), dt_us)

    def header(rx_ns=10_000_000_000, max_delta=3, ref=None):
        return struct.pack("<QBBI", rx_ns, max_delta, 1 if ref is not None else 0, ref or 0)

    def cmd(seq, u0, u1, t_us, mode=(1, 2), flags=0):
        out_ = b""
        for j, name in enumerate(("JOINT0_CMD", "JOINT1_CMD")):
            part = (t_us & 0xFF) if j == 0 else ((t_us >> 8) & 0xFF)
            out_ += frame(name, dict(MODE=mode[j], FLAGS=flags, SEQ=seq & 0xFFFF,
                                     U=(u0, u1)[j], T_SEND_US_PART=part))
        return out_

    def state(cmd_seq, gray, incr, wheel, force, t_us, delay_us, status=0):
        out_ = b""
        for j in range(2):
            out_ += frame("JOINT%d_ENC" % j, dict(STATUS_PART=(status >> (4 * j)) & 0xF,
                                                  CMD_SEQ=cmd_seq & 0xFFFF, ENC_GRAY=gray[j],
                                                  ENC_INCR=incr[j]))
        for j in range(2):
            out_ += frame("JOINT%d_AUX" % j, dict(CMD_SEQ_LO=cmd_seq & 0xF, WHEEL=wheel[j],
                                                  FORCE=force[j],
                                                  T_US_PART=(t_us & 0xFFFF) if j == 0 else delay_us))
        return out_

    d = os.path.join(out, "fuzz_can_rx")
    for k in list(counters):
        counters[k] = 0
    write(os.path.join(d, "cmd_three"), header() + cmd(1, 1.0, -2.5, 9_999_000) +
          cmd(2, 1.5, -2.0, 10_000_000) + cmd(3, 2.0, -1.5, 10_001_000))
    for k in list(counters):
        counters[k] = 0
    write(os.path.join(d, "cmd_extremes"), header(max_delta=14) +
          cmd(0xFFFF, 8388.607, -8388.608, 0xFFFF, mode=(3, 0), flags=3) +
          cmd(0x10000, 0.0, 0.001, 0, mode=(2, 1), flags=1))
    for k in list(counters):
        counters[k] = 0
    write(os.path.join(d, "state_three"), header(ref=5) +
          state(5, (0x1234, 0xFFFF), (100, -100), (7, -7), (300, -300), 9_999_500, 40) +
          state(6, (0x1235, 0x0000), (32767, -32768), (8, -8), (301, -301), 10_000_500, 41) +
          state(7, (0x1237, 0x8000), (-32768, 32767), (9, -9), (-32768, 32767), 10_001_500, 65535,
                status=0xFF))
    for k in list(counters):
        counters[k] = 0
    mixed = header(max_delta=1) + cmd(10, 0.5, 0.5, 9_999_900)
    mixed += frame("JOINT0_CMD", dict(MODE=1, FLAGS=0, SEQ=11, U=0.1, T_SEND_US_PART=0), corrupt=True)
    mixed += frame("JOINT0_CMD", dict(MODE=1, FLAGS=0, SEQ=11, U=0.1, T_SEND_US_PART=0), repeat_counter=True)
    mixed += frame("JOINT1_CMD", dict(MODE=1, FLAGS=0, SEQ=11, U=0.1, T_SEND_US_PART=0), dlc=7)
    mixed += state(10, (1, 2), (3, 4), (5, 6), (7, 8), 10_000_000, 10)
    write(os.path.join(d, "mixed_bad"), mixed)
    # a foreign id and a dlc of 15 (CAN FD style garbage on a classic bus)
    write(os.path.join(d, "foreign"), header() + struct.pack("<HB8sH", 0x07FF, 15, b"\xff" * 8, 1) +
          struct.pack("<HB8sH", 0x0021, 0, b"\x00" * 8, 1))


# ------------------------------------------------------------------ fuzz_can_fd_rx
def can_fd_corpus(out):
    """Per joint count: the CMD and STATE frames of the ping-pong, packed by cantools from
    msgs/robot_fd.dbc (Profile 2), and one of another count and a corrupted one."""
    db = cantools.database.load_file(os.path.join(TOP, "msgs", "robot_fd.dbc"))
    ids = [0xC1, 0xC3, 0xC4, 0xD1, 0xD3, 0xD4]  # the id selector order of fuzz_can_fd_rx.c
    d = os.path.join(out, "fuzz_can_fd_rx")
    for sel, n in enumerate((1, 3, 4)):
        counters = {i: 0 for i in ids}

        def frame(name, sig, corrupt=False):
            msg = db.get_message_by_name(name)
            vals = {x.name: 0 for x in msg.signals}
            vals.update(sig, CRC=0, COUNTER=counters[msg.frame_id])
            counters[msg.frame_id] = (counters[msg.frame_id] + 1) % 16
            data = bytearray(msg.encode(vals, scaling=True, strict=False))
            data[0] = p02_crc(msg.frame_id, bytes(data))
            if corrupt:
                data[4] ^= 0x01
            return struct.pack("<BB64sH", 0x80 | ids.index(msg.frame_id), len(data),
                               bytes(data).ljust(64, b"\0"), 100)

        body = b""
        for seq in range(3):
            body += frame(f"CMD_N{n}", dict(SEQ=seq, T_SEND_US=seq * 1000, FLAGS=seq % 4,
                                           **{f"MODE_{j}": (seq + j) % 4 for j in range(n)},
                                           **{f"U_{j}": seq - 0.5 * j for j in range(n)}))
            body += frame(f"STATE_N{n}", dict(CMD_SEQ=seq, T_SEND_US=seq * 1000 + 500,
                                             PLANT_DELAY_US=40, STATUS=seq,
                                             **{f"ENC_GRAY_{j}": 0x1234 + j for j in range(n)},
                                             **{f"ENC_INCR_{j}": 100 * seq - j for j in range(n)}))
        other = (4, 1, 3)[sel]
        body += frame(f"CMD_N{other}", dict(SEQ=9))
        body += frame(f"STATE_N{n}", dict(CMD_SEQ=3), corrupt=True)
        write(os.path.join(d, f"joints_{n}"), struct.pack("<BBBQ", sel, 0, 2, 10_000_000_000) + body)


# ------------------------------------------------------------------ fuzz_lcm_handlers
def lcm_corpus(out, gen_py):
    robot = options.lcm_types(gen_py)
    joint_cmd_t, joint_state_t = robot.joint_cmd_t, robot.joint_state_t
    status_t, timing_t = robot.status_t, robot.timing_t

    def s32(v):
        v &= 0xFFFFFFFF
        return v - (1 << 32) if v & 0x80000000 else v

    def protect(m, counter):
        m.e2e_counter = counter
        m.crc = 0
        m.crc = s32(zlib.crc32(m.encode()))
        return m.encode()

    def chunk(chan, payload):
        assert len(payload) < 256
        return bytes([chan, len(payload)]) + payload

    def cmd(i):
        m = joint_cmd_t()
        m.seq, m.t_send_ns, m.mode, m.u, m.flags = i, 10**9 + i * 10**6, [1, 2], [0.5 * i, -1.0], 0
        return protect(m, i % 15)

    def state(i):
        m = joint_state_t()
        m.seq, m.cmd_seq, m.t_cmd_rx_ns, m.t_send_ns = i, i, 10**9, 10**9 + 5000
        m.enc_gray, m.enc_incr_counts, m.wheel_counts = [0x1234, -1], [100 * i, -100], [i, -i]
        m.force_raw, m.status = [300, -300], 0x11
        return protect(m, i % 15)

    def status():
        m = status_t()
        m.seq, m.t_send_ns, m.mode, m.fault_bits, m.rx_count, m.rx_errors, m.deadline_misses = \
            1, 10**9, 1, 0, 10, 1, 0
        return protect(m, 0)

    def timing():
        m = timing_t()
        m.seq, m.cmd_seq, m.t_wake_ns, m.wake_latency_ns, m.compute_ns, m.rtt_ns = \
            1, 1, 10**9, 20000, 3000, 90000
        return protect(m, 0)

    d = os.path.join(out, "fuzz_lcm_handlers")
    write(os.path.join(d, "plant_cmds"), b"\x01" + b"".join(chunk(0, cmd(i)) for i in range(4)))
    write(os.path.join(d, "ctl_states"), b"\x00" + b"".join(chunk(1, state(i)) for i in range(4)))
    bad = bytearray(cmd(5))
    bad[20] ^= 0x01
    write(os.path.join(d, "plant_bad_crc_repeat"), b"\x01" + chunk(0, cmd(0)) + chunk(0, bytes(bad)) +
          chunk(0, cmd(0)) + chunk(0, cmd(9)) + chunk(0, cmd(1)[:20]))
    write(os.path.join(d, "other_types"), b"\x00" + chunk(2, status()) + chunk(3, timing()) +
          chunk(4, state(1)) + chunk(1, cmd(1)))


# ------------------------------------------------------------------ fuzz_gray
def gray_corpus(out):
    d = os.path.join(out, "fuzz_gray")

    def cfg(flags, width, offset, direction, gear, max_step):
        return struct.pack("<BBIbfI", flags, width, offset, direction, gear, max_step)

    head = struct.pack("<BI", 16, 0x8000)
    write(os.path.join(d, "w32_edges"), struct.pack("<BI", 32, 0xFFFFFFFF))
    write(os.path.join(d, "w0"), struct.pack("<BI", 0, 0x12345678))
    write(os.path.join(d, "w40"), struct.pack("<BI", 40, 0x80000001))
    # valid 12-bit encoder, a slow walk across the wrap, a jump, recovery, reset
    walk = b"".join(bytes([1]) + struct.pack("<I", 700) + b"\x00" for _ in range(8))
    walk += bytes([0]) + struct.pack("<I", 0x0ABC)          # raw word: a jump
    walk += bytes([3]) + b"\x00" + bytes([7]) + b"\x00"     # exactly max_step, then max_step + 1
    walk += bytes([2]) + struct.pack("<i", -3)              # reset to turn -3
    walk += b"".join(bytes([0x81]) + struct.pack("<I", 900) + b"\x01" for _ in range(6))
    write(os.path.join(d, "w12_walk"), head + cfg(0, 12, 100, 1, 100.0, 1000) + walk)
    # turn counter at the int32 limits (turn_sat), 32-bit words, reversed direction
    sat = bytes([2]) + struct.pack("<i", 2147483647) + b"".join(
        bytes([1]) + struct.pack("<I", 0xFFFFFFFF) + b"\x00" for _ in range(40))
    write(os.path.join(d, "w32_turn_sat"), head + cfg(0, 32, 0, -1, 1.0, 0x7FFFFFFF) + sat)
    sat_lo = bytes([2]) + struct.pack("<i", -2147483648) + b"".join(
        bytes([0x81]) + struct.pack("<I", 0xFFFFFFFF) + b"\x00" for _ in range(40))
    write(os.path.join(d, "w32_turn_sat_lo"), head + cfg(0, 32, 5, 1, 0.001, 0x7FFFFFFF) + sat_lo)
    write(os.path.join(d, "bad_cfg"), head + cfg(0, 1, 0, 1, float("nan"), 0))


# ------------------------------------------------------------------ fuzz_slcan
def slcan_corpus(out):
    """SLCAN lines (the Lawicel format, written here with Python's own formatting) of real frames
    packed by cantools, adapter commands and answers, each malformed class of msgs/slcan.h, and
    seeded noise followed by a valid frame."""


    db = cantools.database.load_file(os.path.join(TOP, "msgs", "robot.dbc"))

    def line(frame_id, data):
        return b"t%03X%d%s\r" % (frame_id, len(data), bytes(data).hex().upper().encode())

    def frame(name, sig, counter=0):
        msg = db.get_message_by_name(name)
        data = bytearray(msg.encode(dict(sig, CRC=0, COUNTER=counter), scaling=True, strict=False))
        data[0] = p02_crc(msg.frame_id, bytes(data))
        return line(msg.frame_id, data)

    d = os.path.join(out, "fuzz_slcan")
    state = b""
    for j in range(2):
        state += frame("JOINT%d_ENC" % j, dict(STATUS_PART=0, CMD_SEQ=7, ENC_GRAY=0x1234, ENC_INCR=-5))
    for j in range(2):
        state += frame("JOINT%d_AUX" % j, dict(CMD_SEQ_LO=7, WHEEL=3, FORCE=-300, T_US_PART=40))
    write(os.path.join(d, "state_frames"), state)
    cmd = b"".join(frame("JOINT%d_CMD" % j, dict(MODE=1, FLAGS=0, SEQ=7, U=1.5, T_SEND_US_PART=9))
                   for j in range(2))
    write(os.path.join(d, "cmd_frames_crlf"), cmd.replace(b"\r", b"\r\n"))
    write(os.path.join(d, "adapter"), b"C\rS8\rO\r\r\aV\rN\rF\rs031C\rM00000000\rz\rZ\rt0210\r")
    write(os.path.join(d, "malformed"), b"t12G0\rt1239\rT1FFFFFFF80011223344556677\rr1230\r"
          b"R123456780\rQ\rS9\rt8000\rt1232ABC\r" + b"A" * 40 + b"\rt12\x8030\r\x01\r")
    rnd = random.Random(12)
    write(os.path.join(d, "noise"), bytes(rnd.randrange(256) for _ in range(1000)) + b"\r" + state)


# ------------------------------------------------------------------ fuzz_scenario
def scenario_corpus(out):
    d = os.path.join(out, "fuzz_scenario")
    os.makedirs(d, exist_ok=True)
    sdir = os.path.join(TOP, "scenarios")
    for name in sorted(os.listdir(sdir)):
        if name.endswith(".ini"):
            shutil.copyfile(os.path.join(sdir, name), os.path.join(d, name))
    write(os.path.join(d, "edge_empty"), b"")
    write(os.path.join(d, "edge_bad_number"), b"[sim]\nperiod_s = 1e-3x\n")
    write(os.path.join(d, "edge_syntax"), b"[plant\nkind = arm2\n")
    write(os.path.join(d, "edge_controller_pi"), b"[controller]\nkind = joint_pos_vel\n"
          b"[trajectory.joint1]\nkind = step\nq_f_rad = 3*pi/4\n")


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--gen-py", default=os.path.join(TOP, "build", "gen", "py"))
    ap.add_argument("--out", default=os.path.join(TOP, "tests", "fuzz", "corpus"))
    a = ap.parse_args(argv)
    can_corpus(a.out)
    can_fd_corpus(a.out)
    lcm_corpus(a.out, a.gen_py)
    gray_corpus(a.out)
    scenario_corpus(a.out)
    slcan_corpus(a.out)
    return 0

