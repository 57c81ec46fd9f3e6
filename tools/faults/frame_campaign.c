/*
 * tools/faults/frame_campaign.c - frame-level fault-injection campaign (docs/faults.md, promise 1).
 *
 *   frame_campaign [--messages N] [--seed S]
 *
 * Four channels, each a real sender and the real receiver path of the wire contract:
 *   can_state  can_codec_state_encode -> 4 frames -> can_codec_state_put   (controller side)
 *   can_cmd    can_codec_cmd_encode   -> 2 frames -> can_codec_cmd_put     (plant side)
 *   lcm_state  link_send_state (lcm://memq://) -> raw LCM bytes -> lcm_publish into the
 *              controller's link -> LCM decode -> link_recv_state (E2E CRC-32 + counter)
 *   lcm_cmd    the same for link_send_cmd / link_recv_cmd
 * N messages per channel (default 10^6). Before an injected message at least one clean message
 * follows the previous injection's effects. Injections (round robin over the kinds):
 *   flip1/flip2/flip3  1..3 distinct random bits of one frame (CAN: its 8 data bytes; LCM: the
 *                      whole encoding, fingerprint included)
 *   multibyte          2..8 random bytes of one frame overwritten with random values
 *   truncate           CAN: dlc 0..7 or 9..15; LCM: a random shorter length
 *   unknown_id         CAN: a random 11-bit id outside the six of msgs/robot.dbc; LCM: random
 *                      bytes of random length on the channel
 *   wrong_node         CAN: the frame sent under another id of the same receiver (masquerade) or
 *                      under node 3's id; LCM: the other message type published on this channel
 *   repeat             one frame (LCM: the message) delivered twice
 *   reorder            a whole message delivered after the next one
 *   delay              a whole message delivered after the next d = 2..30 messages
 *   drop               one frame (LCM: the message) lost
 *   burst              B = 2..40 consecutive whole messages lost
 * "Reaches the control law" = the receiver path returns the message AND it is newer than the
 * last one returned (the controller's freshness rule, firmware/app/state_fresh.h as
 * main.c's take_state calls it: over CAN the state seq is numbered by the receiver, so there the
 * rule is "cmd_seq strictly newer than the last accepted, and not beyond the newest sent").
 * Oracle: every message returned is compared field by field with the message that was sent
 * (identified by its seq / cmd_seq); any difference is "corrupted data reached the law", a
 * genuine but older message is "stale data reached the law".
 * Also: exhaustive 1-, 2- and 3-bit error patterns over the 64 bits of each of the six CAN frame
 * types against the E2E check (a copy of a receiver expecting that frame).
 *
 * Output: "key value" lines (robot-bench faults turns them into the table). Exit 0 when it ran;
 * the judgement is made by robot-bench faults and tests/integration/test_faults_short.sh.
 */
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <fcntl.h>

/* White box: the link's LCM backend, to reach the lcm_t inside a link (lcm_impl_t) so the bytes
 * can be captured after the real sender and published before the real receiver. The archive's
 * link_lcm.o is then not linked (every symbol it defines is defined here). */
#include "msgs/link/link_lcm.c"

#include "firmware/app/state_fresh.h"
#include "msgs/can_codec.h"
#include "msgs/e2e.h"
#include "msgs/link/link.h"
#include "msgs/wire.h"
#include "tests/common/test_rng.h"

#define UNIT_MAX 256u
#define MAX_UNITS_PER_MSG 4u
#define PEND_MAX 256u
#define T0_NS 10000000000ull /* first send time, 10 s (any value > 65.6 ms works) */
#define MAX_DELAY 30u
#define MAX_BURST 40u

/* ------------------------------------------------------------------ messages */
typedef enum { ch_can_state = 0, ch_can_cmd, ch_lcm_state, ch_lcm_cmd, ch_n } ch_kind_t;
static const char *const ch_name[ch_n] = {"can_state", "can_cmd", "lcm_state", "lcm_cmd"};

typedef enum {
    inj_none = 0,
    inj_flip1,
    inj_flip2,
    inj_flip3,
    inj_multibyte,
    inj_truncate,
    inj_unknown_id,
    inj_wrong_node,
    inj_repeat,
    inj_reorder,
    inj_delay,
    inj_drop,
    inj_burst,
    inj_n
} inj_t;
static const char *const inj_name[inj_n] = {"none",     "flip1",      "flip2",      "flip3",
                                            "multibyte", "truncate",  "unknown_id", "wrong_node",
                                            "repeat",   "reorder",    "delay",      "drop",
                                            "burst"};

static uint64_t state_t_send(uint32_t k)
{
    return T0_NS + (uint64_t)k * 1000000u + 300000u;
}

