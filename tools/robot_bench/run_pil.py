"""`make run-pil`: the bare-metal image (build/pil/<scenario>.elf) in QEMU against a peer over
SLCAN on QEMU's first serial port (TCP), its records from the second into the run folder.

    robot-bench pil --scenario scenarios/X.ini [--build B] [--board an386|an385] [--mode lockstep|systick]
                     [--duration S | --periods N] [--watchdog-periods N] [--out DIR]
                     [--peer host_sim|replay] [--garbage] [--stop-after K]
                     [--transport slcan|canopen+slcan[?rated_nm=R]] [--meter]

QEMU: -M mps2-an386 (--board an385: -M mps2-an385, the soft-float Cortex-M3 build in
build/pil-an385/) -nographic -kernel ELF -serial tcp:127.0.0.1:PORT,server=on,wait=on,nodelay=on
(the guest starts when the peer connects) -serial file:RUN/records.txt -semihosting-config
enable=on,target=native,arg=mode=M,arg=periods=N[,arg=watchdog=N] -icount shift=0 (one virtual
ns per executed instruction: deterministic, and the image's SysTick readings count instructions).
Peers:
  host_sim  `host_sim serve --mode lockstep --link slcan://tcp:127.0.0.1:PORT` (the plant, in the
            run folder: plant.csv and the rest of its files).
  replay    bin/pil_replay (the in-process harness's states and commands of the scenario)
            played by robot-bench pil-peer; compare.json says how many commands were bit-identical
            to the harness app's.
--transport canopen+slcan: the image as CANopen master (semihosting arg profile=canopen, and
rated_nm=R from the option) of `host_sim serve --link canopen+slcan://...` as two CiA 402 drives
(docs/canopen.md), lockstep and the host_sim peer only: the image's SysTick mode and the replay
peer speak the bench's own frames (refused with one line). The simulator then runs until SIGINT
0.2 s after QEMU's exit (the start-up's enable SYNCs step it too).
--meter: the metered image build/pil/<scenario>-meter.elf (PIL_METER, firmware/port/mps2_an386/
meter.h): the whole period by part, in the records' M lines, into pil-stats.json's stats as
mcu_* (robot-bench bench's mcu/ rows read them); the R lines are those of the image without it.
Run folder (default out/<scenario>-pil-<UTC time>/): records.txt (the raw record channel),
ctl.csv and pil-stats.json (robot-bench pil-records), qemu.log, the peer's files, report.md:
with the host_sim peer it opens with the control result of `make run`'s report (robot-bench
run-report's figures against the scenario's bounds: pass, FAIL or not judged), then the image's
figures.
Ctrl-C stops QEMU and the peer and still writes what was recorded.
Exit status: QEMU's (the image's: 0 completed, 1 watchdog or no state, 3 fault), 1 when the peer
failed, 2 usage.
"""
import ctypes
import datetime
import json
import os
import signal
import socket
import subprocess
import sys
import time

from robot_bench import options, pil_records, run_report
from robot_bench.errors import die
from robot_bench.scenario import scenario_info

NAME = "pil"  # the subcommand (robot_bench/cli.py)
LABEL = "run_pil"  # its error lines' prefix
TOP = options.TOP


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


# --board: QEMU machine and the build folder of its images (the Makefile's BOARD, PIL_DIR)
BOARDS = {"an386": ("mps2-an386", "pil"), "an385": ("mps2-an385", "pil-an385")}


