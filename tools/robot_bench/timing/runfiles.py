"""Reading a run folder's timing.csv and timing-meta.json (format: docs/timing-format.md).

Every problem with the input raises TimingFormatError with the file, line and column, so the CLI
can print it and exit 2.
"""
import io
import json
import os

import numpy as np

COLUMNS = ("cycle", "t_sched_ns", "wake_latency_ns", "compute_ns", "state_age_ns", "rtt_ns",
           "up_ns", "sim_ns", "down_ns", "overrun", "skipped")
# Columns where -1 means "unknown / not received"; any other negative value is invalid.
MAY_BE_UNKNOWN = ("state_age_ns", "rtt_ns", "up_ns", "sim_ns", "down_ns")
NON_NEGATIVE = ("cycle", "t_sched_ns", "compute_ns", "skipped")

META_REQUIRED = {"period_ns": int, "priority": int, "sched_fifo": bool, "mlockall": bool,
                 "transport": str, "kernel": str, "preempt_rt": bool, "cpus": int,
                 "loadavg": list, "scenario": str, "start_utc": str}


class TimingFormatError(ValueError):
    """Input file missing, unreadable or not in the documented format."""


def whole_lines(text):
    """The lines of a streamed CSV (msgs/host/recorder.h): a last line without its '\\n' is the
    row a crash cut inside one write and is dropped."""
    lines = text.splitlines()
    if lines and not text.endswith("\n"):
        lines.pop()
    return lines


def read_csv_columns(path):
    """(column names, 2-D float array) of a CSV with one header row, a last line cut by a crash
    dropped. Raises OSError for a missing file, ValueError for a ragged or non-numeric body."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = whole_lines(f.read())
    names = lines[0].strip().split(",") if lines else []
    if not names or names == [""]:
        raise ValueError(f"{path}: no header row")
    if len(lines) < 2:
        return names, np.zeros((0, len(names)))
    data = np.loadtxt(io.StringIO("\n".join(lines[1:])), delimiter=",", ndmin=2)
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} fields per row, {len(names)} names")
    return names, data


def read_run_csv(path):
    """A run folder's CSV (ctl.csv, plant.csv, ...) as a numpy structured array with the header's
    names, a cut last line dropped; None when the file is missing or has no whole row."""
    if not os.path.isfile(path):
        return None
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = whole_lines(f.read())
    if len(lines) < 2:
        return None
    return np.atleast_1d(np.genfromtxt(io.StringIO("\n".join(lines)), delimiter=",", names=True))


def load_timing_csv(path):
    """Returns {column: int64 array} for every column of the file (extra columns included).
    Checks: the required header names, integer fields, field count per line, at least one row,
    cycle strictly increasing, t_sched_ns non-decreasing, overrun in {0,1}, the ranges above."""
    if not os.path.isfile(path):
        raise TimingFormatError(f"{path}: no such file")
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    lines = whole_lines(text)
    if not lines or not lines[0].strip():
        raise TimingFormatError(f"{path}: empty file (expected the header line "
                                f"'{','.join(COLUMNS)}')")
    header = [h.strip() for h in lines[0].split(",")]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise TimingFormatError(f"{path}: header lacks column(s) {', '.join(missing)}; "
                                f"expected '{','.join(COLUMNS)}'")
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise TimingFormatError(f"{path}: duplicate column(s) {', '.join(dup)}")
    body = [ln for ln in lines[1:] if ln.strip()]
    if not body:
        raise TimingFormatError(f"{path}: header only, no cycles")
    try:
        data = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", dtype=np.int64, ndmin=2)
        if data.shape[1] != len(header):
            raise ValueError
    except ValueError:
        _raise_first_bad_line(path, lines, header)
        raise  # not reached: _raise_first_bad_line always raises
    cols = {h: data[:, i] for i, h in enumerate(header)}
    _check_ranges(path, cols)
    return cols


def _raise_first_bad_line(path, lines, header):
    for lineno, ln in enumerate(lines[1:], 2):
        if not ln.strip():
            continue
        fields = ln.split(",")
        if len(fields) != len(header):
            raise TimingFormatError(f"{path}:{lineno}: {len(fields)} fields, header has "
                                    f"{len(header)}")
        for name, val in zip(header, fields):
            try:
                int(val.strip())
            except ValueError:
                raise TimingFormatError(f"{path}:{lineno}: column {name}: {val.strip()!r} is "
                                        "not an integer") from None
    raise TimingFormatError(f"{path}: not parseable as integer CSV")


def _check_ranges(path, cols):
    def bad(name, mask, what):
        i = int(np.flatnonzero(mask)[0])
        raise TimingFormatError(f"{path}:{i + 2}: column {name}: {int(cols[name][i])} {what}")

    for name in NON_NEGATIVE:
        if np.any(cols[name] < 0):
            bad(name, cols[name] < 0, "is negative")
    for name in MAY_BE_UNKNOWN:
        if np.any(cols[name] < -1):
            bad(name, cols[name] < -1, "is negative (only -1 = unknown is allowed)")
    ov = cols["overrun"]
    if np.any((ov != 0) & (ov != 1)):
        bad("overrun", (ov != 0) & (ov != 1), "is not 0 or 1")
    if cols["cycle"].size > 1:
        d = np.diff(cols["cycle"])
        if np.any(d <= 0):
            bad("cycle", np.concatenate(([False], d <= 0)), "does not increase")
        d = np.diff(cols["t_sched_ns"])
        if np.any(d < 0):
            bad("t_sched_ns", np.concatenate(([False], d < 0)), "goes backwards")


def load_meta(path):
    """timing-meta.json as a dict, with the documented keys and types checked."""
    if not os.path.isfile(path):
        raise TimingFormatError(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8") as f:
            meta = json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise TimingFormatError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(meta, dict):
        raise TimingFormatError(f"{path}: top level is not an object")
    for key, typ in META_REQUIRED.items():
        if key not in meta:
            raise TimingFormatError(f"{path}: missing key {key!r}")
        v = meta[key]
        ok = isinstance(v, typ) and not (typ is int and isinstance(v, bool))
        if not ok:
            raise TimingFormatError(f"{path}: key {key!r} should be {typ.__name__}, got {v!r}")
    if meta["period_ns"] <= 0:
        raise TimingFormatError(f"{path}: period_ns must be positive, got {meta['period_ns']}")
    la = meta["loadavg"]
    if len(la) != 3 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in la):
        raise TimingFormatError(f"{path}: loadavg must be [1min, 5min, 15min] numbers, got {la!r}")
    return meta


def load_json_optional(path):
    """A JSON file if present (None if absent); TimingFormatError if present but invalid."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise TimingFormatError(f"{path}: not valid JSON: {e}") from None
