"""robot-bench pil-client, the independent SLCAN client (python-can `slcan`, cantools, the Python E2E
reference), against the Linux controller listening on slcan://tcp:127.0.0.1:PORT?listen=1, the
way the bare-metal image listens under QEMU (-serial tcp:...,server).

The reference is a run of `host_sim serve` and `controller` in lockstep over slcan://tcp through
tests/integration/slcan_relay.py --record, which captures what each side sent. The client then
replaces host_sim: it re-encodes the captured states itself (cantools + its own E2E counters and
CRCs) and answers each command with the state that answered the same seq. Bounds, all exact
(lockstep is deterministic; nothing is lost on loopback TCP):
  - the commands it receives equal the captured ones, every signal but the CRC and the 8-bit send
    stamp (which depend on time), in the same number; after a lockstep re-send (no answer within
    100 ms: this client on a loaded host) the E2E counter too, which the re-send advanced;
  - every command frame passes its E2E check (CRC, counter step 1 per id), and the controller
    rejected none of the client's state frames: both ends encode the same bits;
  - the controller's app columns of ctl.csv equal those of the reference run;
  - one state frame with a flipped data bit (still a well-formed SLCAN line) is rejected by the
    controller's E2E exactly once (rejected 1, wrong_crc 1) and the run goes on to the end.

The same client against the bare-metal Cortex-M4F image (build/pil/<scenario>.elf) in QEMU
(robot-bench pil's command line: -M mps2-an386, -serial tcp:127.0.0.1:PORT,server,nodelay), with
channel socket://127.0.0.1:PORT and the states of the same reference run (the Linux controller's):
  - Q16.16 scenarios (p8_5_q, p8_11_gains_b_q): every command equal to the Linux controller's
    (every signal but the CRC, the send stamp and the E2E counter, which a lockstep re-send after
    100 ms of virtual time without an answer advances: host load, not arithmetic),
    every command frame passes E2E, the image rejected no state frame (its record channel's
    e2e_rejected 0) and its ctl.csv app columns equal the reference's, EXACT (integer laws, the
    same IEEE float ops: tests/integration/test_pil_replay.sh);
  - the float p8_11_gains_b (newlib's sinf/cosf on the image, glibc's on the host, one ulp apart
    for some angles; the replay test measures |du| <= 6.1e-5 N m): the commands equal but for
    the torque U, whose raw value (0.001 N m per step) differs by at most 1 in a period, since a
    difference far below one step can cross at most one rounding boundary; E2E as above.
Four joints (Problem 3.22, p3_22_inverse): the same client with msgs/robot_fd.dbc's CAN FD frames
(python-can's 'b' lines) drives the Linux controller (commands and app columns EXACT, as above)
and the image (the four U_j within 1 raw step, as the float scenario above).
Skipped (one line) only when qemu-system-arm is missing and CI is not set.
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import time

import can
import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
from conftest import make_bins
from robot_bench import pil_client
from robot_bench import pil_records
from robot_bench import run_pil

BUILD = os.environ.get("BUILD_DIR", "build")
B = os.path.join(TOP, BUILD, "bin")
RELAY = os.path.join(TOP, "tests", "integration", "slcan_relay.py")
DURATION_S = "0.5"  # 500 lockstep periods: enough for the servo to move, short for the test
APP_COLS = ("q_d1_rad", "q_d2_rad", "qm1_rad", "qm2_rad", "qd1_rad_s", "qd2_rad_s", "u1", "u2",
            "mode1", "mode2", "fault")


@pytest.fixture(scope="module")
def bins():
    make_bins("controller", "host_sim")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_file(path, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while not (os.path.exists(path) and os.path.getsize(path) > 0):
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


def controller(scenario, link, out):
    return subprocess.Popen([os.path.join(B, "controller"), "--scenario", scenario, "--mode",
                             "lockstep", "--duration", DURATION_S, "--link", link, "--out", out,
                             "--quiet"], cwd=TOP, stderr=subprocess.PIPE, text=True)


def reference_run(scenario, d):
    """host_sim + controller through the recording relay; the two captures' paths."""
    os.makedirs(d)
    relay = subprocess.Popen([sys.executable, RELAY, f"{d}/ports", f"{d}/relay.json", "--record", d],
                             cwd=TOP)
    wait_file(f"{d}/ports")
    with open(f"{d}/ports") as f:
        port_plant, port_ctl = f.read().split()
    sim = subprocess.Popen([os.path.join(B, "host_sim"), "serve", "--scenario", scenario, "--mode",
                            "lockstep", "--duration", DURATION_S, "--link",
                            f"slcan://tcp:127.0.0.1:{port_plant}", "--out", d, "--quiet"], cwd=TOP)
    ctl = controller(scenario, f"slcan://tcp:127.0.0.1:{port_ctl}", d)
    assert ctl.wait(60) == 0, ctl.stderr.read()
    assert sim.wait(60) == 0
    assert relay.wait(60) == 0
    return f"{d}/to_controller.slcan", f"{d}/to_plant.slcan"


