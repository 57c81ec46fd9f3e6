"""host_sim serve as two CiA 402 drives (canopen+slcan://, msgs/canopen/co_drive.h) against python
`canopen` 2.4.1 as the master, code the bench did not write: its BaseNode402 with the shipped EDS,
its SDO client and PDO maps, over python-can's `slcan` interface on socket://127.0.0.1:PORT (host_sim
listens: ?listen=1), or with CANOPEN_SOCKETCAN=IF over python-can's socketcan interface on IF
(tests/integration/test_canopen_py_vm.sh, in the CAN test VM). The simulator runs in lockstep
(one plant period per SYNC cycle), so every period count below is EXACT whatever the machine's load; waits for an answer are generous (5 s)
and fail only when the answer never comes. Wall-clock bounds appear once (the heartbeat), as a
lower bound that no delay can break and an upper bound 5 s wide.

Tests and their bounds:
  - the EDS is bin/co_eds's output (the drive's table) byte for byte, and python canopen imports it
    with no warning and no log record at WARNING or above; 48 objects; both DBCs are the
    generator's output, and its --decode fails a log with a frame of the wrong length or an id
    the DBC lacks;
  - start-up as a master does it (reset communication, boot-up of both, identity and 0x6502 checks,
    configuration, PDO remap by SDO in pre-operational, NMT start, BaseNode402 to operation enabled
    in CST): every object of the EDS read by SDO equals its EDS default (live values: their state),
    every writable one written back is accepted (a mapping entry of a valid PDO: 0x08000022, as
    the profile says), a write-only read is 0x06010001, the 25-byte name and a 17-byte label move
    in segments; a remapped TPDO3 arrives with its 3 bytes; the time to operation enabled is
    printed (measured, not bounded);
  - torque and feedback: +200 / -200 thousandths of 100 N m on joints 0 / 1 (no gravity:
    arm2.g_m_s2 = 0) for 300 SYNCs: torque actual is the target in every TPDO, the plant's own input
    u is +-20 N m in exactly those cycles, joint 0's position never falls and joint 1's never rises
    (from rest under a constant torque and viscous friction the sign of each velocity cannot
    change), strictly and with the velocity 0x606C of that sign from the 200th cycle on (by then
    more than 1 increment per period: 147 and -260 increments after 200 cycles here), and a
    candump -L log of every frame decodes whole with the
    generated DBC (every frame, every TPDO value equal to what the master saw), and its cyclic
    frames are 7 per cycle, 585 bits nominal and 705 worst case (docs/canopen.md's bus load,
    exact: the frame lengths are fixed) with the exact stuffing in between;
  - RPDO deadline: 0x1400 sub 5 = 20 ms at 1 ms cycles: 19 cycles on the held target after the last
    RPDO, EMCY 0x8250 and the plant's input 0 at the 20th, NMT pre-operational (0x1029 = 0);
  - heartbeat loss: consumer 300 ms on the master's node 127, 0x1029 = 1 (stay operational): the
    EMCY 0x8130 comes no sooner than 300 ms after the master's last heartbeat (less 2 us: the
    drive's clock counts whole microseconds) and within 5.3 s,
    the output is off from the cycle the drive reports (reaction_cycle) and on before it, in the
    TPDOs and in the plant's input;
  - the state machine through the RPDOs: quick stop (quick stop active in its cycle's TPDO, then
    switch on disabled), a drive fault by SDO on node 2 (EMCY 0x2310, fault reaction active, fault,
    0x603F), fault reset and the enable sequence (EMCY "no error"), node 1 unaffected: the plant's
    input in each of those 9 cycles, and the transitions 11..15 counted once each;
  - a second master: its SYNC repeating our counter (0x1019 = 240) is no cycle, counted, the plant
    not stepped; its NMT stop is obeyed (no PDO after it, the plant's input off);
  - bad input: malformed SDOs (dlc 3, ccs 7, block download, toggle, timeout), unknown index and
    sub-index, wrong length, read-only, write-only, value range, mapping in operational, RPDOs of 3
    and 5 bytes (EMCY 0x8210, 0x8220), a SYNC with a byte (EMCY 0x8240, no cycle), NMT for nodes 3
    and 5 and of dlc 1 and 3: each gets the profile's answer, each is counted in sim-stats.json
    (the exact per-code abort counts), the plant's input stays the target in every cycle and the
    plant steps exactly once per accepted SYNC.
"""
import copy
import csv
import json
import logging
import os
import signal
import socket
import struct
import subprocess
import threading
import time
import warnings

import can
import cantools
import canopen
import pytest

from conftest import make_bins
from robot_bench import can_busload
from robot_bench import canopen_dbc
from robot_bench import pil_client

