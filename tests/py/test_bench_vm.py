"""`make bench VM=only` (robot-bench bench --vm-only): the vcan-inside-the-VM rows, end to end in
quick mode (one VM boot: 300 ping-pong exchanges, then 1 s of controller + host_sim serve).

The figures are emulated-CPU numbers and are not judged; what is checked can still fail:
  - both rows, vm_can/floor and vm_can/full_stack, are in the JSON and the printed table, each
    marked "TCG VM: functional, not a real-time figure" (in the JSON and on its table line);
  - both are measured (no qemu-system-x86_64: a not_measured reason instead, and under CI=true
    that fails), with finite positive rtt p50 <= p99 (a nearest-rank p50 cannot exceed the p99
    of the same sample);
  - the floor ran exactly the 300 exchanges of quick mode (link_pingpong fails unless all 300
    are answered, and the row records that count);
  - ratio_p50 is the full stack's p50 over the floor's (same two numbers of the JSON, relative
    1e-12: the same division);
  - the full stack ran: at least one cycle executed, and executed cycles plus the periods they
    skipped stay within the 1000 periods of the 1 s schedule (the controller's loop ends at its
    --duration and skips the periods a late wake-up passed: how many execute depends on the
    host's load, measured 2000-4700 of 5000 in a 5 s TCG run, so no lower bound is set on them),
    and the answered fraction is in (0.5, 1] (on 2 vCPUs measured 0.996-1; below one half would
    mean the simulator lost most commands, as it does on one vCPU).
Runtime ~20 s (VM boot 6-12 s).
"""
import json
import math
import os
import shutil
import subprocess
import sys

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
NOTE = "TCG VM: functional, not a real-time figure"


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_vm") / "bench.json"
    r = subprocess.run([sys.executable, "-m", "robot_bench", "bench", "--build", BUILD,
                        "--quick", "--vm-only", "--out", str(out)], cwd=TOP, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:] + r.stdout[-2000:]
    with open(out) as f:
        return json.load(f), r.stdout


def rows_by_id(doc):
    return {r["id"]: r for r in doc["rows"]}


def test_rows_present_and_marked(bench):
    doc, stdout = bench
    rows = rows_by_id(doc)
    assert set(rows) == {"vm_can/floor", "vm_can/full_stack"}  # --vm-only: these two alone
    for rid, r in rows.items():
        assert r["note"] == NOTE and r["goal"] is None, r
        line = next(ln for ln in stdout.splitlines() if ln.startswith(rid + " "))
        assert line.rstrip().endswith(NOTE), line


def test_measured(bench):
    doc, _ = bench
    rows = rows_by_id(doc)
    if shutil.which("qemu-system-x86_64") is None:
        if os.environ.get("CI") == "true":
            pytest.fail("qemu-system-x86_64 missing (CI=true: the test must run)")
        for r in rows.values():
            assert r["not_measured"]  # a reason, not silently empty rows
        pytest.skip("qemu-system-x86_64 not installed")
    for rid, r in rows.items():
        assert r["not_measured"] is None, (rid, r["not_measured"])
        v = r["values"]
        for k in ("rtt_p50_ns", "rtt_p99_ns"):
            assert math.isfinite(v[k]) and v[k] > 0, (rid, k, v[k])
        assert v["rtt_p50_ns"] <= v["rtt_p99_ns"], (rid, v)
    fl, fs = rows["vm_can/floor"]["values"], rows["vm_can/full_stack"]["values"]
    assert fl["exchanges"] == 300
    assert abs(fs["ratio_p50"] - fs["rtt_p50_ns"] / fl["rtt_p50_ns"]) <= 1e-12 * fs["ratio_p50"]
    assert fs["cycles"] >= 1, fs
    assert fs["cycles"] + fs["skipped_periods"] <= 1000, fs
    assert 0.5 < fs["answered"] <= 1.0, fs
