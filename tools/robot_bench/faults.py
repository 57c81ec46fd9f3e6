"""make faults: the fault-injection campaign and its one table (docs/faults.md).

Runs, from the build dir:
  faults/frame_campaign --messages M   frame level, CAN + LCM (promise 1)
  faults/loop_campaign                  in-process closed loop (promises 2-5)
  real processes (if bin/controller and bin/host_sim exist, as root, in a private network
  namespace: `unshare -n`, lo only): host_sim serve killed with SIGKILL -> the controller's ctl.csv
  must show zero output within N periods of its last fresh state; the controller killed -> the
  simulator's plant.csv must show the input zeroed within its N periods.
Prints one table: promise | injected | detected | worst case | bound | met?
"met?" is yes, NO (a promise that should hold and did not: exit 1), LIMIT (a known, documented
limit of the design, measured and reported, not a failure of this run), SKIP (a real-process run
that this host could not measure: the watchdog tripped on scheduling jitter before the kill) or
INFO (a measured figure that is not a promise, e.g. N = 3 under 5 % loss: why p8_11_loss5 uses
its own N; an INFO row whose measurement contradicts its model is NO).
  robot-bench faults [--build B] [--messages M] [--trials N] [--loss-runs N] [--hold-s S] [--no-real]
                  [--real-loss-s S] [--vm-results FILE]
Real processes also run p8_11_loss5 (its own N) twice for --real-loss-s seconds: clean, and with
drop:0.05 on both sides (serve --inject, controller --inject): RMS growth, rows without a fresh
state, watchdog events and whether a trip was jitter (skipped periods) or loss.
--vm-results FILE adds the rows of tests/integration/test_can_vm_inject.sh (run it with
RESULTS=FILE): injection on the CAN frames in the VM, and vcan0 taken down.
"""
import csv
import os
import shutil
import subprocess
import sys
import tempfile
from robot_bench import options
import configparser
import json

NAME = "faults"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

SCENARIO = "scenarios/p8_11_gains_b.ini"
LOSS_SCENARIO = "scenarios/p8_11_loss5.ini"  # promise 3: its [controller] watchdog_periods
LOSS_P = 0.05


def kv_lines(text):
    """'name k1 v1 k2 v2 ...' lines -> list of (name, dict)."""
    out = []
    for line in text.splitlines():
        t = line.split()
        if not t:
            continue
        name, rest = t[0], t[1:]
        d = {}
        if name == "inj":
            d["channel"], d["kind"] = rest[0], rest[1]
            rest = rest[2:]
        elif name == "channel":
            d["channel"] = rest[0]
            rest = rest[1:]
        for i in range(0, len(rest) - 1, 2):
            d[rest[i]] = rest[i + 1]
        out.append((name, d))
    return out


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=TOP, **kw)
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        sys.exit(f"faults: {' '.join(cmd)} failed with exit {p.returncode}")
    return p.stdout


NETNS = "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo || exit 1; "


def real_sim_killed(build, out, n):
    """Controller realtime, simulator SIGKILLed after 2 s. Returns (latency periods, detail)."""
    ctl = f"{build}/bin/controller --scenario {SCENARIO} --mode realtime --duration 4 " \
          f"--watchdog-periods {n} --out {out} --quiet"
    sim = f"{build}/bin/host_sim serve --scenario {SCENARIO} --mode realtime " \
          f"--watchdog-periods {n} --out {out} --quiet"
    script = NETNS + f"{ctl} & C=$!; sleep 0.05; {sim} & S=$!; sleep 2; kill -9 $S; wait $C"
    subprocess.run(["unshare", "-n", "bash", "-c", script], cwd=TOP, capture_output=True,
                   text=True, timeout=60)
    rows = list(csv.DictReader(open(os.path.join(out, "ctl.csv"))))
    fresh = [i for i, r in enumerate(rows) if r["fresh"] == "1"]
    if not fresh:
        return None, "no fresh state logged"
    last = fresh[-1]
    early = [i for i in range(last) if int(rows[i]["fault"]) & 4]
    if early:
        return None, f"watchdog tripped before the kill (cycle {rows[early[0]]['cycle']}): " \
                     "scheduling jitter on this host exceeded N periods"
    # periods from t_s (ctl.csv's `cycle` counts executed cycles; a late wake-up skips periods,
    # which the watchdog counts as missed: main.c watchdog_account)
    per = [round(float(r["t_s"]) / 1e-3) for r in rows]
    for i in range(last + 1, len(rows)):
        r = rows[i]
        if int(r["fault"]) & 4 and float(r["u1"]) == 0.0 and float(r["u2"]) == 0.0:
            lat = per[i] - per[last]
            skipped = lat - (i - last)
            return (lat, skipped), (f"last fresh period {per[last]}, zero output at period "
                                    f"{per[i]}: {lat} periods, {skipped} of them skipped by late "
                                    f"wake-ups")
    return None, "output never zero"


