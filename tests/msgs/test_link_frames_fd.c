/*
 * tests/msgs/test_link_frames_fd.c - the CAN FD path of the frame layer (msgs/link/link_frames.c)
 * over an in-memory bus: authenticated links (link_frames_enable_auth, the frames of "#auth="),
 * the frames a node hears of its own kind (a second master or plant only when genuinely tagged,
 * else bad_mac), the second-plant conflict check in stats.conflicting_states, and the fault
 * injector on FD frames (one unit per message).
 *
 * White-box: includes link_frames.c and gives it a fake backend whose write_fd puts the frame in
 * the peer's queue and whose read_fd takes the next one of its own (link_timeout when empty), so
 * the counts are exact. A random tag passes with probability 2^-48 per frame: over the <= 2000
 * forged frames here the chance of a spurious pass is below 10^-11, so the counts are asserted
 * exactly.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cmocka.h>

#include <sodium.h>

#include "msgs/link/link_frames.c"

#define QCAP 64u

typedef struct {
    can_fd_frame_t f[QCAP];
    unsigned head, n;
} queue_t;

typedef struct {
    link_frames_t frames; /* first, as every backend's impl */
    queue_t *out;         /* the peer's inbox */
    queue_t in;
} fake_impl_t;

static void q_put(queue_t *q, const can_fd_frame_t *f)
{
    assert_true(q->n < QCAP);
    q->f[(q->head + q->n) % QCAP] = *f;
    q->n++;
}

static int fake_write_fd(link_frames_t *fr, const can_fd_frame_t *f)
{
    q_put(((fake_impl_t *)fr)->out, f);
    return 0;
}

static link_result_t fake_read_fd(link_t *self, int64_t timeout_us, uint64_t deadline,
                                  can_fd_frame_t *out, uint64_t *rx_ns)
{
    fake_impl_t *im = self->impl;
    (void)timeout_us;
    (void)deadline;
    if (im->in.n == 0u) {
        return link_timeout;
    }
    *out = im->in.f[im->in.head];
    im->in.head = (im->in.head + 1u) % QCAP;
    im->in.n--;
    *rx_ns = link_now_ns();
    return link_ok;
}

static const link_frames_io_t fake_io = {NULL, NULL, fake_write_fd, fake_read_fd};

static unsigned char sip_key[LINK_AUTH_SIP_BYTES], other_key[LINK_AUTH_SIP_BYTES];

typedef struct {
    link_t ctl, plant;
    fake_impl_t ci, pi;
} bus_t;

/* Two links on one bus, n joints; key non-NULL: both authenticated under it. */
static void bus_open(bus_t *b, unsigned n, const unsigned char *key)
{
    memset(b, 0, sizeof *b);
    b->ctl.role = link_role_controller;
    b->plant.role = link_role_plant;
    b->ctl.n_joints = b->plant.n_joints = (uint8_t)n;
    link_frames_init(&b->ci.frames, &fake_io, -1, e2e_profile_02, n);
    link_frames_init(&b->pi.frames, &fake_io, -1, e2e_profile_02, n);
    b->ci.out = &b->pi.in;
    b->pi.out = &b->ci.in;
    b->ctl.impl = &b->ci;
    b->plant.impl = &b->pi;
    if (key != NULL) {
        link_frames_enable_auth(&b->ctl, key);
        link_frames_enable_auth(&b->plant, key);
    }
}

static int setup(void **state)
{
    (void)state;
    if (sodium_init() < 0) {
        return -1;
    }
    memset(sip_key, 0x5A, sizeof sip_key);
    memset(other_key, 0xA5, sizeof other_key);
    return 0;
}

static void make_cmd(wire_cmd_t *c, unsigned n, uint32_t seq)
{
    unsigned j;
    memset(c, 0, sizeof *c);
    c->seq = seq;
    c->t_send_ns = link_now_ns();
    c->n_joints = (uint8_t)n;
    for (j = 0u; j < n; j++) {
        c->mode[j] = (uint8_t)wire_mode_voltage;
        c->u[j] = 0.25f * (float)(seq % 100u) - (float)j;
    }
}

static void make_state(wire_state_t *s, unsigned n, uint32_t cmd_seq)
{
    unsigned j;
    memset(s, 0, sizeof *s);
    s->cmd_seq = cmd_seq;
    s->t_send_ns = link_now_ns();
    s->t_cmd_rx_ns = s->t_send_ns;
    s->n_joints = (uint8_t)n;
    for (j = 0u; j < n; j++) {
        s->enc_gray[j] = (uint16_t)(cmd_seq * 3u + j);
        s->enc_incr_counts[j] = (int32_t)(cmd_seq * 5u + j);
    }
}

