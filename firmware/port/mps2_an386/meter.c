/* firmware/port/mps2_an386/meter.c - the whole period by part (meter.h); empty without
 * PIL_METER. */
#include "firmware/port/mps2_an386/meter.h"

#include <string.h>

#if PIL_METER
/* The clocks awake since the last mark, less the handlers' that ran while awake, to the running
 * part; the whole takes them all, with the handlers' inside the sleeps. */
static void charge(meter_t *self)
{
    board_meter_now_t now;
    board_meter_take(&now);
    const uint32_t isr_awake = (now.isr_total - self->last.isr_total) -
                               (now.isr_asleep - self->last.isr_asleep);
    self->clocks[self->part] += now.awake - isr_awake;
    self->whole += now.awake + (now.isr_asleep - self->last.isr_asleep);
    self->last = now;
}

meter_part_t meter_mark(meter_t *self, meter_part_t p)
{
    const meter_part_t prev = (meter_part_t)self->part;
    charge(self);
    self->visits[p]++;
    self->part = (uint8_t)p;
    return prev;
}

void meter_init(meter_t *self)
{
    memset(self, 0, sizeof *self);
    board_meter_take(&self->last);
    for (unsigned k = 0u; k < METER_CAL_MARKS / 2u; ++k) {
        (void)meter_mark(self, meter_slcan_rx);
        (void)meter_mark(self, meter_wait);
    }
    board_meter_now_t end;
    board_meter_take(&end);
    /* each mark's interval is awake and short; the handlers that ran are not the marks' */
    self->cal_clocks = (uint32_t)(self->clocks[meter_slcan_rx] + self->clocks[meter_wait]) +
                       end.awake - ((end.isr_total - self->last.isr_total) -
                                    (end.isr_asleep - self->last.isr_asleep));
}

void meter_start(meter_t *self, meter_part_t p)
{
    const board_meter_t *bm = board_meter();
    const uint32_t cal = self->cal_clocks;
    memset(self, 0, sizeof *self);
    self->cal_clocks = cal;
    board_meter_take(&self->last);
    for (unsigned k = 0u; k < board_isr_n; ++k) {
        self->isr0[k] = bm->isr[k];
        self->isr_entries0[k] = bm->isr_entries[k];
    }
    self->sleeps0 = bm->sleeps;
    self->part = (uint8_t)p;
    self->visits[p] = 1u;
}

void meter_stop(meter_t *self, meter_span_t *out)
{
    charge(self);
    const board_meter_t *bm = board_meter();
    out->whole = self->whole;
    for (unsigned k = 0u; k < board_isr_n; ++k) {
        out->isr[k] = bm->isr[k] - self->isr0[k];
        out->isr_entries[k] = bm->isr_entries[k] - self->isr_entries0[k];
    }
    out->sleeps = bm->sleeps - self->sleeps0;
}

const char *meter_part_name(meter_part_t p)
{
    static const char *const names[meter_n_parts] = {"wait", "slcan_rx", "can_rx", "cycle",
                                                     "can_tx", "slcan_tx", "records"};
    return (unsigned)p < meter_n_parts ? names[p] : "?";
}

const char *meter_isr_name(unsigned k)
{
    static const char *const names[board_isr_n] = {"isr_uart_rx", "isr_uart_tx", "isr_tick"};
    return k < board_isr_n ? names[k] : "?";
}
#else
typedef int meter_c_is_empty_without_pil_meter; /* ISO C: a translation unit declares something */
#endif
