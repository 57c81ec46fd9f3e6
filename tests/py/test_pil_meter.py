"""The mcu/ rows' arithmetic (robot_bench.pil_meter) on the M lines of a recorded metered run
(build/pil/p8_12-meter.elf, 300 lockstep periods against host_sim serve, 2026-12-24): no QEMU,
< 1 s.

Bounds and why:
- closure: the whole's clocks equal the sum of every part's, EXACT (0 clocks). The meter's
  readings are SysTick counts, each exact to one count (40 instructions); the parts are
  consecutive intervals between the same readings and the handlers' bodies, so an interval lost
  or counted twice moves the difference by at least one count. A part changed by one count
  fails it (checked below, so the check can fail).
- the rows: the parts' instructions per period sum to the whole's within one SysTick count over
  the run (40 / 300 instructions per period: the resolution of the run's total), and the marks'
  cost is removed from the main loop's parts only (the handlers' readings are inside their
  bodies): each such part is (clocks x 40 - visits x mark) / periods to float rounding (1e-9).
- the load: sum / 168,000 x 100 (168 MHz, 1 kHz, one instruction per cycle), to float rounding.
"""

import pytest

from robot_bench import pil_meter, pil_records

RECORDED = """I scenario=p8_12 mode=lockstep profile=bench periods=300 watchdog=3 ctl=6 arith=0 clk_overhead=0 cpu_hz=25000000
M mcu_periods=300 mcu_whole=288435 mcu_sleeps=24279 mcu_cal_clocks=1690 mcu_cal_marks=1024
M mcu_wait=85026 mcu_wait_visits=24696
M mcu_slcan_rx=96860 mcu_slcan_rx_visits=25591
M mcu_can_rx=28119 mcu_can_rx_visits=1196
M mcu_cycle=9885 mcu_cycle_visits=600
M mcu_can_tx=10883 mcu_can_tx_visits=300
M mcu_slcan_tx=18551 mcu_slcan_tx_visits=300
M mcu_records=11689 mcu_records_visits=300
M mcu_isr_uart_rx=22405 mcu_isr_uart_rx_visits=25052
M mcu_isr_uart_tx=4961 mcu_isr_uart_tx_visits=13200
M mcu_isr_tick=56 mcu_isr_tick_visits=584
S status=0 cycles=300 states_rx=300 fresh=300 stale=0 held=0 watchdog_events=0 fault_bits=0 e2e_rejected=0 resends=0
"""


@pytest.fixture
def stats(tmp_path):
    p = tmp_path / "records.txt"
    p.write_text(RECORDED)
    _, _, st = pil_records.parse(str(p))
    return st


def test_closure_is_exact_and_a_one_count_loss_shows(stats):
    assert pil_meter.closure_clocks(stats) == 0
    stats["mcu_can_rx"] -= 1  # one count lost from a part
    assert pil_meter.closure_clocks(stats) == 1


def test_parts_sum_to_the_whole_within_one_count_over_the_run(stats):
    by_part, summary = pil_meter.parts(stats)
    n = stats["mcu_periods"]
    assert set(by_part) == set(pil_meter.MAIN_PARTS + pil_meter.ISR_PARTS)
    assert abs(summary["instr_mean"] - summary["whole"]) <= 40.0 / n
    mark = 1690 * 40.0 / 1024
    assert summary["mark_instr"] == pytest.approx(mark, rel=1e-12)
    assert by_part["cycle"][0] == pytest.approx((9885 * 40.0 - 600 * mark) / n, abs=1e-9)
    assert by_part["isr_uart_rx"][0] == pytest.approx(22405 * 40.0 / n, abs=1e-9)
    assert by_part["slcan_rx"][1] == pytest.approx(25591 / n, abs=1e-12)
    assert summary["load_pct"] == pytest.approx(100.0 * summary["instr_mean"] / 168000.0, rel=1e-12)
    rec = by_part["records"][0]
    assert summary["load_pct_no_records"] == pytest.approx(
        100.0 * (summary["instr_mean"] - rec) / 168000.0, rel=1e-12)


def test_rows_guard_only_the_parts_that_repeat(stats):
    rows = pil_meter.profile_rows("can2", stats, lambda rid, sec, v, note=None: {
        "id": rid, "values": v}, "s")
    keys = {r["id"].split("/")[-1]: set(r["values"]) for r in rows}
    for p in pil_meter.VARIABLE:
        assert "instr" not in keys[p] and "instr_mean" in keys[p]
    for p in ("slcan_rx", "can_rx", "cycle", "can_tx", "slcan_tx", "isr_uart_tx"):
        assert "instr" in keys[p]
    assert "instr" not in keys["sum"]  # the sum holds the variable parts: printed, not judged


def test_missing_meter_lines_raise(tmp_path):
    p = tmp_path / "records.txt"
    p.write_text(RECORDED.split("M ")[0])
    _, _, st = pil_records.parse(str(p))
    with pytest.raises(KeyError):
        pil_meter.parts(st)