static void make_state(uint32_t k, wire_state_t *s)
{
    memset(s, 0, sizeof *s);
    s->n_joints = WIRE_N_JOINTS;
    s->seq = k;
    s->cmd_seq = k;
    s->t_send_ns = state_t_send(k);
    s->t_cmd_rx_ns = s->t_send_ns - 200000u;
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        const uint32_t c = (k * 7u + j * 1000u) & 0xFFFFu;
        s->enc_gray[j] = (uint16_t)(c ^ (c >> 1));
        s->enc_incr_counts[j] = (int32_t)(k % 1000000u) * 3 - (int32_t)j * 1000;
        s->wheel_counts[j] = -(int32_t)(k % 1000000u) * 5 + (int32_t)j;
        s->force_raw[j] = (int16_t)((int32_t)((k * 13u + j) & 0x7FFFu) - 16384);
    }
    s->status = (uint16_t)((k % 7u) == 0u ? WIRE_STATE_LIMIT : 0u);
}

static void make_cmd(uint32_t k, wire_cmd_t *c)
{
    memset(c, 0, sizeof *c);
    c->n_joints = WIRE_N_JOINTS;
    c->seq = k;
    c->t_send_ns = T0_NS + (uint64_t)k * 1000000u;
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        c->mode[j] = (uint8_t)(1u + ((k >> (4u + j)) & 1u));
        c->u[j] = (float)((int32_t)((k + j * 777u) % 20001u) - 10000) * 0.01f;
    }
    c->flags = (uint8_t)((k % 11u) == 0u ? WIRE_CMD_FLAG_BRAKE : 0u);
}

/* Is the received state the one sent as message k (exact transport: LCM)? Over CAN: the fields
 * the frames carry, with the codec's documented reconstruction (seq not sent, stamps to 1 us). */
static int state_genuine(ch_kind_t ch, const wire_state_t *got, uint32_t *k_out)
{
    wire_state_t want;
    const uint32_t k = got->cmd_seq;
    make_state(k, &want);
    *k_out = k;
    if (ch == ch_lcm_state && (got->seq != want.seq || got->t_cmd_rx_ns != want.t_cmd_rx_ns ||
                               got->t_send_ns != want.t_send_ns)) {
        return 0;
    }
    if (ch == ch_can_state && (got->t_send_ns != want.t_send_ns ||
                               got->t_cmd_rx_ns != want.t_cmd_rx_ns)) {
        return 0; /* both stamps are whole microseconds, so the 1 us transport is exact here */
    }
    if (got->status != want.status) {
        return 0;
    }
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        if (got->enc_gray[j] != want.enc_gray[j] || got->enc_incr_counts[j] != want.enc_incr_counts[j] ||
            got->wheel_counts[j] != want.wheel_counts[j] || got->force_raw[j] != want.force_raw[j]) {
            return 0;
        }
    }
    return 1;
}

static int cmd_genuine(ch_kind_t ch, const wire_cmd_t *got, uint32_t *k_out)
{
    wire_cmd_t want;
    const uint32_t k = got->seq;
    make_cmd(k, &want);
    *k_out = k;
    if (got->t_send_ns != want.t_send_ns || got->flags != want.flags) {
        return 0;
    }
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) {
        if (got->mode[j] != want.mode[j]) {
            return 0;
        }
        if (ch == ch_lcm_cmd) {
            if (memcmp(&got->u[j], &want.u[j], sizeof(float)) != 0) {
                return 0;
            }
        } else if (!(fabsf(got->u[j] - want.u[j]) <= 0.0006f)) {
            /* CAN: u travels in 0.001 units; half an LSB plus float rounding of |u| <= 100 (1e-5)
             * is < 0.0006, while any change of the raw field moves u by >= 0.001. */
            return 0;
        }
    }
    return 1;
}

/* ------------------------------------------------------------------ wire units */
typedef struct {
    uint32_t id;       /* CAN id; LCM: 0 */
    uint16_t len;      /* CAN dlc (may be invalid) / LCM bytes */
    uint8_t data[UNIT_MAX];
    uint32_t k;        /* message it belongs to */
    uint8_t injected;  /* this unit carries the injection */
} unit_t;

typedef struct {
    unit_t u;
    uint32_t release;  /* message step at which it goes on the wire */
} pend_t;

typedef struct {
    uint8_t buf[UNIT_MAX];
    int len;
} capture_t;

static void on_capture(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    capture_t *c = user;
    (void)channel;
    c->len = (rbuf->data_size <= UNIT_MAX) ? (int)rbuf->data_size : -1;
    if (c->len > 0) {
        memcpy(c->buf, rbuf->data, (size_t)c->len);
    }
}

typedef enum { rx_reject = 0, rx_not_ours, rx_incomplete, rx_deliver, rx_stale_drop } rx_res_t;

/* Per injection kind and channel. */
typedef struct {
    uint64_t injected, detected, undetected; /* the injected unit / message */
    uint64_t counter_seen;                   /* drops/bursts: E2E counter evidence */
} inj_stats_t;

