/*
 * tests/msgs/test_can_fd_auth.c - the authenticated CAN FD frames (msgs/can_fd_codec.h,
 * CMD_A<n> / STATE_A<n> of msgs/robot_fd.dbc): the tag's format rebuilt here from its definition
 * with libsodium's SipHash-2-4, forged, wrong-key,
 * unauthenticated and stale frames refused by the MAC without touching E2E, the second-sender
 * conflict check of the FD receivers, and can_fd_tag_ok for the frames a node hears of its own
 * kind.
 *
 * The codec takes its MAC from the caller (can_fd_mac_t); here it is crypto_shorthash, the one the
 * link layer gives it (msgs/link/link_auth.c). A forged tag passes with probability 2^-48 per
 * frame (docs/wire.md), so "every forged frame refused" over the 10^3 - 10^4 frames of a test
 * fails by chance with probability below 4 x 10^-11: the assertions are exact.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include <sodium.h>

#include "msgs/can_fd_codec.h"

static unsigned char key_a[crypto_shorthash_KEYBYTES], key_b[crypto_shorthash_KEYBYTES];

static void sip(const void *key, const uint8_t *msg, size_t n, uint8_t out[CAN_FD_MAC_LEN])
{
    (void)crypto_shorthash(out, msg, (unsigned long long)n, key);
}

static const can_fd_mac_t mac_a = {sip, key_a};
static const can_fd_mac_t mac_b = {sip, key_b};

static int setup(void **state)
{
    unsigned k;
    (void)state;
    if (sodium_init() < 0) {
        return -1;
    }
    for (k = 0u; k < sizeof key_a; k++) { /* fixed keys: the test is reproducible */
        key_a[k] = (unsigned char)(k * 7u + 1u);
        key_b[k] = (unsigned char)(k * 7u + 2u);
    }
    return 0;
}

static void make_cmd(wire_cmd_t *c, unsigned n, uint32_t i)
{
    unsigned j;
    memset(c, 0, sizeof *c);
    c->seq = 0xFFFFFFF0u + i;
    c->t_send_ns = 5000000000ull + 1000000ull * i;
    c->n_joints = (uint8_t)n;
    c->flags = (uint8_t)(i % 4u);
    for (j = 0u; j < n; j++) {
        c->mode[j] = (uint8_t)((i + j) % 4u);
        c->u[j] = ((float)i - 7.5f) * 3.25f * (float)(j + 1u);
    }
}

static void make_state(wire_state_t *s, unsigned n, uint32_t cmd_seq, uint32_t i)
{
    unsigned j;
    memset(s, 0, sizeof *s);
    s->cmd_seq = cmd_seq;
    s->t_send_ns = 9000000000ull + 1000000ull * i;
    s->t_cmd_rx_ns = s->t_send_ns - 250000u;
    s->n_joints = (uint8_t)n;
    s->status = (uint16_t)(i & 0x3Fu);
    for (j = 0u; j < n; j++) {
        s->enc_gray[j] = (uint16_t)(0x8000u + 977u * i + j);
        s->enc_incr_counts[j] = 1000 * (int32_t)i + (int32_t)j;
    }
    s->wheel_counts[0] = 100 * (int32_t)i;
    s->force_raw[1] = 32767;
}

static uint32_t e2e_total(const can_fd_rx_t *rx)
{
    uint32_t sum = 0u;
    unsigned k;
    for (k = 0u; k < (unsigned)E2E_STATUS_COUNT; k++) {
        sum += rx->e2e.count[k];
    }
    return sum;
}

/* Ids 0xE0 + n and 0xF0 + n for every count 1..4; lengths the smallest CAN FD length holding the
 * signals (8 + 4 n, 17 + 4 n bytes) and the 6-byte MAC; no data id (low byte) shared with a
 * classic or an unauthenticated FD frame; the bus time per period as the frames' sum. */