def reference(scenario, d, joints=2):
    """reference_run's captures decoded: (states to the controller, commands to the plant)."""
    to_ctl, to_plant = reference_run(scenario, d)
    wire = pil_client.Wire(joints=joints)
    with open(to_ctl, "rb") as f:
        states = pil_client.reference_states(wire, f.read())
    with open(to_plant, "rb") as f:
        return states, pil_client.reference_commands(wire, f.read())


def read_cols(path, cols=APP_COLS):
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    idx = [rows[0].index(c) for c in cols]
    return [[r[i] for i in idx] for r in rows[1:]]


def client_run(scenario, d, states, corrupt_at=None, forge_at=None, joints=2):
    """The controller listening, this client as its plant; (commands, wire, controller stats)."""
    port = free_port()
    ctl = controller(scenario, f"slcan://tcp:127.0.0.1:{port}?listen=1&wait_s=20", d)
    wire = pil_client.Wire(joints=joints)
    bus = pil_client.open_bus(f"socket://127.0.0.1:{port}", 10.0)
    client = pil_client.Client(bus, wire)
    if corrupt_at is not None:
        send = client.send_state
        sent = [0]

        def send_corrupt(raw_frames):
            if sent[0] == corrupt_at:  # ENC0's status nibble flipped after the CRC is made
                orig = bus.send

                def flip(msg, timeout=None):
                    if msg.arbitration_id == wire.msg("JOINT0_ENC").frame_id:
                        msg.data[1] ^= 0x10
                    bus.send = orig
                    return orig(msg, timeout)
                bus.send = flip
            sent[0] += 1
            send(raw_frames)
        client.send_state = send_corrupt
    if forge_at is not None:
        send_plain = client.send_state
        count = [0]

        def send_and_forge(raw_frames):
            send_plain(raw_frames)
            if count[0] == forge_at:  # a second master's command frame on the controller's bus
                fid = wire.msg("JOINT0_CMD").frame_id
                bus.send(can.Message(arbitration_id=fid, data=bytes(8), is_extended_id=False))
            count[0] += 1
        client.send_state = send_and_forge
    try:
        got = pil_client.replay(client, states, 10 ** 6, 5.0)
    finally:
        bus.shutdown()
    assert ctl.wait(60) == 0, ctl.stderr.read()
    with open(f"{d}/controller-stats.json") as f:
        return got, wire, json.load(f)


@pytest.mark.parametrize("sc", ["p8_11_gains_b", "p8_11_gains_b_q"])
def test_client_drives_controller(bins, tmp_path, sc):
    scenario = f"scenarios/{sc}.ini"
    states, expect = reference(scenario, str(tmp_path / "ref"))
    assert len(expect) == 500  # one command per lockstep period of DURATION_S
    d = str(tmp_path / "client")
    got, cw, stats = client_run(scenario, d, states)
    assert cw.e2e_errors == 0
    assert stats["link"]["rejected"] == 0 and stats["link"]["e2e"]["wrong_crc"] == 0
    assert len(got) == len(expect)
    # a lockstep re-send (the controller heard no answer within 100 ms: this python client on a
    # loaded host) sends the command again with the next E2E counter, so the counters of the
    # commands after it are shifted; without a re-send they must be equal as well (exact), with
    # one every signal but the counter is compared (the counter's step is E2E-checked above)
    resent = stats["lockstep_resends"]
    for k, (x, y) in enumerate(zip(got, expect)):
        x = pil_client.strip_time(x)
        if resent:
            x = [{s: v for s, v in f.items() if s != "COUNTER"} for f in x]
            y = [{s: v for s, v in f.items() if s != "COUNTER"} for f in y]
        assert x == y, f"command {k} ({resent} lockstep re-sends)"
    assert read_cols(f"{d}/ctl.csv") == read_cols(str(tmp_path / "ref" / "ctl.csv"))


