"""A replaying SLCAN peer for the bare-metal image (firmware/port/mps2_an386): the adapter's host
side over QEMU's `-serial tcp:...,server`, standard library only.

    robot-bench pil-peer --port P --script FILE [--periods N] [--stop-after K] [--garbage]
                      [--summary OUT.json]

Opens the "adapter" as python-can's slcan interface does (C, S8, V, O; checks the answers), then
plays FILE (tools/pil/pil_replay.c: per period the 4 state frames as SLCAN lines, or for 1, 3, 4
joints the one CAN FD state frame as a 'b' line): state 0 at once, state k + 1 after both command
frames of command k (CMD ids 0x021, 0x041), or the one FD command frame (0xC1, 0xC3, 0xC4), with
SEQ = k mod 2^16 have arrived; a repeated command (the image's lockstep re-send) is counted, not
answered.
--stop-after K: after answering command K - 1, stop answering (the watchdog test); keep reading
until the image closes the connection. --garbage: before every 50th state (k = 25, 75, ...), bad
input the image must count and drop (GARBAGE_LINES: one line of each malformed class), once a
burst of 10,000 random bytes, and one state frame with a changed data nibble (parses, fails E2E);
before every 50th state k = 50, 100, ... a real close: "C" (the adapter's close: the 4 state
frames after it are dropped, as by an adapter with its channel closed), the state, "O", the state
again. The summary's "expect" gives what the image must count for all of this, derived from the
bytes sent by the rules of msgs/slcan.h (expect_burst), not from a run.
Exit status: 0 the script was played (or --stop-after reached), 1 a wrong adapter answer or the
connection closed early, 2 usage.
"""
import json
import random
import socket
import sys
import time
from robot_bench import options
from robot_bench.errors import die

NAME = "pil-peer"  # the subcommand (robot_bench/cli.py)
LABEL = "pil_peer"  # its error lines' prefix

CMD_IDS = (0x021, 0x041)
FD_CMD_IDS = (0x0C1, 0x0C3, 0x0C4)  # msgs/robot_fd.dbc: CMD_N1, CMD_N3, CMD_N4


class Peer:
    def __init__(self, port, timeout_s):
        t_end = time.monotonic() + timeout_s
        while True:
            try:
                self.s = socket.create_connection(("127.0.0.1", port), timeout=1.0)
                break
            except OSError:
                if time.monotonic() > t_end:
                    raise
                time.sleep(0.05)
        self.s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.s.settimeout(timeout_s)
        self.buf = b""

    def send(self, data):
        self.s.sendall(data)

    def line(self):
        """One answer: up to and including '\\r' or '\\a'; None at EOF."""
        while True:
            for i, b in enumerate(self.buf):
                if b in (0x0D, 0x07):
                    ln, self.buf = self.buf[:i + 1], self.buf[i + 1:]
                    return ln
            d = self.s.recv(65536)
            if not d:
                return None
            self.buf += d


def read_script(path):
    periods = []
    with open(path) as f:
        for ln in f:
            ln = ln.strip()
            if ln.startswith("P "):
                periods.append({"ref": ln.split()[2:], "frames": []})
            elif ln.startswith(("t", "b")):
                periods[-1]["frames"].append(ln)
    return periods


# One malformed line of each class, and the counter of msgs/slcan.h each one raises (the first
# defect in the header's order decides).
GARBAGE_LINES = (
    (b"t" + b"1" * 150, "slcan_too_long"),                 # 151 characters > SLCAN_LINE_MAX
    (b"t0298ZZ00FFFF00000000", "slcan_bad_hex"),           # right length, data "ZZ"
    (b"t02180011", "slcan_bad_len"),                       # dlc 8, 2 data bytes
    (b"Y123", "slcan_unknown"),                            # no such command
    (bytes([0x74, 0xC3, 0xA9, 0x80, 0xFF]), "slcan_bad_char"),  # bytes above 0x7F
    (b"T0000029880011223344556677", "slcan_ext_or_rtr"),   # an extended frame (not delivered)
    (b"r0210", "slcan_ext_or_rtr"),                        # a remote frame (not delivered)
)
SLCAN_LINE_MAX = 140  # msgs/slcan.h


def burst(rng, n):
    """n random bytes ending in '\\r' in which no line can form a command or a frame by chance: a
    line of 1 to SLCAN_LINE_MAX stored characters gets one random byte above 0x7E (SLCAN lines
    carry no checksum: line noise that spells "C\\r" closes any adapter's channel; the close case
    tests that on purpose)."""
    b = bytearray(rng.randrange(256) for _ in range(n - 1))
    start = 0
    for end in [i for i, x in enumerate(b) if x == 0x0D] + [len(b)]:
        if 1 <= line_parts(b[start:end])[1] <= SLCAN_LINE_MAX:
            pos = [i for i in range(start, end) if b[i] not in (0x0A, 0x07)]
            b[rng.choice(pos)] = rng.randrange(0x80, 0x100)
        start = end + 1
    return bytes(b) + b"\r"


def line_parts(seg):
    """(naks, stored characters) of one line without its '\\r', by msgs/slcan.h: '\\n' is ignored
    anywhere, each '\\a' at the start of a line is a nak, not a character."""
    s = seg.replace(b"\n", b"")
    body = s.lstrip(b"\a")
    return len(s) - len(body), len(body)


