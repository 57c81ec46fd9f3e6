"""The regression guard's verdicts (robot-bench bench-check compare) and the cycle breakdown's
arithmetic (robot-bench bench cycle_part_costs), on made-up figures: no measurement, < 1 s.

Bounds: the limit is 10 % growth, so 109 over a baseline of 100 passes and 111 fails (1 % away
from the limit on each side, far beyond float rounding of the ratio); a baseline row that is no
longer measured fails; a shrunk or new row is reported but passes; a row the machine cannot
measure is skipped, and fails with CI=true (as any skip does in tools/run_tests.sh).
The cycle parts: every part is the sum of the inclusive costs of the functions its regexes
name (with the sign of the term), and link_other is what the named link parts leave of link.
"""
import os

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
from robot_bench import bench
from robot_bench import bench_check


def verdicts(base, got, missing=None, limit=0.10):
    fails, _ = bench_check.compare(base, got, missing or {}, limit)
    return fails


def test_growth_within_limit_passes_beyond_fails(capsys):
    assert verdicts({"a": {"instr": 100.0}}, {"a": {"instr": 109.0}}) == []
    fails = verdicts({"a": {"instr": 100.0}}, {"a": {"instr": 111.0}})
    assert len(fails) == 1 and fails[0].startswith("a instr")


def test_vanished_row_fails_new_and_shrunk_rows_pass(capsys):
    assert len(verdicts({"gone": {"instr": 5.0}}, {})) == 1
    assert verdicts({"a": {"instr": 100.0}}, {"a": {"instr": 50.0}, "b": {"instr": 1.0}}) == []
    out = capsys.readouterr().out
    assert "shrank" in out and "new row" in out


def test_unmeasurable_row_skips_unless_ci(capsys, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    assert verdicts({"c": {"instr": 1.0}}, {}, {"c": "unshare not available"}) == []
    monkeypatch.setenv("CI", "true")
    assert len(verdicts({"c": {"instr": 1.0}}, {}, {"c": "unshare not available"})) == 1


def test_cycle_parts_partition_the_link():
    incl = {"main": 10000, "app_step": 1000, "link_send_cmd": 900, "link_recv_state": 2100,
            "e2e_crc32": 800, "robot_joint_cmd_t_encode": 100, "robot_joint_state_t_decode": 200,
            "robot_joint_state_t_decode_cleanup": 5, "lcm_publish": 300, "lcm_handle": 1500,
            "on_state": 600, "recv_thread": 50, "recorder_next": 7, "writer": 9,
            "__robot_joint_cmd_t_encode_array": 90}  # nested in encode: not counted twice
    p = bench.cycle_part_costs(incl)
    assert p["law"] == 1000 and p["loop"] == 10000 and p["link"] == 3000
    assert p["encode_decode"] == 305
    assert p["lcm"] == 300 + 1500 - (200 + 5 + 600)
    assert p["link_other"] == 3000 - 800 - 305 - 995
    assert p["logging"] == 7 and p["logging_writer"] == 9 and p["lcm_rx_thread"] == 50