typedef struct {
    ch_kind_t ch;
    test_rng_t rng;
    /* CAN */
    can_codec_state_tx_t stx;
    can_codec_state_rx_t srx;
    can_codec_cmd_tx_t ctx;
    can_codec_cmd_rx_t crx;
    /* LCM */
    link_t *tx_link, *rx_link;
    lcm_t *tx_lcm, *rx_lcm;
    capture_t cap;
    capture_t *other_cap; /* the other LCM channel's latest encoding (wrong_node) */
    /* bookkeeping */
    pend_t pend[PEND_MAX];
    unsigned n_pend;
    int have_last;
    uint32_t last_k;           /* last message that reached the law */
    wire_state_t last_state;   /* CAN state channel: the newest accepted state (state_fresh.h) */
    int have_last_state;
    uint32_t sent_k;           /* newest message encoded (= the newest command "sent") */
    uint8_t delayed[64];       /* ring: message k was delayed/reordered */
    uint8_t dropped_pending;   /* a drop/burst happened; judge at the next delivery */
    uint32_t drop_last_k;      /* last_k when it happened */
    inj_t dropped_kind;
    uint8_t counter_evidence;  /* E2E said something was lost since the drop */
    uint64_t step_ns;          /* arrival time of the current step */
    /* results */
    inj_stats_t st[inj_n];
    uint64_t messages, delivered, corrupt_reached, stale_reached, clean_lost;
    uint64_t e2e[E2E_STATUS_COUNT];
    uint64_t decode_fail, not_ours;
    uint8_t msg_injected[64];  /* ring: message k carried an injection */
    uint8_t msg_delivered[64];
} chan_t;

static unsigned encode(chan_t *c, uint32_t k, unit_t out[MAX_UNITS_PER_MSG])
{
    unsigned n = 0;
    if (c->ch == ch_can_state || c->ch == ch_can_cmd) {
        can_codec_frame_t fr[4];
        if (c->ch == ch_can_state) {
            wire_state_t s;
            make_state(k, &s);
            can_codec_state_encode(&c->stx, &s, fr);
            n = CAN_CODEC_STATE_FRAMES;
        } else {
            wire_cmd_t m;
            make_cmd(k, &m);
            can_codec_cmd_encode(&c->ctx, &m, fr);
            n = CAN_CODEC_CMD_FRAMES;
        }
        for (unsigned i = 0; i < n; ++i) {
            memset(&out[i], 0, sizeof out[i]);
            out[i].id = fr[i].id;
            out[i].len = fr[i].dlc;
            memcpy(out[i].data, fr[i].data, 8u);
            out[i].k = k;
        }
        return n;
    }
    c->cap.len = -1;
    if (c->ch == ch_lcm_state) {
        wire_state_t s;
        make_state(k, &s);
        (void)link_send_state(c->tx_link, &s);
    } else {
        wire_cmd_t m;
        make_cmd(k, &m);
        (void)link_send_cmd(c->tx_link, &m);
    }
    while (lcm_handle_timeout(c->tx_lcm, 0) > 0) {
    }
    if (c->cap.len <= 0) {
        fprintf(stderr, "frame_campaign: no LCM capture for message %u\n", (unsigned)k);
        exit(1);
    }
    memset(&out[0], 0, sizeof out[0]);
    out[0].len = (uint16_t)c->cap.len;
    memcpy(out[0].data, c->cap.buf, (size_t)c->cap.len);
    out[0].k = k;
    return 1u;
}

/* Genuine message k reached the law: marked delivered; reported by the receiver as "ok, some lost"
 * while a dropped unit is pending and k skips past the last one delivered, it is evidence that
 * the counter saw the loss. */
static void note_genuine(chan_t *c, uint32_t k, e2e_status_t st)
{
    c->msg_delivered[k % 64u] = 1u;
    if (c->dropped_pending && c->have_last && k > c->last_k + 1u &&
        st == e2e_status_ok_some_lost) {
        c->counter_evidence = 1u;
    }
}