def expect_burst(data, exp):
    """Adds to exp what msgs/slcan.h says the lines of a burst() count: empty -> acks, longer
    than SLCAN_LINE_MAX -> too_long, else (a byte above 0x7E by construction) -> bad_char; the
    leading '\\a's -> naks."""
    for seg in data.split(b"\r")[:-1]:
        naks, n = line_parts(seg)
        exp["slcan_naks"] += naks
        exp["slcan_acks" if n == 0 else "slcan_too_long" if n > SLCAN_LINE_MAX else
            "slcan_bad_char"] += 1


def expect_new():
    return {k: 0 for k in ("slcan_lines", "slcan_frames", "slcan_too_long", "slcan_bad_hex",
                           "slcan_bad_len", "slcan_unknown", "slcan_bad_char", "slcan_ext_or_rtr",
                           "slcan_cmds", "slcan_acks", "slcan_naks", "e2e_rejected",
                           "closed_drops")}


def garbage(rng, with_burst, exp):
    out = b""
    for line, counter in GARBAGE_LINES:
        out += line + b"\r"
        exp[counter] += 1
    if with_burst:
        b = burst(rng, 10000)
        expect_burst(b, exp)
        out += b
    return out


def parse_args(argv):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--script", required=True)
    ap.add_argument("--periods", type=int, default=0)
    ap.add_argument("--stop-after", type=int, default=0)
    ap.add_argument("--garbage", action="store_true")
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--summary")
    return ap.parse_args(argv)


def open_adapter(p, exp):
    """The SLCAN set-up a host sends first (close, 1 Mbit/s, version, open), each answer checked."""
    for cmd, want in ((b"C\r", b"\r"), (b"S8\r", b"\r"), (b"V\r", b"V1013\r"), (b"O\r", b"\r")):
        p.send(cmd)
        exp["slcan_lines"] += 1
        exp["slcan_cmds"] += 1
        got = p.line()
        if got != want:
            die(f"adapter answered {got!r} to {cmd!r}, expected {want!r}", 1)


def send_state(p, a, script, k, rng, summ):
    """State K's frames; with --garbage, before every 50th state a malformed line and a frame with
    a wrong CRC (k = 25 mod 50) or the adapter closed around the frames (k = 0 mod 50)."""
    exp = summ["expect"]
    frames = b"".join(f.encode() + b"\r" for f in script[k]["frames"])
    data = b""
    if a.garbage and k % 50 == 25:
        data += garbage(rng, k == 25, exp)
        bad = bytearray(script[k]["frames"][0].encode())
        bad[-1] = ord("0") if bad[-1] != ord("0") else ord("1")  # last data nibble
        data += bytes(bad) + b"\r"
        summ["corrupted_frames"] += 1
        exp["e2e_rejected"] += 1
        exp["slcan_frames"] += 1
    elif a.garbage and k % 50 == 0 and k > 0:
        data += b"C\r" + frames + b"O\r"  # closed: these 4 frames are dropped
        exp["slcan_cmds"] += 2
        exp["closed_drops"] += len(script[k]["frames"])
        exp["slcan_frames"] += len(script[k]["frames"])
    data += frames
    for f in script[k]["frames"]:
        key = "slcan_fd_frames" if f.startswith("b") else "slcan_frames"
        exp[key] = exp.get(key, 0) + 1
    summ["garbage_bytes"] += len(data) - len(frames)
    exp["slcan_lines"] += data.count(b"\r")
    p.send(data)


def count_resends(p, summ):
    """--stop-after: silent; counts the image's re-sends until it ends the connection."""
    while True:
        ln = p.line()
        if ln is None:
            summ["eof"] = True
            return
        if ln.startswith((b"t021", b"b0C")):
            summ["resends"] += 1


def serve(p, a, script, n, rng, summ):
    """Answers each period's two command frames (the current seq) with the next state."""
    send_state(p, a, script, 0, rng, summ)
    k = 0
    seen = set()
    while k < n - 1:
        ln = p.line()
        if ln is None:
            summ["eof"] = True
            break
        if not ln.startswith((b"t", b"b")) or len(ln) < 14:
            continue
        fid = int(ln[1:4], 16)
        if fid not in CMD_IDS + FD_CMD_IDS:
            continue
        # SEQ: data bytes 2, 3 (LE), the low bits of the seq on both frame formats
        seq16 = int(ln[11:13], 16) << 8 | int(ln[9:11], 16)
        if seq16 != k & 0xFFFF:
            if (seq16 - k) & 0xFFFF > 0x8000:
                summ["resends"] += fid in (CMD_IDS[0],) + FD_CMD_IDS
            continue
        seen.add(fid)
        if len(seen) < (1 if fid in FD_CMD_IDS else 2):
            continue
        seen = set()
        summ["answered"] += 1
        if a.stop_after and k + 1 >= a.stop_after:
            count_resends(p, summ)
            break
        k += 1
        send_state(p, a, script, k, rng, summ)


def main(argv=None):
    a = parse_args(argv)
    script = read_script(a.script)
    n = min(a.periods, len(script)) if a.periods > 0 else len(script)
    rng = random.Random(1)
    summ = {"answered": 0, "resends": 0, "garbage_bytes": 0, "corrupted_frames": 0, "eof": False}
    summ["expect"] = expect_new()
    try:
        p = Peer(a.port, a.timeout)
        open_adapter(p, summ["expect"])
        serve(p, a, script, n, rng, summ)
    except (OSError, socket.timeout) as e:
        summ["error"] = str(e)
    if a.summary:
        with open(a.summary, "w") as f:
            json.dump(summ, f)
    if "error" in summ:
        print(f"pil_peer: {summ['error']} after {summ['answered']} periods", file=sys.stderr)
        return 1
    return 0
