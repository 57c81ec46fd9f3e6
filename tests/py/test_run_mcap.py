"""robot-bench mcap (`make run MCAP=1`, `make mcap RUN=...`): the run folder as MCAP, read back
with the mcap package's own reader and compared with the run's CSVs and lcm.log.

One short real-time run of the main job (0.5 s, Problem 8.11, LCMLOG=1 MCAP=1, no baseline), as
conftest.py main_job starts it (as root inside a private network namespace; not root and no
multicast route: skip, CI=true: fail). Then, every comparison against files read here with the
csv module and lcm.EventLog, not with the exporter's readers:
  - the channels are exactly /joint_states, /commands, /plant_truth, /timing, /faults and one
    /lcm/<channel> per channel of lcm.log; each has a jsonschema schema whose properties are the
    keys of every one of its messages (self-describing, as Foxglove and PlotJuggler need);
  - every CSV channel has one message per CSV row, its fields equal the row's values (exactly:
    %.17g and %.9g round-trip through JSON's repr of a double), its log time is the row's time
    column in ns, non-decreasing, and its sequence numbers are 0..n-1;
  - every /lcm channel has as many messages as lcm.log has events on it, log times
    non-decreasing; the unsigned wire fields (docs/wire.md) decode as unsigned: ROBOT_STATE's
    enc_gray in [0, 65535], every seq, crc and status >= 0.
"""
import csv
import json
import os

import pytest

CSV_TOPICS = {"/joint_states": ("ctl.csv", "t_s", 1e9), "/commands": ("ctl.csv", "t_s", 1e9),
              "/plant_truth": ("plant.csv", "t_s", 1e9), "/timing": ("timing.csv", "t_sched_ns", 1),
              "/faults": ("ctl.csv", "t_s", 1e9)}


@pytest.fixture(scope="module")
def run(main_job):
    lcm = pytest.importorskip("lcm")
    reader = pytest.importorskip("mcap.reader")
    out = main_job(0.5, "--lcm-log", "1", "--mcap", "1")
    events = {}
    log = lcm.EventLog(os.path.join(out, "lcm.log"), "r")
    for ev in log:
        events[ev.channel] = events.get(ev.channel, 0) + 1
    log.close()
    chans = {}
    with open(os.path.join(out, "run.mcap"), "rb") as f:
        rd = reader.make_reader(f)
        summary = rd.get_summary()
        for schema, ch, m in rd.iter_messages(log_time_order=False):
            c = chans.setdefault(ch.topic, {"schema": schema, "msgs": []})
            c["msgs"].append((m.log_time, m.sequence, json.loads(m.data)))
    return out, events, chans, summary


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_channels_and_schemas(run):
    _, events, chans, summary = run
    assert set(chans) == set(CSV_TOPICS) | {f"/lcm/{c}" for c in events}
    for topic, c in chans.items():
        assert c["schema"].encoding == "jsonschema", topic
        props = set(json.loads(c["schema"].data)["properties"])
        for _, _, m in c["msgs"]:
            assert set(m) == props, topic
    counts = summary.statistics.channel_message_counts
    assert {summary.channels[k].topic: v for k, v in counts.items()} == \
        {t: len(c["msgs"]) for t, c in chans.items()}


def test_csv_channels_equal_the_csvs(run):
    out, _, chans, _ = run
    for topic, (fname, tcol, scale) in CSV_TOPICS.items():
        want = rows(os.path.join(out, fname))
        msgs = chans[topic]["msgs"]
        assert len(msgs) == len(want), topic
        assert [s for _, s, _ in msgs] == list(range(len(want))), topic
        times = [t for t, _, _ in msgs]
        assert times == sorted(times), topic
        for (t, _, m), row in zip(msgs, want):
            assert t == round(float(row[tcol]) * scale), (topic, row)
            for k, v in m.items():
                assert v == float(row[k]), (topic, k, row)


def test_lcm_channels_counts_and_unsigned(run):
    _, events, chans, _ = run
    for ch, n in events.items():
        msgs = chans[f"/lcm/{ch}"]["msgs"]
        assert len(msgs) == n, ch
        times = [t for t, _, _ in msgs]
        assert times == sorted(times), ch
    states = [m for _, _, m in chans["/lcm/ROBOT_STATE"]["msgs"]]
    assert states, "no ROBOT_STATE"
    for m in states:
        assert all(0 <= g <= 0xFFFF for g in m["enc_gray"]), m
        assert m["seq"] >= 0 and m["cmd_seq"] >= 0 and m["crc"] >= 0 and m["status"] >= 0, m
