"""What every subcommand shares: the repository root, the argument parser (an error is one line
and status 2), --build and --version."""
import argparse
import importlib.util
import os
import sys

from robot_bench.errors import ToolError
from robot_bench.version import add_version

# the repository root: tools/robot_bench/options.py -> ../..
TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMMAND = "robot-bench"


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error: `robot-bench SUB: error: ...` and status 2."""

    def error(self, message):
        print(f"{self.prog}: error: {message} (--help: the options)", file=sys.stderr)
        sys.exit(2)


def parser(name, description=None, **kw):
    """The parser of subcommand NAME (prog `robot-bench NAME`), with --version."""
    ap = Parser(prog=f"{COMMAND} {name}", description=description, **kw)
    add_version(ap, f"{COMMAND} {name}")
    return ap


def add_build(ap, default="build", help="build directory (default build)", **kw):
    """--build DIR: the build tree whose bin/, gen/ and tests/ a subcommand uses."""
    ap.add_argument("--build", default=default, help=help, **kw)


def lcm_types(gen_py):
    """The LCM types lcm-gen wrote into GEN_PY/robot/ (a build product, not part of this package),
    as the module `robot`, loaded from that folder without touching sys.path."""
    init = os.path.join(gen_py, "robot", "__init__.py")
    if "robot" in sys.modules and getattr(sys.modules["robot"], "__file__", None) == init:
        return sys.modules["robot"]
    spec = importlib.util.spec_from_file_location("robot", init,
                                                  submodule_search_locations=[os.path.dirname(init)])
    if spec is None or not os.path.isfile(init):
        raise ToolError(f"{init}: no LCM types (make {os.path.dirname(os.path.dirname(gen_py)) or 'build'}/gen/py first)")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["robot"] = mod
    spec.loader.exec_module(mod)
    return mod
