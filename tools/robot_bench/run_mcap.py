"""Export a run folder (make run, make run-can-vm's run/) to MCAP, for Foxglove Studio and
PlotJuggler: RUN/run.mcap.

usage: robot-bench mcap RUN_DIR [--out FILE]      (make mcap RUN=out/<run>; make run MCAP=1)

Every channel is self-describing: JSON messages (message encoding "json") with a JSON Schema
(schema encoding "jsonschema") whose properties name every field with its unit. One message per
CSV row, fields = the CSV's columns (numbers; integer columns as integers), log and publish time
= the row's time on the run's own time base (ns since the run's first period):
  /joint_states   ctl.csv: what the controller measured (qm*_rad, qd*_rad_s) and its reference
                  (q_d*_rad) per cycle; time t_s
  /commands       ctl.csv: the command it sent (u1, u2, mode1, mode2); time t_s
  /plant_truth    plant.csv: the simulator's true state and sensor words; time t_s
  /timing         timing.csv: the cycle's timing record (docs/timing-format.md); time t_sched_ns
  /faults         ctl.csv: fault bits, fresh, missed per cycle; time t_s
  /lcm/<CHANNEL>  lcm.log (LCMLOG=1 runs only): every LCM message decoded with the generated types
                  (BUILD/gen/py), unsigned wire fields as unsigned (docs/wire.md); time = the
                  logger's receive time minus its first event's
Message sequence = the row's index. A file that is absent is no channel; ctl.csv is required.
Exit status: 0 written, 1 the run folder cannot be read, 2 bad usage.
"""
import json
import os
import sys

import numpy as np
from robot_bench.timing.runfiles import read_csv_columns
from robot_bench import options
import lcm
from mcap.writer import Writer

NAME = "mcap"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

VERSION = "robot-bench run_mcap 1"
PROFILE = ""  # no ROS profile: plain JSON channels

# topic -> (CSV file, time column, time scale to ns, columns: None = all, else a prefix filter)
CHANNELS = (
    ("/joint_states", "ctl.csv", "t_s", 1e9,
     ("t_s", "cycle", "state_seq", "q_d1_rad", "q_d2_rad", "qm1_rad", "qm2_rad", "qd1_rad_s",
      "qd2_rad_s")),
    ("/commands", "ctl.csv", "t_s", 1e9, ("t_s", "cycle", "u1", "u2", "mode1", "mode2")),
    ("/plant_truth", "plant.csv", "t_s", 1e9, None),
    ("/timing", "timing.csv", "t_sched_ns", 1.0, None),
    ("/faults", "ctl.csv", "t_s", 1e9, ("t_s", "cycle", "fault", "fresh", "missed")),
)
UNITS = {"_rad_s": "rad/s", "_rad": "rad", "_nm": "N m", "_ns": "ns", "_s": "s", "_m": "m",
         "_n": "N", "_a": "A", "_counts": "counts", "_gray": "Gray-coded word", "_raw": "ADC counts"}
DESCRIPTION = {"u1": "joint 1 command (V, N m or rad/s by mode1)",
               "u2": "joint 2 command (V, N m or rad/s by mode2)",
               "mode1": "wire_mode_t of joint 1 (0 off, 1 voltage, 2 torque, 3 velocity)",
               "mode2": "wire_mode_t of joint 2", "fault": "controller fault bits",
               "fresh": "1 when the cycle used a new state", "missed": "states missed so far",
               "overrun": "1 when the cycle finished after the next deadline",
               "skipped": "periods skipped before this cycle", "cycle": "control period index"}


class ExportError(Exception):
    pass


def describe(col):
    if col in DESCRIPTION:
        return DESCRIPTION[col]
    for suf, unit in UNITS.items():
        if col.endswith(suf):
            return f"{col} ({unit})"
    return col


def read_csv(path):
    """(column names, 2-D float array) of a CSV with a header row (timing.runfiles)."""
    try:
        return read_csv_columns(path)
    except ValueError as e:
        raise ExportError(str(e)) from None


def schema_of(topic, cols, ints):
    return {"title": "robot_bench" + topic.replace("/", "."), "type": "object",
            "properties": {c: {"type": "integer" if c in ints else "number",
                               "description": describe(c)} for c in cols}}


def csv_messages(header, data, cols, tcol, scale):
    """[(log_time_ns, dict)] of the rows; integer-valued columns as int."""
    idx = [header.index(c) for c in cols]
    ints = {c for c, i in zip(cols, idx) if data.size and np.all(data[:, i] == np.round(data[:, i]))
            and not c.endswith(("_rad", "_s", "_m", "_n", "_nm", "_a")) and c not in ("u1", "u2")}
    ti = header.index(tcol)
    out = []
    for row in data:
        msg = {c: (int(row[i]) if c in ints else float(row[i])) for c, i in zip(cols, idx)}
        out.append((int(round(row[ti] * scale)), msg))
    return out, ints


