/*
 * tools/benchmarks/bench_mac.c - cost per message of the LCM link's authentication
 * (msgs/link/link_lcm.c, docs/wire.md "Authentication"), for the link/mac/<kind> rows of
 * `make bench` (tools/robot_bench/bench.py, bench_mac_rows). White-box: it includes the link's
 * .c, so it calls the link's own static functions on links opened over memq:// (no socket).
 *
 * For each message kind the link authenticates (cmd: robot_joint_cmd_t, state:
 * robot_joint_state_t), under the tag kind of the command line (none, siphash: #auth=, hmac:
 * #auth_hmac=), one function of this file runs N messages:
 *   mac_<kind>   the tag alone: the receiver's check (mac_ok: the tag of the encoding and
 *                      the constant-time compare), which the sender's mac_of is plus 8 or 16 bytes;
 *   link_<kind>        the whole authenticated send and receive of our code: the sender's
 *                      encode_T (fields, E2E counter, CRC-32, the tag) and the receiver's handler
 *                      (on_cmd / on_state: length, tag, decode, CRC, freshness window, E2E,
 *                      second-plant ring), without liblcm's transport.
 * The CAN tag (msgs/can_fd_codec.h, docs/wire.md "Authentication (CAN FD)"), two joints, in the
 * same process (it does not depend on the LCM tag kind of the command line):
 *   can_mac_<kind>     the tag alone: the receiver's can_fd_tag_ok (the MAC input, SipHash-2-4
 *                      of 25 / 33 bytes, the constant-time compare);
 *   can_auth_<kind>    the codec's send and receive of the authenticated FD frame (encode, E2E,
 *                      tag; length, tag check, E2E, decode): CMD_A2 / STATE_A2;
 *   can_plain_<kind>   the same for what two joints send without #auth=, the classic frames of
 *                      msgs/robot.dbc (2 and 4 frames, E2E each).
 * Each message has the next seq, so the receiver takes every one (the loop checks it did).
 * bench.py runs this under valgrind --tool=callgrind once per tag kind and divides each
 * function's inclusive instructions (callgrind_annotate --inclusive=yes) by N.
 *   bench_mac none|siphash|hmac [N]   N messages per function (default 2000); prints
 *       "bench_mac TAG N=<N>" and exits 0, or 1 with one line when a link cannot open or a
 *       message was not taken.
 */
#include "msgs/link/link_lcm.c"

#include "msgs/can_fd_codec.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    link_t ctl;   /* controller role: sends commands, receives states */
    link_t plant; /* plant role: sends states, receives commands */
    uint32_t seq; /* the last seq sent (either kind: each receiver sees its own steps of 1+) */
} bench_pair_t;

/* The n encoded bytes at enc (n <= 0: the encoder failed) handed to the receiver's handler as
 * liblcm hands them (none: the send alone); the usable message is taken. */
static int deliver(int n, uint8_t *enc, lcm_msg_handler_t handler, const char *channel,
                   lcm_impl_t *rx)
{
    lcm_recv_buf_t rb;
    if (n <= 0 || handler == NULL) {
        return n > 0 ? 0 : -1;
    }
    memset(&rb, 0, sizeof rb);
    rb.data = enc;
    rb.data_size = (uint32_t)n;
    handler(&rb, channel, rx);
    rx->have = 0;
    return 0;
}

/* One command sent by p->ctl and received by p->plant (want_rx: through the handler). */
static int one_cmd(bench_pair_t *p, uint32_t seq, int want_rx)
{
    lcm_impl_t *tx = p->ctl.impl, *rx = p->plant.impl;
    robot_joint_cmd_t m;
    uint8_t enc[ENC_BUF_MAX];
    memset(&m, 0, sizeof m);
    m.seq = i32_of(seq);
    m.t_send_ns = (int64_t)seq * 1000000;
    m.u[0] = 1.0;
    return deliver(encode_robot_joint_cmd_t(tx, tx_cmd, &m, enc), enc, want_rx ? on_cmd : NULL,
                   LINK_CHANNEL_CMD, rx);
}

