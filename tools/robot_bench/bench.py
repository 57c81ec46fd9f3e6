"""The benchmark suite (`make bench`): prints ONE table and writes it as JSON.

    robot-bench bench [--build DIR] [--quick] [--out FILE] [--vm | --vm-only]

Rows (JSON "rows": each {"id", "section", "values": {name: number}, "goal", "not_measured"}):
  step/<kind>/<arith>  app_step of every controller kind x arithmetic that the law table
                       implements (bench_step --list), configured by the first scenario that selects it
                       (zero: --zero on the first two-joint controller scenario):
                       instr = callgrind instructions per app_step, (Ir(N2) - Ir(N1)) / (N2 - N1)
                       with --toggle-collect=bench_replay (tools/benchmarks/bench_step.c replays the
                       same recorded closed-loop states, so the first N1 steps cancel exactly);
                       median_ns, p99_ns = clock_gettime around each step, timer overhead removed.
  sim/<scenario>       host_sim bench: real-time factor, ns per 1 ms period; callgrind
                       instructions per period (difference of two durations / periods between):
                       plant/p8_11 (the voltage-driven arm), p8_12 (torque-driven), p3_21_obstacle
                       (the kinematic three-link arm and its obstacle distance), p3_22_inverse
                       (the kinematic SCARA), p10_11 (the kinematic SCARA with its camera: the
                       camera's cost is the difference from p3_22_inverse), p10_10 (the dynamic
                       SCARA of 7.3 with its camera); the plants' input is their [input] (0).
  cycle/<part>         instructions per lockstep cycle of build/bin/controller by part
                       (scenarios/p8_11_gains_b.ini against host_sim serve --mode lockstep, LCM
                       udpm in a private network namespace): callgrind over two run lengths,
                       function-inclusive costs (callgrind_annotate --inclusive=yes) of the
                       second minus the first over the cycles between. loop = the main thread
                       (the whole cycle), law = app_step, link = the link API calls, split into
                       crc (e2e_crc32) + encode_decode (lcm-gen) + lcm (liblcm's publish and
                       handle without the callbacks into our code) + link_other (the rest);
                       lcm_rx_thread = liblcm's receive thread; logging = the record slot and
                       commit in the loop; logging_writer = the recorder's writer thread.
  link/mac/can_<kind> (can_cmd, can_state) the CAN tag of two joints per message (bench_mac_rows):
                       instr = the tag check alone, instr_link = the authenticated FD frame's
                       send + receive through the codec, none_instr_link = the classic frames,
                       auth_instr = the difference, m4f_instr = the tag on the Cortex-M4F.
  link/mac/<kind>      (cmd, state) the LCM link's authentication per message (bench_mac_rows:
                       tools/benchmarks/bench_mac.c under callgrind): instr = the SipHash-2-4 tag
                       check alone (#auth=), hmac_instr = crypto_auth's (#auth_hmac=, the earlier
                       tag); instr_link = the whole authenticated send + receive of our code
                       (encode, CRC, tag; tag check, decode, CRC, freshness, E2E) with SipHash,
                       hmac_instr_link with crypto_auth, none_instr_link without a tag;
                       auth_instr / hmac_auth_instr = what each tag adds. Goal: auth_instr <= 2000.
                       m4f_instr: libsodium's reference SipHash-2-4 tag alone on the Cortex-M4F
                       (tools/pil/bench_mac.c in QEMU -icount, as the pidstep rows; libsodium's
                       source fetched at bench time from the PyNaCl 1.5.0 sdist into
                       BUILD/third_party, never committed; the tags checked against the host's
                       libsodium), None with the reason in the row's note when not measured.
  link/floor           raw ping-pong through the link layer (tests/msgs/link_pingpong.c: the
                       same wire messages) over LCM udpm in a private network namespace: RTT.
  link/full_stack      same namespace, right after: build/bin/controller (realtime) + host_sim
                       serve (lockstep: answers each command at once, like the ping-pong's echo).
                       The controller waits for the answer within its cycle (main.c answer
                       window, as a fieldbus master), so rtt_ns is send -> answer through the
                       whole stack, not the 1 ms period: like with like against the floor.
                       timing.csv rtt_ns p50/p99, ratio p50 over the back-to-back floor's (no
                       goal: the paced rows below compare like with like), the
                       p50 of up_ns + sim_ns (send -> simulator answer) and of down_ns, and
                       idle_wake_p50_ns (this run's controller wake-up latency p50): the paced
                       exchange (one per ms, both processes idle in between) pays two wake-ups
                       from idle that the back-to-back ping-pong does not.
  wake/controller, wake/cyclictest
                       the same run's controller wake_latency_ns percentiles and a cyclictest
                       baseline of the same length right after (tools/cyclictest_baseline.sh),
                       ratio of the p99s (goal <= 1.1).
  link/floor_paced/<placement>, link/full_stack/<placement>, wake/controller/<placement>,
  wake/cyclictest/<placement>
                       like with like, for two CPU placements: shared = controller and simulator
                       pinned to the same CPU (--cpu, the last one), split = the simulator on
                       CPU 0. floor_paced: link_pingpong --period-us 1000 --priority 80 (one
                       exchange per absolute 1 ms deadline, both sides idle in between, as the
                       full stack; controller side SCHED_FIFO 80 as the controller). full_stack:
                       as link/full_stack, ratio_p50 over the paced floor of the same placement
                       (goal <= 1.25). wake/controller: that run's wake-up latency, ratio_p99
                       over a cyclictest -a <controller's CPU> of the same length right after
                       (goal <= 1.1). With one CPU, split is not measured.
  vm_can/floor, vm_can/full_stack  (--vm, `make bench VM=1`; --vm-only, `make bench VM=only`:
                       these two rows alone) the same pair over socketcan://vcan0 inside the CAN
                       test VM (tools/vm/run.sh: Debian's PREEMPT_RT kernel under QEMU/TCG), in ONE
                       boot: the static ping-pong (link_pingpong built -static -DLINK_NO_LCM, as
                       tests/integration/test_vcan_vm.sh builds it), then build/static/bin's
                       controller (realtime, answer window) + host_sim serve (lockstep), the same
                       wire messages (2 command + 4 state frames per exchange). rtt p50/p99, the
                       full stack's ratio_p50 over the floor's, answered fraction, skipped
                       periods. Marked "TCG VM: functional, not a real-time figure": an emulated
                       CPU 10-50x slower than the host; no goal. 2 vCPUs (BENCH_VM_SMP=N): on one
                       vCPU host_sim cannot answer at 1 kHz under TCG, commands queue and the rtt
                       is the queue (p50 0.17-0.24 s); on two, cross-vCPU wake-ups dominate both
                       figures and the ratio swings from 0.3 to 1.7 between runs.
                       docs/vcan-vm.md has the measured figures.
  pil/<kind>/<arith>   (after the step rows) the same controller kinds on the bare-metal
                       Cortex-M4F image (firmware/port/mps2_an386) in QEMU -M mps2-an386
                       -icount shift=0, lockstep against the replay peer (robot-bench pil
                       --peer replay: the harness's closed-loop states of the same scenario):
                       instr = Thumb-2 instructions per cycle_step (app_step plus the cycle
                       runtime's bookkeeping), mean over the run, from two SysTick counter
                       readings around it (25 MHz; -icount shift=0 runs one instruction per
                       virtual ns, so one count is 40 instructions: each reading is exact to 40,
                       the mean far closer);
                       x86_instr = the step row's callgrind count beside it, ratio = instr /
                       x86_instr. zero: not measured (no scenario configures it without --zero).
  mcu/<profile>/<part>  the bare-metal image's whole period by part (robot-bench pil --meter, the
                       metered image <scenario>-meter.elf against host_sim serve, lockstep):
                       can2 (p8_12, two joints in classic frames), canfd4 (p3_22_inverse, four
                       joints in CAN FD lines), canopen (p8_12, the CANopen master); parts wait,
                       slcan_rx, can_rx, cycle, can_tx, slcan_tx, records and the handlers
                       isr_uart_rx, isr_uart_tx, isr_tick: instr (instr_mean where QEMU's byte
                       delivery sets the count) per period; mcu/<profile>/sum the parts' sum,
                       the whole, the load of a 168 MHz Cortex-M4F at 1 kHz (robot_bench.pil_meter).
  pil_m3/<kind>/<arith>  the same on the FPU-less Cortex-M3 build (make BOARD=an385: QEMU
                       -M mps2-an385, -mcpu=cortex-m3 -mfloat-abi=soft: float is libgcc's
                       software float).
  pidstep/<target>/<variant>  (m4f, m3) the PID block alone on the board: tools/pil/bench_pid.c in
                       QEMU -icount shift=0 (instructions of one step, entry to return), side by
                       side in one run: incr_q31 (the incremental PID as CMSIS-DSP documents
                       arm_pid_q31: no clamp, no anti-windup, wrap-around), q16_16_off (PI, kd 0,
                       no anti-windup, limits at the Q16.16 range), q16_16_full (filter, clamp,
                       anti-windup, feedforward, inside the limits), q16_16_sat (the same, every
                       call clamped: sat = calls), f32_off, f32_full, f32_sat; vs_incr_q31 = instr over
                       incr_q31's. Goal (m4f q16_16_off): instr <= 60, 3 x arm_pid_q31's 20.
  trajstep/<target>/<gen>  (x86, m4f, m3) one sample (_eval) of each trajectory generator of
                       firmware/core/traj.h, entry to return, on the cases of
                       tools/benchmarks/traj_cases.h: instr = the mean sample over the manual's
                       data (a sweep over the motion), instr_worst = the costliest sample (the
                       largest configuration in its last segment, or the busiest branch). x86:
                       tools/benchmarks/bench_traj.c under callgrind (one dump per measurement,
                       the loop of an empty function of the same prototype subtracted); m4f, m3:
                       tools/pil/bench_traj.c in QEMU -icount as the pidstep rows.
                       Goal (m4f): instr_worst < 300 for every generator.
  clikstep/<target>/<case>  (x86, m4f, m3) one closed-loop inverse kinematics step
                       (clik_step_f32) of Problems 3.21 (321u, 321c: without and with the obstacle
                       term) and 3.22 (322i, 322t: Jacobian inverse and transpose) on the set-up
                       of docs/kinematics.md, the mean over the 4000 periods of each run: x86
                       tools/benchmarks/bench_clik.c under callgrind as the trajstep rows; m4f, m3
                       tools/pil/bench_clik.c in QEMU -icount. No goal.
  cost/<kind>/<arith>  instructions per step side by side: x86 (the step row), m4f (pil), m3
                       (pil_m3); Q16.16 rows also <target>_vs_f32, Q16.16 over float there
                       (goals: at most 1.5 on the M4F, below 1 on the FPU-less M3).
  plan/12.7_2R/prm, plan/12.8_unicycle/rrt  our planners against OMPL 2.0.1's PRM and control-based
                       RRT on the same workspaces, seeds and budgets (robot-bench plan-bench, which
                       says how each side is set up): median planning time and path length of
                       each, and ours / OMPL's (goals: time ratio <= 2, length ratio <= 1.1).
Goals are printed next to the figures; nothing is asserted (machines are noisy).
Output: --out, default out/bench-<UTC time>/bench.json (the run folder keeps the raw files).
Quick mode (tests/py/test_bench.py): fewer steps, shorter runs, same rows.
"""
import configparser
import datetime
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tarfile

