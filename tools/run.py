#!/usr/bin/env python3
"""The main job (`make run`): simulator + controller over a link, one scenario, then the report.

usage: tools/run.py [--build DIR] [--scenario F] [--transport T] [--mode M] [--duration S]
                    [--out DIR] [--watchdog-periods N] [--netns auto|host] [--baseline 1|0]
                    [--lcm-log 1|0] [--mcap 1|0] [--set SECTION.KEY=VALUE]...
                    [--cpu N] [--sim-cpu N]
(`make run SCENARIO=... TRANSPORT=lcm|lcm://PROVIDER|socketcan://vcan0 MODE=realtime|lockstep
DURATION=S WATCHDOG=N LCMLOG=1 CPU=N SIM_CPU=N` passes these; --cpu pins the controller
(and so the cyclictest baseline, which runs on the controller's CPU), --sim-cpu the simulator; the default duration is the scenario's [sim]
duration_s. Watchdog N: --watchdog-periods given -> both processes; else the scenario's
[controller] watchdog_periods (the controller reads it, serve is passed the same N); else 50.)

Steps: checks the inputs (an unknown transport, a missing CAN interface, a bad scenario, a
scenario without a [controller] section (a plant data set, scenarios/plant/) or one whose
[sim] period_s is not 1 ms (harness-only: the 20 kHz current loop p5_3_fw) is ONE line on stderr
and exit status 2); for LCM udpm, as root it re-runs itself inside a private
network namespace `unshare -n` with lo up + multicast and the 224.0.0.0/4 route, so the traffic
never leaves the machine, and says so (--netns host / NETNS=host: use the host's network); not
root and no multicast route: names the two commands that add one, exit 2; then it starts the controller (which waits for the first state) and
`host_sim serve`, waits for the controller, stops the simulator with SIGTERM, then writes into
out/<scenario>-<UTC time>/: the processes' files (ctl.csv, plant.csv, timing.csv,
timing-meta.json, controller-stats.json, sim-stats.json, *.log), joints.png (positions, errors;
joint-space laws) or task.png (base posture; tip and contact force in the plane frame),
torques.png (joint torques and inputs), the timing report of tools/timing_report.py (report.md,
latency_hist.png, ...) behind the control result and the run summary (tools/run_report.py: the
problem's statement, the measured figures against the conformance bound, pass or fail, step
metrics), and prints the verdict and the summary: the control result in the plant kind's terms, latency p50/p99/max, round trip p50/p99, overruns, faults.
Control result per plant kind (true plant state of plant.csv):
  arm2 (no plane), joint: tracking RMS and max |e| per controlled joint (joint: joint 1 only);
  arm2 + plane (9.3, 9.10): tip along x_c and y_c of the plane frame at the end of the run, and
    the mean force of the tip on the plane along y_c over the last 0.5 s, next to the law's goal;
  base (11.16, 11.18): distance of the true posture to the origin at start and end, final heading.
Ctrl-C stops both processes (they get the SIGINT too) and the files still get written.

--mcap 1 (MCAP=1): the run folder exported to out/<run>/run.mcap by tools/run_mcap.py (joint
states, commands, plant truth, timing, faults, and with LCMLOG=1 every LCM channel), for Foxglove
Studio and PlotJuggler.

--lcm-log 1 (LCMLOG=1, LCM udpm only): lcm-logger (the .venv's lcm wheel) records every
channel of the run's LCM URL into out/<run>/lcm.log, started inside the same private network
namespace before the controller and stopped with SIGINT after both processes (its own output:
lcm-logger.log); the timing report then has the "LCM channels (lcm-logger log)" section: per
channel message count, rate and inter-arrival percentiles on the logger's clock.

Tracking error: e_k = q_d(cycle k) - q_true(plant time of the state used in cycle k), the
controller's reference minus the simulator's true (unquantized) joint angle of the state it acted
on. In lockstep this is exactly the harness's e (tools/harness/harness.h); in real time it also
holds the state's age.

--set SECTION.KEY=VALUE (SET="controller.joint1.kp=6.25 controller.joint1.kv=32"): scenario
overrides, passed to both processes (and to the harness check and `host_sim values`), checked by
the scenario readers as the file's own values (a bad one: their one line, exit 2); recorded in
timing-meta.json, sim-stats.json and report.md.

Exit status: 0 done, 1 a process failed at run time, 2 bad input.
"""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from version import add_version

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_LCM = "lcm://udpm://239.255.76.67:7667?ttl=0"
MCAST_GROUP = "239.255.76.67"
NETNS_ENV = "ROBOT_RUN_IN_NETNS"
LOGGER_READY_S = 0.2  # after lcm-logger opened its file: it subscribes right after (lcm-logger.c)


