"""Order statistics and 1 us histograms for the timing reports.

Percentile definition (used everywhere in the reports): NEAREST RANK. For N samples sorted
ascending x(1) <= ... <= x(N) and 0 < p <= 100, the p-th percentile is x(r) with
r = ceil(p * N / 100), computed in exact rational arithmetic (so p99.9 of 1000 samples is x(999),
not x(1000) through a rounding error). It is always one of the samples, never an interpolation.
The 0th percentile is x(1) (the minimum), the 100th is x(N) (the maximum).

Histograms follow cyclictest's `-h US` layout: US bins of 1 us, bin i counts the samples with
floor(latency_us) == i, i.e. latency in [i, i+1) us; samples >= US us are counted only in the
overflow count. cyclictest cannot produce negative latencies (its difference is unsigned); ours
could (a clock bug), so negatives are counted separately and never silently binned.
"""
from fractions import Fraction
import math

import numpy as np

# The percentiles every distribution in the report is summarised by (strings: exact rationals).
PERCENTILES = ("50", "90", "99", "99.9")


def nearest_rank(p, n):
    """1-based rank of the p-th percentile (p as str/int/Fraction) among n samples."""
    if n <= 0:
        raise ValueError("percentile of an empty sample")
    frac = Fraction(str(p))
    if frac < 0 or frac > 100:
        raise ValueError(f"percentile {p} outside 0..100")
    if frac == 0:
        return 1
    return max(1, math.ceil(frac * n / 100))


def percentile_sorted(sorted_values, p):
    """Nearest-rank p-th percentile of an ascending-sorted 1-D array."""
    return sorted_values[nearest_rank(p, len(sorted_values)) - 1]


def summarize(values, period_ns=None):
    """Summary of integer nanosecond samples: count, min, avg, p50..p99.9, max, and how many are
    >= period_ns (when given). Returns None for an empty sample. Values stay int (ns) except avg."""
    v = np.sort(np.asarray(values, dtype=np.int64))
    if v.size == 0:
        return None
    out = {"count": int(v.size), "min": int(v[0]), "avg": float(v.mean())}
    for p in PERCENTILES:
        out["p" + p] = int(percentile_sorted(v, p))
    out["max"] = int(v[-1])
    if period_ns is not None:
        out["over_period"] = int(np.count_nonzero(v >= period_ns))
    return out


def histogram_us(values_ns, bins_us):
    """cyclictest-layout histogram of nanosecond samples: (counts[bins_us], overflow, negative).
    Bin i counts floor(ns / 1000) == i; ns >= bins_us * 1000 goes to overflow; ns < 0 to negative."""
    v = np.asarray(values_ns, dtype=np.int64)
    negative = int(np.count_nonzero(v < 0))
    idx = v[v >= 0] // 1000
    overflow = int(np.count_nonzero(idx >= bins_us))
    counts = np.bincount(idx[idx < bins_us], minlength=bins_us).astype(np.int64)
    return counts, overflow, negative


def hist_percentile_bin(counts, overflow, p, negative=0):
    """Nearest-rank p-th percentile of a histogram: the bin index i (latency in [i, i+1) us), or
    None when the rank falls into the overflow (the value is only known to be >= len(counts) us).
    Ranks falling among the `negative` samples (below bin 0) give -1."""
    total = int(negative) + int(np.sum(counts)) + int(overflow)
    r = nearest_rank(p, total)
    if r <= negative:
        return -1
    cum = np.cumsum(counts) + negative
    i = int(np.searchsorted(cum, r, side="left"))
    return i if i < len(counts) else None


def bin_mid_us(bin_index):
    """The value a 1 us bin stands for in a ratio: its midpoint i + 0.5 us (never zero)."""
    return None if bin_index is None else bin_index + 0.5


def ratio(num, den):
    """num / den, or None when either side is unknown (overflow) or den is not positive."""
    if num is None or den is None or den <= 0:
        return None
    return num / den


def latency_ratios(ctl, ct):
    """Controller over cyclictest ratios at the same 1 us resolution. `ctl` and `ct` are dicts
    {"counts": array, "overflow": int, "negative": int (optional), "max_us": float}.

    p50 and p99: ratio of the midpoints of the percentile's bins (both sides from their histograms
    with the same nearest-rank rule); None when a percentile lies in an overflow bin (or below 0).
    max: ratio of the maxima, each floored to whole us like cyclictest's own "Max Latencies" line,
    plus 0.5 us (so a 0 us maximum does not divide by zero and all three ratios use bin midpoints)."""
    out = {}
    for p in ("50", "99"):
        mids = []
        for h in (ctl, ct):
            b = hist_percentile_bin(h["counts"], h["overflow"], p, h.get("negative", 0))
            mids.append(None if b is None or b < 0 else bin_mid_us(b))
        out["p" + p] = ratio(mids[0], mids[1])
    out["max"] = ratio(math.floor(ctl["max_us"]) + 0.5, math.floor(ct["max_us"]) + 0.5)
    return out
