/*
 * tests/msgs/test_link_joints.c - the joint count as part of the link's contract
 * (link_open_joints, msgs/link/link.h): the count's range, every count's round trip over LCM
 * (the two-joint types for 2, joint_cmd_n_t / joint_state_n_t for the others), a send of another
 * count refused and counted, a received message of another count dropped and counted, the
 * #auth= tag on the n-joint types, and the one-line refusals of the frame transports.
 *
 * White-box (docs/conventions.md, "Build layout"): LCM runs over memq://, whose messages reach
 * only the lcm_t they were published on, so the bytes one link publishes (captured on its own
 * lcm_t) are handed to the peer link's lcm_t here; the file #includes link_lcm.c for the
 * lcm_impl_t field lcm. Every check is exact: the expected values are the ones sent, the types
 * expected are those link.h names (decoded here with the generated decoders), the CRC is the
 * bit-wise reference (tests/common/crc32_ref.h) and the tag libsodium's, derived as docs/wire.md
 * states; receives poll (timeout 0), nothing depends on timing.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <sys/stat.h>
#include <cmocka.h>

#include "msgs/link/link_lcm.c"
#include "tests/common/crc32_ref.h"
#include "tests/common/lcm_capture.h"

#define SIP_LABEL "robot-bench lcm siphash24 key" /* docs/wire.md: the derivation's label */

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

static void make_cmd(wire_cmd_t *c, unsigned n, uint32_t i)
{
    unsigned j;
    memset(c, 0, sizeof *c);
    c->seq = 100u + i;
    c->t_send_ns = 7000000000ull + i;
    c->n_joints = (uint8_t)n;
    c->flags = (uint8_t)(i % 4u);
    for (j = 0u; j < n; j++) {
        c->mode[j] = (uint8_t)((i + j) % 4u);
        c->u[j] = -1.25f * (float)(j + 1u) + (float)i;
    }
}

static void make_state(wire_state_t *s, unsigned n, uint32_t i)
{
    unsigned j;
    memset(s, 0, sizeof *s);
    s->seq = 200u + i;
    s->cmd_seq = 100u + i;
    s->t_cmd_rx_ns = 8000000000ull + i;
    s->t_send_ns = 8000000500ull + i;
    s->n_joints = (uint8_t)n;
    s->status = (uint16_t)(0x8000u | i);
    for (j = 0u; j < n; j++) {
        s->enc_gray[j] = (uint16_t)(0xF000u + 17u * j + i);
        s->enc_incr_counts[j] = -1000000 * (int32_t)(j + 1u) + (int32_t)i;
    }
    s->wheel_counts[0] = 11;
    s->wheel_counts[1] = -12;
    s->force_raw[0] = -32768;
    s->force_raw[1] = 32767;
}

/* A pair of links on two memq:// lcm_t's: what one publishes on `channel` is captured and handed
 * to the other by relay(). */
typedef struct {
    link_t ctl, plant;
    capture_t cap_cmd, cap_state;
    lcm_subscription_t *sub_cmd, *sub_state;
} pair_t;

static void pair_open(pair_t *p, unsigned n, const char *url)
{
    char err[256];
    memset(p, 0, sizeof *p);
    assert_int_equal(link_open_joints(&p->ctl, url, link_role_controller, n, err, sizeof err), 0);
    assert_int_equal(link_open_joints(&p->plant, url, link_role_plant, n, err, sizeof err), 0);
    p->sub_cmd = lcm_subscribe(((lcm_impl_t *)p->ctl.impl)->lcm, LINK_CHANNEL_CMD, on_capture, &p->cap_cmd);
    p->sub_state = lcm_subscribe(((lcm_impl_t *)p->plant.impl)->lcm, LINK_CHANNEL_STATE, on_capture,
                                 &p->cap_state);
    assert_non_null(p->sub_cmd);
    assert_non_null(p->sub_state);
}

static void pair_close(pair_t *p)
{
    (void)lcm_unsubscribe(((lcm_impl_t *)p->ctl.impl)->lcm, p->sub_cmd);
    (void)lcm_unsubscribe(((lcm_impl_t *)p->plant.impl)->lcm, p->sub_state);
    link_close(&p->ctl);
    link_close(&p->plant);
}

/* Publish bytes on a link's own lcm_t (as if from the peer). */
static void deliver(link_t *to, const char *channel, const uint8_t *d, uint32_t n)
{
    assert_int_equal(lcm_publish(((lcm_impl_t *)to->impl)->lcm, channel, d, n), 0);
}