def die(msg, code=2):
    print(f"make run: {msg}", file=sys.stderr)
    sys.exit(code)


# The numbers run.py needs: {name: (SECTION.KEY, default when the file does not set it)}; the
# defaults are the readers' (docs/scenario-format.md).
SCENARIO_NUMBERS = {
    "period_s": ("sim.period_s", 0.001), "duration_s": ("sim.duration_s", 1.0),
    "plane_angle_rad": ("controller.interaction.plane_angle_rad", 0.0),
    "p0_x_m": ("controller.interaction.p0_x_m", 0.0),
    "p0_y_m": ("controller.interaction.p0_y_m", 0.0),
    "path_len_m": ("controller.interaction.path_len_m", 0.0),
    "y_off_m": ("controller.interaction.y_off_m", 0.0),
    "f_d_n": ("controller.interaction.f_d_n", 0.0),
}


def set_args(sets):
    """The programs' arguments for the overrides: --set S for each."""
    return [x for s in sets for x in ("--set", s)]


def scenario_numbers(sim_bin, path, keys, sets=()):
    """The numbers of keys (SECTION.KEY) in the scenario file, None where the file does not set
    one, as `host_sim values` reads them: the scenario readers' own grammar (a C float, pi, A*pi,
    pi/B, A*pi/B; msgs/host/scenario_file.h), so run.py cannot read a value differently.
    A value that is not a number: one line, exit 2."""
    r = subprocess.run([sim_bin, "values", "--scenario", path] + set_args(sets) + list(keys),
                       capture_output=True, text=True, errors="replace")
    lines = r.stdout.split()
    if r.returncode != 0 or len(lines) != len(keys):
        die(f"bad scenario: {(r.stderr.strip().splitlines() or ['host_sim values failed'])[0]}")
    return [None if v == "-" else float(v) for v in lines]


def scenario_info(path, sim_bin, sets=()):
    """What the run and its summary need from the INI: plant kind, period, the controller.
    Numbers come from sim_bin (`host_sim values`), the words from configparser; the overrides
    (SECTION.KEY=VALUE, already checked by the readers) over both, split as the readers split
    them (msgs/host/scenario_file.h)."""
    import configparser
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    cp.read(path)
    for s in sets:
        sec_key, _, value = s.partition("=")
        sec, _, key = sec_key.rpartition(".")
        if not cp.has_section(sec.strip()):
            cp.add_section(sec.strip())
        cp.set(sec.strip(), key.strip(), value.strip())
    g = lambda sec, key, dflt: cp.get(sec, key, fallback=dflt).strip()
    got = scenario_numbers(sim_bin, path, [k for k, _ in SCENARIO_NUMBERS.values()], sets)
    num = {name: dflt if v is None else v
           for (name, (_, dflt)), v in zip(SCENARIO_NUMBERS.items(), got)}
    info = {"kind": g("plant", "kind", "arm2"), "drive": g("plant", "drive", "torque"),
            "plane": g("plant", "plane", "false").lower() in ("true", "1"),
            "period_s": num["period_s"], "duration_s": num["duration_s"],
            "has_controller": cp.has_section("controller"), "overrides": list(sets),
            "watchdog_periods": g("controller", "watchdog_periods", ""),
            "ctl": g("controller", "kind", "zero"),
            "joints": {"1": [1], "2": [2], "1,2": [1, 2], "both": [1, 2]}.get(
                g("controller", "joints", "none").replace(" ", ""), [])}
    info["plane_angle_rad"] = num["plane_angle_rad"]
    info["p0_m"] = (num["p0_x_m"], num["p0_y_m"])
    for k in ("path_len_m", "y_off_m", "f_d_n"):
        info[k] = num[k]
    return info


def kind_label(info):
    k = info["kind"]
    if k == "arm2":
        k += f" ({info['drive']} drive{', plane' if info['plane'] else ''})"
    return k


