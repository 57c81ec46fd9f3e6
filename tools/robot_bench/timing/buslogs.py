"""Timing from bus logs: candump -L logs, lcm-logger logs and bus_load.json.

candump -L (can-utils, "log file" format), one frame per line:
    (1700000000.123456) vcan0 123#11223344        classic frame, 11-bit id, 4 data bytes
    (1700000000.124456) vcan0 1ABCDE01#           29-bit id (8 hex digits), no data
    (1700000000.125456) vcan0 123#R               remote frame
    (1700000000.126456) can0 123##1001122         CAN FD: "##", a flags nibble, then data
Bus load of classic frames is estimated from the frame lengths at the stated bitrate, as a range:
no bit stuffing (lower bound) to worst-case stuffing (upper bound). Bits per frame (ISO 11898-1,
including the 3-bit intermission): 47 + 8 n for 11-bit ids, 67 + 8 n for 29-bit ids; worst-case
stuff bits floor((34 + 8 n - 1) / 4) resp. floor((54 + 8 n - 1) / 4). A vcan interface has no
bitrate; the estimate then says what the load WOULD be on a real bus at that bitrate.

Frames are read with python-can (can.io.CanutilsLogReader), lcm-logger logs with lcm.EventLog
(the receive timestamp in us on the logger's clock): per-channel message counts, mean rates and
inter-arrival times.
"""
import io
import os
import re

import numpy as np

from . import stats
import can
import lcm

# candump -d writes this line when its socket overflowed (frames lost to the log, not the bus)
_DROPCOUNT = re.compile(r"^DROPCOUNT: dropped (\d+) CAN frames? on ")


def candump_dropped(line):
    """Frames a `candump -d` DROPCOUNT line says its socket dropped; None for any other line."""
    m = _DROPCOUNT.match(line.strip())
    return int(m.group(1)) if m else None


class BusLogFormatError(ValueError):
    pass


def candump_line(line):
    """One `candump -L` frame line as a can.Message, parsed by python-can's CanutilsLogReader
    (classic, FD, remote and error frames; 29-bit ids by their 8 hex digits). Raises
    BusLogFormatError when python-can cannot read it."""
    try:
        msgs = list(can.io.CanutilsLogReader(io.StringIO(line)))
    except (ValueError, IndexError) as e:
        raise BusLogFormatError(f"not a candump -L line: {line.strip()!r} ({e})") from None
    if len(msgs) != 1:
        raise BusLogFormatError(f"not a candump -L line: {line.strip()!r}")
    return msgs[0]


def iter_candump(lines):
    """(line number, can.Message or None, frames dropped or None, error text or None) for every
    non-blank line of a candump -L log: a frame, a `candump -d` DROPCOUNT line, or an error."""
    for lineno, line in enumerate(lines, 1):
        if not line.strip():
            continue
        n_drop = candump_dropped(line)
        if n_drop is not None:
            yield lineno, None, n_drop, None
            continue
        try:
            yield lineno, candump_line(line), None, None
        except BusLogFormatError as e:
            yield lineno, None, None, str(e)


def parse_candump(path):
    """Returns {"t_us": int64 array, "id": int array, "ext": bool array, "dlc": int array,
    "fd": bool array, "iface": set, "monitor_dropped": frames candump -d said its socket dropped}.
    Raises BusLogFormatError on a line that is neither candump -L nor a DROPCOUNT line."""
    t, ids, ext, dlc, fd, ifaces = [], [], [], [], [], set()
    dropped = 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for lineno, m, n_drop, err in iter_candump(f):
            if err:
                raise BusLogFormatError(f"{path}:{lineno}: {err}")
            if m is None:
                dropped += n_drop
                continue
            t.append(int(round(m.timestamp * 1e6)))
            ids.append(m.arbitration_id)
            ext.append(m.is_extended_id)
            fd.append(m.is_fd)
            dlc.append(0 if m.is_remote_frame else len(m.data))
            ifaces.add(str(m.channel))
    if not t:
        raise BusLogFormatError(f"{path}: no frames")
    return {"t_us": np.array(t, dtype=np.int64), "id": np.array(ids), "ext": np.array(ext),
            "dlc": np.array(dlc), "fd": np.array(fd), "iface": ifaces, "monitor_dropped": dropped}


