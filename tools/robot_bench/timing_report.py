"""Timing report of a controller run folder (formats: docs/timing-format.md).

  robot-bench timing-report RUN_DIR [--cyclictest FILE | --run-cyclictest | --no-cyclictest]
                         [--out DIR] [--candump FILE] [--lcm-log FILE] [--can-bitrate BPS]
                         [--hist-us N] [--loops N]
  robot-bench timing-report --cyclictest-only OUT_DIR [--interval-us N] [--priority P] [--loops N]
                         [--cpu N]

RUN_DIR holds timing.csv and timing-meta.json. The cyclictest baseline is, in this order: the
--cyclictest FILE given; a fresh run with --run-cyclictest (same interval, the controller's
priority if it got SCHED_FIFO, on the controller's CPU if it was pinned (--cpu), as many loops as the run had periods, unless --loops); otherwise
RUN_DIR/cyclictest-hist.txt if present; otherwise none. Writes report.md, summary.json,
histogram.csv, controller-hist.txt and PNGs into --out (default RUN_DIR), prints a short summary.

Exit status: 0 report written; 2 usage error or an input file missing/invalid (the message says
which file, line and column); 1 cyclictest could not be run.
"""
import json
import os
import sys

import numpy as np


from robot_bench.timing import buslogs, cyclictest, report, runfiles, stats
from robot_bench import options

NAME = "timing-report"  # the subcommand (robot_bench/cli.py)

EXIT_FORMAT = 2
EXIT_RUNTIME = 1


def local_system():
    """The report machine's kernel facts (used when there is no controller meta)."""
    u = os.uname()
    rt = False
    try:
        with open("/sys/kernel/realtime", encoding="ascii") as f:
            rt = f.read().strip() == "1"
    except OSError:
        pass
    rt = rt or "PREEMPT_RT" in u.version
    return {"kernel": u.release, "kernel_version": u.version, "preempt_rt": rt,
            "cpus": os.cpu_count(), "loadavg": list(os.getloadavg())}