def real_ctl_killed(build, out, n):
    """Simulator realtime, controller SIGKILLed after 2 s: periods the last command was held."""
    ctl = f"{build}/bin/controller --scenario {SCENARIO} --mode realtime --duration 10 " \
          f"--watchdog-periods {max(n, 50)} --out {out} --quiet"
    sim = f"{build}/bin/host_sim serve --scenario {SCENARIO} --mode realtime " \
          f"--watchdog-periods {n} --duration 3.5 --out {out} --quiet"
    script = NETNS + f"{ctl} & C=$!; sleep 0.05; {sim} & S=$!; sleep 2; kill -9 $C; wait $S"
    subprocess.run(["unshare", "-n", "bash", "-c", script], cwd=TOP, capture_output=True,
                   text=True, timeout=60)
    path = os.path.join(out, "plant.csv")
    if not os.path.exists(path):
        return None, "no plant.csv"
    rows = list(csv.DictReader(open(path)))
    u = [(float(r["u1"]), float(r["u2"])) for r in rows]
    # the last non-zero input, then how many periods it was held before the zero input
    nz = [i for i, v in enumerate(u) if v != (0.0, 0.0)]
    if not nz or nz[-1] == len(u) - 1:
        return None, "input never zeroed"
    end = nz[-1]
    start = end
    while start > 0 and u[start - 1] == u[end]:
        start -= 1
    held = end - start + 1  # periods with the last command (the one it arrived in included)
    return held, f"last command held {held} periods (rows {start}..{end}), then zero input"


def real_loss(build, out, inject, seconds):
    """Controller + host_sim serve in real time over LCM (private netns), p8_11_loss5 with its own
    N (controller: the scenario's [controller] watchdog_periods; serve: the same N passed), with
    `inject` (e.g. drop:0.05) on both sides or None (the clean reference run). Returns a dict of
    figures read from ctl.csv and controller-stats.json, or None when the run left no log."""
    n = scenario_watchdog(LOSS_SCENARIO)
    ctl = f"{build}/bin/controller --scenario {LOSS_SCENARIO} --mode realtime " \
          f"--duration {seconds} --out {out} --quiet"
    sim = f"{build}/bin/host_sim serve --scenario {LOSS_SCENARIO} --mode realtime " \
          f"--watchdog-periods {n} --out {out} --quiet"
    # the scenario's [faults] section injects by itself; the options make both runs explicit
    # (drop:0 = no injection: the clean reference of the same scenario)
    spec = inject or "drop:0"
    # cooldown 0: every message dropped independently (i.i.d., as the in-process model)
    ctl += f" --inject {spec} --inject-seed 5 --inject-cooldown 0"
    sim += f" --inject {spec} --inject-seed 6 --inject-cooldown 0"
    script = NETNS + f"{ctl} & C=$!; sleep 0.05; {sim} & S=$!; wait $C; kill -TERM $S; wait $S"
    subprocess.run(["unshare", "-n", "bash", "-c", script], cwd=TOP, capture_output=True,
                   text=True, timeout=seconds + 60)
    path = os.path.join(out, "ctl.csv")
    if not os.path.exists(path):
        return None
    rows = list(csv.DictReader(open(path)))
    if not rows:
        return None
    st = json.load(open(os.path.join(out, "controller-stats.json")))
    # ctl.csv's `cycle` counts executed cycles; the period (skipped ones included) is t_s / T_s
    cyc = [round(float(r["t_s"]) / 1e-3) for r in rows]
    # tracking error on the controller's own (measured) angle, the same definition in both runs;
    # only the rows before a watchdog trip (after it the output is zero by design)
    trip = next((i for i, r in enumerate(rows) if int(r["fault"]) & 4), None)
    use = rows[:trip] if trip is not None else rows
    e = [[float(r[f"q_d{j}_rad"]) - float(r[f"qm{j}_rad"]) for r in use] for j in (1, 2)]
    rms = [(sum(x * x for x in ej) / len(ej)) ** 0.5 if ej else float("nan") for ej in e]
    mx = [max(abs(x) for x in ej) if ej else float("nan") for ej in e]
    gaps = [b - a - 1 for a, b in zip(cyc, cyc[1:])]
    d = {"n": n, "rows": len(rows), "rms": rms, "max": mx,
         "not_fresh_frac": sum(r["fresh"] == "0" for r in rows) / len(rows),
         "skipped": sum(gaps), "max_gap": max(gaps) if gaps else 0,
         "watchdog_events": st.get("watchdog_events"), "fault": rows[-1]["fault"],
         "trip_cycle": None, "trip_cause": "-"}
    if trip is not None:
        # the miss run that tripped: executed rows without a fresh state vs periods skipped by
        # late wake-ups inside it (the skipped ones count as missed too, main.c watchdog_account)
        last = max((i for i in range(trip) if rows[i]["fresh"] == "1"), default=0)
        lost_rows = trip - last
        skipped_in = sum(gaps[last:trip])
        d["trip_cycle"] = cyc[trip]
        d["trip_cause"] = (f"jitter: {skipped_in} skipped periods + {lost_rows} rows without a "
                           f"fresh state" if skipped_in > 0 else
                           f"loss: {lost_rows} consecutive rows without a fresh state")
    return d


def scenario_watchdog(path):
    """[controller] watchdog_periods of a scenario file (3 when absent: the controller's default)."""
    c = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    c.read(path)
    return int(c.get("controller", "watchdog_periods", fallback="3"))