def can_frame_bits(dlc, ext):
    """(bits without stuffing, bits with worst-case stuffing) of classic CAN frames."""
    dlc = np.asarray(dlc)
    ext = np.asarray(ext, dtype=bool)
    base = np.where(ext, 67, 47) + 8 * dlc
    stuffable = np.where(ext, 54, 34) + 8 * dlc
    return base, base + (stuffable - 1) // 4


def candump_summary(path, bitrate_bps):
    fr = parse_candump(path)
    t = fr["t_us"]
    span_us = int(t[-1] - t[0])
    out = {"source": path, "frames": int(t.size), "interfaces": sorted(fr["iface"]),
           "span_s": span_us / 1e6, "fd_frames": int(np.count_nonzero(fr["fd"])),
           "bitrate_bps": bitrate_bps, "monitor_dropped": fr["monitor_dropped"],
           "inter_frame_ns": stats.summarize(np.diff(np.sort(t)) * 1000) if t.size > 1 else None,
           "per_id": {}}
    for cid in np.unique(fr["id"]):
        tt = np.sort(t[fr["id"] == cid])
        out["per_id"][f"0x{int(cid):X}"] = {
            "frames": int(tt.size),
            "period_ns": stats.summarize(np.diff(tt) * 1000) if tt.size > 1 else None}
    classic = ~fr["fd"]
    if span_us > 0 and np.any(classic):
        lo, hi = can_frame_bits(fr["dlc"][classic], fr["ext"][classic])
        out["load_pct_range"] = [100.0 * float(lo.sum()) / (bitrate_bps * span_us / 1e6),
                                 100.0 * float(hi.sum()) / (bitrate_bps * span_us / 1e6)]
    else:
        out["load_pct_range"] = None
    return out


# an lcm-logger record: sync word, event number, timestamp, channel and data lengths (4+8+8+4+4)
LCM_RECORD_HEADER = 28


def parse_lcm_log(path):
    """Returns {channel: int64 array of receive timestamps in us}, read with lcm.EventLog (the
    lcm wheel's reader of lcm-logger logs). Raises BusLogFormatError when it cannot read it."""
    chans = {}
    try:
        log = lcm.EventLog(path, "r")
    except (IOError, OSError, ValueError) as e:
        raise BusLogFormatError(f"{path}: not an lcm-logger log ({e})") from None
    used = 0
    try:
        for ev in log:
            chans.setdefault(ev.channel, []).append(ev.timestamp)
            used += LCM_RECORD_HEADER + len(ev.channel.encode()) + len(ev.data)
        size = log.size()
    except (IOError, OSError, ValueError) as e:
        raise BusLogFormatError(f"{path}: unreadable event ({e})") from None
    finally:
        log.close()
    # EventLog skips bytes it cannot read (it searches for the next record's sync word): any byte
    # that is not part of an event it returned is damage
    if used != size:
        raise BusLogFormatError(f"{path}: {size - used} bytes are no event (truncated or damaged)")
    if not chans:
        raise BusLogFormatError(f"{path}: no events")
    return {c: np.array(v, dtype=np.int64) for c, v in chans.items()}


def lcm_summary(path):
    """Per channel: messages, span_s (first to last receive), rate_hz = (messages - 1) / span_s
    (the mean rate over the channel's own span; None below 2 messages or for a zero span) and the
    inter-arrival summary; span_s of the whole log (first to last event of any channel)."""
    chans = parse_lcm_log(path)
    first = min(int(t.min()) for t in chans.values())
    last = max(int(t.max()) for t in chans.values())

    def one(t):
        span_us = int(t.max() - t.min())
        return {"messages": int(t.size), "span_s": span_us / 1e6,
                "rate_hz": (t.size - 1) / (span_us / 1e6) if t.size > 1 and span_us > 0 else None,
                "inter_arrival_ns": stats.summarize(np.diff(np.sort(t)) * 1000)
                if t.size > 1 else None}
    return {"source": path, "span_s": (last - first) / 1e6,
            "channels": {c: one(t) for c, t in sorted(chans.items())}}


def find_in_run(run_dir):
    """Bus-related files of a run folder by their documented names (None when absent)."""
    def f(name):
        p = os.path.join(run_dir, name)
        return p if os.path.isfile(p) else None
    return {"bus_load": f("bus_load.json"), "candump": f("candump.log"), "lcm_log": f("lcm.log")}
