"""cyclictest (rt-tests 2.x) histogram files: parse, write in the same layout, and run a baseline.

The `-h US` layout, as printed by cyclictest to stdout or to --histfile (one column per thread,
columns separated by a tab, counts zero-padded):

    # Histogram
    000000 000000
    000001 000012          <- bin i: wake-ups with latency in [i, i+1) us (integer us, truncated)
    ...
    000999 000000          <- last bin: US - 1
    # Total: 000009990     <- per thread: sum of the bins ONLY (overflows are not in it)
    # Min Latencies: 00016
    # Avg Latencies: 00024 <- integer us, truncated; over ALL samples, overflows included
    # Max Latencies: 12238 <- over ALL samples, so it can exceed US
    # Histogram Overflows: 00010   <- samples >= US us, counted nowhere else
    # Histogram Overflow at cycle number:
    # Thread 0: 00063 00370 ...    <- cycle numbers of the first (at most US) overflows, then
                                      "# NNNNN others" if there were more
Lines before "# Histogram" (e.g. "# /dev/cpu_dma_latency set to 0us") and the "T: 0 (...) P:..
C: .." summary lines of a non-quiet run are ignored, except that C: gives the loop count.
With -N (nanoseconds) the same layout holds ns bins, which cannot be told apart: never use -N.
"""
import os
import re
import subprocess

import numpy as np

# tools/robot_bench/timing/cyclictest.py -> tools/cyclictest_baseline.sh
BASELINE_SH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                           "cyclictest_baseline.sh")


class CyclictestFormatError(ValueError):
    """The file is not a cyclictest -h histogram (or is internally inconsistent)."""


_BIN = re.compile(r"^(\d+)((?:[ \t]+\d+)+)\s*$")
_SUMMARY = re.compile(r"^# (Total|Min Latencies|Avg Latencies|Max Latencies|Histogram Overflows):"
                      r"((?:\s+\d+)*)\s*$")
_TLINE = re.compile(r"^T:\s*(\d+).*\bC:\s*(\d+)")


def parse_histogram_text(text, thread=0, source="<text>"):
    """Parse cyclictest -h output. Returns a dict for `thread`:
    {"counts": int64 array (1 us bins), "bins_us", "total", "overflow", "min_us", "avg_us",
     "max_us", "count" (= total + overflow), "threads", "overflow_cycles" (list), "source"}.
    Raises CyclictestFormatError when the layout is not found or the Total line disagrees with the
    bins."""
    rows, summ, outliers = [], {}, {}
    in_hist = False
    loops = {}
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.rstrip("\n")
        if s.strip() == "# Histogram":
            in_hist = True
            continue
        m = _TLINE.match(s.strip())
        if m:
            loops[int(m.group(1))] = int(m.group(2))
            continue
        m = _SUMMARY.match(s)
        if m:
            summ[m.group(1)] = [int(x) for x in m.group(2).split()]
            in_hist = False
            continue
        m = re.match(r"^# Thread (\d+):(.*)$", s)
        if m:
            body = m.group(2).split("#")[0]
            outliers[int(m.group(1))] = [int(x) for x in body.split()]
            continue
        if in_hist:
            m = _BIN.match(s)
            if not m:
                raise CyclictestFormatError(f"{source}:{lineno}: not a histogram line: {s!r}")
            rows.append((int(m.group(1)), [int(x) for x in m.group(2).split()]))
    if not rows:
        raise CyclictestFormatError(f"{source}: no '# Histogram' section with bins "
                                    "(was cyclictest run with -h US?)")
    nthreads = len(rows[0][1])
    for i, (b, c) in enumerate(rows):
        if b != i:
            raise CyclictestFormatError(f"{source}: histogram bins not consecutive from 0 "
                                        f"(bin {b} at position {i})")
        if len(c) < nthreads:
            raise CyclictestFormatError(f"{source}: bin {b} has {len(c)} columns, expected {nthreads}")
    # -H (histofall) with several threads adds a last summary column; count threads from Total.
    if "Total" in summ:
        nthreads = len(summ["Total"])
    if not 0 <= thread < nthreads:
        raise CyclictestFormatError(f"{source}: thread {thread} not present ({nthreads} threads)")
    for key in ("Total", "Histogram Overflows", "Max Latencies"):
        if key not in summ or len(summ[key]) < nthreads:
            raise CyclictestFormatError(f"{source}: missing or short '# {key}:' line")
    counts = np.array([c[thread] for _, c in rows], dtype=np.int64)
    total = summ["Total"][thread]
    if int(counts.sum()) != total:
        raise CyclictestFormatError(f"{source}: '# Total: {total}' but the bins sum to "
                                    f"{int(counts.sum())}")
    overflow = summ["Histogram Overflows"][thread]

    def pick(key):
        v = summ.get(key)
        return float(v[thread]) if v and len(v) > thread else None

    return {"counts": counts, "bins_us": len(rows), "total": total, "overflow": overflow,
            "count": total + overflow, "min_us": pick("Min Latencies"),
            "avg_us": pick("Avg Latencies"), "max_us": pick("Max Latencies"),
            "threads": nthreads, "overflow_cycles": outliers.get(thread, []),
            "loops_reported": loops.get(thread), "source": source}


def parse_histogram_file(path, thread=0):
    with open(path, encoding="utf-8", errors="replace") as f:
        return parse_histogram_text(f.read(), thread=thread, source=path)


def format_histogram(counts, overflow, min_us, avg_us, max_us, overflow_cycles=()):
    """The single-thread cyclictest -h layout, for the controller's own histogram (so tools made
    for cyclictest read it). min/avg/max are whole us, truncated as cyclictest does."""
    lines = ["# Histogram"]
    lines += [f"{i:06d} {int(c):06d}" for i, c in enumerate(counts)]
    lines.append(f"# Total: {int(np.sum(counts)):09d}")
    lines.append(f"# Min Latencies: {int(min_us):05d}")
    lines.append(f"# Avg Latencies: {int(avg_us):05d}")
    lines.append(f"# Max Latencies: {int(max_us):05d}")
    lines.append(f"# Histogram Overflows: {int(overflow):05d}")
    lines.append("# Histogram Overflow at cycle number:")
    cyc = list(overflow_cycles)[:len(counts)]
    tail = "".join(f" {int(c):05d}" for c in cyc)
    if overflow > len(cyc):
        tail += f" # {overflow - len(cyc):05d} others"
    lines.append("# Thread 0:" + tail)
    return "\n".join(lines) + "\n"


def run_baseline(out_dir, interval_us, prio, loops, hist_us, timeout_s=None, cpu=None):
    """Run tools/cyclictest_baseline.sh into out_dir (cpu: pinned to that CPU, -a); returns the
    histfile path. Raises RuntimeError with cyclictest's output when it fails."""
    cmd = ["bash", BASELINE_SH, out_dir, "-i", str(int(interval_us)), "-p", str(int(prio)),
           "-l", str(int(loops)), "-H", str(int(hist_us))] + \
        (["-a", str(int(cpu))] if cpu is not None else [])
    if timeout_s is None:
        timeout_s = 60 + 3 * loops * interval_us / 1e6
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}{r.stdout}")
    return os.path.join(out_dir, "cyclictest-hist.txt")
