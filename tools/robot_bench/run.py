"""The main job (`make run`): simulator + controller over a link, one scenario, then the report.

usage: robot-bench run [--build DIR] [--scenario F] [--transport T] [--mode M] [--duration S]
                    [--out DIR] [--watchdog-periods N] [--netns auto|host] [--baseline 1|0]
                    [--lcm-log 1|0] [--mcap 1|0] [--auth 1|0] [--set SECTION.KEY=VALUE]...
                    [--cpu N] [--sim-cpu N]
(`make run SCENARIO=... TRANSPORT=lcm|lcm://PROVIDER|socketcan://vcan0|slcan|canopen+slcan MODE=realtime|lockstep
DURATION=S WATCHDOG=N LCMLOG=1 AUTH=1 CPU=N SIM_CPU=N` passes these; --cpu pins the controller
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
torques.png (joint torques and inputs), the timing report of robot-bench timing-report (report.md,
latency_hist.png, ...) behind the control result and the run summary (robot-bench run-report: the
problem's statement, the measured figures against the conformance bound, pass or fail, step
metrics), and prints the verdict and the summary: the control result in the plant kind's terms, latency p50/p99/max, round trip p50/p99, overruns, faults.
Control result per plant kind (true plant state of plant.csv):
  arm2 (no plane), joint: tracking RMS and max |e| per controlled joint (joint: joint 1 only);
  arm2 + plane (9.3, 9.10): tip along x_c and y_c of the plane frame at the end of the run, and
    the mean force of the tip on the plane along y_c over the last 0.5 s, next to the law's goal;
  base (11.16, 11.18): distance of the true posture to the origin at start and end, final heading.
Ctrl-C stops both processes (they get the SIGINT too) and the files still get written.

--mcap 1 (MCAP=1): the run folder exported to out/<run>/run.mcap by robot-bench mcap (joint
states, commands, plant truth, timing, faults, and with LCMLOG=1 every LCM channel), for Foxglove
Studio and PlotJuggler.

--auth 1 (AUTH=1; lcm://, socketcan://, slcan): every message authenticated (docs/wire.md
"Authentication": an 8-byte SipHash-2-4 tag on LCM; on CAN every message in an authenticated CAN
FD frame with a 6-byte one, two joints too): a fresh random key for this run is written to out/<run>/auth.key (mode
0600, created exclusively), both processes get the URL with #auth=<that file>, and the file is
removed once both have stopped (the key lives for one run). A TRANSPORT that already names a key
(#auth=KEYFILE) is used as given instead.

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
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time

import lcm

from robot_bench import options, run_mcap, run_report, timing_report
from robot_bench.errors import call_captured, die
from robot_bench.run_report import load_json
from robot_bench.scenario import scenario_info, set_args

NAME = "run"  # the subcommand (robot_bench/cli.py)
LABEL = "make run"  # its error lines' prefix: the user typed make run
TOP = options.TOP

DEFAULT_LCM = "lcm://udpm://239.255.76.67:7667?ttl=0"
MCAST_GROUP = "239.255.76.67"
NETNS_ENV = "ROBOT_RUN_IN_NETNS"
LOGGER_READY_S = 0.2  # after lcm-logger opened its file: it subscribes right after (lcm-logger.c)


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
    if t in ("slcan", "canopen+slcan"):  # SLCAN lines on a local TCP port (docs/wire.md, canopen.md)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return f"{t}://tcp:127.0.0.1:{s.getsockname()[1]}?wait_s=20"
    if t.startswith("canopen+socketcan://"):
        return "canopen+" + resolve_transport(t[len("canopen+"):])
    die(f"unknown TRANSPORT '{t}' (use lcm, lcm://PROVIDER, socketcan://IFNAME, slcan, canopen+slcan "
        "or canopen+socketcan://IFNAME)")


def sim_url(url):
    """The simulator's URL: over slcan:// and canopen+slcan:// it listens and the controller
    connects (the option goes before the link's own "#auth=KEYFILE", which ends the URL)."""
    if not url.startswith(("slcan://", "canopen+slcan://")):
        return url
    base, hash_, frag = url.partition("#")
    return base + "&listen=1" + hash_ + frag


def has_mcast_route():
    r = subprocess.run(["ip", "route", "get", MCAST_GROUP], capture_output=True, text=True)
    return r.returncode == 0


def reexec_in_netns(argv):
    print("make run: running inside a private network namespace (unshare -n: lo up + multicast, "
          "route 224.0.0.0/4 dev lo), so the LCM traffic never leaves this machine "
          "(NETNS=host to use the host's network)", file=sys.stderr)
    env = dict(os.environ)
    env[NETNS_ENV] = "1"
    script = ('ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && '
              'exec "$0" "$@"')
    os.execvpe("unshare", ["unshare", "-n", "bash", "-c", script, sys.executable,
                           "-m", "robot_bench", NAME] + list(argv), env)


def lcm_logger_bin():
    """The lcm-logger executable of the lcm wheel. The wheel's .venv/bin/lcm-logger is a Python
    wrapper that runs it as a child and returns on SIGINT without waiting for it, so the binary is
    started directly: then SIGINT reaches the logger itself and wait() means its log is closed."""
    p = os.path.join(getattr(lcm, "LCM_BIN_DIR", ""), "lcm-logger")
    if os.access(p, os.X_OK):
        return os.path.normpath(p)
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
    # the link's own "#auth=KEYFILE" is not liblcm's: the logger gets the provider URL alone
    p = subprocess.Popen([exe, "--lcm-url", url[len("lcm://"):].split("#", 1)[0], "--force", path],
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


# ---------------------------------------------------------------- main
def parse_args(argv):
    ap = options.parser(NAME, description="the main job: simulator + controller + report")
    options.add_build(ap)
    ap.add_argument("--scenario", default="")
    ap.add_argument("--transport", default="lcm")
    ap.add_argument("--mode", default="realtime")
    ap.add_argument("--duration", default="")
    ap.add_argument("--out", default="")
    # "" = not given (make run without WATCHDOG): see the rule in process_commands()
    ap.add_argument("--watchdog-periods", default="")
    ap.add_argument("--baseline", default="1",
                    help="1: take a cyclictest baseline after a real-time run; 0: don't")
    ap.add_argument("--netns", default="auto",
                    help="auto: as root, run udpm inside a private network namespace; host: don't")
    ap.add_argument("--lcm-log", default="0",
                    help="1: record the LCM traffic with lcm-logger into RUN/lcm.log; 0: don't")
    ap.add_argument("--mcap", default="0",
                    help="1: export the run folder to RUN/run.mcap (robot-bench mcap); 0: don't")
    ap.add_argument("--auth", default="0",
                    help="1: authenticate every message (LCM, CAN) under a key made for this run; 0: don't")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="scenario override for both processes (repeatable)")
    ap.add_argument("--cpu", default="", help="pin the controller to this CPU (--cpu N)")
    ap.add_argument("--sim-cpu", default="", help="pin the simulator to this CPU (--cpu N)")
    return ap.parse_args(argv)


def check_options(a):
    """The options that need no file: returns the link URL (a bad one: one line, exit 2)."""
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
    if a.auth not in ("0", "1"):
        die(f"AUTH={a.auth}: expected 1 or 0")
    if a.auth == "1" and not url.startswith(("lcm://", "socketcan://", "slcan://")):
        die(f"AUTH=1 authenticates lcm://, socketcan:// and slcan:// links, but TRANSPORT is {url} "
            "(the CANopen profile's frames carry no tag: docs/security.md)")
    if a.netns not in ("auto", "host"):
        die(f"NETNS={a.netns}: expected auto or host")
    if a.duration:
        try:
            if not float(a.duration) > 0:
                raise ValueError
        except ValueError:
            die(f"DURATION={a.duration}: expected seconds > 0")
    return url


def check_scenario(a, scenario, bins):
    """The scenario, both parts (plant + controller), checked in process by the harness, then
    read: returns its info (scenario.scenario_info). Bad or not runnable here: one line, exit 2."""
    ctl_bin, sim_bin, harness_bin = bins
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
    return info


def check_network(a, url, argv):
    """LCM udpm: as root, re-runs this command inside a private network namespace (the traffic
    then cannot leave this machine and parallel runs cannot hear each other; NETNS=host uses the
    host's network, to watch the run with lcm-spy or lcm-logger from outside); not root and no
    multicast route: one line, exit 2."""
    udpm = url.startswith("lcm://") and "udpm://" in url
    if udpm and os.environ.get(NETNS_ENV) != "1" and os.geteuid() == 0 and a.netns == "auto":
        reexec_in_netns(argv)
    if udpm and not has_mcast_route():
        die("no multicast route for the LCM group: add one with `ip link set lo multicast on` "
            "and `ip route add 224.0.0.0/4 dev lo` (or run as root: make run then uses a private "
            "network namespace)")


def process_commands(a, bins, scenario, url, run, duration, info):
    """The controller's and the simulator's command lines.
    Watchdog N (WATCHDOG): given -> both processes get it (it overrides the scenario's key);
    else the scenario's [controller] watchdog_periods -> the controller reads it from the file and
    the simulator (which skips the controller's sections) gets the same N; else 50 for both
    (this VM's wake-ups of 10-70 ms would trip the controller's own default of 3)."""
    ctl_bin, sim_bin, _ = bins
    common = ["--scenario", scenario, "--mode", a.mode, "--out", run] + set_args(a.set)
    wd_file = info["watchdog_periods"]
    wd = a.watchdog_periods or wd_file or "50"
    ctl_wd = [] if (not a.watchdog_periods and wd_file) else ["--watchdog-periods", wd]
    ctl_cmd = [ctl_bin, "--link", url] + common + ctl_wd + ["--duration", duration] + \
        (["--cpu", a.cpu] if a.cpu else [])
    # The simulator runs until stopped in real time; in lockstep it stops after the same length,
    # but over CANopen, whose start-up SYNCs step it too, it gets 1 s more and is stopped after
    # the controller.
    sim_len = duration if not url.startswith("canopen+") else f"{float(duration) + 1.0:g}"
    sim_cmd = [sim_bin, "serve", "--link", sim_url(url)] + common + ["--watchdog-periods", wd] + \
        (["--duration", sim_len] if a.mode == "lockstep" else [])
    sim_cmd += ["--quiet"] + (["--cpu", a.sim_cpu] if a.sim_cpu else [])
    return ctl_cmd, sim_cmd


def run_processes(a, ctl_cmd, sim_cmd, url, run):
    """Starts the controller, then the simulator (and lcm-logger with --lcm-log 1), waits for the
    controller, stops the simulator. Ctrl-C reaches both. Returns (ctl_rc, sim_rc, interrupted)."""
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
    return ctl_rc, sim_rc, interrupted


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    a = parse_args(argv)
    os.chdir(TOP)
    url = check_options(a)
    scenario = a.scenario or default_scenario()
    if not os.path.isfile(scenario):
        die(f"{scenario}: no such scenario file")
    bins = tuple(os.path.join(a.build, "bin", b) for b in ("controller", "host_sim", "harness"))
    for b in bins:
        if not os.access(b, os.X_OK):
            die(f"{b} is missing (build it: make {b})", 1)
    info = check_scenario(a, scenario, bins)
    # default: the scenario's own length ([sim] duration_s), as the harness and lockstep use it
    duration = a.duration or f"{info['duration_s']:g}"
    check_network(a, url, argv)

    name = os.path.splitext(os.path.basename(scenario))[0]
    run = a.out or unique_run_dir(name)
    os.makedirs(run, exist_ok=True)
    key = run_key(run) if a.auth == "1" and "#auth" not in url else None
    if key:
        url += "#auth=" + key
    print(f"make run: {scenario}{''.join(' --set ' + s for s in a.set)}, {a.mode}, {duration} s "
          f"over {url} -> {run}", file=sys.stderr)
    ctl_cmd, sim_cmd = process_commands(a, bins, scenario, url, run, duration, info)
    ctl_rc, sim_rc, interrupted = run_processes(a, ctl_cmd, sim_cmd, url, run)
    if key:
        os.remove(key)  # a key for this run only
    if ctl_rc == 2:
        return 2  # the controller printed its one line (link could not open, ...)
    problems = run_problems(run, ctl_rc, sim_rc, interrupted, float(duration))
    try:
        report_run(a, run, scenario, url, duration, info, interrupted, problems)
    except Exception as e:  # noqa: BLE001 - one line and a partial report, never a traceback
        problems.append(f"the run folder could not be read whole ({type(e).__name__}: {e})")
        print(f"make run: {problems[-1]}", file=sys.stderr)
        run_report.write(run, scenario, a.mode, url, duration, None, info, [], [],
                         interrupted, problems)
    if problems:
        print(f"make run: INCOMPLETE run: {'; '.join(problems)} (report.md says so)",
              file=sys.stderr)
        return 1
    return 0  # the control verdict is the report's; the exit status says the run completed


def run_key(run):
    """A fresh 32-byte key for this run as 64 hex digits in RUN/auth.key, mode 0600 from its
    creation (O_EXCL: never an existing file). Returns its path."""
    path = os.path.join(run, "auth.key")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(32) + "\n")
    return path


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
    # a period the controller skipped (it woke too late for it: skipped_periods, reported with
    # the timing) has no row by design; what is missing beyond those and 50 rows was lost
    skipped = load_json(os.path.join(run, "controller-stats.json")).get("skipped_periods", 0)
    skipped = skipped if isinstance(skipped, int) and skipped >= 0 else 0
    if not interrupted and duration_s > 0 and rows + skipped < round(duration_s * 1000) - 50:
        out.append(f"recorded {rows / 1000:.3f} s of the {duration_s:g} s asked"
                   + (f" ({skipped} periods skipped)" if skipped else ""))
    return out