def default_scenario():
    for name in ("p8_11_gains_b.ini",):
        p = os.path.join("scenarios", name)
        if os.path.exists(os.path.join(TOP, p)):
            return p
    cands = sorted(f for f in os.listdir(os.path.join(TOP, "scenarios")) if f.startswith("p8_11"))
    for f in cands:
        with open(os.path.join(TOP, "scenarios", f)) as fh:
            if "[controller]" in fh.read():
                return os.path.join("scenarios", f)
    die("no Problem 8.11 scenario with a [controller] section in scenarios/ (give SCENARIO=...)")


def resolve_transport(t):
    """Returns the link URL, or exits 2 with one line."""
    if t in ("", "lcm"):
        return DEFAULT_LCM
    if t.startswith("lcm://"):
        return t
    if t.startswith("socketcan://"):
        ifname = t[len("socketcan://"):].split("?", 1)[0]  # ?e2e=1: the E2E profile (link.h)
        if not ifname:
            die("TRANSPORT=socketcan:// needs an interface name, e.g. socketcan://vcan0")
        if not os.path.exists(f"/sys/class/net/{ifname}"):
            die(f"no CAN interface '{ifname}' (create one: ip link add dev {ifname} type vcan && "
                f"ip link set {ifname} up; this host's kernel may have no CAN at all: "
                f"see docs/vcan-vm.md)")
        return t
    die(f"unknown TRANSPORT '{t}' (use lcm, lcm://PROVIDER or socketcan://IFNAME)")


def has_mcast_route():
    r = subprocess.run(["ip", "route", "get", MCAST_GROUP], capture_output=True, text=True)
    return r.returncode == 0


def reexec_in_netns():
    print("make run: running inside a private network namespace (unshare -n: lo up + multicast, "
          "route 224.0.0.0/4 dev lo), so the LCM traffic never leaves this machine "
          "(NETNS=host to use the host's network)", file=sys.stderr)
    env = dict(os.environ)
    env[NETNS_ENV] = "1"
    script = ('ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && '
              'exec "$0" "$@"')
    os.execvpe("unshare", ["unshare", "-n", "bash", "-c", script, sys.executable,
                           os.path.abspath(__file__)] + sys.argv[1:], env)


# ---------------------------------------------------------------- numbers
def nearest_rank(sorted_vals, p):
    """docs/timing-format.md: x(ceil(p N / 100)), exact (no interpolation)."""
    n = len(sorted_vals)
    if n == 0:
        return None
    k = -(-p * n // 100)  # ceil for integer p
    return sorted_vals[max(1, int(k)) - 1]


def read_csv(path):
    from timing.runfiles import read_run_csv
    return read_run_csv(path)


def tracking(run):
    """Per joint RMS and max |e| (rad), and the arrays for the plots."""
    import numpy as np
    ctl = read_csv(os.path.join(run, "ctl.csv"))
    plant = read_csv(os.path.join(run, "plant.csv"))
    if ctl is None or plant is None or ctl.size == 0 or plant.size == 0:
        return None
    ctl = np.atleast_1d(ctl)
    plant = np.atleast_1d(plant)
    period = np.rint(plant["t_s"] / 1e-3).astype(np.int64)
    index = {int(p): i for i, p in enumerate(period)}
    seq = ctl["state_seq"].astype(np.int64)
    rows = np.array([index.get(int(s), -1) for s in seq])
    ok = rows >= 0
    out = {"t": ctl["t_s"][ok], "n": int(ok.sum()), "joints": []}
    for j in (1, 2):
        qd = ctl[f"q_d{j}_rad"][ok]
        q = plant[f"q{j}_rad"][rows[ok]]
        e = qd - q
        out["joints"].append({"rms_rad": float(np.sqrt(np.mean(e * e))) if e.size else None,
                              "max_rad": float(np.max(np.abs(e))) if e.size else None,
                              "q_d": qd, "q": q, "e": e})
    out["plant"] = plant
    # the rows up to the last state the controller acted on: after the controller stops, the
    # simulator runs on safed (zero input) until it gets SIGTERM
    out["plant_used"] = plant[:int(rows[ok].max()) + 1] if ok.any() else plant
    out["ctl"] = ctl
    return out


def latency(run):
    import numpy as np
    d = read_csv(os.path.join(run, "timing.csv"))
    res = {}
    if d is None:
        return None
    for k in ("wake_latency_ns", "compute_ns", "rtt_ns", "up_ns", "sim_ns", "down_ns",
              "state_age_ns"):
        x = sorted(int(v) for v in d[k] if v >= 0)
        res[k] = {"p50": nearest_rank(x, 50), "p99": nearest_rank(x, 99),
                  "max": x[-1] if x else None, "n": len(x)}
    res["overruns"] = int(d["overrun"].sum())
    res["skipped"] = int(d["skipped"].sum())
    return res


def figures(run, tr, info, name):
    """The run's figures, drawn by tools/plots.py (the project's one plotting tool): joints.png
    (references and true angles, errors; joint-space laws) or task.png (base posture, or tip and
    contact force in the plane frame), torques.png, and the problem's own figure when its table
    has one for the scenario (e.g. p8_14.png). Returns the PNG file names."""
    sys.path.insert(0, os.path.join(TOP, "tools"))
    try:
        import plots as plotlib
        return plotlib.run_figures(run, name, info)
    except Exception as e:  # noqa: BLE001 - a figure must not cost the run's report
        print(f"make run: tools/plots.py could not draw this run ({e})", file=sys.stderr)
        return []
    finally:
        sys.path.pop(0)


def us(v):
    return "n/a" if v is None else f"{v / 1e3:.1f} us"


def wrap_pi(x):
    import math
    return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))