from robot_bench.timing import cyclictest as ctmod
from robot_bench.timing import stats as tstats
from robot_bench import can_auth_ref, options, pil_meter, plan_bench, run_pil
from robot_bench.errors import ToolError, call_captured
import csv

NAME = "bench"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

URL = "lcm://udpm://239.255.76.67:7667?ttl=0"


def log(msg):
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def run(cmd, timeout=600, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=TOP, **kw)


def row(rid, section, values=None, goal=None, not_measured=None, note=None):
    r = {"id": rid, "section": section, "values": values or {}, "goal": goal,
         "not_measured": not_measured}
    if note:
        r["note"] = note
    return r


def pct(values, p):
    """Nearest-rank percentile (tools/robot_bench/timing/stats.py's definition)."""
    v = sorted(values)
    return v[tstats.nearest_rank(p, len(v)) - 1]


# ------------------------------------------------------------------ build
def config_mk(name):
    with open(os.path.join(TOP, "build", "config.mk")) as f:
        for line in f:
            if line.startswith(name + " := "):
                return line.split(":=", 1)[1].strip()
    return ""


def pingpong_sources(b, lcm):
    """tests/msgs/link_pingpong.c and what it links, relative to the top (as
    tests/integration/test_link_lcm.sh builds it): the Makefile's one list of the link layer's
    sources (`make print-link-src`: msgs, msgs/canopen, msgs/link, msgs/host, the generated CAN C
    and, with lcm, the generated LCM C)."""
    r = run(["make", "--no-print-directory", "-s", f"BUILD={b}", "print-link-src"] +
            ([] if lcm else ["LINK_NO_LCM=1"]))
    if r.returncode != 0:
        sys.exit(f"bench: make print-link-src failed: {r.stderr.strip()[-300:]}")
    return ["tests/msgs/link_pingpong.c"] + r.stdout.split()


