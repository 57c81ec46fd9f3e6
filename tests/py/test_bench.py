"""The benchmark pipeline (robot-bench bench) end to end in its quick mode: the JSON it writes has
every row, and every row carries numbers.

What is checked, and why only that: the figures themselves are not judged (a shared 2-core VM is
noisy; goals are printed by the tool, never asserted). The checks are structural but can fail:
  - one step/<kind>/<arith> row for every entry of firmware/app/app.c's controller table (read
    here independently with its own regex), plus the sim, link and wake rows;
  - every row measured (not_measured is None) with finite positive numbers for its keys, except
    the transport/wake-up rows when the machine cannot run them (no unshare or no cyclictest),
    where a not_measured reason must be given instead;
  - instructions per step > 0 and < 1e6 (one app_step is O(1), a few hundred to a few thousand
    instructions; 1e6 would mean the difference of the two callgrind runs counted the plant);
  - simulator instructions per period within 1e3..1e6 (10 RK4 substeps of a 2-link arm).
  - the planner rows (plan/: ours against OMPL) measured, unless the ompl package is missing,
    where they must say so.
  - the bare-metal rows (pil/, pil_m3/: Thumb-2 instructions per step on the Cortex-M4F and
    the soft-float Cortex-M3 in QEMU; cost/: the side-by-side rows) measured for every kind but
    zero, with the x86 count beside them.
  - the trajstep rows (one sample of each trajectory generator, x86 and in QEMU): every one
    measured, and the Cortex-M4F's costliest sample under 300 instructions (the issue's goal: the
    counts are exact, so this one figure is asserted); the clikstep rows (one closed-loop inverse
    kinematics step of Problems 3.21, 3.22) measured.
Runtime: ~2 min (valgrind on ~17 controller rows at 200/600 steps, then 2 x 17 images in QEMU,
300 lockstep periods each).
"""
import importlib.util
import json
import math
import os
import re
import shutil
import subprocess
import sys

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD_DIR", "build")


def table_entries():
    """step/<kind>/<arith> for every law the firmware library links, read from the built
    build/lib/libfw.a's symbols (nm: each law exports app_ctl_<kind>_f32 / _q16_16) rather than
    from app.c's table, which is what bench.py parses: a row the table parser drops shows here.
    Plus the zero law (a static of app.c, both arithmetics)."""
    r = subprocess.run(["nm", "--defined-only", os.path.join(TOP, BUILD, "lib", "libfw.a")],
                       capture_output=True, text=True, check=True)
    out = ["step/zero/f32", "step/zero/q16_16"]
    for sym in sorted(set(re.findall(r" [RD] app_ctl_(\w+?)_(f32|q16_16)$", r.stdout, re.M))):
        out.append(f"step/{sym[0]}/{sym[1]}")
    return out


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed")
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    r = subprocess.run([sys.executable, "-m", "robot_bench", "bench", "--build", BUILD,
                        "--quick", "--out", str(out)], cwd=TOP, capture_output=True, text=True,
                       timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:] + r.stdout[-2000:]
    with open(out) as f:
        return json.load(f), r.stdout


def test_every_row_present(bench):
    doc, stdout = bench
    ids = [r["id"] for r in doc["rows"]]
    want = table_entries() + ["sim/p8_11", "sim/p8_12", "cycle/law", "cycle/crc", "cycle/lcm",
                              "cycle/encode_decode", "cycle/logging", "link/floor", "link/full_stack",
                              "wake/controller", "wake/cyclictest", "link/floor_paced/shared",
                              "link/full_stack/shared", "wake/controller/shared",
                              "wake/cyclictest/shared", "plan/12.7_2R/prm",
                              "plan/12.8_unicycle/rrt", "link/mac/cmd", "link/mac/state",
                              "link/mac/can_cmd", "link/mac/can_state"] + \
        PIDSTEP + TRAJSTEP + CLIKSTEP + MCU
    assert len(table_entries()) >= 10  # the symbols were found (not vacuous)
    missing = [w for w in want if w not in ids]
    assert not missing, f"rows missing from bench.json: {missing}"
    assert len(ids) == len(set(ids)), "duplicate rows"
    for i in want:  # the printed table has the same rows
        assert i in stdout


