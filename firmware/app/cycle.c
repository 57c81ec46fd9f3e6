/* cycle.c - the controller's per-period runtime; see cycle.h. */
#include "firmware/app/cycle.h"

#include <stddef.h>
#include <string.h>

static uint32_t add_sat(uint32_t a, uint32_t b)
{
    return (a > UINT32_MAX - b) ? UINT32_MAX : a + b;
}

static void inc_sat(uint32_t *c)
{
    *c = add_sat(*c, 1u);
}

void cycle_init(cycle_t *self, const cycle_cfg_t *cfg)
{
    if (self == NULL || cfg == NULL) {
        return;
    }
    memset(self, 0, sizeof *self);
    self->cfg = *cfg;
    if (self->cfg.watchdog_periods == 0u) {
        self->cfg.watchdog_periods = CYCLE_WATCHDOG_DEFAULT;
    } else if (self->cfg.watchdog_periods > CYCLE_WATCHDOG_MAX) {
        self->cfg.watchdog_periods = CYCLE_WATCHDOG_MAX;
    }
    self->first_trip_step = -1;
}

/* The plant's own view, read from a fresh state's status bits. */
static void count_plant_status(cycle_t *self, uint16_t status)
{
    const uint8_t stale = (status & WIRE_STATE_CMD_STALE) != 0u;
    if (stale) {
        inc_sat(&self->err.plant_cmd_stale);
        if (!self->plant_was_stale && self->err.fresh_states > 1u) {
            inc_sat(&self->err.plant_safe_events);
        }
    }
    if ((status & WIRE_STATE_BRAKE) != 0u) {
        inc_sat(&self->err.plant_brake);
    }
    if ((status & WIRE_STATE_FAULT) != 0u) {
        inc_sat(&self->err.plant_fault);
    }
    if ((status & WIRE_STATE_FOREIGN) != 0u) {
        inc_sat(&self->err.plant_foreign);
        self->plant_flag_pending = 1u;
    }
    self->plant_was_stale = stale;
}

state_fresh_t cycle_offer_state(cycle_t *self, const wire_state_t *st)
{
    if (self == NULL || st == NULL) {
        return state_fresh_null;
    }
    inc_sat(&self->err.states_offered);
    /* A state accepted before the first command answers none: judged as if none was accepted. */
    const state_fresh_t f =
        state_fresh_check(self->have_state && !self->state_before_cmd, &self->state, st,
                          self->cfg.seq_from_sender, self->have_sent, self->last_cmd_seq);
    if (f != state_fresh_yes) {
        inc_sat(&self->err.stale_states);
        if (f == state_fresh_future_cmd) {
            inc_sat(&self->err.future_states);
        }
        return f;
    }
    inc_sat(&self->err.fresh_states);
    count_plant_status(self, st->status);
    self->state = *st;
    self->have_state = 1u;
    self->state_unused = 1u;
    self->state_before_cmd = (uint8_t)!self->have_sent;
    self->fresh_since_step = 1u;
    return f;
}

/* Latches bit unless it is latched already; one count in *events per latch. 1 when latched now. */
static int latch_once(app_t *app, uint32_t bit, uint32_t *events)
{
    if ((app->fault_bits & bit) != 0u) {
        return 0;
    }
    app_latch_fault(app, bit);
    inc_sat(events);
    return 1;
}

/* A link's running count total of foreign messages or drive faults (seen: its value at the
 * previous call): when it grew, the growth goes into *count and bit latches (latch_once). 1 when latched now. */
static int foreign_grew(app_t *app, uint32_t total, uint32_t *seen, uint32_t *count,
                        uint32_t bit, uint32_t *events)
{
    if (total == *seen) {
        return 0;
    }
    *count = add_sat(*count, total - *seen);
    *seen = total;
    return latch_once(app, bit, events);
}

/* missed grows by periods; latches the watchdog at N. Returns 1 when it latched now. */
static int watchdog_miss(cycle_t *self, app_t *app, uint32_t periods)
{
    self->missed = add_sat(self->missed, periods == 0u ? 1u : periods);
    if (self->missed < self->cfg.watchdog_periods || (app->fault_bits & APP_FAULT_WATCHDOG) != 0u) {
        return 0;
    }
    app_watchdog_expired(app);
    inc_sat(&self->err.watchdog_events);
    if (self->first_trip_step < 0) {
        self->first_trip_step = (int64_t)self->steps;
    }
    return 1;
}

