"""A scenario over a grid or a random sample of overrides (gains, payload, friction: robustness
analysis), each point one run of the in-process harness, in parallel; one table and plots.

usage: robot-bench sweep --scenario F (--grid KEY=V1,V2,... ... | --random N --range KEY=LO:HI ...
                      [--seed S]) [--set KEY=VALUE]... [--duration S] [--jobs N]
                      [--dask ADDRESS] [--build DIR] [--out DIR] [--quiet]
(`make sweep SCENARIO=F GRID="KEY=V1,V2 ..."` or `RANDOM=N RANGE="KEY=LO:HI ..." SEED=S`.)

KEY is SECTION.KEY as `--set` takes it (controller.joint1.kp, arm2.m_load_kg,
arm2.f_v1_nm_s_rad, ...). --grid: every combination of the values (the first key varies
slowest); --random N: N points, each key drawn uniformly in [LO, HI] by numpy's PCG64 seeded
with S (default 1), printed with %.6g (the value passed is the value shown). --set adds fixed
overrides to every point.

Each point is `harness --scenario F --set ... --quiet [--duration S]` (tools/harness: plant +
controller in one process, deterministic, so a point gives the same figures wherever it runs),
its summary read for: rms and max |e| per controlled joint (rad), max |u| per joint (the
command's unit), u_sat (saturated periods) and fault_periods, and the status: ok, fault (exit 1:
a latched fault or non-finite output), or rejected (exit 2: the readers or app_init refused the
point's values; the reason is in the table). The first point is checked first: a key neither
reader knows (or a value of it they refuse) stops the sweep with the harness's one line, exit 2.

Local by default: a process pool of --jobs workers (default: the CPU count). --dask ADDRESS
(tcp://HOST:PORT of a running scheduler) submits the same tasks to a Dask cluster instead; the
workers must see the same paths (the harness and the scenario, given absolute) and run the same
build. The table is in point order either way, so both give identical files.

Writes into --out (default out/sweep-<scenario>-<UTC time>/): sweep.csv, sweep.md (the same
table in markdown, with the command line) and sweep_<KEY>.png per swept key (each figure against
the key's value). Progress on stderr (about every 5 % of the points, and the last). Exit status:
0 done (faulted or rejected points are rows of the table, not errors), 2 bad usage or a key
the readers do not know.
"""
import concurrent.futures
import csv
import itertools
import os
import re
import subprocess
import sys
import time

from robot_bench import options
from robot_bench.errors import die
import numpy as np
from distributed import Client, as_completed
import matplotlib
matplotlib.use("Agg")  # no display: files only
import matplotlib.pyplot as plt  # noqa: E402 (after the backend)

NAME = "sweep"  # the subcommand (robot_bench/cli.py)
LABEL = "sweep"  # its error lines\' prefix
TOP = options.TOP

JOINT_RE = re.compile(r"^joint (\d): rms e (\S+) rad, max \|e\| (\S+) rad, max \|u\| (\S+)$")
APP_RE = re.compile(r"\bu_sat (\d+),.*\bfault_periods (\d+),")
N_JOINTS = 2


# ---------------------------------------------------------------- points
def parse_key_spec(spec, sep, what):
    """'KEY=REST' -> (KEY, REST split at sep); one line and exit 2 when malformed."""
    key, eq, rest = spec.partition("=")
    key = key.strip()
    if not eq or "." not in key or not rest.strip():
        die(f"{what} {spec}: expected SECTION.KEY={'V1,V2,...' if sep == ',' else 'LO:HI'}")
    return key, [v.strip() for v in rest.split(sep)]


def grid_points(specs):
    """--grid specs -> (keys, [values per point]): every combination, first key slowest."""
    keys, axes = [], []
    for spec in specs:
        key, vals = parse_key_spec(spec, ",", "--grid")
        if any(not v for v in vals):
            die(f"--grid {spec}: an empty value")
        keys.append(key)
        axes.append(vals)
    return keys, [list(p) for p in itertools.product(*axes)]


def random_points(n, specs, seed):
    """--random N --range specs -> (keys, points): uniform in [LO, HI], shown as %.6g."""
    keys, bounds = [], []
    for spec in specs:
        key, lohi = parse_key_spec(spec, ":", "--range")
        try:
            lo, hi = (float(x) for x in lohi)
        except ValueError:
            die(f"--range {spec}: expected SECTION.KEY=LO:HI with two numbers")
        if not lo <= hi:
            die(f"--range {spec}: LO must not be above HI")
        keys.append(key)
        bounds.append((lo, hi))
    rng = np.random.Generator(np.random.PCG64(seed))
    return keys, [[f"{rng.uniform(lo, hi):.6g}" for lo, hi in bounds] for _ in range(n)]