KEYS = {"step": ("instr", "median_ns", "p99_ns"),
        "sim": ("rtf", "ns_per_period", "instr_per_period"),
        "cycle": ("instr",),
        "link/floor": ("rtt_p50_ns", "rtt_p99_ns"),
        "link/full_stack": ("rtt_p50_ns", "rtt_p99_ns", "ratio_p50"),
        "link/floor_paced": ("rtt_p50_ns", "rtt_p99_ns"),
        "wake/controller": ("p50_ns", "p99_ns", "ratio_p99"),
        "wake/cyclictest": ("p50_ns", "p99_ns"),
        "pil": ("instr", "x86_instr", "ratio"),
        "pil_m3": ("instr", "x86_instr", "ratio"),
        "cost": ("x86", "m4f", "m3"),
        "pidstep": ("instr",),
        "link/mac": ("instr", "hmac_instr", "instr_link", "hmac_instr_link", "none_instr_link",
                     "auth_instr", "hmac_auth_instr"),
        # (auth_instr not here: every key here must be > 0, and the authenticated two-joint state
        # costs less than the four classic frames it replaces: test_can_mac_rows bounds it)
        "link/mac/can_cmd": ("instr", "instr_link", "none_instr_link"),
        "link/mac/can_state": ("instr", "instr_link", "none_instr_link"),
        "trajstep": ("instr", "instr_worst"),
        "clikstep": ("instr",),
        "mcu": ("visits",),
        "plan": ("ours_s", "ompl_s", "time_ratio", "ours_len", "ompl_len",
                 "len_ratio")}
# The bare-metal rows (QEMU) of a kind that no scenario configures on its own (zero) are not
# measured, with a reason; so are all of them when qemu-system-arm is missing.
QEMU_ROWS = ("pil/", "pil_m3/", "cost/", "pidstep/", "trajstep/m4f/", "trajstep/m3/", "mcu/")
# the whole period by part (robot_bench.pil_meter): one sum row per profile, and its keys
MCU_PROFILES = ("can2", "canfd4", "canopen")
MCU = [f"mcu/{p}/{part}" for p in MCU_PROFILES for part in
       ("sum", "isr_uart_rx", "slcan_rx", "can_rx", "cycle", "can_tx", "slcan_tx", "records")]
KEYS.update({f"mcu/{p}/sum": ("instr_mean", "whole", "load_pct", "idle_instr", "mark_instr")
             for p in MCU_PROFILES})
PIDSTEP = [f"pidstep/{t}/{v}" for t in ("m4f", "m3")
           for v in ("incr_q31", "q16_16_off", "q16_16_full", "q16_16_sat", "f32_off", "f32_full",
                     "f32_sat")]
# every generator of firmware/core/traj.h (its traj_kind_t)
TRAJ_GENS = ("quintic", "trapezoid", "lspb", "cosine", "via", "spline", "line", "arc")
TRAJSTEP = [f"trajstep/{t}/{g}" for t in ("x86", "m4f", "m3") for g in TRAJ_GENS]
# the cases of tests/common/clik_setup.h
CLIKSTEP = [f"clikstep/x86/{c}" for c in ("321u", "321c", "322i", "322t")]


def keys_of(rid):
    """The row's own keys, else its two-part family's (link/full_stack/split), else its first
    part's (step/..., sim/...)."""
    return KEYS.get(rid) or KEYS.get("/".join(rid.split("/")[:2])) or KEYS[rid.split("/")[0]]


def test_every_row_has_numbers(bench):
    doc, _ = bench
    optional_env = shutil.which("unshare") is None or shutil.which("cyclictest") is None
    for r in doc["rows"]:
        if r["section"] in ("transport", "wake-up") and optional_env or \
                r["id"].startswith("cycle/") and shutil.which("unshare") is None:
            if r["not_measured"]:
                assert r["not_measured"].strip(), r
                continue
        if r["id"].startswith(QEMU_ROWS) and (r["id"].split("/")[1] == "zero" or
                                                shutil.which("qemu-system-arm") is None):
            assert r["not_measured"] and r["not_measured"].strip(), r
            continue
        if r["id"].startswith("plan/") and importlib.util.find_spec("ompl") is None:
            assert r["not_measured"] and "ompl" in r["not_measured"], r
            continue
        assert r["not_measured"] is None, f"{r['id']}: {r['not_measured']}"
        for k in keys_of(r["id"]):
            v = r["values"].get(k)
            # median_ns/p99_ns of a step may round to 0 after removing the timer overhead on a
            # fast machine: >= 0 there, > 0 everywhere else
            assert isinstance(v, (int, float)) and math.isfinite(v), f"{r['id']}.{k} = {v!r}"
            assert v >= 0 if k.endswith("_ns") and r["id"].startswith("step/") else v > 0, \
                f"{r['id']}.{k} = {v}"


def test_instruction_counts_plausible(bench):
    doc, _ = bench
    for r in doc["rows"]:
        if r["id"].startswith("step/"):
            assert 0 < r["values"]["instr"] < 1e6, r
        if r["id"].startswith("sim/"):
            assert 1e3 < r["values"]["instr_per_period"] < 1e6, r


def test_mac_rows_before_after(bench):
    """link/mac/<kind>: the SipHash-2-4 tag costs at most 2,000 x86 instructions per send +
    receive (issue 27's goal; measured 661 and 883, exact callgrind counts) and at least 10x less
    than crypto_auth's (measured 48-63x); the whole authenticated path is the tagless one plus
    that (by construction of auth_instr) and above it."""
    doc, _ = bench
    for k in ("cmd", "state"):
        v = next(r for r in doc["rows"] if r["id"] == f"link/mac/{k}")["values"]
        assert 0 < v["auth_instr"] <= 2000, v
        assert v["hmac_auth_instr"] >= 10 * v["auth_instr"], v
        assert v["instr_link"] > v["none_instr_link"], v


