#!/usr/bin/env python3
"""Checks a `candump -L` log of tests/vm/can_smoke against the frames it must contain.

    check_candump_log.py LOG --ping N --burst M [--iface vcan0]

The expected bus traffic is re-derived here from the frame contract written at the top of
tests/vm/can_smoke.c (an independent implementation of it, so a mistake in either shows up):
for k = 0 .. N+M-1, a noise frame when k % 8 == 0, then frame k. The log must hold exactly that
sequence, line for line (id, standard/extended format, data), on the given interface, with
timestamps that never decrease. Lines are read with python-can (can.io.CanutilsLogReader: run it
with the .venv's python). Exit status 0 when the log matches, 1 with the first differences listed
otherwise.
"""
import argparse
import io
import sys

import can


def frame(k):
    """Frame k: (id, extended, data bytes)."""
    if k % 4 == 3:
        can_id, ext = 0x18DA0000 | (k & 0xFFFF), True
    else:
        can_id, ext = 0x120 | (k & 0xF), False
    dlc = 4 + k % 5
    data = bytes([(k >> (8 * j)) & 0xFF for j in range(4)] +
                 [(31 * k + 37 * j) & 0xFF for j in range(4, dlc)])
    return can_id, ext, data


def noise(k):
    if k % 8:
        return None
    if k % 16 == 0:
        return 0x321, False, bytes([0xEE, k & 0xFF])
    return 0x18DB0000 | (k & 0xFFFF), True, bytes([0xEE, k & 0xFF])


def expected(n_frames):
    for k in range(n_frames):
        nz = noise(k)
        if nz is not None:
            yield nz
        yield frame(k)


def fmt(f):
    can_id, ext, data = f
    return ("%08X" % can_id if ext else "%03X" % can_id) + "#" + data.hex().upper()


def read_line(ln):
    """(t_us, interface, (id, extended, data)) of one candump -L classic frame line, else None."""
    try:
        msgs = list(can.io.CanutilsLogReader(io.StringIO(ln)))
    except (ValueError, IndexError):
        return None
    if len(msgs) != 1 or msgs[0].is_fd or msgs[0].is_remote_frame or msgs[0].is_error_frame:
        return None
    m = msgs[0]
    return (int(round(m.timestamp * 1e6)), str(m.channel),
            (m.arbitration_id, m.is_extended_id, bytes(m.data)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log")
    ap.add_argument("--ping", type=int, required=True)
    ap.add_argument("--burst", type=int, required=True)
    ap.add_argument("--iface", default="vcan0")
    a = ap.parse_args()

    want = [fmt(f) for f in expected(a.ping + a.burst)]
    with open(a.log) as fh:
        lines = [ln.rstrip("\n") for ln in fh if ln.strip()]
    errors = []
    got = []
    last_us = None
    for i, ln in enumerate(lines):
        r = read_line(ln)
        if r is None:
            errors.append("line %d: not a candump -L classic CAN frame: %r" % (i + 1, ln))
            got.append(None)
            continue
        t_us, iface, f = r
        if iface != a.iface:
            errors.append("line %d: interface %s, expected %s" % (i + 1, iface, a.iface))
        if last_us is not None and t_us < last_us:
            errors.append("line %d: timestamp went backwards by %d us" % (i + 1, last_us - t_us))
        last_us = t_us
        got.append(fmt(f))
        if len(got) == 1:
            first_us = t_us
    for i, (g, w) in enumerate(zip(got, want)):
        if g is not None and g != w:
            errors.append("line %d: %s, expected %s" % (i + 1, g, w))
    if len(got) != len(want):
        errors.append("%d frames in the log, expected %d" % (len(got), len(want)))
    if errors:
        print("candump log: %d problem(s); first ones:" % len(errors))
        for e in errors[:10]:
            print("  " + e)
        return 1
    n_noise = sum(1 for k in range(a.ping + a.burst) if k % 8 == 0)
    print("candump log: %d frames exactly as expected (%d test + %d filtered-out noise), "
          "timestamps non-decreasing over %.3f s" %
          (len(got), len(got) - n_noise, n_noise, (last_us - first_us) / 1e6))
    return 0


if __name__ == "__main__":
    sys.exit(main())
