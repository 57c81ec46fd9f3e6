"""Guard against cost regressions (`make bench-check`; `make bench-baseline` writes the file).

    robot-bench bench-check [--build DIR] [--baseline FILE] [--limit F] [--pil] [--write]

Measures only the exact instruction-count rows of robot-bench bench, with its quick sizes (no timing
row: these counts repeat to the instruction, or within 0.2 % for the cycle rows, on one machine):
  step/<kind>/<arith>  instr            callgrind instructions per app_step (bench_steps)
  sim/<scenario>       instr_per_period callgrind instructions per simulated 1 ms period
  cycle/<part>         instr            callgrind instructions per lockstep controller cycle
  pidstep/<target>/<variant>  instr     Thumb-2 instructions of one PID step (tools/pil/bench_pid.c,
                                        QEMU -icount, M4F and M3; a few seconds)
  trajstep/<target>/<gen>  instr, instr_worst  one sample of each trajectory generator: x86
                                        callgrind (tools/benchmarks/bench_traj.c), M4F and M3
                                        QEMU -icount (tools/pil/bench_traj.c); a few seconds
  clikstep/<target>/<case>  instr       one CLIK step of Problems 3.21 / 3.22: x86 callgrind
                                        (tools/benchmarks/bench_clik.c), M4F and M3 QEMU -icount
                                        (tools/pil/bench_clik.c); a few seconds
  link/mac/<kind>      instr, instr_link  the LCM SipHash-2-4 tag check alone, and the whole
                                        authenticated send + receive, per message (callgrind,
                                        tools/benchmarks/bench_mac.c; a few seconds); can_cmd,
                                        can_state: the same for the CAN tag of two joints (the
                                        tag check, the codec's send + receive of CMD_A2/STATE_A2)
  pil/<kind>/<arith>   instr            Thumb-2 instructions per cycle_step (QEMU -icount), with
                                        --pil only (make bench-check PIL=1): 2-3 min
  mcu/<profile>/<part> instr            the image's whole period by part (robot_bench.pil_meter),
                                        with --pil only: the parts that repeat within about 1 %
                                        (instr_mean parts and the sum are printed, not judged)
and compares them with the committed baseline (default tools/bench-baseline.json).
Fails (exit 1) when a figure grew by more than --limit (default 0.10 = 10 %) over its baseline,
or when a baseline row is no longer measured at all (the row's code is gone: write a new
baseline). A row that shrank by more than the limit, or that is new, is reported, not failed:
`make bench-baseline` records it, and the file's diff shows the change in review.
A row that cannot be measured here (no unshare, no qemu) is skipped with its reason (a failure
with CI=true). The counts depend on the compiler, glibc (its ifunc choice follows the CPU) and
valgrind: the baseline records them, and a different set is reported on the first line.
--write measures and writes the baseline instead of comparing (exit 0).
Output: one line per row (baseline, now, change, verdict), then one summary line.
"""
import json
import os
import platform
import subprocess
import sys
import tempfile

from robot_bench import bench
from robot_bench import options

NAME = "bench-check"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

ICOUNT_KEYS = ("instr", "instr_per_period", "instr_worst", "instr_link")
DEFAULT_BASELINE = os.path.join(TOP, "tools", "bench-baseline.json")


def first_line(cmd):
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return ((r.stdout or r.stderr).strip().splitlines() or [None])[0]


def environment():
    cpu = None
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")),
                       None)
    except OSError:
        pass
    return {"machine": platform.machine(), "cpu": cpu, "compiler": first_line(["gcc", "--version"]),
            "libc": first_line(["ldd", "--version"]), "valgrind": first_line(["valgrind", "--version"])}


def measure(b, pil):
    """{row id: {key: count}} and {row id: reason} of the rows that could not be measured."""
    r = bench.run(["make", "--no-print-directory", "-j2", f"BUILD={b}", f"{b}/bin/bench_step",
                   f"{b}/bin/bench_traj", f"{b}/bin/bench_clik", f"{b}/bin/host_sim", f"{b}/bin/controller"], timeout=900)
    if r.returncode != 0:
        sys.exit("bench-check: build failed: " + (r.stdout + r.stderr).strip().splitlines()[-1])
    with tempfile.TemporaryDirectory(prefix="bench-check-") as work:
        rows = bench.bench_steps(b, True, timing=False)
        if pil:
            rows += bench.bench_pil(b, True, rows, work)
            rows += bench.bench_mcu(b, True, work)
        rows += bench.bench_pidstep(b) + bench.bench_pidstep(b, board="an385")
        rows += bench.bench_trajstep_x86(b, work) + bench.bench_trajstep(b)
        rows += bench.bench_trajstep(b, board="an385")
        rows += bench.bench_clikstep_x86(b, work)
        rows += bench.bench_clikstep(b) + bench.bench_clikstep(b, board="an385")
        rows += bench.bench_sim(b, True)
        rows += bench.bench_cycle_parts(b, True, work)
        rows += bench.bench_mac_rows(b, work, True)
    got, missing = {}, {}
    for r_ in rows:
        if r_["not_measured"]:
            missing[r_["id"]] = r_["not_measured"]
            continue
        v = {k: round(float(r_["values"][k]), 1) for k in ICOUNT_KEYS
             if r_["values"].get(k) is not None}
        if v:
            got[r_["id"]] = v
    return got, missing