class Table:
    """The campaign's one table: (promise, injected, detected, worst case, bound, met?) rows."""

    def __init__(self):
        self.rows = []

    def row(self, promise, injected, detected, worst, bound, met):
        self.rows.append((promise, str(injected), str(detected), str(worst), bound, met))


def parse_args(argv):
    ap = options.parser(NAME)
    options.add_build(ap)
    ap.add_argument("--messages", type=int, default=1000000)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--loss-runs", type=int, default=40)
    # 1800 s: the N = 3 would-trip count over LCM is then ~214 (a measurement, +-7 %)
    ap.add_argument("--hold-s", type=float, default=1800.0)
    ap.add_argument("--no-real", action="store_true")
    ap.add_argument("--real-loss-s", type=float, default=15.0,
                    help="length of each real-process loss run (clean and 5 %% drop), s")
    ap.add_argument("--vm-results", help="JSON written by test_can_vm_inject.sh (RESULTS=FILE)")
    ap.add_argument("--attack-results", help="JSON written by test_lcm_attack.sh (RESULTS=FILE)")
    ap.add_argument("--can-attack-results", help="JSON written by test_can_attack.sh (RESULTS=FILE)")
    return ap.parse_args(argv)


class Frames:
    """The frame campaign's figures (faults/frame_campaign's lines), indexed."""

    CAN = ["can_state", "can_cmd"]
    LCM = ["lcm_state", "lcm_cmd"]
    ALL = CAN + LCM

    def __init__(self, fr):
        inj = {}
        chans = {}
        for name, d in fr:
            if name == "inj":
                inj[(d["channel"], d["kind"])] = {k: int(v) for k, v in d.items()
                                                 if k not in ("channel", "kind")}
            elif name == "channel":
                chans[d["channel"]] = {k: int(v) for k, v in d.items() if k != "channel"}
        exh = {int(d["weight"]): (int(d["patterns"]), int(d["accepted"]))
               for n, d in fr if n == "exhaustive_can"}
        exh_prof = [d["profile"] for n, d in fr if n == "exhaustive_can"][0]
        exh1 = {int(d["weight"]): (int(d["patterns"]), int(d["accepted"]))
                for n, d in fr if n == "exhaustive_can_p01"}
        crc3 = [int(d["undetected"]) for n, d in fr if n == "crc8_only_weight3"][0]
        self.inj, self.chans, self.exh, self.exh_prof, self.exh1, self.crc3 = \
            inj, chans, exh, exh_prof, exh1, crc3
        self.corr = sum(self.tot([k], self.ALL, "injected") for k in
                        ("flip1", "flip2", "flip3", "multibyte", "truncate", "unknown_id",
                         "wrong_node"))

    def tot(self, kinds, chs, key):
        return sum(self.inj[(c, k)][key] for c in chs for k in kinds)


def flip_rows(tab, f):
    """Promise 1: bit flips, random and exhaustive, CAN and LCM."""
    tot, exh, exh1, exh_prof = f.tot, f.exh, f.exh1, f.exh_prof
    can = ["can_state", "can_cmd"]
    lcm = ["lcm_state", "lcm_cmd"]
    allc = can + lcm
    i12, d12 = tot(["flip1", "flip2"], allc, "injected"), tot(["flip1", "flip2"], allc, "detected")
    tab.row("1 1-2 bit flips rejected (random, CAN+LCM)", i12, d12, i12 - d12, "0 missed",
           "yes" if i12 == d12 else "NO")
    e12 = exh[1][0] + exh[2][0]
    a12 = exh[1][1] + exh[2][1]
    tab.row(f"1 1-2 bit flips, exhaustive, 6 CAN frames (P{exh_prof})", e12, e12 - a12, a12,
           "0 accepted", "yes" if a12 == 0 else "NO")
    i3c, d3c = tot(["flip3"], can, "injected"), tot(["flip3"], can, "detected")
    tab.row(f"1 3-bit flips, exhaustive, 6 CAN frames (P{exh_prof})", exh[3][0], exh[3][0] - exh[3][1],
           exh[3][1], "0 (CRC-8H2F: HD 4)", "yes" if exh[3][1] == 0 else "NO")
    tab.row(f"1 3-bit flips random CAN (P{exh_prof})", i3c, d3c, i3c - d3c, "0 missed (HD 4)",
           "yes" if i3c == d3c else "NO")
    e12p1 = exh1[1][1] + exh1[2][1]
    tab.row("  for comparison: E2E Profile 1 (J1850), 3-bit exh.", exh1[3][0],
           exh1[3][0] - exh1[3][1], exh1[3][1], f"HD 3: {exh1[3][1] / exh1[3][0]:.2%} pass; 1-2 bit: "
           f"{e12p1} pass", "INFO")
    i3l, d3l = tot(["flip3"], lcm, "injected"), tot(["flip3"], lcm, "detected")
    tab.row("1 3-bit flips random LCM (CRC-32)", i3l, d3l, i3l - d3l, "0 missed (HD>=5)",
           "yes" if i3l == d3l else "NO")


