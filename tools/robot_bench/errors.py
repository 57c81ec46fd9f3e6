"""The one error exit of every subcommand: raise ToolError (or call die); robot_bench.cli prints
`robot-bench SUBCOMMAND: MESSAGE` on stderr, one line, and exits with the error's status (2 by
default: bad input or a missing prerequisite), never a traceback."""
import contextlib
import io
import subprocess
import sys


class ToolError(Exception):
    """A failure the user can act on: message (one line) and exit status."""

    def __init__(self, msg, code=2):
        super().__init__(msg)
        self.msg = str(msg)
        self.code = code


def die(msg, code=2):
    """Stops the subcommand with one line and status CODE (see ToolError)."""
    raise ToolError(msg, code)


def call_captured(main, argv):
    """Runs a subcommand's main(ARGV) in this process, its output captured (what a tool needs from
    another one of ours: a function call, not a second Python process). Returns a
    subprocess.CompletedProcess (returncode, stdout, stderr): a ToolError or an exit becomes its
    status and its line on stderr, never a traceback."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(list(argv)) or 0
        except ToolError as e:
            print(e.msg, file=sys.stderr)
            rc = e.code
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return subprocess.CompletedProcess(list(argv), rc, out.getvalue(), err.getvalue())