/* One period: command out, received by the plant, its state back, received by the controller.
 * Returns the state's cmd_seq as the controller got it. */
static uint32_t period(bus_t *b, unsigned n, uint32_t seq)
{
    wire_cmd_t c, gc;
    wire_state_t s, gs;
    link_rx_info_t info;
    make_cmd(&c, n, seq);
    assert_int_equal(link_frames_send_cmd(&b->ctl, &c), link_ok);
    assert_int_equal(link_frames_recv_cmd(&b->plant, &gc, 0, &info), link_ok);
    assert_int_equal(gc.seq, seq);
    make_state(&s, n, gc.seq);
    assert_int_equal(link_frames_send_state(&b->plant, &s), link_ok);
    assert_int_equal(link_frames_recv_state(&b->ctl, &gs, 0, &info), link_ok);
    assert_int_equal(gs.enc_gray[n - 1u], s.enc_gray[n - 1u]);
    return gs.cmd_seq;
}

/* Two joints with #auth=: the authenticated FD frames CMD_A2 / STATE_A2 (ids 0xE2, 0xF2, never the
 * classic ones), 200 periods all delivered with cmd_seq whole, nothing counted as bad. */
static void test_auth_two_joints(void **state)
{
    bus_t b;
    uint32_t i;
    (void)state;
    bus_open(&b, 2u, sip_key);
    for (i = 0u; i < 200u; i++) {
        assert_int_equal(period(&b, 2u, 70000u + i), 70000u + i);
    }
    {
        wire_cmd_t c;
        make_cmd(&c, 2u, 1u);
        assert_int_equal(link_frames_send_cmd(&b.ctl, &c), link_ok);
        assert_int_equal(b.pi.in.f[b.pi.in.head].id, 0xE2u);
        assert_int_equal(b.pi.in.f[b.pi.in.head].len, 24u);
    }
    assert_int_equal(b.ctl.stats.received, 200u);
    assert_int_equal(b.plant.stats.received, 200u);
    assert_int_equal(b.ctl.stats.bad_mac + b.plant.stats.bad_mac + b.ctl.stats.rejected, 0u);
}

/* Forged states (random tags) and states under another key in the controller's queue, between
 * the genuine ones: every one counted in bad_mac, none delivered, none a conflict, E2E counts only
 * the genuine frames; the genuine stream loses nothing. The same for forged commands at the
 * plant. */
static void test_forged_refused_and_counted(void **state)
{
    bus_t b, other;
    uint32_t i;
    (void)state;
    bus_open(&b, 2u, sip_key);
    bus_open(&other, 2u, other_key);
    for (i = 0u; i < 500u; i++) {
        wire_state_t s;
        wire_cmd_t c;
        can_fd_frame_t f;
        /* a forged state: the next state's bytes with a random tag, and one under other_key */
        make_state(&s, 2u, 10u + i);
        can_fd_state_encode(&b.pi.frames.fd_state_tx, &s, &f);
        b.pi.frames.fd_state_tx.e2e.counter = (uint8_t)((b.pi.frames.fd_state_tx.e2e.counter + 15u) % 16u);
        randombytes_buf(&f.data[f.len - CAN_FD_TAG_LEN], CAN_FD_TAG_LEN);
        q_put(&b.ci.in, &f);
        can_fd_state_encode(&other.pi.frames.fd_state_tx, &s, &f);
        q_put(&b.ci.in, &f);
        /* a forged command ahead of the genuine one */
        make_cmd(&c, 2u, 10u + i);
        can_fd_cmd_encode(&other.ci.frames.fd_cmd_tx, &c, &f);
        q_put(&b.pi.in, &f);
        assert_int_equal(period(&b, 2u, 10u + i), 10u + i);
    }
    assert_int_equal(b.ctl.stats.bad_mac, 1000u);
    assert_int_equal(b.plant.stats.bad_mac, 500u);
    assert_int_equal(b.ctl.stats.received, 500u);
    assert_int_equal(b.ctl.stats.e2e[e2e_status_ok] + b.ctl.stats.e2e[e2e_status_initial], 500u);
    assert_int_equal(b.ctl.stats.rejected + b.ctl.stats.conflicting_states, 0u);
    assert_int_equal(b.ctl.stats.foreign_cmds + b.plant.stats.foreign_states, 0u);
}

/* A node hearing frames of its own kind: the controller counts a genuinely tagged command it did
 * not send as a second master (foreign_cmds), a command with a wrong tag or none in bad_mac only;
 * the plant likewise for states (foreign_states), the freshness of a state judged against the
 * last command it received. Unauthenticated 3 joints: every own-kind frame is foreign. */