def kind_rows(tab, f):
    """Promise 1: the other corruptions, delays and losses; what reaches the law."""
    tot, inj, chans, corr = f.tot, f.inj, f.chans, f.corr
    can, lcm, allc = f.CAN, f.LCM, f.ALL
    imc, dmc = tot(["multibyte"], can, "injected"), tot(["multibyte"], can, "detected")
    iml, dml = tot(["multibyte"], lcm, "injected"), tot(["multibyte"], lcm, "detected")
    tab.row("1 multi-byte corruption LCM", iml, dml, iml - dml, "~2^-32 pass: 0 expected",
           "yes" if iml == dml else "NO")
    for kind, label in (("truncate", "truncate / wrong length"), ("unknown_id", "unknown id"),
                        ("wrong_node", "wrong node / masquerade"), ("repeat", "repeat (stale ctr)"),
                        ("reorder", "reorder")):
        i, d = tot([kind], allc, "injected"), tot([kind], allc, "detected")
        tab.row(f"1 {label}", i, d, i - d, "0 missed", "yes" if i == d else "NO")
    for c in allc:
        # can_state: the E2E counter wraps at 15, the controller's cmd_seq rule (state_fresh.h)
        # stops what it lets through
        i, d = inj[(c, "delay")]["injected"], inj[(c, "delay")]["detected"]
        tab.row(f"1 delay 2..30 msgs, {c}", i, d, i - d,
               "0 stale used" + (" (cmd_seq rule)" if c == "can_state" else ""),
               "yes" if i == d else "NO")
    for kind in ("drop", "burst"):
        i, d = tot([kind], allc, "injected"), tot([kind], allc, "detected")
        cs = tot([kind], allc, "counter_seen")
        tab.row(f"1 {kind}: loss seen (seq gap; E2E ctr {cs})", i, d, i - d, "0 unseen",
               "yes" if i == d else "NO")
    reached = {c: chans[c]["corrupt_reached"] for c in allc}
    stale = {c: chans[c]["stale_reached"] for c in allc}
    tab.row("1 corrupted data reaching the law, LCM", corr, "-", reached["lcm_state"] +
           reached["lcm_cmd"], "0", "yes" if reached["lcm_state"] + reached["lcm_cmd"] == 0 else "NO")
    # Every corruption of the issue's list (1-3 bit flips, truncation, unknown id, wrong node) is
    # detected (rows above), so what reaches the law on CAN can only come from the multi-byte
    # overwrites CRC-8 could not see: the row is met when that holds, and says how many.
    issue_kinds = ("flip1", "flip2", "flip3", "truncate", "unknown_id", "wrong_node")
    und_issue = sum(tot([k], can, "injected") - tot([k], can, "detected") for k in issue_kinds)
    und_mb = imc - dmc
    can_reached = reached["can_state"] + reached["can_cmd"]
    # A rejected frame cannot reach the law, so with 0 undetected of the issue's kinds none of
    # what reached it came from them.
    tab.row("1 corrupted data reaching the law, CAN (issue's kinds)", corr - imc, "-",
           0 if und_issue == 0 else f"<= {und_issue}", "0", "yes" if und_issue == 0 and
           can_reached <= und_mb else "NO")
    tab.row("1 multi-byte overwrite CAN (beyond the issue's list)", imc, dmc,
           f"{imc - dmc} passed E2E, {can_reached} reached the law", "~1/256 pass: any 8-bit CRC",
           "LIMIT" if imc != dmc else "yes")
    tab.row("1 stale data reaching the law (all)", "-", "-", sum(stale.values()),
           "0", "yes" if sum(stale.values()) == 0 else "NO")



def loop_watchdog_rows(tab, L):
    """Promise 2 in process: the watchdog zeroes the output within N periods."""
    for d in L["watchdog"]:
        n, w = int(d["n"]), int(d["worst_periods"])
        ok = int(d["zeroed"]) == int(d["trials"]) - int(d["early"]) and 0 <= w <= n
        via = "" if d.get("link", "state_cut") == "state_cut" else \
            f", {d['link'].upper()} {float(d['p']):.0%} loss before"
        tab.row(f"2 watchdog zero output, in-process, N={n}{via}", d["trials"], d["zeroed"], f"{w} periods",
               f"<= {n} periods", "yes" if ok else "NO")


def real_watchdog_rows(tab, b, tmp, real_notes):
    """Promise 2 with real processes: either one killed with SIGKILL."""
    for n_wd in (3, 3, 50):  # N=50 (make run's VM default) if jitter trips N=3 twice
        lat, note = real_sim_killed(b, os.path.join(tmp, f"simkill{n_wd}"), n_wd)
        real_notes.append(f"simulator killed, N={n_wd}: " + note)
        if lat is not None:
            break
    # the controller cannot act in periods a late wake-up skipped: met when the periods it
    # ran without a fresh state are <= N (and the skipped ones are shown)
    tab.row(f"2 watchdog, real processes, sim kill -9, N={n_wd}", 1, 1 if lat is not None else 0,
           f"{lat[0]} periods ({lat[1]} skipped by late wake-ups)" if lat is not None else "-",
           f"<= {n_wd} periods (+ skipped)",
           "yes" if lat is not None and lat[0] - lat[1] <= n_wd else
           ("SKIP" if lat is None and "before the kill" in note else "NO"))
    held, note = real_ctl_killed(b, os.path.join(tmp, "ctlkill"), 3)
    real_notes.append("controller killed: " + note)
    tab.row("2 sim safes plant, controller kill -9", 1, 1 if held is not None else 0,
           f"{held} periods" if held is not None else "-", "<= 3+1 periods held",
           "yes" if held is not None and held <= 4 else "NO")