def die_with_parent():
    """In the child before exec: SIGKILL when this process dies (a killed run_pil, e.g. a test's
    timeout, must not leave QEMU waiting on its TCP port for ever)."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def qemu_cmd(elf, port, records, mode="lockstep", periods=0, watchdog=None, machine="mps2-an386",
             profile=()):
    """The QEMU command line of the module docstring: the image's SLCAN UART listens on
    127.0.0.1:port (the guest starts when a peer connects), its records go to the file records;
    profile: the CANopen words (profile=canopen, rated_nm=R)."""
    sh = f"enable=on,target=native,arg=mode={mode},arg=periods={periods}"
    if watchdog:
        sh += f",arg=watchdog={watchdog}"
    sh += "".join(f",arg={w}" for w in profile)
    return ["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-kernel", elf,
            "-serial", f"tcp:127.0.0.1:{port},server=on,wait=on,nodelay=on",
            "-serial", "file:" + records, "-semihosting-config", sh, "-icount", "shift=0"]


def sim_duration(scenario, build):
    """[sim] duration_s as the plant's reader parses it (host_sim values)."""
    r = subprocess.run([os.path.join(build, "bin/host_sim"), "values", "--scenario", scenario,
                        "sim.duration_s"], capture_output=True, text=True)
    try:
        return float(r.stdout.split()[-1])
    except (ValueError, IndexError):
        return None


def control_result(run, a, build):
    """(markdown lines, verdict) of run_report's control section for the plant's and the image's
    records in run (the host_sim peer only: the replay has no plant)."""
    if a.peer != "host_sim" or not os.path.exists(os.path.join(run, "plant.csv")):
        return [], "not judged"
    info = scenario_info(a.scenario, os.path.join(build, "bin/host_sim"))
    lines, verdict = run_report.control_section(a.name, run_report.tracking(run), info)
    return lines, verdict