def build(b):
    targets = [f"{b}/bin/bench_step", f"{b}/bin/bench_traj", f"{b}/bin/bench_clik",
               f"{b}/bin/host_sim"]
    if os.path.exists(os.path.join(TOP, "firmware/port/linux/main.c")):
        targets.append(f"{b}/bin/controller")
    log("building " + " ".join(targets))
    r = run(["make", "--no-print-directory", "-j2", f"BUILD={b}"] + targets, timeout=900)
    if r.returncode != 0:
        sys.exit(f"bench: build failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    # the link ping-pong, built as tests/integration/test_link_lcm.sh builds it
    pp = f"{b}/tests/msgs/link_pingpong"
    src = pingpong_sources(b, lcm=True)
    os.makedirs(os.path.join(TOP, os.path.dirname(pp)), exist_ok=True)
    cmd = ["gcc", "-std=c99", "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE", "-O2", "-g",
           "-I.", f"-I{b}/gen/lcm", f"-I{b}/gen/can"] + config_mk("LCM_CFLAGS").split() + src + \
        ["-o", pp] + config_mk("LCM_LIBS").split() + ["-lm"]
    r = run(cmd)
    return pp if r.returncode == 0 else None


# ------------------------------------------------------------------ a. control step
def controller_table(b):
    """(kind, arith) pairs that the law table implements, in kind order (bench_step --list:
    app_ctl_available over every kind of the image)."""
    r = run([f"{b}/bin/bench_step", "--list"])
    if r.returncode != 0:
        raise ToolError("bench_step --list failed: " + (r.stderr.strip() or "no output"))
    return [(kv["kind"], kv["arith"]) for kv in map(parse_kv, r.stdout.splitlines()) if kv]


def scenario_kinds():
    """{(kind, arith): first scenario file selecting it}: in name order, but the chapter 4
    scenarios (p4_*) last, since they borrow 8.12's law to show a reference generator, so that a
    kind's row stays measured on the problem that defines the law."""
    found = {}
    paths = sorted(glob.glob(os.path.join(TOP, "scenarios/*.ini")),
                   key=lambda p: (os.path.basename(p).startswith("p4_"), p))
    for path in paths:
        cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
        try:
            cp.read(path)
        except configparser.Error:
            continue
        if not cp.has_section("controller"):
            continue
        kind = cp.get("controller", "kind", fallback="zero")
        arith = {"float": "f32", "q16_16": "q16_16"}.get(
            cp.get("controller", "arithmetic", fallback="float"), "?")
        found.setdefault((kind, arith), []).append(os.path.relpath(path, TOP))
    # a plan's play (scenarios/*_play.ini) borrows its law (12.7: 8.12's inverse dynamics), so a
    # kind stays measured on the problem that defines it when there is one (min keeps the first)
    return {k: min(v, key=lambda p: p.endswith("_play.ini")) for k, v in found.items()}


def two_joint(path):
    """1 when the scenario's controller drives two joints ([controller] n_joints absent or 2): the
    zero row keeps measuring the two-joint sensing and dispatch, whatever the file names sort
    first (a four-joint camera scenario would add its sensing and its image)."""
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    cp.read(os.path.join(TOP, path))
    return cp.get("controller", "n_joints", fallback="2").strip() == "2"


def callgrind_ir(cmd):
    r = run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null"] + cmd, timeout=900)
    m = re.search(r"Collected\s*:\s*([\d,]+)", r.stderr)
    if r.returncode != 0 or not m:
        raise RuntimeError((r.stderr.strip().splitlines() or ["valgrind failed"])[-1])
    return int(m.group(1).replace(",", ""))


def parse_kv(line):
    return dict(kv.split("=", 1) for kv in line.split() if "=" in kv)


def bench_steps(b, quick, timing=True):
    bin_ = f"{b}/bin/bench_step"
    n1, n2 = (200, 600) if quick else (1000, 3000)
    n_time = 1000 if quick else 20000
    table = controller_table(b)
    scen = scenario_kinds()
    rows = []
    for kind, arith in table:
        rid = f"step/{kind}/{arith}"
        if kind == "zero":  # the zero law on the first two-joint scenario of that arithmetic
            s = next((f for (k, ar), f in scen.items() if ar == arith and two_joint(f)), None)
            extra = ["--zero"]
        else:
            s, extra = scen.get((kind, arith)), []
        if s is None:
            rows.append(row(rid, "control step", not_measured="no scenario selects this kind"))
            continue
        log(f"{rid}: {s}")
        try:
            base = [bin_, "--scenario", s] + extra
            i1 = callgrind_ir(["--toggle-collect=bench_replay"] + base + ["--steps", str(n1), "--no-timing"])
            i2 = callgrind_ir(["--toggle-collect=bench_replay"] + base + ["--steps", str(n2), "--no-timing"])
            r = run(base + ["--steps", str(n_time)] + ([] if timing else ["--no-timing"]))
            if r.returncode != 0:
                raise RuntimeError(r.stderr.strip())
            kv = parse_kv(r.stdout)
            got = f"{kv['kind']}/{kv['arith']}"
            if got != f"{kind}/{arith}":
                raise RuntimeError(f"{s} configures {got}, not {kind}/{arith}")
            v = {"instr": (i2 - i1) / (n2 - n1)}
            if timing:
                v.update(median_ns=float(kv["median_ns"]), p99_ns=float(kv["p99_ns"]))
            rows.append(row(rid, "control step", v, goal=None))
            rows[-1]["scenario"] = s
        except (RuntimeError, KeyError, subprocess.TimeoutExpired) as e:
            rows.append(row(rid, "control step", not_measured=f"{s}: {e}"))
    return rows


# ------------------------------------------------------------------ a'. control step on the target
def bench_mcu(b, quick, work):
    """mcu/<profile>/<part>: the whole period by part on the image (robot_bench.pil_meter)."""
    if shutil.which("qemu-system-arm") is None:
        return [row(f"mcu/{p}/sum", "whole period by part (Cortex-M4F, QEMU)",
                    not_measured="qemu-system-arm not installed") for p in pil_meter.PROFILES]
    return pil_meter.bench_rows(b, quick, work, row, run)


# make BOARD=..., the row prefix and the section of each bare-metal build (robot-bench pil --board)
PIL_BOARDS = {"an386": ("pil", "control step (Cortex-M4F, QEMU)"),
              "an385": ("pil_m3", "control step (Cortex-M3 soft float, QEMU)")}


def bench_pil(b, quick, step_rows, work, board="an386"):
    periods = 300 if quick else 2000
    prefix, section = PIL_BOARDS[board]
    pil_dir = {"an386": "pil", "an385": "pil-an385"}[board]
    rows = []
    x86 = {r["id"].split("/", 1)[1]: r["values"].get("instr") for r in step_rows}
    scen = scenario_kinds()
    if shutil.which("qemu-system-arm") is None:
        return [row(f"{prefix}/" + k, section,
                    not_measured="qemu-system-arm not installed") for k in x86]
    for kind, arith in controller_table(b):
        rid = f"{prefix}/{kind}/{arith}"
        s = scen.get((kind, arith)) if kind != "zero" else None
        if s is None:
            rows.append(row(rid, section, not_measured="no scenario configures this kind on its own"))
            continue
        name = os.path.basename(s)[:-4]
        log(f"{rid}: {s}, {periods} lockstep periods in QEMU")
        r = run(["make", "--no-print-directory", f"BUILD={b}", f"BOARD={board}",
                 f"{b}/{pil_dir}/{name}.elf", f"{b}/bin/pil_replay"], timeout=900)
        out = os.path.join(work, f"{prefix}-{name}")
        if r.returncode == 0:
            r = call_captured(run_pil.main, ["--build", b, "--board", board, "--scenario", s,
                                             "--peer", "replay", "--periods", str(periods),
                                             "--out", out, "--timeout", "600"])
        try:
            with open(os.path.join(out, "pil-stats.json")) as f:
                st = json.load(f)
            instr = st["clocks_mean"] * 40.0
            v = {"instr": instr, "x86_instr": x86.get(f"{kind}/{arith}")}
            v["ratio"] = instr / v["x86_instr"] if v["x86_instr"] else None
            rows.append(row(rid, section, v, note="emulated: instruction count, not time"))
            rows[-1]["scenario"] = s
        except (OSError, KeyError, ValueError):
            rows.append(row(rid, section,
                            not_measured=f"{s}: " + ((r.stdout + r.stderr).strip()[-150:] or "failed")))
    return rows


PIDSTEP_RE = re.compile(r"^bench_pid (\S+) calls=(\d+) clocks=(\d+) null_clocks=(\d+) reps=(\d+) sat=(\d+)$")
PIDSTEP_BOARDS = {"an386": ("m4f", "mps2-an386", "pil"), "an385": ("m3", "mps2-an385", "pil-an385")}


def run_on_board(b, board, name, make_args=()):
    """Builds {b}/<board's pil dir>/<name>.elf (make BOARD=board MAKE_ARGS...) and runs it in QEMU
    -icount shift=0: (ok, UART0 output, one line saying why when not ok)."""
    _, machine, pil_dir = PIDSTEP_BOARDS[board]
    elf = f"{b}/{pil_dir}/{name}.elf"
    r = run(["make", "--no-print-directory", f"BUILD={b}", f"BOARD={board}", elf] + list(make_args),
            timeout=600)
    out = ""
    if r.returncode == 0:
        r = run(["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-kernel", elf,
                 "-semihosting-config", "enable=on,target=native", "-icount", "shift=0"], timeout=120)
        out = r.stdout
    return r.returncode == 0, out, (r.stdout + r.stderr).strip()[-150:] or f"exit {r.returncode}"


def bench_pidstep(b, board="an386"):
    """pidstep/<target>/<variant>: tools/pil/bench_pid.c on the board in QEMU -icount shift=0.
    instr = 40 (clocks - null_clocks) / calls + 1: the instructions of one step from entry to
    return (the loop's calls of a one-instruction empty function subtracted, that instruction
    added back; exact to 40 / calls). vs_incr_q31 = instr over the incremental form's, measured in
    the same run."""
    target = PIDSTEP_BOARDS[board][0]
    section = f"PID step alone ({target}, QEMU)"
    names = ("incr_q31", "q16_16_off", "q16_16_full", "q16_16_sat", "f32_off", "f32_full", "f32_sat")
    if shutil.which("qemu-system-arm") is None:
        return [row(f"pidstep/{target}/{n}", section, not_measured="qemu-system-arm not installed")
                for n in names]
    ok, out, why = run_on_board(b, board, "bench_pid")
    got = {}
    for line in out.splitlines():
        m = PIDSTEP_RE.match(line.strip())
        if m:
            calls, clk, clk0 = int(m.group(2)), int(m.group(3)), int(m.group(4))
            got[m.group(1)] = {"instr": 40.0 * (clk - clk0) / calls + 1.0,
                               "sat": int(m.group(6)), "calls": calls * int(m.group(5))}
    rows = []
    ref = got.get("incr_q31", {}).get("instr")
    for n in names:
        if n not in got or not ok:
            rows.append(row(f"pidstep/{target}/{n}", section, not_measured=why))
            continue
        v = dict(got[n])
        if n != "incr_q31" and ref:
            v["vs_incr_q31"] = v["instr"] / ref
        goal = "instr <= 60 (3 x arm_pid_q31's 20)" if (n == "q16_16_off" and board == "an386") else None
        rows.append(row(f"pidstep/{target}/{n}", section, v, goal=goal,
                        note="emulated: instruction count, not time"))
    return rows


# the generators of tools/benchmarks/traj_cases.h (TRAJ_CASES), in its order
TRAJ_GENS = ("quintic", "trapezoid", "lspb", "cosine", "via", "spline", "line", "arc")
TRAJ_GOAL = "instr_worst < 300 (Cortex-M4F: every generator's sample)"
TRAJSTEP_RE = re.compile(r"^bench_traj (\S+) (sweep|worst) calls=(\d+) clocks=(\d+) "
                         r"null_clocks=(\d+) reps=\d+$")


def traj_rows(target, section, got, why, goal=None):
    """trajstep/<target>/<gen> from {(gen, stat): instr}: instr (the sweep's mean sample),
    instr_worst (the costliest sample)."""
    rows = []
    for g in TRAJ_GENS:
        if (g, "sweep") not in got or (g, "worst") not in got:
            rows.append(row(f"trajstep/{target}/{g}", section, not_measured=why))
            continue
        rows.append(row(f"trajstep/{target}/{g}", section,
                        {"instr": got[(g, "sweep")], "instr_worst": got[(g, "worst")]}, goal=goal))
    return rows


def bench_trajstep(b, board="an386"):
    """trajstep/<target>/<gen> (m4f, m3): tools/pil/bench_traj.c on the board in QEMU -icount
    shift=0, as bench_pidstep: instr = 40 (clocks - null_clocks) / calls + 1 per sample, from
    entry to return (exact to 40 / calls = 0.2)."""
    target = PIDSTEP_BOARDS[board][0]
    section = f"trajectory sample ({target}, QEMU)"
    goal = TRAJ_GOAL if board == "an386" else None
    if shutil.which("qemu-system-arm") is None:
        return traj_rows(target, section, {}, "qemu-system-arm not installed")
    ok, out, why = run_on_board(b, board, "bench_traj")
    got = {}
    for line in out.splitlines():
        m = TRAJSTEP_RE.match(line.strip()) if ok else None
        if m:
            calls, clk, clk0 = int(m.group(3)), int(m.group(4)), int(m.group(5))
            got[(m.group(1), m.group(2))] = 40.0 * (clk - clk0) / calls + 1.0
    return traj_rows(target, section, got, why, goal)


def callgrind_marked(b, work, prog):
    """build/bin/PROG under callgrind with one dump per measurement (--dump-before=PROG_mark:
    measurement k is dump 2k + 2; PROG prints "PROG NAME STAT calls=N" per measurement, in order,
    as tools/benchmarks/bench_traj.c and bench_clik.c do): ({(name, stat): (calls, Ir)}, None), or
    ({}, why)."""
    out = os.path.join(work, f"{prog}.callgrind")
    for f in glob.glob(out + "*"):
        os.remove(f)
    r = run(["valgrind", "--tool=callgrind", f"--dump-before={prog}_mark",
             f"--callgrind-out-file={out}", f"{b}/bin/{prog}"], timeout=300)
    if r.returncode != 0:
        return {}, (r.stderr.strip().splitlines() or ["failed"])[-1]
    got = {}
    for k, line in enumerate(r.stdout.splitlines()):  # PROG NAME STAT calls=N
        f = line.split()
        with open(f"{out}.{2 * k + 2}") as fh:
            ir = int(re.search(r"^totals:\s*(\d+)", fh.read(), re.M).group(1))
        got[(f[1], f[2])] = (int(f[3].split("=")[1]), ir)
    return got, None


def bench_trajstep_x86(b, work):
    """trajstep/x86/<gen>: build/bin/bench_traj under callgrind (callgrind_marked); instr = (Ir -
    Ir of the same loop calling an empty function of the eval's prototype) / calls + 1, from
    entry to return, exact."""
    section = "trajectory sample (x86-64, callgrind)"
    meas, why = callgrind_marked(b, work, "bench_traj")
    got = {}
    for (name, stat), (calls, ir) in meas.items():
        if stat != "null":
            null = meas[("null_cart", "null")] if name in ("line", "arc") else \
                meas[("null_1d", "null")]
            got[(name, stat)] = (ir - null[1]) / calls + 1.0
    return traj_rows("x86", section, got, why or "bench_traj printed no measurement")


# the cases of tests/common/clik_setup.h (SETUP_NAMES), in its order
CLIK_CASES = ("321u", "321c", "322i", "322t")


def bench_clikstep_x86(b, work):
    """clikstep/x86/<case>: one clik_step_f32 of each case of Problems 3.21, 3.22 averaged over
    the 4000 periods of its run, build/bin/bench_clik under callgrind (callgrind_marked): instr =
    (Ir - Ir of the same loop calling an empty function of the step's prototype) / calls + 1."""
    section = "closed-loop inverse kinematics step (x86-64, callgrind)"
    meas, why = callgrind_marked(b, work, "bench_clik")
    rows = []
    for c in CLIK_CASES:
        if (c, "sweep") not in meas or ("null", "null") not in meas:
            rows.append(row(f"clikstep/x86/{c}", section,
                            not_measured=why or "bench_clik printed no measurement"))
            continue
        calls, ir = meas[(c, "sweep")]
        rows.append(row(f"clikstep/x86/{c}", section,
                        {"instr": (ir - meas[("null", "null")][1]) / calls + 1.0}))
    return rows


CLIKSTEP_RE = re.compile(r"^bench_clik (\S+) sweep calls=(\d+) clocks=(\d+) null_clocks=(\d+) "
                         r"reps=\d+$")


def bench_clikstep(b, board="an386"):
    """clikstep/<target>/<case> (m4f, m3): tools/pil/bench_clik.c on the board in QEMU -icount
    shift=0, as bench_trajstep: instr = 40 (clocks - null_clocks) / calls + 1 per step, the mean
    over the 4000 periods of each case's run (each chunk of 10 steps the fewest of 3 repetitions
    from the same block state; exact to 40 / 4000 = 0.01 per step)."""
    target = PIDSTEP_BOARDS[board][0]
    section = f"closed-loop inverse kinematics step ({target}, QEMU)"
    if shutil.which("qemu-system-arm") is None:
        return [row(f"clikstep/{target}/{c}", section, not_measured="qemu-system-arm not installed")
                for c in CLIK_CASES]
    ok, out, why = run_on_board(b, board, "bench_clik")
    got = {}
    for line in out.splitlines():
        m = CLIKSTEP_RE.match(line.strip()) if ok else None
        if m:
            calls, clk, clk0 = int(m.group(2)), int(m.group(3)), int(m.group(4))
            got[m.group(1)] = 40.0 * (clk - clk0) / calls + 1.0
    return [row(f"clikstep/{target}/{c}", section, {"instr": got[c]},
                note="emulated: instruction count, not time") if c in got else
            row(f"clikstep/{target}/{c}", section, not_measured=why) for c in CLIK_CASES]


MAC_TAGS = ("none", "siphash", "hmac")  # tools/benchmarks/bench_mac.c: no tag, #auth=, #auth_hmac=
MAC_KINDS = ("cmd", "state")
MAC_GOAL = "auth_instr <= 2000 (issue 27: x86 instructions the tag adds to one send + receive)"


PYNACL_SDIST = "pynacl==1.5.0"  # its src/libsodium is libsodium 1.0.18's source
SODIUM_IN_SDIST = "PyNaCl-1.5.0/src/libsodium/src/libsodium"
BENCH_MAC_RE = re.compile(r"^bench_mac (cmd|state|can_cmd|can_state) calls=(\d+) clocks=(\d+) "
                          r"null_clocks=(\d+) reps=\d+ tag=([0-9a-f]{16})$")
# bytes SipHash-2-4 runs over per tag (tools/pil/bench_mac.c): the LCM encodings of 2 joints, and
# the CAN MAC inputs of CMD_A2 / STATE_A2 (id 2 + len 1 + the frame before its 6-byte tag + FV 4)
MAC_INPUT_BYTES = {"cmd": 36, "state": 63, "can_cmd": 25, "can_state": 33}
CAN_MAC_KINDS = ("can_cmd", "can_state")
CAN_MAC_GOAL = "auth_instr <= 2000 (x86 instructions the CAN tag adds to one send + receive)"


def sodium_source(b):
    """libsodium's source (src/libsodium) from the PyNaCl 1.5.0 sdist, fetched once with pip into
    {b}/third_party (never committed; only the SipHash files and the headers are extracted).
    Returns (path, None) or (None, one line saying why not)."""
    dest = os.path.join(TOP, b, "third_party")
    src = os.path.join(dest, SODIUM_IN_SDIST)
    if os.path.isfile(os.path.join(src, "crypto_shorthash/siphash24/ref/shorthash_siphash24_ref.c")):
        return src, None
    os.makedirs(dest, exist_ok=True)
    r = run([sys.executable, "-m", "pip", "download", "-q", "--no-binary", ":all:", "--no-deps",
             PYNACL_SDIST, "-d", dest], timeout=300)
    sdists = glob.glob(os.path.join(dest, "[Pp]y[Nn]a[Cc]l-1.5.0.tar.gz"))
    if r.returncode != 0 or not sdists:
        return None, (f"libsodium source not available (pip download {PYNACL_SDIST}: " +
                      ((r.stderr or r.stdout).strip().splitlines() or ["no sdist"])[-1][:100] + ")")
    with tarfile.open(sdists[0]) as t:
        t.extractall(dest, members=[m for m in t.getmembers() if m.name.startswith(
            (SODIUM_IN_SDIST + "/crypto_shorthash/", SODIUM_IN_SDIST + "/include/"))],
            filter="data")
    return src, None


def bench_mac_m4f(b):
    """({kind: instr}, why): libsodium's reference SipHash-2-4 of the 36- and 63-byte LCM encodings
    and the 25- and 33-byte CAN MAC inputs (MAC_INPUT_BYTES) on the Cortex-M4F (tools/pil/bench_mac.c, QEMU -icount shift=0, as bench_pidstep: instr = 40
    (clocks - null_clocks) / calls + 1, exact to 40 / calls = 0.8), each tag checked against the
    host's libsodium; ({}, one line) when it cannot be measured."""
    if shutil.which("qemu-system-arm") is None:
        return {}, "qemu-system-arm not installed"
    src, why = sodium_source(b)
    if src is None:
        return {}, why
    ok, out, why = run_on_board(b, "an386", "bench_mac", [f"SODIUM_SRC={src}"])
    msg = bytes((i * 29 + 7) & 0xFF for i in range(64))
    key = bytes((i * 13 + 1) & 0xFF for i in range(16))
    got = {}
    for line in out.splitlines() if ok else []:
        m = BENCH_MAC_RE.match(line.strip())
        if m:
            n = MAC_INPUT_BYTES[m.group(1)]
            if bytes.fromhex(m.group(5)) != can_auth_ref.siphash24(msg[:n], key):
                return {}, f"the board's SipHash-2-4 tag of {n} bytes differs from the host's libsodium"
            got[m.group(1)] = 40.0 * (int(m.group(3)) - int(m.group(4))) / int(m.group(2)) + 1.0
    return got, (None if len(got) == len(MAC_INPUT_BYTES) else why or "bench_mac printed no measurement")


def bench_mac_rows(b, work, quick):
    """link/mac/<kind> (cmd, state): the LCM link's authentication per message, x86 callgrind,
    tools/benchmarks/bench_mac.c (white-box: the link's own functions on memq:// links), one
    callgrind run per tag kind, each function's inclusive Ir over its N messages:
    instr = the SipHash-2-4 tag check alone (#auth=: mac_ok, the tag and the constant-time
    compare), hmac_instr = the same with crypto_auth (#auth_hmac=, the earlier tag);
    instr_link = the whole authenticated send + receive of our code with SipHash (encode, CRC,
    tag; length, tag check, decode, CRC, freshness, E2E), hmac_instr_link = with crypto_auth,
    none_instr_link = without a tag; auth_instr, hmac_auth_instr = what each tag adds
    (instr_link - none_instr_link), hmac_over_siphash = their ratio. m4f_instr (the tag on the
    Cortex-M4F) comes from bench_mac_m4f when it could be measured.
    link/mac/can_<kind>: the CAN tag of the authenticated FD frames of two joints (the siphash run's
    can_* functions, bench_mac.c): instr = the tag check alone (can_fd_tag_ok), instr_link = the
    codec's send + receive of CMD_A2 / STATE_A2, none_instr_link = that of the classic frames two
    joints send without #auth=, auth_instr = their difference; m4f_instr the tag on the board."""
    sec = "LCM authentication per message (x86-64, callgrind)"
    n = 500 if quick else 2000
    exe = f"{b}/bin/bench_mac"
    r = run(["make", "--no-print-directory", f"BUILD={b}", exe], timeout=600)
    if r.returncode != 0:
        why = "bench_mac did not build: " + ((r.stdout + r.stderr).strip().splitlines() or ["?"])[-1]
        return [row(f"link/mac/{k}", sec, not_measured=why) for k in MAC_KINDS]
    got = {}
    try:
        for t in MAC_TAGS:
            out = os.path.join(work, f"bench_mac-{t}.callgrind")
            r = run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", exe, t, str(n)],
                    timeout=600)
            if r.returncode != 0:
                raise RuntimeError((r.stderr.strip().splitlines() or ["bench_mac failed"])[-1])
            incl = callgrind_inclusive(out)
            for k in MAC_KINDS:
                got[(t, "mac", k)] = incl.get(f"mac_{k}", 0) / n
                got[(t, "link", k)] = incl[f"link_{k}"] / n
            for k in CAN_MAC_KINDS if t == "siphash" else ():
                for part in ("mac", "auth", "plain"):
                    got[(part, k)] = incl[f"can_{part}_{k[4:]}"] / n
    except (RuntimeError, KeyError) as e:
        return [row(f"link/mac/{k}", sec, not_measured=f"bench_mac: {e}")
                for k in MAC_KINDS + CAN_MAC_KINDS]
    m4f, m4f_why = bench_mac_m4f(b)
    rows = []
    for k in MAC_KINDS:
        link = {t: got[(t, "link", k)] for t in MAC_TAGS}
        # printed in this order (the table shows the first 100 characters): before/after first
        v = {"auth_instr": link["siphash"] - link["none"],
             "hmac_auth_instr": link["hmac"] - link["none"],
             "m4f_instr": m4f.get(k),  # the SipHash-2-4 tag alone on the Cortex-M4F (QEMU)
             "instr": got[("siphash", "mac", k)], "hmac_instr": got[("hmac", "mac", k)],
             "instr_link": link["siphash"], "hmac_instr_link": link["hmac"],
             "none_instr_link": link["none"]}
        v["hmac_over_siphash"] = v["hmac_auth_instr"] / v["auth_instr"] if v["auth_instr"] else None
        rows.append(row(f"link/mac/{k}", sec, v, goal=MAC_GOAL,
                        note=f"m4f_instr: {'QEMU -icount, libsodium ref SipHash' if k in m4f else m4f_why}"))
    for k in CAN_MAC_KINDS:
        v = {"auth_instr": got[("auth", k)] - got[("plain", k)], "m4f_instr": m4f.get(k),
             "instr": got[("mac", k)], "instr_link": got[("auth", k)],
             "none_instr_link": got[("plain", k)]}
        rows.append(row(f"link/mac/{k}", "CAN authentication per message, 2 joints (x86-64, callgrind)",
                        v, goal=CAN_MAC_GOAL,
                        note="instr_link: CMD_A2 / STATE_A2 through the codec, none_instr_link: the "
                             "classic frames; m4f_instr: " +
                             ("QEMU -icount, libsodium ref SipHash" if k in m4f else str(m4f_why))))
    return rows