def test_corrupted_frame_stopped_by_e2e(bins, tmp_path):
    scenario = "scenarios/p8_11_gains_b.ini"
    states, _ = reference(scenario, str(tmp_path / "ref"))
    got, cw, stats = client_run(scenario, str(tmp_path / "client"), states, corrupt_at=100)
    assert stats["link"]["rejected"] == 1
    assert stats["link"]["e2e"]["wrong_crc"] == 1
    assert cw.e2e_errors == 0
    assert len(got) == 500  # the run went on: the re-sent command got the state again
    assert stats["lockstep_resends"] >= 1


def test_second_master_latches(bins, tmp_path):
    """A command frame the controller did not send arrives on its bus (CAN ids: it never hears
    its own): counted once, APP_FAULT_SECOND_MASTER (0x10) latched, the output zero from then on;
    the run itself goes to the end."""
    scenario = "scenarios/p8_11_gains_b.ini"
    states, _ = reference(scenario, str(tmp_path / "ref"))
    got, cw, stats = client_run(scenario, str(tmp_path / "client"), states, forge_at=100)
    assert stats["link"]["foreign_cmds"] == 1
    assert stats["second_master"]["foreign_cmds"] == 1 and stats["second_master"]["events"] == 1
    assert stats["fault_bits"] & 0x10
    assert len(got) == 500


@pytest.fixture(scope="module")
def qemu():
    if shutil.which("qemu-system-arm") is None:
        if os.environ.get("CI"):
            pytest.fail("qemu-system-arm not installed (CI)")
        pytest.skip("qemu-system-arm not installed")