def report_run(a, run, scenario, url, duration, info, interrupted, problems):
    """The timing report, then the run's report (run_report.assemble: the summary, figures and
    report.md), the verdict and the summary printed; with --mcap 1 the MCAP export."""
    # A cyclictest baseline of the same length, interval and priority, taken right after the run,
    # so the report can say what the OS alone does on this machine now.
    baseline = a.mode == "realtime" and a.baseline != "0" and not problems
    if baseline:
        print(f"make run: cyclictest baseline, {duration} s at the same interval and priority "
              "(BASELINE=0 skips it) ...", file=sys.stderr)
    rep = call_captured(timing_report.main,
                        [run, "--run-cyclictest" if baseline else "--no-cyclictest"])
    if rep.returncode != 0:
        msg = (rep.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"make run: timing report failed: {msg}", file=sys.stderr)
    for ln in rep.stdout.splitlines():
        if ln.startswith("cyclictest"):
            print(ln)
    verdict, lines, figs, _ = run_report.assemble(run, scenario, a.mode, url, duration, info,
                                                  interrupted, problems)
    print(f"control result: {verdict} (report.md)")
    print("\n".join(lines))
    if a.mcap == "1":
        mc = call_captured(run_mcap.main, [run, "--build", a.build])
        print((mc.stdout or mc.stderr).strip())
    print(f"run folder: {run} (report.md, {', '.join(figs + ['latency_hist.png'])}"
          f"{', run.mcap' if a.mcap == '1' else ''})")
    return verdict