/* One unit onto the receiver. *st gets the E2E status when the receiver classified it. */
static rx_res_t receive(chan_t *c, const unit_t *u, int *st_out)
{
    *st_out = -1;
    if (c->ch == ch_can_state || c->ch == ch_can_cmd) {
        can_codec_frame_t fr;
        e2e_status_t st = e2e_status_ok;
        can_codec_result_t r;
        fr.id = u->id;
        fr.dlc = (uint8_t)u->len;
        memcpy(fr.data, u->data, 8u);
        if (c->ch == ch_can_state) {
            wire_state_t s;
            r = can_codec_state_put(&c->srx, &fr, c->step_ns, &s, &st);
            if (r == can_codec_complete) {
                uint32_t k;
                const int ok = state_genuine(c->ch, &s, &k);
                *st_out = (int)st;
                /* take_state's rule (state_fresh.h; over CAN seq is the receiver's, so cmd_seq
                 * must be strictly newer and not beyond the newest command sent). A corrupted
                 * state stopped here never reaches the law either. */
                if (state_fresh_check(c->have_last_state, &c->last_state, &s, 0, 1, c->sent_k) !=
                    state_fresh_yes) {
                    return rx_stale_drop;
                }
                c->last_state = s;
                c->have_last_state = 1;
                c->delivered++;
                if (!ok) {
                    c->corrupt_reached++;
                } else if (c->have_last && (int32_t)(k - c->last_k) <= 0) {
                    c->stale_reached++;
                    if (c->delayed[k % 64u] != 0u) {
                        c->st[c->delayed[k % 64u]].undetected++;
                    }
                    return rx_deliver; /* used by the law; last_k stays the newest */
                }
                if (ok) {
                    note_genuine(c, k, st);
                    c->last_k = k;
                }
                c->have_last = 1;
                return rx_deliver;
            }
        } else {
            wire_cmd_t m;
            r = can_codec_cmd_put(&c->crx, &fr, c->step_ns, &m, &st);
            if (r == can_codec_complete) {
                uint32_t k;
                const int ok = cmd_genuine(c->ch, &m, &k);
                *st_out = (int)st;
                if (c->have_last && (int32_t)(m.seq - c->last_k) <= 0) {
                    return rx_stale_drop; /* the plant's freshness rule (seq newer) */
                }
                c->delivered++;
                if (!ok) {
                    c->corrupt_reached++;
                } else {
                    note_genuine(c, k, st);
                }
                c->last_k = m.seq;
                c->have_last = 1;
                return rx_deliver;
            }
        }
        if (r == can_codec_not_ours) {
            c->not_ours++;
            return rx_not_ours;
        }
        c->e2e[st]++;
        *st_out = (int)st;
        if (r == can_codec_rejected) {
            if (st == e2e_status_wrong_sequence || st == e2e_status_repeated) {
                c->counter_evidence = 1u;
            }
            return rx_reject;
        }
        if (st == e2e_status_ok_some_lost) {
            c->counter_evidence = 1u;
        }
        return rx_incomplete;
    }
    /* LCM: publish into the receiving link, then one non-blocking receive. */
    uint32_t before[E2E_STATUS_COUNT];
    const link_stats_t *ls = link_get_stats(c->rx_link);
    memcpy(before, ls->e2e, sizeof before);
    const char *chan = c->ch == ch_lcm_state ? LINK_CHANNEL_STATE : LINK_CHANNEL_CMD;
    (void)lcm_publish(c->rx_lcm, chan, u->data, u->len);
    link_rx_info_t info;
    link_result_t lr;
    wire_state_t s;
    wire_cmd_t m;
    if (c->ch == ch_lcm_state) {
        lr = link_recv_state(c->rx_link, &s, 0, &info);
    } else {
        lr = link_recv_cmd(c->rx_link, &m, 0, &info);
    }
    for (unsigned i = 0; i < E2E_STATUS_COUNT; ++i) {
        if (ls->e2e[i] != before[i]) {
            *st_out = (int)i;
            c->e2e[i] += ls->e2e[i] - before[i];
        }
    }
    if (lr != link_ok) {
        if (*st_out < 0) {
            c->decode_fail++; /* LCM decode refused it (fingerprint, length): never reached E2E */
        } else if (*st_out == (int)e2e_status_wrong_sequence || *st_out == (int)e2e_status_repeated) {
            c->counter_evidence = 1u;
        }
        return rx_reject;
    }
    const uint32_t seq = c->ch == ch_lcm_state ? s.seq : m.seq;
    if (c->have_last && (int32_t)(seq - c->last_k) <= 0) {
        return rx_stale_drop; /* take_state: not newer than the newest held */
    }
    uint32_t k;
    const int ok = c->ch == ch_lcm_state ? state_genuine(c->ch, &s, &k) : cmd_genuine(c->ch, &m, &k);
    c->delivered++;
    if (!ok) {
        c->corrupt_reached++;
    } else {
        note_genuine(c, k, info.e2e);
    }
    c->last_k = seq;
    c->have_last = 1;
    return rx_deliver;
}