TOP = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
B = os.path.join(TOP, BUILD, "bin")
EDS = os.path.join(TOP, "msgs", "canopen", "robot_drive.eds")
DBC = os.path.join(TOP, "msgs", "canopen", "robot_drive.dbc")
DBC_MASTER = os.path.join(TOP, "msgs", "canopen", "robot_drive_master.dbc")
SCENARIO = "scenarios/p8_12.ini"  # the two-link arm, torque drive
WAIT_S = 5.0      # the longest wait for an answer that must come
MASTER = 0x7F     # the master's node id (its heartbeat 0x77F)
RATED_NM = 100.0  # 0x6076 default, 100000 mN m
# CANOPEN_SOCKETCAN=IF: the same tests over real SocketCAN (python-can's socketcan interface on IF,
# host_sim serve --link canopen+socketcan://IF) with the binaries already in BUILD/bin (no make):
# how tests/integration/test_canopen_py_vm.sh runs them in the CAN test VM.
SOCKETCAN = os.environ.get("CANOPEN_SOCKETCAN", "")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def bins():
    if not SOCKETCAN:
        make_bins("host_sim", "co_eds")


class Tap:
    """Frames of some ids as python-can's notifier thread delivers them, in order."""

    def __init__(self, net, ids):
        self.cond = threading.Condition()
        self.frames = []  # (id, data, time.monotonic())
        for i in ids:
            net.subscribe(i, self._on)

    def _on(self, can_id, data, ts):
        with self.cond:
            self.frames.append((can_id, bytes(data), time.monotonic()))
            self.cond.notify_all()

    def mark(self):
        with self.cond:
            return len(self.frames)

    def of(self, can_id, since=0):
        with self.cond:
            return [f for f in self.frames[since:] if f[0] == can_id]

    def wait(self, pred, timeout=WAIT_S):
        """pred()'s value once it is true, or None after timeout (pred runs under the lock)."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                r = pred()
                left = deadline - time.monotonic()
                if r or left <= 0:
                    return r or None
                self.cond.wait(left)


def abort_code(data):
    return struct.unpack_from("<I", data, 4)[0] if data[0] == 0x80 else 0


class LockedLog(can.Listener):
    """A candump -L writer for frames from several threads (the notifier's, the periodic
    senders', the test's): one line at a time."""

    def __init__(self, path):
        self.w = can.CanutilsLogWriter(path, channel="can0")
        self.lock = threading.Lock()

    def on_message_received(self, msg):
        with self.lock:
            self.w.on_message_received(msg)

    def stop(self):
        with self.lock:
            self.w.stop()


class Drives:
    """host_sim serve (lockstep) as nodes 1 and 2, python canopen as their master."""

    def __init__(self, out, log=None):
        port = free_port()
        self.out = out
        link = (f"canopen+socketcan://{SOCKETCAN}" if SOCKETCAN else
                f"canopen+slcan://tcp:127.0.0.1:{port}?listen=1&wait_s=20")
        self.sim = subprocess.Popen(
            [os.path.join(B, "host_sim"), "serve", "--scenario", SCENARIO, "--mode", "lockstep",
             "--duration", "3600", "--set", "arm2.g_m_s2=0", "--out", out, "--quiet", "--link",
             link], cwd=TOP, stderr=subprocess.PIPE, text=True)
        if SOCKETCAN:
            self.bus = can.Bus(interface="socketcan", channel=SOCKETCAN)
        else:
            self.bus = pil_client.open_bus(f"socket://127.0.0.1:{port}", 20.0)
        self.log = None
        if log is not None:  # every frame both ways, candump -L
            self.log = LockedLog(log)
            send = self.bus.send

            def logged_send(msg, timeout=None):
                sent = copy.copy(msg)
                sent.timestamp, sent.is_rx = time.time(), False
                self.log.on_message_received(sent)
                return send(msg, timeout)
            self.bus.send = logged_send
        self.net = canopen.Network(self.bus)
        if self.log is not None:
            self.net.listeners.append(self.log)
        self.net.connect()
        self.nodes = [canopen.BaseNode402(i, EDS) for i in (1, 2)]
        for n in self.nodes:
            self.net.add_node(n)
            n.TIMEOUT_SWITCH_STATE_SINGLE = n.TIMEOUT_SWITCH_STATE_FINAL = WAIT_S
            n.TIMEOUT_CHECK_TPDO = n.TIMEOUT_SWITCH_OP_MODE = WAIT_S
        ids = [0x81, 0x82, 0x181, 0x182, 0x281, 0x282, 0x381, 0x382, 0x581, 0x582, 0x701, 0x702]
        self.tap = Tap(self.net, ids)
        self.stats = None

    # ---------------------------------------------------------------- start-up
    def boot(self):
        """NMT reset communication until both drives answer with their boot-up: once over SLCAN
        (host_sim has accepted the connection), again every second over SocketCAN (the simulator
        may not have bound its socket yet when the first goes out), WAIT_S in all."""
        deadline = time.monotonic() + WAIT_S
        while True:
            m = self.tap.mark()
            self.net.nmt.send_command(0x82)  # reset communication, every node
            left = deadline - time.monotonic()
            got = self.tap.wait(lambda: all(any(d == b"\x00" for _, d, _ in self.tap.of(0x700 + i, m))
                                            for i in (1, 2)), min(left, 1.0) if SOCKETCAN else left)
            if got or time.monotonic() >= deadline:
                break
        assert got, "no boot-up from both drives"

    def enable(self, sdo_writes=()):
        """The start-up: the writes (index, sub, value) on both nodes, the mapping read back, NMT
        start, SYNC and RPDO1 every 10 ms while BaseNode402 walks to operation enabled, then the
        periodic traffic stopped: the lockstep steps of step() follow."""
        for n in self.nodes:
            for index, sub, value in ((0x6060, 0, 10), (0x1017, 0, 50)) + tuple(sdo_writes):
                (n.sdo[index][sub] if sub else n.sdo[index]).raw = value
            n.tpdo.read()
            n.rpdo.read()
        self.net.nmt.state = "OPERATIONAL"
        for n in self.nodes:
            n.setup_402_state_machine(read_pdos=False)
            n.rpdo[1]["Controlword"].raw = 0
            n.rpdo[1]["Target torque"].raw = 0
            n.rpdo[1].start(0.01)
        self.net.sync.start(0.01)
        for n in self.nodes:
            n.state = "OPERATION ENABLED"
        for n in self.nodes:
            assert n.op_mode == "CYCLIC SYNCHRONOUS TORQUE"
        self.net.sync.stop()
        for n in self.nodes:
            n.rpdo[1].stop()
        self.settle()

    def settle(self):
        """Waits until the TPDO counts have not changed for 0.3 s (the answers to SYNCs in
        flight; the heartbeats go on): the lockstep steps that follow count from there."""
        def tpdos():
            return sum(len(self.tap.of(i)) for i in (0x181, 0x182, 0x281, 0x282, 0x381, 0x382))
        last = -1
        while last != tpdos():
            last = tpdos()
            time.sleep(0.3)

    def cycles(self):
        """Cycles answered so far: node 1's TPDO1s (one per cycle while operational)."""
        return len(self.tap.of(0x181))

    # ---------------------------------------------------------------- lockstep cycles
    def step(self, torques=(0, 0), cw=0x0F, rpdo=True, expect="tpdo", sync=b""):
        """One cycle: RPDO1 of both nodes (unless rpdo is False), then SYNC; waits for both
        nodes' TPDO1 and TPDO2 (expect "tpdo") or EMCYs (expect "emcy"); returns per node
        (statusword, torque actual, position, velocity) or the EMCY data."""
        m = self.tap.mark()
        if rpdo:
            for n, t in zip(self.nodes, torques):
                n.rpdo[1]["Controlword"].raw = cw
                n.rpdo[1]["Target torque"].raw = t
                n.rpdo[1].transmit()
        self.net.send_message(0x80, sync)
        if expect == "emcy":
            got = self.tap.wait(lambda: all(self.tap.of(0x80 + i, m) for i in (1, 2)))
            assert got, "no EMCY from both drives"
            return [self.tap.of(0x80 + i, m)[0][1] for i in (1, 2)]
        got = self.tap.wait(lambda: all(self.tap.of(0x180 + i, m) and self.tap.of(0x280 + i, m)
                                        for i in (1, 2)))
        assert got, "no TPDO1 + TPDO2 from both drives for the SYNC"
        out = []
        for i in (1, 2):
            sw, ta, pos = struct.unpack("<HhI", self.tap.of(0x180 + i, m)[0][1])
            vel, = struct.unpack("<i", self.tap.of(0x280 + i, m)[0][1])
            out.append((sw, ta, pos - (1 << 32) if pos & 0x80000000 else pos, vel))
        return out

    def sdo_raw(self, node, data):
        """A raw request to node; its 8-byte answer."""
        m = self.tap.mark()
        self.net.send_message(0x600 + node, bytes(data))
        got = self.tap.wait(lambda: self.tap.of(0x580 + node, m))
        assert got, f"no SDO answer to {bytes(data).hex()}"
        return got[0][1]

    # ---------------------------------------------------------------- the end
    def stop(self):
        """Closes the bus, stops the simulator (SIGTERM), returns its sim-stats.json."""
        self.net.disconnect()
        if self.log is not None:
            self.log.stop()
        self.sim.send_signal(signal.SIGTERM)
        assert self.sim.wait(30) == 0, self.sim.stderr.read()
        with open(os.path.join(self.out, "sim-stats.json")) as f:
            self.stats = json.load(f)
        return self.stats

    def plant_u(self):
        """The plant's input per cycle: rows[c] = (u1, u2) held over cycle c (row 0: before any)."""
        with open(os.path.join(self.out, "plant.csv")) as f:
            return [(float(r["u1"]), float(r["u2"])) for r in csv.DictReader(f)]


