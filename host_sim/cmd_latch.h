/* cmd_latch.h - the simulator's per-period command logic: which received command the plant
 * applies, when the plant is safed, and the status bits of the state that answers.
 *
 * `host_sim serve` (host_sim/serve.h, both modes) and the loop fault campaign
 * (tools/faults/loop_campaign.c) drive it; the caller owns the transport and the clock. Time
 * enters only as counts of 1 ms periods.
 *
 * Commands are offered one by one, each one that passed E2E (cmd_latch_offer), and judged by
 * their seq modulo 2^32 against the newest one latched so far:
 *   new       the first command, or seq newer: (seq - newest.seq) mod 2^32 in [1, 2^31 - 1].
 *             It becomes the newest (latched: zero-order hold until the next new one).
 *   repeated  the same seq. Not latched again (lockstep: the controller lost the answer, the
 *             caller sends it again without stepping).
 *   stale     seq older: (seq - newest.seq) mod 2^32 in [2^31, 2^32 - 1] (a late command that
 *             passed E2E), or too far ahead: beyond CMD_LATCH_WINDOW (counted also in jumps).
 *             Neither latched nor answered.
 * The judgement is msgs/seq_guard.h's, on the latch's own clock of periods (one per period of
 * cmd_latch_step, one per cmd_latch_apply): an out-of-window seq is adopted (new) only as the
 * (CMD_LATCH_SYNC_N + 1)-th of a consecutive run once no command was latched for
 * CMD_LATCH_QUIET_PERIODS (a restarted controller); a single forged seq + 10^6 is never adopted.
 * An out-of-window offer that follows the previous out-of-window one by 1..CMD_LATCH_WINDOW
 * while commands are still being latched (seq_guard's interleaved: the reference not quiet) is a second, interleaved command stream: counted in interleaved (a second master).
 *
 * Two ways to turn the newest command into the plant's input, one per mode of serve (a caller
 * uses one of them):
 *   cmd_latch_apply  lockstep: once per new command; no watchdog.
 *   cmd_latch_step   realtime: once per period, with the watchdog: the periods since the last
 *                    new command count up (saturating at UINT32_MAX); when they reach
 *                    watchdog_periods, or before any command, the plant is SAFE.
 * The input comes from host_sim/plant_wire.h: plant_wire_input (the range check: a rejected
 * command is counted in plant->err.cmd_rejected and gives the safe input) or, when safe,
 * plant_wire_input_off. The status bits returned are those of the state that answers:
 *   apply and step: WIRE_STATE_BRAKE when the command carries WIRE_CMD_FLAG_BRAKE or was
 *          rejected; step when safe: WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE.
 *
 * Counters (cmd_latch_counts, never cleared but by _reset): received (every offer), repeated,
 * stale, safe_periods (periods stepped while safe) and safe_events (runs of safe periods that
 * begin after a command was latched: the safe run before the first command is not an event).
 *
 * No clock, no I/O, no heap, no statics. Every function is O(1): a few integer operations, plus
 * plant_wire_input's check of each actuator. None can fail; a NULL self or argument is a
 * caller's bug and is not checked.
 */
#ifndef HOST_SIM_CMD_LATCH_H
#define HOST_SIM_CMD_LATCH_H

#include <stdint.h>

#include "host_sim/plant.h"
#include "msgs/seq_guard.h"
#include "msgs/wire.h"

/** Largest seq step ahead taken as new; farther is a jump (stale until confirmed). */
#define CMD_LATCH_WINDOW 1000u
/** Confirmations an out-of-window run needs beyond its first command. */
#define CMD_LATCH_SYNC_N 3u
/** Periods without a latched command before an out-of-window run may be adopted. */
#define CMD_LATCH_QUIET_PERIODS 100u

/** The cmd_seq of a state sent before any command (what cmd_latch_answer_seq returns then). */
#define CMD_LATCH_NO_SEQ UINT32_MAX