def report(run, a, rc, peer_rc, stats, comp, control=()):
    st = stats.get("stats", {})
    lines = [f"# Processor in the loop: {a.name}", ""] + list(control) + \
        (["## The image", ""] if control else []) + [
             "What ran: the controller image (firmware/core, firmware/app, msgs and "
             "firmware/port/mps2_an386) built for " + ("Cortex-M4F (arm-none-eabi-gcc, hard float, "
             "fpv4-sp-d16) on QEMU's emulated `mps2-an386` board (Cortex-M4 with FPU" if a.board == "an386"
             else "Cortex-M3 (arm-none-eabi-gcc, soft float) on QEMU's emulated `mps2-an385` board "
             "(Cortex-M3, no FPU") + ", CMSDK UARTs, SysTick at 25 MHz), the link SLCAN over the "
             "emulated UART0 carried on a TCP socket, "
             f"the peer `{a.peer}`. Emulated, not measured on silicon: instruction counts are exact "
             "under -icount shift=0 (to one SysTick count, 40 instructions), time is virtual, "
             "and no figure here is a real-time figure.", "",
             f"- mode: {a.mode}" + (" (SysTick 1 kHz; deadline misses under emulation measure QEMU "
                                   "and the host, not the controller: not judged)"
                                   if a.mode == "systick" else " (each period waits for its "
                                   "state: deterministic, the judged mode)"),
             f"- exit status: image {rc}, peer {peer_rc}",
             f"- cycles: {st.get('cycles', 'n/a')}, fresh states {st.get('fresh', 'n/a')}, "
             f"re-sends {st.get('resends', 'n/a')}, watchdog events {st.get('watchdog_events', 'n/a')}, "
             f"E2E rejected frames {st.get('e2e_rejected', 'n/a')}",
             f"- deadline misses (systick only; meaningless under emulation): "
             f"{st.get('deadline_misses', 'n/a')}",
             f"- SLCAN lines dropped: too long {st.get('slcan_too_long', 'n/a')}, bad character "
             f"{st.get('slcan_bad_char', 'n/a')}, bad hex {st.get('slcan_bad_hex', 'n/a')}, bad length "
             f"{st.get('slcan_bad_len', 'n/a')}, unknown {st.get('slcan_unknown', 'n/a')}, "
             f"extended/remote {st.get('slcan_ext_or_rtr', 'n/a')}",
             f"- cycle_step cost: {stats.get('clocks_mean', 0) * 40:.0f} instructions per period "
             f"(mean of {stats.get('cycles_recorded', 0)}), stack peak {st.get('stack_peak', 'n/a')} "
             f"of {st.get('stack_size', 'n/a')} bytes"]
    if a.profile:
        lines.append(f"- CANopen master ({', '.join(a.profile)}): phase {st.get('co_phase', 'n/a')} "
                     f"(4 running), start-up {st.get('co_startup_us', 'n/a')} us of virtual time, "
                     f"failure {st.get('co_fail', 'n/a')}, SYNCs {st.get('co_syncs', 'n/a')}, "
                     f"fault events {st.get('co_fault_events', 'n/a')}")
    if comp:
        lines.append(f"- against the in-process harness (x86-64): {comp['identical']}/"
                     f"{comp['compared']} commands bit-identical, max |du| {comp['max_abs_du']:.3g}, "
                     f"max relative {comp['max_rel_du']:.3g}")
    with open(os.path.join(run, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def parse_args(argv):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True)
    options.add_build(ap)
    ap.add_argument("--mode", choices=("lockstep", "systick"), default="lockstep")
    ap.add_argument("--duration", type=float)
    ap.add_argument("--periods", type=int)
    ap.add_argument("--watchdog-periods", type=int)
    ap.add_argument("--out")
    ap.add_argument("--peer", choices=("host_sim", "replay"), default="host_sim")
    ap.add_argument("--garbage", action="store_true")
    ap.add_argument("--stop-after", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=3600.0)
    ap.add_argument("--board", choices=tuple(BOARDS), default="an386")
    ap.add_argument("--elf", help="another image of the same scenario (default build/pil/<scenario>.elf)")
    ap.add_argument("--transport", default="slcan")
    ap.add_argument("--meter", action="store_true",
                    help="the metered image <scenario>-meter.elf: the whole period by part")
    a = ap.parse_args(argv)
    a.name = os.path.splitext(os.path.basename(a.scenario))[0]
    a.profile = canopen_words(a)
    return a


def canopen_words(a):
    """The image's semihosting words for --transport (none for the bench's own slcan frames), or
    one refusal line naming why."""
    scheme, _, query = a.transport.partition("?")
    if scheme == "slcan" and not query:
        return ()
    if scheme != "canopen+slcan":
        die(f"--transport {a.transport}: slcan or canopen+slcan[?rated_nm=R] (the image's UART "
            "carries SLCAN lines)", 2)
    if a.mode == "systick":
        die("--transport canopen+slcan runs in lockstep only: the image's SysTick loop takes the "
            "bench's own state frames, and the master's cycle (SYNC, then the TPDOs of that SYNC) "
            "is driven from its lockstep loop", 2)
    if a.peer != "host_sim":
        die("--transport canopen+slcan needs --peer host_sim: the replay peer plays the bench's "
            "own frames", 2)
    words = ["profile=canopen"]
    for kv in filter(None, query.split("&")):
        k, _, v = kv.partition("=")
        if k != "rated_nm" or not v.isdigit() or not 1 <= int(v) <= 100000:
            die(f"--transport {a.transport}: the one option is rated_nm=R, R in 1..100000 N m", 2)
        words.append(f"rated_nm={v}")
    return tuple(words)


def peer_command(a, build, run, port):
    """The peer's command line: host_sim serve, or the replay peer of pil_replay's script.
    Returns (command, the replay script or None); None for the command when pil_replay failed."""
    if a.peer == "host_sim":
        link, periods = f"slcan://tcp:127.0.0.1:{port}", a.periods
        if a.profile:  # until stopped after the image (wait_both): the start-up steps it too
            link, periods = f"canopen+slcan://tcp:127.0.0.1:{port}", 3600000
        return [os.path.join(build, "bin/host_sim"), "serve", "--scenario", a.scenario, "--mode",
                "lockstep", "--link", link, "--duration", "%g" % (periods / 1000.0), "--out", run,
                "--quiet"], None
    comp_script = os.path.join(run, "replay.txt")
    r = subprocess.run([os.path.join(build, "bin/pil_replay"), "--scenario", a.scenario,
                        "--periods", str(a.periods), "--out", comp_script])
    if r.returncode != 0:
        return None, r.returncode
    # the peer serves QEMU while this process supervises both: a process of its own
    pcmd = [sys.executable, "-m", "robot_bench", "pil-peer", "--port", str(port),
            "--script", comp_script, "--periods", str(a.periods),
            "--summary", os.path.join(run, "peer.json")]
    pcmd += ["--garbage"] if a.garbage else []
    pcmd += ["--stop-after", str(a.stop_after)] if a.stop_after else []
    return pcmd, comp_script


def wait_both(q, p, timeout, stop_peer=False):
    """Waits for QEMU (TIMEOUT s), then the peer (stop_peer: SIGINT to it 0.2 s after QEMU's
    exit, its end); Ctrl-C or the timeout stops both. Returns (image status, peer status)."""
    try:
        rc = q.wait(timeout=timeout)
        if stop_peer and p.poll() is None:
            time.sleep(0.2)  # the plant reads the master's last frames
            p.send_signal(signal.SIGINT)
        try:
            peer_rc = p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGTERM)
            peer_rc = p.wait(timeout=10)
    except (KeyboardInterrupt, subprocess.TimeoutExpired):
        print("run_pil: stopping QEMU and the peer; keeping what was recorded", file=sys.stderr)
        for proc in (p, q):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        rc = q.wait(timeout=10)
        peer_rc = p.wait(timeout=10)
    return rc, peer_rc


