/* cmd_latch.c - the simulator's per-period command logic (see cmd_latch.h). */
#include "host_sim/cmd_latch.h"

#include <string.h>

#include "host_sim/plant_wire.h"

void cmd_latch_init(cmd_latch_t *self, uint32_t watchdog_periods)
{
    memset(self, 0, sizeof *self);
    self->watchdog_periods = watchdog_periods > 0u ? watchdog_periods : 1u;
    cmd_latch_reset(self);
}

void cmd_latch_reset(cmd_latch_t *self)
{
    const uint32_t n = self->watchdog_periods;
    const seq_guard_cfg_t g = {CMD_LATCH_WINDOW, CMD_LATCH_SYNC_N, CMD_LATCH_QUIET_PERIODS};
    memset(self, 0, sizeof *self);
    self->watchdog_periods = n;
    seq_guard_init(&self->guard, &g);
}

cmd_latch_offer_t cmd_latch_offer(cmd_latch_t *self, const wire_cmd_t *cmd)
{
    self->counts.received++;
    const seq_guard_result_t g =
        seq_guard_update_sent(&self->guard, cmd->seq, self->now_periods, cmd->t_send_ns);
    if (g == seq_guard_repeated) {
        self->counts.repeated++;
        return cmd_latch_repeated;
    }
    if (!seq_guard_usable(g)) {
        self->counts.stale++;
        self->counts.jumps += g == seq_guard_jump;
        self->counts.interleaved = self->guard.interleaved;
        return cmd_latch_stale;
    }
    self->cmd = *cmd;
    self->have_cmd = 1;
    self->fresh = 1;
    return cmd_latch_new;
}

/* The newest command through the range check: BRAKE when it asks for the brakes or is refused. */
static uint16_t apply_cmd(const cmd_latch_t *self, plant_t *plant, plant_input_t *in)
{
    const int rejected = plant_wire_input(plant, &self->cmd, in);
    return (uint16_t)((rejected || (self->cmd.flags & WIRE_CMD_FLAG_BRAKE) != 0u) ? WIRE_STATE_BRAKE : 0u);
}

uint16_t cmd_latch_apply(cmd_latch_t *self, plant_t *plant, plant_input_t *in)
{
    self->now_periods++;
    if (!self->have_cmd) {
        plant_wire_input_off(in);
        return (uint16_t)(WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE);
    }
    return apply_cmd(self, plant, in);
}

uint16_t cmd_latch_step(cmd_latch_t *self, uint32_t periods_elapsed, plant_t *plant,
                        plant_input_t *in)
{
    const uint32_t dt = periods_elapsed > 0u ? periods_elapsed : 1u;
    self->now_periods += dt;
    if (self->fresh) {
        self->periods_without_new = 0u;
    } else {
        self->periods_without_new = self->periods_without_new > UINT32_MAX - dt
                                        ? UINT32_MAX
                                        : self->periods_without_new + dt;
    }
    self->fresh = 0;
    const int safe = !self->have_cmd || self->periods_without_new >= self->watchdog_periods;
    if (safe && !self->safe && self->have_cmd) {
        self->counts.safe_events++;
    }
    self->safe = safe;
    if (safe) {
        self->counts.safe_periods += dt;
        plant_wire_input_off(in);
        return (uint16_t)(WIRE_STATE_CMD_STALE | WIRE_STATE_BRAKE);
    }
    return apply_cmd(self, plant, in);
}

int cmd_latch_have_cmd(const cmd_latch_t *self)
{
    return self->have_cmd;
}

uint32_t cmd_latch_answer_seq(const cmd_latch_t *self)
{
    return self->have_cmd ? self->cmd.seq : CMD_LATCH_NO_SEQ;
}

int cmd_latch_is_safe(const cmd_latch_t *self)
{
    return self->safe;
}

uint32_t cmd_latch_periods_without_new(const cmd_latch_t *self)
{
    return self->periods_without_new;
}

const cmd_latch_counts_t *cmd_latch_counts(const cmd_latch_t *self)
{
    return &self->counts;
}