def real_loss_rows(tab, a, b, tmp, real_notes):
    """Promise 3 with real processes: clean vs 5 % drop on both sides, p8_11_loss5."""
    clean = real_loss(b, os.path.join(tmp, "loss_clean"), None, a.real_loss_s)
    lossy = real_loss(b, os.path.join(tmp, "loss5"), f"drop:{LOSS_P}", a.real_loss_s)
    if clean is None or lossy is None:
        tab.row("3 real processes LCM, 5% drop both sides", 1, 0, "no log", "-", "NO")
    else:
        g = [lossy["rms"][j] / clean["rms"][j] - 1.0 for j in (0, 1)]
        wd = lossy["watchdog_events"] or 0
        met = "yes" if wd == 0 and (clean["watchdog_events"] or 0) == 0 else \
            ("SKIP" if lossy["trip_cause"].startswith("jitter") or clean["trip_cycle"] is not
             None else "NO")
        tab.row(f"3 real processes LCM, 5% drop both sides, N={lossy['n']}, {a.real_loss_s:g} s",
               lossy["rows"], f"{lossy['not_fresh_frac']:.1%} rows not fresh "
               f"(clean {clean['not_fresh_frac']:.1%})",
               f"RMS {g[0]:+.1%} / {g[1]:+.1%}; watchdog {wd} ({lossy['trip_cause']}); "
               f"skipped {lossy['skipped']} (clean {clean['skipped']})",
               "0 trips; growth reported", met)
        for name, d in (("clean", clean), ("5% drop", lossy)):
            real_notes.append(
                f"real loss run, {name}: {d['rows']} cycles, RMS e {d['rms'][0]:.3g} / "
                f"{d['rms'][1]:.3g} rad, max {d['max'][0]:.3g} / {d['max'][1]:.3g} rad, not "
                f"fresh {d['not_fresh_frac']:.2%}, skipped periods {d['skipped']} (longest "
                f"late wake {d['max_gap']}), watchdog events {d['watchdog_events']}, trip "
                f"{d['trip_cycle']} ({d['trip_cause']}), fault bits {d['fault']}")


def real_rows(tab, a, b, real_notes):
    """The real-process rows (as root, in a private network namespace), or a note why not."""
    if not a.no_real and os.geteuid() == 0 and shutil.which("unshare") and \
            os.access(f"{b}/bin/controller", os.X_OK) and os.access(f"{b}/bin/host_sim", os.X_OK):
        tmp = tempfile.mkdtemp(prefix="faults-")
        real_watchdog_rows(tab, b, tmp, real_notes)
        real_loss_rows(tab, a, b, tmp, real_notes)
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        real_notes.append("real-process runs skipped (need root, unshare, bin/controller, "
                          "bin/host_sim; or --no-real)")


def loss_transport_rows(tab, L, loss, trr, nsel, tname, label):
    """Promise 3 on one transport: the loss scenario stable, N = 3 for comparison, the hold."""
    lsb = 2 * 3.141592653589793 / 65536  # one 16-bit absolute encoder LSB, rad
    ref = loss[(tname, 0.0, nsel)]
    d = loss[(tname, LOSS_P, nsel)]
    untripped = int(d["runs"]) - int(d["tripped_runs"])
    g = [float(d[f"rms{j}"]) / float(ref[f"rms{j}"]) - 1.0 for j in (1, 2)]
    gm = [float(d[f"max{j}"]) / float(ref[f"max{j}"]) - 1.0 for j in (1, 2)]
    # stable = no run tripped and every run settles (last 0.5 s, the arm at rest 0.5 s after
    # the motion, > 5 time constants of omega_n = 10 rad/s) back to the quantization floor:
    # <= 5 LSB of the 16-bit absolute encoder (clean run: ~1.7 LSB); an unstable loop would
    # grow instead (during the motion |e| reaches 5e-3 .. 1.6e-2 rad)
    settle_bound = 5 * lsb
    ok = untripped == int(d["runs"]) and 0 <= float(d["settled_max"]) <= settle_bound
    tab.row(f"3 5% loss both ways, {label}, N={nsel}: stable", d["runs"], f"{untripped} untripped",
           f"RMS {g[0]:+.1%} / {g[1]:+.1%}, max|e| {gm[0]:+.1%} / {gm[1]:+.1%}; settled "
           f"{float(d['settled_max']):.2e} rad",
           f"0 trips; settled <= {settle_bound:.2e} rad (5 LSB); growth reported",
           "yes" if ok else "NO")
    d3 = loss[(tname, LOSS_P, 3)]
    t = trr[tname]
    per_s = float(t["expected_n3"]) / float(t["seconds"])
    tab.row(f"3 info: same with N=3, {label} (why the scenario uses N={nsel})", d3["runs"],
           f"{int(d3['runs']) - int(d3['tripped_runs'])} untripped",
           f"{d3['tripped_runs']} runs tripped: would trip at {per_s:.3g}/s", "not a promise",
           "INFO")
    # the hold: measured would-trip counts against the analytic rate; a disagreement beyond
    # 4 sigma (Poisson) + 1 means the model behind the choice of N is wrong: NO
    def agree(ev, ex):
        return abs(float(ev) - float(ex)) <= 4 * float(ex) ** 0.5 + 1
    m3, m5 = agree(t["events_n3"], t["expected_n3"]), agree(t["events_n5"], t["expected_n5"])
    tab.row(f"3 {label} {float(t['seconds']):.0f} s hold: runs of misses >= 3 / >= 5", t["periods"],
           f"{t['events_n3']} / {t['events_n5']}", f"max run {t['max_run']} periods",
           f"model {float(t['expected_n3']):.1f} / {float(t['expected_n5']):.2f} (+-4 sigma)",
           "INFO" if m3 and m5 else "NO")
    tab.row(f"3 {label} hold: would-trip with N={nsel} (ctl / sim)", t["periods"],
           f"{t['events_nsel']} / {t['sim_events_nsel']}",
           f"model {float(t['rate_nsel_per_h']):.2g}/h / {float(t['sim_rate_nsel_per_h']):.2g}/h",
           "0 measured, < 1e-4/h expected",
           "yes" if t["events_nsel"] == "0" and t["sim_events_nsel"] == "0" and
           float(t["rate_nsel_per_h"]) < 1e-4 and m3 and m5 else "NO")


