"""Decode a `candump -L` log against msgs/robot.dbc and check the E2E protection of every frame.

    robot-bench can-decode LOG [--dbc msgs/robot.dbc] [--e2e-profile 2] [--max-delta 3] [-v]

Each line is `(SECONDS) IFNAME ID#HEXDATA`, read with python-can (tools/robot_bench/timing/buslogs.py). For every frame: the id must be in the DBC, the
length must match, the signals must decode (cantools), byte 0 must be the E2E CRC of the profile
(2, the default: CRC-8H2F over [bytes 1..7, id low byte]; 1: CRC-8 SAE J1850 over [id low byte,
id high byte, bytes 1..7]; tools/robot_bench/can_e2e_ref.py), and the counter (byte 1 bits 0-3) must follow
the previous one of the same id by 1 (mod 16, or 15 in Profile 1); a step of
2..max-delta is counted as ok_some_lost (frames lost), anything else as repeated/wrong_sequence
(an out-of-window counter is a re-synchronisation candidate, confirmed by the next frame).
Classification as msgs/e2e.h. Prints a summary; exit 0 only if every frame decoded and every
frame is initial/ok (ok_some_lost and errors make it exit 1). Error frames (id with the CAN_ERR
flag and the bus-error class, as python-can reads them; other error classes have an id not in
the DBC) are counted and fail the check too, and so does a
`candump -d` DROPCOUNT line (counted as monitor_dropped: the log misses frames).
"""
import collections
import os
import sys

import cantools

from robot_bench.can_e2e_ref import COUNTER_MOD, CRC, DEFAULT_PROFILE
from robot_bench.can_e2e_ref import crc8_h2f, crc8_j1850, p01_crc, p02_crc  # noqa: F401 (this module's API)
from robot_bench.timing.buslogs import iter_candump
from robot_bench import options

NAME = "can-decode"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

DEFAULT_DBC = os.path.join(TOP, "msgs", "robot.dbc")


def frame_ids(lines):
    """The CAN id of every frame line of a candump -L log (DROPCOUNT, blank and unreadable lines
    skipped)."""
    return [m.arbitration_id for _, m, _, _ in iter_candump(lines) if m is not None]


def classify(last, counter, crc_ok, max_delta, profile=DEFAULT_PROFILE):
    """Returns (status, new_last) as e2e_rx_update in msgs/e2e.c, with last = None (no frame yet)
    or (reference counter, candidate counter or None): a counter outside the reference's window
    is wrong_sequence and becomes the candidate; one 1..max_delta after the candidate (and not in
    the reference's window) re-synchronises on it (ok_some_lost), tried before "repeated"."""
    mod = COUNTER_MOD[profile]
    if not crc_ok or counter >= mod:
        return "wrong_crc", last
    if last is None:
        return "initial", (counter, None)
    ref, cand = last
    delta = (counter - ref) % mod
    if delta == 1:
        return "ok", (counter, None)
    if 2 <= delta <= max_delta:
        return "ok_some_lost", (counter, None)
    if cand is not None and 1 <= (counter - cand) % mod <= max_delta:
        return "ok_some_lost", (counter, None)
    if delta == 0:
        return "repeated", last
    return "wrong_sequence", (ref, counter)


def check_log(lines, db, max_delta=3, verbose=False, out=sys.stdout, profile=DEFAULT_PROFILE):
    counts = collections.Counter()
    per_id = collections.Counter()
    last = {}
    problems = []
    for n, m, n_drop, err in iter_candump(lines):
        if n_drop is not None:
            counts["monitor_dropped"] += n_drop
            problems.append(f"line {n}: candump's socket dropped {n_drop} frame(s): the log is incomplete")
            continue
        if err is not None:
            counts["unparsable"] += 1
            problems.append(f"line {n}: {err}")
            continue
        if m.is_error_frame:
            counts["error_frame"] += 1
            problems.append(f"line {n}: error frame")
            continue
        ident = m.arbitration_id
        data = bytes(m.data)
        try:
            msg = db.get_message_by_frame_id(ident)
        except KeyError:
            counts["unknown_id"] += 1
            problems.append(f"line {n}: id 0x{ident:03X} not in the DBC")
            continue
        if len(data) != msg.length:
            counts["bad_length"] += 1
            problems.append(f"line {n}: {msg.name} has {len(data)} bytes, DBC says {msg.length}")
            continue
        try:
            sig = msg.decode(data, decode_choices=False)
        except Exception as exc:  # cantools raises several types
            counts["undecodable"] += 1
            problems.append(f"line {n}: {msg.name} does not decode: {exc}")
            continue
        crc_ok = CRC[profile](ident, data) == data[0]
        st, last[ident] = classify(last.get(ident), data[1] & 0x0F, crc_ok, max_delta, profile)
        counts[st] += 1
        per_id[msg.name] += 1
        if st not in ("ok", "initial"):
            problems.append(f"line {n}: {msg.name} counter {data[1] & 0x0F}: {st}")
        if verbose:
            print(f"{m.timestamp:.6f} {msg.name} {st} {sig}", file=out)
    total = sum(per_id.values()) + sum(counts[k] for k in ("unparsable", "error_frame", "unknown_id",
                                                          "bad_length", "undecodable"))
    print(f"can_decode: {total} frames; " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
          file=out)
    for name, v in sorted(per_id.items()):
        print(f"  {name}: {v}", file=out)
    for p in problems[:50]:
        print("  " + p, file=out)
    if len(problems) > 50:
        print(f"  ... {len(problems) - 50} more", file=out)
    ok = total > 0 and not problems
    print("can_decode: " + ("OK" if ok else "FAILED"), file=out)
    return ok, counts


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--dbc", default=DEFAULT_DBC)
    ap.add_argument("--e2e-profile", type=int, choices=(1, 2), default=DEFAULT_PROFILE,
                    help="E2E profile of the frames (default %(default)s; 1 with socketcan://IF?e2e=1)")
    ap.add_argument("--max-delta", type=int, default=3)
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args(argv)
    db = cantools.database.load_file(a.dbc)
    with open(a.log) as f:
        ok, _ = check_log(f, db, a.max_delta, a.verbose, profile=a.e2e_profile)
    return 0 if ok else 1

