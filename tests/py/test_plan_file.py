"""The plan file (tools/robot_bench/planning/planfile.py, docs/planning.md): the bounded lists.

Bounds and why:
  - exactly MAX_WAYPOINTS = 64 waypoints and MAX_PRIMITIVES = 128 primitives are written, one
    more is refused with one line and no file (the controller's static arrays hold that many;
    docs/planning.md states the sizes), and so is an empty plan;
  - every number reads back through the C scenario readers' grammar (host_sim values) as the
    double written (%.17g round-trips exactly), a primitive plan here, a waypoint plan in
    test_plan_prm.py;
  - docs/planning.md states the same two maxima as the code (a reader of the doc and the
    planners agree).
"""
import math
import os
import re
import subprocess

import pytest

from robot_bench.errors import ToolError
from robot_bench.planning import planfile

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")


def wps(n):
    return [{"t_s": float(i), "q1_rad": 0.1 * i, "q2_rad": -math.pi / 3 * i} for i in range(n)]


def prims(n):
    return [{"v_m_s": 1.0 / 3, "w_rad_s": -math.e * i, "duration_s": 0.1} for i in range(n)]


@pytest.mark.parametrize("kind, make, limit", [("waypoints", wps, 64), ("primitives", prims, 128)])
def test_limits(tmp_path, kind, make, limit):
    head = {"planner": "test", "kind": kind}
    if kind == "waypoints":
        head["coords"] = "q1_rad q2_rad"
    assert limit == (planfile.MAX_WAYPOINTS if kind == "waypoints" else planfile.MAX_PRIMITIVES)
    ok = tmp_path / "ok.plan"
    planfile.write(str(ok), head, {}, make(limit))
    assert len(planfile.read(str(ok))[2]) == limit
    for n, why in ((limit + 1, f"more than the plan file's maximum of {limit}"), (0, "no")):
        out = tmp_path / f"n{n}.plan"
        with pytest.raises(ToolError) as e:
            planfile.write(str(out), head, {}, make(n))
        assert why in e.value.msg and "\n" not in e.value.msg
        assert not out.exists()


def test_numbers_in_the_c_grammar(tmp_path):
    sim = os.path.join(TOP, BUILD, "bin", "host_sim")
    if not os.access(sim, os.X_OK):
        pytest.skip(f"{sim} not built")
    out = tmp_path / "p.plan"
    items = prims(5)
    planfile.write(str(out), {"planner": "test", "kind": "primitives", "length_m": math.pi}, {},
                   items)
    keys = ["plan.length_m", "plan.count"] + [f"primitive.{i}.{k}" for i in range(5)
                                              for k in planfile.PRIMITIVE_KEYS]
    r = subprocess.run([sim, "values", "--scenario", str(out)] + keys, capture_output=True,
                       text=True, check=True)
    want = [math.pi, 5.0] + [p[k] for p in items for k in planfile.PRIMITIVE_KEYS]
    assert [float(x) for x in r.stdout.split()] == want


def test_doc_states_the_maxima():
    doc = open(os.path.join(TOP, "docs", "planning.md")).read()
    assert re.search(rf"at most {planfile.MAX_WAYPOINTS} waypoints", doc)
    assert re.search(rf"at most {planfile.MAX_PRIMITIVES} primitives", doc)
