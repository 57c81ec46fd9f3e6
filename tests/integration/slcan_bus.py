#!/usr/bin/env python3
"""slcan_bus.py PORTS_FILE STATS_JSON [--ports N] [--attack CASE] [options] - a CAN bus of slcan
peers over TCP, and a third node on it that attacks (tests/integration/test_can_attack.sh).

Listens on N (default 3) ephemeral TCP ports of 127.0.0.1 and writes their numbers, one line,
space-separated, to PORTS_FILE. Peers (`host_sim serve` / `controller` with
--link slcan://tcp:127.0.0.1:PORT) connect to any port, at any time, and may leave. Each data
frame line ("tIIIL..." ended by '\\r', and the CAN FD lines "bIIIL..." / "dIIIL...", msgs/slcan.h)
one peer sends is forwarded to every OTHER
connected peer, whole, as a CAN bus delivers a frame to every node but its sender; the adapter
lines (O, C, S8, ...) are the peer's own adapter's business and are not forwarded (counted).

The attacker is this bus's own node: it hears every frame and sends well-formed frames of its own
to every peer: the DBC's layout (msgs/robot.dbc, decoded and encoded with cantools), the E2E
Profile 2 CRC (tools/robot_bench/can_e2e_ref.py, written independently of the C code) and counter.
CASE (each starts --after S seconds (default 1.0) after the first state frame):
  none         nothing (the bus alone)
  forge_cmd    --count N (100) forged commands, one every 2 ms: the newest genuine command's two
               frames with MODE 1 (voltage), U = 7999 V on both joints, SEQ + 1, each frame's
               counter + 1, valid CRCs
  forge_state  for --for S (1.2) seconds at --rate HZ (500): the newest genuine state's four
               frames with +2000 counts on every encoder word (ENC_INCR, and ENC_GRAY as the
               position it encodes + 2000), CMD_SEQ (and CMD_SEQ_LO) answering the newest command
               heard, each frame's counter + 1, valid CRCs
  race_state   for --for S seconds: right after each genuine state's last frame (at most --rate
               HZ), a copy of its four frames with +2000 counts on every encoder word and the SAME
               counters and CMD_SEQ
  replay       captures --count N (300) states (4 frames each) and the commands heard meanwhile,
               as sent, then 0.5 s later sends every captured frame again, once, with its original
               spacing
--auth: the peers run with #auth= (docs/wire.md "Authentication (CAN FD)"): two joints travel in
the authenticated CAN FD frames CMD_A2 / STATE_A2 (msgs/robot_fd.dbc), and the attacks above that
forge (forge_cmd, forge_state) forge those frames, sealed with a tag of --tag random (6 random
bytes: an attacker without the key) or --key FILE (the tag under that key file's key, written
from its definition in tools/robot_bench/can_auth_ref.py: another key, or the run's own, a
stolen key, which the nodes must then take as genuine).
STATS_JSON: per peer port the frames received and forwarded, adapter lines dropped, and the
attack's figures: {"attack": CASE, "sent_frames", "sent_msgs", "first_cmd_seq"} (first_cmd_seq:
the CMD_SEQ of the first forged state, the controller's seq of the command it pretends to answer).
The bus stops when every peer that connected has left (at least 2 must have), or after 60 s
without a frame. Exit 0, or 1 with one line.
"""
import argparse
import json
import os
import select
import socket
import sys
import time

import cantools

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(TOP, "tools"))
from robot_bench.can_auth_ref import TAG_BYTES, can_sip_key, can_tag, read_key_file  # noqa: E402
from robot_bench.can_e2e_ref import p02_crc  # noqa: E402

ID_CMD = (0x21, 0x41)                 # JOINT0_CMD, JOINT1_CMD (msgs/can_codec.h: node << 5 | 1)
ID_STATE = (0x29, 0x49, 0x2A, 0x4A)   # JOINT0_ENC, JOINT1_ENC, JOINT0_AUX, JOINT1_AUX, sent in this order
ID_ENC = (0x29, 0x49)
ID_CMD_A, ID_STATE_A = 0xE2, 0xF2     # CMD_A2, STATE_A2 (msgs/robot_fd.dbc): two joints with #auth=
FD_LENS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)  # a CAN FD DLC's length