def image_run(scenario, d, states, periods, joints=2):
    """The image in QEMU, this client as its plant; (commands, wire, the image's S counters,
    its ctl.csv path)."""
    name = os.path.splitext(os.path.basename(scenario))[0]
    r = subprocess.run(["make", "--no-print-directory", f"BUILD={BUILD}", f"{BUILD}/pil/{name}.elf"],
                       cwd=TOP, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    os.makedirs(d)
    port = free_port()
    q = subprocess.Popen(run_pil.qemu_cmd(os.path.join(TOP, BUILD, "pil", name + ".elf"), port,
                                          f"{d}/records.txt", periods=periods),
                         cwd=TOP, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wire = pil_client.Wire(joints=joints)
        bus = pil_client.open_bus(f"socket://127.0.0.1:{port}", 10.0)
        try:
            got = pil_client.replay(pil_client.Client(bus, wire), states, periods, 30.0)
        finally:
            bus.shutdown()
        assert q.wait(120) == 0, q.stderr.read()
    finally:
        if q.poll() is None:
            q.kill()
    assert pil_records.main([f"{d}/records.txt", "--out", d]) == 0
    _, _, st = pil_records.parse(f"{d}/records.txt")
    return got, wire, st, f"{d}/ctl.csv"


@pytest.mark.parametrize("sc", ["p8_5_q", "p8_11_gains_b_q", "p8_11_gains_b"])
def test_client_drives_image(bins, qemu, tmp_path, sc):
    scenario = f"scenarios/{sc}.ini"
    states, expect = reference(scenario, str(tmp_path / "ref"))
    got, cw, st, ctl_csv = image_run(scenario, str(tmp_path / "image"), states, len(expect))
    assert cw.e2e_errors == 0
    assert st["e2e_rejected"] == 0 and st["watchdog_events"] == 0
    assert len(got) == len(expect) == 500
    exact = sc.endswith("_q")
    for k, (x, y) in enumerate(zip(got, expect)):
        x = pil_client.strip_time(x)
        for fx, fy in zip(x, y):  # a lockstep re-send (100 ms of QEMU's virtual time without an
            fx.pop("COUNTER")     # answer: host load) advances the E2E counter; checked above
            fy.pop("COUNTER")
        if not exact:
            for fx, fy in zip(x, y):
                assert abs(fx["U"] - fy["U"]) <= 1, f"command {k}: U {fx['U']} vs {fy['U']}"
                fx["U"] = fy["U"]
        assert x == y, f"command {k}"
    if exact:
        assert read_cols(ctl_csv) == read_cols(str(tmp_path / "ref" / "ctl.csv"))


# Four joints (Problem 3.22, the SCARA): one CAN FD frame each way, python-can's 'b' lines
FOUR = "scenarios/p3_22_inverse.ini"
APP_COLS_4 = APP_COLS + ("q_d3_rad", "qm3_rad", "u3", "mode3", "q_d4_rad", "qm4_rad", "u4", "mode4",
                         "x_c1", "x_c2", "x_c3", "x_c4")


def drop_counter(cmds):
    return [[{s: v for s, v in f.items() if s != "COUNTER"} for f in c] for c in cmds]


def test_client_drives_four_joint_controller(bins, tmp_path):
    """As test_client_drives_controller for 3.22 over the FD lines (msgs/robot_fd.dbc CMD_N4,
    STATE_N4): python-can sends 'b' lines (is_fd, bitrate_switch) and reads the controller's;
    the same exact bounds (a re-send shifts the E2E counter only)."""
    states, expect = reference(FOUR, str(tmp_path / "ref"), joints=4)
    assert len(expect) == 500 and len(expect[0]) == 1  # one FD frame per command
    d = str(tmp_path / "client")
    got, cw, stats = client_run(FOUR, d, states, joints=4)
    assert cw.e2e_errors == 0
    assert stats["link"]["rejected"] == 0 and stats["link"]["e2e"]["wrong_crc"] == 0
    assert stats["link"]["wrong_joints"] == 0
    got = [pil_client.strip_time(c) for c in got]
    if stats["lockstep_resends"]:
        got, expect = drop_counter(got), drop_counter(expect)
    assert got == expect
    assert read_cols(f"{d}/ctl.csv", APP_COLS_4) == read_cols(str(tmp_path / "ref" / "ctl.csv"),
                                                              APP_COLS_4)


def test_client_drives_four_joint_image(bins, qemu, tmp_path):
    """The same client and states against the image configured for 3.22: every command equal to
    the Linux controller's but the four U_j, whose raw values (0.001 per step) differ by at most
    1: the image's u differs from the host's only through newlib's sinf/cosf against glibc's
    (test_pil_clik.sh: |du| <= 3.9e-3 bound, 2.4e-4 measured, far below one step, so at most one
    rounding boundary is crossed... a difference of several steps would fail)."""
    states, expect = reference(FOUR, str(tmp_path / "ref"), joints=4)
    got, cw, st, _ = image_run(FOUR, str(tmp_path / "image"), states, len(expect), joints=4)
    assert cw.e2e_errors == 0
    assert st["e2e_rejected"] == 0 and st["watchdog_events"] == 0 and st["wrong_joints"] == 0
    assert len(got) == len(expect) == 500
    for k, (x, y) in enumerate(zip(drop_counter([pil_client.strip_time(c) for c in got]),
                                   drop_counter(expect))):
        for j in range(4):
            assert abs(x[0][f"U_{j}"] - y[0][f"U_{j}"]) <= 1, f"command {k}: U_{j}"
            x[0][f"U_{j}"] = y[0][f"U_{j}"]
        assert x == y, f"command {k}"


def test_parse_slcan_skips_non_frames():
    data = b"C\rS8\rO\r\rt0212AB0C\r\nV\rT1234567810\rt7FF0\r"
    assert pil_client.parse_slcan(data) == [(0x021, b"\xab\x0c"), (0x7FF, b"")]
    # CAN FD lines: the DLC digit 9 is 12 bytes (ISO 11898-1), 'b' and 'd' alike
    fd = b"b0C4900112233445566778899AABB\rd0C10\rD1FFFFFFF0\r"
    assert pil_client.parse_slcan(fd) == [(0x0C4, bytes.fromhex("00112233445566778899AABB")),
                                          (0x0C1, b"")]