/* Corrupt one unit in place by kind. */
static void corrupt(chan_t *c, unit_t *u, inj_t kind)
{
    test_rng_t *r = &c->rng;
    const int can = (c->ch == ch_can_state || c->ch == ch_can_cmd);
    const uint32_t nbits = can ? 64u : (uint32_t)u->len * 8u;
    switch (kind) {
    case inj_flip1:
    case inj_flip2:
    case inj_flip3: {
        const unsigned w = (unsigned)(kind - inj_flip1) + 1u;
        uint32_t pos[3];
        for (unsigned i = 0; i < w; ++i) {
            int dup;
            do {
                pos[i] = test_rng_below(r, nbits);
                dup = 0;
                for (unsigned q = 0; q < i; ++q) {
                    dup |= (pos[q] == pos[i]);
                }
            } while (dup);
            u->data[pos[i] / 8u] = (uint8_t)(u->data[pos[i] / 8u] ^ (1u << (pos[i] % 8u)));
        }
        break;
    }
    case inj_multibyte: {
        const uint32_t nbytes = can ? 8u : u->len;
        const uint32_t m = 2u + test_rng_below(r, 7u); /* 2..8 bytes */
        int changed = 0;
        while (!changed) {
            for (uint32_t i = 0; i < m; ++i) {
                const uint32_t p = test_rng_below(r, nbytes);
                const uint8_t v = (uint8_t)test_rng_next(r);
                changed |= (v != u->data[p]);
                u->data[p] = v;
            }
        }
        break;
    }
    case inj_truncate:
        if (can) {
            uint32_t d;
            do {
                d = test_rng_below(r, 16u);
            } while (d == 8u);
            u->len = (uint16_t)d;
        } else {
            u->len = (uint16_t)test_rng_below(r, u->len);
        }
        break;
    case inj_unknown_id:
        if (can) {
            uint32_t id;
            do {
                id = test_rng_below(r, 2048u);
            } while (can_codec_is_state_id(id) || can_codec_is_cmd_id(id));
            u->id = id;
        } else {
            u->len = (uint16_t)(1u + test_rng_below(r, UNIT_MAX));
            for (unsigned i = 0; i < u->len; ++i) {
                u->data[i] = (uint8_t)test_rng_next(r);
            }
        }
        break;
    case inj_wrong_node:
        if (can) {
            if (test_rng_below(r, 2u) == 0u) {
                /* masquerade: another id this receiver listens to */
                uint32_t id;
                do {
                    const uint32_t node = 1u + test_rng_below(r, 2u);
                    const uint32_t cmd = c->ch == ch_can_state
                                             ? (test_rng_below(r, 2u) == 0u ? CAN_CODEC_CMD_ENC : CAN_CODEC_CMD_AUX)
                                             : CAN_CODEC_CMD_CMD;
                    id = CAN_CODEC_ID(node, cmd);
                } while (id == u->id);
                u->id = id;
            } else {
                /* a third node's frame of the same kind (ids 0x61..0x6A) */
                u->id = CAN_CODEC_ID(3u, u->id & 0x1Fu);
            }
        } else if (c->other_cap != NULL && c->other_cap->len > 0) {
            u->len = (uint16_t)c->other_cap->len;
            memcpy(u->data, c->other_cap->buf, (size_t)c->other_cap->len);
        }
        break;
    default:
        break;
    }
}

static void push(chan_t *c, const unit_t *u, uint32_t release)
{
    if (c->n_pend >= PEND_MAX) {
        fprintf(stderr, "frame_campaign: pending queue full\n");
        exit(1);
    }
    c->pend[c->n_pend].u = *u;
    c->pend[c->n_pend].release = release;
    c->n_pend++;
}

/* Put every pending unit whose release step has come on the wire, in queue order. */
static void release(chan_t *c, uint32_t step)
{
    unsigned w = 0;
    for (unsigned i = 0; i < c->n_pend; ++i) {
        pend_t *p = &c->pend[i];
        if (p->release > step) {
            c->pend[w++] = *p;
            continue;
        }
        int st;
        const rx_res_t r = receive(c, &p->u, &st);
        if (p->u.injected != 0u) {
            /* Corruption kinds: the injected unit itself must be refused. */
            const inj_t kd = (inj_t)p->u.injected;
            if (kd <= inj_repeat) {
                if (r == rx_reject || r == rx_not_ours || r == rx_stale_drop) {
                    c->st[kd].detected++;
                } else {
                    c->st[kd].undetected++;
                }
            }
        }
    }
    c->n_pend = w;
}