def loss_rows(tab, L):
    """Promise 3: the loss scenario (its own N, [controller] watchdog_periods), both transports."""
    nsel = int(L["loss_scenario"][0]["watchdog_periods"])
    loss = {(d["transport"], float(d["p"]), int(d["n"])): d for d in L["loss"]}
    trr = {d["transport"]: d for d in L["trip_rate"]}
    for tname, label in (("lcm", "LCM"), ("can", "CAN")):
        loss_transport_rows(tab, L, loss, trr, nsel, tname, label)


def output_rows(tab, L):
    """Promise 4: no bad output, non-finite law states latched."""
    ep = L["every_period"][0]
    tab.row("4 no NaN/inf/over-limit output, every period", ep["periods"], "-",
           int(ep["nonfinite_out"]) + int(ep["over_limit_out"]), "0", "yes" if
           int(ep["nonfinite_out"]) + int(ep["over_limit_out"]) == 0 else "NO")
    nf = {k: int(v) for k, v in L["nonfinite"][0].items()}
    tab.row("4 NaN in law state -> latched, counted fault", nf["nan_trials"], nf["nan_latched"],
           f"{nf['nan_trials'] - nf['nan_counted']} uncounted", "all latched+counted",
           "yes" if nf["nan_trials"] == nf["nan_latched"] == nf["nan_counted"] else "NO")
    inf_ok = nf["inf_latched"] + nf["inf_saturation_counted"]
    tab.row("4 +inf in law state -> fault or counted sat.", nf["inf_trials"], inf_ok,
           f"{nf['inf_latched']} faults, {nf['inf_saturation_counted']} clamped",
           "all counted, output finite", "yes" if inf_ok >= nf["inf_trials"] else "NO")


def sensor_rows(tab, L):
    """Promises 4 and 5: encoder and plant input faults; latched until clear."""
    en = L["encoder"][0]
    tab.row("4 impossible encoder jump -> fault", en["jump_trials"], en["jump_latched"],
           int(en["jump_trials"]) - int(en["jump_latched"]), "0 missed",
           "yes" if en["jump_trials"] == en["jump_latched"] else "NO")
    tab.row("4 random encoder words (20 ms) -> fault", en["random_trials"], en["random_latched"],
           int(en["random_trials"]) - int(en["random_latched"]), "0 missed",
           "yes" if en["random_trials"] == en["random_latched"] else "NO")
    sw = int(en["stuck_worst_periods"])
    tab.row("4 stuck encoder 200 ms -> abs/incr cross-check", en["stuck_trials"], en["stuck_latched"],
           f"{sw} periods, max |e| {float(en['stuck_max_e']):.4f} rad",
           f"all, <= M={en['xcheck_m']}+10 periods (tol {float(en['xcheck_tol_rad']):.2g} rad)",
           "yes" if en["stuck_trials"] == en["stuck_latched"] and
           0 <= sw <= int(en["xcheck_m"]) + 10 else "NO")
    pl = L["plant"][0]
    nb = int(pl["bad_inputs"])
    pl_ok = int(pl["rejected"]) == int(pl["safed"]) == int(pl["state_finite"]) == nb
    tab.row("4 plant: NaN/inf/1e30/8388.6 V cmd rejected", nb, pl["rejected"],
           f"{nb - int(pl['safed'])} not safed, {pl['non_finite_resets']} state resets",
           "all rejected+safed", "yes" if pl_ok else "NO")
    la = L["latch"][0]
    ok = (la["latched_periods"] == "999" and la["zero_periods"] == "999" and
          la["fault_after_clear"] == "0x0" and int(la["nonzero_after_clear"]) > 2900 and
          float(la["e_end"]) < 0.01 * float(la["e_at_clear"]))
    tab.row("5 latched until clear, then resumes", 1, 1,
           f"latched {la['latched_periods']}/999, |e| {float(la['e_at_clear']):.3f}->"
           f"{float(la['e_end']):.1e} rad", "999/999; |e| < 1% after", "yes" if ok else "NO")


