"""robot-bench can-busload: CRC-15, bit stuffing and the bus-load figures of a candump -L log.

References: the CRC-15/CAN catalogue check value (0x059E for b"123456789"), frames whose bit
stream is derived by hand below, the nominal/worst-case formulas of docs/wire.md, and a receiver
(de-stuffer) written here from the rule, which the transmitter's count must agree with."""
import os
import random

TOP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
from robot_bench import can_busload as cb


def test_crc15_check_value():
    # exact: the published check value of CRC-15/CAN (poly 0x4599, init 0, no reflection/xor)
    assert cb.crc15(cb.bytes_to_bits(b"123456789")) == 0x059E


def test_all_zero_frame_by_hand():
    # id 0, no data: SOF..DLC are 19 zero bits, the CRC of zeros (init 0) is 0, so 34 zeros are
    # stuffed. The stuff bit (a 1) after every 5 zeros starts a new run: stuff after bits 5, 10,
    # ..., 30 -> 6 stuff bits. 47 nominal bits + 6. Exact (integers).
    assert cb.frame_stuffable_bits(0, b"", False) == [0] * 34
    assert cb.frame_bits(0, b"") == (47, 53, 47 + 33 // 4)


def test_nominal_and_worst_formulas():
    # exact: docs/wire.md / tools/robot_bench/timing/buslogs.py formulas, for every dlc and both id formats
    for n in range(9):
        nom, _, worst = cb.frame_bits(0x123, bytes(n))
        assert nom == 47 + 8 * n and worst == nom + (34 + 8 * n - 1) // 4
        nom, _, worst = cb.frame_bits(0x18DA00F1, bytes(n), extended=True)
        assert nom == 67 + 8 * n and worst == nom + (54 + 8 * n - 1) // 4
    # the 8-byte standard frame of our contract: 111 nominal, 135 worst (docs/wire.md)
    assert cb.frame_bits(0x21, bytes(8))[0] == 111 and cb.frame_bits(0x21, bytes(8))[2] == 135


def destuff(stream):
    """Receiver rule: after 5 equal bits the next one must be the complement and is dropped.
    Returns the data bits, or None on a stuff error (6 equal bits)."""
    out, run_bit, run, skip = [], None, 0, False
    for b in stream:
        if skip:
            if b == run_bit:
                return None
            run_bit, run, skip = b, 1, False
            continue
        out.append(b)
        run = run + 1 if b == run_bit else 1
        run_bit = b
        if run == 5:
            skip = True
    return out


def stuff(bits):
    out, run_bit, run = [], None, 0
    for b in bits:
        out.append(b)
        run = run + 1 if b == run_bit else 1
        run_bit = b
        if run == 5:
            out.append(1 - b)
            run_bit, run = 1 - b, 1
    return out


def test_stuffing_round_trip_random_frames():
    # 2000 random frames (seeded): the count equals the length added by a transmitter, the
    # stuffed stream has no run of 6 and the receiver's rule recovers the bits exactly, and
    # nominal <= exact <= worst. All exact (integers).
    rng = random.Random(1)
    for _ in range(2000):
        ext = rng.random() < 0.3
        fid = rng.randrange(1 << 29) if ext else rng.randrange(1 << 11)
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(9)))
        bits = cb.frame_stuffable_bits(fid, data, ext)
        s = stuff(bits)
        assert len(s) - len(bits) == cb.stuff_count(bits)
        assert destuff(s) == bits
        nom, exact, worst = cb.frame_bits(fid, data, ext)
        assert nom <= exact <= worst


def test_analyse_six_frames_per_period():
    # 2 periods of 6 eight-byte frames (our contract's period): 6 frames per period, the nominal
    # load is 6 * 111 bits / 1000 bits = 66.6 % (exact to float rounding, 1e-9), worst 81.0 %
    ids = [0x21, 0x41, 0x29, 0x49, 0x2A, 0x4A]
    lines = [f"({1000 + k * 0.001 + i * 1e-4:.6f}) vcan0 {fid:03X}#{'A5' * 8}"
             for k in range(2) for i, fid in enumerate(ids)]
    r = cb.analyse(lines, 1_000_000, periods=2)
    assert r["frames"] == 12 and abs(r["frames_per_period"] - 6.0) < 1e-12
    assert abs(r["load_pct_at_rate"]["nominal"] - 66.6) < 1e-9
    assert abs(r["load_pct_at_rate"]["worst"] - 81.0) < 1e-9
    assert 66.6 <= r["load_pct"] <= 81.0
    assert r["per_id"]["0x021"] == 2


