/*
 * msgs/seq_guard.h - a receiver's freshness window on a 32-bit sequence number that one message
 * cannot steer (in the spirit of the AUTOSAR E2E state machine's valid and invalid windows, and
 * of SecOC's freshness check).
 *
 * Pure C99: no heap, no stdio, no OS, no mutable globals; cross-compiles for the firmware. Time
 * enters only as a caller-chosen monotonic count `now` (ns for a link, periods for a latch).
 *
 * One update per received value v, delta = (v - last) mod 2^32, last = the newest adopted value:
 *   initial   the first value since init: adopted.
 *   new       1 <= delta <= window: adopted; a pending candidate run is forgotten (the stream
 *             that owns the reference is alive).
 *   repeated  delta == 0: not adopted.
 *   old       delta >= 2^31 (behind), and jump: window < delta < 2^31 (too far ahead). Neither is
 *             adopted. Each such value extends a candidate run when it follows the previous
 *             candidate by 1..window, else starts a new run of length 1.
 *   resync    a candidate run reaches sync_n + 1 values (the first one plus sync_n consecutive
 *             confirmations) AND the reference has been silent for at least quiet (now minus the
 *             time of the last adopted value): the value is adopted as the new reference.
 * So a restart of the genuine sender (its numbers begin again anywhere, and the old stream has
 * stopped) is adopted on its (sync_n + 1)-th message, at the earliest quiet after the old
 * stream's last message: sync_n messages are dropped. A single forged or replayed value, or any
 * number of them while the genuine stream keeps arriving more often than quiet, is never
 * adopted: each genuine value (new) forgets the run, and the reference is never quiet.
 *
 * Second stream: an out-of-window value that follows the previous out-of-window value by
 * 1..window while the reference is not quiet is counted in interleaved (another sender with its
 * own ordered numbers, e.g. a second master), whatever genuine values came in between.
 * Usable data: initial, new and resync (seq_guard_usable). Counters per result, never cleared.
 * Cost: O(1), a few integer operations. Cannot fail.
 */
#ifndef MSGS_SEQ_GUARD_H
#define MSGS_SEQ_GUARD_H

#include <stdint.h>

typedef enum {
    seq_guard_initial = 0,
    seq_guard_new = 1,
    seq_guard_repeated = 2,
    seq_guard_old = 3,
    seq_guard_jump = 4,
    seq_guard_resync = 5
} seq_guard_result_t;
#define SEQ_GUARD_RESULT_COUNT 6

typedef struct {
    uint32_t window;   /**< largest accepted step ahead, >= 1 (0 acts as 1), < 2^31 */
    uint32_t sync_n;   /**< confirmations a candidate run needs beyond its first value */
    uint64_t quiet;    /**< silence of the reference needed before a run is adopted (caller's
                            time unit) */
} seq_guard_cfg_t;

/* Internal fields: use the functions below. */
typedef struct {
    seq_guard_cfg_t cfg;
    uint32_t last;      /* the adopted reference (valid when have) */
    uint64_t t_last;    /* now of the last adopted value */
    uint64_t sent_last; /* the sender's stamp of the last adopted value, 0: unknown */
    uint32_t cand;      /* the last value of the candidate run (valid when cand_n > 0) */
    uint32_t cand_n;    /* values in the candidate run, 0: none */
    uint8_t have;
    uint8_t have_other;
    uint32_t other;     /* the last out-of-window value */
    uint32_t interleaved; /* out-of-window values continuing the previous one (above) */
    uint32_t count[SEQ_GUARD_RESULT_COUNT]; /* per result; wrap at 2^32 */
} seq_guard_t;

/** Start waiting for a first value; counts at 0. cfg is copied (window 0 -> 1). */
void seq_guard_init(seq_guard_t *self, const seq_guard_cfg_t *cfg);

/** Wait for a first value again (counts kept). */
void seq_guard_reset(seq_guard_t *self);

/** Judge value v received at now (above), update the state, count it. */
seq_guard_result_t seq_guard_update(seq_guard_t *self, uint32_t v, uint64_t now);

/** The same with the sender's send stamp of v (sent, the sender's clock; 0: unknown): a candidate
 *  run is not adopted when its stamp is not newer than that of the last adopted value, so a
 *  replayed run of old messages is never adopted, even after the genuine stream went quiet for
 *  longer than quiet; a restarted sender's messages are sent later and are. */
seq_guard_result_t seq_guard_update_sent(seq_guard_t *self, uint32_t v, uint64_t now, uint64_t sent);
/** 1 for initial, new and resync, else 0. */
int seq_guard_usable(seq_guard_result_t r);

/** The adopted reference; meaningless before the first value. */
uint32_t seq_guard_last(const seq_guard_t *self);

/** Short name ("new", "jump", ...); "?" for an invalid value. */
const char *seq_guard_name(seq_guard_result_t r);

#endif /* MSGS_SEQ_GUARD_H */
