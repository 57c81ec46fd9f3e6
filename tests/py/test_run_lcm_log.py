"""`make run LCMLOG=1` (robot-bench run --lcm-log 1): lcm-logger records the run's LCM traffic into
RUN/lcm.log and the timing report has its section.

One short real-time run of the main job (1 s, Problem 8.11, no cyclictest baseline), exactly as
`make run DURATION=1 LCMLOG=1 BASELINE=0` starts it. As root, run.py re-executes itself inside a
private network namespace (unshare -n, lo only) and starts the logger there, so the traffic never
leaves loopback; not root and no multicast route: run.py says so and exits 2 -> skip (CI=true:
fail).

The log is read with the lcm wheel's own reader (lcm.EventLog), independent of the report's
parser (tools/robot_bench/timing/buslogs.py), and every count is compared with what the two processes say
they sent or received (controller-stats.json, sim-stats.json, timing.csv):
  - channels: exactly ROBOT_CMD, ROBOT_STATE, ROBOT_STATUS, ROBOT_TIMING, plus LCM_SELF_TEST (the
    LCM library's udpm self test); nothing else can be on a private namespace;
  - ROBOT_TIMING: one per executed real-time cycle, like ROBOT_CMD;
  - ROBOT_CMD: one per executed cycle (timing.csv rows; the controller sends one command per
    cycle), ROBOT_STATE: host_sim's states_sent, ROBOT_STATUS: the controller's link.sent minus its
    commands and timing records (the 10 Hz heartbeat). Bound: never more than sent, at most 1 % fewer (a datagram
    dropped by a full socket buffer on a loaded machine; on an idle one all arrive: measured 0
    lost). The commands must also equal host_sim's commands_received within the same bound;
  - pace: ROBOT_CMD and ROBOT_STATE inter-arrival p50 within 10 % of the 1 ms period (the
    median is robust to a stock kernel's wake-up tail; measured 1000 us), ROBOT_STATUS p50 within
    10 % of 100 ms;
  - report: summary.json's lcm_log channel counts equal the EventLog counts exactly (same file),
    its rate_hz equals (n - 1) / span of the EventLog timestamps to 1e-9 relative (the same
    arithmetic), and report.md has the section with one row per channel and its count.
Runtime ~5 s.
"""
import json
import os
import re

import pytest

DURATION_S = 1.0
PERIOD_US = 1000


@pytest.fixture(scope="module")
def run(main_job):
    lcm = pytest.importorskip("lcm")
    out = main_job(DURATION_S, "--lcm-log", "1")
    log = lcm.EventLog(os.path.join(out, "lcm.log"), "r")
    ts = {}
    for ev in log:
        ts.setdefault(ev.channel, []).append(ev.timestamp)
    log.close()
    return out, ts


def load(run_dir, name):
    with open(os.path.join(run_dir, name)) as f:
        return json.load(f)


def within_loss(got, sent):
    """got <= sent and at most 1 % (and at least 1 message of slack) fewer: see the header."""
    return sent - max(1, sent // 100) <= got <= sent


def test_channels(run):
    out, ts = run
    want = {"ROBOT_CMD", "ROBOT_STATE", "ROBOT_STATUS", "ROBOT_TIMING"}
    assert want <= set(ts), sorted(ts)
    assert set(ts) - want <= {"LCM_SELF_TEST"}, sorted(ts)  # nothing else on a private netns


def test_counts_match_what_was_sent(run):
    out, ts = run
    c, s = load(out, "controller-stats.json"), load(out, "sim-stats.json")
    with open(os.path.join(out, "timing.csv")) as f:
        cycles = sum(1 for ln in f if ln.strip()) - 1
    assert cycles == c["cycles"] and cycles > 0.5 * DURATION_S * 1000  # the run really ran
    n = {ch: len(v) for ch, v in ts.items()}
    assert within_loss(n["ROBOT_CMD"], cycles), (n, cycles)
    assert within_loss(n["ROBOT_CMD"], s["commands_received"]) or \
        within_loss(s["commands_received"], n["ROBOT_CMD"]), (n, s["commands_received"])
    assert within_loss(n["ROBOT_STATE"], s["states_sent"]), (n, s["states_sent"])
    # one timing record per real-time cycle (docs/wire.md ROBOT_TIMING)
    assert within_loss(n["ROBOT_TIMING"], cycles), (n, cycles)
    # link.sent counts every message the controller published: commands, timing records, heartbeats
    heartbeats = c["link"]["sent"] - cycles * 2
    # 10 Hz over the run: 1 s -> about 10 (the first after 0.1 s)
    assert 0.5 * DURATION_S * 10 <= heartbeats <= 2 * DURATION_S * 10 + 1, heartbeats
    assert within_loss(n["ROBOT_STATUS"], heartbeats), (n, heartbeats)


def p50(v):
    d = sorted(b - a for a, b in zip(v, v[1:]))
    return d[(len(d) + 1) // 2 - 1]  # nearest rank: x(ceil(N/2))


def test_pace(run):
    _, ts = run
    for ch in ("ROBOT_CMD", "ROBOT_STATE"):
        assert abs(p50(ts[ch]) - PERIOD_US) <= 0.1 * PERIOD_US, (ch, p50(ts[ch]))
    assert abs(p50(ts["ROBOT_STATUS"]) - 100_000) <= 10_000, p50(ts["ROBOT_STATUS"])


def test_report_section(run):
    out, ts = run
    lc = load(out, "summary.json")["extras"]["lcm_log"]
    assert {ch: v["messages"] for ch, v in lc["channels"].items()} == \
        {ch: len(v) for ch, v in ts.items()}
    for ch, v in ts.items():
        if len(v) > 1:
            want = (len(v) - 1) / ((max(v) - min(v)) / 1e6)
            assert abs(lc["channels"][ch]["rate_hz"] - want) <= 1e-9 * want, ch
    with open(os.path.join(out, "report.md")) as f:
        md = f.read()
    sec = md.split("## LCM channels (lcm-logger log)", 1)
    assert len(sec) == 2, "no LCM section in report.md"
    body = sec[1].split("\n## ", 1)[0]
    for ch, v in ts.items():
        assert re.search(rf"^\| {ch} \| {len(v)} \| ", body, re.M), ch
        assert re.search(rf"^\| {ch} inter-arrival \| {len(v) - 1} \| ", body, re.M), ch
    with open(os.path.join(out, "lcm-logger.log")) as f:
        assert "Logger exiting" in f.read()  # stopped by SIGINT, closed its log cleanly