def test_analyse_rejects_garbage():
    for bad in (["not a line"], ["(1.0) vcan0 123#R"], []):
        try:
            cb.analyse(bad)
        except ValueError:
            continue
        raise AssertionError(f"accepted {bad!r}")


def test_fd_frame_by_hand():
    # id 0, 12 zero bytes, CAN FD with BRS: SOF + id 11 + RRS + IDE are 14 zeros (stuff after the
    # 5th and the 10th: 2 stuff bits before BRS, nominal rate), then FDF 1 res 0 BRS 1 ESI 0, DLC
    # 9 = 1001, then 96 zeros (a stuff bit after every 5: 19, data rate). Nominal: 30 bits at
    # 1 us + (5 + 96 + 4 + 17 + 6 = 128) bits at 0.2 us = 55.6 us (docs/wire.md); worst 4 us +
    # ceil(101 / 4) = 26 data bits more. Exact to the ns.
    assert cb.fd_frame_ns(0, bytes(12)) == (55600.0, 55600.0 + 2000.0 + 19 * 200.0, 64800.0)


def test_fd_nominal_and_bounds():
    # the nominal times of docs/wire.md's table (per frame: 12, 24, 48 bytes) and, for random
    # frames of every FD length, nominal <= exact <= worst (the bound msgs/can_fd_codec.c uses)
    assert [cb.fd_frame_ns(0xC1, bytes(n))[0] for n in (12, 24, 48)] == [55600.0, 75800.0, 114200.0]
    rng = random.Random(7)
    for _ in range(3000):
        n = rng.choice(cb.FD_LENGTHS)
        nom, exact, worst = cb.fd_frame_ns(rng.getrandbits(11), bytes(rng.getrandbits(8) for _ in range(n)))
        assert nom <= exact <= worst


def test_camera_rows_of_the_table():
    """docs/wire.md's computed camera rows (1 + 5 Mbit/s, nominal / worst, us per period): the
    command and the camera state frame (STATE_V<n>: 48, 64, 64 bytes; CMD_N<n> 12, 20, 24), from
    this file's bit-by-bit frame model, which shares no code with msgs/can_fd_codec.c's
    can_fd_image_period_ns; nominal and worst do not depend on the bytes (exact to the ns)."""
    table = {1: (12, 48, 169.8, 202.6), 3: (20, 64, 209.2, 251.6), 4: (24, 64, 215.6, 259.6)}
    for n, (cmd, state, nom, worst) in table.items():
        t = [cb.fd_frame_ns(0xC0 + n, bytes(cmd)), cb.fd_frame_ns(0xD8 + n, bytes(state))]
        assert round((t[0][0] + t[1][0]) / 1e3, 1) == nom
        assert round((t[0][2] + t[1][2]) / 1e3, 1) == worst


def test_analyse_fd_log():
    # two frames a period (an FD command of 24 bytes, a state of 48) over 2 periods: the sums are
    # the frames' own times; a classic line is refused
    log = ["(1.000000) vcan0 0C4##1" + "00" * 24, "(1.000100) vcan0 0D4##1" + "55" * 48,
           "(1.001000) vcan0 0C4##1" + "00" * 24, "(1.001100) vcan0 0D4##1" + "55" * 48]
    res = cb.analyse_fd(log, periods=2)
    c, s = cb.fd_frame_ns(0xC4, bytes(24)), cb.fd_frame_ns(0xD4, bytes([0x55] * 48))
    assert res["frames"] == 4 and res["out_of_bounds"] == 0
    assert res["ns_per_period"]["exact"] == c[1] + s[1]
    assert abs(res["load_pct_at_rate"]["nominal"] - (c[0] + s[0]) / 1e4) < 1e-9
    try:
        cb.analyse_fd(["(1.0) vcan0 021#0011223344556677"])
    except ValueError:
        pass
    else:
        raise AssertionError("a classic frame passed as CAN FD")
