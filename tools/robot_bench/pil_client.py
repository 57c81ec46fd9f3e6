"""An independent SLCAN client of the controller: the plant's side of the wire, written only from
msgs/robot.dbc (cantools; for 1, 3, 4 joints msgs/robot_fd.dbc's CAN FD frames, sent and read as
python-can's FD lines), the Python E2E reference (tools/robot_bench/can_e2e_ref.py) and python-can's
`slcan` interface, so a controller that it can drive speaks the standard wire, not a private
dialect. Used against the Linux controller (`controller --link slcan://tcp:HOST:PORT?listen=1`)
and against the bare-metal image under QEMU (`-serial tcp:HOST:PORT,server`): both listen, this
client connects with channel socket://HOST:PORT.

    robot-bench pil-client --channel socket://127.0.0.1:PORT \\
        --states to_controller.slcan [--expect to_plant.slcan] [--e2e 1|2] [--joints N]
        [--timeout S]

Replay: the plant's states of a reference run (an SLCAN byte capture, e.g. the --record output of
tests/integration/slcan_relay.py) are decoded with cantools, re-encoded with cantools and this
module's own E2E counters and CRCs, and sent in lockstep: the start-up state (cmd_seq 0xFFFF)
first, then for every command received the reference state that answered the same seq. Every
command frame is checked with the E2E reference (CRC and counter step of 1 per frame id). With
--expect, the commands received must equal those of the capture (every signal but the CRC and the
8-bit send stamp, which depend on time), in order. Exit 0 when all matched and no frame failed
E2E, 1 otherwise (one line says why), 2 for bad usage.
"""
import os
import socket
import time

import can
import cantools

from robot_bench.can_e2e_ref import COUNTER_MOD, CRC
from robot_bench import options

NAME = "pil-client"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

DBC = os.path.join(TOP, "msgs", "robot.dbc")
FD_DBC = os.path.join(TOP, "msgs", "robot_fd.dbc")
STATE_FRAMES = ("JOINT0_ENC", "JOINT1_ENC", "JOINT0_AUX", "JOINT1_AUX")  # the order sent
CMD_FRAMES = ("JOINT0_CMD", "JOINT1_CMD")
NO_SEQ16 = 0xFFFF  # cmd_seq of the state sent before any command
# differ between two runs of the same commands (classic: T_SEND_US_PART, CAN FD: T_SEND_US)
TIME_SIGNALS = ("CRC", "T_SEND_US_PART", "T_SEND_US")


def parse_slcan(data):
    """(id, data bytes) of every standard data frame line of a byte capture: classic
    "tIIILDD..\\r" and CAN FD "bIIIL.."/"dIIIL.." (L the FD DLC digit); other lines (adapter
    commands, answers) are skipped."""
    out = []
    for line in data.replace(b"\n", b"").split(b"\r"):
        if len(line) >= 5 and line[:1] in (b"t", b"b", b"d"):
            dlc = int(line[4:5], 16)
            n = can.util.dlc2len(dlc) if line[:1] != b"t" else dlc
            out.append((int(line[1:4], 16), bytes.fromhex(line[5:5 + 2 * n].decode())))
    return out