def plant_lines(tr, info):
    """The control result in the terms of the plant kind (true plant state of plant.csv)."""
    import math
    import numpy as np
    lines = []
    if tr is None:
        return ["no control result: the controller recorded no cycle with a matching state"]
    p = tr["plant_used"]
    if info["kind"] == "base":
        # 11.16 / 11.18 regulate to the origin (11.18 also theta = 0); true posture, not odometry
        rho = np.hypot(p["x_m"], p["y_m"])
        lines.append(f"base: distance to the origin {rho[0]:.4f} m at start -> {rho[-1]:.4f} m "
                     f"at t = {p['t_s'][-1]:.3f} s (true posture); final heading "
                     f"{wrap_pi(float(p['theta_rad'][-1])):+.4f} rad"
                     + (" (11.18 drives it to 0)" if info["ctl"] == "base_posture" else
                        " (11.16 regulates position only)"))
        return lines
    if info["kind"] == "arm2" and info["plane"]:
        a = info["plane_angle_rad"]
        xc = np.array([math.cos(a), math.sin(a)])
        yc = np.array([-math.sin(a), math.cos(a)])
        tip = np.stack([p["tip_x_m"] - info["p0_m"][0], p["tip_y_m"] - info["p0_m"][1]], axis=1)
        f = np.stack([p["f_x_n"], p["f_y_n"]], axis=1)
        t = p["t_s"]
        last = t >= t[-1] - 0.5  # the last 0.5 s
        along, normal = float(tip[-1] @ xc), float(tip[-1] @ yc)
        f_on_plane = float(np.mean(-(f[last] @ yc)))  # force of the tip on the plane, along y_c
        want = (f"desired f_d {info['f_d_n']:g} N" if info["ctl"] == "hybrid" else
                f"impedance offset y_off {info['y_off_m'] * 1e3:g} mm")
        lines.append(f"tip in the plane frame at t = {t[-1]:.3f} s: along x_c {along:.5f} m (path "
                     f"end {info['path_len_m']:g} m), along y_c {normal * 1e3:.3f} mm; force of "
                     f"the tip on the plane along y_c {f_on_plane:.2f} N (mean, last 0.5 s; "
                     f"{want})")
        return lines
    joints = info["joints"] or [1, 2]
    if info["kind"] in ("joint", "motor"):
        joints = [1]  # one actuator
    for j in joints:
        J = tr["joints"][j - 1]
        lines.append(f"joint {j}: tracking RMS {J['rms_rad'] * 1e3:.3f} mrad, "
                     f"max |e| {J['max_rad'] * 1e3:.3f} mrad ({tr['n']} cycles)")
    return lines


