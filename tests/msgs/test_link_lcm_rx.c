/*
 * tests/msgs/test_link_lcm_rx.c - the LCM receive path of msgs/link/link_lcm.c on the bytes as
 * they arrive, and the bytes its send path produces. LCM runs over memq:// (in process, no
 * network): raw bytes published on the lcm_t of a link reach that link's own subscription.
 *
 * White-box (docs/conventions.md, "Build layout"): the lcm_t a link publishes on is internal,
 * so this file #includes link_lcm.c (only the lcm_impl_t fields lcm and lay are read).
 *
 * Every check is exact (counts and bytes). The CRC-32 reference is the bit-wise definition
 * (tests/common/crc32_ref.h), over the received bytes with the last 4 (the crc field: the .lcm
 * files of msgs/lcm/ declare it last, so it is the last int32 of the encoding) taken as zero;
 * the valid messages are built with the generated encoder and that reference, not with the
 * link's own sealing.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <time.h>
#include <cmocka.h>

#include "msgs/link/link_lcm.c"
#include "tests/common/crc32_ref.h"
#include "tests/common/lcm_capture.h"

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

/* fd 1 and 2 go to a temporary file between quiet_begin and quiet_end; quiet_end returns how
 * many bytes were written to them meanwhile. */
typedef struct {
    int saved[2];
    FILE *sink;
} quiet_t;

static void quiet_begin(quiet_t *q)
{
    int k;
    fflush(stdout);
    fflush(stderr);
    q->sink = tmpfile();
    assert_non_null(q->sink);
    for (k = 0; k < 2; k++) {
        q->saved[k] = dup(k + 1);
        assert_true(q->saved[k] >= 0);
        assert_true(dup2(fileno(q->sink), k + 1) == k + 1);
    }
}

static long quiet_end(quiet_t *q)
{
    long n;
    int k;
    fflush(stdout);
    fflush(stderr);
    for (k = 0; k < 2; k++) {
        assert_true(dup2(q->saved[k], k + 1) == k + 1);
        (void)close(q->saved[k]);
    }
    assert_int_equal(fseek(q->sink, 0L, SEEK_END), 0);
    n = ftell(q->sink);
    (void)fclose(q->sink);
    return n;
}

/* A command with counter `counter` and a correct CRC (reference CRC, generated encoder). */
static int make_cmd_bytes(uint8_t *buf, size_t cap, uint32_t seq, int8_t counter)
{
    robot_joint_cmd_t m;
    int n;
    memset(&m, 0, sizeof m);
    m.seq = (int32_t)seq;
    m.t_send_ns = 123456789;
    m.mode[0] = 1;
    m.mode[1] = 2;
    m.u[0] = 1.5f;
    m.u[1] = -2.25f;
    m.flags = 0;
    m.e2e_counter = counter;
    n = robot_joint_cmd_t_encode(buf, 0, (int)cap, &m);
    assert_true(n > 8);
    m.crc = (int32_t)crc32_ref(buf, (size_t)n, (size_t)n - 4u);
    assert_int_equal(robot_joint_cmd_t_encode(buf, 0, (int)cap, &m), n);
    return n;
}

/* The layout found at open time: for every type, the encoded size of the generated code and
 * the crc field in the last 4 bytes (as msgs/lcm/ declares it). */
static void test_layouts(void **state)
{
    link_t l;
    char err[256];
    robot_joint_cmd_t c;
    robot_joint_state_t s;
    robot_status_t st;
    robot_timing_t t;
    const lcm_impl_t *im;
    int sizes[tx_n];
    unsigned k;
    (void)state;
    memset(&c, 0, sizeof c);
    memset(&s, 0, sizeof s);
    memset(&st, 0, sizeof st);
    memset(&t, 0, sizeof t);
    sizes[tx_cmd] = robot_joint_cmd_t_encoded_size(&c);
    sizes[tx_state] = robot_joint_state_t_encoded_size(&s);
    sizes[tx_status] = robot_status_t_encoded_size(&st);
    sizes[tx_timing] = robot_timing_t_encoded_size(&t);
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    im = l.impl;
    for (k = 0u; k < (unsigned)tx_n; k++) {
        assert_int_equal(im->lay[k].size, sizes[k]);
        assert_int_equal(im->lay[k].crc_off, (size_t)sizes[k] - 4u);
    }
    link_close(&l);
}

/* The send path encodes once and patches the CRC in: the published bytes decode to what was sent
 * and carry the reference CRC of themselves (crc field as zero), for 20 consecutive commands
 * (counters 0..14, then the wrap). */
