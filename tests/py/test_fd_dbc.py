"""msgs/robot_fd.dbc, the CAN FD database of the N-joint messages: the shipped file is what
`robot-bench fd-dbc` writes (so it cannot drift from its generator), its frames are CAN FD
frames whose ids collide with none of msgs/robot.dbc's (nor in their low byte, the E2E data id),
and the layout of n joints is the first bytes of the 4-joint layout, which the C codec
(msgs/can_fd_codec.c) relies on: it packs every count with the 4-joint message's code."""
import os
import re

import cantools

from robot_bench import fd_dbc

TOP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SHIPPED = os.path.join(TOP, "msgs", "robot_fd.dbc")


def test_shipped_dbc_is_generated(tmp_path):
    out = str(tmp_path / "fd.dbc")
    assert fd_dbc.main(["--out", out]) == 0
    with open(out) as f, open(SHIPPED) as g:
        assert f.read() == g.read(), "msgs/robot_fd.dbc is stale: robot-bench fd-dbc"


def test_frames_are_fd_and_ids_do_not_collide():
    fd = cantools.database.load_file(SHIPPED)
    classic = cantools.database.load_file(os.path.join(TOP, "msgs", "robot.dbc"))
    classic_ids = {m.frame_id for m in classic.messages}
    # CMD and STATE for 1, 3, 4 joints; CMD_A, STATE_A for 1..4; STATE_V, STATE_AV for 1, 3, 4
    assert len(fd.messages) == 20
    for m in fd.messages:
        assert m.is_fd and not m.is_extended_frame
        assert m.length in (12, 16, 20, 24, 32, 48, 64)
        assert m.frame_id not in classic_ids
        assert (m.frame_id & 0xFF) not in {i & 0xFF for i in classic_ids}
    assert len({m.frame_id & 0xFF for m in fd.messages}) == 20


def test_layouts_are_prefixes_of_the_four_joint_one():
    fd = cantools.database.load_file(SHIPPED)
    for kind in ("CMD", "STATE"):
        big = {s.name: s for s in fd.get_message_by_name(f"{kind}_N4").signals}
        for n in (1, 3):
            m = fd.get_message_by_name(f"{kind}_N{n}")
            names = {s.name for s in m.signals}
            # the joint signals end in _<joint>; the others (WHEEL0, FORCE_X, ...) are in every count
            assert names == {k for k in big if not re.fullmatch(r".*_\d", k) or int(k[-1]) < n}
            for s in m.signals:
                b = big[s.name]
                assert (s.start, s.length, s.is_signed, s.scale) == (b.start, b.length, b.is_signed, b.scale)
                assert s.start + s.length <= 8 * m.length


def test_authenticated_frames_are_the_plain_layout_and_a_mac():
    """CMD_A<n> / STATE_A<n> (n = 1..4): the signals of the n-joint layout (the 4-joint one's
    first bytes, as the codec packs them) and a MAC of fd_dbc.TAG_BYTES bytes filling the end of
    the smallest CAN FD length that holds both: no signal overlaps the MAC."""
    fd = cantools.database.load_file(SHIPPED)
    for kind, head in (("CMD", fd_dbc.CMD_HEAD), ("STATE", fd_dbc.STATE_HEAD)):
        big = {s.name: s for s in fd.get_message_by_name(f"{kind}_N4").signals}
        for n in (1, 2, 3, 4):
            m = fd.get_message_by_name(f"{kind}_A{n}")
            payload = head + fd_dbc.JOINT_BYTES * n
            assert m.length == fd_dbc.fd_length(payload + fd_dbc.TAG_BYTES)
            names = {s.name for s in m.signals} - {"MAC"}
            assert names == {k for k in big if not re.fullmatch(r".*_\d", k) or int(k[-1]) < n}
            mac = m.get_signal_by_name("MAC")
            assert (mac.start, mac.length) == (8 * (m.length - fd_dbc.TAG_BYTES), 8 * fd_dbc.TAG_BYTES)
            for s in m.signals:
                if s.name != "MAC":
                    b = big[s.name]
                    assert (s.start, s.length, s.is_signed, s.scale) == (b.start, b.length, b.is_signed, b.scale)
                    assert s.start + s.length <= 8 * payload