/* 0 and 5 joints are refused with one line; 1..4 open, link_n_joints says the count; link_open
 * is two joints. */
static void test_count_range(void **state)
{
    link_t l;
    char err[256];
    unsigned n;
    (void)state;
    assert_int_equal(link_open_joints(&l, "lcm://memq://", link_role_plant, 0u, err, sizeof err), -1);
    assert_string_equal(err, "link: 0 joints: want 1..4 joints per message");
    assert_int_equal(link_n_joints(&l), 0u);
    assert_int_equal(link_open_joints(&l, "lcm://memq://", link_role_plant, 5u, err, sizeof err), -1);
    assert_string_equal(err, "link: 5 joints: want 1..4 joints per message");
    for (n = 1u; n <= 4u; n++) {
        assert_int_equal(link_open_joints(&l, "lcm://memq://", link_role_plant, n, err, sizeof err), 0);
        assert_int_equal(link_n_joints(&l), n);
        link_close(&l);
        assert_int_equal(link_n_joints(&l), 0u);
    }
    assert_int_equal(link_open(&l, "lcm://memq://", link_role_controller, err, sizeof err), 0);
    assert_int_equal(link_n_joints(&l), 2u);
    link_close(&l);
}

/* Every count, 30 exchanges: the command published is the type link.h names for the count
 * (decoded here whole by its generated decoder, n_joints in it for the n-joint type, the joints
 * beyond the count 0) with the reference CRC; the plant gets every field back exactly (LCM
 * carries the floats unchanged), n_joints the count and the rest 0; the state the same way back;
 * E2E initial then ok, nothing rejected or undecodable. */
static void test_round_trip_every_count(void **state)
{
    unsigned n;
    (void)state;
    for (n = 1u; n <= 4u; n++) {
        pair_t p;
        uint32_t i;
        pair_open(&p, n, "lcm://memq://");
        for (i = 0u; i < 30u; i++) {
            wire_cmd_t c, cg;
            wire_state_t s, sg;
            link_rx_info_t info;
            unsigned j;
            make_cmd(&c, n, i);
            assert_int_equal(link_send_cmd(&p.ctl, &c), link_ok);
            assert_int_equal(lcm_handle(((lcm_impl_t *)p.ctl.impl)->lcm), 0);
            assert_int_equal(p.cap_cmd.count, i + 1u);
            assert_true(be32(&p.cap_cmd.data[p.cap_cmd.n - 4u]) ==
                        crc32_ref(p.cap_cmd.data, p.cap_cmd.n, p.cap_cmd.n - 4u));
            if (n == 2u) {
                robot_joint_cmd_t m;
                assert_int_equal(robot_joint_cmd_t_decode(p.cap_cmd.data, 0, (int)p.cap_cmd.n, &m),
                                 (int)p.cap_cmd.n);
                assert_memory_equal(&m.u[1], &c.u[1], sizeof m.u[1]);
            } else {
                robot_joint_cmd_n_t m;
                assert_int_equal(robot_joint_cmd_n_t_decode(p.cap_cmd.data, 0, (int)p.cap_cmd.n, &m),
                                 (int)p.cap_cmd.n);
                assert_int_equal(m.n_joints, (int8_t)n);
                for (j = n; j < 4u; j++) {
                    assert_true(m.mode[j] == 0 && m.u[j] <= 0.0f && m.u[j] >= 0.0f);
                }
            }
            deliver(&p.plant, LINK_CHANNEL_CMD, p.cap_cmd.data, p.cap_cmd.n);
            assert_int_equal(link_recv_cmd(&p.plant, &cg, 0, &info), link_ok);
            assert_int_equal(info.e2e, i == 0u ? e2e_status_initial : e2e_status_ok);
            assert_memory_equal(&cg, &c, sizeof c); /* every field, padding as memset */

            make_state(&s, n, i);
            assert_int_equal(link_send_state(&p.plant, &s), link_ok);
            assert_int_equal(lcm_handle(((lcm_impl_t *)p.plant.impl)->lcm), 0);
            assert_int_equal(p.cap_state.count, i + 1u);
            if (n == 2u) {
                robot_joint_state_t m;
                assert_int_equal(robot_joint_state_t_decode(p.cap_state.data, 0, (int)p.cap_state.n, &m),
                                 (int)p.cap_state.n);
            } else {
                robot_joint_state_n_t m;
                assert_int_equal(robot_joint_state_n_t_decode(p.cap_state.data, 0, (int)p.cap_state.n, &m),
                                 (int)p.cap_state.n);
                assert_int_equal(m.n_joints, (int8_t)n);
            }
            deliver(&p.ctl, LINK_CHANNEL_STATE, p.cap_state.data, p.cap_state.n);
            assert_int_equal(link_recv_state(&p.ctl, &sg, 0, &info), link_ok);
            assert_memory_equal(&sg, &s, sizeof s);
        }
        assert_int_equal(link_get_stats(&p.plant)->received, 30u);
        assert_int_equal(link_get_stats(&p.ctl)->received, 30u);
        assert_int_equal(link_get_stats(&p.plant)->rejected + link_get_stats(&p.plant)->undecodable +
                         link_get_stats(&p.plant)->wrong_joints, 0u);
        pair_close(&p);
    }
}

