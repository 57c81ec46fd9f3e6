"""Analysis, plots and report.md/summary.json of a controller run (docs/timing-format.md)."""
import json
import math
import os

import numpy as np

from . import cyclictest as ctmod
from . import stats
import matplotlib
matplotlib.use("Agg")  # no display: files only
import matplotlib.pyplot as plt  # noqa: E402 (after the backend)

DEFAULT_HIST_US = 10000
PARTS = (("wake-up", "wake_latency_ns"), ("compute", "compute_ns"), ("up (cmd -> sim)", "up_ns"),
         ("sim", "sim_ns"), ("down (sim -> ctl)", "down_ns"))
EXTRA = (("round trip cmd -> state", "rtt_ns"), ("state age at use", "state_age_ns"))
SUMMARY_FORMAT_VERSION = 1


def _known(v):
    v = np.asarray(v)
    return v[v != -1]


def analyze(cols, meta, ct=None, bins_us=DEFAULT_HIST_US):
    """Every number of the report, as a JSON-ready dict. `ct` is a parsed cyclictest histogram
    (tools/robot_bench/timing/cyclictest.py) or None; its bin count, when given, sets the histogram range."""
    period = int(meta["period_ns"])
    if ct is not None:
        bins_us = ct["bins_us"]
    lat = cols["wake_latency_ns"]
    s = {"format_version": SUMMARY_FORMAT_VERSION, "percentile_definition": "nearest-rank",
         "units": "ns unless the key says _us", "period_ns": period, "cycles": int(lat.size),
         "system": {k: meta.get(k) for k in ("kernel", "preempt_rt", "sched_fifo", "mlockall",
                                             "priority", "cpus", "loadavg", "transport",
                                             "scenario", "start_utc")}}
    s["wake_latency_ns"] = stats.summarize(lat, period)
    s["unknown"] = {}
    for _, key in PARTS[1:] + EXTRA:
        k = _known(cols[key])
        s[key] = stats.summarize(k, period)
        s["unknown"][key] = int(cols[key].size - k.size)
    counts, overflow, negative = stats.histogram_us(lat, bins_us)
    first_ov = [int(c) for c in cols["cycle"][lat >= bins_us * 1000][:bins_us]]
    s["histogram"] = {"bin_us": 1, "bins": bins_us,
                      "controller": {"overflow": overflow, "negative": negative,
                                     "overflow_cycles_first": first_ov[:20]}}
    s["_ctl_counts"] = counts  # "_" keys are not written to summary.json
    s["_ctl_overflow_cycles"] = first_ov
    late = (cols["wake_latency_ns"] + cols["compute_ns"]) > period
    skipped = cols["skipped"]
    s["deadline"] = {
        "overruns": int(cols["overrun"].sum()),
        "late_finish_computed": int(np.count_nonzero(late)),
        "skipped_periods": int(skipped.sum()),
        "cycles_after_skip": int(np.count_nonzero(skipped > 0)),
        "woke_after_period": int(np.count_nonzero(lat >= period)),
        "states_not_received": int(np.count_nonzero(cols["rtt_ns"] == -1)),
        "schedule_gaps_inconsistent": _schedule_check(cols, period),
    }
    s["budget"] = []
    for name, key in PARTS + EXTRA:
        st = s[key]
        s["budget"].append({"part": name, "column": key,
                            "p50_ns": st["p50"] if st else None, "p99_ns": st["p99"] if st else None,
                            "max_ns": st["max"] if st else None,
                            "unknown": int(np.count_nonzero(cols[key] == -1))})
    if ct is not None:
        ct_st = {"source": ct["source"], "samples": ct["count"], "in_bins": ct["total"],
                 "overflow": ct["overflow"], "min_us": ct["min_us"], "avg_us": ct["avg_us"],
                 "max_us": ct["max_us"], "threads": ct["threads"]}
        for p in stats.PERCENTILES:
            ct_st["p" + p + "_bin_us"] = stats.hist_percentile_bin(ct["counts"], ct["overflow"], p)
        over = int(ct["counts"][period // 1000:].sum()) + ct["overflow"] \
            if bins_us * 1000 >= period else None
        ct_st["over_period"] = over
        s["cyclictest"] = ct_st
        ctl_h = {"counts": counts, "overflow": overflow, "negative": negative,
                 "max_us": s["wake_latency_ns"]["max"] / 1000.0}
        ct_h = {"counts": ct["counts"], "overflow": ct["overflow"], "max_us": ct["max_us"]}
        s["ratios"] = stats.latency_ratios(ctl_h, ct_h)
        s["ratios"]["definition"] = ("controller / cyclictest; p50, p99: midpoints of the "
                                     "nearest-rank 1 us bins; max: floor(max_us) + 0.5 each; "
                                     "null when a percentile is in an overflow bin")
        for p in stats.PERCENTILES:
            s["histogram"]["controller"]["p" + p + "_bin_us"] = stats.hist_percentile_bin(
                counts, overflow, p, negative)
        s["_ct_counts"] = ct["counts"]
    else:
        s["cyclictest"] = None
        s["ratios"] = None
    s["interpretation"] = interpret(s, meta)
    return s


def _schedule_check(cols, period):
    """Cycles whose scheduled time is not the previous one + period * (1 + skipped)."""
    if cols["t_sched_ns"].size < 2:
        return 0
    d = np.diff(cols["t_sched_ns"])
    want = period * (1 + cols["skipped"][1:])
    return int(np.count_nonzero(d != want))


def _us(ns):
    return "n/a" if ns is None else f"{ns / 1000.0:.1f}"


def interpret(s, meta):
    """Plain statements of what the numbers mean. Never hides the tail."""
    out = []
    lat = s["wake_latency_ns"]
    period = s["period_ns"]
    if meta.get("preempt_rt"):
        out.append(f"PREEMPT_RT kernel ({meta['kernel']}): the wake-up tail is bounded by the "
                   "kernel's remaining non-preemptible sections and the hardware (SMIs, "
                   "virtualisation); compare the max with cyclictest's below.")
    else:
        out.append(f"Stock kernel ({meta['kernel']}), not PREEMPT_RT: the tail of the wake-up "
                   f"latency (p99.9 {_us(lat['p99.9'])} us, max {_us(lat['max'])} us) is "
                   "dominated by non-preemptible kernel sections, "
                   "interrupt/softirq work and, on a virtual machine, the host descheduling the "
                   "vCPU. These numbers say what this machine does, not what the controller "
                   "would do on a real-time kernel; a stock kernel gives no latency bound.")
    if not meta.get("sched_fifo"):
        out.append("SCHED_FIFO was NOT granted: the loop ran as an ordinary SCHED_OTHER task and "
                   "competed with every other process; its latencies measure the fair scheduler.")
    else:
        out.append(f"SCHED_FIFO priority {meta.get('priority')} was granted.")
    if not meta.get("mlockall"):
        out.append("mlockall was NOT granted: page faults can add latency to any cycle.")
    cpus = meta.get("cpus") or 1
    la = meta.get("loadavg") or [0, 0, 0]
    if la[0] >= 0.5 * cpus:
        out.append(f"The machine was busy (load {la[0]:.2f} on {cpus} CPUs at the start): "
                   "expect a heavier tail than on an idle machine.")
    d = s["deadline"]
    if lat["over_period"]:
        out.append(f"{lat['over_period']} of {s['cycles']} cycles woke up a whole period "
                   f"({period / 1000:.0f} us) or more late; {d['skipped_periods']} periods were "
                   f"skipped in total and {d['overruns']} cycles overran their deadline.")
    h = s["histogram"]["controller"]
    if h["overflow"]:
        out.append(f"{h['overflow']} wake-ups were beyond the histogram range "
                   f"({s['histogram']['bins']} us): they are in the overflow bin of the plot, and "
                   "included exactly in every percentile and in the max (computed from the "
                   "per-cycle data, not from the histogram).")
    if h["negative"]:
        out.append(f"{h['negative']} wake-ups have a NEGATIVE latency (woke before the schedule): "
                   "a clock or bookkeeping bug in the controller; they are not in the histogram.")
    if d["schedule_gaps_inconsistent"]:
        out.append(f"{d['schedule_gaps_inconsistent']} cycles have a scheduled time that is not "
                   "the previous one plus period * (1 + skipped): the log is inconsistent.")
    r = s.get("ratios")
    if r:
        ct = s["cyclictest"]
        if r["max"] is not None and r["max"] <= 2.0:
            out.append(f"cyclictest on the same machine reaches a max of {ct['max_us']:.0f} us "
                       f"(controller/cyclictest = {r['max']:.2f}): the tail is the platform's, "
                       "not the controller's.")
        elif r["max"] is not None:
            out.append(f"The controller's max is {r['max']:.1f} x cyclictest's "
                       f"({ct['max_us']:.0f} us): the excess is the controller's own (its "
                       "compute and transport system calls before sleeping, page faults, lower "
                       "priority) or the baseline was taken at a quieter time.")
        if ct["overflow"]:
            out.append(f"cyclictest: {ct['overflow']} of {ct['samples']} samples were beyond its "
                       f"{s['histogram']['bins']} us histogram (overflow bin; its max line "
                       "includes them).")
    return out


# ---------------------------------------------------------------- plots
def _plt():
    return plt


def plot_latency_hist(path, s):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    bins = s["histogram"]["bins"]
    x = np.arange(bins) + 0.5
    series = [("controller", s["_ctl_counts"], s["histogram"]["controller"]["overflow"], "C0")]
    if s.get("_ct_counts") is not None:
        series.append(("cyclictest", s["_ct_counts"], s["cyclictest"]["overflow"], "C1"))
    for name, c, ov, col in series:
        # Empty bins are gaps, not a line at the last count: the step breaks at every empty bin
        # (NaN), and every non-empty bin has its marker, so a lone bin in the tail shows as a
        # point and never as a continuous tail.
        y = np.where(c > 0, c, np.nan).astype(float)
        ax.step(x, y, where="mid", color=col, linewidth=1.0,
                label=f"{name} ({int(c.sum() + ov)} samples)")
        nz = c > 0
        ax.plot(x[nz], c[nz], ".", color=col, ms=3)
        if ov:
            ax.bar([bins * 1.15], [ov], width=bins * 0.1, color=col, alpha=0.5,
                   label=f"{name} overflow >= {bins} us: {ov}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(0.4, bins * 1.4)
    top = max([1] + [int(c.max()) for _, c, _, _ in series] + [ov for _, _, ov, _ in series])
    ax.set_ylim(0.5, top * 2.0)
    ax.set_xlabel("wake-up latency, us (1 us bins, bin midpoints, log axis; empty bins are gaps)")
    ax.set_ylabel("count (log)")
    ax.axvline(s["period_ns"] / 1000, color="r", ls=":", label="one period")
    ax.set_title("Wake-up latency histogram (cyclictest -h layout)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_timeseries(path, cols, s):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    t = cols["t_sched_ns"] / 1e9
    lat = np.maximum(cols["wake_latency_ns"], 1) / 1000.0
    ax.plot(t, lat, ",", color="C0", label="wake-up latency")
    ov = cols["overrun"] == 1
    if ov.any():
        ax.plot(t[ov], lat[ov], "x", color="r", ms=5, label=f"overrun ({int(ov.sum())})")
    sk = cols["skipped"] > 0
    if sk.any():
        ax.plot(t[sk], lat[sk], "v", color="m", ms=5, label=f"after skipped periods ({int(sk.sum())})")
    ax.axhline(s["period_ns"] / 1000, color="r", ls=":", label="one period")
    ax.set_yscale("log")
    ax.set_xlabel("scheduled time since first cycle, s")
    ax.set_ylabel("wake-up latency, us (log)")
    ax.set_title("Wake-up latency over the run (every cycle plotted, none dropped)")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_exceedance(path, cols, keys, title):
    """Complementary CDF (fraction of cycles above x) on log-log axes: shows the whole tail."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    any_data = False
    for name, key in keys:
        v = np.sort(_known(cols[key]))
        if v.size == 0:
            continue
        any_data = True
        frac = 1.0 - np.arange(v.size) / v.size
        ax.step(np.maximum(v, 1) / 1000.0, frac, where="post", label=f"{name} (n={v.size})")
    if any_data:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no data (all -1)", ha="center", transform=ax.transAxes)
    ax.set_xlabel("duration, us (log)")
    ax.set_ylabel("fraction of cycles >= x (log)")
    ax.axvline(int(cols["_period_ns"]) / 1000, color="r", ls=":", label="one period")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_compute(path, cols, s):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    c = cols["compute_ns"] / 1000.0
    hi = max(float(c.max()), 1.0)
    ax.hist(c, bins=np.linspace(0.0, hi * 1.0001, 200), color="C2")
    ax.set_yscale("log")
    ax.set_xlabel("compute time per cycle, us")
    ax.set_ylabel("count (log)")
    st = s["compute_ns"]
    ax.set_title(f"Compute time: p50 {_us(st['p50'])} us, p99 {_us(st['p99'])} us, "
                 f"max {_us(st['max'])} us")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------- outputs
def write_histogram_csv(path, s):
    c = s["_ctl_counts"]
    ct = s.get("_ct_counts")
    with open(path, "w", encoding="utf-8") as f:
        f.write("bin_us,controller,cyclictest\n")
        for i, n in enumerate(c):
            f.write(f"{i},{int(n)},{'' if ct is None else int(ct[i])}\n")
        cto = "" if ct is None else s["cyclictest"]["overflow"]
        f.write(f"overflow,{s['histogram']['controller']['overflow']},{cto}\n")


def _stat_row(name, st, extra=""):
    if st is None:
        return f"| {name} | 0 | n/a | n/a | n/a | n/a | n/a | n/a | n/a |{extra}"
    return (f"| {name} | {st['count']} | {_us(st['min'])} | {st['avg'] / 1000:.1f} | "
            f"{_us(st['p50'])} | {_us(st['p90'])} | {_us(st['p99'])} | {_us(st['p99.9'])} | "
            f"{_us(st['max'])} |{extra}")


HDR = ("| quantity | n | min | avg | p50 | p90 | p99 | p99.9 | max |", "|---|---|---|---|---|"
       "---|---|---|---|")


def _md_system(s, run_dir):
    """Title, what the numbers mean, the system table."""
    sy = s["system"]
    L = [f"# Timing report: {os.path.basename(os.path.abspath(run_dir))}", ""]
    L += ["## What these numbers mean", ""] + [f"- {x}" for x in s["interpretation"]] + [""]
    L += ["## System", "",
          "| kernel | PREEMPT_RT | SCHED_FIFO granted | priority | mlockall granted | CPUs | "
          "load 1/5/15 min | transport | scenario | start (UTC) |",
          "|---|---|---|---|---|---|---|---|---|---|",
          f"| {sy['kernel']} | {'yes' if sy['preempt_rt'] else 'no'} | "
          f"{'yes' if sy['sched_fifo'] else 'NO'} | {sy['priority']} | "
          f"{'yes' if sy['mlockall'] else 'NO'} | {sy['cpus']} | "
          f"{' / '.join(f'{x:.2f}' for x in sy['loadavg'])} | {sy['transport']} | "
          f"{sy['scenario']} | {sy['start_utc']} |", ""]
    L += [f"Period {s['period_ns'] / 1000:.0f} us, {s['cycles']} cycles. All times in us. "
          "Percentiles are nearest-rank order statistics of every cycle (no sample dropped).", ""]
    return L


def _md_wake(s):
    """Wake-up latency (controller and cyclictest), histogram notes, ratios."""
    L = []
    hdr = HDR
    L += ["## Wake-up latency", "", *hdr,
          _stat_row("controller wake-up", s["wake_latency_ns"])]
    ct = s.get("cyclictest")
    if ct:
        def b(p):
            v = ct["p" + p + "_bin_us"]
            return f">= {s['histogram']['bins']}" if v is None else f"[{v}, {v + 1})"
        L.append(f"| cyclictest | {ct['samples']} | {ct['min_us']:.0f} | {ct['avg_us']:.0f} | "
                 f"{b('50')} | {b('90')} | {b('99')} | {b('99.9')} | {ct['max_us']:.0f} |")
    L.append("")
    L.append(f"Cycles that woke a whole period or more late: controller "
             f"{s['wake_latency_ns']['over_period']}" +
             (f", cyclictest {ct['over_period']}" if ct and ct["over_period"] is not None else "")
             + ".")
    h = s["histogram"]
    L.append(f"Histogram: {h['bins']} bins of 1 us; overflow (>= {h['bins']} us): controller "
             f"{h['controller']['overflow']}" + (f", cyclictest {ct['overflow']}" if ct else "") +
             ". cyclictest's min/avg/max are its own integer-us summary lines; its percentiles "
             "are 1 us bins from its histogram.")
    L.append("")
    if s.get("ratios"):
        r = s["ratios"]
        f = lambda v: "undefined (overflow bin)" if v is None else f"{v:.2f}"  # noqa: E731
        L += ["Controller / cyclictest: " + ", ".join(f"{k} {f(r[k])}" for k in ("p50", "p99", "max"))
              + f" ({r['definition']}).", ""]
    else:
        L += ["No cyclictest baseline in this report.", ""]
    L += ["![wake-up latency histogram](latency_hist.png)", "",
          "![latency over the run](latency_timeseries.png)", ""]
    return L


def _md_budget(s):
    """Latency budget per cycle, distributions, deadline misses."""
    L = []
    hdr = HDR
    L += ["## Latency budget per cycle", "", "| part | p50 | p99 | max | unknown (-1) |",
          "|---|---|---|---|---|"]
    for i, row in enumerate(s["budget"]):
        L.append(f"| {row['part']} | {_us(row['p50_ns'])} | {_us(row['p99_ns'])} | "
                 f"{_us(row['max_ns'])} | {row['unknown']} |")
        p50s = [r["p50_ns"] for r in s["budget"][:len(PARTS)]]
        if i == len(PARTS) - 1 and all(v is not None for v in p50s):
            L.append(f"| (sum of the five p50s above) | {_us(sum(p50s))} | | | |")
    L += ["", "Percentiles of parts do not add: the p99 of a sum is not the sum of p99s.", ""]
    L += ["## Distributions", "", *hdr]
    for name, key in PARTS[1:] + EXTRA:
        L.append(_stat_row(name, s[key]))
    L += ["", "![compute time](compute_hist.png)", "", "![round trip](roundtrip_ccdf.png)", ""]
    d = s["deadline"]
    L += ["## Deadline misses and overruns", "",
          f"- overruns (cycle finished after the next deadline, flag): {d['overruns']}",
          f"- wake-up + compute > period (computed from the columns): {d['late_finish_computed']}",
          f"- periods skipped in total: {d['skipped_periods']}, in {d['cycles_after_skip']} cycles",
          f"- woke up a period or more late: {d['woke_after_period']}",
          f"- states not received (rtt -1): {d['states_not_received']}",
          f"- scheduled-time inconsistencies: {d['schedule_gaps_inconsistent']}", ""]
    return L


def _md_bus_load(bl):
    """CAN bus load of bus_load.json."""
    L = []
    L += ["## CAN bus load (bus_load.json)", ""]
    if isinstance(bl, dict) and isinstance(bl.get("load_pct_at_rate"), dict):
        # robot-bench can-busload's layout (make run-can-vm): say which figure is which
        at = bl["load_pct_at_rate"]
        L += [f"At the control rate (bits per control period over one period of "
              f"{bl.get('period_s', 0.001) * 1e3:g} ms, {bl.get('bitrate_bps')} bit/s): "
              + ", ".join(f"{k} {at[k]:.1f} %" for k in ("nominal", "exact", "worst")
                          if isinstance(at.get(k), (int, float)))
              + " (nominal: no stuff bits; exact: every frame's own stuff bits; worst: "
              "worst-case stuffing)."]
        if isinstance(bl.get("load_pct_over_span"), (int, float)):
            L.append(f"Over the log's own span ({bl.get('span_s', 0):.3f} s, exact "
                     f"stuffing): {bl['load_pct_over_span']:.1f} %: lower when the exchange "
                     "ran slower than the control rate (an emulated CPU) or the log includes "
                     "idle time before and after the run.")
        L.append("")
    L += ["```", json.dumps(bl, indent=2), "```", ""]
    return L


def _md_candump(cd):
    """CAN frames of a candump -L log."""
    L = []
    hdr = HDR
    lr = cd["load_pct_range"]
    L += ["## CAN frames (candump -L log)", "",
          f"{cd['frames']} frames on {', '.join(cd['interfaces'])} over {cd['span_s']:.3f} s "
          f"({cd['fd_frames']} CAN FD)."]
    if cd.get("monitor_dropped"):
        L.append(f"**The log is incomplete: candump's socket dropped {cd['monitor_dropped']} "
                 "frames** (the monitor fell behind; the bus itself loses nothing on vcan), so "
                 "these counts and the load are lower bounds.")
    if lr:
        L.append(f"Bus load over the log's span at {cd['bitrate_bps']} bit/s"
                 + (" (assumed: the run states no bitrate; a vcan interface has none, so this "
                    "is what the load would be on a real bus at that rate)"
                    if cd.get("bitrate_assumed") else "")
                 + f": {lr[0]:.1f} % (no bit stuffing) to {lr[1]:.1f} % (worst-case "
                 "stuffing), classic frames only.")
    L += ["", *hdr, _stat_row("inter-frame gap", cd["inter_frame_ns"])]
    for cid, v in cd["per_id"].items():
        L.append(_stat_row(f"period of id {cid}", v["period_ns"]))
    L.append("")
    return L


def _md_lcm_log(lc):
    """LCM channels of an lcm-logger log."""
    L = []
    hdr = HDR
    L += ["## LCM channels (lcm-logger log)", "",
          f"{sum(v['messages'] for v in lc['channels'].values())} messages on "
          f"{len(lc['channels'])} channels over {lc['span_s']:.3f} s, receive times of "
          "lcm-logger (its clock, us resolution). Rate = (messages - 1) / the channel's own "
          "span (first to last message).", "",
          "| channel | messages | span s | rate (Hz) |", "|---|---|---|---|"]
    for ch, v in lc["channels"].items():
        rate = "n/a" if v.get("rate_hz") is None else f"{v['rate_hz']:.1f}"
        L.append(f"| {ch} | {v['messages']} | {v.get('span_s', 0):.3f} | {rate} |")
    if "LCM_SELF_TEST" in lc["channels"]:
        L += ["", "LCM_SELF_TEST is the LCM library's own udpm self test (a process that "
              "joins the group checks that it hears itself), not project traffic."]
    L += ["", "Inter-arrival times (n = messages - 1):", "", *hdr]
    for ch, v in lc["channels"].items():
        L.append(_stat_row(f"{ch} inter-arrival", v["inter_arrival_ns"]))
    L.append("")
    return L


def render_markdown(s, run_dir, extras):
    L = _md_system(s, run_dir) + _md_wake(s) + _md_budget(s)
    if extras.get("bus_load") is not None:
        L += _md_bus_load(extras["bus_load"])
    if extras.get("candump"):
        L += _md_candump(extras["candump"])
    if extras.get("lcm_log"):
        L += _md_lcm_log(extras["lcm_log"])
    L += ["Raw numbers: summary.json, histogram.csv, controller-hist.txt (cyclictest layout).", ""]
    return "\n".join(L)

def write_report(out_dir, run_dir, cols, s, extras):
    """Writes report.md, summary.json, histogram.csv, controller-hist.txt and the PNGs."""
    os.makedirs(out_dir, exist_ok=True)
    cols = dict(cols)
    cols["_period_ns"] = np.int64(s["period_ns"])
    plot_latency_hist(os.path.join(out_dir, "latency_hist.png"), s)
    plot_timeseries(os.path.join(out_dir, "latency_timeseries.png"), cols, s)
    plot_compute(os.path.join(out_dir, "compute_hist.png"), cols, s)
    plot_exceedance(os.path.join(out_dir, "roundtrip_ccdf.png"), cols,
                    [("rtt", "rtt_ns"), ("up", "up_ns"), ("sim", "sim_ns"), ("down", "down_ns"),
                     ("state age", "state_age_ns")], "Command -> state round trip and its parts")
    write_histogram_csv(os.path.join(out_dir, "histogram.csv"), s)
    lat = s["wake_latency_ns"]
    neg_ok = max(lat["min"], 0)
    with open(os.path.join(out_dir, "controller-hist.txt"), "w", encoding="utf-8") as f:
        f.write(ctmod.format_histogram(s["_ctl_counts"], s["histogram"]["controller"]["overflow"],
                                       neg_ok // 1000, max(0, math.floor(lat["avg"] / 1000)),
                                       max(0, lat["max"]) // 1000,
                                       s["_ctl_overflow_cycles"]))
    public = {k: v for k, v in s.items() if not k.startswith("_")}
    public["extras"] = extras
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(public, f, indent=2)
    with open(os.path.join(out_dir, "report.md"), "w", encoding="utf-8") as f:
        f.write(render_markdown(s, run_dir, extras))
    return public