def test_a_frame_round_trips_through_cantools():
    """The 4-joint state encodes and decodes with cantools alone: exact integers."""
    fd = cantools.database.load_file(SHIPPED)
    m = fd.get_message_by_name("STATE_N4")
    values = {s.name: 0 for s in m.signals}
    values.update(ENC_GRAY_3=0xBEEF, ENC_INCR_2=-1234, CMD_SEQ=65535, STATUS=0x21)
    data = m.encode(values)
    assert len(data) == 48
    got = m.decode(data, decode_choices=False)
    assert all(got[k] == v for k, v in values.items())


def test_existing_frames_unchanged_by_the_camera_frames():
    """The frames without an image are the database without the camera's messages, byte for byte:
    the camera variants were added, nothing else moved."""
    fd = cantools.database.load_file(SHIPPED)
    plain = [m for m in fd_dbc.database().messages if "V" not in m.name.split("_")[1]]
    assert [m.name for m in fd.messages[:14]] == [m.name for m in plain]
    for a, b in zip(fd.messages[:14], plain):
        assert a.frame_id == b.frame_id and a.length == b.length
        assert [(s.name, s.start, s.length) for s in a.signals] == \
            [(s.name, s.start, s.length) for s in b.signals]


def test_camera_frames_layout():
    """STATE_V<n> (0xD8 + n) and STATE_AV<n> (0xF8 + n): the header signals of STATE_N4 at their
    positions, the image in bytes 17..38, the joints from byte 39 (STATE_V4's first bytes for
    every count), the smallest CAN FD length that holds it (+ the MAC), no signal over the MAC."""
    fd = cantools.database.load_file(SHIPPED)
    n4 = {s.name: s for s in fd.get_message_by_name("STATE_N4").signals}
    v4 = {s.name: s for s in fd.get_message_by_name("STATE_V4").signals}
    head = 8 * fd_dbc.STATE_HEAD
    for name, s in n4.items():
        if s.start < head:
            assert (v4[name].start, v4[name].length) == (s.start, s.length)
        else:  # the joints moved by the image
            assert v4[name].start == s.start + 8 * fd_dbc.IMAGE_BYTES
    image = [s for s in v4.values() if head <= s.start < head + 8 * fd_dbc.IMAGE_BYTES]
    assert sorted(s.name for s in image) == sorted(
        ["N_POINTS", "FRAME"] + [f"{k}_{i}" for k in ("PT_STATUS", "X", "Y") for i in range(4)])
    for n in fd_dbc.IMAGE_COUNTS:
        for auth in (False, True):
            m = fd.get_message_by_name(f"STATE_{'A' if auth else ''}V{n}")
            payload = fd_dbc.STATE_HEAD + fd_dbc.IMAGE_BYTES + fd_dbc.JOINT_BYTES * n
            assert m.frame_id == (0xF8 if auth else 0xD8) + n
            assert m.length == fd_dbc.fd_length(payload + (fd_dbc.TAG_BYTES if auth else 0))
            for s in m.signals:
                if s.name != "MAC":
                    assert (s.start, s.length) == (v4[s.name].start, v4[s.name].length)
                    assert s.start + s.length <= 8 * payload


def test_camera_frame_round_trips_through_cantools():
    """A coordinate is int16 of 2^-15: cantools gives back k 2^-15 exactly for every raw k (the
    extremes -1 and 1 - 2^-15 included), a status by its name from the value table."""
    fd = cantools.database.load_file(SHIPPED)
    m = fd.get_message_by_name("STATE_V4")
    values = {s.name: 0 for s in m.signals}
    values.update(N_POINTS=3, PT_STATUS_1=1, PT_STATUS_2=2, FRAME=0xFFFFFFFF, X_0=-1.0,
                  Y_0=1 - 2 ** -15, X_2=12345 * 2 ** -15)
    data = m.encode(values)
    assert len(data) == 64
    got = m.decode(data, decode_choices=False)
    assert all(got[k] == v for k, v in values.items())
    named = m.decode(data)
    assert (str(named["PT_STATUS_0"]), str(named["PT_STATUS_1"]), str(named["PT_STATUS_2"])) == \
        ("ok", "behind", "outside")
