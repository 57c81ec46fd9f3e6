/*
 * tests/msgs/test_can_fd_codec.c - wire_cmd_t / wire_state_t of 1, 3 and 4 joints <-> one CAN FD
 * frame each (msgs/can_fd_codec.h, msgs/robot_fd.dbc), and the bus-load arithmetic.
 *
 * One frame layout pinned by hand from the DBC's bit positions, the CRC recomputed here from its
 * definition (CRC-8H2F over bytes 1..len-1 then the data id, docs/wire.md), round trips of every
 * count (and of the authenticated frames of 1..4 joints), the joint count told apart by the frame id, E2E through the codec, and the bus time of
 * the frames counted field by field from ISO 11898-1. Every bound is stated where it is used.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <float.h>
#include <cmocka.h>

#include <sodium.h>

#include "msgs/can_fd_codec.h"

#define LSB 0.001f /* DBC scale of U */

/* As tests/msgs/test_can_codec.c: half an LSB of rounding plus 3 float ulps of |u|. */
static float u_bound(float u)
{
    return 0.5f * LSB + 3.0f * fabsf(u) * FLT_EPSILON;
}

static const unsigned counts[3] = {1u, 3u, 4u};

/* Ids and lengths: the ones msgs/robot_fd.dbc's header comment states (0xC0 + n, 0xD0 + n; the
 * smallest CAN FD length holding 8 + 4 n and 17 + 4 n bytes), none a classic id, all data ids
 * (low bytes) different from the classic frames' and from each other. */
static void test_ids_and_lengths(void **state)
{
    static const unsigned cmd_len[5] = {0u, 12u, 0u, 20u, 24u};
    static const unsigned state_len[5] = {0u, 24u, 0u, 32u, 48u};
    static const uint32_t classic[6] = {0x21u, 0x41u, 0x29u, 0x49u, 0x2Au, 0x4Au};
    unsigned n, k;
    (void)state;
    for (n = 0u; n <= 5u; n++) {
        const int fd = n == 1u || n == 3u || n == 4u;
        assert_int_equal(can_fd_carries(n), fd);
        assert_int_equal(can_fd_cmd_id(n), fd ? 0xC0u + n : 0u);
        assert_int_equal(can_fd_state_id(n), fd ? 0xD0u + n : 0u);
        assert_int_equal(can_fd_cmd_len(n), n <= 4u ? cmd_len[n] : 0u);
        assert_int_equal(can_fd_state_len(n), n <= 4u ? state_len[n] : 0u);
        if (fd) {
            assert_int_equal(can_fd_cmd_count_of(0xC0u + n), n);
            assert_int_equal(can_fd_state_count_of(0xD0u + n), n);
            assert_int_equal(can_fd_cmd_count_of(0xD0u + n), 0u);
            for (k = 0u; k < 6u; k++) {
                assert_true((can_fd_cmd_id(n) & 0xFFu) != classic[k]);
                assert_true((can_fd_state_id(n) & 0xFFu) != classic[k]);
            }
            assert_false(can_codec_is_cmd_id(can_fd_cmd_id(n)) || can_codec_is_state_id(can_fd_state_id(n)));
        }
    }
    assert_int_equal(can_fd_cmd_count_of(0xC2u), 0u);
}

/* CMD_N3 bytes worked out from the DBC: byte 1 bits 4-5 flags (bit 12), seq LE at byte 2, the
 * send stamp's low 16 bits of us at byte 6, joint j mode at byte 8 + 4 j and u (int24 LE, 0.001)
 * after it; counter 0 in byte 1 bits 0-3; CRC-8H2F over bytes 1..19 then DataIDList[0] = 0xC3. */
