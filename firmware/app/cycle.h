/*
 * firmware/app/cycle.h - the controller's per-period runtime: what turns the control application
 * (app.h) into a controller. Every port (the Linux process, a bare-metal image) and every
 * in-process loop (tools/harness, the loop fault campaign) drives this one module; none keeps a
 * copy of its rules.
 *
 * Clock-free and transport-free: time enters only as period counts given by the caller, and the
 * link only as the states it delivers (after its E2E check) and the command it is handed.
 *
 * Use, per control period:
 *   1. cycle_offer_state() for every state that passed E2E since the previous step (any number
 *      of calls, also between steps: a real-time port's answer window after it sent a command);
 *   2. cycle_step() once, with how many periods passed since the previous step (1, or
 *      1 + skipped after a late wake-up) and whether an explicit clear was requested;
 *   3. send the command cycle_step() wrote and record what it reported (cycle_rec_t).
 * A port that waits instead of stepping (lockstep: no state answered the command within its
 * resend time) reports each such wait with cycle_idle(), which may trip the watchdog.
 *
 * Freshness (cycle_offer_state): state_fresh.h's rule, with cfg.seq_from_sender selecting the
 * transport's variant (1: LCM, wire_state_t.seq is the sender's period index; 0: CAN, the
 * receiver numbers the states, so only cmd_seq and the send stamp tell a delayed state). A state
 * taken before any command was sent answers no command: the first state after the first send is
 * judged as if no state had been accepted. Only a fresh state is kept, feeds the watchdog and
 * reaches app_step; the others are counted (err.stale_states, of which err.future_states answered
 * a command not sent yet).
 *
 * Watchdog: missed = periods since the last fresh state. A step after a fresh state sets
 * missed = 0; otherwise, and in cycle_idle, missed += periods (saturating at UINT32_MAX).
 * missed >= cfg.watchdog_periods (N) latches APP_FAULT_WATCHDOG (app_watchdog_expired) BEFORE
 * the period's app_step, so the command of that period is already zero: the first zero command
 * leaves exactly N periods after the last period that had a fresh state. One latch is one event
 * (err.watchdog_events); it stays latched until an explicit clear.
 * Clear (in.clear): after the period's watchdog accounting, app_clear_fault, missed = 0, and the
 * app restarts from the newest state (bumpless: app_step on it, not app_step_held).
 * Step: app_step with the newest state if no step has used it yet (none at all yet: NULL, the
 * app outputs mode off), else app_step_held (the velocity is held, app.h).
 *
 * Second master (cycle_foreign_cmds, before the period's cycle_step): the link's running count of
 * commands on this controller's own command channel or ids that it did not send. When it grows,
 * APP_FAULT_SECOND_MASTER latches (the period's command is already zero), counted once per latch in
 * err.second_master_events (it stays latched until a clear), every such command in
 * err.foreign_cmds.
 * Second plant (cycle_foreign_states, before the period's cycle_step, and the plant's own flag):
 * the link's running count of states that no plant, or a second one, sent (two different states
 * for one sequence number or E2E counter, a second ordered state stream; link_stats_t), and any
 * fresh state carrying WIRE_STATE_FOREIGN (the plant heard a state on its channel that it did not
 * send: its echo check). Either latches APP_FAULT_SECOND_PLANT (the command of the period is zero,
 * as for the second master; the flag's latch happens in the next cycle_step, before app_step),
 * counted once per latch in err.second_plant_events, every such state in err.foreign_states,
 * every flagged fresh state in err.plant_foreign. A clear while the plant still flags re-latches
 * (the plant holds the flag WIRE_FOREIGN_HOLD periods after the last foreign state it heard).
 * Drive faults (cycle_drive_faults, before the period's cycle_step): the link's running count of
 * fault events its drives reported (link_stats_t.drive_faults: over CANopen a drive's statusword
 * in fault, an EMCY, a lost heartbeat, a drive that left NMT operational). When it grows,
 * APP_FAULT_DRIVE latches (the period's command is already zero), counted once per latch in
 * err.drive_fault_events, every event in err.drive_faults. A clear (in.clear) also sets
 * WIRE_CMD_FLAG_CLEAR_FAULT in that period's command: the link's request to reset the drives'
 * (and the plant's) faults.
 * Plant status (cycle_offer_state): every fresh state's WIRE_STATE_* bits are read and counted:
 * err.plant_cmd_stale (the plant judged our command stale or missing and safed itself),
 * err.plant_brake, err.plant_fault, and err.plant_safe_events (runs of fresh states with
 * WIRE_STATE_CMD_STALE that begin after a state without it: the plant safed itself).
 *
 * Ownership: one caller-owned cycle_t per controller, next to the one app_t it drives (passed to
 * each call, never stored). No heap, no stdio, no globals. Cost: O(1) per call plus the app's
 * step. Nothing here can fail: NULL arguments make a call do nothing (cycle_offer_state returns
 * state_fresh_null).
 */
