"""canopen_conf.py NAME CO_CTL CO_SIM [REF_CTL REF_SIM [REF_LABEL]] - a closed-loop run over CANopen CiA 402
against its conformance bound (test_canopen_closed_loop.sh, test_canopen_vm.sh, test_canopen_pil.sh).

CO_CTL holds the controller's ctl.csv, CO_SIM the simulator's plant.csv and sim-stats.json of the
run of scenarios/NAME.ini over canopen+ (lockstep); REF_CTL / REF_SIM the same scenario over the
bench's own CAN database (msgs/robot.dbc, slcan:// or socketcan://) in lockstep, the reference
(REF_LABEL names it in the line, default "robot.dbc"; another reference: another run).
The figures are the run report's (robot_bench.run_report: tracking() pairs the controller's rows
with the plant's periods, over CANopen by the drives' sync_periods; measures() computes the
figures), the bound is the run report's for that scenario (run_report.BOUNDS: the conformance
tests' bounds restated for a closed loop over a link, docs/conformance.md); a scenario without
one (p8_12_nocomp, p8_16_nocomp: their conformance rows check a steady-state error against its
prediction, in process) is held to the reference run's RMS x 1.5 + 1e-4 rad per joint instead
(1e-4: about one absolute-encoder LSB, 9.6e-5 rad, the floor of 0x6071's steps and of the start-up).
Printed, one line: the figures and bounds, the true tracking RMS per joint over both, and the RMS
of the difference of the plant's joint angles between the two runs, cycle by cycle (paired by
the controller's cycle). Exit status 0 within every bound, 1 (the line says which) otherwise.
"""
import math
import os
import sys
import tempfile

import numpy as np

from robot_bench import run_report
from robot_bench.scenario import scenario_info

TOP = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def run_folder(ctl, sim, into):
    """A folder with the run's three files, as tracking() reads them."""
    os.makedirs(into)
    for d, f in ((ctl, "ctl.csv"), (sim, "plant.csv"), (sim, "sim-stats.json")):
        if os.path.exists(os.path.join(d, f)):
            os.symlink(os.path.abspath(os.path.join(d, f)), os.path.join(into, f))
    return into


def main(argv):
    name, co_ctl, co_sim = argv[:3]
    ref = argv[3:5]
    label = argv[5] if len(argv) > 5 else "robot.dbc"
    info = scenario_info(os.path.join(TOP, "scenarios", f"{name}.ini"),
                         os.path.join(TOP, os.environ.get("BUILD_DIR", "build"), "bin", "host_sim"))
    with tempfile.TemporaryDirectory() as tmp:
        tr = run_report.tracking(run_folder(co_ctl, co_sim, os.path.join(tmp, "co")))
        rt = run_report.tracking(run_folder(*ref, os.path.join(tmp, "ref"))) if ref else None
    if tr is None or tr["n"] == 0:
        print(f"{name}: no cycle of ctl.csv paired with a plant period")
        return 1
    m, bad, out = run_report.measures(tr, info), [], []
    bounds = run_report.BOUNDS.get(name)
    if bounds:
        for key, bound, _ in bounds:
            v = m.get(key)
            out.append(f"{key} {v:.3g} (bound {bound:.3g})" if v is not None else f"{key} n/a")
            if v is None or v > bound:
                bad.append(f"{key} {v} over its conformance bound {bound:.3g}")
    rms = [J["rms_rad"] for J in tr["joints"]]
    out.append("RMS " + " ".join(f"{x:.3g}" for x in rms) + " rad")
    if rt is not None:
        rrms = [J["rms_rad"] for J in rt["joints"]]
        n = min(tr["n"], rt["n"])
        diff = [math.sqrt(float(np.mean((a["q"][:n] - b["q"][:n]) ** 2)))
                for a, b in zip(tr["joints"], rt["joints"])]
        out.append(f"{label} RMS " + " ".join(f"{x:.3g}" for x in rrms) + " rad, q difference RMS "
                   + " ".join(f"{x:.3g}" for x in diff) + " rad")
        if not bounds:
            bad += [f"joint {j + 1} RMS {rms[j]:.3g} over 1.5 x {rrms[j]:.3g} + 1e-4 (no "
                    "conformance bound for a process run: the reference's)"
                    for j in range(len(rms)) if rms[j] > 1.5 * rrms[j] + 1e-4]
    elif not bounds:
        bad.append("no conformance bound and no reference run")
    print(f"{name}: " + ", ".join(out) + ("; " + "; ".join(bad) if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
