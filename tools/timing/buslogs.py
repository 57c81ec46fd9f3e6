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

lcm-logger event log (big-endian records): uint32 magic 0xEDA1DA01, int64 event number, int64
timestamp (us, logger's clock at receive), int32 channel length, int32 data length, channel,
data. Gives per-channel message counts, mean rates and inter-arrival times.
"""
import os
import re
import struct

import numpy as np

from . import stats

# candump -d writes this line when its socket overflowed (frames lost to the log, not the bus)
_DROPCOUNT = re.compile(r"^DROPCOUNT: dropped (\d+) CAN frames? on ")


def candump_dropped(line):
    """Frames a `candump -d` DROPCOUNT line says its socket dropped; None for any other line."""
    m = _DROPCOUNT.match(line.strip())
    return int(m.group(1)) if m else None


_CANDUMP = re.compile(r"^\((\d+)\.(\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{1,8})#(#?)([0-9A-Fa-f.]*|R\d*)\s*$")


class BusLogFormatError(ValueError):
    pass


def parse_candump(path):
    """Returns {"t_us": int64 array, "id": int array, "ext": bool array, "dlc": int array,
    "fd": bool array, "iface": set, "monitor_dropped": frames candump -d said its socket dropped}.
    Raises BusLogFormatError on a line that is neither candump -L nor a DROPCOUNT line."""
    t, ids, ext, dlc, fd, ifaces = [], [], [], [], [], set()
    dropped = 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for lineno, line in enumerate(f, 1):
            if not line.strip():
                continue
            n_drop = candump_dropped(line)
            if n_drop is not None:
                dropped += n_drop
                continue
            m = _CANDUMP.match(line.strip())
            if not m:
                raise BusLogFormatError(f"{path}:{lineno}: not a candump -L line: {line.strip()!r}")
            sec, frac, iface, cid, fdmark, data = m.groups()
            t.append(int(sec) * 1_000_000 + int(frac.ljust(6, "0")[:6]))
            ids.append(int(cid, 16))
            ext.append(len(cid) == 8)
            is_fd = fdmark == "#"
            fd.append(is_fd)
            if data.startswith("R"):
                n = 0
            else:
                hexdata = data.replace(".", "")
                if is_fd:
                    hexdata = hexdata[1:]  # the flags nibble
                n = len(hexdata) // 2
            dlc.append(n)
            ifaces.add(iface)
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


LCM_MAGIC = 0xEDA1DA01


def parse_lcm_log(path):
    """Returns {channel: int64 array of receive timestamps in us}."""
    chans = {}
    with open(path, "rb") as f:
        data = f.read()
    off = 0
    hdr = struct.Struct(">IqqII")
    while off < len(data):
        if len(data) - off < hdr.size:
            raise BusLogFormatError(f"{path}: truncated record header at byte {off}")
        magic, _ev, ts, clen, dlen = hdr.unpack_from(data, off)
        if magic != LCM_MAGIC:
            raise BusLogFormatError(f"{path}: bad magic 0x{magic:08X} at byte {off} "
                                    "(not an lcm-logger log)")
        off += hdr.size
        if off + clen + dlen > len(data):
            raise BusLogFormatError(f"{path}: truncated record at byte {off}")
        ch = data[off:off + clen].decode("utf-8", errors="replace")
        off += clen + dlen
        chans.setdefault(ch, []).append(ts)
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
