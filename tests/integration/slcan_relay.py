#!/usr/bin/env python3
"""slcan_relay.py PORTS_FILE STATS_JSON [--garbage-at N ...] [--seed S] [--record DIR] - a byte
relay between two slcan://tcp: clients, with garbage injected at line boundaries (standard
library only).

Listens on two ephemeral TCP ports of 127.0.0.1 and writes "PORT_PLANT PORT_CONTROLLER" to
PORTS_FILE; `host_sim serve --link slcan://tcp:127.0.0.1:PORT_PLANT` and `controller --link
slcan://tcp:127.0.0.1:PORT_CONTROLLER` connect (either first). Bytes are forwarded unchanged both
ways. In each direction, right after the N-th '\\r' forwarded for each N of --garbage-at (so the
garbage starts a line and cuts no frame), one block of garbage is inserted, block k of:
  0: an overlong line (150 x 'A': longer than SLCAN_LINE_MAX, 140),
  1: a frame with a bad hex digit ("t02G8" + 16 hex),
  2: a frame whose length disagrees with its dlc,
  3: a line with bytes above 0x7F,
  4: an unknown command ("Q"),
  5: 10,000 pseudo-random bytes (random.Random(seed)), then '\\r' to end their last line;
and further N repeat the cycle. --line-to-plant N LINE inserts LINE + '\\r' (e.g. an SLCAN frame
line, "t6018..." a frame of a third node) into the bytes to the plant right after its N-th '\\r'
(not garbage: not in the counts below). --record DIR writes the bytes each side sent, before any garbage,
to DIR/to_controller.slcan and DIR/to_plant.slcan (a reference capture for robot-bench pil-client).
The relay stops when both peers closed, and writes STATS_JSON:
per direction ("to_controller", "to_plant") the bytes forwarded, the garbage lines injected (the
'\\r's inside the garbage: an upper bound of the malformed lines the receiver can count) and
malformed_min, the lines of that garbage that are malformed whatever else they are: longer than
31 characters ('\\n' not counted) or holding a byte outside 0x20..0x7E once the '\\a's that open
the line (the adapter "error" answers, msgs/slcan.h) are set aside. Exit 0, or 1 with one line.
"""
import json
import os
import random
import select
import socket
import sys

BLOCKS = 6


def garbage_block(k, rnd):
    k %= BLOCKS
    if k == 0:
        return b"A" * 150 + b"\r"
    if k == 1:
        return b"t02G80011223344556677\r"
    if k == 2:
        return b"t029800112233\r"
    if k == 3:
        return b"t0291\x80\xff\r"
    if k == 4:
        return b"Q\r"
    return bytes(rnd.randrange(256) for _ in range(10000)) + b"\r"


def surely_malformed(segment):
    s = segment.replace(b"\n", b"").lstrip(b"\a")
    return len(s) > 31 or any(b < 0x20 or b > 0x7E for b in s)


class Direction:
    def __init__(self, name, at, rnd, record, lines=()):
        """at: the '\\r' counts after which garbage goes in; lines: (count, bytes) inserted as
        they are."""
        self.name, self.rnd = name, rnd
        self.at = sorted([(n, None) for n in at] + list(lines))
        self.record = open(os.path.join(record, name + ".slcan"), "wb") if record else None
        self.crs = 0
        self.block = 0
        self.forwarded = 0
        self.lines = 0
        self.malformed_min = 0

    def transform(self, data):
        """data with the garbage blocks inserted after the chosen '\\r's."""
        if self.record:
            self.record.write(data)
        out = bytearray()
        start = 0
        while self.at and start < len(data):
            need = self.at[0][0] - self.crs  # '\r's still to pass before the next block
            pos = start
            for _ in range(need):
                pos = data.find(b"\r", pos) + 1
                if pos == 0:
                    break
            if pos == 0:
                break
            out += data[start:pos]
            self.crs += need
            _, line = self.at.pop(0)
            if line is not None:
                out += line + b"\r"
                start = pos
                continue
            g = garbage_block(self.block, self.rnd)
            self.block += 1
            segs = g.split(b"\r")[:-1]
            self.lines += len(segs)
            self.malformed_min += sum(1 for s in segs if surely_malformed(s))
            out += g
            start = pos
        rest = data[start:]
        self.crs += rest.count(b"\r")
        out += rest
        self.forwarded += len(data)
        return bytes(out)


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    ports_file, stats_file = argv[1], argv[2]
    at, seed, record, i, to_plant = [], 1, None, 3, []
    while i < len(argv):
        if argv[i] == "--garbage-at":
            at.append(int(argv[i + 1]))
        elif argv[i] == "--line-to-plant" and i + 2 < len(argv):
            to_plant.append((int(argv[i + 1]), argv[i + 2].encode("ascii")))
            i += 1
        elif argv[i] == "--seed":
            seed = int(argv[i + 1])
        elif argv[i] == "--record":
            record = argv[i + 1]
        else:
            print(f"slcan_relay: unknown argument {argv[i]}", file=sys.stderr)
            return 2
        i += 2
    listeners = []
    for _ in range(2):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        listeners.append(s)
    with open(ports_file + ".tmp", "w") as f:
        f.write(f"{listeners[0].getsockname()[1]} {listeners[1].getsockname()[1]}\n")
    os.replace(ports_file + ".tmp", ports_file)
    conns = [None, None]  # plant, controller
    pending = list(listeners)
    while pending:
        r, _, _ = select.select(pending, [], [], 60)
        if not r:
            print("slcan_relay: FAIL: nobody connected within 60 s")
            return 1
        for s in r:
            c, _ = s.accept()
            c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conns[listeners.index(s)] = c
            pending.remove(s)
            s.close()
    plant, ctl = conns
    dirs = {plant: (ctl, Direction("to_controller", at, random.Random(seed), record)),
            ctl: (plant, Direction("to_plant", at, random.Random(seed + 1), record, to_plant))}
    open_ = {plant, ctl}
    while open_:
        r, _, _ = select.select(list(open_), [], [], 120)
        if not r:
            print("slcan_relay: FAIL: no traffic for 120 s")
            return 1
        for s in r:
            try:
                data = s.recv(65536)
            except ConnectionResetError:  # a peer that closed with bytes unread: closed
                data = b""
            dst, d = dirs[s]
            if not data:
                open_.discard(s)
                try:
                    dst.shutdown(socket.SHUT_WR)
                except OSError:
                    pass
                continue
            try:
                dst.sendall(d.transform(data))
            except OSError:
                pass  # the other side is gone; keep draining this one
    for _, d in dirs.values():
        if d.record:
            d.record.close()
    stats = {d.name: {"bytes_forwarded": d.forwarded, "garbage_lines": d.lines,
                      "malformed_min": d.malformed_min, "blocks": d.block}
             for _, d in dirs.values()}
    with open(stats_file, "w") as f:
        json.dump(stats, f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