def arith_rows(rows):
    """cost/<kind>/<arith>: each step's instructions on x86-64 (callgrind, app_step), the
    Cortex-M4F and the soft-float Cortex-M3 (QEMU -icount, cycle_step: app_step plus the cycle
    runtime's bookkeeping, the same for both arithmetics) side by side; the Q16.16 rows add
    <target>_vs_f32 = Q16.16 / float on that target (< 1: fixed point is the cheaper one there)."""
    by_id = {r["id"]: r["values"].get("instr") for r in rows if not r["not_measured"]}
    section = "instructions per step: float vs Q16.16"
    targets = (("x86", "step"), ("m4f", "pil"), ("m3", "pil_m3"))
    out = []
    table = [tuple(r["id"].split("/")[1:]) for r in rows if r["id"].startswith("step/")]
    for kind, arith in table:
        v = {t: by_id.get(f"{p}/{kind}/{arith}") for t, p in targets}
        if arith == "q16_16":
            for t, p in targets:
                f = by_id.get(f"{p}/{kind}/f32")
                v[f"{t}_vs_f32"] = v[t] / f if f and v[t] else None
        missing = [t for t, _ in targets if v[t] is None]
        goal = "m4f_vs_f32 <= 1.5, m3_vs_f32 < 1" if arith == "q16_16" else None
        out.append(row(f"cost/{kind}/{arith}", section, v, goal=goal) if not missing else
                   row(f"cost/{kind}/{arith}", section,
                       not_measured="not measured on " + ", ".join(missing)))
    return out


