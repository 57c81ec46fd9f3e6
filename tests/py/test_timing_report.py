"""Tests of the timing-report pipeline (robot-bench timing-report, tools/robot_bench/timing/, docs/timing-format.md).

Synthetic inputs are built so that every expected number is known exactly: percentiles use the
nearest-rank definition (tools/robot_bench/timing/stats.py), so they are samples, compared with ==; histogram
bin counts are integers, compared with ==. Nothing here asserts on this machine's timing (noisy);
the real-cyclictest test checks only the pipeline (files written, sample counts, parseability).
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

from robot_bench import timing_report
from robot_bench.timing import buslogs, cyclictest, stats

HEADER = ("cycle,t_sched_ns,wake_latency_ns,compute_ns,state_age_ns,rtt_ns,up_ns,sim_ns,down_ns,"
          "overrun,skipped")
PERIOD = 1_000_000
META = {"period_ns": PERIOD, "priority": 80, "sched_fifo": True, "mlockall": True,
        "transport": "lcm", "kernel": "6.1.0-test", "preempt_rt": False, "cpus": 2,
        "loadavg": [0.1, 0.2, 0.3], "scenario": "synthetic", "start_utc": "2026-01-01T00:00:00Z"}


def write_run(d, lat, compute=None, rtt=None, overrun=None, skipped=None, meta=None, header=HEADER,
              rows=None):
    """A run folder with timing.csv / timing-meta.json. up/sim/down are rtt split 1:1:1 (rest in
    down), state age = rtt; t_sched follows period * (1 + skipped) exactly."""
    os.makedirs(d, exist_ok=True)
    if rows is None:
        n = len(lat)
        compute = np.full(n, 50_000) if compute is None else np.asarray(compute)
        rtt = np.full(n, 300_000) if rtt is None else np.asarray(rtt)
        overrun = np.zeros(n, dtype=int) if overrun is None else np.asarray(overrun)
        skipped = np.zeros(n, dtype=int) if skipped is None else np.asarray(skipped)
        t = np.cumsum(PERIOD * (1 + skipped)) - PERIOD * (1 + skipped[0])
        rows = []
        for i in range(n):
            r = int(rtt[i])
            up = sim = -1 if r == -1 else r // 3
            down = -1 if r == -1 else r - 2 * (r // 3)
            rows.append(f"{i},{t[i]},{lat[i]},{compute[i]},{max(r, -1)},{r},{up},{sim},{down},"
                        f"{overrun[i]},{skipped[i]}")
    with open(os.path.join(d, "timing.csv"), "w") as f:
        f.write(header + "\n" + "\n".join(rows) + "\n")
    with open(os.path.join(d, "timing-meta.json"), "w") as f:
        json.dump(META if meta is None else meta, f)
    return d


# A wake-up latency sample whose order statistics are known by construction (N = 1000):
# ranks 1..900 = 10.5 us, 901..990 = 20.5 us, 991..999 = 50.5 us, 1000 = 12 ms (overflow of a
# 10000 us histogram). Nearest rank r = ceil(p N / 100): p50 -> r 500, p90 -> 900, p99 -> 990,
# p99.9 -> 999.
KNOWN_LAT = np.array([10_500] * 900 + [20_500] * 90 + [50_500] * 9 + [12_000_000], dtype=np.int64)
KNOWN = {"min": 10_500, "p50": 10_500, "p90": 10_500, "p99": 20_500, "p99.9": 50_500,
         "max": 12_000_000, "count": 1000}


def shuffled(a, seed=7):
    a = np.array(a)
    np.random.default_rng(seed).shuffle(a)
    return a


# ---------------------------------------------------------------- percentiles and histograms
def test_nearest_rank_on_1_to_1000():
    # Samples 1..1000 (shuffled): the nearest-rank p-th percentile is exactly 10 p. Exact ==,
    # including p99.9 = 999 which a float computation of 99.9 * 1000 / 100 could round to 1000.
    s = stats.summarize(shuffled(np.arange(1, 1001)))
    assert (s["min"], s["p50"], s["p90"], s["p99"], s["p99.9"], s["max"]) == \
        (1, 500, 900, 990, 999, 1000)
    assert s["avg"] == pytest.approx(500.5, abs=1e-9)  # mean of 1..1000; float sum is exact here


def test_nearest_rank_matches_definition_by_counting():
    # Independent reference, by the definition rather than by the rank formula: the p-th
    # percentile is the smallest sample x with at least p % of the samples <= x, i.e.
    # 100 * #(v <= x) >= p * N in exact integers (p99.9 -> 1000 * #(v <= x) >= 999 * N).
    # (numpy's method='inverted_cdf' is the same definition but computes p * N / 100 in floats:
    # for N = 1000 it gets 999.0000000000001 and returns x(1000) for p99.9; that is why the
    # reference here is integer counting.) Exact equality over many sizes, with ties.
    rng = np.random.default_rng(3)
    scaled = {"50": (50, 100), "90": (90, 100), "99": (99, 100), "99.9": (999, 1000)}
    for n in (1, 2, 3, 7, 10, 99, 100, 101, 999, 1000, 1001, 2345):
        v = rng.integers(-5, 300, n)          # narrow range: many ties
        s = stats.summarize(v)
        for p, (num, den) in scaled.items():
            ref = min(x for x in set(v.tolist()) if den * int(np.sum(v <= x)) >= num * n)
            assert s["p" + p] == ref, (n, p)


def test_histogram_bins_are_floor_us_with_overflow_and_negative():
    # Bin i counts floor(ns/1000) == i; edges 999 -> 0, 1000 -> 1; >= bins*1000 -> overflow;
    # negative -> its own count. All counts exact.
    v = [0, 999, 1000, 1999, 2000, 4999, 5000, 123456, -1]
    counts, ov, neg = stats.histogram_us(v, 5)
    assert counts.tolist() == [2, 2, 1, 0, 1]
    assert (ov, neg) == (2, 1)


def test_hist_percentile_bin_and_overflow():
    # 10 samples: 5 in bin 3, 4 in bin 7, 1 overflow. p50 -> rank 5 -> bin 3; p90 -> rank 9 ->
    # bin 7; p99 -> rank 10 -> the overflow -> None (only known to be >= 10 us).
    counts = np.zeros(10, dtype=np.int64)
    counts[3], counts[7] = 5, 4
    assert stats.hist_percentile_bin(counts, 1, "50") == 3
    assert stats.hist_percentile_bin(counts, 1, "90") == 7
    assert stats.hist_percentile_bin(counts, 1, "99") is None


def test_ratios():
    # Controller: p50 in bin 30, p99 in bin 90, max 120.7 us. cyclictest: p50 bin 10, p99 bin 44,
    # max 60 us. Ratios of bin midpoints: 30.5/10.5, 90.5/44.5, (120+0.5)/(60+0.5); the same
    # float divisions, so equality to 1e-12 relative (one rounding each side).
    ctl = np.zeros(200, dtype=np.int64)
    ctl[30], ctl[90] = 98, 2        # 100 samples: rank 50 -> 30, rank 99 -> 90
    ct = np.zeros(200, dtype=np.int64)
    ct[10], ct[44] = 95, 5          # rank 50 -> 10, rank 99 -> 44
    r = stats.latency_ratios({"counts": ctl, "overflow": 0, "max_us": 120.7},
                             {"counts": ct, "overflow": 0, "max_us": 60.0})
    assert r["p50"] == pytest.approx(30.5 / 10.5, rel=1e-12)
    assert r["p99"] == pytest.approx(90.5 / 44.5, rel=1e-12)
    assert r["max"] == pytest.approx(120.5 / 60.5, rel=1e-12)
    # p99 of cyclictest in its overflow (5 of 100 overflow): ratio undefined, not a number.
    ct2 = ct.copy()
    ct2[44] = 0
    r2 = stats.latency_ratios({"counts": ctl, "overflow": 0, "max_us": 120.7},
                              {"counts": ct2, "overflow": 5, "max_us": 15000.0})
    assert r2["p99"] is None and r2["p50"] == pytest.approx(30.5 / 10.5, rel=1e-12)


# ---------------------------------------------------------------- cyclictest format
# Two threads, real rt-tests 2.40 layout (tab between thread columns, 6-digit bins/counts, the
# dma_latency line before the histogram, overflow cycle list with "# NNNNN others").
CT_TEXT = """# /dev/cpu_dma_latency set to 0us
# Histogram
000000 000000\t000000
000001 000003\t000000
000002 000010\t000001
000003 000002\t000004
000004 000000\t000000
# Total: 000000015 000000005
# Min Latencies: 00001 00002
# Avg Latencies: 00002 00013
# Max Latencies: 00012 00093
# Histogram Overflows: 00001 00006
# Histogram Overflow at cycle number:
# Thread 0: 00007
# Thread 1: 00000 00001 00002 00003 00004 # 00001 others
"""


def test_parse_cyclictest_two_threads():
    h = cyclictest.parse_histogram_text(CT_TEXT)
    assert h["counts"].tolist() == [0, 3, 10, 2, 0]        # exact bin counts of thread 0
    assert (h["bins_us"], h["threads"], h["total"], h["overflow"], h["count"]) == (5, 2, 15, 1, 16)
    assert (h["min_us"], h["avg_us"], h["max_us"]) == (1.0, 2.0, 12.0)
    assert h["overflow_cycles"] == [7]
    h1 = cyclictest.parse_histogram_text(CT_TEXT, thread=1)
    assert h1["counts"].tolist() == [0, 0, 1, 4, 0]
    assert (h1["overflow"], h1["max_us"]) == (6, 93.0)
    assert h1["overflow_cycles"] == [0, 1, 2, 3, 4]        # "# 00001 others" is not a cycle
    # nearest rank over total + overflow = 16 samples of thread 0: p50 -> rank 8 -> bin 2;
    # p99 -> rank 16 -> overflow.
    assert stats.hist_percentile_bin(h["counts"], h["overflow"], "50") == 2
    assert stats.hist_percentile_bin(h["counts"], h["overflow"], "99") is None


def test_parse_cyclictest_rejects_bad_files():
    with pytest.raises(cyclictest.CyclictestFormatError, match="no '# Histogram'"):
        cyclictest.parse_histogram_text("T: 0 ( 123) P:80 I:1000 C: 1000 Min: 1 Act: 2 Avg: 3\n")
    with pytest.raises(cyclictest.CyclictestFormatError, match="Total"):
        cyclictest.parse_histogram_text(CT_TEXT.replace("000000015", "000000016"))
    with pytest.raises(cyclictest.CyclictestFormatError, match="consecutive"):
        cyclictest.parse_histogram_text(CT_TEXT.replace("000003 000002", "000005 000002"))
    with pytest.raises(cyclictest.CyclictestFormatError, match="thread 2"):
        cyclictest.parse_histogram_text(CT_TEXT, thread=2)


def test_format_histogram_round_trip():
    counts = np.array([0, 5, 7, 0, 1], dtype=np.int64)
    text = cyclictest.format_histogram(counts, 3, 1, 2, 8123, [10, 20])
    h = cyclictest.parse_histogram_text(text)
    assert h["counts"].tolist() == counts.tolist()
    assert (h["overflow"], h["max_us"], h["overflow_cycles"]) == (3, 8123.0, [10, 20])


# ---------------------------------------------------------------- the report of a run folder
def test_report_numbers_equal_construction(tmp_path, capsys):
    d = str(tmp_path / "run")
    n = 1000
    ov = np.zeros(n, dtype=int)
    sk = np.zeros(n, dtype=int)
    lat = shuffled(KNOWN_LAT)
    big = int(np.flatnonzero(lat == 12_000_000)[0])
    ov[big] = 1                    # the 12 ms wake-up overran ...
    if big + 1 < n:
        sk[big + 1] = 11           # ... and the next cycle skipped 11 periods
    compute = shuffled(np.arange(1, 1001) * 100)   # 0.1 .. 100 us: p50 = 50 us, p99 = 99 us
    rtt = np.full(n, 300_000)
    rtt[:4] = -1                   # four states never received
    write_run(d, lat, compute=compute, rtt=rtt, overrun=ov, skipped=sk)
    # A cyclictest baseline in the folder (picked up automatically): 10000 bins like the report.
    ct_counts = np.zeros(10000, dtype=np.int64)
    ct_counts[20] = 999
    with open(os.path.join(d, "cyclictest-hist.txt"), "w") as f:
        f.write(cyclictest.format_histogram(ct_counts, 1, 20, 20, 25000))
    assert timing_report.main([d]) == 0
    s = json.load(open(os.path.join(d, "summary.json")))
    w = s["wake_latency_ns"]
    for k, v in KNOWN.items():
        assert w[k] == v, k                                  # exact order statistics
    assert w["over_period"] == 1                             # only the 12 ms sample >= 1 ms
    c = s["compute_ns"]
    assert (c["p50"], c["p99"], c["max"]) == (50_000, 99_000, 100_000)
    assert s["rtt_ns"]["count"] == 996 and s["unknown"]["rtt_ns"] == 4
    assert s["deadline"]["overruns"] == 1
    assert s["deadline"]["states_not_received"] == 4
    assert s["deadline"]["skipped_periods"] == (11 if big + 1 < n else 0)
    assert s["deadline"]["schedule_gaps_inconsistent"] == 0
    # Histogram: exact bin counts from the construction.
    rows = open(os.path.join(d, "histogram.csv")).read().splitlines()
    assert rows[0] == "bin_us,controller,cyclictest"
    assert len(rows) == 1 + 10000 + 1
    assert rows[1 + 10] == "10,900,0" and rows[1 + 20] == "20,90,999" and rows[1 + 50] == "50,9,0"
    assert rows[-1] == "overflow,1,1"
    assert sum(int(r.split(",")[1]) for r in rows[1:-1]) == 999
    ctl = cyclictest.parse_histogram_file(os.path.join(d, "controller-hist.txt"))
    assert ctl["counts"][10] == 900 and ctl["overflow"] == 1 and ctl["max_us"] == 12000.0
    # Ratios: controller p50 bin 10, p99 bin 20; cyclictest p50, p99 bin 20 (1000 samples, one in
    # overflow: rank 990 still in bin 20); max 12000 vs 25000 -> midpoint ratios, 1e-12 relative.
    r = s["ratios"]
    assert r["p50"] == pytest.approx(10.5 / 20.5, rel=1e-12)
    assert r["p99"] == pytest.approx(20.5 / 20.5, rel=1e-12)
    assert r["max"] == pytest.approx(12000.5 / 25000.5, rel=1e-12)
    md = open(os.path.join(d, "report.md")).read()
    assert "not PREEMPT_RT" in md and "overflow" in md
    for png in ("latency_hist.png", "latency_timeseries.png", "compute_hist.png",
                "roundtrip_ccdf.png"):
        assert open(os.path.join(d, png), "rb").read(8) == b"\x89PNG\r\n\x1a\n", png
    out = capsys.readouterr().out
    assert "max 12000.0" in out and "p50 10.5" in out


def test_interpretation_states_missing_privileges(tmp_path):
    meta = dict(META, sched_fifo=False, mlockall=False, loadavg=[3.0, 2.0, 1.0])
    d = write_run(str(tmp_path / "r"), [5000] * 10, meta=meta)
    assert timing_report.main([d, "--no-cyclictest"]) == 0
    md = open(os.path.join(d, "report.md")).read()
    assert "SCHED_FIFO was NOT granted" in md
    assert "mlockall was NOT granted" in md
    assert "busy" in md


def test_deadline_cross_checks(tmp_path):
    # Row 1: wake 0.6 ms + compute 0.5 ms > 1 ms period -> one computed late finish (its overrun
    # flag is 1). Row 2's scheduled time is 2.5 ms instead of 2 ms -> one schedule inconsistency.
    # Row 3 skipped 2 periods, so it is due 3 ms after row 2: 5.5 ms is consistent. Counts exact.
    rows = ["0,0,1000,2000,-1,-1,-1,-1,-1,0,0",
            "1,1000000,600000,500000,3000,4000,1000,1000,2000,1,0",
            "2,2500000,1000,2000,3000,4000,1000,1000,2000,0,0",
            "3,5500000,1000,2000,3000,4000,1000,1000,2000,0,2"]
    d = write_run(str(tmp_path / "r"), None, rows=rows)
    assert timing_report.main([d, "--no-cyclictest"]) == 0
    dl = json.load(open(os.path.join(d, "summary.json")))["deadline"]
    assert (dl["overruns"], dl["late_finish_computed"], dl["schedule_gaps_inconsistent"],
            dl["skipped_periods"], dl["cycles_after_skip"], dl["states_not_received"]) == \
        (1, 1, 1, 2, 1, 1)


# ---------------------------------------------------------------- invalid input: exit 2
@pytest.mark.parametrize("case,needle", [
    ("missing_column", "lacks column(s) skipped"),
    ("not_integer", "column compute_ns: 'abc' is not an integer"),
    ("field_count", "10 fields"),
    ("bad_overrun", "column overrun: 2 is not 0 or 1"),
    ("rtt_minus_two", "column rtt_ns: -2"),
    ("cycle_backwards", "column cycle"),
    ("empty", "empty file"),
    ("no_rows", "no cycles"),
    ("meta_missing_key", "missing key 'period_ns'"),
    ("meta_bad_type", "'sched_fifo' should be bool"),
    ("no_meta", "timing-meta.json: no such file"),
    ("no_csv", "timing.csv: no such file"),
])
def test_invalid_input_exits_2(tmp_path, capsys, case, needle):
    d = str(tmp_path / case)
    good = [f"{i},{i * PERIOD},1000,2000,3000,4000,1000,1000,2000,0,0" for i in range(3)]
    if case == "missing_column":
        write_run(d, None, header=HEADER.rsplit(",", 1)[0], rows=[r.rsplit(",", 1)[0] for r in good])
    elif case == "not_integer":
        write_run(d, None, rows=good[:1] + ["1,1000000,1000,abc,3000,4000,1000,1000,2000,0,0"])
    elif case == "field_count":
        write_run(d, None, rows=good[:2] + ["2,2000000,1000,2000,3000,4000,1000,1000,2000,0"])
    elif case == "bad_overrun":
        write_run(d, None, rows=good[:1] + ["1,1000000,1000,2000,3000,4000,1000,1000,2000,2,0"])
    elif case == "rtt_minus_two":
        write_run(d, None, rows=good[:1] + ["1,1000000,1000,2000,3000,-2,1000,1000,2000,0,0"])
    elif case == "cycle_backwards":
        write_run(d, None, rows=good + ["1,3000000,1000,2000,3000,4000,1000,1000,2000,0,0"])
    elif case == "empty":
        write_run(d, None, rows=[])
        open(os.path.join(d, "timing.csv"), "w").close()
    elif case == "no_rows":
        write_run(d, None, rows=[])
    elif case == "meta_missing_key":
        write_run(d, None, rows=good, meta={k: v for k, v in META.items() if k != "period_ns"})
    elif case == "meta_bad_type":
        write_run(d, None, rows=good, meta=dict(META, sched_fifo="yes"))
    elif case == "no_meta":
        write_run(d, None, rows=good)
        os.remove(os.path.join(d, "timing-meta.json"))
    elif case == "no_csv":
        write_run(d, None, rows=good)
        os.remove(os.path.join(d, "timing.csv"))
    assert timing_report.main([d, "--no-cyclictest"]) == 2
    err = capsys.readouterr().err
    assert needle in err, err
    assert not os.path.exists(os.path.join(d, "report.md"))   # nothing half-written


def test_invalid_input_process_exit_code(tmp_path):
    # The same through a real process: the shell sees exit status 2 and a one-line message.
    d = write_run(str(tmp_path / "r"), None, header="cycle,t_sched_ns", rows=["0,0"])
    r = subprocess.run([sys.executable, "-m", "robot_bench", "timing-report", d],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "lacks column(s) wake_latency_ns" in r.stderr


def test_bad_cyclictest_file_exits_2(tmp_path, capsys):
    d = write_run(str(tmp_path / "r"), [1000] * 5)
    bad = tmp_path / "ct.txt"
    bad.write_text("# Histogram\n000000 000001\nnot a line\n")
    assert timing_report.main([d, "--cyclictest", str(bad)]) == 2
    assert "not a histogram line" in capsys.readouterr().err


# ---------------------------------------------------------------- bus logs
def test_can_frame_bits_match_literature():
    # Davis, Burns, Bril, Lukkien (2007), "CAN schedulability analysis: refuted, revisited and
    # revised": 8-byte frames take 111 (11-bit id) / 131 (29-bit id) bits without stuffing and
    # 135 / 160 bits with worst-case stuffing, 3-bit intermission included. Exact integers.
    lo, hi = buslogs.can_frame_bits([8, 8, 0], [False, True, False])
    assert lo.tolist() == [111, 131, 47]
    assert hi.tolist() == [135, 160, 55]   # 0 bytes, 11-bit: 47 + floor(33 / 4) = 55


def test_candump_summary(tmp_path):
    # Three 8-byte frames of id 0x101 every 1000 us and one 29-bit frame: gaps exact (us -> ns).
    p = tmp_path / "candump.log"
    p.write_text("(1700000000.000000) vcan0 101#0011223344556677\n"
                 "(1700000000.000500) vcan0 1ABCDE01#\n"
                 "(1700000000.001000) vcan0 101#0011223344556677\n"
                 "(1700000000.002000) vcan0 101#0011223344556677\n")
    s = buslogs.candump_summary(str(p), 1_000_000)
    assert s["frames"] == 4 and s["interfaces"] == ["vcan0"]
    per = s["per_id"]["0x101"]["period_ns"]
    assert (per["min"], per["max"], per["count"]) == (1_000_000, 1_000_000, 2)
    assert s["inter_frame_ns"]["min"] == 500_000
    # load over 2000 us at 1 Mbit/s = 2000 bit times: (3*111 + 67) / 2000, (3*135 + 67+13)/2000.
    lo, hi = s["load_pct_range"]
    assert lo == pytest.approx(100 * (3 * 111 + 67) / 2000, rel=1e-12)
    assert hi == pytest.approx(100 * (3 * 135 + 67 + 13) / 2000, rel=1e-12)
    assert s["monitor_dropped"] == 0
    # a candump -d DROPCOUNT line is not a frame: skipped, its count kept (exact), and the
    # report says the log is incomplete
    p.write_text(p.read_text() + "DROPCOUNT: dropped 1 CAN frame on 'vcan0' socket (total drops 1)\n")
    s = buslogs.candump_summary(str(p), 1_000_000)
    assert s["frames"] == 4 and s["monitor_dropped"] == 1
    bad = tmp_path / "bad.log"
    bad.write_text("vcan0 101 [8] 00 11\n")   # plain candump output, not -L
    with pytest.raises(buslogs.BusLogFormatError, match="not a candump -L line"):
        buslogs.parse_candump(str(bad))


def test_lcm_log_and_run_folder_extras(tmp_path):
    d = write_run(str(tmp_path / "r"), [1000] * 5)
    import lcm
    log = lcm.EventLog(os.path.join(d, "lcm.log"), "w", overwrite=True)
    for ch, ts in [("STATE", 0), ("CMD", 100), ("STATE", 1000), ("STATE", 2500)]:
        log.write_event(ts, ch, b"abc")
    log.close()
    shutil.copy(os.path.join(os.path.dirname(__file__), "test_timing_report.py"),
                os.path.join(d, "unrelated.txt"))  # other files in the folder are ignored
    with open(os.path.join(d, "bus_load.json"), "w") as f:
        json.dump({"bitrate_bps": 500000, "load_pct": 12.5}, f)
    assert timing_report.main([d, "--no-cyclictest"]) == 0
    s = json.load(open(os.path.join(d, "summary.json")))
    st = s["extras"]["lcm_log"]["channels"]["STATE"]
    assert st["messages"] == 3
    assert (st["inter_arrival_ns"]["min"], st["inter_arrival_ns"]["max"]) == (1_000_000, 1_500_000)
    assert s["extras"]["bus_load"]["load_pct"] == 12.5
    with open(os.path.join(d, "lcm.log"), "ab") as f:
        f.write(b"\x00\x01\x02")                # truncated record -> invalid input, exit 2
    assert timing_report.main([d, "--no-cyclictest"]) == 2


# ---------------------------------------------------------------- real cyclictest, end to end
@pytest.mark.skipif(shutil.which("cyclictest") is None, reason="rt-tests not installed")
def test_end_to_end_with_real_cyclictest(tmp_path):
    loops = 2000
    d = write_run(str(tmp_path / "run"), shuffled(KNOWN_LAT))
    # Priority 80 if permitted; the script falls back to SCHED_OTHER by itself when refused.
    hist = cyclictest.run_baseline(d, 1000, 80, loops, 1000)
    ct = cyclictest.parse_histogram_file(hist)
    assert ct["count"] == loops        # every loop is in a bin or in the overflow count
    assert ct["bins_us"] == 1000
    meta = json.load(open(os.path.join(d, "cyclictest-meta.json")))
    assert meta["loops"] == loops and isinstance(meta["priority_granted"], bool)
    assert timing_report.main([d]) == 0            # picks up cyclictest-hist.txt of the folder
    s = json.load(open(os.path.join(d, "summary.json")))
    assert s["cyclictest"]["samples"] == loops
    assert s["histogram"]["bins"] == 1000          # the report adopts the baseline's range
    assert s["histogram"]["controller"]["overflow"] == 1   # the 12 ms sample, > 1000 us
    assert set(s["ratios"]) >= {"p50", "p99", "max"}
    assert len(open(os.path.join(d, "histogram.csv")).read().splitlines()) == 1 + 1000 + 1
    for f in ("report.md", "latency_hist.png", "latency_timeseries.png", "compute_hist.png",
              "roundtrip_ccdf.png", "controller-hist.txt"):
        assert os.path.getsize(os.path.join(d, f)) > 0, f


@pytest.mark.skipif(shutil.which("cyclictest") is None, reason="rt-tests not installed")
def test_cyclictest_only_and_baseline_usage(tmp_path):
    out = str(tmp_path / "t")
    assert timing_report.main(["--cyclictest-only", out, "--loops", "300"]) == 0
    s = json.load(open(os.path.join(out, "summary.json")))
    assert s["cyclictest"]["samples"] == 300
    assert os.path.getsize(os.path.join(out, "report.md")) > 0
    r = subprocess.run(["bash", cyclictest.BASELINE_SH, out, "-l", "x"], capture_output=True)
    assert r.returncode == 2            # bad usage of the baseline script