static void test_cmd_layout(void **state)
{
    can_fd_tx_t tx;
    can_fd_frame_t f;
    wire_cmd_t c;
    uint8_t want[20], crc_in[20];
    (void)state;
    memset(&c, 0, sizeof c);
    c.seq = 0x11223344u;
    c.t_send_ns = 0xABCDu * 1000u + 999u; /* 999 ns truncated: the stamp counts whole us */
    c.n_joints = 3u;
    c.flags = 2u;
    c.mode[0] = 1u; c.u[0] = 1.0f;     /* raw 1000 = 0x0003E8 */
    c.mode[1] = 2u; c.u[1] = -0.002f;  /* raw -2 = 0xFFFFFE */
    c.mode[2] = 3u; c.u[2] = 8388.607f; /* raw 0x7FFFFF */
    c.mode[3] = 1u; c.u[3] = 5.0f;     /* beyond the count: not sent */
    assert_int_equal(can_fd_cmd_tx_init(&tx, 3u, e2e_profile_02), 0);
    can_fd_cmd_encode(&tx, &c, &f);
    memset(want, 0, sizeof want);
    want[1] = 0x20u;
    want[2] = 0x44u; want[3] = 0x33u; want[4] = 0x22u; want[5] = 0x11u;
    want[6] = 0xCDu; want[7] = 0xABu;
    want[8] = 1u; want[9] = 0xE8u; want[10] = 0x03u; want[11] = 0x00u;
    want[12] = 2u; want[13] = 0xFEu; want[14] = 0xFFu; want[15] = 0xFFu;
    want[16] = 3u; want[17] = 0xFFu; want[18] = 0xFFu; want[19] = 0x7Fu;
    memcpy(crc_in, &want[1], 19u);
    crc_in[19] = 0xC3u;
    want[0] = e2e_crc8_h2f(crc_in, 20u);
    assert_int_equal(f.id, 0xC3u);
    assert_int_equal(f.len, 20u);
    assert_memory_equal(f.data, want, 20u);
    assert_int_equal(tx.err.saturated + tx.err.bad_field, 0u);
}

static void make_cmd(wire_cmd_t *c, unsigned n, uint32_t i)
{
    unsigned j;
    memset(c, 0, sizeof *c);
    c->seq = 0xFFFFFFF0u + i; /* wraps at 2^32 within the run */
    c->t_send_ns = 5000000000ull + 1000000ull * i;
    c->n_joints = (uint8_t)n;
    c->flags = (uint8_t)(i % 4u);
    for (j = 0u; j < n; j++) {
        c->mode[j] = (uint8_t)((i + j) % 4u);
        c->u[j] = ((float)i - 7.5f) * 3.25f * (float)(j + 1u);
    }
}

static void make_state(wire_state_t *s, unsigned n, uint32_t i)
{
    unsigned j;
    memset(s, 0, sizeof *s);
    s->cmd_seq = 65530u + i;                  /* crosses 2^16 */
    s->t_send_ns = 9000000000ull + 1000000ull * i;
    s->t_cmd_rx_ns = s->t_send_ns - 250000u;  /* 250 us plant delay */
    s->n_joints = (uint8_t)n;
    s->status = (uint16_t)(i & 0x3Fu);
    for (j = 0u; j < n; j++) {
        s->enc_gray[j] = (uint16_t)(0x8000u + 977u * i + j);
        s->enc_incr_counts[j] = (int32_t)(30000 * (int32_t)i) * (j % 2u == 0u ? 1 : -1); /* past 2^16 */
    }
    s->wheel_counts[0] = 100 * (int32_t)i;
    s->wheel_counts[1] = -70000 + 5 * (int32_t)i;
    s->force_raw[0] = (int16_t)(-32768 + (int32_t)i);
    s->force_raw[1] = 32767;
}

/* Every count, 40 messages each way: the fields come back exact (u within u_bound: the DBC
 * scale), n_joints is the count and the joints beyond it are 0; seq wraps at 2^32, cmd_seq
 * (16 bits on the wire) unwraps against the reference, incremental counts changing by 30000 a
 * state (< 32768: the unwrap's limit) come back whole after the first (taken mod 2^16), the
 * stamps within 1 us (the wire's resolution) with the receiver 100 us after the send; the E2E
 * status is initial, then ok. */
