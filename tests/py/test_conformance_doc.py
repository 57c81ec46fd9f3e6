"""The conformance table's measured figures come from the tests (robot-bench conformance-doc).

Bound: exact string equality of every marked figure with the `measured:` line the conformance
binaries print (they print at the table's precision), and every printed figure marked in the
table: a figure that moved, or a new one nobody placed, fails.
"""
import subprocess
import sys

from conftest import BUILD, TOP


def test_table_matches_the_tests():
    r = subprocess.run([sys.executable, "-m", "robot_bench", "conformance-doc",
                        "--build", BUILD], cwd=TOP, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr


def test_a_stale_figure_fails(tmp_path):
    # The checker itself: a doc whose one figure differs from the tests' output must fail, and
    # the same doc with the right figure must pass (the check can fail).
    log = tmp_path / "out.log"
    log.write_text("measured: 8.5.x = 1.25\n")
    doc = tmp_path / "doc.md"
    tool = ["-m", "robot_bench", "conformance-doc"]
    doc.write_text("| 8.5 | <!--m:8.5.x-->1.24<!--/m--> |\n")
    r = subprocess.run([sys.executable, *tool, "--log", str(log), "--doc", str(doc)],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "the table says 1.24, the test measures 1.25" in r.stdout
    doc.write_text("| 8.5 | <!--m:8.5.x-->1.25<!--/m--> |\n")
    r = subprocess.run([sys.executable, *tool, "--log", str(log), "--doc", str(doc)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    # a measured figure that no row shows fails too
    log.write_text("measured: 8.5.x = 1.25\nmeasured: 8.5.y = 2\n")
    r = subprocess.run([sys.executable, *tool, "--log", str(log), "--doc", str(doc)],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "8.5.y: measured (2), not in the table" in r.stdout
