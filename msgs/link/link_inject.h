/*
 * msgs/link/link_inject.h - fault injection on the send path of a link, one mechanism
 * for both transports.
 *
 * The injector sits between a backend's encoder and its transmit call: link_lcm.c hands it each
 * encoded message (one unit), link_socketcan.c each frame of a message (a state: 4 units, a
 * command: 2), AFTER E2E protection, so a dropped unit consumes its alive counter exactly as a
 * lost one would. The owner attaches it with link_set_inject() and says per message whether an
 * event may start (link_inject_t.may_inject): host_sim serve on the plant's link (states), the
 * controller on its link (commands). Status and timing messages are never injected.
 *
 * Per message: if may_inject and no cooldown is running, one uniform draw picks at most one event
 * (kind k with probability p[k], sum <= 1), and a second draw picks the unit it hits (CAN: which
 * of the 4 frames). After every event `cooldown` messages are sent clean, so that each event has
 * one unambiguous classification at the receiver (docs/faults.md has the table). Kinds:
 *   corrupt      1, 2 or 3 distinct random bits flipped (equally likely). LCM: bits after the
 *                8-byte type fingerprint (so LCM still decodes it and the CRC-32 catches it);
 *                CAN: any of the 64 data bits (CRC byte and counter included).
 *   drop         the unit is not sent (its counter is consumed).
 *   repeat       the unit is sent twice in a row (a stale counter: delta 0).
 *   reorder      the unit is held and sent after every unit of the NEXT message (counted then).
 *   delay        the unit is held and sent after every unit of the delay_msgs-th newer message
 *                (D = delay_msgs, 2..30, default 3; counted then): "delayed by D whole periods"
 *                at one message per period. reorder is the same with D = 1. The receiver sees its
 *                E2E counter step by -D (mod M: 15 on LCM and CAN Profile 1, 16 on CAN
 *                Profile 2): wrong_sequence for D mod M in 1..M-4, repeated for D mod M = 0,
 *                and ACCEPTED (ok / ok_some_lost, delta M - D mod M <= 3) for D mod M in
 *                M-3..M-1: then only the message's own sequence number can tell
 *                it is stale (controller: state_fresh.h; plant: host_sim serve's newer-seq rule).
 *   truncate     CAN only: sent with a random dlc 0..7 (the bytes beyond it not sent).
 *   unknown_id   CAN only: sent under the id of node 3 (not in msgs/robot.dbc), so the receiver's
 *                filter drops it and its own id misses one frame.
 *   wrong_node   CAN only: sent under the same frame's id of the other node (node 1 <-> 2): it
 *                passes the receiver's filter and fails the CRC, whose data id is the CAN id.
 *                A CAN FD frame (msgs/can_fd_codec.h) has no node: it is sent under the id of
 *                the same kind for the next joint count, which the receiver takes for another
 *                count's frame and drops as not its own (a valid CRC there: wrong_joints).
 * CAN FD links (a count other than 2, or #auth=): a message is one frame, so one unit; corrupt
 * flips bits anywhere in the frame's len bytes (an authenticated frame's MAC too), truncate
 * sends 0..7 of its bytes. An authenticated frame's change is never counted undetectable: its
 * MAC refuses it (but with probability 2^-48), whether or not its CRC still matches.
 * CAN-only kinds on an LCM link are refused by link_set_inject (returns -1).
 *
 * Undetectable events (counted, never hidden): a CAN corrupt/truncate/wrong_node unit whose
 * E2E CRC still matches (e2e_frame_crc_ok with the frame's profile). Profile 2 (CRC-8H2F, the
 * default) detects every 1-3 bit corruption; under Profile 1 (CRC-8 J1850, HD 3 here) ~0.44 % of
 * 3-bit patterns pass; a truncated frame passes an 8-bit CRC with ~1/256 in either. Tests that
 * expect exact receiver counts use a fixed seed and check that `undetectable` is 0.
 *
 * Memory: caller-owned, no allocation; not thread-safe (one per link). Cost per unit: constant.
 */
#ifndef MSGS_LINK_LINK_INJECT_H
#define MSGS_LINK_LINK_INJECT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/** Largest unit (an encoded LCM state is ~70 bytes; a CAN frame 8, a CAN FD frame up to 64). */
#define LINK_INJECT_MAX_UNIT 256u

/** delay: the unit is sent after this many newer messages, default and range. */
/** Clean messages after every event unless configured otherwise ([faults] inject_cooldown). */
#define LINK_INJECT_COOLDOWN_DEFAULT 4u
#define LINK_INJECT_DELAY_DEFAULT 3u
#define LINK_INJECT_DELAY_MIN 2u
#define LINK_INJECT_DELAY_MAX 30u

typedef enum {
    link_inj_corrupt = 0,
    link_inj_drop,
    link_inj_repeat,
    link_inj_reorder,
    link_inj_truncate,   /* CAN only */
    link_inj_unknown_id, /* CAN only */
    link_inj_wrong_node, /* CAN only */
    link_inj_delay,      /* both links; after the CAN-only kinds so their indices stay */
    LINK_INJ_KINDS
} link_inj_kind_t;

