"""robot-bench run-report: the run report leads with the control result.

What is checked, against references that are not the code under test:
  - conformance_row finds the row of docs/conformance.md by the scenario's file name as a whole
    word (p8_11_gains_b, not p8_11_gains_b_q's row, and the reverse), and none for an unknown name;
  - step_metrics on a first-order response y = 1 - exp(-t/tau), sampled at dt: rise time 10-90 %
    = tau ln 9, 2 % settling = tau ln 50 (closed forms), overshoot 0, steady-state error ~0;
    bound: one sample (dt), the resolution of a sampled first crossing;
  - step_metrics on an underdamped second-order step: overshoot exp(-pi zeta / sqrt(1 - zeta^2))
    (closed form) within 0.05 percentage points (the sampled peak at dt = 1e-4 s misses the true
    peak by O(dt^2));
  - control_section judges against BOUNDS: the same synthetic run passes when its RMS is below
    the bound and FAILs when scaled above it; a scenario without a bound says "not judged";
  - write() puts the control result before the timing report and every figure once;
  - plots.figure_title says which runs an overlay drew when fewer than its runs are given;
  - a latched second plant (controller-stats.json second_plant.events) leads the summary and
    report.md, before the control result; a clean run has no such line (exact: text).
"""
import math
import pathlib

import numpy as np

TOP = pathlib.Path(__file__).resolve().parents[2]
from robot_bench import plots
from robot_bench import run_report


def test_conformance_row_whole_word():
    p, manual = run_report.conformance_row("p8_11_gains_b")
    assert p == "8.11" and "second set" in manual
    pq, _ = run_report.conformance_row("p8_11_gains_b_q")
    assert pq.startswith("8.11 (Q16.16")
    assert run_report.conformance_row("no_such_scenario") is None


def test_step_metrics_first_order():
    dt, tau = 1e-4, 0.05
    t = np.arange(0, 1.0, dt)
    y = 1.0 - np.exp(-t / tau)
    m = run_report.step_metrics(t, y, 1.0, 0.0)
    assert abs(m["rise_s"] - tau * math.log(9.0)) <= dt
    assert abs(m["settling_s"] - tau * math.log(50.0)) <= dt
    assert m["overshoot_pct"] == 0.0
    assert abs(m["steady_error"]) < 1e-6  # exp(-18) at the tail


def test_step_metrics_second_order_overshoot():
    dt, z, wn = 1e-4, 0.4, 20.0
    t = np.arange(0, 2.0, dt)
    wd = wn * math.sqrt(1 - z * z)
    y = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    m = run_report.step_metrics(t, 0.1 * y, 0.1, 0.0)
    want = 100.0 * math.exp(-math.pi * z / math.sqrt(1 - z * z))
    assert abs(m["overshoot_pct"] - want) < 0.05, (m, want)


def _tr(e_scale):
    n = 2000
    t = np.arange(n) * 1e-3
    e = e_scale * np.sin(t * 7.0)
    plant = np.zeros(n, dtype=[("t_s", float), ("q1_rad", float), ("q2_rad", float)])
    plant["t_s"] = t
    joints = [{"rms_rad": float(np.sqrt(np.mean(e * e))), "max_rad": float(np.max(np.abs(e))),
               "q_d": np.sin(t), "q": np.sin(t) - e, "e": e} for _ in (1, 2)]
    return {"t": t, "n": n, "joints": joints, "plant": plant, "plant_used": plant}


INFO = {"kind": "arm2", "plane": False, "joints": [1, 2], "plane_angle_rad": 0.0}


def test_control_section_pass_and_fail():
    bound = min(b for _, b, _ in run_report.BOUNDS["p8_11_gains_b"])
    # RMS of a * sin is a / sqrt(2)
    _, ok = run_report.control_section("p8_11_gains_b", _tr(0.9 * bound * math.sqrt(2)), INFO)
    _, bad = run_report.control_section("p8_11_gains_b", _tr(1.1 * 4.6e-3 * math.sqrt(2)), INFO)
    assert (ok, bad) == ("pass", "FAIL")
    lines, v = run_report.control_section("p8_11_gains_a", _tr(1e-3), INFO)
    assert v == "not judged" and any("Problem 8.11 asks" in ln for ln in lines)


def test_write_orders_result_first(tmp_path):
    (tmp_path / "report.md").write_text("# Timing report: x\n\n![wake-up latency histogram]"
                                        "(latency_hist.png)\n")
    for _ in range(2):  # written twice (make report after make run): still one of each part
        run_report.write(str(tmp_path), "scenarios/p8_11_gains_b.ini", "realtime", "lcm", "2",
                         _tr(1e-3), INFO, ["a summary line"], ["joints.png", "torques.png"])
    md = (tmp_path / "report.md").read_text()
    assert md.index("## Control result") < md.index("## Run summary") < md.index("# Timing report")
    for png in ("joints.png", "torques.png", "latency_hist.png"):
        assert md.count(f"({png})") == 1, png


def test_second_plant_leads_the_report(tmp_path):
    cstats = {"second_plant": {"events": 1, "conflicting": 600, "interleaved": 1,
                               "plant_flagged": 1249, "foreign_states": 601},
              "second_master": {"events": 0, "foreign_cmds": 0}}
    lines = run_report.security_lines(cstats, {"link_security": {"foreign_states": 601}})
    assert len(lines) == 1 and lines[0].startswith("SECURITY: SECOND PLANT") and "0x20" in lines[0]
    assert run_report.security_lines({"second_plant": {"events": 0}}, {}) == []
    run_report.write(str(tmp_path), "scenarios/p8_11_gains_b.ini", "realtime", "lcm", "2",
                     _tr(1e-3), INFO, lines + ["a summary line"], [])
    md = (tmp_path / "report.md").read_text()
    assert md.index("**SECURITY: SECOND PLANT") < md.index("## Control result")


