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
    assert len(fd.messages) == 14  # CMD and STATE for 1, 3, 4 joints; CMD_A, STATE_A for 1..4
    for m in fd.messages:
        assert m.is_fd and not m.is_extended_frame
        assert m.length in (12, 16, 20, 24, 32, 48, 64)
        assert m.frame_id not in classic_ids
        assert (m.frame_id & 0xFF) not in {i & 0xFF for i in classic_ids}
    assert len({m.frame_id & 0xFF for m in fd.messages}) == 14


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
