/*
 * firmware/app/state_fresh.h - the controller's freshness rule for a received state
 * (docs/faults.md promise 1): which states may feed the watchdog and reach app_step.
 *
 * A state passed E2E in the link layer. It is FRESH when it is newer than the newest state
 * accepted so far, judged by what the sender put in it:
 *   cmd_seq (every transport: the seq of the command the state answers, 32 bits over LCM, 16 bits
 *   over CAN extended by can_codec against the last command sent) must not be older than the
 *   last accepted state's cmd_seq, modulo 2^32: (int32_t)(cmd_seq - last.cmd_seq) >= 0;
 *   and then
 *     seq_from_sender != 0 (LCM: seq is the simulator's period index): seq newer, modulo 2^32,
 *       (a state with the same cmd_seq and a newer seq is a newer measurement: a real-time
 *       simulator answers on its own tick, so it may answer one command twice);
 *     seq_from_sender == 0 (CAN: the receiver numbers the states itself, so seq says nothing):
 *       cmd_seq strictly newer, or the same cmd_seq and a send stamp t_send_ns at least
 *       STATE_FRESH_MIN_DT_NS (half a period) newer than the last accepted state's: the
 *       real-time simulator answers the same command again on its next tick when a command was
 *       lost, and that state is a newer measurement. A CAN state delayed by 13..15 states passes
 *       the 4-bit E2E counter (mod 16); its cmd_seq is behind, or equal with an older stamp, and
 *       this rule stops it. The stamp is the 16-bit microsecond part of AUX0, extended by
 *       can_codec against the receiver's clock: exact while the one-way delay is below 65.5 ms
 *       (a state stuck longer than that, with the same cmd_seq as the newest one, would need
 *       65 ms without any newer command accepted: the watchdog's N periods are far shorter).
 * Also rejected, when have_sent: a cmd_seq newer than the last command sent (answers a command
 * that does not exist yet: only a corrupted frame that passed the CRC can carry it); this bounds
 * what such a frame can do to the rule above (it cannot lock out the genuine states).
 * A state whose cmd_seq is UINT32_MAX (the simulator had no command yet) is older than command 0
 * by the modulo rule, so the first answer is fresh.
 *
 * Pure function, no state, O(1). Cannot fail (NULL last or st: not fresh, state_fresh_null).
 */
#ifndef FIRMWARE_APP_STATE_FRESH_H
#define FIRMWARE_APP_STATE_FRESH_H

#include <stdint.h>

#include "msgs/wire.h"

typedef enum {
    state_fresh_yes = 0,        /* newer: use it, feed the watchdog */
    state_fresh_old_seq = 1,    /* same or older seq (sender's seq) */
    state_fresh_old_cmd = 2,    /* cmd_seq older than the last accepted */
    state_fresh_future_cmd = 3, /* cmd_seq newer than the last command sent */
    state_fresh_null = 4,
    state_fresh_old_stamp = 5   /* CAN: same cmd_seq, send stamp not half a period newer */
} state_fresh_t;

/** Half a 1 ms period: the smallest send-stamp step that makes a CAN state with the same cmd_seq
 * a newer measurement. */
#define STATE_FRESH_MIN_DT_NS 500000u

/* have_last: 0 before any state was accepted (then only the future-command check applies);
 * last: the newest accepted state; st: the candidate; seq_from_sender: see above;
 * have_sent / last_cmd_sent: the seq of the last command sent, if any. */
state_fresh_t state_fresh_check(int have_last, const wire_state_t *last, const wire_state_t *st,
                                int seq_from_sender, int have_sent, uint32_t last_cmd_sent);

#endif /* FIRMWARE_APP_STATE_FRESH_H */