# ---------------------------------------------------------------- LCM (lcm.log)
# Unsigned fields of the wire types (msgs/wire.h) carried in LCM's signed types with the same bits
# (docs/wire.md): type name -> {field: bits}.
UNSIGNED = {"joint_cmd_t": {"seq": 32, "crc": 32},
            "joint_state_t": {"seq": 32, "cmd_seq": 32, "enc_gray": 16, "status": 16, "crc": 32},
            "status_t": {"seq": 32, "fault_bits": 32, "rx_count": 32, "rx_errors": 32,
                         "deadline_misses": 32, "crc": 32},
            "timing_t": {"seq": 32, "cmd_seq": 32, "wake_latency_ns": 32, "compute_ns": 32,
                         "rtt_ns": 32, "crc": 32}}


def as_unsigned(v, bits):
    """A signed LCM integer (or list of them) as the unsigned wire value with the same bits."""
    if isinstance(v, (list, tuple)):
        return [as_unsigned(x, bits) for x in v]
    return int(v) & ((1 << bits) - 1)


def lcm_fields(msg):
    """The decoded LCM message as a dict, unsigned wire fields as unsigned."""
    name = type(msg).__name__
    d = {}
    for f in msg.__slots__:
        v = getattr(msg, f)
        if isinstance(v, (list, tuple)):
            v = [x for x in v]
        bits = UNSIGNED.get(name, {}).get(f)
        d[f] = as_unsigned(v, bits) if bits else v
    return d


def lcm_types(gen_py):
    """{fingerprint: class} of the generated robot types."""
    robot = options.lcm_types(gen_py)
    types = [getattr(robot, n) for n in UNSIGNED if hasattr(robot, n)]
    return {t._get_packed_fingerprint(): t for t in types}


def lcm_messages(path, gen_py):
    """{channel: [(log_time_ns, dict)]} of an lcm-logger log (lcm.EventLog); messages of an
    unknown type (LCM_SELF_TEST) carry their size only."""
    types = lcm_types(gen_py)
    out, t0 = {}, None
    log = lcm.EventLog(path, "r")
    try:
        for ev in log:
            t0 = ev.timestamp if t0 is None else t0
            t = types.get(ev.data[:8])
            msg = lcm_fields(t.decode(ev.data)) if t else {"bytes": len(ev.data)}
            out.setdefault(ev.channel, []).append((int(ev.timestamp - t0) * 1000, msg))
    finally:
        log.close()
    return out


def lcm_schema(channel, msgs):
    props = {}
    for k, v in msgs[0][1].items():
        if isinstance(v, list):
            item = "integer" if all(isinstance(x, int) for x in v) else "number"
            props[k] = {"type": "array", "items": {"type": item}}
        else:
            props[k] = {"type": "integer" if isinstance(v, int) else "number"}
    return {"title": f"robot_bench.lcm.{channel}", "type": "object", "properties": props}


# ---------------------------------------------------------------- export
def collect(run, gen_py):
    """[(topic, schema, [(log_time_ns, message)])] of the run folder."""
    if not os.path.isfile(os.path.join(run, "ctl.csv")):
        raise ExportError(f"{run}: no ctl.csv (not a run folder)")
    cache, chans = {}, []
    for topic, fname, tcol, scale, cols in CHANNELS:
        path = os.path.join(run, fname)
        if not os.path.isfile(path):
            continue
        if fname not in cache:
            cache[fname] = read_csv(path)
        header, data = cache[fname]
        use = [c for c in (cols or header) if c in header]
        if tcol not in header:
            raise ExportError(f"{path}: no column {tcol}")
        msgs, ints = csv_messages(header, data, use, tcol, scale)
        chans.append((topic, schema_of(topic, use, ints), msgs))
    lcm_log = os.path.join(run, "lcm.log")
    if os.path.isfile(lcm_log):
        for ch, msgs in sorted(lcm_messages(lcm_log, gen_py).items()):
            chans.append((f"/lcm/{ch}", lcm_schema(ch, msgs), msgs))
    return chans


def export(run, out, gen_py):
    """Writes the MCAP file; returns {topic: message count}."""
    chans = collect(run, gen_py)
    counts = {}
    tmp = out + ".tmp"
    with open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile=PROFILE, library=VERSION)
        for topic, schema, msgs in chans:
            sid = w.register_schema(name=schema["title"], encoding="jsonschema",
                                    data=json.dumps(schema).encode())
            cid = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            for seq, (t, m) in enumerate(msgs):
                w.add_message(channel_id=cid, log_time=t, publish_time=t, sequence=seq,
                              data=json.dumps(m).encode())
            counts[topic] = len(msgs)
        w.finish()
    os.replace(tmp, out)
    return counts


def main(argv=None):
    ap = options.parser(NAME, description="export a run folder to MCAP (Foxglove, PlotJuggler)")
    ap.add_argument("run")
    ap.add_argument("--out", default=None, help="default: RUN/run.mcap")
    options.add_build(ap, help="for BUILD/gen/py (the LCM types)")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.run):
        print(f"run_mcap: {a.run}: no such run folder", file=sys.stderr)
        return 2
    out = a.out or os.path.join(a.run, "run.mcap")
    gen_py = os.path.join(TOP, a.build, "gen", "py")
    try:
        counts = export(a.run, out, gen_py)
    except (ExportError, OSError, ValueError, ImportError) as e:
        print(f"run_mcap: {e}", file=sys.stderr)
        return 1
    print(f"run_mcap: {out}: " + ", ".join(f"{t} {n}" for t, n in counts.items()))
    return 0

