"""robot-bench run reads a scenario's numbers as the C readers do: through `host_sim values`, which
parses with the one grammar of msgs/host/scenario_file.h (a C float, pi, -pi, A*pi, pi/B,
A*pi/B). Checked on a scenario file written here:
  - each form gives the double of its defining expression (docs/scenario-format.md: (A * pi) / B,
    each step rounded to double), evaluated by Python's IEEE doubles; bound: equality (the same
    operations on the same doubles are exact). "0.001*pi/3" tells (A*pi)/B from A*(pi/B);
    "-pi/4" is a form the former Python copy of the grammar could not read at all;
  - a key the file does not set gets run.py's default;
  - a value the C readers reject ("2 * pi", which the former copy accepted) stops run.py with one
    line and exit status 2, naming the file, line, key and reason.
"""
import math
import os

import pytest

from robot_bench import run as robot_run
from robot_bench import scenario
from robot_bench.errors import ToolError

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")
SIM = os.path.join(TOP, BUILD, "bin", "host_sim")


@pytest.fixture(scope="module")
def run():
    if not os.access(SIM, os.X_OK):
        pytest.skip(f"{SIM} not built")
    return scenario


def test_forms_give_their_defining_double(run, tmp_path):
    f = tmp_path / "s.ini"
    f.write_text("[plant]\nkind = arm2\nplane = true\n[sim]\nduration_s = 2*pi\n"
                 "[controller]\nkind = hybrid\n"
                 "[controller.interaction]\nplane_angle_rad = -pi/4  ; inline comment\n"
                 "p0_x_m = 0.001*pi/3\np0_y_m = pi\npath_len_m = 0x1p-3\ny_off_m = -1e-3\n"
                 "f_d_n = -50\n")
    info = run.scenario_info(str(f), SIM)
    assert info["plane_angle_rad"] == -math.pi / 4
    assert info["p0_m"] == ((0.001 * math.pi) / 3, math.pi)
    assert (0.001 * math.pi) / 3 != 0.001 * (math.pi / 3)  # the case tells the order apart
    assert info["path_len_m"] == 0.125
    assert info["y_off_m"] == -1e-3
    assert info["f_d_n"] == -50.0
    assert info["duration_s"] == 2 * math.pi
    assert info["period_s"] == 0.001  # not set: run.py's default, the simulator's


def test_rejected_number_is_one_line_exit_2(run, tmp_path):
    f = tmp_path / "bad.ini"
    f.write_text("[plant]\nkind = arm2\n[controller.interaction]\nf_d_n = 2 * pi\n")
    with pytest.raises(ToolError) as e:
        run.scenario_info(str(f), SIM)
    assert e.value.code == 2
    # the one line robot-bench prints for it (robot_bench/cli.py: LABEL of the run subcommand)
    err = f"{robot_run.LABEL}: {e.value.msg}\n"
    assert err == (f"make run: bad scenario: host_sim values: {f}:4: [controller.interaction] f_d_n: expected a "
                   f"number, got '2 * pi' (text after the number)\n")