static void test_sent_bytes_carry_their_crc(void **state)
{
    link_t l;
    char err[256];
    capture_t cap;
    lcm_impl_t *im;
    lcm_subscription_t *sub;
    uint32_t i;
    (void)state;
    memset(&cap, 0, sizeof cap);
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    im = l.impl;
    sub = lcm_subscribe(im->lcm, LINK_CHANNEL_CMD, on_capture, &cap);
    assert_non_null(sub);
    for (i = 0u; i < 20u; i++) {
        wire_cmd_t w;
        robot_joint_cmd_t m;
        memset(&w, 0, sizeof w);
        w.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */
        w.seq = 0xFFFFFFF0u + i;
        w.t_send_ns = 1000u * i;
        w.mode[0] = 3;
        w.u[0] = (float)i * 0.25f;
        w.u[1] = -1.0f;
        w.flags = 2;
        assert_int_equal(link_send_cmd(&l, &w), link_ok);
        assert_int_equal(lcm_handle(im->lcm), 0);
        assert_int_equal(cap.count, i + 1u);
        assert_int_equal(robot_joint_cmd_t_decode(cap.data, 0, (int)cap.n, &m), (int)cap.n);
        assert_true(be32(&cap.data[cap.n - 4u]) == crc32_ref(cap.data, cap.n, cap.n - 4u));
        assert_true((uint32_t)m.seq == w.seq && (uint64_t)m.t_send_ns == w.t_send_ns);
        assert_int_equal(m.e2e_counter, (int8_t)(i % 15u));
        assert_true(m.mode[0] == 3 && m.flags == 2);
        assert_memory_equal(&m.u[0], &w.u[0], sizeof m.u[0]);
    }
    (void)lcm_unsubscribe(im->lcm, sub);
    link_close(&l);
}

/* Publish n bytes on the plant's command channel and try one receive (timeout 0). */
static link_result_t offer(link_t *l, const uint8_t *d, size_t n, wire_cmd_t *got,
                           link_rx_info_t *info)
{
    lcm_impl_t *im = l->impl;
    assert_int_equal(lcm_publish(im->lcm, LINK_CHANNEL_CMD, d, (unsigned)n), 0);
    return link_recv_cmd(l, got, 0, info);
}

/* What arrives is judged as it arrived: a valid message followed by junk bytes and a truncated
 * one are counted wrong_length, garbage, an empty message and a message of another type are
 * counted undecodable, a changed byte under an unchanged CRC is wrong_crc; none is delivered,
 * none touches the E2E counter state (the next valid message, counter + 1 of the last one
 * delivered, is ok), and nothing is printed on stdout or stderr. */
static void test_received_bytes_judged_as_they_arrived(void **state)
{
    link_t l;
    char err[256];
    uint8_t ok0[ENC_BUF_MAX], ok1[ENC_BUF_MAX], buf[ENC_BUF_MAX + 8u];
    wire_cmd_t got;
    link_rx_info_t info;
    const link_stats_t *st;
    quiet_t q;
    link_result_t r[9];
    int n, k;
    (void)state;
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_plant, err, sizeof err), 0);
    n = make_cmd_bytes(ok0, sizeof ok0, 41u, 0);
    assert_int_equal(make_cmd_bytes(ok1, sizeof ok1, 42u, 1), n);

    quiet_begin(&q);
    r[0] = offer(&l, ok0, (size_t)n, &got, &info); /* initial: delivered */
    memcpy(buf, ok1, (size_t)n);
    memcpy(&buf[n], "JUNK!", 5u);
    r[1] = offer(&l, buf, (size_t)n + 5u, &got, &info);           /* valid + junk */
    r[2] = offer(&l, buf, (size_t)n + 1u, &got, &info);           /* valid + one byte */
    r[3] = offer(&l, ok1, (size_t)n - 1u, &got, &info);           /* truncated */
    for (k = 0; k < n; k++) {
        buf[k] = (uint8_t)(k * 37 + 11);
    }
    r[4] = offer(&l, buf, (size_t)n, &got, &info);                /* garbage, right length */
    r[5] = offer(&l, buf, 0u, &got, &info);                       /* empty */
    {
        robot_joint_state_t s;
        int ns;
        memset(&s, 0, sizeof s);
        ns = robot_joint_state_t_encode(buf, 0, (int)sizeof buf, &s);
        r[6] = offer(&l, buf, (size_t)ns, &got, &info);           /* a state on ROBOT_CMD */
    }
    memcpy(buf, ok1, (size_t)n);
    buf[12] ^= 0x01u;
    r[7] = offer(&l, buf, (size_t)n, &got, &info);                /* a bit changed, crc kept */
    r[8] = offer(&l, ok1, (size_t)n, &got, &info);                /* next valid */
    assert_int_equal(quiet_end(&q), 0);

    assert_int_equal(r[0], link_ok);
    for (k = 1; k < 8; k++) {
        assert_int_equal(r[k], link_timeout);
    }
    assert_int_equal(r[8], link_ok);
    assert_int_equal(info.e2e, e2e_status_ok);
    assert_int_equal(info.rejected, 1u); /* only the wrong_crc message is an E2E rejection */
    assert_int_equal(got.seq, 42u);
    st = link_get_stats(&l);
    assert_int_equal(st->wrong_length, 3u);
    assert_int_equal(st->undecodable, 3u);
    assert_int_equal(st->received, 2u);
    assert_int_equal(st->rejected, 1u);
    assert_int_equal(st->e2e[e2e_status_wrong_crc], 1u);
    assert_int_equal(st->e2e[e2e_status_initial], 1u);
    assert_int_equal(st->e2e[e2e_status_ok], 1u);
    link_close(&l);
}