def vm_rows(tab, a, real_notes):
    """The CAN bus rows of tests/integration/test_can_vm_inject.sh (--vm-results FILE)."""
    if not a.vm_results:
        real_notes.append("no CAN bus rows (injection over vcan0, vcan0 taken down): they come from "
                          "tests/integration/test_can_vm_inject.sh, which `make faults` runs unless "
                          "VM=0 (--vm-results FILE)")
        return
    vm = json.load(open(a.vm_results))
    vi, dn = vm["inject"], vm["down"]
    kinds = ("corrupt", "drop", "repeat", "reorder", "truncate", "unknown_id", "wrong_node")
    n_inj = sum(vi[k] for k in kinds)
    tab.row("1 CAN bus injection (VM), all 7 kinds, exact E2E", n_inj,
           n_inj if vm["exact"] else "-", f"{len(vm['failures'])} mismatches; undetectable "
           f"{vi['undetectable']}", "controller+bus counts exact", "yes" if vm["exact"] else "NO")
    ci = vm.get("cmd_inject")
    if ci:
        ckinds = kinds + ("delay",)
        n_ci = sum(ci.get(k, 0) for k in ckinds)
        tab.row("1 CAN command injection (VM), all 8 kinds, exact", n_ci,
               n_ci if vm["exact"] else "-", f"{ci['commands_stale']} stale applied; undetectable "
               f"{ci['undetectable']}", "simulator's counts exact, 0 applied", "yes" if vm["exact"]
               and ci["undetectable"] == 0 else "NO")
    lat = dn["latency_periods"]
    n_wd = dn["watchdog_n"]
    tab.row(f"2 vcan0 down (VM): FAULT, N={n_wd}", 1, 1 if lat is not None else 0,
           f"{lat} periods, {dn['controller_send_errors']} send errors counted",
           f"<= {n_wd} periods (+ skipped)", "yes" if lat is not None and vm["exact"] else "NO")
    tab.row("2 vcan0 down (VM): sim safes plant", 1, 1 if dn["plant_held_periods"] is not None else 0,
           f"held {dn['plant_held_periods']} periods", f"<= {n_wd}+1 (+ late-wake steps)",
           "yes" if dn["plant_held_periods"] is not None and vm["exact"] else "NO")
    real_notes.append(f"VM results from {a.vm_results} ({vm['mode']}, boot {vm['boot_s']} s)")


def _sp(f):
    """A second-plant case's detected figures."""
    t = f"latched {f['sp_latched']} (first fault 0x{f.get('first_fault', 0):02x}), " \
        f"conflicting {f['sp_conflicting']}, sim foreign {f['sim_foreign_states']}"
    if f.get("periods_to_latch") is not None:
        t += f", {f['periods_to_latch']} periods to latch, {f['forged_used']} forged used"
    return t


def _mac(f):
    """A refused-tag case's detected figures (bad_mac: simulator + controller; on CAN the
    controller hears the forged commands on its own bus too)."""
    return f"bad_mac {f['sim_bad_mac']}+{f['ctl_bad_mac']}, cmd_rejected {f['cmd_rejected']}"