/* A send whose n_joints is not the link's: link_error, one send error, nothing published. */
static void test_send_other_count(void **state)
{
    pair_t p;
    wire_cmd_t c;
    wire_state_t s;
    (void)state;
    pair_open(&p, 3u, "lcm://memq://");
    make_cmd(&c, 4u, 0u);
    assert_int_equal(link_send_cmd(&p.ctl, &c), link_error);
    c.n_joints = 0u;
    assert_int_equal(link_send_cmd(&p.ctl, &c), link_error);
    make_state(&s, 2u, 0u);
    assert_int_equal(link_send_state(&p.plant, &s), link_error);
    assert_int_equal(lcm_handle_timeout(((lcm_impl_t *)p.ctl.impl)->lcm, 0), 0);
    assert_int_equal(lcm_handle_timeout(((lcm_impl_t *)p.plant.impl)->lcm, 0), 0);
    assert_int_equal(p.cap_cmd.count + p.cap_state.count, 0u);
    assert_int_equal(link_get_stats(&p.ctl)->send_errors, 2u);
    assert_int_equal(link_get_stats(&p.plant)->send_errors, 1u);
    assert_int_equal(link_get_stats(&p.ctl)->sent + link_get_stats(&p.plant)->sent, 0u);
    pair_close(&p);
}

/* A 3-joint plant offered: a well-formed 4-joint command (counted wrong_joints), a 2-joint
 * command (another LCM type: undecodable), a 4-joint command with a broken CRC (wrong_crc, as
 * any corrupted message); none delivered, and the next 3-joint command is still E2E initial:
 * the others touched no E2E state (the broken one counts in e2e wrong_crc only). */
static void test_receive_other_count(void **state)
{
    pair_t p4, p2, p3;
    wire_cmd_t c, got;
    link_rx_info_t info;
    const link_stats_t *st;
    (void)state;
    pair_open(&p4, 4u, "lcm://memq://");
    pair_open(&p2, 2u, "lcm://memq://");
    pair_open(&p3, 3u, "lcm://memq://");
    make_cmd(&c, 4u, 0u);
    assert_int_equal(link_send_cmd(&p4.ctl, &c), link_ok);
    assert_int_equal(lcm_handle(((lcm_impl_t *)p4.ctl.impl)->lcm), 0);
    make_cmd(&c, 2u, 0u);
    assert_int_equal(link_send_cmd(&p2.ctl, &c), link_ok);
    assert_int_equal(lcm_handle(((lcm_impl_t *)p2.ctl.impl)->lcm), 0);
    deliver(&p3.plant, LINK_CHANNEL_CMD, p4.cap_cmd.data, p4.cap_cmd.n);
    assert_int_equal(link_recv_cmd(&p3.plant, &got, 0, &info), link_timeout);
    deliver(&p3.plant, LINK_CHANNEL_CMD, p2.cap_cmd.data, p2.cap_cmd.n);
    assert_int_equal(link_recv_cmd(&p3.plant, &got, 0, &info), link_timeout);
    p4.cap_cmd.data[20] ^= 0x01u;
    deliver(&p3.plant, LINK_CHANNEL_CMD, p4.cap_cmd.data, p4.cap_cmd.n);
    assert_int_equal(link_recv_cmd(&p3.plant, &got, 0, &info), link_timeout);
    st = link_get_stats(&p3.plant);
    assert_int_equal(st->wrong_joints, 1u);
    assert_int_equal(st->undecodable, 1u);
    assert_int_equal(st->e2e[e2e_status_wrong_crc], 1u);
    assert_int_equal(st->received, 0u);
    make_cmd(&c, 3u, 5u);
    assert_int_equal(link_send_cmd(&p3.ctl, &c), link_ok);
    assert_int_equal(lcm_handle(((lcm_impl_t *)p3.ctl.impl)->lcm), 0);
    deliver(&p3.plant, LINK_CHANNEL_CMD, p3.cap_cmd.data, p3.cap_cmd.n);
    assert_int_equal(link_recv_cmd(&p3.plant, &got, 0, &info), link_ok);
    assert_int_equal(info.e2e, e2e_status_initial);
    assert_int_equal(got.n_joints, 3u);
    pair_close(&p4);
    pair_close(&p2);
    pair_close(&p3);
}