def decode_records(run, comp_script):
    """records.txt -> ctl.csv, pil-stats.json (and compare.json against the replay script).
    Returns (records, stats, comparison)."""
    stats, comp = {}, None
    info, recs, st = pil_records.parse(os.path.join(run, "records.txt"))
    if recs:
        pil_records.main([os.path.join(run, "records.txt"), "--out", run] +
                         (["--compare", comp_script, "--json", os.path.join(run, "compare.json")]
                          if comp_script else []))
        with open(os.path.join(run, "pil-stats.json")) as f:
            stats = json.load(f)
        if comp_script:
            with open(os.path.join(run, "compare.json")) as f:
                comp = json.load(f)["compare"]
    return recs, stats, comp


def main(argv=None):
    a = parse_args(argv)
    build = os.path.join(TOP, a.build)
    elf = a.elf or os.path.join(build, BOARDS[a.board][1],
                                a.name + ("-meter" if a.meter else "") + ".elf")
    if not os.path.exists(elf):
        die(f"{elf} not built (make pil-image BOARD={a.board} SCENARIO={a.scenario})")
    if a.periods is None:
        d = a.duration if a.duration is not None else sim_duration(a.scenario, build)
        if d is None:
            die("no duration: give --duration or set [sim] duration_s")
        a.periods = int(round(d * 1000))
    utc = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    run = a.out or os.path.join(TOP, "out", f"{a.name}-pil-{utc}")
    os.makedirs(run, exist_ok=True)
    port = free_port()
    qcmd = qemu_cmd(elf, port, os.path.join(run, "records.txt"), a.mode, a.periods, a.watchdog_periods,
                    BOARDS[a.board][0], a.profile)
    qlog = open(os.path.join(run, "qemu.log"), "w")
    q = subprocess.Popen(qcmd, stdout=qlog, stderr=subprocess.STDOUT, start_new_session=True,
                         preexec_fn=die_with_parent)
    pcmd, comp_script = peer_command(a, build, run, port)
    if pcmd is None:
        q.kill()
        return comp_script  # pil_replay's exit status
    time.sleep(0.2)  # QEMU listening
    plog = open(os.path.join(run, "peer.log"), "w")
    p = subprocess.Popen(pcmd, stdout=plog, stderr=subprocess.STDOUT, start_new_session=True,
                         preexec_fn=die_with_parent)
    rc, peer_rc = wait_both(q, p, a.timeout, stop_peer=bool(a.profile))
    recs, stats, comp = decode_records(run, comp_script)
    control, verdict = control_result(run, a, build) if recs else ([], "not judged")
    report(run, a, rc, peer_rc, stats, comp, control)
    print(f"run_pil: image exit {rc}, peer exit {peer_rc}, {len(recs)} cycles, control result "
          f"{verdict} -> {run}", file=sys.stderr)
    if peer_rc not in (0, None) and rc == 0:
        return 1
    return rc if rc is not None else 1