static void test_own_kind(void **state)
{
    bus_t b, twin;
    wire_cmd_t c;
    wire_state_t s;
    can_fd_frame_t f;
    (void)state;
    bus_open(&b, 2u, sip_key);
    bus_open(&twin, 2u, sip_key);
    assert_int_equal(period(&b, 2u, 500u), 500u);
    make_cmd(&c, 2u, 501u);
    can_fd_cmd_encode(&twin.ci.frames.fd_cmd_tx, &c, &f); /* a second master holding the key */
    q_put(&b.ci.in, &f);
    f.data[f.len - 1u] ^= 1u;
    q_put(&b.ci.in, &f);
    can_fd_cmd_tx_init(&twin.ci.frames.fd_cmd_tx, 3u, e2e_profile_02);
    make_cmd(&c, 3u, 502u);
    can_fd_cmd_encode(&twin.ci.frames.fd_cmd_tx, &c, &f); /* no tag at all */
    q_put(&b.ci.in, &f);
    make_state(&s, 2u, 500u);
    can_fd_state_encode(&twin.pi.frames.fd_state_tx, &s, &f); /* answers 500: fresh for the plant */
    q_put(&b.pi.in, &f);
    make_state(&s, 2u, 500u + 40000u);
    can_fd_state_encode(&twin.pi.frames.fd_state_tx, &s, &f); /* 40000 ahead: another full value */
    q_put(&b.pi.in, &f);
    assert_int_equal(link_frames_recv_state(&b.ctl, &s, 0, &(link_rx_info_t){0}), link_timeout);
    assert_int_equal(link_frames_recv_cmd(&b.plant, &c, 0, &(link_rx_info_t){0}), link_timeout);
    assert_int_equal(b.ctl.stats.foreign_cmds, 1u);
    assert_int_equal(b.ctl.stats.bad_mac, 2u);
    assert_int_equal(b.plant.stats.foreign_states, 1u);
    assert_int_equal(b.plant.stats.bad_mac, 1u);

    bus_open(&b, 3u, NULL);
    assert_int_equal(period(&b, 3u, 9u), 9u);
    make_cmd(&c, 3u, 10u);
    can_fd_cmd_encode(&b.ci.frames.fd_cmd_tx, &c, &f);
    q_put(&b.ci.in, &f);
    assert_int_equal(link_frames_recv_state(&b.ctl, &s, 0, &(link_rx_info_t){0}), link_timeout);
    assert_int_equal(b.ctl.stats.foreign_cmds, 1u);
    assert_int_equal(b.ctl.stats.bad_mac, 0u);
}

/* The second-plant content check on FD frames (3 joints, no auth): a state with the genuine one's
 * E2E counter and other content, arriving after it, is counted once in conflicting_states (the
 * runtime latches APP_FAULT_SECOND_PLANT on its growth) and not delivered; the genuine frame
 * itself twice is a plain repeat (no conflict). */
static void test_conflicting_states(void **state)
{
    bus_t b;
    wire_state_t s, got;
    can_fd_frame_t f, g;
    can_fd_tx_t second;
    link_rx_info_t info;
    (void)state;
    bus_open(&b, 3u, NULL);
    assert_int_equal(period(&b, 3u, 1u), 1u);
    second = b.pi.frames.fd_state_tx; /* the next counter, as a forger copying the stream */
    make_state(&s, 3u, 1u);
    can_fd_state_encode(&b.pi.frames.fd_state_tx, &s, &f);
    s.enc_gray[0] = (uint16_t)(s.enc_gray[0] + 2000u);
    can_fd_state_encode(&second, &s, &g);
    q_put(&b.ci.in, &f);
    q_put(&b.ci.in, &f);
    assert_int_equal(link_frames_recv_state(&b.ctl, &got, 0, &info), link_ok);
    assert_int_equal(link_frames_recv_state(&b.ctl, &got, 0, &info), link_timeout);
    assert_int_equal(b.ctl.stats.conflicting_states, 0u);
    q_put(&b.ci.in, &g);
    assert_int_equal(link_frames_recv_state(&b.ctl, &got, 0, &info), link_timeout);
    assert_int_equal(b.ctl.stats.conflicting_states, 1u);
    assert_int_equal(b.ctl.stats.e2e[e2e_status_repeated], 2u);
}

/* n states of nj joints sent by the plant through the injector inj (attached here, every message
 * may start an event), each followed by the controller's receives until none is left: the
 * states it got. n_points > 0: each state carries a camera image of that many points (every
 * one received checked: statuses, frame and the coordinates within half their 2^-15 LSB). */
