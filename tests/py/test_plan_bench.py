"""robot-bench plan-bench (make bench's plan/ rows): our PRM and RRT against OMPL 2.0.1's on the
same two workspaces, one run each (the figures are not judged: a shared 2-core machine is noisy,
and the goals are printed, never asserted). Checked: both rows measured, every figure finite and
positive, each ratio the quotient of its two columns (1e-12 relative), both sides found a path in
the one run, and the printed table has both rows. Skipped without the ompl package (CI=true:
failed, tools/requirements.txt installs it)."""
import math

from conftest import BUILD, skip_or_fail

try:
    import ompl  # noqa: F401
except ImportError:
    ompl = None

from robot_bench import plan_bench
from robot_bench.errors import call_captured


def test_rows(plan_cli):
    if ompl is None:
        skip_or_fail("the ompl package is not installed")
    rows = plan_bench.rows(BUILD, seeds=1, budget_s=20.0)
    assert [r["id"] for r in rows] == ["plan/12.7_2R/prm", "plan/12.8_unicycle/rrt"]
    for r in rows:
        assert r["not_measured"] is None, r
        v = r["values"]
        for k in ("ours_s", "ompl_s", "ours_len", "ompl_len"):
            assert math.isfinite(v[k]) and v[k] > 0, (r["id"], k, v[k])
        assert abs(v["time_ratio"] - v["ours_s"] / v["ompl_s"]) <= 1e-12 * v["time_ratio"]
        assert abs(v["len_ratio"] - v["ours_len"] / v["ompl_len"]) <= \
            1e-12 * v["len_ratio"]
        assert v["ours_ok"] == v["ompl_ok"] == v["runs"] == 1
    text = plan_bench.table(rows)
    assert "plan/12.7_2R/prm" in text and "plan/12.8_unicycle/rrt" in text


def test_help():
    r = call_captured(plan_bench.main, ["--help"])
    assert r.returncode == 0 and "OMPL" in r.stdout