def parse_args(argv):
    ap = options.parser(NAME, description=__doc__.split("\n")[0])
    ap.add_argument("run_dir", nargs="?")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--cyclictest", metavar="FILE", help="cyclictest -h histogram file")
    g.add_argument("--run-cyclictest", action="store_true", help="take a fresh baseline")
    g.add_argument("--no-cyclictest", action="store_true", help="report without a baseline")
    g.add_argument("--cyclictest-only", metavar="OUT_DIR",
                   help="run cyclictest alone and report it (make timing)")
    ap.add_argument("--out", metavar="DIR")
    ap.add_argument("--candump", metavar="FILE", help="candump -L log (default RUN_DIR/candump.log)")
    ap.add_argument("--lcm-log", metavar="FILE", help="lcm-logger log (default RUN_DIR/lcm.log)")
    ap.add_argument("--can-bitrate", type=int, metavar="BPS",
                    help="CAN bitrate for the load estimate (default: meta can_bitrate_bps, "
                         "else 1000000)")
    ap.add_argument("--hist-us", type=int, default=report.DEFAULT_HIST_US,
                    help="histogram range of a fresh baseline, us (default %(default)s)")
    ap.add_argument("--loops", type=int, help="loops of a fresh baseline")
    ap.add_argument("--interval-us", type=int, default=1000, help="(--cyclictest-only)")
    ap.add_argument("--priority", type=int, default=80, help="(--cyclictest-only)")
    ap.add_argument("--cpu", type=int, help="(--cyclictest-only) pin to this CPU (cyclictest -a)")
    a = ap.parse_args(argv)
    if a.cyclictest_only is None and a.run_dir is None:
        ap.error("RUN_DIR is required (or --cyclictest-only OUT_DIR)")
    for name in ("hist_us", "interval_us"):
        if getattr(a, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1")
    if a.loops is not None and a.loops < 1:
        ap.error("--loops must be >= 1")
    return a


def cyclictest_only(a):
    out = a.cyclictest_only
    loops = a.loops or 10000
    hist = cyclictest.run_baseline(out, a.interval_us, a.priority, loops, a.hist_us, cpu=a.cpu)
    ct = cyclictest.parse_histogram_file(hist)
    cmeta = runfiles.load_json_optional(os.path.join(out, "cyclictest-meta.json")) or {}
    sysinfo = local_system()
    st = {"source": hist, "samples": ct["count"], "in_bins": ct["total"],
          "overflow": ct["overflow"], "min_us": ct["min_us"], "avg_us": ct["avg_us"],
          "max_us": ct["max_us"], "interval_us": a.interval_us,
          "priority_granted": cmeta.get("priority_granted"), "cmdline": cmeta.get("cmdline")}
    for p in stats.PERCENTILES:
        st["p" + p + "_bin_us"] = stats.hist_percentile_bin(ct["counts"], ct["overflow"], p)
    st["over_period"] = (int(ct["counts"][a.interval_us:].sum()) + ct["overflow"]
                         if ct["bins_us"] >= a.interval_us else None)
    s = {"format_version": report.SUMMARY_FORMAT_VERSION, "percentile_definition": "nearest-rank",
         "system": sysinfo, "cyclictest": st}
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(s, f, indent=2)
    fake = {"histogram": {"bins": ct["bins_us"], "controller": {"overflow": 0}},
            "_ctl_counts": np.zeros(ct["bins_us"], dtype=np.int64), "_ct_counts": ct["counts"],
            "cyclictest": st, "period_ns": a.interval_us * 1000}
    report.plot_latency_hist(os.path.join(out, "latency_hist.png"), fake)

    def b(p):
        v = st["p" + p + "_bin_us"]
        return f">= {ct['bins_us']}" if v is None else f"[{v}, {v + 1})"
    kind = "PREEMPT_RT" if sysinfo["preempt_rt"] else "stock (not PREEMPT_RT)"
    lines = [
        "# cyclictest baseline", "",
        f"- kernel {sysinfo['kernel']} ({sysinfo['kernel_version']}), {kind}; "
        f"{sysinfo['cpus']} CPUs; load {' / '.join(f'{x:.2f}' for x in sysinfo['loadavg'])}",
        f"- `{st['cmdline']}`; SCHED_FIFO priority granted: {st['priority_granted']}",
        f"- {ct['count']} wake-ups every {a.interval_us} us: min {ct['min_us']:.0f}, avg "
        f"{ct['avg_us']:.0f}, p50 {b('50')}, p90 {b('90')}, p99 {b('99')}, p99.9 {b('99.9')}, "
        f"max {ct['max_us']:.0f} us (percentiles: nearest-rank 1 us bins)",
        f"- {ct['overflow']} wake-ups beyond the {ct['bins_us']} us histogram (overflow bin); "
        f"{st['over_period']} at a whole period or later",
    ]
    if not sysinfo["preempt_rt"]:
        lines.append(f"- stock kernel, not PREEMPT_RT: the max ({ct['max_us']:.0f} us) is "
                     "dominated by non-preemptible kernel sections, interrupt work and, in a VM, "
                     "the host descheduling the vCPU; there is no latency bound.")
    lines += ["", "![histogram](latency_hist.png)", ""]
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines))
    print("\n".join(lines[2:-3]))
    print(f"report: {os.path.join(out, 'report.md')}")
    return 0


def main(argv=None):
    a = parse_args(argv)
    try:
        if a.cyclictest_only is not None:
            return cyclictest_only(a)
        return run_report(a)
    except (runfiles.TimingFormatError, cyclictest.CyclictestFormatError,
            buslogs.BusLogFormatError) as e:
        print(f"timing_report: {e}", file=sys.stderr)
        return EXIT_FORMAT
    except (RuntimeError, OSError) as e:
        print(f"timing_report: {e}", file=sys.stderr)
        return EXIT_RUNTIME