#ifndef FIRMWARE_APP_CYCLE_H
#define FIRMWARE_APP_CYCLE_H

#include <stdint.h>

#include "firmware/app/app.h"
#include "firmware/app/state_fresh.h"
#include "msgs/wire.h"

#define CYCLE_NO_SEQ UINT32_MAX        /* no state yet (cycle_rec_t.state_seq) */
#define CYCLE_WATCHDOG_DEFAULT 3u      /* N when the configuration gives 0 */
#define CYCLE_WATCHDOG_MAX 10000u      /* largest N accepted; larger values are clamped */

typedef struct {
    uint32_t watchdog_periods;  /* N, periods, 1..CYCLE_WATCHDOG_MAX (0: CYCLE_WATCHDOG_DEFAULT) */
    uint8_t seq_from_sender;    /* freshness variant: 1 LCM, 0 CAN (above) */
} cycle_cfg_t;

/* What the port tells a step. */
typedef struct {
    uint32_t period;            /* the app's period index (trajectory time / T_s), skipped ones
                                   included */
    uint32_t periods_elapsed;   /* periods since the previous step, >= 1 (0 is taken as 1) */
    uint8_t clear;              /* 1: an explicit fault clear was requested */
} cycle_in_t;

/* What a step did: the application's columns of the controller's log. */
typedef struct {
    uint32_t period;            /* in.period */
    uint32_t cmd_seq;           /* seq of the command written */
    uint32_t state_seq;         /* seq of the newest fresh state, CYCLE_NO_SEQ none */
    uint32_t missed;            /* periods since the last fresh state, after this step */
    uint32_t fault_bits;        /* app fault bits after the step */
    uint8_t fresh;              /* a fresh state arrived since the previous step */
    uint8_t held;               /* 1: app_step_held (no new state to step on) */
    uint8_t tripped;            /* 1: the watchdog latched in this period */
    uint8_t cleared;            /* 1: the clear of in.clear was applied */
    uint8_t n_joints;           /* the app's joints: the entries below that are set */
    float q_d_rad[APP_MAX_JOINTS];  /* the app's monitor after the step (app_monitor_t) */
    float q_rad[APP_MAX_JOINTS];
    float qd_rad_s[APP_MAX_JOINTS];
    float u[APP_MAX_JOINTS];        /* the command written */
    uint8_t mode[APP_MAX_JOINTS];
    float task_d[APP_TASK_MAX];     /* the monitor's task-space view (app_monitor_t task_*) */
    float task[APP_TASK_MAX];
    float task_e[APP_TASK_MAX];
    float task_dist_m;
    uint8_t task_status;
} cycle_rec_t;