/* #auth= on the n-joint types: the command published is the encoding followed by the 8-byte
 * SipHash-2-4 tag (key derived as docs/wire.md states) and is received; the same bytes without
 * the tag count bad_mac. */
static void test_auth_count(void **state)
{
    char path[64], url[128], hex[65];
    unsigned char key[32], sip[crypto_shorthash_KEYBYTES];
    uint8_t tag[8];
    pair_t p;
    wire_cmd_t c, got;
    int fd;
    size_t size;
    (void)state;
    for (unsigned i = 0u; i < 32u; i++) {
        key[i] = (unsigned char)(i * 5u + 1u);
    }
    assert_int_equal(sodium_init() >= 0, 1);
    (void)sodium_bin2hex(hex, sizeof hex, key, sizeof key);
    (void)snprintf(path, sizeof path, "/tmp/test_link_joints.XXXXXX");
    fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, hex, 64u), 64);
    assert_int_equal(fchmod(fd, 0600), 0);
    assert_int_equal(close(fd), 0);
    (void)snprintf(url, sizeof url, "lcm://memq://#auth=%s", path);
    pair_open(&p, 4u, url);
    make_cmd(&c, 4u, 1u);
    assert_int_equal(link_send_cmd(&p.ctl, &c), link_ok);
    assert_int_equal(lcm_handle(((lcm_impl_t *)p.ctl.impl)->lcm), 0);
    {
        robot_joint_cmd_n_t z;
        memset(&z, 0, sizeof z);
        size = (size_t)robot_joint_cmd_n_t_encoded_size(&z);
    }
    assert_int_equal(p.cap_cmd.n, size + 8u);
    assert_int_equal(crypto_generichash(sip, sizeof sip, (const unsigned char *)SIP_LABEL,
                                        strlen(SIP_LABEL), key, sizeof key), 0);
    assert_int_equal(crypto_shorthash(tag, p.cap_cmd.data, size, sip), 0);
    assert_memory_equal(tag, &p.cap_cmd.data[size], 8u);
    deliver(&p.plant, LINK_CHANNEL_CMD, p.cap_cmd.data, (uint32_t)size);
    assert_int_equal(link_recv_cmd(&p.plant, &got, 0, NULL), link_timeout);
    assert_int_equal(link_get_stats(&p.plant)->bad_mac, 1u);
    deliver(&p.plant, LINK_CHANNEL_CMD, p.cap_cmd.data, p.cap_cmd.n);
    assert_int_equal(link_recv_cmd(&p.plant, &got, 0, NULL), link_ok);
    assert_memory_equal(&got, &c, sizeof c);
    pair_close(&p);
    (void)unlink(path);
}

/* The frame transports refuse at open, with one line, what their bus cannot carry. slcan://
 * carries every count (CAN FD 'b' lines for 1, 3, 4), but a DEVICE with baud= must carry one
 * period's lines at 1 kHz, 10 bits a character: a command and a state line of 'b' + 3 id digits
 * + 1 DLC digit + 2 x len hex digits + '\r', len the CAN FD frame's (docs/wire.md: 24 + 48 bytes
 * for 4 joints = 54 + 102 characters; 20 + 32 for 3 = 46 + 70; 12 + 24 for 1 = 30 + 54), the 6
 * classic lines of 22 characters for 2. So 4 joints need 1.56 Mbit/s (115200 baud: 7.4 %, 156
 * x 10 / 115200 = 13.54 ms a period), 2 joints 1.32 (at 1 Mbaud 75.8 %, 1.32 ms), 3 joints 1.16
 * (86.2 %, 1.16 ms), and 1 joint (0.84 Mbit/s) fits a 1 Mbaud line: that open gets as far as the
 * device (which does not exist). Checked before any device is opened; canopen+ for every count
 * but 2. */
