"""Shared pytest fixtures of tests/py.

main_job: a function that runs the main job (tools/run.py, as `make run` does) once, with the
binaries of $BUILD_DIR (default build) made first, and returns the run folder. As root, run.py
re-executes itself inside a private network namespace for LCM udpm; not root and no multicast
route: it says so and exits 2, and the test is skipped (CI=true: failed, the test must run).
"""
import os
import shutil
import subprocess
import sys

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
# tools/ as the scripts see it when run (their own folder first on the path), for every test
# that imports a tool: one place, whichever test file runs alone
if os.path.join(TOP, "tools") not in sys.path:
    sys.path.insert(0, os.path.join(TOP, "tools"))


def skip_or_fail(msg):
    if os.environ.get("CI") == "true":
        pytest.fail(f"{msg} (CI=true: the test must run)")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def main_job(tmp_path_factory):
    """run(duration_s, *extra_args) -> the run folder of `tools/run.py --scenario
    scenarios/p8_11_gains_b.ini --duration D --baseline 0 EXTRA...` (asserts exit 0)."""
    def run(duration_s, *extra):
        pytest.importorskip("lcm")
        if shutil.which("unshare") is None and os.geteuid() == 0:
            skip_or_fail("unshare not available")
        bins = [f"{BUILD}/bin/{b}" for b in ("controller", "host_sim", "harness")]
        san = ["SAN=1"] if "san" in os.path.basename(BUILD.rstrip("/")) else []  # as lcm_lib.sh
        r = subprocess.run(["make", "--no-print-directory", f"BUILD={BUILD}"] + san + bins,
                           cwd=TOP, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        out = str(tmp_path_factory.mktemp("run") / "r")
        r = subprocess.run([sys.executable, os.path.join(TOP, "tools/run.py"), "--build", BUILD,
                            "--scenario", "scenarios/p8_11_gains_b.ini", "--duration",
                            str(duration_s), "--baseline", "0", "--out", out] + list(extra),
                           cwd=TOP, capture_output=True, text=True, timeout=120)
        if r.returncode == 2 and "multicast route" in r.stderr:
            skip_or_fail("no multicast route and not root: " + r.stderr.strip())
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return out
    return run
