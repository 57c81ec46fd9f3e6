"""A DBC of the CANopen profile of the simulated drives, from their EDS, so candump logs of a
canopen+ link decode with cantools (`cantools decode DBC < LOG`, or cantools' Python API).

    robot-bench canopen-dbc [--eds msgs/canopen/robot_drive.eds] [--nodes 1,2] [--layout eds|master]
                            [--out msgs/canopen/robot_drive.dbc]
    robot-bench canopen-dbc --decode LOG [--dbc msgs/canopen/robot_drive.dbc]

Messages per node n (docs/canopen.md): the PDOs that the EDS's default communication parameters
make valid, with the signals of their default mapping (name, size, sign from the EDS; torques in
thousandths of 0x6076, positions in increments, their units as docs/canopen.md's), the EMCY (error code, error
register, the bench's 4-byte detail), the heartbeat (NMT state), and the SDO frames both ways
(command byte, index, sub-index, 4 data bytes, raw); once: NMT (command, node), SYNC (no data:
with the counter of 0x1019 the frame is one byte longer and does not match) and the master's
heartbeat (node 127, 0x77F). --layout master: the PDO mapping the bench's own master writes
(msgs/canopen/co_master.h, docs/canopen.md "The master": TPDO2 = 0x606C + 0x60E4 sub 1, 8 bytes)
instead of the EDS's defaults, for the logs of `controller --link canopen+...`; shipped as
msgs/canopen/robot_drive_master.dbc. The file is written the same for the same EDS
(tests/py/test_canopen_drive.py checks both shipped ones). Exit 0, 1 on
an unreadable EDS (one line), 2 on bad options.
--decode LOG: every frame of a candump -L log decoded with the DBC (cantools), one line: the frames
per message of the DBC; exit 1 when a frame has an id the DBC lacks, a length or content that does
not decode, or the log a line that is no frame (candump -d's DROPCOUNT: frames lost to the log).
"""
import re

import can
import canopen
import cantools
from cantools.database.can import Database, Message, Signal
from cantools.database.conversion import NamedSignalConversion

from robot_bench import options
from robot_bench.errors import ToolError

NAME = "canopen-dbc"  # the subcommand (robot_bench/cli.py)
DEFAULT_EDS = f"{options.TOP}/msgs/canopen/robot_drive.eds"
DEFAULT_OUT = f"{options.TOP}/msgs/canopen/robot_drive.dbc"
MASTER_OUT = f"{options.TOP}/msgs/canopen/robot_drive_master.dbc"
SIGNED = {canopen.objectdictionary.INTEGER8, canopen.objectdictionary.INTEGER16,
          canopen.objectdictionary.INTEGER32}
NMT_STATES = {0x00: "BOOT_UP", 0x04: "STOPPED", 0x05: "OPERATIONAL", 0x7F: "PRE_OPERATIONAL"}
NMT_COMMANDS = {0x01: "START", 0x02: "STOP", 0x80: "ENTER_PRE_OPERATIONAL", 0x81: "RESET_NODE",
                0x82: "RESET_COMMUNICATION"}
PDO_NOT_VALID = 0x80000000
# units of the mapped objects (the EDS has none): docs/canopen.md "Units"
UNITS = {0x6071: "permille rated", 0x6077: "permille rated", 0x6064: "inc", 0x606C: "inc/s",
         0x60E4: "count"}
MASTER_NODE = 0x7F  # the bench's master's node id (its heartbeat 0x77F)
# The PDO mappings the bench's master writes where they differ from the EDS's defaults (index ->
# entries, CiA 301's index << 16 | sub << 8 | bits): TPDO2 carries the joint's absolute encoder
LAYOUTS = {"eds": {}, "master": {0x1A01: [0x606C0020, 0x60E40120]}}


def sig(name, start, length, signed=False, choices=None, unit=None):
    conv = NamedSignalConversion(1, 0, choices, is_float=False) if choices else None
    return Signal(name, start, length, byte_order="little_endian", is_signed=signed,
                  conversion=conv, unit=unit)


def ident(text):
    """A DBC identifier from an object's name: 'Torque actual value' -> 'Torque_actual_value'."""
    return re.sub(r"[^A-Za-z0-9_]", "_", text.strip())


def pdo_messages(od, node, com_base, map_base, kind, layout):
    """The valid PDOs of the EDS's defaults for one node and direction (kind 'RPDO'/'TPDO'), each
    mapped as the EDS's defaults say or as layout (index -> entries) replaces them."""
    out = []
    for k in range(512):
        if com_base + k not in od:
            break
        cob = od[com_base + k][1].default  # $NODEID already added by import_od
        if cob & PDO_NOT_VALID:
            continue
        entries = layout.get(map_base + k) or [od[map_base + k][sub].default
                                               for sub in range(1, od[map_base + k][0].default + 1)]
        signals, bit = [], 0
        for m in entries:
            var = od[m >> 16] if (m >> 8) & 0xFF == 0 else od[m >> 16][(m >> 8) & 0xFF]
            size = m & 0xFF
            signals.append(sig(ident(var.name), bit, size, var.data_type in SIGNED,
                               unit=UNITS.get(m >> 16)))
            bit += size
        out.append(Message(frame_id=(cob & 0x7FF), name=f"{kind}{k + 1}_NODE{node}",
                           length=bit // 8, signals=signals,
                           senders=[f"DRIVE{node}" if kind == "TPDO" else "MASTER"]))
    return out