@pytest.fixture
def drives(bins, tmp_path):
    made = []

    def make(**kw):
        d = Drives(str(tmp_path / f"sim{len(made)}"), **kw)
        made.append(d)
        return d
    yield make
    for d in made:
        if d.stats is None:
            try:
                d.net.disconnect()
            except Exception:
                pass
            d.sim.kill()
            d.sim.wait()


def test_eds_is_the_tables_and_loads_without_warnings(bins, caplog):
    r = subprocess.run([os.path.join(B, "co_eds")], capture_output=True, text=True, check=True)
    with open(EDS) as f:
        assert r.stdout == f.read(), "msgs/canopen/robot_drive.eds is not co_eds's output: make canopen-eds"
    caplog.set_level(logging.DEBUG)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        od = canopen.import_od(EDS, 1)
    assert [str(x.message) for x in w] == []
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []
    assert len(od) == 48  # 47 + 0x60E4, the additional position (the joint encoder)
    assert od[0x1400][1].default == 0x201 and od[0x1800][1].default == 0x40000181


def test_dbc_is_generated_from_the_eds(tmp_path):
    """Both shipped DBCs are the generator's output (the EDS's default mapping, and the bench
    master's layout, which differs in TPDO2), and a log with a frame the DBC lacks fails --decode."""
    for layout, shipped in (("eds", DBC), ("master", DBC_MASTER)):
        out = str(tmp_path / f"{layout}.dbc")
        assert canopen_dbc.main(["--out", out, "--layout", layout]) == 0
        with open(out) as f, open(shipped) as g:
            assert f.read() == g.read(), f"{shipped} is stale: robot-bench canopen-dbc --layout {layout}"
    log = tmp_path / "x.log"
    log.write_text("(1.0) can0 080#\n(1.1) can0 282#1100000022000000\n(1.2) can0 77F#05\n")
    assert canopen_dbc.main(["--decode", str(log), "--dbc", DBC_MASTER]) == 0
    assert canopen_dbc.main(["--decode", str(log), "--dbc", DBC]) == 1  # TPDO2 is 4 bytes there
    log.write_text("(1.0) can0 7FE#05\n")
    assert canopen_dbc.main(["--decode", str(log), "--dbc", DBC_MASTER]) == 1  # not in the DBC