# ---------------------------------------------------------------- one run
def figure_names():
    names = []
    for j in range(1, N_JOINTS + 1):
        names += [f"rms_e{j}_rad", f"max_e{j}_rad", f"max_u{j}"]
    return names + ["u_sat", "fault_periods"]


def parse_summary(text):
    """The harness summary (tools/harness/harness.c harness_print_summary) -> {figure: str};
    '' for a joint the controller does not drive."""
    fig = {k: "" for k in figure_names()}
    for ln in text.splitlines():
        m = JOINT_RE.match(ln.strip())
        if m:
            j = m.group(1)
            fig[f"rms_e{j}_rad"], fig[f"max_e{j}_rad"], fig[f"max_u{j}"] = m.group(2, 3, 4)
        m = APP_RE.search(ln)
        if ln.startswith("app:") and m:
            fig["u_sat"], fig["fault_periods"] = m.group(1, 2)
    return fig


def run_point(harness, scenario, sets, duration):
    """One point: the harness with the overrides sets (["KEY=VALUE", ...]). Returns
    {"status": ok|fault|rejected, "message": str, figure: str, ...}. Picklable (a process pool's
    or a Dask worker's task)."""
    cmd = [harness, "--scenario", scenario]
    for s in sets:
        cmd += ["--set", s]
    if duration:
        cmd += ["--duration", duration]
    r = subprocess.run(cmd, capture_output=True, text=True)
    row = parse_summary(r.stdout)
    status = {0: "ok", 1: "fault"}.get(r.returncode, "rejected")
    msg = "" if r.returncode in (0, 1) else (r.stderr.strip().splitlines() or ["?"])[0]
    row.update(status=status, message=msg)
    return row