def run_report(a):
    run = a.run_dir
    if not os.path.isdir(run):
        raise runfiles.TimingFormatError(f"{run}: not a directory")
    cols = runfiles.load_timing_csv(os.path.join(run, "timing.csv"))
    meta = runfiles.load_meta(os.path.join(run, "timing-meta.json"))
    out = a.out or run
    os.makedirs(out, exist_ok=True)
    period = meta["period_ns"]

    ct_file = None
    if a.cyclictest:
        ct_file = a.cyclictest
        if not os.path.isfile(ct_file):
            raise runfiles.TimingFormatError(f"{ct_file}: no such file")
    elif a.run_cyclictest:
        periods = int(cols["t_sched_ns"][-1] // period) + 1
        loops = a.loops or periods
        prio = meta["priority"] if meta["sched_fifo"] else 0
        interval_us = max(1, round(period / 1000))
        cpu = meta.get("cpu") if meta.get("cpu_pinned") else None  # the controller's CPU
        ct_file = cyclictest.run_baseline(out, interval_us, prio, loops, a.hist_us, cpu=cpu)
    elif not a.no_cyclictest and os.path.isfile(os.path.join(run, "cyclictest-hist.txt")):
        ct_file = os.path.join(run, "cyclictest-hist.txt")
    ct = cyclictest.parse_histogram_file(ct_file) if ct_file else None

    s = report.analyze(cols, meta, ct, bins_us=a.hist_us)
    if ct is not None:
        cm = runfiles.load_json_optional(os.path.join(os.path.dirname(ct_file),
                                                      "cyclictest-meta.json"))
        s["cyclictest"]["meta"] = cm
        if cm and cm.get("interval_us") and abs(cm["interval_us"] * 1000 - period) > 0:
            s["interpretation"].append(f"The cyclictest baseline ran at {cm['interval_us']} us, "
                                       f"not at the controller's period {period / 1000:g} us.")

    extras = {}
    found = buslogs.find_in_run(run)
    bitrate = a.can_bitrate or meta.get("can_bitrate_bps") or 1_000_000
    if found["bus_load"]:
        extras["bus_load"] = runfiles.load_json_optional(found["bus_load"])
    cd = a.candump or found["candump"]
    if cd:
        extras["candump"] = buslogs.candump_summary(cd, bitrate)
        if not (a.can_bitrate or meta.get("can_bitrate_bps")):
            extras["candump"]["bitrate_assumed"] = True
    lc = a.lcm_log or found["lcm_log"]
    if lc:
        extras["lcm_log"] = buslogs.lcm_summary(lc)

    pub = report.write_report(out, run, cols, s, extras)
    print_summary(pub, out)
    return 0


def _us(ns):
    return "n/a" if ns is None else f"{ns / 1000:.1f}"


def print_summary(s, out):
    w = s["wake_latency_ns"]
    sy = s["system"]
    print(f"{s['cycles']} cycles at {s['period_ns'] / 1000:g} us; kernel {sy['kernel']} "
          f"({'PREEMPT_RT' if sy['preempt_rt'] else 'stock, not PREEMPT_RT'}), SCHED_FIFO "
          f"{'yes' if sy['sched_fifo'] else 'NO'}, mlockall {'yes' if sy['mlockall'] else 'NO'}, "
          f"{sy['cpus']} CPUs, load {sy['loadavg'][0]:.2f}")
    print(f"wake-up us: min {_us(w['min'])} p50 {_us(w['p50'])} p99 {_us(w['p99'])} "
          f"p99.9 {_us(w['p99.9'])} max {_us(w['max'])}; >= 1 period late: {w['over_period']}")
    c = s["compute_ns"]
    print(f"compute us: p50 {_us(c['p50'])} p99 {_us(c['p99'])} max {_us(c['max'])}")
    r = s.get("rtt_ns")
    if r:
        print(f"round trip us: p50 {_us(r['p50'])} p99 {_us(r['p99'])} max {_us(r['max'])} "
              f"({s['unknown']['rtt_ns']} not received)")
    d = s["deadline"]
    print(f"overruns {d['overruns']}, skipped periods {d['skipped_periods']}")
    if s.get("ratios"):
        rr = s["ratios"]
        f = lambda v: "undef" if v is None else f"{v:.2f}"  # noqa: E731
        ct = s["cyclictest"]
        print(f"cyclictest: max {ct['max_us']:.0f} us, overflow {ct['overflow']}; controller/"
              f"cyclictest p50 {f(rr['p50'])} p99 {f(rr['p99'])} max {f(rr['max'])}")
    print(f"report: {os.path.join(out, 'report.md')}")