typedef enum {
    cmd_latch_new = 0,      /* latched: the newest command now */
    cmd_latch_repeated = 1, /* same seq as the newest: not latched again */
    cmd_latch_stale = 2     /* older than the newest: not latched, not to be answered */
} cmd_latch_offer_t;

typedef struct {
    uint64_t received;      /* commands offered */
    uint64_t repeated;
    uint64_t stale;
    uint64_t jumps;         /* ... of the stale: too far ahead */
    uint64_t interleaved;   /* out-of-window offers in a run while commands were latched */
    uint64_t safe_periods;  /* periods of cmd_latch_step that were safe */
    uint64_t safe_events;   /* safe runs that began after a command */
} cmd_latch_counts_t;

/* Internal fields: use the functions below. */
typedef struct {
    uint32_t watchdog_periods;
    int have_cmd;
    int fresh;                  /* a new command since the last cmd_latch_step */
    int safe;                   /* the last cmd_latch_step's decision */
    uint32_t periods_without_new;
    wire_cmd_t cmd;             /* the newest command */
    seq_guard_t guard;          /* the seq window, on the clock below */
    uint64_t now_periods;       /* periods stepped or applied since _reset */
    cmd_latch_counts_t counts;
} cmd_latch_t;

/* watchdog_periods: N, the periods without a new command after which cmd_latch_step safes the
 * plant (serve's --watchdog-periods); 0 acts as 1. Then as _reset. */
void cmd_latch_init(cmd_latch_t *self, uint32_t watchdog_periods);

/* Forgets the command and clears the counters; keeps watchdog_periods. Until the next new
 * command cmd_latch_step is safe (without counting a safe event). */
void cmd_latch_reset(cmd_latch_t *self);

/* Offers one received command (copied when new). Counts it; returns what it was (above). */
cmd_latch_offer_t cmd_latch_offer(cmd_latch_t *self, const wire_cmd_t *cmd);

/* Lockstep: the newest command -> *in (plant_wire_input on plant). Returns WIRE_STATE_BRAKE when
 * it carries WIRE_CMD_FLAG_BRAKE or was rejected, else 0. Before any command: *in the safe input,
 * returns WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE. Touches no watchdog state nor counter. */
uint16_t cmd_latch_apply(cmd_latch_t *self, plant_t *plant, plant_input_t *in);

/* Realtime: one step of periods_elapsed periods (>= 1; 0 acts as 1) since the previous step.
 * Periods without a new command: 0 if a new command was offered since the previous step, else
 * the previous count + periods_elapsed (saturating). Safe = no command yet, or that count >=
 * watchdog_periods: *in = plant_wire_input_off, counts.safe_periods += periods_elapsed, a safe
 * event counted when the previous step was not safe and a command was latched; returns
 * WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE. Else *in = plant_wire_input of the newest command;
 * returns WIRE_STATE_BRAKE if it carries WIRE_CMD_FLAG_BRAKE or was rejected, else 0. The input holds for all periods_elapsed periods. */
uint16_t cmd_latch_step(cmd_latch_t *self, uint32_t periods_elapsed, plant_t *plant,
                        plant_input_t *in);

/* 1 once a command was latched (since _init/_reset), else 0. */
int cmd_latch_have_cmd(const cmd_latch_t *self);

/* The seq of the newest command (the cmd_seq of the state that answers), CMD_LATCH_NO_SEQ
 * before any. */
uint32_t cmd_latch_answer_seq(const cmd_latch_t *self);

/* The last cmd_latch_step's decision: 1 safe, 0 not (0 before the first step). */
int cmd_latch_is_safe(const cmd_latch_t *self);

/* Periods without a new command, as counted by the last cmd_latch_step (0 before it). */
uint32_t cmd_latch_periods_without_new(const cmd_latch_t *self);

/* The counters. */
const cmd_latch_counts_t *cmd_latch_counts(const cmd_latch_t *self);

#endif /* HOST_SIM_CMD_LATCH_H */