class Wire:
    """cantools encoding/decoding of the DBC frames with E2E protection (one counter per id)."""

    def __init__(self, profile=2, joints=2):
        """joints 2: robot.dbc's classic frames; 1, 3, 4: robot_fd.dbc's CMD_N<n> / STATE_N<n>."""
        self.fd = joints != 2
        self.db = cantools.database.load_file(FD_DBC if self.fd else DBC)
        self.state_frames = (f"STATE_N{joints}",) if self.fd else STATE_FRAMES
        self.cmd_frames = (f"CMD_N{joints}",) if self.fd else CMD_FRAMES
        self.profile = profile
        self.tx_counter = {}
        self.rx_counter = {}
        self.e2e_errors = 0

    def msg(self, name):
        return self.db.get_message_by_name(name)

    def decode_raw(self, frame_id, data):
        """Signal name -> raw integer of one frame."""
        return self.db.get_message_by_frame_id(frame_id).decode(data, decode_choices=False,
                                                                 scaling=False)

    def encode(self, name, raw):
        """One frame (id, bytes) from raw signal values, with the next E2E counter and the CRC."""
        m = self.msg(name)
        c = self.tx_counter.get(m.frame_id, 0)
        self.tx_counter[m.frame_id] = (c + 1) % COUNTER_MOD[self.profile]
        vals = dict(raw, CRC=0, COUNTER=c)
        data = bytearray(m.encode(vals, scaling=False, strict=True))
        data[0] = CRC[self.profile](m.frame_id, bytes(data))
        return m.frame_id, bytes(data)

    def check(self, frame_id, data):
        """E2E check of a received frame: right CRC and its counter one after the previous one of
        its id (the first frame of an id sets the reference). False counts an E2E error."""
        ok = (len(data) == self.db.get_message_by_frame_id(frame_id).length and
              CRC[self.profile](frame_id, data) == data[0])
        c = data[1] & 0xF if data else -1
        prev = self.rx_counter.get(frame_id)
        if ok and prev is not None and c != (prev + 1) % COUNTER_MOD[self.profile]:
            ok = False
        self.rx_counter[frame_id] = c
        if not ok:
            self.e2e_errors += 1
        return ok


def reference_states(wire, capture):
    """cmd_seq (16 bits) -> the 4 frames' raw signals of the first state answering it, from the
    plant's side of a capture (frames in the order of STATE_FRAMES)."""
    ids = [wire.msg(n).frame_id for n in wire.state_frames]
    frames = [(i, d) for i, d in parse_slcan(capture) if i in ids]
    states = {}
    for k in range(0, len(frames) - len(ids) + 1, len(ids)):
        group = frames[k:k + len(ids)]
        if [i for i, _ in group] != ids:
            raise ValueError(f"state frames out of order at frame {k} of the capture")
        raw = [wire.decode_raw(i, d) for i, d in group]
        states.setdefault(raw[0]["CMD_SEQ"], raw)
    return states


def reference_commands(wire, capture):
    """The commands of the controller's side of a capture: per command the raw signals of its 2
    frames without TIME_SIGNALS."""
    ids = [wire.msg(n).frame_id for n in wire.cmd_frames]
    frames = [(i, d) for i, d in parse_slcan(capture) if i in ids]
    out = []
    for k in range(0, len(frames) - len(ids) + 1, len(ids)):
        cmd = strip_time([wire.decode_raw(i, d) for i, d in frames[k:k + len(ids)]])
        if not out or out[-1][0]["SEQ"] != cmd[0]["SEQ"]:  # a lockstep re-send counts once
            out.append(cmd)
    return out


def strip_time(raw_frames):
    return [{k: v for k, v in r.items() if k not in TIME_SIGNALS} for r in raw_frames]


def open_bus(channel, timeout_s):
    """python-can's slcan bus on channel, retried until timeout_s (the peer may not listen yet).
    On a socket:// channel Nagle's algorithm is switched off: python-can writes each frame line
    on its own, and without TCP_NODELAY every line after the first of a state waits for the
    peer's delayed ACK (about 40 ms on Linux), which makes a lockstep period 40 ms long."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            bus = can.Bus(interface="slcan", channel=channel, bitrate=1000000, sleep_after_open=0)
            break
        except (can.CanInitializationError, OSError):
            if time.monotonic() >= deadline:
                raise
            time.sleep(0.05)
    sock = getattr(bus.serialPortOrig, "_socket", None)  # pyserial's socket:// transport
    if sock is not None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return bus


class Client:
    """The plant's side over one slcan bus."""

    def __init__(self, bus, wire):
        self.bus, self.wire = bus, wire
        self.cmd_ids = [wire.msg(n).frame_id for n in wire.cmd_frames]

    def send_state(self, raw_frames):
        for name, raw in zip(self.wire.state_frames, raw_frames):
            fid, data = self.wire.encode(name, {k: v for k, v in raw.items()
                                                if k not in ("CRC", "COUNTER")})
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False,
                                      is_fd=self.wire.fd, bitrate_switch=self.wire.fd))

    def recv_cmd(self, timeout_s):
        """The next command (raw signals of both frames), or None after timeout_s or when the
        peer closed. Frames that fail E2E are counted (wire.e2e_errors) and dropped."""
        deadline = time.monotonic() + timeout_s
        parts = {}
        while time.monotonic() < deadline:
            try:
                m = self.bus.recv(timeout=min(0.05, max(0.0, deadline - time.monotonic())))
            except can.CanOperationError:
                return None
            if m is None or m.is_extended_id or m.arbitration_id not in self.cmd_ids:
                continue
            data = bytes(m.data)
            if not self.wire.check(m.arbitration_id, data):
                continue
            raw = self.wire.decode_raw(m.arbitration_id, data)
            if parts and next(iter(parts.values()))["SEQ"] != raw["SEQ"]:
                parts = {}  # a partial command superseded by a newer one
            parts[self.cmd_ids.index(m.arbitration_id)] = raw
            if len(parts) == len(self.cmd_ids):
                return [parts[i] for i in range(len(self.cmd_ids))]
        return None