def read_every_object(n):
    """Every entry of the EDS read by SDO against its default; the count read."""
    live = {0x6064, 0x606C}  # the plant's encoder: any value
    count = 0
    for obj in n.object_dictionary.values():
        entries = [obj] if isinstance(obj, canopen.objectdictionary.ODVariable) else list(obj.values())
        for e in entries:
            sdo = n.sdo[e.index] if entries == [obj] else n.sdo[e.index][e.subindex]
            if e.access_type == "wo":
                with pytest.raises(canopen.SdoAbortedError) as exc:
                    sdo.raw  # noqa: B018
                assert exc.value.code == 0x06010001
                continue
            v = sdo.raw
            if e.index not in live:
                assert v == e.default, f"0x{e.index:04X} sub {e.subindex}: {v!r} != {e.default!r}"
            count += 1
    return count


def write_every_object(n):
    """Every writable entry written back with its value (the mapping of a valid PDO, and an entry
    while its count is not 0: refused as the profile says, 0x08000022); the count accepted."""
    count = 0
    for obj in n.object_dictionary.values():
        entries = [obj] if isinstance(obj, canopen.objectdictionary.ODVariable) else list(obj.values())
        for e in entries:
            if e.access_type != "rw":
                continue
            sdo = n.sdo[e.index] if entries == [obj] else n.sdo[e.index][e.subindex]
            v = sdo.raw
            base = e.index & 0xFE00
            if base in (0x1600, 0x1A00):
                com = 0x1400 if base == 0x1600 else 0x1800
                valid = not n.sdo[com + (e.index & 0x1FF)][1].raw & 0x80000000
                if valid or (e.subindex >= 1 and n.sdo[e.index][0].raw != 0):
                    with pytest.raises(canopen.SdoAbortedError) as exc:
                        sdo.raw = v
                    assert exc.value.code == 0x08000022
                    continue
            sdo.raw = v
            count += 1
    return count