def compare(base, got, missing, limit):
    """Prints one line per figure; returns the list of failures (one line each)."""
    fails, notes = [], 0
    ids = sorted(set(base) | set(got) | set(missing))
    print(f"{'row':<30} {'key':<17} {'baseline':>10} {'now':>10} {'change':>8}  verdict")
    for rid in ids:
        if rid in missing and rid in base:
            verdict = "SKIP: " + missing[rid][:80]
            if os.environ.get("CI") == "true":
                fails.append(f"{rid}: not measured ({missing[rid][:80]})")
                verdict = "FAIL (CI=true): not measured"
            print(f"{rid:<30} {'-':<17} {'-':>10} {'-':>10} {'-':>8}  {verdict}")
            continue
        for key in sorted(set(base.get(rid, {})) | set(got.get(rid, {}))):
            old, new = base.get(rid, {}).get(key), got.get(rid, {}).get(key)
            if old is None:
                verdict, ch = ("new row: not in the baseline" if new is not None else ""), "-"
                notes += 1
            elif new is None:
                verdict, ch = "FAIL: in the baseline, no longer measured", "-"
                fails.append(f"{rid} {key}: no longer measured")
            else:
                rel = (new - old) / old if old else 0.0
                ch = f"{100 * rel:+.1f}%"
                if rel > limit:
                    verdict = f"FAIL: grew more than {100 * limit:g} %"
                    fails.append(f"{rid} {key} {old:g} -> {new:g} ({ch})")
                elif rel < -limit:
                    verdict = "shrank: record it (make bench-baseline)"
                    notes += 1
                else:
                    verdict = "ok"
            fmt = (lambda x: "-" if x is None else f"{x:.1f}")
            print(f"{rid:<30} {key:<17} {fmt(old):>10} {fmt(new):>10} {ch:>8}  {verdict}")
    return fails, notes


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.split("\n")[0])
    options.add_build(ap)
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, help="baseline JSON file")
    ap.add_argument("--limit", type=float, default=0.10, help="allowed growth (default 0.10)")
    ap.add_argument("--pil", action="store_true", help="also the Cortex-M4F rows (QEMU)")
    ap.add_argument("--write", action="store_true", help="measure and write the baseline")
    a = ap.parse_args(argv)
    env = environment()
    if a.write:
        got, missing = measure(a.build, a.pil)
        doc = {"about": "robot-bench bench-check: exact instruction counts of robot-bench bench's "
                        "quick sizes; `make bench-baseline` rewrites this file",
               "environment": env, "rows": got}
        with open(a.baseline, "w") as f:
            json.dump(doc, f, indent=1, sort_keys=True)
            f.write("\n")
        for rid, why in sorted(missing.items()):
            print(f"bench-baseline: {rid} not measured here ({why[:100]}): not in the baseline")
        print(f"bench-baseline: {len(got)} rows -> {os.path.relpath(a.baseline, TOP)}")
        return 0
    try:
        with open(a.baseline) as f:
            doc = json.load(f)
        base = doc["rows"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"bench-check: cannot read the baseline {a.baseline}: {e} (make bench-baseline)")
    benv = doc.get("environment", {})
    diff = [k for k in env if benv.get(k) != env[k]]
    if diff:
        print("bench-check: note: baseline measured with a different " +
              ", ".join(f"{k} ({benv.get(k)!s} here {env[k]!s})" for k in diff))
    if not a.pil:
        base = {k: v for k, v in base.items() if not k.startswith(("pil/", "mcu/"))}
    got, missing = measure(a.build, a.pil)
    fails, notes = compare(base, got, missing, a.limit)
    n = sum(len(v) for v in got.values())
    if fails:
        print(f"bench-check: FAIL: {len(fails)} of {n} figures regressed or vanished: " +
              "; ".join(fails))
        return 1
    print(f"bench-check: ok: {n} figures within +{100 * a.limit:g} % of the baseline"
          + (f" ({notes} new or shrunk: make bench-baseline records them)" if notes else ""))
    return 0