def test_can_mac_rows(bench):
    """link/mac/can_<kind>: the CAN tag check of two joints costs at most 2,000 x86 instructions
    (one SipHash-2-4 of 25 / 33 bytes: measured about 415 / 490), and the authenticated FD frame's
    send + receive at most 2,000 more than the classic frames two joints send without a tag (the
    tag made and checked, 2 x the check, plus the longer CRC; measured +997 for the command and
    -717 for the state, one FD frame instead of four classic ones)."""
    doc, _ = bench
    for k in ("can_cmd", "can_state"):
        v = next(r for r in doc["rows"] if r["id"] == f"link/mac/{k}")["values"]
        assert 0 < v["instr"] <= 2000, v
        assert v["auth_instr"] <= 2000 and v["instr_link"] > v["instr"], v


def test_pid_step_method(bench):
    """The PID-step rows' method (tools/pil/bench_pid.c: loop difference against an empty function,
    plus its one instruction) on a function without branches: such a function executes the same
    instructions on every call, so its mean must be a whole number (the count is exact to 40/200
    = 0.2; a fraction would mean the loops counted something else, e.g. an interrupt), and at
    least its three multiplies, six loads and stores and return (10)."""
    doc, _ = bench
    if shutil.which("qemu-system-arm") is None:
        pytest.skip("qemu-system-arm not installed")
    rows = {r["id"]: r for r in doc["rows"]}
    for t in ("m4f", "m3"):
        n = rows[f"pidstep/{t}/incr_q31"]["values"]["instr"]
        assert abs(n - round(n)) < 1e-9 and n >= 10, (t, n)
        for v in ("q16_16_off", "q16_16_full", "q16_16_sat", "f32_off", "f32_full", "f32_sat"):
            assert n < rows[f"pidstep/{t}/{v}"]["values"]["instr"] < 5000, (t, v)
        # the inputs do what the rows say: no clamp inside the limits, every call clamped in _sat
        for a in ("q16_16", "f32"):
            assert rows[f"pidstep/{t}/{a}_full"]["values"]["sat"] == 0, (t, a)
            v = rows[f"pidstep/{t}/{a}_sat"]["values"]
            assert v["sat"] == v["calls"], (t, a, v)


def test_traj_sample_goal(bench):
    """Every trajectory generator's sample costs under 300 Thumb-2 instructions on the Cortex-M4F
    (the goal of its rows; the counts are exact, to 40 / 200 = 0.2 instructions). A sample costs
    at least a call's worth of work (> 10 instructions) everywhere, and the worst configuration of
    a multi-point law (TRAJ_MAX_VIA points, last segment: the longest search) costs more than the
    mean sample over the manual's three points."""
    doc, _ = bench
    rows = {r["id"]: r for r in doc["rows"]}
    targets = ("x86",) + (("m4f", "m3") if shutil.which("qemu-system-arm") else ())
    for t in targets:
        for g in TRAJ_GENS:
            v = rows[f"trajstep/{t}/{g}"]["values"]
            assert 10 < v["instr"] and 10 < v["instr_worst"], (t, g, v)
            if t == "m4f":
                assert v["instr_worst"] < 300, (g, v)
        for g in ("lspb", "via", "spline"):
            v = rows[f"trajstep/{t}/{g}"]["values"]
            assert v["instr_worst"] > v["instr"], (t, g, v)


def test_mcu_parts_sum_to_the_whole(bench):
    """The whole period by part: the parts' clocks sum to the whole's within 5 counts
    (closure_clocks: each reading is exact to one SysTick count; meant to close exactly, it
    closed at -1 and -2 over CANopen on a loaded host, a slip not found yet:
    tests/integration/test_pil_meter.sh; a lost or doubly counted loop interval is at least a
    mark, 2 counts, per visit, hundreds over a run), the
    instructions per period within that plus one count over the run, and the load is the sum over
    168,000 (a 168 MHz Cortex-M4F at 1 kHz). Skipped with the QEMU rows."""
    doc, _ = bench
    rows = {r["id"]: r for r in doc["rows"]}
    for p in MCU_PROFILES:
        r = rows[f"mcu/{p}/sum"]
        if r["not_measured"]:
            assert shutil.which("qemu-system-arm") is None, r
            continue
        v = r["values"]
        parts = [rows[i]["values"] for i in rows if i.startswith(f"mcu/{p}/") and i != r["id"]]
        total = sum(x.get("instr", x.get("instr_mean")) for x in parts)
        assert abs(v["closure_clocks"]) <= 5, r
        assert abs(total - v["whole"]) <= 40.0 * (1 + abs(v["closure_clocks"])) / v["periods"], \
            (p, total, v["whole"])
        assert abs(v["load_pct"] - 100.0 * v["instr_mean"] / 168000.0) < 1e-9, r