def test_start_up_and_every_object_by_sdo(drives):
    d = drives()
    t0 = time.monotonic()
    d.boot()
    for n in d.nodes:
        assert n.sdo[0x1000].raw & 0xFFFF == 0x0192
        assert (n.sdo[0x1018][1].raw, n.sdo[0x1018][2].raw, n.sdo[0x1018][4].raw) == (0, 0x402, n.id)
        assert n.sdo[0x6502].raw & 0x200
    counts = [(read_every_object(n), write_every_object(n)) for n in d.nodes]
    print(f"canopen: per node {counts[0][0]} entries read, {counts[0][1]} written back")
    assert counts[0] == counts[1] and counts[0][0] > 140 and counts[0][1] > 60
    n = d.nodes[0]
    assert n.sdo[0x1008].raw == "robot-bench CiA 402 drive"  # 25 bytes: segmented upload
    n.sdo[0x2001].raw = "joint-0 drive, A1"               # 17 bytes: segmented download
    assert n.sdo[0x2001].raw == "joint-0 drive, A1"
    # a remap in pre-operational, the library's sequence: TPDO3 = error code + mode display
    for node in d.nodes:
        node.tpdo.read()
        node.tpdo[3].clear()
        node.tpdo[3].add_variable(0x603F)
        node.tpdo[3].add_variable(0x6061)
        node.tpdo[3].trans_type = 1
        node.tpdo[3].enabled = True
        node.tpdo[3].save()
    m = d.tap.mark()
    d.enable()
    t_enabled = time.monotonic() - t0
    got = d.tap.wait(lambda: d.tap.of(0x381, m) and d.tap.of(0x382, m))
    assert got and d.tap.of(0x381, m)[-1][1] == bytes([0, 0, 10])
    with pytest.raises(canopen.SdoAbortedError) as exc:  # operational: no remap
        d.nodes[1].tpdo[3].save()
    assert exc.value.code == 0x08000022
    print(f"canopen: start-up to operation enabled {t_enabled:.3f} s (reset, configuration by SDO, "
          f"every object read and written, remap, enable at SYNC 10 ms)")
    st = d.stop()["canopen"]
    for dr in st["drives"]:
        assert dr["state"] == "operation enabled" and dr["nmt"] == "operational"
        assert dr["sdo"]["aborts"]["0x06010001"] == 1 and dr["sdo"]["segmented"] >= 1


def test_torque_moves_the_joints_the_right_way_and_the_log_decodes(drives, tmp_path):
    log = str(tmp_path / "candump.log")
    d = drives(log=log)
    d.boot()
    d.enable()
    c0 = d.cycles()
    seen = []
    for k in range(300):
        r = d.step((200, -200))
        seen.append(r)
        assert r[0][1] == 200 and r[1][1] == -200 and r[0][0] & 0x6F == 0x27
        if k >= 1:
            assert r[0][2] >= seen[k - 1][0][2] and r[1][2] <= seen[k - 1][1][2]
        if k >= 200:
            assert r[0][2] > seen[k - 1][0][2] and r[1][2] < seen[k - 1][1][2]
            assert r[0][3] > 0 and r[1][3] < 0
    print("canopen: positions after 1, 100, 200, 300 cycles:",
          [(seen[k][0][2], seen[k][1][2]) for k in (0, 99, 199, 299)],
          "velocities at 300:", (seen[-1][0][3], seen[-1][1][3]))
    assert d.cycles() == c0 + 300
    st = d.stop()
    u = d.plant_u()
    assert len(u) == st["canopen"]["cycles"] + 1 == st["periods"] + 1
    assert all(u[c] == (0.2 * RATED_NM, -0.2 * RATED_NM) for c in range(c0 + 1, c0 + 301))
    assert u[c0] == (0.0, 0.0)
    # the candump log decodes whole with the generated DBC
    db = cantools.database.load_file(DBC)
    frames = [m for m in can.CanutilsLogReader(log)]
    assert len(frames) > 1200
    torques = []
    for m in frames:
        dec = db.decode_message(m.arbitration_id, bytes(m.data))
        if m.arbitration_id == 0x181:
            torques.append(dec["Torque_actual_value"])
    assert torques[-300:] == [200] * 300
    assert {db.get_message_by_frame_id(m.arbitration_id).name for m in frames} >= {
        "SYNC", "RPDO1_NODE1", "TPDO1_NODE2", "TPDO2_NODE1", "SDO_TX_NODE1", "HEARTBEAT_NODE2",
        "NMT"}
    # the bus load of the cyclic frames of the last 300 cycles (docs/canopen.md's table)
    cyclic = {"080", "201", "202", "181", "182", "281", "282"}
    with open(log) as f:
        lines = [" ".join(ln.split()[:3]) for ln in f if ln.split()[2].split("#")[0] in cyclic]
    res = can_busload.analyse(lines[-300 * 7:], periods=300)
    b = res["bits_per_period"]
    print(f"canopen: bus load per 1 ms period, 7 frames: {b['nominal']:.0f} bits nominal, "
          f"{b['exact']:.1f} exact, {b['worst']:.0f} worst case")
    assert res["frames_per_period"] == 7 and res["out_of_bounds"] == 0
    assert (b["nominal"], b["worst"]) == (585.0, 705.0)


