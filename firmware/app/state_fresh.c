/* state_fresh.c - see state_fresh.h. */
#include "firmware/app/state_fresh.h"

#include <stddef.h>

/* b - a as a signed distance modulo 2^32, without an implementation-defined cast. */
static int64_t seq_delta(uint32_t b, uint32_t a)
{
    const uint32_t d = b - a;
    return (d <= (uint32_t)INT32_MAX) ? (int64_t)d : (int64_t)d - 4294967296LL;
}

state_fresh_t state_fresh_check(int have_last, const wire_state_t *last, const wire_state_t *st,
                                int seq_from_sender, int have_sent, uint32_t last_cmd_sent)
{
    if (st == NULL || (have_last && last == NULL)) {
        return state_fresh_null;
    }
    if (have_sent && seq_delta(st->cmd_seq, last_cmd_sent) > 0) {
        return state_fresh_future_cmd;
    }
    if (!have_last) {
        return state_fresh_yes;
    }
    const int64_t dc = seq_delta(st->cmd_seq, last->cmd_seq);
    if (dc < 0) {
        return state_fresh_old_cmd;
    }
    if (!seq_from_sender && dc == 0 &&
        !(st->t_send_ns >= last->t_send_ns && st->t_send_ns - last->t_send_ns >= STATE_FRESH_MIN_DT_NS)) {
        return state_fresh_old_stamp;
    }
    if (seq_from_sender && seq_delta(st->seq, last->seq) <= 0) {
        return state_fresh_old_seq;
    }
    return state_fresh_yes;
}