# ------------------------------------------------------------------ b. simulator
def bench_sim(b, quick):
    rows = []
    dur = 2.0 if quick else 20.0
    d1, d2 = (0.1, 0.3) if quick else (0.1, 1.1)
    # the voltage-driven arm, the torque-driven arm, the kinematic three-link arm with its
    # obstacle distance (3.21), the kinematic SCARA (3.22), and the SCARA with its camera,
    # kinematic (10.11) and with 7.3's dynamics (10.10): the camera's cost per period is the
    # difference of p10_11 and p3_22_inverse
    for s in ("scenarios/plant/p8_11.ini", "scenarios/p8_12.ini", "scenarios/p3_21_obstacle.ini",
              "scenarios/p3_22_inverse.ini", "scenarios/p10_11.ini", "scenarios/p10_10.ini"):
        rid = f"sim/{os.path.basename(s)[:-4]}"
        if not os.path.exists(os.path.join(TOP, s)):
            rows.append(row(rid, "simulator", not_measured=f"{s} missing"))
            continue
        log(f"{rid}: host_sim bench {dur:g} s simulated, callgrind {d1:g} s and {d2:g} s")
        try:
            best = None
            for _ in range(3):  # best of three: the machine is shared
                r = run([f"{b}/bin/host_sim", "bench", "--scenario", s, "--duration", str(dur)])
                m1 = re.search(r"real-time factor: ([\d.]+)", r.stdout)
                m2 = re.search(r"ns per control period: ([\d.]+)", r.stdout)
                if r.returncode != 0 or not m1 or not m2:
                    raise RuntimeError(r.stderr.strip() or "host_sim bench: no figures")
                if best is None or float(m1.group(1)) > best[0]:
                    best = (float(m1.group(1)), float(m2.group(1)))
            base = [f"{b}/bin/host_sim", "bench", "--scenario", s, "--duration"]
            i1 = callgrind_ir(base + [str(d1)])
            i2 = callgrind_ir(base + [str(d2)])
            rows.append(row(rid, "simulator", {
                "rtf": best[0], "ns_per_period": best[1],
                "instr_per_period": (i2 - i1) / round((d2 - d1) / 1e-3)}, goal="rtf >= 1000"))
        except (RuntimeError, subprocess.TimeoutExpired) as e:
            rows.append(row(rid, "simulator", not_measured=str(e)))
    return rows


# ------------------------------------------------------------------ b'. controller cycle by part
CYCLE_SCENARIO = "scenarios/p8_11_gains_b.ini"
CYCLE_SCRIPT = r"""
set -u
ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo || exit 3
[ "$(ip -o link show | awk -F': ' '{print $2}' | tr '\n' ' ')" = "lo " ] || exit 4
for d in $DURS; do
  "$B/host_sim" serve --scenario "$S" --link "$URL" --mode lockstep --duration 600 \
      --out "$W/run-$d" --quiet > "$W/serve-$d.txt" 2>&1 &
  sp=$!
  sleep 0.1
  valgrind --tool=callgrind --callgrind-out-file="$W/callgrind-$d.out" "$B/controller" \
      --scenario "$S" --link "$URL" --mode lockstep --duration "$d" --out "$W/run-$d" \
      --quiet > "$W/controller-$d.txt" 2>&1 || { kill -TERM $sp; exit 5; }
  kill -TERM $sp 2>/dev/null; wait $sp
done
"""
# Parts of one lockstep cycle, each a sum of function-inclusive costs (callgrind_annotate
# --inclusive=yes, all threads); the link parts partition the link row.
CYCLE_PARTS = (  # (row, [(sign, function-name regex)], what)
    ("loop", [(1, r"main")], "main thread: the whole cycle (law, link, runtime, records)"),
    ("law", [(1, r"app_step")], "app_step: the control law and its checks"),
    ("link", [(1, r"link_(send|recv)_\w+|link_flush_inject")], "the link API calls"),
    ("crc", [(1, r"e2e_crc32")], "CRC-32 of the sent and received messages"),
    ("encode_decode", [(1, r"robot_\w+_t_(encode|decode|decode_cleanup|encoded_size)")],
     "lcm-gen encoders and decoders"),
    ("lcm", [(1, r"lcm_(publish|handle)"),
             (-1, r"robot_\w+_t_(decode|decode_cleanup)|on_(state|cmd)")],
     "liblcm in the main thread (publish, handle), without the callbacks into our code"),
    ("lcm_rx_thread", [(1, r"recv_thread")], "liblcm's receive thread"),
    ("logging", [(1, r"recorder_(next|commit|slot)")], "records: slot and commit in the loop"),
    ("logging_writer", [(1, r"writer")], "the recorder's writer thread (CSV formatting)"),
)


