"""The measured figures of docs/conformance.md, checked against (or written from) the tests.

The conformance tests print one line per figure they assert, `measured: KEY = VALUE`, with the
precision the table shows. In docs/conformance.md each such figure sits between two HTML comments,
`<!--m:KEY-->VALUE<!--/m-->` (invisible when the table is rendered). This tool runs the
conformance binaries of a build (from the repository root, as tools/run_tests.sh does) and:
  check (default): every marked figure equals what the tests print now, every key the tests print
                   is marked somewhere in the table; one line per difference, exit 1 if any;
  --write:         rewrites the marked figures from the tests' output (keys missing from the
                   table are listed, exit 1, since where a figure goes needs a person).

  robot-bench conformance-doc [--build DIR] [--write] [--log FILE...]
--log reads saved test output instead of running the binaries.
"""
import argparse
import glob
import os
import re
import subprocess
from robot_bench import options
from robot_bench.errors import die

NAME = "conformance-doc"  # the subcommand (robot_bench/cli.py)
LABEL = "conformance_doc"  # its error lines\' prefix
TOP = options.TOP

DOC = os.path.join(TOP, "docs", "conformance.md")
# the CMocka binaries that print `measured:` lines: every closed-loop conformance test
# (tests/loop/test_conf_*.c) and the unit tests with conformance rows
CONF_SOURCES = "tests/loop/test_conf_*.c"
EXTRA_BINARIES = ["tests/sim/test_motor", "tests/core/test_odom", "tests/core/test_vis"]


def binaries():
    found = sorted(os.path.relpath(p, TOP)[:-2]
                   for p in glob.glob(os.path.join(TOP, CONF_SOURCES)))
    return found + EXTRA_BINARIES
MEASURED = re.compile(r"^measured: (\S+) = (.+?)\s*$", re.M)
MARK = re.compile(r"<!--m:([^>]+?)-->(.*?)<!--/m-->")


def collect(build, logs):
    texts = []
    if logs:
        for p in logs:
            try:
                with open(p, encoding="utf-8", errors="replace") as f:
                    texts.append(f.read())
            except OSError as e:
                die(f"cannot read {p}: {e.strerror}")
    else:
        for b in binaries():
            exe = os.path.join(build, b)
            if not os.access(exe, os.X_OK):
                die(f"{exe} is not built (make all)")
            r = subprocess.run([exe], cwd=TOP, capture_output=True, text=True, timeout=600)
            if r.returncode != 0:
                die(f"{b} failed (exit {r.returncode}): its figures are not evidence")
            texts.append(r.stdout + r.stderr)
    figures = {}
    for t in texts:
        for k, v in MEASURED.findall(t):
            if k in figures and figures[k] != v:
                die(f"{k} printed twice with different values ({figures[k]}, {v})")
            figures[k] = v
    if not figures:
        die("the tests printed no `measured:` line")
    return figures


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.split("\n")[0])
    options.add_build(ap, default=os.environ.get("BUILD_DIR", "build"),
                      help="build directory with the test binaries (default: build)")
    ap.add_argument("--write", action="store_true", help="rewrite the marked figures")
    ap.add_argument("--log", nargs="+", help="read saved test output instead of running")
    ap.add_argument("--doc", default=DOC, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    build = a.build if os.path.isabs(a.build) else os.path.join(TOP, a.build)
    figures = collect(build, a.log)
    try:
        with open(a.doc, encoding="utf-8") as f:
            doc = f.read()
    except OSError as e:
        die(f"cannot read {a.doc}: {e.strerror}")
    marked = MARK.findall(doc)
    keys = {k for k, _ in marked}
    bad = []
    for k, v in marked:
        if k not in figures:
            bad.append(f"{k}: marked in the table, printed by no test")
        elif v != figures[k] and not a.write:
            bad.append(f"{k}: the table says {v}, the test measures {figures[k]}")
    missing = sorted(set(figures) - keys)
    bad += [f"{k}: measured ({figures[k]}), not in the table" for k in missing]
    if a.write:
        new = MARK.sub(lambda m: f"<!--m:{m.group(1)}-->{figures.get(m.group(1), m.group(2))}"
                                 f"<!--/m-->", doc)
        if new != doc:
            with open(a.doc, "w", encoding="utf-8") as f:
                f.write(new)
    for line in bad:
        print(f"conformance_doc: {line}")
    n_ok = len(marked) - sum(1 for b in bad if "the table says" in b)
    print(f"conformance_doc: {n_ok} of {len(marked)} marked figures match the tests, "
          f"{len(missing)} measured figures unmarked")
    return 1 if bad else 0

