"""What the plan-* subcommands share: the options, the workspace file's [planner] section, the
progress line on stderr, and the output (the plan file, the figure, one summary line)."""
import argparse
import os
import sys
import time

from robot_bench import options
from robot_bench.planning import planfile, plot
from robot_bench.planning.workspace import INT, WORD, Workspace

PROGRESS_S = 1.0  # at most one progress line per second


def parser(name, doc):
    """The parser of plan subcommand NAME; DOC is the module docstring (--help shows it)."""
    ap = options.parser(name, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("workspace", help="the workspace file (e.g. scenarios/planning/p12_7.ini)")
    options.add_build(ap, help="build directory whose bin/host_sim reads the numbers "
                               "(default build)")
    ap.add_argument("--out", metavar="PLAN",
                    help="the plan file (default out/plans/<workspace name>.plan)")
    ap.add_argument("--plot", metavar="PNG", help="the figure (default: the plan file's name "
                                                  "with .png)")
    ap.add_argument("--no-plot", action="store_true", help="no figure")
    ap.add_argument("--seed", type=int, help="the random seed (default: [planner] seed)")
    ap.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    return ap


def open_workspace(a, kind, schema):
    """The workspace file of the arguments, checked against SCHEMA (plus [planner] kind, seed),
    whose [planner] kind must be KIND."""
    full = dict(schema)
    full["planner"] = dict({"kind": WORD, "seed": INT}, **schema.get("planner", {}))
    ws = Workspace(a.workspace, os.path.join(a.build, "bin", "host_sim"), full)
    ws.word("planner", "kind", choices=(kind,))
    return ws


def seed(a, ws):
    return a.seed if a.seed is not None else ws.integer("planner", "seed", 1, lo=0)


class Progress:
    """progress(text_fn): prints `LABEL: TEXT (T s)` on stderr when a second has passed since
    the last line (text_fn is called only then)."""

    def __init__(self, name, quiet):
        self.label, self.quiet = f"{options.COMMAND} {name}", quiet
        self.t0 = self.last = time.monotonic()

    def __call__(self, text_fn):
        now = time.monotonic()
        if not self.quiet and now - self.last >= PROGRESS_S:
            self.last = now
            print(f"{self.label}: {text_fn()} ({now - self.t0:.0f} s)", file=sys.stderr, flush=True)


def outputs(a):
    """(plan path, figure path or None) of the arguments."""
    stem = os.path.splitext(os.path.basename(a.workspace))[0]
    out = a.out or os.path.join(options.TOP, "out", "plans", f"{stem}.plan")
    fig = None if a.no_plot else (a.plot or os.path.splitext(out)[0] + ".png")
    return out, fig


def finish(a, name, header, stats, items, draw, summary):
    """Writes the plan and the figure (DRAW(path) draws it), prints SUMMARY and where they are."""
    out, fig = outputs(a)
    planfile.check_count(header["kind"], len(items))
    if fig:
        plot.save(draw, fig)
    planfile.write(out, header, stats, items,
                   comments=(f"plan written by {options.COMMAND} {name} from {a.workspace}",
                             "format: docs/planning.md"))
    where = out + (f", {fig}" if fig else "")
    print(f"{options.COMMAND} {name}: {summary} -> {where}")
    return 0