static void test_ids_and_lengths(void **state)
{
    static const unsigned cmd_len[5] = {0u, 20u, 24u, 32u, 32u};
    static const unsigned state_len[5] = {0u, 32u, 32u, 48u, 48u};
    static const uint32_t others[12] = {0x21u, 0x41u, 0x29u, 0x49u, 0x2Au, 0x4Au,
                                        0xC1u, 0xC3u, 0xC4u, 0xD1u, 0xD3u, 0xD4u};
    unsigned n, k;
    (void)state;
    assert_int_equal(CAN_FD_TAG_LEN, 6u);
    for (n = 0u; n <= 5u; n++) {
        const int ok = n >= 1u && n <= 4u;
        assert_int_equal(can_fd_auth_cmd_id(n), ok ? 0xE0u + n : 0u);
        assert_int_equal(can_fd_auth_state_id(n), ok ? 0xF0u + n : 0u);
        assert_int_equal(can_fd_auth_cmd_len(n), ok ? cmd_len[n] : 0u);
        assert_int_equal(can_fd_auth_state_len(n), ok ? state_len[n] : 0u);
        if (ok) {
            assert_true(8u + 4u * n + CAN_FD_TAG_LEN <= cmd_len[n]);
            assert_true(17u + 4u * n + CAN_FD_TAG_LEN <= state_len[n]);
            assert_int_equal(can_fd_auth_cmd_count_of(0xE0u + n), n);
            assert_int_equal(can_fd_auth_state_count_of(0xF0u + n), n);
            assert_int_equal(can_fd_auth_cmd_count_of(0xF0u + n), 0u);
            assert_int_equal(can_fd_cmd_count_of(0xE0u + n), 0u);
            for (k = 0u; k < 12u; k++) {
                assert_true(can_fd_auth_cmd_id(n) != others[k] && can_fd_auth_state_id(n) != others[k]);
            }
            assert_int_equal(can_fd_auth_period_ns(n, 1),
                             can_fd_frame_ns(cmd_len[n], 1) + can_fd_frame_ns(state_len[n], 1));
        }
    }
}

/* The tag is the first 6 bytes of SipHash-2-4 of id (LE 2) | len | data before the tag | FV (LE
 * 4), rebuilt here byte by byte: a command's FV its seq, a state's its full cmd_seq (the frame
 * carries 0x2345, the MAC 0x00012345); the CRC-8H2F covers bytes 1 .. len - 7 and the data id. */
