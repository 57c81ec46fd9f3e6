"""Host-side checks of one whole-product run over real SocketCAN (tools/vm/can_run_guest.sh).

    robot-bench can-vm-check JOB_DIR [--harness-log H.csv] [--host-ref-plant P.csv] [--json OUT]

JOB_DIR is SCENARIO-MODE/ as the guest script leaves it: candump.log, job.env, run/ (the
controller's timing.csv, ctl.csv, controller-stats.json and host_sim serve's plant.csv,
sim-stats.json) and, for lockstep, ref.csv + ref_plant.csv from harness_can (the in-process loop
with every state and command through the CAN codec, run in the same VM).

Checks (each with its bound; any failure -> exit 1):
  1. controller, host_sim serve (and harness_can) exited 0, and their output holds no sanitizer
     report (for the ASan+UBSan builds of the sanitizer pass).
  2. The bus: every frame of candump.log decodes with msgs/robot.dbc, its CRC-8 is right and its
     alive counter follows the previous one of its id by exactly 1 (robot-bench can-decode: zero
     wrong_crc, repeated, wrong_sequence, ok_some_lost, error frames). Exact: vcan loses nothing
     and candump sees every frame sent (the guest runs it with -d and lets it drain its socket
     before stopping it, tools/vm/guest_lib.sh; a DROPCOUNT line fails this check by name).
  3. Frame accounting, exact: command frames (0x21, 0x41) = 2 x the commands host_sim received,
     state frames (0x29, 0x49, 0x2A, 0x4A) = 4 x the states it sent; lockstep also: host_sim
     classified every command frame, and the controller every state frame except those of the
     start-up copies of state 0 (host_sim re-sends it every 50 ms until the first command; copies
     sent before the controller's socket is open reach nobody).
  4. Lockstep only, bit for bit: run/plant.csv is byte-identical to ref_plant.csv (%.17g of the
     true plant state: any difference in any input of any period shows), and every column ctl.csv
     shares with ref.csv (q_d, qm, qd, u, mode, fault: same %.9g formats) is string-identical in
     every row (t_s, the cycle's label, as the same whole millisecond).
  5. Lockstep only: an answer for every cycle but the last (the last command needs no answer),
     exact; rtt p99 < 100 ms, a sanity bound: the controller re-sends after 100 ms without an
     answer, so a slower answer is a stall, not a latency. Both modes: rtt < 0 (other than -1 =
     unknown) in at most 1 % of the cycles. A negative rtt is a link-layer defect seen here: the
     SO_TIMESTAMPNS stamp (CLOCK_REALTIME) is moved to CLOCK_MONOTONIC with an offset from two
     clock reads that a stall between them (TCG: the host deschedules the vCPU) makes wrong by
     the stall, so the stamp lands before the send; counted and printed until it is fixed.
  6. Lockstep with --harness-log (bin/harness on the host: the same loop WITHOUT the codec, so u
     is not rounded to 0.001): per active joint |RMS e_CAN - RMS e_harness| <= 1 % of RMS
     e_harness. Why: check 4 shows the rounding is the only difference, and it must not change
     what a scenario demonstrates; the effects the scenarios are about are far larger (8.11: the
     second gain set lowers the RMS error 3.8x; 8.5 vs 8.4: 4x), so 1 % is 100x below them. This
     fails where the DBC's 0.001 scale is coarse against u itself (Problem 8.4: |u| < 10 mV).
     max |q_CAN - q_harness| is reported.
Figures: frames, rtt p50/p99/max, tracking RMS per active joint (lockstep: e = q_d - q_true as
the harness; realtime: e = q_d - q_measured, the only one the controller has since the two clocks
are not aligned), bus load (robot-bench can-busload; bus_load.json is written into run/),
overruns/skipped/watchdog, and for lockstep with --host-ref-plant whether the VM's harness_can
equals the host's (floating point of the two CPUs; reported, not asserted).
"""
import csv
import json
import os

import numpy as np

from robot_bench import can_busload
from robot_bench import can_decode
from robot_bench import options
import cantools

NAME = "can-vm-check"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