def summary_text(run, tr, lat, cstats, sstats, info):
    lines = [f"plant {kind_label(info)}, controller {info['ctl']}"] + plant_lines(tr, info)
    w, r = lat["wake_latency_ns"], lat["rtt_ns"]
    lines.append(f"wake-up latency p50 {us(w['p50'])}, p99 {us(w['p99'])}, max {us(w['max'])}")
    lines.append(f"round trip p50 {us(r['p50'])}, p99 {us(r['p99'])} ({r['n']} answered); "
                 f"up p50 {us(lat['up_ns']['p50'])}, sim {us(lat['sim_ns']['p50'])}, "
                 f"down {us(lat['down_ns']['p50'])}")
    lines.append(f"overruns {lat['overruns']}, skipped periods {lat['skipped']}, "
                 f"cycles {cstats.get('cycles')}")
    e2e = cstats.get("link", {}).get("e2e", {})
    lines.append(f"faults: watchdog events {cstats.get('watchdog_events')}, fault bits "
                 f"0x{int(cstats.get('fault_bits', 0)):x}, app fault periods "
                 f"{cstats.get('app', {}).get('fault_periods')}; E2E rejected "
                 f"{cstats.get('link', {}).get('rejected')} ({', '.join(f'{k} {v}' for k, v in e2e.items())})")
    if sstats:
        lines.append(f"simulator: {sstats.get('periods')} periods, safe events "
                     f"{sstats.get('safe_events')}, late wake-ups {sstats.get('late_wakeups')}")
        pe, sm, ps = sstats.get("plant_err", {}), cstats.get("second_master", {}), cstats.get("plant_status", {})
        lines.append(f"drive: saturated at its rating {pe.get('saturated')} periods, current-limited "
                     f"{pe.get('current_limited')}, commands rejected {pe.get('cmd_rejected')}; "
                     f"second master: foreign commands {sm.get('foreign_cmds')}, latched "
                     f"{sm.get('events')}; plant reported command stale {ps.get('cmd_stale')} states "
                     f"({ps.get('safe_events')} events); stale seq {cstats.get('link', {}).get('stale_seq')} "
                     f"(controller), {sstats.get('link_security', {}).get('stale_seq')} (simulator); "
                     f"wrong MAC {cstats.get('link', {}).get('bad_mac')}, "
                     f"{sstats.get('link_security', {}).get('bad_mac')}; untrusted stamps "
                     f"{cstats.get('untrusted_stamps')}")
    lines.append(f"SCHED_FIFO {'granted' if cstats.get('sched_fifo') else 'NOT granted'}, "
                 f"mlockall {'granted' if cstats.get('mlockall') else 'NOT granted'}")
    return lines


def lcm_logger_bin():
    """The lcm-logger executable of the lcm wheel. The wheel's .venv/bin/lcm-logger is a Python
    wrapper that runs it as a child and returns on SIGINT without waiting for it, so the binary is
    started directly: then SIGINT reaches the logger itself and wait() means its log is closed."""
    try:
        import lcm
        p = os.path.join(lcm.LCM_BIN_DIR, "lcm-logger")
        if os.access(p, os.X_OK):
            return os.path.normpath(p)
    except (ImportError, AttributeError):
        pass
    return shutil.which("lcm-logger")


def start_lcm_logger(url, run):
    """lcm-logger on the run's LCM URL (without the link's lcm:// prefix), writing run/lcm.log.
    Returns the process once the logger has opened the file and had LOGGER_READY_S to subscribe;
    exits 1 when it cannot start."""
    exe = lcm_logger_bin()
    if exe is None:
        die("LCMLOG=1: lcm-logger not found (the .venv's lcm wheel provides it: tools/setup.sh)", 1)
    path = os.path.join(run, "lcm.log")
    if os.path.exists(path):
        os.remove(path)
    out = open(os.path.join(run, "lcm-logger.log"), "w")
    p = subprocess.Popen([exe, "--lcm-url", url[len("lcm://"):], "--force", path],
                         stdout=out, stderr=subprocess.STDOUT)
    out.close()
    t_end = time.monotonic() + 5.0
    while not os.path.exists(path):
        if p.poll() is not None or time.monotonic() > t_end:
            if p.poll() is None:
                p.kill()
                p.wait()
            die(f"LCMLOG=1: lcm-logger did not start (see {run}/lcm-logger.log)", 1)
        time.sleep(0.01)
    time.sleep(LOGGER_READY_S)
    return p