static void test_tag_format(void **state)
{
    can_fd_tx_t tc, ts;
    can_fd_frame_t f;
    wire_cmd_t c;
    wire_state_t s;
    uint8_t in[80], full[8], crc_in[64];
    unsigned n;
    (void)state;
    assert_int_equal(can_fd_cmd_tx_init_auth(&tc, 2u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_state_tx_init_auth(&ts, 2u, e2e_profile_02, &mac_a), 0);
    make_cmd(&c, 2u, 3u);
    can_fd_cmd_encode(&tc, &c, &f);
    assert_int_equal(f.id, 0xE2u);
    assert_int_equal(f.len, 24u);
    n = f.len - CAN_FD_TAG_LEN;
    in[0] = 0xE2u;
    in[1] = 0x00u;
    in[2] = 24u;
    memcpy(&in[3], f.data, n);
    in[3u + n] = (uint8_t)(c.seq & 0xFFu);
    in[4u + n] = (uint8_t)((c.seq >> 8) & 0xFFu);
    in[5u + n] = (uint8_t)((c.seq >> 16) & 0xFFu);
    in[6u + n] = (uint8_t)(c.seq >> 24);
    (void)crypto_shorthash(full, in, n + 7u, key_a);
    assert_memory_equal(&f.data[n], full, CAN_FD_TAG_LEN);
    assert_int_equal(f.data[2] | (f.data[3] << 8), c.seq & 0xFFFFu);
    memcpy(crc_in, &f.data[1], n - 1u);
    crc_in[n - 1u] = 0xE2u; /* Profile 2: the data id after the bytes */
    assert_int_equal(f.data[0], e2e_crc8_h2f(crc_in, n));

    make_state(&s, 2u, 0x00012345u, 1u);
    can_fd_state_encode(&ts, &s, &f);
    assert_int_equal(f.id, 0xF2u);
    assert_int_equal(f.len, 32u);
    n = f.len - CAN_FD_TAG_LEN;
    assert_int_equal(f.data[3] | (f.data[4] << 8), 0x2345u);
    in[0] = 0xF2u;
    in[1] = 0x00u;
    in[2] = 32u;
    memcpy(&in[3], f.data, n);
    in[3u + n] = 0x45u;
    in[4u + n] = 0x23u;
    in[5u + n] = 0x01u;
    in[6u + n] = 0x00u;
    (void)crypto_shorthash(full, in, n + 7u, key_a);
    assert_memory_equal(&f.data[n], full, CAN_FD_TAG_LEN);
    for (unsigned k = 25u; k < n; k++) {
        assert_int_equal(f.data[k], 0u); /* between the signals (25 bytes) and the MAC: zero */
    }
}

/* An attacker without the key: 1000 forged states (the genuine frame with +2000 counts on joint
 * 0, the next counter and a valid CRC, a random tag) between genuine ones. Every forged frame is
 * can_codec_bad_mac (bad_mac 1000) and touches no E2E state (the counts stay those of the 1001
 * genuine frames, all initial or ok: the genuine stream is unaffected); the same under another
 * key (wrong_key) for 1000 genuine-looking frames. */
static void test_forged_and_wrong_key(void **state)
{
    can_fd_tx_t ts, tb;
    can_fd_rx_t rs;
    can_fd_frame_t f, forged;
    wire_state_t s, got;
    e2e_status_t es;
    uint32_t i;
    (void)state;
    assert_int_equal(can_fd_state_tx_init_auth(&ts, 2u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_state_tx_init_auth(&tb, 2u, e2e_profile_02, &mac_b), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&rs, 2u, e2e_profile_02, 3u, &mac_a), 0);
    for (i = 0u; i <= 1000u; i++) {
        make_state(&s, 2u, 100u + i, i);
        can_fd_state_encode(&ts, &s, &f);
        can_fd_state_rx_set_cmd_seq_ref(&rs, 100u + i);
        assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_complete);
        assert_int_equal(es, i == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(got.enc_gray[0], s.enc_gray[0]);
        if (i == 1000u) {
            break;
        }
        /* the forgery: next counter, +2000 on the Gray word of joint 0, CRC made valid */
        forged = f;
        forged.data[1] = (uint8_t)((forged.data[1] & 0xF0u) | ((forged.data[1] + 1u) & 0x0Fu));
        forged.data[17] = (uint8_t)(forged.data[17] + 0xD0u);
        forged.data[18] = (uint8_t)(forged.data[18] + 0x07u);
        {
            uint8_t crc_in[64];
            const unsigned n = forged.len - CAN_FD_TAG_LEN;
            memcpy(crc_in, &forged.data[1], n - 1u);
            crc_in[n - 1u] = 0xF2u;
            forged.data[0] = e2e_crc8_h2f(crc_in, n);
            assert_true(can_fd_frame_crc_ok(e2e_profile_02, &forged));
        }
        randombytes_buf(&forged.data[forged.len - CAN_FD_TAG_LEN], CAN_FD_TAG_LEN);
        assert_int_equal(can_fd_state_put(&rs, &forged, 0u, &got, &es), can_codec_bad_mac);
    }
    assert_int_equal(rs.bad_mac, 1000u);
    assert_int_equal(e2e_total(&rs), 1001u);
    assert_int_equal(rs.e2e.count[e2e_status_ok], 1000u);
    assert_int_equal(rs.conflicts, 0u);
    for (i = 0u; i < 1000u; i++) {
        make_state(&s, 2u, 2000u + i, i);
        can_fd_state_encode(&tb, &s, &f);
        can_fd_state_rx_set_cmd_seq_ref(&rs, 2000u + i);
        assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_bad_mac);
    }
    assert_int_equal(rs.bad_mac, 2000u);
    assert_int_equal(e2e_total(&rs), 1001u);
}