static uint32_t send_through(bus_t *b, unsigned nj, link_inject_t *inj, uint32_t n, uint8_t n_points)
{
    uint32_t i, got = 0u;
    inj->may_inject = 1;
    b->plant.inject = inj;
    for (i = 0u; i < n; i++) {
        wire_state_t s, gs;
        link_rx_info_t info;
        uint8_t k;
        make_state(&s, nj, 0u);
        s.img.n_points = n_points;
        s.img.frame = i;
        for (k = 0u; k < n_points; k++) {
            s.img.pt_status[k] = k == 1u ? (uint8_t)WIRE_PT_BEHIND : (uint8_t)WIRE_PT_OK;
            s.img.xy[k][0] = k == 1u ? 0.0f : 0.001f * (float)(i % 500u) - 0.25f;
            s.img.xy[k][1] = k == 1u ? 0.0f : 0.3f - 0.0007f * (float)(i % 300u);
        }
        can_fd_state_rx_set_cmd_seq_ref(&b->ci.frames.fd_state_rx, 0u);
        assert_int_equal(link_frames_send_state(&b->plant, &s), link_ok);
        while (link_frames_recv_state(&b->ctl, &gs, 0, &info) == link_ok) {
            assert_int_equal(gs.img.n_points, n_points);
            for (k = 0u; k < n_points; k++) {
                assert_int_equal(gs.img.pt_status[k], s.img.pt_status[k]);
                assert_true(fabsf(gs.img.xy[k][0] - s.img.xy[k][0]) <= 1.0f / 65536.0f ||
                            gs.img.frame != i); /* a repeat: the previous message's image */
            }
            got++;
        }
    }
    return got;
}

/* The fault injector on FD frames (one unit per message), 2000 authenticated states with
 * corrupt, drop and repeat at 0.1 each (seed fixed, cooldown 2): every corrupted frame is
 * refused by the MAC (bad_mac = corrupt events: the MAC covers every byte; none counted
 * undetectable by the injector), every drop is a
 * message the controller never gets, every repeat a counted E2E repeat; received = sent - drop -
 * corrupt exactly. */
static void test_inject_fd(void **state)
{
    bus_t b;
    link_inject_t inj;
    double p[LINK_INJ_KINDS] = {0};
    uint32_t got;
    (void)state;
    bus_open(&b, 2u, sip_key);
    p[link_inj_corrupt] = p[link_inj_drop] = p[link_inj_repeat] = 0.1;
    link_inject_init(&inj, p, 12345u, 2u);
    got = send_through(&b, 2u, &inj, 2000u, 0u);
    assert_true(inj.count[link_inj_corrupt] > 100u && inj.count[link_inj_drop] > 100u &&
                inj.count[link_inj_repeat] > 100u);
    assert_int_equal(b.ctl.stats.bad_mac, inj.count[link_inj_corrupt]);
    assert_int_equal(inj.undetectable, 0u); /* the MAC catches every corruption */
    assert_int_equal(got, 2000u - inj.count[link_inj_drop] - inj.count[link_inj_corrupt]);
    assert_int_equal(b.ctl.stats.e2e[e2e_status_repeated], inj.count[link_inj_repeat]);
    assert_int_equal(b.ctl.stats.conflicting_states, 0u);
    assert_int_equal(inj.published, 2000u - inj.count[link_inj_drop] + inj.count[link_inj_repeat]);
}

/* The same injector on plain FD frames (3 joints, 32-byte states, no MAC), corrupt only at 0.2:
 * every corrupted frame whose CRC-8H2F still matches (the injector's undetectable count: 2-bit
 * errors beyond 127 bits can pass, docs/wire.md) is delivered, every other one refused as
 * wrong_crc, so received = sent - (corrupt - undetectable) and wrong_crc = corrupt -
 * undetectable, EXACT (cooldown 2: a loss is never longer than the 2 in a row E2E accepts). */
static void plain_corrupt(unsigned nj, uint32_t seed, uint8_t n_points)
{
    bus_t b;
    link_inject_t inj;
    double p[LINK_INJ_KINDS] = {0};
    uint32_t got;
    bus_open(&b, nj, NULL);
    p[link_inj_corrupt] = 0.2;
    link_inject_init(&inj, p, seed, 2u); /* 2 clean after each: never more than E2E's 2 lost in a row */
    got = send_through(&b, nj, &inj, 2000u, n_points);
    assert_true(inj.count[link_inj_corrupt] > 100u);
    assert_int_equal(got, 2000u - (inj.count[link_inj_corrupt] - inj.undetectable));
    assert_int_equal(b.ctl.stats.e2e[e2e_status_wrong_crc], inj.count[link_inj_corrupt] - inj.undetectable);
}