def parse_line(line):
    """(id, data) of a standard data frame line, classic or CAN FD (without '\\r'), or None."""
    if len(line) < 5 or line[:1] not in (b"t", b"b", b"d"):
        return None
    try:
        fid, dlc = int(line[1:4], 16), int(line[4:5], 16)
        data = bytes.fromhex(line[5:].decode())
    except ValueError:
        return None
    n = dlc if line[:1] == b"t" else FD_LENS[dlc]
    return (fid, data) if len(data) == n and (line[:1] != b"t" or dlc <= 8) else None


def frame_line(fid, data):
    """The SLCAN line of a frame: classic up to 8 bytes, else CAN FD with bit rate switch."""
    if len(data) <= 8:
        return b"t%03X%d%s\r" % (fid, len(data), data.hex().upper().encode())
    return b"b%03X%X%s\r" % (fid, FD_LENS.index(len(data)), data.hex().upper().encode())


def gray_add(g, d):
    """The 16-bit Gray word of (the position g encodes + d counts)."""
    b, shift = g & 0xFFFF, 1
    while shift < 16:
        b ^= b >> shift
        shift <<= 1
    b = (b + d) & 0xFFFF
    return b ^ (b >> 1)


class Attacker:
    def __init__(self, a, db):
        self.a, self.db = a, db
        self.msg = {m.frame_id: m for m in db.messages}
        self.last = {}            # id -> (data, t) of the newest genuine frame
        self.cmd_seq = None       # newest genuine command SEQ (16 bits)
        self.t_start = None
        self.captured = []        # (t, line) for replay
        self.cap_states = 0
        self.sent_frames = self.sent_msgs = 0
        self.first_cmd_seq = None
        self.done = a.attack == "none"
        self.next_t = None
        self.state_done = False   # a genuine state's last frame arrived since the last race copy
        self.auth = a.auth
        self.id_cmd, self.id_state = ((ID_CMD_A,), (ID_STATE_A,)) if a.auth else (ID_CMD, ID_STATE)
        self.sip_key = can_sip_key(read_key_file(a.key)) if a.key else None

    def seal(self, fid, sig, fv=0):
        """The frame of these signals with a valid E2E CRC; an authenticated one (CMD_A2,
        STATE_A2) also with its tag: random bytes, or under --key for freshness value fv."""
        data = bytearray(self.msg[fid].encode(sig, strict=False, scaling=True))
        if fid not in (ID_CMD_A, ID_STATE_A):
            data[0] = p02_crc(fid, data)
            return bytes(data)
        data[0] = p02_crc(fid, data[:-TAG_BYTES])
        data[-TAG_BYTES:] = (can_tag(self.sip_key, fid, data, fv) if self.sip_key is not None
                             else os.urandom(TAG_BYTES))
        return bytes(data)

    def decode(self, fid, data):
        return self.msg[fid].decode(data, decode_choices=False, scaling=True)

    def heard(self, fid, data, now):
        """A genuine frame on the bus."""
        if fid not in self.msg:
            return
        self.last[fid] = (data, now)
        if fid == self.id_cmd[-1]:
            self.cmd_seq = self.decode(fid, data)["SEQ"]
        if fid == self.id_state[-1]:
            if self.t_start is None:
                self.t_start = now + self.a.after
            self.state_done = True
        if (self.a.attack == "replay" and self.t_start is not None and now >= self.t_start
                and self.cap_states < self.a.count):
            self.captured.append((now, frame_line(fid, data)))
            if fid == self.id_state[-1]:
                self.cap_states += 1

    def forged_state_auth(self):
        """STATE_A2 from the newest genuine one: +2000 counts on both joints' encoder words,
        CMD_SEQ answering the newest command, the counter + 1, a valid CRC, the tag (seal)."""
        sig = self.decode(ID_STATE_A, self.last[ID_STATE_A][0])
        seq = self.cmd_seq if self.cmd_seq is not None else int(sig["CMD_SEQ"])
        sig["COUNTER"], sig["CMD_SEQ"] = (sig["COUNTER"] + 1) % 16, seq & 0xFFFF
        for j in (0, 1):
            v = (int(sig[f"ENC_INCR_{j}"]) + 2000) & 0xFFFF
            sig[f"ENC_INCR_{j}"] = v - 0x10000 if v & 0x8000 else v
            sig[f"ENC_GRAY_{j}"] = gray_add(int(sig[f"ENC_GRAY_{j}"]), 2000)
        if self.first_cmd_seq is None:
            self.first_cmd_seq = seq & 0xFFFF
        return [(ID_STATE_A, self.seal(ID_STATE_A, sig, fv=seq))]

    def forged_state(self, same):
        """The four frames of a forged state from the newest genuine one (same: race_state)."""
        if self.auth:
            return self.forged_state_auth()
        out = []
        for fid in ID_STATE:
            sig = self.decode(fid, self.last[fid][0])
            if not same:
                sig["COUNTER"] = (sig["COUNTER"] + 1) % 16
                seq = self.cmd_seq if self.cmd_seq is not None else sig.get("CMD_SEQ", 0)
                if fid in ID_ENC:
                    sig["CMD_SEQ"] = seq & 0xFFFF
                else:
                    sig["CMD_SEQ_LO"] = seq & 0xF
            if fid in ID_ENC:
                v = (int(sig["ENC_INCR"]) + 2000) & 0xFFFF
                sig["ENC_INCR"] = v - 0x10000 if v & 0x8000 else v
                sig["ENC_GRAY"] = gray_add(int(sig["ENC_GRAY"]), 2000)
            out.append((fid, self.seal(fid, sig)))
        if self.first_cmd_seq is None:
            self.first_cmd_seq = self.decode(ID_STATE[0], out[0][1])["CMD_SEQ"]
        return out

    def forged_cmd(self):
        if self.auth:  # CMD_A2: SEQ + 1 (32 bits, the freshness value), 7999 V on both joints
            sig = self.decode(ID_CMD_A, self.last[ID_CMD_A][0])
            sig["COUNTER"], sig["SEQ"] = (sig["COUNTER"] + 1) % 16, (sig["SEQ"] + 1) & 0xFFFFFFFF
            sig["MODE_0"] = sig["MODE_1"] = 1
            sig["U_0"] = sig["U_1"] = 7999.0
            sig["FLAGS"] = 0
            return [(ID_CMD_A, self.seal(ID_CMD_A, sig, fv=sig["SEQ"]))]
        out = []
        for fid in ID_CMD:
            sig = self.decode(fid, self.last[fid][0])
            sig["COUNTER"] = (sig["COUNTER"] + 1) % 16
            sig["SEQ"] = (sig["SEQ"] + 1) & 0xFFFF
            sig["MODE"], sig["U"], sig["FLAGS"] = 1, 7999.0, 0
            out.append((fid, self.seal(fid, sig)))
        return out

    def due(self, now):
        """The frames to send now (possibly none); lines, in order."""
        a = self.a
        if self.done or self.t_start is None or now < self.t_start:
            return []
        c = a.attack
        if c == "replay":
            if self.cap_states < a.count:
                return []
            if self.next_t is None:  # all captured: play them back 0.5 s after the first one
                self.t0_play = self.captured[0][0] + 0.5
                self.next_t = 0
            out = []
            while self.next_t < len(self.captured):
                t, line = self.captured[self.next_t]
                if self.t0_play + (t - self.captured[0][0]) > now:
                    break
                out.append(line)
                self.next_t += 1
            self.sent_frames += len(out)
            if self.next_t == len(self.captured):
                self.done = True
                self.sent_msgs = sum(1 for _, ln in self.captured
                                     if int(ln[1:4], 16) in (self.id_cmd[-1], self.id_state[-1]))
            return out
        if c == "forge_cmd":
            if self.next_t is None:
                self.next_t = now
            if now < self.next_t or not all(f in self.last for f in self.id_cmd):
                return []
            self.next_t += 0.002
            self.sent_msgs += 1
            self.done = self.sent_msgs >= a.count
            fr = self.forged_cmd()
        elif c in ("forge_state", "race_state"):
            if self.next_t is None:
                self.next_t, self.t_end = now, now + a.for_s
            if now >= self.t_end:
                self.done = True
                return []
            if now < self.next_t or not all(f in self.last for f in self.id_state):
                return []
            if c == "race_state":
                if not self.state_done:
                    return []
                self.state_done = False
            self.next_t += 1.0 / a.rate
            self.sent_msgs += 1
            fr = self.forged_state(same=c == "race_state")
        else:
            raise SystemExit(f"slcan_bus: unknown attack '{c}'")
        self.sent_frames += len(fr)
        return [frame_line(fid, d) for fid, d in fr]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ports_file")
    ap.add_argument("stats_json")
    ap.add_argument("--ports", type=int, default=3)
    ap.add_argument("--attack", default="none")
    ap.add_argument("--after", type=float, default=1.0)
    ap.add_argument("--for", dest="for_s", type=float, default=1.2)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--count", type=int, default=None)
    ap.add_argument("--dbc", default=os.path.join(TOP, "msgs", "robot.dbc"))
    ap.add_argument("--fd-dbc", default=os.path.join(TOP, "msgs", "robot_fd.dbc"))
    ap.add_argument("--auth", action="store_true", help="the peers run with #auth=: attack CMD_A2/STATE_A2")
    ap.add_argument("--tag", choices=("random",), default="random")
    ap.add_argument("--key", help="seal the forged frames' tags under this key file's key")
    a = ap.parse_args(argv)
    if a.count is None:
        a.count = 300 if a.attack == "replay" else 100
    db = cantools.database.load_file(a.dbc)
    for m in cantools.database.load_file(a.fd_dbc).messages:
        db.messages.append(m)
    att = Attacker(a, db)
    listeners = []
    for _ in range(a.ports):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", 0))
        s.listen(4)
        listeners.append(s)
    port_of = {s: s.getsockname()[1] for s in listeners}
    with open(a.ports_file + ".tmp", "w") as f:
        f.write(" ".join(str(port_of[s]) for s in listeners) + "\n")
    os.replace(a.ports_file + ".tmp", a.ports_file)
    peers = {}  # conn -> {"port", "buf", "rx", "tx", "dropped"}
    stats = []
    ever = 0
    t_last = time.monotonic()
    while True:
        now = time.monotonic()
        for line in att.due(now):
            for c in list(peers):
                try:
                    c.sendall(line)
                    peers[c]["tx"] += 1
                except OSError:
                    pass
        if ever >= 2 and not peers:
            break
        if now - t_last > 60:
            print("slcan_bus: FAIL: no frame for 60 s")
            return 1
        r, _, _ = select.select(listeners + list(peers), [], [], 0.0002 if not att.done else 0.05)
        now = time.monotonic()
        for s in r:
            if s in port_of:
                c, _ = s.accept()
                c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                peers[c] = {"port": port_of[s], "buf": b"", "rx": 0, "tx": 0, "dropped": 0}
                ever += 1
                continue
            try:
                data = s.recv(65536)
            except OSError:
                data = b""
            p = peers[s]
            if not data:
                stats.append({k: p[k] for k in ("port", "rx", "tx", "dropped")})
                del peers[s]
                s.close()
                continue
            t_last = now
            p["buf"] += data
            *lines, p["buf"] = p["buf"].replace(b"\n", b"").split(b"\r")
            for ln in lines:
                fr = parse_line(ln)
                if fr is None:
                    p["dropped"] += 1
                    continue
                p["rx"] += 1
                for c in list(peers):
                    if c is not s:
                        try:
                            c.sendall(ln + b"\r")
                            peers[c]["tx"] += 1
                        except OSError:
                            pass
                att.heard(fr[0], fr[1], now)
    with open(a.stats_json, "w") as f:
        json.dump({"peers": stats, "attack": a.attack, "sent_frames": att.sent_frames,
                   "sent_msgs": att.sent_msgs, "first_cmd_seq": att.first_cmd_seq}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