def stop_lcm_logger(p, run):
    """SIGINT (lcm-logger then flushes and closes the log), SIGKILL after 10 s."""
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    try:
        rc = p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        rc = p.wait()
    if rc not in (0, -signal.SIGINT):
        print(f"make run: lcm-logger exit status {rc} (see {run}/lcm-logger.log)", file=sys.stderr)


def unique_run_dir(name):
    """out/<name>-<UTC time>, with -2, -3, ... when a run started in the same second has it."""
    base = os.path.join("out", f"{name}-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}")
    os.makedirs("out", exist_ok=True)
    for k in range(1, 1000):
        run = base if k == 1 else f"{base}-{k}"
        try:
            os.mkdir(run)
            return run
        except FileExistsError:
            continue
    die(f"cannot create a run folder next to {base}", 1)


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


# ---------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description="the main job: simulator + controller + report")
    add_version(ap, "run")
    ap.add_argument("--build", default="build")
    ap.add_argument("--scenario", default="")
    ap.add_argument("--transport", default="lcm")
    ap.add_argument("--mode", default="realtime")
    ap.add_argument("--duration", default="")
    ap.add_argument("--out", default="")
    # "" = not given (make run without WATCHDOG): see the rule at `common` below
    ap.add_argument("--watchdog-periods", default="")
    ap.add_argument("--baseline", default="1",
                    help="1: take a cyclictest baseline after a real-time run; 0: don't")
    ap.add_argument("--netns", default="auto",
                    help="auto: as root, run udpm inside a private network namespace; host: don't")
    ap.add_argument("--lcm-log", default="0",
                    help="1: record the LCM traffic with lcm-logger into RUN/lcm.log; 0: don't")
    ap.add_argument("--mcap", default="0",
                    help="1: export the run folder to RUN/run.mcap (tools/run_mcap.py); 0: don't")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="scenario override for both processes (repeatable)")
    ap.add_argument("--cpu", default="", help="pin the controller to this CPU (--cpu N)")
    ap.add_argument("--sim-cpu", default="", help="pin the simulator to this CPU (--cpu N)")
    a = ap.parse_args()
    os.chdir(TOP)

    if a.mode not in ("realtime", "lockstep"):
        die(f"unknown MODE '{a.mode}' (use realtime or lockstep)")
    url = resolve_transport(a.transport)
    if a.lcm_log not in ("0", "1"):
        die(f"LCMLOG={a.lcm_log}: expected 1 or 0")
    if a.mcap not in ("0", "1"):
        die(f"MCAP={a.mcap}: expected 1 or 0")
    if a.lcm_log == "1" and not (url.startswith("lcm://") and "udpm://" in url):
        die(f"LCMLOG=1 records LCM udpm traffic from a third process, but TRANSPORT is {url} "
            "(CAN: make run-can-vm logs the bus with candump)")
    scenario = a.scenario or default_scenario()
    if not os.path.isfile(scenario):
        die(f"{scenario}: no such scenario file")
    ctl_bin = os.path.join(a.build, "bin", "controller")
    sim_bin = os.path.join(a.build, "bin", "host_sim")
    harness_bin = os.path.join(a.build, "bin", "harness")
    for b in (ctl_bin, sim_bin, harness_bin):
        if not os.access(b, os.X_OK):
            die(f"{b} is missing (build it: make {b})", 1)
    # the scenario, both parts (plant + controller), checked in process: one line, exit 2
    chk = subprocess.run([harness_bin, "--scenario", scenario, "--duration", "0.001", "--quiet"]
                         + set_args(a.set), capture_output=True, text=True, errors="replace")
    if chk.returncode == 2:
        msg = (chk.stderr.strip().splitlines() or ["bad scenario"])[0]
        die(f"bad scenario: {msg}")
    info = scenario_info(scenario, sim_bin, a.set)
    if not info["has_controller"]:
        die(f"{scenario} has no [controller] section: a plant data set (run it open loop with "
            f"`{sim_bin} run --scenario {scenario}`), not a closed-loop scenario")
    if abs(info["period_s"] - 1e-3) > 1e-12:
        die(f"{scenario} is harness-only: [sim] period_s = {info['period_s']:g} s, but the "
            f"controller and simulator processes run at 1 kHz (run it in process: "
            f"{harness_bin} --scenario {scenario})")
    if a.duration:
        try:
            if not float(a.duration) > 0:
                raise ValueError
        except ValueError:
            die(f"DURATION={a.duration}: expected seconds > 0")
    # default: the scenario's own length ([sim] duration_s), as the harness and lockstep use it
    duration = a.duration or f"{info['duration_s']:g}"

    udpm = url.startswith("lcm://") and "udpm://" in url
    if a.netns not in ("auto", "host"):
        die(f"NETNS={a.netns}: expected auto or host")
    # As root, udpm runs in a private network namespace by default, route or not: the traffic
    # then cannot leave this machine and parallel runs cannot hear each other. NETNS=host uses the
    # host's network instead (to watch the run with lcm-spy or lcm-logger from outside).
    if udpm and os.environ.get(NETNS_ENV) != "1" and os.geteuid() == 0 and a.netns == "auto":
        reexec_in_netns()
    if udpm and not has_mcast_route():
        die("no multicast route for the LCM group: add one with `ip link set lo multicast on` "
            "and `ip route add 224.0.0.0/4 dev lo` (or run as root: make run then uses a private "
            "network namespace)")

    name = os.path.splitext(os.path.basename(scenario))[0]
    run = a.out or unique_run_dir(name)
    os.makedirs(run, exist_ok=True)
    print(f"make run: {scenario}{''.join(' --set ' + s for s in a.set)}, {a.mode}, {duration} s "
          f"over {url} -> {run}", file=sys.stderr)

    # Watchdog N (WATCHDOG): given -> both processes get it (it overrides the scenario's key);
    # else the scenario's [controller] watchdog_periods -> the controller reads it from the file and
    # the simulator (which skips the controller's sections) gets the same N; else 50 for both
    # (this VM's wake-ups of 10-70 ms would trip the controller's own default of 3).
    common = ["--scenario", scenario, "--link", url, "--mode", a.mode, "--out", run] + \
        set_args(a.set)
    wd_file = info["watchdog_periods"]
    wd = a.watchdog_periods or wd_file or "50"
    ctl_wd = [] if (not a.watchdog_periods and wd_file) else ["--watchdog-periods", wd]
    ctl_cmd = [ctl_bin] + common + ctl_wd + ["--duration", duration] + \
        (["--cpu", a.cpu] if a.cpu else [])
    # The simulator runs until stopped in real time; in lockstep it stops after the same length.
    sim_cmd = [sim_bin, "serve"] + common + ["--watchdog-periods", wd] + \
        (["--duration", duration] if a.mode == "lockstep" else [])
    sim_cmd += ["--quiet"] + (["--cpu", a.sim_cpu] if a.sim_cpu else [])
    interrupted = False
    # after the re-exec into the namespace: the logger hears the run's own traffic
    logger = start_lcm_logger(url, run) if a.lcm_log == "1" else None
    sim_log = open(os.path.join(run, "sim.log"), "w")
    ctl = subprocess.Popen(ctl_cmd)  # progress line on our stderr
    time.sleep(0.05)  # the controller subscribes before the simulator's first state
    sim = subprocess.Popen(sim_cmd, stderr=sim_log)
    try:
        ctl_rc = ctl.wait()
    except KeyboardInterrupt:
        interrupted = True
        print("\nmake run: interrupted; stopping both processes and writing what was recorded",
              file=sys.stderr)
        for p in (ctl, sim):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        ctl_rc = ctl.wait()
    if sim.poll() is None:
        sim.send_signal(signal.SIGTERM)
    try:
        sim_rc = sim.wait(timeout=10)
    except subprocess.TimeoutExpired:
        sim.kill()
        sim_rc = sim.wait()
    sim_log.close()
    if logger is not None:
        stop_lcm_logger(logger, run)
    if ctl_rc == 2:
        sys.exit(2)  # the controller printed its one line (link could not open, ...)
    problems = run_problems(run, ctl_rc, sim_rc, interrupted, float(duration))
    try:
        verdict = report_run(a, run, scenario, url, duration, info, name, interrupted, problems)
    except Exception as e:  # noqa: BLE001 - one line and a partial report, never a traceback
        problems.append(f"the run folder could not be read whole ({type(e).__name__}: {e})")
        print(f"make run: {problems[-1]}", file=sys.stderr)
        sys.path.insert(0, os.path.join(TOP, "tools"))
        import run_report
        verdict = run_report.write(run, scenario, a.mode, url, duration, None, info, [], [],
                                   interrupted, problems)
    if problems:
        print(f"make run: INCOMPLETE run: {'; '.join(problems)} (report.md says so)",
              file=sys.stderr)
        sys.exit(1)
    sys.exit(0)  # the control verdict is the report's; the exit status says the run completed