# ---------------------------------------------------------------- running them
class Progress:
    """'sweep: K/N points, T s, about R s left' on stderr about every 5 % and at the end."""

    def __init__(self, n, quiet):
        self.n, self.quiet, self.done, self.t0 = n, quiet, 0, time.monotonic()
        self.step = max(1, n // 20)

    def tick(self):
        self.done += 1
        if self.quiet or (self.done % self.step and self.done != self.n):
            return
        t = time.monotonic() - self.t0
        left = t / self.done * (self.n - self.done)
        print(f"sweep: {self.done}/{self.n} points, {t:.1f} s, about {left:.0f} s left",
              file=sys.stderr, flush=True)


def run_local(tasks, jobs, progress):
    rows = [None] * len(tasks)
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as ex:
        fut = {ex.submit(run_point, *t): i for i, t in enumerate(tasks)}
        for f in concurrent.futures.as_completed(fut):
            rows[fut[f]] = f.result()
            progress.tick()
    return rows


def run_dask(tasks, address, progress):
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as e:
        die(f"--dask {address}: cannot reach the scheduler ({e})")
    try:
        futs = [client.submit(run_point, *t, pure=False) for t in tasks]
        index = {f.key: i for i, f in enumerate(futs)}
        rows = [None] * len(tasks)
        for f in as_completed(futs):
            rows[index[f.key]] = f.result()
            progress.tick()
    finally:
        client.close()
    return rows


# ---------------------------------------------------------------- output
def columns(keys):
    return keys + ["status"] + figure_names() + ["message"]


def write_csv(path, keys, points, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns(keys))
        for p, r in zip(points, rows):
            w.writerow(p + [r[c] for c in columns(keys)[len(keys):]])


def write_md(path, keys, points, rows, cmdline):
    cols = columns(keys)
    used = [c for c in cols if any((p + [r[k] for k in cols[len(keys):]])[cols.index(c)]
                                   for p, r in zip(points, rows))]
    L = ["# Sweep", "", f"`{cmdline}`", "",
         f"{len(points)} points; {sum(r['status'] == 'ok' for r in rows)} ok, "
         f"{sum(r['status'] == 'fault' for r in rows)} fault, "
         f"{sum(r['status'] == 'rejected' for r in rows)} rejected. e: tracking error "
         "q_d - q_true (rad), u: the command (tools/harness/harness.h).", "",
         "| " + " | ".join(used) + " |", "|" + "---|" * len(used)]
    for p, r in zip(points, rows):
        vals = dict(zip(keys, p)) | r
        L.append("| " + " | ".join(str(vals[c]).replace("|", "\\|") for c in used) + " |")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def plot(out, keys, points, rows):
    """sweep_<KEY>.png: each figure that has values against KEY (numbers only); ok points as
    dots, fault points as crosses."""
    figs = [f for f in figure_names() if any(r[f] for r in rows)]
    written = []
    for i, key in enumerate(keys):
        try:
            xs = [float(p[i]) for p in points]
        except ValueError:
            continue  # a word-valued key (a controller kind): the table has it
        fig, axes = plt.subplots(len(figs), 1, figsize=(7, 1.8 * len(figs)), sharex=True,
                                 squeeze=False)
        for ax, name in zip(axes[:, 0], figs):
            for status, marker in (("ok", "o"), ("fault", "x")):
                pts = [(x, float(r[name])) for x, r in zip(xs, rows)
                       if r["status"] == status and r[name]]
                if pts:
                    ax.plot(*zip(*pts), marker, ms=4, label=status)
            ax.set_ylabel(name, fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[0, 0].set_title(f"figures against {key}"
                             f"{' (other keys vary too)' if len(keys) > 1 else ''}")
        axes[0, 0].legend(fontsize=7)
        axes[-1, 0].set_xlabel(key)
        fig.tight_layout()
        name = f"sweep_{key}.png"
        fig.savefig(os.path.join(out, name), dpi=100)
        plt.close(fig)
        written.append(name)
    return written


# ---------------------------------------------------------------- main
def parse_args(argv):
    ap = options.parser(
        NAME, description="a scenario over a grid or random sample of --set overrides, through the "
                    "in-process harness: one table (CSV, markdown) and plots")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...")
    ap.add_argument("--random", type=int, default=0, metavar="N")
    ap.add_argument("--range", action="append", default=[], metavar="KEY=LO:HI")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a fixed override of every point")
    ap.add_argument("--duration", default="", help="run length, s (default: the scenario's)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--dask", default="", metavar="ADDRESS",
                    help="a Dask scheduler (tcp://HOST:PORT) instead of the local pool")
    options.add_build(ap)
    ap.add_argument("--out", default="")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    a = ap.parse_args(argv)
    if bool(a.grid) == bool(a.random or a.range):
        die("give either --grid KEY=V1,V2,... or --random N with --range KEY=LO:HI")
    if a.range and a.random < 1:
        die("--range needs --random N (N >= 1 points)")
    if a.random and not a.range:
        die("--random N needs at least one --range KEY=LO:HI")
    if a.jobs < 1:
        die("--jobs: expected at least 1")
    return a


def main(argv=None):
    a = parse_args(argv)
    harness = os.path.abspath(os.path.join(a.build, "bin", "harness"))
    scenario = os.path.abspath(a.scenario)
    if not os.access(harness, os.X_OK):
        die(f"{harness} is missing (build it: make {a.build}/bin/harness)")
    if not os.path.isfile(scenario):
        die(f"{a.scenario}: no such scenario file")
    keys, points = grid_points(a.grid) if a.grid else random_points(a.random, a.range, a.seed)
    tasks = [(harness, scenario, a.set + [f"{k}={v}" for k, v in zip(keys, p)], a.duration)
             for p in points]
    # the keys and the fixed overrides, checked once: a typo is one line, not N rejected rows
    chk = run_point(harness, scenario, tasks[0][2], "0.001")
    if chk["message"].startswith("harness: --set"):
        die(chk["message"])
    name = os.path.splitext(os.path.basename(scenario))[0]
    out = a.out or os.path.join(TOP, "out", f"sweep-{name}-"
                                f"{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}")
    os.makedirs(out, exist_ok=True)
    where = f"Dask cluster {a.dask}" if a.dask else f"{a.jobs} local processes"
    if not a.quiet:
        print(f"sweep: {a.scenario}, {len(points)} points of {', '.join(keys)} on {where} -> "
              f"{out}", file=sys.stderr)
    progress = Progress(len(points), a.quiet)
    rows = run_dask(tasks, a.dask, progress) if a.dask else run_local(tasks, a.jobs, progress)
    cmdline = "robot-bench sweep " + " ".join(argv if argv is not None else sys.argv[1:])
    write_csv(os.path.join(out, "sweep.csv"), keys, points, rows)
    write_md(os.path.join(out, "sweep.md"), keys, points, rows, cmdline)
    pngs = plot(out, keys, points, rows)
    print(f"sweep: {out}/sweep.csv, sweep.md{''.join(', ' + p for p in pngs)}")
    return 0