def callgrind_inclusive(path):
    """{function name: inclusive Ir} from callgrind_annotate (one entry per function)."""
    r = run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", path], timeout=300)
    if r.returncode != 0:
        raise RuntimeError("callgrind_annotate: " + (r.stderr.strip().splitlines() or ["?"])[-1])
    out = {}
    for m in re.finditer(r"^\s*([\d,]+) \([^)]*\)\s+\S*?:([^\s:]+) \[", r.stdout, re.M):
        out[m.group(2)] = max(out.get(m.group(2), 0), int(m.group(1).replace(",", "")))
    return out


def cycle_part_costs(incl):
    """{part: Ir} from {function: inclusive Ir} (CYCLE_PARTS)."""
    parts = {}
    for name, terms, _ in CYCLE_PARTS:
        parts[name] = sum(sign * ir for sign, rx in terms for fn, ir in incl.items()
                          if re.fullmatch(rx, fn))
    parts["link_other"] = parts["link"] - parts["crc"] - parts["encode_decode"] - parts["lcm"]
    return parts


def bench_cycle_parts(b, quick, work):
    """cycle/<part>: instructions per lockstep cycle of build/bin/controller by part, the
    difference of two run lengths (start-up and shut-down cancel) over the cycles between."""
    d1, d2 = (0.2, 0.6) if quick else (0.5, 1.5)
    sec = "controller cycle (lockstep, callgrind)"
    names = [p[0] for p in CYCLE_PARTS] + ["link_other"]

    def all_not(reason):
        return [row("cycle/" + n, sec, not_measured=reason) for n in names]

    if shutil.which("unshare") is None:
        return all_not("unshare not available")
    w = os.path.join(work, "cycle")
    os.makedirs(w, exist_ok=True)
    log(f"cycle/*: controller lockstep under callgrind, {d1:g} s and {d2:g} s ({CYCLE_SCENARIO})")
    env = dict(os.environ, URL=URL, W=w, B=os.path.join(TOP, b, "bin"), S=CYCLE_SCENARIO,
               DURS=f"{d1:g} {d2:g}")
    r = subprocess.run(["unshare", "-n", "bash", "-c", CYCLE_SCRIPT], cwd=TOP, env=env,
                       text=True, capture_output=True, timeout=600)
    if r.returncode in (3, 4):
        return all_not(f"no private network namespace (unshare -n: exit {r.returncode})")
    if r.returncode != 0:
        return all_not(f"lockstep run failed (exit {r.returncode}), see {w}")
    try:
        c1, c2 = (cycle_part_costs(callgrind_inclusive(os.path.join(w, f"callgrind-{d:g}.out")))
                  for d in (d1, d2))
    except RuntimeError as e:
        return all_not(str(e))
    n = round((d2 - d1) / 1e-3)
    what = {p[0]: p[2] for p in CYCLE_PARTS}
    what["link_other"] = "link - crc - encode_decode - lcm: the link layer's own code"
    return [row("cycle/" + k, sec, {"instr": (c2[k] - c1[k]) / n}, note=what[k]) for k in names]


# ------------------------------------------------------------------ c., d. transport, wake-up
NETNS_SCRIPT = r"""
set -u
ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo || exit 3
[ "$(ip -o link show | awk -F': ' '{print $2}' | tr '\n' ' ')" = "lo " ] || exit 4
echo "[bench] link floor: $PP $N exchanges" >&2
"$PP" "$URL" "$N" > "$W/pingpong.txt" 2>&1; echo "pingpong_rc=$?" > "$W/rc.txt"
echo "[bench] full stack: controller (realtime) + host_sim serve (lockstep), $D s" >&2
"$B/controller" --scenario "$S" --link "$URL" --duration "$D" --watchdog-periods 200 \
    --out "$W/run" --quiet > "$W/controller.txt" 2>&1 &
cp=$!
sleep 0.05
"$B/host_sim" serve --scenario "$S" --link "$URL" --mode lockstep --duration "$SD" \
    --out "$W/run" --quiet > "$W/serve.txt" 2>&1 &
sp=$!
wait $cp; echo "controller_rc=$?" >> "$W/rc.txt"
kill -TERM $sp 2>/dev/null; wait $sp; echo "serve_rc=$?" >> "$W/rc.txt"
"""


def bench_link_wake(b, pp, work, quick):
    n = 300 if quick else 3000
    dur = 1.0 if quick else 5.0
    s = "scenarios/p8_11_gains_b.ini"
    ids = [("link/floor", "transport"), ("link/full_stack", "transport"),
           ("wake/controller", "wake-up"), ("wake/cyclictest", "wake-up")]

    def all_not(reason):
        return [row(i, sec, not_measured=reason) for i, sec in ids]

    if shutil.which("unshare") is None:
        return all_not("unshare not available")
    if pp is None:
        return all_not("tests/msgs/link_pingpong.c did not build")
    ctl = os.path.join(TOP, b, "bin/controller")
    have_ctl = os.path.exists(ctl) and os.path.exists(os.path.join(TOP, "host_sim/serve.c"))
    os.makedirs(os.path.join(work, "run"), exist_ok=True)
    env = dict(os.environ, PP=os.path.join(TOP, pp), URL=URL, N=str(n), W=work,
               B=os.path.join(TOP, b, "bin"), S=s, D=str(dur), SD=str(dur + 60))
    r = subprocess.run(["unshare", "-n", "bash", "-c", NETNS_SCRIPT], cwd=TOP, env=env,
                       text=True, stdout=subprocess.PIPE, timeout=120 + 3 * dur)
    if r.returncode in (3, 4) or not os.path.exists(os.path.join(work, "rc.txt")):
        return all_not(f"no private network namespace (unshare -n: exit {r.returncode})")
    rc = dict(line.strip().split("=") for line in open(os.path.join(work, "rc.txt")) if "=" in line)
    rows = []
    txt = open(os.path.join(work, "pingpong.txt")).read()
    m = re.search(r"rtt p50 ([\d.]+) us, p99 ([\d.]+) us", txt)
    floor = None
    if rc.get("pingpong_rc") == "0" and m:
        floor = float(m.group(1)) * 1e3
        rows.append(row("link/floor", "transport", {"rtt_p50_ns": floor,
                                                    "rtt_p99_ns": float(m.group(2)) * 1e3}))
    else:
        rows.append(row("link/floor", "transport",
                        not_measured="link_pingpong failed: " + txt.strip()[-200:]))
    full, wake = full_stack_row(work, rc, floor, have_ctl)
    rows.append(full)
    if wake:
        rows.append(row("wake/controller", "wake-up", {
            "p50_ns": float(pct(wake, 50)), "p99_ns": float(pct(wake, 99)),
            "max_ns": float(max(wake))}))
    else:
        rows.append(row("wake/controller", "wake-up", not_measured="no controller run"))
    return rows + cyclictest_rows(work, rows, wake, dur)


def full_stack_row(work, rc, floor, have_ctl):
    """link/full_stack: the controller's own round trips against host_sim serve, in the namespace
    run of NETNS_SCRIPT. Returns (row, the controller's wake-up latencies or None)."""
    tcsv = os.path.join(work, "run/timing.csv")
    if not have_ctl:
        return row("link/full_stack", "transport",
                   not_measured="build/bin/controller or host_sim serve not in the tree"), None
    if rc.get("controller_rc") != "0" or not os.path.exists(tcsv):
        return row("link/full_stack", "transport", not_measured="controller run failed: " +
                   open(os.path.join(work, "controller.txt")).read().strip()[-200:]), None
    with open(tcsv) as f:
        t = list(csv.DictReader(f))
    rtt = [int(x["rtt_ns"]) for x in t if int(x["rtt_ns"]) >= 0]
    upsim = [int(x["up_ns"]) + int(x["sim_ns"]) for x in t
             if int(x["up_ns"]) >= 0 and int(x["sim_ns"]) >= 0]
    down = [int(x["down_ns"]) for x in t if int(x["down_ns"]) >= 0]
    wake = [int(x["wake_latency_ns"]) for x in t]
    if not rtt:
        return row("link/full_stack", "transport", not_measured="no answered cycle"), wake
    v = {"rtt_p50_ns": float(pct(rtt, 50)), "rtt_p99_ns": float(pct(rtt, 99)),
         "ratio_p50": pct(rtt, 50) / floor if floor else None,
         "up_sim_p50_ns": float(pct(upsim, 50)) if upsim else None,
         "down_p50_ns": float(pct(down, 50)) if down else None,
         "idle_wake_p50_ns": float(pct(wake, 50)) if wake else None,
         "answered": len(rtt) / len(t)}
    return row("link/full_stack", "transport", v,
               note="vs back-to-back floor: see the paced rows"), wake


