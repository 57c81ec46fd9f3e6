"""The controller's CANopen master (msgs/canopen/co_master.h, `controller --link canopen+slcan://`)
against drives it did not come with: two python `canopen` 2.4.1 `LocalNode`s made from the
project's EDS (msgs/canopen/robot_drive.eds), whose NMT slave, SDO server, object dictionary and
heartbeat producer are python canopen's, over python-can's `slcan` interface on
socket://127.0.0.1:PORT (the controller listens: ?listen=1). The glue here is what a LocalNode
does not do by itself: the boot-up after an NMT reset, the PDOs (packed and unpacked by the
mappings the master wrote into the LocalNode's dictionary) and a minimal CiA 402 state machine
(CiA 402's controlword table, written here from the profile; the statusword patterns of
docs/canopen.md). The "plant" is at rest: 0x6064 and 0x60E4 sub 1 stay 0.

The controller runs Problem 8.12 in lockstep for 300 cycles (a cycle waits for the TPDOs of its
SYNC, so the counts below are exact whatever the machine's load). Checked:
  - the controller exits 0 after 300 cycles with no fault bit, no drive fault event, no SDO abort,
    timeout or bad answer;
  - the master's SDO writes, read from each LocalNode's dictionary: the values docs/canopen.md
    gives for the master's configuration and PDO layout (0x6060 = 10, heartbeats: 0x1017 10 ms,
    0x1016 = the master's node 127 and the URL's hb_timeout_ms, 0x6007, 0x1029,
    0x605A, 0x6072, 0x6076 = 200 N m, 0x60C2 = {1, -3}, 0x1400 sub 5 = 20, RPDO1, TPDO1, TPDO2);
  - the order on the bus, per node: NMT reset before its first SDO request, NMT start after its
    last, the first SYNC after both starts; the controlwords of the enable sequence 0x06 then
    0x0F;
  - the cycle: one RPDO1 per node between two SYNCs, every SYNC; the target torques of the last
    300 RPDOs per node are the controller's commands (ctl.csv u1, u2) in thousandths of 200 N m,
    rounded to the nearest (within 0.5 + 1e-3 of u x 10^6 / 0x6076: ctl.csv's u is the float
    printed to 9 digits). A lockstep re-send (the controller heard no TPDO within 100 ms: these
    python LocalNodes on a loaded host) is a SYNC and RPDOs again with the same command, so with R
    re-sends the last 300 + R RPDOs are the 300 commands with exactly R of them repeated at once
    (`commands_with_resends`); with none, the 300 are the commands one for one (exact as before);
  - the heartbeat: the master's 0x77F (every 10 ms: at least 10 in a run of more than 100 ms of
    lockstep cycles and start-up), state operational.
"""
import csv
import json
import os
import socket
import struct
import subprocess
import threading
import time

import can
import canopen
import pytest

from conftest import make_bins
from robot_bench import pil_client

# The LocalNodes' heartbeat threads may send once more between the controller's exit and their
# stop, into the closed socket: python-can raises in its own thread, which is no test's failure.
pytestmark = pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")

TOP = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
B = os.path.join(TOP, BUILD, "bin")
EDS = os.path.join(TOP, "msgs", "canopen", "robot_drive.eds")
SCENARIO = "scenarios/p8_12.ini"
CYCLES = 300
RATED_MNM = 200000  # the master's 0x6076 (link.h: rated_nm default 200)
# The master's watch of the LocalNodes' 10 ms heartbeats (and 0x1016, which a LocalNode keeps
# without acting on it): python-can's sender thread may stall beyond the default 50 ms on a loaded
# machine, which would be this test's fault, not the master's
HB_TIMEOUT_MS = 1000

