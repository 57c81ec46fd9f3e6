"""Bus load of a `candump -L` log, with the exact bit-stuffing of every frame.

    robot-bench can-busload LOG [--bitrate 1000000] [--periods N] [--period-s 0.001] [--json OUT]

For each classic frame (11- or 29-bit id, 0..8 data bytes) the frame is rebuilt bit by bit as it
would go on a real bus (ISO 11898-1): SOF, arbitration, control, data, the CRC-15 (polynomial
0x4599, init 0) over all of them, then the stuff bits actually needed (a complementary bit after
every 5 equal bits, stuffed bits included, from SOF to the last CRC bit), plus the fixed tail
(CRC delimiter, ACK slot and delimiter, 7-bit EOF, 3-bit intermission). So each frame has

    nominal bits (no stuffing) <= exact bits <= worst case (docs/wire.md, tools/robot_bench/timing/buslogs.py)

and the tool checks that for every frame. Nominal = 47 + 8 n (11-bit id) or 67 + 8 n (29-bit id);
worst = nominal + floor((34 + 8 n - 1) / 4) (11-bit) or + floor((54 + 8 n - 1) / 4) (29-bit).

Reported:
  * bits per control period = total bits / N periods (--periods; the number of control periods
    the log covers), and the load that gives at 1 / period-s on a bus of --bitrate: this is the
    figure to compare with docs/wire.md (66.6 % nominal, 81.0 % worst case for 6 frames per ms);
  * the load over the log's own time span (first to last frame): on vcan under an emulated CPU the
    exchange runs slower than 1 kHz, so this is lower and only says what the VM achieved.
A vcan interface has no bitrate: every load is what the same frames WOULD take on a real bus.
CAN FD logs (`ID##F DATA` lines, the N-joint frames of msgs/robot_fd.dbc): analyse_fd and
fd_frame_ns (1 Mbit/s arbitration + 5 Mbit/s data, bit rate switch; exact dynamic stuffing of each
frame between the bounds of docs/wire.md "Joint count"), used by tests/integration/fd_log_check.py;
the command line takes classic logs.

--json writes bus_load.json (docs/timing-format.md: at least bitrate_bps and load_pct; load_pct
is the exact-stuffing load per control period). Exit 0, or 1 on a line that is not candump -L,
a remote/FD/error frame (not part of our contract), or a frame outside its bounds (a bug here).
"""
import collections
import json
import re
import sys
from robot_bench import options

NAME = "can-busload"  # the subcommand (robot_bench/cli.py)

LINE = re.compile(r"^\((?P<t>\d+\.\d+)\)\s+(?P<ifname>\S+)\s+(?P<id>[0-9A-Fa-f]{1,8})#(?P<data>[0-9A-Fa-f]*)\s*$")
CRC15_POLY = 0x4599
TAIL_BITS = 1 + 2 + 7 + 3  # CRC delimiter, ACK slot + delimiter, EOF, intermission


def crc15(bits):
    """CRC-15/CAN of a bit sequence (MSB first), init 0, no reflection, no final xor."""
    crc = 0
    for b in bits:
        nxt = b ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= CRC15_POLY
    return crc


def bytes_to_bits(data):
    return [(byte >> (7 - i)) & 1 for byte in data for i in range(8)]


def int_bits(value, width):
    return [(value >> (width - 1 - i)) & 1 for i in range(width)]


def stuff_count(bits):
    """Stuff bits a transmitter inserts into bits (after 5 equal bits, stuffed ones counting)."""
    stuff, run_bit, run = 0, None, 0
    for b in bits:
        if b == run_bit:
            run += 1
        else:
            run_bit, run = b, 1
        if run == 5:
            stuff += 1
            run_bit, run = 1 - b, 1  # the stuff bit starts the next run
    return stuff


def frame_stuffable_bits(frame_id, data, extended):
    """SOF .. last CRC bit of a classic data frame, as transmitted (before stuffing)."""
    n = len(data)
    if extended:
        # SOF, base id 11, SRR 1, IDE 1, id extension 18, RTR 0, r1 0, r0 0, DLC 4
        head = [0] + int_bits(frame_id >> 18, 11) + [1, 1] + int_bits(frame_id & 0x3FFFF, 18) + [0, 0, 0]
    else:
        # SOF, id 11, RTR 0, IDE 0, r0 0, DLC 4
        head = [0] + int_bits(frame_id, 11) + [0, 0, 0]
    body = head + int_bits(n, 4) + bytes_to_bits(data)
    return body + int_bits(crc15(body), 15)


