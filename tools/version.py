"""`--version` of the Python tools: "PROG (robot-bench) VERSION", VERSION = `git describe --always
--dirty` of the checkout the tool runs from, or "unknown" outside a git checkout."""
import os
import subprocess

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def version(prog):
    try:
        r = subprocess.run(["git", "-C", TOP, "describe", "--always", "--dirty"],
                           capture_output=True, text=True, timeout=5)
        v = r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else "unknown"
    except (OSError, subprocess.SubprocessError):
        v = "unknown"
    return f"{prog} (robot-bench) {v}"


def add_version(ap, prog):
    """Adds --version to an argparse parser."""
    ap.add_argument("--version", action="version", version=version(prog))