/* Counters since cycle_init; never cleared (saturating at UINT32_MAX). */
typedef struct {
    uint32_t states_offered;    /* cycle_offer_state calls with a state */
    uint32_t fresh_states;
    uint32_t stale_states;      /* offered, not fresh (state_fresh.h) */
    uint32_t future_states;     /* ... of which answered a command not sent yet */
    uint32_t watchdog_events;   /* latches of the watchdog */
    uint32_t clears;            /* clears applied */
    uint32_t held_steps;        /* steps with app_step_held */
    uint32_t foreign_cmds;      /* commands another sender put on our channel */
    uint32_t second_master_events; /* latches of APP_FAULT_SECOND_MASTER */
    uint32_t foreign_states;    /* states from a second plant the link counted */
    uint32_t plant_foreign;     /* fresh states with WIRE_STATE_FOREIGN */
    uint32_t second_plant_events; /* latches of APP_FAULT_SECOND_PLANT */
    uint32_t plant_cmd_stale;   /* fresh states with WIRE_STATE_CMD_STALE */
    uint32_t plant_brake;       /* ... with WIRE_STATE_BRAKE */
    uint32_t plant_fault;       /* ... with WIRE_STATE_FAULT */
    uint32_t plant_safe_events; /* runs of WIRE_STATE_CMD_STALE after a state without it */
    uint32_t drive_faults;      /* fault events the link's drives reported */
    uint32_t drive_fault_events; /* latches of APP_FAULT_DRIVE */
} cycle_err_t;

typedef struct {
    cycle_cfg_t cfg;
    wire_state_t state;         /* the newest fresh state (valid when have_state) */
    uint8_t have_state;
    uint8_t state_unused;       /* no step has used state yet */
    uint8_t state_before_cmd;   /* state was accepted before any command was sent */
    uint8_t fresh_since_step;
    uint8_t have_sent;          /* a command was written: last_cmd_seq is valid */
    uint32_t last_cmd_seq;
    uint32_t foreign_seen;      /* in.foreign_cmds at the previous step */
    uint32_t foreign_states_seen; /* cycle_foreign_states' total at the previous call */
    uint32_t drive_faults_seen; /* cycle_drive_faults' total at the previous call */
    uint8_t plant_flag_pending; /* a fresh state carried WIRE_STATE_FOREIGN since the last step */
    uint8_t plant_was_stale;    /* the previous fresh state had WIRE_STATE_CMD_STALE */
    uint32_t missed;
    uint32_t steps;             /* cycle_step calls */
    int64_t first_trip_step;    /* steps before the first watchdog latch, -1 none */
    cycle_err_t err;
} cycle_t;

/* Sets up self from cfg (copied; N clamped into 1..CYCLE_WATCHDOG_MAX, 0 -> default). */
void cycle_init(cycle_t *self, const cycle_cfg_t *cfg);

/* A state that passed E2E. Returns state_fresh_yes when it is fresh (kept), else why not. */
state_fresh_t cycle_offer_state(cycle_t *self, const wire_state_t *st);

/* periods (>= 1; 0 is taken as 1) passed without a step and without a fresh state: missed grows
 * and the watchdog may latch. Returns 1 when it latched in this call, else 0. */
int cycle_idle(cycle_t *self, app_t *app, uint32_t periods);

/* One control period (above): writes the command to send into *cmd (t_send_ns 0: the port stamps
 * it) and what happened into *rec (may be NULL). */
void cycle_step(cycle_t *self, app_t *app, const cycle_in_t *in, wire_cmd_t *cmd, cycle_rec_t *rec);

/* total: the link's running count of commands it did not send (link_stats_t.foreign_cmds).
 * When it grew since the previous call: latches APP_FAULT_SECOND_MASTER (above). Returns 1 when
 * it latched now, else 0. */
int cycle_foreign_cmds(cycle_t *self, app_t *app, uint32_t total);

/* total: the link's running count of states from a second plant (link_stats_t.conflicting_states
 * + interleaved). When it grew since the previous call: latches APP_FAULT_SECOND_PLANT (above).
 * Returns 1 when it latched now, else 0. */
int cycle_foreign_states(cycle_t *self, app_t *app, uint32_t total);

/* total: the link's running count of drive fault events (link_stats_t.drive_faults). When it
 * grew since the previous call: latches APP_FAULT_DRIVE (above). Returns 1 when it latched now,
 * else 0. */
int cycle_drive_faults(cycle_t *self, app_t *app, uint32_t total);

/* The newest fresh state, NULL before the first. */
const wire_state_t *cycle_state(const cycle_t *self);

#endif /* FIRMWARE_APP_CYCLE_H */