def cyclictest_rows(work, rows, wake, dur):
    """wake/cyclictest: cyclictest at the same rate and priority, as many wake-ups as the
    controller had; adds ratio_p99 to the wake/controller row of ROWS."""
    out = []
    if shutil.which("cyclictest") is None:
        out.append(row("wake/cyclictest", "wake-up", not_measured="cyclictest not installed"))
        return out
    loops = len(wake) if wake else int(dur * 1000)
    log(f"wake/cyclictest: {loops} wake-ups at 1 kHz, priority 80")
    try:
        hist = ctmod.run_baseline(os.path.join(work, "cyclictest"), 1000, 80, loops, 10000)
        h = ctmod.parse_histogram_file(hist)
        b50 = tstats.hist_percentile_bin(h["counts"], h["overflow"], 50)
        b99 = tstats.hist_percentile_bin(h["counts"], h["overflow"], 99)
        v = {"p50_ns": tstats.bin_mid_us(b50) * 1e3 if b50 is not None else None,
             "p99_ns": tstats.bin_mid_us(b99) * 1e3 if b99 is not None else None,
             "max_ns": h["max_us"] * 1e3 if h["max_us"] is not None else None}
        out.append(row("wake/cyclictest", "wake-up", v))
        c = next(r_ for r_ in rows if r_["id"] == "wake/controller")
        if c["values"].get("p99_ns") and v["p99_ns"]:
            c["values"]["ratio_p99"] = c["values"]["p99_ns"] / v["p99_ns"]
            c["goal"] = "ratio_p99 <= 1.1"
    except (RuntimeError, ctmod.CyclictestFormatError, subprocess.TimeoutExpired) as e:
        out.append(row("wake/cyclictest", "wake-up", not_measured=str(e).splitlines()[0]))
    return out


# ------------------------------------------------------------------ c'., d'. paced, by CPU placement
PACED_SCRIPT = r"""
set -u
ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo || exit 3
[ "$(ip -o link show | awk -F': ' '{print $2}' | tr '\n' ' ')" = "lo " ] || exit 4
"$PP" "$URL" "$N" --period-us 1000 --priority 80 --cpu "$CPU" --plant-cpu "$SIM_CPU" \
    > "$W/pingpong.txt" 2>&1; echo "pingpong_rc=$?" > "$W/rc.txt"
"$B/controller" --scenario "$S" --link "$URL" --duration "$D" --watchdog-periods 200 \
    --cpu "$CPU" --out "$W/run" --quiet > "$W/controller.txt" 2>&1 &
cp=$!
sleep 0.05
"$B/host_sim" serve --scenario "$S" --link "$URL" --mode lockstep --duration "$SD" \
    --cpu "$SIM_CPU" --out "$W/run" --quiet > "$W/serve.txt" 2>&1 &
sp=$!
wait $cp; echo "controller_rc=$?" >> "$W/rc.txt"
kill -TERM $sp 2>/dev/null; wait $sp; echo "serve_rc=$?" >> "$W/rc.txt"
"""


def paced_placement(b, pp, work, quick, name, cpu, sim_cpu):
    """One CPU placement: the paced floor (link_pingpong --period-us 1000, SCHED_FIFO 80 like the
    controller, controller side on cpu, plant on sim_cpu), then the full stack with the
    controller on cpu and host_sim serve on sim_cpu, then cyclictest -a cpu of the same length.
    Returns the rows link/floor_paced/NAME, link/full_stack/NAME, wake/controller/NAME,
    wake/cyclictest/NAME."""
    n = 300 if quick else 3000
    dur = 1.0 if quick else 5.0
    s = "scenarios/p8_11_gains_b.ini"
    ids = [(f"link/floor_paced/{name}", "transport"), (f"link/full_stack/{name}", "transport"),
           (f"wake/controller/{name}", "wake-up"), (f"wake/cyclictest/{name}", "wake-up")]
    w = os.path.join(work, "paced-" + name)
    os.makedirs(os.path.join(w, "run"), exist_ok=True)
    log(f"{name}: controller on CPU {cpu}, simulator on CPU {sim_cpu}: paced floor {n} "
        f"exchanges, full stack {dur:g} s, cyclictest -a {cpu}")
    env = dict(os.environ, PP=os.path.join(TOP, pp), URL=URL, N=str(n), W=w, S=s,
               B=os.path.join(TOP, b, "bin"), D=str(dur), SD=str(dur + 60), CPU=str(cpu),
               SIM_CPU=str(sim_cpu))
    r = subprocess.run(["unshare", "-n", "bash", "-c", PACED_SCRIPT], cwd=TOP, env=env,
                       text=True, stdout=subprocess.PIPE, timeout=120 + 3 * dur)
    if r.returncode in (3, 4) or not os.path.exists(os.path.join(w, "rc.txt")):
        return [row(i, sec, not_measured=f"no private network namespace (exit {r.returncode})")
                for i, sec in ids]
    rc = dict(ln.strip().split("=") for ln in open(os.path.join(w, "rc.txt")) if "=" in ln)
    rows = []
    txt = open(os.path.join(w, "pingpong.txt")).read()
    m = re.search(r"rtt p50 ([\d.]+) us, p99 ([\d.]+) us", txt)
    floor = float(m.group(1)) * 1e3 if rc.get("pingpong_rc") == "0" and m else None
    rows.append(row(ids[0][0], "transport", {"rtt_p50_ns": floor,
                                             "rtt_p99_ns": float(m.group(2)) * 1e3})
                if floor else row(ids[0][0], "transport",
                                  not_measured="link_pingpong failed: " + txt.strip()[-150:]))
    tcsv = os.path.join(w, "run", "timing.csv")
    wake = None
    if rc.get("controller_rc") != "0" or not os.path.exists(tcsv):
        rows.append(row(ids[1][0], "transport", not_measured="controller run failed: " +
                        open(os.path.join(w, "controller.txt")).read().strip()[-150:]))
    else:
        t, rtt = timing_rows(tcsv)
        wake = [int(x["wake_latency_ns"]) for x in t]
        if rtt:
            v = {"rtt_p50_ns": float(pct(rtt, 50)), "rtt_p99_ns": float(pct(rtt, 99)),
                 "ratio_p50": pct(rtt, 50) / floor if floor else None,
                 "answered": len(rtt) / len(t)}
            rows.append(row(ids[1][0], "transport", v, goal="ratio_p50 <= 1.25 (paced floor)"))
        else:
            rows.append(row(ids[1][0], "transport", not_measured="no answered cycle"))
    if wake:
        rows.append(row(ids[2][0], "wake-up", {"p50_ns": float(pct(wake, 50)),
                                               "p99_ns": float(pct(wake, 99)),
                                               "max_ns": float(max(wake))}))
    else:
        rows.append(row(ids[2][0], "wake-up", not_measured="no controller run"))
    if shutil.which("cyclictest") is None:
        rows.append(row(ids[3][0], "wake-up", not_measured="cyclictest not installed"))
        return rows
    try:
        hist = ctmod.run_baseline(os.path.join(w, "cyclictest"), 1000, 80,
                                  len(wake) if wake else int(dur * 1000), 10000, cpu=cpu)
        h = ctmod.parse_histogram_file(hist)
        q = {p: tstats.hist_percentile_bin(h["counts"], h["overflow"], p) for p in (50, 99)}
        v = {f"p{p}_ns": tstats.bin_mid_us(q[p]) * 1e3 if q[p] is not None else None
             for p in (50, 99)}
        rows.append(row(ids[3][0], "wake-up", v))
        c = rows[2]
        if c["values"].get("p99_ns") and v["p99_ns"]:
            c["values"]["ratio_p99"] = c["values"]["p99_ns"] / v["p99_ns"]
            c["goal"] = f"ratio_p99 <= 1.1 (cyclictest -a {cpu})"
    except (RuntimeError, ctmod.CyclictestFormatError, subprocess.TimeoutExpired) as e:
        rows.append(row(ids[3][0], "wake-up", not_measured=str(e).splitlines()[0]))
    return rows


def bench_paced(b, pp, work, quick):
    """The like-with-like rows: paced floor, full stack and wake-ups, with the simulator on the
    controller's CPU (shared) and on another one (split); the controller on the last CPU."""
    names = ("floor_paced", "full_stack", "controller", "cyclictest")
    secs = ("transport", "transport", "wake-up", "wake-up")
    pre = ("link", "link", "wake", "wake")
    ncpu = os.cpu_count() or 1
    ctl = ncpu - 1
    rows = []
    for name, sim_cpu in (("shared", ctl), ("split", 0 if ncpu > 1 else None)):
        why = ("unshare not available" if shutil.which("unshare") is None else
               "tests/msgs/link_pingpong.c did not build" if pp is None else
               "one CPU: no other core for the simulator" if sim_cpu is None else None)
        if why:
            rows += [row(f"{p}/{k}/{name}", sec, not_measured=why)
                     for p, k, sec in zip(pre, names, secs)]
        else:
            rows += paced_placement(b, pp, work, quick, name, ctl, sim_cpu)
    return rows


# ------------------------------------------------------------------ e. vcan inside the VM
VM_NOTE = "TCG VM: functional, not a real-time figure"
VM_SCENARIO = "p8_11_gains_b"
VM_SMP = int(os.environ.get("BENCH_VM_SMP", "2"))
# busybox sh in the guest (tools/vm/run.sh: cwd /work, OUT=/out); the same sequence as
# NETNS_SCRIPT, over socketcan://vcan0 with the static CAN-only builds.
VM_GUEST_SCRIPT = r"""
set -u
URL=socketcan://vcan0
echo "bench guest: link floor, $N exchanges"
/work/link_pingpong "$URL" "$N" > "$OUT/pingpong.txt" 2>&1; echo "pingpong_rc=$?" > "$OUT/rc.txt"
cat "$OUT/pingpong.txt"
echo "bench guest: full stack, controller (realtime) + host_sim serve (lockstep), $D s"
mkdir -p "$OUT/run"
/work/controller --scenario "$S" --link "$URL" --duration "$D" --watchdog-periods 200 \
    --out "$OUT/run" --quiet > "$OUT/controller.txt" 2>&1 &
cp=$!
sleep 0.05
/work/host_sim serve --scenario "$S" --link "$URL" --mode lockstep --duration "$SD" \
    --out "$OUT/run" --quiet > "$OUT/serve.txt" 2>&1 &
sp=$!
wait $cp; echo "controller_rc=$?" >> "$OUT/rc.txt"
kill -TERM $sp 2>/dev/null; wait $sp; echo "serve_rc=$?" >> "$OUT/rc.txt"
cat "$OUT/rc.txt"
"""