def test_rpdo_timeout_stops_the_plant_at_its_deadline(drives):
    d = drives()
    d.boot()
    d.enable(sdo_writes=[(0x1400, 5, 20)])
    for _ in range(30):
        d.step((300, 300))
    last = d.cycles()  # the cycle of the last RPDO
    for k in range(1, 20):
        r = d.step(rpdo=False)
        assert r[0][1] == 300 and r[1][1] == 300, f"off already {k} cycles after the last RPDO"
    emcy = d.step(rpdo=False, expect="emcy")  # the 20th: 20 ms at 1 ms per cycle
    assert emcy == [bytes([0x50, 0x82, 0x11, 0]) + struct.pack("<I", 0x200 + i) for i in (1, 2)]
    d.settle()
    assert d.cycles() == last + 19  # pre-operational (0x1029 = 0): no TPDO from the 20th on
    d.net.send_message(0x80, b"")  # one more cycle, in pre-operational: off, no TPDO
    d.settle()
    st = d.stop()
    u = d.plant_u()
    for dr in st["canopen"]["drives"]:
        assert dr["reaction_cycle"] == last + 20 and dr["rpdo_timeouts"] == 1
        assert dr["nmt"] == "pre-operational" and dr["state"] == "fault"  # 0x6007 = 1
        assert dr["error_code"] == 0x8250
    assert all(u[c] == (30.0, 30.0) for c in range(last - 29, last + 20))
    assert u[last + 20] == (0.0, 0.0) and u[last + 21] == (0.0, 0.0)
    assert len(u) == last + 22


def test_heartbeat_loss_stops_the_plant_from_the_reacting_cycle(drives):
    d = drives()
    d.boot()
    d.enable(sdo_writes=[(0x1016, 1, (MASTER << 16) | 300), (0x1029, 1, 1)])
    t_last = None
    for k in range(50):
        if k % 5 == 0:
            t_last = time.monotonic()  # before the send: the drive cannot receive it earlier
            d.net.send_message(0x700 + MASTER, b"\x05")
        d.step((100, 100))
        time.sleep(0.01)
    m = d.tap.mark()
    first_off = None
    for k in range(1000):  # no heartbeat any more
        r = d.step((100, 100))
        if r[0][1] == 0:
            first_off = d.cycles()
            assert r[0][0] & 0x4F == 0x0F and r[1][0] & 0x4F == 0x0F  # fault reaction active
            break
        assert r[0][1] == 100 and r[1][1] == 100
        time.sleep(0.01)
    assert first_off is not None, "the output never went off"
    emcys = [d.tap.of(0x80 + i, m) for i in (1, 2)]
    assert all(len(e) == 1 and e[0][1] == bytes([0x30, 0x81, 0x11, 0, MASTER, 0, 0, 0]) for e in emcys)
    lag = emcys[0][0][2] - t_last
    print(f"canopen: heartbeat loss seen {lag:.3f} s after the master's last heartbeat (consumer 0.300 s)")
    assert 0.300 - 2e-6 <= lag <= 0.300 + WAIT_S  # 2 us: the drive's clock in whole us
    # the off TPDO came after the EMCY (the drive saw the loss, then answered that cycle)
    assert emcys[0][0][2] <= d.tap.of(0x181)[first_off - 1][2]
    st = d.stop()
    u = d.plant_u()
    for dr in st["canopen"]["drives"]:
        assert dr["reaction_cycle"] == first_off and dr["hb_timeouts"] == 1
        assert dr["nmt"] == "operational"  # 0x1029 = 1
    assert u[first_off - 1] == (10.0, 10.0) and u[first_off] == (0.0, 0.0)