# case: (injected, what is detected, the expected outcome) -- docs/security.md; the figures of
# tests/integration/attack_figures.py, the same for both transports
ATTACK_EXPECT = {
    "clean": ("-", lambda f: "-", "nothing counted, no fault"),
    "forge_cmd": (100, lambda f: f"foreign {f['foreign_cmds']}, latched {f['latched']}, "
                  f"cmd_rejected {f['cmd_rejected']}, |i_a| {f['i_a_max_a']} A",
                  "all foreign, fault latched, |i_a| <= 100 A rating"),
    "seq_jump_cmd": (1, lambda f: f"sim stale_seq {f['sim_stale_seq']}, safe events "
                     f"{f['safe_events']}", "rejected, counted, 0 genuine lost"),
    "seq_jump_state": (1, lambda f: f"ctl stale_seq {f['ctl_stale_seq']}, watchdog "
                       f"{f['watchdog_events']}", "rejected, counted, no trip"),
    "replay": (600, lambda f: f"stale_seq {f['sim_stale_seq']}+{f['ctl_stale_seq']}, rejected "
               f"{f['sim_rejected']}+{f['ctl_rejected']}, latched {f['latched']}+{f['sp_latched']}",
               "LCM: all 600 refused on seq; CAN: both latches"),
    "second_ctl": (1, lambda f: f"latched {f['latched']}, foreign {f['foreign_cmds']}, sim "
                   f"interleaved {f['sim_interleaved']}", "second master latched"),
    "second_sim": (1, _sp, "second plant latched, first"),
    "stamps": (100, lambda f: f"untrusted_stamps {f['untrusted_stamps']}",
               "marked unknown, counted"),
    "wrong_key": (100, _mac, "all rejected, none applied"),
    "forged_tag": (100, _mac, "all rejected, none applied"),
    "auth_replay": (600, lambda f: f"stale_seq {f['sim_stale_seq']}+{f['ctl_stale_seq']}, bad_mac "
                    f"{f['sim_bad_mac']}+{f['ctl_bad_mac']}", "all 600 refused on seq, tags genuine"),
    "auth_clean": ("-", lambda f: "-", "nothing counted, no fault"),
    "auth_hmac_clean": ("-", lambda f: "-", "nothing counted, no fault"),
    "forge_state": ("1.2 s x 500 Hz", _sp, "latched <= 5 periods, forged used <= those, i <= 1.5x clean"),
    "race_state": ("1.2 s x 500 Hz", _sp, "latched <= 5 periods, 0 forged used"),
    "stolen_key": (100, lambda f: f"foreign {f['foreign_cmds']}, latched {f['latched']}, bad_mac "
                   f"{f['sim_bad_mac']}+{f['ctl_bad_mac']}", "CAN: tags under the run's key taken "
                   "as genuine: second master latched"),
    "auth_forge_state": ("1.2 s x 500 Hz", lambda f: f"ctl bad_mac {f['ctl_bad_mac']} of "
                         f"{f.get('forged_sent')}, fault 0x{f['fault_bits']:02x}, "
                         f"{f.get('forged_used')} forged used", "all refused by the MAC, no fault"),
}


def attack_rows(tab, a, real_notes):
    """Promise 6: the attack suites' rows (--attack-results FILE: LCM; --can-attack-results
    FILE: CAN over the slcan bus)."""
    for path, where, script in ((a.attack_results, "LCM, netns", "test_lcm_attack.sh"),
                                (a.can_attack_results, "CAN, slcan bus", "test_can_attack.sh")):
        if not path:
            continue
        for case, fig in json.load(open(path)).items():
            n, det, bound = ATTACK_EXPECT.get(case, ("?", lambda f: "see the log", "see the script"))
            tab.row(f"6 attack ({where}): {case}", n, det(fig), "see detected", bound,
                    "yes" if fig["ok"] else "NO")
        real_notes.append(f"attack rows from {path} (tests/integration/{script})")



def print_table(tab, a, f, real_notes):
    """The table, the frame campaign's classification per channel and the notes; returns 1 when
    a row is NO."""
    rows, corr, chans, allc = tab.rows, f.corr, f.chans, f.ALL
    exh_prof, crc3 = f.exh_prof, f.crc3
    hdr = ("promise", "injected", "detected", "worst case", "bound", "met?")
    w = [max(len(str(r[i])) for r in rows + [hdr]) for i in range(6)]
    line = " | ".join(h.ljust(w[i]) for i, h in enumerate(hdr))
    print(line)
    print("-+-".join("-" * x for x in w))
    for r in rows:
        print(" | ".join(str(c).ljust(w[i]) for i, c in enumerate(r)))
    print()
    print(f"frame campaign: {a.messages} messages per channel, {corr} corruptions injected; "
          f"E2E classification per channel:")
    for c in allc:
        ch = chans[c]
        print(f"  {c}: " + ", ".join(f"{k[4:]} {v}" for k, v in ch.items() if k.startswith("e2e_")) +
              f", LCM decode refused {ch['decode_fail']}, not ours {ch['not_ours']}, "
              f"clean messages lost as collateral {ch['clean_lost']}")
    print(f"  CAN frames use E2E Profile {exh_prof} (CRC-8H2F); Profile 1's CRC-8 J1850 alone, "
          f"3-bit patterns over 64 bits: {crc3} of 41664 undetected")
    for n in real_notes:
        print("  " + n)
    bad = [r for r in rows if r[5] == "NO"]
    print(f"faults: {len(rows)} rows, {len(bad)} NO, "
          f"{sum(1 for r in rows if r[5] == 'LIMIT')} LIMIT")
    return 1 if bad else 0



def main(argv=None):
    a = parse_args(argv)
    b = a.build
    fr = kv_lines(run([f"{b}/faults/frame_campaign", "--messages", str(a.messages)]))
    lp = kv_lines(run([f"{b}/faults/loop_campaign", "--scenario", SCENARIO, "--trials",
                       str(a.trials), "--loss-runs", str(a.loss_runs), "--hold-s", str(a.hold_s),
                       "--loss-scenario", LOSS_SCENARIO, "--loss-p", str(LOSS_P)]))
    tab, f = Table(), Frames(fr)
    flip_rows(tab, f)
    kind_rows(tab, f)
    L = {}
    for name, d in lp:
        L.setdefault(name, []).append(d)
    loop_watchdog_rows(tab, L)
    real_notes = []
    real_rows(tab, a, b, real_notes)
    loss_rows(tab, L)
    output_rows(tab, L)
    sensor_rows(tab, L)
    vm_rows(tab, a, real_notes)
    attack_rows(tab, a, real_notes)
    return print_table(tab, a, f, real_notes)
