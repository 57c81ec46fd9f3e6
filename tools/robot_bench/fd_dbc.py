"""The CAN FD database of the N-joint messages (msgs/robot_fd.dbc), generated so that its layout
has one definition: the two-joint classic frames stay in msgs/robot.dbc, unchanged.

    robot-bench fd-dbc [--out msgs/robot_fd.dbc]

One CAN FD frame per message and per joint count N in FD_COUNTS (docs/wire.md "Joint count"),
11-bit ids, little-endian signals, bit rate switch on (1 Mbit/s arbitration, 5 Mbit/s data):

    CMD_N<N>    0xC0 + N  controller -> plant  CRC, COUNTER, FLAGS, SEQ (32 bits), T_SEND_US
                                               (16 bits of the send stamp), per joint j: MODE_j
                                               (8 bits), U_j (int24, 0.001 V / N m / rad/s)
    STATE_N<N>  0xD0 + N  plant -> controller  CRC, COUNTER, STATUS (8 bits), CMD_SEQ (low 16),
                                               T_SEND_US, PLANT_DELAY_US, WHEEL0/1, FORCE_X/Y
                                               (16 bits each), per joint j: ENC_GRAY_j,
                                               ENC_INCR_j (16 bits each)

Authenticated (`#auth=KEYFILE`, docs/wire.md "Authentication (CAN FD)"), every count N in
AUTH_COUNTS has a frame of its own, the same signals followed by a truncated MAC:

    CMD_A<N>    0xE0 + N  controller -> plant  the signals of CMD_N<N> (the first bytes of
                                               CMD_N4's layout), MAC (the last TAG_BYTES bytes)
    STATE_A<N>  0xF0 + N  plant -> controller  the signals of STATE_N<N>, MAC (the last TAG_BYTES)

With the camera's image (wire_image_t, docs/camera.md), a state of N joints in IMAGE_COUNTS travels
in the camera variant of its frame instead (plain and authenticated; docs/wire.md "The camera's
image in the CAN FD frames"):

    STATE_V<N>  0xD8 + N  plant -> controller  the header of STATE_N<N> (bytes 0..16), the image
                                               (bytes 17..38: N_POINTS, PT_STATUS_0..3 2 bits each
                                               with the value table ok/behind/outside, FRAME 32
                                               bits, X_i, Y_i int16 of 2^-15), then per joint j
                                               ENC_GRAY_j, ENC_INCR_j from byte 39
    STATE_AV<N> 0xF8 + N  plant -> controller  the signals of STATE_V<N>, MAC (the last TAG_BYTES)

Byte 0 is the E2E CRC and byte 1 bits 0-3 the counter (Profile 2 by default; the data id is the
low byte of the frame id, as on the classic frames). The frame's length is the smallest CAN FD
length that holds the signals (the rest is zero and covered by the CRC). The layout of N joints
is the first bytes of that of WIRE_MAX_JOINTS joints (tests/py/test_fd_dbc.py checks it), so
the C codec (msgs/can_fd_codec.c) packs every count with the generated code of the largest one.
In an authenticated frame the CRC covers the bytes before the MAC; the bytes between the last
signal and the MAC are zero.
The file is written the same every time; the test checks that the shipped one equals it.
Exit 0, 2 on bad options.
"""
import cantools
from cantools.database.can import Database, Message, Node, Signal
from cantools.database.can.formats.dbc import DbcSpecifics
from cantools.database.can.formats.dbc.dbc_attribute import DbcAttribute
from cantools.database.can.formats.dbc.dbc_attribute_definition import DbcAttributeDefinition
from cantools.database.conversion import BaseConversion

from robot_bench import options

NAME = "fd-dbc"  # the subcommand (robot_bench/cli.py)
DEFAULT_OUT = f"{options.TOP}/msgs/robot_fd.dbc"
FD_COUNTS = (1, 3, 4)  # joint counts carried in CAN FD frames; 2 has the classic frames
MAX_JOINTS = 4  # WIRE_MAX_JOINTS (msgs/wire.h)
CMD_ID_BASE = 0xC0
STATE_ID_BASE = 0xD0
AUTH_COUNTS = (1, 2, 3, 4)  # joint counts with an authenticated frame (2 included: no classic MAC)
CMD_AUTH_ID_BASE = 0xE0
STATE_AUTH_ID_BASE = 0xF0
TAG_BYTES = 6  # CAN_FD_TAG_LEN (msgs/can_fd_codec.h): SipHash-2-4 truncated to 48 bits
CMD_HEAD = 8  # bytes before the first joint's fields
STATE_HEAD = 17
IMAGE_COUNTS = (1, 3, 4)  # joint counts with a camera variant (the n-joint states: 2 has none)
IMAGE_ID_BIT = 0x08  # STATE_V<N> = STATE_N<N> | 0x08, STATE_AV<N> = STATE_A<N> | 0x08
IMAGE_BYTES = 22  # n_points, the statuses, frame, 4 x (X, Y) int16
MAX_POINTS = 4  # WIRE_MAX_POINTS (msgs/wire.h)
XY_SCALE = 2.0 ** -15  # a normalized coordinate's quantum (Q1.15: [-1, 1 - 2^-15])
PT_STATUS = {0: "ok", 1: "behind", 2: "outside"}  # WIRE_PT_* (msgs/wire.h)
JOINT_BYTES = 4
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
MODES = {0: "off", 1: "voltage", 2: "torque", 3: "velocity"}


def fd_length(n):
    """The smallest CAN FD data length of at least n bytes."""
    return next(x for x in FD_LENGTHS if x >= n)


