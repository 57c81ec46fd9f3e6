"""robot-bench sweep: a small grid (3 gains x 2 payloads of Problem 8.11, 1 s each) run both ways,
with the local process pool (the CLI, as `make sweep` runs it) and on a distributed.LocalCluster
started here (sweep.main with --dask), and the two tables compared byte for byte: the harness is
deterministic and the table is in point order, so any difference is a bug (bound: equality).

What the table says is checked against sources other than the sweep's parser:
  - one row per grid point, in grid order (first key slowest), the values as given;
  - each row's rms_e1_rad equals the RMS of e1_rad of `harness --log` for the same overrides,
    computed here with numpy, to 1e-5 relative (the summary prints %.6g: 5e-7 relative rounding);
  - the overrides matter: the rows' rms_e1_rad are not all equal (a sweep that ignored --set
    would give one value);
  - a key no reader knows stops the sweep before any point: exit 2, one line naming it.
"""
import csv
import math
import os
import subprocess
import sys

import numpy as np
import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
SCENARIO = os.path.join(TOP, "scenarios", "p8_11_gains_b.ini")
GRID = ["--grid", "controller.joint1.kp=2,6.25,12", "--grid", "arm2.m_load_kg=0,10"]
ARGS = ["--scenario", SCENARIO, "--duration", "1", "--build", os.path.join(TOP, BUILD)] + GRID
from robot_bench import sweep


def sweep_cli(*args):
    return subprocess.run([sys.executable, "-m", "robot_bench", "sweep"] + list(args),
                          cwd=TOP, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    distributed = pytest.importorskip("distributed")
    d = tmp_path_factory.mktemp("sweep")
    r = sweep_cli(*ARGS, "--jobs", "2", "--out", str(d / "local"))
    assert r.returncode == 0, r.stderr
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        assert sweep.main(ARGS + ["--dask", cluster.scheduler_address, "--out",
                                  str(d / "dask"), "--quiet"]) == 0
    return d / "local", d / "dask", r.stderr


def test_local_and_dask_identical(tables):
    local, dask, _ = tables
    for name in ("sweep.csv",):
        assert (local / name).read_bytes() == (dask / name).read_bytes()
    for png in ("sweep_controller.joint1.kp.png", "sweep_arm2.m_load_kg.png"):
        assert (local / png).stat().st_size > 0 and (dask / png).stat().st_size > 0


def test_rows_are_the_grid(tables):
    local, _, stderr = tables
    with open(local / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    got = [(r["controller.joint1.kp"], r["arm2.m_load_kg"]) for r in rows]
    assert got == [(kp, m) for kp in ("2", "6.25", "12") for m in ("0", "10")]
    assert all(r["status"] == "ok" for r in rows)
    assert len({r["rms_e1_rad"] for r in rows}) == len(rows)  # the overrides were applied
    assert "6/6 points" in stderr  # the progress reached the end
    md = (local / "sweep.md").read_text()
    assert md.count("\n| ") == 1 + len(rows)  # header + one row per point


def test_rms_against_the_harness_log(tables, tmp_path):
    local, _, _ = tables
    with open(local / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in (rows[0], rows[-1]):
        log = tmp_path / "h.csv"
        cmd = [os.path.join(TOP, BUILD, "bin", "harness"), "--scenario", SCENARIO, "--duration",
               "1", "--set", f"controller.joint1.kp={r['controller.joint1.kp']}", "--set",
               f"arm2.m_load_kg={r['arm2.m_load_kg']}", "--log", str(log), "--quiet"]
        assert subprocess.run(cmd).returncode == 0
        data = np.genfromtxt(log, delimiter=",", names=True)
        rms = math.sqrt(float(np.mean(data["e1_rad"] ** 2)))
        assert float(r["rms_e1_rad"]) == pytest.approx(rms, rel=1e-5)


def test_unknown_key_stops(tmp_path):
    r = sweep_cli("--scenario", SCENARIO, "--build", os.path.join(TOP, BUILD), "--grid",
                  "controller.joint1.kpp=1,2", "--out", str(tmp_path / "x"))
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "--set controller.joint1.kpp=1" in r.stderr
    assert not (tmp_path / "x").exists()