static void run_channel(chan_t *c, uint32_t n_msgs)
{
    uint32_t next_inj = 2u; /* a clean start */
    unsigned kind_rr = 0;
    for (uint32_t k = 0; k < n_msgs; ++k) {
        c->step_ns = state_t_send(k) + 500000u;
        unit_t u[MAX_UNITS_PER_MSG];
        const unsigned n = encode(c, k, u);
        c->sent_k = k;
        inj_t kind = inj_none;
        c->msg_injected[k % 64u] = 0u;
        c->msg_delivered[k % 64u] = 0u;
        c->delayed[k % 64u] = 0u;
        if (k >= next_inj && k + 50u < n_msgs && test_rng_below(&c->rng, 2u) == 0u) {
            kind = (inj_t)(1u + (kind_rr++ % (unsigned)(inj_n - 1)));
        }
        uint32_t gap = 2u;
        if (kind != inj_none) {
            c->st[kind].injected++;
            c->msg_injected[k % 64u] = 1u;
            const unsigned victim = test_rng_below(&c->rng, n);
            switch (kind) {
            case inj_reorder:
            case inj_delay: {
                const uint32_t d = kind == inj_reorder ? 1u : 2u + test_rng_below(&c->rng, MAX_DELAY - 1u);
                c->delayed[k % 64u] = (uint8_t)kind;
                for (unsigned i = 0; i < n; ++i) {
                    push(c, &u[i], k + d + 1u); /* on the wire after messages k+1 .. k+d */
                }
                gap = d + 2u;
                break;
            }
            case inj_drop:
                for (unsigned i = 0; i < n; ++i) {
                    if (i != victim) {
                        push(c, &u[i], k);
                    }
                }
                c->dropped_pending = 1u;
                c->dropped_kind = kind;
                c->counter_evidence = 0u;
                c->drop_last_k = c->last_k;
                break;
            case inj_burst: {
                const uint32_t b = 2u + test_rng_below(&c->rng, MAX_BURST - 1u);
                for (uint32_t q = 0; q < b && k + q < n_msgs; ++q) {
                    unit_t v[MAX_UNITS_PER_MSG];
                    if (q > 0u) {
                        (void)encode(c, k + q, v); /* sent and lost */
                        c->msg_injected[(k + q) % 64u] = 1u;
                    }
                }
                c->dropped_pending = 1u;
                c->dropped_kind = kind;
                c->counter_evidence = 0u;
                c->drop_last_k = c->last_k;
                k += b - 1u;
                c->messages += b - 1u;
                gap = 2u;
                break;
            }
            case inj_repeat:
                for (unsigned i = 0; i < n; ++i) {
                    push(c, &u[i], k);
                    if (i == victim) {
                        unit_t d = u[i];
                        d.injected = (uint8_t)kind;
                        push(c, &d, k);
                    }
                }
                break;
            default: /* corruption of one unit */
                for (unsigned i = 0; i < n; ++i) {
                    if (i == victim) {
                        corrupt(c, &u[i], kind);
                        u[i].injected = (uint8_t)kind;
                    }
                    push(c, &u[i], k);
                }
                break;
            }
            next_inj = k + gap;
        } else {
            for (unsigned i = 0; i < n; ++i) {
                push(c, &u[i], k);
            }
        }
        const int had_drop = c->dropped_pending;
        const uint64_t delivered_before = c->delivered;
        release(c, k);
        c->messages++;
        /* Drop/burst judgement at the first delivery after it: the seq gap is always visible
         * (the oracle's k); counter_seen = the E2E layer also said so. */
        if (had_drop && c->delivered > delivered_before && kind != inj_drop && kind != inj_burst) {
            inj_stats_t *is = &c->st[c->dropped_kind];
            if (c->last_k > c->drop_last_k + 1u) {
                is->detected++; /* the seq gap is visible to the receiver */
            } else {
                is->undetected++;
            }
            is->counter_seen += c->counter_evidence;
            c->dropped_pending = 0u;
        }
        /* Delayed messages: detected unless they reached the law as stale (counted there). */
        if (k >= MAX_DELAY + 2u) {
            const uint32_t old = k - (MAX_DELAY + 2u);
            if (c->msg_injected[old % 64u] == 0u && c->msg_delivered[old % 64u] == 0u) {
                c->clean_lost++;
            }
        }
    }
    /* flush */
    release(c, UINT32_MAX);
}

/* ------------------------------------------------------------------ exhaustive CAN patterns */
typedef struct {
    uint64_t tried[4], passed[4];
} exh_t;

/* Every 1-, 2- and 3-bit pattern over the 64 bits of each of the six frame types, protected with
 * this E2E profile, against a receiver that expects the frame's counter. */