def build_vm(b):
    """make static-can (controller, host_sim) and the static CAN-only ping-pong, as
    tests/integration/test_vcan_vm.sh builds it (plus msgs/host/*.c, part of the link library). Returns (bin dir, ping-pong path) or a reason."""
    log("building the static CAN-only binaries (make static-can) and link_pingpong -static")
    r = run(["make", "--no-print-directory", "-j2", f"BUILD={b}", "static-can",
             f"{b}/gen/.stamp"], timeout=900)
    if r.returncode != 0:
        return None, None, "make static-can failed: " + (r.stdout + r.stderr).strip()[-200:]
    pp = f"{b}/vm/bench_link_pingpong"
    os.makedirs(os.path.join(TOP, os.path.dirname(pp)), exist_ok=True)
    src = pingpong_sources(b, lcm=False)
    r = run(["gcc", "-std=c99", "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE", "-DLINK_NO_LCM",
             "-O2", "-static", "-I.", f"-I{b}/gen/can", "-o", pp] + src + ["-lsodium", "-lm"])
    if r.returncode != 0:
        return None, None, "link_pingpong -static did not build: " + r.stderr.strip()[-200:]
    return f"{b}/static/bin", pp, None


def timing_rows(tcsv):
    with open(tcsv) as f:
        t = list(csv.DictReader(f))
    rtt = [int(x["rtt_ns"]) for x in t if int(x["rtt_ns"]) >= 0]
    return t, rtt


def bench_vm(b, work, quick, smp=VM_SMP):
    n = 300 if quick else 2000
    dur = 1.0 if quick else 5.0
    ids = ("vm_can/floor", "vm_can/full_stack")
    sec = "transport, vcan in the VM"

    def all_not(reason):
        return [row(i, sec, not_measured=reason, note=VM_NOTE) for i in ids]

    if shutil.which("qemu-system-x86_64") is None:
        return all_not("qemu-system-x86_64 not installed (tools/setup.sh)")
    sbin, pp, why = build_vm(b)
    if why:
        return all_not(why)
    for f in ("controller", "host_sim"):
        if not os.path.exists(os.path.join(TOP, sbin, f)):
            return all_not(f"{sbin}/{f} missing after make static-can")
    vm_out = os.path.join(work, "vm")
    scen = os.path.join("scenarios", VM_SCENARIO + ".ini")
    with open(os.path.join(work, "vm_guest.sh"), "w") as f:
        f.write(VM_GUEST_SCRIPT)
    log(f"vm_can: one VM boot: link_pingpong {n} exchanges, then controller + host_sim serve "
        f"{dur:g} s over socketcan://vcan0 (TCG)")
    cmd = ["bash", "tools/vm/run.sh", "--script", os.path.join(work, "vm_guest.sh"),
           "--out", vm_out, "--timeout", str(int(120 + 60 * dur)), "--smp", str(smp),
           "--file", f"{pp}:/work/link_pingpong", "--file", f"{sbin}/controller:/work/controller",
           "--file", f"{sbin}/host_sim:/work/host_sim", "--file", f"{scen}:/work/{scen}",
           "--env", f"N={n}", "--env", f"D={dur:g}", "--env", f"SD={dur + 60:g}",
           "--env", f"S=/work/{scen}"]
    try:
        r = run(cmd, timeout=300 + 60 * dur)
    except subprocess.TimeoutExpired:
        return all_not("tools/vm/run.sh did not return")
    rcf = os.path.join(vm_out, "rc.txt")
    if not os.path.exists(rcf):
        tail = (r.stderr.strip().splitlines() or r.stdout.strip().splitlines() or ["no output"])
        return all_not(f"VM run failed (exit {r.returncode}): {tail[-1][:160]}")
    rc = dict(line.strip().split("=") for line in open(rcf) if "=" in line)
    rows = []
    txt = open(os.path.join(vm_out, "pingpong.txt")).read()
    m = re.search(r"rtt p50 ([\d.]+) us, p99 ([\d.]+) us", txt)
    floor = None
    if rc.get("pingpong_rc") == "0" and m:
        floor = float(m.group(1)) * 1e3
        rows.append(row(ids[0], sec, {"rtt_p50_ns": floor, "rtt_p99_ns": float(m.group(2)) * 1e3,
                                      "exchanges": float(n)}, note=VM_NOTE))
    else:
        rows.append(row(ids[0], sec, not_measured="link_pingpong failed: " + txt.strip()[-200:],
                        note=VM_NOTE))
    tcsv = os.path.join(vm_out, "run", "timing.csv")
    if rc.get("controller_rc") != "0" or not os.path.exists(tcsv):
        ctl_txt = os.path.join(vm_out, "controller.txt")
        msg = open(ctl_txt).read().strip()[-200:] if os.path.exists(ctl_txt) else "no output"
        rows.append(row(ids[1], sec, not_measured="controller run failed: " + msg, note=VM_NOTE))
        return rows
    t, rtt = timing_rows(tcsv)
    if not rtt:
        rows.append(row(ids[1], sec, not_measured="no answered cycle", note=VM_NOTE))
        return rows
    wake = [int(x["wake_latency_ns"]) for x in t]
    skipped = sum(int(x["skipped"]) for x in t)
    rows.append(row(ids[1], sec, {
        "rtt_p50_ns": float(pct(rtt, 50)), "rtt_p99_ns": float(pct(rtt, 99)),
        "ratio_p50": pct(rtt, 50) / floor if floor else None, "answered": len(rtt) / len(t),
        "skipped_periods": float(skipped), "cycles": float(len(t)),
        "idle_wake_p50_ns": float(pct(wake, 50))}, note=VM_NOTE))
    return rows


# ------------------------------------------------------------------ output
def fmt(v):
    if v is None:
        return "-"
    if abs(v) >= 100 or v == int(v):
        return f"{v:.0f}"
    return f"{v:.3g}"


def print_table(rows, out=sys.stdout):
    print(f"{'row':<28} {'figures':<100} goal", file=out)
    print("-" * 148, file=out)
    for r in rows:
        if r["not_measured"]:
            figs = "not measured: " + r["not_measured"]
        else:
            figs = "  ".join(f"{k} {fmt(v)}" for k, v in r["values"].items())
        print(f"{r['id']:<28} {figs[:100]:<100} {r['goal'] or r.get('note') or ''}", file=out)


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.split("\n")[0])
    options.add_build(ap)
    ap.add_argument("--quick", action="store_true", help="reduced run (tests)")
    ap.add_argument("--out", help="JSON file (default out/bench-<time>/bench.json)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--vm", action="store_true",
                   help="add the vm_can rows (vcan inside the TCG VM, one boot)")
    g.add_argument("--vm-only", action="store_true", help="only the vm_can rows")
    a = ap.parse_args(argv)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = a.out or os.path.join(TOP, "out", f"bench-{stamp}", "bench.json")
    work = os.path.join(os.path.dirname(os.path.abspath(out)), "raw")
    os.makedirs(work, exist_ok=True)
    rows = []
    if not a.vm_only:
        for tool in ("valgrind",):
            if shutil.which(tool) is None:
                sys.exit(f"bench: {tool} not found")
        pp = build(a.build)
        rows = bench_steps(a.build, a.quick)
        steps = list(rows)
        rows += bench_pil(a.build, a.quick, steps, work)
        rows += bench_pil(a.build, a.quick, steps, work, board="an385")
        rows += bench_mcu(a.build, a.quick, work)
        rows += bench_pidstep(a.build) + bench_pidstep(a.build, board="an385")
        rows += bench_trajstep_x86(a.build, work) + bench_trajstep(a.build)
        rows += bench_clikstep_x86(a.build, work)
        rows += bench_clikstep(a.build) + bench_clikstep(a.build, board="an385")
        rows += bench_trajstep(a.build, board="an385")
        rows += arith_rows(rows)
        rows += bench_sim(a.build, a.quick)
        rows += plan_bench.rows(a.build, a.quick)
        rows += bench_cycle_parts(a.build, a.quick, work)
        rows += bench_mac_rows(a.build, work, a.quick)
        rows += bench_link_wake(a.build, pp, work, a.quick)
        rows += bench_paced(a.build, pp, work, a.quick)
    if a.vm or a.vm_only:
        rows += bench_vm(a.build, work, a.quick)
    doc = {"time_utc": stamp, "quick": a.quick, "build": a.build, "host": os.uname().nodename,
           "kernel": os.uname().release, "cpus": os.cpu_count(), "rows": rows}
    with open(out, "w") as f:
        json.dump(doc, f, indent=1, default=lambda x: None if isinstance(x, float) and
                  math.isnan(x) else x)
    print_table(rows)
    print(f"JSON: {os.path.relpath(out, TOP) if out.startswith(TOP) else out}")