/* Every single-bit flip of an authenticated command frame (payload, padding, CRC or tag) is
 * refused by the MAC before E2E sees it: 8 x 24 frames, all bad_mac, no E2E count. */
static void test_every_bit_flip(void **state)
{
    can_fd_tx_t tc;
    can_fd_rx_t rc;
    can_fd_frame_t f, bad;
    wire_cmd_t c, got;
    e2e_status_t es;
    unsigned bit;
    (void)state;
    assert_int_equal(can_fd_cmd_tx_init_auth(&tc, 2u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_cmd_rx_init_auth(&rc, 2u, e2e_profile_02, 3u, &mac_a), 0);
    make_cmd(&c, 2u, 9u);
    can_fd_cmd_encode(&tc, &c, &f);
    for (bit = 0u; bit < 8u * f.len; bit++) {
        bad = f;
        bad.data[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        assert_int_equal(can_fd_cmd_put(&rc, &bad, 0u, &got, &es), can_codec_bad_mac);
    }
    bad = f;
    bad.len = 32u; /* the other length: no MAC where it should be */
    assert_int_equal(can_fd_cmd_put(&rc, &bad, 0u, &got, &es), can_codec_bad_mac);
    assert_int_equal(rc.bad_mac, 8u * 24u + 1u);
    assert_int_equal(e2e_total(&rc), 0u);
    assert_int_equal(can_fd_cmd_put(&rc, &f, 0u, &got, &es), can_codec_complete);
}

/* Kinds across the two modes: an unauthenticated frame of the receiver's kind (any count) at an
 * authenticated receiver is a missing MAC (bad_mac); an authenticated frame at an unauthenticated
 * receiver is not its own (not_ours); an authenticated frame of another count with a valid CRC is
 * other_count (wrong_joints at the link), nothing else touched. */
static void test_kinds_across_modes(void **state)
{
    can_fd_tx_t plain, tagged, tagged4;
    can_fd_rx_t rx_auth, rx_plain;
    can_fd_frame_t f;
    wire_cmd_t c, got;
    e2e_status_t es;
    (void)state;
    assert_int_equal(can_fd_cmd_tx_init(&plain, 3u, e2e_profile_02), 0);
    assert_int_equal(can_fd_cmd_tx_init_auth(&tagged, 3u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_cmd_tx_init_auth(&tagged4, 4u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_cmd_rx_init_auth(&rx_auth, 3u, e2e_profile_02, 3u, &mac_a), 0);
    assert_int_equal(can_fd_cmd_rx_init(&rx_plain, 3u, e2e_profile_02, 3u), 0);
    assert_int_equal(can_fd_cmd_rx_init_auth(&rx_plain, 2u, e2e_profile_02, 3u, NULL), -1); /* 2: classic */
    assert_int_equal(can_fd_cmd_rx_init(&rx_plain, 3u, e2e_profile_02, 3u), 0);
    make_cmd(&c, 3u, 1u);
    can_fd_cmd_encode(&plain, &c, &f);
    assert_int_equal(can_fd_cmd_put(&rx_auth, &f, 0u, &got, &es), can_codec_bad_mac);
    can_fd_cmd_encode(&tagged, &c, &f);
    assert_int_equal(can_fd_cmd_put(&rx_plain, &f, 0u, &got, &es), can_codec_not_ours);
    make_cmd(&c, 4u, 1u);
    can_fd_cmd_encode(&tagged4, &c, &f);
    assert_int_equal(can_fd_cmd_put(&rx_auth, &f, 0u, &got, &es), can_codec_other_count);
    assert_int_equal(rx_auth.bad_mac, 1u);
    assert_int_equal(rx_auth.other_count, 1u);
    assert_int_equal(e2e_total(&rx_auth) + e2e_total(&rx_plain), 0u);
}

/* Freshness: a state recorded when the receiver's reference was 1000 and replayed when it is
 * 1000 + 40000 (more than 2^15 commands later: the 16 bits extend to another full cmd_seq) fails
 * the MAC; replayed at once (same reference) it passes the MAC and E2E calls it repeated (the same
 * bytes: no conflict). */
static void test_stale_freshness(void **state)
{
    can_fd_tx_t ts;
    can_fd_rx_t rs;
    can_fd_frame_t f;
    wire_state_t s, got;
    e2e_status_t es;
    (void)state;
    assert_int_equal(can_fd_state_tx_init_auth(&ts, 1u, e2e_profile_02, &mac_a), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&rs, 1u, e2e_profile_02, 3u, &mac_a), 0);
    make_state(&s, 1u, 1000u, 0u);
    can_fd_state_encode(&ts, &s, &f);
    can_fd_state_rx_set_cmd_seq_ref(&rs, 1000u);
    assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_complete);
    assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_rejected);
    assert_int_equal(es, e2e_status_repeated);
    assert_int_equal(rs.conflicts, 0u);
    assert_true(can_fd_tag_ok(&mac_a, &f, 1000u));
    assert_true(can_fd_tag_ok(&mac_a, &f, 1000u + 30000u)); /* still extends to 1000 */
    assert_false(can_fd_tag_ok(&mac_a, &f, 1000u + 40000u));
    assert_false(can_fd_tag_ok(&mac_b, &f, 1000u));
    can_fd_state_rx_set_cmd_seq_ref(&rs, 1000u + 40000u);
    assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_bad_mac);
    assert_int_equal(rs.bad_mac, 1u);
}