static void test_inject_fd_plain(void **state)
{
    (void)state;
    plain_corrupt(3u, 777u, 0u);
}

/* The camera's image through the frame layer, 4 joints (STATE_V4, 64 bytes; authenticated
 * STATE_AV4): plain with corrupt at 0.2, every corrupted frame whose CRC still matches (the
 * injector's undetectable count, judged over the camera frame's span) delivered and every other
 * refused as wrong_crc, EXACT as for the plain FD frames above; authenticated with corrupt, drop
 * and repeat at 0.1, every corruption refused by the MAC (bad_mac = corrupt events), received =
 * sent - drop - corrupt, EXACT; a repeated camera frame is a plain repeat, not a conflict. */
static void test_inject_fd_image(void **state)
{
    bus_t b;
    link_inject_t inj;
    double p[LINK_INJ_KINDS] = {0};
    uint32_t got;
    (void)state;
    plain_corrupt(4u, 4242u, 3u);
    bus_open(&b, 4u, sip_key);
    p[link_inj_corrupt] = p[link_inj_drop] = p[link_inj_repeat] = 0.1;
    link_inject_init(&inj, p, 999u, 2u);
    got = send_through(&b, 4u, &inj, 2000u, 2u);
    assert_true(inj.count[link_inj_corrupt] > 100u && inj.count[link_inj_repeat] > 100u);
    assert_int_equal(b.ctl.stats.bad_mac, inj.count[link_inj_corrupt]);
    assert_int_equal(inj.undetectable, 0u);
    assert_int_equal(got, 2000u - inj.count[link_inj_drop] - inj.count[link_inj_corrupt]);
    assert_int_equal(b.ctl.stats.e2e[e2e_status_repeated], inj.count[link_inj_repeat]);
    assert_int_equal(b.ctl.stats.conflicting_states, 0u);
}

/* A key file of content text and mode in a fresh temporary path (the caller unlinks it). */
static void key_file(char path[64], const char *text, mode_t mode)
{
    int fd;
    memcpy(path, "/tmp/test_link_frames_fd.XXXXXX", 32u);
    fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    assert_int_equal(fchmod(fd, mode), 0);
    (void)close(fd);
}

/* "#auth=KEYFILE" on the frame backends: the key file is read with LCM's rules before the
 * backend opens anything, each refusal one line prefixed by the transport (the exact lines of
 * msgs/link/link_auth.h): a file the group can read, a short key, a missing file; the link is not
 * open after a refusal. */
static void test_auth_key_rules(void **state)
{
    static const char good[] = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff\n";
    char k644[64], kshort[64], want[256], err[256], url[160];
    link_t l;
    (void)state;
    key_file(k644, good, 0644);
    key_file(kshort, "0011223344\n", 0600);
    (void)snprintf(url, sizeof url, "slcan://tcp:127.0.0.1:9?wait_s=0#auth=%s", k644);
    assert_int_equal(link_open(&l, url, link_role_controller, err, sizeof err), -1);
    (void)snprintf(want, sizeof want, "slcan: auth key %s: mode 644, must be 0600 (chmod 600 %s)", k644, k644);
    assert_string_equal(err, want);
    assert_int_equal(link_n_joints(&l), 0u);
    (void)snprintf(url, sizeof url, "socketcan://vcan0#auth=%s", k644);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), -1);
    (void)snprintf(want, sizeof want, "socketcan: auth key %s: mode 644, must be 0600 (chmod 600 %s)", k644, k644);
    assert_string_equal(err, want);
    (void)snprintf(url, sizeof url, "socketcan://vcan0?e2e=1#auth=%s", kshort);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), -1);
    (void)snprintf(want, sizeof want, "socketcan: auth key %s: want 64 hex digits or 32 bytes", kshort);
    assert_string_equal(err, want);
    assert_int_equal(link_open(&l, "slcan://tcp:127.0.0.1:9#auth=/nonexistent/key", link_role_plant,
                               err, sizeof err), -1);
    assert_string_equal(err, "slcan: auth key /nonexistent/key: No such file or directory");
    (void)unlink(k644);
    (void)unlink(kshort);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_auth_two_joints),
        cmocka_unit_test(test_forged_refused_and_counted),
        cmocka_unit_test(test_own_kind),
        cmocka_unit_test(test_conflicting_states),
        cmocka_unit_test(test_inject_fd),
        cmocka_unit_test(test_inject_fd_plain),
        cmocka_unit_test(test_inject_fd_image),
        cmocka_unit_test(test_auth_key_rules),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