int cycle_idle(cycle_t *self, app_t *app, uint32_t periods)
{
    if (self == NULL || app == NULL) {
        return 0;
    }
    return watchdog_miss(self, app, periods);
}

void cycle_step(cycle_t *self, app_t *app, const cycle_in_t *in, wire_cmd_t *cmd, cycle_rec_t *rec)
{
    if (self == NULL || app == NULL || in == NULL || cmd == NULL) {
        return;
    }
    const uint8_t fresh = self->fresh_since_step;
    self->fresh_since_step = 0u;
    int tripped = 0;
    if (fresh) {
        self->missed = 0u;
    } else {
        tripped = watchdog_miss(self, app, in->periods_elapsed);
    }
    if (in->clear) {
        app_clear_fault(app);
        self->missed = 0u;
        inc_sat(&self->err.clears);
        self->state_unused = self->have_state; /* restart from the newest state */
    }
    if (self->plant_flag_pending) {
        self->plant_flag_pending = 0u;
        (void)latch_once(app, APP_FAULT_SECOND_PLANT, &self->err.second_plant_events);
    }
    const int held = self->have_state && !self->state_unused;
    if (held) {
        app_step_held(app, in->period, cmd);
        inc_sat(&self->err.held_steps);
    } else {
        app_step(app, self->have_state ? &self->state : NULL, in->period, cmd);
        self->state_unused = 0u;
    }
    if (in->clear) {
        cmd->flags |= WIRE_CMD_FLAG_CLEAR_FAULT; /* the drives' (and the plant's) faults too */
    }
    self->have_sent = 1u;
    self->last_cmd_seq = cmd->seq;
    self->steps = add_sat(self->steps, 1u);
    if (rec == NULL) {
        return;
    }
    rec->period = in->period;
    rec->cmd_seq = cmd->seq;
    rec->state_seq = self->have_state ? self->state.seq : CYCLE_NO_SEQ;
    rec->missed = self->missed;
    rec->fault_bits = app->fault_bits;
    rec->fresh = fresh;
    rec->held = (uint8_t)held;
    rec->tripped = (uint8_t)tripped;
    rec->cleared = in->clear ? 1u : 0u;
    rec->n_joints = app->cfg.n_joints;
    for (unsigned i = 0; i < APP_TASK_MAX; ++i) {
        rec->task_d[i] = app->mon.task_d[i];
        rec->task[i] = app->mon.task[i];
        rec->task_e[i] = app->mon.task_e[i];
    }
    rec->task_dist_m = app->mon.task_dist_m;
    rec->task_status = app->mon.task_status;
    for (unsigned j = 0; j < app->cfg.n_joints && j < APP_MAX_JOINTS; ++j) {
        rec->q_d_rad[j] = app->mon.q_d_rad[j];
        rec->q_rad[j] = app->mon.q_rad[j];
        rec->qd_rad_s[j] = app->mon.qd_rad_s[j];
        rec->u[j] = cmd->u[j];
        rec->mode[j] = cmd->mode[j];
    }
}

int cycle_foreign_cmds(cycle_t *self, app_t *app, uint32_t total)
{
    if (self == NULL || app == NULL) {
        return 0;
    }
    return foreign_grew(app, total, &self->foreign_seen, &self->err.foreign_cmds,
                        APP_FAULT_SECOND_MASTER, &self->err.second_master_events);
}

int cycle_foreign_states(cycle_t *self, app_t *app, uint32_t total)
{
    if (self == NULL || app == NULL) {
        return 0;
    }
    return foreign_grew(app, total, &self->foreign_states_seen, &self->err.foreign_states,
                        APP_FAULT_SECOND_PLANT, &self->err.second_plant_events);
}

int cycle_drive_faults(cycle_t *self, app_t *app, uint32_t total)
{
    if (self == NULL || app == NULL) {
        return 0;
    }
    return foreign_grew(app, total, &self->drive_faults_seen, &self->err.drive_faults,
                        APP_FAULT_DRIVE, &self->err.drive_fault_events);
}

const wire_state_t *cycle_state(const cycle_t *self)
{
    return (self != NULL && self->have_state) ? &self->state : NULL;
}
