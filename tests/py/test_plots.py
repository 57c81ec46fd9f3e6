"""robot-bench plots: every figure of the table rendered from short real runs (bin/harness, or
`host_sim run` for the plant data sets), checked for a valid PNG and data on every panel (read
back from the matplotlib artists, not the pixels); the analytic W(s) step it overlays; the
make-run join; the CLI and `--all` (make plots) contract.
Needs BUILD_DIR/bin/harness and BUILD_DIR/bin/host_sim (make test builds them first).
"""
import math
import os
import pathlib
import struct
import subprocess
import sys

import numpy as np
import pytest

TOP = pathlib.Path(__file__).resolve().parents[2]
BUILD = TOP / os.environ.get("BUILD_DIR", "build")
from robot_bench import plots

SCEN = TOP / "scenarios"
# Short runs: 1.5 s covers the 8.4 step at t = 1 s and the start of every other reference; 0.3 s
# for the 20 kHz current bench (6000 periods, its step is at 1 ms).
CAP_S = {"p5_3_fw": 0.3}
CAP_DEFAULT_S = 1.5
# Every drawn line must carry at least this many finite points: the shortest run above has
# 0.2 s of 1 ms periods = 200 rows (p5_2 lasts 0.2 s), so fewer means a column is missing/NaN.
MIN_POINTS = 100


def png_size(path):
    """(width, height) from a PNG's signature + IHDR chunk; raises if it is not a PNG."""
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG signature"
    assert head[12:16] == b"IHDR", f"{path}: first chunk is not IHDR"
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    for b in ("harness", "host_sim"):
        assert os.access(BUILD / "bin" / b, os.X_OK), f"build {BUILD}/bin/{b} first (make all)"
    d = tmp_path_factory.mktemp("logs")
    out = {}
    for name, ini in plots.scenario_files(str(SCEN)).items():
        csv = str(d / (name + ".csv"))
        plots.run_scenario(str(BUILD), ini, csv, CAP_S.get(name, CAP_DEFAULT_S))
        out[name] = plots.load_csv(csv)
    return out


def test_every_scenario_has_a_figure():
    # every scenario file writes the plots the manual shows; none may be left out
    names = plots.scenario_files(str(SCEN))
    assert len(names) >= 20  # the tree has 28 scenario files; guards against an empty glob
    missing = [n for n in names if plots.figure_for(n) is None]
    assert missing == [], f"scenarios without a figure in robot-bench plots FIGURES: {missing}"


def test_every_figure_names_its_runs_and_units():
    for name, f in plots.FIGURES.items():
        assert f["runs"], name
        assert f["manual"], f"{name}: say which manual figure (or that there is none)"
        for p in f["panels"]:
            # a unit in parentheses on both axes (units on every axis)
            assert "(" in p["ylabel"] and p["ylabel"].endswith(")"), (name, p["ylabel"])
            assert "(" in p["xlabel"] and p["xlabel"].endswith(")"), (name, p["xlabel"])
        rows, cols = f["shape"]
        assert len(f["panels"]) <= rows * cols, name


@pytest.mark.parametrize("name", sorted(plots.FIGURES))
def test_figure_renders_with_data(name, logs, tmp_path):
    spec = plots.FIGURES[name]
    have = {s: logs[s] for s, _ in spec["runs"] if s in logs}
    assert have, f"{name}: none of its scenarios exists"
    png = tmp_path / (name + ".png")
    stats = plots.render(spec, have, str(png))
    w, h = png_size(png)
    rows, cols = spec["shape"]
    # the figure size is (6.4 cols, 2.6 rows + 0.9) in at DPI: exact to a pixel
    assert abs(w - 6.4 * cols * plots.DPI) <= 1 and abs(h - (2.6 * rows + 0.9) * plots.DPI) <= 1
    img = __import__("matplotlib.pyplot").pyplot.imread(str(png))
    assert img.shape[0] == h and img.shape[1] == w  # decodes whole
    assert len(stats) == len(spec["panels"])
    for title, lines in stats:
        assert lines, f"{name}/{title}: no line drawn"
        for n, _ in lines:
            assert n >= MIN_POINTS, f"{name}/{title}: a line has only {n} finite points"
        # at least one signal in the panel moves (an all-constant panel = a dead column, e.g. a
        # plant-only scenario run through the harness logs zeros); > 0 exactly, the data are
        # %.9g text of simulated values
        assert max(p for _, p in lines) > 0.0, f"{name}/{title}: every line is constant"
    # overlays draw each run: at least one line per run in the first panel
    assert len(stats[0][1]) >= len(have), name