static int one_state(bench_pair_t *p, uint32_t seq, int want_rx)
{
    lcm_impl_t *tx = p->plant.impl, *rx = p->ctl.impl;
    robot_joint_state_t m;
    uint8_t enc[ENC_BUF_MAX];
    memset(&m, 0, sizeof m);
    m.seq = i32_of(seq);
    m.cmd_seq = i32_of(seq);
    m.t_send_ns = (int64_t)seq * 1000000;
    m.enc_incr_counts[0] = (int32_t)seq;
    return deliver(encode_robot_joint_state_t(tx, tx_state, &m, enc), enc,
                   want_rx ? on_state : NULL, LINK_CHANNEL_STATE, rx);
}

/* The tag check of the receiver on one encoding of the kind (made once, outside the count). */
static int tag_loop(bench_pair_t *p, unsigned id, long n)
{
    lcm_impl_t *im = id == tx_cmd ? p->plant.impl : p->ctl.impl;
    const lcm_impl_t *tx = id == tx_cmd ? p->ctl.impl : p->plant.impl;
    uint8_t enc[ENC_BUF_MAX];
    size_t len = tx->lay[id].size;
    int ok = 0;
    memset(enc, 0x5a, sizeof enc);
    if (im->auth != mac_none) {
        mac_of(tx, enc, len, enc + len);
        len += tx->tag_len;
    }
    for (long i = 0; i < n; i++) {
        enc[8] = (uint8_t)i; /* a different message each time (the tag is then wrong: same cost) */
        ok += im->auth != mac_none ? mac_ok(im, &im->lay[id], enc, len) : 1;
    }
    return ok >= 0 ? 0 : -1;
}

static int link_loop(bench_pair_t *p, unsigned id, long n)
{
    lcm_impl_t *rx = id == tx_cmd ? p->plant.impl : p->ctl.impl;
    const uint32_t ok0 = rx->rx.count[e2e_status_ok];
    for (long i = 0; i < n; i++) {
        const uint32_t seq = ++p->seq;
        if ((id == tx_cmd ? one_cmd(p, seq, 1) : one_state(p, seq, 1)) != 0) {
            return -1;
        }
    }
    /* every message taken as E2E ok but the first (no reference yet: e2e_status_initial) */
    return rx->rx.count[e2e_status_ok] - ok0 + 1u >= (uint32_t)n ? 0 : -1;
}

/* The functions bench.py reads (callgrind_annotate --inclusive=yes): one per message kind and
 * measurement; the tag kind is the process's (argv), so each name counts one kind. */
static int mac_cmd(bench_pair_t *p, long n) { return tag_loop(p, tx_cmd, n); }
static int mac_state(bench_pair_t *p, long n) { return tag_loop(p, tx_state, n); }
static int link_cmd(bench_pair_t *p, long n) { return link_loop(p, tx_cmd, n); }
static int link_state(bench_pair_t *p, long n) { return link_loop(p, tx_state, n); }

typedef int (*bench_fn_t)(bench_pair_t *, long);

/* The CAN side: the codec instances of both directions, authenticated FD and classic. */
typedef struct {
    unsigned char key[LINK_AUTH_SIP_BYTES];
    can_fd_mac_t mac;
    can_fd_tx_t fct, fst;
    can_fd_rx_t fcr, fsr;
    can_codec_cmd_tx_t cct;
    can_codec_cmd_rx_t ccr;
    can_codec_state_tx_t cst;
    can_codec_state_rx_t csr;
} can_bench_t;

static void can_messages(uint32_t seq, wire_cmd_t *c, wire_state_t *s)
{
    memset(c, 0, sizeof *c);
    memset(s, 0, sizeof *s);
    c->seq = s->cmd_seq = seq;
    c->t_send_ns = s->t_send_ns = s->t_cmd_rx_ns = (uint64_t)seq * 1000000u;
    c->n_joints = s->n_joints = (uint8_t)WIRE_N_JOINTS;
    c->mode[0] = c->mode[1] = (uint8_t)wire_mode_voltage;
    c->u[0] = 1.0f;
    s->enc_incr_counts[0] = (int32_t)seq;
}