def test_canopen_lines():
    """Over canopen+: the drive fault first, then the master's and the drives' counters, each value
    where the stats put it; nothing for a run without the "canopen" object."""
    drive = {"node": 1, "nmt": "operational", "state": "fault", "error_code": 0x2310, "syncs": 7,
             "rpdos": 6, "tpdos_sent": 14, "emcy_sent": 1, "faults": 1, "hb_timeouts": 0,
             "rpdo_timeouts": 0}
    cstats = {"drive_faults": {"events": 2, "latches": 1},
              "canopen": {"phase": "running", "failure": "no failure", "startup_us": 12345,
                          "syncs": 7, "rpdos": 14, "tpdos": 28, "tpdo_bad_len": 0,
                          "sdo_requests": 76, "sdo_aborts": 0, "sdo_timeouts": 0,
                          "heartbeats": 9, "hb_timeouts": 0, "emcy": 1, "fault_events": 2,
                          "fault_resets": 0,
                          "drives": [{"node": 1, "state": "fault", "faults": 3, "last_emcy": 0x2310}]}}
    lines = run_report.canopen_lines(cstats, {"canopen": {"drives": [drive]}})
    assert lines[0].startswith("DRIVE FAULT: the CANopen drives reported 2 fault event(s); fault "
                               "0x40 latched 1 time(s)")
    assert "start-up 12.3 ms; SYNC 7, RPDO 14, TPDO 28" in lines[1]
    assert "node 1 fault (faults 0x3, last EMCY 0x2310)" in lines[1]
    assert lines[2].startswith("CANopen drive node 1 (simulator): operational, fault, error 0x2310; "
                               "SYNC 7, RPDO 6, TPDO 14, EMCY 1, faults 1")
    assert run_report.canopen_lines({"fault_bits": 0}, {}) == []


def test_overlay_title_names_what_it_drew():
    spec = plots.FIGURES["p8_11_gains"]
    one = plots.figure_title(spec, [("p8_11_gains_b", "gains B")])
    assert "drawn here: gains B only" in one
    assert "drawn here" not in plots.figure_title(spec, spec["runs"])


def test_tracking_pairs_canopen_states_by_the_drives_sync_periods(tmp_path):
    """Over CANopen a state's seq is the SYNC's number; in real time the drives answer SYNC k with
    the state of a later plant period (here: SYNCs 1, 2 at periods 1, 2; SYNC 3 at 4; from SYNC 4
    on at k + 2, as sim-stats.json "canopen" "sync_periods" records). The plant's q1 = 1e-3 x
    period and the controller's reference is the q of its state's period, so the tracking error
    with the right pairing is 0 exactly (the same numbers subtracted); pairing by state_seq as if
    it were the period (the bench's own links) gives 2e-3 rad from SYNC 4 on, which the test
    would see. Without the "canopen" object the pairing stays state_seq = period (exact)."""
    n = 50
    with open(tmp_path / "plant.csv", "w") as f:
        f.write("t_s,q1_rad,q2_rad\n")
        for p in range(n + 3):
            f.write(f"{p * 1e-3:.3f},{p * 1e-3:.6f},0\n")
    period_of = {1: 1, 2: 2, 3: 4}
    period_of.update({k: k + 2 for k in range(4, n)})
    with open(tmp_path / "ctl.csv", "w") as f:
        f.write("t_s,q_d1_rad,q_d2_rad,state_seq\n")
        for c, k in enumerate(range(1, n)):
            f.write(f"{c * 1e-3:.3f},{period_of[k] * 1e-3:.6f},0,{k}\n")
    (tmp_path / "sim-stats.json").write_text(
        '{"canopen": {"sync_periods": [[1, 1, 2], [3, 4, 1], [4, 6, %d]]}}' % (n - 4))
    tr = run_report.tracking(str(tmp_path))
    assert tr["n"] == n - 1
    assert tr["joints"][0]["rms_rad"] == 0.0 and tr["joints"][0]["max_rad"] == 0.0
    (tmp_path / "sim-stats.json").write_text('{"canopen": {}}')  # the old pairing: seq = period
    old = run_report.tracking(str(tmp_path))
    assert abs(old["joints"][0]["max_rad"] - 2e-3) < 1e-9
    seq = np.array([1, 3, 4, 60])
    assert list(run_report.state_periods(seq, {})) == [1, 3, 4, 60]
    runs = {"canopen": {"sync_periods": [[1, 1, 2], [3, 4, 1], [4, 6, 10]]}}
    assert list(run_report.state_periods(seq, runs)) == [1, 4, 6, -1]  # 60: no run covers it


def test_fault_bits_are_named_as_app_h_defines_them():
    # the names follow firmware/app/app.h's APP_FAULT_* bits, read from the header itself, so a
    # new bit without a name (or a renumbered one) fails here
    import re
    with open(TOP / "firmware" / "app" / "app.h") as f:
        bits = {int(v, 16): n for n, v in re.findall(r"#define APP_FAULT_(\w+) (0x[0-9a-fA-F]+)u",
                                                     f.read())}
    assert set(bits) == set(run_report.FAULT_NAMES), (bits, run_report.FAULT_NAMES)
    assert run_report.fault_names(0) == ""
    assert run_report.fault_names(0x80).startswith(" (image: a camera point behind")
    assert run_report.fault_names(0x30) == " (second master, second plant)"
    assert run_report.fault_names(0x100) == " (0x100)"