def sig(name, start, length, signed=False, scale=1, unit=None, choices=None, receiver="PLANT"):
    conv = BaseConversion.factory(scale=scale, offset=0, choices=choices, is_float=False)
    lo = -(1 << (length - 1)) if signed else 0
    hi = (1 << (length - 1)) - 1 if signed else (1 << length) - 1
    return Signal(name, start, length, byte_order="little_endian", is_signed=signed, unit=unit,
                  conversion=conv, minimum=lo * scale, maximum=hi * scale, receivers=[receiver])


def message(kind, n, signals, payload, auth, sender, receiver, what, image=False):
    """The FD message of kind "CMD" or "STATE" for n joints from its signals (payload bytes): the
    plain one (<kind>_N<n>), or with auth its authenticated twin (<kind>_A<n>, the MAC in its
    last TAG_BYTES); image: the camera variant of the state (STATE_V<n>, STATE_AV<n>)."""
    plain_base, auth_base = (CMD_ID_BASE, CMD_AUTH_ID_BASE) if kind == "CMD" else \
        (STATE_ID_BASE, STATE_AUTH_ID_BASE)
    length = fd_length(payload + (TAG_BYTES if auth else 0))
    if auth:
        signals = signals + [sig("MAC", 8 * (length - TAG_BYTES), 8 * TAG_BYTES, receiver=receiver)]
    tag = ("A" if auth else "") + ("V" if image else "") or "N"
    return Message(frame_id=(auth_base if auth else plain_base) + n + (IMAGE_ID_BIT if image else 0),
                   name=f"{kind}_{tag}{n}", is_fd=True, signals=signals,
                   length=length, senders=[sender], cycle_time=1,
                   comment=f"{'authenticated ' if auth else ''}{what.format(n=n)}")


def cmd_message(n, auth=False):
    s = [sig("CRC", 0, 8), sig("COUNTER", 8, 4), sig("FLAGS", 12, 2), sig("SEQ", 16, 32),
         sig("T_SEND_US", 48, 16, unit="us")]
    for j in range(n):
        b = 8 * (CMD_HEAD + JOINT_BYTES * j)
        s += [sig(f"MODE_{j}", b, 8, choices=MODES), sig(f"U_{j}", b + 8, 24, True, 0.001)]
    return message("CMD", n, s, CMD_HEAD + JOINT_BYTES * n, auth, "CONTROLLER", "PLANT",
                   "command of {n} joints; U's unit is the one MODE gives it")


def image_signals(r):
    """The camera's image, bytes STATE_HEAD .. STATE_HEAD + IMAGE_BYTES of a STATE_V frame."""
    b = 8 * STATE_HEAD
    s = [sig("N_POINTS", b, 3, **r)]
    s += [sig(f"PT_STATUS_{i}", b + 8 + 2 * i, 2, choices=PT_STATUS, **r) for i in range(MAX_POINTS)]
    s += [sig("FRAME", b + 16, 32, **r)]
    for i in range(MAX_POINTS):
        s += [sig(f"X_{i}", b + 48 + 32 * i, 16, True, XY_SCALE, **r),
              sig(f"Y_{i}", b + 64 + 32 * i, 16, True, XY_SCALE, **r)]
    return s


def state_message(n, auth=False, image=False):
    r = {"receiver": "CONTROLLER"}
    head = STATE_HEAD + (IMAGE_BYTES if image else 0)
    s = [sig("CRC", 0, 8, **r), sig("COUNTER", 8, 4, **r), sig("STATUS", 16, 8, **r),
         sig("CMD_SEQ", 24, 16, **r), sig("T_SEND_US", 40, 16, unit="us", **r),
         sig("PLANT_DELAY_US", 56, 16, unit="us", **r),
         sig("WHEEL0", 72, 16, True, unit="counts", **r), sig("WHEEL1", 88, 16, True, unit="counts", **r),
         sig("FORCE_X", 104, 16, True, unit="counts", **r),
         sig("FORCE_Y", 120, 16, True, unit="counts", **r)]
    s += image_signals(r) if image else []
    for j in range(n):
        b = 8 * (head + JOINT_BYTES * j)
        s += [sig(f"ENC_GRAY_{j}", b, 16, **r), sig(f"ENC_INCR_{j}", b + 16, 16, True, unit="counts", **r)]
    return message("STATE", n, s, head + JOINT_BYTES * n, auth, "PLANT", "CONTROLLER",
                   "state of {n} joints" + (" with the camera's image" if image else ""), image)


def database():
    msgs = [cmd_message(n) for n in FD_COUNTS] + [state_message(n) for n in FD_COUNTS]
    msgs += [cmd_message(n, auth=True) for n in AUTH_COUNTS]
    msgs += [state_message(n, auth=True) for n in AUTH_COUNTS]
    msgs += [state_message(n, image=True) for n in IMAGE_COUNTS]
    msgs += [state_message(n, auth=True, image=True) for n in IMAGE_COUNTS]
    # BusType "CAN FD": cantools then writes each message's VFrameFormat (StandardCAN_FD)
    bus = DbcAttributeDefinition("BusType", default_value="CAN", type_name="STRING")
    dbc = DbcSpecifics(attributes={"BusType": DbcAttribute("CAN FD", bus)},
                       attribute_definitions={"BusType": bus})
    return Database(messages=msgs, nodes=[Node("CONTROLLER"), Node("PLANT")], version="",
                    dbc_specifics=dbc)


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DEFAULT_OUT, help="the DBC written (default the shipped one)")
    a = ap.parse_args(argv)
    with open(a.out, "w") as f:
        f.write(database().as_dbc_string())
    return 0
