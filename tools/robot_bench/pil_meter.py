"""The bare-metal image's whole period by part (`make bench` mcu/ rows): the metered image
(build/pil/<scenario>-meter.elf, firmware/port/mps2_an386/meter.h) in QEMU -icount shift=0,
lockstep against host_sim serve, its records' M lines turned into instructions per period.

Rows mcu/<profile>/<part> for PROFILES (the bench's own classic frames of two joints, the CAN FD
lines of four, the CANopen master of two CiA 402 drives):
  instr (or instr_mean)  Thumb-2 instructions per period in the part, the meter's marks removed
                         (visits x one mark's cost, calibrated in the image over
                         mcu_cal_marks marks); parts whose count depends on how QEMU delivers
                         the bytes (the wake-ups of the lockstep wait, the receive handler's
                         entries, the polled record UART) carry instr_mean, which the regression
                         guard does not judge; the others repeat within about 1 % between runs
  visits                 the part's entries per period (handlers: their interrupts)
mcu/<profile>/sum: instr_mean = the parts' sum, whole = the span's instructions (first cycle to
end, the sleeps out, the marks removed), load_pct = sum / 168,000 x 100 (a 168 MHz Cortex-M4F at
1 kHz, one instruction per cycle, no flash wait states: QEMU models neither timing),
load_pct_no_records = the same without the records (the bench's own channel, no product has it),
idle_instr = 168,000 - sum, mark_instr = one mark's cost, closure_clocks = the whole's clocks less
the parts' (0: closure_clocks).
One SysTick count is 40 instructions (25 MHz counter, one instruction per virtual ns); every
reading is exact to one count, the sums telescope, so the whole is exact to one count over the
run and the parts to one count per visit, their means per period far closer.
"""
import os

from robot_bench.errors import call_captured
from robot_bench import pil_records, run_pil

INSTR_PER_CLOCK = 40.0        # QEMU -icount shift=0 on the 25 MHz SysTick counter
BUDGET_INSTR = 168000.0       # one 1 ms period of a 168 MHz Cortex-M4F, one instruction per cycle
MAIN_PARTS = ("wait", "slcan_rx", "can_rx", "cycle", "can_tx", "slcan_tx", "records")
ISR_PARTS = ("isr_uart_rx", "isr_uart_tx", "isr_tick")
# parts whose count follows QEMU's delivery of the bytes, not the code (instr_mean, not guarded)
VARIABLE = {"wait", "records", "isr_uart_rx", "isr_tick"}
# profile: (scenario, run_pil transport, parts also variable there)
PROFILES = {"can2": ("scenarios/p8_12.ini", "slcan", set()),
            "canfd4": ("scenarios/p3_22_inverse.ini", "slcan", set()),
            # the drives' heartbeats come on the host's clock: their lines vary the SLCAN parts
            "canopen": ("scenarios/p8_12.ini", "canopen+slcan",
                        {"can_rx", "slcan_rx", "slcan_tx", "isr_uart_tx"})}


def closure_clocks(stats):
    """The whole's clocks less every part's (the loop's and the handlers'): 0 when the meter
    lost no interval and counted none twice. Each reading is exact to one clock, so anything
    else is a fault of the accounting, never of the resolution."""
    return stats["mcu_whole"] - sum(stats[f"mcu_{p}"] for p in MAIN_PARTS + ISR_PARTS)


def parts(stats):
    """{part: (instructions per period, visits per period)} and the sum row's values from a
    metered run's stats (pil_records.parse: mcu_* keys). Raises KeyError without them."""
    n = stats["mcu_periods"]
    mark = stats["mcu_cal_clocks"] * INSTR_PER_CLOCK / stats["mcu_cal_marks"]
    out, marks = {}, 0
    for p in MAIN_PARTS + ISR_PARTS:
        visits = stats[f"mcu_{p}_visits"]
        instr = stats[f"mcu_{p}"] * INSTR_PER_CLOCK
        if p in MAIN_PARTS:  # the handlers' readings are inside their bodies: no mark
            instr -= visits * mark
            marks += visits
        out[p] = (instr / n, visits / n)
    total = sum(v for v, _ in out.values())
    whole = (stats["mcu_whole"] * INSTR_PER_CLOCK - marks * mark) / n
    rec = out["records"][0]
    summary = {"instr_mean": total, "whole": whole, "load_pct": 100.0 * total / BUDGET_INSTR,
               "load_pct_no_records": 100.0 * (total - rec) / BUDGET_INSTR,
               "idle_instr": BUDGET_INSTR - total, "mark_instr": mark, "periods": n,
               "closure_clocks": closure_clocks(stats)}
    return out, summary


def profile_rows(profile, stats, row, section):
    """The rows of one profile from its stats (row: bench.row)."""
    scen, _, variable = PROFILES[profile]
    by_part, summary = parts(stats)
    rows = []
    for p, (instr, visits) in by_part.items():
        key = "instr_mean" if p in VARIABLE | variable else "instr"
        rows.append(row(f"mcu/{profile}/{p}", section, {key: instr, "visits": visits},
                        note="emulated: instruction count, not time"))
        rows[-1]["scenario"] = scen
    rows.append(row(f"mcu/{profile}/sum", section, summary,
                    note="load: 1 instruction per cycle, no flash wait states (QEMU models neither)"))
    rows[-1]["scenario"] = scen
    return rows


def bench_rows(b, quick, work, row, run):
    """mcu/<profile>/<part> of every profile: builds the metered images, runs each (300 periods
    quick, else 2000) against host_sim serve. row, run: bench.row and bench.run."""
    periods = 300 if quick else 2000
    section = "whole period by part (Cortex-M4F, QEMU)"
    rows = []
    for profile, (scen, transport, _) in PROFILES.items():
        name = os.path.basename(scen)[:-4]
        out = os.path.join(work, f"mcu-{profile}")
        r = run(["make", "--no-print-directory", f"BUILD={b}", f"{b}/pil/{name}-meter.elf",
                 f"{b}/bin/host_sim"], timeout=900)
        if r.returncode == 0:
            r = call_captured(run_pil.main, ["--build", b, "--scenario", scen, "--meter",
                                             "--transport", transport, "--periods", str(periods),
                                             "--out", out, "--timeout", "600"])
        try:
            _, _, stats = pil_records.parse(os.path.join(out, "records.txt"))
            rows += profile_rows(profile, stats, row, section)
        except (OSError, KeyError, ZeroDivisionError):
            why = ((r.stdout + r.stderr).strip()[-150:] or "failed")
            rows.append(row(f"mcu/{profile}/sum", section, not_measured=f"{scen}: {why}"))
    return rows