CMD_IDS = {0x21, 0x41}
STATE_IDS = {0x29, 0x49, 0x2A, 0x4A}
RMS_REL_BOUND = 0.01
RTT_SANITY_NS = 100e6
SAN_MARKS = ("runtime error:", "AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer")
NEG_RTT_MAX_FRAC = 0.01


def read_env(path):
    env = {}
    with open(path) as f:
        for line in f:
            if "=" in line:
                k, v = line.strip().split("=", 1)
                env[k] = v
    return env


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def column(header, rows, name, conv=float):
    i = header.index(name)
    return np.array([conv(r[i]) for r in rows])


def len_cycles(run):
    with open(os.path.join(run, "timing.csv")) as f:
        return sum(1 for ln in f if ln.strip()) - 1


def rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")


class Check:
    """One job folder's checks: what was measured (res) and what failed (fails)."""

    def __init__(self, job_dir):
        self.job_dir, self.fails = job_dir, []
        self.res = {"job": os.path.basename(os.path.normpath(job_dir))}
        self.run = os.path.join(job_dir, "run")
        try:
            with open(os.path.join(self.run, "timing-meta.json")) as f:
                self.mode = json.load(f)["mode"]
        except (OSError, ValueError, KeyError):
            self.mode = "lockstep" if self.res["job"].endswith("-lockstep") else "realtime"
        self.res["mode"] = self.mode

    def need(self, cond, msg):
        if not cond:
            self.fails.append(msg)
        return cond


def check_processes(chk):
    """1. every process exited 0, no sanitizer report."""
    res, need, job_dir = chk.res, chk.need, chk.job_dir
    env = read_env(os.path.join(job_dir, "job.env"))
    res["wall_s"] = float(env.get("WALL_S", "nan"))
    need(env.get("CTL_RC") == "0", f"controller exited {env.get('CTL_RC')}")
    need(env.get("SIM_RC") == "0", f"host_sim serve exited {env.get('SIM_RC')}")
    need(env.get("REF_RC") == "0", f"harness_can exited {env.get('REF_RC')}")
    for name in ("ctl.txt", "sim.txt", "ref.txt"):
        path = os.path.join(job_dir, name)
        if os.path.exists(path):
            with open(path, errors="replace") as f:
                text = f.read()
            need(not any(k in text for k in SAN_MARKS), f"{name}: a sanitizer report")


def check_bus(chk):
    """2. the bus: every frame decodes, CRC and alive counters right. Returns (lines, ids)."""
    res, need, job_dir = chk.res, chk.need, chk.job_dir
    db = cantools.database.load_file(os.path.join(TOP, "msgs", "robot.dbc"))
    log_path = os.path.join(job_dir, "candump.log")
    with open(log_path) as f:
        lines = f.readlines()
    sink = open(os.devnull, "w")
    ok, counts = can_decode.check_log(lines, db, out=sink)
    ids = can_decode.frame_ids(lines)
    frames = len(ids)
    res["frames"] = frames
    res["crc_errors"] = counts.get("wrong_crc", 0)
    res["counter_errors"] = sum(counts.get(k, 0) for k in ("repeated", "wrong_sequence", "ok_some_lost"))
    res["other_errors"] = sum(counts.get(k, 0) for k in ("unparsable", "error_frame", "unknown_id",
                                                         "bad_length", "undecodable"))
    need(ok and frames > 0, f"can_decode: {dict(counts)}")
    need(counts.get("monitor_dropped", 0) == 0,
         f"candump's socket dropped {counts.get('monitor_dropped', 0)} frames (the monitor fell "
         "behind, not the bus): the log is incomplete, so the frame accounting below cannot hold")

    return lines, ids