def test_bad_input_is_answered_counted_and_never_moves_the_plant(drives):
    d = drives()
    d.boot()
    d.enable()
    c0 = d.cycles()
    T = (150, -150)
    d.step(T)
    sdo = [  # (request bytes, expected abort code): node 1
        (bytes([0x40, 0x00, 0x10]), 0x05040001),                           # dlc 3
        (bytes([0xE0, 0x00, 0x10, 0, 0, 0, 0, 0]), 0x05040001),            # ccs 7
        (bytes([0xC6, 0x01, 0x20, 0, 0, 0, 0, 0]), 0x05040001),            # block download
        (bytes([0x40, 0x00, 0x30, 0, 0, 0, 0, 0]), 0x06020000),            # no object 0x3000
        (bytes([0x40, 0x18, 0x10, 9, 0, 0, 0, 0]), 0x06090011),            # 0x1018 sub 9
        (bytes([0x23, 0x40, 0x60, 0, 0x0F, 0, 0, 0]), 0x06070010),         # 4 bytes to 0x6040
        (bytes([0x2B, 0x41, 0x60, 0, 0, 0, 0, 0]), 0x06010002),            # 0x6041 read only
        (bytes([0x40, 0x00, 0x20, 0, 0, 0, 0, 0]), 0x06010001),            # 0x2000 write only
        (bytes([0x2F, 0x60, 0x60, 0, 3, 0, 0, 0]), 0x06090030),            # mode 3
        (bytes([0x2F, 0x00, 0x16, 0, 0, 0, 0, 0]), 0x08000022),            # remap, operational
    ]
    for req, code in sdo:
        assert abort_code(d.sdo_raw(1, req)) == code, req.hex()
        d.step(T)
    assert d.sdo_raw(1, [0x40, 0x08, 0x10, 0, 0, 0, 0, 0])[0] == 0x41       # segmented upload
    assert abort_code(d.sdo_raw(1, [0x70, 0, 0, 0, 0, 0, 0, 0])) == 0x05030000  # toggle 1 first
    t = time.monotonic()
    m = d.tap.mark()
    d.net.send_message(0x601, bytes([0x40, 0x08, 0x10, 0, 0, 0, 0, 0]))     # then nothing
    got = d.tap.wait(lambda: [f for f in d.tap.of(0x581, m) if f[1][0] == 0x80], timeout=WAIT_S + 1)
    assert got and abort_code(got[0][1]) == 0x05040000
    assert got[0][2] - t >= 1.0 - 2e-6  # the server's 1 s timeout (t taken before the send)
    d.step(T)
    # PDOs of the wrong length: EMCY 0x8210 / 0x8220 from node 1, then "no error" after a good one
    for length, code in ((3, 0x8210), (5, 0x8220)):
        m = d.tap.mark()
        d.net.send_message(0x201, bytes([0x0F, 0, 0x10, 0, 0])[:length])
        got = d.tap.wait(lambda: d.tap.of(0x81, m))
        assert got and got[0][1] == struct.pack("<HBBI", code, 0x11, 0, (0x201 << 8) | length)
        d.step(T)
        assert d.tap.of(0x81, m)[-1][1] == bytes(8)  # the good RPDO of the step ended it
    # SYNC with a byte (0x1019 = 0): EMCY 0x8240 from both, no cycle
    emcy = d.step(rpdo=False, sync=b"\x01", expect="emcy")
    assert emcy == [struct.pack("<HBBI", 0x8240, 0x11, 0, 1)] * 2
    d.step(T)
    # NMT for other nodes and of the wrong length: ignored, the drives stay operational
    for frame in (b"\x02\x05", b"\x81\x03", b"\x02", b"\x02\x01\x00"):
        d.net.send_message(0x000, frame)
        r = d.step(T)
        assert r[0][1] == 150 and r[1][1] == -150
    cycles = d.cycles()
    st = d.stop()
    co = st["canopen"]
    assert co["cycles"] == cycles and co["syncs_not_cycles"] == 1
    n1, n2 = co["drives"]
    want = {"0x05040001": 3, "0x06020000": 1, "0x06090011": 1, "0x06070010": 1, "0x06010002": 1,
            "0x06010001": 1, "0x06090030": 1, "0x08000022": 1, "0x05030000": 1, "0x05040000": 1}
    assert {k: v for k, v in n1["sdo"]["aborts"].items() if v} == want
    assert n1["sdo"]["bad_dlc"] == 1
    assert sum(n2["sdo"]["aborts"].values()) == 0
    assert n1["rpdo_bad_len"] == 2 and n2["rpdo_bad_len"] == 0
    for n in (n1, n2):
        assert n["sync_bad_len"] == 1 and n["nmt_other_node"] == 2 and n["nmt_bad"] == 2
        assert n["state"] == "operation enabled" and n["nmt"] == "operational"
    u = d.plant_u()
    assert len(u) == cycles + 1  # one plant period per accepted SYNC, none for the bad one
    assert all(u[c] == (15.0, -15.0) for c in range(c0 + 1, cycles + 1))