def frame_bits(frame_id, data, extended=False):
    """(nominal, exact, worst-case) bits on the bus, intermission included."""
    n = len(data)
    stuffable = frame_stuffable_bits(frame_id, data, extended)
    nominal = len(stuffable) + TAIL_BITS
    worst = nominal + (len(stuffable) - 1) // 4
    return nominal, nominal + stuff_count(stuffable), worst


FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)  # by DLC code
FD_LINE = re.compile(r"^\((?P<t>\d+\.\d+)\)\s+(?P<ifname>\S+)\s+(?P<id>[0-9A-Fa-f]{3})##(?P<flags>[0-9A-Fa-f])"
                     r"(?P<data>[0-9A-Fa-f]*)\s*$")
FD_ARB_BITS = 17  # SOF, id 11, RRS, IDE, FDF, res, BRS: at the nominal rate
FD_TAIL_BITS = 13  # CRC delimiter, ACK slot + delimiter, EOF 7, intermission 3: nominal rate


def stuff_positions(bits):
    """Indices i of bits after which a transmitter inserts a stuff bit (5 equal bits, stuffed
    ones counting)."""
    out, run_bit, run = [], None, 0
    for i, b in enumerate(bits):
        if b == run_bit:
            run += 1
        else:
            run_bit, run = b, 1
        if run == 5:
            out.append(i)
            run_bit, run = 1 - b, 1
    return out


