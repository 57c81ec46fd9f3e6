"""`make pil-size` (part of `make firmware-size`): flash and RAM of the bare-metal images from
their sections (arm-none-eabi-size -A of the linked ELF, the linker map's figures), with the stack
peak measured by painting (startup.c paints the stack, the image reports the highest byte ever
written, board_stack_peak) in a short lockstep run against the replay peer (robot-bench pil).

    robot-bench pil-size --full ELF --joint-q ELF [--four ELF] [--full-os ELF --joint-q-os ELF]
                      [--build B] [--periods N] [--json OUT]

flash = .text (code + rodata + vector table) + .ARM.exidx + .data (its load image);
RAM = .data + .bss + the stack's measured peak (the reserved .stack region is printed beside).
Goals (printed, not asserted): the full image <= 64 KB flash, <= 16 KB RAM; the image with only
the joint laws <= 32 KB, <= 4 KB. Without qemu-system-arm the stack peak is "not measured".
--four: the full image configured for four joints (Problem 3.22's p3_22_inverse: the same code and
arrays, the CLIK law's stack), the row "full 4j" with the full image's goals.
The scenario of an image is the one of its configuration: build/pil/<name>.elf, and
size-joint-q.elf is built on PIL_SIZE_Q (p8_5_q). --full-os, --joint-q-os: the same two images
built with -Os (make PIL_OPT=-Os: build/pil-Os/), the size a product would ship; the -O2 images
are the ones the equality tests and the instruction counts run.
"""
import json
import os
import shutil
import subprocess
import tempfile
from robot_bench import options, run_pil
from robot_bench.errors import call_captured

NAME = "pil-size"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP

GOALS = {"full": (64 * 1024, 16 * 1024), "joint-q": (32 * 1024, 4 * 1024)}


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], capture_output=True, text=True,
                         check=True).stdout
    s = {}
    for ln in out.splitlines():
        w = ln.split()
        if len(w) >= 2 and w[0].startswith(".") and w[1].isdigit():
            s[w[0]] = int(w[1])
    return s


def stack_peak(elf, scenario, build, periods):
    if shutil.which("qemu-system-arm") is None:
        return None, "qemu-system-arm not installed"
    with tempfile.TemporaryDirectory() as d:
        r = call_captured(run_pil.main, ["--build", build, "--scenario", scenario, "--elf", elf,
                                         "--peer", "replay", "--periods", str(periods),
                                         "--out", d, "--timeout", "300"])
        try:
            with open(os.path.join(d, "pil-stats.json")) as f:
                st = json.load(f)["stats"]
            return st["stack_peak"], None
        except (OSError, KeyError, ValueError):
            return None, "run failed: " + (r.stderr.strip().splitlines() or ["?"])[-1]


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("--full", required=True)
    ap.add_argument("--joint-q", required=True)
    ap.add_argument("--full-os")
    ap.add_argument("--joint-q-os")
    ap.add_argument("--four", help="the full image configured for four joints (its RAM: the "
                    "same arrays, the CLIK law's stack)")
    ap.add_argument("--full-scenario", default="scenarios/p8_11_gains_b.ini")
    ap.add_argument("--four-scenario", default="scenarios/p3_22_inverse.ini")
    ap.add_argument("--joint-q-scenario", default="scenarios/p8_5_q.ini")
    options.add_build(ap)
    ap.add_argument("--periods", type=int, default=500)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    rows = []
    print("bare-metal images (mps2-an386, Cortex-M4F; flash = text + rodata + data image, "
          "RAM = data + bss + measured stack peak):")
    print(f"  {'image':<11} {'flash B':>8} {'data B':>7} {'bss B':>6} {'stack peak':>10} "
          f"{'(reserved)':>10} {'RAM B':>7}   goal flash/RAM")
    images = [("full", a.full, a.full_scenario), ("joint-q", a.joint_q, a.joint_q_scenario)]
    if a.four:
        images.insert(1, ("full 4j", a.four, a.four_scenario))
    images += [(n + " -Os", e, sc) for n, e, sc in (("full", a.full_os, a.full_scenario),
                                                     ("joint-q", a.joint_q_os, a.joint_q_scenario)) if e]
    for name, elf, scen in images:
        s = sections(elf)
        flash = s.get(".text", 0) + s.get(".ARM.exidx", 0) + s.get(".data", 0)
        peak, why = stack_peak(elf, scen, a.build, a.periods)
        ram = s.get(".data", 0) + s.get(".bss", 0) + (peak or 0)
        gf, gr = GOALS[name.split()[0]]
        met = "met" if flash <= gf and peak is not None and ram <= gr else "NOT met"
        print(f"  {name:<11} {flash:>8} {s.get('.data', 0):>7} {s.get('.bss', 0):>6} "
              f"{peak if peak is not None else 'n/a':>10} {s.get('.stack', 0):>10} "
              f"{ram if peak is not None else 'n/a':>7}   <= {gf // 1024} KB / <= {gr // 1024} KB: "
              f"{met}" + (f" (stack not measured: {why})" if why else ""))
        rows.append({"image": name, "elf": elf, "scenario": scen, "flash": flash,
                     "data": s.get(".data", 0), "bss": s.get(".bss", 0), "stack_peak": peak,
                     "stack_reserved": s.get(".stack", 0), "ram": ram if peak is not None else None,
                     "goal_flash": gf, "goal_ram": gr})
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0