static void test_frame_transport_refusals(void **state)
{
    static const struct {
        const char *url;
        unsigned n;
        const char *want;
    } cases[] = {
        {"slcan:///nonexistent/x?baud=115200", 4u,
         "slcan: 4 joints need 156 characters per period (command and state lines, 10 bits each) "
         "= 1.56 Mbit/s at 1 kHz, and /nonexistent/x at 115200 baud carries 7.4 % of that (13.54 "
         "ms per period); use a faster line, a USB adapter (no line rate), slcan://tcp:, or "
         "lcm://"},
        {"slcan:///nonexistent/x?baud=1000000", 2u,
         "slcan: 2 joints need 132 characters per period (command and state lines, 10 bits each) "
         "= 1.32 Mbit/s at 1 kHz, and /nonexistent/x at 1000000 baud carries 75.8 % of that (1.32 "
         "ms per period); use a faster line, a USB adapter (no line rate), slcan://tcp:, or "
         "lcm://"},
        {"slcan:///nonexistent/x?baud=1000000", 3u,
         "slcan: 3 joints need 116 characters per period (command and state lines, 10 bits each) "
         "= 1.16 Mbit/s at 1 kHz, and /nonexistent/x at 1000000 baud carries 86.2 % of that (1.16 "
         "ms per period); use a faster line, a USB adapter (no line rate), slcan://tcp:, or "
         "lcm://"},
        {"slcan:///nonexistent/x?baud=1000000", 1u,
         "slcan: cannot open /nonexistent/x: No such file or directory"},
        {"slcan:///nonexistent/x?baud=2000000", 4u,
         "slcan: cannot open /nonexistent/x: No such file or directory"},
        {"canopen+slcan://unix:/nonexistent/x", 3u,
         "canopen: 3 joints: this profile has 2 drives (nodes=A,B)"},
    };
    link_t l;
    char err[512];
    unsigned k;
    (void)state;
    for (k = 0u; k < sizeof cases / sizeof cases[0]; k++) {
        assert_int_equal(link_open_joints(&l, cases[k].url, link_role_plant, cases[k].n, err,
                                          sizeof err), -1);
        assert_string_equal(err, cases[k].want);
    }
    /* #auth=: the authenticated frames are longer (docs/wire.md: CMD_A1 20 + STATE_A1 32 bytes
     * = 46 + 70 characters), so 1 joint needs 1.16 Mbit/s and no longer fits the 1 Mbaud line
     * it fits without a tag (the case above) */
    {
        char path[64], url[160];
        (void)snprintf(path, sizeof path, "/tmp/test_link_joints_key.XXXXXX");
        const int fd = mkstemp(path);
        assert_true(fd >= 0);
        assert_int_equal(write(fd, "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f",
                               64u), 64);
        assert_int_equal(fchmod(fd, 0600), 0);
        assert_int_equal(close(fd), 0);
        (void)snprintf(url, sizeof url, "slcan:///nonexistent/x?baud=1000000#auth=%s", path);
        assert_int_equal(link_open_joints(&l, url, link_role_plant, 1u, err, sizeof err), -1);
        assert_string_equal(err,
            "slcan: 1 joint need 116 characters per period (command and state lines, 10 bits "
            "each) = 1.16 Mbit/s at 1 kHz, and /nonexistent/x at 1000000 baud carries 86.2 % of "
            "that (1.16 ms per period); use a faster line, a USB adapter (no line rate), "
            "slcan://tcp:, or lcm://");
        (void)unlink(path);
    }
    /* two joints still get to the connection attempt (and its own error) */
    assert_int_equal(link_open_joints(&l, "slcan://unix:/nonexistent/x?wait_s=0", link_role_plant, 2u,
                                      err, sizeof err), -1);
    assert_null(strstr(err, "joints"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_count_range),
        cmocka_unit_test(test_round_trip_every_count),
        cmocka_unit_test(test_send_other_count),
        cmocka_unit_test(test_receive_other_count),
        cmocka_unit_test(test_auth_count),
        cmocka_unit_test(test_frame_transport_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
