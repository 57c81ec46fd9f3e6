"""`--version` of the Python tools: "PROG (robot-bench) VERSION", VERSION = `git describe --always
--dirty` of the checkout the tool runs from, else the first line of the VERSION file of a release
tarball, else "unknown" (the C programs' rule too: msgs/host/version.h)."""
import os
import subprocess

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tools/robot_bench/ -> the repository


def version(prog):
    try:
        r = subprocess.run(["git", "-C", TOP, "describe", "--always", "--dirty"],
                           capture_output=True, text=True, timeout=5)
        v = r.stdout.strip() if r.returncode == 0 and r.stdout.strip() else "unknown"
    except (OSError, subprocess.SubprocessError):
        v = "unknown"
    if v == "unknown":
        try:
            with open(os.path.join(TOP, "VERSION")) as f:
                v = f.readline().strip() or "unknown"
        except OSError:
            pass
    return f"{prog} (robot-bench) {v}"


def add_version(ap, prog):
    """Adds --version to an argparse parser."""
    ap.add_argument("--version", action="version", version=version(prog))