def test_a_second_master_is_answered_counted_and_never_moves_the_plant(drives):
    """A second master on the bus, after our master set the SYNC counter (0x1019 = 240 by SDO in
    operational: allowed while 0x1006 = 0): its SYNC repeating our last counter (a replay, or a
    second producer echoing it) is no cycle, counted in sync_repeated, the plant not stepped
    (EXACT in lockstep: one plant period per accepted SYNC), our next SYNC with the next counter
    is a cycle as usual; its NMT stop to every node is obeyed, as the profile says: no PDO after
    it, and the next SYNC is a cycle with the plant's input off (counted in syncs_stopped). What the profile does not catch (a
    second master's RPDO with other targets, or its own counter sequence) is docs/canopen.md's
    "What protects this wire" table, not tested as protected."""
    d = drives()
    d.boot()
    d.enable()
    for n in d.nodes:
        n.sdo[0x1019].raw = 240
    c0 = d.cycles()
    T = (120, -120)
    for k in (1, 2):
        d.step(T, sync=bytes([k]))
    d.net.send_message(0x80, b"\x02")   # the second master: counter 2 again
    d.settle()
    assert d.cycles() == c0 + 2         # no TPDO answered it
    r = d.step(T, sync=b"\x03")
    assert r[0][1] == 120 and r[1][1] == -120
    cycles = d.cycles()
    m = d.tap.mark()
    d.net.send_message(0x000, b"\x02\x00")  # the second master: NMT stop, every node
    for n in d.nodes:
        n.rpdo[1].transmit()
    d.net.send_message(0x80, b"\x04")
    d.settle()
    assert not any(d.tap.of(i, m) for i in (0x181, 0x182, 0x281, 0x282))  # stopped: no PDO
    st = d.stop()
    co = st["canopen"]
    assert co["cycles"] == cycles + 1 and co["syncs_not_cycles"] == 1
    for n in co["drives"]:
        assert n["sync_repeated"] == 1 and n["syncs_stopped"] == 1 and n["nmt"] == "stopped"
    u = d.plant_u()
    assert len(u) == cycles + 2  # one plant period per accepted SYNC: none for the replay
    assert all(u[c] == (12.0, -12.0) for c in range(c0 + 1, cycles + 1))
    assert u[cycles + 1] == (0.0, 0.0)  # the SYNC after the stop: input off


def test_quick_stop_fault_and_fault_reset_through_the_pdos(drives):
    d = drives()
    d.boot()
    d.enable()
    T = (120, 120)
    assert all(r[1] == 120 for r in d.step(T))
    c0 = d.cycles()
    # quick stop (0x02, 0x605A = 2): quick stop active in that cycle's TPDO, output off, then
    # switch on disabled at the next cycle (12)
    r = d.step(T, cw=0x02)
    assert [x[0] & 0x6F for x in r] == [0x07, 0x07] and [x[1] for x in r] == [0, 0]
    r = d.step(T, cw=0x02)
    assert [x[0] & 0x4F for x in r] == [0x40, 0x40]
    for cw in (0x06, 0x0F):  # shutdown, switch on + enable operation: back on
        r = d.step(T, cw=cw)
    assert [x[1] for x in r] == [120, 120] and [x[0] & 0x6F for x in r] == [0x27, 0x27]
    # a drive fault on node 2 (0x2000 = 0x2310 by SDO): EMCY, fault reaction active, fault
    m = d.tap.mark()
    d.nodes[1].sdo[0x2000].raw = 0x2310
    got = d.tap.wait(lambda: d.tap.of(0x82, m))
    assert got and got[0][1] == struct.pack("<HBBI", 0x2310, 0x01, 0, 0)
    r = d.step(T)
    assert r[1][0] & 0x4F == 0x0F and r[1][1] == 0 and r[0][1] == 120  # node 1 unaffected
    r = d.step(T)
    assert r[1][0] & 0x4F == 0x08 and d.nodes[1].sdo[0x603F].raw == 0x2310
    # fault reset: the 0 -> 1 edge of bit 7, then the enable sequence; EMCY "no error"
    m = d.tap.mark()
    for cw in (0x80, 0x06, 0x0F):
        r = d.step(T, cw=cw)
    assert r[1][1] == 120 and r[1][0] & 0x6F == 0x27
    assert d.tap.of(0x82, m)[0][1] == bytes(8) and d.nodes[1].sdo[0x603F].raw == 0
    end = d.cycles()
    st = d.stop()
    n1, n2 = st["canopen"]["drives"]
    t2 = n2["transitions"]
    assert (t2[11], t2[12], t2[13], t2[14], t2[15]) == (1, 1, 1, 1, 1)
    assert n2["faults"] == 1 and n2["fault_resets"] == 1 and n1["faults"] == 0
    # the plant's input per cycle: quick stop, switch on disabled, ready (off); enabled; node 2
    # in fault reaction, fault, reset (node 1 on: 0x80 is no command for it); both ready (the
    # shutdown 0x06 reaches node 1 too); both enabled
    u = d.plant_u()
    on, off = 12.0, 0.0
    assert u[c0 + 1:end + 1] == [(off, off), (off, off), (off, off), (on, on), (on, off),
                                 (on, off), (on, off), (off, off), (on, on)]