def check_frames(chk, ids, cst, sst):
    """3. frame accounting: the bus against what both processes counted."""
    res, need, mode, run = chk.res, chk.need, chk.mode, chk.run
    n_cmd = sum(1 for i in ids if i in CMD_IDS)
    n_state = sum(1 for i in ids if i in STATE_IDS)
    need(n_cmd == 2 * sst["commands_received"],
         f"{n_cmd} command frames on the bus, host_sim received {sst['commands_received']} commands")
    need(n_state == 4 * sst["states_sent"],
         f"{n_state} state frames on the bus, host_sim sent {sst['states_sent']} states")
    ctl_rx = sum(cst["link"]["e2e"].values())
    sim_rx = sum(sst["link"]["e2e"].values())
    res["frames_received"] = ctl_rx + sim_rx
    if mode == "lockstep":
        need(sim_rx == n_cmd, f"host_sim classified {sim_rx} command frames, the bus carried {n_cmd}")
        # Copies of state 0 that host_sim re-sends (every 50 ms until the first command) before
        # the controller's socket is open reach nobody; every other state frame must arrive.
        startup_copies = sst["states_sent"] - (len_cycles(run) - 1) - sst.get("commands_repeated", 0) - 1
        missed = n_state - ctl_rx
        need(0 <= missed <= 4 * max(startup_copies, 0),
             f"controller classified {ctl_rx} of {n_state} state frames ({missed} missed; only "
             f"{startup_copies} start-up copies of state 0 may go unheard)")


def check_timing(chk, cst):
    """Timing: round trips known and sane. Returns the timing.csv rows."""
    res, need, mode, run = chk.res, chk.need, chk.mode, chk.run
    th, tr = read_csv(os.path.join(run, "timing.csv"))
    rtt = column(th, tr, "rtt_ns", int)
    known = rtt[rtt >= 0]
    res["cycles"] = len(tr)
    res["rtt_known"] = int(known.size)
    if known.size:
        res["rtt_us"] = {"p50": float(np.percentile(known, 50)) / 1e3,
                         "p99": float(np.percentile(known, 99)) / 1e3, "max": float(known.max()) / 1e3}
    res["overruns"] = cst.get("overruns")
    res["skipped"] = cst.get("skipped_periods")
    res["watchdog_events"] = cst.get("watchdog_events")
    res["lockstep_resends"] = cst.get("lockstep_resends")
    bad_rtt = int(np.count_nonzero(rtt < -1))
    res["rtt_negative"] = bad_rtt
    need(bad_rtt <= NEG_RTT_MAX_FRAC * len(tr),
         f"{bad_rtt} cycles with rtt < 0 (more than {100 * NEG_RTT_MAX_FRAC:g} % of {len(tr)})")
    if mode == "lockstep":
        need(known.size + bad_rtt == len(tr) - 1,
             f"rtt for {known.size + bad_rtt} of {len(tr)} cycles (expected all but the last)")
        need(known.size > 0 and res["rtt_us"]["p99"] * 1e3 < RTT_SANITY_NS, "rtt p99 >= 100 ms")

    return tr


def check_tracking(chk):
    """Tracking error per controlled joint. Returns the ctl.csv and plant.csv tables, joints."""
    res, mode, run = chk.res, chk.mode, chk.run
    ch, cr = read_csv(os.path.join(run, "ctl.csv"))
    ph, pr = read_csv(os.path.join(run, "plant.csv"))
    joints = [j for j in (1, 2) if np.any(column(ch, cr, f"mode{j}", int) != 0)]
    res["joints"] = joints
    res["rms_e_rad"] = {}
    for j in joints:
        q_d = column(ch, cr, f"q_d{j}_rad")
        if mode == "lockstep":
            n = min(len(cr), len(pr))
            e = q_d[:n] - column(ph, pr[:n], f"q{j}_rad")
        else:
            e = q_d - column(ch, cr, f"qm{j}_rad")
        res["rms_e_rad"][j] = rms(e)
    return (ch, cr), (ph, pr), joints


