"""Commands at a torque law's clamp survive the bench's CAN wire (msgs/robot.dbc, classic frames):
bin/harness_can (tools/vm/harness_can.c: the in-process loop with every command and state through
the CAN codec) against bin/harness for the scenarios whose laws sit at their 8000 N m clamp
(p8_13, p8_15_posture2) and one that does not (p8_12).

Why: the codec decoded u as (float)raw * 0.001f, two roundings, so the clamp's 8000 N m came
back as 8000.0005, above the plant's 8000 N m command limit, and the plant refused every command
at the clamp: over CAN, 8.13 tracked with 3 rad RMS instead of 1 mrad (docs/wire.md). Now u is
rounded once (can_codec_raw_to_u).

Bounds: the plant refuses no command (exact, 0). p8_12, p8_15_posture2: each joint's tracking
RMS over CAN within 1.5x of the in-process run plus 1e-4 rad: the codec rounds u to 0.001 N m
(at most 5e-4 N m, a relative 1e-7 of the torques near the clamp) and the states carry the same
encoder words, so the runs differ by the rounding's effect on the loop. p8_13: the robust law's
switching term (rho = 70, eps = 0.001) chatters on that rounding (measured 1.9x the in-process
RMS on joint 2), so it is held to its own conformance bound, max |e| <= 5 mrad (test_conf_model).
A refused command (u = 0 for a period) costs radians.
"""
import os
import re
import subprocess

import pytest

from conftest import BUILD, TOP

BIN = os.path.join(TOP, BUILD, "bin")


def summary(prog, scenario):
    r = subprocess.run([os.path.join(BIN, prog), "--scenario",
                        os.path.join(TOP, "scenarios", scenario + ".ini")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    rms = [float(m) for m in re.findall(r"joint \d: rms e ([0-9.e+-]+) rad", r.stdout)]
    mx = [float(m) for m in re.findall(r"max \|e\| ([0-9.e+-]+) rad", r.stdout)]
    rejected = int(re.search(r"cmd_rejected (\d+)", r.stdout).group(1))
    return rms, mx, rejected


@pytest.fixture(scope="module", autouse=True)
def harness_can_built():
    r = subprocess.run(["make", "--no-print-directory", f"BUILD={BUILD}",
                        os.path.join(BUILD, "bin", "harness_can")], cwd=TOP, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


@pytest.mark.parametrize("scenario", ["p8_13", "p8_15_posture2", "p8_12"])
def test_commands_at_the_clamp_cross_the_can_wire(scenario):
    ref, _, ref_rejected = summary("harness", scenario)
    can, can_max, rejected = summary("harness_can", scenario)
    assert ref_rejected == 0 and rejected == 0, (ref_rejected, rejected)
    assert len(can) == len(ref) == len(can_max) == 2
    if scenario == "p8_13":
        assert max(can_max) <= 5e-3, can_max
        return
    for r, c in zip(ref, can):
        assert c <= 1.5 * r + 1e-4, (scenario, ref, can)