def run_problems(run, ctl_rc, sim_rc, interrupted, duration_s):
    """What makes the run's record incomplete, one phrase each (empty: complete)."""
    out = []
    if ctl_rc < 0 and -ctl_rc != signal.SIGINT:
        out.append(f"the controller was killed by signal {-ctl_rc}")
    elif ctl_rc not in (0,) and not interrupted:
        out.append(f"the controller exited with status {ctl_rc}")
    if sim_rc < 0 and -sim_rc not in (signal.SIGTERM, signal.SIGINT):
        out.append(f"the simulator was killed by signal {-sim_rc}")
    elif sim_rc > 0 and not interrupted:
        out.append(f"the simulator exited with status {sim_rc} (see {run}/sim.log)")
    for f in ("ctl.csv", "timing.csv", "plant.csv", "controller-stats.json", "sim-stats.json"):
        path = os.path.join(run, f)
        if not os.path.isfile(path) or os.path.getsize(path) == 0:
            out.append(f"no {f}")
        elif f.endswith(".csv"):
            with open(path, "rb") as fh:
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":
                    out.append(f"{f}: its last line was cut (dropped)")
    for f in ("controller-stats.json", "sim-stats.json"):
        if load_json(os.path.join(run, f)).get("recording_failed"):
            out.append(f"recording stopped early ({f}: recording_failed; full disk?)")
    rows = 0
    if os.path.isfile(os.path.join(run, "ctl.csv")):
        with open(os.path.join(run, "ctl.csv"), "rb") as fh:
            rows = max(0, fh.read().count(b"\n") - 1)
    if not interrupted and duration_s > 0 and rows < round(duration_s * 1000) - 50:
        out.append(f"recorded {rows / 1000:.3f} s of the {duration_s:g} s asked")
    return out


