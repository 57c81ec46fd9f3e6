/* msgs/seq_guard.c - see seq_guard.h. */
#include "msgs/seq_guard.h"

#include <stddef.h>

void seq_guard_init(seq_guard_t *self, const seq_guard_cfg_t *cfg)
{
    unsigned i;
    self->cfg = *cfg;
    if (self->cfg.window == 0u) {
        self->cfg.window = 1u;
    }
    for (i = 0u; i < (unsigned)SEQ_GUARD_RESULT_COUNT; i++) {
        self->count[i] = 0u;
    }
    self->interleaved = 0u;
    seq_guard_reset(self);
}

void seq_guard_reset(seq_guard_t *self)
{
    self->last = 0u;
    self->t_last = 0u;
    self->sent_last = 0u;
    self->cand = 0u;
    self->cand_n = 0u;
    self->have = 0u;
    self->have_other = 0u;
    self->other = 0u;
}

static seq_guard_result_t adopt(seq_guard_t *self, uint32_t v, uint64_t now, uint64_t sent,
                                 seq_guard_result_t r)
{
    self->last = v;
    self->t_last = now;
    self->sent_last = sent;
    self->cand_n = 0u;
    self->have = 1u;
    return r;
}

/* An out-of-window value: extends or restarts the candidate run; adopted once the run is
 * sync_n + 1 long and the reference quiet. */
static seq_guard_result_t candidate(seq_guard_t *self, uint32_t v, uint64_t now, uint64_t sent,
                                    seq_guard_result_t r)
{
    const uint32_t step = v - self->cand;
    const uint32_t other_step = v - self->other;
    const int quiet = now >= self->t_last && now - self->t_last >= self->cfg.quiet;
    if (self->have_other && other_step >= 1u && other_step <= self->cfg.window && !quiet) {
        self->interleaved++;
    }
    self->other = v;
    self->have_other = 1u;
    if (self->cand_n > 0u && step >= 1u && step <= self->cfg.window) {
        self->cand_n = self->cand_n < UINT32_MAX ? self->cand_n + 1u : UINT32_MAX;
    } else {
        self->cand_n = 1u;
    }
    self->cand = v;
    /* a run sent before the reference's last value is older traffic (a replay), never a
     * restart: with both stamps known it is not adopted */
    const int older = sent != 0u && self->sent_last != 0u && sent <= self->sent_last;
    if (self->cand_n > self->cfg.sync_n && quiet && !older) {
        return adopt(self, v, now, sent, seq_guard_resync);
    }
    return r;
}

seq_guard_result_t seq_guard_update(seq_guard_t *self, uint32_t v, uint64_t now)
{
    return seq_guard_update_sent(self, v, now, 0u);
}

seq_guard_result_t seq_guard_update_sent(seq_guard_t *self, uint32_t v, uint64_t now, uint64_t sent)
{
    seq_guard_result_t r;
    if (!self->have) {
        r = adopt(self, v, now, sent, seq_guard_initial);
    } else {
        const uint32_t delta = v - self->last;
        if (delta == 0u) {
            r = seq_guard_repeated;
        } else if (delta <= self->cfg.window) {
            r = adopt(self, v, now, sent, seq_guard_new);
        } else {
            r = candidate(self, v, now, sent, delta >= 0x80000000u ? seq_guard_old : seq_guard_jump);
        }
    }
    self->count[r]++;
    return r;
}

int seq_guard_usable(seq_guard_result_t r)
{
    return r == seq_guard_initial || r == seq_guard_new || r == seq_guard_resync;
}

uint32_t seq_guard_last(const seq_guard_t *self)
{
    return self->last;
}

const char *seq_guard_name(seq_guard_result_t r)
{
    switch (r) {
    case seq_guard_initial: return "initial";
    case seq_guard_new: return "new";
    case seq_guard_repeated: return "repeated";
    case seq_guard_old: return "old";
    case seq_guard_jump: return "jump";
    case seq_guard_resync: return "resync";
    default: return "?";
    }
}