def node_messages(od, node, layout):
    msgs = pdo_messages(od, node, 0x1800, 0x1A00, "TPDO", layout)
    msgs += pdo_messages(od, node, 0x1400, 0x1600, "RPDO", layout)
    msgs.append(Message(frame_id=od[0x1014].default & 0x7FF, name=f"EMCY_NODE{node}", length=8,
                        signals=[sig("Error_code", 0, 16), sig("Error_register", 16, 8),
                                 sig("Manufacturer_byte", 24, 8), sig("Detail", 32, 32)],
                        senders=[f"DRIVE{node}"]))
    msgs.append(Message(frame_id=0x700 + node, name=f"HEARTBEAT_NODE{node}", length=1,
                        signals=[sig("NMT_state", 0, 8, choices=NMT_STATES)],
                        senders=[f"DRIVE{node}"]))
    sdo = [sig("Command", 0, 8), sig("Index", 8, 16), sig("Subindex", 24, 8), sig("Data", 32, 32)]
    msgs.append(Message(frame_id=0x580 + node, name=f"SDO_TX_NODE{node}", length=8,
                        signals=[Signal(s.name, s.start, s.length) for s in sdo],
                        senders=[f"DRIVE{node}"]))
    msgs.append(Message(frame_id=0x600 + node, name=f"SDO_RX_NODE{node}", length=8,
                        signals=[Signal(s.name, s.start, s.length) for s in sdo],
                        senders=["MASTER"]))
    return msgs


def database(eds, nodes, layout="eds"):
    """The cantools Database of the profile for the given node ids and PDO layout (LAYOUTS)."""
    msgs = [Message(frame_id=0x000, name="NMT", length=2, senders=["MASTER"],
                    signals=[sig("Command", 0, 8, choices=NMT_COMMANDS), sig("Node", 8, 8)]),
            Message(frame_id=0x700 + MASTER_NODE, name="HEARTBEAT_MASTER", length=1,
                    signals=[sig("NMT_state", 0, 8, choices=NMT_STATES)], senders=["MASTER"])]
    first = canopen.import_od(eds, nodes[0])
    msgs.append(Message(frame_id=first[0x1005].default & 0x7FF, name="SYNC", length=0, signals=[],
                        senders=["MASTER"]))
    for n in nodes:
        msgs += node_messages(canopen.import_od(eds, n), n, LAYOUTS[layout])
    nodes_db = [cantools.database.can.Node("MASTER")] + \
        [cantools.database.can.Node(f"DRIVE{n}") for n in nodes]
    return Database(messages=sorted(msgs, key=lambda m: m.frame_id), nodes=nodes_db, version="1")


def parse_nodes(text):
    try:
        nodes = [int(x) for x in text.split(",")]
    except ValueError:
        nodes = []
    if not nodes or len(set(nodes)) != len(nodes) or not all(1 <= n <= 127 for n in nodes):
        raise ToolError(f"--nodes {text}: want distinct node ids 1..127, e.g. 1,2", 2)
    return nodes


def decode_log(log, dbc):
    """(frames per message name, the problems: [text]) of a candump -L log against dbc: its frames
    as python-can reads them, and candump -d's DROPCOUNT lines (frames the log lost)."""
    db = cantools.database.load_file(dbc)
    per, bad = {}, []
    with open(log, encoding="utf-8", errors="replace") as f:
        bad += [f"line {k}: {ln.strip()}" for k, ln in enumerate(f, 1) if "DROPCOUNT" in ln]
    frames = [m for m in can.CanutilsLogReader(log)] if not bad else []
    for k, msg in enumerate(frames, 1):
        try:
            m = db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            bad.append(f"frame {k}: id 0x{msg.arbitration_id:X}: not in the DBC")
            continue
        if len(msg.data) != m.length:
            bad.append(f"frame {k}: {m.name}: {len(msg.data)} bytes, the DBC's {m.length}")
            continue
        try:
            m.decode(bytes(msg.data))
        except (ValueError, cantools.database.errors.DecodeError) as exc:
            bad.append(f"frame {k}: id 0x{msg.arbitration_id:X} {bytes(msg.data).hex()}: {exc}")
            continue
        per[m.name] = per.get(m.name, 0) + 1
    return per, bad


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--eds", default=DEFAULT_EDS, help="the drive's EDS (default the shipped one)")
    ap.add_argument("--nodes", default="1,2", help="node ids, joint 0 first (default 1,2)")
    ap.add_argument("--out", help="the DBC written (default the shipped one of the layout)")
    ap.add_argument("--layout", choices=tuple(LAYOUTS), default="eds",
                    help="the PDO mapping: the EDS's defaults or the bench master's")
    ap.add_argument("--decode", metavar="LOG", help="decode a candump -L log instead")
    ap.add_argument("--dbc", default=DEFAULT_OUT, help="the DBC --decode uses (default the shipped one)")
    a = ap.parse_args(argv)
    if a.decode:
        try:
            per, bad = decode_log(a.decode, a.dbc)
        except (OSError, ValueError) as exc:  # unreadable, or a line python-can cannot read
            raise ToolError(f"{a.decode}: {exc}", 1)
        print(f"canopen-dbc: {a.decode}: {sum(per.values())} frames decoded with {a.dbc} ("
              + ", ".join(f"{k} {v}" for k, v in sorted(per.items())) + ")"
              + (f"; {len(bad)} not: {bad[0]}" if bad else ""))
        return 1 if bad else 0
    nodes = parse_nodes(a.nodes)
    try:
        db = database(a.eds, nodes, a.layout)
    except (OSError, KeyError, ValueError) as exc:
        raise ToolError(f"{a.eds}: {exc}", 1)
    with open(a.out or (DEFAULT_OUT if a.layout == "eds" else MASTER_OUT), "w") as f:
        f.write(db.as_dbc_string())
    return 0