def check_equal_harness(chk, ctl):
    """Lockstep: plant.csv and ctl.csv equal harness_can's logs."""
    res, need, run, job_dir = chk.res, chk.need, chk.run, chk.job_dir
    ch, cr = ctl
    with open(os.path.join(run, "plant.csv"), "rb") as a, \
         open(os.path.join(job_dir, "ref_plant.csv"), "rb") as b:
        plant_same = a.read() == b.read()
    rh, rr = read_csv(os.path.join(job_dir, "ref.csv"))
    shared = [c for c in ch if c in rh]
    ctl_same = len(cr) == len(rr) and len(shared) >= 12
    first_diff = None
    if ctl_same:
        ci = [ch.index(c) for c in shared]
        ri = [rh.index(c) for c in shared]
        # t_s is the cycle's label, printed %.6g by the controller and %.3f by the harness:
        # compared as a whole number of milliseconds; every other column as the string.
        norm = [(lambda v: str(round(float(v) * 1000))) if c == "t_s" else (lambda v: v)
                for c in shared]
        for k, (a_row, b_row) in enumerate(zip(cr, rr)):
            da = [f(a_row[i]) for f, i in zip(norm, ci)]
            dbr = [f(b_row[i]) for f, i in zip(norm, ri)]
            if da != dbr:
                ctl_same = False
                c = next(shared[m] for m in range(len(shared)) if da[m] != dbr[m])
                first_diff = f"row {k} column {c}: {da[shared.index(c)]} vs {dbr[shared.index(c)]}"
                break
    res["equal_to_harness_can"] = bool(plant_same and ctl_same)
    res["shared_columns"] = len(shared)
    need(plant_same, "plant.csv differs from harness_can's plant log")
    need(ctl_same, f"ctl.csv differs from harness_can's log ({first_diff or 'row/column count'})")


def check_vs_harness_log(chk, harness_log, plant, joints):
    """Lockstep: against the unquantized in-process harness: RMS e within RMS_REL_BOUND."""
    res, need = chk.res, chk.need
    ph, pr = plant
    hh, hr = read_csv(harness_log)
    n = min(len(hr), len(pr))
    need(len(hr) == len(pr), f"harness has {len(hr)} rows, plant.csv {len(pr)}")
    res["max_dq_vs_harness_rad"] = {}
    res["rms_e_harness_rad"] = {}
    for j in (1, 2):
        dq = float(np.max(np.abs(column(hh, hr[:n], f"q{j}_rad") - column(ph, pr[:n], f"q{j}_rad"))))
        res["max_dq_vs_harness_rad"][j] = dq
        if j in joints:
            rh_j = rms(column(hh, hr[:n], f"q_d{j}_rad") - column(hh, hr[:n], f"q{j}_rad"))
            res["rms_e_harness_rad"][j] = rh_j
            d = abs(res["rms_e_rad"][j] - rh_j)
            need(d <= RMS_REL_BOUND * rh_j,
                 f"joint {j}: RMS e over CAN {res['rms_e_rad'][j]:.6g} rad vs {rh_j:.6g} rad "
                 f"unquantized: differs by {100 * d / rh_j:.3g} % > {100 * RMS_REL_BOUND:g} %")


def check_host_float(chk, host_ref_plant):
    """Lockstep: the VM's harness_can plant log against the host's (reported, not asserted)."""
    res, job_dir = chk.res, chk.job_dir
    with open(host_ref_plant, "rb") as a, open(os.path.join(job_dir, "ref_plant.csv"), "rb") as b:
        res["vm_equals_host_float"] = a.read() == b.read()
    if not res["vm_equals_host_float"]:
        # which columns, by how much (glibc's libm picks FMA variants on the host CPU,
        # not on TCG's qemu64 CPU; reported, not asserted)
        ah, ar = read_csv(host_ref_plant)
        bh, br = read_csv(os.path.join(job_dir, "ref_plant.csv"))
        n = min(len(ar), len(br))
        diff = {}
        for c in ah:
            if c in bh:
                d = float(np.max(np.abs(column(ah, ar[:n], c) - column(bh, br[:n], c))))
                if d > 0.0:
                    diff[c] = d
        res["vm_vs_host_max_abs_diff"] = diff