/* The receiver's tag check on one frame of the kind (made once; a different frame each time, the
 * tag then wrong: the same cost). */
static int can_tag_loop(can_bench_t *cb, int state, long n)
{
    wire_cmd_t c;
    wire_state_t s;
    can_fd_frame_t f;
    int ok = 0;
    can_messages(1u, &c, &s);
    if (state) {
        can_fd_state_encode(&cb->fst, &s, &f);
    } else {
        can_fd_cmd_encode(&cb->fct, &c, &f);
    }
    for (long i = 0; i < n; i++) {
        f.data[8] = (uint8_t)i;
        ok += can_fd_tag_ok(&cb->mac, &f, 1u);
    }
    return ok >= 0 ? 0 : -1;
}

/* n messages of the kind sent and received through the codec, authenticated FD or classic. */
static int can_link_loop(can_bench_t *cb, int state, int auth, long n)
{
    uint32_t done = 0u;
    for (long i = 0; i < n; i++) {
        const uint32_t seq = (uint32_t)i + 2u;
        wire_cmd_t c, gc;
        wire_state_t s, gs;
        e2e_status_t st;
        can_messages(seq, &c, &s);
        if (auth) {
            can_fd_frame_t f;
            if (state) {
                can_fd_state_encode(&cb->fst, &s, &f);
                can_fd_state_rx_set_cmd_seq_ref(&cb->fsr, seq);
                done += can_fd_state_put(&cb->fsr, &f, 0u, &gs, &st) == can_codec_complete;
            } else {
                can_fd_cmd_encode(&cb->fct, &c, &f);
                done += can_fd_cmd_put(&cb->fcr, &f, 0u, &gc, &st) == can_codec_complete;
            }
        } else if (state) {
            can_codec_frame_t f[CAN_CODEC_STATE_FRAMES];
            can_codec_state_encode(&cb->cst, &s, f);
            can_codec_state_rx_set_cmd_seq_ref(&cb->csr, seq);
            for (unsigned k = 0u; k < CAN_CODEC_STATE_FRAMES; k++) {
                done += can_codec_state_put(&cb->csr, &f[k], 0u, &gs, &st) == can_codec_complete;
            }
        } else {
            can_codec_frame_t f[CAN_CODEC_CMD_FRAMES];
            can_codec_cmd_encode(&cb->cct, &c, f);
            for (unsigned k = 0u; k < CAN_CODEC_CMD_FRAMES; k++) {
                done += can_codec_cmd_put(&cb->ccr, &f[k], 0u, &gc, &st) == can_codec_complete;
            }
        }
    }
    return done == (uint32_t)n ? 0 : -1;
}

static int can_mac_cmd(can_bench_t *cb, long n) { return can_tag_loop(cb, 0, n); }
static int can_mac_state(can_bench_t *cb, long n) { return can_tag_loop(cb, 1, n); }
static int can_auth_cmd(can_bench_t *cb, long n) { return can_link_loop(cb, 0, 1, n); }
static int can_auth_state(can_bench_t *cb, long n) { return can_link_loop(cb, 1, 1, n); }
static int can_plain_cmd(can_bench_t *cb, long n) { return can_link_loop(cb, 0, 0, n); }
static int can_plain_state(can_bench_t *cb, long n) { return can_link_loop(cb, 1, 0, n); }

typedef int (*can_fn_t)(can_bench_t *, long);

