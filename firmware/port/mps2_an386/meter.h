/*
 * firmware/port/mps2_an386/meter.h - the bare-metal image's whole period by part, in the metered
 * image only (PIL_METER 1: build/pil/<scenario>-meter.elf, `robot-bench pil --meter`): every
 * clock of the metered span goes to exactly one part, the interrupt handlers' bodies to theirs
 * (board_meter_t), the sleeps (WFI) to none.
 *
 * The image marks where each part begins (meter_to); the clocks since the last mark, less the
 * handlers' and the sleeps' in between (board_meter_now: one reading with interrupts masked),
 * go to the part that was running. Under QEMU -icount shift=0 one clock is 40 executed
 * instructions (board.h); every reading is exact to one clock and the sums telescope, so the
 * whole (the span less its sleeps) is exact to one clock, and a part's total to one clock per
 * visit (its readings' phases differ from visit to visit, so its mean per period is far closer).
 *
 * A mark costs instructions of its own (a call and one reading), split between the part it ends
 * and the one it starts: meter_calibrate measures one mark's whole cost (METER_CAL_MARKS marks in
 * a loop), and each part's visits are counted, so a reader removes visits x the mark's cost from
 * each part (robot-bench bench's mcu/ rows do). The image built without PIL_METER has none of
 * this: meter_to is an empty inline function, meter_t one byte, the handlers unchanged.
 *
 * State: one caller-owned meter_t (in main.c's pil_t); no file-scope state.
 */
#ifndef FIRMWARE_PORT_MPS2_AN386_METER_H
#define FIRMWARE_PORT_MPS2_AN386_METER_H

#include <stdint.h>

#include "firmware/port/mps2_an386/board.h"

/* The main loop's parts (the handlers' are board.h's board_isr_*). */
typedef enum {
    meter_wait,     /* the lockstep wait's polling: loop checks, empty ring reads, wake-ups */
    meter_slcan_rx, /* the receive ring read and SLCAN line parsing (and adapter answers) */
    meter_can_rx,   /* the frame layer: codec, E2E check, freshness, the state offered; CANopen:
                       the master's PDO/heartbeat receipt, its tick, the state assembled */
    meter_cycle,    /* cycle_step: the cycle runtime, app_step and the law (and drive faults) */
    meter_can_tx,   /* the command's encoding with E2E; CANopen: RPDOs and SYNC */
    meter_slcan_tx, /* the command's SLCAN lines into the transmit ring */
    meter_records,  /* the R line on the record channel */
    meter_n_parts
} meter_part_t;

#define METER_CAL_MARKS 1024u /* marks of meter_calibrate */

#if PIL_METER
typedef struct {
    uint8_t part;                  /* meter_part_t running now */
    board_meter_now_t last;        /* the reading of the last mark */
    uint64_t whole;                /* the span's clocks less its sleeps */
    uint64_t clocks[meter_n_parts];
    uint32_t visits[meter_n_parts];
    uint32_t isr0[board_isr_n];    /* board_meter_t's at meter_start */
    uint32_t isr_entries0[board_isr_n];
    uint32_t sleeps0;
    uint32_t cal_clocks;           /* meter_calibrate: clocks of METER_CAL_MARKS marks */
} meter_t;

/* The metered span's figures (meter_stop): the handlers' clocks and entries, the sleeps. */
typedef struct {
    uint64_t whole;
    uint32_t isr[board_isr_n];
    uint32_t isr_entries[board_isr_n];
    uint32_t sleeps;
} meter_span_t;

/* Zeroed; METER_CAL_MARKS marks back to back into cal_clocks (about 5 x 10^4 instructions).
 * Cannot fail. */
void meter_init(meter_t *self);

/* Starts the metered span in part p: the parts' sums and the handlers' counts from here. */
void meter_start(meter_t *self, meter_part_t p);

/* Part p begins (the mark); returns the part that was running (to resume it). */
meter_part_t meter_mark(meter_t *self, meter_part_t p);

/* Ends the span (the running part's last clocks) into *out. */
void meter_stop(meter_t *self, meter_span_t *out);

/* The part names of the M lines (mcu_<name>=...). */
const char *meter_part_name(meter_part_t p);
const char *meter_isr_name(unsigned k);

static inline meter_part_t meter_to(meter_t *self, meter_part_t p)
{
    return meter_mark(self, p);
}
static inline meter_part_t meter_part(const meter_t *self)
{
    return (meter_part_t)self->part;
}
#else
typedef struct {
    uint8_t unused;
} meter_t;
static inline meter_part_t meter_to(meter_t *self, meter_part_t p)
{
    (void)self;
    return p;
}
static inline meter_part_t meter_part(const meter_t *self)
{
    (void)self;
    return meter_wait;
}
static inline void meter_init(meter_t *self)
{
    (void)self;
}
static inline void meter_start(meter_t *self, meter_part_t p)
{
    (void)self;
    (void)p;
}
#endif

#endif /* FIRMWARE_PORT_MPS2_AN386_METER_H */