def replay(client, states, n_max, timeout_s):
    """Lockstep: the start-up state, then the reference answer of every command received, until
    n_max commands or a timeout/hang-up. Returns the commands (raw signals of both frames)."""
    if NO_SEQ16 not in states:
        raise ValueError("the capture has no start-up state (cmd_seq 0xFFFF)")
    client.send_state(states[NO_SEQ16])
    got = []
    while len(got) < n_max:
        cmd = client.recv_cmd(timeout_s)
        if cmd is None:
            break
        seq16 = cmd[0]["SEQ"] & 0xFFFF  # the states' CMD_SEQ: 16 bits (the FD SEQ has 32)
        if got and got[-1][0]["SEQ"] == cmd[0]["SEQ"]:
            client.send_state(states[seq16])  # a re-send: our answer was late
            continue
        got.append(cmd)
        answer = states.get(seq16)
        if answer is None:
            break  # the reference run never answered this seq: its last command
        client.send_state(answer)
    return got


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--channel", required=True, help="python-can slcan channel, socket://HOST:PORT")
    ap.add_argument("--states", required=True, help="SLCAN capture of the plant's side")
    ap.add_argument("--expect", help="SLCAN capture of the controller's side to compare with")
    ap.add_argument("--e2e", type=int, choices=(1, 2), default=2)
    ap.add_argument("--joints", type=int, choices=(1, 2, 3, 4), default=2,
                    help="the run's joint count: 2 the classic frames, else the CAN FD ones")
    ap.add_argument("--timeout", type=float, default=5.0, help="s, connect and per command")
    a = ap.parse_args(argv)
    wire = Wire(a.e2e, a.joints)
    with open(a.states, "rb") as f:
        states = reference_states(wire, f.read())
    expect = None
    if a.expect:
        with open(a.expect, "rb") as f:
            expect = reference_commands(wire, f.read())
    try:
        bus = open_bus(a.channel, a.timeout)
    except (can.CanInitializationError, OSError) as e:
        print(f"pil_client: cannot open {a.channel}: {e}")
        return 1
    try:
        got = replay(Client(bus, wire), states, len(expect) if expect else 10 ** 9, a.timeout)
    finally:
        bus.shutdown()
    print(f"pil_client: {len(got)} commands, {wire.e2e_errors} command frames failed E2E")
    if wire.e2e_errors:
        print("pil_client: FAIL: command frames failed the E2E check")
        return 1
    if expect is not None:
        got = [strip_time(c) for c in got]
        for k, (x, y) in enumerate(zip(got, expect)):
            if x != y:
                print(f"pil_client: FAIL: command {k} differs: {x} vs {y}")
                return 1
        if len(got) != len(expect):
            print(f"pil_client: FAIL: {len(got)} commands, the reference has {len(expect)}")
            return 1
        print(f"pil_client: all {len(got)} commands equal the reference")
    return 0