static void round_trip(unsigned n, const can_fd_mac_t *mac)
{
    can_fd_tx_t ct, st;
    can_fd_rx_t cr, sr;
    uint32_t i;
    assert_int_equal(can_fd_cmd_tx_init_auth(&ct, n, e2e_profile_02, mac), 0);
    assert_int_equal(can_fd_state_tx_init_auth(&st, n, e2e_profile_02, mac), 0);
    assert_int_equal(can_fd_cmd_rx_init_auth(&cr, n, e2e_profile_02, 3u, mac), 0);
    assert_int_equal(can_fd_state_rx_init_auth(&sr, n, e2e_profile_02, 3u, mac), 0);
    can_fd_state_rx_set_cmd_seq_ref(&sr, 65529u);
    for (i = 0u; i < 40u; i++) {
        wire_cmd_t c, cg;
        wire_state_t s, sg;
        can_fd_frame_t f;
        e2e_status_t es = e2e_status_wrong_crc;
        unsigned j;
        make_cmd(&c, n, i);
        can_fd_cmd_encode(&ct, &c, &f);
        assert_int_equal(f.len, mac != NULL ? can_fd_auth_cmd_len(n) : can_fd_cmd_len(n));
        assert_int_equal(can_fd_cmd_put(&cr, &f, c.t_send_ns + 100000u, &cg, &es), can_codec_complete);
        assert_int_equal(es, i == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(cg.seq, c.seq);
        assert_int_equal(cg.n_joints, n);
        assert_int_equal(cg.flags, c.flags);
        assert_true(cg.t_send_ns == c.t_send_ns); /* whole us */
        for (j = 0u; j < WIRE_MAX_JOINTS; j++) {
            if (j < n) {
                assert_int_equal(cg.mode[j], c.mode[j]);
                assert_true(fabsf(cg.u[j] - c.u[j]) <= u_bound(c.u[j]));
            } else {
                assert_int_equal(cg.mode[j], 0u);
                assert_true(fabsf(cg.u[j]) <= 0.0f);
            }
        }
        make_state(&s, n, i);
        can_fd_state_encode(&st, &s, &f);
        assert_int_equal(f.len, mac != NULL ? can_fd_auth_state_len(n) : can_fd_state_len(n));
        assert_int_equal(can_fd_state_put(&sr, &f, s.t_send_ns + 100000u, &sg, &es), can_codec_complete);
        assert_int_equal(es, i == 0u ? e2e_status_initial : e2e_status_ok);
        assert_int_equal(sg.seq, i); /* numbered by the receiver */
        assert_int_equal(sg.cmd_seq, s.cmd_seq);
        assert_true(sg.t_send_ns == s.t_send_ns && sg.t_cmd_rx_ns == s.t_cmd_rx_ns);
        assert_int_equal(sg.n_joints, n);
        assert_int_equal(sg.status, s.status);
        assert_int_equal(sg.force_raw[0], s.force_raw[0]);
        assert_int_equal(sg.force_raw[1], s.force_raw[1]);
        /* the first state's counts are taken mod 2^16 (sign-extended), as on the classic
         * frames: -70000 arrives as -4464, and the later ones keep that offset of 65536 */
        assert_int_equal(sg.wheel_counts[0], s.wheel_counts[0]);
        assert_int_equal(sg.wheel_counts[1], s.wheel_counts[1] + 65536);
        for (j = 0u; j < WIRE_MAX_JOINTS; j++) {
            if (j < n) {
                assert_int_equal(sg.enc_gray[j], s.enc_gray[j]);
                assert_int_equal(sg.enc_incr_counts[j], s.enc_incr_counts[j]);
            } else {
                assert_int_equal(sg.enc_gray[j], 0u);
                assert_int_equal(sg.enc_incr_counts[j], 0);
            }
        }
    }
    assert_int_equal(cr.err.complete, 40u);
    assert_int_equal(sr.err.complete, 40u);
    assert_int_equal(cr.e2e.count[e2e_status_ok], 39u);
    assert_int_equal(cr.bad_mac + sr.bad_mac, 0u);
}

static void test_round_trip_every_count(void **state)
{
    unsigned k;
    (void)state;
    for (k = 0u; k < 3u; k++) {
        round_trip(counts[k], NULL);
    }
}

/* The MAC of the authenticated frames: SipHash-2-4 (libsodium), as the link layer gives it. */
static unsigned char sip_key[crypto_shorthash_KEYBYTES];

static void sip(const void *key, const uint8_t *msg, size_t n, uint8_t out[CAN_FD_MAC_LEN])
{
    (void)crypto_shorthash(out, msg, (unsigned long long)n, key);
}

/* The same round trip in the authenticated frames of every count 1..4 (two joints too, which
 * have no unauthenticated FD frame): the same fields come back within the same bounds, and no
 * frame fails its MAC (the frames' own checks: tests/msgs/test_can_fd_auth.c). */
static void test_round_trip_authenticated(void **state)
{
    const can_fd_mac_t mac = {sip, sip_key};
    unsigned n;
    (void)state;
    assert_true(sodium_init() >= 0);
    memset(sip_key, 0x3C, sizeof sip_key);
    for (n = 1u; n <= 4u; n++) {
        round_trip(n, &mac);
    }
}

/* The joint count is in the id: a well-formed frame of this direction for another count is
 * can_codec_other_count (counted, no E2E state touched: the next own frame is still initial); a
 * corrupted one, a frame of the other direction, and a classic frame are not ours. */
static void test_other_count(void **state)
{
    can_fd_tx_t t4, t3;
    can_fd_rx_t r3;
    can_fd_frame_t f;
    wire_cmd_t c, got;
    e2e_status_t es = e2e_status_ok;
    unsigned k;
    (void)state;
    assert_int_equal(can_fd_cmd_tx_init(&t4, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_cmd_tx_init(&t3, 3u, e2e_profile_02), 0);
    assert_int_equal(can_fd_cmd_rx_init(&r3, 3u, e2e_profile_02, 3u), 0);
    make_cmd(&c, 4u, 1u);
    can_fd_cmd_encode(&t4, &c, &f);
    assert_int_equal(can_fd_cmd_put(&r3, &f, 0u, &got, &es), can_codec_other_count);
    assert_int_equal(r3.other_count, 1u);
    f.data[5] ^= 0x10u;
    assert_int_equal(can_fd_cmd_put(&r3, &f, 0u, &got, &es), can_codec_not_ours);
    f.data[5] ^= 0x10u;
    f.id = can_fd_state_id(4u);
    assert_int_equal(can_fd_cmd_put(&r3, &f, 0u, &got, &es), can_codec_not_ours);
    f.id = 0x21u;
    assert_int_equal(can_fd_cmd_put(&r3, &f, 0u, &got, &es), can_codec_not_ours);
    assert_int_equal(r3.other_count, 1u);
    for (k = 0u; k < (unsigned)E2E_STATUS_COUNT; k++) {
        assert_int_equal(r3.e2e.count[k], 0u);
    }
    make_cmd(&c, 3u, 1u);
    can_fd_cmd_encode(&t3, &c, &f);
    assert_int_equal(can_fd_cmd_put(&r3, &f, 0u, &got, &es), can_codec_complete);
    assert_int_equal(es, e2e_status_initial);
}

/* E2E: every single-bit flip of a 4-joint state frame is wrong_crc (CRC-8H2F detects every odd
 * number of bit errors at any length), a frame of the wrong length is wrong_crc, the same frame
 * twice repeated; none is delivered. Profile 1 (J1850 over id low, id high, bytes 1..) round
 * trips too, with the counter mod 15. */
static void test_e2e(void **state)
{
    can_fd_tx_t tx;
    can_fd_rx_t rx;
    can_fd_frame_t f, bad;
    wire_state_t s, got;
    e2e_status_t es;
    unsigned bit;
    uint32_t i;
    (void)state;
    assert_int_equal(can_fd_state_tx_init(&tx, 4u, e2e_profile_02), 0);
    assert_int_equal(can_fd_state_rx_init(&rx, 4u, e2e_profile_02, 3u), 0);
    make_state(&s, 4u, 0u);
    can_fd_state_encode(&tx, &s, &f);
    for (bit = 0u; bit < 8u * f.len; bit++) {
        bad = f;
        bad.data[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        assert_int_equal(can_fd_state_put(&rx, &bad, 0u, &got, &es), can_codec_rejected);
        assert_int_equal(es, e2e_status_wrong_crc);
    }
    bad = f;
    bad.len = 32u;
    assert_int_equal(can_fd_state_put(&rx, &bad, 0u, &got, &es), can_codec_rejected);
    assert_int_equal(es, e2e_status_wrong_crc);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &got, &es), can_codec_complete);
    assert_int_equal(can_fd_state_put(&rx, &f, 0u, &got, &es), can_codec_rejected);
    assert_int_equal(es, e2e_status_repeated);
    assert_int_equal(rx.err.complete, 1u);
    assert_int_equal(rx.err.rejected, 8u * 48u + 2u);

    assert_int_equal(can_fd_state_tx_init(&tx, 3u, e2e_profile_01), 0);
    assert_int_equal(can_fd_state_rx_init(&rx, 3u, e2e_profile_01, 3u), 0);
    for (i = 0u; i < 20u; i++) {
        uint8_t in[40];
        make_state(&s, 3u, i);
        can_fd_state_encode(&tx, &s, &f);
        assert_int_equal(f.data[1] & 0x0Fu, i % 15u);
        in[0] = 0xD3u;
        in[1] = 0x00u;
        memcpy(&in[2], &f.data[1], 31u);
        assert_int_equal(f.data[0], e2e_crc8_j1850(in, 33u));
        assert_int_equal(can_fd_state_put(&rx, &f, 0u, &got, &es), can_codec_complete);
        assert_int_equal(got.enc_gray[2], s.enc_gray[2]);
    }
}

/* Saturation and bad fields count as on the classic frames: |u| beyond WIRE_U_MAX and NaN in
 * err.saturated, a mode > 3 sent as off and flags beyond the mask in err.bad_field, status bits
 * above 7 dropped (bad_field), a plant delay above 65535 us saturated. */
static void test_value_checks(void **state)
{
    can_fd_tx_t tx, ts;
    can_fd_rx_t rx;
    can_fd_frame_t f;
    wire_cmd_t c, got;
    wire_state_t s;
    (void)state;
    assert_int_equal(can_fd_cmd_tx_init(&tx, 1u, e2e_profile_02), 0);
    assert_int_equal(can_fd_cmd_rx_init(&rx, 1u, e2e_profile_02, 3u), 0);
    make_cmd(&c, 1u, 0u);
    c.u[0] = 1e6f;
    c.mode[0] = 7u;
    c.flags = 0x83u;
    can_fd_cmd_encode(&tx, &c, &f);
    assert_int_equal(tx.err.saturated, 1u);
    assert_int_equal(tx.err.bad_field, 2u);
    assert_int_equal(can_fd_cmd_put(&rx, &f, 0u, &got, NULL), can_codec_complete);
    assert_true(fabsf(got.u[0] - WIRE_U_MAX) <= u_bound(WIRE_U_MAX));
    assert_int_equal(got.mode[0], 0u);
    assert_int_equal(got.flags, 3u);
    c.u[0] = NAN;
    can_fd_cmd_encode(&tx, &c, &f);
    assert_int_equal(tx.err.saturated, 2u);
    assert_int_equal(can_fd_state_tx_init(&ts, 4u, e2e_profile_02), 0);
    make_state(&s, 4u, 0u);
    s.status = 0x1FFu;
    s.t_cmd_rx_ns = s.t_send_ns - 70000000u;
    can_fd_state_encode(&ts, &s, &f);
    assert_int_equal(ts.err.bad_field, 1u);
    assert_int_equal(ts.err.saturated, 1u);
}

/* Bus time per frame, counted here field by field (docs/wire.md "Joint count"): classic
 * 11-bit frame 47 + 8 n bits with interframe, worst + floor((33 + 8 n) / 4); CAN FD with BRS
 * at 1 Mbit/s + 5 Mbit/s: 17 + 13 = 30 nominal-rate bits (1000 ns each) and ESI + DLC (5) + data
 * + stuff count (4) + CRC (17 up to 16 bytes, else 21) + fixed stuff bits (6 / 7) data-rate bits
 * (200 ns each), worst + 4 nominal + ceil((5 + 8 n) / 4) data bits. The two-joint classic period
 * is docs/wire.md's 666 / 810 bits. */
static void test_bus_time(void **state)
{
    (void)state;
    assert_int_equal(can_classic_frame_ns(8u, 0), 111000u);
    assert_int_equal(can_classic_frame_ns(8u, 1), 135000u);
    assert_int_equal(can_classic_period_ns(2u, 0), 666000u);
    assert_int_equal(can_classic_period_ns(2u, 1), 810000u);
    assert_int_equal(can_classic_period_ns(4u, 1), 10u * 135000u);
    /* CMD_N1 12 bytes: 30 + (5 + 96 + 4 + 17 + 6 = 128); worst + 4 and + ceil(101 / 4) = 26 */
    assert_int_equal(can_fd_frame_ns(12u, 0), 30000u + 128u * 200u);
    assert_int_equal(can_fd_frame_ns(12u, 1), 34000u + (128u + 26u) * 200u);
    /* STATE_N4 48 bytes: 5 + 384 + 4 + 21 + 7 = 421; ceil(389 / 4) = 98 */
    assert_int_equal(can_fd_frame_ns(48u, 0), 30000u + 421u * 200u);
    assert_int_equal(can_fd_frame_ns(48u, 1), 34000u + (421u + 98u) * 200u);
    /* CMD_N4 24 bytes: 5 + 192 + 4 + 21 + 7 = 229; ceil(197 / 4) = 50 */
    assert_int_equal(can_fd_period_ns(4u, 0), 30000u + 229u * 200u + 30000u + 421u * 200u);
    assert_int_equal(can_fd_period_ns(4u, 1), 34000u + 279u * 200u + 34000u + 519u * 200u);
    assert_int_equal(can_fd_period_ns(2u, 0), 666000u); /* two joints: the classic frames */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ids_and_lengths),
        cmocka_unit_test(test_cmd_layout),
        cmocka_unit_test(test_round_trip_every_count),
        cmocka_unit_test(test_round_trip_authenticated),
        cmocka_unit_test(test_other_count),
        cmocka_unit_test(test_e2e),
        cmocka_unit_test(test_value_checks),
        cmocka_unit_test(test_bus_time),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