static void exhaustive_can(exh_t *ex, e2e_profile_t profile)
{
    can_codec_state_tx_t stx;
    can_codec_cmd_tx_t ctx;
    can_codec_frame_t fr[6];
    wire_state_t s;
    wire_cmd_t m;
    memset(ex, 0, sizeof *ex);
    (void)can_codec_state_tx_init_profile(&stx, profile);
    (void)can_codec_cmd_tx_init_profile(&ctx, profile);
    make_state(12345u, &s);
    make_cmd(12345u, &m);
    for (int rep = 0; rep < 5; ++rep) { /* mid-stream counters */
        can_codec_state_encode(&stx, &s, fr);
        can_codec_cmd_encode(&ctx, &m, &fr[4]);
    }
    for (unsigned f = 0; f < 6u; ++f) {
        e2e_rx_t rx;
        const uint8_t cnt = (uint8_t)(fr[f].data[1] & 0x0Fu);
        const unsigned mod = e2e_counter_mod(profile);
        (void)e2e_rx_init_profile(&rx, profile, (uint16_t)fr[f].id, CAN_CODEC_MAX_DELTA_DEFAULT);
        rx.wait_first = 0u;
        rx.last_counter = (uint8_t)((cnt + mod - 1u) % mod);
        {
            e2e_rx_t t = rx; /* sanity: the clean frame is accepted */
            if (!e2e_status_usable(e2e_check(&t, fr[f].data, 8u))) {
                fprintf(stderr, "frame_campaign: clean frame refused in exhaustive check\n");
                exit(1);
            }
        }
        for (unsigned a = 0; a < 64u; ++a) {
            for (unsigned b = a; b < 64u; ++b) {
                for (unsigned c3 = b; c3 < 64u; ++c3) {
                    /* weight 1: a == b == c3; weight 2: a < b == c3; weight 3: a < b < c3 */
                    unsigned w;
                    if (a == b && b == c3) {
                        w = 1u;
                    } else if (a < b && b == c3) {
                        w = 2u;
                    } else if (a < b && b < c3) {
                        w = 3u;
                    } else {
                        continue;
                    }
                    uint8_t d[8];
                    memcpy(d, fr[f].data, 8u);
                    d[a / 8u] = (uint8_t)(d[a / 8u] ^ (1u << (a % 8u)));
                    if (w >= 2u) {
                        d[b / 8u] = (uint8_t)(d[b / 8u] ^ (1u << (b % 8u)));
                    }
                    if (w == 3u) {
                        d[c3 / 8u] = (uint8_t)(d[c3 / 8u] ^ (1u << (c3 % 8u)));
                    }
                    e2e_rx_t t = rx;
                    ex->tried[w]++;
                    if (e2e_status_usable(e2e_check(&t, d, 8u))) {
                        ex->passed[w]++;
                    }
                }
            }
        }
    }
}

/* CRC-only view: undetected 3-bit patterns of the Profile 1 CRC (J1850) alone (counter ignored). */
static uint64_t crc_only_w3(void)
{
    uint8_t base[10] = {0x29, 0x00, 0, 1, 2, 3, 4, 5, 6, 7};
    uint64_t n = 0;
    /* codeword bits: data bytes 1..7 (56 bits) + CRC byte: 64 transmitted bits */
    const uint8_t crc0 = e2e_crc8_j1850(base, 9u);
    for (unsigned a = 0; a < 64u; ++a) {
        for (unsigned b = a + 1u; b < 64u; ++b) {
            for (unsigned c3 = b + 1u; c3 < 64u; ++c3) {
                uint8_t d[10];
                uint8_t crc = crc0;
                memcpy(d, base, sizeof d);
                const unsigned p[3] = {a, b, c3};
                for (unsigned i = 0; i < 3u; ++i) {
                    if (p[i] < 8u) {
                        crc = (uint8_t)(crc ^ (1u << p[i]));
                    } else {
                        d[2u + (p[i] - 8u) / 8u] =
                            (uint8_t)(d[2u + (p[i] - 8u) / 8u] ^ (1u << ((p[i] - 8u) % 8u)));
                    }
                }
                n += (e2e_crc8_j1850(d, 9u) == crc);
            }
        }
    }
    return n;
}

/* ------------------------------------------------------------------ main */
static lcm_t *lcm_of(link_t *l)
{
    return ((lcm_impl_t *)l->impl)->lcm;
}