# CiA 402 statusword patterns (with bit 9 remote; operation enabled with bit 12, CST followed)
SW = {"disabled": 0x0240, "ready": 0x0221, "switched_on": 0x0233, "enabled": 0x1237,
      "fault": 0x0208}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cia402_next(state, cw, prev_cw):
    """The state after controlword cw (CiA 402-2's controlword table, the transitions a CST
    master uses)."""
    if state == "fault":
        return "disabled" if cw & 0x80 and not prev_cw & 0x80 else "fault"
    if not cw & 0x02 or not cw & 0x04:           # disable voltage, quick stop
        return "disabled"
    if cw & 0x0F == 0x06 or cw & 0x0F == 0x0E:  # shutdown
        return "ready" if state in ("disabled", "switched_on", "enabled", "ready") else state
    if cw & 0x0F == 0x07:                        # switch on (disable operation)
        return "switched_on" if state in ("ready", "switched_on", "enabled") else state
    if cw & 0x0F == 0x0F:                        # enable operation
        return "enabled" if state in ("ready", "switched_on", "enabled") else state
    return state


class Drive:
    """One LocalNode and its glue."""

    def __init__(self, net, node_id, slow_sync=None):
        self.id, self.net, self.slow_sync, self.syncs = node_id, net, slow_sync, 0
        self.node = canopen.LocalNode(node_id, EDS)
        net.add_node(self.node)
        self.lock = threading.Lock()
        self.state, self.cw, self.target, self.pending = "disabled", 0, 0, None
        self.values = {(0x6064, 0): 0, (0x606C, 0): 0, (0x60E4, 1): 0}
        net.subscribe(0, self.on_nmt)
        net.subscribe(0x80, self.on_sync)
        net.subscribe(0x200 + node_id, self.on_rpdo)

    def sdo(self, index, sub=None):
        """The LocalNode's value of index (a VAR) or index sub (an array's or record's entry)."""
        return (self.node.sdo[index] if sub is None else self.node.sdo[index][sub]).raw

    def on_nmt(self, can_id, data, ts):
        # LocalNode's NmtSlave took the new state already; a reset also sends the boot-up and
        # enters pre-operational (starting the heartbeat of 0x1017)
        if len(data) == 2 and data[1] in (0, self.id) and data[0] in (0x81, 0x82):
            self.node.nmt.send_command(data[0])
            self.node.nmt.send_command(0x80)

    def mapping(self, index):
        n = self.sdo(index, 0)
        return [self.sdo(index, k) for k in range(1, n + 1)]

    def on_rpdo(self, can_id, data, ts):
        vals, pos = {}, 0
        for e in self.mapping(0x1600):
            idx, sub, bits = e >> 16, (e >> 8) & 0xFF, e & 0xFF
            vals[(idx, sub)] = int.from_bytes(data[pos:pos + bits // 8], "little",
                                              signed=idx == 0x6071)
            pos += bits // 8
        with self.lock:
            self.pending = vals

    def value(self, key):
        if key == (0x6041, 0):
            return SW[self.state]
        if key == (0x6077, 0):
            return self.target if self.state == "enabled" else 0
        return self.values[key]

    def on_sync(self, can_id, data, ts):
        if self.node.nmt.state != "OPERATIONAL":
            return
        self.syncs += 1
        if self.syncs == self.slow_sync:  # this answer 150 ms late: past the 100 ms re-send
            time.sleep(0.15)
        with self.lock:
            if self.pending is not None:  # synchronous RPDO: applied at the SYNC
                cw = self.pending.get((0x6040, 0), self.cw)
                self.state = cia402_next(self.state, cw, self.cw)
                self.cw, self.target = cw, self.pending.get((0x6071, 0), self.target)
                self.pending = None
            frames = []
            for n in (0, 1):
                cob = self.sdo(0x1800 + n, 1)
                if cob & 0x80000000:
                    continue
                out = b""
                for e in self.mapping(0x1A00 + n):
                    key, size = (e >> 16, (e >> 8) & 0xFF), (e & 0xFF) // 8
                    out += (self.value(key) & ((1 << 8 * size) - 1)).to_bytes(size, "little")
                frames.append((cob & 0x7FF, out))
        for cob, out in frames:
            self.net.send_message(cob, out)


class Tap:
    """Every frame of some ids, in the order the notifier delivered them."""

    def __init__(self, net, ids):
        self.lock = threading.Lock()
        self.frames = []
        for i in ids:
            net.subscribe(i, self._on)

    def _on(self, can_id, data, ts):
        with self.lock:
            self.frames.append((can_id, bytes(data), time.monotonic()))


# The run twice: the LocalNodes answering as fast as python does, and once with node 1's answer to
# the 100th SYNC 150 ms late, which forces at least one lockstep re-send (the path a loaded host
# takes by chance).
@pytest.fixture(scope="module", params=[None, 100], ids=["prompt", "one_answer_late"])
def run(tmp_path_factory, request):
    make_bins("controller")
    out = str(tmp_path_factory.mktemp("master") / "ctl")
    port = free_port()
    ctl = subprocess.Popen(
        [os.path.join(B, "controller"), "--scenario", SCENARIO, "--mode", "lockstep",
         "--duration", str(CYCLES / 1000), "--out", out, "--quiet", "--link",
         f"canopen+slcan://tcp:127.0.0.1:{port}?listen=1&wait_s=20&hb_timeout_ms={HB_TIMEOUT_MS}"],
        cwd=TOP, stderr=subprocess.PIPE, text=True)
    bus = pil_client.open_bus(f"socket://127.0.0.1:{port}", 20.0)
    net = canopen.Network(bus)
    net.connect()
    tap = Tap(net, [0x000, 0x080, 0x201, 0x202, 0x601, 0x602, 0x77F])
    drives = [Drive(net, i, request.param if i == 1 else None) for i in (1, 2)]
    try:
        _, err = ctl.communicate(timeout=60)
    finally:
        if ctl.poll() is None:
            ctl.kill()
    with tap.lock:
        frames = list(tap.frames)
    for d in drives:
        d.node.nmt.stop_heartbeat()
    yield {"rc": ctl.returncode, "err": err, "out": out, "drives": drives, "frames": frames,
           "late": request.param is not None}
    try:
        net.disconnect()
    except (can.CanError, OSError):  # the controller closed its end first: python-can's
        bus.serialPortOrig.close()    # closing "C\r" found no peer, and left its socket open


def test_run_completes_without_faults(run):
    assert run["rc"] == 0, run["err"]
    with open(os.path.join(run["out"], "controller-stats.json")) as f:
        st = json.load(f)
    co = st["canopen"]
    assert st["cycles"] == CYCLES and st["fault_bits"] == 0
    if run["late"]:  # 150 ms without an answer: at least one re-send
        assert st["lockstep_resends"] >= 1
    assert st["drive_faults"]["events"] == 0 and co["phase"] == "running"
    assert co["sdo_aborts"] == co["sdo_timeouts"] == co["sdo_bad_answers"] == 0
    # measured, not bounded: it includes the NMT reset again at 0.5 s when the LocalNodes
    # subscribed after the controller's first one went out
    print(f"start-up to operation enabled against LocalNodes: {co['startup_us'] / 1000:.1f} ms")


def test_sdo_writes_in_the_localnodes(run):
    for d in run["drives"]:
        n = d.id
        assert d.sdo(0x6060) == 10
        assert d.sdo(0x1017) == 10 and d.sdo(0x1016, 1) == (0x7F << 16) | HB_TIMEOUT_MS
        assert d.sdo(0x6007) == 1 and d.sdo(0x1029, 1) == 0 and d.sdo(0x605A) == 2
        assert d.sdo(0x6072) == 32767 and d.sdo(0x6076) == RATED_MNM
        assert d.sdo(0x60C2, 1) == 1 and d.sdo(0x60C2, 2) == -3
        assert d.sdo(0x1400, 5) == 20 and d.sdo(0x1400, 2) == 1 and d.sdo(0x1400, 1) == 0x200 + n
        assert d.mapping(0x1600) == [0x60400010, 0x60710010]
        assert d.sdo(0x1800, 1) == 0x40000180 + n and d.sdo(0x1800, 2) == 1
        assert d.mapping(0x1A00) == [0x60410010, 0x60770010, 0x60640020]
        assert d.sdo(0x1801, 1) == 0x40000280 + n and d.sdo(0x1801, 2) == 1
        assert d.mapping(0x1A01) == [0x606C0020, 0x60E40120]


def test_start_up_order(run):
    fr = run["frames"]
    first_sync = next(i for i, f in enumerate(fr) if f[0] == 0x80)
    for n in (1, 2):
        resets = [i for i, f in enumerate(fr) if f[0] == 0 and f[1] == bytes([0x82, n])]
        sdos = [i for i, f in enumerate(fr) if f[0] == 0x600 + n]
        starts = [i for i, f in enumerate(fr) if f[0] == 0 and f[1] == bytes([0x01, n])]
        assert resets and sdos and len(starts) == 1
        assert resets[0] < sdos[0] and sdos[-1] < starts[0] < first_sync
        cws = [struct.unpack_from("<H", f[1])[0] for f in fr if f[0] == 0x200 + n]
        assert cws[0] == 0x06 and 0x0F in cws and cws.index(0x0F) > 0
        assert all(c == 0x0F for c in cws[cws.index(0x0F):])  # enabled: no other command


def test_cycle_rpdos_are_the_commands(run):
    fr = run["frames"]
    syncs = [i for i, f in enumerate(fr) if f[0] == 0x80]
    for a, b in zip(syncs, syncs[1:]):  # one RPDO1 per node before each SYNC
        ids = sorted(f[0] for f in fr[a + 1:b] if f[0] in (0x201, 0x202))
        assert ids == [0x201, 0x202]
    with open(os.path.join(run["out"], "ctl.csv")) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == CYCLES
    with open(os.path.join(run["out"], "controller-stats.json")) as f:
        resent = json.load(f)["lockstep_resends"]
    for n in (1, 2):
        got = [struct.unpack_from("<h", f[1], 2)[0] for f in fr if f[0] == 0x200 + n]
        want = [float(r[f"u{n}"]) * 1e6 / RATED_MNM for r in rows]
        assert commands_with_resends(got[-(CYCLES + resent):], want, resent), \
            f"node {n}: the RPDOs are not the commands ({resent} lockstep re-sends)"
        assert any(g != 0 for g in got)  # the law does command torque here


def commands_with_resends(got, want, resent):
    """True when got (thousandths) is want (the commands, thousandths as floats) in order, each
    rounded to the nearest (within 0.5 + 1e-3), with exactly `resent` entries a repeat of the one
    before (a re-send repeats the last command; where equal values follow each other it does not
    matter which of them is the repeat, so taking the next command first is enough)."""
    def near(g, w):
        return abs(g - w) <= 0.5 + 1e-3
    i = repeats = 0
    for k, g in enumerate(got):
        if i < len(want) and near(g, want[i]):
            i += 1
        elif k > 0 and i > 0 and g == got[k - 1] and repeats < resent:
            repeats += 1
        else:
            return False
    return i == len(want) and repeats == resent


def test_commands_with_resends_is_exact():
    """The comparison above can fail: a wrong value, a missing command, a repeat not counted."""
    want = [10.2, 20.0, -3.4]
    assert commands_with_resends([10, 20, -3], want, 0)
    assert commands_with_resends([10, 10, 20, -3], want, 1)
    assert commands_with_resends([10, 20, 20, -3, -3], want, 2)
    assert not commands_with_resends([10, 20, -3], want, 1)     # a re-send counted, none seen
    assert not commands_with_resends([10, 10, 20, -3], want, 0)  # a repeat, no re-send counted
    assert not commands_with_resends([10, 21, -3], want, 0)      # a wrong value
    assert not commands_with_resends([10, -3, -3], want, 1)      # a command missing


def test_master_heartbeat(run):
    hb = [f for f in run["frames"] if f[0] == 0x77F]
    span = run["frames"][-1][2] - run["frames"][0][2]
    assert span > 0.1, f"the run took {span:.3f} s"
    assert len(hb) >= 10 and all(f[1] == b"\x05" for f in hb)