def report_run(a, run, scenario, url, duration, info, name, interrupted, problems):
    """Summary, figures and report.md of a finished run. Returns the control verdict."""
    cstats = load_json(os.path.join(run, "controller-stats.json"))
    sstats = load_json(os.path.join(run, "sim-stats.json"))
    tr = tracking(run)
    lat = latency(run)
    figs = figures(run, tr, info, name) if tr is not None and tr["n"] > 0 else []
    # A cyclictest baseline of the same length, interval and priority, taken right after the run,
    # so the report can say what the OS alone does on this machine now.
    baseline = a.mode == "realtime" and a.baseline != "0" and not problems
    if baseline:
        print(f"make run: cyclictest baseline, {duration} s at the same interval and priority "
              "(BASELINE=0 skips it) ...", file=sys.stderr)
    rep = subprocess.run([sys.executable, os.path.join("tools", "timing_report.py"), run,
                          "--run-cyclictest" if baseline else "--no-cyclictest"],
                         capture_output=True, text=True, errors="replace")
    if rep.returncode != 0:
        msg = (rep.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"make run: timing report failed: {msg}", file=sys.stderr)
    for ln in rep.stdout.splitlines():
        if ln.startswith("cyclictest"):
            print(ln)
    lines = summary_text(run, tr, lat, cstats, sstats, info) if lat is not None else []
    sys.path.insert(0, os.path.join(TOP, "tools"))
    import run_report  # report.md: the control result first, then the timing report
    verdict = run_report.write(run, scenario, a.mode, url, duration, tr, info, lines, figs,
                               interrupted, problems)
    sys.path.pop(0)
    print(f"control result: {verdict} (report.md)")
    print("\n".join(lines))
    if a.mcap == "1":
        mc = subprocess.run([sys.executable, os.path.join("tools", "run_mcap.py"), run,
                             "--build", a.build], capture_output=True, text=True, errors="replace")
        print((mc.stdout or mc.stderr).strip())
    print(f"run folder: {run} (report.md, {', '.join(figs + ['latency_hist.png'])}"
          f"{', run.mcap' if a.mcap == '1' else ''})")
    return verdict


if __name__ == "__main__":
    main()