int main(int argc, char **argv)
{
    uint32_t n_msgs = 1000000u;
    uint64_t seed = 20240607u;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--messages") == 0 && i + 1 < argc) {
            n_msgs = (uint32_t)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
            seed = strtoull(argv[++i], NULL, 10);
        } else {
            fprintf(stderr, "usage: frame_campaign [--messages N] [--seed S]\n");
            return 2;
        }
    }
    if (n_msgs < 100u) {
        fprintf(stderr, "frame_campaign: --messages must be >= 100\n");
        return 2;
    }
    static link_t plant_link, ctl_link; /* host test program, not firmware */
    char err[256];
    if (link_open(&plant_link, "lcm://memq://", link_role_plant, err, sizeof err) != 0 ||
        link_open(&ctl_link, "lcm://memq://", link_role_controller, err, sizeof err) != 0) {
        fprintf(stderr, "frame_campaign: %s\n", err);
        return 1;
    }
    static chan_t ch[ch_n];
    static capture_t other_state, other_cmd;
    for (unsigned i = 0; i < ch_n; ++i) {
        chan_t *c = &ch[i];
        memset(c, 0, sizeof *c);
        c->ch = (ch_kind_t)i;
        c->rng.s = seed * 4u + i;
        can_codec_state_tx_init(&c->stx);
        can_codec_cmd_tx_init(&c->ctx);
        (void)can_codec_state_rx_init(&c->srx, CAN_CODEC_MAX_DELTA_DEFAULT);
        (void)can_codec_cmd_rx_init(&c->crx, CAN_CODEC_MAX_DELTA_DEFAULT);
    }
    ch[ch_lcm_state].tx_link = &plant_link;
    ch[ch_lcm_state].rx_link = &ctl_link;
    ch[ch_lcm_cmd].tx_link = &ctl_link;
    ch[ch_lcm_cmd].rx_link = &plant_link;
    ch[ch_lcm_state].tx_lcm = lcm_of(&plant_link);
    ch[ch_lcm_state].rx_lcm = lcm_of(&ctl_link);
    ch[ch_lcm_cmd].tx_lcm = lcm_of(&ctl_link);
    ch[ch_lcm_cmd].rx_lcm = lcm_of(&plant_link);
    /* capture the sender's bytes on its own memq instance */
    (void)lcm_subscribe(lcm_of(&plant_link), LINK_CHANNEL_STATE, on_capture, &ch[ch_lcm_state].cap);
    (void)lcm_subscribe(lcm_of(&ctl_link), LINK_CHANNEL_CMD, on_capture, &ch[ch_lcm_cmd].cap);
    ch[ch_lcm_state].other_cap = &other_state;
    ch[ch_lcm_cmd].other_cap = &other_cmd;
    {
        /* wrong_node on LCM: a genuine encoding of the other message type */
        unit_t tmp[MAX_UNITS_PER_MSG];
        (void)encode(&ch[ch_lcm_cmd], 0u, tmp);
        other_state.len = tmp[0].len;
        memcpy(other_state.buf, tmp[0].data, tmp[0].len);
        (void)encode(&ch[ch_lcm_state], 0u, tmp);
        other_cmd.len = tmp[0].len;
        memcpy(other_cmd.buf, tmp[0].data, tmp[0].len);
    }

    /* The generated LCM decode stub prints one line per refused message: silence fd 2 during
     * the LCM channels (the refusals are counted instead). */
    const int saved_err = dup(STDERR_FILENO);
    const int devnull = open("/dev/null", O_WRONLY);
    for (unsigned i = 0; i < ch_n; ++i) {
        if (i >= ch_lcm_state && devnull >= 0) {
            (void)dup2(devnull, STDERR_FILENO);
        }
        run_channel(&ch[i], n_msgs);
        if (saved_err >= 0) {
            (void)dup2(saved_err, STDERR_FILENO);
        }
    }
    if (devnull >= 0) {
        (void)close(devnull);
    }

    exh_t ex, ex1;
    exhaustive_can(&ex, CAN_CODEC_E2E_DEFAULT);
    exhaustive_can(&ex1, e2e_profile_01);
    const uint64_t crc_w3 = crc_only_w3();

    uint64_t tot_corrupt = 0, tot_inj = 0;
    printf("frame_campaign messages_per_channel %u seed %llu\n", (unsigned)n_msgs,
           (unsigned long long)seed);
    for (unsigned i = 0; i < ch_n; ++i) {
        const chan_t *c = &ch[i];
        printf("channel %s messages %llu delivered %llu corrupt_reached %llu stale_reached %llu "
               "clean_lost %llu decode_fail %llu not_ours %llu",
               ch_name[i], (unsigned long long)c->messages, (unsigned long long)c->delivered,
               (unsigned long long)c->corrupt_reached, (unsigned long long)c->stale_reached,
               (unsigned long long)c->clean_lost, (unsigned long long)c->decode_fail,
               (unsigned long long)c->not_ours);
        for (unsigned s = 0; s < E2E_STATUS_COUNT; ++s) {
            printf(" e2e_%s %llu", e2e_status_name((e2e_status_t)s), (unsigned long long)c->e2e[s]);
        }
        printf("\n");
        for (unsigned k = 1; k < inj_n; ++k) {
            inj_stats_t *is = &ch[i].st[k];
            if (k == inj_reorder || k == inj_delay) {
                /* message level: detected unless it reached the law as stale data */
                is->detected = is->injected - is->undetected;
            }
            printf("inj %s %s injected %llu detected %llu undetected %llu counter_seen %llu\n",
                   ch_name[i], inj_name[k], (unsigned long long)is->injected,
                   (unsigned long long)is->detected, (unsigned long long)is->undetected,
                   (unsigned long long)is->counter_seen);
            tot_inj += is->injected;
            if (k <= inj_wrong_node) {
                tot_corrupt += is->injected;
            }
        }
    }
    for (unsigned w = 1; w <= 3u; ++w) {
        printf("exhaustive_can weight %u patterns %llu accepted %llu profile %d\n", w,
               (unsigned long long)ex.tried[w], (unsigned long long)ex.passed[w],
               (int)CAN_CODEC_E2E_DEFAULT);
    }
    for (unsigned w = 1; w <= 3u; ++w) { /* for comparison: the issue-4 profile */
        printf("exhaustive_can_p01 weight %u patterns %llu accepted %llu\n", w,
               (unsigned long long)ex1.tried[w], (unsigned long long)ex1.passed[w]);
    }
    printf("crc8_only_weight3 patterns 41664 undetected %llu\n", (unsigned long long)crc_w3);
    printf("total injected %llu corruptions %llu\n", (unsigned long long)tot_inj,
           (unsigned long long)tot_corrupt);
    link_close(&plant_link);
    link_close(&ctl_link);
    return 0;
}