/* The second-sender check of the FD receivers (plain and authenticated): a frame repeating the
 * last usable frame's counter with other bytes (a second plant that took the genuine one's
 * counter, tagged with the key: a stolen key, or an unauthenticated link) counts one conflict
 * and is not delivered; the genuine frame twice stays a plain repeat; the next genuine one is ok. */
static void test_conflicts(void **state)
{
    const can_fd_mac_t *const macs[2] = {NULL, &mac_a};
    unsigned m;
    (void)state;
    for (m = 0u; m < 2u; m++) {
        can_fd_tx_t genuine, second;
        can_fd_rx_t rs;
        can_fd_frame_t f, g;
        wire_state_t s, got;
        e2e_status_t es;
        assert_int_equal(can_fd_state_tx_init_auth(&genuine, 4u, e2e_profile_02, macs[m]), 0);
        assert_int_equal(can_fd_state_tx_init_auth(&second, 4u, e2e_profile_02, macs[m]), 0);
        assert_int_equal(can_fd_state_rx_init_auth(&rs, 4u, e2e_profile_02, 3u, macs[m]), 0);
        can_fd_state_rx_set_cmd_seq_ref(&rs, 7u);
        make_state(&s, 4u, 7u, 0u);
        can_fd_state_encode(&genuine, &s, &f);
        s.enc_gray[0] = (uint16_t)(s.enc_gray[0] + 2000u);
        can_fd_state_encode(&second, &s, &g); /* the same counter 0, other bytes */
        assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_complete);
        assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_rejected);
        assert_int_equal(rs.conflicts, 0u);
        assert_int_equal(can_fd_state_put(&rs, &g, 0u, &got, &es), can_codec_rejected);
        assert_int_equal(es, e2e_status_repeated);
        assert_int_equal(rs.conflicts, 1u);
        assert_int_equal(rs.e2e.count[e2e_status_repeated], 2u);
        make_state(&s, 4u, 8u, 1u);
        can_fd_state_encode(&genuine, &s, &f);
        can_fd_state_rx_set_cmd_seq_ref(&rs, 8u);
        assert_int_equal(can_fd_state_put(&rs, &f, 0u, &got, &es), can_codec_complete);
        assert_int_equal(es, e2e_status_ok);
        assert_int_equal(rs.conflicts, 1u);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ids_and_lengths),
        cmocka_unit_test(test_tag_format),
        cmocka_unit_test(test_forged_and_wrong_key),
        cmocka_unit_test(test_every_bit_flip),
        cmocka_unit_test(test_kinds_across_modes),
        cmocka_unit_test(test_stale_freshness),
        cmocka_unit_test(test_conflicts),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