/* CLOCK_REALTIME microseconds of the CLOCK_MONOTONIC time mono_ns (as liblcm stamps recv_utime). */
static int64_t real_us_of(uint64_t mono_ns)
{
    struct timespec rt;
    const uint64_t m = link_now_ns();
    (void)clock_gettime(CLOCK_REALTIME, &rt);
    return ((int64_t)rt.tv_sec * 1000000000 + rt.tv_nsec - (int64_t)(m - mono_ns)) / 1000;
}

/* The echo window (LCM_ECHO_MAX_NS, 500 ms) is judged against when the echo arrived, liblcm's
 * receive stamp, not when the link reads it: our own command, sent 600 ms ago, stamped 100 ms
 * after its send and read only now, is ours (foreign_cmds 0); the same bytes stamped now (600 ms
 * after the send: a replay) are foreign (1), and so are they without a stamp (recv_utime 0: the
 * read time, now). The bound between 100 and 600 ms leaves 400 ms for the clock conversion's
 * error (under 10 us) and this test's own run time. */
static void test_echo_window_on_the_receive_stamp(void **state)
{
    link_t l;
    char err[256];
    capture_t cap;
    lcm_impl_t *im;
    lcm_subscription_t *sub;
    lcm_recv_buf_t rb;
    wire_cmd_t w;
    unsigned i;
    (void)state;
    memset(&cap, 0, sizeof cap);
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    im = l.impl;
    sub = lcm_subscribe(im->lcm, LINK_CHANNEL_CMD, on_capture, &cap);
    memset(&w, 0, sizeof w);
    w.n_joints = WIRE_N_JOINTS;
    w.seq = 42u;
    assert_int_equal(link_send_cmd(&l, &w), link_ok);
    assert_int_equal(lcm_handle(im->lcm), 0); /* the capture, and the link's own echo check */
    assert_int_equal(cap.count, 1u);
    assert_int_equal(l.stats.foreign_cmds, 0u);
    i = w.seq % LCM_SENT_RING;
    im->sent_ns[i] = link_now_ns() - 600000000u; /* as if sent 600 ms ago */
    memset(&rb, 0, sizeof rb);
    rb.data = cap.data;
    rb.data_size = (uint32_t)cap.n;
    rb.recv_utime = real_us_of(im->sent_ns[i] + 100000000u);
    on_own_cmd(&rb, LINK_CHANNEL_CMD, im);
    assert_int_equal(l.stats.foreign_cmds, 0u);
    rb.recv_utime = real_us_of(link_now_ns());
    on_own_cmd(&rb, LINK_CHANNEL_CMD, im);
    assert_int_equal(l.stats.foreign_cmds, 1u);
    rb.recv_utime = 0;
    on_own_cmd(&rb, LINK_CHANNEL_CMD, im);
    assert_int_equal(l.stats.foreign_cmds, 2u);
    (void)lcm_unsubscribe(im->lcm, sub);
    link_close(&l);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layouts),
        cmocka_unit_test(test_sent_bytes_carry_their_crc),
        cmocka_unit_test(test_received_bytes_judged_as_they_arrived),
        cmocka_unit_test(test_echo_window_on_the_receive_stamp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