def check_busload(chk, lines, tr):
    """Bus load (frames per control cycle of the controller), written to run/bus_load.json."""
    res, need, run, job_dir = chk.res, chk.need, chk.run, chk.job_dir
    log_path = os.path.join(job_dir, "candump.log")
    bl = can_busload.analyse(lines, 1_000_000, periods=len(tr))
    bl["source"] = log_path
    with open(os.path.join(run, "bus_load.json"), "w") as f:
        json.dump(bl, f, indent=1)
        f.write("\n")
    res["bus_load"] = {k: bl[k] for k in ("frames_per_period", "bits_per_period", "load_pct_at_rate",
                                          "load_pct_over_span", "stuff_bits") if k in bl}
    need(bl["out_of_bounds"] == 0, "a frame outside nominal <= exact <= worst bits")


def check(job_dir, harness_log=None, host_ref_plant=None):
    chk = Check(job_dir)
    check_processes(chk)
    with open(os.path.join(chk.run, "controller-stats.json")) as f:
        cst = json.load(f)
    with open(os.path.join(chk.run, "sim-stats.json")) as f:
        sst = json.load(f)
    lines, ids = check_bus(chk)
    check_frames(chk, ids, cst, sst)
    tr = check_timing(chk, cst)
    ctl, plant, joints = check_tracking(chk)
    if chk.mode == "lockstep":
        check_equal_harness(chk, ctl)
        if harness_log:
            check_vs_harness_log(chk, harness_log, plant, joints)
        if host_ref_plant:
            check_host_float(chk, host_ref_plant)
    check_busload(chk, lines, tr)
    chk.res["fails"] = chk.fails
    return chk.res

def row(res):
    rtt = res.get("rtt_us", {})
    rmsj = " ".join(f"{1e3 * v:.3f}" for v in res["rms_e_rad"].values()) or "-"
    eq = "-"
    if "equal_to_harness_can" in res:
        eq = "yes" if res["equal_to_harness_can"] else "NO"
        if "max_dq_vs_harness_rad" in res:
            rels = [res["rms_e_rad"][j] / res["rms_e_harness_rad"][j] - 1.0 for j in res["rms_e_harness_rad"]]
            rel = max(rels, key=abs) if rels else float("nan")
            eq += " (vs unquantized: RMS %+.3g %%, max|dq| %.2g rad)" % (
                100 * rel, max(res["max_dq_vs_harness_rad"].values()))
    load = res["bus_load"].get("load_pct_at_rate", {}).get("exact", float("nan"))
    return (f"{res['job']:<28} {res['frames']:>6} {res['crc_errors']:>4} {res['counter_errors']:>4} "
            f"{rtt.get('p50', float('nan')):>8.0f} {rtt.get('p99', float('nan')):>8.0f} "
            f"{load:>6.1f} {rmsj:>15}  {eq}")


HEADER = (f"{'scenario-mode':<28} {'frames':>6} {'crc':>4} {'cnt':>4} {'rtt_p50':>8} {'rtt_p99':>8} "
          f"{'load%':>6} {'rms_e_mrad':>15}  equal to harness (bit for bit, through the codec)")
UNITS = "  (rtt in us; load% = exact-stuffing bits per control period at 1 kHz on 1 Mbit/s)"


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("job_dir", nargs="+")
    ap.add_argument("--harness-log", action="append", default=[],
                    help="JOB=PATH: bin/harness log on the host for a lockstep job")
    ap.add_argument("--host-ref-plant", action="append", default=[],
                    help="JOB=PATH: harness_can plant log made on the host")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    hl = dict(s.split("=", 1) for s in a.harness_log)
    hp = dict(s.split("=", 1) for s in a.host_ref_plant)
    results, bad = [], 0
    for d in a.job_dir:
        name = os.path.basename(os.path.normpath(d))
        try:
            r = check(d, hl.get(name), hp.get(name))
        except (OSError, ValueError, KeyError, IndexError) as exc:
            r = {"job": name, "fails": [f"cannot check: {exc!r}"]}
        results.append(r)
    print(HEADER)
    for r in results:
        if "frames" in r:
            print(row(r))
    print(UNITS)
    for r in results:
        for msg in r["fails"]:
            print(f"FAIL {r['job']}: {msg}")
            bad += 1
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1, default=str)
            f.write("\n")
    return 1 if bad else 0