static int run_can(long n)
{
    static can_fn_t const fns[6] = {can_mac_cmd, can_mac_state, can_auth_cmd, can_auth_state,
                                    can_plain_cmd, can_plain_state};
    can_bench_t cb;
    int rc = 0;
    memset(&cb, 0, sizeof cb);
    randombytes_buf(cb.key, sizeof cb.key);
    cb.mac.mac64 = link_auth_siphash;
    cb.mac.key = cb.key;
    if (can_fd_cmd_tx_init_auth(&cb.fct, 2u, e2e_profile_02, &cb.mac) != 0 ||
        can_fd_state_tx_init_auth(&cb.fst, 2u, e2e_profile_02, &cb.mac) != 0 ||
        can_fd_cmd_rx_init_auth(&cb.fcr, 2u, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT, &cb.mac) != 0 ||
        can_fd_state_rx_init_auth(&cb.fsr, 2u, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT, &cb.mac) != 0 ||
        can_codec_cmd_tx_init_profile(&cb.cct, e2e_profile_02) != 0 ||
        can_codec_state_tx_init_profile(&cb.cst, e2e_profile_02) != 0 ||
        can_codec_cmd_rx_init_profile(&cb.ccr, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT) != 0 ||
        can_codec_state_rx_init_profile(&cb.csr, e2e_profile_02, CAN_CODEC_MAX_DELTA_DEFAULT) != 0) {
        fputs("bench_mac: the CAN codecs did not initialise\n", stderr);
        return -1;
    }
    for (int k = 0; k < 6 && rc == 0; k++) {
        can_fn_t volatile f = fns[k]; /* through a pointer: never inlined, one symbol each */
        rc = f(&cb, n);
    }
    if (rc != 0) {
        fputs("bench_mac: can: a message was not taken\n", stderr);
    }
    sodium_memzero(cb.key, sizeof cb.key);
    return rc;
}

static int run_tag(const char *key, const char *frag, long n)
{
    static bench_fn_t const fns[4] = {mac_cmd, mac_state, link_cmd, link_state};
    char url[512], err[256];
    bench_pair_t p;
    int rc = 0;
    memset(&p, 0, sizeof p);
    (void)snprintf(url, sizeof url, "lcm://memq://%s%s", frag, frag[0] != '\0' ? key : "");
    if (link_open(&p.ctl, url, link_role_controller, err, sizeof err) != 0) {
        fprintf(stderr, "bench_mac: %s\n", err);
        return -1;
    }
    if (link_open(&p.plant, url, link_role_plant, err, sizeof err) != 0) {
        fprintf(stderr, "bench_mac: %s\n", err);
        link_close(&p.ctl);
        return -1;
    }
    for (int k = 0; k < 4 && rc == 0; k++) {
        bench_fn_t volatile f = fns[k]; /* through a pointer: never inlined, one symbol each */
        rc = f(&p, n);
    }
    link_close(&p.plant);
    link_close(&p.ctl);
    if (rc != 0) {
        fprintf(stderr, "bench_mac: %s: a message was not taken\n", frag[0] != '\0' ? frag : "none");
    }
    return rc;
}

int main(int argc, char **argv)
{
    const char *tag = argc > 1 ? argv[1] : "";
    const char *frag = strcmp(tag, "siphash") == 0 ? "#auth=" : strcmp(tag, "hmac") == 0 ? "#auth_hmac="
                       : strcmp(tag, "none") == 0 ? "" : NULL;
    const long n = argc > 2 ? atol(argv[2]) : 2000L;
    char key[64] = "/tmp/bench_mac_key.XXXXXX";
    unsigned char raw[32];
    int fd, rc;
    if (frag == NULL || n <= 0 || sodium_init() < 0) {
        fputs("usage: bench_mac none|siphash|hmac [N] (N > 0; libsodium must start)\n", stderr);
        return 1;
    }
    fd = mkstemp(key); /* mode 0600 */
    randombytes_buf(raw, sizeof raw);
    if (fd < 0 || write(fd, raw, sizeof raw) != (ssize_t)sizeof raw) {
        fputs("bench_mac: cannot write a key file in /tmp\n", stderr);
        return 1;
    }
    (void)close(fd);
    rc = run_tag(key, frag, n);
    rc = rc == 0 ? run_can(n) : rc;
    (void)unlink(key);
    sodium_memzero(raw, sizeof raw);
    if (rc != 0) {
        return 1;
    }
    printf("bench_mac %s N=%ld\n", tag, n);
    return 0;
}