/** One unit on the wire: an LCM message (id unused) or a CAN frame (id 11 bits, len = dlc). */
typedef struct {
    uint32_t id;
    uint16_t len;
    uint8_t e2e_profile;                  /**< 0: LCM unit; else the e2e_profile_t of a CAN frame
                                               (data id = id) */
    uint8_t data[LINK_INJECT_MAX_UNIT];
} link_inject_unit_t;

/** The backend's transmit call: 0 sent, -1 failed (the backend counts its own errors). */
typedef int (*link_inject_emit_t)(void *ctx, const link_inject_unit_t *unit);

typedef struct {
    /* configuration (link_inject_init) */
    double p[LINK_INJ_KINDS];     /**< probability per message, each in [0, 0.2] */
    unsigned cooldown;            /**< clean messages after each event (after a delay: after
                                       the late unit went out, i.e. delay_msgs + cooldown) */
    unsigned delay_msgs;          /**< delay: newer messages before the late unit (2..30) */
    /* set by the owner before each send */
    int may_inject;               /**< 1: an event may start with this message */
    /* counters (never cleared) */
    uint64_t count[LINK_INJ_KINDS]; /**< events completed, per kind */
    uint64_t corrupt_bits[3];     /**< corrupt events with 1, 2, 3 bits flipped */
    uint64_t undetectable;        /**< CAN corrupt/truncate/wrong_node whose E2E CRC still matches */
    uint64_t published;           /**< units handed to the transmit call (repeats twice) */
    uint64_t emit_errors;         /**< transmit calls that failed */
    /* internal */
    uint64_t rng;
    unsigned cool_left;
    int ev;                       /* event of the current message, -1 none */
    unsigned ev_unit, unit_ix;
    int held;                     /* a reorder or delay unit is held */
    int held_kind;                /* link_inj_reorder or link_inj_delay */
    unsigned held_need;           /* messages to begin before it goes out (1 or delay_msgs) */
    unsigned held_msgs;           /* messages begun since it was held */
    link_inject_unit_t held_unit;
} link_inject_t;

/** Name of a kind ("corrupt", ..., "wrong_node"), or "?" out of range. */
const char *link_inject_kind_name(int kind);

/** 1 if the kind needs a CAN link (truncate, unknown_id, wrong_node). */
int link_inject_kind_can_only(int kind);

/**
 * Parse "KIND:P[,KIND:P...]" (KIND a name above, P in [0, 0.2], sum of P <= 1) into p[]
 * (kinds not named are left unchanged). Returns 0, or -1 with a one-line reason in err (pieces of
 * the spec it echoes are escaped with scenario_file_escape: no control character reaches err).
 * The delay D is not part of the spec: link_inject_set_delay (--inject-delay, inject_delay_msgs).
 */
int link_inject_parse(const char *spec, double p[LINK_INJ_KINDS], char *err, size_t err_len);

/** Set up with probabilities, PRNG seed and cooldown (messages). Counters at 0, delay_msgs
 *  LINK_INJECT_DELAY_DEFAULT. Cannot fail. */
void link_inject_init(link_inject_t *self, const double p[LINK_INJ_KINDS], uint64_t seed,
                      unsigned cooldown);

/** Set the delay D of the delay kind (before the first message). Returns 0, or -1 (unchanged)
 *  if D is outside [LINK_INJECT_DELAY_MIN, LINK_INJECT_DELAY_MAX]. */
int link_inject_set_delay(link_inject_t *self, unsigned delay_msgs);

/** 1 if any probability of a CAN-only kind is > 0. */
int link_inject_uses_can_only(const link_inject_t *self);

/* ---- backend side: one message = begin, put every unit in order, end. ---- */

/** Start a message of n_units (>= 1): decides its event (uses may_inject). */
void link_inject_begin(link_inject_t *self, unsigned n_units);

/** One unit of the current message: applies the event if it hits this unit; emits 0..2 units.
 *  Returns 0, or -1 if a transmit call failed. */
int link_inject_put(link_inject_t *self, const link_inject_unit_t *unit, link_inject_emit_t emit,
                    void *ctx);

/** End of the message: emits a unit held by a reorder (the PREVIOUS message's) or a delay (the
 *  delay_msgs-th message before this one), after this one's units: the event completes and is
 *  counted. Returns 0, or -1 if the transmit failed. */
int link_inject_end(link_inject_t *self, link_inject_emit_t emit, void *ctx);

/** Emit a held unit now (end of a run: sent, not counted as a reorder or delay). 0, or -1 on
 *  failure. */
int link_inject_flush(link_inject_t *self, link_inject_emit_t emit, void *ctx);

/**
 * Write the injector's counters as one JSON object (no newline), the "inject" object of
 * sim-stats.json and controller-stats.json (same shape in both):
 *   {"enabled": B, "unit": "message"|"frame", "delay_msgs": D, "published": N, "emit_errors": N,
 *    "undetectable": N, "corrupt_bits": [N1, N2, N3], "corrupt": N, ..., "delay": N}
 * (one count per kind, by link_inject_kind_name). self NULL: injection off (enabled false, every
 * count 0, delay_msgs 0). can: the unit is a CAN frame. Host code (stdio); the caller checks the
 * stream's error state.
 */
void link_inject_write_json(FILE *f, const link_inject_t *self, int can);

#endif /* MSGS_LINK_LINK_INJECT_H */