def test_w_step_matches_closed_form():
    # 8.5/8.6: W(s) = 1/(1 + 0.04 s + 0.0025 s^2): omega_n = 20, zeta = 0.4 (manual); the
    # textbook second-order step 1 - e^(-zeta wn t)(cos wd t + zeta/sqrt(1-zeta^2) sin wd t).
    # Bound 1e-9: both are double evaluations of the same exponentials (residues vs formula).
    t = np.linspace(0.0, 1.0, 1001)
    wn, z = 20.0, 0.4
    wd = wn * math.sqrt(1 - z * z)
    ref = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    y = plots.tf_step(*plots.W_8_5, t)
    assert np.max(np.abs(y - ref)) < 1e-9
    # 8.4: W(0) = 1 (DC gain), y(0) = 0 (strictly proper), settled by 2000 s (slowest pole
    # -0.015: e^-30 ~ 1e-13); bound 1e-6 for the rounded printed coefficients' residue sum
    y = plots.tf_step(*plots.W_8_4, np.array([0.0, 2000.0]))
    assert abs(y[0]) < 1e-6 and abs(y[1] - 1.0) < 1e-6
    # before the step: 0 exactly
    assert plots.tf_step(*plots.W_8_4, np.array([-1.0]))[0] == 0.0


def test_missing_column_is_an_error_not_an_empty_panel(logs, tmp_path):
    d = plots.Log({k: v for k, v in logs["p8_14"].items() if k != "m_load_hat_kg"})
    with pytest.raises(plots.MissingColumn) as e:
        plots.render("p8_14", {"p8_14": d}, str(tmp_path / "x.png"))
    assert e.value.column == "m_load_hat_kg"


def test_join_run_matches_state_seq(tmp_path):
    # ctl row k used the state of plant period state_seq; e = q_d - q_true of THAT row, exactly
    (tmp_path / "ctl.csv").write_text(
        "t_s,q_d1_rad,q_d2_rad,u1,u2,state_seq\n"
        "0,1.0,2.0,0.1,0.2,1\n0.001,1.5,2.5,0.3,0.4,3\n0.002,9,9,0,0,99\n")
    (tmp_path / "plant.csv").write_text(
        "t_s,q1_rad,q2_rad,tau1_nm,tau2_nm,x_m\n"
        "0.001,0.25,0.5,1,2,7\n0.002,0,0,0,0,0\n0.003,1.0,2.0,3,4,8\n")
    d = plots.join_run(str(tmp_path))
    assert list(d["e1_rad"]) == [0.75, 0.5] and list(d["e2_rad"]) == [1.5, 0.5]
    assert list(d["tau2_nm"]) == [2.0, 4.0] and list(d["pose_x_m"]) == [7.0, 8.0]
    assert len(d["t_s"]) == 2  # the row whose state is not in plant.csv is dropped


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "robot_bench", "plots", *args],
                          capture_output=True, text=True, cwd=TOP)


def test_cli_one_log(logs, tmp_path):
    r = run_cli(logs["p8_14"].path, "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    png_size(tmp_path / "p8_14.png")  # named by the figure the file name selects
    r = run_cli(logs["p9_3"].path, "--out", str(tmp_path), "--figure", "columns",
                "-y", "lambda_n", "tip_x_m")
    assert r.returncode == 0, r.stderr
    png_size(tmp_path / "p9_3.png")
    r = run_cli(logs["p9_3"].path, "--out", str(tmp_path), "--figure", "nosuch")
    assert r.returncode == 2 and "unknown figure" in r.stderr
    # a plant log (host_sim run) has no controller columns: one line naming the column, exit 2
    r = run_cli(logs["p5_2"].path, "--out", str(tmp_path), "--figure", "p8_14")
    assert r.returncode == 2 and "no column 'e1_rad'" in r.stderr


def test_all_writes_every_figure_and_index(tmp_path):
    # make plots, runs capped at 0.2 s for test time
    r = run_cli("--all", "--build", str(BUILD), "--out", str(tmp_path), "--duration", "0.2")
    assert r.returncode == 0, r.stderr
    index = (tmp_path / "index.md").read_text()
    for name, f in plots.FIGURES.items():
        assert f"[{name}.png]({name}.png)" in index, name
        assert f["manual"] in index
        png_size(tmp_path / (name + ".png"))
    assert "has no figure" not in index and "FAILED" not in index