def fd_frame_ns(frame_id, data, nominal_bps=1_000_000, data_bps=5_000_000):
    """(nominal, exact, worst-case) bus time in ns of a CAN FD data frame with an 11-bit id and bit
    rate switch (ISO 11898-1:2015): at the nominal rate SOF, id, RRS, IDE, FDF, res, BRS and the
    tail (CRC delimiter, ACK, ACK delimiter, EOF, intermission); at the data rate ESI, DLC, the
    data, the stuff count (4), the CRC (17 bits up to 16 bytes, else 21) and its fixed stuff bits
    (one before the stuff count, one after every 4 bits: 6 or 7). Dynamic stuff bits (SOF to the
    end of the data): exact from the bits as sent, each at the rate of the bit it follows (after
    BRS: the data rate); the worst case 4 at the nominal rate and ceil((5 + 8 n) / 4) at the data
    rate (msgs/can_fd_codec.c's bound, docs/wire.md)."""
    n = len(data)
    dlc = FD_LENGTHS.index(n)
    head = [0] + int_bits(frame_id, 11) + [0, 0, 1, 0, 1]  # SOF, id, RRS, IDE, FDF, res, BRS
    stuffable = head + [0] + int_bits(dlc, 4) + bytes_to_bits(data)  # ESI 0 (error active)
    crc, fixed = (17, 6) if n <= 16 else (21, 7)
    t_nom, t_data = 1e9 / nominal_bps, 1e9 / data_bps
    base_nom = FD_ARB_BITS + FD_TAIL_BITS
    base_data = 5 + 8 * n + 4 + crc + fixed
    nominal = base_nom * t_nom + base_data * t_data
    pos = stuff_positions(stuffable)
    stuff_nom = sum(1 for i in pos if i < FD_ARB_BITS - 1)
    exact = nominal + stuff_nom * t_nom + (len(pos) - stuff_nom) * t_data
    worst = nominal + 4 * t_nom + ((5 + 8 * n + 3) // 4) * t_data
    return nominal, exact, worst


def analyse_fd(lines, nominal_bps=1_000_000, data_bps=5_000_000, periods=None, period_s=1e-3):
    """Summary of a candump -L log of CAN FD frames (`ID##F DATA`, 11-bit ids): bus time per
    period nominal / exact / worst (fd_frame_ns) and the load it gives. Raises ValueError on a
    line that is not such a frame."""
    frames = 0
    sums = [0.0, 0.0, 0.0]
    out_of_bounds = 0
    for lineno, raw in enumerate(lines, 1):
        raw = raw.strip()
        if not raw:
            continue
        m = FD_LINE.match(raw)
        if not m:
            raise ValueError(f"line {lineno}: not a CAN FD candump -L data frame: {raw!r}")
        data = bytes.fromhex(m["data"])
        if len(data) not in FD_LENGTHS:
            raise ValueError(f"line {lineno}: {len(data)} data bytes (not a CAN FD length)")
        t = fd_frame_ns(int(m["id"], 16), data, nominal_bps, data_bps)
        if not t[0] <= t[1] <= t[2]:
            out_of_bounds += 1
        sums = [a + b for a, b in zip(sums, t)]
        frames += 1
    if frames == 0:
        raise ValueError("no frames")
    res = {"frames": frames, "nominal_bps": nominal_bps, "data_bps": data_bps,
           "ns_nominal": sums[0], "ns_exact": sums[1], "ns_worst": sums[2],
           "out_of_bounds": out_of_bounds}
    if periods:
        res["periods"] = periods
        res["ns_per_period"] = {k: v / periods for k, v in zip(("nominal", "exact", "worst"), sums)}
        res["load_pct_at_rate"] = {k: 100.0 * v * 1e-9 / period_s
                                   for k, v in res["ns_per_period"].items()}
    return res


def analyse(lines, bitrate_bps=1_000_000, periods=None, period_s=1e-3):
    """Summary dict of a candump -L log (iterable of lines). Raises ValueError on a bad line."""
    t0 = t1 = None
    frames = 0
    sums = [0, 0, 0]
    per_id = collections.Counter()
    out_of_bounds = 0
    for lineno, raw in enumerate(lines, 1):
        raw = raw.strip()
        if not raw:
            continue
        m = LINE.match(raw)
        if not m:
            raise ValueError(f"line {lineno}: not a classic candump -L data frame: {raw!r}")
        fid = int(m["id"], 16)
        extended = len(m["id"]) == 8
        if extended and fid & 0xE0000000:
            raise ValueError(f"line {lineno}: error/RTR-flagged id {m['id']}")
        data = bytes.fromhex(m["data"])
        if len(data) > 8:
            raise ValueError(f"line {lineno}: {len(data)} data bytes (not classic CAN)")
        nom, exact, worst = frame_bits(fid, data, extended)
        if not nom <= exact <= worst:
            out_of_bounds += 1
        for i, v in enumerate((nom, exact, worst)):
            sums[i] += v
        t = float(m["t"])
        t0 = t if t0 is None else t0
        t1 = t
        frames += 1
        per_id[f"0x{fid:03X}"] += 1
    if frames == 0:
        raise ValueError("no frames")
    span_s = t1 - t0
    res = {"frames": frames, "bitrate_bps": bitrate_bps, "bits_nominal": sums[0],
           "bits_exact": sums[1], "bits_worst": sums[2], "stuff_bits": sums[1] - sums[0],
           "span_s": span_s, "per_id": dict(sorted(per_id.items())), "out_of_bounds": out_of_bounds}
    if periods:
        res["periods"] = periods
        res["frames_per_period"] = frames / periods
        per = [s / periods for s in sums]
        res["bits_per_period"] = {"nominal": per[0], "exact": per[1], "worst": per[2]}
        res["load_pct_at_rate"] = {k: 100.0 * v / (bitrate_bps * period_s)
                                   for k, v in res["bits_per_period"].items()}
        res["load_pct"] = res["load_pct_at_rate"]["exact"]
        res["period_s"] = period_s
    if span_s > 0:
        res["load_pct_over_span"] = 100.0 * sums[1] / (bitrate_bps * span_s)
        res.setdefault("load_pct", res["load_pct_over_span"])
    return res


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--bitrate", type=int, default=1_000_000)
    ap.add_argument("--periods", type=int, default=None, help="control periods the log covers")
    ap.add_argument("--period-s", type=float, default=1e-3)
    ap.add_argument("--json", default=None, help="write the summary here (bus_load.json)")
    a = ap.parse_args(argv)
    try:
        with open(a.log) as f:
            res = analyse(f, a.bitrate, a.periods, a.period_s)
    except (OSError, ValueError) as exc:
        print(f"can_busload: {a.log}: {exc}", file=sys.stderr)
        return 1
    res["source"] = a.log
    msg = (f"can_busload: {res['frames']} frames, {res['bits_exact']} bits on a real bus "
           f"({res['stuff_bits']} stuff bits; nominal {res['bits_nominal']}, worst {res['bits_worst']})")
    if "bits_per_period" in res:
        b, l = res["bits_per_period"], res["load_pct_at_rate"]
        msg += (f"; per {a.period_s * 1e3:g} ms period: {res['frames_per_period']:.3f} frames, "
                f"{b['exact']:.1f} bits -> load {l['exact']:.1f} % at {a.bitrate / 1e6:g} Mbit/s "
                f"(nominal {l['nominal']:.1f} %, worst case {l['worst']:.1f} %)")
    if "load_pct_over_span" in res:
        msg += f"; over the log's {res['span_s']:.3f} s: {res['load_pct_over_span']:.1f} %"
    print(msg)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
            f.write("\n")
    if res["out_of_bounds"]:
        print(f"can_busload: {res['out_of_bounds']} frames outside nominal <= exact <= worst", file=sys.stderr)
        return 1
    return 0

